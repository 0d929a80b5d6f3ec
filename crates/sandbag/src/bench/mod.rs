//! The speed benchmarks: a settled bed stepped at rest, timed by the engine's stage counters
//! (`table`: `sandbag bench`; `scaling`: `sandbag bench --scaling`), the impact, and a stream
//! pass that prices the memory traffic alone.

pub mod dem8;
pub mod issue;
pub mod roofline;
pub mod scaling;
mod source;
pub mod table;

pub(crate) use source::TempFile;
pub use source::{Asked, Print, Source, check, median_by, range_of};

use crate::setup::bed::{BedSpec, bed_world_in};
use crate::setup::meshes::MeshContainer;
use dem::{DVec3, DemError, Precision, StageTimes, StepCost, World};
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
    pub touching_pairs: usize,
    pub engine_bytes: usize,
    /// What a timed step read, wrote and computed, counted: the mean of a sample every
    /// `COST_EVERY` steps (the roofline's figures).
    pub cost: StepCost,
}

/// Steps between two samples of the roofline's counts: a sample's pass over the pairs costs
/// about a step, outside the timing; a stretch's own first half kick, about 1/500 of it.
const COST_EVERY: u64 = 500;

/// How the benchmarked steps run, beyond the bed's law.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepOptions {
    /// Sum the energy budget's losses in the force pass (`dem::World::set_energy_budget`).
    pub energy_budget: bool,
    /// The grain-pair law's precision (`dem::Precision`).
    pub precision: Precision,
}

/// Step the bed `warmup` steps, then time `steps` more, on a pool of `threads` threads.
pub fn static_bed(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    threads: usize,
    warmup: u64,
    steps: u64,
    options: StepOptions,
    container: Option<&MeshContainer>,
) -> Result<BenchResult, DemError> {
    timed(spec, pos, radius, threads, steps, container, |w| {
        w.set_energy_budget(options.energy_budget);
        w.set_precision(options.precision);
        run_stoppable(w, warmup)
    })
}

/// `steps` steps in stretches of `COST_EVERY`, ended by the process's stop (a signal:
/// `dem::cancel::requested`) between two: a benchmark of minutes ends within a stretch.
fn run_stoppable(w: &mut World, steps: u64) -> Result<(), DemError> {
    let mut left = steps;
    while left > 0 {
        if dem::cancel::requested() {
            return Err(DemError::Cancelled);
        }
        let n = left.min(COST_EVERY);
        w.run(n);
        left -= n;
    }
    Ok(())
}

/// On a pool of `threads` threads: the bed in its container (the paper's, or `container`'s
/// meshes), `setup` (untimed), then `steps` timed steps.
fn timed(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    threads: usize,
    steps: u64,
    container: Option<&MeshContainer>,
    setup: impl FnOnce(&mut World) -> Result<(), DemError> + Send,
) -> Result<BenchResult, DemError> {
    let pool = pool(threads)?;
    pool.install(|| {
        let mut w = bed_world_in(spec, pos, radius, spec.friction, container)?;
        setup(&mut w)?;
        w.counters = StageTimes::default();
        // In stretches, the roofline's counts sampled between them (outside the timing): the
        // same steps and bits as one run, an impact's changing contacts averaged.
        let mut wall = 0.0;
        let mut costs = Vec::new();
        let mut left = steps;
        while left > 0 {
            if dem::cancel::requested() {
                return Err(DemError::Cancelled);
            }
            let n = left.min(COST_EVERY);
            let t = Instant::now();
            w.run(n);
            wall += t.elapsed().as_secs_f64();
            costs.push(w.step_cost());
            left -= n;
        }
        Ok(BenchResult {
            threads,
            particles: w.particles().len(),
            steps,
            wall_time_s: wall,
            particle_steps_per_second: w.particles().len() as f64 * steps as f64 / wall,
            stages: w.counters.clone(),
            listed_pairs: w.listed_pairs(),
            touching_pairs: w.touching_pairs(),
            engine_bytes: w.memory_bytes(),
            cost: StepCost::mean(&costs),
        })
    })
}

/// A pool of `threads` threads for one measurement.
fn pool(threads: usize) -> Result<rayon::ThreadPool, DemError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| DemError::Invalid {
            name: "threads",
            value: threads as f64,
            expected: "a pool could not be built",
        })
}

/// Peak resident memory of this process (bytes), from /proc/self/status (Linux).
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The machine's own price of the gather's per-grain memory traffic at a size: on each of
/// `threads` threads, passes over its share of `grains` grains' velocity, spin and position
/// (read and written), reference position, inverse mass and inertia and one accumulator
/// (read), with the kicks' and drift's arithmetic; no pair sums and no crossing slots (the
/// gather's reads of other blocks' accumulators). Returns ns per grain and pass
/// (thread-seconds). The scaling run prints it beside each row: how much of the growth of the
/// cost with the bed's size this machine's caches and memory impose on a pass that streams
/// those bytes and does almost nothing else.
pub fn stream_probe(grains: usize, threads: usize) -> Result<f64, DemError> {
    let pool = pool(threads)?;
    let share = grains.div_ceil(threads.max(1)).max(1);
    // As many passes as the scaling run's steps: at least 3e7 grain-passes.
    let passes = (3.0e7 / grains.max(1) as f64).ceil().max(20.0) as u32;
    let (h, dt) = (1.0e-6, 2.0e-6);
    let seconds: Vec<f64> = pool.broadcast(|_| {
        // Each thread first touches its own arrays, as the engine's blocks are. The arrays
        // are cut from one allocation at staggered offsets, so that where they lie (separate
        // large allocations tend to start at one offset within a page, and a store to one
        // then delays loads of the others at that offset: 4K aliasing) does not move the
        // floor this is meant to be.
        const PAD: usize = 11;
        let mut vecs = vec![DVec3::ZERO; 4 * share + 6 * PAD];
        let (v, rest) = vecs.split_at_mut(share);
        let (w, rest) = rest[PAD..].split_at_mut(share);
        let (x, rest) = rest[2 * PAD..].split_at_mut(share);
        let xr = &mut rest[3 * PAD..][..share];
        x.fill(DVec3::ONE);
        xr.fill(DVec3::ONE);
        let xr = &*xr;
        let scalars = vec![1.0f64; 2 * share + 2 * PAD];
        let (im, ii) = (&scalars[..share], &scalars[share + 2 * PAD..][..share]);
        let acc = vec![[1.0e-9f64; 8]; share];
        let pass = |v: &mut [DVec3], w: &mut [DVec3], x: &mut [DVec3]| {
            let mut m = 0.0f64;
            for k in 0..v.len() {
                let a = &acc[k];
                let (f, t) = (DVec3::new(a[0], a[1], a[2]), DVec3::new(a[4], a[5], a[6]));
                v[k] += (h * im[k]) * f;
                w[k] += (h * ii[k]) * t;
                v[k] += (h * im[k]) * f;
                w[k] += (h * ii[k]) * t;
                x[k] += dt * v[k];
                m = m.max((x[k] - xr[k]).length_squared());
            }
            m
        };
        std::hint::black_box(pass(v, w, x));
        let t = Instant::now();
        for _ in 0..passes {
            std::hint::black_box(pass(v, w, x));
        }
        t.elapsed().as_secs_f64()
    });
    let total: f64 = seconds.iter().sum();
    Ok(total * 1e9 / (share * threads.max(1)) as f64 / passes as f64)
}

/// The impact benchmark of `bench/liggghts/impact.in`: the paper's projectile (5 cm,
/// 0.3 kg) started `gap` above the highest grain top, at the speed of a 0.30 m fall from 5 m/s
/// less the gap, then `steps` steps.
pub fn impact(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    threads: usize,
    steps: u64,
    precision: Precision,
    container: Option<&MeshContainer>,
) -> Result<BenchResult, DemError> {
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
    timed(spec, pos, radius, threads, steps, container, |w| {
        w.set_precision(precision);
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
                orientation: dem::DQuat::IDENTITY,
                shape: None,
            },
            mat,
        )
    })
}

/// The bed `pos` (in a cylinder of radius `rc`) made a bed of radius `r`: its grains inside `r`
/// where that is narrower, else tiled side by side (`tiled_bed`). The scaling run's rows and
/// the DEM8 bench's.
pub fn bed_of_radius(
    pos: &[DVec3],
    radius: &[f64],
    rc: f64,
    d_max: f64,
    r: f64,
) -> (Vec<DVec3>, Vec<f64>) {
    if r <= rc {
        pos.iter()
            .zip(radius)
            .filter(|(p, r0)| p.x.hypot(p.y) <= r - *r0)
            .map(|(p, r0)| (*p, *r0))
            .unzip()
    } else {
        tiled_bed(pos, radius, rc, d_max, r)
    }
}

/// A wider bed of the same kind, for the scaling run: the grains of `pos` inside the square
/// inscribed in their cylinder (radius `rc`) are repeated side by side over the plate and cut
/// to a cylinder of `radius`. Where copies meet, a grain that would overlap an earlier one by
/// more than 2 % of its radius is dropped (the source is not periodic), so the seams are a
/// little looser than the bed; the warm-up steps settle them.
pub fn tiled_bed(
    pos: &[DVec3],
    radius: &[f64],
    rc: f64,
    d_max: f64,
    target: f64,
) -> (Vec<DVec3>, Vec<f64>) {
    let half = (rc - d_max) / std::f64::consts::SQRT_2;
    let side = 2.0 * half;
    let tile: Vec<(DVec3, f64)> = pos
        .iter()
        .zip(radius)
        .filter(|(p, _)| p.x.abs() < half && p.y.abs() < half)
        .map(|(p, r)| (*p, *r))
        .collect();
    let n = (target / side).ceil() as i64 + 1;
    let cell = d_max;
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    let key = |p: DVec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let (mut out_p, mut out_r): (Vec<DVec3>, Vec<f64>) = (Vec::new(), Vec::new());
    for ix in -n..=n {
        for iy in -n..=n {
            let shift = DVec3::new(ix as f64 * side, iy as f64 * side, 0.0);
            for &(p, r) in &tile {
                let q = p + shift;
                if q.x.hypot(q.y) > target - r {
                    continue;
                }
                let (cx, cy, cz) = key(q);
                let mut clash = false;
                'scan: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            for &k in grid
                                .get(&(cx + dx, cy + dy, cz + dz))
                                .map_or(&[][..], |v| v)
                            {
                                let reach = r + out_r[k] - 0.02 * r;
                                if (out_p[k] - q).length_squared() < reach * reach {
                                    clash = true;
                                    break 'scan;
                                }
                            }
                        }
                    }
                }
                if !clash {
                    grid.entry((cx, cy, cz)).or_default().push(out_p.len());
                    out_p.push(q);
                    out_r.push(r);
                }
            }
        }
    }
    (out_p, out_r)
}
