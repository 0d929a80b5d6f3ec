//! The paper's reported results (`crate::paper`) beside ours, row by row.

use crate::paper;
use crate::study::analysis::{self, CaseMetrics, Trend, points as pts};
use crate::study::result::{StudyKind, StudyResult};
use serde::Serialize;

/// A row of the comparison with the paper.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub what: String,
    pub paper: String,
    pub ours: String,
    pub verdict: String,
}

fn within(ours: f64, paper: f64, tol: f64) -> String {
    let rel = (ours - paper) / paper;
    if rel.abs() <= tol {
        format!("agrees ({:+.0} %)", 100.0 * rel)
    } else {
        format!("differs ({:+.0} %)", 100.0 * rel)
    }
}

fn same_trend(t: Option<Trend>, paper_sign: f64) -> String {
    match t {
        Some(t) if t.spearman * paper_sign > 0.5 => "agrees".into(),
        Some(t) if t.spearman * paper_sign < -0.5 => "opposite".into(),
        Some(_) => "differs (no clear trend)".into(),
        None => "too few cases".into(),
    }
}

fn trend_text(t: Option<Trend>, unit: &str) -> String {
    t.map_or("-".into(), |t| {
        format!(
            "{} (slope {:.3e} {unit}, Spearman {:+.2})",
            t.words(),
            t.slope,
            t.spearman
        )
    })
}

fn case_by_h(rows: &[CaseMetrics], h: f64) -> Option<&CaseMetrics> {
    rows.iter()
        .find(|r| (r.bed_thickness_target_m - h).abs() < 1e-9)
}

/// The paper's reported results (`crate::paper`) beside ours, for the studies present.
pub fn comparisons(studies: &[StudyResult]) -> Vec<Comparison> {
    let mut out = Vec::new();
    let mut row = |what: &str, paper: &str, ours: String, verdict: String| {
        out.push(Comparison {
            what: what.into(),
            paper: paper.into(),
            ours,
            verdict,
        })
    };
    for s in studies.iter().filter(|s| s.paper_like()) {
        let means = s.means();
        match s.kind() {
            StudyKind::Thickness => {
                let Some(t) = s.thickness() else { continue };
                if let Some(b) = case_by_h(&means, 0.0) {
                    row(
                        "P0, bare plate (Fig. 4)",
                        "13.46 kN",
                        format!("{:.2} kN", b.max_peak_n / 1e3),
                        within(b.max_peak_n, paper::P0_N, 0.02),
                    );
                }
                if let Some(c) = case_by_h(&means, 0.008) {
                    let l = (t.p0_n - c.max_peak_n) / t.p0_n;
                    row(
                        "max peak at H = 0.8 cm (Fig. 5)",
                        "6.73 kN",
                        format!("{:.2} kN", c.max_peak_n / 1e3),
                        within(c.max_peak_n, paper::PEAK_0_8_CM_N, 0.10),
                    );
                    row(
                        "lambda at H = 0.8 cm",
                        "50 %",
                        format!("{:.0} %", 100.0 * l),
                        within(l, paper::LAMBDA_0_8_CM, 0.10),
                    );
                }
                row(
                    "critical thickness H_c (Fig. 6b)",
                    "2.0 cm",
                    t.h_c_m.map_or("none in the range".into(), |h| {
                        format!("{:.2} cm (band ±{:.0} % of P0)", 100.0 * h, 100.0 * t.band)
                    }),
                    t.h_c_m
                        .map_or("differs".into(), |h| within(h, paper::H_C_M, 0.15)),
                );
                row(
                    "lambda beyond H_c",
                    "about 84 %",
                    t.lambda_beyond_h_c
                        .map_or("-".into(), |l| format!("{:.1} %", 100.0 * l)),
                    t.lambda_beyond_h_c
                        .map_or("-".into(), |l| within(l, paper::LAMBDA_BEYOND_H_C, 0.05)),
                );
                row(
                    "P_a = P_b at (Fig. 6a)",
                    "about 1.75 cm",
                    t.equal_peaks_h_m
                        .map_or("no crossing".into(), |h| format!("{:.2} cm", 100.0 * h)),
                    t.equal_peaks_h_m.map_or("differs".into(), |h| {
                        within(h, paper::EQUAL_PEAKS_H_M, 0.15)
                    }),
                );
                row(
                    "dS(H) between the peaks (Fig. 7a), cm",
                    "0.91 H - 0.32",
                    t.ds_fit
                        .map_or("too few cases with both peaks".into(), |f| {
                            format!(
                                "{:.2} H {:+.2} (R² {:.2}, {} cases)",
                                f.slope, f.intercept, f.r2, f.n
                            )
                        }),
                    t.ds_fit.map_or("-".into(), |f| {
                        format!("slope {}", within(f.slope, paper::DS_FIT.0, 0.1))
                    }),
                );
                row(
                    "dt(H) between the peaks (Fig. 7b), ms",
                    "5.43 H - 4.65 below 3.5 cm, 10.36 H - 21.61 above",
                    t.dt_fit
                        .map_or("too few cases with both peaks".into(), |f| {
                            format!(
                                "{:.2} H {:+.2} below {:.2} cm, {:.2} H {:+.2} above",
                                f.lower.slope,
                                f.lower.intercept,
                                f.break_x,
                                f.upper.slope,
                                f.upper.intercept
                            )
                        }),
                    t.dt_fit.map_or("-".into(), |f| {
                        format!("break {}", within(f.break_x, paper::DT_BREAK_CM, 0.15))
                    }),
                );
                row(
                    "projectile reaches the plate (§3.1)",
                    "for H <= 6 cm; stops inside the bed at 8 cm",
                    t.thickest_reaching_plate_m
                        .map_or("never".into(), |h| format!("up to H = {:.1} cm", 100.0 * h)),
                    match t.thickest_reaching_plate_m {
                        Some(h)
                            if (paper::REACHES_PLATE_UP_TO_M - 1e-3
                                ..paper::STOPS_INSIDE_AT_M - 1e-3)
                                .contains(&h) =>
                        {
                            "agrees".into()
                        }
                        _ => "differs".into(),
                    },
                );
                if let Some(c) = case_by_h(&means, 0.07) {
                    row(
                        "H = 7 cm: projectile at the surface (Fig. 13)",
                        "55.8 ms",
                        format!("{:.2} ms", 1e3 * c.contact_time_s),
                        within(c.contact_time_s, paper::SURFACE_AT_7_CM_S, 0.01),
                    );
                    // Times since release depend on the release (the analytic fall from
                    // 0.30 m at 5 m/s ends at 56.8 ms); the delay after contact does not.
                    let delay = c.p_b.map(|p| p.time_s - c.contact_time_s);
                    row(
                        "H = 7 cm: stress-wave peak after surface contact (Fig. 13: 55.8 to 57.2 ms)",
                        "1.4 ms",
                        delay.map_or("no P_b".into(), |d| {
                            format!(
                                "{:.2} ms (P_b at {:.2} ms; the maximum, P_a, at {:.2} ms)",
                                1e3 * d,
                                1e3 * (d + c.contact_time_s),
                                1e3 * c.max_peak_time_s
                            )
                        }),
                        delay.map_or("differs".into(), |d| {
                            within(d, paper::STRESS_PEAK_DELAY_7_CM_S, 0.15)
                        }),
                    );
                }
                let dur: Vec<(f64, f64)> = s
                    .rows
                    .iter()
                    .filter(|r| r.bed_thickness_target_m > 0.0)
                    .map(|r| (r.bed_thickness_target_m, r.impact_duration_s))
                    .collect();
                let tr = analysis::trend(&dur);
                row(
                    "impact duration vs H (Fig. 8)",
                    "grows with H",
                    trend_text(tr, "s/m"),
                    same_trend(tr, 1.0),
                );
            }
            StudyKind::Friction => {
                let peak = analysis::trend(&pts(&means, |r| r.friction, |r| r.max_peak_n));
                let crater = analysis::trend(&pts(&means, |r| r.friction, |r| r.crater_depth_m));
                row(
                    "peak force vs mu_pp (Fig. 10a)",
                    "rises with friction",
                    trend_text(peak, "N"),
                    same_trend(peak, 1.0),
                );
                row(
                    "crater depth vs mu_pp (Fig. 10b)",
                    "falls, then levels off",
                    trend_text(crater, "m"),
                    same_trend(crater, -1.0),
                );
            }
            StudyKind::Packing => {
                let peak = analysis::trend(&pts(&means, |r| r.packing_fraction, |r| r.max_peak_n));
                let crater =
                    analysis::trend(&pts(&means, |r| r.packing_fraction, |r| r.crater_depth_m));
                let (lo, hi) = means.iter().fold((f64::INFINITY, 0.0f64), |a, r| {
                    (a.0.min(r.packing_fraction), a.1.max(r.packing_fraction))
                });
                row(
                    "range of C0 (Figs. 11-12)",
                    "0.54 to 0.61",
                    format!("{lo:.3} to {hi:.3} (core of the bed)"),
                    if lo < paper::C0_RANGE.0 + 0.01 && hi > paper::C0_RANGE.1 - 0.01 {
                        "agrees".into()
                    } else {
                        "differs".into()
                    },
                );
                row(
                    "peak force vs C0 (Fig. 11a)",
                    "flat below 0.56, rising above",
                    trend_text(peak, "N"),
                    same_trend(peak, 1.0),
                );
                row(
                    "crater depth vs C0 (Fig. 11b)",
                    "falls as C0 rises",
                    trend_text(crater, "m"),
                    same_trend(crater, -1.0),
                );
            }
            StudyKind::Other => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::run_folder::Summary;
    use crate::setup::scenario::Scenario;
    use crate::study::analysis::{AnalysisKeys, PeakAt};

    /// A thickness study of the paper's set-up whose case at H has largest bottom force `peak`
    /// (a direct hit while on the plate below 3 cm, a stress-wave peak above).
    fn thickness_study(peaks: &[(f64, f64)]) -> StudyResult {
        let rows = peaks
            .iter()
            .enumerate()
            .map(|(k, &(h, peak))| {
                let mut r = CaseMetrics::new(
                    k,
                    vec![("bed.thickness".into(), h.to_string())],
                    &Scenario::paper(),
                    &Summary {
                        end_reason: "at rest".into(),
                        reached_plate: h < 0.03,
                        ..Default::default()
                    },
                    &[],
                    &AnalysisKeys::default(),
                );
                r.bed_thickness_target_m = h;
                r.max_peak_n = peak;
                let at = PeakAt {
                    force_n: peak,
                    time_s: 0.06,
                    projectile_z_m: 0.03,
                    projectile_bottom_m: 0.001,
                    projectile_force_n: peak,
                };
                if h < 0.03 {
                    r.p_a = Some(at);
                } else {
                    r.p_b = Some(at);
                }
                r
            })
            .collect();
        StudyResult {
            name: "t".into(),
            study_toml: String::new(),
            scenario_toml: Scenario::paper().to_toml(),
            rows,
            histories: vec![],
            keys: AnalysisKeys::default(),
            missing: vec![],
            snaps: vec![],
            case_dirs: vec![],
        }
    }

    fn verdict<'a>(rows: &'a [Comparison], what: &str) -> &'a Comparison {
        rows.iter()
            .find(|c| c.what.starts_with(what))
            .unwrap_or_else(|| panic!("no row {what}"))
    }

    #[test]
    fn the_papers_own_numbers_agree_and_ours_of_today_differ() {
        // The paper: P0 13.46 kN, 6.73 kN at 0.8 cm, a plateau of about 2.15 kN from 2 cm.
        let paper = thickness_study(&[
            (0.0, 13_460.0),
            (0.008, 6_730.0),
            (0.01, 5_000.0),
            (0.015, 3_000.0),
            (0.02, 2_150.0),
            (0.04, 2_160.0),
            (0.06, 2_140.0),
            (0.08, 2_150.0),
        ]);
        let c = comparisons(std::slice::from_ref(&paper));
        assert!(verdict(&c, "P0").verdict.starts_with("agrees"));
        assert!(
            verdict(&c, "max peak at H = 0.8 cm")
                .verdict
                .starts_with("agrees")
        );
        assert!(
            verdict(&c, "lambda at H = 0.8 cm")
                .verdict
                .starts_with("agrees")
        );
        let hc = verdict(&c, "critical thickness");
        assert!(hc.verdict.starts_with("agrees"), "{hc:?}");
        assert!(hc.ours.starts_with("2.00 cm"), "{hc:?}");
        assert!(
            verdict(&c, "lambda beyond H_c")
                .verdict
                .starts_with("agrees")
        );
        // Ours (results/paper-2026-12-12): 3.91 kN at 0.8 cm, still falling at 8 cm.
        let ours = thickness_study(&[
            (0.0, 13_480.0),
            (0.008, 3_910.0),
            (0.02, 4_400.0),
            (0.05, 1_830.0),
            (0.07, 1_340.0),
            (0.08, 630.0),
        ]);
        let c = comparisons(std::slice::from_ref(&ours));
        assert!(verdict(&c, "P0").verdict.starts_with("agrees"));
        let p = verdict(&c, "max peak at H = 0.8 cm");
        assert_eq!(p.verdict, "differs (-42 %)");
        assert_eq!(p.ours, "3.91 kN");
        assert!(
            verdict(&c, "critical thickness")
                .verdict
                .starts_with("differs")
        );
    }

    #[test]
    fn a_study_not_of_the_papers_set_up_is_not_compared() {
        let mut s = thickness_study(&[(0.0, 13_460.0), (0.008, 6_730.0)]);
        s.scenario_toml = Scenario::paper()
            .with_sets(&["projectile.mass=0.1".into()])
            .unwrap()
            .to_toml();
        assert!(comparisons(&[s]).is_empty());
    }

    #[test]
    fn within_gives_the_sign_and_size_of_the_difference() {
        assert_eq!(within(13_480.0, 13_460.0, 0.02), "agrees (+0 %)");
        assert_eq!(within(3_910.0, 6_730.0, 0.10), "differs (-42 %)");
        assert_eq!(same_trend(None, 1.0), "too few cases");
    }
}
