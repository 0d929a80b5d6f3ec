//! What the command line and Python ask of the library, as requests: a run (or one scenario
//! on several beds), a resume, a bed export, a study, its collection, the paper's studies.
//! Each request owns the flow a user expects of it (the folder made, locked and left clean on
//! a refusal; the worker threads, `run.threads` included; the bed cache, a field and not an
//! environment read), so that `sandbag` and `import sandbag` cannot drift: they parse their
//! arguments into a request, hand it a `Progress`, and print or return what it gives back.

mod run;
mod study;

pub use run::{ExportRequest, ResumeRequest, RunOutcome, RunRequest};
pub use study::{CollectRequest, PaperOutcome, PaperRequest, StudyPlan, StudyRequest, StudySource};

use crate::output::run_folder::Summary;
use crate::pipeline::Hooks;
use crate::run::drop::Sample;
use crate::setup::bed::Stage;
use crate::setup::scenario::MAX_THREADS;
use crate::study::runner::StudyHooks;
use crate::study::spec::Case;
use crate::{Error, Result};
use std::sync::atomic::AtomicBool;

/// A scenario as the command line and Python name it: `preset` (default "paper"), then the
/// scenario file `file` read over it, then the `key=value` overrides. Returns it with a label
/// for its run folder: the file's stem, else the preset's name. (Here, in the front ends'
/// layer, not in `setup::scenario`: reading a file is where a setup error becomes the crate's.)
pub fn scenario(
    preset: Option<&str>,
    file: Option<&std::path::Path>,
    sets: &[String],
) -> Result<(crate::setup::scenario::Scenario, String)> {
    use crate::setup::scenario::Scenario;
    let name = preset.unwrap_or("paper");
    let mut s = Scenario::preset(name)?;
    let mut label = name.to_string();
    if let Some(path) = file {
        let text = crate::files::read_input_text(path, crate::files::MAX_TEXT_INPUT_BYTES)
            .map_err(Error::io(path))?;
        s = Scenario::from_toml(&text, &s)
            .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
        s.anchor_paths(path.parent().unwrap_or(std::path::Path::new(".")));
        label = path
            .file_stem()
            .map_or("run".into(), |x| x.to_string_lossy().into_owned());
    }
    let mut s = s.with_sets(sets)?;
    // A path given on the command line is the current folder's.
    s.anchor_paths(std::path::Path::new("."));
    Ok((s, label))
}

/// What a caller shows of a request as it runs, and the flag that stops it (Ctrl-C,
/// SIGTERM, an exception in a Python callback). Every method but `say` and `stop` may be
/// left as it is: a caller that shows no progress implements those two.
pub trait Progress: Sync {
    /// One line for the user (a cache event, a warning, a next step).
    fn say(&self, line: &str);
    /// Raised to stop: a run writes its checkpoint, a study keeps its finished cases.
    fn stop(&self) -> &AtomicBool;
    /// The bed's preparation: its stage, the stage's simulated time (s), the mean kinetic
    /// energy per grain (J).
    fn bed(&self, _stage: Stage, _time_s: f64, _energy_per_grain_j: f64) {}
    /// A sample of the drop, with the share of `run.duration` done.
    fn sample(&self, _sample: &Sample, _done: f64) {}
    /// The cases of a study running now (their indices).
    fn running(&self, _cases: &[usize]) {}
    /// A case of a study finished: its summary and its wall time (s).
    fn finished(&self, _case: &Case, _summary: &Summary, _wall_s: f64) {}
}

/// A run's hooks out of a `Progress`.
pub fn hooks(p: &dyn Progress) -> Hooks<'_> {
    Hooks {
        say: Box::new(move |l| p.say(l)),
        bed: Box::new(move |stage, t, e| p.bed(stage, t, e)),
        sample: Box::new(move |x, done| p.sample(x, done)),
        stop: p.stop(),
    }
}

/// A study's hooks out of a `Progress`.
pub fn study_hooks(p: &dyn Progress) -> StudyHooks<'_> {
    StudyHooks {
        say: Box::new(move |l| p.say(l)),
        running: Box::new(move |r| p.running(r)),
        finished: Box::new(move |c, s, secs| p.finished(c, s, secs)),
        stop: p.stop(),
    }
}

/// `work` on a pool of `threads` worker threads, or on the current pool (the process's, all
/// cores unless the caller sized it) when None.
pub fn in_pool<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T> + Send,
) -> Result<T> {
    let Some(n) = threads else {
        return work();
    };
    if n == 0 || n > MAX_THREADS {
        return Err(Error::option(
            "threads",
            n,
            format!("must be 1 to {MAX_THREADS}"),
        ));
    }
    // The command line sizes the process's pool by --threads already: no second pool of
    // the same size.
    if n == rayon::current_num_threads() {
        return work();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Error::option("threads", n, format!("starting the worker threads: {e}")))?;
    pool.install(work)
}

/// One malloc heap for all threads (glibc's `M_ARENA_MAX`), so that the command line, Python
/// and the benchmarks run with one memory profile. With one heap per thread (glibc's
/// default), memory one thread frees (the rebuilds' scratch, made on the pool's threads) is
/// kept for that thread and the process's peak grows with it; the engine allocates only in
/// its rebuilds, where one heap measured no slower (results/code-comments-2026-12-21.md). Call it first thing,
/// before the worker threads exist: arenas made before it stay.
pub fn one_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a parameter of glibc's allocator.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}
