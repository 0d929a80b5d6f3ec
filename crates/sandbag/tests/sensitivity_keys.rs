//! The keys of the sensitivity study change what they should and nothing else: the release
//! measured to the centre, the container-force probe, the plate's own friction, the surface
//! definition.

use dem::world::Partner;
use sandbag::pipeline::{Hooks, scenario_bed};
use sandbag::run::drop::{self, Control, Impact};
use sandbag::setup::container::{CYLINDER, PLATE};
use sandbag::setup::scenario::Scenario;
use std::sync::atomic::AtomicBool;

/// A 3 cm cylinder, a 2 cm, 20 g projectile, short runs.
fn small(sets: &[&str]) -> Scenario {
    let mut all = vec![
        "container.radius=0.03",
        "projectile.diameter=0.02",
        "projectile.mass=0.02",
        "run.duration=0.004",
        "run.threads=1",
    ];
    all.extend_from_slice(sets);
    let owned: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    Scenario::paper().with_sets(&owned).unwrap()
}

fn bed(s: &Scenario) -> sandbag::setup::bed::Bed {
    let stop = AtomicBool::new(false);
    let mut h = Hooks::plain(&stop);
    h.say = Box::new(|_| {});
    scenario_bed(s, None, &h).unwrap().0
}

#[test]
fn the_centre_reference_lowers_the_fall_by_the_projectiles_radius() {
    let g = 9.81;
    let mut v = Vec::new();
    for (reference, fall) in [("bottom", 0.30), ("centre", 0.30 - 0.01)] {
        let s = small(&[
            "bed.thickness=0.0",
            &format!("projectile.release_height_reference=\"{reference}\""),
        ]);
        let r = drop::run(&s, &bed(&s), &mut |_| true).unwrap();
        let analytic = (5.0f64 * 5.0 + 2.0 * g * fall).sqrt();
        // Measured at the end of the first step in contact, which has already slowed it by
        // about 1e-4.
        assert!(
            (r.impact_speed_m_s - analytic).abs() < 3e-4 * analytic,
            "{reference}: impact at {} m/s, analytic {analytic}",
            r.impact_speed_m_s
        );
        assert!((s.impact_speed() - analytic).abs() < 1e-12);
        v.push(r.impact_speed_m_s);
    }
    // The same first step in both: the squares differ by 2 g D/2.
    let d = v[0] * v[0] - v[1] * v[1];
    assert!((d - 2.0 * g * 0.01).abs() < 0.01 * 2.0 * g * 0.01, "{d}");
    // Refused where the centre would start below the surface.
    let e = small(&["projectile.release_height_reference=\"centre\""])
        .with_sets(&["projectile.release_height=0.005".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("projectile.release_height") && e.contains("radius"),
        "{e}"
    );
}

/// Each sample's largest container and plate forces, over a drop on a 1 cm bed.
fn forces(sets: &[&str]) -> Vec<(f64, f64)> {
    let s = small(&[&["bed.thickness=0.01"], sets].concat());
    let r = drop::run(&s, &bed(&s), &mut |_| true).unwrap();
    assert!(r.diverged.is_none());
    r.samples
        .iter()
        .map(|x| (x.container_force_n, x.bottom_force_n))
        .collect()
}

#[test]
fn the_container_force_is_the_plates_where_no_wall_friction_can_act() {
    // Frictionless cylinder: its force is horizontal, so the container carries the plate's.
    let f = forces(&["material.wall_friction=0", "projectile.wall_friction=0"]);
    assert!(f.iter().any(|x| x.1 > 100.0));
    for (c, b) in &f {
        assert!(
            (c - b).abs() <= 1e-9 * b.max(1.0),
            "container {c} N, plate {b} N"
        );
    }
    // With friction on the cylinder the grains hang on it: the two differ.
    let f = forces(&["material.wall_friction=0.5"]);
    let differ = f
        .iter()
        .filter(|(c, b)| (c - b).abs() > 1e-3 * b.max(1.0))
        .count();
    assert!(
        differ > f.len() / 10,
        "{differ} of {} samples differ",
        f.len()
    );
}

#[test]
fn the_container_force_is_the_sum_of_the_plates_and_the_walls_contacts() {
    // One step per sample: the sample is the force of the step it ends.
    let s = small(&["bed.thickness=0.01", "material.wall_friction=0.5"]);
    let s = {
        let dt = drop::Impact::start(&s, &bed(&s)).unwrap().world.dt();
        s.with_sets(&[format!("output.sample_interval={dt}")])
            .unwrap()
    };
    let mut d = Impact::start(&s, &bed(&s)).unwrap();
    let mut n = 0;
    assert!(
        d.advance(&s, &mut |_| {
            n += 1;
            if n >= 2000 {
                Control::Pause
            } else {
                Control::Continue
            }
        })
        .is_none()
    );
    let w = &d.world;
    let last = *d.samples().last().unwrap();
    // Sum over the wall contacts of the force on the grain (or the projectile): the force the
    // walls take, less its sign.
    let mut plate = 0.0;
    let mut wall = 0.0;
    for c in w.contacts() {
        let on_a = -c.normal_force * c.normal + c.tangential_force;
        match c.b {
            Partner::Wall(k) if k as usize == PLATE => plate += on_a.z,
            Partner::Wall(k) if k as usize == CYLINDER => wall += on_a.z,
            _ => {}
        }
    }
    let probe_plate = -w.wall_force(PLATE).z;
    let probe_container = probe_plate - w.wall_force(CYLINDER).z;
    assert!(
        wall.abs() > 1e-3,
        "the grains lean on the cylinder: {wall} N"
    );
    // `contacts()` recomputes each force from the state after the step's last half kick, so
    // the damping differs by that half step's change of velocity: a few per mille here.
    let close = |a: f64, b: f64| (a - b).abs() < 0.03 * a.abs().max(b.abs()).max(1e-3);
    assert!(
        close(plate, probe_plate),
        "plate: contacts {plate} N, probe {probe_plate} N"
    );
    assert!(
        close(wall, probe_container - probe_plate),
        "cylinder: contacts {wall} N, probe {} N",
        probe_container - probe_plate
    );
    assert!((last.container_force_n - probe_container.max(0.0)).abs() < 1e-9);
    assert!((last.bottom_force_n - probe_plate.max(0.0)).abs() < 1e-9);
}

#[test]
fn plate_friction_acts_on_the_plate_only() {
    let base = small(&["bed.thickness=0.01"]);
    let a = base.bed_spec();
    let b = small(&["bed.thickness=0.01", "material.plate_friction=0.9"]).bed_spec();
    assert_eq!(a.plate_friction(), 0.15);
    assert_eq!(b.plate_friction(), 0.9);
    assert_eq!(a.wall_friction, b.wall_friction);
    // The laws the world gives each wall: the plate's friction changes, the cylinder's not.
    let wa = sandbag::setup::bed::world_of(&a, &bed(&base), 0.5).unwrap();
    let wb = sandbag::setup::bed::world_of(&b, &bed(&base), 0.5).unwrap();
    let mu = |w: &dem::World, k: usize| w.wall_law(k).unwrap().friction;
    assert_eq!(mu(&wa, PLATE), 0.15);
    assert_eq!(mu(&wb, PLATE), 0.9);
    assert_eq!(mu(&wa, CYLINDER), mu(&wb, CYLINDER));
}

#[test]
fn the_surface_definition_moves_the_release_and_nothing_of_the_bed() {
    let a = small(&["bed.thickness=0.01"]);
    let b = small(&["bed.thickness=0.01", "bed.surface=\"top-layer-mean\""]);
    assert_eq!(
        a.bed_spec(),
        b.bed_spec(),
        "the same bed, from the same cache entry"
    );
    let bed = bed(&a);
    let ra =
        Impact::start(&a, &bed)
            .unwrap()
            .result(&a, sandbag::run::drop::RunEnd::default(), None);
    let rb =
        Impact::start(&b, &bed)
            .unwrap()
            .result(&b, sandbag::run::drop::RunEnd::default(), None);
    assert_eq!(ra.surface_m, bed.stats.thickness_m);
    // Both within a grain of each other and of the target.
    assert!(
        (ra.surface_m - rb.surface_m).abs() < 0.005,
        "{} {}",
        ra.surface_m,
        rb.surface_m
    );
    assert_ne!(ra.surface_m, rb.surface_m);
}
