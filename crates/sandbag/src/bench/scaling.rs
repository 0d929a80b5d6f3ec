//! `sandbag bench --scaling`: the paper's bed cut or tiled to 7k-440k grains, each row timed in
//! a process of its own (so that its peak memory is its own), beside a stream pass of as many
//! grains: how the cost per particle-step grows with the bed.

use super::{Print, Source, TempFile, median_by, range_of};
use crate::setup::bed::BedSpec;
use crate::setup::lammps;
use crate::{Error, Result};
use dem::DVec3;
use std::path::Path;

/// The scaling run's rows: the source bed's container radius times this, and the row's name.
pub const ROWS: [(f64, &str); 4] = [(0.5, "7k"), (1.0, "28k"), (2.0, "110k"), (4.0, "440k")];

/// Which rows of the scaling run, and how many times each.
pub struct Rows {
    pub thickness: f64,
    pub sizes: Vec<String>,
    pub rounds: u32,
    /// Timed steps per row, at least.
    pub steps: u64,
    pub threads: usize,
}

/// One measurement of one row of the scaling run.
struct Row {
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

/// The scaling row `factor` (the source bed's container radius times it) measured once.
fn measure_row(
    (pos, rad): (&[DVec3], &[f64]),
    spec0: &BedSpec,
    factor: f64,
    rows: &Rows,
) -> Result<Row> {
    let (t, rc) = (rows.threads, spec0.container_radius);
    let r = rc * factor;
    let (p, q) = super::bed_of_radius(pos, rad, rc, spec0.d_max, r);
    let spec = BedSpec {
        container_radius: r,
        ..spec0.clone()
    };
    // At least 3e7 particle-steps per row, so that small beds are timed long enough.
    let n_steps = rows
        .steps
        .max((3.0e7 / p.len().max(1) as f64).ceil() as u64);
    let res = super::static_bed(&spec, &p, &q, t, 200, n_steps, Default::default(), None)?;
    let ns = 1e9 / res.particle_steps_per_second * t as f64;
    // Stage shares of the wall time, in ns per particle-step as the total.
    let total = res.stages.total().as_secs_f64().max(1e-300);
    let part = |d: std::time::Duration| ns * d.as_secs_f64() / total;
    Ok(Row {
        particles: res.particles,
        pps: res.particle_steps_per_second,
        ns,
        forces: part(res.stages.forces),
        gather: part(res.stages.gather + res.stages.integrate),
        rss: super::peak_rss_bytes().map_or(f64::NAN, |b| b as f64 / res.particles as f64),
        engine: res.engine_bytes as f64 / res.particles as f64,
        stream: f64::NAN,
    })
}

/// The factor of the row named `label`.
fn row_factor(label: &str) -> Result<f64> {
    ROWS.iter()
        .find(|r| r.1 == label)
        .map(|r| r.0)
        .ok_or_else(|| Error::Input(format!("--sizes = {label} is not a row of the scaling run")))
}

/// `bench --scaling --one-row`: one row measured once, printed as one line of JSON.
pub fn one_row(source: &Source, rows: &Rows, p: &dyn Print) -> Result<()> {
    let spec0 = BedSpec::paper(rows.thickness);
    let [label] = rows.sizes.as_slice() else {
        return Err(Error::Input(format!(
            "--one-row measures one row: --sizes = {}",
            rows.sizes.join(",")
        )));
    };
    let (pos, rad) = source.grains(&spec0)?;
    let m = measure_row((&pos, &rad), &spec0, row_factor(label)?, rows)?;
    let json = serde_json::json!({
        "particles": m.particles, "pps": m.pps, "ns": m.ns, "forces": m.forces,
        "gather": m.gather, "rss": m.rss, "engine": m.engine,
    });
    p.out(&format!("{json}\n"));
    Ok(())
}

/// One row measured in a process of its own (the program `exe`, `--one-row`): the peak
/// resident memory it reports is that row's alone (in one process, the smaller rows before it
/// raise its peak: results/code-comments-2026-12-21.md).
fn row_in_own_process(exe: &Path, label: &str, bed: &Path, rows: &Rows) -> Result<Row> {
    let out = std::process::Command::new(exe)
        .args(["bench", "--scaling", "--one-row", "--sizes", label])
        .args(["--steps", &rows.steps.to_string()])
        .args(["--threads-list", &rows.threads.to_string()])
        .arg("--bed")
        .arg(bed)
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(Error::io(exe))?;
    let failed = |why: String| Error::Input(format!("the scaling run's {label} row: {why}"));
    if !out.status.success() {
        return Err(failed(format!("its process failed ({})", out.status)));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = text
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .ok_or_else(|| failed(format!("its process printed no row: {text}")))?;
    let num = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    Ok(Row {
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

/// The scaling table; each row timed by the program `exe` in a process of its own.
pub fn run(source: &Source, rows: &Rows, exe: &Path, p: &dyn Print) -> Result<()> {
    let spec0 = BedSpec::paper(rows.thickness);
    let (pos, rad) = source.grains(&spec0)?;
    let (t, rc) = (rows.threads, spec0.container_radius);
    p.out(&format!(
        "scaling: {} threads, at least {} timed steps and 3e7 particle-steps per row after 200 warm-up steps, {} round(s), each row in a process of its own; source bed {} grains in R = {} m\n",
        t,
        rows.steps,
        rows.rounds,
        pos.len(),
        rc
    ));
    let chosen: Vec<(f64, &str)> = ROWS
        .into_iter()
        .filter(|(_, l)| rows.sizes.iter().any(|s| s == l))
        .collect();
    // The rows' processes read the source bed from a data file: the one given, else this
    // one's bed written out (the cached bed, or the one just built without a cache).
    let written = match source.data {
        Some(_) => None,
        None => {
            let f =
                std::env::temp_dir().join(format!("sandbag-scaling-{}.data", std::process::id()));
            let xyz: Vec<[f64; 3]> = pos.iter().map(|p| p.to_array()).collect();
            let d: Vec<f64> = rad.iter().map(|r| 2.0 * r).collect();
            let title = "sandbag bench --scaling source bed";
            let text = lammps::write(&xyz, &d, spec0.material.density, title);
            crate::files::write_atomic(&f, text.as_bytes()).map_err(Error::io(&f))?;
            Some(TempFile(f))
        }
    };
    let bed_file = source
        .data
        .unwrap_or_else(|| &written.as_ref().expect("written").0);
    let mut runs: Vec<Vec<Row>> = chosen.iter().map(|_| Vec::new()).collect();
    for round in 1..=rows.rounds {
        for (k, &(_, label)) in chosen.iter().enumerate() {
            let m = row_in_own_process(exe, label, bed_file, rows)?;
            if rows.rounds > 1 {
                p.note(&format!(
                    "round {round}/{}: {label} {:.1} ns/p-step",
                    rows.rounds, m.ns
                ));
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
            slot.stream = super::stream_probe(grains, t)?;
        }
    }
    p.out(&format!(
        "{:>9} {:>8} {:>12} {:>10} {:>8} {:>8} {:>8} {:>12} {:>12}\n",
        "grains",
        "R (m)",
        "p-steps/s",
        "ns/p-step",
        "forces",
        "gather",
        "stream",
        "RSS B/grain",
        "engine B/gr"
    ));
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
        p.out(&format!(
            "{:>9} {:>8.4} {:>12.3e} {:>10.1} {:>8.1} {:>8.1} {:>8.1} {:>12.0} {:>12.0}   ({label}; {:.2}x the first row's cost per particle-step, thread-seconds, the stream pass {:.2}x{spread})\n",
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
        ));
    }
    p.out(
        "forces: the force pass (gravity, walls, grain pairs); gather: the sums and the kicks and drift; both in ns per particle-step.\nstream: ns per grain of a pass that streams the gather's per-grain arrays for as many grains (not its crossing slots) and does none of its physics: the machine's own cost of that traffic at that size (median of the rounds).\nRSS B/grain: the peak resident memory (VmHWM) of the row's process (each row runs in a process of its own) over its grain count, the largest of the rounds.\n",
    );
    Ok(())
}
