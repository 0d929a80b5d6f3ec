//! Properties of the contact law over random inputs (proptest).
mod common;
use common::*;
use dem::contact::hertz_mindlin;
use dem::{ContactLaw, DVec3, Material, ShearForm};
use proptest::prelude::*;

fn unit(x: f64, y: f64, z: f64) -> DVec3 {
    let v = DVec3::new(x, y, z);
    if v.length() < 1e-3 {
        DVec3::Z
    } else {
        v.normalize()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn a_closed_damped_system_never_gains_energy(seed in 1u64..1_000_000, mu in 0.0..1.0f64, vmax in 0.05..1.0f64) {
        let mut cfg = paper_config(3.0e-6, mu);
        cfg.gravity = DVec3::ZERO;
        let mut w = boxed_grains(cfg, 0.015, 0.02, true, vmax, seed);
        for k in 0..w.walls().len() {
            w.set_wall_friction(k, mu).unwrap();
        }
        w.step();
        let energy = |w: &dem::World| w.kinetic_energy() + w.elastic_energy();
        let mut last = energy(&w);
        for _ in 0..40 {
            w.run(50);
            let e = energy(&w);
            prop_assert!(e <= last * (1.0 + 1e-6), "energy rose from {last:e} to {e:e} J");
            last = e;
        }
    }
}
