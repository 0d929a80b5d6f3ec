//! The paper's reported results (`crate::paper`) beside ours, row by row, each with our mean,
//! the interval its reference calls for (`stats::Reference`: the paper's figures are single
//! simulations, so most rows set them against our prediction interval of one realisation)
//! and N, and a verdict: consistent, agrees, differs, cannot tell, or not supported (the
//! study's cases do not cover what the row needs).

use crate::paper;
use crate::study::analysis::{self, CaseMetrics};
use crate::study::result::{StudyKind, StudyResult};
use crate::study::stats::{
    Boot, Reference, Stat, Verdict, judge_boot_as, judge_sign, judge_single,
};
use crate::study::summary::CaseSummary;
use crate::study::uncertainty::{
    ThicknessUncertainty, TrendUncertainty, change_point, trend_uncertainty,
};
use serde::Serialize;

/// A row of the comparison with the paper.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub what: String,
    pub paper: String,
    /// Our mean (or estimate), its 95 % interval and N.
    pub ours: String,
    pub verdict: Verdict,
    /// Why: the difference and interval relative to the paper, and the tolerance; or what the
    /// study lacks.
    pub why: String,
    /// Realisations behind the row (the fewest of the cases it uses).
    pub n: usize,
    /// What the paper's value is (one run, a law, a direction, a count), and so which of our
    /// intervals the row is judged by (`basis`, in study.json).
    pub reference: Reference,
    /// `reference.basis()`: the interval the verdict reads, in words.
    pub basis: &'static str,
    /// The cases (points of the sweep) the row reads; None: every case of its study (what
    /// `realisations = "auto"` adds realisations to while the row is undecided).
    #[serde(skip)]
    pub points: Option<Vec<usize>>,
}

impl Comparison {
    /// "agrees (mean +0 %, 95 % interval -1 to +1 %, tolerance 2 %)".
    pub fn verdict_text(&self) -> String {
        if self.why.is_empty() {
            self.verdict.word().to_string()
        } else {
            format!("{} ({})", self.verdict.word(), self.why)
        }
    }
}

/// Relative tolerances of the rows: how far from the paper's value a result may lie and still
/// agree. The bare-plate peak is a closed-form check (2 %); peaks and ratios of a granular bed
/// 10 %; the thickness and time at which something happens 15 % (the paper reads them off
/// figures of sparse cases); the arrival time 1 % (it is kinematics).
pub mod tolerance {
    pub const P0: f64 = 0.02;
    pub const PEAK: f64 = 0.10;
    pub const LAMBDA: f64 = 0.10;
    pub const H_C: f64 = 0.15;
    pub const LAMBDA_BEYOND: f64 = 0.05;
    pub const EQUAL_PEAKS: f64 = 0.15;
    pub const DS_SLOPE: f64 = 0.10;
    pub const DT_BREAK: f64 = 0.15;
    pub const ARRIVAL: f64 = 0.01;
    pub const STRESS_DELAY: f64 = 0.15;
}

fn case_at(s: &[CaseSummary], rows: &[CaseMetrics], h: f64) -> Option<usize> {
    s.iter().position(|c| {
        rows.iter()
            .find(|r| r.case == c.case)
            .is_some_and(|r| (r.bed_thickness_target_m - h).abs() < 1e-9)
    })
}

/// A row from a statistic over realisations: `scale` turns it into the unit of `unit`;
/// against a single published run (`Reference::SingleRun`) its prediction interval is shown
/// and judged (`judge_single`), against a law or an average its mean's interval (`judge`).
#[allow(clippy::too_many_arguments)]
fn stat_row(
    what: &str,
    paper_text: &str,
    st: Option<&Stat>,
    reference: Reference,
    paper_value: f64,
    tol: f64,
    scale: f64,
    unit: &str,
    digits: usize,
) -> Comparison {
    match st {
        None => Comparison {
            what: what.into(),
            paper: paper_text.into(),
            ours: "-".into(),
            verdict: Verdict::NotSupported,
            why: "no realisation has it".into(),
            n: 0,
            reference,
            basis: reference.basis(),
            points: None,
        },
        Some(st) => {
            let (verdict, why) = match reference {
                Reference::SingleRun => judge_single(st.mean, st.pi, paper_value, tol),
                _ => crate::study::stats::judge(st.mean, st.ci, paper_value, tol),
            };
            Comparison {
                what: what.into(),
                paper: paper_text.into(),
                ours: format!("{} {unit}", st.scaled(scale).text_for(reference, digits)),
                verdict,
                why,
                n: st.n,
                reference,
                basis: reference.basis(),
                points: None,
            }
        }
    }
}

/// A row from a bootstrap estimate: `none` names what it means when the statistic is not
/// defined (no critical thickness in the range, no crossing). The paper's values of these
/// (H_c, the crossing, the fits) come from its single runs: `Reference::SingleRun`.
#[allow(clippy::too_many_arguments)]
fn boot_row(
    what: &str,
    paper_text: &str,
    b: &Boot,
    paper_value: f64,
    tol: f64,
    scale: f64,
    unit: &str,
    none: &str,
    n: usize,
) -> Comparison {
    let reference = Reference::SingleRun;
    let ours = match b.estimate {
        Some(_) => format!("{} {unit} (N = {n})", b.text_for(reference, scale, 2)),
        None if b.ci.is_some() => format!(
            "{none}; in {:.0} % of resamples {} {unit} (N = {n})",
            100.0 * b.defined,
            b.text_for(reference, scale, 2)
        ),
        None => format!("{none} (N = {n})"),
    };
    let (verdict, why) = judge_boot_as(b, reference, paper_value, tol, none);
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours,
        verdict,
        why,
        n,
        reference,
        basis: reference.basis(),
        points: None,
    }
}

/// A row that reads one case (point) alone.
fn one_case(point: usize, mut c: Comparison) -> Comparison {
    c.points = Some(vec![point]);
    c
}

fn not_supported(what: &str, paper_text: &str, why: String) -> Comparison {
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours: "-".into(),
        verdict: Verdict::NotSupported,
        why,
        n: 0,
        reference: Reference::SingleRun,
        basis: Reference::SingleRun.basis(),
        points: None,
    }
}

fn trend_row(
    what: &str,
    paper_text: &str,
    t: &TrendUncertainty,
    sign: f64,
    n: usize,
) -> Comparison {
    let (verdict, why) = judge_sign(&t.spearman, sign);
    let ours = match (t.spearman.estimate, t.slope.estimate) {
        (Some(r), Some(_)) => format!(
            "{} (Spearman {}, slope {}; N = {n})",
            if r > 0.0 {
                "rises"
            } else if r < 0.0 {
                "falls"
            } else {
                "flat"
            },
            t.spearman.text(1.0, 2),
            t.slope.text(1.0, 3),
        ),
        _ => "-".into(),
    };
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours,
        verdict,
        why,
        n,
        reference: Reference::Trend,
        basis: Reference::Trend.basis(),
        points: None,
    }
}

/// Whether a report may state the quantity of the rows whose `what` starts with `what`: not
/// when the study's own comparison calls it not supported (a study with no such row, one not
/// compared with the paper, states what it computed).
pub fn may_state(rows: &[Comparison], what: &str) -> Result<(), String> {
    match rows.iter().find(|c| c.what.starts_with(what)) {
        Some(c) if c.verdict == Verdict::NotSupported => Err(c.why.clone()),
        _ => Ok(()),
    }
}

/// The titles of the rows a report's text and figures state outside the table.
pub mod rows {
    pub const H_C: &str = "critical thickness H_c (Fig. 6b)";
    pub const DS_FIT: &str = "dS(H) between the peaks (Fig. 7a)";
    pub const DT_FIT: &str = "dt(H) between the peaks (Fig. 7b)";
}

/// The range of bed thicknesses (m) of a study's beds.
fn bed_span(means: &[CaseMetrics]) -> (f64, f64) {
    means
        .iter()
        .map(|r| r.bed_thickness_target_m)
        .filter(|h| *h > 0.0)
        .fold((f64::INFINITY, 0.0f64), |a, h| (a.0.min(h), a.1.max(h)))
}

/// The paper's reported results (`crate::paper`) beside ours, for the studies present.
pub fn comparisons(studies: &[StudyResult]) -> Vec<Comparison> {
    let mut out = Vec::new();
    for s in studies.iter().filter(|s| s.paper_like()) {
        let mut rows = Vec::new();
        study_rows(&mut rows, s);
        // A study that stops when its rows are decided (`realisations = "auto"`) judges the
        // rows that can stay undecided, and so decide when it stops (a law's equivalence, a
        // trend), at the 5 % split over its looks. A row against a single run is decided at
        // every look (consistent or differs), never steers the stopping, and keeps 95 %.
        let level = s.verdict_level();
        if level != crate::study::stats::LEVEL {
            let mut strict = Vec::new();
            crate::study::stats::at_level(level, || study_rows(&mut strict, s));
            for (row, st) in rows.iter_mut().zip(strict) {
                if matches!(st.reference, Reference::Mean | Reference::Trend) {
                    *row = st;
                }
            }
        }
        out.extend(rows);
    }
    out
}

/// One study's rows, at the level in force (`stats::at_level`).
fn study_rows(out: &mut Vec<Comparison>, s: &StudyResult) {
    {
        let means = s.means();
        let sums = s.summaries();
        let n_min = sums
            .iter()
            .map(|c| c.n())
            .filter(|n| *n > 0)
            .min()
            .unwrap_or(0);
        match s.kind() {
            StudyKind::ImpactLaws | StudyKind::Stiffness => {}
            StudyKind::Thickness => {
                let start = out.len();
                thickness_rows(out, s, &means, &sums, n_min);
                // Every row but the bare plate's reads beds of several thicknesses.
                let moving = not_at_rest(&s.rows, |r| r.bed_thickness_target_m);
                if !moving.is_empty() {
                    let hs: Vec<String> = moving
                        .iter()
                        .map(|h| format!("{:.2} cm", 100.0 * h))
                        .collect();
                    for c in out[start..]
                        .iter_mut()
                        .filter(|c| !c.what.starts_with("P0"))
                    {
                        c.verdict = Verdict::NotSupported;
                        c.why = format!("bed not at rest at H = {}", hs.join(", "));
                    }
                }
            }
            StudyKind::Friction => friction_rows(out, s),
            StudyKind::Packing => packing_rows(out, s, &sums, n_min),
            StudyKind::Sensitivity | StudyKind::Other => {}
        }
    }
}

/// The protocols of a friction study: its variants by name (one unnamed without), each with
/// its runs, in order of first appearance.
pub fn protocols(s: &StudyResult) -> Vec<(String, Vec<CaseMetrics>)> {
    let mut out: Vec<(String, Vec<CaseMetrics>)> = Vec::new();
    for r in &s.rows {
        let name = r
            .values
            .iter()
            .find(|(k, _)| k == "variant")
            .map_or(String::new(), |(_, v)| v.trim_matches('"').to_string());
        match out.iter_mut().find(|p| p.0 == name) {
            Some(p) => p.1.push(r.clone()),
            None => out.push((name, vec![r.clone()])),
        }
    }
    out
}

/// The x of the runs whose bed was not at rest when hit, in order.
pub fn not_at_rest(rows: &[CaseMetrics], x: fn(&CaseMetrics) -> f64) -> Vec<f64> {
    let mut v: Vec<f64> = rows
        .iter()
        .filter(|r| r.bed_at_rest == Some(false))
        .map(x)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Trends need this many cases (distinct x) with beds at rest.
const TREND_CASES: usize = 3;

/// A trend row over the runs whose beds were at rest, saying which were left out.
fn rest_trend_row(
    what: &str,
    paper_text: &str,
    rows: &[CaseMetrics],
    x: fn(&CaseMetrics) -> f64,
    y: fn(&CaseMetrics) -> f64,
    sign: f64,
    xname: &str,
) -> Comparison {
    if rows.is_empty() {
        return not_supported(what, paper_text, "no run has it".into());
    }
    let moving = not_at_rest(rows, x);
    let rest: Vec<CaseMetrics> = rows
        .iter()
        .filter(|r| r.bed_at_rest != Some(false))
        .cloned()
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut xs: Vec<f64> = rest.iter().map(x).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    if xs.len() < TREND_CASES {
        return not_supported(
            what,
            paper_text,
            format!(
                "bed not at rest at {xname} = {}: {} cases at rest, a trend needs {TREND_CASES}",
                list(&moving),
                xs.len()
            ),
        );
    }
    let n = analysis::case_groups(&rest)
        .iter()
        .map(|g| g.iter().filter(|r| !r.diverged).count())
        .filter(|n| *n > 0)
        .min()
        .unwrap_or(0);
    let mut row = trend_row(what, paper_text, &trend_uncertainty(&rest, x, y), sign, n);
    if !moving.is_empty() {
        row.why += &format!("; beds not at rest left out: {xname} = {}", list(&moving));
    }
    row
}

/// §4.1 per protocol: the largest force, P_b and the crater against the friction, over the
/// beds at rest.
fn friction_rows(out: &mut Vec<Comparison>, s: &StudyResult) {
    let mu = |r: &CaseMetrics| r.friction;
    for (name, rows) in protocols(s) {
        let tag = if name.is_empty() {
            String::new()
        } else {
            format!(" [{name}]")
        };
        out.push(rest_trend_row(
            &format!("peak force vs mu_pp (Fig. 10a){tag}"),
            "rises with friction",
            &rows,
            mu,
            |r| r.max_peak_n,
            1.0,
            "mu_pp",
        ));
        let with_pb: Vec<CaseMetrics> = rows.iter().filter(|r| r.p_b.is_some()).cloned().collect();
        out.push(rest_trend_row(
            &format!("P_b vs mu_pp (a reinterpretation: the stress wave alone; the paper's Fig. 10a is the largest force){tag}"),
            "rises with friction",
            &with_pb,
            mu,
            |r| r.p_b.map_or(f64::NAN, |p| p.force_n),
            1.0,
            "mu_pp",
        ));
        out.push(crater_trend_row(
            &format!("crater depth vs mu_pp (Fig. 10b){tag}"),
            "falls, then levels off",
            &rows,
            mu,
            "mu_pp",
        ));
    }
}

/// §4.2 on the paper's axis, the global C0 (solid volume over pi R^2 H): the paper's friction
/// study keeps C0 = 0.57 by depositing at one friction, which is our global C0 at 0.5 (0.571;
/// the core's is 0.593), and its 0.54 lies below any core C0 a deposition gives (0.589).
fn packing_rows(out: &mut Vec<Comparison>, s: &StudyResult, sums: &[CaseSummary], n_min: usize) {
    let c0: Vec<&Stat> = sums
        .iter()
        .filter_map(|c| c.stat("packing_fraction_global"))
        .collect();
    let lo = c0.iter().map(|s| s.mean).fold(f64::INFINITY, f64::min);
    let hi = c0.iter().map(|s| s.mean).fold(0.0f64, f64::max);
    let covers = lo < paper::C0_RANGE.0 + 0.01 && hi > paper::C0_RANGE.1 - 0.01;
    out.push(Comparison {
        what: "range of global C0 (Figs. 11-12)".into(),
        paper: "0.54 to 0.61".into(),
        ours: format!("{lo:.3} to {hi:.3} (global C0, case means; N = {n_min})"),
        verdict: if covers {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        why: "our range must reach within 0.01 of both ends".into(),
        n: n_min,
        reference: Reference::Count,
        basis: Reference::Count.basis(),
        points: None,
    });
    let c0x = |r: &CaseMetrics| r.packing_fraction_global;
    out.push(rest_trend_row(
        "peak force vs global C0 (Fig. 11a)",
        "flat below 0.56, rising above",
        &s.rows,
        c0x,
        |r| r.max_peak_n,
        1.0,
        "C0",
    ));
    let what = "peak force vs global C0: where it starts to rise (Fig. 11a)";
    let cp = change_point(&s.rows, c0x, |r| r.max_peak_n);
    let ours = match cp.at.estimate {
        Some(_) => format!(
            "break at C0 {}, slopes {} below and {} above (kN per 0.01 of C0; N = {n_min})",
            cp.at.text(1.0, 3),
            cp.slope_below.text(1e-5, 2),
            cp.slope_above.text(1e-5, 2)
        ),
        None => "-".into(),
    };
    if lo > PAPER_C0_BREAK {
        out.push(Comparison {
            what: what.into(),
            paper: format!("{PAPER_C0_BREAK}"),
            ours,
            verdict: Verdict::NotSupported,
            why: format!(
                "our beds start at C0 {lo:.3}, above the paper's change point: no pour of the study gives a looser bed"
            ),
            n: n_min,
            reference: Reference::SingleRun,
            basis: Reference::SingleRun.basis(),
            points: None,
        });
    } else {
        let mut row = boot_row(
            what,
            &format!("{PAPER_C0_BREAK}"),
            &cp.at,
            PAPER_C0_BREAK,
            0.01,
            1.0,
            "",
            "no break",
            n_min,
        );
        row.ours = ours;
        out.push(row);
    }
    out.push(crater_trend_row(
        "crater depth vs global C0 (Fig. 11b)",
        "falls as C0 rises",
        &s.rows,
        c0x,
        "C0",
    ));
}

/// A crater trend (the paper's sign: falls) with the craters the window cut short read as
/// what they are, lower bounds: the projectile was still sinking, so the true crater lies
/// between the measured depth and the bed's thickness. Leaving them out would bias the trend
/// (they are the dense beds' runs, where the projectile stops late); the bounds analysis
/// judges the trend twice, with each such crater at its measured depth and at the bed's
/// thickness, and states a verdict only where both readings give it; where they part, the
/// lower bounds decide it and the row cannot tell.
fn crater_trend_row(
    what: &str,
    paper_text: &str,
    rows: &[CaseMetrics],
    x: fn(&CaseMetrics) -> f64,
    xname: &str,
) -> Comparison {
    let depth = |r: &CaseMetrics| r.crater_depth_m;
    let measured = rest_trend_row(what, paper_text, rows, x, depth, -1.0, xname);
    let open = rows.iter().filter(|r| !r.crater_final).count();
    if open == 0 {
        return crater_row(measured, rows);
    }
    let deepest: Vec<CaseMetrics> = rows
        .iter()
        .map(|r| {
            let mut r = r.clone();
            if !r.crater_final {
                r.crater_depth_m = r.bed_thickness_m.max(r.crater_depth_m);
            }
            r
        })
        .collect();
    let bound = rest_trend_row(what, paper_text, &deepest, x, depth, -1.0, xname);
    let mut row = crater_row(measured, rows);
    if bound.verdict == row.verdict {
        row.why += &format!(
            "; the same with those craters as deep as the bed ({})",
            bound.why
        );
    } else {
        row.why += &format!(
            "; with those craters as deep as the bed it {} ({}): the lower bounds decide it",
            bound.verdict.word(),
            bound.why
        );
        row.verdict = Verdict::CannotTell;
    }
    row
}

/// A crater row says how many of its craters are lower bounds (`CaseMetrics::crater_final`):
/// the projectile still sinking when the window ended, so the true crater is deeper there.
/// Counted over the runs at rest that did not diverge.
fn crater_row(mut row: Comparison, rows: &[CaseMetrics]) -> Comparison {
    let read: Vec<&CaseMetrics> = rows
        .iter()
        .filter(|r| !r.diverged && r.bed_at_rest != Some(false))
        .collect();
    let open = read.iter().filter(|r| !r.crater_final).count();
    if open > 0 {
        row.why += &format!(
            "; {open} of {} runs' craters are lower bounds (the projectile still sinking when run.duration ended)",
            read.len()
        );
    }
    row
}

/// Fig. 11a: the peak force is flat below this C0 and rises above it.
const PAPER_C0_BREAK: f64 = 0.562;

fn thickness_rows(
    out: &mut Vec<Comparison>,
    s: &StudyResult,
    means: &[CaseMetrics],
    sums: &[CaseSummary],
    n_min: usize,
) {
    let at = |h: f64| case_at(sums, &s.rows, h).map(|k| &sums[k]);
    thin_bed_rows(out, at(0.0), at(0.008));
    let Some(u) = s.thickness_uncertainty() else {
        return;
    };
    let (h_lo, h_hi) = bed_span(means);
    let span = format!(
        "the study's beds span {:.2} to {:.2} cm",
        100.0 * h_lo,
        100.0 * h_hi
    );
    critical_thickness_rows(out, &u, (h_lo, h_hi), &span, n_min);
    crossing_row(out, &u, (h_lo, h_hi), &span, n_min);
    gap_fit_rows(out, &u, n_min);
    out.push(reaches_plate_row(s, sums, n_min));
    out.push(closest_approach_row(s));
    if let Some(c) = at(0.07) {
        arrival_rows(out, s, c);
    }
    duration_row(out, &u, means, n_min);
}

/// Fig. 4 and 5: the bare plate's peak, and the largest force and lambda at 0.8 cm.
fn thin_bed_rows(
    out: &mut Vec<Comparison>,
    bare: Option<&CaseSummary>,
    h_0_8: Option<&CaseSummary>,
) {
    use tolerance as tol;
    if let Some(c) = bare {
        out.push(one_case(
            c.case,
            stat_row(
                "P0, bare plate (Fig. 4)",
                "13.46 kN",
                c.stat("max_peak_N"),
                Reference::SingleRun,
                paper::P0_N,
                tol::P0,
                1e-3,
                "kN",
                2,
            ),
        ));
    }
    if let Some(c) = h_0_8 {
        out.push(one_case(
            c.case,
            stat_row(
                "max peak at H = 0.8 cm (Fig. 5)",
                "6.73 kN",
                c.stat("max_peak_N"),
                Reference::SingleRun,
                paper::PEAK_0_8_CM_N,
                tol::PEAK,
                1e-3,
                "kN",
                2,
            ),
        ));
        out.push(one_case(
            c.case,
            stat_row(
                "lambda at H = 0.8 cm",
                "50 %",
                c.stat("lambda"),
                Reference::SingleRun,
                paper::LAMBDA_0_8_CM,
                tol::LAMBDA,
                100.0,
                "%",
                0,
            ),
        ));
    }
}

/// Fig. 6: H_c, lambda beyond it and the plateaus, of the largest force and of each peak
/// alone; not supported unless the beds reach below 2 cm and up to 4 cm.
fn critical_thickness_rows(
    out: &mut Vec<Comparison>,
    u: &ThicknessUncertainty,
    (h_lo, h_hi): (f64, f64),
    span: &str,
    n_min: usize,
) {
    use tolerance as tol;
    let hc_what = rows::H_C;
    if h_lo < paper::H_C_M && h_hi >= 2.0 * paper::H_C_M {
        out.push(boot_row(
            hc_what,
            "2.0 cm",
            &u.h_c_m,
            paper::H_C_M,
            tol::H_C,
            100.0,
            "cm",
            "none in the range",
            n_min,
        ));
        out.push(boot_row(
            "lambda beyond H_c",
            "about 84 %",
            &u.lambda_beyond_h_c,
            paper::LAMBDA_BEYOND_H_C,
            tol::LAMBDA_BEYOND,
            100.0,
            "%",
            "no H_c",
            n_min,
        ));
        // Fig. 6a's two peaks apart: the paper's plateau is (1 - 0.84) P0, which beyond H_c
        // (P_a gone) is P_b's level.
        let plateau = (1.0 - paper::LAMBDA_BEYOND_H_C) * paper::P0_N;
        for (what, b) in [
            ("plateau of max(P_a, P_b) (Fig. 6b)", &u.plateau_n),
            ("plateau of P_b alone (Fig. 6a)", &u.p_b_plateau_n),
        ] {
            out.push(boot_row(
                what,
                "2.15 kN ((1 - 0.84) P0)",
                b,
                plateau,
                tol::PEAK,
                1e-3,
                "kN",
                "none",
                n_min,
            ));
        }
        out.push(boot_row(
            "critical thickness of P_b alone (Fig. 6a)",
            "2.0 cm (the paper's H_c)",
            &u.p_b_h_c_m,
            paper::H_C_M,
            tol::H_C,
            100.0,
            "cm",
            "none in the range",
            n_min,
        ));
        out.push(p_a_row(&u.p_a_plateau_n, &u.p_a_h_c_m, n_min));
    } else {
        let why = format!(
            "{span}; H_c needs beds below 2 cm and up to 4 cm or more (a plateau beyond it)"
        );
        out.push(not_supported(hc_what, "2.0 cm", why.clone()));
        out.push(not_supported(
            "lambda beyond H_c",
            "about 84 %",
            why.clone(),
        ));
        out.push(not_supported(
            "plateau of P_b alone (Fig. 6a)",
            "2.15 kN ((1 - 0.84) P0)",
            why.clone(),
        ));
        out.push(not_supported(
            "critical thickness of P_b alone (Fig. 6a)",
            "2.0 cm (the paper's H_c)",
            why,
        ));
    }
}

/// Fig. 6a: the thickness where P_a and P_b cross.
fn crossing_row(
    out: &mut Vec<Comparison>,
    u: &ThicknessUncertainty,
    (h_lo, h_hi): (f64, f64),
    span: &str,
    n_min: usize,
) {
    let eq_what = "P_a = P_b at (Fig. 6a)";
    if h_lo < paper::EQUAL_PEAKS_H_M && h_hi > paper::EQUAL_PEAKS_H_M {
        out.push(boot_row(
            eq_what,
            "about 1.75 cm",
            &u.equal_peaks_h_m,
            paper::EQUAL_PEAKS_H_M,
            tolerance::EQUAL_PEAKS,
            100.0,
            "cm",
            "no crossing",
            n_min,
        ));
    } else {
        out.push(not_supported(
            eq_what,
            "about 1.75 cm",
            format!("{span}; needs beds on both sides of 1.75 cm"),
        ));
    }
}

/// Fig. 7: the fits of dS(H) and dt(H), the distance and time between the two peaks.
fn gap_fit_rows(out: &mut Vec<Comparison>, u: &ThicknessUncertainty, n_min: usize) {
    use tolerance as tol;
    let ds_what = "dS(H) between the peaks (Fig. 7a), cm";
    if u.ds_slope.estimate.is_some() {
        let mut r = boot_row(
            ds_what,
            "0.91 H - 0.32",
            &u.ds_slope,
            paper::DS_FIT.0,
            tol::DS_SLOPE,
            1.0,
            "",
            "no fit",
            n_min,
        );
        r.ours = format!(
            "slope {}, intercept {} cm (N = {n_min})",
            u.ds_slope.text(1.0, 2),
            u.ds_intercept_cm.text(1.0, 2)
        );
        r.why = format!("slope: {}", r.why);
        out.push(r);
    } else {
        out.push(not_supported(
            ds_what,
            "0.91 H - 0.32",
            "fewer than 2 beds with both peaks".into(),
        ));
    }
    let dt_what = "dt(H) between the peaks (Fig. 7b), ms";
    let dt_paper = "5.43 H - 4.65 below 3.5 cm, 10.36 H - 21.61 above";
    if u.dt_break_cm.estimate.is_some() {
        let mut r = boot_row(
            dt_what,
            dt_paper,
            &u.dt_break_cm,
            paper::DT_BREAK_CM,
            tol::DT_BREAK,
            1.0,
            "cm",
            "no break",
            n_min,
        );
        r.ours = format!(
            "break {} cm; below: slope {}, intercept {} ms; above: slope {}, intercept {} ms (N = {n_min})",
            u.dt_break_cm.text(1.0, 2),
            u.dt_lower_slope.text(1.0, 2),
            u.dt_lower_intercept_ms.text(1.0, 2),
            u.dt_upper_slope.text(1.0, 2),
            u.dt_upper_intercept_ms.text(1.0, 2)
        );
        r.why = format!("break: {}", r.why);
        out.push(r);
    } else {
        out.push(not_supported(
            dt_what,
            dt_paper,
            "fewer than 4 beds with both peaks".into(),
        ));
    }
}

/// Fig. 13: in the 7 cm bed, the projectile's arrival at the surface and the stress wave's
/// delay after it.
fn arrival_rows(out: &mut Vec<Comparison>, s: &StudyResult, c: &CaseSummary) {
    use tolerance as tol;
    out.push(one_case(
        c.case,
        stat_row(
            "H = 7 cm: projectile at the surface (Fig. 13)",
            "55.8 ms",
            c.stat("contact_time_s"),
            Reference::SingleRun,
            paper::SURFACE_AT_7_CM_S,
            tol::ARRIVAL,
            1e3,
            "ms",
            2,
        ),
    ));
    // Times since release depend on the release (the analytic fall from 0.30 m at 5 m/s
    // ends at 56.8 ms); the delay after contact does not.
    let delays: Vec<f64> = s
        .rows
        .iter()
        .filter(|r| !r.diverged && r.case == c.case)
        .filter_map(|r| r.p_b.map(|p| p.time_s - r.contact_time_s))
        .collect();
    out.push(one_case(
        c.case,
        stat_row(
            "H = 7 cm: stress-wave peak after surface contact (Fig. 13: 55.8 to 57.2 ms)",
            "1.4 ms",
            Stat::of_positive(&delays).as_ref(),
            Reference::SingleRun,
            paper::STRESS_PEAK_DELAY_7_CM_S,
            tol::STRESS_DELAY,
            1e3,
            "ms",
            2,
        ),
    ));
}

/// Fig. 8: the impact duration grows with H.
fn duration_row(
    out: &mut Vec<Comparison>,
    u: &ThicknessUncertainty,
    means: &[CaseMetrics],
    n_min: usize,
) {
    let beds = means
        .iter()
        .filter(|r| r.bed_thickness_target_m > 0.0)
        .count();
    if beds >= 3 {
        let (verdict, why) = judge_sign(&u.duration_spearman, 1.0);
        out.push(Comparison {
            what: "impact duration vs H (Fig. 8)".into(),
            paper: "grows with H".into(),
            ours: format!(
                "Spearman {} (N = {n_min})",
                u.duration_spearman.text(1.0, 2)
            ),
            verdict,
            why,
            n: n_min,
            reference: Reference::Trend,
            basis: Reference::Trend.basis(),
            points: None,
        });
    } else {
        out.push(not_supported(
            "impact duration vs H (Fig. 8)",
            "grows with H",
            "fewer than 3 beds".into(),
        ));
    }
}

/// §3.1: the projectile reaches the plate for H <= 6 cm and stops inside the 8 cm bed. From
/// each case's fraction of realisations that reached it: agrees when every realisation of
/// every bed up to 6 cm reached it and none at 8 cm or more; differs when no realisation of
/// some bed up to 6 cm did, or every realisation of a bed of 8 cm or more did; else cannot
/// tell. Needs beds on both sides.
/// P_a alone: the paper has it fall with H and vanish by 8 cm, so its plateau is 0. Agrees
/// when the plateau's whole interval lies below 5 % of P0 (no direct hit left in the thick
/// beds), differs when it lies above, else cannot tell.
fn p_a_row(plateau: &Boot, h_c: &Boot, n: usize) -> Comparison {
    let what = "plateau of P_a alone (Fig. 6a: falls, vanishes by 8 cm)";
    let paper_text = "0 kN";
    let limit = 0.05 * paper::P0_N;
    let from = match h_c.estimate {
        Some(_) => format!("from H = {} cm", h_c.text(100.0, 2)),
        None => "not reached within the beds".into(),
    };
    let ours = format!("{} kN, {from} (N = {n})", plateau.text(1e-3, 2));
    let (verdict, why) = match (plateau.estimate, plateau.ci) {
        (None, _) => (Verdict::NotSupported, "no plateau".to_string()),
        (Some(e), None) => (
            Verdict::CannotTell,
            format!("one realisation, no interval ({:.2} kN)", 1e-3 * e),
        ),
        (Some(_), Some((lo, hi))) => {
            let why = format!(
                "95 % interval {:.2} to {:.2} kN against 5 % of P0 ({:.2} kN)",
                1e-3 * lo,
                1e-3 * hi,
                1e-3 * limit
            );
            if hi < limit {
                (Verdict::Agrees, why)
            } else if lo > limit {
                (Verdict::Differs, why)
            } else {
                (Verdict::CannotTell, why)
            }
        }
    };
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours,
        verdict,
        why,
        n,
        reference: Reference::Mean,
        basis: Reference::Mean.basis(),
        points: None,
    }
}

fn reaches_plate_row(s: &StudyResult, sums: &[CaseSummary], n: usize) -> Comparison {
    let what = "projectile reaches the plate (§3.1)";
    let paper_text = "for H <= 6 cm; stops inside the bed at 8 cm";
    let h = |c: &CaseSummary| {
        s.rows
            .iter()
            .find(|r| r.case == c.case)
            .map_or(0.0, |r| r.bed_thickness_target_m)
    };
    let beds: Vec<(f64, &CaseSummary)> = sums
        .iter()
        .map(|c| (h(c), c))
        .filter(|(h, c)| *h > 0.0 && c.n() > 0)
        .collect();
    let thin: Vec<&(f64, &CaseSummary)> = beds
        .iter()
        .filter(|(h, _)| *h <= paper::REACHES_PLATE_UP_TO_M + 1e-9)
        .collect();
    let thick: Vec<&(f64, &CaseSummary)> = beds
        .iter()
        .filter(|(h, _)| *h >= paper::STOPS_INSIDE_AT_M - 1e-9)
        .collect();
    let ours = beds
        .iter()
        .map(|(h, c)| {
            // Quarter centimetres (0.75 cm, 2.25 cm) are not rounded into their neighbours.
            format!(
                "{} cm {}/{}",
                fmt_num(100.0 * h),
                c.reached_plate.k,
                c.reached_plate.n
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    if thin.is_empty() || thick.is_empty() {
        return not_supported(
            what,
            paper_text,
            "needs beds up to 6 cm and of 8 cm or more".into(),
        );
    }
    let all = |v: &[&(f64, &CaseSummary)], reached: bool| {
        v.iter().all(|(_, c)| {
            let f = &c.reached_plate;
            if reached { f.k == f.n } else { f.k == 0 }
        })
    };
    let any_none_thin = thin.iter().any(|(_, c)| c.reached_plate.k == 0);
    let any_all_thick = thick
        .iter()
        .any(|(_, c)| c.reached_plate.k == c.reached_plate.n);
    let verdict = if all(&thin, true) && all(&thick, false) {
        Verdict::Agrees
    } else if any_none_thin || any_all_thick {
        Verdict::Differs
    } else {
        Verdict::CannotTell
    };
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours: format!("realisations reaching it: {ours}"),
        verdict,
        why: "by bed: every realisation up to 6 cm, none from 8 cm".into(),
        n,
        reference: Reference::Count,
        basis: Reference::Count.basis(),
        points: None,
    }
}

/// §3.1's "stops inside the bed at 8 cm" as a distance: the projectile's closest approach to
/// the plate in the thickest beds (8 cm or more), in grain diameters. "Stops inside" is read as
/// at least one grain diameter of grains left under it (a projectile whose bottom comes
/// within a grain of the plate has crossed the bed). Against the paper's single run: consistent
/// when our one-run interval reaches 1 diameter, differs when it lies wholly below.
fn closest_approach_row(s: &StudyResult) -> Comparison {
    let what = "closest approach to the plate, thickest beds (§3.1), grain diameters";
    let paper_text = "stops inside at 8 cm: >= 1 grain diameter left (our reading)";
    let d = s.scenarios.first().map_or_else(
        || {
            let p = crate::setup::scenario::Scenario::paper().particles;
            0.5 * (p.diameter_min + p.diameter_max)
        },
        |sc| 0.5 * (sc.particles.diameter_min + sc.particles.diameter_max),
    );
    let gaps: Vec<f64> = s
        .rows
        .iter()
        .filter(|r| {
            !r.diverged
                && r.bed_at_rest != Some(false)
                && r.bed_thickness_target_m >= paper::STOPS_INSIDE_AT_M - 1e-9
                && r.closest_approach_m.is_finite()
        })
        .map(|r| r.closest_approach_m / d)
        .collect();
    let Some(st) = Stat::of_positive(&gaps) else {
        return not_supported(what, paper_text, "no run of a bed of 8 cm or more".into());
    };
    let (verdict, why) = match st.pi {
        None => (
            Verdict::CannotTell,
            format!("one realisation ({:.2} diameters)", st.mean),
        ),
        Some((lo, hi)) => {
            let why = format!(
                "one run's {} interval {lo:.2} to {hi:.2} diameters against 1",
                crate::study::stats::level_text()
            );
            if hi < 1.0 {
                (Verdict::Differs, why)
            } else {
                (Verdict::Consistent, why)
            }
        }
    };
    Comparison {
        what: what.into(),
        paper: paper_text.into(),
        ours: format!(
            "{} (d = {:.2} mm)",
            st.text_for(Reference::SingleRun, 2),
            1e3 * d
        ),
        verdict,
        why,
        n: st.n,
        reference: Reference::SingleRun,
        basis: Reference::SingleRun.basis(),
        points: None,
    }
}

/// A number with at most 4 decimals, trailing zeros dropped (labels, captions, the report).
pub(crate) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::output::run_folder::Summary;
    use crate::run::drop::Sample;
    use crate::setup::scenario::Scenario;
    use crate::study::analysis::{AnalysisKeys, PeakAt};

    /// A thickness study of the paper's set-up: case k at H = peaks[k].0 has, on realisation
    /// j, the largest bottom force peaks[k].1 x (1 + spread[j]) (a direct hit while on the
    /// plate below 3 cm, a stress-wave peak above).
    pub(crate) fn thickness_study(peaks: &[(f64, f64)], spread: &[f64]) -> StudyResult {
        let mut rows = Vec::new();
        for (k, &(h, peak)) in peaks.iter().enumerate() {
            for (j, e) in spread.iter().enumerate() {
                let peak = peak * (1.0 + if h == 0.0 { 0.0 } else { *e });
                let mut r = CaseMetrics::new(
                    k,
                    vec![("bed.thickness".into(), h.to_string())],
                    &Scenario::paper(),
                    &Summary {
                        end_reason: crate::run::drop::RunEnd::Rest,
                        reached_plate: h < 0.03,
                        ..Default::default()
                    },
                    &[],
                    &AnalysisKeys::default(),
                );
                r.realisation = j;
                r.seed = j as u64 + 1;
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
                rows.push(r);
            }
        }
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
            realisations: spread.len(),
            scenarios: vec![],
            repose: None,
        }
    }

    fn row<'a>(rows: &'a [Comparison], what: &str) -> &'a Comparison {
        rows.iter()
            .find(|c| c.what.starts_with(what))
            .unwrap_or_else(|| panic!("no row {what}"))
    }

    /// The paper: P0 13.46 kN, 6.73 kN at 0.8 cm, a plateau of about 2.15 kN from 2 cm.
    const PAPER: [(f64, f64); 8] = [
        (0.0, 13_460.0),
        (0.008, 6_730.0),
        (0.01, 5_000.0),
        (0.015, 3_000.0),
        (0.02, 2_150.0),
        (0.04, 2_160.0),
        (0.06, 2_140.0),
        (0.08, 2_150.0),
    ];

    #[test]
    fn the_papers_own_numbers_agree_within_a_narrow_spread() {
        let c = comparisons(&[thickness_study(&PAPER, &[-0.01, 0.0, 0.01])]);
        // The paper's values are single runs: the best a row can say of one is that it lies
        // where one realisation of ours would ("consistent"), never "agrees".
        let p0 = row(&c, "P0");
        assert_eq!(p0.verdict, Verdict::Consistent, "{p0:?}");
        assert_eq!(p0.reference, Reference::SingleRun, "{p0:?}");
        // The bare plate draws nothing at random: its three realisations are alike.
        assert!(
            p0.ours.contains("(N = 3, all the same: nothing random)"),
            "{p0:?}"
        );
        assert!(p0.ours.contains("one run ["), "{p0:?}");
        assert_eq!(
            row(&c, "max peak at H = 0.8 cm").verdict,
            Verdict::Consistent
        );
        assert_eq!(row(&c, "lambda at H = 0.8 cm").verdict, Verdict::Consistent);
        let hc = row(&c, "critical thickness");
        assert_eq!(hc.verdict, Verdict::Consistent, "{hc:?}");
        // The fit's H_c: where the excess over the plateau (2.15 kN) falls to 10 % of it.
        let h: f64 = hc.ours.split(',').next().unwrap().parse().unwrap();
        assert!((h - 2.0).abs() < 0.15, "{hc:?}");
        assert_eq!(row(&c, "lambda beyond H_c").verdict, Verdict::Consistent);
        // The two peaks apart: here the largest force is P_a below 3 cm and P_b from there
        // (none where the other is), so P_b alone, missing below 3 cm and not counted as 0
        // there, levels off at the paper's plateau from its first bed, 4 cm; P_a alone
        // vanishes.
        assert_eq!(row(&c, "plateau of P_b alone").verdict, Verdict::Consistent);
        // Three beds with a P_b cannot be fitted (a decay needs four): none in the range.
        let hb = row(&c, "critical thickness of P_b alone");
        assert!(hb.ours.starts_with("none in the range"), "{hb:?}");
        assert_eq!(hb.verdict, Verdict::Differs, "{hb:?}");
        let pa = row(&c, "plateau of P_a alone");
        assert_eq!(pa.verdict, Verdict::Agrees, "{pa:?}");
        assert!(
            pa.ours.starts_with("0.00 [0.00, 0.00] kN, from H = 4.00"),
            "{pa:?}"
        );
    }

    #[test]
    fn a_wide_spread_is_consistent_with_one_run_and_todays_numbers_differ() {
        // +-30 % between realisations: one run of ours may fall anywhere in a wide interval,
        // and the paper's single run lies in it.
        let wide = comparisons(&[thickness_study(&PAPER, &[-0.3, 0.0, 0.3])]);
        let p = row(&wide, "max peak at H = 0.8 cm");
        assert_eq!(p.verdict, Verdict::Consistent, "{p:?}");
        // Ours (results/paper-2026-12-12): 3.91 kN at 0.8 cm, still falling at 8 cm; with a
        // spread of 5 % the 0.8 cm peak differs from the paper's.
        let ours = thickness_study(
            &[
                (0.0, 13_480.0),
                (0.008, 3_910.0),
                (0.02, 4_400.0),
                (0.05, 1_830.0),
                (0.07, 1_340.0),
                (0.08, 630.0),
            ],
            &[-0.05, 0.0, 0.05],
        );
        let c = comparisons(&[ours]);
        assert_eq!(row(&c, "P0").verdict, Verdict::Consistent);
        let p = row(&c, "max peak at H = 0.8 cm");
        assert_eq!(p.verdict, Verdict::Differs, "{p:?}");
        assert!(p.ours.starts_with("3.91, one run ["), "{p:?}");
        assert!(p.why.starts_with("mean -42 %"), "{p:?}");
        // One realisation: no interval, so no verdict either way.
        let one = comparisons(&[thickness_study(&PAPER, &[0.0])]);
        assert_eq!(
            row(&one, "max peak at H = 0.8 cm").verdict,
            Verdict::CannotTell
        );
    }

    #[test]
    fn rows_the_study_cannot_support_say_so() {
        // Three cases from 0 to 0.8 cm: nothing about H_c, the crossing or the plate.
        let c = comparisons(&[thickness_study(
            &[(0.0, 13_460.0), (0.004, 9_000.0), (0.008, 6_730.0)],
            &[-0.01, 0.0, 0.01],
        )]);
        for what in [
            "critical thickness",
            "lambda beyond",
            "P_a = P_b",
            "projectile reaches",
        ] {
            let r = row(&c, what);
            assert_eq!(r.verdict, Verdict::NotSupported, "{r:?}");
        }
        assert_eq!(
            row(&c, "max peak at H = 0.8 cm").verdict,
            Verdict::Consistent
        );
    }

    #[test]
    fn a_study_not_of_the_papers_set_up_is_not_compared() {
        let mut s = thickness_study(&[(0.0, 13_460.0), (0.008, 6_730.0)], &[0.0]);
        s.scenario_toml = Scenario::paper()
            .with_sets(&["projectile.mass=0.1".into()])
            .unwrap()
            .to_toml();
        assert!(comparisons(&[s]).is_empty());
    }

    #[test]
    fn a_bed_not_at_rest_makes_the_rows_that_read_it_not_supported() {
        let mut s = thickness_study(&PAPER, &[-0.01, 0.0, 0.01]);
        for r in s.rows.iter_mut() {
            r.bed_at_rest = Some(r.bed_thickness_target_m != 0.02 || r.realisation != 1);
        }
        let c = comparisons(&[s]);
        assert_eq!(row(&c, "P0").verdict, Verdict::Consistent);
        for what in ["critical thickness", "max peak at H = 0.8 cm"] {
            let r = row(&c, what);
            assert_eq!(r.verdict, Verdict::NotSupported, "{r:?}");
            assert!(r.why.contains("bed not at rest at H = 2.00 cm"), "{r:?}");
        }
    }

    /// A friction study of two protocols, the peak rising with friction in both; in the
    /// second the frictionless bed was not at rest.
    fn friction_study() -> StudyResult {
        let mut s = thickness_study(&[(0.08, 1000.0)], &[0.0]);
        s.rows.clear();
        for (p, name) in ["lowered", "raised"].iter().enumerate() {
            for (k, mu) in [0.0, 0.2, 0.5, 1.0].iter().enumerate() {
                for j in 0..3 {
                    let mut r = CaseMetrics::new(
                        4 * p + k,
                        vec![
                            ("variant".into(), format!("\"{name}\"")),
                            ("material.friction".into(), mu.to_string()),
                        ],
                        &Scenario::paper(),
                        &Summary {
                            end_reason: crate::run::drop::RunEnd::Rest,
                            ..Default::default()
                        },
                        &[],
                        &AnalysisKeys::default(),
                    );
                    r.realisation = j;
                    r.friction = *mu;
                    r.bed_thickness_target_m = 0.08;
                    r.max_peak_n = 1000.0 + 500.0 * mu + 10.0 * j as f64;
                    r.crater_depth_m = 0.05 - 0.01 * mu - 0.001 * j as f64;
                    r.bed_at_rest = Some(!(p == 1 && *mu == 0.0));
                    s.rows.push(r);
                }
            }
        }
        s
    }

    #[test]
    fn each_friction_protocol_is_compared_over_its_beds_at_rest() {
        let s = friction_study();
        assert_eq!(s.kind(), StudyKind::Friction);
        let c = comparisons(&[s]);
        let a = row(&c, "peak force vs mu_pp (Fig. 10a) [lowered]");
        assert_eq!(a.verdict, Verdict::Agrees, "{a:?}");
        assert!(!a.why.contains("not at rest"), "{a:?}");
        let b = row(&c, "peak force vs mu_pp (Fig. 10a) [raised]");
        assert_eq!(b.verdict, Verdict::Agrees, "{b:?}");
        assert!(
            b.why.contains("beds not at rest left out: mu_pp = 0"),
            "{b:?}"
        );
        let cr = row(&c, "crater depth vs mu_pp (Fig. 10b) [raised]");
        assert_eq!(cr.verdict, Verdict::Agrees, "{cr:?}");
        // No P_b in these runs: nothing to say about it.
        assert_eq!(row(&c, "P_b vs mu_pp").verdict, Verdict::NotSupported);
    }

    /// A run that the window ended with the projectile off the plate and still sinking has a
    /// crater that is a lower bound: flagged from its last sample, counted in the crater row;
    /// one that came to rest, reached the plate or rose is final.
    #[test]
    fn a_crater_the_window_cut_short_is_a_lower_bound() {
        let sample = |vz: f64| Sample {
            time_s: 0.1,
            bottom_force_n: 30.0,
            projectile_force_n: 5.0,
            projectile_z_m: 0.03,
            projectile_vz_m_s: vz,
            kinetic_energy_j: 0.0,
            container_force_n: 30.0,
            projectile_bottom_m: f64::NAN,
            projectile_orientation: [f64::NAN; 4],
            projectile_omega_rad_s: [f64::NAN; 3],
            energy: None,
        };
        let window = crate::run::drop::RunEnd::Window { duration_s: 0.05 };
        let final_of = |end: &crate::run::drop::RunEnd, plate: bool, vz: f64| {
            let summary = Summary {
                end_reason: end.clone(),
                reached_plate: plate,
                ..Default::default()
            };
            CaseMetrics::new(
                0,
                vec![],
                &Scenario::paper(),
                &summary,
                &[sample(-1.0), sample(vz)],
                &AnalysisKeys::default(),
            )
            .crater_final
        };
        assert!(!final_of(&window, false, -0.35));
        assert!(final_of(&window, false, -0.005), "below run.rest_speed");
        assert!(final_of(&window, true, -0.35), "on the plate");
        assert!(final_of(&window, false, 0.2), "rising");
        assert!(final_of(&crate::run::drop::RunEnd::Rest, false, -0.35));
        let mut s = friction_study();
        for r in s.rows.iter_mut().filter(|r| r.friction == 1.0) {
            r.crater_final = false;
        }
        let c = comparisons(&[s]);
        let cr = row(&c, "crater depth vs mu_pp (Fig. 10b) [lowered]");
        assert!(
            cr.why.contains("3 of 12 runs' craters are lower bounds"),
            "{cr:?}"
        );
        let pk = row(&c, "peak force vs mu_pp (Fig. 10a) [lowered]");
        assert!(!pk.why.contains("lower bound"), "{pk:?}");
        // The raised protocol's frictionless beds were not at rest: its trend leaves their
        // three runs out, and so does the count.
        let cr = row(&c, "crater depth vs mu_pp (Fig. 10b) [raised]");
        assert!(
            cr.why.contains("3 of 9 runs' craters are lower bounds"),
            "{cr:?}"
        );
        // The bounds analysis: the true crater lies between the measured depth and the bed's
        // thickness. Lower bounds at the highest friction could be the deepest craters: they
        // decide the trend, which then cannot tell.
        // Every crater of an 8 cm bed final but at friction `open`: lower bounds there.
        let open_at = |open: f64| {
            let mut s = friction_study();
            for r in s.rows.iter_mut() {
                r.bed_thickness_m = 0.08;
                r.crater_final = r.friction != open;
            }
            comparisons(&[s])
        };
        let c = open_at(1.0);
        let cr = row(&c, "crater depth vs mu_pp (Fig. 10b) [lowered]");
        assert_eq!(cr.verdict, Verdict::CannotTell, "{cr:?}");
        assert!(cr.why.contains("the lower bounds decide it"), "{cr:?}");
        // Lower bounds at the lowest friction, as deep as the bed, only steepen the fall.
        let c = open_at(0.0);
        let cr = row(&c, "crater depth vs mu_pp (Fig. 10b) [lowered]");
        assert_eq!(cr.verdict, Verdict::Agrees, "{cr:?}");
        assert!(
            cr.why
                .contains("the same with those craters as deep as the bed"),
            "{cr:?}"
        );
    }

    #[test]
    fn the_report_states_no_quantity_its_comparison_calls_not_supported() {
        // Beds of 0 to 0.8 cm: H_c is not supported, so neither the text nor the figure
        // states one, though the case means give one.
        let s = thickness_study(
            &[
                (0.0, 13_460.0),
                (0.002, 11_000.0),
                (0.004, 9_000.0),
                (0.006, 7_800.0),
                (0.008, 6_730.0),
            ],
            &[-0.01, 0.0, 0.01],
        );
        assert!(s.thickness().is_some_and(|t| t.h_c_m.is_some()));
        let dir = std::env::temp_dir().join(format!("sandbag-report-hc-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let page = crate::study::report::write_report(&dir, "t", &[s], &[], None).unwrap();
        let html = std::fs::read_to_string(page).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(html.contains("H_c is not stated"), "{html}");
        assert!(!html.contains("H_c = "), "{html}");
        assert!(html.contains("H_c not stated"), "the figure's caption");
    }
}
