//! The speed of this machine, as its own runs measured it: each finished drop on a bed adds
//! its particle-steps per thread-second to `speed.json` in the bed cache (the last
//! `KEPT` of this host), and the cost estimates of `sandbag show` and `study --show` read
//! their median. A machine that has run nothing yet is estimated at the developers' figure,
//! and the estimate says so.

use std::path::{Path, PathBuf};

/// The runs kept per host.
const KEPT: usize = 20;

/// A drop must have this many grains to count: a bare plate or a few grains run at a speed
/// that says nothing of a bed's.
const MIN_GRAINS: usize = 1000;

/// One thread's particle-steps per second on the paper's bed on the developers' machine
/// (`sandbag bench`, AMD EPYC, 2026-12): the estimate before any run of the user's.
pub const DEVELOPERS: f64 = 1.4e7;

#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
struct Record {
    /// (host, particle-steps per thread-second), oldest first.
    runs: Vec<(String, f64)>,
}

fn path(cache: &Path) -> PathBuf {
    cache.join("speed.json")
}

fn read(cache: &Path) -> Record {
    crate::files::read_input_text(&path(cache), 1 << 20)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Add a finished drop of `grains` grains that ran at `rate` particle-steps per second on
/// `threads` threads. Best effort: a cache that cannot be written keeps no record.
pub fn record(cache: &Path, grains: usize, rate: f64, threads: usize) {
    if grains < MIN_GRAINS || !(rate.is_finite() && rate > 0.0) || threads == 0 {
        return;
    }
    let mut r = read(cache);
    let host = crate::files::host();
    r.runs.push((host.clone(), rate / threads as f64));
    let mine = r.runs.iter().filter(|(h, _)| *h == host).count();
    if mine > KEPT {
        let mut drop = mine - KEPT;
        r.runs.retain(|(h, _)| {
            if *h == host && drop > 0 {
                drop -= 1;
                false
            } else {
                true
            }
        });
    }
    if let Ok(text) = serde_json::to_string(&r) {
        let _ = crate::files::write_atomic(&path(cache), text.as_bytes());
    }
}

/// The speed an estimate uses: (particle-steps per thread-second, in words where it comes
/// from).
pub fn known(cache: Option<&Path>) -> (f64, String) {
    let host = crate::files::host();
    let mut mine: Vec<f64> = cache
        .map(read)
        .unwrap_or_default()
        .runs
        .into_iter()
        .filter(|(h, _)| *h == host)
        .map(|(_, v)| v)
        .collect();
    if mine.is_empty() {
        return (
            DEVELOPERS,
            format!(
                "{DEVELOPERS:.1e} particle-steps/s per thread, the developers' machine: no run of yours on this machine is recorded yet, and yours may be 2-4x faster or slower"
            ),
        );
    }
    mine.sort_by(f64::total_cmp);
    let median = mine[mine.len() / 2];
    (
        median,
        format!(
            "{median:.2e} particle-steps/s per thread, {} on this machine",
            if mine.len() == 1 {
                "your last run".to_string()
            } else {
                format!("the median of your last {} runs", mine.len())
            }
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_is_this_machines_median_once_it_has_run() {
        let t = tempfile::tempdir().unwrap();
        let (v, said) = known(Some(t.path()));
        assert_eq!(v, DEVELOPERS);
        assert!(said.contains("developers' machine"), "{said}");
        // A bare plate does not count; three bed runs on 2 threads do.
        record(t.path(), 0, 1e9, 1);
        assert_eq!(known(Some(t.path())).0, DEVELOPERS);
        for rate in [2e7, 6e7, 4e7] {
            record(t.path(), 5000, rate, 2);
        }
        let (v, said) = known(Some(t.path()));
        assert_eq!(v, 2e7, "the median of 1e7, 3e7, 2e7 per thread");
        assert!(said.contains("last 3 runs"), "{said}");
        // Only the last KEPT are kept.
        for _ in 0..(KEPT + 5) {
            record(t.path(), 5000, 1e7, 1);
        }
        let (v, said) = known(Some(t.path()));
        assert_eq!(v, 1e7);
        assert!(said.contains(&format!("last {KEPT} runs")), "{said}");
    }
}
