//! Properties of the contact law over random inputs (proptest).
mod common;
use common::*;
use dem::contact::hertz_mindlin;
use dem::{ContactLaw, DVec3, Material, ShearForm};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A fixed seed: the same cases on every run, so that CI cannot pass or fail by chance.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(20261212),
        ..ProptestConfig::default()
    }
}

fn unit(x: f64, y: f64, z: f64) -> DVec3 {
    let v = DVec3::new(x, y, z);
    if v.length() < 1e-3 {
        DVec3::Z
    } else {
        v.normalize()
    }
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn forces_are_equal_and_opposite_never_attractive_and_capped_by_coulomb(
        nx in -1.0..1.0f64, ny in -1.0..1.0f64, nz in -1.0..1.0f64,
        vx in -5.0..5.0f64, vy in -5.0..5.0f64, vz in -5.0..5.0f64,
        hx in -1e-5..1e-5f64, hy in -1e-5..1e-5f64, hz in -1e-5..1e-5f64,
        delta in 1e-9..2e-4f64, damping in 0.0..1e-5f64, mu in 0.0..1.5f64, r_star in 5e-4..3e-3f64,
    ) {
        let m = Material::paper_glass();
        let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, damping, mu).unwrap();
        let n = unit(nx, ny, nz);
        let v = DVec3::new(vx, vy, vz);
        let h = DVec3::new(hx, hy, hz);
        let (mut ha, mut hb) = (h, -h);
        let a = hertz_mindlin(&law, r_star.sqrt(), delta, n, v, &mut ha, 1.5e-6);
        // The same contact seen from B: normal, relative velocity and history reversed.
        let b = hertz_mindlin(&law, r_star.sqrt(), delta, -n, -v, &mut hb, 1.5e-6);
        prop_assert_eq!(a.force, -b.force);
        prop_assert_eq!(ha, -hb);
        prop_assert!(a.normal >= 0.0);
        prop_assert!(a.force.dot(n) <= 1e-12 * a.force.length(), "attractive: {}", a.force.dot(n));
        let ft = a.force + a.normal * n;
        prop_assert!(ft.length() <= mu * a.normal * (1.0 + 1e-12) + 1e-300, "|F_t| {} > mu F_n {}", ft.length(), mu * a.normal);
    }
}

/// Total energy of a closed, damped box of grains with friction `mu`, sampled every 50 steps,
/// never above its start by more than the integrator's own error (velocity Verlet at
/// dt = 0.2 t_max keeps an undamped gas within 1e-4, `many_body.rs`). Step to step the total may
/// tick up by a few 1e-6 at low speed, where the law dissipates little, and in the incremental
/// Mindlin spring (stiffness K_s x^{1/2} changes under a loaded spring).
fn energy_never_above_start(seed: u64, mu: f64, vmax: f64) -> Result<(), String> {
    let mut cfg = paper_config(3.0e-6, mu);
    cfg.gravity = DVec3::ZERO;
    let mut w = boxed_grains(cfg, 0.015, 0.02, true, vmax, seed);
    for k in 0..w.walls().len() {
        w.set_wall_friction(k, mu).unwrap();
    }
    w.step();
    let energy = |w: &dem::World| w.kinetic_energy() + w.elastic_energy();
    let e0 = energy(&w);
    for _ in 0..40 {
        w.run(50);
        let e = energy(&w);
        if e > e0 * (1.0 + 1e-5) {
            return Err(format!("energy rose from {e0:e} to {e:e} J"));
        }
    }
    Ok(())
}

#[test]
fn energy_case_that_ticked_up_step_to_step_stays_below_its_start() {
    // Found by proptest: step to step +2.8e-6 relative, with mu = 0.95 at 0.1 m/s.
    energy_never_above_start(43745, 0.9508412783858943, 0.10222145127652503).unwrap();
}

proptest! {
    #![proptest_config(config(12))]

    #[test]
    fn a_closed_damped_system_never_gains_energy(seed in 1u64..1_000_000, mu in 0.0..1.0f64, vmax in 0.05..1.0f64) {
        prop_assert!(energy_never_above_start(seed, mu, vmax).is_ok(), "{:?}", energy_never_above_start(seed, mu, vmax));
    }
}
