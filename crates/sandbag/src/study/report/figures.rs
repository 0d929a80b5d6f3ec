//! A study's figures (the paper's Figs. 4-12 and 14-16), PNG and SVG, under `figures/`.

use crate::output::plot::{Chart, Curve, Kind, figure};
use crate::paper;
use crate::run::drop::Sample;
use crate::study::analysis::{CaseMetrics, points as pts};
use crate::study::result::{StudyKind, StudyResult};
use std::path::{Path, PathBuf};

fn history(s: &[Sample]) -> Vec<(f64, f64)> {
    s.iter()
        .map(|x| (1e3 * x.time_s, 1e-3 * x.bottom_force_n))
        .collect()
}

fn chart(title: &str, x: &str, y: &str, curves: Vec<Curve>) -> Chart {
    Chart {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        curves,
        vlines: vec![],
    }
}

/// A short label of a case from its swept values: "H = 2 cm", "mu = 0.5", "mu_dep = 0.1".
pub(crate) fn case_label(r: &CaseMetrics, kind: StudyKind) -> String {
    match kind {
        StudyKind::Thickness => format!("H = {} cm", fmt_num(100.0 * r.bed_thickness_target_m)),
        StudyKind::Friction => format!("mu_pp = {}", fmt_num(r.friction)),
        StudyKind::Packing => format!("C0 = {:.3}", r.packing_fraction),
        StudyKind::Other => r
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

fn fmt_num(x: f64) -> String {
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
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
    history_figures(&mut sink, s)?;
    match s.kind() {
        StudyKind::Thickness => thickness_figures(&mut sink, s)?,
        kind @ (StudyKind::Friction | StudyKind::Packing) => trend_figures(&mut sink, s, kind)?,
        StudyKind::Other => other_figures(&mut sink, s)?,
    }
    Ok(sink.out)
}

/// The force histories: every case on one axis (Figs. 5, 9, 12), and for a thickness study
/// one panel per bed with its peaks marked (Fig. 5).
fn history_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    let kind = s.kind();
    let mut put = |n: &str, c: String, ch: Vec<Chart>, cols: usize, size: (u32, u32)| {
        sink.put(n, c, ch, cols, size)
    };
    let t_ms = "time since release (ms)";
    let f_kn = "bottom force (kN)";
    // Force histories on one axis.
    let all: Vec<Curve> = s
        .rows
        .iter()
        .zip(&s.histories)
        .map(|(r, h)| Curve::line(&case_label(r, kind), history(h)))
        .collect();
    let (fig_all, fig_panels) = match kind {
        StudyKind::Thickness => ("Fig. 5", true),
        StudyKind::Friction => ("Fig. 9", false),
        StudyKind::Packing => ("Fig. 12", false),
        StudyKind::Other => ("", false),
    };
    put(
        "histories",
        format!("{fig_all} Bottom-plate force of every case on one axis."),
        vec![chart("Bottom-plate force", t_ms, f_kn, all)],
        1,
        (1100, 650),
    )?;
    if fig_panels {
        let panels: Vec<Chart> = s
            .rows
            .iter()
            .zip(&s.histories)
            .map(|(r, h)| {
                let mut c = chart(
                    &case_label(r, kind),
                    t_ms,
                    f_kn,
                    vec![Curve::line("", history(h))],
                );
                // Mark the two peaks.
                for (p, name, col) in [(r.p_b, "P_b", 1), (r.p_a, "P_a", 3)] {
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
        put(
            "histories_panels",
            "Fig. 5 Bottom-plate force, one panel per bed thickness, P_b and P_a marked.".into(),
            panels,
            cols,
            (1400, 300 * rows.max(1)),
        )?;
    }
    Ok(())
}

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
    let means = s.means();
    let rows: Vec<&CaseMetrics> = {
        let mut r: Vec<&CaseMetrics> = means.iter().collect();
        r.sort_by(|a, b| {
            a.bed_thickness_target_m
                .total_cmp(&b.bed_thickness_target_m)
        });
        r
    };
    let h = |r: &CaseMetrics| 100.0 * r.bed_thickness_target_m;
    let pb: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.p_b.map(|p| (h(r), 1e-3 * p.force_n)))
        .collect();
    let pa: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.p_a.map(|p| (h(r), 1e-3 * p.force_n)))
        .collect();
    put(
        "peaks_vs_thickness",
        "Fig. 6a The stress-wave peak P_b and the direct-hit peak P_a against the bed thickness."
            .into(),
        vec![chart(
            "P_a and P_b against H",
            "bed thickness H (cm)",
            "peak bottom force (kN)",
            vec![
                Curve::line("P_b (stress wave)", pb).with(Kind::Points, 0),
                Curve::line("P_a (projectile on the plate)", pa).with(Kind::Points, 1),
            ],
        )],
        1,
        (1000, 600),
    )?;
    let hc: Vec<(f64, String)> = t
        .h_c_m
        .map(|x| vec![(100.0 * x, format!("H_c = {:.2} cm", 100.0 * x))])
        .unwrap_or_default();
    let mut c1 = chart(
        "Maximum peak against H",
        "bed thickness H (cm)",
        "max(P_a, P_b) (kN)",
        vec![
            Curve::line(
                "ours",
                t.rows.iter().map(|r| (100.0 * r.0, 1e-3 * r.1)).collect(),
            )
            .with(Kind::Points, 0),
            Curve::line(
                "plateau (median, thicker half)",
                vec![
                    (0.0, 1e-3 * t.plateau_n),
                    (
                        100.0 * t.rows.last().map_or(0.08, |r| r.0),
                        1e-3 * t.plateau_n,
                    ),
                ],
            )
            .with(Kind::Dashed, 5),
        ],
    );
    c1.vlines = hc.clone();
    let mut c2 = chart(
        "Buffer ratio against H",
        "bed thickness H (cm)",
        "lambda = (P0 - P) / P0 (%)",
        vec![
            Curve::line(
                "ours",
                t.rows.iter().map(|r| (100.0 * r.0, 100.0 * r.2)).collect(),
            )
            .with(Kind::Points, 0),
        ],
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
    put(
        "max_peak_and_lambda",
        format!(
            "Fig. 6b Maximum peak and buffer ratio against H (P0 = {:.2} kN from {}); H_c is the smallest H beyond which every maximum peak lies within {:.0} % of P0 of the plateau (the median of the thicker half of the beds).",
            t.p0_n / 1e3,
            t.p0_source,
            100.0 * t.band
        ),
        vec![c1, c2],
        2,
        (1500, 600),
    )?;
    let both: Vec<&&CaseMetrics> = rows.iter().filter(|r| r.peak_ds_m.is_some()).collect();
    let ds: Vec<(f64, f64)> = both
        .iter()
        .map(|r| (h(r), 100.0 * r.peak_ds_m.unwrap()))
        .collect();
    let dt: Vec<(f64, f64)> = both
        .iter()
        .map(|r| (h(r), 1e3 * r.peak_dt_s.unwrap()))
        .collect();
    let span = |v: &[(f64, f64)]| {
        (
            v.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
            v.iter().map(|p| p.0).fold(0.0, f64::max),
        )
    };
    let (a, b) = span(&ds);
    let ds_line = |h: f64| paper::DS_FIT.0 * h + paper::DS_FIT.1;
    let (below, above, brk) = (
        |h: f64| paper::DT_FIT_BELOW.0 * h + paper::DT_FIT_BELOW.1,
        |h: f64| paper::DT_FIT_ABOVE.0 * h + paper::DT_FIT_ABOVE.1,
        paper::DT_BREAK_CM,
    );
    let mut ds_curves = vec![Curve::line("ours", ds.clone()).with(Kind::Points, 0)];
    if paper {
        ds_curves.push(
            Curve::line(
                &format!("paper: {} H - {}", paper::DS_FIT.0, -paper::DS_FIT.1),
                vec![(a, ds_line(a)), (b, ds_line(b))],
            )
            .with(Kind::Dashed, 4),
        );
    }
    if let Some(f) = t.ds_fit {
        ds_curves.push(
            Curve::line(
                &format!("fit: {:.2} H {:+.2}", f.slope, f.intercept),
                vec![
                    (a, f.slope * a + f.intercept),
                    (b, f.slope * b + f.intercept),
                ],
            )
            .with(Kind::Dashed, 0),
        );
    }
    let mut dt_curves = vec![Curve::line("ours", dt.clone()).with(Kind::Points, 1)];
    if paper {
        dt_curves.push(
            Curve::line("paper", vec![(1.0, below(1.0)), (brk, below(brk))]).with(Kind::Dashed, 4),
        );
        dt_curves.push(
            Curve::line("", vec![(brk, above(brk)), (6.0, above(6.0))]).with(Kind::Dashed, 4),
        );
    }
    if let Some(f) = t.dt_fit {
        let (a, b) = span(&dt);
        dt_curves.push(
            Curve::line(
                &format!("fit, break at {:.2} cm", f.break_x),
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
            "Fig. 7 Projectile travel dS and time dt between the two peaks, with least-squares fits and the paper's lines.".into(),
            vec![
                chart("dS between the peaks", "bed thickness H (cm)", "dS (cm)", ds_curves),
                chart("dt between the peaks", "bed thickness H (cm)", "dt (ms)", dt_curves),
            ],
            2,
            (1500, 600),
        )?;
    let dur: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (h(r), 1e3 * r.impact_duration_s))
        .collect();
    let crater: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.bed_thickness_target_m > 0.0)
        .map(|r| (h(r), 100.0 * r.crater_depth_m))
        .collect();
    put(
        "duration_crater",
        format!(
            "Fig. 8 Impact duration (bottom force above its pre-impact value by more than {:.0} % of its rise) and crater depth against H.",
            100.0 * s.keys.duration_fraction
        ),
        vec![
            chart(
                "Impact duration",
                "bed thickness H (cm)",
                "duration (ms)",
                vec![Curve::line("", dur).with(Kind::Points, 0)],
            ),
            chart(
                "Crater depth",
                "bed thickness H (cm)",
                "crater depth (cm)",
                vec![Curve::line("", crater).with(Kind::Points, 1)],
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
            (|r: &CaseMetrics| r.packing_fraction) as fn(&CaseMetrics) -> f64,
            "packing fraction C0 (core)",
            "Fig. 11",
        )
    };
    let means = s.means();
    let peak = pts(&means, x, |r| 1e-3 * r.max_peak_n);
    let crater = pts(&means, x, |r| 100.0 * r.crater_depth_m);
    put(
        "peak_crater",
        format!("{fig} Peak bottom force and crater depth against {xl}."),
        vec![
            chart(
                "Peak bottom force",
                xl,
                "peak force (kN)",
                vec![Curve::line("", peak).with(Kind::Points, 0)],
            ),
            chart(
                "Crater depth",
                xl,
                "crater depth (cm)",
                vec![Curve::line("", crater).with(Kind::Points, 1)],
            ),
        ],
        2,
        (1500, 600),
    )?;
    Ok(())
}

/// Any other study: the peak against its first swept key, if that is a number.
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
        let p = pts(
            &s.rows,
            |r| r.values[0].1.parse().unwrap_or(0.0),
            |r| 1e-3 * r.max_peak_n,
        );
        put(
            "peak",
            format!("Peak bottom force against {k}."),
            vec![chart(
                "Peak bottom force",
                k,
                "peak force (kN)",
                vec![Curve::line("", p).with(Kind::Points, 0)],
            )],
            1,
            (1000, 600),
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
