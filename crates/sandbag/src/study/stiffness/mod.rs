//! The stiffness study (`sandbag study stiffness`): what the grains' Young's modulus changes.
//! The paper gives its glass beads E = 5 GPa (glass: about 63 GPa); DEM users soften the
//! grains because the time step grows as E^(-1/2), and must ask what it costs them.
//!
//! - The paper's quantities (the largest force, P_b, P_a, lambda, the crater's depth and
//!   diameter, the stress wave's arrival at the plate) on each bed against E: their case means
//!   with intervals, the exponent of their dependence (least squares of ln mean on ln E) and
//!   the change from E_max to E_min (63 to 5 GPa), bootstrapped over the bed realisations.
//! - The bare plate's P0 against Hertz's closed form, P0 ~ E*^(2/5).
//! - Clark, Petersen, Kondic & Behringer, PRL 114, 144502 (2015): for M' = t_c v0 / d << 1 the
//!   force front moves at v_f ~ d / t_c, t_c the Hertz collision time of two grains at v0, so
//!   v_f ~ E^(2/5) v0^(1/5) and v_f t_c / d is one constant.
//! - Krizou & Clark, arXiv:1912.10119 (PRL 124, 178002, 2020): the early-stage peak force and
//!   its time depend only on v0, the intruder's D, the grains' density rho and modulus E. By
//!   dimensional analysis F_p = rho D^2 v0^2 f(v0 / c) and t_p = (D / v0) g(v0 / c), c =
//!   sqrt(E / rho): power laws F_p ~ v0^a E^b and t_p ~ v0^a' E^b' must have a + 2b = 2 and
//!   a' + 2b' = -1 whatever their exponents. That is what is judged; the exponents themselves
//!   are set beside Poncelet drag (F ~ v0^2, no E) and a Hertzian shock (F ~ v0^(6/5)
//!   E^(2/5), Gomez, Turner & Vitelli, PRL 108, 058001, 2012), both of which Krizou & Clark
//!   find their data inconsistent with.

use crate::run::drop::Sample;
use crate::setup::scenario::Scenario;
use crate::study::analysis::CaseMetrics;
use crate::study::impact_laws::power_exponents;
use crate::study::stats::{Boot, Reference, Stat, bootstrap, judge_boot_as};
use serde::Serialize;

pub mod early;

/// Runs that end at most this long after the first contact are the early stage's (the
/// study's: 3 ms); longer ones are the paper's impact.
pub const EARLY_MAX_DURATION_S: f64 = 0.01;
/// Relative tolerance of an exponent against its law: the impact laws'.
pub use crate::study::impact_laws::TOL_EXPONENT;
/// Of the bare plate's exponent against Hertz's 2/5 (a closed form; the damping, calibrated
/// at each E to the same restitution, moves it slightly).
pub const TOL_HERTZ: f64 = 0.05;
/// Of the dimensional sums a + 2b against 2 and -1.
pub const TOL_DIMENSIONAL: f64 = 0.1;
/// A collapse holds when every case mean lies within this fraction of the collapsed curve.
pub const COLLAPSE: f64 = 0.1;
const SEED: u64 = 2015;

/// What one run gives the study.
#[derive(Debug, Clone, Serialize)]
pub struct StiffRun {
    pub case: usize,
    pub realisation: usize,
    pub variant: String,
    pub young_pa: f64,
    /// The bed's target thickness (m) and its measured one.
    pub bed_thickness_m: f64,
    pub bed_thickness_measured_m: f64,
    /// An early-stage run (run.duration at most `EARLY_MAX_DURATION_S`): its force peaks and
    /// crater are not the impact's.
    pub early: bool,
    pub impact_speed_m_s: f64,
    pub largest_force_n: f64,
    pub p_b_n: Option<f64>,
    pub p_a_n: Option<f64>,
    /// The stress wave's first crest at the plate (`early::front`): its time after the first
    /// contact (s; the paper's 1.4 ms at 7 cm, Fig. 13).
    pub crest_s: Option<f64>,
    pub crater_depth_m: Option<f64>,
    pub crater_diameter_m: Option<f64>,
    pub reached_plate: bool,
    /// From the first contact to the front's arrival at the plate (`early::arrival`, s) and
    /// the front's mean speed over the bed, thickness / arrival (m/s).
    pub arrival_s: Option<f64>,
    pub front_speed_m_s: Option<f64>,
    /// The early-stage force and its time after the first contact (`early::early_force`).
    pub early_force_n: Option<f64>,
    pub early_time_s: Option<f64>,
    /// Hertz's collision time of two grains of the mean diameter at the impact speed (s),
    /// and Clark et al.'s M' = t_c v0 / d.
    pub collision_time_s: f64,
    pub m_prime: f64,
    pub grain_density: f64,
    pub grain_diameter_m: f64,
    pub projectile_diameter_m: f64,
}

/// t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) for two equal grains of `diameter` (Hertz's
/// closed form; `dem::restitution::hertz_impact` computes the same, and the analysis does
/// not name the engine).
pub fn hertz_collision_time(young: f64, poisson: f64, density: f64, diameter: f64, v: f64) -> f64 {
    let e_star = young / (2.0 * (1.0 - poisson * poisson));
    let r_star = 0.25 * diameter;
    let m_star = 0.5 * density * std::f64::consts::PI / 6.0 * diameter.powi(3);
    2.868 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2)
}

impl StiffRun {
    pub fn new(r: &CaseMetrics, s: &Scenario, samples: &[Sample]) -> Self {
        let v0 = r.impact_speed_m_s;
        let d = 0.5 * (s.particles.diameter_min + s.particles.diameter_max);
        let early = s.run.duration <= EARLY_MAX_DURATION_S;
        let t0 = r.contact_time_s;
        let bed = r.bed_thickness_target_m > 0.0;
        let front = bed
            .then(|| early::front(samples, t0, s.particles.diameter_max))
            .flatten();
        let arrival = front.map(|f| f.arrival_s);
        let horizon = if v0 > 0.0 { d / v0 } else { early::WINDOW_S };
        let force = bed
            .then(|| early::early_force(samples, t0, s.projectile.mass, s.run.gravity, horizon))
            .flatten();
        let t_c = hertz_collision_time(
            s.material.young,
            s.material.poisson,
            s.material.density,
            d,
            v0.max(1e-9),
        );
        let variant = r
            .values
            .iter()
            .find(|(k, _)| k == "variant")
            .map_or(String::new(), |(_, v)| v.trim_matches('"').to_string());
        let impact = !early && bed;
        StiffRun {
            case: r.case,
            realisation: r.realisation,
            variant,
            young_pa: s.material.young,
            bed_thickness_m: r.bed_thickness_target_m,
            bed_thickness_measured_m: r.bed_thickness_m,
            early,
            impact_speed_m_s: v0,
            largest_force_n: r.max_peak_n,
            p_b_n: r.p_b.filter(|_| impact).map(|p| p.force_n),
            p_a_n: r.p_a.filter(|_| impact).map(|p| p.force_n),
            crest_s: front.filter(|_| impact).map(|f| f.crest_s),
            crater_depth_m: (impact && r.crater_depth_m.is_finite()).then_some(r.crater_depth_m),
            crater_diameter_m: (impact && r.crater_diameter_m.is_finite())
                .then_some(r.crater_diameter_m),
            reached_plate: r.reached_plate,
            arrival_s: arrival,
            front_speed_m_s: arrival.filter(|a| *a > 0.0).map(|a| r.bed_thickness_m / a),
            early_force_n: force.map(|f| f.0),
            early_time_s: force.map(|f| f.1),
            collision_time_s: t_c,
            m_prime: t_c * v0 / d,
            grain_density: s.material.density,
            grain_diameter_m: d,
            projectile_diameter_m: s.projectile.diameter,
        }
    }

    /// lambda = 1 - P_max / P0 at this run's stiffness.
    fn lambda(&self, p0: f64) -> Option<f64> {
        (p0 > 0.0).then(|| 1.0 - self.largest_force_n / p0)
    }
}

/// One of the paper's quantities against E on one bed.
#[derive(Debug, Clone, Serialize)]
pub struct Quantity {
    pub name: String,
    pub unit: String,
    /// Display scale (SI value times this).
    pub scale: f64,
    /// Over each E's realisations (None: no run has it).
    pub per_young: Vec<Option<Stat>>,
    /// The exponent of its case means against E (None for lambda, a difference of fractions).
    pub exponent: Option<Boot>,
    /// The change from the stiffest to the softest: Q(E_min) / Q(E_max) - 1 (for lambda the
    /// difference in points, lambda(E_min) - lambda(E_max)).
    pub change: Boot,
}

/// The paper's quantities on one bed thickness.
#[derive(Debug, Clone, Serialize)]
pub struct BedTable {
    pub bed_thickness_m: f64,
    pub youngs_pa: Vec<f64>,
    pub quantities: Vec<Quantity>,
    /// Runs that reached the plate, per E (of how many).
    pub reached_plate: Vec<(usize, usize)>,
}

/// One case's means: a point of the early stage's scalings.
#[derive(Debug, Clone, Serialize)]
pub struct EarlyCase {
    pub case: usize,
    pub variant: String,
    pub n: usize,
    pub young_pa: f64,
    pub impact_speed_m_s: f64,
    pub m_prime: f64,
    pub collision_time_s: f64,
    pub arrival: Option<Stat>,
    pub front_speed: Option<Stat>,
    pub early_force: Option<Stat>,
    pub early_time: Option<Stat>,
    /// v_f t_c / d (Clark et al.: one constant while M' << 1).
    pub front_collapsed: Option<f64>,
    /// F_p / (rho D^2 v0^2), t_p v0 / D and v0 / c (c = sqrt(E / rho)): Krizou & Clark's axes.
    pub force_collapsed: Option<f64>,
    pub time_collapsed: Option<f64>,
    pub speed_ratio: f64,
}

/// A collapse onto one curve: how far the worst case mean lies from it.
#[derive(Debug, Clone, Serialize)]
pub struct Collapse {
    pub what: String,
    /// The largest |point / curve - 1| over the case means, and where.
    pub worst: f64,
    pub worst_at: String,
    pub holds: bool,
}

/// A row against a law (the impact laws' kind of row).
pub use crate::study::impact_laws::LawRow as StiffRow;

/// The study's answer.
#[derive(Debug, Clone, Serialize)]
pub struct Stiffness {
    pub runs: Vec<StiffRun>,
    pub youngs_pa: Vec<f64>,
    /// P0 per E (the bare plate's largest force, N) and its exponent against E.
    pub p0_n: Vec<Option<f64>>,
    pub p0_exponent: Option<Boot>,
    pub beds: Vec<BedTable>,
    /// The early stage on the thickest bed: every case there (the early runs and the
    /// impact's own first milliseconds).
    pub early_bed_m: Option<f64>,
    pub early: Vec<EarlyCase>,
    /// Exponents [against v0, against E] of v_f, F_p and t_p.
    pub front_exponents: [Boot; 2],
    pub force_exponents: [Boot; 2],
    pub time_exponents: [Boot; 2],
    /// a + 2b of F_p and of t_p.
    pub force_dimensional: Boot,
    pub time_dimensional: Boot,
    pub collapses: Vec<Collapse>,
    pub rows: Vec<StiffRow>,
    /// "Softening from 63 to 5 GPa changes ...", one line per bed.
    pub statements: Vec<String>,
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The slope of ln y on ln x over the points with y > 0 (None: fewer than three).
fn log_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<&(f64, f64)> = pts.iter().filter(|p| p.1 > 0.0 && p.0 > 0.0).collect();
    if pts.len() < 3 {
        return None;
    }
    let x: Vec<Vec<f64>> = pts.iter().map(|p| vec![p.0]).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    power_exponents(&x, &y)[0]
}

/// The runs grouped by case, in case order.
fn by_case(runs: &[&StiffRun]) -> Vec<Vec<StiffRun>> {
    let mut cases: Vec<usize> = runs.iter().map(|r| r.case).collect();
    cases.sort_unstable();
    cases.dedup();
    cases
        .iter()
        .map(|c| {
            runs.iter()
                .filter(|r| r.case == *c)
                .map(|r| (*r).clone())
                .collect()
        })
        .collect()
}

/// The distinct values, sorted.
fn distinct(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// A quantity of a run, given P0 at its stiffness.
type Of = fn(&StiffRun, f64) -> Option<f64>;

/// The paper's quantities, in the order of the tables: name, unit, display scale, the value.
fn quantities() -> Vec<(&'static str, &'static str, f64, Of, bool)> {
    vec![
        (
            "largest bottom force",
            "kN",
            1e-3,
            |r, _| Some(r.largest_force_n),
            true,
        ),
        ("P_b (the stress wave)", "kN", 1e-3, |r, _| r.p_b_n, true),
        (
            "P_a (the projectile on the plate)",
            "kN",
            1e-3,
            |r, _| r.p_a_n,
            true,
        ),
        ("lambda = 1 - P/P0", "", 1.0, |r, p0| r.lambda(p0), false),
        ("crater depth", "cm", 1e2, |r, _| r.crater_depth_m, true),
        (
            "crater diameter",
            "cm",
            1e2,
            |r, _| r.crater_diameter_m,
            true,
        ),
        (
            "stress wave's arrival at the plate",
            "ms",
            1e3,
            |r, _| r.arrival_s,
            true,
        ),
        (
            "stress wave's first crest after contact",
            "ms",
            1e3,
            |r, _| r.crest_s,
            true,
        ),
    ]
}

/// P0 at stiffness `e` from the bare runs (None: none at that E).
fn p0_at(bare: &[&StiffRun], e: f64) -> Option<f64> {
    mean(
        &bare
            .iter()
            .filter(|r| r.young_pa == e)
            .map(|r| r.largest_force_n)
            .collect::<Vec<_>>(),
    )
}

/// One bed's table: for each quantity, per E over the realisations, and bootstrapped over
/// them the exponent and the change from the stiffest to the softest.
fn bed_table(impact: &[&StiffRun], bare: &[&StiffRun], h: f64) -> BedTable {
    let runs: Vec<&StiffRun> = impact
        .iter()
        .copied()
        .filter(|r| r.bed_thickness_m == h)
        .collect();
    let groups = by_case(&runs);
    let youngs: Vec<f64> = groups.iter().map(|g| g[0].young_pa).collect();
    let p0s: Vec<f64> = youngs
        .iter()
        .map(|e| p0_at(bare, *e).unwrap_or(f64::NAN))
        .collect();
    let (lo, hi) = extreme_indices(&youngs);
    let mut out = Vec::new();
    for (k, (name, unit, scale, f, power)) in quantities().into_iter().enumerate() {
        let per_young: Vec<Option<Stat>> = groups
            .iter()
            .zip(&p0s)
            .map(|(g, p0)| Stat::of(&g.iter().filter_map(|r| f(r, *p0)).collect::<Vec<_>>()))
            .collect();
        let b = bootstrap(&groups, 2, SEED + k as u64, |gs| {
            let m: Vec<Option<f64>> = gs
                .iter()
                .zip(&p0s)
                .map(|(g, p0)| mean(&g.iter().filter_map(|r| f(r, *p0)).collect::<Vec<_>>()))
                .collect();
            let pts: Vec<(f64, f64)> = youngs
                .iter()
                .zip(&m)
                .filter_map(|(e, m)| m.map(|m| (*e, m)))
                .collect();
            let change = match (m.get(lo).copied().flatten(), m.get(hi).copied().flatten()) {
                (Some(a), Some(b)) if power && b != 0.0 => Some(a / b - 1.0),
                (Some(a), Some(b)) if !power => Some(a - b),
                _ => None,
            };
            vec![if power { log_slope(&pts) } else { None }, change]
        });
        out.push(Quantity {
            name: name.into(),
            unit: unit.into(),
            scale,
            per_young,
            exponent: power.then_some(b[0]),
            change: b[1],
        });
    }
    BedTable {
        bed_thickness_m: h,
        youngs_pa: youngs,
        quantities: out,
        reached_plate: groups
            .iter()
            .map(|g| (g.iter().filter(|r| r.reached_plate).count(), g.len()))
            .collect(),
    }
}

/// The indices of the smallest and the largest value.
fn extreme_indices(v: &[f64]) -> (usize, usize) {
    let lo = (0..v.len())
        .min_by(|a, b| v[*a].total_cmp(&v[*b]))
        .unwrap_or(0);
    let hi = (0..v.len())
        .max_by(|a, b| v[*a].total_cmp(&v[*b]))
        .unwrap_or(0);
    (lo, hi)
}

/// One case's early-stage means.
fn early_case(g: &[StiffRun]) -> EarlyCase {
    let r0 = &g[0];
    let pick = |f: fn(&StiffRun) -> Option<f64>| {
        let v: Vec<f64> = g.iter().filter_map(f).collect();
        (v.len() == g.len()).then(|| Stat::of(&v)).flatten()
    };
    let v0 = mean(&g.iter().map(|r| r.impact_speed_m_s).collect::<Vec<_>>()).unwrap_or(0.0);
    let t_c = mean(&g.iter().map(|r| r.collision_time_s).collect::<Vec<_>>()).unwrap_or(0.0);
    let front_speed = pick(|r| r.front_speed_m_s);
    let early_force = pick(|r| r.early_force_n);
    let early_time = pick(|r| r.early_time_s);
    let (rho, d, big_d) = (
        r0.grain_density,
        r0.grain_diameter_m,
        r0.projectile_diameter_m,
    );
    EarlyCase {
        case: r0.case,
        variant: r0.variant.clone(),
        n: g.len(),
        young_pa: r0.young_pa,
        impact_speed_m_s: v0,
        m_prime: t_c * v0 / d,
        collision_time_s: t_c,
        arrival: pick(|r| r.arrival_s),
        front_collapsed: front_speed.map(|s| s.mean * t_c / d),
        force_collapsed: early_force.map(|s| s.mean / (rho * big_d * big_d * v0 * v0)),
        time_collapsed: early_time.map(|s| s.mean * v0 / big_d),
        speed_ratio: v0 / (r0.young_pa / rho).sqrt(),
        front_speed,
        early_force,
        early_time,
    }
}

/// Exponents [v0, E] of `f`'s case means, and a + 2b (the dimensional sum).
fn speed_young_exponents(
    gs: &[Vec<StiffRun>],
    f: fn(&StiffRun) -> Option<f64>,
) -> [Option<f64>; 3] {
    let pts: Vec<(f64, f64, f64)> = gs
        .iter()
        .filter_map(|g| {
            let v: Vec<f64> = g.iter().filter_map(f).collect();
            let m = mean(&v)?;
            let v0 = mean(&g.iter().map(|r| r.impact_speed_m_s).collect::<Vec<_>>())?;
            (m > 0.0 && v0 > 0.0).then_some((v0, g[0].young_pa, m))
        })
        .collect();
    if pts.len() < 4 {
        return [None; 3];
    }
    let x: Vec<Vec<f64>> = pts.iter().map(|p| vec![p.0, p.1]).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let e = power_exponents(&x, &y);
    let sum = match (e[0], e[1]) {
        (Some(a), Some(b)) => Some(a + 2.0 * b),
        _ => None,
    };
    [e[0], e[1], sum]
}

/// How well the case means collapse: `points` (label, x, y) against the power law fitted
/// through them in log-log (`flat`: against their mean, a constant).
fn collapse(what: &str, points: &[(String, f64, f64)], flat: bool) -> Option<Collapse> {
    let pts: Vec<&(String, f64, f64)> = points.iter().filter(|p| p.2 > 0.0 && p.1 > 0.0).collect();
    if pts.len() < 3 {
        return None;
    }
    let curve: Box<dyn Fn(f64) -> f64> = if flat {
        let m = pts.iter().map(|p| p.2.ln()).sum::<f64>() / pts.len() as f64;
        Box::new(move |_| m.exp())
    } else {
        let x: Vec<Vec<f64>> = pts.iter().map(|p| vec![p.1.ln()]).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.2.ln()).collect();
        let c = crate::study::impact_laws::least_squares(&x, &y)?;
        Box::new(move |x: f64| (c[0] + c[1] * x.ln()).exp())
    };
    let (worst, at) = pts
        .iter()
        .map(|p| ((p.2 / curve(p.1) - 1.0).abs(), p.0.clone()))
        .max_by(|a, b| a.0.total_cmp(&b.0))?;
    Some(Collapse {
        what: what.into(),
        worst,
        worst_at: at,
        holds: worst <= COLLAPSE,
    })
}

fn row(what: &str, reference: &str, law: f64, b: &Boot, tol: f64) -> StiffRow {
    let (verdict, why) = judge_boot_as(b, Reference::Mean, law, tol, "no fit");
    StiffRow {
        what: what.into(),
        reference: reference.into(),
        law: format!("{law:.3}"),
        ours: b.text(1.0, 3),
        verdict,
        why,
    }
}

/// "Softening from 63 to 5 GPa changes, on the 8 cm bed, the largest force by ..."
fn statement(t: &BedTable) -> Option<String> {
    let (lo, hi) = extreme_indices(&t.youngs_pa);
    if lo == hi {
        return None;
    }
    let parts: Vec<String> = t
        .quantities
        .iter()
        .filter_map(|q| {
            let e = q.change.estimate?;
            if q.change.resamples > 0 && q.change.defined < 0.975 {
                return Some(format!(
                    "{} by {} (not measured in every bed: defined in {:.0} % of the resamples)",
                    q.name,
                    if q.exponent.is_some() {
                        format!("{:+.0} %", 100.0 * e)
                    } else {
                        format!("{e:+.3}")
                    },
                    100.0 * q.change.defined
                ));
            }
            let iv = q.change.ci.map_or(String::new(), |(a, b)| {
                if q.exponent.is_some() {
                    format!(" [{:+.0}, {:+.0}]", 100.0 * a, 100.0 * b)
                } else {
                    format!(" [{a:+.3}, {b:+.3}]")
                }
            });
            Some(if q.exponent.is_some() {
                format!("{} by {:+.0} %{iv}", q.name, 100.0 * e)
            } else {
                format!("{} by {e:+.3}{iv}", q.name)
            })
        })
        .collect();
    Some(format!(
        "On the {:.0} cm bed, softening from {:.0} to {:.0} GPa changes {}.",
        1e2 * t.bed_thickness_m,
        1e-9 * t.youngs_pa[hi],
        1e-9 * t.youngs_pa[lo],
        parts.join(", ")
    ))
}

pub fn analyse(
    rows: &[CaseMetrics],
    scenarios: &[Scenario],
    histories: &[Vec<Sample>],
) -> Option<Stiffness> {
    let runs: Vec<StiffRun> = rows
        .iter()
        .zip(scenarios)
        .zip(histories)
        .filter(|((r, _), _)| !r.diverged)
        .map(|((r, s), h)| StiffRun::new(r, s, h))
        .collect();
    analyse_runs(runs)
}

/// The study's answer from its runs' own figures.
pub fn analyse_runs(runs: Vec<StiffRun>) -> Option<Stiffness> {
    if runs.is_empty() {
        return None;
    }
    let youngs = distinct(runs.iter().map(|r| r.young_pa));
    let bare: Vec<&StiffRun> = runs.iter().filter(|r| r.bed_thickness_m == 0.0).collect();
    let impact: Vec<&StiffRun> = runs
        .iter()
        .filter(|r| r.bed_thickness_m > 0.0 && !r.early)
        .collect();
    let p0_n: Vec<Option<f64>> = youngs.iter().map(|e| p0_at(&bare, *e)).collect();
    let bare_groups = by_case(&bare);
    let p0_exponent = (bare_groups.len() >= 3).then(|| {
        bootstrap(&bare_groups, 1, SEED, |gs| {
            let pts: Vec<(f64, f64)> = gs
                .iter()
                .filter_map(|g| {
                    mean(&g.iter().map(|r| r.largest_force_n).collect::<Vec<_>>())
                        .map(|m| (g[0].young_pa, m))
                })
                .collect();
            vec![log_slope(&pts)]
        })[0]
    });
    let thick = distinct(impact.iter().map(|r| r.bed_thickness_m));
    let beds: Vec<BedTable> = thick
        .iter()
        .map(|h| bed_table(&impact, &bare, *h))
        .collect();
    // The early stage on the thickest bed: its early runs and the impact's first ms.
    let early_bed = runs
        .iter()
        .filter(|r| r.early)
        .map(|r| r.bed_thickness_m)
        .fold(None, |a: Option<f64>, h| Some(a.map_or(h, |a| a.max(h))));
    let early_runs: Vec<&StiffRun> = runs
        .iter()
        .filter(|r| Some(r.bed_thickness_m) == early_bed)
        .collect();
    let eg = by_case(&early_runs);
    let early: Vec<EarlyCase> = eg.iter().map(|g| early_case(g)).collect();
    let b = bootstrap(&eg, 9, SEED + 100, |gs| {
        let f = speed_young_exponents(gs, |r| r.front_speed_m_s);
        let p = speed_young_exponents(gs, |r| r.early_force_n);
        let t = speed_young_exponents(gs, |r| r.early_time_s);
        vec![f[0], f[1], f[2], p[0], p[1], p[2], t[0], t[1], t[2]]
    });
    let label = |c: &EarlyCase| {
        format!(
            "E = {:.1} GPa, v0 = {:.2} m/s",
            1e-9 * c.young_pa,
            c.impact_speed_m_s
        )
    };
    let pts =
        |f: fn(&EarlyCase) -> Option<f64>, x: fn(&EarlyCase) -> f64| -> Vec<(String, f64, f64)> {
            early
                .iter()
                .filter_map(|c| f(c).map(|y| (label(c), x(c), y)))
                .collect()
        };
    let collapses: Vec<Collapse> = [
        collapse(
            "Clark et al.: v_f t_c / d one constant",
            &pts(|c| c.front_collapsed, |c| c.m_prime),
            true,
        ),
        collapse(
            "Krizou & Clark: F_p / (rho D^2 v0^2) one power of v0 / c",
            &pts(|c| c.force_collapsed, |c| c.speed_ratio),
            false,
        ),
        collapse(
            "Krizou & Clark: t_p v0 / D one power of v0 / c",
            &pts(|c| c.time_collapsed, |c| c.speed_ratio),
            false,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    let mut rows = Vec::new();
    if let Some(b) = &p0_exponent {
        rows.push(row(
            "bare plate P0 against E",
            "Hertz's closed form, P0 ~ E*^(2/5)",
            0.4,
            b,
            TOL_HERTZ,
        ));
    }
    let front = "Clark et al. 2015: v_f ~ d / t_c, t_c ~ E^(-2/5) v0^(-1/5)";
    rows.push(row(
        "front speed against E",
        front,
        0.4,
        &b[1],
        TOL_EXPONENT,
    ));
    rows.push(row(
        "front speed against v0",
        front,
        0.2,
        &b[0],
        TOL_EXPONENT,
    ));
    rows.push(row(
        "early force F_p: a + 2b (F_p ~ v0^a E^b)",
        "Krizou & Clark 2020: F_p = rho D^2 v0^2 f(v0/c)",
        2.0,
        &b[5],
        TOL_DIMENSIONAL,
    ));
    rows.push(row(
        "early force's time t_p: a + 2b",
        "Krizou & Clark 2020: t_p = (D/v0) g(v0/c)",
        -1.0,
        &b[8],
        TOL_DIMENSIONAL,
    ));
    rows.push(row(
        "early force against v0",
        "Poncelet drag, F ~ v0^2",
        2.0,
        &b[3],
        TOL_EXPONENT,
    ));
    rows.push(row(
        "early force against v0",
        "a Hertzian shock, F ~ v0^(6/5) E^(2/5)",
        1.2,
        &b[3],
        TOL_EXPONENT,
    ));
    rows.push(row(
        "early force against E",
        "a Hertzian shock, F ~ v0^(6/5) E^(2/5)",
        0.4,
        &b[4],
        TOL_EXPONENT,
    ));
    let statements = beds.iter().filter_map(statement).collect();
    Some(Stiffness {
        runs,
        youngs_pa: youngs,
        p0_n,
        p0_exponent,
        beds,
        early_bed_m: early_bed,
        early,
        front_exponents: [b[0], b[1]],
        force_exponents: [b[3], b[4]],
        time_exponents: [b[6], b[7]],
        force_dimensional: b[5],
        time_dimensional: b[8],
        collapses,
        rows,
        statements,
    })
}

/// `stiffness.csv`: one row per case.
pub fn cases_csv(x: &Stiffness) -> String {
    let mut out = String::from(
        "case,variant,n,young_Pa,bed_thickness_m,early,impact_speed_m_s,m_prime,largest_force_N,P_b_N,P_a_N,crest_s,crater_depth_m,crater_diameter_m,arrival_s,front_speed_m_s,early_force_N,early_time_s\n",
    );
    let runs: Vec<&StiffRun> = x.runs.iter().collect();
    for g in by_case(&runs) {
        let r = &g[0];
        let m = |f: fn(&StiffRun) -> Option<f64>| {
            mean(&g.iter().filter_map(f).collect::<Vec<_>>()).unwrap_or(f64::NAN)
        };
        out += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.case,
            r.variant,
            g.len(),
            r.young_pa,
            r.bed_thickness_m,
            r.early,
            m(|r| Some(r.impact_speed_m_s)),
            m(|r| Some(r.m_prime)),
            m(|r| Some(r.largest_force_n)),
            m(|r| r.p_b_n),
            m(|r| r.p_a_n),
            m(|r| r.crest_s),
            m(|r| r.crater_depth_m),
            m(|r| r.crater_diameter_m),
            m(|r| r.arrival_s),
            m(|r| r.front_speed_m_s),
            m(|r| r.early_force_n),
            m(|r| r.early_time_s),
        );
    }
    out
}

/// What `sandbag study stiffness` prints.
pub fn text(x: &Stiffness) -> String {
    let mut s = String::new();
    for t in &x.beds {
        s += &format!("{:.0} cm bed:\n", 1e2 * t.bed_thickness_m);
        for q in &t.quantities {
            let per: Vec<String> = q
                .per_young
                .iter()
                .map(|st| st.map_or("-".into(), |st| st.scaled(q.scale).text(2)))
                .collect();
            let exp = q
                .exponent
                .map_or(String::new(), |b| format!(", exponent {}", b.text(1.0, 3)));
            let unit = if q.unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", q.unit)
            };
            s += &format!("  {}{unit}: {}{exp}\n", q.name, per.join(" | "));
        }
    }
    for r in &x.rows {
        s += &format!(
            "{} [{}]: law {}, ours {} -> {} ({})\n",
            r.what,
            r.reference,
            r.law,
            r.ours,
            r.verdict.word(),
            r.why
        );
    }
    for c in &x.collapses {
        s += &format!(
            "{}: within {:.0} % ({}; worst at {})\n",
            c.what,
            100.0 * c.worst,
            if c.holds { "holds" } else { "fails" },
            c.worst_at
        );
    }
    for st in &x.statements {
        s += st;
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests;
