//! A run, a resume and a bed export as requests.

use super::{Progress, hooks, in_pool, study_hooks};
use crate::pipeline::{self, RunReport};
use crate::setup::bed::Bed;
use crate::setup::scenario::Scenario;
use crate::study::result::StudyResult;
use crate::study::runner;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// One scenario into a run folder, or with `realisations` > 1 a study of one case on that
/// many bed realisations in the folder.
pub struct RunRequest {
    pub scenario: Scenario,
    /// The preset's name: the default folder is a fresh `runs/<label>-NNN`.
    pub label: String,
    pub out: Option<PathBuf>,
    /// Write into a folder holding an earlier run (its recorded files are removed first).
    pub force: bool,
    /// The bed cache; None: prepare the bed afresh (for realisations: a cache of the study
    /// folder's own, so that they still share their parent beds).
    pub cache: Option<PathBuf>,
    /// Worker threads; None: `run.threads`, else the current pool.
    pub threads: Option<usize>,
    pub realisations: usize,
}

/// What a run request gave.
pub enum RunOutcome {
    /// One run: its folder and what it gave (a diverged run is an outcome, not an error: its
    /// folder holds the series up to there).
    Run { dir: PathBuf, report: RunReport },
    /// Realisations: the study of one case, collected, and its report.
    Realisations {
        dir: PathBuf,
        result: StudyResult,
        report: PathBuf,
    },
}

impl RunRequest {
    /// The paper's preset with `scenario` and its defaults: no folder named, the user's cache
    /// not used, one realisation.
    pub fn new(scenario: Scenario, label: &str) -> Self {
        RunRequest {
            scenario,
            label: label.to_string(),
            out: None,
            force: false,
            cache: None,
            threads: None,
            realisations: 1,
        }
    }

    pub fn execute(&self, progress: &dyn Progress) -> Result<RunOutcome> {
        let s = &self.scenario;
        if self.realisations == 0 {
            return Err(Error::option("realisations", 0, "must be at least 1"));
        }
        // Before any folder is made: a bed this machine cannot hold.
        s.check_resources()?;
        let dir = self
            .out
            .clone()
            .unwrap_or_else(|| pipeline::fresh_run_dir(&self.label));
        if self.realisations > 1 {
            let (result, report) = in_pool(self.threads, || {
                runner::realisations(
                    s,
                    &self.label,
                    self.realisations,
                    &dir,
                    self.cache.as_deref(),
                    &study_hooks(progress),
                )
            })?;
            return Ok(RunOutcome::Realisations {
                dir,
                result,
                report,
            });
        }
        let created = !dir.exists();
        let (lock, removed) = pipeline::prepare_run_folder(&dir, self.force)?;
        if !removed.is_empty() {
            progress.say(&format!(
                "--force: removed the earlier run's {} from {}",
                removed.join(", "),
                dir.display()
            ));
        }
        if let Some((frames, bytes)) = crate::setup::derived::vtk_volume(s) {
            let free = crate::files::free_bytes(&dir);
            progress.say(&format!(
                "--vtk: at most {frames:.0} frames (run.duration / output.vtk_interval = {:?} s), about {:.0} MB for this bed; the run writes fewer if it ends sooner{}",
                s.output.vtk_interval,
                bytes / 1e6,
                match free {
                    Some(f) if bytes > f => format!(
                        "; warning: more than the {:.0} MB free where it writes: a full disk stops the run (kept, to resume)",
                        f / 1e6
                    ),
                    _ => String::new(),
                }
            ));
            if s.output.vtk_interval > s.run.duration {
                progress.say(&format!(
                    "warning: output.vtk_interval = {} s is longer than run.duration = {} s: at most one frame, likely none",
                    s.output.vtk_interval, s.run.duration
                ));
            }
        }
        if s.run.alpha > 1.0 {
            progress.say(&format!(
                "warning: run.alpha = {} puts dt above the stability limit t_max of eq. (6); results are not to be trusted (run.allow_unstable_dt = true)",
                s.run.alpha
            ));
        }
        let r = in_pool(pipeline::pool_threads(self.threads, s), || {
            pipeline::run(s, &dir, self.cache.as_deref(), &hooks(progress))
        });
        drop(lock);
        if r.is_err() && created {
            // Refused before it wrote anything (a bad bed file, say): leave no empty folder.
            let _ = std::fs::remove_dir(&dir);
        }
        Ok(RunOutcome::Run { dir, report: r? })
    }
}

/// Continue an interrupted run from its folder's checkpoint.
pub struct ResumeRequest {
    pub dir: PathBuf,
    pub threads: Option<usize>,
}

impl ResumeRequest {
    /// The scenario read from the folder and what the run gave.
    pub fn execute(&self, progress: &dyn Progress) -> Result<(Scenario, RunReport)> {
        in_pool(self.threads, || {
            pipeline::resume(&self.dir, &hooks(progress))
        })
    }
}

/// A scenario's bed, prepared (or read from the cache), written as a LAMMPS data file.
pub struct ExportRequest {
    pub scenario: Scenario,
    pub out: PathBuf,
    /// Overwrite a file at `out`.
    pub force: bool,
    pub cache: Option<PathBuf>,
    pub threads: Option<usize>,
}

impl ExportRequest {
    pub fn execute(&self, progress: &dyn Progress) -> Result<Bed> {
        let out: &Path = &self.out;
        // Checked before the bed is prepared: a folder, a pipe, a place that cannot be
        // written, or a file not to be lost.
        crate::files::check_output(out, false)
            .map_err(|why| Error::option("out", out.display(), why))?;
        if out.extension().is_some_and(|e| e == "xz") {
            crate::setup::lammps::xz_available()
                .map_err(|why| Error::option("out", out.display(), why))?;
        }
        if !self.force && out.exists() {
            return Err(Error::option(
                "out",
                out.display(),
                "exists (--force overwrites it)",
            ));
        }
        in_pool(pipeline::pool_threads(self.threads, &self.scenario), || {
            pipeline::export_bed(&self.scenario, out, self.cache.as_deref(), &hooks(progress))
        })
    }
}
