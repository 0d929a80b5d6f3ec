//! Running a study: its folder checked and stored, the beds several cases share prepared
//! first, the cases run on `jobs` workers (each through `pipeline::run`), resumable; a Slurm
//! job array of it; the paper's four studies in one go.

use crate::pipeline::{self, Hooks};
use crate::setup::bed::BedSpec;
use crate::study::folder::{self, CaseState, STUDY_FILE};
use crate::study::result::StudyResult;
use crate::study::spec::{BUILTINS, Case, StudySpec};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// What a caller sees of a study as it runs, and how it stops one.
pub struct StudyHooks<'a> {
    /// One line for the user.
    pub say: Box<dyn Fn(&str) + Sync + 'a>,
    /// The cases running now changed (their indices).
    pub running: Box<dyn Fn(&[usize]) + Sync + 'a>,
    /// A case finished: its summary and its wall time (s).
    pub finished: Box<dyn Fn(&Case, &crate::output::run_folder::Summary, f64) + Sync + 'a>,
    /// Raised to stop: finished cases are kept, running ones checkpointed.
    pub stop: &'a AtomicBool,
}

/// Thread-seconds a study spent in each of its steps (cases run side by side overlap, so the
/// sum exceeds the elapsed time): the beds' deposition, cutting thinner beds and settling
/// them, the friction changes, and the drops. Beds read from the cache cost nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Split {
    pub deposition_s: f64,
    pub cut_s: f64,
    pub friction_s: f64,
    pub drops_s: f64,
}

impl Split {
    pub fn add(&mut self, o: &Split) {
        self.deposition_s += o.deposition_s;
        self.cut_s += o.cut_s;
        self.friction_s += o.friction_s;
        self.drops_s += o.drops_s;
    }

    pub fn total_s(&self) -> f64 {
        self.deposition_s + self.cut_s + self.friction_s + self.drops_s
    }

    /// "time in each step, summed over the cases run side by side: deposition 120 s, ...".
    pub fn text(&self) -> String {
        format!(
            "time in each step, summed over the cases run side by side: deposition {:.0} s, cut and settle {:.0} s, friction change {:.0} s, drops {:.0} s",
            self.deposition_s, self.cut_s, self.friction_s, self.drops_s
        )
    }
}

/// The clock of a study's bed preparations: the time between two progress reports of a
/// preparation (every few hundred steps) goes to the step the later one belongs to.
#[derive(Default)]
struct BedClock {
    split: Mutex<Split>,
}

thread_local! {
    /// The last progress report of the preparation running on this thread.
    static LAST: std::cell::Cell<Option<Instant>> = const { std::cell::Cell::new(None) };
}

impl BedClock {
    fn tick(&self, stage: crate::setup::bed::Stage, t: f64, e: f64) {
        use crate::setup::bed::Stage;
        let now = Instant::now();
        // Each preparation step reports its start at (0, 0): the time before it is not its own.
        let start = t == 0.0
            && e == 0.0
            && matches!(stage, Stage::Generate | Stage::Derive | Stage::Friction);
        LAST.with(|last| {
            if let Some(prev) = last.get()
                && !start
            {
                let dt = (now - prev).as_secs_f64();
                let mut s = self.split.lock().unwrap();
                match stage.step() {
                    "deposition" => s.deposition_s += dt,
                    "cut and settle" => s.cut_s += dt,
                    _ => s.friction_s += dt,
                }
            }
            last.set(Some(now));
        });
    }
}

/// How to run a study.
pub struct Plan {
    /// The study folder.
    pub out: PathBuf,
    /// Cases run at once, the threads shared among them.
    pub jobs: usize,
    /// Only this case (one task of a Slurm array).
    pub case: Option<usize>,
    /// Keep the study's own bed cache under `out/bed-cache` instead of the shared one.
    pub no_cache: bool,
    /// Other study folders whose finished runs a case of the same physics copies
    /// (`study::reuse`) instead of running again.
    pub reuse: Vec<PathBuf>,
}

/// The bed cache a study uses: the user's, or with `no_cache` one of the study's own (so that
/// its cases still share their parent beds).
pub fn study_cache(out: &Path, no_cache: bool) -> PathBuf {
    if no_cache {
        out.join("bed-cache")
    } else {
        crate::setup::cache::cache_dir()
    }
}

/// Check `out` and store the study there; refuse a folder holding another study. The same
/// study with another number of realisations is the same study: its stored file takes the new
/// number, and the runs it has are kept (realisation k's seed does not depend on the number).
pub fn prepare_folder(out: &Path, spec: &StudySpec, base_dir: &Path, cases: &[Case]) -> Result<()> {
    if out.join(STUDY_FILE).exists() {
        let (mut stored_spec, stored) = folder::load_stored(out)?;
        let first = |v: &[Case]| -> Vec<Case> {
            v.iter().filter(|c| c.realisation == 0).cloned().collect()
        };
        if !folder::same_cases(&first(&stored), &first(cases)) {
            return Err(Error::Study(format!(
                "--out {}: holds another study (its {STUDY_FILE} differs); use another folder",
                out.display()
            )));
        }
        if stored_spec.realisations != spec.realisations {
            stored_spec.realisations = spec.realisations;
            let p = out.join(STUDY_FILE);
            crate::files::write_atomic(&p, stored_spec.to_toml().as_bytes())
                .map_err(Error::io(&p))?;
        }
        return Ok(());
    }
    if out.exists()
        && std::fs::read_dir(out)
            .map_err(Error::io(out))?
            .next()
            .is_some()
    {
        return Err(Error::Study(format!(
            "--out {}: folder is not empty and holds no study",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(Error::io(out))?;
    folder::store_spec(out, spec, base_dir)?;
    Ok(())
}

/// The beds that several pending cases start from (a thick parent, a deposited bed): made
/// first, one at a time with every thread, so that parallel cases do not wait on one thread
/// preparing them.
pub fn shared_beds(specs: &[BedSpec]) -> Vec<BedSpec> {
    let mut count: Vec<(BedSpec, usize)> = Vec::new();
    for spec in specs {
        let mut s = spec.clone();
        while let Some(up) = s.parent().or_else(|| s.deposited()) {
            match count.iter_mut().find(|x| x.0 == up) {
                Some(x) => x.1 += 1,
                None => count.push((up.clone(), 1)),
            }
            s = up;
        }
    }
    // Deepest first: a parent's own deposited bed before the parent.
    count.reverse();
    count
        .into_iter()
        .filter(|x| x.1 >= 2)
        .map(|x| x.0)
        .collect()
}

/// Run the cases of `cases` named by `only` that have not finished, `jobs` at a time: those
/// whose run is the same physics as a finished run (of this study, or of the folders of
/// `reuse`) copy it; of several pending cases of the same physics and outputs one runs and
/// the others copy it.
pub fn run_cases(
    out: &Path,
    cases: &[Case],
    only: &[usize],
    jobs: usize,
    no_cache: bool,
    reuse: &[PathBuf],
    hooks: &StudyHooks,
) -> Result<Split> {
    let stop = hooks.stop;
    let cache = study_cache(out, no_cache);
    let clock = BedClock::default();
    let drops = Mutex::new(0.0f64);
    let pending: Vec<&Case> = only
        .iter()
        .map(|&i| &cases[i])
        .filter(|c| {
            !matches!(
                folder::case_state(&folder::case_dir(out, c)),
                CaseState::Done(_)
            )
        })
        .collect();
    if pending.len() < only.len() {
        (hooks.say)(&format!(
            "study: {} of {} runs already done, {} to run",
            only.len() - pending.len(),
            only.len(),
            pending.len()
        ));
    }
    let quiet = Hooks {
        say: Box::new(|l| (hooks.say)(l)),
        bed: Box::new(|stage, t, e| clock.tick(stage, t, e)),
        sample: Box::new(|_, _| {}),
        stop,
    };
    // The beds the cases ask for, their packing targets resolved (a search deposits beds:
    // with every thread, before the cases run side by side).
    let mut mu_dep: Vec<(usize, f64)> = Vec::new();
    let mut specs_of: Vec<(usize, BedSpec)> = Vec::new();
    for c in &pending {
        if c.scenario.bed.from.is_empty() {
            let spec =
                rayon::scope(|_| pipeline::resolved_spec(&c.scenario, Some(&cache), &quiet))?;
            mu_dep.push((c.index, spec.deposition_friction));
            specs_of.push((c.index, spec));
        } else {
            mu_dep.push((c.index, c.scenario.bed.deposition_friction));
        }
    }
    let mu_of = |c: &Case| {
        mu_dep
            .iter()
            .find(|x| x.0 == c.index)
            .map_or(c.scenario.bed.deposition_friction, |x| x.1)
    };
    let pool = crate::study::reuse::finished_runs(reuse, out, cases);
    let copy = |c: &Case, from: &crate::study::reuse::Finished| -> Result<()> {
        let dir = folder::case_dir(out, c);
        let summary = crate::study::reuse::copy_run(from, &dir, &c.scenario)?;
        (hooks.say)(&format!(
            "case {} [{}]: the same physics as {}, copied",
            c.index,
            c.label(),
            from.dir.display()
        ));
        (hooks.finished)(c, &summary, 0.0);
        Ok(())
    };
    let mut to_run: Vec<&Case> = Vec::new();
    for c in pending {
        match crate::study::reuse::find(&pool, &c.scenario, mu_of(c)) {
            Some(f) => copy(c, f)?,
            None => to_run.push(c),
        }
    }
    // One of each physics and outputs runs; the others copy it afterwards.
    let mut firsts: Vec<&Case> = Vec::new();
    let mut later: Vec<&Case> = Vec::new();
    for c in to_run {
        let key = crate::study::reuse::physics_key(&c.scenario, mu_of(c));
        if firsts.iter().any(|f| {
            crate::study::reuse::physics_key(&f.scenario, mu_of(f)) == key
                && f.scenario.output == c.scenario.output
        }) {
            later.push(c);
        } else {
            firsts.push(c);
        }
    }
    // Longest first (a bed's grains, and so its run's cost, grow with its thickness), so that
    // the last runs to finish are short and no worker idles long at the end.
    firsts.sort_by(|a, b| {
        b.scenario
            .bed
            .thickness
            .total_cmp(&a.scenario.bed.thickness)
    });
    let pending = firsts;
    let specs: Vec<BedSpec> = specs_of
        .into_iter()
        .filter(|(i, _)| pending.iter().any(|c| c.index == *i))
        .map(|x| x.1)
        .collect();
    for spec in shared_beds(&specs) {
        (hooks.say)(&format!("shared bed H = {} m", spec.thickness));
        // On a thread of the pool, as `pipeline::run`.
        rayon::scope(|_| pipeline::bed_for(&spec, Some(&cache), &quiet))?;
    }
    let jobs = jobs.min(pending.len()).max(1);
    let threads = rayon::current_num_threads();
    let per_job = (threads / jobs).max(1);
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let running: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(per_job).build() {
                    Ok(p) => p,
                    Err(e) => {
                        *failure.lock().unwrap() = Some(Error::Input(format!("thread pool: {e}")));
                        return;
                    }
                };
                loop {
                    if stop.load(Ordering::SeqCst) || failure.lock().unwrap().is_some() {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(c) = pending.get(k) else { return };
                    let dir = folder::case_dir(out, c);
                    {
                        let mut r = running.lock().unwrap();
                        r.push(c.index);
                        (hooks.running)(&r);
                    }
                    let t = Instant::now();
                    let r = std::fs::create_dir_all(&dir)
                        .map_err(Error::io(&dir))
                        .and_then(|_| {
                            pool.install(|| pipeline::run(&c.scenario, &dir, Some(&cache), &quiet))
                        });
                    {
                        let mut r = running.lock().unwrap();
                        r.retain(|&i| i != c.index);
                        (hooks.running)(&r);
                    }
                    match r {
                        Ok(report) => {
                            if let Some(d) = &report.result.diverged {
                                // The study goes on with its other cases; this one is recorded
                                // as diverged.
                                (hooks.say)(&format!("{}: the run diverged: {d}", dir.display()));
                            }
                            *drops.lock().unwrap() += report.summary.wall_time_s;
                            (hooks.finished)(c, &report.summary, t.elapsed().as_secs_f64());
                        }
                        Err(e) => {
                            let mut f = failure.lock().unwrap();
                            if f.is_none() || !matches!(e, Error::Interrupted) {
                                *f = Some(match e {
                                    Error::Interrupted => Error::Interrupted,
                                    e => Error::Study(format!(
                                        "case {} [{}]: {e}",
                                        c.index,
                                        c.label()
                                    )),
                                });
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().unwrap() {
        if matches!(e, Error::Interrupted) || stop.load(Ordering::SeqCst) {
            (hooks.say)(
                "study interrupted: finished cases are kept, running ones checkpointed; rerun the same command to continue",
            );
            return Err(Error::Interrupted);
        }
        return Err(e);
    }
    if stop.load(Ordering::SeqCst) {
        (hooks.say)("study interrupted: rerun the same command to continue");
        return Err(Error::Interrupted);
    }
    if !later.is_empty() {
        let pool = crate::study::reuse::finished_runs(&[], out, cases);
        for c in later {
            match crate::study::reuse::find(&pool, &c.scenario, mu_of(c)) {
                Some(f) => copy(c, f)?,
                None => {
                    return Err(Error::Study(format!(
                        "case {} [{}]: the case of the same physics it was to copy did not finish (it diverged?); rerun the study",
                        c.index,
                        c.label()
                    )));
                }
            }
        }
    }
    let mut split = *clock.split.lock().unwrap();
    split.drops_s = *drops.lock().unwrap();
    Ok(split)
}

/// What `run` did: the collected study (None when it ran one case of a Slurm array).
pub struct StudyOutcome {
    pub result: Option<StudyResult>,
    pub report: Option<PathBuf>,
    pub wall_s: f64,
    /// Where its thread-seconds went (this run's: cases finished earlier count nothing).
    pub split: Split,
}

/// Run a study (every case, or `plan.case` alone) into `plan.out`, then, unless one case was
/// asked for, collect it and write study.csv, study.json and the report.
pub fn run(
    spec: &StudySpec,
    base_dir: &Path,
    cases: &[Case],
    plan: &Plan,
    hooks: &StudyHooks,
) -> Result<StudyOutcome> {
    if plan.jobs == 0 || plan.jobs > crate::setup::scenario::MAX_THREADS {
        return Err(Error::Input(format!(
            "--jobs = {} is invalid: must be 1 to {}",
            plan.jobs,
            crate::setup::scenario::MAX_THREADS
        )));
    }
    if let Some(i) = plan.case
        && i >= cases.len()
    {
        return Err(Error::Input(format!(
            "--case {i}: the study has {} runs (0 to {}: {} cases x {} realisations)",
            cases.len(),
            cases.len().saturating_sub(1),
            cases.len() / spec.realisations.max(1),
            spec.realisations
        )));
    }
    prepare_folder(&plan.out, spec, base_dir, cases)?;
    let t0 = Instant::now();
    let only: Vec<usize> = match plan.case {
        Some(i) => vec![i],
        None => (0..cases.len()).collect(),
    };
    let split = run_cases(
        &plan.out,
        cases,
        &only,
        plan.jobs,
        plan.no_cache,
        &plan.reuse,
        hooks,
    )?;
    if plan.case.is_some() {
        return Ok(StudyOutcome {
            result: None,
            report: None,
            wall_s: t0.elapsed().as_secs_f64(),
            split,
        });
    }
    let r = folder::collect(&plan.out)?;
    let report = folder::write_outputs(&plan.out, &r, Some(t0.elapsed().as_secs_f64()))?;
    Ok(StudyOutcome {
        result: Some(r),
        report: Some(report),
        wall_s: t0.elapsed().as_secs_f64(),
        split,
    })
}

/// One scenario on `n` bed realisations: a study of one case (named `name`) in `out`, run,
/// collected and reported. Rerun, it continues.
pub fn realisations(
    scenario: &crate::setup::scenario::Scenario,
    name: &str,
    n: usize,
    out: &Path,
    no_cache: bool,
    hooks: &StudyHooks,
) -> Result<(StudyResult, PathBuf)> {
    // The resolved scenario is the study's base: written where the study folder's
    // `store_spec` copies it from (as base.toml), then removed.
    let tmp = std::env::temp_dir().join(format!(
        "sandbag-base-{}-{}.toml",
        std::process::id(),
        crate::files::fnv1a(out.to_string_lossy().as_bytes())
    ));
    crate::files::write_atomic(&tmp, scenario.to_toml().as_bytes()).map_err(Error::io(&tmp))?;
    let spec = StudySpec {
        name: name.to_string(),
        base: tmp.to_string_lossy().into_owned(),
        set: Default::default(),
        sweep: Default::default(),
        cases: vec![],
        variants: vec![],
        realisations: n,
        analysis: Default::default(),
    };
    let r = (|| {
        let cases = spec.expand(Path::new("/"))?;
        let plan = Plan {
            out: out.to_path_buf(),
            jobs: rayon::current_num_threads().min(n),
            case: None,
            no_cache,
            reuse: vec![],
        };
        run(&spec, Path::new("/"), &cases, &plan, hooks)
    })();
    let _ = std::fs::remove_file(&tmp);
    let done = r?;
    Ok((
        done.result.expect("a whole study is collected"),
        done.report.expect("a whole study is reported"),
    ))
}

/// A single-quoted shell word.
fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The study stored in `dir` and a Slurm job-array script whose task i runs case i, run by
/// the program `exe`. Returns the script's path.
pub fn emit_slurm(
    dir: &Path,
    spec: &StudySpec,
    base_dir: &Path,
    cases: &[Case],
    exe: &Path,
) -> Result<PathBuf> {
    prepare_folder(dir, spec, base_dir, cases)?;
    let abs = std::fs::canonicalize(dir).map_err(Error::io(dir))?;
    let q = |p: &Path| shell_quote(&p.display().to_string());
    // #SBATCH lines are not read by a shell: the path goes there as it is, so it must not
    // need quoting.
    let plain = abs.display().to_string();
    if plain
        .chars()
        .any(|c| c.is_whitespace() || "'\"$`\\#;&|<>()*?[]{}!~".contains(c))
    {
        return Err(Error::Input(format!(
            "--emit-slurm {}: the folder's path {plain:?} has a character an #SBATCH line cannot hold; use a plainer path",
            dir.display()
        )));
    }
    let script = format!(
        "#!/bin/bash\n\
         # Slurm job array for sandbag study {name:?}: task i runs case i ({n} cases).\n\
         # Submit: sbatch {script}; when all are done: sandbag study collect {dir}\n\
         #SBATCH --job-name=sandbag-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=2\n\
         #SBATCH --time=02:00:00\n\
         #SBATCH --output={plain}/slurm-%A_%a.out\n\
         set -euo pipefail\n\
         {exe} --threads \"${{SLURM_CPUS_PER_TASK:-2}}\" study {study} --case \"$SLURM_ARRAY_TASK_ID\" --out {dir} --quiet\n",
        name = spec.name,
        n = cases.len(),
        last = cases.len().saturating_sub(1),
        script = q(&abs.join("slurm.sh")),
        dir = q(&abs),
        exe = q(exe),
        study = q(&abs.join(STUDY_FILE)),
        plain = plain,
    );
    let path = dir.join("slurm.sh");
    crate::files::write_atomic(&path, script.as_bytes()).map_err(Error::io(&path))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755));
    }
    Ok(path)
}

/// The paper's §3-5: the built-in studies, each in its own folder under `out`, then one report
/// for all. `each` is told of every study done (its name, its wall time in s). Returns the
/// report's path, the studies and the total wall time (s).
pub fn paper(
    out: &Path,
    jobs: usize,
    no_cache: bool,
    realisations: Option<usize>,
    hooks: &StudyHooks,
    each: &dyn Fn(&StudyResult, f64, &Split),
) -> Result<(PathBuf, Vec<StudyResult>, f64)> {
    let t0 = Instant::now();
    let mut results = Vec::new();
    // Chains first: its cases, with their contact snapshots, are cases of the other three,
    // which then copy them (`study::reuse`) rather than run them again.
    let order = ["chains", "thickness", "friction", "packing"];
    debug_assert!(BUILTINS.iter().all(|b| order.contains(b)));
    for (k, name) in order.into_iter().enumerate() {
        let dir = out.join(name);
        let t = Instant::now();
        let (mut spec, base_dir) = StudySpec::load(name)?;
        if let Some(n) = realisations {
            spec.realisations = n;
        }
        let cases = spec.expand(&base_dir)?;
        let plan = Plan {
            out: dir.clone(),
            jobs,
            case: None,
            no_cache,
            reuse: order[..k].iter().map(|n| out.join(n)).collect(),
        };
        let done = run(&spec, &base_dir, &cases, &plan, hooks)?;
        let r = done.result.expect("a whole study is collected");
        each(&r, t.elapsed().as_secs_f64(), &done.split);
        results.push(r);
    }
    // The report in the paper's order.
    results.sort_by_key(|r| BUILTINS.iter().position(|b| *b == r.name));
    let total = t0.elapsed().as_secs_f64();
    let report = crate::study::report::write_report(
        out,
        "sandbag: the reproduction of Ji, Fan & Liang (2016), §3-5",
        &results,
        &[],
        Some(total),
    )?;
    Ok((report, results, total))
}
