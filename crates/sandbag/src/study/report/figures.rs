//! A study's figures (the paper's Figs. 4-12 and 14-16), PNG and SVG, under `figures/`.

use crate::output::plot::{Chart, Curve, Kind, figure};
use crate::paper;
use crate::run::drop::Sample;
use crate::study::analysis::{self, CaseMetrics};
use crate::study::report::comparison::{comparisons, fmt_num, may_state, rows};
use crate::study::result::{StudyKind, StudyResult};
use crate::study::stats::Stat;
use std::path::{Path, PathBuf};

fn chart(title: &str, x: &str, y: &str, curves: Vec<Curve>) -> Chart {
    Chart::new(title, x, y, curves)
}

/// A short label of a case from its swept values: "H = 2 cm", "mu = 0.5", "mu_dep = 0.1".
pub(crate) fn case_label(r: &CaseMetrics, kind: StudyKind) -> String {
    match kind {
        StudyKind::Thickness => format!("H = {} cm", fmt_num(100.0 * r.bed_thickness_target_m)),
        StudyKind::Friction => format!("mu_pp = {}", fmt_num(r.friction)),
        StudyKind::Packing => format!("C0 = {:.3}", r.packing_fraction),
        StudyKind::Sensitivity
        | StudyKind::Other
        | StudyKind::ImpactLaws
        | StudyKind::Stiffness => r
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The study's figures into `dir/figures/`, PNG and SVG; returns (stem, caption) of each.
pub fn figures(dir: &Path, s: &StudyResult) -> crate::Result<Vec<(PathBuf, String)>> {
    let mut v = study_figures(dir, s)?;
    v.extend(micro_figures(dir, s)?);
    Ok(v)
}

/// §5: contact-force PDFs and plate profiles at the peak, one plot per family of cases.
fn micro_figures(dir: &Path, s: &StudyResult) -> crate::Result<Vec<(PathBuf, String)>> {
    let fig_dir = dir.join("figures");
    let mut out = Vec::new();
    // §5: contact-force PDFs and plate profiles at the peak, one plot per family of cases
    // (cases that set the same keys: the thickness, friction and packing groups of `chains`).
    let mut families: Vec<(Vec<String>, Vec<usize>)> = Vec::new();
    for (k, r) in s.rows.iter().enumerate() {
        if s.snaps.get(k).is_none_or(|v| v.is_empty()) {
            continue;
        }
        let keys: Vec<String> = r
            .values
            .iter()
            .map(|v| v.0.clone())
            .filter(|k| !k.starts_with("output.") && k != "bed.parent_thickness")
            .collect();
        match families.iter_mut().find(|f| f.0 == keys) {
            Some(f) => f.1.push(k),
            None => families.push((keys, vec![k])),
        }
    }
    for (fi, (keys, members)) in families.iter().enumerate() {
        let label = |k: usize| snap_label(&s.rows[k]);
        // The stress-wave peak P_b where there is one (the moment of the paper's Figs. 14-16
        // for thick beds, where its projectile never reaches the plate), else the peak.
        let peak = |k: usize| {
            let v = &s.snaps[k];
            v.iter()
                .find(|x| x.label == "P_b")
                .or_else(|| v.iter().find(|x| x.label == "peak"))
        };
        let pdfs: Vec<(String, Vec<f64>)> = members
            .iter()
            .filter_map(|&k| peak(k).map(|p| (label(k), p.grain_forces.clone())))
            .collect();
        let what = keys
            .iter()
            .filter(|k| *k != "bed.thickness" || keys.len() == 1)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        let stem = fig_dir.join(format!("{}_force_pdf_{fi}", s.name));
        crate::output::chains::pdf_figure(
            &stem,
            &pdfs,
            &format!("Contact-force PDF at P_b, by {what}"),
        )?;
        out.push((stem, format!("Fig. 16 Probability density of the grain-grain normal contact forces (normalised by their mean) at the stress-wave peak P_b (at the maximum where a case has no P_b snapshot), by {what}.")));
        let profs: Vec<(String, crate::output::chains::PlateForces)> = members
            .iter()
            .filter_map(|&k| peak(k).map(|p| (label(k), p.plate.clone())))
            .collect();
        let rc = crate::setup::scenario::Scenario::from_toml(&s.scenario_toml, &Default::default())
            .map_or(0.095, |x| x.container.radius);
        let stem = fig_dir.join(format!("{}_plate_profiles_{fi}", s.name));
        crate::output::chains::profiles_figure(
            &stem,
            &profs,
            rc,
            &format!("Plate pressure at P_b, by {what}"),
        )?;
        out.push((stem, format!("Fig. 14 (lower) Radial profile of the force on the bottom plate at the stress-wave peak P_b (at the maximum where a case has no P_b snapshot; annuli of 1 cm), by {what}.")));
    }
    Ok(out)
}

/// Where a study's figures go, and the list of those written.
struct Sink<'a> {
    dir: PathBuf,
    name: &'a str,
    out: Vec<(PathBuf, String)>,
}

impl Sink<'_> {
    /// Write the figure `name` of `charts` and keep it with its caption.
    fn put(
        &mut self,
        name: &str,
        caption: String,
        charts: Vec<Chart>,
        cols: usize,
        size: (u32, u32),
    ) -> crate::Result<()> {
        let stem = self.dir.join(format!("{}_{name}", self.name));
        figure(&stem, &charts, cols, size)?;
        self.out.push((stem, caption));
        Ok(())
    }
}

fn study_figures(dir: &Path, s: &StudyResult) -> crate::Result<Vec<(PathBuf, String)>> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(crate::Error::io(&fig_dir))?;
    let mut sink = Sink {
        dir: fig_dir,
        name: &s.name,
        out: Vec::new(),
    };
    // A study of variants has dozens of cases: its histories are in the case folders.
    if !matches!(s.kind(), StudyKind::Sensitivity | StudyKind::Stiffness) {
        history_figures(&mut sink, s)?;
    }
    match s.kind() {
        StudyKind::Sensitivity => sensitivity_figures(&mut sink, s)?,
        StudyKind::Thickness => thickness_figures(&mut sink, s)?,
        kind @ (StudyKind::Friction | StudyKind::Packing) => trend_figures(&mut sink, s, kind)?,
        StudyKind::Other => other_figures(&mut sink, s)?,
        StudyKind::ImpactLaws => impact_laws_figures(&mut sink, s)?,
        StudyKind::Stiffness => {
            if let Some(x) = s.stiffness() {
                super::stiffness::figures(&mut |n, c, ch| sink.put(n, c, ch, 2, (1200, 600)), &x)?;
            }
        }
    }
    if !matches!(
        s.kind(),
        StudyKind::Sensitivity | StudyKind::ImpactLaws | StudyKind::Stiffness
    ) {
        let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
            sink.put(n, c, ch, cols, size)
        };
        super::energy::energy_figures(&mut put, s, case_label)?;
    }
    Ok(sink.out)
}

/// A quantity of every case with its spread: the case means with their 95 % intervals (error
/// bars; none for a case of one realisation) and each realisation's own point, faint.
struct Spread {
    means: Vec<(f64, f64)>,
    bars: Vec<(f64, f64)>,
    each: Vec<(f64, f64)>,
}

impl Spread {
    /// Over the runs of each case that did not diverge: x of the case (of its mean row, so the
    /// mean C0 for a packing study), y of each realisation (None: it has none), both scaled.
    fn of(
        s: &StudyResult,
        x: impl Fn(&CaseMetrics) -> f64,
        y: impl Fn(&CaseMetrics) -> Option<f64>,
        scale: (f64, f64),
    ) -> Self {
        Self::of_rows(&s.rows, x, y, scale)
    }

    /// As `of`, for a quantity that may be negative (the buffer ratio).
    fn of_signed(
        s: &StudyResult,
        x: impl Fn(&CaseMetrics) -> f64,
        y: impl Fn(&CaseMetrics) -> Option<f64>,
        scale: (f64, f64),
    ) -> Self {
        Self::of_rows_as(&s.rows, x, y, scale, false)
    }

    fn of_rows(
        rows: &[CaseMetrics],
        x: impl Fn(&CaseMetrics) -> f64,
        y: impl Fn(&CaseMetrics) -> Option<f64>,
        scale: (f64, f64),
    ) -> Self {
        Self::of_rows_as(rows, x, y, scale, true)
    }

    fn of_rows_as(
        rows: &[CaseMetrics],
        x: impl Fn(&CaseMetrics) -> f64,
        y: impl Fn(&CaseMetrics) -> Option<f64>,
        scale: (f64, f64),
        positive: bool,
    ) -> Self {
        let mut v: Vec<((f64, f64), (f64, f64), Vec<(f64, f64)>)> = Vec::new();
        for g in analysis::case_groups(rows) {
            let ok: Vec<&CaseMetrics> = g.into_iter().filter(|r| !r.diverged).collect();
            let Some(m) = analysis::mean_of(&ok) else {
                continue;
            };
            let ys: Vec<f64> = ok.iter().filter_map(|r| y(r)).collect();
            // Every quantity plotted with bars but the buffer ratio cannot be negative: its
            // bars are those of summary.csv (`Stat::of_positive`).
            let st = if positive {
                Stat::of_positive(&ys)
            } else {
                Stat::of(&ys)
            };
            let Some(st) = st else { continue };
            let xm = scale.0 * x(&m);
            let bar = st
                .ci
                .map_or((f64::NAN, f64::NAN), |c| (scale.1 * c.0, scale.1 * c.1));
            let each = ok
                .iter()
                .filter_map(|r| y(r).map(|yv| (scale.0 * x(r), scale.1 * yv)))
                .collect();
            v.push(((xm, scale.1 * st.mean), bar, each));
        }
        v.sort_by(|a, b| a.0.0.total_cmp(&b.0.0));
        Spread {
            means: v.iter().map(|x| x.0).collect(),
            bars: v.iter().map(|x| x.1).collect(),
            each: v.into_iter().flat_map(|x| x.2).collect(),
        }
    }

    /// The means with error bars (named `name`) and the realisations faint, in colour `col`.
    fn curves(&self, name: &str, col: usize) -> Vec<Curve> {
        let mut v = vec![
            Curve::line(name, self.means.clone())
                .with(Kind::Points, col)
                .with_bars(self.bars.clone()),
        ];
        if self.each.len() > self.means.len() {
            v.push(Curve::line("", self.each.clone()).with(Kind::Faint, col));
        }
        v
    }
}

/// The histories of one case's realisations, each shifted in time so that its first contact
/// falls at their mean first contact (the bed surfaces of realisations differ by a fraction of
/// a grain, and so do their arrival times), in ms and kN: the mean curve, the band from the
/// lowest to the highest realisation at each time, and each shifted history. On the first
/// realisation's times, where every realisation has a sample.
struct Aligned {
    mean: Vec<(f64, f64)>,
    band: Vec<(f64, f64)>,
    each: Vec<Vec<(f64, f64)>>,
}

fn aligned(runs: &[(&CaseMetrics, &[Sample])]) -> Aligned {
    let t_mean = runs.iter().map(|r| r.0.contact_time_s).sum::<f64>() / runs.len().max(1) as f64;
    let each: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|(r, h)| {
            let shift = t_mean - r.contact_time_s;
            h.iter()
                .map(|x| (1e3 * (x.time_s + shift), 1e-3 * x.bottom_force_n))
                .collect()
        })
        .collect();
    let at = |v: &[(f64, f64)], t: f64| -> Option<f64> {
        let k = v.partition_point(|p| p.0 < t);
        if k == 0 {
            return (v.first()?.0 == t).then(|| v[0].1);
        }
        let (a, b) = (v[k - 1], *v.get(k)?);
        Some(if b.0 > a.0 {
            a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
        } else {
            b.1
        })
    };
    let mut mean = Vec::new();
    let mut band = Vec::new();
    if let Some(first) = each.first() {
        for &(t, _) in first {
            let ys: Option<Vec<f64>> = each.iter().map(|v| at(v, t)).collect();
            if let Some(ys) = ys {
                mean.push((t, ys.iter().sum::<f64>() / ys.len() as f64));
                band.push((
                    ys.iter().copied().fold(f64::INFINITY, f64::min),
                    ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ));
            }
        }
    }
    Aligned { mean, band, each }
}

/// The realisations of each case with their histories (runs that diverged left out).
fn case_histories(s: &StudyResult) -> Vec<Vec<(&CaseMetrics, &[Sample])>> {
    analysis::case_group_indices(&s.rows)
        .into_iter()
        .map(|g| {
            g.into_iter()
                .filter(|&k| !s.rows[k].diverged)
                .filter_map(|k| s.histories.get(k).map(|h| (&s.rows[k], h.as_slice())))
                .collect::<Vec<_>>()
        })
        .filter(|g| !g.is_empty())
        .collect()
}

/// The force histories: every case's mean on one axis (Figs. 5, 9, 12), and one panel per
/// case with its realisations (Fig. 5; for every study with several realisations).
fn history_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let kind = s.kind();
    let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
        sink.put(n, c, ch, cols, size)
    };
    let t_ms = "time since release (ms)";
    let f_kn = "bottom force (kN)";
    let cases = case_histories(s);
    let several = cases.iter().any(|g| g.len() > 1);
    let all: Vec<Curve> = cases
        .iter()
        .map(|g| {
            let m = analysis::mean_of(&g.iter().map(|x| x.0).collect::<Vec<_>>())
                .expect("a case has runs");
            Curve::line(&case_label(&m, kind), aligned(g).mean)
        })
        .collect();
    let (fig_all, fig_panels) = match kind {
        StudyKind::Thickness => ("Fig. 5", true),
        StudyKind::Friction => ("Fig. 9", several),
        StudyKind::Packing => ("Fig. 12", several),
        StudyKind::Sensitivity
        | StudyKind::Other
        | StudyKind::ImpactLaws
        | StudyKind::Stiffness => ("", several),
    };
    let over = if several {
        " (the mean over its bed realisations, aligned on first contact)"
    } else {
        ""
    };
    put(
        "histories",
        format!("{fig_all} Bottom-plate force of every case{over} on one axis."),
        vec![chart("Bottom-plate force", t_ms, f_kn, all)],
        1,
        (1100, 650),
    )?;
    if fig_panels {
        let panels: Vec<Chart> = cases
            .iter()
            .map(|g| {
                let rows: Vec<&CaseMetrics> = g.iter().map(|x| x.0).collect();
                let m = analysis::mean_of(&rows).expect("a case has runs");
                let a = aligned(g);
                let mut curves = Vec::new();
                if g.len() > 1 {
                    curves.push(
                        Curve::line("", a.mean.clone())
                            .with(Kind::Band, 0)
                            .with_bars(a.band.clone()),
                    );
                    for e in &a.each {
                        curves.push(Curve::line("", e.clone()).with(Kind::FaintLine, 0));
                    }
                }
                curves.push(Curve::line("", a.mean).with(Kind::Line, 0));
                let mut c = chart(&case_label(&m, kind), t_ms, f_kn, curves);
                // Mark the two peaks (their means).
                for (p, name, col) in [(m.p_b, "P_b", 1), (m.p_a, "P_a", 3)] {
                    if let Some(p) = p {
                        c.curves.push(
                            Curve::line(name, vec![(1e3 * p.time_s, 1e-3 * p.force_n)])
                                .with(Kind::Points, col),
                        );
                    }
                }
                c
            })
            .collect();
        let cols = 4;
        let rows = panels.len().div_ceil(cols) as u32;
        let what = if several {
            "the mean over its bed realisations (aligned on first contact: each shifted so that its contact falls at their mean contact time), the band from the lowest to the highest realisation, each realisation faint; P_b and P_a marked at their means"
        } else {
            "P_b and P_a marked"
        };
        put(
            "histories_panels",
            format!(
                "{} Bottom-plate force, one panel per case: {what}.",
                if kind == StudyKind::Thickness {
                    "Fig. 5"
                } else {
                    fig_all
                }
            ),
            panels,
            cols,
            (1400, 300 * rows.max(1)),
        )?;
    }
    Ok(())
}

/// Said of every figure with error bars.
const BARS: &str = "Points: case means over the bed realisations, bars their 95 % interval (Student t), faint: each realisation.";

/// §3: the peaks against H (Fig. 6a), the maximum peak and lambda with H_c (Fig. 6b), dS and
/// dt between the peaks with the fits (Fig. 7), duration and crater (Fig. 8).
fn thickness_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let paper = s.paper_like();
    let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
        sink.put(n, c, ch, cols, size)
    };
    let Some(t) = s.thickness() else {
        return Ok(());
    };
    let u = s.thickness_uncertainty();
    let h = |r: &CaseMetrics| r.bed_thickness_target_m;
    let cm_kn = (100.0, 1e-3);
    let pb = Spread::of(s, h, |r| r.p_b.map(|p| p.force_n), cm_kn);
    let pa = Spread::of(s, h, |r| r.p_a.map(|p| p.force_n), cm_kn);
    let mut curves = pb.curves("P_b (stress wave)", 0);
    curves.extend(pa.curves("P_a (projectile on the plate)", 1));
    put(
        "peaks_vs_thickness",
        format!(
            "Fig. 6a The stress-wave peak P_b and the direct-hit peak P_a against the bed thickness. {BARS}"
        ),
        vec![chart(
            "P_a and P_b against H",
            "bed thickness H (cm)",
            "peak bottom force (kN)",
            curves,
        )],
        1,
        (1000, 600),
    )?;
    // Nothing the study's own comparison calls not supported is drawn.
    let cmp = comparisons(std::slice::from_ref(s));
    let hc_ok = may_state(&cmp, rows::H_C).is_ok();
    let hc: Vec<(f64, String)> = t
        .h_c_m
        .filter(|_| hc_ok)
        .map(|x| vec![(100.0 * x, format!("H_c = {:.2} cm", 100.0 * x))])
        .unwrap_or_default();
    let hc_span: Vec<(f64, f64, String)> = u
        .as_ref()
        .filter(|_| hc_ok)
        .and_then(|u| u.h_c_m.ci)
        .map(|(a, b)| vec![(100.0 * a, 100.0 * b, "95 % interval of H_c".to_string())])
        .unwrap_or_default();
    let max = Spread::of(s, h, |r| Some(r.max_peak_n), cm_kn);
    let h_top = 100.0 * t.rows.last().map_or(0.08, |r| r.0);
    let mut c1 = chart(
        "Maximum peak against H",
        "bed thickness H (cm)",
        "max(P_a, P_b) (kN)",
        max.curves("ours", 0),
    );
    c1.curves.push(
        Curve::line(
            "plateau (median, thicker half)",
            vec![(0.0, 1e-3 * t.plateau_n), (h_top, 1e-3 * t.plateau_n)],
        )
        .with(Kind::Dashed, 5),
    );
    c1.vlines = hc.clone();
    c1.vspans = hc_span.clone();
    let p0 = t.p0_n;
    let lambda = Spread::of_signed(s, h, |r| Some((p0 - r.max_peak_n) / p0), (100.0, 100.0));
    let mut c2 = chart(
        "Buffer ratio against H",
        "bed thickness H (cm)",
        "lambda = (P0 - P) / P0 (%)",
        lambda.curves("ours", 0),
    );
    if paper {
        c2.curves.push(
            Curve::line(
                &format!(
                    "paper: {:.0} % beyond H_c",
                    100.0 * paper::LAMBDA_BEYOND_H_C
                ),
                vec![
                    (100.0 * paper::H_C_M, 100.0 * paper::LAMBDA_BEYOND_H_C),
                    (
                        100.0 * paper::STOPS_INSIDE_AT_M,
                        100.0 * paper::LAMBDA_BEYOND_H_C,
                    ),
                ],
            )
            .with(Kind::Dashed, 4),
        );
    }
    c2.vlines = hc;
    c2.vspans = hc_span;
    put(
        "max_peak_and_lambda",
        format!(
            "Fig. 6b Maximum peak and buffer ratio against H (P0 = {:.2} kN from {}); H_c is where a fitted decay P_inf + A exp(-H / l) of the case means comes within {:.0} % of its plateau P_inf, shaded: its 95 % bootstrap interval over the realisations{}. {BARS}",
            t.p0_n / 1e3,
            t.p0_source,
            100.0 * t.band,
            match (&u, may_state(&cmp, rows::H_C)) {
                (_, Err(why)) => format!(" (H_c not stated: {why})"),
                (Some(u), Ok(())) => format!(" (H_c = {} cm)", u.h_c_m.text(100.0, 2)),
                (None, Ok(())) => String::new(),
            }
        ),
        vec![c1, c2],
        2,
        (1500, 600),
    )?;
    let both = |r: &CaseMetrics| r.peak_ds_m.is_some() && r.peak_dt_s.is_some();
    let ds = Spread::of(s, h, |r| r.peak_ds_m.filter(|_| both(r)), (100.0, 100.0));
    let dt = Spread::of(s, h, |r| r.peak_dt_s.filter(|_| both(r)), (100.0, 1e3));
    let span = |v: &[(f64, f64)]| {
        (
            v.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
            v.iter().map(|p| p.0).fold(0.0, f64::max),
        )
    };
    let (a, b) = span(&ds.means);
    let ds_line = |h: f64| paper::DS_FIT.0 * h + paper::DS_FIT.1;
    let (below, above, brk) = (
        |h: f64| paper::DT_FIT_BELOW.0 * h + paper::DT_FIT_BELOW.1,
        |h: f64| paper::DT_FIT_ABOVE.0 * h + paper::DT_FIT_ABOVE.1,
        paper::DT_BREAK_CM,
    );
    let mut ds_curves = ds.curves("ours", 0);
    if paper {
        ds_curves.push(
            Curve::line(
                &format!("paper: {} H - {}", paper::DS_FIT.0, -paper::DS_FIT.1),
                vec![(a, ds_line(a)), (b, ds_line(b))],
            )
            .with(Kind::Dashed, 4),
        );
    }
    if let Some(f) = t.ds_fit.filter(|_| may_state(&cmp, rows::DS_FIT).is_ok()) {
        let name = match &u {
            Some(u) if u.ds_slope.ci.is_some() => format!(
                "fit: slope {}, intercept {}",
                u.ds_slope.text(1.0, 2),
                u.ds_intercept_cm.text(1.0, 2)
            ),
            _ => format!("fit: {:.2} H {:+.2}", f.slope, f.intercept),
        };
        ds_curves.push(
            Curve::line(
                &name,
                vec![
                    (a, f.slope * a + f.intercept),
                    (b, f.slope * b + f.intercept),
                ],
            )
            .with(Kind::Dashed, 0),
        );
    }
    let mut dt_curves = dt.curves("ours", 1);
    if paper {
        dt_curves.push(
            Curve::line("paper", vec![(1.0, below(1.0)), (brk, below(brk))]).with(Kind::Dashed, 4),
        );
        dt_curves.push(
            Curve::line("", vec![(brk, above(brk)), (6.0, above(6.0))]).with(Kind::Dashed, 4),
        );
    }
    if let Some(f) = t.dt_fit.filter(|_| may_state(&cmp, rows::DT_FIT).is_ok()) {
        let (a, b) = span(&dt.means);
        let name = match &u {
            Some(u) if u.dt_break_cm.ci.is_some() => format!(
                "fit, break at {} cm; slopes {} and {}",
                u.dt_break_cm.text(1.0, 2),
                u.dt_lower_slope.text(1.0, 2),
                u.dt_upper_slope.text(1.0, 2)
            ),
            _ => format!("fit, break at {:.2} cm", f.break_x),
        };
        dt_curves.push(
            Curve::line(
                &name,
                vec![
                    (a, f.lower.slope * a + f.lower.intercept),
                    (f.break_x, f.lower.slope * f.break_x + f.lower.intercept),
                ],
            )
            .with(Kind::Dashed, 1),
        );
        dt_curves.push(
            Curve::line(
                "",
                vec![
                    (f.break_x, f.upper.slope * f.break_x + f.upper.intercept),
                    (b, f.upper.slope * b + f.upper.intercept),
                ],
            )
            .with(Kind::Dashed, 1),
        );
    }
    put(
        "ds_dt",
        format!(
            "Fig. 7 Projectile travel dS and time dt between the two peaks, with least-squares fits to the case means (coefficients with their 95 % bootstrap intervals) and the paper's lines. {BARS}"
        ),
        vec![
            chart(
                "dS between the peaks",
                "bed thickness H (cm)",
                "dS (cm)",
                ds_curves,
            ),
            chart(
                "dt between the peaks",
                "bed thickness H (cm)",
                "dt (ms)",
                dt_curves,
            ),
        ],
        2,
        (1500, 600),
    )?;
    let dur = Spread::of(s, h, |r| Some(r.impact_duration_s), (100.0, 1e3));
    let crater = Spread::of(
        s,
        h,
        |r| (r.bed_thickness_target_m > 0.0).then_some(r.crater_depth_m),
        (100.0, 100.0),
    );
    put(
        "duration_crater",
        format!(
            "Fig. 8 Impact duration (bottom force above its pre-impact value by more than {:.0} % of its rise) and crater depth against H. {BARS}",
            100.0 * s.keys.duration_fraction
        ),
        vec![
            chart(
                "Impact duration",
                "bed thickness H (cm)",
                "duration (ms)",
                dur.curves("", 0),
            ),
            chart(
                "Crater depth",
                "bed thickness H (cm)",
                "crater depth (cm)",
                crater.curves("", 1),
            ),
        ],
        2,
        (1500, 600),
    )?;
    Ok(())
}

/// §4: the peak and the crater against friction (Fig. 10) or packing (Fig. 11).
fn trend_figures(sink: &mut Sink, s: &StudyResult, kind: StudyKind) -> crate::Result<()> {
    let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
        sink.put(n, c, ch, cols, size)
    };
    let (x, xl, fig) = if kind == StudyKind::Friction {
        (
            (|r: &CaseMetrics| r.friction) as fn(&CaseMetrics) -> f64,
            "particle friction mu_pp",
            "Fig. 10",
        )
    } else {
        (
            (|r: &CaseMetrics| r.packing_fraction_global) as fn(&CaseMetrics) -> f64,
            "packing fraction C0 (global: solid volume over pi R^2 H)",
            "Fig. 11",
        )
    };
    if kind == StudyKind::Friction {
        // One curve per protocol, in each of four panels.
        let protocols = crate::study::report::comparison::protocols(s);
        let panel = |title: &str, ylabel: &str, y: fn(&CaseMetrics) -> Option<f64>, scale: f64| {
            let mut curves = Vec::new();
            for (k, (name, rows)) in protocols.iter().enumerate() {
                let sp = Spread::of_rows(rows, x, y, (1.0, scale));
                let label = if name.is_empty() {
                    "ours"
                } else {
                    name.as_str()
                };
                curves.extend(sp.curves(label, k));
            }
            chart(title, xl, ylabel, curves)
        };
        put(
            "peak_crater",
            format!(
                "{fig} The largest bottom force, the stress-wave peak P_b, the direct-hit peak P_a and the crater depth against {xl}, one curve per protocol (lowered: the paper's, deposited at 0.5 and the friction changed, at rest again; raised: deposited at 0 and raised, one bed for every friction; frozen: the paper's deposited bed, the friction set at release). {BARS}"
            ),
            vec![
                panel(
                    "Largest force",
                    "max(P_a, P_b) (kN)",
                    |r| Some(r.max_peak_n),
                    1e-3,
                ),
                panel("P_b", "P_b (kN)", |r| r.p_b.map(|p| p.force_n), 1e-3),
                panel("P_a", "P_a (kN)", |r| r.p_a.map(|p| p.force_n), 1e-3),
                panel(
                    "Crater depth",
                    "crater depth (cm)",
                    |r| Some(r.crater_depth_m),
                    100.0,
                ),
            ],
            2,
            (1500, 1200),
        )?;
        return Ok(());
    }
    let peak = Spread::of(s, x, |r| Some(r.max_peak_n), (1.0, 1e-3));
    let crater = Spread::of(s, x, |r| Some(r.crater_depth_m), (1.0, 100.0));
    let at_own = if kind == StudyKind::Packing {
        " Each realisation is drawn at its own C0, the case mean at the mean C0."
    } else {
        ""
    };
    put(
        "peak_crater",
        format!("{fig} Peak bottom force and crater depth against {xl}. {BARS}{at_own}"),
        vec![
            chart(
                "Peak bottom force",
                xl,
                "peak force (kN)",
                peak.curves("", 0),
            ),
            chart(
                "Crater depth",
                xl,
                "crater depth (cm)",
                crater.curves("", 1),
            ),
        ],
        2,
        (1500, 600),
    )?;
    Ok(())
}

/// Any other study: the peak against its first swept key, if that is a number.
/// The largest bottom force against H: every variant in a panel of its own beside the
/// baseline (the first variant) and the paper's P0, 0.8 cm peak and plateau.
fn sensitivity_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let mut names: Vec<String> = Vec::new();
    for r in &s.rows {
        if let Some((_, v)) = r.values.iter().find(|(k, _)| k == "variant")
            && !names.contains(v)
        {
            names.push(v.clone());
        }
    }
    let spread = |name: &String| {
        let sub: Vec<CaseMetrics> = s
            .rows
            .iter()
            .filter(|r| r.values.iter().any(|(k, v)| k == "variant" && v == name))
            .cloned()
            .collect();
        Spread::of_rows(
            &sub,
            |r| r.bed_thickness_target_m,
            |r| Some(r.max_peak_n),
            (100.0, 1e-3),
        )
    };
    let plateau = 1e-3 * crate::study::sensitivity::paper_plateau_n();
    let paper_pts = vec![
        (0.0, 1e-3 * paper::P0_N),
        (0.8, 1e-3 * paper::PEAK_0_8_CM_N),
        (100.0 * paper::H_C_M, plateau),
        (8.0, plateau),
    ];
    let Some(base) = names.first() else {
        return Ok(());
    };
    let b = spread(base);
    let label = |n: &str| n.trim_matches('"').to_string();
    let mut charts = Vec::new();
    for name in names.iter().skip(1) {
        let v = spread(name);
        charts.push(chart(
            &label(name),
            "bed thickness H (cm)",
            "largest bottom force (kN)",
            vec![
                Curve::line(&label(base), b.means.clone()).with(Kind::Points, 9),
                Curve::line(&label(name), v.means.clone())
                    .with(Kind::Points, 0)
                    .with_bars(v.bars.clone()),
                Curve::line("the paper", paper_pts.clone()).with(Kind::Points, 1),
            ],
        ));
    }
    if charts.is_empty() {
        return Ok(());
    }
    let cols = charts.len().min(4);
    let rows = charts.len().div_ceil(cols) as u32;
    sink.put(
        "variants",
        format!(
            "The largest bottom force against H of every variant (bars: the 95 % interval over its bed realisations), beside {} (grey) and the paper's P0, 0.8 cm peak and plateau beyond H_c.",
            label(base)
        ),
        charts,
        cols,
        (1700, 420 * rows),
    )
}

fn other_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
        sink.put(n, c, ch, cols, size)
    };
    // Against the first swept key, if every case sweeps the same keys and its value
    // is a number (not for an explicit list of unlike cases).
    let keys = |r: &CaseMetrics| r.values.iter().map(|v| v.0.clone()).collect::<Vec<_>>();
    if let Some((k, _)) = s.rows.first().and_then(|r| r.values.first())
        && s.rows.iter().all(|r| keys(r) == keys(&s.rows[0]))
        && s.rows.iter().all(|r| r.values[0].1.parse::<f64>().is_ok())
    {
        let p = Spread::of(
            s,
            |r| r.values[0].1.parse().unwrap_or(0.0),
            |r| Some(r.max_peak_n),
            (1.0, 1e-3),
        );
        put(
            "peak",
            format!("Peak bottom force against {k}. {BARS}"),
            vec![chart(
                "Peak bottom force",
                k,
                "peak force (kN)",
                p.curves("", 0),
            )],
            1,
            (1000, 600),
        )?;
    }
    Ok(())
}

/// The impact-laws study: the depths against the total drop and collapsed on Uehara et al.'s
/// scaling, with the law's line for our measured angle of repose; the stopping times against
/// d / v0; the heaps' profiles.
fn impact_laws_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let Some(x) = s.impact_laws() else {
        return Ok(());
    };
    let mu = x.repose.as_ref().map(|r| r.mu);
    let main: Vec<&crate::study::impact_laws::LawCase> = x
        .cases
        .iter()
        .filter(|c| {
            (c.bed_thickness_m, c.grain_diameter_m, c.container_radius_m)
                == (x.main_bed_m, x.main_grain_m, x.main_container_m)
        })
        .collect();
    let series =
        |f: &dyn Fn(&crate::study::impact_laws::LawCase) -> bool, color: usize, name: &str| {
            let mut pts: Vec<&&crate::study::impact_laws::LawCase> =
                main.iter().filter(|c| f(c)).collect();
            pts.sort_by(|a, b| a.drop_height_m.total_cmp(&b.drop_height_m));
            Curve::line(
                name,
                pts.iter()
                    .map(|c| (1e2 * (c.drop_height_m + c.depth.mean), 1e2 * c.depth.mean))
                    .collect(),
            )
            .with_bars(
                pts.iter()
                    .map(|c| {
                        c.depth
                            .ci
                            .map_or((1e2 * c.depth.mean, 1e2 * c.depth.mean), |(a, b)| {
                                (1e2 * a.max(0.0), 1e2 * b)
                            })
                    })
                    .collect(),
            )
            .with(Kind::Points, color)
        };
    use crate::study::impact_laws::{PAPER_DENSITY, PAPER_DIAMETER, is_papers_projectile};
    let paper_proj = |c: &crate::study::impact_laws::LawCase| {
        is_papers_projectile(c.projectile_density, c.projectile_diameter_m)
    };
    let mut curves = vec![
        series(&|c| paper_proj(c), 0, "5 cm, 4584 kg/m^3 (the paper's)"),
        series(
            &|c| (c.projectile_diameter_m - PAPER_DIAMETER).abs() < 1e-9 && !paper_proj(c),
            1,
            "5 cm, other densities",
        ),
        series(
            &|c| (c.projectile_diameter_m - PAPER_DIAMETER).abs() > 1e-9,
            2,
            "other diameters",
        ),
    ];
    if let (Some(mu), Some(c0)) = (mu, x.runs.first()) {
        let hs: Vec<f64> = (0..=72)
            .map(|k| 0.01 * 1.08f64.powi(k))
            .filter(|h| *h < 2.2)
            .collect();
        curves.push(
            Curve::line(
                &format!("Uehara et al. with mu = tan(theta_r) = {mu:.3}"),
                hs.iter()
                    .map(|&h| {
                        let d = crate::study::impact_laws::uehara_depth(
                            mu,
                            PAPER_DENSITY,
                            c0.bed_density,
                            PAPER_DIAMETER,
                            h,
                        );
                        (1e2 * (h + d), 1e2 * d)
                    })
                    .collect(),
            )
            .with(Kind::Dashed, 0),
        );
    }
    let mut put = |n: &str, c: String, ch: Vec<Chart>| sink.put(n, c, ch, 1, (1000, 600));
    put(
        "penetration",
        format!(
            "Penetration depth d of the projectile's lowest point against the total drop distance H = h + d (h = v0^2 / 2g), on the {:.0} cm bed. The dashed line: Uehara et al.'s law for the paper's projectile with our heaps' angle of repose, no parameter fitted. {BARS}",
            1e2 * x.main_bed_m
        ),
        vec![chart(
            "Penetration depth",
            "H = h + d (cm)",
            "d (cm)",
            curves,
        )],
    )?;
    // Collapse: d against (rho_p / rho_g)^(1/2) D^(2/3) H^(1/3); the law is a line of slope
    // 0.14 / mu through 0.
    let mut pts: Vec<(f64, f64)> = main
        .iter()
        .map(|c| {
            let scale = x
                .runs
                .iter()
                .find(|r| r.case == c.case)
                .map_or(f64::NAN, |r| {
                    (c.projectile_density / r.bed_density).sqrt()
                        * c.projectile_diameter_m.powf(2.0 / 3.0)
                        * (c.drop_height_m + c.depth.mean).cbrt()
                });
            (1e2 * scale, 1e2 * c.depth.mean)
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut curves = vec![Curve::line("case means", pts.clone()).with(Kind::Points, 0)];
    let xmax = pts.iter().map(|p| p.0).fold(0.0, f64::max);
    if let Some(mu) = mu {
        curves.push(
            Curve::line(
                &format!("0.14 / mu, mu = tan(theta_r) = {mu:.3}"),
                vec![(0.0, 0.0), (xmax, 0.14 / mu * xmax)],
            )
            .with(Kind::Dashed, 1),
        );
    }
    if let Some(p) = x.prefactor.estimate {
        curves.push(
            Curve::line(
                &format!("our prefactor {p:.3}"),
                vec![(0.0, 0.0), (xmax, p * xmax)],
            )
            .with(Kind::Dashed, 2),
        );
    }
    put(
        "penetration_scaled",
        "The depths of every case on the main bed against Uehara et al.'s scaling (rho_p / rho_g)^(1/2) D^(2/3) H^(1/3): the law is a line through 0 of slope 0.14 / mu.".into(),
        vec![chart("Penetration depth, scaled", "(rho_p/rho_g)^(1/2) D^(2/3) H^(1/3) (cm)", "d (cm)", curves)],
    )?;
    // Goldman & Umbanhowar (2008): above v0 ~ sqrt(g D) one projectile's stopping time no
    // longer depends on its speed. The paper's projectile's drops against v0, the threshold
    // marked.
    let mut pts: Vec<(f64, f64)> = main
        .iter()
        .filter(|c| paper_proj(c) && c.impact_speed_m_s > 0.0)
        .map(|c| (c.impact_speed_m_s, 1e3 * c.stop_time.mean))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.len() >= 2 {
        let ymax = pts.iter().map(|p| p.1).fold(0.0, f64::max) * 1.2;
        let v_gd = (9.81 * PAPER_DIAMETER).sqrt();
        put(
            "stopping_time",
            format!(
                "Stopping time (first contact to the first moment the projectile stops or moves up) of the paper's projectile against its impact speed v0. Goldman & Umbanhowar (PRE 77, 021308, 2008) find it independent of v0 above v0 ~ sqrt(g D) = {v_gd:.2} m/s (dashed); the row judges the exponent of t_stop against v0 above it."
            ),
            vec![chart(
                "Stopping time",
                "v0 (m/s)",
                "t_stop (ms)",
                vec![
                    Curve::line("case means", pts).with(Kind::Points, 0),
                    Curve::line("sqrt(g D)", vec![(v_gd, 0.0), (v_gd, ymax)]).with(Kind::Dashed, 1),
                ],
            )],
        )?;
    }
    // The grain-size series: d / ((rho_p / rho_g)^(1/2) H^(1/3)) against D/d (one projectile)
    // and against D (D/d held); Uehara et al.'s law has no grain size, and D^(2/3).
    let scaled = |case: usize| -> Option<(f64, f64, f64)> {
        let c = x.cases.iter().find(|c| c.case == case)?;
        let r = x.runs.iter().find(|r| r.case == case)?;
        let y = c.depth.mean
            / ((c.projectile_density / r.bed_density).sqrt()
                * (c.drop_height_m + c.depth.mean).cbrt());
        Some((
            c.projectile_diameter_m / c.grain_diameter_m,
            c.projectile_diameter_m,
            y,
        ))
    };
    // m^(2/3) to cm^(2/3).
    let cm23 = 1e2f64.powf(2.0 / 3.0);
    let fixed: Vec<(f64, f64)> = x
        .fixed_projectile_cases
        .iter()
        .filter_map(|&k| scaled(k).map(|(r, _, y)| (r, cm23 * y)))
        .collect();
    let matched: Vec<(f64, f64)> = x
        .matched_ratio_cases
        .iter()
        .filter_map(|&k| scaled(k).map(|(_, d, y)| (1e2 * d, cm23 * y)))
        .collect();
    if fixed.len() >= 3 || matched.len() >= 3 {
        let sorted = |mut v: Vec<(f64, f64)>| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        let mut charts = Vec::new();
        if fixed.len() >= 3 {
            charts.push(chart(
                "One projectile, grains varied",
                "D/d",
                "d / ((rho_p/rho_g)^(1/2) H^(1/3)) (cm^(2/3))",
                vec![Curve::line("case means", sorted(fixed)).with(Kind::Points, 0)],
            ));
        }
        if matched.len() >= 3 {
            let m = sorted(matched);
            let (d0, y0) = m[0];
            let law: Vec<(f64, f64)> = m
                .iter()
                .map(|&(d, _)| (d, y0 * (d / d0).powf(2.0 / 3.0)))
                .collect();
            charts.push(chart(
                "D/d held, all scaled with D",
                "D (cm)",
                "d / ((rho_p/rho_g)^(1/2) H^(1/3)) (cm^(2/3))",
                vec![
                    Curve::line("case means", m).with(Kind::Points, 0),
                    Curve::line("D^(2/3) through the smallest", law).with(Kind::Dashed, 1),
                ],
            ));
        }
        sink.put(
            "grain_size",
            "The depth with the law's dependences on the drop and the bed's density taken out, d / ((rho_p/rho_g)^(1/2) H^(1/3)): left, one projectile on grains of three sizes (the law has no grain size: flat once D/d is large, Uehara et al.'s beads have D/d ~ 100); right, projectiles of three diameters at one D/d, the grains, the container and the bed scaled with D (the law: D^(2/3)).".into(),
            charts,
            2,
            (1000, 450),
        )?;
    }
    let mut put = |n: &str, c: String, ch: Vec<Chart>| sink.put(n, c, ch, 1, (1000, 600));
    if let Some(r) = &x.repose {
        put(
            "heaps",
            format!(
                "The grains' angle of repose: {} heaps of {} grains poured from a point source onto a rough base of fixed grains (`sandbag repose`), their median profiles over 8 sectors and the fitted flanks (from 80 % to 20 % of the apex height). {}.",
                r.heaps.len(),
                r.spec.grains,
                r.angle_text()
            ),
            vec![crate::output::repose::profile_chart(r)],
        )?;
    }
    Ok(())
}

/// A case's label for the micro-mechanics plots: its set values (not output.*), with the
/// measured packing where the deposition friction is set.
pub(crate) fn snap_label(r: &CaseMetrics) -> String {
    let mut parts: Vec<String> = r
        .values
        .iter()
        .filter(|(k, _)| !k.starts_with("output.") && k != "bed.parent_thickness")
        .map(|(k, v)| match k.as_str() {
            "bed.thickness" => format!(
                "H = {} cm",
                fmt_num(100.0 * v.parse::<f64>().unwrap_or(0.0))
            ),
            "material.friction" => format!("mu_pp = {v}"),
            "bed.deposition_friction" => format!("mu_dep = {v}"),
            _ => format!("{k} = {v}"),
        })
        .collect();
    if r.values.iter().any(|v| v.0 == "bed.deposition_friction") {
        parts.push(format!("C0 = {:.3}", r.packing_fraction));
    }
    parts.join(", ")
}
