//! The drop (paper §3): the projectile falls analytically to just above the bed, then the
//! impact is simulated; probes sample the bottom-plate force and the projectile's state.

use crate::run::energy::{EnergyRow, EnergySummary};
use crate::run::snapshot::{self, Snapshot, When};
use crate::run::surface::{self, Rim};
use crate::setup::bed::{Bed, top_layer_mean_height, world_of_in};
use crate::setup::container::{CYLINDER, PLATE};
use crate::setup::scenario::{ReleaseReference, Scenario, SurfaceDefinition};
use dem::{Body, DVec3, DemError, StageTimes, World};
use serde::Serialize;
use std::time::Instant;

/// Gap (m) between the projectile and the first grain (or the plate) where the simulation
/// starts; the fall above it is analytic.
pub const START_GAP: f64 = 5.0e-4;

/// One row of `timeseries.csv`. Forces are maxima over the sample interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Sample {
    pub time_s: f64,
    pub bottom_force_n: f64,
    pub projectile_force_n: f64,
    pub projectile_z_m: f64,
    pub projectile_vz_m_s: f64,
    pub kinetic_energy_j: f64,
    /// The vertical force on the container as a whole: the plate's plus the cylinder wall's
    /// vertical part (friction of the grains and the projectile on it), what load cells under
    /// the whole cylinder measure (the paper's ref. [7]). A run folder from before this column:
    /// NaN.
    #[serde(default = "nan")]
    pub container_force_n: f64,
    /// The projectile's lowest point (m above the plate: a sphere's bottom, a mesh body's
    /// lowest vertex), its orientation (the quaternion w, x, y, z from its own frame to the
    /// world's) and its spin (rad/s), at the sample's end. NaN: a folder from before them.
    #[serde(default = "nan")]
    pub projectile_bottom_m: f64,
    #[serde(default = "nan4")]
    pub projectile_orientation: [f64; 4],
    #[serde(default = "nan3")]
    pub projectile_omega_rad_s: [f64; 3],
    /// Where the energy is (`output.energy_budget`; None: not asked for, or a folder from
    /// before the budget).
    #[serde(default)]
    pub energy: Option<EnergyRow>,
}

fn nan() -> f64 {
    f64::NAN
}

fn nan4() -> [f64; 4] {
    [f64::NAN; 4]
}

fn nan3() -> [f64; 3] {
    [f64::NAN; 3]
}

/// A peak of the bottom-plate force.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Peak {
    /// "P_b": the stress wave while the projectile is above the plate; "P_a": the projectile
    /// within one grain diameter of the plate (direct hit through the bed, or the bare plate).
    pub label: String,
    pub time_s: f64,
    /// (`force_N` in summary.json, as every unit in the files; `force_n` before 2026-12-21.)
    #[serde(rename = "force_N", alias = "force_n")]
    pub force_n: f64,
    /// Height of the projectile's lowest point above the plate at the peak (m).
    pub projectile_bottom_m: f64,
}

/// Whether the drop keeps every pair's force (an engine option, not part of a checkpoint):
/// snapshots and VTK frames list the contacts with their forces as the step used them.
pub fn records_pair_forces(s: &Scenario) -> bool {
    !s.output.snapshots.is_empty() || s.output.vtk_interval > 0.0
}

#[derive(Debug, Clone, Serialize)]
pub struct DropResult {
    pub samples: Vec<Sample>,
    pub peaks: Vec<Peak>,
    pub particles: usize,
    pub dt_s: f64,
    pub damping_a_s: f64,
    pub surface_m: f64,
    /// Time since release at which the projectile first touches the bed (or plate).
    pub contact_time_s: f64,
    pub impact_speed_m_s: f64,
    pub crater_depth_m: f64,
    /// The crater's rim on the settled surface at the end (`run::surface::rim` on the
    /// change of the surface profile); None: no crater a grain deep, or no rim inside the
    /// container.
    pub crater_rim: Option<Rim>,
    /// The surface profile about the axis before the impact and at the end: (radius m,
    /// height before m, height at the end m), one a bin of a mean diameter (`surface.csv`).
    pub surface_profile: Vec<(f64, f64, f64)>,
    pub reached_plate: bool,
    pub end_reason: RunEnd,
    /// Set when the run stopped because the state stopped being trustworthy.
    pub diverged: Option<String>,
    pub wall_time_s: f64,
    pub steps: u64,
    /// Seconds per engine stage, (name, seconds), summed over all segments of the run.
    pub stages: Vec<(String, f64)>,
    pub particle_steps: u64,
    /// The contact snapshots taken (see `output.snapshots`).
    #[serde(skip)]
    pub snapshots: Vec<Snapshot>,
    /// Where the energy went (`output.energy_budget`).
    pub energy: Option<EnergySummary>,
    /// The `[[meshes]]`' names, and per sample each one's force and torque about the origin
    /// (N, N m), means over the sample's steps.
    pub meshes: Vec<String>,
    pub mesh_rows: Vec<Vec<[f64; 6]>>,
}

/// Steps between two health checks of the world (NaN, grains through walls, deep overlaps).
pub const HEALTH_STEPS: u64 = 200;

/// Called after each sample with the time since release; false stops the run.
pub type DropProgress<'a> = &'a mut dyn FnMut(&Sample) -> bool;

/// Height of the projectile's centre at first contact when lowered along the axis onto the
/// grains (or the plate).
pub fn contact_height(pos: &[DVec3], radius: &[f64], r_body: f64) -> f64 {
    let mut z = r_body;
    for (p, r) in pos.iter().zip(radius) {
        let reach = r_body + r;
        let rho2 = p.x * p.x + p.y * p.y;
        if rho2 < reach * reach {
            z = z.max(p.z + (reach * reach - rho2).sqrt());
        }
    }
    z
}

#[derive(Debug, thiserror::Error)]
pub enum DropError {
    #[error(transparent)]
    Dem(#[from] DemError),
    /// The state before the first step is already broken (e.g. grains deep inside each other).
    #[error(
        "the bed cannot be run as given: {0} (if the bed is sound, run.max_overlap may be set too low)"
    )]
    BadStart(dem::Divergence),
    /// The container mesh cannot be read, or does not hold the bed.
    #[error("{0}")]
    Container(String),
}

/// A drop in progress: the world and the probes' running state. Serialisable, so that a
/// checkpoint holds everything needed to continue bit for bit.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Impact {
    pub world: World,
    samples: Vec<Sample>,
    contact_time: f64,
    impact_speed: f64,
    crater: f64,
    min_bottom: f64,
    surface: f64,
    /// The bed's surface profile before the impact (`run::surface::profile` about the axis):
    /// the crater's rim is read off the change of it at the end.
    surface_before: Vec<(f64, f64)>,
    z_start: f64,
    t_start: f64,
    per_sample: u64,
    empty_bed: bool,
    /// Wall time spent in earlier segments (before a checkpoint and resume).
    wall_before_s: f64,
    /// Stage times of earlier segments, (name, seconds).
    stages_before: Vec<(String, f64)>,
    particle_steps_before: u64,
    /// The snapshots asked for, each with the best so far (the bottom force it was taken at,
    /// for the peak kinds).
    snap_plan: Vec<(When, f64, Option<Snapshot>)>,
    /// Kinetic, gravitational and elastic energy at the start (J): a damped, frictional
    /// system cannot end above it (`ENERGY_SLACK`).
    energy_start: f64,
    /// The kinetic energy at the start (J), the scale of the slack.
    kinetic_start: f64,
    /// The energy budget when the drop began (`output.energy_budget`; None: not summed).
    #[serde(default)]
    budget_start: Option<dem::Budget>,
    /// The rebound test's running state: a function of the samples, so not checkpointed
    /// (rebuilt from them after a resume).
    #[serde(skip)]
    rebound: ReboundWatch,
    /// The `[[meshes]]`: name and index among the world's walls and meshes; each sample's
    /// means of their force and torque (`DropResult::mesh_rows`).
    meshes: Vec<(String, usize)>,
    mesh_rows: Vec<Vec<[f64; 6]>>,
}

pub use crate::run::end::{REBOUND_FORCE_FRACTION, RunEnd};

/// What the end of a rebound is judged on, kept up to date sample by sample.
#[derive(Clone, Default)]
struct ReboundWatch {
    /// Samples looked at.
    seen: usize,
    /// The largest bottom force so far (N).
    fmax: f64,
    /// The time of the first sample of the current quiet stretch: the projectile moving up
    /// and touching nothing, the plate's force below `REBOUND_FORCE_FRACTION` of its rise.
    quiet_from: Option<f64>,
}

impl ReboundWatch {
    fn update(&mut self, samples: &[Sample]) {
        let Some(first) = samples.first() else {
            return;
        };
        let f0 = first.bottom_force_n;
        if self.seen == 0 {
            self.fmax = f0;
        }
        for x in &samples[self.seen..] {
            self.fmax = self.fmax.max(x.bottom_force_n);
            let quiet = x.projectile_force_n == 0.0
                && x.projectile_vz_m_s > 0.0
                && x.bottom_force_n < f0 + REBOUND_FORCE_FRACTION * (self.fmax - f0);
            self.quiet_from = if quiet {
                self.quiet_from.or(Some(x.time_s))
            } else {
                None
            };
        }
        self.seen = samples.len();
    }

    /// The impact is over: quiet for `quiet` s, and the projectile, in free flight upwards
    /// at `vz`, cannot come back down to where it is before `window_end`.
    fn over(&self, now: f64, quiet: f64, vz: f64, g: f64, window_end: f64) -> bool {
        self.quiet_from.is_some_and(|t| now - t >= quiet)
            && (g <= 0.0 || now + 2.0 * vz / g > window_end)
    }
}

/// How far above its starting energy a run may end, as a fraction of its starting kinetic
/// energy, before it counts as diverged: velocity Verlet does not conserve energy exactly,
/// but at alpha <= 1 by far less than this; a blow-up between two health checks adds more.
pub const ENERGY_SLACK: f64 = 0.02;

/// What the progress callback asks for after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// Return from `advance` now (to write a checkpoint, or because of a signal).
    Pause,
}

/// Called after each sample; its answer continues or pauses the run.
pub type DropControl<'a> = &'a mut dyn FnMut(&Sample) -> Control;

/// Whether the container mesh holds the bed: every grain within the mesh's bounds and above
/// its plate, none cut by the mesh (a mesh narrower than the cylinder the bed was prepared in).
fn holds_the_bed(
    s: &Scenario,
    m: &crate::setup::meshes::MeshContainer,
    pos: &[DVec3],
    radius: &[f64],
) -> Result<(), DropError> {
    let name = s.container.mesh.as_deref().unwrap_or_default();
    let meshes: Vec<&dem::TriMesh> = m.plate.iter().chain(m.wall.iter()).collect();
    let (lo, hi) = meshes
        .iter()
        .map(|x| x.bounds())
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), (a, b)| {
            (l.min(a), h.max(b))
        });
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let bins: Vec<dem::mesh::bins::Bins> = (meshes.iter())
        .map(|x| dem::mesh::bins::Bins::new(x, 4.0 * r_max))
        .collect();
    let mut near = Vec::new();
    for (k, (&p, &r)) in pos.iter().zip(radius).enumerate() {
        if p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y {
            return Err(DropError::Container(format!(
                "container.mesh = {name:?}: grain {k} of the bed, at ({:.4e}, {:.4e}, {:.4e}) m, lies outside the mesh's bounds ({:.4e}..{:.4e}, {:.4e}..{:.4e}) m: the bed is prepared in the cylinder of container.radius, which the mesh must hold",
                p.x, p.y, p.z, lo.x, hi.x, lo.y, hi.y
            )));
        }
        for (mesh, bins) in meshes.iter().zip(&bins) {
            near.clear();
            bins.near(mesh, p, r, &mut near);
            let t = dem::mesh::contacts::touches(mesh, &near, p, r, 1.0);
            // As `World::health` judges an overlap: a fraction of the grain's radius.
            if let Some(c) = (t.as_slice().iter()).find(|c| c.delta > s.run.max_overlap * r) {
                return Err(DropError::Container(format!(
                    "container.mesh = {name:?} cuts through the bed: grain {k}, at ({:.4e}, {:.4e}, {:.4e}) m, overlaps triangle {} by {:.3e} m",
                    p.x, p.y, p.z, c.tri, c.delta
                )));
            }
        }
    }
    Ok(())
}

impl Impact {
    /// Set up the drop: the bed in the container, the projectile just above it at the speed of
    /// its analytic fall, times counted from the release.
    pub fn start(s: &Scenario, bed: &Bed) -> Result<Self, DropError> {
        let spec = s.bed_spec();
        let pos: Vec<DVec3> = bed.pos.iter().map(|p| DVec3::from_array(*p)).collect();
        let meshes = crate::setup::mesh_input::container(s).map_err(DropError::Container)?;
        if let Some(m) = &meshes {
            holds_the_bed(s, m, &pos, &bed.radius)?;
        }
        let mut w = world_of_in(&spec, bed, s.material.friction, meshes.as_ref())?;
        // The user's own walls, after the container's, before a mesh projectile's surface.
        let mut named = Vec::new();
        let walls = crate::setup::mesh_input::named(s).map_err(DropError::Container)?;
        for (mut m, keys) in walls.into_iter().zip(&s.meshes) {
            if keys.young.is_some() || keys.poisson.is_some() {
                // Its own elastic constants, its contacts damped to the grains' restitution
                // (as the projectile's: `BedSpec::damping_between`).
                let g = s.material();
                let own = dem::Material {
                    young: keys.young.unwrap_or(g.young),
                    poisson: keys.poisson.unwrap_or(g.poisson),
                    ..g
                };
                m.material = Some(own);
                m.damping = spec.damping_between(&own, w.dt())?;
            }
            let name = m.name.clone();
            let at = w.add_mesh(m)?;
            named.push((name, w.walls().len() + at));
        }
        let dt = w.dt();
        let g = s.run.gravity;
        let rb = 0.5 * s.projectile.diameter;
        let surface = if pos.is_empty() {
            0.0
        } else {
            match s.bed.surface {
                SurfaceDefinition::MedianColumnTop => bed.stats.thickness_m,
                SurfaceDefinition::TopLayerMean => top_layer_mean_height(
                    &pos,
                    &bed.radius,
                    spec.container_radius,
                    0.5 * (spec.d_min + spec.d_max),
                    spec.d_max,
                ),
            }
        };
        // A mesh projectile: its centre of mass's height above its lowest point (`below`) in
        // place of the sphere's radius, and its first touch found under its footprint.
        let shape = match s.projectile_mesh() {
            None => None,
            Some(m) => {
                let mesh = m.load().map_err(DropError::Container)?;
                let friction = (s.projectile.friction, s.projectile.wall_friction);
                let mut b = Body::of_mesh(
                    &mesh,
                    s.projectile.mass,
                    DVec3::ZERO,
                    m.vertex_radius,
                    friction,
                )
                .map_err(|e| {
                    DropError::Container(format!("projectile.mesh = {:?}: {e}", m.path))
                })?;
                if let Some(sh) = &mut b.shape {
                    sh.smooth_angle = m.smooth_angle.to_radians();
                }
                Some(b)
            }
        };
        let below = shape.as_ref().map_or(rb, |b| b.pos.z - b.bottom());
        let z_release = surface
            + s.projectile.release_height
            + match s.projectile.release_height_reference {
                ReleaseReference::Bottom => below,
                ReleaseReference::Centre => 0.0,
            };
        let touch = match &shape {
            None => contact_height(&pos, &bed.radius, rb),
            Some(b) => {
                let shape = b.shape.as_ref().expect("a mesh body");
                let reach = (shape.local.vertices().iter())
                    .map(|v| (b.orientation * *v).truncate().length())
                    .fold(0.0, f64::max);
                // The grains under its footprint, or the plate, which its vertices meet as
                // spheres of their radius.
                let top = (pos.iter().zip(&bed.radius))
                    .filter(|(p, r)| p.truncate().length() < reach + **r)
                    .map(|(p, r)| p.z + r)
                    .fold(shape.vertex_radius, f64::max);
                top + below
            }
        };
        // Above the user's meshes too, where they lie under the projectile below its release.
        let footprint = shape.as_ref().map_or(rb, |b| b.radius);
        let touch = (named.iter())
            .map(|(_, at)| &w.meshes()[at - w.walls().len()])
            .filter_map(|m| {
                let (lo, hi) = m.mesh.bounds();
                let under =
                    lo.x < footprint && hi.x > -footprint && lo.y < footprint && hi.y > -footprint;
                (under && hi.z + below < z_release).then_some(hi.z + below)
            })
            .fold(touch, f64::max);
        let z_start = (touch + START_GAP).min(z_release);
        let v0 = s.projectile.speed;
        let v_start = (v0 * v0 + 2.0 * g * (z_release - z_start)).sqrt();
        let t_start = if g > 0.0 {
            (v_start - v0) / g
        } else {
            (z_release - z_start) / v0.max(1e-300)
        };
        let start = DVec3::new(0.0, 0.0, z_start);
        let body = match shape {
            Some(b) => Body {
                pos: start,
                vel: DVec3::new(0.0, 0.0, -v_start),
                ..b
            },
            None => Body {
                pos: start,
                vel: DVec3::new(0.0, 0.0, -v_start),
                omega: DVec3::ZERO,
                radius: rb,
                mass: s.projectile.mass,
                force: DVec3::ZERO,
                torque: DVec3::ZERO,
                friction_grain: s.projectile.friction,
                friction_wall: s.projectile.wall_friction,
                orientation: dem::DQuat::IDENTITY,
                shape: None,
            },
        };
        w.set_body(body, s.projectile_body_material(dt)?)?;
        w.set_time(t_start);
        w.set_precision(s.run.law_precision);
        w.set_record_pair_forces(records_pair_forces(s));
        w.set_energy_budget(s.output.energy_budget);
        // Grains that start overlapping (a bad bed file, say) are caught before any step.
        w.prime();
        w.health(s.run.max_overlap).map_err(DropError::BadStart)?;
        let kinetic_start = w.kinetic_energy();
        let energy_start = kinetic_start + w.potential_energy() + w.elastic_energy();
        Ok(Self {
            budget_start: s.output.energy_budget.then(|| w.budget()),
            energy_start,
            kinetic_start,
            rebound: ReboundWatch::default(),
            meshes: named,
            mesh_rows: Vec::new(),
            world: w,
            samples: Vec::new(),
            contact_time: f64::NAN,
            impact_speed: f64::NAN,
            crater: 0.0,
            min_bottom: f64::INFINITY,
            surface,
            surface_before: grain_profile(
                pos.iter().copied().zip(bed.radius.iter().copied()),
                spec.container_radius,
                0.5 * (spec.d_min + spec.d_max),
            ),
            z_start,
            t_start,
            per_sample: ((s.output.sample_interval / dt).round() as u64).max(1),
            empty_bed: pos.is_empty(),
            wall_before_s: 0.0,
            stages_before: Vec::new(),
            particle_steps_before: 0,
            snap_plan: s
                .output
                .snapshots
                .iter()
                .filter_map(|t| When::parse(t).ok())
                .map(|w| (w, f64::NEG_INFINITY, None))
                .collect(),
        })
    }

    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Run until the drop ends (Some(result)) or the callback pauses it (None; call again to
    /// go on). `s` must be the scenario the drop was started with.
    pub fn advance(&mut self, s: &Scenario, control: DropControl) -> Option<DropResult> {
        let clock = Instant::now();
        let w = &mut self.world;
        let g = s.run.gravity;
        let rb = 0.5 * s.projectile.diameter;
        let weight = s.projectile.mass * g;
        let n = w.particles().len();
        let per_sample = self.per_sample;
        let end_reason;
        let mut diverged = None;
        loop {
            let mut fb: f64 = 0.0;
            let mut fp: f64 = 0.0;
            let mut fc: f64 = 0.0;
            let (contact_time, impact_speed) = (&mut self.contact_time, &mut self.impact_speed);
            let (crater, min_bottom, surface) =
                (&mut self.crater, &mut self.min_bottom, self.surface);
            let mut sums = vec![[0.0f64; 6]; self.meshes.len()];
            let named = &self.meshes;
            w.run_watching(per_sample, |end| {
                for ((_, at), sum) in named.iter().zip(&mut sums) {
                    let (f, t) = (end.wall_force[*at], end.wall_torque[*at]);
                    for (x, v) in sum.iter_mut().zip([f.x, f.y, f.z, t.x, t.y, t.z]) {
                        *x += v;
                    }
                }
                let b = end.body.expect("body set");
                let contact = (b.force - DVec3::new(0.0, 0.0, -weight)).length();
                if contact > 0.0 && contact_time.is_nan() {
                    *contact_time = end.time;
                    *impact_speed = -b.vel.z;
                }
                let plate = end.wall_force.get(PLATE).map_or(0.0, |f| -f.z);
                fb = fb.max(plate);
                fc = fc.max(plate - end.wall_force.get(CYLINDER).map_or(0.0, |f| f.z));
                fp = fp.max(contact);
                let bottom = b.bottom();
                *crater = crater.max(surface - bottom);
                *min_bottom = min_bottom.min(bottom);
            });
            if !self.meshes.is_empty() {
                let n = per_sample as f64;
                self.mesh_rows
                    .push(sums.iter().map(|r| r.map(|x| x / n)).collect());
            }
            let b = w.body().expect("body set");
            // Once per sample (a pass over every grain): the sample's total and the rest test.
            let grains_energy = w.particles().kinetic_energy();
            let sample = Sample {
                time_s: w.time(),
                bottom_force_n: fb.max(0.0),
                projectile_force_n: fp,
                projectile_z_m: b.pos.z,
                projectile_vz_m_s: b.vel.z,
                kinetic_energy_j: grains_energy + b.kinetic_energy(),
                container_force_n: fc.max(0.0),
                projectile_bottom_m: b.bottom(),
                projectile_orientation: {
                    let q = b.orientation;
                    [q.w, q.x, q.y, q.z]
                },
                projectile_omega_rad_s: b.omega.to_array(),
                energy: self
                    .budget_start
                    .as_ref()
                    .map(|b0| EnergyRow::new(b0, &w.budget())),
            };
            self.samples.push(sample);
            if !self.snap_plan.is_empty() {
                let on_plate = b.bottom() < s.particles.diameter_max;
                let never_on_plate = self.min_bottom >= s.particles.diameter_max;
                for (when, best, snap) in &mut self.snap_plan {
                    let take = match when {
                        When::Peak => sample.bottom_force_n > *best,
                        When::PA => on_plate && sample.bottom_force_n > *best,
                        When::PB => never_on_plate && sample.bottom_force_n > *best,
                        When::At(t) => snap.is_none() && sample.time_s >= *t,
                    };
                    if take {
                        *best = sample.bottom_force_n;
                        *snap = Some(snapshot::take(
                            w,
                            when.label(),
                            sample.time_s,
                            sample.bottom_force_n,
                        ));
                    }
                }
            }
            // The projectile's overlap with the plate (z = 0), its lowest point over every step:
            // past run.max_overlap of its radius the contact law means nothing (the grains'
            // rule, `World::health`), and a projectile that went that deep and came back would
            // else be reported as a rebound.
            // (A mesh body's vertices meet the plate as spheres: `World::health` checks them.)
            if b.shape.is_none() && -self.min_bottom > s.run.max_overlap * rb {
                let d = format!(
                    "t = {:.4e} s: the projectile overlapped the plate by {:.3e} m, {:.1} % of its radius (more than run.max_overlap = {}: past what the contact law can mean); likely cause: a time step (dt = {:.3e} s) too long for its speed, or a speed the contact cannot stop",
                    w.time(),
                    -self.min_bottom,
                    100.0 * -self.min_bottom / rb,
                    s.run.max_overlap,
                    w.dt()
                );
                end_reason = RunEnd::Diverged(d.clone());
                diverged = Some(d);
                break;
            }
            // Every HEALTH_STEPS steps, and once more at the end.
            if w.steps() / HEALTH_STEPS != (w.steps() - per_sample) / HEALTH_STEPS
                && let Err(d) = w.health(s.run.max_overlap)
            {
                end_reason = RunEnd::Diverged(d.to_string());
                diverged = Some(d.to_string());
                break;
            }
            if !self.contact_time.is_nan() {
                let since = w.time() - self.contact_time;
                let grains_ke = grains_energy / n.max(1) as f64;
                if since > s.run.duration {
                    end_reason = RunEnd::Window {
                        duration_s: s.run.duration,
                    };
                    break;
                }
                if since > 5e-3
                    && b.vel.length() < s.run.rest_speed
                    && grains_ke < s.run.rest_energy
                {
                    end_reason = RunEnd::Rest;
                    break;
                }
                if b.vel.z > 0.0 && fp == 0.0 && b.pos.z > self.z_start {
                    end_reason = RunEnd::ReboundClear;
                    break;
                }
                if s.run.rebound_quiet_time > 0.0 && since > 5e-3 {
                    self.rebound.update(&self.samples);
                    let pending = self
                        .snap_plan
                        .iter()
                        .any(|(when, _, snap)| matches!(when, When::At(_)) && snap.is_none());
                    if !pending
                        && self.rebound.over(
                            w.time(),
                            s.run.rebound_quiet_time,
                            b.vel.z,
                            g,
                            self.contact_time + s.run.duration,
                        )
                    {
                        end_reason = RunEnd::ReboundQuiet;
                        break;
                    }
                }
            } else if w.time() - self.t_start > 1.0 {
                end_reason = RunEnd::NoContact;
                break;
            }
            if control(&sample) == Control::Pause {
                self.close_segment(clock);
                return None;
            }
        }
        let mut end_reason = end_reason;
        if diverged.is_none()
            && let Err(d) = self.world.health(s.run.max_overlap)
        {
            end_reason = RunEnd::Diverged(d.to_string());
            diverged = Some(d.to_string());
        }
        if diverged.is_none()
            && let Some(b) = self.world.body()
            && b.pos.z < 0.0
        {
            let d = format!(
                "t = {:.4e} s: the projectile's centre is {:.3e} m below the plate (it passed through it: the time step is too long for the projectile, or it is too small for the plate's contact to hold it)",
                self.world.time(),
                -b.pos.z
            );
            end_reason = RunEnd::Diverged(d.clone());
            diverged = Some(d);
        }
        if diverged.is_none() {
            let w = &self.world;
            let e = w.kinetic_energy() + w.potential_energy() + w.elastic_energy();
            let bound = self.energy_start + ENERGY_SLACK * self.kinetic_start + 1e-12;
            if !(e <= bound) {
                let d = format!(
                    "t = {:.4e} s: the energy rose from {:.6e} J to {:.6e} J (a damped system cannot gain energy; the time step is too long for these grains, or a blow-up came between two health checks)",
                    w.time(),
                    self.energy_start,
                    e
                );
                end_reason = RunEnd::Diverged(d.clone());
                diverged = Some(d);
            }
        }
        self.close_segment(clock);
        Some(self.result(s, end_reason, diverged))
    }

    /// Fold this segment's wall time and stage times into the totals kept across resumes.
    fn close_segment(&mut self, clock: Instant) {
        self.wall_before_s += clock.elapsed().as_secs_f64();
        let c = &self.world.counters;
        let rows = c.rows();
        if self.stages_before.is_empty() {
            self.stages_before = rows.iter().map(|(n, _, _)| (n.to_string(), 0.0)).collect();
        }
        for (acc, (_, t, _)) in self.stages_before.iter_mut().zip(&rows) {
            acc.1 += t;
        }
        self.particle_steps_before += c.particle_steps;
        self.world.counters = StageTimes::default();
    }

    /// The surface profile before and now, and the crater's rim on its change since the
    /// start (the same bins before and after, so that a bin's own bias cancels), about the
    /// projectile's axis.
    fn crater(&self, s: &Scenario) -> (Vec<(f64, f64, f64)>, Option<Rim>) {
        if self.empty_bed || self.surface_before.is_empty() {
            return (Vec::new(), None);
        }
        let p = self.world.particles();
        let d_mean = 0.5 * (s.particles.diameter_min + s.particles.diameter_max);
        // The settled surface: grains resting on something (a lower grain, a wall, the
        // projectile) and slower than `SETTLED_SPEED`. Ejecta still in the air when the run
        // ends (at the rebound, say) would otherwise stand as a rim 8 cm above the bed.
        let index: std::collections::HashMap<u32, usize> =
            p.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        let mut resting = vec![false; p.len()];
        for c in self.world.contacts() {
            let Some(a) = c.a.and_then(|id| index.get(&id).copied()) else {
                continue;
            };
            match c.b {
                dem::Partner::Grain(id) => {
                    if let Some(&b) = index.get(&id) {
                        // The upper of the two rests on the lower.
                        resting[if p.pos[a].z < p.pos[b].z { b } else { a }] = true;
                    }
                }
                dem::Partner::Wall(_) | dem::Partner::Body => resting[a] = true,
            }
        }
        let now = grain_profile(
            (0..p.len())
                .filter(|&k| resting[k] && p.vel[k].length() < SETTLED_SPEED)
                .map(|k| (p.pos[k], p.radius[k])),
            s.container.radius,
            d_mean,
        );
        let change: Vec<(f64, f64)> = now
            .iter()
            .zip(&self.surface_before)
            .map(|(a, b)| (a.0, a.1 - b.1))
            .collect();
        let both = now
            .iter()
            .zip(&self.surface_before)
            .map(|(a, b)| (a.0, b.1, a.1))
            .collect();
        (both, surface::rim(&change, 0.0, d_mean))
    }

    /// The result as it stands (for a finished run, or for one stopped early).
    pub fn result(&self, s: &Scenario, end_reason: RunEnd, diverged: Option<String>) -> DropResult {
        let w = &self.world;
        let rb = 0.5 * s.projectile.diameter;
        let (surface_profile, crater_rim) = self.crater(s);
        DropResult {
            peaks: find_peaks(&self.samples, rb, s.particles.diameter_max),
            particles: w.particles().len(),
            dt_s: w.dt(),
            damping_a_s: w.config().models.damping.a().unwrap_or(f64::NAN),
            surface_m: self.surface,
            contact_time_s: self.contact_time,
            impact_speed_m_s: self.impact_speed,
            crater_depth_m: if self.empty_bed {
                0.0
            } else {
                self.crater.max(0.0)
            },
            crater_rim,
            surface_profile,
            reached_plate: self.min_bottom < s.particles.diameter_max,
            end_reason,
            diverged,
            wall_time_s: self.wall_before_s,
            steps: w.steps(),
            stages: self.stages_before.clone(),
            particle_steps: self.particle_steps_before,
            samples: self.samples.clone(),
            snapshots: self.snap_plan.iter().filter_map(|x| x.2.clone()).collect(),
            meshes: self.meshes.iter().map(|m| m.0.clone()).collect(),
            mesh_rows: self.mesh_rows.clone(),
            energy: self.budget_start.as_ref().and_then(|b0| {
                let rows: Vec<EnergyRow> = self.samples.iter().filter_map(|x| x.energy).collect();
                EnergySummary::new(b0.kinetic(), b0.stored(), &rows)
            }),
        }
    }
}

impl DropResult {
    /// A LAMMPS-like table of the engine's stages over the whole run.
    pub fn stage_report(&self) -> String {
        let total: f64 = self.stages.iter().map(|x| x.1).sum::<f64>().max(1e-300);
        let mut s = format!("{:<12} {:>10} {:>7}\n", "stage", "time (s)", "%");
        for (n, t) in &self.stages {
            s += &format!("{:<12} {:>10.3} {:>7.1}\n", n, t, 100.0 * t / total);
        }
        s
    }
}

/// Run a whole drop without pauses.
pub fn run(s: &Scenario, bed: &Bed, progress: DropProgress) -> Result<DropResult, DropError> {
    let mut d = Impact::start(s, bed)?;
    let mut stopped = false;
    loop {
        let r = d.advance(s, &mut |x| {
            if progress(x) {
                Control::Continue
            } else {
                stopped = true;
                Control::Pause
            }
        });
        if let Some(r) = r {
            return Ok(r);
        }
        if stopped {
            return Ok(d.result(s, RunEnd::Interrupted, None));
        }
    }
}

/// The fastest a grain of the settled surface moves (m/s): a crater's wall still sliding is
/// surface, a grain thrown out and colliding in the air is not.
pub const SETTLED_SPEED: f64 = 1.0;

/// The bed's surface profile about the axis (`run::surface::profile`) in bins of one mean
/// diameter, out to a grain short of the wall (where the grains lean on it).
fn grain_profile(
    grains: impl Iterator<Item = (DVec3, f64)>,
    rc: f64,
    d_mean: f64,
) -> Vec<(f64, f64)> {
    let g: Vec<(DVec3, f64)> = grains.collect();
    surface::profile(&g, (0.0, 0.0), 0.0, d_mean, rc - d_mean)
}

/// Peaks of the bottom force: local maxima whose prominence (height above the higher of the
/// lowest points between it and the nearest higher force on either side) is at least a
/// quarter of their height, and whose height is at least 10 % of the largest force.
pub fn find_peaks(samples: &[Sample], r_body: f64, d_max: f64) -> Vec<Peak> {
    let f: Vec<f64> = samples.iter().map(|s| s.bottom_force_n).collect();
    let fmax = f.iter().copied().fold(0.0, f64::max);
    let mut peaks = Vec::new();
    if fmax <= 0.0 {
        return peaks;
    }
    for i in 0..f.len() {
        let left_ok = i == 0 || f[i] > f[i - 1];
        let right_ok = i + 1 == f.len() || f[i] >= f[i + 1];
        if !(left_ok && right_ok) || f[i] < 0.1 * fmax {
            continue;
        }
        let mut lmin = f[i];
        for j in (0..i).rev() {
            if f[j] > f[i] {
                break;
            }
            lmin = lmin.min(f[j]);
        }
        let mut rmin = f[i];
        for &x in &f[i + 1..] {
            if x > f[i] {
                break;
            }
            rmin = rmin.min(x);
        }
        if f[i] - lmin.max(rmin) < 0.25 * f[i] {
            continue;
        }
        let s = &samples[i];
        let bottom = if s.projectile_bottom_m.is_finite() {
            s.projectile_bottom_m
        } else {
            s.projectile_z_m - r_body
        };
        peaks.push(Peak {
            label: if bottom < d_max {
                "P_a".into()
            } else {
                "P_b".into()
            },
            time_s: s.time_s,
            force_n: f[i],
            projectile_bottom_m: bottom,
        });
    }
    peaks
}
