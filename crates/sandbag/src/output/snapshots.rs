//! The files of a run's contact snapshots: `snapshots/<label>_contacts.csv` (every contact),
//! `<label>.json`, the §5 pictures, `vtk/snapshot_<label>.vtp` and `vtk/run.pvd`; written and
//! read back here, in one place.

use crate::files::write_atomic;
use crate::output::chains::PlateForces;
use crate::run::drop::DropResult;
use crate::run::snapshot::Snapshot;
use crate::setup::scenario::Scenario;
use dem::Partner;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

/// A snapshot read back from a run folder (its JSON and contacts CSV), as a report uses it.
pub struct SavedSnapshot {
    pub label: String,
    pub time_s: f64,
    pub bottom_force_n: f64,
    /// File stem of its pictures in the case's `snapshots/`.
    pub stem: String,
    pub grain_forces: Vec<f64>,
    pub plate: PlateForces,
}

/// Every contact of a snapshot as CSV: kind, ids, contact point, normal, |F_n|, F_t, overlap.
pub fn contacts_csv(snap: &Snapshot) -> String {
    let mut s = String::from(
        "kind,id_a,id_b,x_m,y_m,z_m,nx,ny,nz,normal_force_N,ftx_N,fty_N,ftz_N,overlap_m\n",
    );
    for c in &snap.contacts {
        let (kind, b) = match (c.a, c.b) {
            (Some(_), Partner::Grain(j)) => ("grain-grain", j.to_string()),
            (Some(_), Partner::Wall(w)) => ("grain-wall", w.to_string()),
            (Some(_), Partner::Body) => ("grain-projectile", "projectile".into()),
            (None, Partner::Wall(w)) => ("projectile-wall", w.to_string()),
            (None, _) => ("projectile", String::new()),
        };
        let _ = writeln!(
            s,
            "{kind},{},{b},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e}",
            c.a.map_or("projectile".into(), |x| x.to_string()),
            c.point.x,
            c.point.y,
            c.point.z,
            c.normal.x,
            c.normal.y,
            c.normal.z,
            c.normal_force,
            c.tangential_force.x,
            c.tangential_force.y,
            c.tangential_force.z,
            c.overlap
        );
    }
    s
}

/// The grain-grain normal forces and the plate contacts (x, y, |F_n|) of a contacts CSV
/// written by `contacts_csv`.
/// `<label>_triangles.csv`: every mesh triangle that bears a contact, with the force it
/// receives (N), its contacts' normal forces (N) and that over its area (Pa). `wall`: its
/// mesh's index among the walls and meshes (-1: the projectile's surface).
pub fn triangles_csv(snap: &Snapshot) -> String {
    let mut out = String::from("wall,mesh,triangle,fx_N,fy_N,fz_N,normal_N,pressure_Pa\n");
    for m in &snap.meshes {
        let pressure = m.pressure();
        for (t, (f, n)) in m.force.iter().zip(&m.normal_force).enumerate() {
            if *n > 0.0 || f.iter().any(|x| *x != 0.0) {
                let _ = writeln!(
                    out,
                    "{},{},{t},{:.9e},{:.9e},{:.9e},{n:.9e},{:.9e}",
                    m.wall, m.name, f[0], f[1], f[2], pressure[t]
                );
            }
        }
    }
    out
}

pub fn read_contacts_csv(text: &str, plate: u32) -> (Vec<f64>, PlateForces) {
    let mut grain = Vec::new();
    let mut wall = Vec::new();
    let plate = plate.to_string();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 10 {
            continue;
        }
        let num = |k: usize| f[k].parse::<f64>().unwrap_or(f64::NAN);
        match f[0] {
            "grain-grain" => grain.push(num(9)),
            "grain-wall" if f[2] == plate => wall.push((num(3), num(4), num(9))),
            _ => {}
        }
    }
    (grain, wall)
}

/// Radial profiles of several snapshots' plate forces on one plot (annuli of `bin`).

/// Read the snapshots of a run folder (their `snapshots/*.json` and contacts CSVs).
pub fn read_snaps(dir: &Path) -> Vec<SavedSnapshot> {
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
        let (grain_forces, plate) = read_contacts_csv(&csv, crate::setup::container::PLATE as u32);
        out.push(SavedSnapshot {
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

/// Each snapshot's contacts (CSV), its pictures (force chains, plate pressure, force PDF)
/// under `snapshots/`, its VTK files under `vtk/`, and `vtk/run.pvd` over the snapshots and
/// any frames written during the run.
pub fn write_snapshots(dir: &Path, s: &Scenario, r: &DropResult) -> crate::Result<()> {
    let vtk_dir = dir.join("vtk");
    let snap_dir = dir.join("snapshots");
    let style = crate::output::chains::ChainStyle {
        threshold: s.output.chain_threshold,
        slab_width: s.output.slab_width,
        container_radius: s.container.radius,
    };
    let mut names: Vec<String> = Vec::new();
    for snap in &r.snapshots {
        let stem = snap.label.replace(['=', '.'], "_");
        names.push(format!("snapshots/{stem}_contacts.csv"));
        names.push(format!("snapshots/{stem}.json"));
        names.push(format!("snapshots/{stem}_fields.csv"));
        names.push(format!("vtk/snapshot_{stem}_fields.vti"));
        for fig in ["chains", "plate", "force_pdf", "stress"] {
            for ext in ["png", "svg"] {
                names.push(format!("snapshots/{stem}_{fig}.{ext}"));
            }
        }
        if !snap.meshes.is_empty() {
            names.push(format!("snapshots/{stem}_triangles.csv"));
        }
        let frame = format!("snapshot_{stem}");
        names.extend(
            (crate::output::vtk::frame_files(&frame, snap).iter()).map(|x| format!("vtk/{x}")),
        );
    }
    names.extend([
        "snapshots/series_chains.png".into(),
        "snapshots/series_chains.svg".into(),
    ]);
    // (`write_vtk_index` records the index and the container it writes.)
    if !r.snapshots.is_empty() {
        crate::output::record::record_written(dir, &names)?;
    }
    for snap in &r.snapshots {
        let stem = snap.label.replace(['=', '.'], "_");
        std::fs::create_dir_all(&snap_dir).map_err(crate::Error::io(&snap_dir))?;
        let p = snap_dir.join(format!("{stem}_contacts.csv"));
        write_atomic(&p, contacts_csv(snap).as_bytes()).map_err(crate::Error::io(&p))?;
        if !snap.meshes.is_empty() {
            let p = snap_dir.join(format!("{stem}_triangles.csv"));
            write_atomic(&p, triangles_csv(snap).as_bytes()).map_err(crate::Error::io(&p))?;
        }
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
        .map_err(crate::Error::io(&p))?;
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
        std::fs::create_dir_all(&vtk_dir).map_err(crate::Error::io(&vtk_dir))?;
        crate::output::vtk::write_frame(&vtk_dir, &format!("snapshot_{stem}"), snap)
            .map_err(crate::Error::io(&vtk_dir))?;
        // The coarse-grained fields, over the container up to a width above the highest grain.
        let spec = crate::output::fields::FieldSpec {
            width: s.output.cg_width,
            cell: 0.5 * s.output.cg_width,
            r_max: s.container.radius,
            z_max: crate::output::chains::top_of(snap) + s.output.cg_width,
        };
        let fields = crate::output::fields::coarse_grain(snap, s.material.density, spec);
        let p = snap_dir.join(format!("{stem}_fields.csv"));
        write_atomic(&p, crate::output::fields::fields_csv(&fields).as_bytes())
            .map_err(crate::Error::io(&p))?;
        let p = vtk_dir.join(format!("snapshot_{stem}_fields.vti"));
        write_atomic(&p, crate::output::fields::fields_vti(&fields).as_bytes())
            .map_err(crate::Error::io(&p))?;
        crate::output::fields::stress_figure(
            &snap_dir.join(format!("{stem}_stress")),
            &fields,
            &format!(
                "Vertical stress (coarse-grained, w = {:.2} mm), {title}",
                1e3 * s.output.cg_width
            ),
        )?;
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
    if vtk_dir.is_dir() {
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
pub fn write_vtk_index(dir: &Path, s: &Scenario, r: &DropResult) -> crate::Result<()> {
    let vtk_dir = dir.join("vtk");
    crate::output::record::record_written(
        dir,
        &["vtk/container.vtp".into(), "vtk/run.pvd".into()],
    )?;
    let p = vtk_dir.join("container.vtp");
    let picture = match crate::setup::mesh_input::container(s).map_err(crate::Error::Input)? {
        Some(m) => {
            let parts: Vec<(&dem::TriMesh, i64)> = (m.plate.iter().map(|x| (x, 0)))
                .chain(m.wall.iter().map(|x| (x, 1)))
                .collect();
            crate::output::vtk::meshes_vtp(&parts)
        }
        None => crate::output::vtk::container_vtp(s.container.radius, s.container.height, 96),
    };
    write_atomic(&p, &picture).map_err(crate::Error::io(&p))?;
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
    crate::output::vtk::write_index(&vtk_dir, &frames).map_err(crate::Error::io(&vtk_dir))
}
