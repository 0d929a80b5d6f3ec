//! Running a study: its folder checked and stored, its cases run through the queue
//! (`study::queue`: shared beds first, `jobs` workers, each run through `pipeline::run`),
//! resumable, then collected and reported; a Slurm job array of it; the paper's four studies
//! as one queue.

use crate::study::folder::{self, STUDY_FILE};
use crate::study::queue::{self, Work};
use crate::study::result::StudyResult;
use crate::study::spec::{BUILTINS, Case, StudySpec};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use crate::study::queue::{Split, StudyHooks, study_cache};

/// How to run a study.
pub struct Plan {
    /// The study folder.
    pub out: PathBuf,
    /// Cases run at once, the threads shared among them.
    pub jobs: usize,
    /// Only this case (one task of a Slurm array).
    pub case: Option<usize>,
    /// The shared bed cache (`setup::cache::cache_dir()` is the user's); None: the study's own
    /// under `out/bed-cache`.
    pub cache: Option<PathBuf>,
    /// Other study folders whose finished runs a case of the same physics copies
    /// (`study::reuse`) instead of running again.
    pub reuse: Vec<PathBuf>,
}

/// `prepare_folder` under the folder's lock (`lock`: a whole study's), taken first: a study
/// already running there is refused naming its pid before anything of this one's is written
/// (the stored study.toml included). A folder made here and refused is removed again.
fn open_folder(
    out: &Path,
    spec: &StudySpec,
    base_dir: &Path,
    cases: &[Case],
    lock: bool,
) -> Result<Option<crate::pipeline::FolderLock>> {
    if !lock {
        prepare_folder(out, spec, base_dir, cases)?;
        return Ok(None);
    }
    if out.exists() && !out.is_dir() {
        return Err(Error::option(
            "out",
            out.display(),
            "exists and is not a folder",
        ));
    }
    let created = !out.exists();
    std::fs::create_dir_all(out).map_err(Error::io(out))?;
    let taken = crate::pipeline::lock_folder(out).and_then(|l| {
        prepare_folder(out, spec, base_dir, cases)?;
        Ok(l)
    });
    if taken.is_err() && created {
        let _ = std::fs::remove_dir(out);
    }
    taken.map(Some)
}

/// Check `out` and store the study there; refuse a folder holding another study. The same
/// study with another number of realisations is the same study: its stored file takes the new
/// number, and the runs it has are kept (realisation k's seed does not depend on the number).
pub fn prepare_folder(out: &Path, spec: &StudySpec, base_dir: &Path, cases: &[Case]) -> Result<()> {
    // The largest bed must fit in this machine's memory, before anything is written.
    if let Some(c) = cases
        .iter()
        .max_by_key(|c| c.scenario.bed_spec().estimated_count())
    {
        c.scenario
            .check_resources()
            .map_err(|e| Error::Study(format!("{}: {e}", c.id())))?;
    }
    if out.join(STUDY_FILE).exists() {
        let (mut stored_spec, stored) = folder::load_stored(out)?;
        let first = |v: &[Case]| -> Vec<Case> {
            v.iter().filter(|c| c.realisation == 0).cloned().collect()
        };
        if !folder::same_cases(&first(&stored), &first(cases)) {
            return Err(Error::option(
                "out",
                out.display(),
                format!("holds another study (its {STUDY_FILE} differs); use another folder"),
            ));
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
            .filter_map(|e| e.ok())
            .any(|e| e.file_name() != crate::pipeline::LOCK)
    {
        return Err(Error::option(
            "out",
            out.display(),
            "folder is not empty and holds no study",
        ));
    }
    std::fs::create_dir_all(out).map_err(Error::io(out))?;
    folder::store_spec(out, spec, base_dir)?;
    Ok(())
}

/// Cases at once: 1 to `MAX_THREADS`.
fn check_jobs(jobs: usize) -> Result<()> {
    let max = crate::setup::scenario::MAX_THREADS;
    if jobs == 0 || jobs > max {
        return Err(Error::option("jobs", jobs, format!("must be 1 to {max}")));
    }
    Ok(())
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
    check_jobs(plan.jobs)?;
    if let Some(i) = plan.case
        && i >= cases.len()
    {
        return Err(Error::option(
            "case",
            i,
            format!(
                "the study has {} runs (0 to {}: {} cases x {} realisations)",
                cases.len(),
                cases.len().saturating_sub(1),
                cases.len() / spec.realisations.max(1),
                spec.realisations
            ),
        ));
    }
    // A whole study holds its folder (a second one into it is refused, naming the holder);
    // the tasks of a Slurm array (`plan.case`) share it, each run folder locked on its own.
    let _lock = open_folder(&plan.out, spec, base_dir, cases, plan.case.is_none())?;
    if _lock.is_some() {
        crate::files::sweep_temporaries(&plan.out, 0.0);
    }
    let t0 = Instant::now();
    let only: Vec<usize> = match plan.case {
        Some(i) => vec![i],
        None => (0..cases.len()).collect(),
    };
    let work = Work {
        out: &plan.out,
        cases,
        only,
        cache: plan.cache.clone(),
        reuse: plan.reuse.clone(),
    };
    let mut split = queue::run_studies(std::slice::from_ref(&work), plan.jobs, hooks)?[0];
    if plan.case.is_none() && spec.auto_realisations {
        let mut works = vec![(spec.clone(), base_dir.to_path_buf(), cases.to_vec())];
        let more = auto_rounds(
            std::slice::from_ref(&plan.out),
            &mut works,
            plan.jobs,
            plan.cache.as_deref(),
            &[plan.reuse.clone()],
            hooks,
        )?;
        split.add(&more[0]);
    }
    if plan.case.is_some() {
        return Ok(StudyOutcome {
            result: None,
            report: None,
            wall_s: t0.elapsed().as_secs_f64(),
            split,
        });
    }
    let stop = || hooks.stop.load(std::sync::atomic::Ordering::SeqCst);
    folder::ensure_repose(&plan.out, plan.jobs, &stop, &|l| (hooks.say)(l))?;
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
    cache: Option<&Path>,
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
        auto_realisations: false,
        max_realisations: crate::study::spec::AUTO_CAP,
        analysis: Default::default(),
    };
    let r = (|| {
        let cases = spec.expand(Path::new("/"))?;
        let plan = Plan {
            out: out.to_path_buf(),
            jobs: rayon::current_num_threads().min(n),
            case: None,
            cache: cache.map(Path::to_path_buf),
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

/// The rounds of the studies of `works` (spec, base folder, cases run so far) that have
/// `realisations = "auto"`, each in its folder of `dirs`: collect, grow the cases an
/// undecided comparison reads (`study::auto`), run the new realisations in one queue, until
/// none grows or a stop is asked for. Returns each study's split of the rounds' work.
fn auto_rounds(
    dirs: &[PathBuf],
    works: &mut [(StudySpec, PathBuf, Vec<Case>)],
    jobs: usize,
    cache: Option<&Path>,
    reuse: &[Vec<PathBuf>],
    hooks: &StudyHooks,
) -> Result<Vec<Split>> {
    let mut splits = vec![Split::default(); works.len()];
    loop {
        if hooks.stop.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(Error::Interrupted);
        }
        let mut grew = false;
        for ((spec, base_dir, cases), dir) in works.iter_mut().zip(dirs) {
            if !spec.auto_realisations {
                continue;
            }
            let points = cases.iter().map(|c| c.point + 1).max().unwrap_or(0);
            let counts = crate::study::auto::counts_of(cases, points);
            let r = folder::collect(dir)?;
            if !r.missing.is_empty() {
                continue;
            }
            if let Some(next) = crate::study::auto::next_round(&r, &counts, spec.max_realisations) {
                let added: usize = next.iter().zip(&counts).map(|(a, b)| a - b).sum();
                (hooks.say)(&format!(
                    "study {}: realisations = auto, {added} more runs for the comparisons still undecided",
                    spec.name
                ));
                *cases = spec.expand_counts(base_dir, &next)?;
                grew = true;
            }
        }
        if !grew {
            return Ok(splits);
        }
        let w: Vec<Work> = works
            .iter()
            .zip(dirs)
            .zip(reuse)
            .map(|(((_, _, cases), dir), reuse)| Work {
                out: dir,
                cases,
                only: (0..cases.len()).collect(),
                cache: cache.map(Path::to_path_buf),
                reuse: reuse.clone(),
            })
            .collect();
        for (s, more) in splits.iter_mut().zip(queue::run_studies(&w, jobs, hooks)?) {
            s.add(&more);
        }
    }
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
    if spec.auto_realisations {
        return Err(Error::Input(format!(
            "--emit-slurm {}: realisations = \"auto\" decides its runs from the results of earlier ones, which a job array cannot; give a number of realisations",
            dir.display()
        )));
    }
    // #SBATCH lines are not read by a shell: the path goes there as it is, so it must not
    // need quoting. Checked before the folder is made (a refusal leaves nothing behind), and
    // again once links are resolved.
    let unplain = |p: &Path| {
        let plain = p.display().to_string();
        if plain
            .chars()
            .any(|c| c.is_whitespace() || "'\"$`\\#;&|<>()*?[]{}!~".contains(c))
        {
            return Err(Error::Input(format!(
                "--emit-slurm {}: the folder's path {plain:?} has a character an #SBATCH line cannot hold; use a plainer path",
                dir.display()
            )));
        }
        Ok(plain)
    };
    unplain(&std::path::absolute(dir).map_err(Error::io(dir))?)?;
    prepare_folder(dir, spec, base_dir, cases)?;
    let abs = std::fs::canonicalize(dir).map_err(Error::io(dir))?;
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let plain = unplain(&abs)?;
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

/// The paper's §3-5: the built-in studies, each in its own folder under `out`, run as one
/// queue, then each collected and reported, and one report for all. `each` is told of every
/// study collected (with its split of thread-seconds). Returns the report's path, the studies
/// and the total wall time (s).
pub fn paper(
    out: &Path,
    jobs: usize,
    cache: Option<&Path>,
    realisations: Option<&str>,
    hooks: &StudyHooks,
    each: &dyn Fn(&StudyResult, &Split),
) -> Result<(PathBuf, Vec<StudyResult>, f64)> {
    // Chains first: its cases, with their contact snapshots, are cases of the other three,
    // which then copy them (`study::reuse`) rather than run them again.
    let order = ["chains", "thickness", "friction", "packing"];
    debug_assert!(order.iter().all(|o| BUILTINS.contains(o)));
    let mut studies = Vec::new();
    for name in order {
        let (mut spec, base_dir) = StudySpec::load(name)?;
        if let Some(n) = realisations {
            spec.set_realisations(n)?;
        }
        studies.push((spec, base_dir));
    }
    let (mut results, total) = studies_in_one_queue(out, &studies, jobs, cache, hooks, each)?;
    // The impact-laws and stiffness studies are not run here (about an hour each on 2 cores):
    // where one has been run into `out/<name>` (`sandbag study impact-laws --out
    // DIR/impact-laws`), its section joins the report.
    for (name, what) in [
        ("impact-laws", "against the laws of granular impact"),
        ("stiffness", "on what the softened stiffness changes"),
    ] {
        let dir = out.join(name);
        if dir.join(crate::study::folder::STUDY_FILE).exists() {
            results.push(folder::collect(&dir)?);
        } else {
            (hooks.say)(&format!(
                "the report's section {what} needs `sandbag study {name} --out {}` (about an hour on 2 cores)",
                dir.display()
            ));
        }
    }
    // The report in the paper's order.
    results.sort_by_key(|r| BUILTINS.iter().position(|b| *b == r.name));
    let report = crate::study::report::write_report(
        out,
        "sandbag: the reproduction of Ji, Fan & Liang (2016), §3-5",
        &results,
        &[],
        Some(total),
    )?;
    Ok((report, results, total))
}

/// `studies` (a spec and the folder its paths are relative to), each in the folder of its
/// name under `out`, their runs in one queue (a study copies the runs of the studies before
/// it), then each collected and reported. Returns the studies and the wall time (s).
pub fn studies_in_one_queue(
    out: &Path,
    studies: &[(StudySpec, PathBuf)],
    jobs: usize,
    cache: Option<&Path>,
    hooks: &StudyHooks,
    each: &dyn Fn(&StudyResult, &Split),
) -> Result<(Vec<StudyResult>, f64)> {
    check_jobs(jobs)?;
    let t0 = Instant::now();
    let dirs: Vec<PathBuf> = studies.iter().map(|(s, _)| out.join(&s.name)).collect();
    let mut all_cases = Vec::new();
    let mut _locks = Vec::new();
    for ((spec, base_dir), dir) in studies.iter().zip(&dirs) {
        let cases = spec.expand(base_dir)?;
        _locks.push(open_folder(dir, spec, base_dir, &cases, true)?);
        all_cases.push(cases);
    }
    let works: Vec<Work> = all_cases
        .iter()
        .zip(&dirs)
        .enumerate()
        .map(|(k, (cases, dir))| Work {
            out: dir,
            cases,
            only: (0..cases.len()).collect(),
            cache: cache.map(Path::to_path_buf),
            reuse: dirs[..k].to_vec(),
        })
        .collect();
    let mut splits = queue::run_studies(&works, jobs, hooks)?;
    if studies.iter().any(|(s, _)| s.auto_realisations) {
        let reuse: Vec<Vec<PathBuf>> = works.iter().map(|w| w.reuse.clone()).collect();
        drop(works);
        let mut rounds: Vec<(StudySpec, PathBuf, Vec<Case>)> = studies
            .iter()
            .zip(all_cases)
            .map(|((s, b), c)| (s.clone(), b.clone(), c))
            .collect();
        let more = auto_rounds(&dirs, &mut rounds, jobs, cache, &reuse, hooks)?;
        for (s, m) in splits.iter_mut().zip(&more) {
            s.add(m);
        }
    }
    let mut results = Vec::new();
    for (dir, split) in dirs.iter().zip(&splits) {
        let r = folder::collect(dir)?;
        folder::write_outputs(dir, &r, None)?;
        each(&r, split);
        results.push(r);
    }
    Ok((results, t0.elapsed().as_secs_f64()))
}
