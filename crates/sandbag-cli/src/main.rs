//! The `sandbag` command line.

#[macro_use]
mod print;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use dem::DVec3;
use sandbag::bench;
use sandbag::setup::bed::BedSpec;
use sandbag::setup::lammps;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sandbag",
    version,
    about = "DEM of granular impact: how well a bed of grains cushions a falling body"
)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct ScenarioArgs {
    /// A scenario file (TOML); its keys override the preset's.
    scenario: Option<PathBuf>,
    /// A built-in preset: paper (§3-5, default) or paper-validation (§2.2).
    #[arg(long)]
    preset: Option<String>,
    /// Override one key, e.g. --set bed.thickness=0.008 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Run one impact: prepare (or reuse) the bed, drop the projectile, write the run folder.
    Run {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Output folder (default: a fresh runs/<preset>-NNN).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a non-empty output folder.
        #[arg(long)]
        force: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Prepare the bed afresh instead of reusing a cached one.
        #[arg(long)]
        no_cache: bool,
        /// Run the scenario on N bed realisations (seeds derived from run.seed) as a study of
        /// one case in the output folder: each run's folder under cases/, then study.csv,
        /// summary.csv (mean, 95 % interval, range) and report.html.
        #[arg(long, value_name = "N", default_value_t = 1)]
        realisations: usize,
        /// Contact snapshots: peak, P_a, P_b and/or times since release (s), comma separated
        /// (sets output.snapshots).
        #[arg(long, value_delimiter = ',', value_name = "WHEN")]
        snapshots: Vec<String>,
        /// Write a VTK frame every EVERY seconds of simulated time into DIR/vtk/ (sets
        /// output.vtk_interval).
        #[arg(long, value_name = "EVERY")]
        vtk: Option<String>,
    },
    /// Write the scenario's bed (prepared, cached or `bed.from`) as a LAMMPS/LIGGGHTS data file
    /// (atom_style granular: id type diameter density x y z).
    ExportBed {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// The data file to write.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite --out if it exists.
        #[arg(long)]
        force: bool,
        #[arg(long)]
        no_cache: bool,
    },
    /// Continue an interrupted run from its folder's checkpoint; the result is bit-identical to
    /// an uninterrupted run.
    Resume {
        /// The run folder (holding scenario.toml and checkpoint.bin).
        dir: PathBuf,
        #[arg(long)]
        quiet: bool,
    },
    /// Run a study: a base scenario and a sweep over scenario keys, one run folder per case,
    /// then study.csv, figures and report.html. Resumable: the same command continues an
    /// interrupted study. `sandbag study collect DIR` merges finished cases (e.g. from Slurm).
    Study {
        /// A study file (TOML) or a built-in study: thickness, friction, packing, chains,
        /// sensitivity, impact-laws; or `collect`.
        study: String,
        /// With `collect`: the study folder.
        dir: Option<PathBuf>,
        /// The study folder (default studies/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only this case (0-based), e.g. one task of a Slurm array.
        #[arg(long)]
        case: Option<usize>,
        /// Cases run at once, the threads shared among them (default: one case per thread,
        /// measured 6 % faster than one case on 2 threads on a 2-core machine).
        #[arg(long)]
        jobs: Option<usize>,
        /// Write the study and a Slurm job-array script (task i runs case i) into this folder.
        #[arg(long, value_name = "DIR")]
        emit_slurm: Option<PathBuf>,
        #[arg(long)]
        quiet: bool,
        /// Do not use the shared bed cache (the study keeps its own under DIR/bed-cache).
        #[arg(long)]
        no_cache: bool,
        /// Print the study and its cases, run nothing.
        #[arg(long)]
        show: bool,
        /// Bed realisations of every case (instead of the study file's `realisations`), or
        /// "auto": more realisations, cheapest cases first, while a comparison with the paper
        /// is undecided (up to the study's `max_realisations`, default 12).
        #[arg(long, value_name = "N|auto")]
        realisations: Option<String>,
    },
    /// The paper's §3-5 in one command: the chains, thickness, friction and packing studies,
    /// their runs in one queue, and one report (DIR/report.html) for all.
    Paper {
        #[arg(long, default_value = "paper")]
        out: PathBuf,
        /// Bed realisations of every case, or "auto" (the built-in studies' own: "auto" up to
        /// 9 for thickness, 3 for the others).
        #[arg(long, value_name = "N|auto")]
        realisations: Option<String>,
        /// As for `study`.
        #[arg(long)]
        jobs: Option<usize>,
        #[arg(long)]
        quiet: bool,
        #[arg(long)]
        no_cache: bool,
    },
    /// Measure the grains' angle of repose: heaps poured from a point source onto a rough
    /// base of fixed grains, at rest, their flank slope (DIR/repose.json, heaps.csv,
    /// profiles.csv, heap_profile.png/.svg). tan(theta_r) is the friction of the
    /// penetration law that `sandbag study impact-laws` compares with.
    Repose {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Output folder (default: repose/<preset>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Heaps, each with its own seed (derived from run.seed).
        #[arg(long, value_name = "N", default_value_t = 5)]
        realisations: usize,
        /// Grains poured into each heap.
        #[arg(long, default_value_t = sandbag::run::heap::HeapSpec::default().grains)]
        grains: usize,
        #[arg(long)]
        quiet: bool,
    },
    /// Print the fully resolved scenario with its derived values.
    Show {
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
    /// Find the damping A (paper eq. 1, seconds) giving a restitution for a grain pair.
    Calibrate {
        #[arg(long, default_value_t = 0.8)]
        restitution: f64,
        /// Grain diameter (m).
        #[arg(long, default_value_t = 4.5e-3)]
        diameter: f64,
        /// Impact speed of the calibration collision (m/s).
        #[arg(long, default_value_t = sandbag::REFERENCE_SPEED)]
        speed: f64,
        /// Time-step fraction of eq. (6).
        #[arg(long, default_value_t = 0.2)]
        alpha: f64,
    },
    /// Speed benchmark on a settled dense bed (particle-steps per second, stages, memory).
    Bench {
        /// A LAMMPS/LIGGGHTS data file (atom_style granular) to use instead of building a bed.
        #[arg(long)]
        bed: Option<PathBuf>,
        /// Thickness of the built bed (m); the paper's H = 8 cm has about 28,000 grains.
        #[arg(long, default_value_t = 0.08)]
        thickness: f64,
        /// Timed steps per measurement.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Thread counts to measure, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads_list: Vec<usize>,
        /// Build the bed afresh instead of reusing a cached one.
        #[arg(long)]
        no_cache: bool,
        /// Also time this many steps of the impact (projectile 1 mm above the bed), on 2 threads.
        #[arg(long, default_value_t = 0)]
        impact_steps: u64,
        /// Instead: the scaling run, beds of about 7k, 28k, 110k and 440k grains (the bed cut
        /// to a narrower cylinder, or repeated side by side in wider ones), on the largest
        /// thread count of --threads-list.
        #[arg(long)]
        scaling: bool,
        /// The scaling run's rows to measure, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "7k,28k,110k,440k",
              value_parser = clap::builder::PossibleValuesParser::new(SCALING_ROWS.map(|r| r.1)))]
        sizes: Vec<String>,
        /// Measure this many times, in turn, and report medians: the static bed's thread
        /// counts (1, 2, 1, 2, ...) or the scaling run's rows. This machine's speed drifts
        /// between minutes, and measurements taken in turn see the same drift.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
        rounds: u32,
        /// Internal: measure the one row of --sizes once and print it as JSON (the scaling
        /// run measures each row in a process of its own, so that its peak memory is its own).
        #[arg(long, hide = true, requires = "scaling")]
        one_row: bool,
        /// The static bed with rolling resistance (the epsd2 model) of this coefficient, to
        /// measure its cost (default: none, the paper's law).
        #[arg(long, default_value_t = 0.0)]
        rolling_friction: f64,
    },
}

/// The scaling run's rows: the source bed's container radius times this, and the row's name.
const SCALING_ROWS: [(f64, &str); 4] = [(0.5, "7k"), (1.0, "28k"), (2.0, "110k"), (4.0, "440k")];

mod repose;
mod run;
mod study;

/// Exit code for usage and input errors.
pub const EXIT_INPUT: i32 = 2;
/// Exit code for a run stopped by Ctrl-C or SIGTERM.
pub const EXIT_INTERRUPTED: i32 = 130;

fn main() {
    one_heap();
    let cli = Cli::parse();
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
                run::run(&scenario, out, force, quiet, no_cache)
            } else {
                study::realisations(&scenario, out, realisations, quiet, no_cache)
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
            study,
            dir,
            out,
            case,
            jobs,
            emit_slurm,
            quiet,
            no_cache,
            show,
            realisations,
        } => {
            if study == "collect" {
                match dir {
                    Some(d) => study::collect(&d),
                    None => Err(anyhow::anyhow!("usage: sandbag study collect DIR")),
                }
            } else if let Some(d) = dir {
                Err(anyhow::anyhow!(
                    "unexpected argument {}: a study takes its folder with --out",
                    d.display()
                ))
            } else {
                study::main(study::StudyArgs {
                    study,
                    out,
                    case,
                    jobs: jobs.unwrap_or_else(rayon::current_num_threads),
                    emit_slurm,
                    quiet,
                    no_cache,
                    show,
                    realisations,
                })
            }
        }
        Command::Paper {
            out,
            realisations,
            jobs,
            quiet,
            no_cache,
        } => study::paper(
            &out,
            jobs.unwrap_or_else(rayon::current_num_threads),
            realisations,
            quiet,
            no_cache,
        ),
        Command::Resume { dir, quiet } => run::resume(&dir, quiet),
        Command::ExportBed {
            scenario,
            out,
            force,
            no_cache,
        } => run::export_bed(&scenario, &out, force, no_cache),
        Command::Calibrate {
            restitution,
            diameter,
            speed,
            alpha,
        } => dem::cancel::scope(run::signal_flag(), || {
            calibrate(restitution, diameter, speed, alpha)
        }),
        Command::Bench {
            bed,
            thickness,
            steps,
            threads_list,
            no_cache,
            impact_steps,
            scaling,
            sizes,
            rounds,
            one_row,
            rolling_friction,
        } => check_bench(
            thickness,
            steps,
            &threads_list,
            impact_steps,
            rounds,
            rolling_friction,
        )
        .and_then(|()| {
            if scaling {
                let rows = ScalingRows {
                    sizes,
                    rounds,
                    steps,
                    threads: threads_list.iter().copied().max().unwrap_or(1),
                };
                if one_row {
                    scaling_row(bed, thickness, no_cache, &rows)
                } else {
                    run_scaling(bed, thickness, no_cache, &rows)
                }
            } else {
                let plan = BenchPlan {
                    steps,
                    threads: threads_list,
                    impact_steps,
                    rounds,
                    rolling_friction,
                };
                run_bench(bed, thickness, no_cache, &plan)
            }
        }),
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

/// A command-line value checked as the scenario key it stands for: the message names the
/// option, then the key and what is valid.
fn as_key(option: &str, key: &str, value: f64) -> Result<()> {
    sandbag::setup::scenario::Scenario::paper()
        .with_sets(&[format!("{key}={value:?}")])
        .map(|_| ())
        .map_err(|e| anyhow::Error::new(sandbag::Error::Input(format!("{option}: {e}"))))
}

/// A count within [lo, hi].
fn in_range(option: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        bail!(sandbag::Error::Input(format!(
            "{option} = {value}: must be {lo} to {hi}"
        )))
    }
}

/// The most steps, rounds and thread counts a benchmark takes.
const MAX_BENCH_STEPS: u64 = 10_000_000;
const MAX_BENCH_ROUNDS: u64 = 100;
const MAX_THREAD_COUNTS: usize = 64;

fn check_bench(
    thickness: f64,
    steps: u64,
    threads: &[usize],
    impact_steps: u64,
    rounds: u32,
    rolling_friction: f64,
) -> Result<()> {
    as_key("--thickness", "bed.thickness", thickness)?;
    if thickness <= 0.0 {
        bail!(sandbag::Error::Input(format!(
            "--thickness = {thickness:?}: the benchmark needs a bed (> 0)"
        )));
    }
    as_key(
        "--rolling-friction",
        "material.rolling_friction",
        rolling_friction,
    )?;
    in_range("--steps", steps, 1, MAX_BENCH_STEPS)?;
    in_range("--impact-steps", impact_steps, 0, MAX_BENCH_STEPS)?;
    in_range("--rounds", rounds.into(), 1, MAX_BENCH_ROUNDS)?;
    if threads.is_empty() || threads.len() > MAX_THREAD_COUNTS {
        bail!(sandbag::Error::Input(format!(
            "--threads-list: {} values, must be 1 to {MAX_THREAD_COUNTS}",
            threads.len()
        )));
    }
    for &t in threads {
        in_range(
            "--threads-list",
            t as u64,
            1,
            sandbag::setup::scenario::MAX_THREADS as u64,
        )?;
    }
    Ok(())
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

fn load_data_bed(path: &std::path::Path) -> Result<(Vec<DVec3>, Vec<f64>)> {
    let d = lammps::read_file(path, &sandbag::setup::scenario::memory_for)
        .map_err(|e| anyhow::anyhow!("--bed: {e}"))?;
    Ok((
        d.pos.iter().map(|p| DVec3::from_array(*p)).collect(),
        d.diameter.iter().map(|d| 0.5 * d).collect(),
    ))
}

/// The grains of the benchmark bed: a data file, or the paper's bed of `thickness` (cached).
fn bench_bed(
    data: &Option<PathBuf>,
    spec: &BedSpec,
    no_cache: bool,
) -> Result<(Vec<DVec3>, Vec<f64>)> {
    match data {
        Some(p) => load_data_bed(p),
        None => {
            let hooks = sandbag::pipeline::Hooks::plain(run::signal_flag());
            // On a thread of the pool (see `sandbag::pipeline::run`).
            let (b, _) = rayon::scope(|_| {
                sandbag::pipeline::bed_for(
                    spec,
                    (!no_cache)
                        .then(sandbag::setup::cache::cache_dir)
                        .as_deref(),
                    &hooks,
                )
            })?;
            Ok((
                b.pos.iter().map(|p| DVec3::from_array(*p)).collect(),
                b.radius,
            ))
        }
    }
}

/// Which rows of the scaling run, and how many times each.
struct ScalingRows {
    sizes: Vec<String>,
    rounds: u32,
    /// Timed steps per row, at least.
    steps: u64,
    threads: usize,
}

/// One measurement of one row of the scaling run.
struct ScalingRow {
    particles: usize,
    pps: f64,
    ns: f64,
    forces: f64,
    gather: f64,
    rss: f64,
    engine: f64,
    /// `bench::stream_probe` at this row's size.
    stream: f64,
}

/// One malloc heap for all threads (glibc's `M_ARENA_MAX`), set before any thread starts. With
/// one heap per thread (glibc's default), memory one thread frees (the rebuilds' scratch,
/// made on the pool's threads) is kept for that thread and the process's peak grows with it:
/// the 415k scaling row on 2 threads peaked at 871-980 bytes per grain, with one heap at
/// 823-831. The engine allocates only in its rebuilds, where one heap measured no slower
/// (impact on 2 threads, 6000 steps, 3 interleaved pairs: neighbour stage 0.651-0.671 s
/// against 0.657-0.667).
fn one_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a parameter of glibc's allocator; called before any other
    // thread exists.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}

/// The scaling row `factor` (the source bed's container radius times it) measured once.
fn measure_row(
    (pos, rad): (&[DVec3], &[f64]),
    spec0: &BedSpec,
    factor: f64,
    rows: &ScalingRows,
) -> Result<ScalingRow> {
    let (t, rc) = (rows.threads, spec0.container_radius);
    let r = rc * factor;
    let (p, q) = if factor <= 1.0 {
        pos.iter()
            .zip(rad)
            .filter(|(p, r0)| p.x.hypot(p.y) <= r - *r0)
            .map(|(p, r0)| (*p, *r0))
            .unzip()
    } else {
        bench::tiled_bed(pos, rad, rc, spec0.d_max, r)
    };
    let spec = BedSpec {
        container_radius: r,
        ..spec0.clone()
    };
    // At least 3e7 particle-steps per row, so that small beds are timed long enough.
    let n_steps = rows
        .steps
        .max((3.0e7 / p.len().max(1) as f64).ceil() as u64);
    let res = bench::static_bed(&spec, &p, &q, t, 200, n_steps)?;
    let ns = 1e9 / res.particle_steps_per_second * t as f64;
    // Stage shares of the wall time, in ns per particle-step as the total.
    let total = res.stages.total().as_secs_f64().max(1e-300);
    let part = |d: std::time::Duration| ns * d.as_secs_f64() / total;
    Ok(ScalingRow {
        particles: res.particles,
        pps: res.particle_steps_per_second,
        ns,
        forces: part(res.stages.forces),
        gather: part(res.stages.gather + res.stages.integrate),
        rss: bench::peak_rss_bytes().map_or(f64::NAN, |b| b as f64 / res.particles as f64),
        engine: res.engine_bytes as f64 / res.particles as f64,
        stream: f64::NAN,
    })
}

/// The factor of the row named `label`.
fn row_factor(label: &str) -> Result<f64> {
    SCALING_ROWS
        .iter()
        .find(|r| r.1 == label)
        .map(|r| r.0)
        .with_context(|| format!("--sizes = {label} is not a row of the scaling run"))
}

/// `bench --scaling --one-row`: one row measured once, printed as one line of JSON.
fn scaling_row(
    data: Option<PathBuf>,
    thickness: f64,
    no_cache: bool,
    rows: &ScalingRows,
) -> Result<()> {
    let spec0 = BedSpec::paper(thickness);
    let [label] = rows.sizes.as_slice() else {
        bail!(
            "--one-row measures one row: --sizes = {}",
            rows.sizes.join(",")
        );
    };
    let (pos, rad) = bench_bed(&data, &spec0, no_cache)?;
    let m = measure_row((&pos, &rad), &spec0, row_factor(label)?, rows)?;
    let json = serde_json::json!({
        "particles": m.particles, "pps": m.pps, "ns": m.ns, "forces": m.forces,
        "gather": m.gather, "rss": m.rss, "engine": m.engine,
    });
    outln!("{json}");
    Ok(())
}

/// One row measured in a process of its own (this program, `--one-row`): the peak resident
/// memory it reports is that row's alone. Measured in one process, after the smaller rows
/// the allocator's state raised the 415k row's peak to 967 bytes per grain on 1 thread and
/// 987-1108 on 2, against 851-871 for that row alone.
fn row_in_own_process(
    label: &str,
    bed: &std::path::Path,
    rows: &ScalingRows,
) -> Result<ScalingRow> {
    let out = std::process::Command::new(std::env::current_exe()?)
        .args(["bench", "--scaling", "--one-row", "--sizes", label])
        .args(["--steps", &rows.steps.to_string()])
        .args(["--threads-list", &rows.threads.to_string()])
        .arg("--bed")
        .arg(bed)
        .stderr(std::process::Stdio::inherit())
        .output()
        .context("starting the row's process")?;
    if !out.status.success() {
        bail!("the scaling run's {label} row failed ({})", out.status);
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = text
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .with_context(|| format!("the {label} row's process printed no row: {text}"))?;
    let num = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    Ok(ScalingRow {
        particles: v["particles"].as_u64().unwrap_or(0) as usize,
        pps: num("pps"),
        ns: num("ns"),
        forces: num("forces"),
        gather: num("gather"),
        rss: num("rss"),
        engine: num("engine"),
        stream: f64::NAN,
    })
}

fn run_scaling(
    data: Option<PathBuf>,
    thickness: f64,
    no_cache: bool,
    rows: &ScalingRows,
) -> Result<()> {
    let spec0 = BedSpec::paper(thickness);
    let (pos, rad) = bench_bed(&data, &spec0, no_cache)?;
    let (t, rc) = (rows.threads, spec0.container_radius);
    outln!(
        "scaling: {} threads, at least {} timed steps and 3e7 particle-steps per row after 200 warm-up steps, {} round(s), each row in a process of its own; source bed {} grains in R = {} m",
        t,
        rows.steps,
        rows.rounds,
        pos.len(),
        rc
    );
    let chosen: Vec<(f64, &str)> = SCALING_ROWS
        .into_iter()
        .filter(|(_, l)| rows.sizes.iter().any(|s| s == l))
        .collect();
    // The rows' processes read the source bed from a data file: the one given, else this
    // one's bed written out (the cached bed, or the one just built for --no-cache).
    let written = match &data {
        Some(_) => None,
        None => {
            let f =
                std::env::temp_dir().join(format!("sandbag-scaling-{}.data", std::process::id()));
            let p: Vec<[f64; 3]> = pos.iter().map(|p| p.to_array()).collect();
            let d: Vec<f64> = rad.iter().map(|r| 2.0 * r).collect();
            let title = "sandbag bench --scaling source bed";
            std::fs::write(&f, lammps::write(&p, &d, spec0.material.density, title))
                .with_context(|| format!("writing {}", f.display()))?;
            Some(TempFile(f))
        }
    };
    let bed_file = data
        .as_deref()
        .unwrap_or_else(|| &written.as_ref().expect("written").0);
    let mut runs: Vec<Vec<ScalingRow>> = chosen.iter().map(|_| Vec::new()).collect();
    for round in 1..=rows.rounds {
        for (k, &(_, label)) in chosen.iter().enumerate() {
            let m = row_in_own_process(label, bed_file, rows)?;
            if rows.rounds > 1 {
                errln!(
                    "round {round}/{}: {label} {:.1} ns/p-step",
                    rows.rounds,
                    m.ns
                );
            }
            runs[k].push(m);
        }
    }
    // The stream passes, in this process.
    for _ in 0..rows.rounds {
        for ms in &mut runs {
            let grains = ms[0].particles;
            let slot = ms
                .iter_mut()
                .find(|m| m.stream.is_nan())
                .expect("one per round");
            slot.stream = bench::stream_probe(grains, t)?;
        }
    }
    outln!(
        "{:>9} {:>8} {:>12} {:>10} {:>8} {:>8} {:>8} {:>12} {:>12}",
        "grains",
        "R (m)",
        "p-steps/s",
        "ns/p-step",
        "forces",
        "gather",
        "stream",
        "RSS B/grain",
        "engine B/gr"
    );
    let mut base = None;
    let mut stream_base = None;
    for ((factor, label), ms) in chosen.iter().zip(&runs) {
        // The median round by cost, its stages with it.
        let m = &ms[median_by(ms, |m| m.ns)];
        let spread = if ms.len() > 1 {
            let (lo, hi) = range_of(ms.iter().map(|m| m.ns));
            format!(", rounds {lo:.1}-{hi:.1}")
        } else {
            String::new()
        };
        let b = *base.get_or_insert(m.ns);
        let stream = ms[median_by(ms, |m| m.stream)].stream;
        let sb = *stream_base.get_or_insert(stream);
        outln!(
            "{:>9} {:>8.4} {:>12.3e} {:>10.1} {:>8.1} {:>8.1} {:>8.1} {:>12.0} {:>12.0}   ({label}; {:.2}x the first row's cost per particle-step, thread-seconds, the stream pass {:.2}x{spread})",
            m.particles,
            rc * factor,
            m.pps,
            m.ns,
            m.forces,
            m.gather,
            stream,
            ms.iter().map(|m| m.rss).fold(f64::NAN, f64::max),
            m.engine,
            m.ns / b,
            stream / sb
        );
    }
    outln!(
        "forces: the force pass (gravity, walls, grain pairs); gather: the sums and the kicks and drift; both in ns per particle-step.\nstream: ns per grain of a pass that streams the gather's per-grain arrays for as many grains (not its crossing slots) and does none of its physics: the machine's own cost of that traffic at that size (median of the rounds).\nRSS B/grain: the peak resident memory (VmHWM) of the row's process (each row runs in a process of its own) over its grain count, the largest of the rounds."
    );
    Ok(())
}

/// What the static bench measures.
struct BenchPlan {
    steps: u64,
    threads: Vec<usize>,
    impact_steps: u64,
    rounds: u32,
    rolling_friction: f64,
}

/// The median of `values` (the upper one of an even count, by `key`), its index.
fn median_by<T>(values: &[T], key: impl Fn(&T) -> f64) -> usize {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| key(&values[a]).total_cmp(&key(&values[b])));
    order[values.len() / 2]
}

/// The smallest and the largest of `values`.
fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn run_bench(
    data: Option<PathBuf>,
    thickness: f64,
    no_cache: bool,
    plan: &BenchPlan,
) -> Result<()> {
    let BenchPlan {
        steps,
        ref threads,
        impact_steps,
        rounds,
        rolling_friction,
    } = *plan;
    let mut spec = BedSpec::paper(thickness);
    if !(rolling_friction >= 0.0 && rolling_friction <= 1.0) {
        bail!("--rolling-friction = {rolling_friction}: must lie in [0, 1]");
    }
    if rolling_friction > 0.0 {
        spec.rolling = dem::Rolling::Epsd2(dem::contact::Epsd2 {
            mu_r: rolling_friction,
        });
    }
    // The bed is the paper's (cached), whatever the law measured on it.
    let (pos, rad) = bench_bed(&data, &BedSpec::paper(thickness), no_cache)?;
    outln!(
        "bench: static bed, {} grains, dt = {:.4e} s, skin = {} m, {} timed steps{}",
        pos.len(),
        spec.dt()?,
        spec.skin,
        steps,
        if rounds > 1 {
            format!(", {rounds} rounds of the thread counts in turn (medians)")
        } else {
            String::new()
        }
    );
    let mut runs: Vec<Vec<bench::BenchResult>> = threads.iter().map(|_| Vec::new()).collect();
    for round in 1..=rounds {
        for (k, &t) in threads.iter().enumerate() {
            let r = bench::static_bed(&spec, &pos, &rad, t, 200, steps)?;
            if rounds > 1 {
                errln!(
                    "round {round}/{rounds}: {t} threads {:.3e} particle-steps/s",
                    r.particle_steps_per_second
                );
            }
            runs[k].push(r);
        }
    }
    let runs_pps: Vec<Vec<f64>> = runs
        .iter()
        .map(|rs| rs.iter().map(|r| r.particle_steps_per_second).collect())
        .collect();
    let mut results = Vec::new();
    for (&t, mut rs) in threads.iter().zip(runs) {
        // The median by cost per particle-step, its stages with it.
        let m = median_by(&rs, |r| 1.0 / r.particle_steps_per_second);
        let spread = (rs.len() > 1).then(|| {
            let (lo, hi) = range_of(rs.iter().map(|r| r.particle_steps_per_second));
            format!("rounds {lo:.3e}-{hi:.3e}, ")
        });
        let r = rs.swap_remove(m);
        outln!(
            "\nthreads = {t}: {:.3e} particle-steps/s ({:.1} ns of wall time per particle-step), {} listed pairs ({:.2} per grain), {} touching ({:.2} per grain)",
            r.particle_steps_per_second,
            1e9 / r.particle_steps_per_second,
            r.listed_pairs,
            r.listed_pairs as f64 / r.particles as f64,
            r.touching_pairs,
            r.touching_pairs as f64 / r.particles as f64
        );
        if let Some(spread) = spread {
            outln!("{spread}the median's stages:");
        }
        out!("{}", r.stages.report());
        results.push(r);
    }
    let mut impact = None;
    if impact_steps > 0 {
        let r = bench::impact(&spec, &pos, &rad, 2, impact_steps)?;
        outln!(
            "\nimpact, threads = 2: {:.3e} particle-steps/s over {} steps (projectile 1 mm above the bed at {:.4} m/s)",
            r.particle_steps_per_second,
            r.steps,
            (25.0 + 2.0 * spec.gravity * 0.299f64).sqrt()
        );
        out!("{}", r.stages.report());
        impact = Some(r);
    }
    let peak = bench::peak_rss_bytes();
    if let Some(p) = peak {
        outln!(
            "\npeak memory (VmHWM): {:.1} MiB, {:.0} bytes per grain (process total)",
            p as f64 / 1048576.0,
            p as f64 / pos.len().max(1) as f64
        );
    }
    if let Some(r) = results.first() {
        outln!(
            "engine arrays: {:.0} bytes per grain",
            r.engine_bytes as f64 / r.particles.max(1) as f64
        );
    }
    if results.len() >= 2 {
        // Each round's two counts ran one after the other, in the same minute of the
        // machine's drift.
        let per_round = if rounds > 1 {
            let r: Vec<String> = (0..rounds as usize)
                .map(|k| {
                    let (a, b) = (&runs_pps[0][k], &runs_pps[1][k]);
                    format!("{:.2}", b / a)
                })
                .collect();
            format!(" (the medians' ratio; round by round {})", r.join(", "))
        } else {
            String::new()
        };
        outln!(
            "speedup {} -> {} threads: {:.2}x{per_round}",
            results[0].threads,
            results[1].threads,
            results[1].particle_steps_per_second / results[0].particle_steps_per_second
        );
    }
    let pps = |t: usize| {
        results
            .iter()
            .find(|r| r.threads == t)
            .map_or(0.0, |r| r.particle_steps_per_second)
    };
    outln!(
        "sandbag_pps static_1={:.4e} static_2={:.4e} impact_2={:.4e}",
        pps(1),
        pps(2),
        impact.as_ref().map_or(0.0, |r| r.particle_steps_per_second)
    );
    Ok(())
}

/// A file removed when dropped.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
