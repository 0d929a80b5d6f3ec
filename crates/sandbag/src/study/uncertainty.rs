//! The uncertainty of a study's conclusions that are not means of one case: the critical
//! thickness, the crossing of the peaks, the Fig. 7 fits and the trends, each with a
//! t-calibrated stratified bootstrap interval over the bed realisations of every case
//! (`stats::bootstrap`: every resample redraws each case's realisations, averages them, and
//! does the study's analysis again on those means; the resamples give the standard error,
//! Student's t at the Welch-Satterthwaite degrees of freedom the quantile), and the interval
//! of one realisation's study beside it (`Boot::pi`), what the paper's single runs are set
//! against.

use crate::study::analysis::{
    AnalysisKeys, CaseMetrics, case_groups, mean_of, points, thickness_analysis, trend,
};
use crate::study::stats::{Boot, bootstrap};
use serde::Serialize;

/// Seed of the resampling (any fixed number: the intervals are then the same bits each time
/// a study is collected).
const SEED: u64 = 2016;

/// The thickness study's conclusions with their intervals. Lengths in m except where the
/// name says cm (the fits are in the paper's units: cm and ms).
#[derive(Debug, Clone, Serialize)]
pub struct ThicknessUncertainty {
    pub h_c_m: Boot,
    pub lambda_beyond_h_c: Boot,
    pub equal_peaks_h_m: Boot,
    pub ds_slope: Boot,
    pub ds_intercept_cm: Boot,
    pub dt_break_cm: Boot,
    pub dt_lower_slope: Boot,
    pub dt_lower_intercept_ms: Boot,
    pub dt_upper_slope: Boot,
    pub dt_upper_intercept_ms: Boot,
    /// Spearman's rank correlation of the impact duration with H (beds only).
    pub duration_spearman: Boot,
    /// The plateau of max(P_a, P_b) (N), and the plateau and H_c of P_b alone and of P_a
    /// alone (`ThicknessAnalysis::p_b`, `p_a`).
    pub plateau_n: Boot,
    pub p_b_plateau_n: Boot,
    pub p_b_h_c_m: Boot,
    pub p_a_plateau_n: Boot,
    pub p_a_h_c_m: Boot,
}

/// The runs of each case that did not diverge (cases with none left out).
fn groups(rows: &[CaseMetrics]) -> Vec<Vec<&CaseMetrics>> {
    case_groups(rows)
        .into_iter()
        .map(|g| g.into_iter().filter(|r| !r.diverged).collect::<Vec<_>>())
        .filter(|g| !g.is_empty())
        .collect()
}

fn means(groups: &[Vec<&CaseMetrics>]) -> Vec<CaseMetrics> {
    groups.iter().filter_map(|g| mean_of(g)).collect()
}

pub fn thickness_uncertainty(rows: &[CaseMetrics], keys: &AnalysisKeys) -> ThicknessUncertainty {
    let g = groups(rows);
    let b = bootstrap(&g, 16, SEED, |g| {
        let m = means(g);
        let t = thickness_analysis(&m, keys);
        let dur = points(
            &m.iter()
                .filter(|r| r.bed_thickness_target_m > 0.0)
                .cloned()
                .collect::<Vec<_>>(),
            |r| r.bed_thickness_target_m,
            |r| r.impact_duration_s,
        );
        let t = t.as_ref();
        vec![
            t.and_then(|t| t.h_c_m),
            t.and_then(|t| t.lambda_beyond_h_c),
            t.and_then(|t| t.equal_peaks_h_m),
            t.and_then(|t| t.ds_fit.map(|f| f.slope)),
            t.and_then(|t| t.ds_fit.map(|f| f.intercept)),
            t.and_then(|t| t.dt_fit.map(|f| f.break_x)),
            t.and_then(|t| t.dt_fit.map(|f| f.lower.slope)),
            t.and_then(|t| t.dt_fit.map(|f| f.lower.intercept)),
            t.and_then(|t| t.dt_fit.map(|f| f.upper.slope)),
            t.and_then(|t| t.dt_fit.map(|f| f.upper.intercept)),
            trend(&dur).map(|t| t.spearman),
            t.map(|t| t.plateau_n),
            t.map(|t| t.p_b.plateau_n),
            t.and_then(|t| t.p_b.h_c_m),
            t.map(|t| t.p_a.plateau_n),
            t.and_then(|t| t.p_a.h_c_m),
        ]
    });
    // A thickness or a force is never negative: estimate -+ t se knows no bound.
    let pos = |b: Boot| b.within(0.0, f64::INFINITY);
    ThicknessUncertainty {
        h_c_m: pos(b[0]),
        lambda_beyond_h_c: b[1],
        equal_peaks_h_m: pos(b[2]),
        ds_slope: b[3],
        ds_intercept_cm: b[4],
        dt_break_cm: pos(b[5]),
        dt_lower_slope: b[6],
        dt_lower_intercept_ms: b[7],
        dt_upper_slope: b[8],
        dt_upper_intercept_ms: b[9],
        duration_spearman: b[10].within(-1.0, 1.0),
        plateau_n: pos(b[11]),
        p_b_plateau_n: pos(b[12]),
        p_b_h_c_m: pos(b[13]),
        p_a_plateau_n: pos(b[14]),
        p_a_h_c_m: pos(b[15]),
    }
}

/// A trend of `y` against `x` over the case means: Spearman's rank correlation and the
/// least-squares slope, each with its interval.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TrendUncertainty {
    pub spearman: Boot,
    pub slope: Boot,
}

/// Where a trend of `y` against `x` changes: the break of a two-line fit to the case means
/// (`analysis::broken_fit`), with the slopes on either side, each with its bootstrap interval.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ChangePoint {
    pub at: Boot,
    pub slope_below: Boot,
    pub slope_above: Boot,
}

pub fn change_point(
    rows: &[CaseMetrics],
    x: fn(&CaseMetrics) -> f64,
    y: fn(&CaseMetrics) -> f64,
) -> ChangePoint {
    let g = groups(rows);
    let b = bootstrap(&g, 3, SEED, |g| {
        let f = crate::study::analysis::broken_fit(&points(&means(g), x, y));
        vec![
            f.map(|f| f.break_x),
            f.map(|f| f.lower.slope),
            f.map(|f| f.upper.slope),
        ]
    });
    ChangePoint {
        at: b[0],
        slope_below: b[1],
        slope_above: b[2],
    }
}

pub fn trend_uncertainty(
    rows: &[CaseMetrics],
    x: fn(&CaseMetrics) -> f64,
    y: fn(&CaseMetrics) -> f64,
) -> TrendUncertainty {
    let g = groups(rows);
    let b = bootstrap(&g, 2, SEED, |g| {
        let t = trend(&points(&means(g), x, y));
        vec![t.map(|t| t.spearman), t.map(|t| t.slope)]
    });
    TrendUncertainty {
        spearman: b[0].within(-1.0, 1.0),
        slope: b[1],
    }
}
