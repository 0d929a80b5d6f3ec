//! Every model of the registry and every normal x damping combination it allows, without a
//! line per model: each damping set as its `Setting` says and calibrated where it is
//! calibrated, a two-grain collision against the target restitution and against the model's
//! closed form where it has one; each normal model's force against its energy (F = -dE/dx);
//! each declared parameter's check refusing a value outside its range by its name. A model
//! added to the list (`contact/models/mod.rs`) is tested here as it is.
mod common;
use common::*;
use dem::contact::{Hooke, Set, Setting};
use dem::restitution::{calibrate_damping, collide_pair, pair_effective, restitution_closed_form};
use dem::{ContactLaw, Damping, Material, Normal, ShearForm};

const D: f64 = 4.5e-3;

/// Every normal model: built from its declared parameters' defaults, else (Hooke, which
/// sandbag builds from its own key) the spring LIGGGHTS gives the mean glass pair at 5 m/s.
fn normals() -> Vec<Normal> {
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, D);
    Normal::KEYS
        .iter()
        .map(|key| {
            let defaults: Vec<f64> = Normal::params(key)
                .unwrap()
                .iter()
                .map(|p| p.default)
                .collect();
            Normal::from_params(key, &defaults).map_or_else(
                || {
                    assert_eq!(*key, "hooke", "{key} cannot be built from its parameters");
                    Normal::Hooke(Hooke::matching_hertz(
                        dem::material::e_star(&m, &m),
                        r_star,
                        m_star,
                        5.0,
                    ))
                },
                |r| r.unwrap(),
            )
        })
        .collect()
}

/// A time step that resolves the collision of `normal`: eq. (6)'s for Hertz, a 400th of the
/// linear contact's half period for a spring.
fn dt_for(normal: &Normal) -> f64 {
    let (_, m_star) = pair_effective(&Material::paper_glass(), D);
    match normal.linear_stiffness() {
        Some(k) => std::f64::consts::PI * (m_star / k).sqrt() / 400.0,
        None => paper_config(0.0, 0.5).dt,
    }
}

#[test]
fn every_combination_calibrates_and_rebounds_as_its_closed_form() {
    let m = Material::paper_glass();
    let (r_star, m_star) = pair_effective(&m, D);
    let (e, v) = (0.8, 1.0);
    let mut tried = 0;
    for normal in normals() {
        for key in Damping::KEYS {
            let defaults: Vec<f64> = Damping::params(key)
                .unwrap()
                .iter()
                .map(|p| p.default)
                .collect();
            let mut cfg = paper_config(0.0, 0.5);
            cfg.models.normal = normal;
            cfg.dt = dt_for(&normal);
            if Damping::key_fits(key, &normal) == Some(false) {
                // Refused as a law, naming both models.
                let d = Damping::build(key, Set::Restitution(e)).unwrap();
                let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, d, 0.5)
                    .unwrap()
                    .with_normal(normal)
                    .unwrap();
                let err = law.check().unwrap_err().to_string();
                assert!(err.contains(key) && err.contains(normal.key()), "{err}");
                continue;
            }
            let setting = Damping::setting(key, &defaults).unwrap();
            let mut coefficient = None;
            let damping = match setting {
                Setting::Calibrated => {
                    cfg.models.damping = Damping::build(key, Set::Coefficient(0.0)).unwrap();
                    let a = calibrate_damping(&cfg, D, v, e).unwrap();
                    coefficient = Some(a);
                    Damping::build(key, Set::Coefficient(a)).unwrap()
                }
                Setting::Restitution => Damping::build(key, Set::Restitution(e)).unwrap(),
                Setting::Given => Damping::build(key, Set::Params(&defaults)).unwrap(),
            };
            assert_eq!(damping.key(), *key);
            cfg.models.damping = damping;
            let c = collide_pair(&cfg, 0.5 * D, 0.5 * D, v).unwrap();
            let what = format!("{} + {key} ({setting:?})", normal.key());
            assert!(
                c.restitution > 0.0 && c.restitution < 1.0,
                "{what}: e = {}",
                c.restitution
            );
            if coefficient == Some(0.0) {
                // Nothing to add: the force alone rebounds at or below the target (an
                // elastic-plastic one's own restitution, discretised).
                let own = normal.undamped_restitution().unwrap_or(1.0);
                assert!(
                    c.restitution <= e && own <= e + 0.005,
                    "{what}: e = {}, undamped {own}",
                    c.restitution
                );
            } else if setting == Setting::Calibrated {
                assert!(
                    rel(c.restitution, e) < 1e-6,
                    "{what}: e = {}",
                    c.restitution
                );
            }
            let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, damping, 0.5)
                .unwrap()
                .with_normal(normal)
                .unwrap();
            if let Some(closed) = restitution_closed_form(&law, r_star, m_star, v) {
                // The Padé form of the paper's damping is good to about 1 % at this beta; the
                // linear oscillator's is exact, but for the time step.
                let tol = if normal.is_hertzian() { 0.015 } else { 0.005 };
                assert!(
                    rel(c.restitution, closed) < tol,
                    "{what}: the collision's e = {}, the closed form's {closed}",
                    c.restitution
                );
            }
            tried += 1;
        }
    }
    assert!(tried >= Normal::KEYS.len() * 2, "{tried} combinations");
}

/// The viscous dashpot on a linear spring at several speeds: the same restitution, the
/// clamped oscillator's; on Hertz's spring a restitution that rises with the speed.
#[test]
fn the_viscous_damping_is_the_linear_dashpot() {
    let normals = normals();
    let hooke = *normals.iter().find(|n| n.key() == "hooke").unwrap();
    let hertz = *normals.iter().find(|n| n.key() == "hertz").unwrap();
    let (_, m_star) = pair_effective(&Material::paper_glass(), D);
    let k = hooke.linear_stiffness().unwrap();
    // Damping ratio 0.1.
    let eta = 0.2 * (k * m_star).sqrt();
    let d = Damping::build("viscous", Set::Params(&[eta])).unwrap();
    let mut cfg = paper_config(0.0, 0.5);
    cfg.models.normal = hooke;
    cfg.dt = dt_for(&hooke);
    cfg.models.damping = d;
    let law = ContactLaw::between(
        &Material::paper_glass(),
        &Material::paper_glass(),
        ShearForm::Mindlin,
        d,
        0.5,
    )
    .unwrap()
    .with_normal(hooke)
    .unwrap();
    let (r_star, _) = pair_effective(&Material::paper_glass(), D);
    let want = restitution_closed_form(&law, r_star, m_star, 1.0).unwrap();
    for v in [0.2, 1.0, 5.0] {
        let c = collide_pair(&cfg, 0.5 * D, 0.5 * D, v).unwrap();
        assert!(
            rel(c.restitution, want) < 0.003,
            "v = {v}: {} against {want}",
            c.restitution
        );
    }
    cfg.models.normal = hertz;
    cfg.dt = dt_for(&hertz);
    let e: Vec<f64> = [0.5, 5.0]
        .iter()
        .map(|&v| collide_pair(&cfg, 0.5 * D, 0.5 * D, v).unwrap().restitution)
        .collect();
    assert!(
        e[1] > e[0],
        "Hertz + viscous: e {e:?} should rise with the speed"
    );
    let zero = Damping::build("viscous", Set::Params(&[-1.0]))
        .unwrap_err()
        .to_string();
    assert!(
        zero.contains("viscous_damping") && zero.contains("-1"),
        "{zero}"
    );
}

/// Each normal model with a closed-form rebound undamped (an elastic force's 1, Walton &
/// Braun's sqrt(k1/k2)) gives it in a two-grain collision with no damping, at every speed.
#[test]
fn every_normal_model_rebounds_undamped_as_its_closed_form() {
    let mut tried = 0;
    for normal in normals() {
        let Some(want) = normal.undamped_restitution() else {
            continue;
        };
        let mut cfg = paper_config(0.0, 0.5);
        cfg.models.normal = normal;
        cfg.models.damping = Damping::from(0.0);
        // The collision resolved finely: its discretisation is not what is tested.
        cfg.dt = dt_for(&normal) / 10.0;
        for v in [0.2, 1.0, 5.0] {
            let c = collide_pair(&cfg, 0.5 * D, 0.5 * D, v).unwrap();
            assert!(
                rel(c.restitution, want) < 2e-3,
                "{} at {v} m/s: e = {}, the closed form's {want}",
                normal.key(),
                c.restitution
            );
        }
        tried += 1;
    }
    assert!(tried >= 2, "{tried} normal models");
}

/// Each normal model's force is minus the derivative of its energy (central differences).
#[test]
fn every_normal_force_is_its_energys_derivative() {
    let m = Material::paper_glass();
    let (r_star, _) = pair_effective(&m, D);
    for normal in normals() {
        let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, 0.5)
            .unwrap()
            .with_normal(normal)
            .unwrap();
        for delta in [1e-7, 1e-6, 1e-5] {
            let h = delta * 1e-4;
            // The models' slot as an elastic-plastic spring reads it: unloading from twice
            // the overlap, the branch on which its force is an energy's derivative (the
            // loading branch dissipates). A model without history ignores it.
            let slot = dem::DVec3::new(2.0 * delta, 0.0, 0.0);
            let energy = |x: f64| {
                law.stored(r_star.sqrt(), x, Default::default(), slot)
                    .normal
            };
            let de = (energy(delta + h) - energy(delta - h)) / (2.0 * h);
            let t = dem::contact::Touch {
                delta,
                n: dem::contact::lanes::V3::from(dem::DVec3::Z),
                sqrt_r_star: r_star.sqrt(),
                v_rel: dem::contact::lanes::V3::zero(),
                w_rel: dem::contact::lanes::V3::zero(),
                m_star: 1.0,
            };
            let mut s = dem::contact::Springs {
                tangential: dem::contact::lanes::V3::zero(),
                model: slot.into(),
            };
            let f = law.evaluate(&t, &mut s, 0.0).normal;
            assert!(
                rel(f, de) < 1e-6,
                "{}: at x = {delta:e}, F = {f:e} N, dE/dx = {de:e} N",
                normal.key()
            );
        }
    }
}

/// Every declared parameter refuses a value below its range, naming itself.
#[test]
fn every_declared_parameter_is_checked_by_name() {
    let mut n = 0;
    let kinds: [(
        &str,
        &[&str],
        fn(&str) -> Option<&'static [dem::contact::Param]>,
    ); 4] = [
        ("normal", Normal::KEYS, Normal::params),
        ("damping", Damping::KEYS, Damping::params),
        ("rolling", dem::Rolling::KEYS, dem::Rolling::params),
        ("cohesion", dem::Cohesion::KEYS, dem::Cohesion::params),
    ];
    for (kind, keys, params) in kinds {
        for key in keys {
            for p in params(key).unwrap() {
                assert!(
                    p.check(p.default).is_ok(),
                    "{kind} {key}: {} default",
                    p.name
                );
                let low = p.min - 1.0 - p.min.abs();
                let e = p.check(low).unwrap_err().to_string();
                assert!(e.contains(p.name), "{kind} {key}: {e}");
                assert!(p.check(f64::NAN).is_err());
                n += 1;
            }
        }
    }
    assert!(n >= 3, "{n} parameters declared");
}
