//! Free rigid bodies of a mesh's shape (`Body::of_mesh`): the torque-free top precesses at the
//! closed form's rate with its angular momentum kept exactly, an asymmetric tumbling body
//! keeps its energy, a cube dropped flat on a mesh plate with no damping keeps its energy and
//! does not spin, a grain hitting a body conserves the momentum of the pair, and the bits are
//! the same across threads and a write/read of the world.

mod common;
use common::{Rng, cuboid, paper_config, projectile_material};
use dem::mesh::{MeshWall, TriMesh};
use dem::{Body, DQuat, DVec3, World};

fn world(gravity: DVec3, damping: f64) -> World {
    let mut c = paper_config(damping, 0.5);
    c.gravity = gravity;
    World::new(c).unwrap()
}

fn body_of(mesh: &TriMesh, mass: f64, vel: DVec3, omega: DVec3) -> Body {
    let mut b = Body::of_mesh(mesh, mass, vel, 1.0e-3, (0.5, 0.3)).unwrap();
    b.set_omega(omega);
    b
}

#[test]
fn a_torque_free_symmetric_top_precesses_at_the_closed_forms_rate() {
    // A square rod, I1 = I2 != I3 (axis z in its own frame), spun about a tilted axis.
    let (a, c, mass) = (0.01, 0.03, 0.2);
    let q0 = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 0.2, -0.4);
    // No contact: a time step of the rotation's own scale (20 rad/s x 2e-5 s).
    let mut cfg = paper_config(0.0, 0.5);
    (cfg.gravity, cfg.dt) = (DVec3::ZERO, 2.0e-5);
    let mut w = World::new(cfg).unwrap();
    let omega0 = q0 * DVec3::new(3.0, 0.0, 20.0);
    w.set_body(
        body_of(&cuboid(a, a, c, q0, DVec3::ZERO), mass, DVec3::ZERO, omega0),
        projectile_material(),
    )
    .unwrap();
    let b0 = w.body().unwrap().clone();
    let s = b0.shape.as_ref().unwrap();
    // The rod's axis is the principal axis whose moment differs.
    let p = s.principal;
    let k = (0..3)
        .max_by(|&i, &j| {
            let d = |m: usize| {
                (p[m] - p[(m + 1) % 3])
                    .abs()
                    .min((p[m] - p[(m + 2) % 3]).abs())
            };
            d(i).total_cmp(&d(j))
        })
        .unwrap();
    let (i1, i3) = (p[(k + 1) % 3], p[k]);
    assert!((i3 / (mass * 2.0 * a * a / 3.0) - 1.0).abs() < 1e-12, "{p}");
    let in_body = |b: &Body| b.orientation.inverse() * b.omega;
    let w0 = in_body(&b0);
    let w3 = w0[k];
    let rate = (i3 - i1) / i1 * w3;
    let steps = 20_000u64;
    let t = steps as f64 * w.dt();
    let e0 = b0.kinetic_energy();
    w.run(steps);
    let b = w.body().unwrap();
    // Angular momentum kept to the bit, the energy to the splitting's O(dt^2).
    assert_eq!(b.angular_momentum(), b0.angular_momentum());
    assert!(
        (b.kinetic_energy() / e0 - 1.0).abs() < 1e-9,
        "{}",
        b.kinetic_energy() / e0
    );
    // In the body's frame the transverse spin turns by rate t about the axis (Euler's
    // equations: d(w_u)/dt = -rate w_v, d(w_v)/dt = rate w_u); the axial part stays.
    let w1 = in_body(b);
    assert!((w1[k] / w3 - 1.0).abs() < 1e-9);
    let (u, v) = ((k + 1) % 3, (k + 2) % 3);
    let turned = (w1[v].atan2(w1[u]) - w0[v].atan2(w0[u])).rem_euclid(std::f64::consts::TAU);
    let expected = (rate * t).rem_euclid(std::f64::consts::TAU);
    let err = (turned - expected + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    assert!(
        err.abs() < 1e-6 * (rate * t).abs().max(1.0),
        "precessed {turned} rad, closed form {expected} rad (rate {rate} rad/s, {t} s)"
    );
    assert!(
        (rate * t).abs() > 1.0,
        "the test must precess: {}",
        rate * t
    );
}

#[test]
fn an_asymmetric_body_tumbling_near_its_middle_axis_keeps_its_energy_and_momentum() {
    // No contact: a time step of the rotation's own scale (30 rad/s x 1e-4 s).
    let mut c = paper_config(0.0, 0.5);
    (c.gravity, c.dt) = (DVec3::ZERO, 1.0e-4);
    let mut w = World::new(c).unwrap();
    let q = DQuat::from_euler(glam::EulerRot::XYZ, 1.0, -0.3, 0.8);
    // Spin near the middle axis (y, of three unequal sides): the tennis-racket flip.
    let omega = q * DVec3::new(0.05, 30.0, 0.05);
    let mesh = cuboid(0.01, 0.02, 0.035, q, DVec3::new(0.1, -0.2, 0.3));
    w.set_body(
        body_of(&mesh, 0.3, DVec3::new(0.5, 0.0, 0.0), omega),
        projectile_material(),
    )
    .unwrap();
    let b0 = w.body().unwrap().clone();
    let axis0 = q * DVec3::Y;
    let mut flipped = false;
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        w.run(400);
        let b = w.body().unwrap();
        worst = worst.max((b.kinetic_energy() / b0.kinetic_energy() - 1.0).abs());
        // The body's middle axis now, against where it started.
        let s = b.shape.as_ref().unwrap();
        let p = s.principal;
        let mid = (0..3)
            .find(|&i| p[i] > p.min_element() && p[i] < p.max_element())
            .unwrap();
        let mut e = DVec3::ZERO;
        e[mid] = 1.0;
        flipped |= (b.orientation * e).dot(axis0) < -0.9;
        assert_eq!(b.angular_momentum(), b0.angular_momentum());
    }
    assert!(worst < 1e-5, "energy drifted by {worst:e}");
    assert!(flipped, "the middle axis never turned over");
    let b = w.body().unwrap();
    let t = 40_000.0 * w.dt();
    assert!(t > 2.0);
    assert!((b.pos - (b0.pos + t * b0.vel)).length() < 1e-9);
}

/// A square mesh plate at z = 0, (2h)^2.
fn plate(h: f64) -> MeshWall {
    MeshWall::new("plate", common::square(h), 0.5)
}

#[test]
fn a_cube_dropped_flat_on_a_mesh_plate_without_damping_bounces_back_without_spin() {
    let g = DVec3::new(0.0, 0.0, -common::G);
    let mut w = world(g, 0.0);
    w.add_mesh(plate(0.2)).unwrap();
    let a = 0.01;
    let h0 = a + 1.0e-3 + 2.0e-3;
    let cube = cuboid(a, a, a, DQuat::IDENTITY, DVec3::new(0.0, 0.0, h0));
    w.set_body(
        body_of(&cube, 0.1, DVec3::new(0.0, 0.0, -1.0), DVec3::ZERO),
        projectile_material(),
    )
    .unwrap();
    let energy = |w: &World| w.kinetic_energy() + w.potential_energy() + w.elastic_energy();
    let e0 = energy(&w);
    let (mut touched, mut worst, mut peak) = (false, 0.0f64, 0.0f64);
    for _ in 0..4000 {
        w.run(1);
        let b = w.body().unwrap();
        let f = w.mesh_force(0).z;
        touched |= f < 0.0;
        peak = peak.max(-f);
        worst = worst.max(((energy(&w) - e0) / e0).abs());
        assert!(b.omega.length() < 1e-9, "spins at {} rad/s", b.omega);
    }
    let b = w.body().unwrap();
    assert!(touched && peak > 10.0, "never landed (peak {peak} N)");
    assert!(b.vel.z > 0.0, "did not bounce back: v = {}", b.vel);
    assert!(worst < 2e-3, "energy moved by {worst:e} of its start");
    // Four corners landed together: the plate's force is the body's, straight up.
    let fx = w.mesh_force(0).truncate().length();
    assert!(fx < 1e-9 * peak);
    // Each corner is Hertz's sphere of the vertex radius carrying a quarter of the mass:
    // delta_max = (15 (m/4) v^2 / (16 E* sqrt(R)))^(2/5), F = 4 x (4/3) E* sqrt(R) delta^(3/2).
    let m = projectile_material();
    let e_star = 1.0 / (2.0 * (1.0 - m.poisson * m.poisson) / m.young);
    let r = 1.0e-3;
    let v = (1.0f64 + 2.0 * common::G * (h0 - a - r)).sqrt();
    let delta = (15.0 * 0.025 * v * v / (16.0 * e_star * r.sqrt())).powf(0.4);
    let hertz = 4.0 * 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    assert!(
        (peak / hertz - 1.0).abs() < 0.01,
        "peak {peak} N, Hertz's four corners {hertz} N"
    );
}

#[test]
fn a_grain_hitting_a_free_body_off_centre_conserves_the_pairs_momentum_and_spins_it() {
    let mut w = world(DVec3::ZERO, 2e-6);
    let a = 0.01;
    let cube = cuboid(a, a, a, DQuat::IDENTITY, DVec3::ZERO);
    w.set_body(
        body_of(&cube, 0.01, DVec3::ZERO, DVec3::ZERO),
        projectile_material(),
    )
    .unwrap();
    // A grain coming down onto the top face, off the centre and sliding.
    let r = 2.0e-3;
    let id = w
        .add_particle(
            DVec3::new(0.6 * a, 0.2 * a, a + r + 1e-4),
            DVec3::new(0.5, 0.0, -2.0),
            r,
        )
        .unwrap();
    let momentum = |w: &World| {
        let p = w.particles();
        let k = p.id.iter().position(|&i| i == id).unwrap();
        p.mass[k] * p.vel[k] + w.body().unwrap().mass * w.body().unwrap().vel
    };
    let p0 = momentum(&w);
    w.run(3000);
    let b = w.body().unwrap();
    let p1 = momentum(&w);
    assert!(
        (p1 - p0).length() < 1e-12 * p0.length(),
        "momentum {p0} -> {p1}"
    );
    assert!(b.vel.z < 0.0, "the body was not pushed: {}", b.vel);
    // Hit off the centre, towards +x, downwards: it turns about +y... and its spin is real.
    assert!(b.omega.y > 1e-3, "spin {}", b.omega);
    assert!(w.particles().vel[0].z > 0.0, "the grain did not bounce");
}

#[test]
fn a_body_in_a_bed_of_grains_keeps_the_bits_across_threads_and_a_write_and_read() {
    let build = || {
        let mut w = world(DVec3::new(0.0, 0.0, -common::G), 2e-6);
        w.add_mesh(plate(0.05)).unwrap();
        let mut rng = Rng(11);
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..3 {
                    let x = DVec3::new(
                        -0.015 + 6e-3 * i as f64 + rng.range(-5e-4, 5e-4),
                        -0.015 + 6e-3 * j as f64 + rng.range(-5e-4, 5e-4),
                        2.01e-3 + 4.1e-3 * k as f64,
                    );
                    w.add_particle(x, DVec3::ZERO, 2.0e-3).unwrap();
                }
            }
        }
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.4, 0.3, 0.0);
        let cube = cuboid(0.008, 0.008, 0.008, q, DVec3::new(0.002, 0.0, 0.03));
        w.set_body(
            body_of(
                &cube,
                0.05,
                DVec3::new(0.0, 0.0, -1.5),
                DVec3::new(0.0, 5.0, 0.0),
            ),
            projectile_material(),
        )
        .unwrap();
        w
    };
    let run = |threads: usize, split: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = build();
            if split {
                w.run(2000);
                let json = serde_json::to_string(&w).unwrap();
                w = serde_json::from_str(&json).unwrap();
                w.validate().unwrap();
                w.run(2000);
            } else {
                w.run(4000);
            }
            let b = w.body().unwrap().clone();
            (w.particles().pos.clone(), b.pos, b.orientation, b.omega)
        })
    };
    let one = run(1, false);
    assert_eq!(one, run(3, false));
    assert_eq!(one, run(2, true));
    // It fell into the grains and was slowed and turned by them.
    let b = build().body().unwrap().clone();
    assert!(one.1.z < b.pos.z - 0.005, "{} from {}", one.1, b.pos);
    assert!(one.2.angle_between(b.orientation) > 1e-3);
}
