//! The speed benchmark: a settled bed stepped at rest, timed by the engine's stage counters.

use crate::bed::{BedSpec, bed_world};
use dem::{DVec3, DemError, StageTimes};
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct BenchResult {
    pub threads: usize,
    pub particles: usize,
    pub steps: u64,
    pub wall_time_s: f64,
    pub particle_steps_per_second: f64,
    pub stages: StageTimes,
    pub listed_pairs: usize,
    pub engine_bytes: usize,
}

/// Step the bed `warmup` steps, then time `steps` more, on a pool of `threads` threads.
pub fn static_bed(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    threads: usize,
    warmup: u64,
    steps: u64,
) -> Result<BenchResult, DemError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| DemError::Invalid {
            name: "threads",
            value: threads as f64,
            expected: "a pool could not be built",
        })?;
    pool.install(|| {
        let mut w = bed_world(spec, pos, radius, spec.friction)?;
        w.run(warmup);
        w.counters = StageTimes::default();
        let t = Instant::now();
        w.run(steps);
        let wall = t.elapsed().as_secs_f64();
        Ok(BenchResult {
            threads,
            particles: w.particles().len(),
            steps,
            wall_time_s: wall,
            particle_steps_per_second: w.particles().len() as f64 * steps as f64 / wall,
            stages: w.counters.clone(),
            listed_pairs: w.listed_pairs(),
            engine_bytes: w.memory_bytes(),
        })
    })
}

/// Peak resident memory of this process (bytes), from /proc/self/status (Linux).
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The impact benchmark of `shared/bench/liggghts/impact.in`: the paper's projectile (5 cm,
/// 0.3 kg) started `gap` above the highest grain top, at the speed of a 0.30 m fall from 5 m/s
/// less the gap, then `steps` steps.
pub fn impact(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    threads: usize,
    steps: u64,
) -> Result<BenchResult, DemError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| DemError::Invalid {
            name: "threads",
            value: threads as f64,
            expected: "a pool could not be built",
        })?;
    pool.install(|| {
        let mut w = bed_world(spec, pos, radius, spec.friction)?;
        let gap = 1.0e-3;
        let rp = 0.025;
        let top = pos
            .iter()
            .zip(radius)
            .map(|(p, r)| p.z + r)
            .fold(0.0, f64::max);
        let v = (25.0 + 2.0 * spec.gravity * (0.30 - gap)).sqrt();
        let mat = dem::Material {
            density: 0.3 / (std::f64::consts::PI / 6.0 * 0.05f64.powi(3)),
            ..spec.material
        };
        w.set_body(
            dem::Body {
                pos: DVec3::new(0.0, 0.0, top + gap + rp),
                vel: DVec3::new(0.0, 0.0, -v),
                omega: DVec3::ZERO,
                radius: rp,
                mass: 0.3,
                force: DVec3::ZERO,
                torque: DVec3::ZERO,
                friction_grain: spec.friction,
                friction_wall: spec.wall_friction,
            },
            mat,
        )?;
        let t = Instant::now();
        w.run(steps);
        let wall = t.elapsed().as_secs_f64();
        Ok(BenchResult {
            threads,
            particles: w.particles().len(),
            steps,
            wall_time_s: wall,
            particle_steps_per_second: w.particles().len() as f64 * steps as f64 / wall,
            stages: w.counters.clone(),
            listed_pairs: w.listed_pairs(),
            engine_bytes: w.memory_bytes(),
        })
    })
}
