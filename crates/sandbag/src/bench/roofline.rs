//! The roofline of `sandbag bench`: each stage's counted bytes and flops
//! (`dem::World::step_cost`) over its measured time, as fractions of what this machine was
//! measured to allow: the stream bandwidth at the engine's working-set size (`stream_probe`),
//! the peak rate of adds and multiplies (four-lane AVX2 vectors, no FMA, as the law runs), and
//! the divider's rate of divisions and roots, and the rate the core retires instructions
//! (`issue`: the roof of a pass bound by its instruction stream). Measured here rather than
//! read from a data sheet: a VM's cores, clocks and caches are what they are on the day.

use super::issue::{self, IssueRates};
use super::{BenchResult, stream_probe};
use crate::Result;
use dem::{StageCost, StepCost};
use std::time::Instant;
use wide::f64x4;

/// The stream probe's bytes per grain and pass (`stream_probe`): it reads velocity, spin,
/// position and reference position (4 x 24), inverse mass and inertia (2 x 8) and one
/// accumulator (64), and writes velocity, spin and position (3 x 24).
const STREAM_READ: f64 = 176.0;
const STREAM_WRITTEN: f64 = 72.0;

/// What the machine allows on `threads` threads, together.
#[derive(Debug, Clone, Copy)]
pub struct Roofs {
    pub threads: usize,
    /// Stream bandwidth (bytes/s) over a working set the size of the engine's arrays.
    pub bandwidth: f64,
    /// The working set it was measured on (bytes).
    pub working_set: f64,
    /// Adds and multiplies (flop/s).
    pub addmul: f64,
    /// Divisions and roots (per second, lanes).
    pub divsqrt: f64,
    /// Instructions retired per second (`issue`), where its loops run.
    pub issue: Option<IssueRates>,
}

/// The roofs on `threads` threads, the stream over as many bytes as `engine_bytes`.
pub fn measure(threads: usize, engine_bytes: usize) -> Result<Roofs> {
    let grains = (engine_bytes as f64 / STREAM_READ).ceil().max(1024.0) as usize;
    // The best of three of each probe: the machine's drift only ever slows a probe down.
    let mut ns = f64::INFINITY;
    for _ in 0..3 {
        ns = ns.min(stream_probe(grains, threads)?);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::Error::Input(format!("--threads-list: {e}")))?;
    let best = |f: fn() -> f64| (0..3).map(|_| f()).fold(0.0, f64::max);
    let rates: Vec<(f64, f64, Option<IssueRates>)> =
        pool.broadcast(|_| (best(addmul_rate), best(divsqrt_rate), issue::measure()));
    let issue = rates
        .iter()
        .map(|r| r.2)
        .collect::<Option<Vec<IssueRates>>>()
        .map(|r| IssueRates {
            peak: r.iter().map(|x| x.peak).sum(),
            mix: r.iter().map(|x| x.mix).sum(),
        });
    Ok(Roofs {
        threads,
        // Thread-ns per grain-pass: each thread streams its share at this rate.
        bandwidth: (STREAM_READ + STREAM_WRITTEN) / ns * 1e9 * threads as f64,
        working_set: grains as f64 * STREAM_READ,
        addmul: rates.iter().map(|r| r.0).sum(),
        divsqrt: rates.iter().map(|r| r.1).sum(),
        issue,
    })
}

/// One core's adds and multiplies per second: six chains of multiplies and six of adds on
/// four-lane vectors, independent, so that the pipes, not the latencies, bound them.
fn addmul_rate() -> f64 {
    // About 20 ms.
    const N: usize = 20_000_000;
    // Opaque to the optimiser, so that nothing is folded; the chains are then left as they
    // are written (without fast-math no multiply or add may be reordered).
    let (a, b) = std::hint::black_box((f64x4::splat(0.999_999_9), f64x4::splat(1.0e-9)));
    let mut m = [f64x4::splat(1.0); 6];
    let mut s = [f64x4::splat(0.0); 6];
    let t = Instant::now();
    for _ in 0..N {
        for k in 0..6 {
            m[k] *= a;
            s[k] += b;
        }
    }
    let secs = t.elapsed().as_secs_f64();
    std::hint::black_box((m, s));
    (N * 12 * 4) as f64 / secs
}

/// One core's divisions and roots per second (lanes): eight independent chains, half of each.
fn divsqrt_rate() -> f64 {
    // About 20 ms.
    const N: usize = 1_000_000;
    let c = std::hint::black_box(f64x4::splat(1.000_001));
    let mut d = [f64x4::splat(1.5); 4];
    let mut r = [f64x4::splat(2.0); 4];
    let t = Instant::now();
    for _ in 0..N {
        for k in 0..4 {
            d[k] = c / d[k];
            r[k] = (r[k] + c).sqrt();
        }
    }
    let secs = t.elapsed().as_secs_f64();
    std::hint::black_box((d, r));
    (N * 8 * 4) as f64 / secs
}

/// The time the arithmetic alone would take at the roofs (s): the adds and multiplies, or the
/// divider's work, whichever is longer (the two run on different units, side by side).
fn compute_time(s: &StageCost, roofs: &Roofs, steps: f64) -> f64 {
    let plain = (s.flops - s.divsqrt) as f64 * steps / roofs.addmul;
    let div = s.divsqrt as f64 * steps / roofs.divsqrt;
    plain.max(div)
}

/// The roofline of a measured run: per stage, bytes and flops per grain-step, the rates
/// reached, and each as a fraction of its roof.
pub fn table(r: &BenchResult, roofs: &Roofs) -> String {
    let c: &StepCost = &r.cost;
    let n = c.grains.max(1) as f64;
    let steps = r.steps as f64;
    let mut s = format!(
        "roofline, {} thread{}: memory {:.1} GB/s (stream over {:.1} MB, the engine's arrays), \
         add/mul {:.1} Gflop/s (4 lanes, no FMA), div/sqrt {:.2} G/s",
        roofs.threads,
        if roofs.threads == 1 { "" } else { "s" },
        roofs.bandwidth / 1e9,
        roofs.working_set / 1e6,
        roofs.addmul / 1e9,
        roofs.divsqrt / 1e9
    );
    if let Some(i) = roofs.issue {
        s += &format!(
            ", issue {:.2} G instructions/s (independent adds), {:.2} G (the portable force \
             pass's mix; bench/issue.sh sets a stage's instructions beside them)",
            i.peak / 1e9,
            i.mix / 1e9
        );
    }
    s += "\n";
    s += "stage         bytes/grain  flops/grain  div+sqrt/grain    GB/s  Gflop/s  memory roof  compute roof\n";
    let stages = [
        ("forces", &c.forces, r.stages.forces.as_secs_f64()),
        (
            "gather+kick",
            &c.gather,
            (r.stages.gather + r.stages.integrate).as_secs_f64(),
        ),
    ];
    let mut total = StageCost::default();
    let mut total_time = 0.0;
    let mut row = |name: &str, st: &StageCost, secs: f64| {
        let secs = secs.max(1e-12);
        let bytes = st.bytes() as f64 * steps;
        let flops = st.flops as f64 * steps;
        s += &format!(
            "{name:<13} {:>11.0} {:>12.0} {:>15.1} {:>7.2} {:>8.2} {:>11.1}% {:>12.1}%\n",
            st.bytes() as f64 / n,
            st.flops as f64 / n,
            st.divsqrt as f64 / n,
            bytes / secs / 1e9,
            flops / secs / 1e9,
            100.0 * bytes / secs / roofs.bandwidth,
            100.0 * compute_time(st, roofs, steps) / secs,
        );
    };
    for (name, st, secs) in stages {
        row(name, st, secs);
        total.arrays.extend(st.arrays.iter().cloned());
        total.flops += st.flops;
        total.divsqrt += st.divsqrt;
        total_time += secs;
    }
    row("step", &total, total_time);
    s += &format!(
        "counted (the mean of a sample every 500 steps): {} pairs read ({:.2} per grain), {} touching (lanes used \
         {:.1} % in groups of 8), {} wall contacts, {} body contacts; a group of lanes with a \
         sliding contact adds {} flops\n",
        c.pass.scanned,
        c.pass.scanned as f64 / n,
        c.pass.touching,
        100.0 * c.pass.touching as f64 / (8 * c.pass.groups_of_8).max(1) as f64,
        c.wall_contacts,
        c.body_contacts,
        c.sliding_extra
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem::ArrayTraffic;

    fn result() -> BenchResult {
        let mut cost = StepCost {
            grains: 1000,
            ..StepCost::default()
        };
        cost.forces = StageCost {
            arrays: vec![
                ArrayTraffic {
                    array: "pos",
                    read: 24_000,
                    written: 0,
                },
                ArrayTraffic {
                    array: "pair springs",
                    read: 48_000,
                    written: 48_000,
                },
            ],
            flops: 500_000,
            divsqrt: 10_000,
        };
        cost.gather = StageCost {
            arrays: vec![ArrayTraffic {
                array: "vel",
                read: 24_000,
                written: 24_000,
            }],
            flops: 42_000,
            divsqrt: 0,
        };
        let mut stages = dem::StageTimes::default();
        stages.forces = std::time::Duration::from_secs(1);
        stages.gather = std::time::Duration::from_millis(500);
        BenchResult {
            threads: 1,
            particles: 1000,
            steps: 1000,
            wall_time_s: 1.5,
            particle_steps_per_second: 1000.0 * 1000.0 / 1.5,
            stages,
            listed_pairs: 0,
            touching_pairs: 0,
            engine_bytes: 0,
            cost,
        }
    }

    #[test]
    fn the_table_prints_the_counted_bytes_per_grain_and_their_share_of_the_roof() {
        let roofs = Roofs {
            threads: 1,
            bandwidth: 1.2e8,
            working_set: 1e6,
            addmul: 1e9,
            divsqrt: 1e7,
            issue: Some(IssueRates {
                peak: 8.0e9,
                mix: 5.5e9,
            }),
        };
        let t = table(&result(), &roofs);
        let row = |name: &str| -> Vec<f64> {
            t.lines()
                .find(|l| l.starts_with(name))
                .unwrap_or_else(|| panic!("no {name} row in\n{t}"))
                .split_whitespace()
                .skip(1)
                .map(|w| w.trim_end_matches('%').parse().unwrap())
                .collect()
        };
        // forces: (24k + 96k) bytes / 1000 grains = 120 B; 120 MB in 1 s against 120 MB/s.
        let f = row("forces");
        assert_eq!(&f[..3], &[120.0, 500.0, 10.0]);
        assert!((f[5] - 100.0).abs() < 1e-9, "{t}");
        // The divider: 10 M in 1 s against 10 M/s, longer than 490 M adds at 1 G/s.
        assert!((f[6] - 100.0).abs() < 1e-9, "{t}");
        let g = row("gather+kick");
        assert_eq!(&g[..2], &[48.0, 42.0]);
        let s = row("step");
        assert_eq!(&s[..2], &[168.0, 542.0]);
        assert!(
            t.lines().next().unwrap().contains(
                "issue 8.00 G instructions/s (independent adds), 5.50 G (the portable force pass's mix"
            ),
            "{t}"
        );
    }
}
