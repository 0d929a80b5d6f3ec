//! A world written is its state alone: the laws, the largest radius, the near-wall flags and
//! the caller's options are rebuilt or given again, and a world read back steps to the same
//! bits as the one that never stopped. A state of another layout is refused by name.
mod common;
use common::*;
use dem::contact::Epsd2;
use dem::{DVec3, Rolling, WallShape, World};

fn world() -> World {
    let mut cfg = paper_config(3e-6, 0.5);
    cfg.models.rolling = Rolling::Epsd2(Epsd2 { mu_r: 0.05 });
    let mut w = World::new(cfg).unwrap();
    w.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        0.3,
    )
    .unwrap();
    let mut rng = Rng(7);
    for k in 0..300 {
        let p = DVec3::new(
            (k % 10) as f64 * 4.5e-3 + rng.range(-2e-5, 2e-5),
            ((k / 10) % 10) as f64 * 4.5e-3 + rng.range(-2e-5, 2e-5),
            2.1999e-3 + (k / 100) as f64 * 4.3999e-3,
        );
        let v = DVec3::new(rng.range(-0.05, 0.05), rng.range(-0.05, 0.05), 0.0);
        w.add_particle(p, v, 2.2e-3).unwrap();
    }
    w
}

fn bits(w: &World) -> Vec<u64> {
    let p = w.particles();
    p.pos
        .iter()
        .chain(&p.vel)
        .chain(&p.omega)
        .flat_map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .collect()
}

#[test]
fn a_world_read_back_holds_its_state_only_and_steps_to_the_same_bits() {
    let mut w = world();
    w.set_record_pair_forces(true);
    w.run(3000);
    let text = serde_json::to_string(&w).unwrap();
    for derived in [
        "laws",
        "max_radius",
        "near_wall",
        "parallel",
        "scan_all",
        "record_pair",
    ] {
        assert!(!text.contains(derived), "{derived} is written");
    }
    let mut back: World = serde_json::from_str(&text).unwrap();
    back.validate().unwrap();
    assert_eq!(back.law(), w.law(), "the laws are rebuilt as they were");
    assert_eq!(back.wall_law(0), w.wall_law(0));
    w.run(600);
    back.run(600);
    assert_eq!(
        bits(&back),
        bits(&w),
        "the world read back stepped differently"
    );
    assert!(w.touching_pairs() > 30, "{} touching", w.touching_pairs());
}

#[test]
fn a_world_of_another_state_version_is_refused_by_name() {
    let mut w = world();
    w.run(10);
    let mut v = serde_json::to_value(&w).unwrap();
    assert_eq!(v["state_version"], dem::world::STATE_VERSION);
    v["state_version"] = serde_json::json!(1);
    let e = serde_json::from_value::<World>(v).unwrap_err().to_string();
    assert!(
        e.contains("world state version 1")
            && e.contains(&format!("reads version {}", dem::world::STATE_VERSION)),
        "{e}"
    );
}

/// A fixed grain (infinite mass and inertia, as the heaps' rough base) adds no kinetic
/// energy: 0, not the NaN of 0 / 0.
#[test]
fn fixed_grains_add_no_kinetic_energy() {
    let mut w = world();
    w.run(10);
    let moving = w.kinetic_energy();
    let p = w.particles_mut();
    p.inv_mass[0] = 0.0;
    p.inv_inertia[0] = 0.0;
    p.vel[0] = DVec3::ZERO;
    p.omega[0] = DVec3::ZERO;
    let e = w.kinetic_energy();
    assert!(
        e.is_finite() && e > 0.0 && e <= moving,
        "{e} J (before {moving} J)"
    );
}

/// The relaxation's quench stops a grain rising against gravity and leaves a falling one,
/// and stops a spin no torque acts on; positions are kept.
#[test]
fn quench_stops_what_moves_against_its_force_and_keeps_the_rest() {
    let mut w = World::new(paper_config(3e-6, 0.5)).unwrap();
    w.add_particle(DVec3::new(0.0, 0.0, 0.1), DVec3::new(0.0, 0.0, 0.2), 2.2e-3)
        .unwrap();
    w.add_particle(
        DVec3::new(0.05, 0.0, 0.1),
        DVec3::new(0.0, 0.0, -0.2),
        2.2e-3,
    )
    .unwrap();
    w.particles_mut().omega[1] = DVec3::new(0.0, 5.0, 0.0);
    w.run(10);
    let pos = w.particles().pos.clone();
    let v1 = w.particles().vel[1];
    assert_eq!(w.quench_uphill(), 1);
    let p = w.particles();
    assert_eq!(p.vel[0], DVec3::ZERO);
    assert_eq!(p.vel[1], v1);
    assert_eq!(p.omega[1], DVec3::ZERO, "a free spin");
    assert_eq!(p.pos, pos);
}
