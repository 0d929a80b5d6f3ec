//! `report.html`: one self-contained page (figures inline as SVG, no script, no network),
//! the comparison with the paper first, then one section per study.

use super::comparison::{comparisons, may_state, rows};
use super::esc;
use super::figures::{case_label, figures, snap_label};
use crate::study::analysis;
use crate::study::result::StudyResult;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A figure's SVG for inlining, compact (`output::svg`; a run written before figures were
/// written compact is made so here).
fn inline_svg(path: &Path) -> String {
    let svg = crate::output::svg::compact(&std::fs::read_to_string(path).unwrap_or_default());
    let svg = svg.trim_start_matches(|c| c != '<');
    if svg.starts_with("<?xml") {
        svg.split_once("?>")
            .map_or(svg.to_string(), |x| x.1.to_string())
    } else {
        svg.to_string()
    }
}

/// A run's crater (cm), "≥" where it is a lower bound (`CaseMetrics::crater_final`).
fn crater_cell(r: &analysis::CaseMetrics) -> String {
    let bound = if r.crater_final { "" } else { "&ge; " };
    format!("{bound}{:.2}", 1e2 * r.crater_depth_m)
}

fn opt_kn(p: Option<analysis::PeakAt>) -> String {
    p.map_or("-".into(), |p| format!("{:.3}", p.force_n / 1e3))
}

/// How many realisations each case took under `realisations = "auto"`, and why it stopped.
fn auto_section(html: &mut String, s: &StudyResult) {
    let Ok(spec) = crate::study::spec::StudySpec::from_toml(&s.study_toml) else {
        return;
    };
    if !spec.auto_realisations {
        return;
    }
    let _ = write!(
        html,
        "<p>Realisations \"auto\": every case on {} beds, then {} more at a time, the cheapest cases (fewest grains) first, for the cases a comparison that cannot tell yet reads, up to {} (<code>max_realisations</code>). Since the rows are looked at after every round and the study stops when they are decided, the rows that can stay undecided (a law's equivalence, a trend) are judged at {:.2} % at each of its {} looks (the 5 % split over them), so that such a row is wrongly decided at most 5 % of the time (measured: <code>sandbag coverage</code>); rows against a single run are decided at every look and keep 95 %, as do the case tables.</p><table><thead><tr><th>case</th><th>swept</th><th>realisations</th><th>stopped because</th></tr></thead><tbody>",
        spec.realisations,
        crate::study::auto::STEP,
        spec.max_realisations,
        100.0 * crate::study::auto::level(spec.realisations, spec.max_realisations),
        crate::study::auto::looks(spec.realisations, spec.max_realisations)
    );
    let kind = s.kind();
    for (p, n, why) in crate::study::auto::status(s, spec.max_realisations) {
        let label = s
            .rows
            .iter()
            .find(|r| r.case == p)
            .map_or(String::new(), |r| case_label(r, kind));
        let _ = write!(
            html,
            "<tr><td>{p}</td><td>{}</td><td>{n}</td><td>{}</td></tr>",
            esc(&label),
            esc(&why)
        );
    }
    html.push_str("</tbody></table>");
}

/// §4.1 per protocol: each friction's bed (C0, Z, at rest) and peaks with their intervals,
/// then, in words, which of the paper's conclusions each protocol supports.
fn friction_section(html: &mut String, s: &StudyResult) {
    let cmp = comparisons(std::slice::from_ref(s));
    let st = |c: &crate::study::summary::CaseSummary, k: &str, scale: f64, d: usize| {
        c.stat(k).map_or("-".to_string(), |x| {
            x.scaled(scale).text(d).replace(" (N = ", " (N=")
        })
    };
    html.push_str("<h3>Friction apart from packing</h3><table><thead><tr><th>protocol</th><th>mu_pp</th><th>C0 core</th><th>C0 global</th><th>Z</th><th>beds at rest</th><th>P_b (kN)</th><th>P_a (kN)</th><th>max (kN)</th><th>crater (cm)</th></tr></thead><tbody>");
    let sums = s.summaries();
    for c in &sums {
        let v = |k: &str| {
            c.values
                .iter()
                .find(|x| x.0 == k)
                .map_or(String::new(), |x| x.1.trim_matches('"').to_string())
        };
        let rows: Vec<&analysis::CaseMetrics> =
            s.rows.iter().filter(|r| r.case == c.case).collect();
        let rest = rows.iter().filter(|r| r.bed_at_rest == Some(true)).count();
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{rest} of {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&v("variant")),
            esc(&v("material.friction")),
            st(c, "packing_fraction", 1.0, 3),
            st(c, "packing_fraction_global", 1.0, 3),
            st(c, "coordination", 1.0, 2),
            rows.len(),
            st(c, "P_b_N", 1e-3, 2),
            st(c, "P_a_N", 1e-3, 2),
            st(c, "max_peak_N", 1e-3, 2),
            st(c, "crater_depth_m", 100.0, 2),
        );
    }
    html.push_str("</tbody></table><p>");
    for (name, _) in crate::study::report::comparison::protocols(s) {
        let tag = format!("[{name}]");
        let mine: Vec<String> = cmp
            .iter()
            .filter(|c| c.what.ends_with(&tag))
            .map(|c| {
                format!(
                    "{}: {}",
                    c.what.trim_end_matches(&tag).trim(),
                    c.verdict.word()
                )
            })
            .collect();
        let _ = write!(
            html,
            "<b>{}</b>: the paper's conclusions against ours: {}. ",
            esc(&name),
            esc(&mine.join("; "))
        );
    }
    html.push_str("</p>");
}

/// The beds as the projectile met them: which were not at rest.
fn rest_section(html: &mut String, s: &StudyResult) {
    let moving: Vec<&analysis::CaseMetrics> = s
        .rows
        .iter()
        .filter(|r| r.bed_at_rest == Some(false))
        .collect();
    let unknown = s.rows.iter().filter(|r| r.bed_at_rest.is_none()).count();
    let kind = s.kind();
    if moving.is_empty() {
        let _ = write!(
            html,
            "<p>Every bed was at rest when hit (mean kinetic energy per grain below <code>bed.rest_energy</code> and every grain slower than <code>bed.rest_speed</code>){}.</p>",
            if unknown > 0 {
                format!("; {unknown} runs from before the check do not say")
            } else {
                String::new()
            }
        );
        return;
    }
    let _ = write!(
        html,
        "<p class=\"warn\">{} runs hit a bed that was not at rest (the comparisons that read them say \"not supported (bed not at rest)\" or leave them out): ",
        moving.len()
    );
    let list: Vec<String> = moving
        .iter()
        .map(|r| {
            format!(
                "{} realisation {} ({:.1e} J per grain, fastest grain {:.3} m/s)",
                case_label(r, kind),
                r.realisation,
                r.bed_energy_per_grain_j,
                r.bed_max_speed_m_s
            )
        })
        .collect();
    let _ = write!(html, "{}.</p>", esc(&list.join("; ")));
}

/// One study's section of the report (figures already written under `dir`).
fn section(html: &mut String, s: &StudyResult, figs: &[(PathBuf, String)], report_dir: &Path) {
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
        // H_c as the study's own comparison states it, if it has one.
        let cmp = comparisons(std::slice::from_ref(s));
        let hc = match (
            may_state(&cmp, rows::H_C),
            cmp.iter().find(|c| c.what == rows::H_C),
        ) {
            (Err(why), _) => format!("H_c is not stated: {why}"),
            (Ok(()), Some(c)) => format!("H_c = {} ({})", c.ours, c.verdict_text()),
            (Ok(()), None) => format!(
                "H_c = {} (the case means)",
                t.h_c_m.map_or("none in the range".into(), |h| format!(
                    "{:.2} cm",
                    100.0 * h
                ))
            ),
        };
        let _ = write!(
            html,
            "<p>P0 = {:.3} kN ({}). Critical thickness rule: the case means of the largest force are fitted by a decay to a plateau, P(H) = P_inf + A exp(-H / l) ({}), and H_c is where the fitted excess A exp(-H / l) falls to {:.0} % of P_inf, at l ln(A / ({:.2} P_inf)). A fit moves continuously with the data, so that its bootstrap interval covers (a threshold over noisy beds jumps between the sweep's thicknesses). The band is relative to the plateau, not to P0: 5 % of P0 is about the whole of a 0.7 kN plateau. P_b alone is fitted over the beds where a P_b was found (a bed without one is left out, not counted as 0). The plateau rows read the median maximum peak of the thicker half of the beds ({:.3} kN). {}.</p>",
            t.p0_n / 1e3,
            esc(&t.p0_source),
            t.decay
                .map_or("no decay could be fitted".to_string(), |d| format!(
                    "here P_inf = {:.3} kN, A = {:.2} kN, l = {:.2} cm",
                    d.plateau_n / 1e3,
                    d.excess_n / 1e3,
                    100.0 * d.length_m
                )),
            100.0 * t.band,
            t.band,
            t.plateau_n / 1e3,
            esc(&hc)
        );
    }
    if let Some(x) = s.impact_laws() {
        impact_laws_section(html, &x);
    }
    if let Some(x) = s.stiffness() {
        super::stiffness::section(html, &x);
    }
    auto_section(html, s);
    rest_section(html, s);
    if kind == crate::study::result::StudyKind::Friction {
        friction_section(html, s);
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
    // The numbers after the figures, folded: a reader meets the curves first; every run's
    // row is also in study.csv.
    let _ = write!(
        html,
        "<details><summary>Every run: {} rows (also <code>study.csv</code>)</summary>",
        s.rows.len()
    );
    html.push_str("<table><thead><tr><th>case</th><th>realisation</th><th>swept</th><th>grains</th><th>H (cm)</th><th>C0 core / global</th><th>Z</th><th>contact (ms)</th><th>P_b (kN)</th><th>t_b (ms)</th><th>P_a (kN)</th><th>t_a (ms)</th><th>max (kN)</th><th>dt (ms)</th><th>dS (cm)</th><th>duration (ms)</th><th>crater (cm)</th><th>on plate</th><th>end</th></tr></thead><tbody>");
    for r in &s.rows {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.3} / {:.3}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            r.case,
            r.realisation,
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
            crater_cell(r),
            if r.reached_plate { "yes" } else { "no" },
            esc(&r.end_reason)
        );
    }
    html.push_str("</tbody></table></details>");
    let open = s.rows.iter().filter(|r| !r.crater_final).count();
    if open > 0 {
        html.push_str(&format!("<p>&ge;: in {open} of {} runs the projectile was still sinking when <code>run.duration</code> ended the run, so its crater is a lower bound (<code>crater_final</code> in <code>study.csv</code>); a longer window would give the final one.</p>", s.rows.len()));
    }
    let sums = s.summaries();
    if sums.iter().any(|c| c.runs > 1) {
        html.push_str("<details><summary>Each case over its realisations (also <code>summary.csv</code>)</summary><p>Each case over its bed realisations: the mean, its 95 % interval in brackets (Student t; for a quantity that cannot be negative, a force, a time, a depth, taken on the log scale so that it stays above zero; \"N = 2 only\" marks an interval from two values), and N, the realisations that have the quantity (P_a exists only where the projectile reached the plate); the analysis and the plots against the swept value use the means. <code>summary.csv</code> holds these with the standard deviation and the range.</p><table><thead><tr><th>case</th><th>swept</th><th>runs</th><th>C0 core</th><th>P_b (kN)</th><th>P_a (kN)</th><th>max (kN)</th><th>dt (ms)</th><th>dS (cm)</th><th>duration (ms)</th><th>crater (cm)</th><th>on plate</th></tr></thead><tbody>");
        let means = s.means();
        for (c, m) in sums.iter().zip(&means) {
            let cell = |name: &str, scale: f64, digits: usize| {
                c.stat(name)
                    .map_or("-".to_string(), |st| st.scaled(scale).text(digits))
            };
            let _ = write!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} of {}</td></tr>",
                c.case,
                esc(&case_label(m, kind)),
                c.runs,
                if c.diverged > 0 {
                    format!(" ({} diverged)", c.diverged)
                } else if c.runs > 1 && c.stat("particles").is_some_and(|p| p.mean == 0.0) {
                    // No bed: nothing is drawn at random, every realisation is one run's copy
                    // (`study::reuse`), and its interval is that run's value.
                    " (no bed: one run, copied; nothing random)".to_string()
                } else {
                    String::new()
                },
                cell("packing_fraction", 1.0, 4),
                cell("P_b_N", 1e-3, 3),
                cell("P_a_N", 1e-3, 3),
                cell("max_peak_N", 1e-3, 3),
                cell("peak_dt_s", 1e3, 2),
                cell("peak_dS_m", 1e2, 2),
                cell("impact_duration_s", 1e3, 2),
                cell("crater_depth_m", 1e2, 2),
                c.reached_plate.k,
                c.reached_plate.n
            );
        }
        html.push_str("</tbody></table></details>");
    }
    if s.snaps.iter().any(|v| !v.is_empty()) {
        chains_section(html, s, report_dir);
    }
    let _ = write!(
        html,
        "<details><summary>Study file</summary><pre>{}</pre></details><details><summary>Scenario of case 0 (resolved)</summary><pre>{}</pre></details></section>",
        esc(&s.study_toml),
        esc(&s.scenario_toml)
    );
}

/// `path` as a link from the report's folder: relative where it lies below it.
fn href(path: &Path, report_dir: &Path) -> String {
    let rel = path.strip_prefix(report_dir).unwrap_or(path);
    esc(&rel.to_string_lossy().replace('\\', "/"))
}

/// The force chains of Figs. 13-15: each case's first realisation drawn (its series panel,
/// each snapshot, the plate at the peak); the other realisations' pictures linked, not
/// drawn again (they were most of a report's bytes and show the same case).
fn chains_section(html: &mut String, s: &StudyResult, report_dir: &Path) {
    html.push_str("<h3>Force chains (Figs. 13-15)</h3><p>Contacts whose normal force exceeds the stated multiple of the mean contact force, in a vertical slab through the axis, as segments between grain centres (to the contact point for the plate, the wall and the projectile); line width and colour by force. Below each: the force on the bottom plate binned over the plate and as a radial profile. Each case's first realisation is drawn; its other realisations' pictures are linked below it.</p>");
    let mut drawn: Vec<usize> = Vec::new();
    let links = |sn: &crate::study::result::CaseSnap, dir: &Path| {
        let stem = dir.join("snapshots").join(format!("{}_chains", sn.stem));
        format!(
            "{} <a href=\"{}\">PNG</a> <a href=\"{}\">SVG</a>",
            esc(&sn.label),
            href(&stem.with_extension("png"), report_dir),
            href(&stem.with_extension("svg"), report_dir)
        )
    };
    for (k, r) in s.rows.iter().enumerate() {
        let Some(snaps) = s.snaps.get(k).filter(|v| !v.is_empty()) else {
            continue;
        };
        let dir = &s.case_dirs[k];
        if drawn.contains(&r.case) {
            let _ = write!(
                html,
                "<p>case {}, realisation {}: {}.</p>",
                r.case,
                r.realisation,
                snaps
                    .iter()
                    .map(|sn| links(sn, dir))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
            continue;
        }
        drawn.push(r.case);
        let _ = write!(
            html,
            "<h4>case {}: {} (realisation {})</h4>",
            r.case,
            esc(&snap_label(r)),
            r.realisation
        );
        let series = dir.join("snapshots").join("series_chains.svg");
        if series.exists() {
            let _ = write!(
                html,
                "<figure>{}<figcaption>Fig. 13 Force chains through the impact, one panel per snapshot time (each panel's widest line is its own strongest contact).</figcaption></figure>",
                inline_svg(&series)
            );
        }
        // With the series panel drawn, the times in it are linked at full size, not drawn
        // twice; the peaks (P_b, the largest) are drawn at full size.
        let in_series = |sn: &crate::study::result::CaseSnap| {
            series.exists() && sn.label != "peak" && sn.label != "P_b"
        };
        let linked: Vec<String> = snaps
            .iter()
            .filter(|sn| in_series(sn))
            .map(|sn| links(sn, dir))
            .collect();
        if !linked.is_empty() {
            let _ = write!(
                html,
                "<p>Each panel at full size: {}.</p>",
                linked.join("; ")
            );
        }
        for sn in snaps.iter().filter(|sn| !in_series(sn)) {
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

/// "Against the physics of granular impact": the rows with their references, the paper's
/// projectile decided, the conclusion and the cases.
fn impact_laws_section(html: &mut String, x: &crate::study::impact_laws::ImpactLaws) {
    html.push_str("<h3>Against the physics of granular impact</h3><p>Each drop's penetration depth d (the projectile's lowest point below the surface at its deepest), stopping time (first contact to the first moment it stops or moves up) and the stopping force m dv/dt = m g - m v^2/d1 - k z fitted to its own deceleration, and the crater's diameter D_c rim to rim on the settled surface (the highest point of the surface's rise over its height before the impact, on the median profile over eight sectors about the axis; where no rim rises half a grain, the edge where the surface regains its old height), against the published laws. The only input of the laws is the grains' angle of repose theta_r, measured on heaps of the same grains (mu = tan theta_r); nothing is fitted to agree. Exponents: least squares of ln d on ln H, ln rho_p and ln D over the case means on the main bed, grains and container (drops that reached the plate left out); the grain-size rows fit d / ((rho_p / rho_g)^(1/2) H^(1/3)) against D/d (one projectile, the grains varied) and against D (D/d held, the grains, container and bed scaled with D). Intervals: a stratified bootstrap over the bed realisations, t-calibrated. A row agrees when its whole interval lies within the tolerance of the law's value, differs when the law's value lies outside the interval widened by the tolerance, and cannot tell otherwise.</p>");
    if let Some(r) = &x.repose {
        let _ = write!(
            html,
            "<p>Angle of repose: <b>{}</b>, mu = tan(theta_r) = <b>{}</b> ({} heaps of {} grains; {}).</p>",
            esc(&r.angle_text()),
            esc(&r.mu_text()),
            r.heaps.len(),
            r.spec.grains,
            esc(&r.material)
        );
    }
    super::law_table(html, &x.rows);
    for p in &x.paper_projectile {
        let _ = write!(html, "<p>{}</p>", esc(p));
    }
    let _ = write!(html, "<p><b>{}</b></p>", esc(&x.conclusion));
    html.push_str("<table><thead><tr><th>case</th><th>N</th><th>bed (cm)</th><th>mu_dep</th><th>rho_p (kg/m^3)</th><th>D (cm)</th><th>grains d (mm)</th><th>h (m)</th><th>v0 (m/s)</th><th>d (cm)</th><th>law d (cm)</th><th>t_stop (ms)</th><th>t_stop/(d/v0)</th><th>d1 (cm)</th><th>k (N/m)</th><th>crater D_c (cm)</th><th>on plate</th></tr></thead><tbody>");
    for c in &x.cases {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{:.0}</td><td>{:.1}</td><td>{:.2}</td><td>{:.3}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            c.case,
            c.n,
            1e2 * c.bed_thickness_m,
            c.deposition_friction,
            c.projectile_density,
            1e2 * c.projectile_diameter_m,
            1e3 * c.grain_diameter_m,
            c.drop_height_m,
            c.impact_speed_m_s,
            esc(&c.depth.scaled(1e2).text(2)),
            c.law_depth_m
                .map_or("-".into(), |d| format!("{:.2}", 1e2 * d)),
            1e3 * c.stop_time.mean,
            c.stop_ratio.mean,
            c.d1.map_or("-".into(), |s| format!("{:.2}", 1e2 * s.mean)),
            c.k.map_or("-".into(), |s| format!("{:.0}", s.mean)),
            c.crater_diameter
                .map_or("-".into(), |s| esc(&s.scaled(1e2).text(2))),
            c.reached_plate
        );
    }
    html.push_str("</tbody></table>");
}

/// "What would reproduce the paper": the variants ranked, each target with its interval and
/// verdict, and the conclusion.
fn sensitivity_section(html: &mut String, x: &crate::study::sensitivity::Sensitivity) {
    html.push_str("<h2>What would reproduce the paper</h2><p>Each variant is the paper as we read it (the baseline) with the keys shown changed, run over the same thicknesses and bed realisations. Ours: the mean over the realisations with its 95 % interval (Student t; a stratified bootstrap for the plateau and H_c; Wilson for the stop). The gap is the mean over the six targets of |ours - paper| / paper, each capped at 1 (a target a variant cannot give counts 1); the variants are ranked by it, and <i>closes</i> is the share of the baseline's gap a variant removes. The paper's plateau is (1 - 0.84) P0 = 2.15 kN; at 8 cm the projectile stops inside its bed, so its P_b there is the plateau too.</p><table class=\"cmp\"><thead><tr><th>variant</th><th>keys</th><th>gap</th><th>closes</th>");
    let Some(first) = x.rows.first() else {
        return;
    };
    for t in &first.targets {
        let _ = write!(html, "<th>{}</th>", esc(t.what));
    }
    html.push_str("</tr><tr><td>the paper</td><td></td><td></td><td></td>");
    for t in &first.targets {
        let p = match t.what {
            w if w.contains("(kN)") => format!("{:.2}", 1e-3 * t.paper),
            w if w.contains("(cm)") => format!("{:.2}", 100.0 * t.paper),
            _ => "every run".to_string(),
        };
        let _ = write!(html, "<td>{p}</td>");
    }
    html.push_str("</tr></thead><tbody>");
    for r in &x.rows {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{:.2}</td><td>{:.0} %</td>",
            esc(&r.name),
            esc(&r.keys),
            r.gap,
            crate::study::sensitivity::percent(r.closes)
        );
        for t in &r.targets {
            let class = t.verdict.word().replace(' ', "-");
            let _ = write!(
                html,
                "<td class=\"{}\">{} ({})</td>",
                esc(&class),
                esc(&t.text),
                esc(t.verdict.word())
            );
        }
        html.push_str("</tr>");
    }
    let _ = write!(html, "</tbody></table><p><b>{}</b></p>", esc(&x.conclusion));
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1500px;margin:1em auto;padding:0 1em;color:#222}table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;text-align:right}th{background:#eee}td:first-child,th:first-child{text-align:left}.cmp td{text-align:left}figure{margin:1.5em 0}figure svg{max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:14px;color:#444}.warn{color:#a00;font-weight:bold}.agrees{color:#070}.consistent{color:#070}.differs{color:#a00}.cannot-tell{color:#a60}.not-supported{color:#777}pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:12px}";

/// Write `dir/report.html` for the studies (their figures under `dir/figures/`). `notes` are
/// paragraphs of plain text put under the comparison table.
/// The report's first section, made from the rows alone: how many of each verdict, then
/// the rows of each decided verdict by name, the differences first, each linked to its row.
fn summary_section(html: &mut String, cmp: &[super::comparison::Comparison]) {
    use crate::study::stats::Verdict;
    let order = [
        Verdict::Differs,
        Verdict::Agrees,
        Verdict::Consistent,
        Verdict::CannotTell,
        Verdict::NotSupported,
    ];
    let count = |v: Verdict| cmp.iter().filter(|c| c.verdict == v).count();
    let counts: Vec<String> = order
        .iter()
        .filter(|&&v| count(v) > 0)
        .map(|&v| format!("{} {}", count(v), v.word()))
        .collect();
    let _ = write!(
        html,
        "<h2>Summary</h2><p>Of the {} rows set against the paper's results and the published laws (<a href=\"#rows\">the table</a>): {}.</p><ul>",
        cmp.len(),
        esc(&counts.join(", "))
    );
    let say = |v: Verdict, head: &str| -> String {
        let rows: Vec<String> = cmp
            .iter()
            .enumerate()
            .filter(|(_, c)| c.verdict == v)
            .map(|(k, c)| {
                format!(
                    "<a href=\"#row-{k}\">{}</a> (paper {}; ours {})",
                    esc(&c.what),
                    esc(&c.paper),
                    esc(&c.ours)
                )
            })
            .collect();
        if rows.is_empty() {
            String::new()
        } else {
            format!("<li><b>{head}</b>: {}.</li>", rows.join("; "))
        }
    };
    html.push_str(&say(Verdict::Differs, "Where we differ from the reference"));
    html.push_str(&say(
        Verdict::Agrees,
        "Where we agree (our whole interval within the tolerance)",
    ));
    html.push_str(&say(
        Verdict::Consistent,
        "Consistent with the paper's single run",
    ));
    let open = count(Verdict::CannotTell);
    if open > 0 {
        let _ = write!(
            html,
            "<li><b>Undecided</b>: {open} rows cannot tell at these realisations (more realisations, or <code>realisations = \"auto\"</code>, narrow them).</li>"
        );
    }
    html.push_str("</ul>");
}

pub fn write_report(
    dir: &Path,
    title: &str,
    studies: &[StudyResult],
    notes: &[String],
    total_wall_s: Option<f64>,
) -> crate::Result<PathBuf> {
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
        summary_section(&mut html, &cmp);
        html.push_str("<h2 id=\"rows\">The paper's results beside ours</h2><p>Nothing here is tuned to agree: every constant is the paper's Table 1 value or derived from it (see the scenario below). Where we differ, the difference is reported as measured. Each row is judged by what the paper's value is. The paper's figures are single simulations: a value read from them is set against where one realisation of ours would fall, our 95 % prediction interval of one run (\"one run [a, b]\"), widened by the row's tolerance; it is <em>consistent</em> inside and <em>differs</em> outside (a single run cannot show more than that it lies within our scatter). A law or an average is set against our mean's 95 % interval by an equivalence rule: it <em>agrees</em> only when the whole interval lies within the tolerance of it, <em>differs</em> when it lies outside the interval widened by the tolerance, and <em>cannot tell</em> otherwise. A direction (rises, falls) is the sign of our rank correlation's interval. Intervals of a case's quantity are Student-t (on the log scale for a quantity that cannot be negative); of H_c, the crossing, the fits and the trends, a t-calibrated stratified bootstrap over the realisations; the coverage of each is measured (<code>sandbag coverage</code>, docs/validation.md). N is the realisations per case. <em>Not supported</em>: the study's cases do not cover what the row needs.</p><table class=\"cmp\"><thead><tr><th>result</th><th>paper</th><th>sandbag</th><th>verdict</th><th>judged by</th></tr></thead><tbody>");
        for (k, c) in cmp.iter().enumerate() {
            let class = c.verdict.word().replace(' ', "-");
            let _ = write!(
                html,
                "<tr id=\"row-{k}\"><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
                esc(&c.what),
                esc(&c.paper),
                esc(&c.ours),
                esc(&class),
                esc(&c.verdict_text()),
                esc(c.basis)
            );
        }
        html.push_str("</tbody></table>");
    }
    for s in studies {
        if let Some(x) = crate::study::sensitivity::of(s) {
            sensitivity_section(&mut html, &x);
        }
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
        section(&mut html, s, f, dir);
    }
    html.push_str("</body></html>\n");
    let path = dir.join("report.html");
    crate::files::write_atomic(&path, html.as_bytes()).map_err(crate::Error::io(&path))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::drop::Sample;

    /// A force history of `n` samples over 40 ms from first contact: a stress-wave peak, a
    /// decaying oscillation and noise at every sample (the worst case for drawing: no two
    /// neighbours alike).
    fn history(n: usize, peak_n: f64, seed: u64) -> Vec<Sample> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..n)
            .map(|k| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = 0.0569 + 0.04 * k as f64 / n as f64;
                let s = (t - 0.0569) / 0.04;
                let f = peak_n * (-(s * 8.0)).exp() * (1.0 + (s * 90.0).sin()).abs()
                    + 0.2 * peak_n * noise;
                Sample {
                    time_s: t,
                    bottom_force_n: f.max(0.0),
                    projectile_force_n: 0.5 * f.max(0.0),
                    projectile_z_m: 0.1 - 0.05 * s,
                    projectile_vz_m_s: -5.0 * (1.0 - s),
                    kinetic_energy_j: 4.6 * (1.0 - s),
                    container_force_n: f.max(0.0),
                    projectile_bottom_m: f64::NAN,
                    projectile_orientation: [f64::NAN; 4],
                    projectile_omega_rad_s: [f64::NAN; 3],
                    energy: None,
                }
            })
            .collect()
    }

    /// The thickness study of `sandbag paper` in size (21 thicknesses, 3 realisations each),
    /// its runs `n` samples long.
    fn paper_sized_report(n: usize) -> usize {
        let thick: Vec<(f64, f64)> = (0..21)
            .map(|k| {
                let h = 0.004 * k as f64;
                (h, 2150.0 + 11_300.0 * (-h / 0.005).exp())
            })
            .collect();
        let mut s =
            crate::study::report::comparison::tests::thickness_study(&thick, &[-0.1, 0.0, 0.1]);
        s.histories = s
            .rows
            .iter()
            .enumerate()
            .map(|(k, r)| history(n, r.max_peak_n, k as u64))
            .collect();
        let t = tempfile::tempdir().unwrap();
        let path = write_report(t.path(), "size", &[s], &[], None).unwrap();
        std::fs::metadata(path).unwrap().len() as usize
    }

    /// `sandbag paper`'s report is under 3 MB (issue 58) because a figure's size is set by
    /// its pixels, not by its runs' lengths: the paper-sized thickness study (its largest
    /// section, 0.9 MB in the paper's report) stays under 1.5 MB (1.16 MB when written)
    /// from runs of 5,000 samples of noise (the friction study's length, the longest) and
    /// grows by under a tenth from runs four times as long. Drawn from every sample, that section of the paper's report was 2.5 MB.
    #[test]
    fn the_reports_size_is_set_by_its_figures_pixels_not_by_the_runs_lengths() {
        let short = paper_sized_report(5_000);
        let long = paper_sized_report(20_000);
        eprintln!("report: {short} bytes at 5,000 samples a run, {long} at 20,000");
        assert!(short < 1_500_000, "{short} bytes");
        assert!(
            (long as f64) < 1.1 * short as f64,
            "{short} bytes at 5,000 samples a run, {long} at 20,000"
        );
    }

    #[test]
    fn text_is_escaped_for_html() {
        assert_eq!(
            esc("a < b & \"c\" > d"),
            "a &lt; b &amp; &quot;c&quot; &gt; d"
        );
    }
}
