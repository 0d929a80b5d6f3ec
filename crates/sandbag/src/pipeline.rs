//! One run, from a scenario to its run folder: the bed (`bed.from`, the cache, or prepared),
//! the drop with its checkpoints and VTK frames, the run folder. The command line, the studies
//! and the Python package all run through `run` and `resume`; they differ only in what they
//! show of it (`Hooks`).

use crate::output::run_folder;
use crate::run::checkpoint::{self, Checkpoint};
use crate::run::drop::{self, DropResult, Sample};
use crate::setup::bed::{self, Bed, BedSpec, Stage};
use crate::setup::cache;
use crate::setup::scenario::{Scenario, When};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The checkpoint's name in a run folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// What a caller sees of a run as it goes, and how it stops one.
pub struct Hooks<'a> {
    /// One line for the user: a cache event, the bed, a resume.
    pub say: Box<dyn Fn(&str) + Sync + 'a>,
    /// The bed's preparation: its stage, the stage's simulated time (s), the mean kinetic
    /// energy per grain (J).
    pub bed: Box<dyn Fn(Stage, f64, f64) + Sync + 'a>,
    /// After each sample of the drop, with the share of `run.duration` done (an upper bound
    /// of the run's progress, since a run may end earlier).
    pub sample: Box<dyn Fn(&Sample, f64) + Sync + 'a>,
    /// Raised (Ctrl-C, SIGTERM) to stop: the run writes a checkpoint and its outputs so far,
    /// then returns `Error::Interrupted`.
    pub stop: &'a AtomicBool,
}

impl<'a> Hooks<'a> {
    /// Lines to stderr, no progress, stopped by `stop`.
    pub fn plain(stop: &'a AtomicBool) -> Self {
        Hooks {
            // Not `eprintln!`: a closed stderr must not stop a run.
            say: Box::new(|l| {
                use std::io::Write;
                let _ = writeln!(std::io::stderr(), "{l}");
            }),
            bed: Box::new(|_, _, _| {}),
            sample: Box::new(|_, _| {}),
            stop,
        }
    }
}

/// A finished (or diverged) run: what `summary.json` holds, and the result itself.
pub struct RunReport {
    pub summary: run_folder::Summary,
    pub result: DropResult,
}

/// The worker threads of a run of `s`: those asked for by the caller (`--threads`, Python's
/// `threads`), else the scenario's `run.threads` where set, else None (every core). One rule
/// for the command line and Python.
pub fn pool_threads(asked: Option<usize>, s: &Scenario) -> Option<usize> {
    asked.or((s.run.threads > 0).then_some(s.run.threads))
}

/// A warning for each snapshot asked for that the run did not take (a time after it ended,
/// P_a in a run whose projectile never reached the plate): asked for and silently missing
/// would read as written.
fn say_missed_snapshots(s: &Scenario, r: &DropResult, hooks: &Hooks) {
    let end = r.samples.last().map_or(0.0, |x| x.time_s);
    for w in s
        .output
        .snapshots
        .iter()
        .filter_map(|t| When::parse(t).ok())
    {
        let label = w.label();
        if r.snapshots.iter().any(|x| x.label == label) {
            continue;
        }
        let why = match w {
            When::At(t) => format!(
                "t = {t} s is after the run ended (at {end:.4} s: {})",
                r.end_reason
            ),
            When::PA => "the projectile never came within d_max of the plate".into(),
            _ => "no sample of the run had that force".into(),
        };
        (hooks.say)(&format!(
            "warning: output.snapshots {label} was not written: {why}"
        ));
    }
}

/// The first free `runs/<label>-NNN`.
pub fn fresh_run_dir(label: &str) -> PathBuf {
    (1..)
        .map(|k| PathBuf::from("runs").join(format!("{label}-{k:03}")))
        .find(|p| !p.exists())
        .expect("some index is free")
}

/// The files a run writes at the top of its folder: cleared by `--force`, with the files its
/// record lists under `snapshots/` and `vtk/` (`crate::output::record::WRITTEN`), so that an old run's
/// snapshots and frames do not sit beside the new results.
const RUN_OUTPUTS: [&str; 10] = [
    "scenario.toml",
    "timeseries.csv",
    "surface.csv",
    "summary.json",
    "bottom_force.png",
    "bottom_force.svg",
    "energy_budget.png",
    "energy_budget.svg",
    CHECKPOINT,
    "copied_from.txt",
];

/// The folders under which a run writes its snapshots and frames.
const RUN_TREES: [&str; 2] = ["snapshots", "vtk"];

/// The lock a command holds on a run folder while it writes there (`DIR/.sandbag.lock`,
/// `files::PidLock`): a second command on the same folder is refused instead of mixing its
/// files with the first's. One left by a killed process is taken over.
pub type FolderLock = crate::files::PidLock;

/// The lock's name in a folder.
pub const LOCK: &str = ".sandbag.lock";

/// Take `dir`'s lock (the folder must exist). Creating it is also the check that the folder
/// can be written, before any work.
pub fn lock_folder(dir: &Path) -> Result<FolderLock> {
    match crate::files::take_lock(&dir.join(LOCK), false, &|_| {}) {
        Ok(Ok(lock)) => Ok(lock),
        Ok(Err(h)) => Err(Error::Input(format!(
            "{}: another sandbag (pid {}) is writing into this folder; wait for it, or use another folder",
            dir.display(),
            h.pid
        ))),
        Err(e) => Err(Error::Input(format!(
            "{}: cannot write into this folder: {e}",
            dir.display()
        ))),
    }
}

/// Whether `dir` holds (or held) a run of sandbag's: its scenario, summary, checkpoint or
/// record, as regular files (a link of that name proves nothing).
fn holds_a_run(dir: &Path) -> bool {
    [
        "scenario.toml",
        "summary.json",
        CHECKPOINT,
        crate::output::record::WRITTEN,
    ]
    .iter()
    .any(|n| std::fs::symlink_metadata(dir.join(n)).is_ok_and(|m| m.is_file()))
}

/// Whether the entries of `dir` other than the lock and a killed writer's temporaries are
/// none.
fn is_empty_folder(dir: &Path) -> Result<bool> {
    Ok(!std::fs::read_dir(dir)
        .map_err(Error::io(dir))?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name() != LOCK))
}

/// What the entry at `p` is, where it is neither a regular file, a link nor a folder (a pipe,
/// a socket, a device): such an entry at an output's name is refused, never removed.
fn special_kind(p: &Path) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = std::fs::symlink_metadata(p).ok()?.file_type();
    if t.is_fifo() {
        Some("a pipe (FIFO)")
    } else if t.is_socket() {
        Some("a socket")
    } else if t.is_block_device() || t.is_char_device() {
        Some("a device")
    } else {
        None
    }
}

/// Whether `rel` (a path under `dir`) is reached from `dir` through real folders only: no
/// component on the way is a link, so that removing `dir/rel` cannot touch anything outside.
fn reached_without_links(dir: &Path, rel: &Path) -> bool {
    let mut at = dir.to_path_buf();
    let parts: Vec<_> = rel.components().collect();
    for c in &parts[..parts.len().saturating_sub(1)] {
        at.push(c);
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.is_dir() => {}
            _ => return false,
        }
    }
    true
}

/// Make `dir` the run's folder and lock it: created if missing; a non-empty one only with
/// `force`, which clears what an earlier run wrote there: the run's files, and under
/// `snapshots/` and `vtk/` the files its record lists (a folder emptied so is removed; a file
/// the user put there stays, and is named). `force` never reaches outside the folder: a link
/// is removed itself, never what it points to (a `snapshots/` that is a link is unlinked, and
/// a recorded file behind a link is left), a pipe, socket or device at an output's name is
/// refused, and so is a non-empty folder that never held a run (`/`, a home folder). A folder
/// that holds a run's `snapshots/` or `vtk/` but no record (a run of an older sandbag) is
/// refused: what is whose cannot be told. Returns the lock and what was removed, and what was
/// kept, in words.
pub fn prepare_run_folder(dir: &Path, force: bool) -> Result<(FolderLock, Vec<String>)> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::option(
            "out",
            dir.display(),
            "exists and is not a folder",
        ));
    }
    // Before the lock, which is itself a file written there: a folder of someone else's is
    // not touched at all.
    if force && dir.is_dir() && !is_empty_folder(dir)? && !holds_a_run(dir) {
        return Err(Error::option(
            "out",
            dir.display(),
            "with --force: this folder is not empty and never held a run of sandbag's (no scenario.toml, summary.json, checkpoint or .sandbag-files); --force clears only a run's folder: name a new or empty folder",
        ));
    }
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    // The lock first: a folder another sandbag holds is refused naming it (not "not empty":
    // two runs started into one new folder at once would else be told the wrong reason); a
    // refusal below drops it again.
    let lock = lock_folder(dir)?;
    if !is_empty_folder(dir)? && !force {
        return Err(Error::option(
            "out",
            dir.display(),
            "folder is not empty (pass --force to write into it)",
        ));
    }
    crate::files::sweep_temporaries(dir, 0.0);
    let mut removed = Vec::new();
    if force {
        // Nothing is removed before every name is known to be removable.
        for name in RUN_OUTPUTS
            .iter()
            .chain(RUN_TREES.iter())
            .chain([&crate::output::record::WRITTEN])
        {
            if let Some(kind) = special_kind(&dir.join(name)) {
                return Err(Error::option(
                    "out",
                    dir.display(),
                    format!(
                        "with --force: its {name} is {kind}, not a file sandbag wrote; it is left alone: move it, or use another folder"
                    ),
                ));
            }
        }
        let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_symlink());
        for t in RUN_TREES {
            let p = dir.join(t);
            if is_link(&p) {
                std::fs::remove_file(&p).map_err(Error::io(&p))?;
                removed.push(format!("the link {t} (not what it points to)"));
            }
        }
        let trees: Vec<&str> = RUN_TREES
            .into_iter()
            .filter(|t| dir.join(t).is_dir())
            .collect();
        let record = crate::output::record::recorded(dir);
        if holds_a_run(dir) && record.is_none() && !trees.is_empty() {
            return Err(Error::option(
                "out",
                dir.display(),
                format!(
                    "with --force: its {} hold a run's files but no record of which ({}): sandbag cannot tell its files from yours; move or remove {} yourself, or use another folder",
                    trees
                        .iter()
                        .map(|t| format!("{t}/"))
                        .collect::<Vec<_>>()
                        .join(" and "),
                    crate::output::record::WRITTEN,
                    if trees.len() > 1 { "them" } else { "it" }
                ),
            ));
        }
        for name in RUN_OUTPUTS {
            let p = dir.join(name);
            // symlink_metadata: a link is removed, not followed; a folder of that name is
            // not sandbag's.
            match std::fs::symlink_metadata(&p) {
                Ok(m) if m.is_dir() => continue,
                Ok(_) => std::fs::remove_file(&p).map_err(Error::io(&p))?,
                Err(_) => continue,
            }
            removed.push(name.to_string());
        }
        let mut files = 0;
        let mut behind_links = 0;
        let has_record = record.is_some();
        for rel in record.unwrap_or_default() {
            let p = dir.join(&rel);
            if !reached_without_links(dir, &rel) {
                behind_links += 1;
                continue;
            }
            // A file, or a link (removed, not followed); a folder of a listed name is left.
            if std::fs::symlink_metadata(&p)
                .is_ok_and(|m| !m.is_dir() && special_kind(&p).is_none())
            {
                std::fs::remove_file(&p).map_err(Error::io(&p))?;
                files += 1;
            }
        }
        let _ = std::fs::remove_file(dir.join(crate::output::record::WRITTEN));
        if files > 0 {
            removed.push(format!("{files} files under {}", trees.join("/, ") + "/"));
        }
        if behind_links > 0 {
            removed.push(format!(
                "(kept {behind_links} recorded files reached through a link: what a link points to is not the run's folder)"
            ));
        }
        for t in trees.into_iter().filter(|_| has_record) {
            let p = dir.join(t);
            if std::fs::remove_dir(&p).is_err() {
                let left = std::fs::read_dir(&p).map_or(0, |r| r.count());
                removed.push(format!(
                    "(kept {t}/: {left} {} not sandbag's)",
                    if left == 1 {
                        "entry there is"
                    } else {
                        "entries there are"
                    }
                ));
            }
        }
    }
    Ok((lock, removed))
}

/// Run scenario `s` into the run folder `dir`: continue from `dir`'s checkpoint if it holds
/// one for this scenario, else obtain the bed (`cache`: the bed cache's folder, None to
/// prepare it afresh) and start the drop. A run that diverges writes its outputs and a
/// checkpoint and returns `Ok` with `result.diverged` set.
pub fn run(s: &Scenario, dir: &Path, cache: Option<&Path>, hooks: &Hooks) -> Result<RunReport> {
    // On a thread of the pool: every parallel loop of a step then starts where it is called,
    // instead of handing itself to the pool and waiting (a sleep and a wake-up per loop, a
    // few per step and ten per rebuild, measured 4.5 % of a one-thread drop).
    // The stop flag also ends a damping calibration inside (`dem::cancel`).
    let r = rayon::scope(|_| dem::cancel::scope(hooks.stop, || run_here(s, dir, cache, hooks)))?;
    // This machine's speed, for the cost estimates of `show` and `study --show`.
    if let (Some(c), None) = (cache, &r.result.diverged) {
        crate::setup::speed::record(
            c,
            r.summary.particles,
            r.summary.particle_steps_per_second,
            rayon::current_num_threads(),
        );
    }
    Ok(r)
}

fn run_here(s: &Scenario, dir: &Path, cache: Option<&Path>, hooks: &Hooks) -> Result<RunReport> {
    let ck_path = dir.join(CHECKPOINT);
    if let Some(why) = diverged_in(dir) {
        // Its checkpoint is the state where it went wrong, kept for a look: going on from
        // there would give a second, different series of the same run.
        (hooks.say)(&format!(
            "{}: the run there diverged ({why}): starting afresh",
            dir.display()
        ));
    } else if ck_path.exists() {
        match checkpoint::load(&ck_path) {
            Ok(ck) if ck.scenario_toml == s.to_toml() && ck.bed_file_fnv1a != bed_file_hash(s)? => {
                (hooks.say)(&format!(
                    "{}: checkpoint of the bed file {:?} as it was, which has changed since: starting afresh",
                    ck_path.display(),
                    s.bed.from
                ));
            }
            Ok(ck) if ck.scenario_toml == s.to_toml() => {
                (hooks.say)(&format!(
                    "resume {}: {} samples done, t = {:.3} ms",
                    dir.display(),
                    ck.drop.samples().len(),
                    ck.drop.world.time() * 1e3
                ));
                return drive(s, ck, dir, hooks);
            }
            Ok(_) => (hooks.say)(&format!(
                "{}: checkpoint of another scenario, starting afresh",
                ck_path.display()
            )),
            Err(e) => (hooks.say)(&format!("{e}; starting afresh")),
        }
    }
    s.check_resources()?;
    // The meshes read and checked before minutes of bed preparation, not after.
    crate::setup::mesh_input::container(s).map_err(Error::Input)?;
    crate::setup::mesh_input::named(s).map_err(Error::Input)?;
    if let Some(m) = s.projectile_mesh() {
        let mesh = m.load().map_err(Error::Input)?;
        dem::Body::of_mesh(
            &mesh,
            s.projectile.mass,
            dem::DVec3::ZERO,
            m.vertex_radius,
            (0.0, 0.0),
        )
        .map_err(|e| Error::Input(format!("projectile.mesh = {:?}: {e}", m.path)))?;
    }
    let t_bed = Instant::now();
    let bed_file_fnv1a = bed_file_hash(s)?;
    let (bed, hit) = scenario_bed(s, cache, hooks).inspect_err(|e| {
        if matches!(e, Error::Interrupted) {
            (hooks.say)(&if cache.is_some() {
                "interrupted before the drop, while preparing the bed: any deposition so far is saved in the bed cache; run the same command again to continue it".to_string()
            } else {
                "interrupted before the drop, while preparing the bed: nothing was saved (no bed cache); run the same command again to start afresh".to_string()
            });
        }
    })?;
    let bed_wall = t_bed.elapsed().as_secs_f64();
    (hooks.say)(&format!(
        "bed: {} grains, H = {:.4} m, C0 (core) = {}, C0 (global) = {:.4}, Z = {:.2}{}",
        bed.stats.particles,
        bed.stats.thickness_m,
        bed.stats
            .packing_fraction_core
            .map_or("none, bed too thin".to_string(), |c| format!("{c:.4}")),
        bed.stats.packing_fraction_global,
        bed.stats.coordination,
        if hit {
            " [cache hit]".to_string()
        } else {
            format!(" [prepared in {bed_wall:.1} s]")
        }
    ));
    let d = drop::Impact::start(s, &bed)
        .map_err(Error::from)
        .inspect_err(|e| {
            if matches!(e, Error::Interrupted) {
                (hooks.say)(
                    "interrupted while setting up the drop (the damping's calibration): nothing to continue from; run the same command again",
                );
            }
        })?;
    let ck = Checkpoint {
        scenario_toml: s.to_toml(),
        bed_stats: bed.stats.clone(),
        bed_deposition_rolling: bed.stats.deposition_rolling,
        bed_wall_s: bed_wall,
        cache_hit: hit,
        bed_file_fnv1a,
        drop: d,
    };
    drive(s, ck, dir, hooks)
}

/// Why the run in `dir` diverged, if its summary says it did.
fn diverged_in(dir: &Path) -> Option<String> {
    // As JSON, not as a `Summary`: a diverged run's numbers may be anything.
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let reason = v.get("end_reason")?.as_str()?;
    reason.starts_with("diverged").then(|| reason.to_string())
}

/// Continue the run in `dir` from its checkpoint; its scenario is `dir/scenario.toml`.
pub fn resume(dir: &Path, hooks: &Hooks) -> Result<(Scenario, RunReport)> {
    // The checkpoint named instead of its folder: its folder is meant.
    let dir = match dir.parent() {
        Some(up) if dir.is_file() && dir.file_name().is_some_and(|n| n == CHECKPOINT) => {
            if up.as_os_str().is_empty() {
                Path::new(".")
            } else {
                up
            }
        }
        _ => dir,
    };
    // No drop to continue: a run stopped before its drop (its bed being prepared) left no
    // folder, or a folder without its checkpoint; what its preparation saved is in the cache.
    if !dir.join(CHECKPOINT).is_file() {
        let what = if dir.exists() && !dir.is_dir() {
            "is a file, not a run folder: resume takes the folder a run wrote (sandbag resume FOLDER)"
        } else if !dir.is_dir() {
            "no such folder"
        } else if dir.join("summary.json").is_file() {
            "the run there has finished (no checkpoint.bin)"
        } else {
            "no checkpoint.bin there"
        };
        return Err(Error::Input(format!(
            "{}: {what}, so nothing to resume. A run interrupted before its drop (while its bed was prepared) continues with the command that started it: it reuses what the preparation saved",
            dir.display()
        )));
    }
    let _lock = lock_folder(dir)?;
    if let Some(why) = diverged_in(dir) {
        return Err(Error::Input(format!(
            "{}: the run diverged ({why}); its checkpoint is the state where it went wrong, kept for a look, not to be continued: change the scenario (a shorter time step, run.alpha) and run it again",
            dir.display()
        )));
    }
    let path = dir.join("scenario.toml");
    let text = crate::files::read_input_text(&path, crate::files::MAX_TEXT_INPUT_BYTES)
        .map_err(Error::io(&path))?;
    let s = Scenario::from_toml(&text, &Scenario::default())
        .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    let ck = checkpoint::load(&dir.join(CHECKPOINT))?;
    if ck.scenario_toml != s.to_toml() {
        return Err(Error::Input(format!(
            "{}: the checkpoint was written for another scenario than {}",
            dir.join(CHECKPOINT).display(),
            path.display()
        )));
    }
    // The bed file as the run read it: one changed (or gone) since would give a folder whose
    // bed is neither the file's old content (its record) nor its new one, as `run` does.
    let now = bed_file_hash(&s).ok().flatten();
    if ck.bed_file_fnv1a.is_some() && ck.bed_file_fnv1a != now {
        return Err(Error::Input(format!(
            "{}: bed.from = {:?} {} since this run began (FNV-1a {} then): its checkpoint is of the bed as it was; `sandbag run` with the same scenario starts it afresh on the file as it is",
            dir.display(),
            s.bed.from,
            if now.is_some() {
                "has changed"
            } else {
                "can no longer be read"
            },
            ck.bed_file_fnv1a.as_deref().unwrap_or("-")
        )));
    }
    (hooks.say)(&format!(
        "resume: {} samples done, t = {:.3} ms",
        ck.drop.samples().len(),
        ck.drop.world.time() * 1e3
    ));
    // On a thread of the pool, as `run`.
    let r = rayon::scope(|_| dem::cancel::scope(hooks.stop, || drive(&s, ck, dir, hooks)))?;
    Ok((s, r))
}

/// Advance the drop to its end, writing a checkpoint every `output.checkpoint_interval` of
/// simulated time and on a stop (then the outputs so far, and `Error::Interrupted`).
fn drive(s: &Scenario, mut ck: Checkpoint, dir: &Path, hooks: &Hooks) -> Result<RunReport> {
    let ck_path = dir.join(CHECKPOINT);
    // The engine's options are the caller's, not the checkpoint's.
    ck.drop
        .world
        .set_record_pair_forces(drop::records_pair_forces(s));
    ck.drop.world.set_energy_budget(s.output.energy_budget);
    // Before the first checkpoint: a run killed at any point leaves a folder that
    // `sandbag resume` continues.
    let scenario_path = dir.join("scenario.toml");
    let text = run_folder::scenario_text(s);
    if std::fs::read_to_string(&scenario_path).ok().as_deref() != Some(text.as_str()) {
        crate::files::write_atomic(&scenario_path, text.as_bytes())
            .map_err(Error::io(&scenario_path))?;
    }
    let first = ck
        .drop
        .samples()
        .first()
        .map_or(ck.drop.world.time(), |x| x.time_s);
    let every = s.output.checkpoint_interval;
    // For tests: behave as if Ctrl-C came once this many samples exist.
    let stop_after: usize = std::env::var("SANDBAG_STOP_AFTER_SAMPLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(usize::MAX);
    let mut n_samples = ck.drop.samples().len();
    let mut next_ck = if every > 0.0 {
        ck.drop.world.time() + every
    } else {
        f64::INFINITY
    };
    // VTK frames at whole multiples of output.vtk_interval of time since release.
    let frame_every = s.output.vtk_interval;
    let mut next_frame = if frame_every > 0.0 {
        (ck.drop.world.time() / frame_every).ceil() * frame_every
    } else {
        f64::INFINITY
    };
    let stop = hooks.stop;
    let r = loop {
        let r = ck.drop.advance(s, &mut |x| {
            // The run ends at run.duration after contact at the latest: an upper bound.
            (hooks.sample)(x, ((x.time_s - first) / s.run.duration).clamp(1e-6, 1.0));
            n_samples += 1;
            if n_samples >= stop_after {
                stop.store(true, Ordering::SeqCst);
            }
            if stop.load(Ordering::SeqCst) || x.time_s >= next_ck || x.time_s >= next_frame {
                drop::Control::Pause
            } else {
                drop::Control::Continue
            }
        });
        if let Some(r) = r {
            break r;
        }
        let t = ck.drop.world.time();
        if t >= next_frame {
            let vtk_dir = dir.join("vtk");
            let f = crate::run::snapshot::take(
                &ck.drop.world,
                "frame".into(),
                t,
                ck.drop
                    .world
                    .wall_force(crate::setup::container::PLATE)
                    .z
                    .abs(),
            );
            let stem = crate::output::snapshots::frame_stem(t);
            let files: Vec<String> = (crate::output::vtk::frame_files(&stem, &f).iter())
                .map(|x| format!("vtk/{x}"))
                .collect();
            let written = crate::output::record::record_written(dir, &files)
                .and_then(|_| std::fs::create_dir_all(&vtk_dir).map_err(Error::io(&vtk_dir)))
                .and_then(|_| {
                    crate::output::vtk::write_frame(&vtk_dir, &stem, &f)
                        .map_err(Error::io(&vtk_dir))
                });
            if let Err(e) = written {
                // A full disk: the run so far is kept (a checkpoint, the time series), as for
                // Ctrl-C, so that it continues once there is room.
                let r = ck.drop.result(s, drop::RunEnd::Interrupted, None);
                let kept = checkpoint::save(&ck_path, &ck)
                    .map_err(Error::from)
                    .and_then(|_| run_folder::write(dir, s, &ck.run_bed(), &r));
                (hooks.say)(&match kept {
                    Ok(_) => format!(
                        "a VTK frame could not be written at t = {:.3} ms: the outputs so far and a checkpoint are in {}; once there is room, continue with: sandbag resume {}",
                        t * 1e3,
                        dir.display(),
                        dir.display()
                    ),
                    Err(k) => format!(
                        "a VTK frame could not be written at t = {:.3} ms, nor the outputs so far ({k}); the last checkpoint in {} is kept",
                        t * 1e3,
                        dir.display()
                    ),
                });
                return Err(e);
            }
            // The next multiple after t (none where t is too large for the interval to count).
            next_frame = ((t / frame_every).floor() + 1.0) * frame_every;
            if next_frame <= t {
                next_frame = f64::INFINITY;
            }
        }
        if t >= next_ck || stop.load(Ordering::SeqCst) {
            checkpoint::save(&ck_path, &ck)?;
            if next_ck <= t {
                next_ck = t + every;
                if next_ck <= t {
                    next_ck = f64::INFINITY;
                }
            }
        }
        if stop.load(Ordering::SeqCst) {
            let r = ck.drop.result(s, drop::RunEnd::Interrupted, None);
            run_folder::write(dir, s, &ck.run_bed(), &r)?;
            (hooks.say)(&format!(
                "interrupted at t = {:.3} ms: outputs so far and a checkpoint are in {}; continue with: sandbag resume {}",
                r.samples.last().map_or(0.0, |x| x.time_s) * 1e3,
                dir.display(),
                dir.display()
            ));
            return Err(Error::Interrupted);
        }
    };
    let summary = run_folder::write(dir, s, &ck.run_bed(), &r)?;
    say_missed_snapshots(s, &r, hooks);
    if r.diverged.is_some() {
        // Keep the state where it went wrong, for a look.
        checkpoint::save(&ck_path, &ck)?;
    } else {
        let _ = std::fs::remove_file(&ck_path);
    }
    Ok(RunReport { summary, result: r })
}

/// The FNV-1a of the scenario's `bed.from` file as it is now (None: no file), so that a run
/// records which content it read and a study reruns the runs of a file that changed.
pub fn bed_file_hash(s: &Scenario) -> Result<Option<String>> {
    if s.bed.from.is_empty() {
        return Ok(None);
    }
    crate::setup::lammps::content_hash(Path::new(&s.bed.from))
        .map(Some)
        .map_err(|e| Error::Input(format!("bed.from = {:?}: {e}", s.bed.from)))
}

/// The scenario's bed: `bed.from` if set, else from the cache or prepared (true: a cache hit).
pub fn scenario_bed(s: &Scenario, cache: Option<&Path>, hooks: &Hooks) -> Result<(Bed, bool)> {
    if s.bed.from.is_empty() {
        return bed_for(&resolved_spec(s, cache, hooks)?, cache, hooks);
    }
    let path = Path::new(&s.bed.from);
    let bad = |e: &dyn std::fmt::Display| Error::Input(format!("bed.from = {:?}: {e}", s.bed.from));
    let d = crate::setup::lammps::read_file(path, &crate::setup::scenario::memory_for)
        .map_err(|e| bad(&e))?;
    // Inside the container from below to its top (the cylinder's wall and the plate:
    // `bed::from_grains`); a grain above the top would fall from outside the container.
    let top = s.container.height;
    if let Some(k) = (0..d.pos.len()).find(|&k| !(d.pos[k][2] + 0.5 * d.diameter[k] <= top)) {
        return Err(bad(&format!(
            "line {}: the grain at z = {:e} m of diameter {:e} m is above the container's top, container.height = {top} m",
            d.line[k], d.pos[k][2], d.diameter[k]
        )));
    }
    let pos: Vec<dem::DVec3> = d.pos.iter().map(|p| dem::DVec3::from_array(*p)).collect();
    let rad: Vec<f64> = d.diameter.iter().map(|d| 0.5 * d).collect();
    // The time step and the neighbour grid come from particles.diameter_min and _max: grains
    // outside them would run with a step too long for them, or be missed by the grid.
    let (lo, hi) = d
        .diameter
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let (dmin, dmax) = (s.particles.diameter_min, s.particles.diameter_max);
    if !d.diameter.is_empty() && (lo < dmin * (1.0 - 1e-9) || hi > dmax * (1.0 + 1e-9)) {
        return Err(bad(&format!(
            "its grains' diameters are {lo:.4e} to {hi:.4e} m, outside particles.diameter_min = {dmin} to particles.diameter_max = {dmax} m, from which the time step and the neighbour grid are made: set those two keys to cover them"
        )));
    }
    let b = bed::from_grains(&s.bed_spec(), &pos, &rad).map_err(|e| bad(&e))?;
    (hooks.say)(&format!(
        "bed: {} grains from {}",
        b.stats.particles,
        path.display()
    ));
    Ok((b, false))
}

/// The bed the scenario asks for: `Scenario::bed_spec`, its pour (deposition friction and
/// rolling resistance) the one that gives `bed.packing_fraction` when that is set (found by `setup::packing::find`, or read
/// from what an earlier search stored in the cache).
pub fn resolved_spec(s: &Scenario, cache: Option<&Path>, hooks: &Hooks) -> Result<BedSpec> {
    let mut spec = s.bed_spec();
    let Some(target) = s.packing_target() else {
        return Ok(spec);
    };
    let stored = cache.map(|d| cache::packing_path(d, &spec, &target));
    let found = match stored.as_deref().map(cache::load_packing) {
        Some(Ok(f)) => f,
        Some(Err(why)) => {
            (hooks.say)(&format!(
                "packing: {}: {why}; searching again",
                stored.as_ref().expect("stored").display()
            ));
            None
        }
        None => None,
    };
    let found = match found {
        Some(f) => f,
        None => {
            let f = crate::setup::packing::find(
                &spec,
                &target,
                &mut |trial| bed_for(trial, cache, hooks).map(|x| x.0),
                &|l| (hooks.say)(l),
            )
            .map_err(|e| match e {
                crate::setup::packing::PackingError::Bed(e) => e,
                e => Error::Input(e.to_string()),
            })?;
            if let Some(p) = &stored {
                if let Err(e) = cache::store_packing(p, &f) {
                    (hooks.say)(&format!("packing: could not cache the search: {e}"));
                }
            }
            let rolling = if f.deposition_rolling > 0.0 {
                format!(
                    " with rolling resistance {} in the pour",
                    f.deposition_rolling
                )
            } else {
                String::new()
            };
            (hooks.say)(&format!(
                "packing: {} C0 {} +- {}: deposition friction {}{rolling} gives {:.4} ({} depositions)",
                target.measure.name(),
                target.value,
                target.tolerance,
                f.deposition_friction,
                f.packing_fraction,
                f.trials.len()
            ));
            f
        }
    };
    spec.deposition_friction = found.deposition_friction;
    spec.deposition_rolling = found.deposition_rolling;
    Ok(spec)
}

/// A settled bed for `spec`, through the cache folder `cache` if given (true: a cache hit).
pub fn bed_for(spec: &BedSpec, cache: Option<&Path>, hooks: &Hooks) -> Result<(Bed, bool)> {
    Ok(dem::cancel::scope(hooks.stop, || {
        cache::obtain(
            cache,
            spec,
            &|line| (hooks.say)(&line),
            &mut |stage, ts, e| {
                (hooks.bed)(stage, ts, e);
                !hooks.stop.load(Ordering::SeqCst)
            },
        )
    })?)
}

/// The scenario's bed (as `scenario_bed`) written as a LAMMPS/LIGGGHTS data file.
pub fn export_bed(s: &Scenario, out: &Path, cache: Option<&Path>, hooks: &Hooks) -> Result<Bed> {
    s.check_resources()?;
    let (b, _) =
        rayon::scope(|_| dem::cancel::scope(hooks.stop, || scenario_bed(s, cache, hooks)))?;
    let dia: Vec<f64> = b.radius.iter().map(|r| 2.0 * r).collect();
    let title = format!(
        "sandbag {} bed: {} grains, H = {:.5} m, C0 = {:.4} (LAMMPS atom_style granular, SI)",
        env!("CARGO_PKG_VERSION"),
        b.stats.particles,
        b.stats.thickness_m,
        b.stats.packing_fraction
    );
    let text = crate::setup::lammps::write(&b.pos, &dia, s.material.density, &title);
    // A name ending in .xz is compressed, as `bed.from` reads it (it used to be plain text
    // that `bed.from` then refused).
    let bytes = if out.extension().is_some_and(|e| e == "xz") {
        crate::setup::lammps::xz_compress(text.as_bytes())
            .map_err(|why| Error::option("out", out.display(), why))?
    } else {
        text.into_bytes()
    };
    crate::files::write_atomic(out, &bytes).map_err(Error::io(out))?;
    Ok(b)
}
