//! Walls made of triangle meshes against the closed forms they reduce to: a face is the
//! analytic plane to the bit, an edge or a vertex the plane through it normal to the contact,
//! a grain sliding across coplanar triangles feels one contact and no jump, a sphere rolls
//! down a faceted incline at 5/7 g sin(theta), a grain in a box's corner touches its three
//! faces; and the bits are the same across threads and a write/read of the world.

mod common;
use common::{Rng, paper_config, square};
use dem::mesh::{MeshWall, TriMesh};
use dem::{DVec3, WallShape, World};

const R: f64 = 2.0e-3;

/// A mesh wall of the grains' material.
fn wall(mesh: TriMesh, friction: f64) -> MeshWall {
    MeshWall::new("mesh", mesh, friction)
}

/// The box [0, s]^3 as 12 triangles, normals out.
fn cube(s: f64) -> TriMesh {
    let h = 0.5 * s;
    common::cuboid(h, h, h, dem::DQuat::IDENTITY, DVec3::splat(h))
}

/// One grain at `x` with velocity `v` against the surface `add` puts in a fresh world.
fn one_grain(x: DVec3, v: DVec3, damping: f64, add: impl FnOnce(&mut World)) -> World {
    let mut w = World::new(paper_config(damping, 0.5)).unwrap();
    add(&mut w);
    w.add_particle(x, v, R).unwrap();
    w
}

fn plane(point: DVec3, normal: DVec3) -> impl FnOnce(&mut World) {
    move |w: &mut World| {
        w.add_wall(WallShape::Plane { point, normal }, 0.5).unwrap();
    }
}

fn mesh(m: TriMesh) -> impl FnOnce(&mut World) {
    move |w: &mut World| {
        w.add_mesh(wall(m, 0.5)).unwrap();
    }
}

#[test]
fn a_grain_bouncing_and_sliding_on_a_mesh_face_is_the_plane_wall_to_the_bit() {
    let (x, v) = (
        DVec3::new(0.01, -0.02, R * 0.999),
        DVec3::new(0.3, 0.1, -0.5),
    );
    let mut a = one_grain(x, v, 1e-6, plane(DVec3::ZERO, DVec3::Z));
    let mut b = one_grain(x, v, 1e-6, mesh(square(0.1)));
    for _ in 0..300 {
        a.step();
        b.step();
        let (fa, fb) = (a.wall_force(0), b.mesh_force(0));
        assert!(
            (fa - fb).length() <= 1e-12 * fa.length().max(1e-30),
            "{fa} vs {fb}"
        );
        assert_eq!(a.particles().pos[0], b.particles().pos[0]);
    }
    // It touched and slid (friction) for the comparison to mean something.
    assert!(a.wall_force(0).z > 0.0 || a.particles().vel[0].z > 0.0);
}

#[test]
fn a_grain_on_an_edge_or_a_vertex_meets_the_plane_normal_to_its_contact() {
    let s = 0.05;
    // Beyond the edge x = s, z = 0 of the box, and beyond its corner (s, s, s).
    for (x, feature) in [
        (
            DVec3::new(s + 1.2e-3, 0.5 * s, -1.3e-3),
            DVec3::new(s, 0.5 * s, 0.0),
        ),
        (DVec3::splat(s + 1.0e-3), DVec3::splat(s)),
    ] {
        let n = (x - feature).normalize();
        let v = DVec3::new(-0.2, 0.1, 0.05);
        let mut a = one_grain(x, v, 1e-6, plane(feature, n));
        let mut b = one_grain(x, v, 1e-6, mesh(cube(s)));
        a.prime();
        b.prime();
        let (fa, fb) = (a.wall_force(0), b.mesh_force(0));
        assert!(fa.length() > 0.0);
        assert!((fa - fb).length() <= 1e-12 * fa.length(), "{fa} vs {fb}");
        assert_eq!(b.contacts().len(), 1);
    }
}

#[test]
fn sliding_across_the_shared_edge_of_coplanar_triangles_is_one_contact_without_a_jump() {
    // The grain rests on the square and slides across its diagonal.
    let x = DVec3::new(-0.5e-3, 0.5e-3, R - 1e-6);
    let v = DVec3::new(0.5, -0.2, 0.0);
    let mut a = one_grain(x, v, 1e-6, plane(DVec3::ZERO, DVec3::Z));
    let mut b = one_grain(x, v, 1e-6, mesh(square(0.1)));
    let mut crossed = false;
    for _ in 0..2000 {
        a.step();
        b.step();
        let (fa, fb) = (a.wall_force(0), b.mesh_force(0));
        assert!(
            (fa - fb).length() <= 1e-12 * fa.length().max(1e-30),
            "{fa} vs {fb}"
        );
        let contacts = b.contacts();
        assert!(contacts.len() <= 1, "{contacts:?}");
        let p = b.particles().pos[0];
        crossed |= p.x > p.y;
    }
    assert!(crossed, "the grain never crossed the diagonal");
}

#[test]
fn a_sphere_rolls_down_a_faceted_incline_at_five_sevenths_g_sin_theta() {
    let theta = 20f64.to_radians();
    // A strip 20 cm down the slope of 40 triangles, rotated about y by theta.
    let rot = dem::DQuat::from_rotation_y(theta);
    let mut v = Vec::new();
    let mut t = Vec::new();
    for i in 0..=80 {
        let x = -0.02 + 0.0025 * i as f64;
        v.push(rot * DVec3::new(x, -0.01, 0.0));
        v.push(rot * DVec3::new(x, 0.01, 0.0));
        if i > 0 {
            let k = 2 * i as u32;
            t.push([k - 2, k, k + 1]);
            t.push([k - 2, k + 1, k - 1]);
        }
    }
    let incline = TriMesh::new(v, t).unwrap();
    let nrm = rot * DVec3::Z;
    let down = rot * DVec3::X;
    // At rest on the surface at its static overlap, nearly.
    let x0 = 0.0 * down + (R - 2.0e-7) * nrm;
    let mut w = one_grain(x0, DVec3::ZERO, 2e-6, mesh(incline));
    // Gravity along -z: the slope runs down along +x' if the strip is tilted so.
    let g = w.config().gravity;
    let along = if g.dot(down) > 0.0 { down } else { -down };
    let dt = w.config().dt;
    // Past the first stick-slip transient of the tangential spring (about 25 ms, the same on
    // the analytic plane).
    w.run((0.025 / dt) as u64);
    let v1 = w.particles().vel[0].dot(along);
    let t1 = w.time();
    w.run((0.05 / dt) as u64);
    let v2 = w.particles().vel[0].dot(along);
    let a = (v2 - v1) / (w.time() - t1);
    let expected = 5.0 / 7.0 * g.length() * theta.sin();
    assert!(
        (a - expected).abs() < 5e-3 * expected,
        "a = {a}, 5/7 g sin(theta) = {expected}"
    );
    // It crossed several triangles, one contact at a time.
    assert!(w.particles().pos[0].dot(along) > 0.005);
    assert_eq!(w.contacts().len(), 1);
}

#[test]
fn grains_in_a_mesh_box_keep_the_bits_across_threads_and_a_write_and_read() {
    let s = 0.03;
    let build = || {
        let mut w = World::new(paper_config(2e-6, 0.5)).unwrap();
        w.add_mesh(wall(cube(s), 0.4)).unwrap();
        let mut rng = Rng(7);
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..4 {
                    let x = DVec3::new(
                        3e-3 + 6e-3 * i as f64 + rng.range(-5e-4, 5e-4),
                        3e-3 + 6e-3 * j as f64 + rng.range(-5e-4, 5e-4),
                        2.01e-3 + 4.1e-3 * k as f64,
                    );
                    let v = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), -0.2);
                    w.add_particle(x, v, R).unwrap();
                }
            }
        }
        w
    };
    let run = |threads: usize, split: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = build();
            // The floor's impulse: the grains' weight and their bounces.
            let mut impulse = DVec3::ZERO;
            let dt = w.config().dt;
            let mut sum = |e: &dem::StepEnd| impulse += dt * e.wall_force[0];
            if split {
                w.run_watching(1500, &mut sum);
                let json = serde_json::to_string(&w).unwrap();
                w = serde_json::from_str(&json).unwrap();
                w.validate().unwrap();
                w.run_watching(1500, &mut sum);
            } else {
                w.run_watching(3000, &mut sum);
            }
            (w.particles().pos.clone(), impulse, w.mesh_torque(0))
        })
    };
    let one = run(1, false);
    assert_eq!(one, run(3, false));
    assert_eq!(one, run(2, true));
    // The grains fell on the floor and bounced.
    assert!(one.1.z < -1e-4, "{}", one.1);
    for p in &one.0 {
        assert!(
            p.min_element() > 0.0 && p.max_element() < s,
            "{p} left the box"
        );
    }
}

#[test]
fn a_grain_in_a_corner_of_a_mesh_box_touches_its_three_faces() {
    let x = DVec3::new(1.9e-3, 1.8e-3, 1.7e-3);
    let mut w = one_grain(x, DVec3::ZERO, 1e-6, mesh(cube(0.05)));
    w.prime();
    let c = w.contacts();
    assert_eq!(c.len(), 3, "{c:?}");
    let f = w.mesh_force(0);
    // Each face pushes back along its own normal: the force on the mesh points out of the
    // corner, each component the plane's.
    for (axis, d) in [(f.x, x.x), (f.y, x.y), (f.z, x.z)] {
        let mut p = one_grain(x, DVec3::ZERO, 1e-6, plane(DVec3::ZERO, DVec3::Z));
        p.particles_mut().pos[0] = DVec3::new(0.01, 0.01, d);
        p.prime();
        assert!(
            (axis + p.wall_force(0).z.abs()).abs() <= 1e-12 * axis.abs(),
            "{axis}"
        );
    }
}

#[test]
fn a_grain_on_a_belt_that_starts_moving_rolls_off_at_two_sevenths_its_speed() {
    // A sphere at rest on a belt set moving at V: friction makes it slide, then roll with its
    // centre at 2/7 V (angular momentum about the contact point is conserved).
    let belt = 0.1;
    let mut w = World::new(paper_config(2e-6, 0.5)).unwrap();
    let mut m = MeshWall::new("belt", square(0.5), 0.5);
    m.velocity = DVec3::new(belt, 0.0, 0.0);
    w.add_mesh(m).unwrap();
    // At its static overlap, nearly: settle with the belt still first.
    w.add_particle(DVec3::new(0.0, 0.0, R - 2e-7), DVec3::ZERO, R)
        .unwrap();
    let dt = w.config().dt;
    w.run((0.03 / dt) as u64);
    let v = w.particles().vel[0];
    assert!(
        (v.x - 2.0 / 7.0 * belt).abs() < 0.01 * belt,
        "v = {v}, 2/7 V = {}",
        2.0 / 7.0 * belt
    );
    // The belt has moved on, its contact the grain's one.
    let moved = w.meshes()[0].mesh.bounds().0.x + 0.5;
    assert!((moved - belt * w.time()).abs() < 1e-9, "{moved}");
    assert_eq!(w.contacts().len(), 1);
}

#[test]
fn a_rising_plate_lifts_the_grains_on_it_past_many_skins_and_keeps_the_bits() {
    // Slow enough for the grains it knocks up at the start to come to rest on it.
    let lift = 0.02;
    let build = || {
        let mut w = World::new(paper_config(2e-6, 0.5)).unwrap();
        let mut m = MeshWall::new("lift", square(0.05), 0.5);
        m.velocity = DVec3::new(0.0, 0.0, lift);
        w.add_mesh(m).unwrap();
        for i in 0..4 {
            w.add_particle(DVec3::new(5e-3 * i as f64, 0.0, R - 2e-7), DVec3::ZERO, R)
                .unwrap();
        }
        w
    };
    let mut w = build();
    let dt = w.config().dt;
    let n = (0.2 / dt) as u64;
    w.run(n / 2);
    let json = serde_json::to_string(&w).unwrap();
    let mut back: World = serde_json::from_str(&json).unwrap();
    back.validate().unwrap();
    w.run(n - n / 2);
    back.run(n - n / 2);
    assert_eq!(w.particles().pos, back.particles().pos);
    // 4 mm of lift, four skins: every grain rides the plate at its speed.
    let top = w.meshes()[0].mesh.bounds().1.z;
    assert!((top - lift * w.time()).abs() < 1e-9);
    for (p, v) in w.particles().pos.iter().zip(&w.particles().vel) {
        assert!((p.z - (top + R)).abs() < 1e-5, "{p} on the plate at {top}");
        assert!((v.z - lift).abs() < 0.05 * lift, "{v}");
    }
}

#[test]
fn the_energy_budget_closes_with_the_work_a_moving_mesh_puts_in() {
    // The belt again: it puts in the grain's kinetic energy and what sliding dissipates.
    let belt = 0.1;
    let mut w = World::new(paper_config(2e-6, 0.5)).unwrap();
    let mut m = MeshWall::new("belt", square(0.5), 0.5);
    m.velocity = DVec3::new(belt, 0.0, 0.0);
    w.add_mesh(m).unwrap();
    w.add_particle(DVec3::new(0.0, 0.0, R - 2e-7), DVec3::ZERO, R)
        .unwrap();
    w.set_energy_budget(true);
    w.prime();
    let start = w.budget().total();
    let dt = w.config().dt;
    w.run((0.03 / dt) as u64);
    let b = w.budget();
    let put_in = b.ledger.moving_walls;
    // The belt's work: the friction force mu m g over the belt's travel while the grain
    // slips, v / (mu g) long, so m V v (v = 2/7 V, the speed it rolls off at); of it the grain
    // keeps 7/10 m v^2, sliding friction takes the rest.
    let mass = w.particles().mass[0];
    let v = 2.0 / 7.0 * belt;
    let expected = mass * belt * v;
    assert!(
        (put_in - expected).abs() < 0.02 * expected,
        "work in {put_in}, m V v = {expected}"
    );
    assert!(
        (b.total() - start).abs() < 0.02 * put_in,
        "the budget moved by {:e} J of {put_in:e} J put in",
        b.total() - start
    );
}
