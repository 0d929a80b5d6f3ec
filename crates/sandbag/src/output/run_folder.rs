//! The run folder: `scenario.toml`, `timeseries.csv`, `summary.json`, `bottom_force.png/.svg`,
//! `energy_budget.png/.svg`.
//! Every file is written atomically.

use crate::files::write_atomic;
use crate::output::plot::{Series, line_plot};
use crate::run::drop::{DropResult, Sample};
use crate::run::energy::{EnergyRow, EnergySummary};
use crate::setup::bed::RunBed;
use crate::setup::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

pub fn scenario_text(s: &Scenario) -> String {
    format!(
        "# sandbag {} scenario (rerun with: sandbag run scenario.toml)\n# seed = {}\n{}",
        env!("CARGO_PKG_VERSION"),
        s.run.seed,
        s.to_toml()
    )
}

/// A line of a CSV file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {why}")]
pub struct CsvError {
    pub line: usize,
    pub why: String,
}

/// The projectile's motion columns of `timeseries.csv`, after the budget's.
const MOTION: [&str; 8] = [
    "projectile_bottom_m",
    "projectile_qw",
    "projectile_qx",
    "projectile_qy",
    "projectile_qz",
    "projectile_wx_rad_s",
    "projectile_wy_rad_s",
    "projectile_wz_rad_s",
];

/// The columns every `timeseries.csv` has, in order.
const FIRST: [&str; 6] = [
    "time_s",
    "bottom_force_N",
    "projectile_force_N",
    "projectile_z_m",
    "projectile_vz_m_s",
    "kinetic_energy_J",
];

/// Read a run folder's `timeseries.csv` (as `timeseries_csv` writes it, or as sandbag wrote
/// it before a column was added: columns found by name, a missing one NaN).
pub fn read_timeseries(text: &str) -> Result<Vec<Sample>, CsvError> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => return Ok(Vec::new()),
    };
    let at = |name: &str| header.iter().position(|h| *h == name);
    let first: Vec<usize> = FIRST
        .iter()
        .map(|c| at(c))
        .collect::<Option<_>>()
        .ok_or_else(|| CsvError {
            line: 1,
            why: format!("the header must start with {}", FIRST.join(",")),
        })?;
    let container = at("container_force_N");
    let budget: Option<Vec<usize>> = EnergyRow::COLUMNS.iter().map(|c| at(c)).collect();
    let motion: Vec<Option<usize>> = MOTION.iter().map(|c| at(c)).collect();
    let mut out = Vec::new();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| CsvError {
                line: n + 1,
                why: e.to_string(),
            })?;
        if v.len() != header.len() {
            return Err(CsvError {
                line: n + 1,
                why: format!("{} columns, the header names {}", v.len(), header.len()),
            });
        }
        let m = |i: usize| motion[i].map_or(f64::NAN, |c| v[c]);
        out.push(Sample {
            time_s: v[first[0]],
            bottom_force_n: v[first[1]],
            projectile_force_n: v[first[2]],
            projectile_z_m: v[first[3]],
            projectile_vz_m_s: v[first[4]],
            kinetic_energy_j: v[first[5]],
            container_force_n: container.map_or(f64::NAN, |c| v[c]),
            projectile_bottom_m: m(0),
            projectile_orientation: [m(1), m(2), m(3), m(4)],
            projectile_omega_rad_s: [m(5), m(6), m(7)],
            energy: budget.as_ref().map(|b| {
                let e: Vec<f64> = b.iter().map(|&c| v[c]).collect();
                EnergyRow::from_values(&e)
            }),
        });
    }
    Ok(out)
}

/// `timeseries.csv`: one row per sample.
pub fn timeseries_csv(r: &DropResult) -> String {
    let mut out = FIRST.join(",") + ",container_force_N";
    // The budget's columns where every sample has them (a run with the budget on).
    let budget = !r.samples.is_empty() && r.samples.iter().all(|s| s.energy.is_some());
    if budget {
        for c in EnergyRow::COLUMNS {
            out.push(',');
            out.push_str(c);
        }
    }
    for c in MOTION {
        out.push(',');
        out.push_str(c);
    }
    // The `[[meshes]]`' force and torque, where every sample has them.
    let meshes = r.mesh_rows.len() == r.samples.len() && !r.meshes.is_empty();
    if meshes {
        for m in &r.meshes {
            for c in ["fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m"] {
                let _ = write!(out, ",{m}_{c}");
            }
        }
    }
    out.push('\n');
    for (i, s) in r.samples.iter().enumerate() {
        let _ = write!(
            out,
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            s.time_s,
            s.bottom_force_n,
            s.projectile_force_n,
            s.projectile_z_m,
            s.projectile_vz_m_s,
            s.kinetic_energy_j,
            s.container_force_n
        );
        if let (true, Some(e)) = (budget, s.energy) {
            for x in e.values() {
                let _ = write!(out, ",{x:.9e}");
            }
        }
        let q = s.projectile_orientation;
        let w = s.projectile_omega_rad_s;
        for x in [
            s.projectile_bottom_m,
            q[0],
            q[1],
            q[2],
            q[3],
            w[0],
            w[1],
            w[2],
        ] {
            let _ = write!(out, ",{x:.9e}");
        }
        if meshes {
            for x in r.mesh_rows[i].iter().flatten() {
                let _ = write!(out, ",{x:.9e}");
            }
        }
        out.push('\n');
    }
    out
}

/// What `summary.json` holds (its keys in alphabetical order, as written). Times that do not
/// exist (no contact, no sample) are NaN, written as `null`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The bed met the rest criteria (`bed.rest_energy`, `bed.rest_speed`) when it was formed,
    /// the state the projectile meets. None: a folder from before the field.
    #[serde(default)]
    pub bed_at_rest: Option<bool>,
    pub bed_cache_hit: bool,
    /// The FNV-1a of the `bed.from` file's content the run read (absent: a prepared bed): a
    /// study reruns a case whose file changed since.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed_file_fnv1a: Option<String>,
    /// The bed as formed: mean kinetic energy per grain (J), fastest grain (m/s), and the
    /// simulated time its last settle spent relaxing it to rest (s). NaN: not recorded.
    /// (`_J`, as every unit in the files; `_j` in folders of sandbag before 2026-12-21.)
    #[serde(
        rename = "bed_energy_per_grain_J",
        alias = "bed_energy_per_grain_j",
        default = "nan",
        deserialize_with = "nan_if_null"
    )]
    pub bed_energy_per_grain_j: f64,
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub bed_max_speed_m_s: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub bed_relax_time_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub bed_thickness_m: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub bed_thickness_target_m: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub bed_wall_time_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub contact_time_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub coordination: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub crater_depth_m: f64,
    /// The crater's diameter rim to rim on the settled surface (`run::surface::rim`) and
    /// its rim's height above the old surface (m); NaN: no crater, no rim inside the
    /// container, or a run folder from before the rim was measured.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub crater_diameter_m: f64,
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub crater_rim_height_m: f64,
    #[serde(rename = "damping_A_s", deserialize_with = "nan_if_null")]
    pub damping_a_s: f64,
    /// The grain friction the bed was deposited with (found by the search when
    /// `bed.packing_fraction` is set).
    #[serde(default)]
    #[serde(deserialize_with = "nan_if_null")]
    pub deposition_friction: f64,
    /// The rolling resistance the bed was poured with and which was removed before the drop
    /// (`bed.deposition_rolling_friction`, or what the packing search chose; absent: none).
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    pub deposition_rolling: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub dt_s: f64,
    pub end_reason: crate::run::drop::RunEnd,
    /// Where the energy brought in went, as fractions of it (`output.energy_budget`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_budget: Option<EnergySummary>,
    #[serde(deserialize_with = "nan_if_null")]
    pub impact_speed_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub packing_fraction: f64,
    /// C0 of the bed's core (None: too thin to have one, `packing_fraction` is the global).
    #[serde(default)]
    pub packing_fraction_core: Option<f64>,
    #[serde(deserialize_with = "nan_if_null")]
    pub packing_fraction_global: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub particle_steps_per_second: f64,
    pub particles: usize,
    #[serde(rename = "peak_bottom_force_N", deserialize_with = "nan_if_null")]
    pub peak_bottom_force_n: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub peak_time_s: f64,
    pub peaks: Vec<crate::run::drop::Peak>,
    pub reached_plate: bool,
    pub seed: u64,
    pub stages_s: std::collections::BTreeMap<String, f64>,
    pub steps: u64,
    pub version: String,
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_time_s: f64,
}

fn nan() -> f64 {
    f64::NAN
}

fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Summary {
    pub fn new(s: &Scenario, run_bed: &RunBed, r: &DropResult) -> Self {
        let bed = run_bed.stats;
        let peak = r
            .samples
            .iter()
            .max_by(|a, b| a.bottom_force_n.total_cmp(&b.bottom_force_n));
        let particle_steps = r.particle_steps as f64;
        Summary {
            version: env!("CARGO_PKG_VERSION").into(),
            seed: s.run.seed,
            particles: r.particles,
            bed_thickness_target_m: s.bed.thickness,
            bed_thickness_m: r.surface_m,
            packing_fraction: bed.packing_fraction,
            packing_fraction_core: bed.packing_fraction_core,
            packing_fraction_global: bed.packing_fraction_global,
            bed_at_rest: Some(bed.at_rest(&s.bed_spec())),
            bed_energy_per_grain_j: bed.final_energy_per_grain_j,
            bed_max_speed_m_s: bed.final_max_speed_m_s,
            bed_relax_time_s: bed.relax_time_s,
            coordination: bed.coordination,
            deposition_friction: bed.deposition_friction,
            deposition_rolling: bed.deposition_rolling,
            dt_s: r.dt_s,
            damping_a_s: r.damping_a_s,
            contact_time_s: r.contact_time_s,
            impact_speed_m_s: r.impact_speed_m_s,
            peak_bottom_force_n: peak.map_or(0.0, |p| p.bottom_force_n),
            peak_time_s: peak.map_or(f64::NAN, |p| p.time_s),
            peaks: r.peaks.clone(),
            crater_depth_m: r.crater_depth_m,
            crater_diameter_m: r.crater_rim.map_or(f64::NAN, |x| 2.0 * x.radius_m),
            crater_rim_height_m: r.crater_rim.map_or(f64::NAN, |x| x.height_m),
            reached_plate: r.reached_plate,
            end_reason: r.end_reason.clone(),
            energy_budget: r.energy,
            steps: r.steps,
            particle_steps_per_second: if r.wall_time_s > 0.0 {
                particle_steps / r.wall_time_s
            } else {
                0.0
            },
            wall_time_s: r.wall_time_s,
            bed_wall_time_s: run_bed.wall_s,
            bed_cache_hit: run_bed.cache_hit,
            bed_file_fnv1a: run_bed.file_fnv1a.map(str::to_string),
            stages_s: r.stages.iter().cloned().collect(),
        }
    }

    /// The run stopped part way (Ctrl-C), so its folder holds a checkpoint to go on from.
    pub fn interrupted(&self) -> bool {
        self.end_reason.is_interrupted()
    }

    pub fn diverged(&self) -> bool {
        self.end_reason.is_diverged()
    }

    /// As written: keys in alphabetical order, pretty-printed.
    pub fn to_json(&self) -> String {
        let v = serde_json::to_value(self).expect("a summary serialises");
        serde_json::to_string_pretty(&v).expect("a summary serialises")
    }
}

/// A run folder's `summary.json`, if it holds a readable one.
pub fn read_summary(dir: &Path) -> Option<Summary> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Every budget row finite and of a plottable size (a diverged run's are not).
fn e_finite(samples: &[Sample]) -> bool {
    samples
        .iter()
        .filter_map(|s| s.energy)
        .all(|e| e.values().iter().all(|x| x.is_finite() && x.abs() < 1e9))
}

pub fn write(dir: &Path, s: &Scenario, bed: &RunBed, r: &DropResult) -> crate::Result<Summary> {
    let io = |p: &'static str| {
        let path = dir.join(p);
        move |why| crate::Error::Io { path, why }
    };
    write_atomic(&dir.join("scenario.toml"), scenario_text(s).as_bytes())
        .map_err(io("scenario.toml"))?;
    // Every run folder has a record, empty where nothing was written under the trees: one
    // without is a run of an older sandbag.
    crate::output::record::record_written(dir, &[])?;
    write_atomic(&dir.join("timeseries.csv"), timeseries_csv(r).as_bytes())
        .map_err(io("timeseries.csv"))?;
    if !r.surface_profile.is_empty() {
        let mut csv = String::from("r_m,height_before_m,height_after_m,change_m\n");
        for (x, before, after) in &r.surface_profile {
            csv += &format!("{x:.6e},{before:.6e},{after:.6e},{:.6e}\n", after - before);
        }
        write_atomic(&dir.join("surface.csv"), csv.as_bytes()).map_err(io("surface.csv"))?;
    }
    let sum = Summary::new(s, bed, r);
    write_atomic(&dir.join("summary.json"), sum.to_json().as_bytes())
        .map_err(io("summary.json"))?;
    let pts: Vec<(f64, f64)> = r
        .samples
        .iter()
        .map(|x| (x.time_s * 1e3, x.bottom_force_n / 1e3))
        .collect();
    // A diverged run can hold forces of 1e100 N or inf: no plot of those.
    if pts.iter().all(|p| p.1.is_finite() && p.1 < 1e9) {
        // Plots go to temp names first, then are renamed, like every other file.
        let tmp = dir.join(".bottom_force.tmp");
        line_plot(
            &tmp,
            &format!("Bottom-plate force, H = {:.1} cm", 100.0 * r.surface_m),
            "time since release (ms)",
            "force (kN)",
            &[Series {
                name: "",
                points: pts,
            }],
        )?;
        for ext in ["png", "svg"] {
            std::fs::rename(
                tmp.with_extension(ext),
                dir.join(format!("bottom_force.{ext}")),
            )
            .map_err(io("bottom_force"))?;
        }
    } else {
        // Leave no plot of an earlier run in a reused (--force) folder.
        for ext in ["png", "svg"] {
            let _ = std::fs::remove_file(dir.join(format!("bottom_force.{ext}")));
        }
    }
    // The energy budget against time, where the run summed it.
    let chart = r.energy.as_ref().and_then(|e| {
        crate::output::energy::budget_chart(
            &format!("Energy budget, H = {:.1} cm", 100.0 * r.surface_m),
            &r.samples,
            e,
        )
    });
    match chart {
        Some(c) if e_finite(&r.samples) => {
            let tmp = dir.join(".energy_budget.tmp");
            crate::output::plot::figure(&tmp, &[c], 1, (1000, 600))?;
            for ext in ["png", "svg"] {
                std::fs::rename(
                    tmp.with_extension(ext),
                    dir.join(format!("energy_budget.{ext}")),
                )
                .map_err(io("energy_budget"))?;
            }
        }
        _ => {
            for ext in ["png", "svg"] {
                let _ = std::fs::remove_file(dir.join(format!("energy_budget.{ext}")));
            }
        }
    }
    crate::output::snapshots::write_snapshots(dir, s, r)?;
    Ok(sum)
}
