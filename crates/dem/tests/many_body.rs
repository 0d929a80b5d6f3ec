//! Energy bookkeeping and determinism with many grains (issue tests 4 and 6).
mod common;
use common::*;
use dem::DVec3;

/// Each grain's position and `second` (velocity or spin) as bits, in id order: a state that
/// compares bit for bit whatever order the grains are stored in.
fn bits_by_id(p: &dem::Particles, second: &[DVec3]) -> Vec<(u32, [u64; 6])> {
    let mut state: Vec<(u32, [u64; 6])> = (0..p.len())
        .map(|k| {
            let (x, v) = (p.pos[k], second[k]);
            (p.id[k], [x.x, x.y, x.z, v.x, v.y, v.z].map(f64::to_bits))
        })
        .collect();
    state.sort_by_key(|s| s.0);
    state
}

fn total_energy(w: &dem::World) -> f64 {
    w.kinetic_energy() + w.elastic_energy() + w.potential_energy()
}

#[test]
fn undamped_frictionless_gas_conserves_energy() {
    let mut cfg = paper_config(0.0, 0.0);
    cfg.gravity = DVec3::ZERO;
    let mut w = boxed_grains(cfg, 0.025, 0.035, true, 0.5, 1);
    for k in 0..w.walls().len() {
        w.set_wall_friction(k, 0.0).unwrap();
    }
    let n = w.particles().len();
    assert!((200..1000).contains(&n), "{n} grains");
    w.step();
    let e0 = total_energy(&w);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        w.run(100);
        worst = worst.max(((total_energy(&w) - e0) / e0).abs());
    }
    assert!(w.counters.rebuilds > 1, "the list must have been rebuilt");
    assert!(
        worst < 1e-4,
        "relative energy error {worst:e} over 10^4 steps"
    );
}

#[test]
fn with_friction_and_damping_energy_never_rises() {
    let a = 3.0e-6;
    let mut cfg = paper_config(a, 0.5);
    cfg.gravity = DVec3::ZERO;
    let mut w = boxed_grains(cfg, 0.02, 0.03, true, 0.5, 2);
    w.step();
    let mut last = total_energy(&w);
    let e0 = last;
    for _ in 0..100 {
        w.run(100);
        let e = total_energy(&w);
        assert!(
            e <= last * (1.0 + 1e-6),
            "energy rose from {last:e} to {e:e} J"
        );
        last = e;
    }
    assert!(
        last < 0.9 * e0,
        "collisions must dissipate: {e0:e} -> {last:e}"
    );
}

#[test]
fn same_state_bit_for_bit_with_one_two_and_three_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = boxed_grains(paper_config(3.0e-6, 0.5), 0.05, 0.06, false, 1.0, 3);
            w.run(2000);
            let p = w.particles();
            let state = bits_by_id(p, &p.omega);
            (
                state,
                w.counters.rebuilds,
                w.pair_contacts().len(),
                w.wall_force(0),
            )
        })
    };
    let (a, rebuilds, contacts, fa) = run(1);
    let (b, _, _, fb) = run(2);
    // Three threads for two blocks: one thread has no share of its own (`team`).
    let (c, _, _, fc) = run(3);
    assert!(a.len() > 2000, "{} grains", a.len());
    assert!(
        rebuilds > 2 && contacts > 50,
        "rebuilds {rebuilds}, contacts {contacts}"
    );
    assert!(a == b, "positions or spins differ between 1 and 2 threads");
    assert!(a == c, "positions or spins differ between 1 and 3 threads");
    assert_eq!(fa.z.to_bits(), fb.z.to_bits());
    assert_eq!(fa.z.to_bits(), fc.z.to_bits());
}

/// The pair pass skips the listed pairs that cannot touch yet (their gap at the list's build
/// more than twice the largest displacement since): grains falling, colliding and rebuilding
/// their lists give the same bits as when every pair is read.
#[test]
fn skipping_far_pairs_changes_nothing() {
    let run = |scan_all: bool| {
        let mut w = boxed_grains(paper_config(3.0e-6, 0.5), 0.05, 0.06, false, 1.0, 3);
        w.set_scan_all(scan_all);
        // Contacts seen, summed over checks every 1000 steps.
        let mut seen = 0;
        for _ in 0..12 {
            w.run(1000);
            seen += w.touching_pairs();
        }
        let p = w.particles();
        let state = bits_by_id(p, &p.vel);
        (state, w.counters.rebuilds, seen)
    };
    let (a, rebuilds, touching) = run(false);
    let (b, rebuilds_b, _) = run(true);
    assert!(
        rebuilds > 5 && touching > 200,
        "rebuilds {rebuilds}, contacts seen {touching}"
    );
    assert_eq!(rebuilds, rebuilds_b);
    assert!(a == b, "skipping changed the state");
}

/// `run(n)` joins the end of one step and the start of the next into one pass over the
/// grains: the same bits as `n` calls of `step()`, with a projectile ploughing in, grains
/// colliding and lists rebuilt, on one and two threads.
#[test]
fn run_gives_the_bits_of_single_steps() {
    let go = |threads: usize, single: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = boxed_grains(paper_config(3.0e-6, 0.5), 0.03, 0.04, false, 1.0, 5);
            w.set_body(
                dem::Body {
                    pos: DVec3::new(0.0, 0.0, 0.046),
                    vel: DVec3::new(0.0, 0.0, -3.0),
                    omega: DVec3::ZERO,
                    radius: 0.006,
                    mass: 0.01,
                    force: DVec3::ZERO,
                    torque: DVec3::ZERO,
                    friction_grain: 0.5,
                    friction_wall: 0.15,
                    orientation: dem::DQuat::IDENTITY,
                    shape: None,
                },
                projectile_material(),
            )
            .unwrap();
            for _ in 0..6 {
                if single {
                    for _ in 0..500 {
                        w.step();
                    }
                } else {
                    w.run(500);
                }
            }
            let p = w.particles();
            // The force and torque too: a run stores them at its last step only (and under
            // gravity no grain's is zero).
            assert!(
                p.force.iter().all(|f| *f != DVec3::ZERO),
                "forces not stored"
            );
            let mut state: Vec<(u32, [u64; 15])> = (0..p.len())
                .map(|k| {
                    let q = [p.pos[k], p.vel[k], p.omega[k], p.force[k], p.torque[k]];
                    let bits: Vec<u64> = q
                        .iter()
                        .flat_map(|v| v.to_array())
                        .map(f64::to_bits)
                        .collect();
                    (p.id[k], bits.try_into().unwrap())
                })
                .collect();
            state.sort_by_key(|s| s.0);
            let b = w.body().unwrap();
            let body = [b.pos.z, b.vel.z, b.force.z].map(f64::to_bits);
            // How far grains have slowed the body from free fall.
            let free = -3.0 + w.config().gravity.z * w.time();
            (state, body, w.counters.rebuilds, b.vel.z - free)
        })
    };
    let (a, body_a, rebuilds, slowed) = go(1, true);
    assert!(
        rebuilds > 2 && slowed > 0.1,
        "rebuilds {rebuilds}, body slowed by {slowed} m/s"
    );
    for (threads, single) in [(1, false), (2, false)] {
        let (b, body_b, _, _) = go(threads, single);
        assert!(
            a == b,
            "grains differ: run on {threads} threads against single steps"
        );
        assert_eq!(body_a, body_b, "body differs: run on {threads} threads");
    }
}

/// The pair law in single precision (`Precision::F32`): the same bits on one and two threads
/// and after a world is read back, not `f64`'s bits, and the same bed to within what
/// collisions make of rounding: the grains' mean height and kinetic energy.
#[test]
fn the_single_precision_law_is_deterministic_and_near_double() {
    let run = |precision: dem::Precision, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let config = dem::WorldConfig {
                precision,
                ..paper_config(3.0e-6, 0.5)
            };
            let mut w = boxed_grains(config, 0.05, 0.06, false, 1.0, 3);
            w.run(1000);
            let text = serde_json::to_string(&w).unwrap();
            let mut back: dem::World = serde_json::from_str(&text).unwrap();
            assert_eq!(back.config().precision, precision);
            back.run(1000);
            let p = back.particles();
            let state = bits_by_id(p, &p.vel);
            let height = p.pos.iter().map(|x| x.z).sum::<f64>() / p.len() as f64;
            (state, height, back.kinetic_energy(), back.touching_pairs())
        })
    };
    let (single, h32, k32, touching) = run(dem::Precision::F32, 1);
    let (single_2, ..) = run(dem::Precision::F32, 2);
    let (double, h64, k64, _) = run(dem::Precision::F64, 1);
    assert!(touching > 50, "{touching} contacts");
    assert!(
        single == single_2,
        "f32: the state differs between 1 and 2 threads"
    );
    assert!(single != double, "f32 gave f64's bits");
    assert!(
        rel(h32, h64) < 1e-3 && rel(k32, k64) < 0.05,
        "mean height {h32} against {h64}, kinetic energy {k32} against {k64}"
    );
}
