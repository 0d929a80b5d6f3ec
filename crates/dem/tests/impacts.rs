//! Single impacts against closed forms and the paper's bare-plate peak (issue tests 1-3, 5).
mod common;
use common::*;
use dem::restitution::*;
use dem::{Body, DVec3, Material, WallShape, World};

#[test]
fn hertz_closed_forms_give_the_papers_numbers() {
    let m = Material::paper_glass();
    let e_star = m.young / (2.0 * (1.0 - m.poisson * m.poisson));
    let h = hertz_impact(e_star, 0.025, 0.3, impact_speed());
    assert!((h.peak_force - 13.67e3).abs() < 10.0, "{}", h.peak_force);
    assert!((h.contact_time - 449e-6).abs() < 1e-6, "{}", h.contact_time);
}

#[test]
fn elastic_sphere_on_plate_matches_hertz_peak_force_and_contact_time() {
    let cfg = paper_config(0.0, 0.5);
    let pm = projectile_material();
    let c = collide_plate(&cfg, &pm, 0.025, 0.3, impact_speed()).unwrap();
    let e_star = pm.young / (2.0 * (1.0 - pm.poisson * pm.poisson));
    let h = hertz_impact(e_star, 0.025, 0.3, impact_speed());
    assert!(
        rel(c.peak_force, h.peak_force) < 0.005,
        "peak {} vs {}",
        c.peak_force,
        h.peak_force
    );
    assert!(
        rel(c.contact_time, h.contact_time) < 0.005,
        "t_c {} vs {}",
        c.contact_time,
        h.contact_time
    );
    assert!(
        rel(c.restitution, 1.0) < 0.005,
        "undamped e = {}",
        c.restitution
    );
}

#[test]
fn calibrated_damping_reproduces_target_restitution_and_follows_pade() {
    let cfg = paper_config(0.0, 0.5);
    let a = calibrate_damping(&cfg, 4.5e-3, 1.0, 0.8).unwrap();
    let cfg = paper_config(a, 0.5);
    let c = collide_pair(&cfg, 2.25e-3, 2.25e-3, 1.0).unwrap();
    assert!(
        rel(c.restitution, 0.8) < 0.002,
        "e = {} at the reference speed",
        c.restitution
    );
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, 4.5e-3);
    let law = dem::ContactLaw::between(&m, &m, dem::ShearForm::Mindlin, a, 0.5).unwrap();
    for v in [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0] {
        let e = collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap().restitution;
        let pade = restitution_closed_form(&law, r_star, m_star, v).unwrap();
        assert!(
            rel(e, pade) < 0.01,
            "v = {v}: simulated e = {e}, Padé {pade}"
        );
    }
}

#[test]
fn pade_matches_a_direct_integration_of_one_collision() {
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, 4.5e-3);
    let law = dem::ContactLaw::between(&m, &m, dem::ShearForm::Mindlin, 3.115e-6, 0.5).unwrap();
    for (v, e) in [(0.325, 0.800), (1.0, 0.759), (5.0, 0.689)] {
        let p = restitution_closed_form(&law, r_star, m_star, v).unwrap();
        assert!((p - e).abs() < 1.5e-3, "v = {v}: {p} vs {e}");
    }
}

/// The reference speed at which A is calibrated as a material constant (see README).
const REFERENCE_SPEED: f64 = 0.5;

#[test]
fn bare_plate_peak_matches_the_paper_with_a_as_material_constant() {
    let a = calibrate_damping(&paper_config(0.0, 0.5), 4.5e-3, REFERENCE_SPEED, 0.8).unwrap();
    let cfg = paper_config(a, 0.15);
    let c = collide_plate(&cfg, &projectile_material(), 0.025, 0.3, impact_speed()).unwrap();
    assert!(
        rel(c.peak_force, 13.46e3) < 0.01,
        "peak {} N vs the paper's 13.46 kN (A = {a:e} s)",
        c.peak_force
    );
}

/// A world of `cfg` with the plate z = 0 of friction `mu`.
fn plate_world(cfg: dem::WorldConfig, mu: f64) -> World {
    let mut w = World::new(cfg).unwrap();
    w.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        mu,
    )
    .unwrap();
    w
}

fn grain_on_plate(mu: f64, damping: f64) -> (World, f64) {
    // paper_config has gravity -g z.
    let mut w = plate_world(paper_config(damping, 0.5), mu);
    let r = 2.25e-3;
    w.add_particle(DVec3::new(0.0, 0.0, r), DVec3::ZERO, r)
        .unwrap();
    (w, r)
}

#[test]
fn sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths() {
    let mu = 0.3;
    let a = calibrate_damping(&paper_config(0.0, 0.5), 4.5e-3, 0.5, 0.8).unwrap();
    let (mut w, r) = grain_on_plate(mu, a);
    // Let the normal contact come to rest first.
    w.run(20_000);
    let v0 = 0.5;
    w.particles_mut().vel[0] = DVec3::new(v0, 0.0, 0.0);
    let dt = w.dt();
    let t_roll = 2.0 * v0 / (7.0 * mu * G);
    // Deceleration over the middle of the sliding phase.
    let n1 = (0.2 * t_roll / dt) as u64;
    let n2 = (0.6 * t_roll / dt) as u64;
    w.run(n1);
    let v1 = w.particles().vel[0].x;
    w.run(n2 - n1);
    let v2 = w.particles().vel[0].x;
    let decel = (v1 - v2) / ((n2 - n1) as f64 * dt);
    assert!(
        rel(decel, mu * G) < 0.01,
        "deceleration {decel} vs mu g = {}",
        mu * G
    );
    // Well after the switch to rolling: mean speed over a window, and rolling without slip.
    w.run((0.8 * t_roll / dt) as u64);
    let mut sum = 0.0;
    let mut slip: f64 = 0.0;
    let k = 20_000;
    for _ in 0..k {
        w.step();
        let p = w.particles();
        sum += p.vel[0].x;
        slip = slip.max((p.vel[0].x - p.omega[0].y * r).abs());
    }
    let v_roll = sum / k as f64;
    assert!(
        rel(v_roll, 5.0 / 7.0 * v0) < 0.01,
        "rolling speed {v_roll} vs {}",
        5.0 / 7.0 * v0
    );
    assert!(slip < 0.01 * v0, "slip speed {slip}");
}

#[test]
fn oblique_impact_in_gross_sliding_matches_rigid_body_coulomb() {
    let mu = 0.3;
    let a = calibrate_damping(&paper_config(0.0, 0.5), 4.5e-3, 0.5, 0.8).unwrap();
    let mut cfg = paper_config(a, 0.5);
    cfg.gravity = DVec3::ZERO;
    let r = 2.25e-3;
    let v = 1.0;
    for theta_deg in [65.0f64, 70.0, 75.0, 80.0] {
        let th = theta_deg.to_radians();
        let mut w = plate_world(cfg, mu);
        let (vt, vn) = (v * th.sin(), v * th.cos());
        w.add_particle(
            DVec3::new(0.0, 0.0, r + 0.5 * vn * cfg.dt),
            DVec3::new(vt, 0.0, -vn),
            r,
        )
        .unwrap();
        let mut touched = false;
        for _ in 0..100_000 {
            w.step();
            let z = w.particles().pos[0].z;
            touched |= z < r;
            if touched && z > r + vn * cfg.dt {
                break;
            }
        }
        let p = w.particles();
        let e = p.vel[0].z / vn;
        assert!(
            th.tan() > 3.5 * mu * (1.0 + e),
            "theta = {theta_deg} is not gross sliding"
        );
        let vt_expect = vt - mu * (1.0 + e) * vn;
        let w_expect = 5.0 * mu * (1.0 + e) * vn / (2.0 * r);
        assert!(
            rel(p.vel[0].x, vt_expect) < 0.01,
            "theta {theta_deg}: v_t {} vs {vt_expect}",
            p.vel[0].x
        );
        // Friction -F x at the contact point -r z gives the torque (-r z) x (-F x) = +r F y.
        assert!(
            rel(p.omega[0].y, w_expect) < 0.01,
            "theta {theta_deg}: omega {} vs {w_expect}",
            p.omega[0].y
        );
    }
}

#[test]
fn body_and_grain_collide_like_two_spheres() {
    // The body path and the grain path evaluate the same law: a body of grain size and mass
    // hitting a resting grain head-on must give the pair collision's restitution.
    let a = 3.0e-6;
    let mut cfg = paper_config(a, 0.5);
    cfg.gravity = DVec3::ZERO;
    let r: f64 = 2.25e-3;
    let m = Material::paper_glass();
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let mut w = World::new(cfg).unwrap();
    w.add_particle(DVec3::ZERO, DVec3::ZERO, r).unwrap();
    let v = 1.0;
    w.set_body(
        Body {
            pos: DVec3::new(0.0, 0.0, 2.0 * r + 0.5 * v * cfg.dt),
            vel: DVec3::new(0.0, 0.0, -v),
            omega: DVec3::ZERO,
            radius: r,
            mass,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            friction_grain: 0.5,
            friction_wall: 0.15,
            orientation: dem::DQuat::IDENTITY,
            shape: None,
        },
        m,
    )
    .unwrap();
    w.run(400);
    let e = (w.body().unwrap().vel.z - w.particles().vel[0].z) / v;
    let pair = collide_pair(&cfg, r, r, v).unwrap().restitution;
    assert!(rel(e, pair) < 1e-3, "body-grain e {e} vs pair e {pair}");
    // Momentum is conserved exactly by equal and opposite forces.
    let p = w.particles().vel[0].z * mass + w.body().unwrap().vel.z * mass;
    assert!((p + mass * v).abs() < 1e-12 * mass * v, "momentum {p}");
}
