//! The registry's models beyond the paper's law against their closed forms: the Hooke
//! spring-dashpot's contact time and restitution, the SJKR cohesion's pull-off force and the
//! overlap at which it holds a sphere resting on a plate under gravity.
mod common;
use common::*;
use dem::contact::{Hooke, Sjkr};
use dem::restitution::{collide_pair, pair_effective};
use dem::{Cohesion, ContactLaw, DVec3, Damping, Material, Normal, ShearForm, WallShape, World};

/// A Hooke spring of the stiffness LIGGGHTS gives the mean glass pair at 5 m/s.
fn hooke() -> Hooke {
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, 4.5e-3);
    Hooke::matching_hertz(dem::material::e_star(&m, &m), r_star, m_star, 5.0)
}

/// Undamped, the linear spring's contact lasts half its period, pi sqrt(m*/k), whatever the
/// speed. With the Tsuji damping (LIGGGHTS' dashpot for the linear oscillator, damping ratio
/// |beta|, which would give e if the contact could pull) the contact ends when the force
/// reaches zero, as sandbag's contacts never pull: the restitution is then Schwager & Pöschel's
/// (Granular Matter 9, 465, 2007) for that damping ratio, at every speed.
fn clamped_linear_restitution(zeta: f64) -> f64 {
    let w = (1.0 - zeta * zeta).sqrt();
    let (num, den) = (2.0 * zeta * w, 1.0 - 2.0 * zeta * zeta);
    let phase = if den > 0.0 {
        std::f64::consts::PI - (num / den).atan()
    } else {
        (num / -den).atan()
    };
    (-zeta / w * phase).exp()
}

#[test]
fn hooke_contact_time_and_restitution_are_the_linear_oscillators() {
    let h = hooke();
    let (_, m_star) = pair_effective(&Material::paper_glass(), 4.5e-3);
    let mut cfg = paper_config(0.0, 0.5);
    cfg.models.normal = Normal::Hooke(h);
    // The linear contact lasts longer than Hertz's at this speed; the time step resolves it.
    let t_c = std::f64::consts::PI * (m_star / h.kn).sqrt();
    cfg.dt = t_c / 400.0;
    for v in [0.5, 5.0] {
        let c = collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap();
        assert!(
            rel(c.contact_time, t_c) < 0.005,
            "v = {v}: t_c = {:.6e} s, pi sqrt(m*/k) = {t_c:.6e} s",
            c.contact_time
        );
        assert!(
            rel(c.restitution, 1.0) < 1e-3,
            "undamped e = {}",
            c.restitution
        );
    }
    for e in [0.5, 0.8, 0.95] {
        let d = Damping::tsuji(e).unwrap();
        let Damping::Tsuji(t) = d else { unreachable!() };
        let want = clamped_linear_restitution(t.beta);
        cfg.models.damping = d;
        for v in [0.5, 5.0] {
            let c = collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap();
            assert!(
                rel(c.restitution, want) < 0.005,
                "Tsuji e = {e} at {v} m/s: {}, Schwager-Poschel {want}",
                c.restitution
            );
        }
        // What pulling at the end would have given, for the record: e itself.
        assert!(want > e && want < e * 1.11, "{want} against {e}");
    }
}

/// The SJKR law with Hertz, at rest: F(x) = K x^{3/2} - c x is most attractive at x* =
/// (2c / 3K)^2, pulling with 4 c^3 / (27 K^2).
#[test]
fn sjkr_pull_off_is_the_closed_forms() {
    let m = Material::paper_glass();
    let s = Sjkr {
        energy_density: 2.0e5,
    };
    let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, 0.5)
        .unwrap()
        .with_cohesion(Cohesion::Sjkr(s))
        .unwrap();
    let r_star = 1.125e-3;
    let (x_star, pull) = s.hertz_pull_off(law.kn(r_star), r_star);
    let force = |x: f64| {
        let mut h = DVec3::ZERO;
        // n = +z from A to B: the force on A along -n is the normal force; -z component.
        -dem::hertz_mindlin(&law, r_star.sqrt(), x, DVec3::Z, DVec3::ZERO, &mut h, 0.0)
            .force
            .z
    };
    assert!(pull > 0.0 && x_star > 0.0);
    assert!(
        rel(force(x_star), -pull) < 1e-9,
        "F(x*) = {} N, pull-off {pull} N",
        force(x_star)
    );
    for f in [0.9, 0.99, 1.01, 1.1] {
        assert!(force(f * x_star) > force(x_star), "not a minimum at {f} x*");
    }
    // The scan over overlaps finds no stronger pull, and none once apart.
    let strongest = (1..4000)
        .map(|k| force(x_star * k as f64 / 1000.0))
        .fold(f64::INFINITY, f64::min);
    assert!(strongest >= -pull * (1.0 + 1e-9), "{strongest} < -{pull}");
    let mut h = DVec3::ZERO;
    let apart = dem::hertz_mindlin(&law, r_star.sqrt(), 0.0, DVec3::Z, DVec3::ZERO, &mut h, 0.0);
    assert_eq!(apart.force, DVec3::ZERO);
}

/// A grain resting on a plate under gravity with SJKR settles where K x^{3/2} - c x = m g
/// (K = 4/3 E* sqrt(R), c = 2 pi k_c R): deeper than Hertz alone, by the closed form.
#[test]
fn sjkr_holds_a_resting_sphere_at_the_predicted_overlap() {
    let r = 2.25e-3;
    for kc in [0.0, 5.0e4, 2.0e5] {
        let mut cfg = paper_config(0.0, 0.5);
        cfg.models.damping = Damping::tsuji(0.3).unwrap();
        if kc > 0.0 {
            cfg.models.cohesion = Cohesion::Sjkr(Sjkr { energy_density: kc });
        }
        let mut w = World::new(cfg).unwrap();
        w.add_wall(
            WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            0.5,
        )
        .unwrap();
        w.add_particle(DVec3::new(0.0, 0.0, r + 1e-5), DVec3::ZERO, r)
            .unwrap();
        let dt = w.dt();
        w.run((0.02 / dt) as u64);
        let m = w.particles().mass[0];
        let law = *w.wall_law(0).unwrap();
        let k = law.kn(r);
        let c = if kc > 0.0 {
            Sjkr { energy_density: kc }.coefficient(r)
        } else {
            0.0
        };
        // Newton on g(x) = K x^{3/2} - c x - m g from Hertz's overlap.
        let mut x = (m * G / k).powf(2.0 / 3.0);
        for _ in 0..50 {
            let g = k * x.powf(1.5) - c * x - m * G;
            let dg = 1.5 * k * x.sqrt() - c;
            x -= g / dg;
        }
        let got = r - w.particles().pos[0].z;
        assert!(
            rel(got, x) < 0.005,
            "k_c = {kc}: overlap {got:.6e} m, closed form {x:.6e} m"
        );
        assert!(w.particles().vel[0].length() < 1e-6);
    }
}
