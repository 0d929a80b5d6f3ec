//! The folder of an angle-of-repose measurement (`sandbag repose`, and `repose/` inside an
//! impact-laws study): `repose.json` (every heap and the angle with its interval),
//! `heaps.csv` (a row per heap), `profiles.csv` (each heap's median profile) and
//! `heap_profile.png/.svg` (the profiles with their fitted flanks).

use crate::output::plot::{Chart, Curve, Kind};
use crate::run::heap::Repose;
use std::path::{Path, PathBuf};

/// Write the folder; returns the figure's stem.
pub fn write(dir: &Path, r: &Repose) -> crate::Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(crate::Error::io(dir))?;
    let put = |name: &str, text: String| -> crate::Result<()> {
        let p = dir.join(name);
        crate::files::write_atomic(&p, text.as_bytes()).map_err(crate::Error::io(&p))
    };
    put(
        "repose.json",
        serde_json::to_string_pretty(r).expect("serialises"),
    )?;
    let mut csv = String::from(
        "heap,seed,grains,base_grains,angle_deg,sector_angle_sd_deg,apex_m,toe_m,fit_from_m,fit_to_m,touched_wall,at_rest,final_energy_j,simulated_s\n",
    );
    for (k, h) in r.heaps.iter().enumerate() {
        let sd = crate::stats::Stat::of(&h.shape.sector_angles_deg)
            .and_then(|s| s.sd)
            .unwrap_or(f64::NAN);
        csv += &format!(
            "{k},{},{},{},{},{sd},{},{},{},{},{},{},{},{}\n",
            h.seed,
            h.grains,
            h.base_grains,
            h.shape.angle_deg,
            h.shape.apex_m,
            h.shape.toe_m,
            h.shape.fit_from_m,
            h.shape.fit_to_m,
            h.touched_wall,
            h.at_rest,
            h.final_energy_j,
            h.simulated_s
        );
    }
    put("heaps.csv", csv)?;
    let mut prof = String::from("heap,radius_m,height_m\n");
    for (k, h) in r.heaps.iter().enumerate() {
        for (x, y) in &h.shape.profile {
            prof += &format!("{k},{x},{y}\n");
        }
    }
    put("profiles.csv", prof)?;
    let stem = dir.join("heap_profile");
    crate::output::plot::figure(&stem, &[profile_chart(r)], 1, (1000, 600))?;
    Ok(stem)
}

/// The heaps' profiles with their fitted flanks.
pub fn profile_chart(r: &Repose) -> Chart {
    let mut curves = Vec::new();
    for (k, h) in r.heaps.iter().enumerate() {
        curves.push(
            Curve::line(
                &format!("heap {k}: {:.1} deg", h.shape.angle_deg),
                h.shape
                    .profile
                    .iter()
                    .map(|p| (1e2 * p.0, 1e2 * p.1))
                    .collect(),
            )
            .with(Kind::Points, k),
        );
        curves.push(
            Curve::line(
                "",
                [h.shape.fit_from_m, h.shape.fit_to_m]
                    .iter()
                    .map(|&x| (1e2 * x, 1e2 * (h.shape.intercept_m + h.shape.slope * x)))
                    .collect(),
            )
            .with(Kind::Dashed, k),
        );
    }
    Chart {
        title: format!("Poured heaps: angle of repose {}", r.angle_text()),
        x_label: "radius from the axis (cm)".into(),
        y_label: "height above the base (cm)".into(),
        curves,
        vlines: vec![],
        vspans: vec![],
    }
}

/// Read `repose.json` back.
pub fn read(dir: &Path) -> crate::Result<Repose> {
    let p = dir.join("repose.json");
    let text = std::fs::read_to_string(&p).map_err(crate::Error::io(&p))?;
    serde_json::from_str(&text).map_err(|e| crate::Error::Input(format!("{}: {e}", p.display())))
}
