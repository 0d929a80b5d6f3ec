//! The energy budget (`World::set_energy_budget`, `World::budget`): it changes no bit of the
//! dynamics, a head-on collision's damping work is the closed form's 1/2 m* v^2 (1 - e^2),
//! and on a bed with every mechanism (damping, sliding, rolling resistance, walls, a body)
//! the kinetic, potential and stored energies plus the ledger's work stay what they began.
mod common;
use common::*;
use dem::restitution::collide_pair;
use dem::{DVec3, Material, Rolling, World};

/// Grains in a lidless cylinder under gravity, rolling resistance on, and a body of 20 g
/// dropped onto them at 2 m/s: every kind of contact and every loss mechanism at work.
fn busy_bed(budget: bool, dt_factor: f64) -> World {
    let mut cfg = paper_config(3.0e-6, 0.5);
    cfg.dt *= dt_factor;
    cfg.models.rolling = Rolling::Epsd2(dem::contact::Epsd2 { mu_r: 0.1 });
    let mut w = boxed_grains(cfg, 0.02, 0.03, false, 0.3, 7);
    let m = Material::paper_glass();
    w.set_body(small_body(), m).unwrap();
    w.set_energy_budget(budget);
    w
}

fn bits(w: &World) -> Vec<u64> {
    let p = w.particles();
    let b = w.body().unwrap();
    p.pos
        .iter()
        .chain(&p.vel)
        .chain(&p.omega)
        .chain([&b.pos, &b.vel, &b.omega])
        .flat_map(|v| v.to_array())
        .map(f64::to_bits)
        .collect()
}

#[test]
fn the_budget_changes_no_bit_of_the_dynamics() {
    let (mut off, mut on) = (busy_bed(false, 1.0), busy_bed(true, 1.0));
    for _ in 0..6 {
        off.run(500);
        on.run(500);
        assert_eq!(bits(&off), bits(&on));
    }
    assert_eq!(off.ledger(), dem::Ledger::default(), "off sums nothing");
    assert!(on.ledger().all().total() > 0.0);
}

/// A head-on collision of two equal grains, no gravity, no friction, at time step `dt_factor`
/// times the paper's: the dashpot's work in the ledger against the kinetic energy lost.
fn head_on(dt_factor: f64) -> (f64, f64, dem::Budget) {
    let mut cfg = paper_config(3.0e-6, 0.0);
    cfg.gravity = DVec3::ZERO;
    cfg.dt *= dt_factor;
    let r = 2.25e-3;
    let v = 1.0;
    let mut w = World::new(cfg).unwrap();
    w.add_particle(DVec3::ZERO, DVec3::new(0.0, 0.0, 0.5 * v), r)
        .unwrap();
    w.add_particle(
        DVec3::new(0.0, 0.0, 2.0 * r + 1e-6),
        DVec3::new(0.0, 0.0, -0.5 * v),
        r,
    )
    .unwrap();
    w.set_energy_budget(true);
    let k0 = w.budget().kinetic();
    w.run((600.0 / dt_factor) as u64);
    let b = w.budget();
    assert_eq!(b.stored(), 0.0, "the grains have parted");
    let e = collide_pair(&cfg, r, r, v).unwrap().restitution;
    (k0 * (1.0 - e * e), k0 - b.kinetic(), b)
}

#[test]
fn head_on_collision_loses_what_restitution_says() {
    // The kinetic energy lost is the closed form's 1/2 m* v^2 (1 - e^2), e the pair
    // collision's; the ledger's dashpot work is it up to the integrator's first-order error
    // (the force at x_{n+1} times the velocity at n+1/2), which halves with dt.
    let (want, lost, b) = head_on(1.0);
    // (`collide_pair` starts its grains touching, these a micron apart.)
    assert!(
        rel(lost, want) < 2e-3,
        "kinetic lost {lost:e} J, closed form {want:e} J"
    );
    let err = rel(b.ledger.pairs.damping, want);
    assert!(
        err < 0.02,
        "damping work {:e} J, {err:e} off",
        b.ledger.pairs.damping
    );
    let (want2, _, b2) = head_on(0.5);
    let err2 = rel(b2.ledger.pairs.damping, want2);
    assert!(
        err2 < 0.6 * err,
        "dt/2: {err2:e} off, against {err:e} at dt"
    );
    assert_eq!(b.ledger.pairs.friction, 0.0);
    assert_eq!(b.ledger.walls, dem::Dissipated::default());
}

/// The largest |total - total at start| over the run, against the work the ledger holds at
/// its end, on the busy bed at `dt_factor` times the paper's step.
fn residual(dt_factor: f64) -> (f64, World) {
    let mut w = busy_bed(true, dt_factor);
    w.step();
    let t0 = w.budget().total();
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        w.run((250.0 / dt_factor) as u64);
        worst = worst.max((w.budget().total() - t0).abs());
    }
    (worst / w.ledger().all().total(), w)
}

#[test]
fn the_budget_closes_on_a_bed_hit_by_a_body() {
    let (worst, w) = residual(1.0);
    let b = w.budget();
    let l = b.ledger;
    for (kind, d) in [("pairs", l.pairs), ("walls", l.walls), ("body", l.body)] {
        assert!(d.damping > 0.0 && d.friction > 0.0, "{kind}: {d:?}");
    }
    assert!(
        l.pairs.rolling > 0.0 && b.rolling_dissipated() > 0.0,
        "{l:?}"
    );
    assert!(
        l.all().stiffening != 0.0,
        "Mindlin's k_t follows the overlap"
    );
    let moved = busy_bed(false, 1.0).budget().kinetic();
    assert!(
        l.all().total() > 0.4 * moved,
        "most of what the body brought was dissipated: {:e} of {moved:e} J",
        l.all().total()
    );
    // Measured 2.2 % at the paper's step, 1.1 % at half of it: the integrator's first order.
    assert!(
        worst < 0.03,
        "the budget is off by {worst:e} of the work done"
    );
    let (worst2, _) = residual(0.5);
    assert!(
        worst2 < 0.6 * worst,
        "dt/2: {worst2:e}, against {worst:e} at dt"
    );
}
