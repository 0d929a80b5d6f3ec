use super::*;
use crate::study::stats::Verdict;

const YOUNGS: [f64; 5] = [5.0e9, 9.42e9, 1.775e10, 3.344e10, 6.3e10];
const SPEEDS: [f64; 5] = [1.0, 2.0, 4.0, 5.56, 6.0];
const RHO: f64 = 2500.0;
const D_GRAIN: f64 = 0.0045;
const D_PROJ: f64 = 0.05;

/// A realisation's scatter: -2 %, 0, +2 % (a bed's draw, the same for every quantity).
fn noise(k: usize) -> f64 {
    1.0 + 0.02 * (k as f64 - 1.0)
}

fn run(case: usize, k: usize, e: f64, h: f64, v0: f64, early: bool) -> StiffRun {
    let t_c = hertz_collision_time(e, 0.22, RHO, D_GRAIN, v0);
    let c = (e / RHO).sqrt();
    let n = noise(k);
    let x = e / 5e9;
    // Known laws: the bare plate's P0 ~ E^0.4; on a bed P_max ~ E^0.3, P_b ~ E^0.15, P_a
    // ~ E^0.5, the crater depth ~ E^-0.05; the front at 2 d / t_c (Clark's), the early force
    // and its time as Krizou & Clark's form with F ~ (v0/c)^(-2/3), t ~ (v0/c)^(2/3).
    let bare = h == 0.0;
    let arrival = (!bare).then(|| h / (2.0 * D_GRAIN / t_c * n));
    StiffRun {
        case,
        realisation: k,
        variant: String::new(),
        young_pa: e,
        bed_thickness_m: h,
        bed_thickness_measured_m: h,
        early,
        impact_speed_m_s: v0,
        largest_force_n: if bare {
            13_000.0 * x.powf(0.4) * n
        } else {
            2000.0 * x.powf(0.3) * n
        },
        p_b_n: (!bare && !early).then(|| 700.0 * x.powf(0.15) * n),
        p_a_n: (!bare && !early).then(|| 3000.0 * x.powf(0.5) * n),
        crest_s: (!bare && !early).then(|| 1.4e-3 * x.powf(-0.2) * n),
        crater_depth_m: (!bare && !early).then(|| 0.07 * x.powf(-0.05) * n),
        crater_diameter_m: (!bare && !early).then(|| 0.09 * n),
        reached_plate: false,
        arrival_s: arrival,
        front_speed_m_s: arrival.map(|a| h / a),
        early_force_n: (!bare)
            .then(|| 0.5 * RHO * D_PROJ * D_PROJ * v0 * v0 * (v0 / c).powf(-2.0 / 3.0) * n),
        early_time_s: (!bare).then(|| 2.0 * D_PROJ / v0 * (v0 / c).powf(2.0 / 3.0) * n),
        collision_time_s: t_c,
        m_prime: t_c * v0 / D_GRAIN,
        grain_density: RHO,
        grain_diameter_m: D_GRAIN,
        projectile_diameter_m: D_PROJ,
    }
}

fn synthetic() -> Vec<StiffRun> {
    let mut runs = Vec::new();
    let mut case = 0;
    let mut add = |h: f64, v0: f64, early: bool, runs: &mut Vec<StiffRun>| {
        for e in YOUNGS {
            for k in 0..3 {
                runs.push(run(case, k, e, h, v0, early));
            }
            case += 1;
        }
    };
    add(0.0, 5.56, false, &mut runs);
    add(0.02, 5.56, false, &mut runs);
    add(0.08, 5.56, false, &mut runs);
    for v in SPEEDS.iter().filter(|v| **v != 5.56) {
        add(0.08, *v, true, &mut runs);
    }
    runs
}

fn holds(b: &Boot, truth: f64, near: f64) {
    let e = b.estimate.expect("estimate");
    let (lo, hi) = b.ci.expect("interval");
    assert!((e - truth).abs() < near, "{e} against {truth}");
    assert!(lo <= truth && truth <= hi, "[{lo}, {hi}] against {truth}");
}

/// The analysis gives back the power laws the synthetic runs follow: each quantity's
/// exponent against E and its change from 63 to 5 GPa, the early force's exponents and
/// their dimensional sums, the front's Clark exponents, and verdicts that agree.
#[test]
fn synthetic_power_laws_come_back() {
    let x = analyse_runs(synthetic()).expect("analysed");
    assert_eq!(x.youngs_pa, YOUNGS.to_vec());
    holds(x.p0_exponent.as_ref().unwrap(), 0.4, 1e-9);
    assert_eq!(x.beds.len(), 2);
    let bed8 = x.beds.iter().find(|b| b.bed_thickness_m == 0.08).unwrap();
    let q = |name: &str| {
        bed8.quantities
            .iter()
            .find(|q| q.name.starts_with(name))
            .unwrap()
    };
    for (name, a) in [
        ("largest", 0.3),
        ("P_b", 0.15),
        ("P_a", 0.5),
        ("crater depth", -0.05),
        ("crater diameter", 0.0),
        ("stress wave's first crest", -0.2),
    ] {
        let quantity = q(name);
        holds(quantity.exponent.as_ref().unwrap(), a, 1e-9);
        holds(&quantity.change, (5.0f64 / 63.0).powf(a) - 1.0, 1e-9);
    }
    // The arrival scales as t_c: E^(-2/5).
    holds(
        q("stress wave's arrival").exponent.as_ref().unwrap(),
        -0.4,
        1e-9,
    );
    // lambda = 1 - P/P0, with P ~ E^0.3 and P0 ~ E^0.4: it rises with E.
    let lam = q("lambda");
    assert!(lam.exponent.is_none());
    let l = |e: f64| 1.0 - 2000.0 * (e / 5e9).powf(0.3) / (13_000.0 * (e / 5e9).powf(0.4));
    holds(&lam.change, l(5e9) - l(6.3e10), 1e-9);
    holds(&x.front_exponents[0], 0.2, 1e-6);
    holds(&x.front_exponents[1], 0.4, 1e-6);
    holds(&x.force_exponents[0], 4.0 / 3.0, 1e-6);
    holds(&x.force_exponents[1], 1.0 / 3.0, 1e-6);
    holds(&x.force_dimensional, 2.0, 1e-6);
    holds(&x.time_exponents[0], -1.0 / 3.0, 1e-6);
    holds(&x.time_dimensional, -1.0, 1e-6);
    let verdict = |what: &str, reference: &str| {
        x.rows
            .iter()
            .find(|r| r.what.starts_with(what) && r.reference.contains(reference))
            .unwrap()
            .verdict
    };
    assert_eq!(verdict("bare plate", "Hertz"), Verdict::Agrees);
    assert_eq!(verdict("front speed against E", "Clark"), Verdict::Agrees);
    assert_eq!(verdict("early force F_p", "Krizou"), Verdict::Agrees);
    assert_eq!(verdict("early force's time", "Krizou"), Verdict::Agrees);
    assert_eq!(
        verdict("early force against v0", "Poncelet"),
        Verdict::Differs
    );
    // The case means collapse exactly (the noise is a bed's, the same at every point).
    assert_eq!(x.collapses.len(), 3);
    assert!(
        x.collapses.iter().all(|c| c.holds && c.worst < 1e-9),
        "{:?}",
        x.collapses
    );
    assert_eq!(x.statements.len(), 2);
    assert!(
        x.statements[1].starts_with("On the 8 cm bed, softening from 63 to 5 GPa changes"),
        "{}",
        x.statements[1]
    );
    assert!(cases_csv(&x).lines().count() == 1 + 3 * 5 + 4 * 5);
}

/// A collapse that fails is named where: one E's early force 30 % off the curve.
#[test]
fn a_failed_collapse_names_its_worst_case() {
    let mut runs = synthetic();
    for r in runs.iter_mut().filter(|r| r.young_pa == 6.3e10 && r.early) {
        r.early_force_n = r.early_force_n.map(|f| 1.3 * f);
    }
    let x = analyse_runs(runs).unwrap();
    let c = x.collapses.iter().find(|c| c.what.contains("F_p")).unwrap();
    assert!(!c.holds, "{c:?}");
    assert!(c.worst_at.contains("E = 63.0 GPa"), "{}", c.worst_at);
}
