//! The `sandbag` command line.

#[macro_use]
mod print;

use anyhow::Result;
use args::{Cli, Command};
use clap::Parser;
use std::path::PathBuf;

pub use args::ScenarioArgs;

mod args;
mod repose;
mod run;
mod study;

/// Exit code for usage and input errors.
pub const EXIT_INPUT: i32 = 2;
/// Exit code for a run stopped by Ctrl-C or SIGTERM.
pub const EXIT_INTERRUPTED: i32 = 130;

fn main() {
    sandbag::app::one_heap();
    // clap's own printing of --help and --version ignores a failed write (exit 0 into a
    // full disk): they are printed here as every other output is.
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            use std::io::IsTerminal;
            if std::io::stdout().is_terminal() {
                out!("{}", e.render().ansi());
            } else {
                out!("{}", e.render());
            }
            std::process::exit(0);
        }
        Err(e) => e.exit(),
    };
    let threads = cli.threads;
    if let Some(n) = cli.threads {
        let max = sandbag::setup::scenario::MAX_THREADS;
        if n == 0 || n > max {
            errln!("error: --threads = {n} is invalid: must be 1 to {max}");
            std::process::exit(2);
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .expect("global pool set once");
    }
    let r = match cli.command {
        Command::Run {
            mut scenario,
            out,
            force,
            quiet,
            no_cache,
            realisations,
            snapshots,
            vtk,
        } => {
            if !snapshots.is_empty() {
                let list: Vec<String> = snapshots
                    .iter()
                    .map(|t| format!("{:?}", t.trim()))
                    .collect();
                scenario
                    .sets
                    .push(format!("output.snapshots=[{}]", list.join(",")));
            }
            if let Some(v) = vtk {
                scenario.sets.push(format!("output.vtk_interval={v}"));
            }
            if realisations == 1 {
                run::run(&scenario, out, force, quiet, cache(no_cache), threads)
            } else {
                let c = cache(no_cache);
                study::realisations(&scenario, out, realisations, quiet, c, threads)
            }
        }
        // `show` calibrates the damping (seconds for extreme values): Ctrl-C ends it.
        Command::Show { scenario } => {
            dem::cancel::scope(run::signal_flag(), || run::show(&scenario))
        }
        Command::Repose {
            scenario,
            out,
            realisations,
            grains,
            quiet,
        } => repose::main(&scenario, out, realisations, grains, quiet),
        Command::Study {
            collect: Some(args::StudyCollect::Collect { dir }),
            ..
        } => study::collect(&dir, threads),
        Command::Study {
            collect: None,
            study,
            out,
            case,
            jobs,
            emit_slurm,
            quiet,
            no_cache,
            show,
            realisations,
        } => match study {
            None => Err(sandbag::Error::Input(
                "sandbag study: give a study (a file, or thickness, friction, packing, chains, sensitivity, impact-laws), or `collect DIR`".into(),
            )
            .into()),
            Some(study) => study::main(study::StudyArgs {
            study,
            out,
            case,
            jobs,
            emit_slurm,
            quiet,
            cache: cache(no_cache),
            threads,
            show,
            realisations,
        }),
        },
        Command::Paper {
            out,
            realisations,
            jobs,
            quiet,
            no_cache,
        } => study::paper(&out, jobs, realisations, quiet, cache(no_cache), threads),
        Command::Resume { dir, quiet } => run::resume(&dir, quiet, threads),
        Command::ExportBed {
            scenario,
            out,
            force,
            no_cache,
        } => run::export_bed(&scenario, &out, force, cache(no_cache), threads),
        Command::Calibrate {
            restitution,
            diameter,
            speed,
            alpha,
        } => dem::cancel::scope(run::signal_flag(), || {
            calibrate(restitution, diameter, speed, alpha)
        }),
        Command::Bench(b) => bench(b),
        Command::Coverage {
            draws,
            n,
            pool,
            seed,
            json,
        } => coverage(draws, &n, pool.as_deref(), seed, json.as_deref()),
    };
    if let Err(e) = r {
        // Every error of the experiment says what it is (`sandbag::Error::exit_code`); the
        // command line's own (usage) are input errors.
        let code = e
            .downcast_ref::<sandbag::Error>()
            .map_or(EXIT_INPUT, sandbag::Error::exit_code);
        match code {
            EXIT_INTERRUPTED => errln!("interrupted: {e:#}"),
            _ => errln!("error: {e:#}"),
        }
        std::process::exit(code);
    }
}

/// `sandbag coverage`: the coverage table and the auto rule's error rate, printed in Markdown.
fn coverage(
    draws: usize,
    ns: &[usize],
    pool: Option<&std::path::Path>,
    seed: u64,
    json: Option<&std::path::Path>,
) -> Result<()> {
    use sandbag::study::coverage::{Pool, measure};
    if !(1..=1_000_000).contains(&draws) {
        anyhow::bail!("--draws = {draws} is invalid: must be 1 to 1000000");
    }
    if let Some(n) = ns.iter().find(|n| !(2..=100).contains(*n)) {
        anyhow::bail!("--n = {n} is invalid: realisations per case must be 2 to 100");
    }
    let pool = match pool {
        Some(p) => {
            // A regular file of a sane size only: a FIFO would block, /dev/zero never end.
            let text = sandbag::files::read_input_text(p, 256 << 20)
                .map_err(|e| anyhow::anyhow!("--pool = {} is invalid: {e}", p.display()))?;
            Pool::parse(&text, &p.display().to_string()).map_err(|e| anyhow::anyhow!(e))?
        }
        None => Pool::builtin(),
    };
    let c = measure(&pool, draws, ns, seed);
    outln!("{}", c.markdown());
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&c).expect("the table serialises");
        sandbag::files::write_atomic(path, text.as_bytes()).map_err(sandbag::Error::io(path))?;
    }
    Ok(())
}

/// `sandbag bench`: the options checked, then the static table or the scaling run.
fn bench(b: args::BenchArgs) -> Result<()> {
    let args::BenchArgs {
        bed,
        thickness,
        steps,
        threads_list,
        no_cache,
        impact_steps,
        scaling,
        dem8,
        sizes,
        rounds,
        one_row,
        rolling_friction,
        energy_budget,
        precision,
        container_mesh,
    } = b;
    let asked = sandbag::bench::Asked {
        thickness,
        steps,
        threads: &threads_list,
        impact_steps,
        rounds,
        rolling_friction,
    };
    let cache = cache(no_cache);
    let source = sandbag::bench::Source {
        data: bed.as_deref(),
        cache: cache.as_deref(),
        stop: run::signal_flag(),
    };
    sandbag::bench::check(&asked)
        .and_then(|()| {
            if dem8 {
                let plan = sandbag::bench::dem8::Plan {
                    thickness,
                    steps,
                    threads: threads_list.clone(),
                    rounds,
                };
                sandbag::bench::dem8::run(&source, &plan, &Printed)
            } else if scaling {
                let rows = sandbag::bench::scaling::Rows {
                    thickness,
                    sizes,
                    rounds,
                    steps,
                    threads: threads_list.iter().copied().max().unwrap_or(1),
                };
                if one_row {
                    sandbag::bench::scaling::one_row(&source, &rows, &Printed)
                } else {
                    let exe = std::env::current_exe()
                        .map_err(sandbag::Error::io("the sandbag binary"))?;
                    sandbag::bench::scaling::run(&source, &rows, &exe, &Printed)
                }
            } else {
                let plan = sandbag::bench::table::Plan {
                    thickness,
                    steps,
                    threads: threads_list,
                    impact_steps,
                    rounds,
                    rolling_friction,
                    options: sandbag::bench::StepOptions {
                        energy_budget,
                        precision: dem::Precision::from_key(&precision)
                            .expect("clap checked the key"),
                    },
                    container_mesh,
                };
                sandbag::bench::table::run(&source, &plan, &Printed)
            }
        })
        .map_err(Into::into)
}

/// The user's bed cache, unless `--no-cache`.
fn cache(no_cache: bool) -> Option<PathBuf> {
    if !no_cache && let Some(w) = sandbag::setup::cache::cache_dir_warning() {
        errln!("{w}");
    }
    (!no_cache).then(sandbag::setup::cache::cache_dir)
}

fn calibrate(e: f64, d: f64, v: f64, alpha: f64) -> Result<()> {
    let c = sandbag::setup::calibration::calibrate(e, d, v, alpha)?;
    outln!(
        "A = {:.6e} s  (paper convention F_n = K_n x^1.5 + A K_n x^0.5 dx/dt; Brilliantov A' = A/1.5 = {:.6e} s)",
        c.damping_a_s,
        c.damping_brilliantov_s
    );
    outln!(
        "pair d = {d} m at {v} m/s, dt = {:.4e} s: simulated e = {:.6}, contact {:.2} us, peak {:.3} N",
        c.dt_s,
        c.restitution_simulated,
        c.contact_time_s * 1e6,
        c.peak_force_n
    );
    outln!("Padé e at the same speed: {:.6}", c.restitution_pade);
    Ok(())
}

/// Where the benchmarks print: their table to stdout, progress lines to stderr.
struct Printed;

impl sandbag::bench::Print for Printed {
    fn out(&self, text: &str) {
        out!("{text}");
    }
    fn note(&self, line: &str) {
        errln!("{line}");
    }
}
