//! The contact listing (`World::contacts`).

mod common;
use common::*;
use dem::{Body, DVec3, Partner};

/// A pile of grains, nearly settled, with the projectile resting on it.
fn pile() -> dem::World {
    let cfg = paper_config(2.8e-6, 0.5);
    let mut w = boxed_grains(cfg, 0.02, 0.03, false, 0.0, 3);
    w.run(150_000);
    let top = w.particles().pos.iter().map(|p| p.z).fold(0.0, f64::max);
    w.set_body(
        Body {
            pos: DVec3::new(0.0, 0.0, top + 0.0025 + 0.01),
            vel: DVec3::ZERO,
            omega: DVec3::ZERO,
            radius: 0.01,
            mass: 0.02,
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
    w.run(100_000);
    // At rest, as the checks below assume: a fixed step count left the pile still rocking
    // for some summation orders (measured: the plate at 107 % of the weight, kinetic energy
    // 1.6e-6 J, settling to 100.5 % within 0.1 s more).
    for _ in 0..40 {
        if w.kinetic_energy() < 2e-8 {
            break;
        }
        w.run(10_000);
    }
    assert!(
        w.kinetic_energy() < 2e-8,
        "not at rest: {} J",
        w.kinetic_energy()
    );
    w
}

#[test]
fn contacts_balance_the_weight_and_match_the_pair_forces() {
    let w = pile();
    let c = w.contacts();
    let weight: f64 = w.particles().mass.iter().sum::<f64>() * G + 0.02 * G;
    // At rest, the plate and the cylinder wall carry everything (wall friction holds some).
    let plate: f64 = c
        .iter()
        .filter(|x| x.b == Partner::Wall(0))
        .map(|x| x.normal_force)
        .sum();
    let wall_up: f64 = c
        .iter()
        .filter(|x| x.b == Partner::Wall(1))
        .map(|x| x.tangential_force.z)
        .sum();
    assert!(
        rel(plate + wall_up, weight) < 0.02,
        "plate {plate} + wall {wall_up} vs weight {weight}"
    );
    // The plate force of the contacts is the force the engine sums on the plate.
    assert!(
        rel(plate, -w.wall_force(0).z) < 1e-3,
        "{plate} vs {}",
        -w.wall_force(0).z
    );
    // The projectile rests on grains only, and they carry its weight.
    let on_body: f64 = c
        .iter()
        .filter(|x| x.b == Partner::Body)
        .map(|x| (x.normal_force * x.normal - x.tangential_force).z)
        .sum();
    assert!(rel(on_body, 0.02 * G) < 0.02, "{on_body}");
    // Grain-grain entries are exactly the engine's pair forces.
    let pairs = w.pair_contacts();
    let listed: Vec<_> = c
        .iter()
        .filter(|x| matches!(x.b, Partner::Grain(_)))
        .collect();
    assert_eq!(pairs.len(), listed.len());
    for (p, l) in pairs.iter().zip(&listed) {
        assert_eq!((Some(p.0), Partner::Grain(p.1)), (l.a, l.b));
        let f = l.tangential_force - l.normal_force * l.normal;
        assert!((f - p.2.force).length() <= 1e-9 * p.2.force.length().max(1e-12));
        assert!(l.overlap > 0.0 && l.normal_force >= 0.0);
    }
}
