//! Bed preparation (paper §2, §4): random non-overlapping generation in the cylinder,
//! settling under gravity, trimming to the thickness, the friction change after deposition,
//! and the measures of the result (surface height, packing fraction, coordination).
//!
//! Settling runs first with a softened modulus (E/100, hence a 10x longer time step), then at
//! the real modulus until at rest, as the LIGGGHTS bed in `bench/liggghts` was made. The
//! softened stage ends once its kinetic energy is down (its rattlers are left to the stage at
//! the real modulus, which meets both rest criteria), and every stage after it, where the
//! bed is formed and its contacts quasi-static, runs with a time step `SETTLE_DT_FACTOR`
//! times the drop's (see there).

use crate::setup::bed_models::BedModels;
use crate::setup::container::add_container;
use dem::restitution::calibrate_damping;
use dem::{DVec3, Damping, DemError, Material, Rolling, ShearForm, World, WorldConfig};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Steps run at each of the intermediate moduli on the way back to the real one (at the
/// settling step: as long in simulated time as 1000 of the drop's steps).
const STIFFEN_STEPS: u64 = (1000.0 / SETTLE_DT_FACTOR) as u64;

/// The time step of a formed bed's settling (stiffening, settling at the real modulus, after a
/// cut, through a friction change) over the drop's: 4, i.e. 0.8 of the stability limit t_max
/// (the drop runs at alpha = 0.2 of it). Its contacts are quasi-static: a grain of the 8 cm
/// bed's bottom under the weight above (overlap 0.07 um) vibrates with a period of about 46
/// of the drop's steps, 11 of these; a rattler's contact at 0.1 m/s (16 of the drop's steps)
/// is resolved in 4 only, but a settling rattler has only to lose its energy, and the damping
/// is calibrated at this step. The settle at the real modulus waits for the bed to creep
/// into its last contacts (Z 3.8 -> 4.4) and for its last rattler to slow below
/// `rest_speed`: 44-67 ms of simulated time at either step, and no shorter with a constant
/// restitution of 0.5, so its cost is its steps. Against 2.5 it gives the same C0 and
/// coordination in 27 % fewer steps (results/prep-2026-12-16/).
pub const SETTLE_DT_FACTOR: f64 = 4.0;

/// The pour (the softened stage until the grains have landed) runs at this times the drop's
/// fraction alpha of the softened modulus' stability limit: 0.4. A collision at the pour's
/// fastest, 2.4 m/s after the fall, lasts about 218 us at E/100 (Hertz), 7 of these steps
/// (14 at 0.2), and the damping is calibrated at this step. Against 1: the same C0 and Z in
/// 17 % fewer steps (results/paper-night-2026-12-16.md).
const POUR_ALPHA_FACTOR: f64 = 2.0;

/// The softened stage goes on at the settling step once its mean kinetic energy per grain is
/// below this many times `rest_energy` (1e-7 J: a mean speed of 4 cm/s, the grains landed).
const LANDED_ENERGY_FACTOR: f64 = 100.0;

pub use crate::setup::bed_models::DEFAULT_DAMPING;
/// The normal model's key when the scenario names none: the paper's eqs. (1), (4).
pub const DEFAULT_NORMAL: &str = "hertz";
/// The rolling resistance's key when the scenario names none (read where
/// `material.rolling_friction` > 0).
pub const DEFAULT_ROLLING: &str = "epsd2";

pub(crate) fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

/// How a bed is prepared: the scenario's `[bed]` keys of these names, and part of a
/// `BedSpec` (flattened in both, so that neither the scenario file nor the cache key changed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Preparation {
    /// Packing fraction of the random cloud generated before settling.
    pub generation_fraction: f64,
    /// Packing fraction assumed to size the particle count before trimming.
    pub count_fraction: f64,
    /// At rest (a stage at the real modulus; the softened one needs the energy alone):
    /// largest grain speed below this (m/s; loose, since a caged rattler keeps bouncing with
    /// e -> 1 at low speed under this law) ...
    pub rest_speed: f64,
    /// ... and mean kinetic energy per grain below this (J).
    pub rest_energy: f64,
    /// Simulated time allowed for each settling stage (s).
    pub max_settle_time: f64,
    /// Duration of the friction change from `deposition_friction` to `friction` (s).
    pub friction_ramp_time: f64,
}

impl Default for Preparation {
    fn default() -> Self {
        Self {
            generation_fraction: 0.30,
            count_fraction: 0.60,
            rest_speed: 0.05,
            rest_energy: 1.0e-9,
            max_settle_time: 1.0,
            friction_ramp_time: 0.01,
        }
    }
}

/// Everything that determines a settled bed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BedSpec {
    pub container_radius: f64,
    /// Target top-surface height (m). 0 gives an empty bed.
    pub thickness: f64,
    pub d_min: f64,
    pub d_max: f64,
    pub material: Material,
    pub shear_form: ShearForm,
    /// Restitution used to calibrate the damping of each settling stage.
    pub restitution: f64,
    /// Reference speed of that calibration (m/s).
    pub calibration_speed: f64,
    /// Grain-grain friction while depositing (sets the packing, paper §4.2).
    pub deposition_friction: f64,
    /// Grain-grain friction of the run, reached by a slow change after deposition (§4.1).
    pub friction: f64,
    /// Rolling resistance (`epsd2`, mu_r) while depositing only, a second knob of the packing
    /// beside `deposition_friction`: the bed is poured with it, then brought to rest under the
    /// run's law (`rolling`) in the friction change. 0: the run's rolling resistance
    /// throughout.
    #[serde(default, skip_serializing_if = "is_default")]
    pub deposition_rolling: f64,
    pub wall_friction: f64,
    /// Grain-plate friction (None: `wall_friction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate_friction: Option<f64>,
    /// The sub-models of every contact (the paper's: Hertz, its damping, none, none),
    /// written under the keys a bed had before they were one value (`bed_models`).
    #[serde(flatten, with = "crate::setup::bed_models")]
    pub models: BedModels,
    pub alpha: f64,
    pub skin: f64,
    pub gravity: f64,
    pub seed: u64,
    /// How it is prepared (the scenario's `[bed]` keys of the same names).
    #[serde(flatten)]
    pub prep: Preparation,
    /// Above `thickness`: the bed is cut from the settled bed of this thickness (same other
    /// keys) and re-settled, instead of being deposited on its own. 0: deposited on its own.
    #[serde(default)]
    pub parent_thickness: f64,
    /// A container of meshes in place of the paper's (`container.mesh`; None: the paper's,
    /// and no key of the paper's beds moves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub container_mesh: Option<crate::setup::meshes::MeshPlacement>,
}

/// A settled bed: grain centres and radii, and what was measured on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bed {
    pub pos: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub stats: BedStats,
    /// Tangential histories of the contacts, the grains numbered by their index here, so that
    /// a bed loaded again is the bed that was settled, springs included (measured on the
    /// 8 cm bed: reloaded without them it starts at 3e-11 J per grain, with them 3e-12 J;
    /// both far below the rest criterion, so they refine rather than rescue).
    #[serde(default)]
    pub histories: dem::Histories,
}

/// What a run folder records of the bed a run started from.
pub struct RunBed<'a> {
    pub stats: &'a BedStats,
    /// Wall time of its preparation (s) and whether it came from the cache.
    pub wall_s: f64,
    pub cache_hit: bool,
    /// The FNV-1a of the `bed.from` file it was read from.
    pub file_fnv1a: Option<&'a str>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct BedStats {
    pub particles: usize,
    /// Top-surface height (m): median over columns of the highest grain top, see `surface_height`.
    pub thickness_m: f64,
    /// Solid fraction C0: of the core region (centres 2 d_max from the wall, heights d_max
    /// from the plate and the surface) where the bed is thick enough to have one, else global.
    pub packing_fraction: f64,
    /// The core value alone (None: bed thinner than 3 d_max).
    pub packing_fraction_core: Option<f64>,
    /// Solid volume over pi R^2 H.
    pub packing_fraction_global: f64,
    /// Grain-grain contacts per grain.
    pub coordination: f64,
    /// The grain friction it was deposited with.
    #[serde(default)]
    pub deposition_friction: f64,
    /// The rolling resistance it was poured with, removed before the run (0: none). Not
    /// stored: it is the spec's (`bed.deposition_rolling_friction`, or what a packing search
    /// chose), filled in where the bed is measured, read from the cache or from a checkpoint,
    /// so that the cache's entries and their checksums stay those written before it.
    #[serde(skip)]
    pub deposition_rolling: f64,
    pub settle_steps: u64,
    /// Mean kinetic energy per grain and largest speed at the end: the bed as the projectile
    /// meets it (the drop starts from these positions, the grains stopped).
    pub final_energy_per_grain_j: f64,
    pub final_max_speed_m_s: f64,
    /// Simulated time of the last settle spent relaxing a bed still moving to rest (s;
    /// `relax`): 0 for a bed that came to rest by itself.
    #[serde(default)]
    pub relax_time_s: f64,
}

impl BedStats {
    /// Whether the bed met the rest criteria when it was formed (an empty bed is at rest).
    pub fn at_rest(&self, spec: &BedSpec) -> bool {
        self.particles == 0
            || at_rest(
                spec,
                self.final_energy_per_grain_j,
                self.final_max_speed_m_s,
            )
    }
}

/// Which stage of the preparation is running, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Generate,
    /// Cutting a thinner bed from a thicker one, and settling it.
    Derive,
    SettleSoft,
    Stiffen,
    SettleStiff,
    Trim,
    Friction,
    /// Settling after the friction change.
    FrictionSettle,
    /// Waiting for another process that prepares the same bed (the cache entry's lock); the
    /// time reported is the wait so far (s).
    Waiting,
}

impl Stage {
    /// The step of the preparation it belongs to: "deposition", "cut and settle", "friction
    /// change" or "waiting" (for the wall-time split of a study).
    pub fn step(self) -> &'static str {
        match self {
            Stage::Generate
            | Stage::SettleSoft
            | Stage::Stiffen
            | Stage::SettleStiff
            | Stage::Trim => "deposition",
            Stage::Derive => "cut and settle",
            Stage::Friction | Stage::FrictionSettle => "friction change",
            Stage::Waiting => "waiting",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Stage::Generate => "generate",
            Stage::Derive => "cut from a thicker bed, settle",
            Stage::SettleSoft => "settle (soft)",
            Stage::Stiffen => "stiffen",
            Stage::SettleStiff => "settle",
            Stage::Trim => "trim",
            Stage::Friction => "friction change",
            Stage::FrictionSettle => "settle after the friction change",
            Stage::Waiting => "waiting for another process preparing it",
        }
    }
}

/// Called every few hundred steps with the stage, its simulated time and the mean kinetic
/// energy per grain. Returning false stops the preparation.
pub type Progress<'a> = &'a mut dyn FnMut(Stage, f64, f64) -> bool;

#[derive(Debug, thiserror::Error)]
pub enum BedError {
    #[error(transparent)]
    Dem(#[from] DemError),
    #[error("bed preparation interrupted")]
    Interrupted,
    #[error("bed preparation diverged at {0}")]
    Diverged(dem::Divergence),
    /// Grains given (a bed file) that cannot be a bed.
    #[error("{0}")]
    Grains(String),
}

/// E[pi/6 d^3] for d uniform in [d_min, d_max].
pub fn mean_volume(d_min: f64, d_max: f64) -> f64 {
    if d_max > d_min {
        PI / 24.0 * (d_max.powi(4) - d_min.powi(4)) / (d_max - d_min)
    } else {
        PI / 6.0 * d_min.powi(3)
    }
}

impl BedSpec {
    /// Grains needed to fill the container to `thickness` at `count_fraction`.
    pub fn estimated_count(&self) -> usize {
        let v = self.section_area() * self.thickness * self.prep.count_fraction;
        (v / mean_volume(self.d_min, self.d_max)).ceil() as usize
    }

    /// The container of meshes the bed is prepared in (None: the paper's cylinder).
    pub fn mesh_container(
        &self,
    ) -> Result<Option<std::sync::Arc<crate::setup::meshes::MeshContainer>>, DemError> {
        (self.container_mesh.as_ref())
            .map(|p| p.load().map_err(DemError::Mesh))
            .transpose()
    }

    /// The container's cross-section (m^2): the cylinder's, or the mesh's (the cylinder's where
    /// the mesh cannot be read: the run that reads it says why).
    pub fn section_area(&self) -> f64 {
        match self.mesh_container() {
            Ok(Some(m)) => m.area,
            _ => PI * self.container_radius.powi(2),
        }
    }

    /// The half width of the square the container stands in, about the z axis.
    fn half_width(&self) -> f64 {
        match self.mesh_container() {
            Ok(Some(m)) => m.half_width(),
            _ => self.container_radius,
        }
    }

    /// dt of the real material (eq. 6 with R_min = d_min / 2). alpha is the scenario's, whose
    /// validation refuses alpha > 1 unless asked for explicitly.
    pub fn dt(&self) -> Result<f64, DemError> {
        dem::timestep::time_step_unchecked(0.5 * self.d_min, &self.material, self.alpha)
    }

    /// dt of a formed bed's settling with `material` (see `SETTLE_DT_FACTOR`).
    pub fn settle_dt(&self, material: &Material) -> Result<f64, DemError> {
        Ok(SETTLE_DT_FACTOR
            * dem::timestep::time_step_unchecked(0.5 * self.d_min, material, self.alpha)?)
    }

    /// The normal model for the grains of `material`: the scenario's, a spring given in N/m
    /// scaled as the modulus is (`NormalModel::softened`: a softened stage's E/100 gives a
    /// Hooke k/100), so that its contacts last as many of the stage's longer steps as Hertz's
    /// do (an unscaled spring at the softened stage's 10x step calibrated no damping and blew
    /// up the pour).
    pub fn normal_for(&self, material: &Material) -> dem::Normal {
        self.models
            .normal
            .softened(material.young / self.material.young)
    }

    fn config(&self, material: Material, dt: f64, damping: Damping, friction: f64) -> WorldConfig {
        WorldConfig {
            models: dem::SubModels {
                normal: self.normal_for(&material),
                ..crate::setup::bed_models::with_damping(&self.models, damping)
            },
            ..WorldConfig::new(
                material,
                self.shear_form,
                0.0,
                friction,
                dt,
                self.skin,
                DVec3::new(0.0, 0.0, -self.gravity),
            )
        }
    }

    /// The damping model's declared parameters' values, in its declaration's order: the
    /// scenario's, else the declared default.
    fn damping_values(&self) -> Result<Vec<f64>, DemError> {
        let params =
            Damping::params(&self.models.damping.model).ok_or_else(|| self.no_damping())?;
        Ok(crate::setup::models::values_of(
            params,
            &self.models.damping.params,
        ))
    }

    fn no_damping(&self) -> DemError {
        DemError::Model(format!(
            "material.damping_model = {:?}: no such damping model (the models: {})",
            self.models.damping.model,
            Damping::KEYS.join(", ")
        ))
    }

    /// The damping of the grain contacts with time step `dt`, as the model's `Setting` says:
    /// a coefficient calibrated so that a mean-size pair of `material` rebounds with
    /// `restitution` at the reference speed (the paper's A), the restitution itself (Tsuji),
    /// or the model's declared parameters alone.
    pub fn damping_for(&self, material: Material, dt: f64) -> Result<Damping, DemError> {
        self.damping_calibrated(
            |cfg| {
                calibrate_damping(
                    &cfg,
                    0.5 * (self.d_min + self.d_max),
                    self.calibration_speed,
                    self.restitution,
                )
            },
            material,
            dt,
        )
    }

    /// The damping of the contacts between the grains and a body of `other`'s elastic
    /// constants (None: the grains' own, when the constants are the grains'), calibrated as
    /// `damping_for` on a mean-size pair of one grain and one sphere of `other` at the grains'
    /// density (`dem::restitution::calibrate_damping_between`).
    pub fn damping_between(&self, other: &Material, dt: f64) -> Result<Option<Damping>, DemError> {
        let m = &self.material;
        if (other.young, other.poisson) == (m.young, m.poisson) {
            return Ok(None);
        }
        self.damping_calibrated(
            |cfg| {
                dem::restitution::calibrate_damping_between(
                    &cfg,
                    other,
                    0.5 * (self.d_min + self.d_max),
                    self.calibration_speed,
                    self.restitution,
                )
            },
            *m,
            dt,
        )
        .map(Some)
    }

    /// The damping model set by its `Setting`, `calibrate` finding the coefficient of a
    /// calibrated one from a config of the grains' `material` at `dt`.
    fn damping_calibrated(
        &self,
        calibrate: impl FnOnce(WorldConfig) -> Result<f64, DemError>,
        material: Material,
        dt: f64,
    ) -> Result<Damping, DemError> {
        use dem::contact::{Set, Setting};
        let key = self.models.damping.model.as_str();
        let values = self.damping_values()?;
        match Damping::setting(key, &values).ok_or_else(|| self.no_damping())? {
            Setting::Restitution => Damping::build(key, Set::Restitution(self.restitution)),
            Setting::Given => Damping::build(key, Set::Params(&values)),
            Setting::Calibrated => {
                let undamped = Damping::build(key, Set::Coefficient(0.0))?;
                let cfg = self.config(material, dt, undamped, self.friction);
                calibrate(cfg)
                    .and_then(|a| Damping::build(key, Set::Coefficient(a)))
                    .map_err(|e| self.calibration_keys(e))
            }
        }
    }

    /// A failed calibration's message with every key it was asked from: the restitution is
    /// not always the cause (a modulus, a grain size, a time step or a cohesion can make a pair
    /// that never separates as well).
    fn calibration_keys(&self, e: DemError) -> DemError {
        match e {
            DemError::Calibration(why) => {
                let c = self.models.cohesion;
                let cohesion = if c == dem::Cohesion::default() {
                    String::new()
                } else {
                    let keys: Vec<String> = (dem::Cohesion::params(c.key()).unwrap_or(&[]))
                        .iter()
                        .map(|p| format!("material.{}", p.name))
                        .collect();
                    format!(", {} ({})", keys.join(", "), c.describe())
                };
                DemError::Calibration(format!(
                    "material.restitution = {:?} at material.calibration_speed = {:?} m/s: {why}; the pair was of the mean grain, {:.4e} m (particles.diameter_min and _max), of material.young = {:?} Pa, at run.alpha = {:?}{cohesion}: any of these can be the cause",
                    self.restitution,
                    self.calibration_speed,
                    0.5 * (self.d_min + self.d_max),
                    self.material.young,
                    self.alpha,
                ))
            }
            e => e,
        }
    }

    /// The grain-plate friction.
    pub fn plate_friction(&self) -> f64 {
        self.plate_friction.unwrap_or(self.wall_friction)
    }
}

/// The height of the random cloud `generate` makes of `count` grains (m): their volume at
/// `generation_fraction` over the cylinder's section.
pub fn cloud_height(spec: &BedSpec, count: usize) -> f64 {
    count as f64 * mean_volume(spec.d_min, spec.d_max)
        / (spec.section_area() * spec.prep.generation_fraction)
}

/// The cells across and up of `generate`'s hash grid (cells of side d_max over the cloud),
/// as f64 so that an absurd scenario's count does not overflow: `check_resources` bounds
/// their memory before any is allocated.
fn grid_cells(spec: &BedSpec, count: usize) -> (f64, f64) {
    let cell = spec.d_max;
    let n_xy = (2.0 * spec.half_width() / cell).ceil() + 1.0;
    let n_z = (cloud_height(spec, count) / cell).ceil() + 2.0;
    (n_xy, n_z)
}

/// `grid_cells` as `generate` allocates them.
fn generation_grid(spec: &BedSpec, count: usize) -> (usize, usize) {
    let (n_xy, n_z) = grid_cells(spec, count);
    (n_xy as usize, n_z as usize)
}

/// Bytes of `generate`'s hash grid (an empty `Vec<u32>` a cell).
pub fn generation_grid_bytes(spec: &BedSpec, count: usize) -> f64 {
    let (n_xy, n_z) = grid_cells(spec, count);
    n_xy * n_xy * n_z * std::mem::size_of::<Vec<u32>>() as f64
}

/// Random sequential addition of non-overlapping grains in the cylinder, from the plate up,
/// at `generation_fraction`, using a hash grid for the overlap test.
/// Ended by the process's stop (`dem::cancel::requested`, looked at every 1024 placements: a
/// wide bed's generation takes a minute).
pub fn generate(spec: &BedSpec, count: usize) -> Result<(Vec<DVec3>, Vec<f64>), BedError> {
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    // A container of meshes: grains drawn in the square about it, kept inside it and clear
    // of its triangles.
    let mesh = spec.mesh_container()?;
    let rc = spec.half_width();
    let cell = spec.d_max;
    let (n_xy, n_z) = generation_grid(spec, count);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); n_xy * n_xy * n_z];
    let idx = |p: DVec3| {
        let i = ((p.x + rc) / cell) as usize;
        let j = ((p.y + rc) / cell) as usize;
        let k = (p.z / cell).max(0.0) as usize;
        (i.min(n_xy - 1), j.min(n_xy - 1), k.min(n_z - 1))
    };
    let mut pos: Vec<DVec3> = Vec::with_capacity(count);
    let mut rad: Vec<f64> = Vec::with_capacity(count);
    let mut top = spec.d_max;
    let mut tries = 0u64;
    while pos.len() < count {
        tries += 1;
        if tries % 1024 == 0 && dem::cancel::requested() {
            return Err(BedError::Interrupted);
        }
        let r = 0.5 * rng.random_range(spec.d_min..=spec.d_max);
        // Fill from the bottom: the insertion band rises as grains are placed.
        let mut placed = false;
        for _ in 0..1000 {
            let p = match &mesh {
                None => {
                    let rho = (rc - r - 1e-6) * rng.random_range(0.0f64..1.0).sqrt();
                    let phi = rng.random_range(0.0..2.0 * PI);
                    let z = r + rng.random_range(0.0..(top - r).max(1e-9));
                    DVec3::new(rho * phi.cos(), rho * phi.sin(), z)
                }
                Some(m) => {
                    let reach = (rc - r - 1e-6).max(0.0);
                    let x = rng.random_range(-reach..=reach);
                    let y = rng.random_range(-reach..=reach);
                    let z = r + rng.random_range(0.0..(top - r).max(1e-9));
                    let p = DVec3::new(x, y, z);
                    if !m.inside(p) || !m.clear_of(p, r + 1e-6) {
                        continue;
                    }
                    p
                }
            };
            let (ci, cj, ck) = idx(p);
            let mut ok = true;
            'scan: for k in ck.saturating_sub(1)..=(ck + 1).min(n_z - 1) {
                for j in cj.saturating_sub(1)..=(cj + 1).min(n_xy - 1) {
                    for i in ci.saturating_sub(1)..=(ci + 1).min(n_xy - 1) {
                        for &q in &grid[i + n_xy * (j + n_xy * k)] {
                            let q = q as usize;
                            let reach = r + rad[q];
                            if (pos[q] - p).length_squared() < reach * reach {
                                ok = false;
                                break 'scan;
                            }
                        }
                    }
                }
            }
            if ok {
                let (ci, cj, ck) = idx(p);
                grid[ci + n_xy * (cj + n_xy * ck)].push(pos.len() as u32);
                pos.push(p);
                rad.push(r);
                placed = true;
                break;
            }
        }
        // Raise the band so that the fill stays near the generation fraction.
        let filled = pos.len() as f64 * mean_volume(spec.d_min, spec.d_max)
            / (spec.section_area() * spec.prep.generation_fraction);
        top = top.max(filled + spec.d_max);
        if !placed {
            top += 0.1 * spec.d_max;
        }
    }
    Ok((pos, rad))
}

/// Mean kinetic energy per grain and the largest grain speed.
pub fn agitation(world: &World) -> (f64, f64) {
    let p = world.particles();
    if p.is_empty() {
        return (0.0, 0.0);
    }
    let vmax = p.vel.iter().map(|v| v.length()).fold(0.0, f64::max);
    (p.kinetic_energy() / p.len() as f64, vmax)
}

/// Mean translational kinetic energy per grain: whether the grains have landed. Spin is left
/// out: a frictionless grain's spin (given by the walls' friction) is coupled to nothing it
/// touches and keeps its energy for ever, so it cannot tell a landed bed from a falling one.
fn landing_energy(world: &World) -> f64 {
    let p = world.particles();
    if p.is_empty() {
        return 0.0;
    }
    let e: f64 = (0..p.len())
        .map(|k| 0.5 * p.mass[k] * p.vel[k].length_squared())
        .sum();
    e / p.len() as f64
}

/// Overlap (fraction of the smaller radius) taken as a blow-up while preparing a bed: far
/// above the few % the softened stage reaches.
pub const BED_MAX_OVERLAP: f64 = 0.25;

/// Simulated time a bed cut from a thicker one settles at most (s). Cut, the grains near the
/// new surface lose the weight above them and the bed rattles at ~1e-8 J per grain (rattlers
/// at ~0.1 m/s) for ~0.1 s before it meets the rest criteria: as costly as a deposition.
/// 20 ms brings it to ~1e-8 J per grain, 1e-9 of the projectile's 4.6 J per grain, with
/// rattlers at ~0.1 m/s: still moving by the rest criteria, so it is then relaxed (`relax`).
pub const DERIVE_SETTLE_TIME: f64 = 0.02;

/// Simulated time a bed settles at most after its friction change (s). Lowering the friction
/// of a bed deposited at mu = 0.5 lets it compact (measured: to mu = 0.1 over 0.3 s, core C0
/// 0.593 -> 0.608, H 8.06 -> 7.86 cm) and it comes to rest slowly or, frictionless, hardly
/// at all within `max_settle_time` (frictionless after 50 ms: 1.2e-7 J per grain, grains at
/// 0.2 m/s, Z 2.06, still collapsing); 50 ms takes it through most of the compaction, and a
/// bed still moving then is relaxed to rest (`relax`). What it reaches is measured and
/// reported (C0, H, Z, final KE, the relaxation's time).
pub const FRICTION_SETTLE_TIME: f64 = 0.05;

/// Simulated time a deposition's last settle (at the real modulus) runs free before a bed
/// still moving is relaxed (s): the paper's beds come to rest by themselves in 44-67 ms
/// (results/settle-2026-12-16.md), so only a frictionless or nearly frictionless one, whose
/// rattlers keep bouncing, gets there.
pub const DEPOSIT_FREE_SETTLE_TIME: f64 = 0.1;

/// A world of a formed bed for settling: its time step `settle_dt`, the damping calibrated
/// for it.
fn to_settle(w: &mut World, spec: &BedSpec) -> Result<(), DemError> {
    let dt = spec.settle_dt(&spec.material)?;
    w.set_dt(dt)?;
    w.set_damping(spec.damping_for(spec.material, dt)?)
}

/// Whether a bed meets the rest criteria (`bed.rest_energy` and `bed.rest_speed`).
pub fn at_rest(spec: &BedSpec, energy_per_grain: f64, max_speed: f64) -> bool {
    energy_per_grain < spec.prep.rest_energy && max_speed < spec.prep.rest_speed
}

/// Simulated time a relaxed bed runs free before it counts as at rest (s): 3 ms, about 15
/// contact times of the grains at their settling speeds and long enough for a grain left
/// with an unbalanced force of a tenth of its weight to pass `rest_speed`'s tenth.
pub const REST_CONFIRM_TIME: f64 = 3.0e-3;

/// Steps between two looks at the kinetic energy while relaxing: a peak is caught within
/// 10 steps, a tenth of a grain contact's duration at the settling step.
const RELAX_LOOK_STEPS: u64 = 10;

/// A relaxation's quenching ends once the kinetic energy per grain is below this fraction of
/// `rest_energy`; the free run that follows decides.
const RELAX_QUIET_FRACTION: f64 = 0.1;

/// After some steps of a settle: the health check, then the mean kinetic energy per grain
/// and the fastest grain, told to `progress` (its stage's time counted from `t0`).
fn look(world: &World, stage: Stage, t0: f64, progress: Progress) -> Result<(f64, f64), BedError> {
    world.health(BED_MAX_OVERLAP).map_err(BedError::Diverged)?;
    let (e, v) = agitation(world);
    if !progress(stage, world.time() - t0, e) {
        return Err(BedError::Interrupted);
    }
    Ok((e, v))
}

/// Step until at rest (both criteria) or `max_time` of simulated time; a bed still moving
/// then is relaxed (`relax`). Returns the steps and the simulated time spent relaxing.
fn settle_for(
    world: &mut World,
    spec: &BedSpec,
    stage: Stage,
    max_time: f64,
    progress: Progress,
) -> Result<(u64, f64), BedError> {
    let t0 = world.time();
    let every = 500;
    let mut steps = 0;
    loop {
        world.run(every);
        steps += every;
        let (e, v) = look(world, stage, t0, progress)?;
        if at_rest(spec, e, v) {
            return Ok((steps, 0.0));
        }
        if world.time() - t0 > max_time {
            let t1 = world.time();
            let more = relax(world, spec, stage, progress)?;
            return Ok((steps + more, world.time() - t1));
        }
    }
}

/// Bring a bed that is still moving to rest by kinetic damping grain by grain (dynamic
/// relaxation, as static packings are prepared for PFC and Yade): every `RELAX_LOOK_STEPS`
/// steps each grain moving against the net force on it is stopped where it is
/// (`World::quench_uphill`). Each stop takes kinetic energy out at the top of the grain's
/// well, so the bed goes down to a stable packing of the same contact law; a frictionless or
/// nearly frictionless bed, which compacts for a long time and whose rattlers bounce with
/// e -> 1 at low speed under Hertz-Brilliantov damping, gets there in milliseconds instead
/// of seconds. What it changes is the path to rest, not what rest is: a bed at rest is a
/// force balance of the contact law alone, and it must then stay at rest for
/// `REST_CONFIRM_TIME` running free. Ends at rest, or after `max_settle_time` (a bed then
/// flagged as not at rest). Returns the steps.
fn relax(
    world: &mut World,
    spec: &BedSpec,
    stage: Stage,
    progress: Progress,
) -> Result<u64, BedError> {
    let n = world.particles().len().max(1) as f64;
    let t0 = world.time();
    let confirm = (REST_CONFIRM_TIME / world.dt()).ceil().max(1.0) as u64;
    let mut steps = 0;
    loop {
        // Quench until the energy is far below the criterion.
        let mut since_check = 0;
        loop {
            world.run(RELAX_LOOK_STEPS);
            steps += RELAX_LOOK_STEPS;
            since_check += RELAX_LOOK_STEPS;
            world.quench_uphill();
            let e = world.particles().kinetic_energy() / n;
            if e < RELAX_QUIET_FRACTION * spec.prep.rest_energy {
                break;
            }
            if since_check >= 500 {
                since_check = 0;
                look(world, stage, t0, progress)?;
                if world.time() - t0 > spec.prep.max_settle_time {
                    return Ok(steps);
                }
            }
        }
        world.run(confirm);
        steps += confirm;
        let (e, v) = look(world, stage, t0, progress)?;
        if at_rest(spec, e, v) || world.time() - t0 > spec.prep.max_settle_time {
            return Ok(steps);
        }
    }
}

/// A world holding the grains in the paper's container, with the real material.
pub fn bed_world(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    friction: f64,
) -> Result<World, DemError> {
    let mesh = spec.mesh_container()?;
    bed_world_in(spec, pos, radius, friction, mesh.as_deref())
}

/// The paper's container, or `meshes`, with the spec's frictions.
fn add_container_of(
    w: &mut World,
    spec: &BedSpec,
    meshes: Option<&crate::setup::meshes::MeshContainer>,
) -> Result<(), DemError> {
    let (plate, wall) = (spec.plate_friction(), spec.wall_friction);
    match meshes {
        None => add_container(w, spec.container_radius, plate, wall),
        Some(m) => crate::setup::container::add_mesh_container(w, m, plate, wall),
    }
}

/// `bed_world` in a container of meshes (None: the paper's).
pub fn bed_world_in(
    spec: &BedSpec,
    pos: &[DVec3],
    radius: &[f64],
    friction: f64,
    meshes: Option<&crate::setup::meshes::MeshContainer>,
) -> Result<World, DemError> {
    let dt = spec.dt()?;
    let a = spec.damping_for(spec.material, dt)?;
    let mut w = World::new(spec.config(spec.material, dt, a, friction))?;
    add_container_of(&mut w, spec, meshes)?;
    w.reserve(pos.len());
    for (p, r) in pos.iter().zip(radius) {
        w.add_particle(*p, DVec3::ZERO, *r)?;
    }
    Ok(w)
}

/// Where a bed comes from: the bed one step before it (a thicker parent, or the same bed at
/// its deposition friction), or nothing (deposited from scratch).
impl BedSpec {
    /// The thicker settled bed this one is cut from, if any.
    pub fn parent(&self) -> Option<BedSpec> {
        (self.thickness > 0.0 && self.parent_thickness > self.thickness).then(|| BedSpec {
            thickness: self.parent_thickness,
            parent_thickness: 0.0,
            ..self.clone()
        })
    }

    /// The same bed at its deposition friction, which the friction change starts from, if the
    /// run friction differs.
    pub fn deposited(&self) -> Option<BedSpec> {
        (self.thickness > 0.0
            && self.parent().is_none()
            && (self.friction != self.deposition_friction || self.deposition_rolling > 0.0))
            .then(|| BedSpec {
                friction: self.deposition_friction,
                models: BedModels {
                    rolling: self.deposition_law(),
                    ..self.models.clone()
                },
                deposition_rolling: 0.0,
                ..self.clone()
            })
    }

    /// The rolling resistance the bed is poured with: the default rolling model
    /// (`DEFAULT_ROLLING`) at `deposition_rolling`, else the run's.
    pub fn deposition_law(&self) -> Rolling {
        if self.deposition_rolling > 0.0 {
            Rolling::from_params(DEFAULT_ROLLING, &[self.deposition_rolling])
                .and_then(Result::ok)
                .unwrap_or(self.models.rolling)
        } else {
            self.models.rolling
        }
    }
}

/// Obtains the bed a preparation step starts from (prepared, or from a cache).
pub type Source<'a> = &'a mut dyn FnMut(&BedSpec, Progress) -> Result<Bed, BedError>;

/// Build a settled bed (see the module comment for the method), preparing every bed it
/// starts from as well.
pub fn prepare(spec: &BedSpec, progress: Progress) -> Result<Bed, BedError> {
    prepare_with(spec, progress, &mut |s, p| prepare(s, p), None)
}

/// One step of the preparation, the bed it starts from (if any) obtained by `source`: cut from
/// the parent, or the friction change from the deposited bed, or the deposition. Each step
/// starts from the grains' positions alone (at rest, no contact history), so a step gives the
/// same bits whether its starting bed was just made or read from the cache. A deposition is
/// continued from and saved through `resume` when given.
pub fn prepare_with(
    spec: &BedSpec,
    progress: Progress,
    source: Source,
    resume: Option<Resume>,
) -> Result<Bed, BedError> {
    if spec.thickness <= 0.0 {
        return Ok(Bed {
            pos: vec![],
            radius: vec![],
            stats: BedStats::default(),
            histories: Default::default(),
        });
    }
    if let Some(parent) = spec.parent() {
        let p = source(&parent, progress)?;
        return derive_thinner(spec, &p, progress);
    }
    if let Some(dep) = spec.deposited() {
        let d = source(&dep, progress)?;
        return change_friction(spec, &d, progress);
    }
    match resume {
        Some(r) => deposit_resumable(spec, progress, r),
        None => deposit(spec, progress),
    }
}

/// A world holding a settled bed, its contact histories restored.
pub fn world_of(spec: &BedSpec, bed: &Bed, friction: f64) -> Result<World, DemError> {
    let mesh = spec.mesh_container()?;
    world_of_in(spec, bed, friction, mesh.as_deref())
}

/// `world_of` in a container of meshes (None: the paper's). The bed's springs with the paper's
/// walls do not carry over to meshes: its grains start free of the meshes' springs.
pub fn world_of_in(
    spec: &BedSpec,
    bed: &Bed,
    friction: f64,
    meshes: Option<&crate::setup::meshes::MeshContainer>,
) -> Result<World, DemError> {
    let pos: Vec<DVec3> = bed.pos.iter().map(|p| DVec3::from_array(*p)).collect();
    let mut w = bed_world_in(spec, &pos, &bed.radius, friction, meshes)?;
    // A fresh world numbers its grains 0, 1, ... in the order added: the bed's indices.
    w.set_histories(&bed.histories);
    Ok(w)
}

/// The grains of a world in id order, measured.
fn finish(w: &World, spec: &BedSpec, steps: u64) -> Bed {
    let stats = measure(w, spec, steps);
    let p = w.particles();
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    // Histories by index in the bed: the rank of each id (ids are unique; ranks keep order).
    let ids: Vec<u32> = order.iter().map(|&k| p.id[k]).collect();
    let histories = w
        .histories()
        .remap(|id| ids.binary_search(&id).ok().map(|r| r as u32));
    Bed {
        pos: order.iter().map(|&k| p.pos[k].to_array()).collect(),
        radius: order.iter().map(|&k| p.radius[k]).collect(),
        stats,
        histories,
    }
}

/// The settled pour must reach the bed's thickness before it is cut to it: grains sized by a
/// `bed.count_fraction` below the packing the pour reaches settle short of it (1e-9 gave a
/// bed of one grain). A bed short by more than a grain, and by more than 5 % (the paper's
/// thick beds come within 2.5 % at the default 0.60), is refused naming the key.
fn check_tall_enough(w: &World, spec: &BedSpec) -> Result<(), BedError> {
    let p = w.particles();
    let d_mean = 0.5 * (spec.d_min + spec.d_max);
    let h = if p.is_empty() {
        0.0
    } else {
        surface_height(&p.pos, &p.radius, spec.container_radius, d_mean, spec.d_max)
    };
    let short = spec.thickness - h;
    if short > spec.d_max.max(0.05 * spec.thickness) {
        return Err(BedError::Grains(format!(
            "bed.count_fraction = {:?}: the {} grains it sizes settle to a bed {:.4} m thick, short of bed.thickness = {:?} m; raise bed.count_fraction above the packing fraction the pour reaches (the default 0.60 reaches the paper's beds)",
            spec.prep.count_fraction,
            p.len(),
            h.max(0.0),
            spec.thickness
        )));
    }
    Ok(())
}

/// Keep the grains whose centre lies below H - r/2, so that the grain tops of the new surface
/// sit about H.
fn trim(w: &mut World, h: f64) {
    let keep: Vec<bool> = {
        let p = w.particles();
        (0..p.len())
            .map(|k| p.pos[k].z + p.radius[k] <= h + 0.5 * p.radius[k])
            .collect()
    };
    w.retain(|k| keep[k]);
}

/// A thinner bed cut from a settled thicker one: the grains above the new surface removed,
/// then settled at the real modulus until at rest or for `DERIVE_SETTLE_TIME` at most. Much
/// faster than a deposition, and the grains below keep the thick bed's packing.
pub fn derive_thinner(spec: &BedSpec, parent: &Bed, progress: Progress) -> Result<Bed, BedError> {
    progress(Stage::Derive, 0.0, 0.0);
    let mut w = world_of(spec, parent, spec.friction)?;
    to_settle(&mut w, spec)?;
    trim(&mut w, spec.thickness);
    let max = DERIVE_SETTLE_TIME.min(spec.prep.max_settle_time);
    let (steps, relaxed) = settle_for(&mut w, spec, Stage::Derive, max, progress)?;
    let mut bed = finish(&w, spec, steps);
    bed.stats.relax_time_s = relaxed;
    Ok(bed)
}

/// The friction of the run, reached slowly from the deposition friction (§4.1), then at rest
/// again. Raising the friction of a bed at rest changes no force (only the springs' Coulomb
/// limits), so a raised bed is the deposited one, grain for grain: every friction raised from
/// one deposition hits the same bed. Lowering it lets grains slip, so it is lowered over
/// `friction_ramp_time`, then settled and, if still moving, relaxed to rest.
pub fn change_friction(
    spec: &BedSpec,
    deposited: &Bed,
    progress: Progress,
) -> Result<Bed, BedError> {
    progress(Stage::Friction, 0.0, 0.0);
    // A bed poured with rolling resistance of its own loses it here, which lets it move: it
    // is settled again, as a lowered friction is.
    let rolling_removed = spec.deposition_law() != spec.models.rolling;
    if spec.friction >= spec.deposition_friction && !rolling_removed {
        let mut bed = deposited.clone();
        bed.stats.settle_steps = 0;
        bed.stats.relax_time_s = 0.0;
        return Ok(bed);
    }
    let mut w = if rolling_removed {
        // The pour's rolling springs go with its rolling resistance.
        let mut d = deposited.clone();
        d.histories.pairs_rolling.clear();
        d.histories.walls_rolling.clear();
        world_of(spec, &d, spec.deposition_friction)?
    } else {
        world_of(spec, deposited, spec.deposition_friction)?
    };
    to_settle(&mut w, spec)?;
    let dt = w.dt();
    let n = (spec.prep.friction_ramp_time / dt).ceil().max(1.0) as u64;
    let chunk = 200;
    let mut k = 0;
    while k < n {
        let f = spec.deposition_friction
            + (spec.friction - spec.deposition_friction) * ((k + chunk).min(n) as f64 / n as f64);
        w.set_friction(f)?;
        w.run(chunk);
        k += chunk;
        if !progress(Stage::Friction, k as f64 * dt, agitation(&w).0) {
            return Err(BedError::Interrupted);
        }
    }
    let max = FRICTION_SETTLE_TIME.min(spec.prep.max_settle_time);
    let (steps, relaxed) = settle_for(&mut w, spec, Stage::FrictionSettle, max, progress)?;
    let mut bed = finish(&w, spec, k + steps);
    bed.stats.relax_time_s = relaxed;
    Ok(bed)
}

/// Steps between two saves of a deposition in progress (about 30 s of wall time for the
/// 8 cm bed on 2 cores).
pub const DEPOSIT_SAVE_STEPS: u64 = 20_000;

/// Where a deposition stands.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Phase {
    SettleSoft,
    /// The next stiffening stage (1 to 10).
    Stiffen(u32),
    SettleStiff,
}

/// A deposition in progress: everything needed to continue it bit for bit.
#[derive(Clone, Serialize, Deserialize)]
pub struct Deposition {
    /// The bed it is for (`BedSpec` as JSON, whose fields at their defaults are left out, as
    /// postcard could not read back): a saved deposition of another spec is not continued.
    spec: String,
    pub phase: Phase,
    world: World,
    steps: u64,
    /// Simulated time at which the current settling phase began.
    phase_t0: f64,
}

impl Deposition {
    /// Whether it is the deposition of `spec`.
    pub fn is_for(&self, spec: &BedSpec) -> bool {
        self.spec == spec_text(spec)
    }

    /// Check the state it holds before it runs (see `dem::World::validate`).
    pub fn validate(&mut self) -> Result<(), dem::ListError> {
        self.world.validate()
    }
}

/// A spec as JSON (what a saved deposition is checked against).
fn spec_text(spec: &BedSpec) -> String {
    serde_json::to_string(spec).expect("a bed spec serialises")
}

/// Continue a saved deposition (`from`), and save it as it goes (`save`).
pub struct Resume<'a> {
    pub from: Option<Deposition>,
    pub save: &'a mut dyn FnMut(&Deposition),
}

const STIFFEN_STAGES: u32 = 10;

/// Deposition at the deposition friction: random generation, settling at a softened modulus,
/// trimming to the thickness, stiffening back to the real modulus, settling.
pub fn deposit(spec: &BedSpec, progress: Progress) -> Result<Bed, BedError> {
    deposit_resumable(
        spec,
        progress,
        Resume {
            from: None,
            save: &mut |_| {},
        },
    )
}

/// How much softer the grains are while they are poured (Young's modulus over this): a 10x
/// longer step for the fall and the first settling.
pub const POUR_SOFTENING: f64 = 100.0;

fn soft_material(spec: &BedSpec) -> Material {
    Material {
        young: spec.material.young / POUR_SOFTENING,
        ..spec.material
    }
}

/// `deposit`, continued from `resume.from` when it is a deposition of this spec, and passed
/// to `resume.save` every `DEPOSIT_SAVE_STEPS` steps and at each change of phase. A
/// continued deposition gives the same bits as an uninterrupted one.
pub fn deposit_resumable(
    spec: &BedSpec,
    progress: Progress,
    resume: Resume,
) -> Result<Bed, BedError> {
    let soft = soft_material(spec);
    let mut d = match resume.from {
        Some(d) if d.is_for(spec) => d,
        _ => {
            progress(Stage::Generate, 0.0, 0.0);
            let (pos, rad) = generate(spec, spec.estimated_count())?;
            // Softened modulus, 10x time step (and `POUR_ALPHA_FACTOR`), damping calibrated for
            // the same restitution.
            let dt_soft = dem::timestep::time_step_unchecked(
                0.5 * spec.d_min,
                &soft,
                POUR_ALPHA_FACTOR * spec.alpha,
            )?;
            let a_soft = spec.damping_for(soft, dt_soft)?;
            let mut w = World::new(spec.config(soft, dt_soft, a_soft, spec.deposition_friction))?;
            add_container_of(&mut w, spec, spec.mesh_container()?.as_deref())?;
            for (p, r) in pos.iter().zip(&rad) {
                w.add_particle(*p, DVec3::ZERO, *r)?;
            }
            Deposition {
                spec: spec_text(spec),
                phase: Phase::SettleSoft,
                world: w,
                steps: 0,
                phase_t0: 0.0,
            }
        }
    };
    let save = resume.save;
    let mut since_save = 0;
    loop {
        match d.phase {
            Phase::SettleSoft | Phase::SettleStiff => {
                let stage = if d.phase == Phase::SettleSoft {
                    Stage::SettleSoft
                } else {
                    Stage::SettleStiff
                };
                let every = 500;
                d.world.run(every);
                d.steps += every;
                since_save += every;
                d.world
                    .health(BED_MAX_OVERLAP)
                    .map_err(BedError::Diverged)?;
                // The softened stage's rattlers are the real-modulus stage's to stop: it waits
                // for the grains to land (`landing_energy`), the stiff one for rest.
                let soft = d.phase == Phase::SettleSoft;
                let (e, v) = if soft {
                    (landing_energy(&d.world), 0.0)
                } else {
                    agitation(&d.world)
                };
                let t = d.world.time() - d.phase_t0;
                if !progress(stage, t, e) {
                    return Err(BedError::Interrupted);
                }
                // Landed (mean speed a few cm/s): the rest of the softened stage at the
                // settling step.
                if soft && e < LANDED_ENERGY_FACTOR * spec.prep.rest_energy {
                    let m = soft_material(spec);
                    let dt = spec.settle_dt(&m)?;
                    if d.world.dt() < dt {
                        d.world.set_dt(dt)?;
                        d.world.set_damping(spec.damping_for(m, dt)?)?;
                    }
                }
                // A stiff bed still moving after `DEPOSIT_FREE_SETTLE_TIME` is relaxed.
                let free = if soft {
                    spec.prep.max_settle_time
                } else {
                    DEPOSIT_FREE_SETTLE_TIME.min(spec.prep.max_settle_time)
                };
                if (e < spec.prep.rest_energy && (v < spec.prep.rest_speed || soft)) || t > free {
                    if d.phase == Phase::SettleStiff {
                        let mut relaxed = 0.0;
                        if !at_rest(spec, e, v) {
                            let t1 = d.world.time();
                            d.steps += relax(&mut d.world, spec, stage, progress)?;
                            relaxed = d.world.time() - t1;
                        }
                        let mut bed = finish(&d.world, spec, d.steps);
                        bed.stats.relax_time_s = relaxed;
                        return Ok(bed);
                    }
                    check_tall_enough(&d.world, spec)?;
                    progress(Stage::Trim, 0.0, 0.0);
                    trim(&mut d.world, spec.thickness);
                    d.phase = Phase::Stiffen(1);
                    save(&d);
                    since_save = 0;
                } else if since_save >= DEPOSIT_SAVE_STEPS {
                    save(&d);
                    since_save = 0;
                }
            }
            Phase::Stiffen(s) => {
                // Back to the real modulus in geometric stages, so that the soft overlaps are
                // not suddenly stiff (a jump of 100x in modulus would turn them into a burst
                // of kinetic energy).
                let f = s as f64 / STIFFEN_STAGES as f64;
                let m = Material {
                    young: soft.young * (spec.material.young / soft.young).powf(f),
                    ..spec.material
                };
                let dt = spec.settle_dt(&m)?;
                d.world.set_material(m)?;
                d.world.set_normal(spec.normal_for(&m))?;
                d.world.set_dt(dt)?;
                d.world.set_damping(spec.damping_for(m, dt)?)?;
                d.world.run(STIFFEN_STEPS);
                d.steps += STIFFEN_STEPS;
                if !progress(Stage::Stiffen, f, agitation(&d.world).0) {
                    return Err(BedError::Interrupted);
                }
                if s == STIFFEN_STAGES {
                    d.phase = Phase::SettleStiff;
                    d.phase_t0 = d.world.time();
                } else {
                    d.phase = Phase::Stiffen(s + 1);
                }
                save(&d);
                since_save = 0;
            }
        }
    }
}

/// Top-surface height: the plate, less a margin of d_max at the wall, is cut in square columns
/// of side 2 d_mean; the surface is the median over columns of the highest grain top z + r.
pub fn surface_height(pos: &[DVec3], radius: &[f64], rc: f64, d_mean: f64, d_max: f64) -> f64 {
    let side = 2.0 * d_mean;
    let n = (2.0 * rc / side).ceil() as usize;
    let mut top = vec![f64::NEG_INFINITY; n * n];
    for (p, r) in pos.iter().zip(radius) {
        if p.x.hypot(p.y) > rc - d_max {
            continue;
        }
        let i = (((p.x + rc) / side) as usize).min(n - 1);
        let j = (((p.y + rc) / side) as usize).min(n - 1);
        top[i + n * j] = top[i + n * j].max(p.z + r);
    }
    let mut t: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    if t.is_empty() {
        return 0.0;
    }
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Top-surface height the other way (`bed.surface = "top-layer-mean"`): over the same columns
/// as `surface_height`, the mean of the highest grain centre, plus the mean grain radius.
pub fn top_layer_mean_height(
    pos: &[DVec3],
    radius: &[f64],
    rc: f64,
    d_mean: f64,
    d_max: f64,
) -> f64 {
    let side = 2.0 * d_mean;
    let n = (2.0 * rc / side).ceil() as usize;
    let mut top = vec![f64::NEG_INFINITY; n * n];
    for p in pos {
        if p.x.hypot(p.y) > rc - d_max {
            continue;
        }
        let i = (((p.x + rc) / side) as usize).min(n - 1);
        let j = (((p.y + rc) / side) as usize).min(n - 1);
        top[i + n * j] = top[i + n * j].max(p.z);
    }
    let t: Vec<f64> = top.into_iter().filter(|t| t.is_finite()).collect();
    if t.is_empty() || radius.is_empty() {
        return 0.0;
    }
    let r_mean = radius.iter().sum::<f64>() / radius.len() as f64;
    t.iter().sum::<f64>() / t.len() as f64 + r_mean
}

/// Volume of a sphere (centre z, radius r) between heights z1 < z2.
fn slab_volume(z: f64, r: f64, z1: f64, z2: f64) -> f64 {
    // Integral of pi (r^2 - (s - z)^2) ds over the part of [z - r, z + r] inside [z1, z2].
    let a = (z1 - z).clamp(-r, r);
    let b = (z2 - z).clamp(-r, r);
    PI * (r * r * (b - a) - (b.powi(3) - a.powi(3)) / 3.0)
}

pub fn measure(w: &World, spec: &BedSpec, settle_steps: u64) -> BedStats {
    let p = w.particles();
    let n = p.len();
    let d_mean = 0.5 * (spec.d_min + spec.d_max);
    let rc = spec.container_radius;
    let h = surface_height(&p.pos, &p.radius, rc, d_mean, spec.d_max);
    let solid: f64 = p.radius.iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum();
    // Core: centres within rc - 2 d_max of the axis, heights in [d_max, H - d_max].
    let (rcore, z1, z2) = (rc - 2.0 * spec.d_max, spec.d_max, h - spec.d_max);
    let core = if z2 > z1 && rcore > 0.0 {
        let v: f64 = (0..n)
            .filter(|&k| p.pos[k].x.hypot(p.pos[k].y) < rcore)
            .map(|k| slab_volume(p.pos[k].z, p.radius[k], z1, z2))
            .sum();
        Some(v / (PI * rcore * rcore * (z2 - z1)))
    } else {
        None
    };
    let global = if h > 0.0 {
        solid / (spec.section_area() * h)
    } else {
        0.0
    };
    let contacts = w
        .pair_contacts()
        .iter()
        .filter(|c| c.2.normal > 0.0)
        .count();
    let (e, v) = agitation(w);
    BedStats {
        particles: n,
        thickness_m: h,
        packing_fraction: core.unwrap_or(global),
        packing_fraction_core: core,
        packing_fraction_global: global,
        coordination: if n > 0 {
            2.0 * contacts as f64 / n as f64
        } else {
            0.0
        },
        deposition_friction: spec.deposition_friction,
        deposition_rolling: spec.deposition_rolling,
        settle_steps,
        final_energy_per_grain_j: e,
        final_max_speed_m_s: v,
        relax_time_s: 0.0,
    }
}

impl BedSpec {
    /// The paper's bed (Table 1) of thickness `thickness`, deposited with the run's friction.
    pub fn paper(thickness: f64) -> Self {
        Self {
            container_radius: 0.095,
            thickness,
            d_min: 4.0e-3,
            d_max: 5.0e-3,
            material: Material::paper_glass(),
            shear_form: ShearForm::Mindlin,
            restitution: 0.8,
            calibration_speed: crate::REFERENCE_SPEED,
            deposition_friction: 0.5,
            friction: 0.5,
            deposition_rolling: 0.0,
            wall_friction: 0.15,
            plate_friction: None,
            models: crate::setup::bed_models::paper(),
            alpha: 0.2,
            skin: 1.0e-3,
            gravity: 9.81,
            seed: 1,
            prep: Preparation::default(),
            parent_thickness: 0.0,
            container_mesh: None,
        }
    }
}

/// A bed from given grains (e.g. a LAMMPS data file): checked to lie in the container, then
/// measured as it is (no settling).
pub fn from_grains(spec: &BedSpec, pos: &[DVec3], radius: &[f64]) -> Result<Bed, BedError> {
    for (k, (p, r)) in pos.iter().zip(radius).enumerate() {
        let outside = p.x.hypot(p.y) + r > spec.container_radius + 0.5 * r || p.z - r < -0.5 * r;
        if outside || !r.is_finite() || *r <= 0.0 || !p.is_finite() {
            return Err(BedError::Grains(format!(
                "grain {} at ({:.4}, {:.4}, {:.4}) m, radius {} m, is not inside the cylinder of radius {} m above the plate",
                k + 1,
                p.x,
                p.y,
                p.z,
                r,
                spec.container_radius
            )));
        }
    }
    let mut w = bed_world(spec, pos, radius, spec.friction)?;
    w.prime();
    let stats = measure(&w, spec, 0);
    Ok(Bed {
        pos: pos.iter().map(|p| p.to_array()).collect(),
        radius: radius.to_vec(),
        stats,
        histories: Default::default(),
    })
}
