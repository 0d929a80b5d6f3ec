//! The angle of repose of a scenario's grains: a heap poured from a point source onto a
//! rough base (one layer of fixed grains of the same material and sizes), let come to rest,
//! and the slope of its flank. tan(theta_r) is the friction the penetration law of Uehara et
//! al. (PRL 90, 194301, 2003) takes as input, so the impact-laws comparison has no free
//! parameter.
//!
//! Why a poured heap on a rough base: a heap on the bare plate spreads (a sphere rolls on a
//! flat plate whatever its friction), and a collapsed column gives the lower angle of a
//! flow that stopped, not of a pile built grain by grain. The source is a disc of 2.5 mean
//! diameters on the axis, 4 d_max tall, one d_max above the apex and rising with it, so that
//! grains land at 0.3-0.7 m/s,
//! as slowly as a funnel held just above the pile. The heap is formed at the formed bed's
//! settling step (0.8 t_max, the damping calibrated at that step: `BedSpec::settle_dt`).

use crate::setup::bed::bed_world;
use crate::setup::scenario::Scenario;
use dem::{DVec3, World};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How a heap is poured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeapSpec {
    /// Grains poured (the fixed base not counted).
    pub grains: usize,
    /// Radius of the rough base (m); the heap's container wall stands one grain beyond it.
    pub base_radius: f64,
    /// The seed of the base's and the pour's random draws.
    pub seed: u64,
    /// Longest simulated time of the pour and the settle (s).
    pub max_time: f64,
}

impl Default for HeapSpec {
    fn default() -> Self {
        Self {
            grains: 2000,
            base_radius: 0.11,
            seed: 1,
            max_time: 20.0,
        }
    }
}

/// The source's radius, in mean grain diameters.
pub const SOURCE_RADIUS_D: f64 = 2.5;
/// Sectors the profile is taken in (its median over them is the heap's profile).
pub use crate::run::surface::SECTORS;
/// The flank fitted: from where the profile falls below this fraction of the apex height ...
pub const FIT_FROM: f64 = 0.8;
/// ... to where it falls below this one.
pub const FIT_TO: f64 = 0.2;
/// A free grain slower than this (m/s) counts as part of the pile when the source finds
/// the apex.
const PILE_SPEED: f64 = 0.2;
/// Simulated time between two looks at the source (s).
const LOOK_EVERY: f64 = 2.0e-3;

/// One heap at rest and what was measured on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heap {
    pub seed: u64,
    pub grains: usize,
    pub base_grains: usize,
    /// Its profile, flank and angle.
    #[serde(flatten)]
    pub shape: Measured,
    /// More than 1 % of the poured grains came within half a grain of the base's rim (the
    /// heap was too large for its base: its angle is then not the free heap's).
    pub touched_wall: bool,
    /// Mean kinetic energy per poured grain at the end (J) and whether the rest criteria of
    /// the bed (`bed.rest_energy`, `bed.rest_speed`) were met.
    pub final_energy_j: f64,
    pub at_rest: bool,
    pub simulated_s: f64,
    pub steps: u64,
    #[serde(skip)]
    pub wall_s: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum HeapError {
    #[error(transparent)]
    Dem(#[from] dem::DemError),
    #[error("heap: {0}")]
    Failed(String),
    #[error("interrupted")]
    Interrupted,
}

/// Grains of `d_min..d_max` placed at random, without overlap, on the plate inside
/// `radius` (random sequential addition until 2000 draws in a row fail): the rough base.
fn base_layer(rng: &mut Pcg64, radius: f64, d_min: f64, d_max: f64) -> Vec<(DVec3, f64)> {
    let cell = d_max;
    let n = (2.0 * radius / cell).ceil() as usize + 1;
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); n * n];
    let at = |p: DVec3| {
        let i = (((p.x + radius) / cell) as usize).min(n - 1);
        let j = (((p.y + radius) / cell) as usize).min(n - 1);
        (i, j)
    };
    let mut out: Vec<(DVec3, f64)> = Vec::new();
    let mut fails = 0;
    while fails < 2000 {
        let r = 0.5 * rng.random_range(d_min..=d_max);
        let rho = (radius - r) * rng.random_range(0.0f64..1.0).sqrt();
        let phi = rng.random_range(0.0..2.0 * PI);
        let p = DVec3::new(rho * phi.cos(), rho * phi.sin(), r);
        let (ci, cj) = at(p);
        let mut ok = true;
        'scan: for j in cj.saturating_sub(1)..=(cj + 1).min(n - 1) {
            for i in ci.saturating_sub(1)..=(ci + 1).min(n - 1) {
                for &q in &grid[i + n * j] {
                    let (pq, rq) = out[q as usize];
                    if (pq - p).length_squared() < (r + rq) * (r + rq) {
                        ok = false;
                        break 'scan;
                    }
                }
            }
        }
        if ok {
            grid[ci + n * cj].push(out.len() as u32);
            out.push((p, r));
            fails = 0;
        } else {
            fails += 1;
        }
    }
    out
}

/// The highest grain top near the axis among the pile (free grains at rest and the base).
fn apex(w: &World, within: f64, base_top: f64) -> f64 {
    let p = w.particles();
    let mut top = base_top;
    for k in 0..p.len() {
        let x = p.pos[k];
        if x.x.hypot(x.y) < within && p.vel[k].length() < PILE_SPEED {
            top = top.max(x.z + p.radius[k]);
        }
    }
    top
}

/// Mean kinetic energy per poured (free) grain and the fastest one.
fn free_agitation(w: &World) -> (f64, f64) {
    let p = w.particles();
    let (mut e, mut vmax, mut n) = (0.0, 0.0f64, 0usize);
    for k in 0..p.len() {
        if p.inv_mass[k] > 0.0 {
            e += 0.5 * p.mass[k] * p.vel[k].length_squared()
                + 0.5 * p.omega[k].length_squared() / p.inv_inertia[k];
            vmax = vmax.max(p.vel[k].length());
            n += 1;
        }
    }
    (e / n.max(1) as f64, vmax)
}

/// Pour one heap of the scenario's grains (material, sizes, friction, rolling resistance,
/// damping) and measure it. `stop` is looked at every few ms of simulated time.
pub fn pour(s: &Scenario, h: &HeapSpec, stop: &dyn Fn() -> bool) -> Result<Heap, HeapError> {
    let clock = std::time::Instant::now();
    let mut spec = s.bed_spec();
    let (d_min, d_max) = (spec.d_min, spec.d_max);
    let d_mean = 0.5 * (d_min + d_max);
    spec.container_radius = h.base_radius + d_max;
    spec.seed = h.seed;
    let mut w = bed_world(&spec, &[], &[], s.material.friction)?;
    let dt = spec.settle_dt(&spec.material)?;
    w.set_dt(dt)?;
    w.set_damping(spec.damping_for(spec.material, dt)?)?;
    let mut rng = Pcg64::seed_from_u64(h.seed ^ 0x4EA9_0000_0000_0001);
    let base = base_layer(&mut rng, h.base_radius, d_min, d_max);
    w.reserve(base.len() + h.grains);
    for (p, r) in &base {
        w.add_particle(*p, DVec3::ZERO, *r)?;
    }
    {
        // Fixed grains: no kick moves them (their mass still enters the contact law).
        let p = w.particles_mut();
        for k in 0..base.len() {
            p.inv_mass[k] = 0.0;
            p.inv_inertia[k] = 0.0;
        }
    }
    let base_top = if base.is_empty() {
        0.0
    } else {
        base.iter().map(|(_, r)| 2.0 * r).sum::<f64>() / base.len() as f64
    };
    let r_src = SOURCE_RADIUS_D * d_mean;
    let look = ((LOOK_EVERY / dt).ceil() as u64).max(1);
    // One look's worth of steps, the health check and the stop.
    let advance = |w: &mut World, steps: &mut u64| -> Result<(), HeapError> {
        w.run(look);
        *steps += look;
        w.health(crate::setup::bed::BED_MAX_OVERLAP)
            .map_err(|d| HeapError::Failed(format!("the heap diverged: {d}")))?;
        if stop() {
            return Err(HeapError::Interrupted);
        }
        Ok(())
    };
    let t0 = w.time();
    let mut added = 0usize;
    // The bottom of the last batch's spawn zone and the batch's first id: the next batch
    // waits until every grain centre of it has fallen below that (a grain resting on the
    // apex, d_max below the zone, has).
    let mut last: Option<(f64, u32)> = None;
    let mut steps = 0u64;
    let mut next_id = base.len() as u32;
    while added < h.grains {
        let clear = last.is_none_or(|(z_lo, first)| {
            let p = w.particles();
            (0..p.len()).all(|k| p.id[k] < first || p.pos[k].z < z_lo)
        });
        if clear {
            let z_lo = apex(&w, r_src + d_max, base_top) + d_max;
            let height = 4.0 * d_max;
            // Grains still falling through the zone (the last batch's, below its own zone
            // but above the apex) are kept clear of.
            let p = w.particles();
            let near: Vec<(DVec3, f64)> = (0..p.len())
                .filter(|&k| {
                    let x = p.pos[k];
                    x.z + p.radius[k] > z_lo - d_max && x.x.hypot(x.y) < r_src + d_max
                })
                .map(|k| (p.pos[k], p.radius[k]))
                .collect();
            let batch = batch_of(
                &mut rng,
                (r_src, z_lo, height),
                (d_min, d_max),
                &near,
                h.grains - added,
            );
            let first = next_id;
            for (p, r) in &batch {
                next_id = w.add_particle(*p, DVec3::ZERO, *r)? + 1;
            }
            added += batch.len();
            last = Some((z_lo, first));
        }
        advance(&mut w, &mut steps)?;
        if w.time() - t0 > h.max_time {
            return Err(HeapError::Failed(format!(
                "the pour of {} grains did not finish within {} s of simulated time",
                h.grains, h.max_time
            )));
        }
    }
    // Settle until at rest by the bed's criteria, or half a second.
    let t_poured = w.time();
    let (mut e, mut vmax) = free_agitation(&w);
    while !(e < s.bed.prep.rest_energy && vmax < s.bed.prep.rest_speed)
        && w.time() - t_poured < 0.5
        && w.time() - t0 < h.max_time
    {
        advance(&mut w, &mut steps)?;
        (e, vmax) = free_agitation(&w);
    }
    let at_rest = e < s.bed.prep.rest_energy && vmax < s.bed.prep.rest_speed;
    let p = w.particles();
    let free: Vec<(DVec3, f64)> = (0..p.len())
        .filter(|&k| p.inv_mass[k] > 0.0)
        .map(|k| (p.pos[k], p.radius[k]))
        .collect();
    // More than one grain in a hundred at the base's rim: the pile itself reached it (a
    // grain or two that rolled out along the base do not change the flank).
    let at_rim = free
        .iter()
        .filter(|(x, r)| x.x.hypot(x.y) + r > h.base_radius - 0.5 * d_max)
        .count();
    let touched_wall = at_rim * 100 > free.len();
    let m = measure(&free, base_top, d_mean, h.base_radius).map_err(HeapError::Failed)?;
    Ok(Heap {
        seed: h.seed,
        grains: free.len(),
        base_grains: base.len(),
        shape: m,
        touched_wall,
        final_energy_j: e,
        at_rest,
        simulated_s: w.time() - t0,
        steps,
        wall_s: clock.elapsed().as_secs_f64(),
    })
}

/// Up to `want` grains at random in the source's disc of radius `r_src` between `z_lo` and
/// `z_lo + height`, at a packing fraction of about 0.3, overlapping neither each other nor
/// the grains `near`.
fn batch_of(
    rng: &mut Pcg64,
    (r_src, z_lo, height): (f64, f64, f64),
    (d_min, d_max): (f64, f64),
    near: &[(DVec3, f64)],
    want: usize,
) -> Vec<(DVec3, f64)> {
    let v_mean = crate::setup::bed::mean_volume(d_min, d_max);
    let fit = ((0.3 * PI * r_src * r_src * height / v_mean) as usize).max(1);
    let mut out: Vec<(DVec3, f64)> = Vec::new();
    let mut tries = 0;
    while out.len() < fit.min(want) && tries < 200 * fit {
        tries += 1;
        let r = 0.5 * rng.random_range(d_min..=d_max);
        let rho = (r_src - r).max(0.0) * rng.random_range(0.0f64..1.0).sqrt();
        let phi = rng.random_range(0.0..2.0 * PI);
        let z = z_lo + r + rng.random_range(0.0..(height - 2.0 * r).max(1e-9));
        let p = DVec3::new(rho * phi.cos(), rho * phi.sin(), z);
        if out
            .iter()
            .chain(near)
            .all(|(q, rq)| (*q - p).length_squared() >= (r + rq) * (r + rq))
        {
            out.push((p, r));
        }
    }
    out
}

/// What is measured on a heap's free grains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// The flank's angle (degrees) from the median profile over the sectors.
    pub angle_deg: f64,
    /// Each sector's own angle (degrees): the spread within one heap.
    pub sector_angles_deg: Vec<f64>,
    /// Apex height above the base's top (m), and the radius where the pile ends (m).
    pub apex_m: f64,
    pub toe_m: f64,
    /// The radii of the fitted flank (m) and the fit h = intercept + slope r (m).
    pub fit_from_m: f64,
    pub fit_to_m: f64,
    pub intercept_m: f64,
    pub slope: f64,
    /// The median profile: (radius m, height above the base m), one point per bin of one mean
    /// diameter.
    pub profile: Vec<(f64, f64)>,
}

/// The flank of a profile (r, h), h falling from its apex: the least-squares line through
/// the bins from the first below `FIT_FROM` of the apex height to the last at or above
/// `FIT_TO` of it. Returns (intercept, slope, r from, r to), or None with fewer than 3 bins.
pub fn flank_fit(profile: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let (k_top, top) = profile
        .iter()
        .enumerate()
        .map(|(k, p)| (k, p.1))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if top <= 0.0 {
        return None;
    }
    let from = (k_top..profile.len()).find(|&k| profile[k].1 < FIT_FROM * top)?;
    let to = (from..profile.len())
        .take_while(|&k| profile[k].1 >= FIT_TO * top)
        .last()?;
    let pts = &profile[from..=to];
    if pts.len() < 3 {
        return None;
    }
    let f = crate::fit::linear_fit(pts)?;
    Some((f.intercept, f.slope, pts[0].0, pts[pts.len() - 1].0))
}

/// The heap's profile and flank from its grains (centre, radius): in `SECTORS` sectors and
/// radial bins of one mean diameter, each cell's highest grain top above `base_top`; the
/// profile is the median over the sectors.
pub fn measure(
    grains: &[(DVec3, f64)],
    base_top: f64,
    d_mean: f64,
    r_max: f64,
) -> Result<Measured, String> {
    let cells = crate::run::surface::sectors(grains, (0.0, 0.0), base_top, d_mean, r_max);
    let profile = crate::run::surface::median(&cells, d_mean);
    let centre = |b: usize| (b as f64 + 0.5) * d_mean;
    let (intercept, slope, from, to) = flank_fit(&profile).ok_or_else(|| {
        format!(
            "no flank to fit: the heap of {} grains is too small or flat",
            grains.len()
        )
    })?;
    let sector_angles_deg = cells
        .iter()
        .filter_map(|c| {
            let pr: Vec<(f64, f64)> = c.iter().enumerate().map(|(b, &h)| (centre(b), h)).collect();
            flank_fit(&pr).map(|f| (-f.1).atan().to_degrees())
        })
        .collect();
    let apex = profile.iter().map(|p| p.1).fold(0.0, f64::max);
    let toe = profile
        .iter()
        .rev()
        .find(|p| p.1 > 0.5 * d_mean)
        .map_or(0.0, |p| p.0 + 0.5 * d_mean);
    Ok(Measured {
        angle_deg: (-slope).atan().to_degrees(),
        sector_angles_deg,
        apex_m: apex,
        toe_m: toe,
        fit_from_m: from,
        fit_to_m: to,
        intercept_m: intercept,
        slope,
        profile,
    })
}

/// Heaps of one scenario over realisations (each its own seed) and the angle with its
/// interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Repose {
    pub heaps: Vec<Heap>,
    /// Mean angle (degrees) over the heaps, its 95 % interval (Student-t; None for one heap).
    pub angle_deg: f64,
    pub angle_ci_deg: Option<(f64, f64)>,
    /// tan of the mean angle and of its interval's ends: the friction mu of Uehara's law.
    pub mu: f64,
    pub mu_ci: Option<(f64, f64)>,
    /// What was poured (grains per heap, base radius) and the material's keys that set the
    /// angle, as text, for the report.
    pub spec: HeapSpec,
    pub material: String,
}

impl Repose {
    pub fn of(heaps: Vec<Heap>, spec: HeapSpec, s: &Scenario) -> Option<Repose> {
        let angles: Vec<f64> = heaps.iter().map(|h| h.shape.angle_deg).collect();
        let st = crate::stats::Stat::of(&angles)?;
        let tan = |a: f64| a.to_radians().tan();
        Some(Repose {
            angle_deg: st.mean,
            angle_ci_deg: st.ci,
            mu: tan(st.mean),
            mu_ci: st.ci.map(|(a, b)| (tan(a.max(0.0)), tan(b.min(89.9)))),
            heaps,
            spec,
            material: material_text(s),
        })
    }

    /// "22.1 [21.0, 23.2] deg (N = 5)".
    pub fn angle_text(&self) -> String {
        match self.angle_ci_deg {
            Some((a, b)) => format!(
                "{:.1} [{a:.1}, {b:.1}] deg (N = {})",
                self.angle_deg,
                self.heaps.len()
            ),
            None => format!("{:.1} deg (N = 1)", self.angle_deg),
        }
    }

    pub fn mu_text(&self) -> String {
        match self.mu_ci {
            Some((a, b)) => format!("{:.3} [{a:.3}, {b:.3}]", self.mu),
            None => format!("{:.3}", self.mu),
        }
    }
}

/// The keys that set a heap's angle.
pub fn material_text(s: &Scenario) -> String {
    format!(
        "material.friction = {}, material.rolling_friction = {}, material.restitution = {}, grains {}-{} mm",
        s.material.friction,
        s.material.rolling_friction,
        s.material.restitution,
        1e3 * s.particles.diameter_min,
        1e3 * s.particles.diameter_max
    )
}

/// `n` heaps of scenario `s`, heap k with the seed `setup::scenario::realisation_seed(run.seed,
/// k)`, `jobs` at a time; `each` is told of every heap poured.
pub fn repose(
    s: &Scenario,
    n: usize,
    grains: usize,
    jobs: usize,
    stop: &(dyn Fn() -> bool + Sync),
    each: &(dyn Fn(&Heap) + Sync),
) -> Result<Repose, HeapError> {
    use rayon::prelude::*;
    let spec = HeapSpec {
        grains,
        ..HeapSpec::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| HeapError::Failed(e.to_string()))?;
    let heaps: Result<Vec<Heap>, HeapError> = pool.install(|| {
        (0..n)
            .into_par_iter()
            .map(|k| {
                let one = HeapSpec {
                    seed: crate::setup::scenario::realisation_seed(s.run.seed, k),
                    ..spec.clone()
                };
                // Each heap on one thread: the heaps run side by side.
                let mut s1 = s.clone();
                s1.run.threads = 1;
                let h = pour(&s1, &one, stop)?;
                each(&h);
                Ok(h)
            })
            .collect()
    });
    let heaps = heaps?;
    Repose::of(heaps, spec, s).ok_or_else(|| HeapError::Failed("no heap was measured".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cone of slope 0.5 built of grains on a lattice: the measured angle is atan(0.5).
    #[test]
    fn a_lattice_cone_measures_its_slope() {
        let d = 4.5e-3;
        let mut g = Vec::new();
        let (apex, slope) = (0.03, 0.5);
        let mut x: f64 = -0.1;
        while x <= 0.1 {
            let mut y: f64 = -0.1;
            while y <= 0.1 {
                let top = apex - slope * x.hypot(y);
                let mut z = 0.5 * d;
                while z + 0.5 * d <= top {
                    g.push((DVec3::new(x, y, z), 0.5 * d));
                    z += d;
                }
                y += 0.5 * d;
            }
            x += 0.5 * d;
        }
        let m = measure(&g, 0.0, d, 0.11).unwrap();
        assert!(
            (m.angle_deg - 0.5f64.atan().to_degrees()).abs() < 2.0,
            "{m:?}"
        );
        assert!(m.sector_angles_deg.len() == SECTORS);
        assert!((m.apex_m - apex).abs() < 1.5 * d, "{}", m.apex_m);
    }

    #[test]
    fn a_flat_profile_has_no_flank() {
        assert!(flank_fit(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]).is_none());
        let cone: Vec<(f64, f64)> = (0..20)
            .map(|k| (k as f64, (10.0 - k as f64).max(0.0)))
            .collect();
        let (a, b, from, to) = flank_fit(&cone).unwrap();
        assert!(
            (b + 1.0).abs() < 1e-12 && (a - 10.0).abs() < 1e-9,
            "{a} {b}"
        );
        assert!(from >= 2.0 && to <= 8.0, "{from} {to}");
    }
}
