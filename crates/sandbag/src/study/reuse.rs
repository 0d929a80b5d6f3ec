//! Runs that need not run again. Two cases whose drops are the same physics give the same
//! time series bit for bit (what they write besides, snapshots and VTK frames, does not change
//! a step), so a case whose run is the same physics as a finished run (of its own study, or of
//! another study folder named, as `sandbag paper` names the studies before) takes a copy of
//! that run's folder instead: the thickness study's 8 cm bed is the friction study's
//! mu_pp = 0.5 case and the packing study's mu_dep = 0.5 case, the chains study's nine cases
//! are cases of the other three, and a bare plate is the same on every realisation.

use crate::output::run_folder::{self, Summary};
use crate::setup::packing::Pour;
use crate::setup::scenario::Scenario;
use crate::study::folder::{self, CaseState};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// What a run's time series depends on: the scenario without the keys that only add outputs
/// (snapshots, VTK frames, their figures' settings, the thread count), with the bed's parent
/// as the bed sees it (a parent no thicker than the bed is no parent), a packing target
/// replaced by the pour it resolved to (`pour`: the deposition friction and the pour's rolling
/// resistance), and without the seed where there is no bed to draw; a friction raised after
/// deposition and one set at release are the same physics.
pub fn physics_key(s: &Scenario, pour: Pour) -> String {
    let mut p = s.clone();
    p.bed.deposition_friction = pour.friction;
    p.bed.packing_fraction = None;
    // 0 is no rolling resistance in the pour, as unset is.
    p.bed.deposition_rolling_friction = (pour.rolling > 0.0).then_some(pour.rolling);
    p.bed.packing_tolerance = crate::setup::scenario::BedKeys::default().packing_tolerance;
    p.bed.packing_measure = Default::default();
    p.output.snapshots.clear();
    p.output.vtk_interval = 0.0;
    p.output.chain_threshold = 0.0;
    p.output.slab_width = 0.0;
    p.run.threads = 0;
    p.bed.parent_thickness = s.bed_spec().parent_thickness;
    // A friction raised after deposition moves no grain (`setup::bed::change_friction`): the
    // bed hit is the deposited one, as when the friction is changed at release.
    // Not where the pour's own rolling resistance is removed: that moves grains, after
    // which the bed is settled again.
    if s.material.friction >= pour.friction && pour.rolling == 0.0 {
        p.bed.friction_change = Default::default();
    }
    if s.bed.thickness <= 0.0 && s.bed.from.is_empty() {
        p.run.seed = 0;
        p.bed = Default::default();
        p.bed.thickness = 0.0;
    }
    // A bed read from a file draws nothing either: the seed only makes a deposited bed's
    // cloud (`setup::bed::generate`), so its realisations are one run's copies.
    if !s.bed.from.is_empty() {
        p.run.seed = 0;
    }
    // The program and the bed preparation's revision too: a run of an older sandbag, or on
    // a bed prepared another way, is not the same physics whatever its scenario says.
    let mut key = format!(
        "# sandbag {} bed revision {}\n{}",
        env!("CARGO_PKG_VERSION"),
        crate::setup::cache::BED_REVISION,
        p.to_toml()
    );
    // The bed file's content, not only its name (`folder::case_state` holds back a finished
    // run whose file changed since).
    if !s.bed.from.is_empty() {
        let h = crate::setup::lammps::content_hash(std::path::Path::new(&s.bed.from));
        key += &format!(
            "\n# bed.from fnv1a {}\n",
            h.unwrap_or_else(|e| e.to_string())
        );
    }
    if let Some(h) = crate::setup::mesh_input::container_hash(s) {
        key += &format!("\n# container.mesh fnv1a {h}\n");
    }
    if let Some(h) = crate::setup::mesh_input::projectile_hash(s) {
        key += &format!("\n# projectile.mesh fnv1a {h}\n");
    }
    for (m, h) in s
        .meshes
        .iter()
        .zip(crate::setup::mesh_input::named_hashes(s))
    {
        key += &format!("\n# meshes {:?} fnv1a {h}\n", m.name);
    }
    key
}

/// Whether a run of `have` wrote everything a run of `want` writes.
pub fn covers(have: &Scenario, want: &Scenario) -> bool {
    let (h, w) = (&have.output, &want.output);
    let snaps = w.snapshots.iter().all(|x| h.snapshots.contains(x));
    let vtk = w.vtk_interval == 0.0 || w.vtk_interval == h.vtk_interval;
    let figures = w.snapshots.is_empty()
        || (w.chain_threshold == h.chain_threshold && w.slab_width == h.slab_width);
    snaps && vtk && figures
}

/// A finished run that may be copied.
#[derive(Debug, Clone)]
pub struct Finished {
    pub key: String,
    pub scenario: Scenario,
    pub dir: PathBuf,
}

/// The finished runs of the study folders `folders` (a folder that holds no readable study is
/// skipped), and of `own`'s cases in `out`.
pub fn finished_runs(
    folders: &[PathBuf],
    out: &Path,
    own: &[crate::study::spec::Case],
) -> Vec<Finished> {
    let mut v = Vec::new();
    let mut add = |dir: &Path, cases: &[crate::study::spec::Case]| {
        for c in cases {
            let d = folder::case_dir(dir, c);
            if let CaseState::Done(s) = folder::case_state(&d, &c.scenario)
                && !s.diverged()
            {
                v.push(Finished {
                    key: physics_key(
                        &c.scenario,
                        Pour {
                            friction: s.deposition_friction,
                            rolling: s.deposition_rolling,
                        },
                    ),
                    scenario: c.scenario.clone(),
                    dir: d,
                });
            }
        }
    };
    for f in folders {
        if let Ok((_, cases)) = folder::load_stored(f) {
            add(f, &cases);
        }
    }
    add(out, own);
    v
}

/// A finished run of `pool` that `s`, its bed poured as `pour`, may copy.
pub fn find<'a>(pool: &'a [Finished], s: &Scenario, pour: Pour) -> Option<&'a Finished> {
    let key = physics_key(s, pour);
    pool.iter().find(|f| f.key == key && covers(&f.scenario, s))
}

/// The file beside a copied run's outputs that says where they come from.
pub const COPIED_FROM: &str = "copied_from.txt";

/// Copy the run folder of `from` to `to` as the run of `s`: its outputs (the snapshots and
/// VTK frames only where `s` asks for them), `s`'s own scenario.toml, and a note of the
/// source. Returns its summary.
pub fn copy_run(from: &Finished, to: &Path, s: &Scenario) -> Result<Summary> {
    std::fs::create_dir_all(to).map_err(Error::io(to))?;
    let wants_snaps = !s.output.snapshots.is_empty();
    let wants_vtk = wants_snaps || s.output.vtk_interval > 0.0;
    for e in std::fs::read_dir(&from.dir).map_err(Error::io(&from.dir))? {
        let e = e.map_err(Error::io(&from.dir))?;
        let name = e.file_name();
        let name = name.to_string_lossy();
        let src = e.path();
        let dst = to.join(&*name);
        if src.is_dir() {
            let wanted = (name == "snapshots" && wants_snaps) || (name == "vtk" && wants_vtk);
            if wanted {
                copy_tree(&src, &dst)?;
            }
        } else if name != crate::pipeline::CHECKPOINT && name != COPIED_FROM {
            std::fs::copy(&src, &dst).map_err(Error::io(&dst))?;
        }
    }
    let p = to.join("scenario.toml");
    crate::files::write_atomic(&p, run_folder::scenario_text(s).as_bytes())
        .map_err(Error::io(&p))?;
    let note = format!(
        "The drop of this run is the same physics as that of {} (the same scenario but for its outputs), whose outputs these are: a rerun would give the same bits.\n",
        from.dir.display()
    );
    let p = to.join(COPIED_FROM);
    crate::files::write_atomic(&p, note.as_bytes()).map_err(Error::io(&p))?;
    run_folder::read_summary(to).ok_or_else(|| {
        Error::Study(format!(
            "{}: copied, but its summary.json cannot be read",
            to.display()
        ))
    })
}

fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).map_err(Error::io(to))?;
    for e in std::fs::read_dir(from).map_err(Error::io(from))? {
        let e = e.map_err(Error::io(from))?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(Error::io(&dst))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_and_parents_are_not_physics() {
        let a = Scenario::paper()
            .with_sets(&["bed.thickness=0.08".into()])
            .unwrap();
        let b = a
            .with_sets(&[
                "bed.parent_thickness=0.08".into(),
                "output.snapshots=[\"peak\", \"P_b\"]".into(),
            ])
            .unwrap();
        let k = |s: &Scenario| physics_key(s, Pour::of(&s.bed_spec()));
        let friction = |mu: f64| Pour {
            friction: mu,
            rolling: 0.0,
        };
        assert_eq!(k(&a), k(&b));
        assert!(covers(&b, &a) && !covers(&a, &b));
        let c = a.with_sets(&["material.friction=0.4".into()]).unwrap();
        assert_ne!(k(&a), k(&c));
        let d = a.with_sets(&["run.seed=2".into()]).unwrap();
        assert_ne!(k(&a), k(&d));
        // A bare plate and a bed from a file draw nothing: the seed is not their physics.
        for base in ["bed.thickness=0", "bed.from=\"/nonexistent/bed.data\""] {
            let one = a.with_sets(&[base.into()]).unwrap();
            let other = one.with_sets(&["run.seed=2".into()]).unwrap();
            assert_eq!(k(&one), k(&other), "{base}");
        }
        // A packing target that resolved to the friction the other bed was deposited with.
        let t = a
            .with_sets(&[
                "bed.packing_fraction=0.57".into(),
                "bed.packing_measure=\"global\"".into(),
            ])
            .unwrap();
        assert_eq!(physics_key(&t, friction(0.5)), k(&a));
        assert_ne!(physics_key(&t, friction(0.45)), k(&a));
        // Rolling resistance in the pour: 0 is none, as unset; any other value is physics.
        let roll = |v: &str| {
            k(
                &a.with_sets(&[format!("bed.deposition_rolling_friction={v}")])
                    .unwrap(),
            )
        };
        assert_eq!(roll("0"), k(&a));
        assert_ne!(roll("0.3"), k(&a));
        // A packing target the search met with rolling resistance in the pour is that pour,
        // not the bare friction it was poured at.
        let at1 = a
            .with_sets(&["bed.deposition_friction=1.0".into()])
            .unwrap();
        let rolled = Pour {
            friction: 1.0,
            rolling: 0.3,
        };
        assert_ne!(physics_key(&t, rolled), k(&at1));
        let poured = a
            .with_sets(&[
                "bed.deposition_friction=1.0".into(),
                "bed.deposition_rolling_friction=0.3".into(),
            ])
            .unwrap();
        assert_eq!(physics_key(&t, rolled), k(&poured));
        // No bed: the seed draws nothing.
        let bare = |seed: &str| {
            k(&Scenario::paper()
                .with_sets(&["bed.thickness=0".into(), format!("run.seed={seed}")])
                .unwrap())
        };
        assert_eq!(bare("1"), bare("7"));
    }
}
