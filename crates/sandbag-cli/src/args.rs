//! The command line's arguments: every command, option and its help text (clap).

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sandbag",
    version,
    about = "DEM of granular impact: how well a bed of grains cushions a falling body"
)]
pub struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Args, Clone)]
pub struct ScenarioArgs {
    /// A scenario file (TOML); its keys override the preset's.
    pub scenario: Option<PathBuf>,
    /// A built-in preset: paper (§3-5, default) or paper-validation (§2.2).
    #[arg(long)]
    pub preset: Option<String>,
    /// Override one key, e.g. --set bed.thickness=0.008 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

#[derive(Subcommand)]
pub enum Command {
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
        /// Write a VTK frame every EVERY seconds of simulated time into the run folder's vtk/
        /// (the folder of --out; sets output.vtk_interval).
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
        /// Prepare the bed afresh instead of reusing a cached one.
        #[arg(long)]
        no_cache: bool,
    },
    /// Continue an interrupted run from its folder's checkpoint; the result is bit-identical to
    /// an uninterrupted run.
    Resume {
        /// The run folder (holding scenario.toml and checkpoint.bin).
        dir: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a study: a base scenario and a sweep over scenario keys, one run folder per case,
    /// then study.csv, figures and report.html. Resumable: the same command continues an
    /// interrupted study. `sandbag study collect DIR` merges finished cases (e.g. from Slurm).
    #[command(
        args_conflicts_with_subcommands = true,
        subcommand_negates_reqs = true,
        disable_help_subcommand = true
    )]
    Study {
        #[command(subcommand)]
        collect: Option<StudyCollect>,
        /// A study file (TOML) or a built-in study: thickness, friction, packing, chains,
        /// sensitivity, impact-laws, stiffness.
        #[arg(required = false)]
        study: Option<String>,
        /// The study folder (default studies/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only this run: its index (0-based, what a Slurm array task passes) or its
        /// folder's name (case-002-r1: point 2, realisation 1; `--show` lists both).
        #[arg(long, value_name = "N|case-PPP[-rR]")]
        case: Option<String>,
        /// Cases run at once, the threads shared among them (default: one case per thread,
        /// measured 6 % faster than one case on 2 threads on a 2-core machine).
        #[arg(long)]
        jobs: Option<usize>,
        /// Write the study and a Slurm job-array script (task i runs case i) into this folder.
        #[arg(long, value_name = "DIR")]
        emit_slurm: Option<PathBuf>,
        /// No progress bar (a line per case still goes to stderr).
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
        /// The folder of the four studies (DIR/chains, DIR/thickness, ...) and the report.
        #[arg(long, default_value = "paper")]
        out: PathBuf,
        /// Bed realisations of every case, or "auto" (the built-in studies' own: "auto" up to
        /// 9 for thickness, 3 for the others).
        #[arg(long, value_name = "N|auto")]
        realisations: Option<String>,
        /// Cases run at once, the threads shared among them (default: one per thread).
        #[arg(long)]
        jobs: Option<usize>,
        /// No progress bar (a line per case still goes to stderr).
        #[arg(long)]
        quiet: bool,
        /// Do not use the shared bed cache (each study keeps its own under DIR/<study>/bed-cache).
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
        /// No progress bar.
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
        /// The coefficient of restitution to reach (paper: 0.8).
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
    Bench(BenchArgs),
    /// Measure how often the verdicts' 95 % intervals hold their truth: synthetic thickness
    /// studies with a known truth and our own realisations' noise, analysed by the study's
    /// code (the table of docs/validation.md), and the error rate of realisations = "auto".
    Coverage {
        /// Synthetic studies per N (1000 or more for the docs' table).
        #[arg(long, default_value_t = 1000)]
        draws: usize,
        /// Realisations per case, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "3,5,9")]
        n: Vec<usize>,
        /// The noise pool: quantity,thickness_m,case,value lines from a study's study.csv
        /// (tools/residual_pool.py); default the built-in pool of 270 realisations.
        #[arg(long)]
        pool: Option<PathBuf>,
        /// Seed of the draws.
        #[arg(long, default_value_t = 2016)]
        seed: u64,
        /// Also write the table as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// `sandbag bench`: what it measures.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// A LAMMPS/LIGGGHTS data file (atom_style granular) to use instead of building a bed.
    #[arg(long)]
    pub bed: Option<PathBuf>,
    /// Thickness of the built bed (m); the paper's H = 8 cm has about 28,000 grains.
    #[arg(long, default_value_t = 0.08)]
    pub thickness: f64,
    /// Timed steps per measurement.
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// Thread counts to measure, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads_list: Vec<usize>,
    /// Build the bed afresh instead of reusing a cached one.
    #[arg(long)]
    pub no_cache: bool,
    /// Also time this many steps of the impact (projectile 1 mm above the bed), on 2 threads.
    #[arg(long, default_value_t = 0)]
    pub impact_steps: u64,
    /// Instead: the scaling run, beds of about 7k, 28k, 110k and 440k grains (the bed cut
    /// to a narrower cylinder, or repeated side by side in wider ones), on the largest
    /// thread count of --threads-list.
    #[arg(long)]
    pub scaling: bool,
    /// Instead: the static bed with the DEM8 penetration test's material (E = 1 GPa, nu 0.2,
    /// rho 2500 kg/m^3, e 0.5, mu 0.3, dt 5e-7 s) at about 25,000 and 100,000 grains (the
    /// paper's grains, cut or repeated), each thread count of --threads-list: particle-steps/s
    /// and LAMMPS's million atom-steps/s per core, beside published figures.
    #[arg(long, conflicts_with = "scaling")]
    pub dem8: bool,
    /// The scaling run's rows to measure, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "7k,28k,110k,440k",
          value_parser = clap::builder::PossibleValuesParser::new(sandbag::bench::scaling::ROWS.map(|r| r.1)))]
    pub sizes: Vec<String>,
    /// Measure this many times, in turn, and report medians: the static bed's thread
    /// counts (1, 2, 1, 2, ...) or the scaling run's rows. This machine's speed drifts
    /// between minutes, and measurements taken in turn see the same drift.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub rounds: u32,
    /// Internal: measure the one row of --sizes once and print it as JSON (the scaling
    /// run measures each row in a process of its own, so that its peak memory is its own).
    #[arg(long, hide = true, requires = "scaling")]
    pub one_row: bool,
    /// The static bed with rolling resistance (the epsd2 model) of this coefficient, to
    /// measure its cost (default: none, the paper's law).
    #[arg(long, default_value_t = 0.0)]
    pub rolling_friction: f64,
    /// Sum the energy budget's losses in the force pass (as `output.energy_budget` does in a
    /// run), to measure its cost.
    #[arg(long)]
    pub energy_budget: bool,
    /// The grain-pair law's precision: f64 (the default) or f32 (an accuracy option for
    /// speed, as `run.law_precision`).
    #[arg(long, default_value = "f64", value_parser = clap::builder::PossibleValuesParser::new(dem::Precision::KEYS))]
    pub precision: String,
    /// The static bed (and the impact) in this STL container instead of the paper's
    /// cylinder and plate (as `container.mesh`, unplaced), to measure a mesh's cost.
    #[arg(long)]
    pub container_mesh: Option<PathBuf>,
}

/// `sandbag study collect DIR`.
#[derive(Subcommand)]
pub enum StudyCollect {
    /// Merge a study folder's finished runs (the tasks of a Slurm array, say) into study.csv,
    /// summary.csv, study.json, the figures and report.html; the runs not yet finished are
    /// named, and collecting again once they are gives the same files as a whole study.
    Collect {
        /// The study folder (holding study.toml).
        dir: PathBuf,
    },
}
