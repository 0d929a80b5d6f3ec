//! The run folder: `scenario.toml`, `timeseries.csv`, `summary.json`, `bottom_force.png/.svg`.
//! Every file is written atomically.

use crate::setup::bed::BedStats;
use crate::run::drop::DropResult;
use crate::output::write_atomic;
use crate::output::plot::{Series, line_plot};
use crate::setup::scenario::Scenario;
use serde_json::json;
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

pub fn timeseries_csv(r: &DropResult) -> String {
    let mut out = String::from(
        "time_s,bottom_force_N,projectile_force_N,projectile_z_m,projectile_vz_m_s,kinetic_energy_J\n",
    );
    for s in &r.samples {
        let _ = writeln!(
            out,
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            s.time_s,
            s.bottom_force_n,
            s.projectile_force_n,
            s.projectile_z_m,
            s.projectile_vz_m_s,
            s.kinetic_energy_j
        );
    }
    out
}

/// What `summary.json` holds.
pub fn summary(
    s: &Scenario,
    bed: &BedStats,
    bed_wall_s: f64,
    cache_hit: bool,
    r: &DropResult,
) -> serde_json::Value {
    let peak = r
        .samples
        .iter()
        .max_by(|a, b| a.bottom_force_n.total_cmp(&b.bottom_force_n));
    let particle_steps = r.particle_steps as f64;
    json!({
        "version": env!("CARGO_PKG_VERSION"),
        "seed": s.run.seed,
        "particles": r.particles,
        "bed_thickness_target_m": s.bed.thickness,
        "bed_thickness_m": r.surface_m,
        "packing_fraction": bed.packing_fraction,
        "packing_fraction_global": bed.packing_fraction_global,
        "coordination": bed.coordination,
        "dt_s": r.dt_s,
        "damping_A_s": r.damping_a_s,
        "contact_time_s": r.contact_time_s,
        "impact_speed_m_s": r.impact_speed_m_s,
        "peak_bottom_force_N": peak.map_or(0.0, |p| p.bottom_force_n),
        "peak_time_s": peak.map_or(f64::NAN, |p| p.time_s),
        "peaks": r.peaks,
        "crater_depth_m": r.crater_depth_m,
        "reached_plate": r.reached_plate,
        "end_reason": r.end_reason,
        "steps": r.steps,
        "particle_steps_per_second": if r.wall_time_s > 0.0 { particle_steps / r.wall_time_s } else { 0.0 },
        "wall_time_s": r.wall_time_s,
        "bed_wall_time_s": bed_wall_s,
        "bed_cache_hit": cache_hit,
        "stages_s": r.stages.iter().cloned().collect::<std::collections::BTreeMap<_, _>>(),
    })
}

pub fn write(
    dir: &Path,
    s: &Scenario,
    bed: &BedStats,
    bed_wall_s: f64,
    cache_hit: bool,
    r: &DropResult,
) -> Result<serde_json::Value, String> {
    let io = |p: &'static str| move |e: std::io::Error| format!("{}: {e}", dir.join(p).display());
    write_atomic(&dir.join("scenario.toml"), scenario_text(s).as_bytes())
        .map_err(io("scenario.toml"))?;
    write_atomic(&dir.join("timeseries.csv"), timeseries_csv(r).as_bytes())
        .map_err(io("timeseries.csv"))?;
    let sum = summary(s, bed, bed_wall_s, cache_hit, r);
    let text = serde_json::to_string_pretty(&sum).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), text.as_bytes()).map_err(io("summary.json"))?;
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
    write_snapshots(dir, s, r)?;
    Ok(sum)
}

/// Each snapshot's contacts (CSV), its pictures (force chains, plate pressure, force PDF)
/// under `snapshots/`, its VTK files under `vtk/`, and `vtk/run.pvd` over the snapshots and
/// any frames written during the run.
pub fn write_snapshots(dir: &Path, s: &Scenario, r: &DropResult) -> Result<(), String> {
    let vtk_dir = dir.join("vtk");
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| format!("{}: {e}", p.display())
    };
    let snap_dir = dir.join("snapshots");
    let style = crate::output::chains::ChainStyle {
        threshold: s.output.chain_threshold,
        slab_width: s.output.slab_width,
        container_radius: s.container.radius,
    };
    for snap in &r.snapshots {
        let stem = snap.label.replace(['=', '.'], "_");
        std::fs::create_dir_all(&snap_dir).map_err(io(&snap_dir))?;
        let p = snap_dir.join(format!("{stem}_contacts.csv"));
        write_atomic(&p, snap.contacts_csv().as_bytes()).map_err(io(&p))?;
        let meta = json!({
            "label": snap.label,
            "time_s": snap.time_s,
            "bottom_force_N": snap.bottom_force_n,
            "contacts": snap.contacts.len(),
            "grains": snap.grains.id.len(),
            "projectile": snap.body,
            "mean_normal_force_N": snap.contacts.iter().map(|c| c.normal_force).sum::<f64>() / snap.contacts.len().max(1) as f64,
        });
        let p = snap_dir.join(format!("{stem}.json"));
        write_atomic(
            &p,
            serde_json::to_string_pretty(&meta)
                .expect("json")
                .as_bytes(),
        )
        .map_err(io(&p))?;
        let title = format!(
            "H = {:.1} cm, {} ({:.2} ms)",
            100.0 * r.surface_m,
            snap.label,
            1e3 * snap.time_s
        );
        crate::output::chains::chains_figure(
            &snap_dir.join(format!("{stem}_chains")),
            snap,
            &style,
            &format!("Force chains, {title}"),
        )?;
        crate::output::chains::plate_figure(
            &snap_dir.join(format!("{stem}_plate")),
            snap,
            s.container.radius,
            &title,
        )?;
        crate::output::chains::pdf_figure(
            &snap_dir.join(format!("{stem}_force_pdf")),
            &[(snap.label.clone(), snap.grain_forces())],
            &format!("Contact-force PDF, {title}"),
        )?;
        std::fs::create_dir_all(&vtk_dir).map_err(io(&vtk_dir))?;
        crate::output::vtk::write_frame(&vtk_dir, &format!("snapshot_{stem}"), snap)
            .map_err(io(&vtk_dir))?;
    }
    // A time series of snapshots (Fig. 13) also as one picture of panels.
    let mut series: Vec<&crate::run::snapshot::Snapshot> = r
        .snapshots
        .iter()
        .filter(|x| x.label.starts_with("t="))
        .collect();
    series.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    if series.len() >= 2 {
        crate::output::chains::series_figure(&snap_dir.join("series_chains"), &series, &style)?;
    }
    if vtk_dir.exists() {
        write_vtk_index(dir, s, r)?;
    }
    Ok(())
}

/// Name of the VTK frame at time `t` (s since release): the time in ns, so that the index can
/// be rebuilt from the names alone.
pub fn frame_stem(t: f64) -> String {
    format!("frame_{:012}ns", (t * 1e9).round() as u64)
}

/// `vtk/container.vtp` and `vtk/run.pvd` over the frames and snapshots in `vtk/`.
pub fn write_vtk_index(dir: &Path, s: &Scenario, r: &DropResult) -> Result<(), String> {
    let vtk_dir = dir.join("vtk");
    let p = vtk_dir.join("container.vtp");
    write_atomic(
        &p,
        &crate::output::vtk::container_vtp(s.container.radius, s.container.height, 96),
    )
    .map_err(|e| format!("{}: {e}", p.display()))?;
    let mut frames: Vec<(f64, String)> = Vec::new();
    if let Ok(rd) = std::fs::read_dir(&vtk_dir) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(ns) = name
                .strip_prefix("frame_")
                .and_then(|x| x.strip_suffix("ns.vtp"))
                .and_then(|x| x.parse::<u64>().ok())
            {
                frames.push((ns as f64 * 1e-9, name.trim_end_matches(".vtp").to_string()));
            }
        }
    }
    for snap in &r.snapshots {
        frames.push((
            snap.time_s,
            format!("snapshot_{}", snap.label.replace(['=', '.'], "_")),
        ));
    }
    crate::output::vtk::write_index(&vtk_dir, &frames).map_err(|e| format!("{}: {e}", vtk_dir.display()))
}
