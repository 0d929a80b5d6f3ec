//! `sandbag study`, `sandbag study collect`, `sandbag paper`: arguments, the progress bar and
//! what is printed; running them is `sandbag::study::runner`.

use crate::run::{say, signal_flag};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sandbag::app;
use sandbag::output::run_folder::Summary;
use sandbag::study::result::StudyResult;
use sandbag::study::runner;
use sandbag::study::spec::Case;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

pub struct StudyArgs {
    pub study: String,
    pub out: Option<PathBuf>,
    pub case: Option<String>,
    pub jobs: Option<usize>,
    pub emit_slurm: Option<PathBuf>,
    pub quiet: bool,
    pub cache: Option<PathBuf>,
    pub threads: Option<usize>,
    pub show: bool,
    pub realisations: Option<String>,
}

/// The cases' progress bar (hidden when asked or when stderr is not a terminal).
fn bar(quiet: bool, cases: usize) -> ProgressBar {
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(cases as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {pos}/{len} cases {msg}")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// What a study shows on its bar: the cases running, a line per case finished.
struct Cases(ProgressBar);

impl app::Progress for Cases {
    fn say(&self, line: &str) {
        say(&self.0, line);
    }
    fn stop(&self) -> &AtomicBool {
        signal_flag()
    }
    fn running(&self, r: &[usize]) {
        self.0.set_message(format!("running {r:?}"));
    }
    fn finished(&self, c: &Case, sum: &Summary, secs: f64) {
        self.0.inc(1);
        say(
            &self.0,
            &format!(
                "{} [{}]: peak {:.3} kN at {:.2} ms, crater {:.2} cm, {} ({:.1} s)",
                c.id(),
                c.label(),
                sum.peak_bottom_force_n / 1e3,
                sum.peak_time_s * 1e3,
                sum.crater_depth_m * 1e2,
                sum.end_reason,
                secs
            ),
        );
    }
}

pub fn main(a: StudyArgs) -> Result<()> {
    let mut req = app::StudyRequest {
        out: a.out.clone(),
        realisations: a.realisations.clone(),
        jobs: a.jobs,
        cache: a.cache.clone(),
        threads: a.threads,
        ..app::StudyRequest::named(&a.study)
    };
    // The study read and expanded once, for everything below.
    let p = req.plan()?;
    if let Some(asked) = &a.case {
        req.case = Some(
            sandbag::study::spec::case_index(&p.cases, asked)
                .map_err(|why| sandbag::Error::option("case", asked, why))?,
        );
    }
    if a.show {
        out!("{}", p.spec.to_toml());
        for c in &p.cases {
            outln!("# {} (--case {}): {}", c.id(), c.index, c.label());
        }
        out!("{}", p.cost()?.text());
        return Ok(());
    }
    if let Some(slurm_dir) = &a.emit_slurm {
        let exe = std::env::current_exe().context("locating the sandbag binary")?;
        let (path, tasks) = app::StudyRequest::emit_slurm(&p, slurm_dir, &exe)?;
        outln!(
            "wrote {} ({tasks} array tasks); submit with: sbatch {}",
            path.display(),
            path.display()
        );
        return Ok(());
    }
    // The one case asked for, by name, for the last line.
    let only = req.case.and_then(|i| p.cases.get(i)).map(Case::id);
    let bar = Cases(bar(a.quiet, req.case.map_or(p.cases.len(), |_| 1)));
    let done = req.execute(p, &bar);
    bar.0.finish_and_clear();
    let (plan, done) = done?;
    let out = plan.out;
    match (done.result, done.report) {
        (Some(r), Some(report)) => {
            print_summary(&r);
            let runs: Vec<usize> = r.summaries().iter().map(|c| c.runs).collect();
            let (lo, hi) = (
                runs.iter().copied().min().unwrap_or(0),
                runs.iter().copied().max().unwrap_or(0),
            );
            outln!(
                "study {}: {} cases x {} realisations in {:.1} s; {}, {} and {}",
                r.name,
                r.summaries().len(),
                if lo == hi {
                    lo.to_string()
                } else {
                    format!("{lo} to {hi}")
                },
                done.wall_s,
                out.join("study.csv").display(),
                out.join("summary.csv").display(),
                report.display()
            );
            outln!("time: {}", done.split.text());
            if !r.rows.is_empty() && r.rows.iter().all(|x| x.diverged) {
                return Err(sandbag::Error::Diverged(format!(
                    "every run of study {} diverged (their folders say where)",
                    r.name
                ))
                .into());
            }
        }
        _ => outln!(
            "{} done in {:.1} s; when every case is done: sandbag study collect {}",
            only.unwrap_or_else(|| "the case".into()),
            done.wall_s,
            out.display()
        ),
    }
    Ok(())
}

/// `sandbag study collect DIR`: merge the finished cases into study.csv and the report.
pub fn collect(dir: &Path, threads: Option<usize>) -> Result<()> {
    let req = app::CollectRequest {
        dir: dir.to_path_buf(),
        threads,
    };
    let (r, report) = req.execute(&crate::run::Plain)?;
    print_summary(&r);
    if !r.missing.is_empty() {
        errln!(
            "warning: {} of {} cases have not finished: {:?}",
            r.missing.len(),
            r.missing.len() + r.rows.len(),
            r.missing
        );
    }
    outln!(
        "collected {} cases: {} and {}",
        r.rows.len(),
        dir.join("study.csv").display(),
        report.display()
    );
    Ok(())
}

fn print_summary(r: &StudyResult) {
    if let Some(x) = r.impact_laws() {
        out!("{}", sandbag::study::impact_laws::text(&x));
    }
    if let Some(x) = r.stiffness() {
        out!("{}", sandbag::study::stiffness::text(&x));
    }
    for c in sandbag::study::report::comparisons(std::slice::from_ref(r)) {
        outln!(
            "  {:<46} paper {:<28} ours {}  [{}]",
            c.what,
            c.paper,
            c.ours,
            c.verdict_text()
        );
    }
    if let Some(x) = sandbag::study::sensitivity::of(r) {
        out!("{}", sandbag::study::sensitivity::text(&x));
    }
}

/// `sandbag run --realisations N`: the scenario as a study of one case on N beds in `out`.
pub fn realisations(
    a: &crate::ScenarioArgs,
    out: Option<PathBuf>,
    n: usize,
    quiet: bool,
    cache: Option<PathBuf>,
    threads: Option<usize>,
) -> Result<()> {
    let (scenario, label) = crate::run::resolve(a)?;
    let req = app::RunRequest {
        out,
        cache,
        threads,
        realisations: n,
        ..app::RunRequest::new(scenario, &label)
    };
    let bar = Cases(bar(quiet, n));
    let done = req.execute(&bar);
    bar.0.finish_and_clear();
    let app::RunOutcome::Realisations {
        dir: out,
        result: r,
        report,
    } = done?
    else {
        unreachable!("{n} realisations asked")
    };
    for c in r.summaries() {
        // The study.csv column, then the quantity in words with the unit it is printed in.
        for (column, label, scale, unit) in [
            ("max_peak_N", "largest force", 1e-3, "kN"),
            ("P_b_N", "P_b", 1e-3, "kN"),
            ("P_a_N", "P_a", 1e-3, "kN"),
            ("crater_depth_m", "crater depth", 1e2, "cm"),
            ("crater_diameter_m", "crater diameter", 1e2, "cm"),
            ("impact_duration_s", "impact duration", 1e3, "ms"),
            ("packing_fraction", "C0", 1.0, ""),
        ] {
            if let Some(st) = c.stat(column) {
                let with_unit = if unit.is_empty() {
                    label.to_string()
                } else {
                    format!("{label} ({unit})")
                };
                outln!("  {with_unit:<22} {}", st.scaled(scale).text(3));
            }
        }
        let f = &c.reached_plate;
        outln!("  reached the plate  {} of {}", f.k, f.n);
    }
    outln!(
        "{} realisations: {}, {} and {}",
        n,
        out.join("study.csv").display(),
        out.join("summary.csv").display(),
        report.display()
    );
    Ok(())
}

/// `sandbag paper --out DIR`: the built-in studies, then one report for all.
pub fn paper(
    out: &Path,
    jobs: Option<usize>,
    realisations: Option<String>,
    quiet: bool,
    cache: Option<PathBuf>,
    threads: Option<usize>,
) -> Result<()> {
    let bar = Cases(bar(quiet, 0));
    let all = std::sync::Mutex::new(runner::Split::default());
    let req = app::PaperRequest {
        out: out.to_path_buf(),
        jobs,
        realisations,
        cache,
        threads,
    };
    let r = req.execute(&bar, &|r, split| {
        print_summary(r);
        outln!(
            "study {}: {} cases; {}",
            r.name,
            r.rows.len(),
            out.join(&r.name).join("report.html").display()
        );
        outln!("paper: study {}: {}", r.name, split.text());
        all.lock().unwrap().add(split);
    });
    bar.0.finish_and_clear();
    let done = r?;
    outln!(
        "paper: {} and the studies' folders under {}; total wall time {:.1} s ({:.1} min); {}; peak memory {}",
        done.report.display(),
        out.display(),
        done.wall_s,
        done.wall_s / 60.0,
        all.lock().unwrap().text(),
        sandbag::bench::peak_rss_bytes()
            .map_or("unknown".into(), |b| format!("{:.0} MB", b as f64 / 1e6))
    );
    Ok(())
}
