//! The sub-models beyond the paper's law against closed forms: the Tsuji damping's
//! speed-independent restitution, unlike materials mixed in the Hertz force, and rolling
//! resistance on a plate and on an incline.
mod common;
use common::*;
use dem::contact::{ConstantTorque, Epsd2};
use dem::restitution::*;
use dem::{DVec3, Damping, Material, Rolling, WallShape, World, WorldConfig};

/// LIGGGHTS `model hertz` (Tsuji damping) keeps its restitution whatever the impact speed: the
/// equation of a Hertz contact with a damping force proportional to x^{1/4} dx/dt is
/// invariant under x -> l x, t -> l^{-1/4} t (Antypov & Elliott 2011), so e cannot depend on
/// speed. The paper's Brilliantov form loses more at higher speed, as the Padé formula says.
#[test]
fn tsuji_restitution_is_the_same_at_every_speed_while_brilliantovs_falls() {
    let mut cfg = paper_config(0.0, 0.5);
    cfg.models.damping = Damping::tsuji(0.8).unwrap();
    let speeds = [0.1, 0.3, 1.0, 3.0, 5.0];
    let e: Vec<f64> = speeds
        .iter()
        .map(|&v| collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap().restitution)
        .collect();
    let (lo, hi) = (
        e.iter().copied().fold(f64::INFINITY, f64::min),
        e.iter().copied().fold(0.0, f64::max),
    );
    assert!(hi / lo < 1.01, "Tsuji e over {speeds:?} m/s: {e:?}");
    println!("Tsuji e at {speeds:?} m/s: {e:?}");
    // With LIGGGHTS' linear-theory beta the Hertz contact rebounds near, not at, e = 0.8.
    assert!((lo - 0.8).abs() < 0.05, "Tsuji e = {e:?}");

    let a = calibrate_damping(&paper_config(0.0, 0.5), 4.5e-3, 0.5, 0.8).unwrap();
    let cfg = paper_config(a, 0.5);
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, 4.5e-3);
    let law = dem::ContactLaw::between(&m, &m, dem::ShearForm::Mindlin, a, 0.5).unwrap();
    let mut last = 1.0;
    for v in speeds {
        let e = collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap().restitution;
        let pade = restitution_closed_form(&law, r_star, m_star, v).unwrap();
        assert!(
            rel(e, pade) < 0.01,
            "v = {v}: Brilliantov e = {e}, Padé {pade}"
        );
        assert!(
            e < last,
            "Brilliantov e must fall with speed: {e} at {v} m/s"
        );
        last = e;
    }
    assert!(last < 0.72, "Brilliantov e at 5 m/s: {last}");
}

/// A steel sphere (E = 200 GPa, nu = 0.3, 7850 kg/m^3) dropped on a plate of the paper's glass
/// (E = 5 GPa, nu = 0.22), undamped: the peak force is Hertz's with the mixed modulus
/// 1/E* = (1 - 0.3^2)/200 GPa + (1 - 0.22^2)/5 GPa (Johnson, Contact Mechanics, ch. 11).
#[test]
fn a_steel_sphere_on_a_glass_plate_peaks_at_the_mixed_material_hertz_force() {
    let cfg = paper_config(0.0, 0.5);
    let steel = Material::new(200e9, 0.3, 7850.0).unwrap();
    let glass = Material::paper_glass();
    let r: f64 = 0.01;
    let mass = steel.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let e_star = 1.0 / ((1.0 - 0.09) / 200e9 + (1.0 - 0.22f64.powi(2)) / 5e9);
    for v in [0.5, 2.0] {
        let c = collide_plate(&cfg, &steel, r, mass, v).unwrap();
        let h = hertz_impact(e_star, r, mass, v);
        assert!(
            rel(c.peak_force, h.peak_force) < 0.005,
            "v = {v}: peak {} N vs Hertz {} N",
            c.peak_force,
            h.peak_force
        );
        // Glass on glass would be softer: the mixing is not the plate's alone.
        let glassy = hertz_impact(glass.young / (2.0 * (1.0 - 0.22f64.powi(2))), r, mass, v);
        assert!(c.peak_force > 1.3 * glassy.peak_force);
    }
}

/// A grain of radius `r` resting on the plate z = 0 at its static Hertz overlap, gravity
/// tilted by `theta` towards +x, rolling resistance `rolling`, friction `mu`.
fn grain_at_rest(theta: f64, rolling: Rolling, mu: f64) -> (World, f64) {
    let a = calibrate_damping(&paper_config(0.0, 0.5), 4.5e-3, 0.5, 0.8).unwrap();
    let mut cfg = WorldConfig {
        gravity: G * DVec3::new(theta.sin(), 0.0, -theta.cos()),
        ..paper_config(a, mu)
    };
    cfg.models.rolling = rolling;
    let mut w = World::new(cfg).unwrap();
    w.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        mu,
    )
    .unwrap();
    let r: f64 = 2.25e-3;
    let m = Material::paper_glass();
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let kn = w.wall_law(0).unwrap().kn(r);
    let delta = (mass * G * theta.cos() / kn).powf(2.0 / 3.0);
    w.add_particle(DVec3::new(0.0, 0.0, r - delta), DVec3::ZERO, r)
        .unwrap();
    (w, r)
}

/// Rolling without slipping against a resisting torque M = mu_r R F_n (at full mobilisation
/// of the epsd2 spring, at once here, and always for the constant torque): m a = -F,
/// (2/5) m R^2 alpha = F R - M with a = alpha R give a = -(5/7) mu_r g, so a grain rolling
/// at v0 stops after 7 v0^2 / (10 mu_r g).
#[test]
fn a_rolling_grain_decelerates_at_five_sevenths_mu_r_g_and_stops_where_predicted() {
    let (mu_r, v0) = (0.05, 0.1);
    let a = 5.0 / 7.0 * mu_r * G;
    let stop = 7.0 * v0 * v0 / (10.0 * mu_r * G);
    for rolling in [
        Rolling::Epsd2(Epsd2 { mu_r }),
        Rolling::ConstantTorque(ConstantTorque { mu_r }),
    ] {
        let (mut w, r) = grain_at_rest(0.0, rolling, 0.5);
        w.run(2000);
        let x0 = w.particles().pos[0].x;
        {
            let p = w.particles_mut();
            p.vel[0] = DVec3::new(v0, 0.0, 0.0);
            p.omega[0] = DVec3::new(0.0, v0 / r, 0.0);
        }
        let dt = w.dt();
        // The speed after 0.1 s, then where the grain first stops.
        let t1 = 0.1;
        w.run((t1 / dt) as u64);
        let v1 = w.particles().vel[0].x;
        let a_measured = (v0 - v1) / ((t1 / dt) as u64 as f64 * dt);
        assert!(
            rel(a_measured, a) < 0.02,
            "{rolling:?}: deceleration {a_measured} m/s^2, predicted {a}"
        );
        let mut steps = 0u64;
        while w.particles().vel[0].x > 0.0 && steps < 1_000_000 {
            w.run(50);
            steps += 50;
        }
        let x_stop = w.particles().pos[0].x - x0;
        assert!(
            rel(x_stop, stop) < 0.02,
            "{rolling:?}: stopped after {x_stop} m, predicted {stop} m"
        );
        if matches!(rolling, Rolling::Epsd2(_)) {
            // And stays there (the spring holds it; only its elastic rocking is left).
            w.run(20_000);
            let moved = (w.particles().pos[0].x - x0 - x_stop).abs();
            assert!(moved < 1e-3 * stop, "crept {moved} m after stopping");
            assert!(w.particles().vel[0].length() < 1e-3 * v0);
        }
    }
}

/// On an incline of angle theta the epsd2 spring holds a grain at rest while the torque of
/// the static friction, m g sin(theta) R, is below its cap mu_r R m g cos(theta), i.e. for
/// tan(theta) < mu_r; above, the grain rolls down at a = (5/7) g (sin(theta) - mu_r cos(theta)).
/// Without rolling resistance it rolls at any angle, at (5/7) g sin(theta).
#[test]
fn a_grain_on_an_incline_rests_below_the_critical_angle_and_rolls_above() {
    let mu_r = 0.05;
    let t = 0.1;
    for (tan, rolling) in [
        (0.5 * mu_r, Rolling::Epsd2(Epsd2 { mu_r })),
        (2.0 * mu_r, Rolling::Epsd2(Epsd2 { mu_r })),
        (0.5 * mu_r, Rolling::NONE),
    ] {
        let theta = f64::atan(tan);
        let (mut w, _) = grain_at_rest(theta, rolling, 0.5);
        let x0 = w.particles().pos[0].x;
        let dt = w.dt();
        let n = (t / dt) as u64;
        w.run(n / 2);
        let v_half = w.particles().vel[0].x;
        w.run(n - n / 2);
        let v_end = w.particles().vel[0].x;
        let moved = w.particles().pos[0].x - x0;
        let resisting = rolling != Rolling::NONE && tan < mu_r;
        if resisting {
            // Held: what is left is the elastic oscillation of the undamped springs (nm, and
            // tens of um/s), against 0.9 mm and 25 mm/s rolling freely over the same 0.1 s.
            assert!(
                moved.abs() < 1e-7 && v_end.abs() < 1e-4,
                "tan = {tan}: moved {moved} m, v = {v_end} m/s below the critical angle"
            );
        } else {
            let mu = if rolling == Rolling::NONE { 0.0 } else { mu_r };
            let a = 5.0 / 7.0 * G * (theta.sin() - mu * theta.cos());
            let measured = (v_end - v_half) / ((n - n / 2) as f64 * dt);
            assert!(
                rel(measured, a) < 0.02,
                "tan = {tan}, {rolling:?}: a = {measured}, predicted {a}"
            );
        }
    }
}

/// The damping of a contact between unlike materials is calibrated as the grains' is (a
/// mean-size pair at the reference speed rebounding at e), on a grain and a sphere of the other
/// elastic constants: for the grains' own constants it is the grains' A, for a stiffer body a
/// smaller A (the same e from a shorter, stiffer contact).
#[test]
fn damping_between_unlike_materials_is_calibrated_on_an_unlike_pair() {
    let cfg = paper_config(0.0, 0.5);
    let glass = Material::paper_glass();
    let steel = Material::new(200e9, 0.3, 7850.0).unwrap();
    let own = calibrate_damping(&cfg, 4.5e-3, 0.5, 0.8).unwrap();
    let same = calibrate_damping_between(&cfg, &glass, 4.5e-3, 0.5, 0.8).unwrap();
    assert!(
        rel(same, own) < 1e-6,
        "glass-glass {same} vs the grains' {own}"
    );
    let a = calibrate_damping_between(&cfg, &steel, 4.5e-3, 0.5, 0.8).unwrap();
    assert!(a < 0.9 * own, "glass-steel A = {a}, glass-glass {own}");
    let cfg = paper_config(a, 0.5);
    let e = collide_unlike(&cfg, &steel, 2.25e-3, 2.25e-3, 0.5)
        .unwrap()
        .restitution;
    assert!((e - 0.8).abs() < 1e-3, "glass-steel e = {e}");
}
