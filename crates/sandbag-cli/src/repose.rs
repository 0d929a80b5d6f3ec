//! `sandbag repose`: the grains' angle of repose from poured heaps (`sandbag::run::heap`).

use crate::ScenarioArgs;
use crate::run::{resolve, signal_flag};
use anyhow::{Result, bail};
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use sandbag::setup::scenario::MAX_HEAPS;

/// The most grains per heap `sandbag repose` takes.
const GRAINS: (usize, usize) = (800, 20_000);

pub fn main(
    a: &ScenarioArgs,
    out: Option<PathBuf>,
    realisations: usize,
    grains: usize,
    quiet: bool,
) -> Result<()> {
    if realisations == 0 || realisations > MAX_HEAPS {
        bail!(sandbag::Error::Input(format!(
            "--realisations = {realisations}: must be 1 to {MAX_HEAPS}"
        )));
    }
    if !(GRAINS.0..=GRAINS.1).contains(&grains) {
        bail!(sandbag::Error::Input(format!(
            "--grains = {grains}: must be {} to {} (a smaller heap is too flat for its flank to give the angle: 300 grains measure 13 deg, 2000 grains 23.5; the base holds about 4000)",
            GRAINS.0, GRAINS.1
        )));
    }
    let (s, label) = resolve(a)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("repose").join(&label));
    // Before minutes of pouring, not after.
    if let Err(why) = sandbag::files::check_output(&dir, true) {
        bail!(sandbag::Error::option("out", dir.display(), why));
    }
    let stop = signal_flag();
    let jobs = rayon::current_num_threads().min(realisations);
    if !quiet {
        errln!(
            "pouring {realisations} heaps of {grains} grains ({jobs} at a time): {}",
            sandbag::run::heap::material_text(&s)
        );
    }
    let t0 = std::time::Instant::now();
    let r = sandbag::run::heap::repose(
        &s,
        realisations,
        grains,
        jobs,
        &|| stop.load(Ordering::SeqCst),
        &|h| {
            if !quiet {
                errln!(
                    "heap seed {}: {:.2} deg, apex {:.2} cm, toe {:.2} cm{}{} ({:.0} s)",
                    h.seed,
                    h.shape.angle_deg,
                    1e2 * h.shape.apex_m,
                    1e2 * h.shape.toe_m,
                    if h.at_rest {
                        String::new()
                    } else {
                        format!(
                            ", still creeping ({:.1e} J per grain, above bed.rest_energy)",
                            h.final_energy_j
                        )
                    },
                    if h.touched_wall {
                        ", warning: the heap reached its base's rim (pour fewer grains)"
                    } else {
                        ""
                    },
                    h.wall_s
                );
            }
        },
    )
    .map_err(sandbag::Error::from)?;
    let stem = sandbag::output::repose::write(&dir, &r)?;
    outln!(
        "angle of repose {}; mu = tan(theta_r) = {}",
        r.angle_text(),
        r.mu_text()
    );
    outln!(
        "{} heaps in {:.1} s: {}, {} and {}.png/.svg",
        r.heaps.len(),
        t0.elapsed().as_secs_f64(),
        dir.join("repose.json").display(),
        dir.join("heaps.csv").display(),
        stem.display()
    );
    Ok(())
}
