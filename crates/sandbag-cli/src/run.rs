//! `sandbag run` and `sandbag show`.

use crate::ScenarioArgs;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use sandbag::setup::bed::{self, Bed, BedSpec};
use sandbag::run::checkpoint::{self, Checkpoint};
use sandbag::setup::scenario::Scenario;
use sandbag::output::run_folder;
use sandbag::run::drop;
use sandbag::setup::cache;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, thiserror::Error)]
#[error("stopped by a signal")]
pub struct Interrupted;

/// The simulation stopped being trustworthy (NaN, a grain through a wall, a deep overlap).
#[derive(Debug, thiserror::Error)]
#[error("the run diverged: {0}")]
pub struct Diverged(pub String);

pub fn resolve(a: &ScenarioArgs) -> Result<(Scenario, String)> {
    let name = a.preset.clone().unwrap_or_else(|| "paper".into());
    let mut s = Scenario::preset(&name)?;
    let mut label = name;
    if let Some(path) = &a.scenario {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
        s = Scenario::from_toml(&text, &s).with_context(|| format!("{}", path.display()))?;
        label = path
            .file_stem()
            .map_or("run".into(), |x| x.to_string_lossy().into_owned());
    }
    let s = s.with_sets(&a.sets)?;
    Ok((s, label))
}

pub fn show(a: &ScenarioArgs) -> Result<()> {
    let (s, _) = resolve(a)?;
    print!("{}", run_folder::scenario_text(&s));
    print!("{}", derived_text(&s)?);
    Ok(())
}

/// The values a scenario derives (not keys): time step, the law of each kind of contact with
/// its calibrated damping, the projectile, the grain count.
pub fn derived_text(s: &Scenario) -> Result<String> {
    use std::fmt::Write as _;
    let spec = s.bed_spec();
    let dt = spec.dt()?;
    let grains = spec.damping_for(spec.material, dt)?;
    let pm = drop::projectile_material(s);
    let body = drop::projectile_body_material(s, dt)?;
    let form = spec.shear_form;
    let law = |a: &dem::Material, b: &dem::Material, d: dem::Damping, mu: f64| {
        dem::ContactLaw::between(a, b, form, d, mu).and_then(|l| l.with_rolling(spec.rolling))
    };
    let g = &spec.material;
    let gg = law(g, g, grains, spec.friction)?;
    let gp = law(g, g, grains, spec.plate_friction())?;
    let gw = law(g, g, grains, spec.wall_friction)?;
    let pg = law(
        &pm,
        g,
        body.damping_grain.unwrap_or(grains),
        s.projectile.friction,
    )?;
    let pp = law(
        &pm,
        g,
        body.damping_wall.unwrap_or(grains),
        s.projectile.wall_friction,
    )?;
    let r = 0.25 * (spec.d_min + spec.d_max);
    let rb = 0.5 * s.projectile.diameter;
    let damping = |d: dem::Damping, own: bool| match d {
        dem::Damping::Brilliantov { a } => format!(
            "damping A = {a:.6e} s ({})",
            if own {
                "the grains'".to_string()
            } else {
                format!(
                    "e = {} for a {:.2} mm pair at {} m/s",
                    spec.restitution,
                    2e3 * r,
                    spec.calibration_speed
                )
            }
        ),
        dem::Damping::Tsuji { restitution, beta } => {
            format!("Tsuji damping, e = {restitution} at every speed (beta = {beta:.6})")
        }
    };
    let rolling = match spec.rolling {
        dem::Rolling::None => "no rolling resistance".to_string(),
        dem::Rolling::Epsd2 { mu_r } => format!("rolling resistance epsd2, mu_r = {mu_r}"),
        dem::Rolling::ConstantTorque { mu_r } => {
            format!("rolling resistance constant torque, mu_r = {mu_r}")
        }
    };
    let mut o = String::from("\n# derived (not keys):\n");
    let _ = writeln!(
        o,
        "# dt = {dt:.6e} s  (alpha {} x t_max {:.6e} s, eq. 6, R_min = {} m)",
        s.run.alpha,
        dt / s.run.alpha,
        0.5 * spec.d_min
    );
    let _ = writeln!(o, "# {rolling} (every contact)");
    let kind = |o: &mut String, name: &str, l: &dem::ContactLaw, r_star: f64, d: String| {
        let _ = writeln!(
            o,
            "# {name}: E* = {:.4e} Pa, K_n = {:.6e} N/m^1.5 (R* = {:.4e} m), K_s/K_n = {:.4}, friction {}, {d}",
            l.e_star(),
            l.kn(r_star),
            r_star,
            l.ks_coef / (1.5 * l.kn_coef),
            l.friction
        );
    };
    kind(
        &mut o,
        "grain-grain (mean pair)",
        &gg,
        0.5 * r,
        damping(grains, false),
    );
    kind(
        &mut o,
        "grain-plate (mean grain)",
        &gp,
        r,
        damping(grains, true),
    );
    kind(
        &mut o,
        "grain-cylinder (mean grain)",
        &gw,
        r,
        damping(grains, true),
    );
    let pd = |d: Option<dem::Damping>| match d {
        None => damping(grains, true),
        Some(d) => format!(
            "{}, a grain against a sphere of the projectile's elastic constants and the grains' density",
            damping(d, false)
        ),
    };
    kind(
        &mut o,
        "projectile-grain (mean grain)",
        &pg,
        r * rb / (r + rb),
        pd(body.damping_grain),
    );
    kind(&mut o, "projectile-plate", &pp, rb, pd(body.damping_wall));
    let _ = writeln!(
        o,
        "# projectile: E = {:.4e} Pa, nu = {}, density = {:.1} kg/m^3",
        pm.young, pm.poisson, pm.density
    );
    let unset: Vec<String> = [
        (
            s.material.plate_friction.is_none(),
            "material.plate_friction",
            spec.plate_friction(),
            "material.wall_friction",
        ),
        (
            s.projectile.young.is_none(),
            "projectile.young",
            pm.young,
            "material.young",
        ),
        (
            s.projectile.poisson.is_none(),
            "projectile.poisson",
            pm.poisson,
            "material.poisson",
        ),
    ]
    .iter()
    .filter(|u| u.0)
    .map(|u| format!("{} = {} (as {})", u.1, u.2, u.3))
    .collect();
    if !unset.is_empty() {
        let _ = writeln!(o, "# unset, so: {}", unset.join(", "));
    }
    let v = (s.projectile.speed.powi(2) + 2.0 * s.run.gravity * s.projectile.release_height).sqrt();
    let _ = writeln!(o, "# speed at the bed surface = {v:.4} m/s");
    let _ = writeln!(
        o,
        "# grains (estimate) = {}",
        if s.bed.thickness > 0.0 {
            spec.estimated_count()
        } else {
            0
        }
    );
    Ok(o)
}

/// The first free `runs/<label>-NNN`.
fn fresh_dir(label: &str) -> PathBuf {
    (1..)
        .map(|k| PathBuf::from("runs").join(format!("{label}-{k:03}")))
        .find(|p| !p.exists())
        .expect("some index is free")
}

fn check_out(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!("--out {}: exists and is not a folder", dir.display());
        }
        let non_empty = std::fs::read_dir(dir)
            .with_context(|| format!("{}", dir.display()))?
            .next()
            .is_some();
        if non_empty && !force {
            bail!(
                "--out {}: folder is not empty (pass --force to write into it)",
                dir.display()
            );
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(())
}

pub fn run(
    a: &ScenarioArgs,
    out: Option<PathBuf>,
    force: bool,
    quiet: bool,
    no_cache: bool,
) -> Result<()> {
    let (s, label) = resolve(a)?;
    let dir = out.unwrap_or_else(|| fresh_dir(&label));
    check_out(&dir, force)?;
    if s.run.alpha > 1.0 {
        eprintln!(
            "warning: run.alpha = {} puts dt above the stability limit t_max of eq. (6); results are not to be trusted (run.allow_unstable_dt = true)",
            s.run.alpha
        );
    }
    if s.run.threads > 0 {
        // Only takes effect if --threads did not set the pool already.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(s.run.threads)
            .build_global();
    }
    let (bar, stop) = ui(quiet);
    let cache = (!no_cache).then(cache::cache_dir);
    // On a thread of the pool: every parallel loop of a step then starts where it is called,
    // instead of handing itself to the pool and waiting (a sleep and a wake-up per loop, a
    // few per step and ten per rebuild, measured 4.5 % of a one-thread drop).
    rayon::scope(|_| execute(&s, &dir, cache.as_deref(), &bar, &stop, true)).map(|_| ())
}

/// Run scenario `s` into the run folder `dir`: continue from `dir`'s checkpoint if it holds
/// one for this scenario, else prepare (or fetch) the bed and start the drop. Returns the
/// summary. `verbose`: print the peaks and the stage table at the end.
pub fn execute(
    s: &Scenario,
    dir: &Path,
    cache: Option<&Path>,
    bar: &ProgressBar,
    stop: &AtomicBool,
    verbose: bool,
) -> Result<serde_json::Value> {
    let ck_path = dir.join(CHECKPOINT);
    if ck_path.exists() {
        match checkpoint::load(&ck_path) {
            Ok(ck) if ck.scenario_toml == s.to_toml() => {
                say(
                    bar,
                    format!(
                        "resume {}: {} samples done, t = {:.3} ms",
                        dir.display(),
                        ck.drop.samples().len(),
                        ck.drop.world.time() * 1e3
                    ),
                );
                return drive(s, ck, dir, bar, stop, verbose);
            }
            Ok(_) => say(
                bar,
                format!(
                    "{}: checkpoint of another scenario, starting afresh",
                    ck_path.display()
                ),
            ),
            Err(e) => say(bar, format!("{e}; starting afresh")),
        }
    }
    let t_bed = Instant::now();
    let (bed, hit) = scenario_bed(s, cache, bar, stop)?;
    let bed_wall = t_bed.elapsed().as_secs_f64();
    say(
        bar,
        format!(
            "bed: {} grains, H = {:.4} m, C0 (core) = {}, C0 (global) = {:.4}, Z = {:.2}{}",
            bed.stats.particles,
            bed.stats.thickness_m,
            bed.stats
                .packing_fraction_core
                .map_or("none, bed too thin".to_string(), |c| format!("{c:.4}")),
            bed.stats.packing_fraction_global,
            bed.stats.coordination,
            if hit {
                " [cache hit]".to_string()
            } else {
                format!(" [prepared in {bed_wall:.1} s]")
            }
        ),
    );
    let d = drop::Drop::start(s, &bed)?;
    let ck = Checkpoint {
        scenario_toml: s.to_toml(),
        bed_stats: bed.stats.clone(),
        bed_wall_s: bed_wall,
        cache_hit: hit,
        drop: d,
    };
    drive(s, ck, dir, bar, stop, verbose)
}

/// `sandbag resume DIR`: continue a drop from DIR/checkpoint.bin.
pub fn resume(dir: &Path, quiet: bool) -> Result<()> {
    let path = dir.join("scenario.toml");
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
    let s = Scenario::from_toml(&text, &Scenario::default())
        .with_context(|| format!("{}", path.display()))?;
    let ck = checkpoint::load(&dir.join(CHECKPOINT))?;
    if ck.scenario_toml != s.to_toml() {
        bail!(
            "{}: the checkpoint was written for another scenario than {}",
            dir.join(CHECKPOINT).display(),
            path.display()
        );
    }
    let (bar, stop) = ui(quiet);
    say(
        &bar,
        format!(
            "resume: {} samples done, t = {:.3} ms",
            ck.drop.samples().len(),
            ck.drop.world.time() * 1e3
        ),
    );
    // On a thread of the pool, as `run`.
    rayon::scope(|_| drive(&s, ck, dir, &bar, &stop, true)).map(|_| ())
}

/// The checkpoint's name in a run folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// The progress bar (hidden when asked or when stderr is not a terminal) and the flag that
/// Ctrl-C / SIGTERM raise.
fn ui(quiet: bool) -> (ProgressBar, Arc<AtomicBool>) {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new_spinner()
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
            .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    (bar, stop)
}

/// Advance the drop to its end, writing a checkpoint every `output.checkpoint_interval` of
/// simulated time and on Ctrl-C / SIGTERM (then the outputs so far, and exit 130).
fn drive(
    s: &Scenario,
    mut ck: Checkpoint,
    dir: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    verbose: bool,
) -> Result<serde_json::Value> {
    let ck_path = dir.join(CHECKPOINT);
    let t0 = Instant::now();
    let mut last = Instant::now();
    let first = ck
        .drop
        .samples()
        .first()
        .map_or(ck.drop.world.time(), |x| x.time_s);
    let every = s.output.checkpoint_interval;
    // For tests: behave as if Ctrl-C came once this many samples exist.
    let stop_after: usize = std::env::var("SANDBAG_STOP_AFTER_SAMPLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(usize::MAX);
    let mut n_samples = ck.drop.samples().len();
    let mut next_ck = if every > 0.0 {
        ck.drop.world.time() + every
    } else {
        f64::INFINITY
    };
    // VTK frames at whole multiples of output.vtk_interval of time since release.
    let frame_every = s.output.vtk_interval;
    let mut next_frame = if frame_every > 0.0 {
        (ck.drop.world.time() / frame_every).ceil() * frame_every
    } else {
        f64::INFINITY
    };
    let r = loop {
        let r = ck.drop.advance(s, &mut |x| {
            if last.elapsed() > Duration::from_millis(200) {
                // The run ends at run.duration after contact at the latest: an upper bound.
                let done = ((x.time_s - first) / s.run.duration).clamp(1e-6, 1.0);
                let spent = t0.elapsed().as_secs_f64();
                bar.set_message(format!(
                    "drop: t = {:.2} ms, bottom force {:.3} kN, projectile z = {:.4} m, {:.1} s, ETA <= {:.0} s",
                    x.time_s * 1e3,
                    x.bottom_force_n / 1e3,
                    x.projectile_z_m,
                    spent,
                    spent * (1.0 - done) / done
                ));
                last = Instant::now();
            }
            n_samples += 1;
            if n_samples >= stop_after {
                stop.store(true, Ordering::SeqCst);
            }
            if stop.load(Ordering::SeqCst) || x.time_s >= next_ck || x.time_s >= next_frame {
                drop::Control::Pause
            } else {
                drop::Control::Continue
            }
        });
        if let Some(r) = r {
            break r;
        }
        let t = ck.drop.world.time();
        if t >= next_frame {
            let vtk_dir = dir.join("vtk");
            let f = sandbag::run::snapshot::take(
                &ck.drop.world,
                "frame".into(),
                t,
                ck.drop.world.wall_force(sandbag::setup::container::PLATE).z.abs(),
            );
            std::fs::create_dir_all(&vtk_dir).with_context(|| format!("{}", vtk_dir.display()))?;
            sandbag::output::vtk::write_frame(&vtk_dir, &run_folder::frame_stem(t), &f)
                .with_context(|| format!("{}", vtk_dir.display()))?;
            while next_frame <= t {
                next_frame += frame_every;
            }
        }
        if t >= next_ck || stop.load(Ordering::SeqCst) {
            checkpoint::save(&ck_path, &ck)?;
            while next_ck <= t {
                next_ck += every;
            }
        }
        if stop.load(Ordering::SeqCst) {
            let r = ck.drop.result(s, "interrupted".into(), None);
            bar.finish_and_clear();
            run_folder::write(dir, s, &ck.bed_stats, ck.bed_wall_s, ck.cache_hit, &r)
                .map_err(anyhow::Error::msg)?;
            eprintln!(
                "interrupted at t = {:.3} ms: outputs so far and a checkpoint are in {}; continue with: sandbag resume {}",
                r.samples.last().map_or(0.0, |x| x.time_s) * 1e3,
                dir.display(),
                dir.display()
            );
            return Err(Interrupted.into());
        }
    };
    bar.finish_and_clear();
    let sum = run_folder::write(dir, s, &ck.bed_stats, ck.bed_wall_s, ck.cache_hit, &r)
        .map_err(anyhow::Error::msg)?;
    if r.diverged.is_some() {
        // Keep the state where it went wrong, for a look.
        checkpoint::save(&ck_path, &ck)?;
    } else {
        let _ = std::fs::remove_file(&ck_path);
    }
    if let Some(d) = &r.diverged
        && !verbose
    {
        // A study goes on with its other cases; this one is recorded as diverged.
        say(bar, format!("{}: the run diverged: {d}", dir.display()));
        return Ok(sum);
    }
    if !verbose {
        return Ok(sum);
    }
    println!(
        "peak bottom force {:.4} kN at {:.3} ms; contact at {:.3} ms; crater depth {:.4} m; {}",
        sum["peak_bottom_force_N"].as_f64().unwrap_or(0.0) / 1e3,
        sum["peak_time_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
        r.contact_time_s * 1e3,
        r.crater_depth_m,
        r.end_reason
    );
    for p in &r.peaks {
        println!(
            "  {} {:.4} kN at {:.3} ms (projectile bottom {:.4} m above the plate)",
            p.label,
            p.force_n / 1e3,
            p.time_s * 1e3,
            p.projectile_bottom_m
        );
    }
    println!(
        "drop: {} steps in {:.1} s, {:.3e} particle-steps/s",
        r.steps,
        r.wall_time_s,
        sum["particle_steps_per_second"].as_f64().unwrap_or(0.0)
    );
    print!("{}", r.stage_report());
    println!("results in {}", dir.display());
    if let Some(d) = &r.diverged {
        return Err(Diverged(format!(
            "{d}; the time series up to there, and a checkpoint, are in {}",
            dir.display()
        ))
        .into());
    }
    Ok(sum)
}

/// The scenario's bed: `bed.from` if set, else prepared or from the cache.
pub fn scenario_bed(
    s: &Scenario,
    cache: Option<&Path>,
    bar: &ProgressBar,
    stop: &AtomicBool,
) -> Result<(Bed, bool)> {
    if s.bed.from.is_empty() {
        return bed_for(&s.bed_spec(), cache, bar, stop);
    }
    let path = Path::new(&s.bed.from);
    let d = sandbag::setup::lammps::read_file(path)
        .map_err(|e| anyhow::anyhow!("bed.from = {:?}: {e}", s.bed.from))?;
    let pos: Vec<dem::DVec3> = d.pos.iter().map(|p| dem::DVec3::from_array(*p)).collect();
    let rad: Vec<f64> = d.diameter.iter().map(|d| 0.5 * d).collect();
    let b = bed::from_grains(&s.bed_spec(), &pos, &rad)
        .map_err(|e| anyhow::anyhow!("bed.from = {:?}: {e}", s.bed.from))?;
    say(
        bar,
        format!("bed: {} grains from {}", b.stats.particles, path.display()),
    );
    Ok((b, false))
}

pub fn export_bed(a: &ScenarioArgs, out: &Path, no_cache: bool) -> Result<()> {
    let (s, _) = resolve(a)?;
    let bar = ProgressBar::hidden();
    let stop = AtomicBool::new(false);
    let cache = (!no_cache).then(cache::cache_dir);
    let (b, _) = scenario_bed(&s, cache.as_deref(), &bar, &stop)?;
    let dia: Vec<f64> = b.radius.iter().map(|r| 2.0 * r).collect();
    let title = format!(
        "sandbag {} bed: {} grains, H = {:.5} m, C0 = {:.4} (LAMMPS atom_style granular, SI)",
        env!("CARGO_PKG_VERSION"),
        b.stats.particles,
        b.stats.thickness_m,
        b.stats.packing_fraction
    );
    let text = sandbag::setup::lammps::write(&b.pos, &dia, s.material.density, &title);
    sandbag::output::write_atomic(out, text.as_bytes())
        .with_context(|| format!("{}", out.display()))?;
    println!("wrote {} grains to {}", b.stats.particles, out.display());
    Ok(())
}

/// A settled bed for `spec`, through the cache folder `cache` if given (true: a cache hit).
pub fn bed_for(
    spec: &BedSpec,
    cache: Option<&Path>,
    bar: &ProgressBar,
    stop: &AtomicBool,
) -> Result<(Bed, bool)> {
    let t = Instant::now();
    let r = cache::obtain(cache, spec, &|line| say(bar, line), &mut |stage, ts, e| {
        bar.set_message(format!(
            "bed: {} t = {:.4} s, KE/grain {:.2e} J, {:.0} s",
            stage.name(),
            ts,
            e,
            t.elapsed().as_secs_f64()
        ));
        !stop.load(Ordering::SeqCst)
    });
    r.map_err(|e| match e {
        bed::BedError::Interrupted => anyhow::Error::new(Interrupted),
        bed::BedError::Diverged(d) => {
            anyhow::Error::new(Diverged(format!("while preparing the bed: {d}")))
        }
        e => e.into(),
    })
}

/// A line above the progress bar, or on stderr when there is no bar.
pub fn say(bar: &ProgressBar, line: String) {
    if bar.is_hidden() {
        eprintln!("{line}");
    } else {
        bar.println(line);
    }
}
