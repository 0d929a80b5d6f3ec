//! The coverage of the intervals the verdicts read, measured rather than assumed
//! (`sandbag coverage`). Synthetic thickness studies with a known truth are drawn with the
//! noise of our own realisations: each case's values are the truth times (1 + r), r drawn
//! from the relative residuals of real bed realisations at the nearest thickness (the pool,
//! heavy tails included: `Pool`). Each synthetic study is then analysed by the study's own
//! code (`Stat`, `uncertainty::thickness_uncertainty`), and an interval covers when it holds
//! the truth: for a mean's interval the true mean, for a derived statistic (H_c, plateaus, the
//! crossing, a fit's slope) that statistic of the true case means, and for a prediction
//! interval (what a single published run is set against) a new, independent draw of one
//! realisation (of one case, or of a whole one-realisation study).
//!
//! Beside the coverage: the rate at which `realisations = "auto"`, which adds realisations
//! while a row cannot tell, decides a row wrongly (`AutoRow`), at the least favourable truth.
//!
//! Every draw has its own seed (the study's seed, N and the draw's index), so the table is the
//! same bits for any thread count.

use crate::output::run_folder::Summary;
use crate::setup::scenario::Scenario;
use crate::study::analysis::{AnalysisKeys, CaseMetrics, PeakAt, thickness_analysis};
use crate::study::stats::{Boot, Stat, Verdict, judge, mean_sd, wilson};
use crate::study::uncertainty::{change_point, thickness_uncertainty, trend_uncertainty};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::Serialize;

mod laws;

/// The built-in pool: the sensitivity study of 2026-12-16 (90 cases of 3 realisations at
/// 0.8, 2, 3, 5 and 8 cm), as `tools/residual_pool.py` writes it, then the `law_*` lines of
/// the impact-laws study of 2026-12-25 (51 drops, 17 cases of 3 realisations:
/// `tools/residual_pool.py --laws`).
const BUILTIN_POOL: &str = include_str!("../../../data/coverage-pool.csv");

/// Relative residuals of one quantity at one thickness.
#[derive(Debug, Clone)]
struct PoolGroup {
    quantity: String,
    thickness_m: f64,
    residuals: Vec<f64>,
    /// The mean of 1 + r over the residuals once each is cut at `FLOOR` (a force stays
    /// positive): the true mean of a value drawn as truth x (1 + r).
    mean_factor: f64,
}

/// The smallest 1 + r drawn: a force or depth stays positive.
const FLOOR: f64 = 0.02;

/// Relative residuals of real realisations, by quantity and thickness.
#[derive(Debug, Clone)]
pub struct Pool {
    groups: Vec<PoolGroup>,
    /// Where it came from, for the table's header.
    pub source: String,
}

impl Pool {
    pub fn builtin() -> Pool {
        Pool::parse(
            BUILTIN_POOL,
            "the sensitivity study's realisations (results/sensitivity-2026-12-16); the impact-laws study's drops (results/impact-laws-2026-12-25)",
        )
        .expect("the built-in pool parses")
    }

    /// From `quantity,thickness_m,case,value` lines (`tools/residual_pool.py`): each case's
    /// values become relative residuals about its mean, scaled by sqrt(n / (n - 1)) so that
    /// their spread is the unbiased one (a residual about a mean of n is sqrt((n-1)/n) of the
    /// noise). Cases of one value, or of a zero mean, give none.
    pub fn parse(text: &str, source: &str) -> Result<Pool, String> {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        if header.trim() != "quantity,thickness_m,case,value" {
            return Err(format!(
                "{source}: the first line must be 'quantity,thickness_m,case,value' (tools/residual_pool.py writes it), not '{header}'"
            ));
        }
        let mut cases: Vec<((String, u64, String), Vec<f64>)> = Vec::new();
        for (k, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            let bad = || {
                format!(
                    "{source}, line {}: '{line}' is not quantity,thickness_m,case,value",
                    k + 2
                )
            };
            if f.len() != 4 {
                return Err(bad());
            }
            let h: f64 = f[1].trim().parse().map_err(|_| bad())?;
            let v: f64 = f[3].trim().parse().map_err(|_| bad())?;
            if !h.is_finite() || !v.is_finite() || h < 0.0 {
                return Err(bad());
            }
            let key = (
                f[0].trim().to_string(),
                h.to_bits(),
                f[2].trim().to_string(),
            );
            match cases.iter_mut().find(|c| c.0 == key) {
                Some(c) => c.1.push(v),
                None => cases.push((key, vec![v])),
            }
        }
        let mut groups: Vec<PoolGroup> = Vec::new();
        for ((q, h, _), v) in cases {
            let (m, _) = mean_sd(&v);
            if v.len() < 2 || m <= 0.0 {
                continue;
            }
            let n = v.len() as f64;
            let scale = (n / (n - 1.0)).sqrt();
            let h = f64::from_bits(h);
            let r = v.iter().map(|x| scale * (x / m - 1.0));
            match groups
                .iter_mut()
                .find(|g| g.quantity == q && g.thickness_m == h)
            {
                Some(g) => g.residuals.extend(r),
                None => groups.push(PoolGroup {
                    quantity: q,
                    thickness_m: h,
                    residuals: r.collect(),
                    mean_factor: 1.0,
                }),
            }
        }
        groups.retain(|g| g.residuals.iter().any(|r| *r != 0.0));
        for g in &mut groups {
            g.mean_factor = g
                .residuals
                .iter()
                .map(|r| (1.0 + r).max(FLOOR))
                .sum::<f64>()
                / g.residuals.len() as f64;
        }
        if groups.is_empty() {
            return Err(format!(
                "{source}: no case with two or more realisations of a positive mean"
            ));
        }
        Ok(Pool {
            groups,
            source: source.to_string(),
        })
    }

    /// Whether the pool holds residuals of `quantity`.
    fn has(&self, quantity: &str) -> bool {
        self.groups.iter().any(|g| g.quantity == quantity)
    }

    /// The residuals of `quantity` at the thickness nearest `h` (any, if none of that name).
    fn group(&self, quantity: &str, h: f64) -> &PoolGroup {
        let of: Vec<&PoolGroup> = self
            .groups
            .iter()
            .filter(|g| g.quantity == quantity)
            .collect();
        let of = if of.is_empty() {
            self.groups.iter().collect()
        } else {
            of
        };
        of.into_iter()
            .min_by(|a, b| {
                (a.thickness_m - h)
                    .abs()
                    .total_cmp(&(b.thickness_m - h).abs())
            })
            .expect("a pool holds a group")
    }

    /// One value of a quantity whose truth is `truth` at `h`.
    fn draw(&self, quantity: &str, h: f64, truth: f64, rng: &mut Pcg64) -> f64 {
        let g = self.group(quantity, h);
        let r = g.residuals[rng.random_range(0..g.residuals.len())];
        truth * (1.0 + r).max(FLOOR)
    }

    /// The true mean of `quantity` drawn about `truth` at `h`.
    fn mean(&self, quantity: &str, h: f64, truth: f64) -> f64 {
        truth * self.group(quantity, h).mean_factor
    }
}

/// The synthetic study's thicknesses: the built-in thickness study's (m).
const THICKNESSES: [f64; 21] = [
    0.0, 0.004, 0.005, 0.0075, 0.008, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.0225, 0.025, 0.0275,
    0.03, 0.035, 0.04, 0.045, 0.05, 0.06, 0.07, 0.08,
];

/// The bare plate's peak (N): no bed, no noise.
const P0_N: f64 = 13_480.0;

/// The synthetic truth, shaped like our thickness study: the stress wave P_b decays to a
/// plateau of 0.72 kN, the direct hit P_a falls with H (the projectile reaches the plate of
/// every bed), the travel between the peaks grows as 0.91 H - 0.32 cm.
fn curve(h: f64) -> (f64, f64, f64) {
    let p_b = 720.0 + 2_600.0 * (-h / 0.005).exp();
    let p_a = 11_000.0 * (-h / 0.012).exp();
    let ds = (0.91 * h - 0.0032).max(0.0005);
    (p_a, p_b, ds)
}

/// Realisation `j` of case `k`, whose swept key holds `value`, from the template.
fn synthetic_row(
    template: &CaseMetrics,
    k: usize,
    j: usize,
    (key, value): (&str, f64),
) -> CaseMetrics {
    let mut r = template.clone();
    r.case = k;
    r.realisation = j;
    r.seed = j as u64 + 1;
    r.values = vec![(key.into(), value.to_string())];
    r
}

/// One realisation of every case (`rng` drawn in case order), as the study's rows.
fn study_rows(
    pool: &Pool,
    template: &CaseMetrics,
    n: usize,
    rng: &mut Pcg64,
    exact: bool,
) -> Vec<CaseMetrics> {
    let mut rows = Vec::with_capacity(THICKNESSES.len() * n);
    for (k, &h) in THICKNESSES.iter().enumerate() {
        for j in 0..n {
            let mut r = synthetic_row(template, k, j, ("bed.thickness", h));
            r.bed_thickness_target_m = h;
            if h == 0.0 {
                r.max_peak_n = P0_N;
                r.p_a = Some(peak(P0_N));
                r.p_b = None;
            } else {
                let (a, b, ds) = curve(h);
                let (a, b, ds) = if exact {
                    (
                        pool.mean("max_peak_N", h, a),
                        pool.mean("P_b_N", h, b),
                        pool.mean("crater_depth_m", h, ds),
                    )
                } else {
                    (
                        pool.draw("max_peak_N", h, a, rng),
                        pool.draw("P_b_N", h, b, rng),
                        pool.draw("crater_depth_m", h, ds, rng),
                    )
                };
                r.p_a = Some(peak(a));
                r.p_b = Some(peak(b));
                r.max_peak_n = if exact {
                    // The mean of the larger of two noisy peaks is not the larger mean.
                    let (ta, tb, _) = curve(h);
                    let m = 20_000;
                    (0..m)
                        .map(|_| {
                            pool.draw("max_peak_N", h, ta, rng)
                                .max(pool.draw("P_b_N", h, tb, rng))
                        })
                        .sum::<f64>()
                        / m as f64
                } else {
                    a.max(b)
                };
                r.peak_ds_m = Some(ds);
                r.peak_dt_s = Some(1e-3 * (5.43 * 100.0 * h - 4.65).max(0.5));
            }
            rows.push(r);
        }
    }
    rows
}

/// A synthetic factor study (a friction sweep, as the factor studies read one): the levels
/// of the factor, in `CaseMetrics::friction`.
const FACTOR: [f64; 8] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];

/// A falling trend with two bumps, so that the Spearman correlation of the true means is
/// inside (-1, 1) (-0.952), where an interval can miss it on either side.
const TREND_TRUTH: [f64; 8] = [
    1800.0, 1650.0, 1700.0, 1450.0, 1300.0, 1350.0, 1100.0, 1000.0,
];

/// A level that turns into a rise at 0.35 (the shape of the crater's change point in C0).
fn change_truth(x: f64) -> f64 {
    if x < 0.35 {
        1500.0
    } else {
        1500.0 + 4000.0 * (x - 0.35)
    }
}

/// One realisation of every level of a factor study: the largest force's truth `truth[k]`
/// times (1 + r), r drawn from the pool's residuals of the largest force on the 8 cm bed (the
/// factor studies' bed); or, `exact`, the mean of that.
fn factor_rows(
    pool: &Pool,
    template: &CaseMetrics,
    truth: &[f64],
    n: usize,
    rng: &mut Pcg64,
    exact: bool,
) -> Vec<CaseMetrics> {
    let mut rows = Vec::with_capacity(FACTOR.len() * n);
    for (k, (&x, &y)) in FACTOR.iter().zip(truth).enumerate() {
        for j in 0..n {
            let mut r = synthetic_row(template, k, j, ("material.friction", x));
            r.friction = x;
            r.max_peak_n = if exact {
                pool.mean("max_peak_N", 0.08, y)
            } else {
                pool.draw("max_peak_N", 0.08, y, rng)
            };
            rows.push(r);
        }
    }
    rows
}

fn factor_x(r: &CaseMetrics) -> f64 {
    r.friction
}

fn factor_y(r: &CaseMetrics) -> f64 {
    r.max_peak_n
}

/// The factor studies' statistics of one set of rows: the trend's Spearman and slope, and the
/// change point's place (as `uncertainty::trend_uncertainty` and `change_point` read them).
fn factor_truths(pool: &Pool, template: &CaseMetrics) -> [Option<f64>; 3] {
    let mut rng = Pcg64::seed_from_u64(0);
    let change: Vec<f64> = FACTOR.iter().map(|&x| change_truth(x)).collect();
    let pts = |rows: &[CaseMetrics]| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (factor_x(r), factor_y(r))).collect()
    };
    let t = crate::study::analysis::trend(&pts(&factor_rows(
        pool,
        template,
        &TREND_TRUTH,
        1,
        &mut rng,
        true,
    )));
    let c = crate::study::analysis::broken_fit(&pts(&factor_rows(
        pool, template, &change, 1, &mut rng, true,
    )));
    [
        t.map(|t| t.spearman),
        t.map(|t| t.slope),
        c.map(|c| c.break_x),
    ]
}

fn peak(f: f64) -> PeakAt {
    PeakAt {
        force_n: f,
        time_s: 0.06,
        projectile_z_m: 0.03,
        projectile_bottom_m: 0.001,
        projectile_force_n: f,
    }
}

/// A row of the coverage table: how often an interval held its truth.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub statistic: &'static str,
    /// What the interval is, and what it must hold.
    pub interval: &'static str,
    pub n: usize,
    pub draws: usize,
    /// Draws where the statistic and its interval were defined.
    pub defined: usize,
    pub covered: usize,
}

impl Row {
    pub fn coverage(&self) -> f64 {
        self.covered as f64 / self.defined.max(1) as f64
    }
    /// The Wilson 95 % interval of the coverage itself.
    pub fn coverage_ci(&self) -> (f64, f64) {
        wilson(self.covered, self.defined)
    }
}

/// The rate at which a rule decides a row wrongly, at one truth.
#[derive(Debug, Clone, Serialize)]
pub struct AutoRow {
    pub rule: String,
    pub truth: &'static str,
    pub draws: usize,
    pub wrong: usize,
    /// Realisations per draw at the end, on average.
    pub mean_n: f64,
}

impl AutoRow {
    pub fn rate(&self) -> f64 {
        self.wrong as f64 / self.draws.max(1) as f64
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Coverage {
    pub pool: String,
    pub draws: usize,
    pub rows: Vec<Row>,
    pub auto: Vec<AutoRow>,
}

/// What one draw's intervals held, statistic by statistic (index into `STATISTICS`).
type Held = Vec<Option<bool>>;

/// The statistics and interval methods the table measures, in its order.
const STATISTICS: [(&str, &str); 24] = [
    (
        "max peak at 0.8 cm",
        "Student-t of the mean (linear): true mean",
    ),
    (
        "max peak at 0.8 cm",
        "Student-t of the mean (log scale, used): true mean",
    ),
    (
        "max peak at 0.8 cm",
        "percentile bootstrap of the mean (before): true mean",
    ),
    (
        "max peak at 0.8 cm",
        "t-calibrated bootstrap of the mean: true mean",
    ),
    ("max peak at 0.8 cm", "prediction, linear: a new run"),
    (
        "max peak at 0.8 cm",
        "prediction, log scale (used): a new run",
    ),
    (
        "max peak at 0.8 cm",
        "mean's interval (log scale): a new run (the old comparison)",
    ),
    (
        "H_c of the max peak",
        "percentile bootstrap (before): H_c of the true means",
    ),
    (
        "H_c of the max peak",
        "t-calibrated bootstrap (used): H_c of the true means",
    ),
    (
        "plateau of P_b",
        "percentile bootstrap (before): of the true means",
    ),
    (
        "plateau of P_b",
        "t-calibrated bootstrap (used): of the true means",
    ),
    (
        "plateau of P_b",
        "t-calibrated prediction (used): a one-run study's",
    ),
    (
        "dS slope (Fig. 7a)",
        "percentile bootstrap (before): of the true means",
    ),
    (
        "dS slope (Fig. 7a)",
        "t-calibrated bootstrap (used): of the true means",
    ),
    (
        "dS slope (Fig. 7a)",
        "t-calibrated prediction (used): a one-run study's",
    ),
    (
        "P_a = P_b crossing",
        "t-calibrated bootstrap (used): of the true means",
    ),
    (
        "P_a = P_b crossing",
        "t-calibrated prediction (used): a one-run study's",
    ),
    (
        "lambda beyond H_c",
        "t-calibrated bootstrap: of the true means",
    ),
    (
        "lambda beyond H_c",
        "t-calibrated prediction (used): a one-run study's",
    ),
    (
        "Spearman of a factor trend",
        "percentile bootstrap: of the true means",
    ),
    (
        "Spearman of a factor trend",
        "t-calibrated bootstrap (used): of the true means",
    ),
    (
        "slope of a factor trend",
        "t-calibrated bootstrap (used): of the true means",
    ),
    (
        "change point of a factor trend",
        "percentile bootstrap: of the true means",
    ),
    (
        "change point of a factor trend",
        "t-calibrated bootstrap (used): of the true means",
    ),
];

fn holds(iv: Option<(f64, f64)>, x: Option<f64>) -> Option<bool> {
    match (iv, x) {
        (Some((a, b)), Some(x)) if x.is_finite() => Some(a <= x && x <= b),
        _ => None,
    }
}

/// The statistics of one study's rows (as a thickness study of one realisation would read
/// them): P_b's plateau, the dS slope, the crossing, lambda beyond H_c.
fn one_run_stats(rows: &[CaseMetrics], keys: &AnalysisKeys) -> [Option<f64>; 4] {
    let t = thickness_analysis(rows, keys);
    let t = t.as_ref();
    [
        t.map(|t| t.p_b.plateau_n),
        t.and_then(|t| t.ds_fit.map(|f| f.slope)),
        t.and_then(|t| t.equal_peaks_h_m),
        t.and_then(|t| t.lambda_beyond_h_c),
    ]
}

/// One synthetic study of `n` realisations per case: which intervals held their truths.
fn one_draw(
    pool: &Pool,
    template: &CaseMetrics,
    (truth, truth_at_0_8, factor): (&[Option<f64>; 5], f64, &[Option<f64>; 3]),
    n: usize,
    seed: u64,
) -> Held {
    let keys = AnalysisKeys::default();
    let mut rng = Pcg64::seed_from_u64(seed);
    let rows = study_rows(pool, template, n, &mut rng, false);
    let at = THICKNESSES
        .iter()
        .position(|h| *h == 0.008)
        .expect("0.8 cm");
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.case == at)
        .map(|r| r.max_peak_n)
        .collect();
    let true_mean = truth_at_0_8;
    let lin = Stat::of(&v).expect("values");
    let pos = Stat::of_positive(&v).expect("values");
    let g = vec![v.clone()];
    let b = crate::study::stats::bootstrap(&g, 1, seed ^ 0x5eed, |g| {
        vec![Some(g[0].iter().sum::<f64>() / g[0].len() as f64)]
    })[0];
    // A new run of the 0.8 cm bed, and a whole new one-realisation study.
    let new_run = {
        let (a, bb, _) = curve(0.008);
        pool.draw("max_peak_N", 0.008, a, &mut rng)
            .max(pool.draw("P_b_N", 0.008, bb, &mut rng))
    };
    let one = one_run_stats(&study_rows(pool, template, 1, &mut rng, false), &keys);
    let u = thickness_uncertainty(&rows, &keys);
    let boot = |b: &Boot| (b.percentile, b.ci, b.pi);
    let (hc_p, hc_t, _) = boot(&u.h_c_m);
    let (pl_p, pl_t, pl_pi) = boot(&u.p_b_plateau_n);
    let (ds_p, ds_t, ds_pi) = boot(&u.ds_slope);
    let (_, eq_t, eq_pi) = boot(&u.equal_peaks_h_m);
    let (_, lb_t, lb_pi) = boot(&u.lambda_beyond_h_c);
    // The factor studies' statistics, on synthetic sweeps of their own (drawn after the rest,
    // so that the thickness study's draws are those they were).
    let trend_rows = factor_rows(pool, template, &TREND_TRUTH, n, &mut rng, false);
    let tu = trend_uncertainty(&trend_rows, factor_x, factor_y);
    let change: Vec<f64> = FACTOR.iter().map(|&x| change_truth(x)).collect();
    let change_rows = factor_rows(pool, template, &change, n, &mut rng, false);
    let cp = change_point(&change_rows, factor_x, factor_y);
    vec![
        holds(lin.ci, Some(true_mean)),
        holds(pos.ci, Some(true_mean)),
        holds(b.percentile, Some(true_mean)),
        holds(b.ci, Some(true_mean)),
        holds(lin.pi, Some(new_run)),
        holds(pos.pi, Some(new_run)),
        holds(pos.ci, Some(new_run)),
        holds(hc_p, truth[0]),
        holds(hc_t, truth[0]),
        holds(pl_p, truth[1]),
        holds(pl_t, truth[1]),
        holds(pl_pi, one[0]),
        holds(ds_p, truth[2]),
        holds(ds_t, truth[2]),
        holds(ds_pi, one[1]),
        holds(eq_t, truth[3]),
        holds(eq_pi, one[2]),
        holds(lb_t, truth[4]),
        holds(lb_pi, one[3]),
        holds(tu.spearman.percentile, factor[0]),
        holds(tu.spearman.ci, factor[0]),
        holds(tu.slope.ci, factor[1]),
        holds(cp.at.percentile, factor[2]),
        holds(cp.at.ci, factor[2]),
    ]
}

/// The statistics of the true case means: H_c of the max peak, P_b's plateau, the dS slope,
/// the crossing, lambda beyond H_c; and the true mean of the max peak at 0.8 cm.
fn true_stats(pool: &Pool, template: &CaseMetrics) -> ([Option<f64>; 5], f64) {
    let mut rng = Pcg64::seed_from_u64(0);
    let rows = study_rows(pool, template, 1, &mut rng, true);
    let t = thickness_analysis(&rows, &AnalysisKeys::default());
    let t = t.as_ref();
    let at = rows
        .iter()
        .find(|r| r.bed_thickness_target_m == 0.008)
        .map_or(f64::NAN, |r| r.max_peak_n);
    (
        [
            t.and_then(|t| t.h_c_m),
            t.map(|t| t.p_b.plateau_n),
            t.and_then(|t| t.ds_fit.map(|f| f.slope)),
            t.and_then(|t| t.equal_peaks_h_m),
            t.and_then(|t| t.lambda_beyond_h_c),
        ],
        at,
    )
}

/// A synthetic row's template: the paper's scenario, a bed at rest.
fn template() -> CaseMetrics {
    let mut r = CaseMetrics::new(
        0,
        vec![],
        &Scenario::paper(),
        &Summary {
            end_reason: crate::run::drop::RunEnd::Rest,
            reached_plate: true,
            ..Default::default()
        },
        &[],
        &AnalysisKeys::default(),
    );
    r.bed_at_rest = Some(true);
    r
}

/// The rule of `realisations = "auto"` on one case's mean against a reference, judged by
/// equivalence (`stats::judge`) at each look with intervals at `level`: start at `start`,
/// add `step` while it cannot tell, up to `cap`. Returns the final verdict and N.
fn auto_rule(
    pool: &Pool,
    truth: f64,
    reference: f64,
    tol: f64,
    level: f64,
    (start, step, cap): (usize, usize, usize),
    rng: &mut Pcg64,
) -> (Verdict, usize) {
    let mut v: Vec<f64> = (0..start)
        .map(|_| pool.draw("max_peak_N", 0.02, truth, rng))
        .collect();
    loop {
        let ci = crate::study::stats::at_level(level, || Stat::of_positive(&v).and_then(|s| s.ci));
        let (verdict, _) = judge(mean_sd(&v).0, ci, reference, tol);
        if verdict.decided() || v.len() >= cap {
            return (verdict, v.len());
        }
        for _ in 0..step.min(cap - v.len()) {
            v.push(pool.draw("max_peak_N", 0.02, truth, rng));
        }
    }
}

/// The auto rule's wrong decisions at three truths, against a reference of 2 kN with the
/// peak rows' 10 % tolerance: on the tolerance's edge (any decision is wrong: the truth is
/// neither inside nor outside), inside (differs is wrong) and outside by twice the tolerance
/// (agrees is wrong); each with 95 % intervals at every look (the rule before) and with the
/// level split over the looks (Bonferroni: 1 - 0.05/K for K looks, what a sequential rule
/// needs to keep its error at 5 %).
fn auto_rows(pool: &Pool, draws: usize, seed: u64) -> Vec<AutoRow> {
    let (start, step, cap): (usize, usize, usize) = (3, crate::study::auto::STEP, 9);
    let looks = 1 + (cap - start).div_ceil(step);
    let reference = 2_000.0;
    let tol = 0.10;
    let mut out = Vec::new();
    for (rule, level) in [
        ("95 % at every look (before)".to_string(), 0.95),
        (
            format!("1 - 0.05/{looks} at each of {looks} looks (Bonferroni)"),
            1.0 - 0.05 / looks as f64,
        ),
    ] {
        for (truth_name, truth, wrong) in [
            (
                "on the tolerance's edge (+10 %)",
                reference * 1.1,
                (|v: Verdict| matches!(v, Verdict::Agrees | Verdict::Differs))
                    as fn(Verdict) -> bool,
            ),
            ("at the reference", reference, |v: Verdict| {
                v == Verdict::Differs
            }),
            (
                "twice the tolerance away (+20 %)",
                reference * 1.2,
                |v: Verdict| v == Verdict::Agrees,
            ),
        ] {
            // The pool's mean factor moves the truth: draw about the value whose true mean is
            // the one named.
            let about = truth / pool.group("max_peak_N", 0.02).mean_factor;
            let res: Vec<(bool, usize)> = (0..draws)
                .into_par_iter()
                .map(|d| {
                    let mut rng = Pcg64::seed_from_u64(seed ^ (0xa070 + d as u64 * 7919));
                    let (v, n) = auto_rule(
                        pool,
                        about,
                        reference,
                        tol,
                        level,
                        (start, step, cap),
                        &mut rng,
                    );
                    (wrong(v), n)
                })
                .collect();
            out.push(AutoRow {
                rule: rule.clone(),
                truth: truth_name,
                draws,
                wrong: res.iter().filter(|r| r.0).count(),
                mean_n: res.iter().map(|r| r.1 as f64).sum::<f64>() / draws.max(1) as f64,
            });
        }
    }
    out
}

/// The coverage table over `draws` synthetic studies for each N in `ns`, and the auto rule's
/// error. `seed` fixes every draw.
pub fn measure(pool: &Pool, draws: usize, ns: &[usize], seed: u64) -> Coverage {
    let template = template();
    let (truth, at_0_8) = true_stats(pool, &template);
    let factor = factor_truths(pool, &template);
    let laws = laws::Design::new(pool);
    let names: Vec<(&'static str, &'static str)> = STATISTICS
        .iter()
        .copied()
        .chain(laws::statistics())
        .collect();
    let mut rows = Vec::new();
    for &n in ns {
        let held: Vec<Held> = (0..draws)
            .into_par_iter()
            .map(|d| {
                let seed =
                    seed ^ ((n as u64) << 40) ^ (d as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
                let mut h = one_draw(pool, &template, (&truth, at_0_8, &factor), n, seed);
                h.extend(laws.one_draw(n, seed));
                h
            })
            .collect();
        for (k, (statistic, interval)) in names.iter().enumerate() {
            let of: Vec<bool> = held.iter().filter_map(|h| h[k]).collect();
            rows.push(Row {
                statistic,
                interval,
                n,
                draws,
                defined: of.len(),
                covered: of.iter().filter(|x| **x).count(),
            });
        }
    }
    Coverage {
        pool: pool.source.clone(),
        draws,
        rows,
        auto: auto_rows(pool, draws, seed),
    }
}

impl Coverage {
    /// The tables in Markdown, as docs/validation.md holds them.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Coverage of the 95 % intervals in {} synthetic studies per N (noise: {}):\n\n| statistic | interval: what it must hold | N | defined | coverage [95 % interval] |\n|---|---|---|---|---|\n",
            self.draws, self.pool
        );
        for r in &self.rows {
            let (a, b) = r.coverage_ci();
            s += &format!(
                "| {} | {} | {} | {} | {:.1} % [{:.1}, {:.1}] |\n",
                r.statistic,
                r.interval,
                r.n,
                r.defined,
                100.0 * r.coverage(),
                100.0 * a,
                100.0 * b
            );
        }
        s += "\nrealisations = \"auto\" (3 beds, 2 more while the row cannot tell, up to 9) on one case's mean against 2 kN, tolerance 10 %:\n\n| rule | truth | wrongly decided | mean N at the end |\n|---|---|---|---|\n";
        for a in &self.auto {
            s += &format!(
                "| {} | {} | {:.1} % ({} of {}) | {:.1} |\n",
                a.rule,
                a.truth,
                100.0 * a.rate(),
                a.wrong,
                a.draws,
                a.mean_n
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_intervals_used_cover_and_the_percentile_bootstrap_does_not() {
        // A small draw (the docs' table is `sandbag coverage`, 1000 draws per N): at N = 3
        // the intervals the verdicts read hold their truth near 95 %, the percentile
        // bootstrap of a mean and the mean's interval set against one run do not.
        let c = measure(&Pool::builtin(), 120, &[3], 7);
        let cov = |stat: &str, iv: &str| {
            let r = c
                .rows
                .iter()
                .find(|r| r.statistic == stat && r.interval.starts_with(iv))
                .unwrap_or_else(|| panic!("no row {stat} / {iv}"));
            assert!(r.defined >= 100, "{r:?}");
            r.coverage()
        };
        for (stat, iv) in [
            ("max peak at 0.8 cm", "Student-t of the mean (log scale"),
            ("max peak at 0.8 cm", "t-calibrated bootstrap of the mean"),
            ("max peak at 0.8 cm", "prediction, log scale"),
            ("H_c of the max peak", "t-calibrated bootstrap"),
            ("plateau of P_b", "t-calibrated prediction"),
            ("dS slope (Fig. 7a)", "t-calibrated prediction"),
            ("lambda beyond H_c", "t-calibrated prediction"),
            ("Spearman of a factor trend", "t-calibrated bootstrap"),
            ("slope of a factor trend", "t-calibrated bootstrap"),
            ("change point of a factor trend", "t-calibrated bootstrap"),
        ] {
            let x = cov(stat, iv);
            assert!((0.88..=1.0).contains(&x), "{stat} / {iv}: {x}");
        }
        // The impact-laws study's statistics, on synthetic drops of its own cases with the
        // noise of its own realisations (`laws`): every interval a row reads.
        let laws: Vec<&Row> = c
            .rows
            .iter()
            .filter(|r| r.interval.starts_with("impact laws, t-calibrated"))
            .collect();
        assert_eq!(laws.len(), 13);
        for r in laws {
            assert!(r.defined >= 100, "{r:?}");
            assert!((0.88..=1.0).contains(&r.coverage()), "{r:?}");
        }
        // A Spearman correlation of noisy means is pulled towards 0: the percentile interval,
        // centred on it, misses a strong true trend far more often than 5 %.
        assert!(cov("Spearman of a factor trend", "percentile bootstrap") < 0.85);
        assert!(cov("max peak at 0.8 cm", "percentile bootstrap") < 0.85);
        assert!(
            cov(
                "max peak at 0.8 cm",
                "mean's interval (log scale): a new run"
            ) < 0.90
        );
        // The auto rule with its level split over the looks errs less at the tolerance's
        // edge than the rule with 95 % at every look.
        let edge = |rule: &str| {
            c.auto
                .iter()
                .find(|a| a.rule.starts_with(rule) && a.truth.starts_with("on the"))
                .unwrap()
                .rate()
        };
        assert!(edge("1 - 0.05") <= edge("95 %"), "{:?}", c.auto);
        assert!(edge("1 - 0.05") <= 0.05, "{:?}", c.auto);
        // The same seed, the same table; the Markdown names every row.
        let again = measure(&Pool::builtin(), 120, &[3], 7);
        assert_eq!(c.markdown(), again.markdown());
        assert_eq!(c.markdown().matches("\n| max peak at 0.8 cm").count(), 7);
    }

    #[test]
    fn a_pool_is_refused_naming_what_is_wrong() {
        assert!(
            Pool::parse("a,b\n", "p.csv")
                .unwrap_err()
                .contains("first line")
        );
        let e = Pool::parse("quantity,thickness_m,case,value\nP_b_N,x,0,1\n", "p.csv").unwrap_err();
        assert!(e.contains("p.csv, line 2"), "{e}");
        let e =
            Pool::parse("quantity,thickness_m,case,value\nP_b_N,0.02,0,1\n", "p.csv").unwrap_err();
        assert!(e.contains("no case with two"), "{e}");
        // Two realisations of one case: residuals -+ sqrt(2) x 1/3 about a mean of 3.
        let p = Pool::parse(
            "quantity,thickness_m,case,value\nP_b_N,0.02,0,2\nP_b_N,0.02,0,4\n",
            "p.csv",
        )
        .unwrap();
        let g = p.group("P_b_N", 0.05);
        let s = 2f64.sqrt() / 3.0;
        assert!((g.residuals[0] + s).abs() < 1e-12 && (g.residuals[1] - s).abs() < 1e-12);
    }
}
