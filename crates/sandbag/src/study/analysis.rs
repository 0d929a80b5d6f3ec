//! Analysis of runs and studies (paper §3-4): the two peaks of the bottom force told apart
//! by the projectile's state, the buffer ratio, the critical thickness, the Fig. 7 fits,
//! impact duration, and trends against friction and packing.

use crate::run::drop::{Sample, find_peaks};
use serde::{Deserialize, Serialize};

/// Settings of the study's analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisKeys {
    /// Peak bottom force with no bed (N), for lambda; 0: from the study's H = 0 case.
    pub p0: f64,
    /// Critical thickness: where the fitted excess of the largest force over its plateau,
    /// P(H) = P_inf + A exp(-H / l), falls to `band` x P_inf (`decay_fit`). Relative to the
    /// plateau, not to P0: 5 % of P0 is 0.67 kN, about the whole of our 0.72 kN plateau of
    /// P_b, so that any bed under 1.39 kN was "on" it.
    pub band: f64,
    /// Impact duration: the span in which the bottom force stays above its value before the
    /// impact by more than this fraction of its rise to the maximum.
    pub duration_fraction: f64,
    /// The force the peaks, lambda, H_c and the duration are read from: "bottom" (the plate,
    /// as the paper's DEM), "container" (plate plus the cylinder wall's vertical part, as load
    /// cells under the whole cylinder, the paper's ref. [7]) or "projectile" (the force on
    /// the projectile).
    pub force: ForceSignal,
    /// Heaps poured to measure the grains' angle of repose when the study is collected
    /// (`run::heap`; the impact-laws comparison's input); 0: none.
    #[serde(skip_serializing_if = "is_zero")]
    pub repose_heaps: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Which force of `timeseries.csv` a study analyses (`analysis.force`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForceSignal {
    #[default]
    Bottom,
    Container,
    Projectile,
}

impl ForceSignal {
    pub fn word(self) -> &'static str {
        match self {
            ForceSignal::Bottom => "bottom",
            ForceSignal::Container => "container",
            ForceSignal::Projectile => "projectile",
        }
    }

    /// The samples with the chosen force in `bottom_force_n`, where every analysis reads it.
    pub fn select(self, samples: &[Sample]) -> std::borrow::Cow<'_, [Sample]> {
        match self {
            ForceSignal::Bottom => std::borrow::Cow::Borrowed(samples),
            _ => std::borrow::Cow::Owned(
                samples
                    .iter()
                    .map(|x| Sample {
                        bottom_force_n: match self {
                            ForceSignal::Container => x.container_force_n,
                            _ => x.projectile_force_n,
                        },
                        ..*x
                    })
                    .collect(),
            ),
        }
    }
}

impl Default for AnalysisKeys {
    fn default() -> Self {
        Self {
            p0: 0.0,
            band: 0.10,
            duration_fraction: 0.1,
            force: ForceSignal::Bottom,
            repose_heaps: 0,
        }
    }
}

/// A peak of the bottom force and the projectile's state at that moment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeakAt {
    #[serde(rename = "force_N")]
    pub force_n: f64,
    pub time_s: f64,
    /// Height of the projectile's centre above the plate (m).
    pub projectile_z_m: f64,
    /// Height of its lowest point above the plate (m).
    pub projectile_bottom_m: f64,
    /// The force of the grains (or plate) on the projectile (N).
    #[serde(rename = "projectile_force_N")]
    pub projectile_force_n: f64,
}

impl PeakAt {
    fn of(s: &Sample, r_body: f64) -> Self {
        Self {
            force_n: s.bottom_force_n,
            time_s: s.time_s,
            projectile_z_m: s.projectile_z_m,
            projectile_bottom_m: s.projectile_z_m - r_body,
            projectile_force_n: s.projectile_force_n,
        }
    }
}

/// P_b and P_a of one run (§3.1). The projectile is "on the plate" while its lowest point is
/// less than one grain diameter (d_max) above it: nothing but a single grain layer is left
/// between them. P_a is the largest bottom force while the projectile is on the plate (it
/// exists only if the projectile gets there; on the bare plate it is P0). P_b is the largest
/// prominent peak (see `find_peaks`) before the projectile first gets there (the stress wave
/// from the bed surface): with no such peak (a bed one grain thick) there is no P_b.
pub fn classify_peaks(
    samples: &[Sample],
    r_body: f64,
    d_max: f64,
) -> (Option<PeakAt>, Option<PeakAt>) {
    let on_plate = |s: &Sample| s.projectile_z_m - r_body < d_max;
    let t_plate = samples
        .iter()
        .find(|s| on_plate(s))
        .map_or(f64::INFINITY, |s| s.time_s);
    let p_a = samples
        .iter()
        .filter(|s| on_plate(s))
        .max_by(|a, b| a.bottom_force_n.total_cmp(&b.bottom_force_n))
        .map(|s| PeakAt::of(s, r_body));
    let p_b = find_peaks(samples, r_body, d_max)
        .into_iter()
        .filter(|p| p.time_s < t_plate)
        .max_by(|a, b| a.force_n.total_cmp(&b.force_n))
        .and_then(|p| samples.iter().find(|s| s.time_s == p.time_s))
        .map(|s| PeakAt::of(s, r_body));
    (p_b, p_a)
}

/// Impact duration: the span in which the bottom force exceeds its value before the impact
/// (the first sample) by more than `fraction` of its rise to the maximum.
pub fn impact_duration(samples: &[Sample], fraction: f64) -> f64 {
    let Some(first) = samples.first() else {
        return 0.0;
    };
    let f0 = first.bottom_force_n;
    let fmax = samples.iter().map(|s| s.bottom_force_n).fold(f0, f64::max);
    if fmax <= f0 {
        return 0.0;
    }
    let level = f0 + fraction * (fmax - f0);
    let above: Vec<f64> = samples
        .iter()
        .filter(|s| s.bottom_force_n > level)
        .map(|s| s.time_s)
        .collect();
    match (above.first(), above.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    }
}

/// What a study keeps of one finished run (a case on one bed realisation): a row of
/// `study.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct CaseMetrics {
    /// The case (the point of the sweep) and the realisation of its bed.
    pub case: usize,
    pub realisation: usize,
    /// The run's `run.seed` (that of the realisation).
    pub seed: u64,
    /// The swept keys and their values, as written.
    pub values: Vec<(String, String)>,
    pub particles: u64,
    pub bed_thickness_target_m: f64,
    pub bed_thickness_m: f64,
    pub packing_fraction: f64,
    pub packing_fraction_global: f64,
    pub coordination: f64,
    /// The bed as the projectile met it: mean kinetic energy per grain (J), fastest grain
    /// (m/s), and whether it met the rest criteria (None: not recorded).
    #[serde(rename = "bed_energy_per_grain_J")]
    pub bed_energy_per_grain_j: f64,
    pub bed_max_speed_m_s: f64,
    pub bed_at_rest: Option<bool>,
    pub friction: f64,
    pub deposition_friction: f64,
    pub contact_time_s: f64,
    pub impact_speed_m_s: f64,
    #[serde(rename = "P_b")]
    pub p_b: Option<PeakAt>,
    #[serde(rename = "P_a")]
    pub p_a: Option<PeakAt>,
    #[serde(rename = "max_peak_N")]
    pub max_peak_n: f64,
    pub max_peak_time_s: f64,
    /// t(P_a) - t(P_b) (s), where both exist.
    pub peak_dt_s: Option<f64>,
    /// Projectile travel between the two peaks, z(P_b) - z(P_a) (m).
    #[serde(rename = "peak_dS_m")]
    pub peak_ds_m: Option<f64>,
    pub impact_duration_s: f64,
    pub crater_depth_m: f64,
    /// The crater's diameter rim to rim (m; NaN: none measured, `Summary::crater_diameter_m`).
    pub crater_diameter_m: f64,
    /// The lowest the projectile's bottom came above the plate (m; 0 where it touched it):
    /// how far from "stops inside" a bed that it crossed was. NaN without samples.
    pub closest_approach_m: f64,
    pub reached_plate: bool,
    /// Whether `crater_depth_m` is the projectile's final depth: false where `run.duration`
    /// ended the run with the projectile off the plate and still sinking faster than
    /// `run.rest_speed`, the crater then a lower bound (`crater_final`).
    pub crater_final: bool,
    pub end_reason: String,
    pub diverged: bool,
    /// Where the energy went (`output.energy_budget`; None: not summed).
    pub energy: Option<crate::run::energy::EnergySummary>,
    /// Where it was at the moment of the largest force (the same fractions, of the energy
    /// brought in until then): a run's end is set by its window or rebound, the peak by the
    /// impact.
    pub energy_at_peak: Option<crate::run::energy::EnergySummary>,
    /// Not in study.csv (it differs from run to run).
    #[serde(skip)]
    pub wall_time_s: f64,
    #[serde(skip)]
    pub bed_wall_time_s: f64,
}

impl CaseMetrics {
    /// From a finished run: its samples, summary.json and scenario.
    pub fn new(
        case: usize,
        values: Vec<(String, String)>,
        s: &crate::setup::scenario::Scenario,
        summary: &crate::output::run_folder::Summary,
        samples: &[Sample],
        keys: &AnalysisKeys,
    ) -> Self {
        let all = samples;
        let samples = &*keys.force.select(samples);
        let rb = 0.5 * s.projectile.diameter;
        let (p_b, p_a) = classify_peaks(samples, rb, s.particles.diameter_max);
        let max = samples
            .iter()
            .max_by(|a, b| a.bottom_force_n.total_cmp(&b.bottom_force_n));
        let (dt, ds) = match (p_b, p_a) {
            (Some(b), Some(a)) => (
                Some(a.time_s - b.time_s),
                Some(b.projectile_z_m - a.projectile_z_m),
            ),
            _ => (None, None),
        };
        Self {
            case,
            realisation: 0,
            seed: s.run.seed,
            values,
            particles: summary.particles as u64,
            bed_thickness_target_m: s.bed.thickness,
            bed_thickness_m: summary.bed_thickness_m,
            packing_fraction: summary.packing_fraction,
            packing_fraction_global: summary.packing_fraction_global,
            coordination: summary.coordination,
            bed_energy_per_grain_j: summary.bed_energy_per_grain_j,
            bed_max_speed_m_s: summary.bed_max_speed_m_s,
            bed_at_rest: summary.bed_at_rest,
            friction: s.material.friction,
            // The bed's own (a packing target sets it); a summary from before the field: the
            // scenario's.
            deposition_friction: if summary.deposition_friction > 0.0
                || s.packing_target().is_some()
            {
                summary.deposition_friction
            } else {
                s.bed.deposition_friction
            },
            contact_time_s: summary.contact_time_s,
            impact_speed_m_s: summary.impact_speed_m_s,
            p_b,
            p_a,
            max_peak_n: max.map_or(0.0, |m| m.bottom_force_n),
            max_peak_time_s: max.map_or(f64::NAN, |m| m.time_s),
            peak_dt_s: dt,
            peak_ds_m: ds,
            impact_duration_s: impact_duration(samples, keys.duration_fraction),
            crater_depth_m: summary.crater_depth_m,
            crater_diameter_m: summary.crater_diameter_m,
            closest_approach_m: if all.is_empty() {
                f64::NAN
            } else {
                all.iter()
                    .map(|x| x.projectile_z_m - rb)
                    .fold(f64::INFINITY, f64::min)
                    .max(0.0)
            },
            reached_plate: summary.reached_plate,
            crater_final: crater_final(summary, all, s.run.rest_speed),
            end_reason: summary.end_reason.text(),
            diverged: summary.diverged(),
            energy: summary.energy_budget,
            energy_at_peak: summary.energy_budget.and_then(|e| {
                let peak = max.map(|m| m.time_s)?;
                let rows: Vec<crate::run::energy::EnergyRow> = all
                    .iter()
                    .take_while(|x| x.time_s <= peak)
                    .filter_map(|x| x.energy)
                    .collect();
                crate::run::energy::EnergySummary::new(e.kinetic_start_j, e.stored_start_j, &rows)
            }),
            wall_time_s: summary.wall_time_s,
            bed_wall_time_s: summary.bed_wall_time_s,
        }
    }
}

/// Whether a run's crater is the projectile's final depth (`CaseMetrics::crater_final`): not
/// where the window (`run.duration`) ended the run while the projectile, off the plate, was
/// still sinking faster than `rest_speed` at the last sample. A rest or rebound end, or a
/// projectile on the plate, leaves nothing deeper to reach.
pub fn crater_final(
    summary: &crate::output::run_folder::Summary,
    samples: &[Sample],
    rest_speed: f64,
) -> bool {
    let window = matches!(summary.end_reason, crate::run::drop::RunEnd::Window { .. });
    let sinking = samples
        .last()
        .is_some_and(|x| x.projectile_vz_m_s < -rest_speed);
    !(window && sinking && !summary.reached_plate)
}

/// A case's value (TOML text, as `CaseMetrics::values` holds it) as one CSV field (RFC 4180):
/// a string as its text, a list's commas as `;` (as before quoting: a spreadsheet reads
/// `[0.1; 0.2]` as one cell too), and a field with a quote, comma or line break quoted with
/// its quotes doubled, so that a variant named `a "b",c` or across two lines stays one cell.
pub fn csv_value(toml_text: &str) -> String {
    let text = match format!("v = {toml_text}").parse::<toml::Table>() {
        Ok(t) => match t.get("v") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => toml_text.replace(',', ";"),
        },
        Err(_) => toml_text.replace(',', ";"),
    };
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// `study.csv`: one row per run (a case on one bed realisation), the case, realisation, seed
/// and swept values first. Only what is the same for the same study (no wall times), so that
/// an interrupted and resumed study writes the same file.
pub fn study_csv(rows: &[CaseMetrics]) -> String {
    // Every key any case sets, in order of first appearance (cases of an explicit list may
    // set different keys; a case that does not set one has it blank).
    let mut keys: Vec<String> = Vec::new();
    for r in rows {
        for (k, _) in &r.values {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let mut out = String::from("case,realisation,seed");
    for k in &keys {
        out += &format!(",{k}");
    }
    out += ",particles,bed_thickness_m,packing_fraction,packing_fraction_global,coordination,bed_energy_per_grain_J,bed_max_speed_m_s,bed_at_rest,contact_time_s,impact_speed_m_s,P_b_N,P_b_time_s,P_b_projectile_bottom_m,P_b_projectile_force_N,P_a_N,P_a_time_s,P_a_projectile_bottom_m,P_a_projectile_force_N,max_peak_N,max_peak_time_s,peak_dt_s,peak_dS_m,impact_duration_s,crater_depth_m,crater_diameter_m,closest_approach_m,reached_plate,crater_final,end_reason";
    for c in ENERGY_COLUMNS {
        out += &format!(",{c}");
    }
    out.push('\n');
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6e}"));
    for r in rows {
        out += &format!("{},{},{}", r.case, r.realisation, r.seed);
        for k in &keys {
            let v = r
                .values
                .iter()
                .find(|x| &x.0 == k)
                .map_or("", |x| x.1.as_str());
            out += &format!(",{}", csv_value(v));
        }
        let pk = |p: &Option<PeakAt>| {
            [
                opt(p.map(|p| p.force_n)),
                opt(p.map(|p| p.time_s)),
                opt(p.map(|p| p.projectile_bottom_m)),
                opt(p.map(|p| p.projectile_force_n)),
            ]
            .join(",")
        };
        out += &format!(
            ",{},{:.6e},{:.6e},{:.6e},{:.4},{:.3e},{:.3e},{},{:.6e},{:.6e},{},{},{:.6e},{:.6e},{},{},{:.6e},{:.6e},{},{:.6e},{},{},\"{}\"",
            r.particles,
            r.bed_thickness_m,
            r.packing_fraction,
            r.packing_fraction_global,
            r.coordination,
            r.bed_energy_per_grain_j,
            r.bed_max_speed_m_s,
            r.bed_at_rest
                .map_or("", |b| if b { "true" } else { "false" }),
            r.contact_time_s,
            r.impact_speed_m_s,
            pk(&r.p_b),
            pk(&r.p_a),
            r.max_peak_n,
            r.max_peak_time_s,
            opt(r.peak_dt_s),
            opt(r.peak_ds_m),
            r.impact_duration_s,
            r.crater_depth_m,
            opt((r.crater_diameter_m.is_finite()).then_some(r.crater_diameter_m)),
            r.closest_approach_m,
            r.reached_plate,
            r.crater_final,
            r.end_reason.replace('"', "'")
        );
        let e = r.energy.as_ref();
        for x in [
            e.map(|e| e.energy_in_j),
            e.map(|e| e.damping),
            e.map(|e| e.friction),
            e.map(|e| e.rolling),
            e.map(|e| e.kinetic),
            e.map(|e| e.stored),
            e.map(|e| e.stiffening),
            e.map(|e| e.walls_dissipated),
            e.map(|e| e.projectile_dissipated),
            e.map(|e| e.residual),
        ] {
            out += &format!(",{}", opt(x));
        }
        let p = r.energy_at_peak.as_ref();
        for x in [
            p.map(|e| e.damping),
            p.map(|e| e.friction),
            p.map(|e| e.kinetic),
            p.map(|e| e.stored),
        ] {
            out += &format!(",{}", opt(x));
        }
        out.push('\n');
    }
    out
}

/// study.csv's energy budget columns (blank for a run without it): `energy_in_J`, then the
/// fractions of it of `run::energy::EnergySummary` at the run's end, then four of them at the
/// moment of the largest force (`CaseMetrics::energy_at_peak`).
pub const ENERGY_COLUMNS: [&str; 14] = [
    "energy_in_J",
    "damping_fraction",
    "friction_fraction",
    "rolling_fraction",
    "kinetic_fraction",
    "stored_fraction",
    "stiffening_fraction",
    "walls_dissipated_fraction",
    "projectile_dissipated_fraction",
    "energy_residual_fraction",
    "damping_fraction_at_peak",
    "friction_fraction_at_peak",
    "kinetic_fraction_at_peak",
    "stored_fraction_at_peak",
];

/// The runs of each case: runs that differ only in `run.seed` (bed realisations, or a sweep
/// over the seed) form one group, in order of first appearance. Diverged runs are kept (the
/// summary counts them); the statistics leave them out.
pub fn case_groups(rows: &[CaseMetrics]) -> Vec<Vec<&CaseMetrics>> {
    case_group_indices(rows)
        .into_iter()
        .map(|g| g.into_iter().map(|k| &rows[k]).collect())
        .collect()
}

/// `case_groups` as indices into `rows`.
pub fn case_group_indices(rows: &[CaseMetrics]) -> Vec<Vec<usize>> {
    let key = |r: &CaseMetrics| -> Vec<(String, String)> {
        r.values
            .iter()
            .filter(|v| v.0 != "run.seed")
            .cloned()
            .collect()
    };
    let mut keys: Vec<Vec<(String, String)>> = Vec::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let k = key(r);
        match keys.iter().position(|x| *x == k) {
            Some(g) => groups[g].push(i),
            None => {
                keys.push(k);
                groups.push(vec![i]);
            }
        }
    }
    groups
}

/// The runs of each case averaged over its realisations (diverged runs left out; a case all
/// of whose runs diverged is left out): one row per case, in order of first appearance. Peaks,
/// dt and dS average over the realisations that have them; `reached_plate` is true if any
/// realisation reached it. A case of one run comes back as it is.
pub fn case_means(rows: &[CaseMetrics]) -> Vec<CaseMetrics> {
    case_groups(rows)
        .iter()
        .filter_map(|g| {
            let ok: Vec<&CaseMetrics> = g.iter().copied().filter(|r| !r.diverged).collect();
            mean_of(&ok)
        })
        .collect()
}

/// The mean row of a group of runs of one case (None: empty).
pub fn mean_of(g: &[&CaseMetrics]) -> Option<CaseMetrics> {
    match g {
        [] => None,
        [one] => Some((*one).clone()),
        _ => {
            let key = g[0]
                .values
                .iter()
                .filter(|v| v.0 != "run.seed")
                .cloned()
                .collect();
            Some(mean_row(key, g))
        }
    }
}

fn mean_row(key: Vec<(String, String)>, g: &[&CaseMetrics]) -> CaseMetrics {
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let m = |f: fn(&CaseMetrics) -> f64| avg(&g.iter().map(|r| f(r)).collect::<Vec<_>>());
    let mo = |f: fn(&CaseMetrics) -> Option<f64>| {
        let v: Vec<f64> = g.iter().filter_map(|r| f(r)).collect();
        (!v.is_empty()).then(|| avg(&v))
    };
    let peak = |f: fn(&CaseMetrics) -> Option<PeakAt>| {
        let v: Vec<PeakAt> = g.iter().filter_map(|r| f(r)).collect();
        let a = |h: fn(&PeakAt) -> f64| avg(&v.iter().map(h).collect::<Vec<_>>());
        (!v.is_empty()).then(|| PeakAt {
            force_n: a(|p| p.force_n),
            time_s: a(|p| p.time_s),
            projectile_z_m: a(|p| p.projectile_z_m),
            projectile_bottom_m: a(|p| p.projectile_bottom_m),
            projectile_force_n: a(|p| p.projectile_force_n),
        })
    };
    let mut values = key;
    if g[0].values.iter().any(|v| v.0 == "run.seed") {
        values.push(("run.seed".into(), format!("mean of {}", g.len())));
    }
    CaseMetrics {
        case: g[0].case,
        realisation: 0,
        seed: g[0].seed,
        values,
        particles: (m(|r| r.particles as f64)).round() as u64,
        bed_thickness_target_m: g[0].bed_thickness_target_m,
        bed_thickness_m: m(|r| r.bed_thickness_m),
        packing_fraction: m(|r| r.packing_fraction),
        packing_fraction_global: m(|r| r.packing_fraction_global),
        coordination: m(|r| r.coordination),
        bed_energy_per_grain_j: m(|r| r.bed_energy_per_grain_j),
        bed_max_speed_m_s: g
            .iter()
            .map(|r| r.bed_max_speed_m_s)
            .fold(f64::NAN, f64::max),
        // At rest if every bed was; unknown if any is.
        bed_at_rest: g
            .iter()
            .map(|r| r.bed_at_rest)
            .try_fold(true, |a, b| b.map(|b| a && b)),
        friction: g[0].friction,
        deposition_friction: g[0].deposition_friction,
        contact_time_s: m(|r| r.contact_time_s),
        impact_speed_m_s: m(|r| r.impact_speed_m_s),
        p_b: peak(|r| r.p_b),
        p_a: peak(|r| r.p_a),
        max_peak_n: m(|r| r.max_peak_n),
        max_peak_time_s: m(|r| r.max_peak_time_s),
        peak_dt_s: mo(|r| r.peak_dt_s),
        peak_ds_m: mo(|r| r.peak_ds_m),
        impact_duration_s: m(|r| r.impact_duration_s),
        crater_depth_m: m(|r| r.crater_depth_m),
        crater_diameter_m: m(|r| r.crater_diameter_m),
        closest_approach_m: m(|r| r.closest_approach_m),
        reached_plate: g.iter().any(|r| r.reached_plate),
        // A mean of craters one of which is a lower bound is one too.
        crater_final: g.iter().all(|r| r.crater_final),
        end_reason: format!("mean of {} realisations", g.len()),
        diverged: false,
        energy: crate::run::energy::EnergySummary::mean(
            &g.iter()
                .map(|r| r.energy)
                .collect::<Option<Vec<_>>>()
                .unwrap_or_default(),
        ),
        energy_at_peak: crate::run::energy::EnergySummary::mean(
            &g.iter()
                .map(|r| r.energy_at_peak)
                .collect::<Option<Vec<_>>>()
                .unwrap_or_default(),
        ),
        wall_time_s: g.iter().map(|r| r.wall_time_s).sum(),
        bed_wall_time_s: g.iter().map(|r| r.bed_wall_time_s).sum(),
    }
}

/// The (x, y) points of the cases that did not diverge, by x.
pub fn points(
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

pub use crate::fit::{Fit, linear_fit};

/// Two lines, each fitted to the points on its side of a break; the break (between two
/// neighbouring x, at their midpoint) is the one with the least total squared error, each side
/// holding at least two points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrokenFit {
    pub lower: Fit,
    pub upper: Fit,
    pub break_x: f64,
}

pub fn broken_fit(pts: &[(f64, f64)]) -> Option<BrokenFit> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, BrokenFit)> = None;
    for k in 2..p.len().saturating_sub(1) {
        if p[k - 1].0 == p[k].0 {
            continue;
        }
        let (Some(lo), Some(hi)) = (linear_fit(&p[..k]), linear_fit(&p[k..])) else {
            continue;
        };
        let e = lo.sse(&p[..k]) + hi.sse(&p[k..]);
        if best.as_ref().is_none_or(|b| e < b.0) {
            best = Some((
                e,
                BrokenFit {
                    lower: lo,
                    upper: hi,
                    break_x: 0.5 * (p[k - 1].0 + p[k].0),
                },
            ));
        }
    }
    best.map(|b| b.1)
}

/// The thickness study's results (§3, Figs. 6-8). Lengths in the fits are in cm and times in
/// ms, as the paper writes them.
#[derive(Debug, Clone, Serialize)]
pub struct ThicknessAnalysis {
    #[serde(rename = "P0_N")]
    pub p0_n: f64,
    /// "H = 0 case" or "analysis.p0".
    pub p0_source: String,
    /// (H target m, max peak N, lambda) per case, by H.
    pub rows: Vec<(f64, f64, f64)>,
    pub plateau_n: f64,
    pub band: f64,
    /// From the saturating fit of the largest force (`decay`, `decay_fit`).
    pub h_c_m: Option<f64>,
    /// The largest force's fit P_inf + A exp(-H / l), with its decay length l.
    pub decay: Option<Decay>,
    /// Mean lambda over the beds at and beyond H_c.
    pub lambda_beyond_h_c: Option<f64>,
    /// H where P_a and P_b cross (linear interpolation between cases), if they do.
    pub equal_peaks_h_m: Option<f64>,
    /// dS (cm) against H (cm).
    pub ds_fit: Option<Fit>,
    /// dt (ms) against H (cm), broken in two.
    pub dt_fit: Option<BrokenFit>,
    /// The thickest bed the projectile reached the plate through.
    pub thickest_reaching_plate_m: Option<f64>,
    /// The same rule (plateau, H_c) on the first peak P_b alone and on the later P_a alone
    /// (0 where a run has none): the paper's Fig. 6a, where max(P_a, P_b) of Fig. 6b may hide
    /// a plateau of P_b.
    pub p_b: PeakCritical,
    pub p_a: PeakCritical,
}

/// The plateau and critical thickness of one force of the beds: the plateau the median of
/// the thicker half of the beds that have it (`critical`); H_c from the saturating fit
/// (`decay_fit`) where one is asked for, else the first bed from which every thicker one lies
/// within the band (`critical`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PeakCritical {
    pub plateau_n: f64,
    pub h_c_m: Option<f64>,
    pub decay: Option<Decay>,
}

/// The plateau (the median of `f` over the thicker half of the beds that have it, sorted by
/// H) and the smallest H from which every such bed, to the thickest, lies within `band` x
/// the plateau of it; with the index of that bed in `beds`. A bed without the force (no P_b
/// found, no P_a left) is missing, not a zero: a zero would put every bed whose force is
/// under the band on the plateau of a small force.
fn critical(
    beds: &[&&CaseMetrics],
    f: impl Fn(&CaseMetrics) -> Option<f64>,
    band: f64,
) -> (f64, Option<(usize, f64)>) {
    let have: Vec<(usize, f64)> = beds
        .iter()
        .enumerate()
        .filter_map(|(k, x)| f(x).filter(|v| v.is_finite()).map(|v| (k, v)))
        .collect();
    if have.is_empty() {
        return (0.0, None);
    }
    let mut thick: Vec<f64> = have[have.len() / 2..].iter().map(|x| x.1).collect();
    thick.sort_by(f64::total_cmp);
    let plateau = thick[thick.len() / 2];
    let band_n = band * plateau.abs();
    let mut h_c = None;
    for &(k, v) in have.iter().rev() {
        if (v - plateau).abs() <= band_n {
            h_c = Some((k, beds[k].bed_thickness_target_m));
        } else {
            break;
        }
    }
    (plateau, h_c)
}

/// A force's saturating decay with the bed's thickness, P(H) = P_inf + A exp(-H / l), fitted
/// by least squares to the beds that have the force (linear in P_inf and A for each l; l by
/// a log grid over 0.2 mm to 20 cm refined by golden section), and its critical thickness
/// H_c = l ln(A / (band P_inf)): where the fitted excess over the plateau falls to `band` of
/// the plateau. Unlike the first bed from which every thicker one lies in the band, it moves
/// continuously with the data, so its bootstrap interval covers (`study::coverage`); a
/// threshold over noisy beds jumps between the sweep's thicknesses. None: fewer than 4 beds,
/// a fit that does not decay (A <= 0, P_inf <= 0) or whose l sits at the grid's end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decay {
    #[serde(rename = "plateau_N")]
    pub plateau_n: f64,
    #[serde(rename = "excess_N")]
    pub excess_n: f64,
    pub length_m: f64,
    pub h_c_m: f64,
}

pub fn decay_fit(pts: &[(f64, f64)], band: f64) -> Option<Decay> {
    if pts.len() < 4 {
        return None;
    }
    // For one l: the least-squares P_inf and A, and the residual sum of squares.
    let solve = |l: f64| -> (f64, f64, f64) {
        let n = pts.len() as f64;
        let (mut se, mut see, mut sy, mut sey) = (0.0, 0.0, 0.0, 0.0);
        for &(h, y) in pts {
            let e = (-h / l).exp();
            se += e;
            see += e * e;
            sy += y;
            sey += e * y;
        }
        let det = n * see - se * se;
        if det.abs() < 1e-300 {
            return (f64::NAN, f64::NAN, f64::INFINITY);
        }
        let a = (n * sey - se * sy) / det;
        let p = (sy - a * se) / n;
        let sse = pts
            .iter()
            .map(|&(h, y)| (y - p - a * (-h / l).exp()).powi(2))
            .sum();
        (p, a, sse)
    };
    let (lo, hi) = (2e-4f64, 0.2f64);
    let grid = 48;
    let at = |k: usize| lo * (hi / lo).powf(k as f64 / grid as f64);
    let sse: Vec<f64> = (0..=grid).map(|k| solve(at(k)).2).collect();
    let best = (0..=grid)
        .min_by(|a, b| sse[*a].total_cmp(&sse[*b]))
        .expect("a grid");
    if best == 0 || best == grid {
        return None;
    }
    // Golden section on ln l between the neighbours of the best grid point.
    let (mut a, mut b) = (at(best - 1).ln(), at(best + 1).ln());
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if solve(c.exp()).2 < solve(d.exp()).2 {
            b = d;
        } else {
            a = c;
        }
    }
    let l = (0.5 * (a + b)).exp();
    let (p, amp, _) = solve(l);
    if !(p > 0.0 && amp > 0.0) {
        return None;
    }
    Some(Decay {
        plateau_n: p,
        excess_n: amp,
        length_m: l,
        h_c_m: (l * (amp / (band * p)).ln()).max(0.0),
    })
}

/// See `AnalysisKeys` for the critical-thickness rule.
pub fn thickness_analysis(rows: &[CaseMetrics], keys: &AnalysisKeys) -> Option<ThicknessAnalysis> {
    let mut r: Vec<&CaseMetrics> = rows.iter().filter(|r| !r.diverged).collect();
    r.sort_by(|a, b| {
        a.bed_thickness_target_m
            .total_cmp(&b.bed_thickness_target_m)
    });
    let (p0, src) = if keys.p0 > 0.0 {
        (keys.p0, "analysis.p0".to_string())
    } else {
        let bare = r.iter().find(|x| x.bed_thickness_target_m == 0.0)?;
        (bare.max_peak_n, "the study's H = 0 case".to_string())
    };
    let beds: Vec<&&CaseMetrics> = r
        .iter()
        .filter(|x| x.bed_thickness_target_m > 0.0)
        .collect();
    if beds.is_empty() {
        return None;
    }
    let of = |f: fn(&CaseMetrics) -> Option<f64>, fitted: bool| {
        let (plateau_n, h) = critical(&beds, f, keys.band);
        let pts: Vec<(f64, f64)> = beds
            .iter()
            .filter_map(|x| f(x).map(|v| (x.bed_thickness_target_m, v)))
            .collect();
        let decay = if fitted {
            decay_fit(&pts, keys.band)
        } else {
            None
        };
        PeakCritical {
            plateau_n,
            h_c_m: if fitted {
                decay.map(|d| d.h_c_m)
            } else {
                h.map(|x| x.1)
            },
            decay,
        }
    };
    let max = of(|x| Some(x.max_peak_n), true);
    let (plateau, h_c) = (max.plateau_n, max.h_c_m);
    let p_b = of(|x| x.p_b.map(|p| p.force_n), true);
    // P_a gone is the paper's own reading of a thick bed (Fig. 6a: it vanishes): there a
    // missing P_a is a zero force on the plate from the projectile, not a missing value, and
    // a plateau of 0 has no excess to fit a decay to: the first bed from which P_a is gone.
    let p_a = of(|x| Some(x.p_a.map_or(0.0, |p| p.force_n)), false);
    let lambda_beyond = h_c.and_then(|h| {
        let l: Vec<f64> = beds
            .iter()
            .filter(|x| x.bed_thickness_target_m >= h - 1e-12)
            .map(|x| (p0 - x.max_peak_n) / p0)
            .collect();
        (!l.is_empty()).then(|| l.iter().sum::<f64>() / l.len() as f64)
    });
    let mut equal = None;
    for w in beds.windows(2) {
        let d = |x: &CaseMetrics| match (x.p_a, x.p_b) {
            (Some(a), Some(b)) => Some(a.force_n - b.force_n),
            _ => None,
        };
        if let (Some(d0), Some(d1)) = (d(w[0]), d(w[1]))
            && d0 > 0.0
            && d1 <= 0.0
            && equal.is_none()
        {
            let (h0, h1) = (w[0].bed_thickness_target_m, w[1].bed_thickness_target_m);
            equal = Some(h0 + (h1 - h0) * d0 / (d0 - d1));
        }
    }
    let both: Vec<&CaseMetrics> = beds
        .iter()
        .map(|x| **x)
        .filter(|x| x.peak_dt_s.is_some() && x.peak_ds_m.is_some())
        .collect();
    let ds: Vec<(f64, f64)> = both
        .iter()
        .map(|x| {
            (
                100.0 * x.bed_thickness_target_m,
                100.0 * x.peak_ds_m.unwrap(),
            )
        })
        .collect();
    let dt: Vec<(f64, f64)> = both
        .iter()
        .map(|x| (100.0 * x.bed_thickness_target_m, 1e3 * x.peak_dt_s.unwrap()))
        .collect();
    Some(ThicknessAnalysis {
        p0_n: p0,
        p0_source: src,
        rows: r
            .iter()
            .map(|x| {
                (
                    x.bed_thickness_target_m,
                    x.max_peak_n,
                    (p0 - x.max_peak_n) / p0,
                )
            })
            .collect(),
        plateau_n: plateau,
        band: keys.band,
        h_c_m: h_c,
        decay: max.decay,
        lambda_beyond_h_c: lambda_beyond,
        equal_peaks_h_m: equal,
        ds_fit: linear_fit(&ds),
        dt_fit: broken_fit(&dt),
        thickest_reaching_plate_m: beds
            .iter()
            .filter(|x| x.reached_plate)
            .map(|x| x.bed_thickness_target_m)
            .fold(None, |a: Option<f64>, h| Some(a.map_or(h, |a| a.max(h)))),
        p_b,
        p_a,
    })
}

/// How a quantity moves with a swept variable: the least-squares slope and Spearman's rank
/// correlation (+1: always rises, -1: always falls).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trend {
    pub slope: f64,
    pub spearman: f64,
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < idx.len() {
        let mut j = k;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[k]] {
            j += 1;
        }
        for &i in &idx[k..=j] {
            r[i] = 0.5 * (k + j) as f64;
        }
        k = j + 1;
    }
    r
}

pub fn trend(pts: &[(f64, f64)]) -> Option<Trend> {
    let fit = linear_fit(pts)?;
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let rp: Vec<(f64, f64)> = ranks(&xs).into_iter().zip(ranks(&ys)).collect();
    let n = rp.len() as f64;
    let m = (n - 1.0) / 2.0;
    let sxy: f64 = rp.iter().map(|p| (p.0 - m) * (p.1 - m)).sum();
    let sxx: f64 = rp.iter().map(|p| (p.0 - m).powi(2)).sum();
    let syy: f64 = rp.iter().map(|p| (p.1 - m).powi(2)).sum();
    Some(Trend {
        slope: fit.slope,
        spearman: if sxx > 0.0 && syy > 0.0 {
            sxy / (sxx * syy).sqrt()
        } else {
            0.0
        },
    })
}

impl Trend {
    pub fn words(&self) -> &'static str {
        if self.spearman > 0.5 {
            "rises"
        } else if self.spearman < -0.5 {
            "falls"
        } else {
            "no clear trend"
        }
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_value_is_one_csv_field_whatever_it_holds() {
        assert_eq!(csv_value("0.01"), "0.01");
        assert_eq!(csv_value("\"lowered\""), "lowered");
        assert_eq!(csv_value("[0.1, 0.2]"), "[0.1; 0.2]");
        assert_eq!(csv_value(r#""a \"b\",c""#), r#""a ""b"",c""#);
        assert_eq!(csv_value(r#""two\nlines""#), "\"two\nlines\"");
    }
    use super::*;

    #[test]
    fn linear_fit_recovers_a_line() {
        let p: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, 0.91 * i as f64 - 0.32)).collect();
        let f = linear_fit(&p).unwrap();
        assert!((f.slope - 0.91).abs() < 1e-12 && (f.intercept + 0.32).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn broken_fit_finds_the_papers_break() {
        // The paper's Fig. 7b lines, which cross near 3.4 cm.
        let p: Vec<(f64, f64)> = [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 4.5, 5.0, 6.0]
            .iter()
            .map(|&h| {
                (
                    h,
                    if h < 3.5 {
                        5.43 * h - 4.65
                    } else {
                        10.36 * h - 21.61
                    },
                )
            })
            .collect();
        let b = broken_fit(&p).unwrap();
        assert_eq!(b.break_x, 3.5);
        assert!((b.lower.slope - 5.43).abs() < 1e-9 && (b.upper.slope - 10.36).abs() < 1e-9);
    }

    fn sample(t: f64, f: f64, z: f64) -> Sample {
        Sample {
            time_s: t,
            bottom_force_n: f,
            projectile_force_n: 0.0,
            projectile_z_m: z,
            projectile_vz_m_s: 0.0,
            kinetic_energy_j: 0.0,
            container_force_n: f,
            projectile_bottom_m: f64::NAN,
            projectile_orientation: [f64::NAN; 4],
            projectile_omega_rad_s: [f64::NAN; 3],
            energy: None,
        }
    }

    #[test]
    fn peaks_are_told_apart_by_where_the_projectile_is() {
        // A stress-wave peak of 1 kN with the projectile 2 cm up, a dip, then 3 kN with it
        // 2 mm above the plate.
        let rb = 0.025;
        let s = [
            (0.0, 0.0, 0.045),
            (1.0, 1000.0, 0.044),
            (2.0, 200.0, 0.040),
            (3.0, 500.0, 0.033),
            (4.0, 3000.0, 0.027),
            (5.0, 100.0, 0.030),
        ]
        .map(|(t, f, z)| sample(t, f, z));
        let (b, a) = classify_peaks(&s, rb, 0.005);
        assert_eq!(b.unwrap().force_n, 1000.0);
        assert_eq!(a.unwrap().force_n, 3000.0);
        assert!((a.unwrap().projectile_bottom_m - 0.002).abs() < 1e-12);
        // A projectile that never gets within a grain of the plate: no P_a.
        let s2: Vec<Sample> = s
            .iter()
            .map(|x| sample(x.time_s, x.bottom_force_n, x.projectile_z_m + 0.01))
            .collect();
        let (b, a) = classify_peaks(&s2, rb, 0.005);
        assert!(a.is_none());
        assert_eq!(b.unwrap().force_n, 3000.0);
    }

    #[test]
    fn realisations_are_averaged_by_their_other_values() {
        let row = |case: usize, h: &str, seed: &str, peak: f64, pa: Option<f64>| {
            let mut r = CaseMetrics::new(
                case,
                vec![
                    ("bed.thickness".into(), h.into()),
                    ("run.seed".into(), seed.into()),
                ],
                &crate::setup::scenario::Scenario::default(),
                &crate::output::run_folder::Summary {
                    particles: 10,
                    end_reason: crate::run::drop::RunEnd::Other("x".into()),
                    ..Default::default()
                },
                &[],
                &AnalysisKeys::default(),
            );
            r.max_peak_n = peak;
            r.p_a = pa.map(|f| PeakAt {
                force_n: f,
                time_s: 0.06,
                projectile_z_m: 0.03,
                projectile_bottom_m: 0.002,
                projectile_force_n: f,
            });
            r
        };
        let rows = vec![
            row(0, "0.01", "1", 4000.0, Some(4000.0)),
            row(1, "0.01", "2", 2000.0, None),
            row(2, "0.02", "1", 1000.0, Some(900.0)),
        ];
        let m = case_means(&rows);
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].max_peak_n, 3000.0);
        // P_a averages over the realisation that has one.
        assert_eq!(m[0].p_a.unwrap().force_n, 4000.0);
        assert_eq!(m[0].values[1].1, "mean of 2");
        assert_eq!(m[1].max_peak_n, 1000.0);
        assert_eq!(m[1].values, rows[2].values);
    }

    #[test]
    fn duration_and_trend() {
        let s: Vec<Sample> = [10.0, 10.0, 50.0, 110.0, 60.0, 12.0, 10.0]
            .iter()
            .enumerate()
            .map(|(k, &f)| sample(k as f64, f, 0.1))
            .collect();
        // Level 10 + 0.1 * 100 = 20: above it from t = 2 to t = 4.
        assert_eq!(impact_duration(&s, 0.1), 2.0);
        let t = trend(&[(0.0, 1.0), (1.0, 3.0), (2.0, 2.5), (3.0, 4.0)]).unwrap();
        assert!(t.spearman > 0.7 && t.slope > 0.0);
        assert_eq!(t.words(), "rises");
    }

    #[test]
    fn the_decay_fit_gives_back_its_curve() {
        // P(H) = 700 + 4000 exp(-H / 5 mm) at 8 thicknesses: the fit returns its parameters,
        // and H_c = l ln(A / (0.1 P_inf)) = 5 mm x ln(4000 / 70) = 20.2 mm.
        let pts: Vec<(f64, f64)> = [0.004, 0.006, 0.008, 0.01, 0.015, 0.02, 0.04, 0.08]
            .iter()
            .map(|&h| (h, 700.0 + 4000.0 * (-h / 0.005f64).exp()))
            .collect();
        let d = decay_fit(&pts, 0.1).unwrap();
        assert!((d.plateau_n - 700.0).abs() < 1e-3, "{d:?}");
        assert!((d.excess_n - 4000.0).abs() < 1e-2, "{d:?}");
        assert!((d.length_m - 0.005).abs() < 1e-8, "{d:?}");
        let h_c = 0.005 * (4000.0f64 / 70.0).ln();
        assert!((d.h_c_m - h_c).abs() < 1e-7, "{d:?}");
        // A rising curve does not decay; three beds are too few.
        let up: Vec<(f64, f64)> = pts.iter().map(|&(h, y)| (h, 5000.0 - y)).collect();
        assert!(decay_fit(&up, 0.1).is_none());
        assert!(decay_fit(&pts[..3], 0.1).is_none());
    }
}
