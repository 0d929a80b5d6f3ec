//! What the benchmarks share: the bed they time, the checks of their options, where they
//! print, and the median of rounds.

use crate::pipeline::{self, Hooks};
use crate::setup::bed::BedSpec;
use crate::setup::lammps;
use crate::setup::scenario::{MAX_THREADS, Scenario};
use crate::{Error, Result};
use dem::DVec3;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Where a benchmark prints: `out` its table (text as it is, line breaks included), `note`
/// a progress line (the command line's stderr).
pub trait Print {
    fn out(&self, text: &str);
    fn note(&self, line: &str);
}

/// The most steps, rounds and thread counts a benchmark takes.
const MAX_BENCH_STEPS: u64 = 10_000_000;
const MAX_BENCH_ROUNDS: u64 = 100;
const MAX_THREAD_COUNTS: usize = 64;

/// A command-line value checked as the scenario key it stands for: the message names the
/// option, then the key and what is valid.
fn as_key(option: &str, key: &str, value: f64) -> Result<()> {
    Scenario::paper()
        .with_sets(&[format!("{key}={value:?}")])
        .map(|_| ())
        .map_err(|e| Error::Input(format!("{option}: {e}")))
}

/// A count within [lo, hi].
fn in_range(option: &'static str, value: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::option(
            option,
            value,
            format!("must be {lo} to {hi}"),
        ))
    }
}

/// What `sandbag bench` is asked, checked before any bed is prepared.
pub struct Asked<'a> {
    pub thickness: f64,
    pub steps: u64,
    pub threads: &'a [usize],
    pub impact_steps: u64,
    pub rounds: u32,
    pub rolling_friction: f64,
}

pub fn check(a: &Asked) -> Result<()> {
    as_key("--thickness", "bed.thickness", a.thickness)?;
    if a.thickness <= 0.0 {
        return Err(Error::Input(format!(
            "--thickness = {:?}: the benchmark needs a bed (> 0)",
            a.thickness
        )));
    }
    as_key(
        "--rolling-friction",
        "material.rolling_friction",
        a.rolling_friction,
    )?;
    in_range("steps", a.steps, 1, MAX_BENCH_STEPS)?;
    in_range("impact_steps", a.impact_steps, 0, MAX_BENCH_STEPS)?;
    in_range("rounds", a.rounds.into(), 1, MAX_BENCH_ROUNDS)?;
    if a.threads.is_empty() || a.threads.len() > MAX_THREAD_COUNTS {
        return Err(Error::Input(format!(
            "--threads-list: {} values, must be 1 to {MAX_THREAD_COUNTS}",
            a.threads.len()
        )));
    }
    for &t in a.threads {
        in_range("threads_list", t as u64, 1, MAX_THREADS as u64)?;
    }
    Ok(())
}

/// The bed a benchmark times: a LAMMPS data file, or the paper's bed of `spec` (from
/// `cache` when it holds it).
pub struct Source<'a> {
    pub data: Option<&'a Path>,
    pub cache: Option<&'a Path>,
    pub stop: &'a AtomicBool,
}

impl Source<'_> {
    /// The grains' centres and radii.
    pub fn grains(&self, spec: &BedSpec) -> Result<(Vec<DVec3>, Vec<f64>)> {
        if let Some(p) = self.data {
            let d = lammps::read_file(p, &crate::setup::scenario::memory_for)
                .map_err(|e| Error::Input(format!("--bed: {e}")))?;
            return Ok((
                d.pos.iter().map(|p| DVec3::from_array(*p)).collect(),
                d.diameter.iter().map(|d| 0.5 * d).collect(),
            ));
        }
        let hooks = Hooks::plain(self.stop);
        // On a thread of the pool (see `pipeline::run`).
        let (b, _) = rayon::scope(|_| pipeline::bed_for(spec, self.cache, &hooks))?;
        Ok((
            b.pos.iter().map(|p| DVec3::from_array(*p)).collect(),
            b.radius,
        ))
    }
}

/// The median of `values` (the upper one of an even count, by `key`), its index.
pub fn median_by<T>(values: &[T], key: impl Fn(&T) -> f64) -> usize {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| key(&values[a]).total_cmp(&key(&values[b])));
    order[values.len() / 2]
}

/// The smallest and the largest of `values`.
pub fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// A file removed when dropped.
pub(crate) struct TempFile(pub PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
