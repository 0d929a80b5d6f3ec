//! `sandbag run`, `sandbag resume`, `sandbag show`, `sandbag export-bed`: argument handling,
//! the progress bar and what is printed; the run itself is `sandbag::pipeline`.

use crate::ScenarioArgs;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use sandbag::app;
use sandbag::output::run_folder;
use sandbag::pipeline::RunReport;
use sandbag::run::drop;
use sandbag::setup::scenario::Scenario;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub fn resolve(a: &ScenarioArgs) -> Result<(Scenario, String)> {
    Ok(sandbag::app::scenario(
        a.preset.as_deref(),
        a.scenario.as_deref(),
        &a.sets,
    )?)
}

pub fn show(a: &ScenarioArgs) -> Result<()> {
    let (s, _) = resolve(a)?;
    // Every key, with its unit and meaning (docs/keys.md); still a scenario file.
    out!(
        "{}",
        sandbag::setup::keys::annotated(&run_folder::scenario_text(&s))
    );
    out!("{}", sandbag::setup::derived::text(&s)?);
    Ok(())
}

pub fn run(
    a: &ScenarioArgs,
    out: Option<PathBuf>,
    force: bool,
    quiet: bool,
    cache: Option<PathBuf>,
    threads: Option<usize>,
) -> Result<()> {
    let (scenario, label) = resolve(a)?;
    let req = app::RunRequest {
        out,
        force,
        cache,
        threads,
        ..app::RunRequest::new(scenario, &label)
    };
    let ui = Ui::new(quiet);
    let r = req.execute(&ui);
    ui.bar.finish_and_clear();
    match r? {
        app::RunOutcome::Run { dir, report } => finish(&dir, report),
        app::RunOutcome::Realisations { .. } => unreachable!("one realisation asked"),
    }
}

/// `sandbag resume DIR`: continue a drop from DIR/checkpoint.bin.
pub fn resume(dir: &Path, quiet: bool, threads: Option<usize>) -> Result<()> {
    let ui = Ui::new(quiet);
    let req = app::ResumeRequest {
        dir: dir.to_path_buf(),
        threads,
    };
    let r = req.execute(&ui);
    ui.bar.finish_and_clear();
    finish(dir, r?.1)
}

/// Print what a run gave (the peaks, the speed, the stage table); a diverged run is an error
/// (exit 3) after that.
fn finish(dir: &Path, report: RunReport) -> Result<()> {
    let (sum, r) = (&report.summary, &report.result);
    outln!(
        "peak bottom force {:.4} kN at {:.3} ms; contact at {:.3} ms; crater depth {:.4} m, {}; {}",
        sum.peak_bottom_force_n / 1e3,
        sum.peak_time_s * 1e3,
        r.contact_time_s * 1e3,
        r.crater_depth_m,
        r.crater_rim
            .map_or("no rim inside the container".into(), |x| format!(
                "diameter {:.4} m rim to rim",
                2.0 * x.radius_m
            )),
        r.end_reason
    );
    for p in &r.peaks {
        // On the bare plate the projectile presses into it: an overlap, not a height.
        let where_ = if p.projectile_bottom_m >= 0.0 {
            format!(
                "projectile bottom {:.4} m above the plate",
                p.projectile_bottom_m
            )
        } else {
            format!(
                "projectile pressed {:.2} mm into the plate",
                -1e3 * p.projectile_bottom_m
            )
        };
        outln!(
            "  {} {:.4} kN at {:.3} ms ({where_})",
            p.label,
            p.force_n / 1e3,
            p.time_s * 1e3,
        );
    }
    if let Some(e) = &sum.energy_budget {
        outln!(
            "energy: {:.4} J in; {:.1} % damping, {:.1} % friction, {:.1} % rolling, {:.1} % still moving, {:.1} % stored (walls' contacts {:.1} %, the projectile's {:.1} %); residual {:+.2} % (largest {:.2} %)",
            e.energy_in_j,
            1e2 * e.damping,
            1e2 * e.friction,
            1e2 * e.rolling,
            1e2 * e.kinetic,
            1e2 * e.stored,
            1e2 * e.walls_dissipated,
            1e2 * e.projectile_dissipated,
            1e2 * e.residual,
            1e2 * e.worst_residual
        );
    }
    for label in ["P_b", "P_a"] {
        if r.peaks.iter().filter(|p| p.label == label).count() > 1 {
            outln!(
                "  (several {label} peaks: a study reads {label} as the largest {}, study.csv's {label}_N)",
                if label == "P_b" {
                    "before the projectile first comes within d_max of the plate"
                } else {
                    "while the projectile is within d_max of the plate"
                }
            );
        }
    }
    if sum.particles > 0 {
        let core = sum
            .packing_fraction_core
            .map_or("none (thinner than 3 d_max)".to_string(), |c| {
                format!("{c:.4}")
            });
        outln!(
            "bed: {} grains, C0 core {core}, global {:.4}, Z {:.2}; when hit {:.2e} J per grain, fastest grain {:.4} m/s{}{}",
            sum.particles,
            sum.packing_fraction_global,
            sum.coordination,
            sum.bed_energy_per_grain_j,
            sum.bed_max_speed_m_s,
            if sum.bed_relax_time_s > 0.0 {
                format!(", relaxed to rest for {:.1} ms", 1e3 * sum.bed_relax_time_s)
            } else {
                String::new()
            },
            match sum.bed_at_rest {
                Some(false) => {
                    " -- NOT AT REST (above bed.rest_energy or bed.rest_speed): the impact meets a bed still moving"
                }
                _ => "",
            }
        );
    }
    if sum.particles > 0 {
        outln!(
            "drop: {} steps in {:.1} s, {:.3e} particle-steps/s",
            r.steps,
            r.wall_time_s,
            sum.particle_steps_per_second
        );
    } else {
        outln!(
            "drop: {} steps in {:.3} s (no grains)",
            r.steps,
            r.wall_time_s
        );
    }
    // A bare plate has no grains: its stages are all but zero, and say nothing.
    if sum.particles > 0 {
        out!("{}", r.stage_report());
    }
    outln!("results in {}", dir.display());
    if let Some(d) = &r.diverged {
        return Err(sandbag::Error::Diverged(format!(
            "{d}; the time series up to there, and a checkpoint, are in {}",
            dir.display()
        ))
        .into());
    }
    Ok(())
}

pub fn export_bed(
    a: &ScenarioArgs,
    out: &Path,
    force: bool,
    cache: Option<PathBuf>,
    threads: Option<usize>,
) -> Result<()> {
    let (scenario, _) = resolve(a)?;
    let req = app::ExportRequest {
        scenario,
        out: out.to_path_buf(),
        force,
        cache,
        threads,
    };
    let b = req.execute(&Plain)?;
    outln!("wrote {} grains to {}", b.stats.particles, out.display());
    Ok(())
}

/// Lines to stderr, no progress, stopped by Ctrl-C.
pub struct Plain;

impl app::Progress for Plain {
    fn say(&self, line: &str) {
        errln!("{line}");
    }
    fn stop(&self) -> &AtomicBool {
        signal_flag()
    }
}

/// The flag that Ctrl-C / SIGTERM raise (set once per process).
pub fn signal_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
        // Seen by every thread's long loops (`dem::cancel::requested`): the heaps poured side
        // by side, a study's workers, a benchmark's pools; a handler installed and no loop
        // looking would leave the process deaf to Ctrl-C.
        dem::cancel::set_global(&STOP);
    });
    &STOP
}

/// The progress bar (hidden when asked or when stderr is not a terminal) and what it shows.
pub struct Ui {
    pub bar: ProgressBar,
    t0: Instant,
    last: Mutex<Instant>,
    /// stderr is not a terminal (a log file, a pipe) and progress is wanted: no bar, but a
    /// plain line every `LINE_EVERY`, so that a log shows a long run going on.
    lines: bool,
    last_line: Mutex<Instant>,
}

/// How often a run whose stderr is not a terminal writes a progress line.
const LINE_EVERY: Duration = Duration::from_secs(10);

impl Ui {
    pub fn new(quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if quiet || !terminal {
            ProgressBar::hidden()
        } else {
            ProgressBar::new_spinner()
        };
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                .expect("valid template"),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        Ui {
            bar,
            t0: Instant::now(),
            last: Mutex::new(Instant::now()),
            lines: !quiet && !terminal,
            last_line: Mutex::new(Instant::now()),
        }
    }

    /// The bar's message; without a bar, a line now and then.
    fn show(&self, message: String) {
        if self.lines {
            let mut last = self.last_line.lock().unwrap();
            if last.elapsed() >= LINE_EVERY {
                errln!("{message}");
                *last = Instant::now();
            }
        }
        self.bar.set_message(message);
    }

    fn bed(&self, stage: sandbag::setup::bed::Stage, ts: f64, e: f64) {
        self.show(format!(
            "bed: {} t = {:.4} s, KE/grain {:.2e} J, {:.0} s",
            stage.name(),
            ts,
            e,
            self.t0.elapsed().as_secs_f64()
        ));
    }

    /// No ETA: a drop ends when the impact is over (a rebound, rest), long before the window
    /// closes, so the share of the window done promises a time the run does not keep.
    fn sample(&self, x: &drop::Sample, _done: f64) {
        let mut last = self.last.lock().unwrap();
        if last.elapsed() > Duration::from_millis(200) {
            self.show(format!(
                "drop: t = {:.2} ms, bottom force {:.3} kN, projectile z = {:.4} m, {:.1} s",
                x.time_s * 1e3,
                x.bottom_force_n / 1e3,
                x.projectile_z_m,
                self.t0.elapsed().as_secs_f64(),
            ));
            *last = Instant::now();
        }
    }
}

impl app::Progress for Ui {
    fn say(&self, line: &str) {
        say(&self.bar, line);
    }
    fn stop(&self) -> &AtomicBool {
        signal_flag()
    }
    fn bed(&self, stage: sandbag::setup::bed::Stage, ts: f64, e: f64) {
        Ui::bed(self, stage, ts, e);
    }
    fn sample(&self, x: &drop::Sample, done: f64) {
        Ui::sample(self, x, done);
    }
}

/// A line above the progress bar, or on stderr when there is no bar.
pub fn say(bar: &ProgressBar, line: &str) {
    if bar.is_hidden() {
        errln!("{line}");
    } else {
        bar.println(line);
    }
}
