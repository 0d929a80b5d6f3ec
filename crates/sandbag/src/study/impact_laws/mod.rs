//! The impact-laws study (`sandbag study impact-laws`): each drop's penetration depth,
//! stopping time and stopping force, against the published laws of granular impact, with the
//! material's own angle of repose (`run::heap`) as the one input.
//!
//! - Uehara, Ambroso, Ojha & Durian, PRL 90, 194301 (2003); Ambroso et al., PRE 71, 051305
//!   (2005): d = (0.14 / mu) (rho_p / rho_g)^(1/2) D^(2/3) H^(1/3), H = h + d the total drop
//!   distance, rho_g the bed's bulk density, mu = tan(theta_r).
//! - Katsuragi & Durian, Nature Phys. 3, 420 (2007): the stopping force
//!   m dv/dt = m g - m v^2 / d1 - k z (v downward, z the depth), fitted here to the
//!   projectile's own deceleration; Katsuragi & Durian, PRE 87, 052208 (2013): the inertial
//!   term scales as in a fluid, m / d1 ~ rho_g A, so d1 ~ (rho_p / rho_g) D, and k as the
//!   square root of the projectile's density.
//! - Ambroso et al., PRE 72, 041305 (2005): the stopping time is about 3 d / v0.
//! - Uehara et al. 2003, Walsh et al., PRL 91, 104301 (2003): the crater's diameter rim to
//!   rim grows as (rho_p D^3 H)^(1/4) (the impact energy's fourth root).

use crate::run::drop::Sample;
use crate::run::heap::Repose;
use crate::setup::scenario::Scenario;
use crate::study::analysis::CaseMetrics;
use crate::study::stats::{Boot, Stat, Verdict, bootstrap, judge_boot};
use serde::Serialize;

pub use fits::{least_squares, power_exponents, stopping_force_fit, uehara_depth};

mod fits;

/// Uehara et al.'s prefactor.
pub const UEHARA_PREFACTOR: f64 = 0.14;
/// The law's exponents of d against H, rho_p and D.
pub const LAW_EXPONENTS: [f64; 3] = [1.0 / 3.0, 0.5, 2.0 / 3.0];
/// Relative tolerance of an exponent and of mu: the scatter of the experiments' own fits
/// (Uehara et al. give the exponents to about 10-20 %).
pub const TOL_EXPONENT: f64 = 0.2;
pub const TOL_MU: f64 = 0.15;
/// The deep-bed check: the depth on the deeper bed within this fraction of the main bed's.
pub const TOL_DEEP: f64 = 0.05;
/// The exponent of the crater's diameter against rho_p D^3 H (Uehara et al. 2003, Walsh et
/// al. 2003).
pub const CRATER_EXPONENT: f64 = 0.25;
/// Ambroso et al.'s t_stop / (d / v0): reported beside (`stop_ratio`), no longer judged.
pub const STOP_RATIO: f64 = 3.0;
const SEED: u64 = 2003;

/// What one drop gives the laws.
#[derive(Debug, Clone, Serialize)]
pub struct LawRun {
    pub case: usize,
    pub realisation: usize,
    /// The bed: its target thickness (m), its bulk density rho_g = C0 (core) x rho (kg/m^3)
    /// and its deposition friction.
    pub bed_thickness_m: f64,
    pub bed_density: f64,
    pub deposition_friction: f64,
    pub projectile_density: f64,
    pub projectile_diameter_m: f64,
    pub projectile_mass_kg: f64,
    /// The grains' mean diameter (m) and the container's radius (m): the grain-size series
    /// vary them (`GrainSeries`).
    pub grain_diameter_m: f64,
    pub container_radius_m: f64,
    /// The drop as the scenario sets it: the release height (m) and speed (m/s).
    pub release_height_m: f64,
    pub release_speed_m_s: f64,
    /// Speed at the first contact (m/s) and the free fall it equals, h = v0^2 / (2 g) (m).
    pub impact_speed_m_s: f64,
    pub drop_height_m: f64,
    /// The deepest the projectile's lowest point went below the surface (m), and H = h + d.
    pub depth_m: f64,
    pub total_drop_m: f64,
    /// From the first contact to the first sample moving up or at rest (s).
    pub stop_time_s: f64,
    /// Katsuragi & Durian's fit: d1 (m) and k (N/m); None where the fit gives a coefficient
    /// of the wrong sign.
    pub d1_m: Option<f64>,
    pub k_n_m: Option<f64>,
    /// The crater's diameter rim to rim (m; `run::surface::rim`), where one was found.
    pub crater_diameter_m: Option<f64>,
    pub reached_plate: bool,
}

impl LawRun {
    pub fn new(r: &CaseMetrics, s: &Scenario, samples: &[Sample]) -> Self {
        let g = s.run.gravity;
        let d = s.projectile.diameter;
        let m = s.projectile.mass;
        let rho_p = m / (std::f64::consts::PI / 6.0 * d.powi(3));
        let v0 = r.impact_speed_m_s;
        let h = v0 * v0 / (2.0 * g);
        let t0 = r.contact_time_s;
        let pen: Vec<&Sample> = samples.iter().filter(|x| x.time_s >= t0).collect();
        let stop = pen
            .iter()
            .position(|x| x.projectile_vz_m_s >= 0.0)
            .unwrap_or(pen.len().saturating_sub(1));
        let stop_time = pen.get(stop).map_or(f64::NAN, |x| x.time_s - t0);
        let z_min = pen
            .iter()
            .map(|x| x.projectile_z_m)
            .fold(f64::INFINITY, f64::min);
        let depth = r.crater_depth_m;
        let track: Vec<(f64, f64, f64)> = pen[..stop.min(pen.len())]
            .iter()
            .map(|x| {
                (
                    x.time_s,
                    -x.projectile_vz_m_s,
                    (depth - (x.projectile_z_m - z_min)).max(0.0),
                )
            })
            .collect();
        let (d1, k) = stopping_force_fit(&track, m, g);
        LawRun {
            case: r.case,
            realisation: r.realisation,
            bed_thickness_m: r.bed_thickness_target_m,
            bed_density: r.packing_fraction * s.material.density,
            deposition_friction: r.deposition_friction,
            projectile_density: rho_p,
            projectile_diameter_m: d,
            projectile_mass_kg: m,
            grain_diameter_m: 0.5 * (s.particles.diameter_min + s.particles.diameter_max),
            container_radius_m: s.container.radius,
            release_height_m: s.projectile.release_height,
            release_speed_m_s: s.projectile.speed,
            impact_speed_m_s: v0,
            drop_height_m: h,
            depth_m: depth,
            total_drop_m: h + depth,
            stop_time_s: stop_time,
            d1_m: d1,
            k_n_m: k,
            crater_diameter_m: r
                .crater_diameter_m
                .is_finite()
                .then_some(r.crater_diameter_m),
            reached_plate: r.reached_plate,
        }
    }

    /// Uehara et al.'s law's depth for this drop with friction `mu` (the fixed point of
    /// d = C (h + d)^(1/3)).
    pub fn law_depth(&self, mu: f64) -> f64 {
        uehara_depth(
            mu,
            self.projectile_density,
            self.bed_density,
            self.projectile_diameter_m,
            self.drop_height_m,
        )
    }

    /// The law's prefactor read off this drop: d / ((rho_p/rho_g)^(1/2) D^(2/3) H^(1/3)).
    pub fn prefactor(&self) -> f64 {
        self.depth_m
            / ((self.projectile_density / self.bed_density).sqrt()
                * self.projectile_diameter_m.powf(2.0 / 3.0)
                * self.total_drop_m.cbrt())
    }
}

/// A row of the comparison with the laws.
#[derive(Debug, Clone, Serialize)]
pub struct LawRow {
    pub what: String,
    pub reference: String,
    pub law: String,
    pub ours: String,
    pub verdict: Verdict,
    pub why: String,
}

/// One case's runs averaged (the rows of `impact_laws.csv`).
#[derive(Debug, Clone, Serialize)]
pub struct LawCase {
    pub case: usize,
    pub n: usize,
    pub bed_thickness_m: f64,
    pub deposition_friction: f64,
    pub projectile_density: f64,
    pub projectile_diameter_m: f64,
    pub grain_diameter_m: f64,
    pub container_radius_m: f64,
    pub drop_height_m: f64,
    pub impact_speed_m_s: f64,
    pub depth: Stat,
    pub stop_time: Stat,
    pub stop_ratio: Stat,
    pub d1: Option<Stat>,
    pub k: Option<Stat>,
    /// The crater's diameter over the runs that left a rim inside the container.
    pub crater_diameter: Option<Stat>,
    /// The law's depth with the measured mu (m), and with the ends of mu's interval.
    pub law_depth_m: Option<f64>,
    pub law_depth_range_m: Option<(f64, f64)>,
    pub reached_plate: usize,
}

/// The study's comparison with the laws.
#[derive(Debug, Clone, Serialize)]
pub struct ImpactLaws {
    pub runs: Vec<LawRun>,
    pub cases: Vec<LawCase>,
    /// The main set (`Main`): the bed's thickness, the grains' mean diameter and the
    /// container's radius most runs share (m).
    pub main_bed_m: f64,
    pub main_grain_m: f64,
    pub main_container_m: f64,
    pub exponents: [Boot; 3],
    pub prefactor: Boot,
    pub implied_mu: Boot,
    pub stop_ratio: Boot,
    pub d1_exponents: [Boot; 2],
    pub k_exponents: [Boot; 2],
    /// Exponents of d1 and k against the impact speed, for the most common projectile.
    pub speed_exponents: [Boot; 2],
    /// The crater diameter's exponent against rho_p D^3 H (`CRATER_EXPONENT`).
    pub crater_exponent: Boot,
    /// The grain-size series (`GrainSeries`): the depth's exponent against D/d at a fixed
    /// projectile, and against D at matched D/d.
    pub grain_ratio_exponent: Boot,
    pub matched_size_exponent: Boot,
    /// The cases of each series (`GrainSeries::cases` on the case means).
    pub fixed_projectile_cases: Vec<usize>,
    pub matched_ratio_cases: Vec<usize>,
    pub repose: Option<Repose>,
    pub rows: Vec<LawRow>,
    /// The paper's projectile (5 m/s at 0.30 m, 0.3 kg, 5 cm) decided, in words.
    pub paper_projectile: Vec<String>,
    pub conclusion: String,
}

/// The runs grouped by case.
fn groups(runs: &[LawRun]) -> Vec<Vec<LawRun>> {
    let mut cases: Vec<usize> = runs.iter().map(|r| r.case).collect();
    cases.sort_unstable();
    cases.dedup();
    cases
        .iter()
        .map(|c| runs.iter().filter(|r| r.case == *c).cloned().collect())
        .collect()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// A case's runs averaged into one (the design point and the mean of each measured value).
fn mean_run(g: &[LawRun]) -> LawRun {
    let mut m = g[0].clone();
    m.depth_m = mean(g.iter().map(|r| r.depth_m));
    m.drop_height_m = mean(g.iter().map(|r| r.drop_height_m));
    m.total_drop_m = m.drop_height_m + m.depth_m;
    m.impact_speed_m_s = mean(g.iter().map(|r| r.impact_speed_m_s));
    m.bed_density = mean(g.iter().map(|r| r.bed_density));
    m.stop_time_s = mean(g.iter().map(|r| r.stop_time_s));
    let some = |f: fn(&LawRun) -> Option<f64>| {
        let v: Vec<f64> = g.iter().filter_map(f).collect();
        (v.len() == g.len()).then(|| mean(v.into_iter()))
    };
    m.d1_m = some(|r| r.d1_m);
    m.k_n_m = some(|r| r.k_n_m);
    m.crater_diameter_m = some(|r| r.crater_diameter_m);
    m
}

/// The study's main set: the bed thickness, grain size and container most runs share. The
/// laws' fits (`stats_of`) use its cases; the grain-size series (`GrainSeries`) the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Main {
    pub bed_m: f64,
    pub grain_m: f64,
    pub container_m: f64,
}

impl Main {
    fn of(runs: &[LawRun]) -> Option<Main> {
        let key = |r: &LawRun| Main {
            bed_m: r.bed_thickness_m,
            grain_m: r.grain_diameter_m,
            container_m: r.container_radius_m,
        };
        let keys: Vec<Main> = runs.iter().map(key).collect();
        keys.iter()
            .copied()
            .max_by_key(|k| keys.iter().filter(|x| *x == k).count())
    }

    pub fn holds(&self, bed_m: f64, grain_m: f64, container_m: f64) -> bool {
        (bed_m, grain_m, container_m) == (self.bed_m, self.grain_m, self.container_m)
    }

    fn holds_run(&self, r: &LawRun) -> bool {
        self.holds(r.bed_thickness_m, r.grain_diameter_m, r.container_radius_m)
    }
}

/// The two grain-size series, each a set of cases that differ in one thing only:
/// - `FixedProjectile`: one projectile, drop and container on grains of three or more sizes
///   (the depth's dependence on D/d, which Uehara et al.'s law, from beads with D/d ~ 100,
///   does not have);
/// - `MatchedRatio`: projectiles of three or more diameters at one D/d, the container and
///   the bed scaled with D (the size exponent with the grain size held at its ratio).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrainSeries {
    FixedProjectile,
    MatchedRatio,
}

impl GrainSeries {
    /// What the cases of one series share (each value's logarithm to 1e-4, so that the
    /// scaled ratios compare equal), and what they vary.
    fn key(self, m: &LawRun) -> ([i64; 6], f64) {
        let q = |x: f64| (x.ln() * 1e4).round() as i64;
        let common = [
            q(m.projectile_density),
            q(m.release_height_m),
            q(m.release_speed_m_s),
        ];
        let d = m.projectile_diameter_m;
        match self {
            GrainSeries::FixedProjectile => (
                [
                    common[0],
                    common[1],
                    common[2],
                    q(d),
                    q(m.container_radius_m),
                    q(m.bed_thickness_m),
                ],
                m.grain_diameter_m,
            ),
            GrainSeries::MatchedRatio => (
                [
                    common[0],
                    common[1],
                    common[2],
                    q(d / m.grain_diameter_m),
                    q(m.container_radius_m / d),
                    q(m.bed_thickness_m / d),
                ],
                d,
            ),
        }
    }

    /// The largest set of cases sharing a key with three or more distinct varied values
    /// (drops that reached the plate left out).
    pub fn cases<'a>(self, means: &'a [LawRun]) -> Vec<&'a LawRun> {
        let keyed: Vec<([i64; 6], f64, &LawRun)> = means
            .iter()
            .filter(|m| !m.reached_plate)
            .map(|m| {
                let (k, v) = self.key(m);
                (k, v, m)
            })
            .collect();
        let mut keys: Vec<[i64; 6]> = keyed.iter().map(|k| k.0).collect();
        keys.sort_unstable();
        keys.dedup();
        keys.iter()
            .map(|k| keyed.iter().filter(|x| x.0 == *k).collect::<Vec<_>>())
            .filter(|g| {
                let mut v: Vec<u64> = g.iter().map(|x| x.1.to_bits()).collect();
                v.sort_unstable();
                v.dedup();
                v.len() >= 3
            })
            .max_by_key(Vec::len)
            .map(|g| g.iter().map(|x| x.2).collect())
            .unwrap_or_default()
    }

    /// The exponent of d / ((rho_p / rho_g)^(1/2) H^(1/3)) (the depth with the law's
    /// dependences on the drop and the bed's density taken out) against D/d (fixed
    /// projectile; the law: 0) or D (matched D/d; the law: 2/3).
    fn exponent(self, means: &[LawRun]) -> Option<f64> {
        let pts = self.cases(means);
        if pts.len() < 3 {
            return None;
        }
        let x: Vec<Vec<f64>> = pts
            .iter()
            .map(|m| match self {
                GrainSeries::FixedProjectile => vec![m.projectile_diameter_m / m.grain_diameter_m],
                GrainSeries::MatchedRatio => vec![m.projectile_diameter_m],
            })
            .collect();
        let y: Vec<f64> = pts
            .iter()
            .map(|m| {
                m.depth_m / ((m.projectile_density / m.bed_density).sqrt() * m.total_drop_m.cbrt())
            })
            .collect();
        power_exponents(&x, &y)[0]
    }
}

/// The statistics of a resample of the cases (each a group of runs): the laws' fits on the
/// main set, then the grain-size series.
fn stats_of(groups: &[Vec<LawRun>], main: Main) -> Vec<Option<f64>> {
    let all: Vec<LawRun> = groups.iter().map(|g| mean_run(g)).collect();
    let means: Vec<LawRun> = all
        .iter()
        .filter(|m| main.holds_run(m) && !m.reached_plate)
        .cloned()
        .collect();
    let x: Vec<Vec<f64>> = means
        .iter()
        .map(|m| {
            vec![
                m.total_drop_m,
                m.projectile_density,
                m.projectile_diameter_m,
            ]
        })
        .collect();
    let y: Vec<f64> = means.iter().map(|m| m.depth_m).collect();
    let e = power_exponents(&x, &y);
    let pref: Vec<f64> = means.iter().map(|m| m.prefactor().ln()).collect();
    let pre = (!pref.is_empty()).then(|| mean(pref.into_iter()).exp());
    let ratios: Vec<f64> = means
        .iter()
        .filter(|m| m.impact_speed_m_s > 0.0)
        .map(|m| m.stop_time_s / (m.depth_m / m.impact_speed_m_s))
        .collect();
    let ratio = (!ratios.is_empty()).then(|| mean(ratios.into_iter()));
    // Goldman & Umbanhowar (PRE 77, 021308, 2008): above v0 ~ sqrt(g D) the stopping time of
    // one projectile no longer depends on its speed. The exponent of t_stop against v0 over
    // those drops of the most common projectile (0: their law).
    let stop_exponent = exponent_against_speed(&means, |m| {
        (m.impact_speed_m_s >= (G * m.projectile_diameter_m).sqrt()).then_some(m.stop_time_s)
    });
    let fitted = |f: fn(&LawRun) -> Option<f64>| -> Vec<Option<f64>> {
        let pts: Vec<(&LawRun, f64)> = means.iter().filter_map(|m| f(m).map(|v| (m, v))).collect();
        let x: Vec<Vec<f64>> = pts
            .iter()
            .map(|(m, _)| vec![m.projectile_density, m.projectile_diameter_m])
            .collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        if pts.len() < 3 {
            vec![None, None]
        } else {
            power_exponents(&x, &y)
        }
    };
    let d1 = fitted(|r| r.d1_m);
    let k = fitted(|r| r.k_n_m);
    // Against the impact speed, for the most common projectile (Katsuragi & Durian 2007: d1
    // and k of one projectile do not depend on its speed).
    let against_speed = |f: fn(&LawRun) -> Option<f64>| exponent_against_speed(&means, f);
    // The crater's width against the impact's scale rho_p D^3 H, over the cases whose
    // every run left a rim.
    let craters: Vec<(f64, f64)> = means
        .iter()
        .filter_map(|m| {
            m.crater_diameter_m.map(|dc| {
                (
                    m.projectile_density * m.projectile_diameter_m.powi(3) * m.total_drop_m,
                    dc,
                )
            })
        })
        .collect();
    let crater = if craters.len() < 3 {
        None
    } else {
        let x: Vec<Vec<f64>> = craters.iter().map(|p| vec![p.0]).collect();
        let y: Vec<f64> = craters.iter().map(|p| p.1).collect();
        power_exponents(&x, &y)[0]
    };
    vec![
        e[0],
        e[1],
        e[2],
        pre,
        pre.map(|p| UEHARA_PREFACTOR / p),
        ratio,
        d1[0],
        d1[1],
        k[0],
        k[1],
        against_speed(|r| r.d1_m),
        against_speed(|r| r.k_n_m),
        stop_exponent,
        crater,
        GrainSeries::FixedProjectile.exponent(&all),
        GrainSeries::MatchedRatio.exponent(&all),
    ]
}

/// The power-law exponent of `f` against the impact speed over the cases of the most common
/// projectile where `f` is given (None: fewer than three).
fn exponent_against_speed(means: &[LawRun], f: impl Fn(&LawRun) -> Option<f64>) -> Option<f64> {
    let one = most_common_projectile(means)?;
    let pts: Vec<(f64, f64)> = means
        .iter()
        .filter(|m| (m.projectile_density, m.projectile_diameter_m) == one)
        .filter_map(|m| f(m).map(|v| (m.impact_speed_m_s, v)))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let x: Vec<Vec<f64>> = pts.iter().map(|p| vec![p.0]).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    power_exponents(&x, &y)[0]
}

/// Standard gravity (m/s^2), for Goldman & Umbanhowar's speed scale sqrt(g D).
const G: f64 = 9.81;

/// The (density, diameter) most of the cases share.
fn most_common_projectile(means: &[LawRun]) -> Option<(f64, f64)> {
    let keys: Vec<(f64, f64)> = means
        .iter()
        .map(|m| (m.projectile_density, m.projectile_diameter_m))
        .collect();
    keys.iter()
        .copied()
        .max_by_key(|k| keys.iter().filter(|x| *x == k).count())
}

/// A bootstrapped exponent against 0 (no dependence), with an absolute tolerance: agrees when
/// its interval lies within +-tol, differs when it lies wholly outside, else cannot tell.
pub fn judge_zero(b: &Boot, tol: f64) -> (Verdict, String) {
    match (b.estimate, b.ci) {
        (None, _) => (
            Verdict::NotSupported,
            "too few drops of one projectile".into(),
        ),
        (Some(e), None) => (Verdict::CannotTell, format!("one realisation ({e:+.2})")),
        (Some(_), Some((lo, hi))) => {
            let why = format!("95 % interval {lo:+.2} to {hi:+.2}, tolerance +-{tol}");
            if lo >= -tol && hi <= tol {
                (Verdict::Agrees, why)
            } else if hi < -tol || lo > tol {
                (Verdict::Differs, why)
            } else {
                (Verdict::CannotTell, why)
            }
        }
    }
}

/// The absolute tolerance of an exponent whose law is 0.
pub const TOL_ZERO: f64 = 0.1;

fn stat_of(v: &[f64]) -> Stat {
    Stat::of(v).unwrap_or(Stat {
        n: 0,
        mean: f64::NAN,
        sd: None,
        ci: None,
        pi: None,
        min: f64::NAN,
        max: f64::NAN,
    })
}

/// Whether two groups of values are the same to a relative `tol` of the first's mean: the
/// Welch 95 % interval of the difference inside +-tol (agrees), outside it (differs), else
/// cannot tell.
pub fn same_within(a: &[f64], b: &[f64], tol: f64) -> (Verdict, String) {
    let (Some(sa), Some(sb)) = (Stat::of(a), Stat::of(b)) else {
        return (Verdict::NotSupported, "no runs".into());
    };
    let diff = sb.mean - sa.mean;
    let band = tol * sa.mean.abs();
    let (Some(da), Some(db)) = (sa.sd, sb.sd) else {
        return (
            Verdict::CannotTell,
            format!(
                "one realisation (difference {:+.1} %)",
                100.0 * diff / sa.mean
            ),
        );
    };
    let (va, vb) = (da * da / sa.n as f64, db * db / sb.n as f64);
    let se = (va + vb).sqrt();
    let df = if se > 0.0 {
        (va + vb).powi(2)
            / (va * va / (sa.n as f64 - 1.0) + vb * vb / (sb.n as f64 - 1.0)).max(1e-300)
    } else {
        1.0
    };
    let t = crate::study::stats::t_quantile(0.975, df.max(1.0));
    let (lo, hi) = (diff - t * se, diff + t * se);
    let why = format!(
        "difference {:+.1} %, 95 % interval {:+.1} to {:+.1} %, tolerance {:.0} %",
        100.0 * diff / sa.mean,
        100.0 * lo / sa.mean,
        100.0 * hi / sa.mean,
        100.0 * tol
    );
    if lo >= -band && hi <= band {
        (Verdict::Agrees, why)
    } else if hi < -band || lo > band {
        (Verdict::Differs, why)
    } else {
        (Verdict::CannotTell, why)
    }
}

/// The paper's projectile (§3-5): 5 cm across, 0.3 kg, so 4584 kg/m^3.
pub const PAPER_DIAMETER: f64 = 0.05;
pub const PAPER_DENSITY: f64 = 0.3 / (std::f64::consts::PI / 6.0 * 0.125e-3);

/// Whether a projectile of this density and diameter is the paper's.
pub fn is_papers_projectile(density: f64, diameter: f64) -> bool {
    (diameter - PAPER_DIAMETER).abs() < 1e-9 && (density - PAPER_DENSITY).abs() < 1.0
}

/// The paper's §3-5 impact: its projectile at 5 m/s from 0.30 m (5.56 m/s at the bed).
fn is_papers_impact(r: &LawRun) -> bool {
    is_papers_projectile(r.projectile_density, r.projectile_diameter_m) && r.impact_speed_m_s > 5.0
}

pub fn analyse(
    rows: &[CaseMetrics],
    scenarios: &[Scenario],
    histories: &[Vec<Sample>],
    repose: Option<Repose>,
) -> Option<ImpactLaws> {
    let runs: Vec<LawRun> = rows
        .iter()
        .zip(scenarios)
        .zip(histories)
        .filter(|((r, _), _)| !r.diverged)
        .map(|((r, s), h)| LawRun::new(r, s, h))
        .collect();
    analyse_runs(runs, repose)
}

/// The statistics in `stats_of`'s order (`LAW_STATISTICS` names them), bootstrapped over the
/// realisations of each case, with the main set and the cases' runs they came from.
pub(crate) fn law_boots(runs: &[LawRun]) -> Option<(Main, Vec<Vec<LawRun>>, Vec<Boot>)> {
    let main = Main::of(runs)?;
    let g = groups(runs);
    let b = bootstrap(&g, LAW_STATISTICS.len(), SEED, |g| stats_of(g, main));
    Some((main, g, b))
}

/// What each of `stats_of`'s values is.
pub(crate) const LAW_STATISTICS: [&str; 16] = [
    "exponent of d against H",
    "exponent of d against rho_p",
    "exponent of d against D",
    "the law's prefactor",
    "mu implied by the depths",
    "t_stop / (d / v0)",
    "exponent of d1 against rho_p",
    "exponent of d1 against D",
    "exponent of k against rho_p",
    "exponent of k against D",
    "exponent of d1 against v0",
    "exponent of k against v0",
    "exponent of t_stop against v0",
    "exponent of the crater's diameter",
    "exponent of d against D/d (fixed projectile)",
    "exponent of d against D (matched D/d)",
];

/// The comparison with the laws from the drops' own figures.
pub(crate) fn analyse_runs(runs: Vec<LawRun>, repose: Option<Repose>) -> Option<ImpactLaws> {
    if runs.is_empty() {
        return None;
    }
    let (main, g, b) = law_boots(&runs)?;
    let mu = repose.as_ref().map(|r| (r.mu, r.mu_ci));
    let cases = law_cases(&g, mu);
    let mut rows_out = fit_rows(&b, repose.as_ref());
    let means: Vec<LawRun> = g.iter().map(|g| mean_run(g)).collect();
    rows_out.extend(grain_size_rows(&b, &means));
    rows_out.push(deep_bed_row(&runs, main));
    let paper_projectile = paper_projectile_lines(&cases);
    let series_cases =
        |s: GrainSeries| -> Vec<usize> { s.cases(&means).iter().map(|m| m.case).collect() };
    let conclusion = conclude(&rows_out, &paper_projectile);
    Some(ImpactLaws {
        runs,
        cases,
        main_bed_m: main.bed_m,
        main_grain_m: main.grain_m,
        main_container_m: main.container_m,
        exponents: [b[0], b[1], b[2]],
        prefactor: b[3],
        implied_mu: b[4],
        stop_ratio: b[5],
        d1_exponents: [b[6], b[7]],
        k_exponents: [b[8], b[9]],
        speed_exponents: [b[10], b[11]],
        crater_exponent: b[13],
        grain_ratio_exponent: b[14],
        matched_size_exponent: b[15],
        fixed_projectile_cases: series_cases(GrainSeries::FixedProjectile),
        matched_ratio_cases: series_cases(GrainSeries::MatchedRatio),
        repose,
        rows: rows_out,
        paper_projectile,
        conclusion,
    })
}

/// Each case's means and intervals, with the law's depth where the repose gave mu (and its
/// interval's ends, the depth's range).
fn law_cases(g: &[Vec<LawRun>], mu: Option<(f64, Option<(f64, f64)>)>) -> Vec<LawCase> {
    g.iter()
        .map(|g| {
            let m = mean_run(g);
            let vals = |f: fn(&LawRun) -> f64| -> Vec<f64> { g.iter().map(f).collect() };
            let opt = |f: fn(&LawRun) -> Option<f64>| -> Option<Stat> {
                let v: Vec<f64> = g.iter().filter_map(f).collect();
                Stat::of(&v)
            };
            LawCase {
                case: m.case,
                n: g.len(),
                bed_thickness_m: m.bed_thickness_m,
                deposition_friction: m.deposition_friction,
                projectile_density: m.projectile_density,
                projectile_diameter_m: m.projectile_diameter_m,
                grain_diameter_m: m.grain_diameter_m,
                container_radius_m: m.container_radius_m,
                drop_height_m: m.drop_height_m,
                impact_speed_m_s: m.impact_speed_m_s,
                depth: stat_of(&vals(|r| r.depth_m)),
                stop_time: stat_of(&vals(|r| r.stop_time_s)),
                stop_ratio: stat_of(&vals(|r| {
                    r.stop_time_s / (r.depth_m / r.impact_speed_m_s.max(1e-300))
                })),
                d1: opt(|r| r.d1_m),
                k: opt(|r| r.k_n_m),
                crater_diameter: opt(|r| r.crater_diameter_m),
                law_depth_m: mu.map(|(mu, _)| m.law_depth(mu)),
                law_depth_range_m: mu
                    .and_then(|(_, ci)| ci)
                    .map(|(lo, hi)| (m.law_depth(hi), m.law_depth(lo))),
                reached_plate: g.iter().filter(|r| r.reached_plate).count(),
            }
        })
        .collect()
}

/// The rows of the fitted exponents, the implied mu, the stopping time and the drag's
/// parameters, from the bootstrap's statistics in `stats_of`'s order.
fn fit_rows(b: &[Boot], repose: Option<&Repose>) -> Vec<LawRow> {
    let mut rows_out = Vec::new();
    let names = [
        "total drop distance H",
        "projectile density rho_p",
        "projectile diameter D, the grains fixed (D/d grows with D)",
    ];
    for (k, name) in names.iter().enumerate() {
        let (v, why) = judge_boot(&b[k], LAW_EXPONENTS[k], TOL_EXPONENT, "no fit");
        rows_out.push(LawRow {
            what: format!("exponent of d against {name}"),
            reference: "Uehara et al. 2003, Ambroso et al. 2005".into(),
            law: format!("{:.3}", LAW_EXPONENTS[k]),
            ours: b[k].text(1.0, 3),
            verdict: v,
            why,
        });
    }
    match repose {
        Some(rep) => {
            let (v, why) = judge_boot(&b[4], rep.mu, TOL_MU, "no prefactor");
            rows_out.push(LawRow {
                what:
                    "mu implied by the depths (0.14 / prefactor) against tan(theta_r) of our heaps"
                        .into(),
                reference: "Uehara et al. 2003 (mu = tan theta_r)".into(),
                law: format!("{} (theta_r = {})", rep.mu_text(), rep.angle_text()),
                ours: b[4].text(1.0, 3),
                verdict: v,
                why,
            });
        }
        None => rows_out.push(LawRow {
            what: "mu implied by the depths against tan(theta_r)".into(),
            reference: "Uehara et al. 2003".into(),
            law: "tan(theta_r): not measured".into(),
            ours: b[4].text(1.0, 3),
            verdict: Verdict::NotSupported,
            why: "no repose/ folder in the study (the heaps were not poured)".into(),
        }),
    }
    // The stopping time as experiments report it. (The mean of t_stop / (d / v0) against
    // Ambroso's 3, and t_stop's exponent against d / v0, rows before 2026-12-24, tested a
    // relation no experiment claims; the ratio stays in `stop_ratio`, not judged.)
    let (v, why) = judge_zero(&b[12], TOL_ZERO);
    rows_out.push(LawRow {
        what: "exponent of t_stop against v0 above sqrt(g D) (one projectile)".into(),
        reference: "Goldman & Umbanhowar 2008 (PRE 77, 021308: t_stop independent of v0)".into(),
        law: "0".into(),
        ours: b[12].text(1.0, 2),
        verdict: v,
        why,
    });
    for (k, (what, law)) in [("rho_p", 1.0), ("D", 1.0)].iter().enumerate() {
        let (v, why) = judge_boot(&b[6 + k], *law, TOL_EXPONENT, "no fit");
        rows_out.push(LawRow {
            what: format!("exponent of the fitted d1 against {what}"),
            reference: "Katsuragi & Durian 2013 (d1 ~ (rho_p / rho_g) D)".into(),
            law: format!("{law:.1}"),
            ours: b[6 + k].text(1.0, 2),
            verdict: v,
            why,
        });
    }
    let (v, why) = judge_boot(&b[8], 0.5, TOL_EXPONENT, "no fit");
    rows_out.push(LawRow {
        what: "exponent of the fitted k against rho_p".into(),
        reference: "Katsuragi & Durian 2013 (k ~ rho_p^(1/2))".into(),
        law: "0.5".into(),
        ours: b[8].text(1.0, 2),
        verdict: v,
        why,
    });
    let (v, why) = judge_boot(
        &b[13],
        CRATER_EXPONENT,
        TOL_EXPONENT,
        "fewer than three cases with a rim",
    );
    rows_out.push(LawRow {
        what: "exponent of the crater's diameter (rim to rim) against rho_p D^3 H".into(),
        reference: "Uehara et al. 2003, Walsh et al. 2003 (D_c ~ (rho_p D^3 H)^(1/4))".into(),
        law: format!("{CRATER_EXPONENT:.2}"),
        ours: b[13].text(1.0, 3),
        verdict: v,
        why,
    });
    for (k, what) in ["d1", "k"].iter().enumerate() {
        let (v, why) = judge_zero(&b[10 + k], TOL_ZERO);
        rows_out.push(LawRow {
            what: format!(
                "exponent of the fitted {what} against the impact speed v0 (one projectile)"
            ),
            reference: "Katsuragi & Durian 2007 (d1 and k independent of v0)".into(),
            law: "0".into(),
            ours: b[10 + k].text(1.0, 2),
            verdict: v,
            why,
        });
    }
    rows_out
}

/// The grain-size rows: the depth against D/d at a fixed projectile (the law has no grain
/// size: 0 once D/d is large enough), and the size exponent at matched D/d (2/3).
fn grain_size_rows(b: &[Boot], means: &[LawRun]) -> Vec<LawRow> {
    let ratio = |m: &&LawRun| m.projectile_diameter_m / m.grain_diameter_m;
    let range = |v: &[&LawRun], f: &dyn Fn(&&LawRun) -> f64| {
        v.iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
                (a.0.min(x), a.1.max(x))
            })
    };
    let missing = |what: &str| LawRow {
        what: what.into(),
        reference: "Uehara et al. 2003".into(),
        law: "-".into(),
        ours: "no such series in the study".into(),
        verdict: Verdict::NotSupported,
        why: "the study has no three cases that differ in this only".into(),
    };
    let fixed = GrainSeries::FixedProjectile.cases(means);
    let first = if fixed.is_empty() {
        missing("exponent of the depth against D/d at a fixed projectile")
    } else {
        let (lo, hi) = range(&fixed, &ratio);
        let (v, mut why) = judge_zero(&b[14], TOL_ZERO);
        if v == Verdict::Differs && b[14].estimate.is_some_and(|e| e > 0.0) {
            why += &format!(
                "; the depth still grows with the grains' ratio: the law's large-D/d limit is not reached at D/d <= {hi:.0}"
            );
        }
        LawRow {
            what: format!(
                "exponent of the depth against D/d at a fixed projectile ({:.0} cm; grains {:.1}-{:.1} mm, D/d {lo:.1}-{hi:.1}; d / ((rho_p / rho_g)^(1/2) H^(1/3)))",
                1e2 * fixed[0].projectile_diameter_m,
                1e3 * fixed
                    .iter()
                    .map(|m| m.grain_diameter_m)
                    .fold(f64::INFINITY, f64::min),
                1e3 * fixed.iter().map(|m| m.grain_diameter_m).fold(0.0, f64::max),
            ),
            reference: "Uehara et al. 2003 (beads with D/d ~ 100: the law has no grain size)"
                .into(),
            law: "0".into(),
            ours: b[14].text(1.0, 2),
            verdict: v,
            why,
        }
    };
    let matched = GrainSeries::MatchedRatio.cases(means);
    let second = if matched.is_empty() {
        missing("exponent of d against D at matched D/d")
    } else {
        let (lo, hi) = range(&matched, &|m| m.projectile_diameter_m);
        let (v, why) = judge_boot(&b[15], LAW_EXPONENTS[2], TOL_EXPONENT, "no fit");
        LawRow {
            what: format!(
                "exponent of d against D at matched D/d = {:.1} (D {:.1}-{:.1} cm; the grains, container and bed scaled with D; d / ((rho_p / rho_g)^(1/2) H^(1/3)))",
                ratio(&matched[0]),
                1e2 * lo,
                1e2 * hi
            ),
            reference: "Uehara et al. 2003, Ambroso et al. 2005".into(),
            law: format!("{:.3}", LAW_EXPONENTS[2]),
            ours: b[15].text(1.0, 3),
            verdict: v,
            why,
        }
    };
    vec![first, second]
}

/// Seguin et al.: the paper's impact on the main bed and on the deepest one of the same
/// packing give the same depth.
fn deep_bed_row(runs: &[LawRun], main: Main) -> LawRow {
    let same_grains = |r: &&LawRun| {
        r.grain_diameter_m == main.grain_m && r.container_radius_m == main.container_m
    };
    let main = main.bed_m;
    let paper_on = |t: f64, dense: bool| -> Vec<f64> {
        runs.iter()
            .filter(same_grains)
            .filter(|r| is_papers_impact(r) && r.bed_thickness_m == t)
            .filter(|r| (r.deposition_friction < 0.2) == dense)
            .map(|r| r.depth_m)
            .collect()
    };
    let deeper = runs
        .iter()
        .filter(same_grains)
        .filter(|r| is_papers_impact(r) && r.bed_thickness_m > main && r.deposition_friction >= 0.2)
        .map(|r| r.bed_thickness_m)
        .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.max(t))));
    match deeper {
        Some(t) => {
            let (v, why) = same_within(&paper_on(main, false), &paper_on(t, false), TOL_DEEP);
            LawRow {
                what: format!(
                    "the paper's impact: depth on the {:.0} cm bed against the {:.0} cm bed (the plate out of reach)",
                    1e2 * main,
                    1e2 * t
                ),
                reference: "Seguin et al. 2008 (the bottom's reach)".into(),
                law: "the same depth".into(),
                ours: format!(
                    "{:.2} cm and {:.2} cm",
                    1e2 * mean(paper_on(main, false).into_iter()),
                    1e2 * mean(paper_on(t, false).into_iter())
                ),
                verdict: v,
                why,
            }
        }
        None => LawRow {
            what: "the depth does not change on a deeper bed".into(),
            reference: "Seguin et al. 2008".into(),
            law: "the same depth".into(),
            ours: "no deeper bed in the study".into(),
            verdict: Verdict::NotSupported,
            why: "the study has no case of the paper's impact on a deeper bed".into(),
        },
    }
}

/// A sentence per case of the paper's impact: our depth, the law's, and whether an 8 cm bed
/// stops the projectile by each.
fn paper_projectile_lines(cases: &[LawCase]) -> Vec<String> {
    let mut paper_projectile = Vec::new();
    let papers: Vec<&LawCase> = cases
        .iter()
        .filter(|c| {
            is_papers_projectile(c.projectile_density, c.projectile_diameter_m)
                && c.impact_speed_m_s > 5.0
        })
        .collect();
    for c in &papers {
        let bed = if c.deposition_friction < 0.2 {
            format!(
                "dense {:.0} cm bed (deposited at mu = {})",
                1e2 * c.bed_thickness_m,
                c.deposition_friction
            )
        } else {
            format!("{:.0} cm bed", 1e2 * c.bed_thickness_m)
        };
        let law = match (c.law_depth_m, c.law_depth_range_m) {
            (Some(d), Some((lo, hi))) => {
                format!(
                    "the law with our theta_r gives {:.1} cm [{:.1}, {:.1}]",
                    1e2 * d,
                    1e2 * lo,
                    1e2 * hi
                )
            }
            (Some(d), None) => format!("the law with our theta_r gives {:.1} cm", 1e2 * d),
            _ => "no theta_r, no law depth".into(),
        };
        let ours = c.depth.scaled(1e2);
        // Against 8 cm by the whole interval (the plate of an 8 cm bed only adds to the
        // resistance, so a deep bed's depth is the most an 8 cm bed could hold).
        let stops = |lo: f64, hi: f64| {
            if hi < 0.08 {
                "deep enough to stop it (its depth in a deep bed is below 8 cm)"
            } else if lo > 0.08 {
                "too thin to stop it: the projectile reaches the plate"
            } else {
                "at the limit (the interval of the depth holds 8 cm)"
            }
        };
        let (lo, hi) = c.depth.ci.unwrap_or((c.depth.mean, c.depth.mean));
        paper_projectile.push(format!(
            "The paper's impact on the {bed}: sandbag's depth {} cm; {law}. By sandbag an 8 cm bed of this material is {}{}.",
            ours.text(2),
            stops(lo, hi),
            match (c.law_depth_m, c.law_depth_range_m) {
                (Some(_), Some((a, b))) => format!("; by the law it is {}", stops(a, b)),
                (Some(d), None) => format!("; by the law it is {}", stops(d, d)),
                _ => String::new(),
            }
        ));
    }
    paper_projectile
}

/// A few sentences from the rows: what the laws support, and what that says of the paper.
fn conclude(rows: &[LawRow], paper: &[String]) -> String {
    let count = |v: Verdict| rows.iter().filter(|r| r.verdict == v).count();
    let mut s = format!(
        "Of {} comparisons with the published laws, {} agree, {} differ and {} cannot tell (or are not supported).",
        rows.len(),
        count(Verdict::Agrees),
        count(Verdict::Differs),
        count(Verdict::CannotTell) + count(Verdict::NotSupported)
    );
    let differs: Vec<&str> = rows
        .iter()
        .filter(|r| r.verdict == Verdict::Differs)
        .map(|r| r.what.as_str())
        .collect();
    if !differs.is_empty() {
        s += &format!(" Differing: {}.", differs.join("; "));
    }
    if !paper.is_empty() {
        s += " The paper says its projectile stops inside an 8 cm bed (§3.1).";
        for p in paper {
            s += " ";
            s += p;
        }
    }
    s
}

/// `impact_laws.csv`: a row per case, the means and 95 % intervals.
pub fn cases_csv(x: &ImpactLaws) -> String {
    let mut out = String::from(
        "case,n,bed_thickness_m,deposition_friction,projectile_density_kg_m3,projectile_diameter_m,grain_diameter_m,container_radius_m,drop_height_m,impact_speed_m_s,depth_m,depth_lo_m,depth_hi_m,stop_time_s,stop_ratio,d1_m,k_n_m,crater_diameter_m,law_depth_m,reached_plate\n",
    );
    let ci = |s: &Stat| s.ci.map_or((f64::NAN, f64::NAN), |c| c);
    for c in &x.cases {
        let (lo, hi) = ci(&c.depth);
        out += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            c.case,
            c.n,
            c.bed_thickness_m,
            c.deposition_friction,
            c.projectile_density,
            c.projectile_diameter_m,
            c.grain_diameter_m,
            c.container_radius_m,
            c.drop_height_m,
            c.impact_speed_m_s,
            c.depth.mean,
            lo.max(0.0),
            hi,
            c.stop_time.mean,
            c.stop_ratio.mean,
            c.d1.map_or(f64::NAN, |s| s.mean),
            c.k.map_or(f64::NAN, |s| s.mean),
            c.crater_diameter.map_or(f64::NAN, |s| s.mean),
            c.law_depth_m.unwrap_or(f64::NAN),
            c.reached_plate
        );
    }
    out
}

/// The rows as text (for the command line).
pub fn text(x: &ImpactLaws) -> String {
    let mut s = String::new();
    if let Some(r) = &x.repose {
        s += &format!(
            "angle of repose of the grains: {} (mu = {})\n",
            r.angle_text(),
            r.mu_text()
        );
    }
    for r in &x.rows {
        s += &format!(
            "{}: law {}, ours {} -> {} ({})\n",
            r.what,
            r.law,
            r.ours,
            r.verdict.word(),
            r.why
        );
    }
    for p in &x.paper_projectile {
        s += p;
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const MU: f64 = 0.4;
    const RHO_G: f64 = 1500.0;

    /// A drop of Uehara's law with mu = 0.4 times `factor`, its realisation's wobble (+-0.5 %)
    /// on the depth and on a crater of Walsh et al.'s scaling, and a stop of 3 d / v0.
    #[allow(clippy::too_many_arguments)]
    fn law_run(
        case: usize,
        realisation: usize,
        (rho_p, d, h): (f64, f64, f64),
        (grain, container, bed): (f64, f64, f64),
        factor: f64,
    ) -> LawRun {
        let wobble = 1.0 + 0.005 * (realisation as f64 - 1.0);
        let depth = uehara_depth(MU, rho_p, RHO_G, d, h) * wobble * factor;
        let v0 = (2.0 * 9.81 * h).sqrt();
        LawRun {
            case,
            realisation,
            bed_thickness_m: bed,
            bed_density: RHO_G,
            deposition_friction: 0.5,
            projectile_density: rho_p,
            projectile_diameter_m: d,
            projectile_mass_kg: rho_p * std::f64::consts::PI / 6.0 * d.powi(3),
            grain_diameter_m: grain,
            container_radius_m: container,
            release_height_m: h,
            release_speed_m_s: 0.0,
            impact_speed_m_s: v0,
            drop_height_m: h,
            depth_m: depth,
            total_drop_m: h + depth,
            stop_time_s: 3.0 * depth / v0,
            d1_m: None,
            k_n_m: None,
            crater_diameter_m: Some(0.9 * (rho_p * d.powi(3) * (h + depth)).powf(0.25) * wobble),
            reached_plate: false,
        }
    }

    /// The main set's grains, container and bed.
    const MAIN: (f64, f64, f64) = (0.0045, 0.2, 0.3);

    /// 27 cases of three densities, diameters and heights on the main set, 3 realisations.
    fn law_runs() -> Vec<LawRun> {
        let mut runs = Vec::new();
        let mut case = 0;
        for &rho_p in &[2500.0, 4500.0, 7800.0] {
            for &d in &[0.02, 0.035, 0.05] {
                for &h in &[0.05, 0.2, 0.8] {
                    for realisation in 0..3 {
                        runs.push(law_run(case, realisation, (rho_p, d, h), MAIN, 1.0));
                    }
                    case += 1;
                }
            }
        }
        runs
    }

    /// Drops whose depths are Uehara's law with mu = 0.4 (within +-0.5 % between
    /// realisations) and whose stops take 3 d / v0: the analysis gives back the law's
    /// exponents, mu and the stopping ratio, and says what it cannot judge.
    #[test]
    fn drops_that_follow_ueharas_law_give_back_its_exponents_and_mu() {
        let mu = MU;
        let runs = law_runs();
        let x = analyse_runs(runs, None).expect("runs");
        for (k, law) in LAW_EXPONENTS.iter().enumerate() {
            let e = x.exponents[k].estimate.expect("fit");
            assert!((e - law).abs() < 0.01, "exponent {k}: {e} against {law}");
            assert_eq!(x.rows[k].verdict, Verdict::Agrees, "{:?}", x.rows[k]);
        }
        let implied = x.implied_mu.estimate.expect("prefactor");
        assert!((implied - mu).abs() < 0.005 * mu, "mu {implied}");
        // No heaps: the mu row cannot be judged, and says why.
        assert_eq!(x.rows[3].verdict, Verdict::NotSupported);
        assert!(x.rows[3].why.contains("repose"), "{:?}", x.rows[3]);
        let ratio = x.stop_ratio.estimate.expect("ratio");
        assert!((ratio - STOP_RATIO).abs() < 1e-9, "{ratio}");
        // Craters that follow (rho_p D^3 H)^(1/4) give it back, and the row agrees.
        let e = x.crater_exponent.estimate.expect("crater fit");
        assert!((e - CRATER_EXPONENT).abs() < 0.005, "crater exponent {e}");
        let row = x
            .rows
            .iter()
            .find(|r| r.what.contains("crater's diameter"))
            .expect("the crater row");
        assert_eq!(row.verdict, Verdict::Agrees, "{row:?}");
        // Stops of 3 d / v0 with d ~ H^(1/3) take v0^(-1/3): not Goldman & Umbanhowar's
        // stopping time independent of the speed.
        assert!(
            x.rows[4].what.contains("t_stop against v0"),
            "{:?}",
            x.rows[4]
        );
        assert_eq!(x.rows[4].verdict, Verdict::Differs, "{:?}", x.rows[4]);
        // No deeper bed and no paper's impact in these drops.
        let deep = x.rows.last().unwrap();
        assert_eq!(deep.verdict, Verdict::NotSupported, "{deep:?}");
        assert!(x.paper_projectile.is_empty());
    }

    /// The grain-size series beside the main set: the 5 cm projectile at h = 0.2 m on
    /// grains 1.5x and 2x the main's, sinking as (D/d)^0.3 (unsaturated), and projectiles of
    /// 7.5 and 10 cm with the grains, container and bed scaled, following the law. The
    /// analysis finds both series, leaves them out of the main fits, and judges each.
    #[test]
    fn the_grain_size_series_give_the_ratio_exponent_and_the_matched_size_exponent() {
        let mut runs = law_runs();
        let (grain, container, bed) = MAIN;
        let ratio = |g: f64| (0.05 / g / (0.05 / grain)).powf(0.3);
        for (case, s) in [(27, 1.5), (28, 2.0)] {
            for r in 0..3 {
                let g = s * grain;
                runs.push(law_run(
                    case,
                    r,
                    (4500.0, 0.05, 0.2),
                    (g, container, bed),
                    ratio(g),
                ));
                runs.push(law_run(
                    case + 2,
                    r,
                    (4500.0, 0.05 * s, 0.2),
                    (g, container * s, bed * s),
                    1.0,
                ));
            }
        }
        let x = analyse_runs(runs, None).expect("runs");
        for (k, law) in LAW_EXPONENTS.iter().enumerate() {
            let e = x.exponents[k].estimate.expect("fit");
            assert!((e - law).abs() < 0.01, "main set, exponent {k}: {e}");
        }
        // d / H^(1/3) takes (D/d)^0.3 a little under 0.3 (H grows with d).
        // Case 16 (4500 kg/m^3, 5 cm, h = 0.2 m on the main grains) heads both series.
        assert_eq!(x.fixed_projectile_cases, vec![16, 27, 28]);
        assert_eq!(x.matched_ratio_cases, vec![16, 29, 30]);
        let e = x.grain_ratio_exponent.estimate.expect("ratio fit");
        assert!((0.25..0.3).contains(&e), "ratio exponent {e}");
        let fixed = row_of(&x, "against D/d at a fixed projectile");
        assert_eq!(fixed.verdict, Verdict::Differs, "{fixed:?}");
        assert!(fixed.what.contains("D/d 5.6-11.1"), "{fixed:?}");
        assert!(fixed.why.contains("not reached"), "{fixed:?}");
        let e = x.matched_size_exponent.estimate.expect("matched fit");
        assert!((e - 2.0 / 3.0).abs() < 1e-3, "matched exponent {e}");
        let matched = row_of(&x, "at matched D/d = 11.1");
        assert_eq!(matched.verdict, Verdict::Agrees, "{matched:?}");
        // Without the series, both rows say so.
        let x = analyse_runs(law_runs(), None).expect("runs");
        for what in ["at a fixed projectile", "at matched D/d"] {
            assert_eq!(row_of(&x, what).verdict, Verdict::NotSupported);
        }
    }

    fn row_of(x: &ImpactLaws, what: &str) -> LawRow {
        x.rows
            .iter()
            .find(|r| r.what.contains(what))
            .unwrap_or_else(|| panic!("no row {what}: {:?}", x.rows))
            .clone()
    }

    #[test]
    fn an_exponent_against_zero_decides_both_ways() {
        let b = |lo: f64, hi: f64| Boot {
            estimate: Some(0.5 * (lo + hi)),
            ci: Some((lo, hi)),
            defined: 1.0,
            resamples: 2000,
            ..Boot::default()
        };
        assert_eq!(judge_zero(&b(-0.05, 0.08), 0.1).0, Verdict::Agrees);
        assert_eq!(judge_zero(&b(0.21, 0.25), 0.1).0, Verdict::Differs);
        assert_eq!(judge_zero(&b(-0.3, -0.15), 0.1).0, Verdict::Differs);
        assert_eq!(judge_zero(&b(0.05, 0.2), 0.1).0, Verdict::CannotTell);
    }

    #[test]
    fn same_within_decides_both_ways() {
        let a = [0.090, 0.091, 0.092];
        assert_eq!(
            same_within(&a, &[0.0905, 0.0912, 0.0915], 0.05).0,
            Verdict::Agrees
        );
        assert_eq!(
            same_within(&a, &[0.070, 0.071, 0.072], 0.05).0,
            Verdict::Differs
        );
        assert_eq!(
            same_within(&a, &[0.05, 0.09, 0.13], 0.05).0,
            Verdict::CannotTell
        );
    }
}
