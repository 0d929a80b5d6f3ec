//! A study's figures (the paper's Figs. 4-12, PNG + SVG) and `report.html`: one
//! self-contained page (figures inline as SVG, no script, no network) with the paper's numbers
//! beside ours.

use crate::study::analysis::{self, CaseMetrics, ThicknessAnalysis, Trend};
use crate::run::drop::Sample;
use crate::output::plot::{Chart, Curve, Kind, figure};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Everything the report needs of one study.
pub struct StudyResult {
    pub name: String,
    /// The study file (TOML) and the scenario of its first case.
    pub study_toml: String,
    pub scenario_toml: String,
    pub rows: Vec<CaseMetrics>,
    /// Each case's time series, in case order.
    pub histories: Vec<Vec<Sample>>,
    pub keys: crate::study::spec::AnalysisKeys,
    /// Cases still missing (not run yet, or interrupted).
    pub missing: Vec<usize>,
    /// Each case's contact snapshots (empty where none were asked for), in case order.
    pub snaps: Vec<Vec<CaseSnap>>,
    /// Each case's folder, in case order.
    pub case_dirs: Vec<PathBuf>,
}

/// A contact snapshot of a case, as the report uses it.
pub struct CaseSnap {
    pub label: String,
    pub time_s: f64,
    pub bottom_force_n: f64,
    /// File stem of its pictures in the case's `snapshots/`.
    pub stem: String,
    pub grain_forces: Vec<f64>,
    pub plate: crate::output::chains::PlateForces,
}

/// Read the snapshots of a run folder (their `snapshots/*.json` and contacts CSVs).
pub fn read_snaps(dir: &Path) -> Vec<CaseSnap> {
    let sd = dir.join("snapshots");
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(&sd) else {
        return out;
    };
    let mut names: Vec<String> = rd
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    names.sort();
    for n in names {
        let stem = n.trim_end_matches(".json").to_string();
        let Some(meta) = std::fs::read_to_string(sd.join(&n))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        else {
            continue;
        };
        let csv =
            std::fs::read_to_string(sd.join(format!("{stem}_contacts.csv"))).unwrap_or_default();
        let (grain_forces, plate) =
            crate::output::chains::read_contacts_csv(&csv, crate::setup::container::PLATE as u32);
        out.push(CaseSnap {
            label: meta["label"].as_str().unwrap_or(&stem).to_string(),
            time_s: meta["time_s"].as_f64().unwrap_or(f64::NAN),
            bottom_force_n: meta["bottom_force_N"].as_f64().unwrap_or(f64::NAN),
            stem,
            grain_forces,
            plate,
        });
    }
    out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    out
}

/// What kind of study this is, from its swept key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StudyKind {
    Thickness,
    Friction,
    Packing,
    Other,
}

impl StudyResult {
    /// The rows averaged over `run.seed` (see `analysis::seed_means`): what the analysis,
    /// the comparison and the plots against a swept value use.
    pub fn means(&self) -> Vec<CaseMetrics> {
        analysis::seed_means(&self.rows)
    }

    pub fn kind(&self) -> StudyKind {
        // A sweep of run.seed beside one key is that key's study, averaged over realisations.
        let keys: Vec<&str> = self
            .rows
            .first()
            .map(|r| {
                r.values
                    .iter()
                    .map(|v| v.0.as_str())
                    .filter(|k| *k != "run.seed")
                    .collect()
            })
            .unwrap_or_default();
        match keys.as_slice() {
            ["bed.thickness"] => StudyKind::Thickness,
            ["material.friction"] => StudyKind::Friction,
            ["bed.deposition_friction"] => StudyKind::Packing,
            _ => StudyKind::Other,
        }
    }

    /// Whether the study's set-up is the paper's §3-4 one (container, grains, material,
    /// projectile and its release), so that the paper's numbers apply.
    pub fn paper_like(&self) -> bool {
        let Ok(s) = crate::setup::scenario::Scenario::from_toml(
            &self.scenario_toml,
            &crate::setup::scenario::Scenario::default(),
        ) else {
            return false;
        };
        let p = crate::setup::scenario::Scenario::paper();
        s.container == p.container
            && s.particles == p.particles
            && (
                s.material.young,
                s.material.poisson,
                s.material.density,
                s.material.restitution,
            ) == (
                p.material.young,
                p.material.poisson,
                p.material.density,
                p.material.restitution,
            )
            && s.projectile.diameter == p.projectile.diameter
            && s.projectile.mass == p.projectile.mass
            && s.projectile.release_height == p.projectile.release_height
            && s.projectile.speed == p.projectile.speed
            && s.run.gravity == p.run.gravity
    }

    pub fn thickness(&self) -> Option<ThicknessAnalysis> {
        (self.kind() == StudyKind::Thickness)
            .then(|| analysis::thickness_analysis(&self.means(), &self.keys))
            .flatten()
    }
}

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

/// The paper's reported results (PAPER.md) beside ours, for the studies present.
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
                        within(b.max_peak_n, 13460.0, 0.02),
                    );
                }
                if let Some(c) = case_by_h(&means, 0.008) {
                    let l = (t.p0_n - c.max_peak_n) / t.p0_n;
                    row(
                        "max peak at H = 0.8 cm (Fig. 5)",
                        "6.73 kN",
                        format!("{:.2} kN", c.max_peak_n / 1e3),
                        within(c.max_peak_n, 6730.0, 0.10),
                    );
                    row(
                        "lambda at H = 0.8 cm",
                        "50 %",
                        format!("{:.0} %", 100.0 * l),
                        within(l, 0.50, 0.10),
                    );
                }
                row(
                    "critical thickness H_c (Fig. 6b)",
                    "2.0 cm",
                    t.h_c_m.map_or("none in the range".into(), |h| {
                        format!("{:.2} cm (band ±{:.0} % of P0)", 100.0 * h, 100.0 * t.band)
                    }),
                    t.h_c_m.map_or("differs".into(), |h| within(h, 0.02, 0.15)),
                );
                row(
                    "lambda beyond H_c",
                    "about 84 %",
                    t.lambda_beyond_h_c
                        .map_or("-".into(), |l| format!("{:.1} %", 100.0 * l)),
                    t.lambda_beyond_h_c
                        .map_or("-".into(), |l| within(l, 0.84, 0.05)),
                );
                row(
                    "P_a = P_b at (Fig. 6a)",
                    "about 1.75 cm",
                    t.equal_peaks_h_m
                        .map_or("no crossing".into(), |h| format!("{:.2} cm", 100.0 * h)),
                    t.equal_peaks_h_m
                        .map_or("differs".into(), |h| within(h, 0.0175, 0.15)),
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
                        format!("slope {}", within(f.slope, 0.91, 0.1))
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
                        format!("break {}", within(f.break_x, 3.5, 0.15))
                    }),
                );
                row(
                    "projectile reaches the plate (§3.1)",
                    "for H <= 6 cm; stops inside the bed at 8 cm",
                    t.thickest_reaching_plate_m
                        .map_or("never".into(), |h| format!("up to H = {:.1} cm", 100.0 * h)),
                    match t.thickest_reaching_plate_m {
                        Some(h) if (0.059..0.079).contains(&h) => "agrees".into(),
                        _ => "differs".into(),
                    },
                );
                if let Some(c) = case_by_h(&means, 0.07) {
                    row(
                        "H = 7 cm: projectile at the surface (Fig. 13)",
                        "55.8 ms",
                        format!("{:.2} ms", 1e3 * c.contact_time_s),
                        within(c.contact_time_s, 55.8e-3, 0.01),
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
                        delay.map_or("differs".into(), |d| within(d, 1.4e-3, 0.15)),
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
                    if lo < 0.55 && hi > 0.60 {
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

fn pts(
    rows: &[CaseMetrics],
    x: impl Fn(&CaseMetrics) -> f64,
    y: impl Fn(&CaseMetrics) -> f64,
) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| !r.diverged)
        .map(|r| (x(r), y(r)))
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p
}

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
fn case_label(r: &CaseMetrics, kind: StudyKind) -> String {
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
pub fn figures(dir: &Path, s: &StudyResult) -> Result<Vec<(PathBuf, String)>, String> {
    let mut v = study_figures(dir, s)?;
    v.extend(micro_figures(dir, s)?);
    Ok(v)
}

/// §5: contact-force PDFs and plate profiles at the peak, one plot per family of cases.
fn micro_figures(dir: &Path, s: &StudyResult) -> Result<Vec<(PathBuf, String)>, String> {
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

fn study_figures(dir: &Path, s: &StudyResult) -> Result<Vec<(PathBuf, String)>, String> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| format!("{}: {e}", fig_dir.display()))?;
    let kind = s.kind();
    let paper = s.paper_like();
    let mut out = Vec::new();
    let mut put =
        |name: &str, caption: String, charts: Vec<Chart>, cols: usize, size: (u32, u32)| {
            let stem = fig_dir.join(format!("{}_{name}", s.name));
            figure(&stem, &charts, cols, size).map(|_| out.push((stem, caption)))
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
    match kind {
        StudyKind::Thickness => {
            let Some(t) = s.thickness() else {
                return Ok(out);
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
                "Fig. 6a The stress-wave peak P_b and the direct-hit peak P_a against the bed thickness.".into(),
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
                    Curve::line("paper: 84 % beyond H_c", vec![(2.0, 84.0), (8.0, 84.0)])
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
            let mut ds_curves = vec![Curve::line("ours", ds.clone()).with(Kind::Points, 0)];
            if paper {
                ds_curves.push(
                    Curve::line(
                        "paper: 0.91 H - 0.32",
                        vec![(a, 0.91 * a - 0.32), (b, 0.91 * b - 0.32)],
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
                    Curve::line("paper", vec![(1.0, 0.78), (3.5, 5.43 * 3.5 - 4.65)])
                        .with(Kind::Dashed, 4),
                );
                dt_curves.push(
                    Curve::line(
                        "",
                        vec![(3.5, 10.36 * 3.5 - 21.61), (6.0, 10.36 * 6.0 - 21.61)],
                    )
                    .with(Kind::Dashed, 4),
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
        }
        StudyKind::Friction | StudyKind::Packing => {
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
        }
        StudyKind::Other => {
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
        }
    }
    Ok(out)
}

/// A case's label for the micro-mechanics plots: its set values (not output.*), with the
/// measured packing where the deposition friction is set.
fn snap_label(r: &CaseMetrics) -> String {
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

fn inline_svg(path: &Path) -> String {
    let svg = std::fs::read_to_string(path).unwrap_or_default();
    let svg = svg.trim_start_matches(|c| c != '<');
    if svg.starts_with("<?xml") {
        svg.split_once("?>")
            .map_or(svg.to_string(), |x| x.1.to_string())
    } else {
        svg.to_string()
    }
}

/// HTML-escape a text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn opt_kn(p: Option<analysis::PeakAt>) -> String {
    p.map_or("-".into(), |p| format!("{:.3}", p.force_n / 1e3))
}

/// One study's section of the report (figures already written under `dir`).
fn section(html: &mut String, s: &StudyResult, figs: &[(PathBuf, String)]) {
    let kind = s.kind();
    let _ = write!(
        html,
        "<section id=\"{0}\"><h2>Study <code>{0}</code></h2>",
        esc(&s.name)
    );
    if !s.missing.is_empty() {
        let _ = write!(
            html,
            "<p class=\"warn\">Incomplete: cases {:?} have not finished. Rerun the study command to complete them.</p>",
            s.missing
        );
    }
    let wall: f64 = s
        .rows
        .iter()
        .map(|r| r.wall_time_s + r.bed_wall_time_s)
        .sum();
    let _ = write!(
        html,
        "<p>{} cases; simulated in {:.0} s of wall time in all (drops {:.0} s, bed preparation {:.0} s; a cached bed counts 0).</p>",
        s.rows.len(),
        wall,
        s.rows.iter().map(|r| r.wall_time_s).sum::<f64>(),
        s.rows.iter().map(|r| r.bed_wall_time_s).sum::<f64>()
    );
    if let Some(t) = s.thickness() {
        let _ = write!(
            html,
            "<p>P0 = {:.3} kN ({}). Critical thickness rule: H_c is the smallest H from which every thicker bed's maximum peak lies within ±{:.0} % of P0 ({:.3} kN) of the plateau, the median maximum peak of the thicker half of the beds ({:.3} kN). H_c = {}.</p>",
            t.p0_n / 1e3,
            esc(&t.p0_source),
            100.0 * t.band,
            t.band * t.p0_n / 1e3,
            t.plateau_n / 1e3,
            t.h_c_m.map_or("none in the range".into(), |h| format!(
                "{:.2} cm",
                100.0 * h
            ))
        );
    }
    html.push_str("<table><thead><tr><th>case</th><th>swept</th><th>grains</th><th>H (cm)</th><th>C0 core / global</th><th>Z</th><th>contact (ms)</th><th>P_b (kN)</th><th>t_b (ms)</th><th>P_a (kN)</th><th>t_a (ms)</th><th>max (kN)</th><th>dt (ms)</th><th>dS (cm)</th><th>duration (ms)</th><th>crater (cm)</th><th>on plate</th><th>end</th></tr></thead><tbody>");
    for r in &s.rows {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.3} / {:.3}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td>{}</td></tr>",
            r.case,
            esc(&case_label(r, kind)),
            r.particles,
            100.0 * r.bed_thickness_m,
            r.packing_fraction,
            r.packing_fraction_global,
            r.coordination,
            1e3 * r.contact_time_s,
            opt_kn(r.p_b),
            r.p_b
                .map_or("-".into(), |p| format!("{:.2}", 1e3 * p.time_s)),
            opt_kn(r.p_a),
            r.p_a
                .map_or("-".into(), |p| format!("{:.2}", 1e3 * p.time_s)),
            r.max_peak_n / 1e3,
            r.peak_dt_s
                .map_or("-".into(), |x| format!("{:.2}", 1e3 * x)),
            r.peak_ds_m
                .map_or("-".into(), |x| format!("{:.2}", 1e2 * x)),
            1e3 * r.impact_duration_s,
            1e2 * r.crater_depth_m,
            if r.reached_plate { "yes" } else { "no" },
            esc(&r.end_reason)
        );
    }
    html.push_str("</tbody></table>");
    let means = s.means();
    if means.len() < s.rows.iter().filter(|r| !r.diverged).count() {
        html.push_str("<p>Averaged over the bed realisations (<code>run.seed</code>); the analysis and the plots against the swept value use these means.</p><table><thead><tr><th>swept</th><th>realisations</th><th>P_b (kN)</th><th>P_a (kN)</th><th>max (kN)</th><th>dt (ms)</th><th>dS (cm)</th><th>crater (cm)</th></tr></thead><tbody>");
        for r in &means {
            let _ = write!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{:.2}</td></tr>",
                esc(&case_label(r, kind)),
                esc(r
                    .values
                    .iter()
                    .find(|v| v.0 == "run.seed")
                    .map_or("1", |v| v.1.as_str())),
                opt_kn(r.p_b),
                opt_kn(r.p_a),
                r.max_peak_n / 1e3,
                r.peak_dt_s
                    .map_or("-".into(), |x| format!("{:.2}", 1e3 * x)),
                r.peak_ds_m
                    .map_or("-".into(), |x| format!("{:.2}", 1e2 * x)),
                1e2 * r.crater_depth_m
            );
        }
        html.push_str("</tbody></table>");
    }
    for (stem, caption) in figs {
        let svg = inline_svg(&stem.with_extension("svg"));
        let _ = write!(
            html,
            "<figure>{svg}<figcaption>{} <a href=\"figures/{}.png\">PNG</a> <a href=\"figures/{}.svg\">SVG</a></figcaption></figure>",
            esc(caption),
            stem.file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
            stem.file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
        );
    }
    if s.snaps.iter().any(|v| !v.is_empty()) {
        html.push_str("<h3>Force chains (Figs. 13-15)</h3><p>Contacts whose normal force exceeds the stated multiple of the mean contact force, in a vertical slab through the axis, as segments between grain centres (to the contact point for the plate, the wall and the projectile); line width and colour by force. Below each: the force on the bottom plate binned over the plate and as a radial profile.</p>");
        for (k, r) in s.rows.iter().enumerate() {
            let Some(snaps) = s.snaps.get(k).filter(|v| !v.is_empty()) else {
                continue;
            };
            let dir = &s.case_dirs[k];
            let _ = write!(html, "<h4>case {}: {}</h4>", r.case, esc(&snap_label(r)));
            let series = dir.join("snapshots").join("series_chains.svg");
            if series.exists() {
                let _ = write!(
                    html,
                    "<figure>{}<figcaption>Fig. 13 Force chains through the impact, one panel per snapshot time (each panel's widest line is its own strongest contact).</figcaption></figure>",
                    inline_svg(&series)
                );
            }
            for sn in snaps {
                let _ = write!(
                    html,
                    "<figure>{}<figcaption>{} at {:.2} ms, bottom force {:.3} kN.</figcaption></figure>",
                    inline_svg(
                        &dir.join("snapshots")
                            .join(format!("{}_chains.svg", sn.stem))
                    ),
                    esc(&sn.label),
                    1e3 * sn.time_s,
                    sn.bottom_force_n / 1e3
                );
                if sn.label == "peak" {
                    let _ = write!(
                        html,
                        "<figure>{}<figcaption>Bottom-plate force at the peak.</figcaption></figure>",
                        inline_svg(&dir.join("snapshots").join(format!("{}_plate.svg", sn.stem)))
                    );
                }
            }
        }
    }
    let _ = write!(
        html,
        "<details><summary>Study file</summary><pre>{}</pre></details><details><summary>Scenario of case 0 (resolved)</summary><pre>{}</pre></details></section>",
        esc(&s.study_toml),
        esc(&s.scenario_toml)
    );
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1500px;margin:1em auto;padding:0 1em;color:#222}table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;text-align:right}th{background:#eee}td:first-child,th:first-child{text-align:left}.cmp td{text-align:left}figure{margin:1.5em 0}figure svg{max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:14px;color:#444}.warn{color:#a00;font-weight:bold}.agrees{color:#070}.differs,.opposite{color:#a00}pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:12px}";

/// Write `dir/report.html` for the studies (their figures under `dir/figures/`). `notes` are
/// paragraphs of plain text put under the comparison table.
pub fn write_report(
    dir: &Path,
    title: &str,
    studies: &[StudyResult],
    notes: &[String],
    total_wall_s: Option<f64>,
) -> Result<PathBuf, String> {
    let mut figs = Vec::new();
    for s in studies {
        figs.push(figures(dir, s)?);
    }
    let mut html = format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title><style>{STYLE}</style></head><body><h1>{0}</h1><p>sandbag {1}: Ji, Fan &amp; Liang, <i>Buffer capacity of granular materials and its influencing factors based on discrete element method</i>, Acta Physica Sinica 65, 104501 (2016), §3-5.",
        esc(title),
        env!("CARGO_PKG_VERSION")
    );
    let cases_wall: f64 = studies
        .iter()
        .flat_map(|s| &s.rows)
        .map(|r| r.wall_time_s + r.bed_wall_time_s)
        .sum();
    if let Some(w) = total_wall_s {
        let _ = write!(
            html,
            " Wall time of the command that wrote this page: {w:.0} s (cases finished by an earlier run are not run again); the cases' own wall times sum to {cases_wall:.0} s (drops, and beds prepared for them rather than read from the cache; cases run side by side overlap, so the sum exceeds the elapsed time)."
        );
    }
    html.push_str("</p>");
    let cmp = comparisons(studies);
    if studies.iter().any(|s| !s.paper_like()) {
        html.push_str("<p>Studies whose set-up (container, grains, material, projectile, release) is not the paper's §3-4 one are not compared with the paper's numbers.</p>");
    }
    if !cmp.is_empty() {
        html.push_str("<h2>The paper's results beside ours</h2><p>Nothing here is tuned to agree: every constant is the paper's Table 1 value or derived from it (see the scenario below). Where we differ, the difference is reported as measured.</p><table class=\"cmp\"><thead><tr><th>result</th><th>paper</th><th>sandbag</th><th>verdict</th></tr></thead><tbody>");
        for c in &cmp {
            let class = c.verdict.split_whitespace().next().unwrap_or("");
            let _ = write!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
                esc(&c.what),
                esc(&c.paper),
                esc(&c.ours),
                esc(class),
                esc(&c.verdict)
            );
        }
        html.push_str("</tbody></table>");
    }
    for n in notes {
        let _ = write!(html, "<p>{}</p>", esc(n));
    }
    html.push_str("<nav><ul>");
    for s in studies {
        let _ = write!(html, "<li><a href=\"#{0}\">{0}</a></li>", esc(&s.name));
    }
    html.push_str("</ul></nav>");
    for (s, f) in studies.iter().zip(&figs) {
        section(&mut html, s, f);
    }
    html.push_str("</body></html>\n");
    let path = dir.join("report.html");
    crate::output::write_atomic(&path, html.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}
