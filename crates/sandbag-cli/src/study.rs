//! `sandbag study`, `sandbag study collect`, `sandbag paper`: cases run (in parallel where
//! asked), resumable, Slurm job arrays.

use crate::run::{self, Interrupted, execute, say};
use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use sandbag::setup::bed::BedSpec;
use sandbag::study::spec::{self as study, Case, CaseState, StudySpec};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub struct StudyArgs {
    pub study: String,
    pub out: Option<PathBuf>,
    pub case: Option<usize>,
    pub jobs: usize,
    pub emit_slurm: Option<PathBuf>,
    pub quiet: bool,
    pub no_cache: bool,
    pub show: bool,
}

/// The bed cache a study uses: the user's, or with --no-cache one of the study's own (so that
/// its cases still share their parent beds).
fn study_cache(out: &Path, no_cache: bool) -> PathBuf {
    if no_cache {
        out.join("bed-cache")
    } else {
        sandbag::setup::cache::cache_dir()
    }
}

/// Check `out` and store the study there; refuse a folder holding another study.
fn prepare_folder(out: &Path, spec: &StudySpec, base_dir: &Path, cases: &[Case]) -> Result<()> {
    if out.join(study::STUDY_FILE).exists() {
        let (_, stored) = study::load_stored(out).map_err(|e| anyhow!(e))?;
        if !study::same_cases(&stored, cases) {
            bail!(
                "--out {}: holds another study (its {} differs); use another folder",
                out.display(),
                study::STUDY_FILE
            );
        }
        return Ok(());
    }
    if out.exists()
        && std::fs::read_dir(out)
            .with_context(|| format!("{}", out.display()))?
            .next()
            .is_some()
    {
        bail!(
            "--out {}: folder is not empty and holds no study",
            out.display()
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    study::store_spec(out, spec, base_dir).map_err(|e| anyhow!(e))?;
    Ok(())
}

pub fn main(a: StudyArgs) -> Result<()> {
    if a.study == "collect" {
        bail!("usage: sandbag study collect DIR");
    }
    let (spec, base_dir) = StudySpec::load(&a.study).map_err(|e| anyhow!(e))?;
    let cases = spec.expand(&base_dir).map_err(|e| anyhow!(e))?;
    if a.show {
        print!("{}", spec.to_toml());
        for c in &cases {
            println!("# case {:3}: {}", c.index, c.label());
        }
        return Ok(());
    }
    if a.jobs == 0 {
        bail!("--jobs = 0 is invalid: must be >= 1");
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("studies").join(&spec.name));
    if let Some(slurm_dir) = &a.emit_slurm {
        return emit_slurm(slurm_dir, &spec, &base_dir, &cases);
    }
    if let Some(i) = a.case
        && i >= cases.len()
    {
        bail!(
            "--case {i}: the study has {} cases (0 to {})",
            cases.len(),
            cases.len().saturating_sub(1)
        );
    }
    prepare_folder(&out, &spec, &base_dir, &cases)?;
    let t0 = Instant::now();
    let stop = signal_flag();
    let only: Vec<usize> = match a.case {
        Some(i) => vec![i],
        None => (0..cases.len()).collect(),
    };
    run_cases(&out, &cases, &only, a.jobs, a.no_cache, a.quiet, stop)?;
    if a.case.is_some() {
        println!(
            "case {} done in {:.1} s; when every case is done: sandbag study collect {}",
            only[0],
            t0.elapsed().as_secs_f64(),
            out.display()
        );
        return Ok(());
    }
    let r = study::collect(&out).map_err(|e| anyhow!(e))?;
    let report =
        study::write_outputs(&out, &r, Some(t0.elapsed().as_secs_f64())).map_err(|e| anyhow!(e))?;
    print_summary(&r);
    println!(
        "study {}: {} cases in {:.1} s; {} and {}",
        r.name,
        r.rows.len(),
        t0.elapsed().as_secs_f64(),
        out.join("study.csv").display(),
        report.display()
    );
    Ok(())
}

/// `sandbag study collect DIR`: merge the finished cases into study.csv and the report.
pub fn collect(dir: &Path) -> Result<()> {
    let r = study::collect(dir).map_err(|e| anyhow!(e))?;
    let report = study::write_outputs(dir, &r, None).map_err(|e| anyhow!(e))?;
    print_summary(&r);
    if !r.missing.is_empty() {
        eprintln!(
            "warning: {} of {} cases have not finished: {:?}",
            r.missing.len(),
            r.missing.len() + r.rows.len(),
            r.missing
        );
    }
    println!(
        "collected {} cases: {} and {}",
        r.rows.len(),
        dir.join("study.csv").display(),
        report.display()
    );
    Ok(())
}

fn print_summary(r: &sandbag::study::report::StudyResult) {
    for c in sandbag::study::report::comparisons(std::slice::from_ref(r)) {
        println!(
            "  {:<46} paper {:<28} ours {}  [{}]",
            c.what, c.paper, c.ours, c.verdict
        );
    }
}

/// The flag that Ctrl-C / SIGTERM raise (set once per process).
fn signal_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    });
    &STOP
}

/// The beds that several pending cases start from (a thick parent, a deposited bed): made
/// first, one at a time with every thread, so that parallel cases do not wait on one thread
/// preparing them.
fn shared_beds(cases: &[&Case]) -> Vec<BedSpec> {
    let mut count: Vec<(BedSpec, usize)> = Vec::new();
    for c in cases {
        if !c.scenario.bed.from.is_empty() {
            continue;
        }
        let mut s = c.scenario.bed_spec();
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

fn run_cases(
    out: &Path,
    cases: &[Case],
    only: &[usize],
    jobs: usize,
    no_cache: bool,
    quiet: bool,
    stop: &AtomicBool,
) -> Result<()> {
    let cache = study_cache(out, no_cache);
    let pending: Vec<&Case> = only
        .iter()
        .map(|&i| &cases[i])
        .filter(|c| {
            !matches!(
                study::case_state(&study::case_dir(out, c.index)),
                CaseState::Done(_)
            )
        })
        .collect();
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(pending.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {pos}/{len} cases {msg}")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    if pending.len() < only.len() {
        say(
            &bar,
            format!(
                "study: {} of {} cases already done, {} to run",
                only.len() - pending.len(),
                only.len(),
                pending.len()
            ),
        );
    }
    for spec in shared_beds(&pending) {
        bar.set_message(format!("shared bed H = {} m", spec.thickness));
        // On a thread of the pool, as `sandbag run`.
        rayon::scope(|_| run::bed_for(&spec, Some(&cache), &bar, stop))?;
    }
    let jobs = jobs.min(pending.len()).max(1);
    let threads = rayon::current_num_threads();
    let per_job = (threads / jobs).max(1);
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let running: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(per_job).build() {
                    Ok(p) => p,
                    Err(e) => {
                        *failure.lock().unwrap() = Some(anyhow!("thread pool: {e}"));
                        return;
                    }
                };
                loop {
                    if stop.load(Ordering::SeqCst) || failure.lock().unwrap().is_some() {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(c) = pending.get(k) else { return };
                    let dir = study::case_dir(out, c.index);
                    running.lock().unwrap().push(c.index);
                    bar.set_message(format!("running {:?}", running.lock().unwrap()));
                    let t = Instant::now();
                    let r = std::fs::create_dir_all(&dir)
                        .with_context(|| format!("creating {}", dir.display()))
                        .and_then(|_| {
                            pool.install(|| {
                                execute(&c.scenario, &dir, Some(&cache), &ProgressBar::hidden(), stop, false)
                            })
                        });
                    running.lock().unwrap().retain(|&i| i != c.index);
                    match r {
                        Ok(sum) => {
                            bar.inc(1);
                            say(
                                &bar,
                                format!(
                                    "case {:3} [{}]: peak {:.3} kN at {:.2} ms, crater {:.2} cm, {} ({:.1} s)",
                                    c.index,
                                    c.label(),
                                    sum["peak_bottom_force_N"].as_f64().unwrap_or(0.0) / 1e3,
                                    sum["peak_time_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
                                    sum["crater_depth_m"].as_f64().unwrap_or(0.0) * 1e2,
                                    sum["end_reason"].as_str().unwrap_or(""),
                                    t.elapsed().as_secs_f64()
                                ),
                            );
                        }
                        Err(e) => {
                            let mut f = failure.lock().unwrap();
                            if f.is_none() || e.downcast_ref::<Interrupted>().is_none() {
                                *f = Some(e.context(format!("case {} [{}]", c.index, c.label())));
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = failure.into_inner().unwrap() {
        if e.downcast_ref::<Interrupted>().is_some() || stop.load(Ordering::SeqCst) {
            eprintln!(
                "study interrupted: finished cases are kept, running ones checkpointed; rerun the same command to continue"
            );
            return Err(Interrupted.into());
        }
        return Err(e);
    }
    if stop.load(Ordering::SeqCst) {
        eprintln!("study interrupted: rerun the same command to continue");
        return Err(Interrupted.into());
    }
    Ok(())
}

/// `--emit-slurm DIR`: the study stored in DIR and a job-array script whose task i runs case i.
fn emit_slurm(dir: &Path, spec: &StudySpec, base_dir: &Path, cases: &[Case]) -> Result<()> {
    prepare_folder(dir, spec, base_dir, cases)?;
    let exe = std::env::current_exe().context("locating the sandbag binary")?;
    let abs = std::fs::canonicalize(dir).with_context(|| format!("{}", dir.display()))?;
    let q = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let script = format!(
        "#!/bin/bash\n\
         # Slurm job array for sandbag study {name:?}: task i runs case i ({n} cases).\n\
         # Submit: sbatch {script}; when all are done: sandbag study collect {dir}\n\
         #SBATCH --job-name=sandbag-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=2\n\
         #SBATCH --time=02:00:00\n\
         #SBATCH --output={dir}/slurm-%A_%a.out\n\
         set -euo pipefail\n\
         {exe} --threads \"${{SLURM_CPUS_PER_TASK:-2}}\" study {study} --case \"$SLURM_ARRAY_TASK_ID\" --out {dir} --quiet\n",
        name = spec.name,
        n = cases.len(),
        last = cases.len().saturating_sub(1),
        script = q(&abs.join("slurm.sh")),
        dir = q(&abs),
        exe = q(&exe),
        study = q(&abs.join(study::STUDY_FILE)),
    );
    let path = dir.join("slurm.sh");
    sandbag::output::write_atomic(&path, script.as_bytes())
        .with_context(|| format!("{}", path.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755));
    }
    println!(
        "wrote {} ({} array tasks); submit with: sbatch {}",
        path.display(),
        cases.len(),
        path.display()
    );
    Ok(())
}

/// `sandbag paper --out DIR`: the three studies, then one report for all.
pub fn paper(out: &Path, jobs: usize, quiet: bool, no_cache: bool) -> Result<()> {
    let t0 = Instant::now();
    let mut results = Vec::new();
    for name in study::BUILTINS {
        let dir = out.join(name);
        let t = Instant::now();
        main(StudyArgs {
            study: name.into(),
            out: Some(dir.clone()),
            case: None,
            jobs,
            emit_slurm: None,
            quiet,
            no_cache,
            show: false,
        })?;
        println!(
            "paper: study {name} took {:.1} s",
            t.elapsed().as_secs_f64()
        );
        results.push(study::collect(&dir).map_err(|e| anyhow!(e))?);
    }
    let total = t0.elapsed().as_secs_f64();
    let report = sandbag::study::report::write_report(
        out,
        "sandbag: the reproduction of Ji, Fan & Liang (2016), §3-5",
        &results,
        &[],
        Some(total),
    )
    .map_err(|e| anyhow!(e))?;
    println!(
        "paper: {} and the studies' folders under {}; total wall time {:.1} s ({:.1} min)",
        report.display(),
        out.display(),
        total,
        total / 60.0
    );
    Ok(())
}
