//! The world: grains, walls, one optional large body, and `step()`.
//!
//! `World` holds the state a checkpoint keeps (the grains, walls and body, the contact springs,
//! time, and the pair list whose order fixes the bits) and, apart from it, the pipeline's
//! workspace (`Workspace`: accumulators and scratch, dropped and rebuilt at will). Its methods
//! are split by what they are: set-up and accessors here, the step's stages in `step`, the
//! neighbour upkeep in `rebuild`, the contact springs by stable id in `springs`, and the
//! diagnostics (one contact visitor: health, energies, the contact list) in `diagnostics`.
//!
//! A step is velocity Verlet (as LAMMPS `nve/sphere`): half kick + drift, neighbour upkeep,
//! forces (per block of grains: gravity, walls, the body, then the grain pairs that could
//! touch), the body's wall contacts, then the per-grain gather and the second half kick. The
//! passes over the grains go block by block, each thread mostly its own run of blocks
//! (`parallel::team`). Every parallel loop writes only its own elements, and every sum runs in
//! a fixed order over blocks and chunks whose sizes depend on the grain count alone, so the
//! result is bit-identical for any number of threads.

mod cost;
mod diagnostics;
mod energy;
mod rebuild;
mod springs;
mod step;

pub use cost::{ArrayTraffic, StageCost, StepCost};
pub use diagnostics::{Contact, Divergence, Partner};
pub use energy::{Budget, Dissipated, Ledger};
pub use springs::Histories;
pub use step::StepEnd;

use crate::contact::precision::Precision;
use crate::contact::{ContactLaw, Damping, SubModels};
use crate::counters::StageTimes;
use crate::error::{DemError, check, positive};
use crate::material::{Material, ShearForm};
use crate::mesh::bins::Bins;
use crate::mesh::{MeshWall, SLOTS};
use crate::neighbor::{Acc, ListError, PairList, PairOut, SavedHistory};
use crate::parallel::Parallel;
use crate::state::body::{Body, BodyList};
use crate::state::particles::Particles;
use crate::state::walls::{MAX_WALLS, Wall, WallShape};
use glam::DVec3;

/// Everything that defines the dynamics apart from the bodies themselves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorldConfig {
    /// Material of the grains (and of the walls, unless a wall has its own: the paper gives
    /// them the same).
    pub material: Material,
    pub shear_form: ShearForm,
    /// The sub-models of every contact: the normal model, the rolling resistance and the
    /// cohesion of all, and the damping of the grain contacts (and of the walls' and the
    /// body's, unless given their own). The paper's: Hertz, its A (`Damping::Brilliantov`,
    /// seconds), none, none (`SubModels::paper`).
    pub models: SubModels,
    /// Grain-grain friction.
    pub friction: f64,
    /// Time step (s).
    pub dt: f64,
    /// Verlet skin (m): pairs closer than r_a + r_b + skin are listed; the list is rebuilt when
    /// a grain has moved more than skin / 2.
    pub skin: f64,
    pub gravity: DVec3,
    /// The grain-pair law's precision (`f64` unless chosen: `Precision`). Always written: a
    /// checkpoint's format (postcard) cannot skip a field.
    pub precision: Precision,
}

impl WorldConfig {
    /// The paper's law (Hertz, Brilliantov damping A, no rolling resistance, no cohesion).
    pub fn new(
        material: Material,
        shear_form: ShearForm,
        damping: f64,
        friction: f64,
        dt: f64,
        skin: f64,
        gravity: DVec3,
    ) -> Self {
        Self {
            material,
            shear_form,
            models: SubModels::paper(damping),
            friction,
            dt,
            skin,
            gravity,
            precision: Precision::F64,
        }
    }
}

impl WorldConfig {
    /// The time step, skin and gravity checked (a new world's, and a world's read back).
    fn check(&self) -> Result<(), DemError> {
        positive("dt", self.dt)?;
        check("skin", self.skin, self.skin >= 0.0, "must be >= 0 (m)")?;
        check(
            "gravity",
            self.gravity.length(),
            self.gravity.is_finite(),
            "must be finite",
        )?;
        Ok(())
    }
}

/// The body's material and the damping of its contacts (None: the grains').
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyMaterial {
    pub material: Material,
    /// Damping of its contacts with the grains and with the walls.
    pub damping_grain: Option<Damping>,
    pub damping_wall: Option<Damping>,
}

impl From<Material> for BodyMaterial {
    fn from(material: Material) -> Self {
        Self {
            material,
            damping_grain: None,
            damping_wall: None,
        }
    }
}

/// The law of each kind of contact, derived from the config, the walls and the body
/// (`World::relaw`).
#[derive(Debug, Clone)]
struct Laws {
    grain: ContactLaw,
    wall: Vec<ContactLaw>,
    body_grain: ContactLaw,
    body_wall: Vec<ContactLaw>,
}

impl Laws {
    /// Every kind the grains' law, no walls (until `relaw`).
    fn of_grains(grain: ContactLaw) -> Self {
        Self {
            grain,
            wall: Vec::new(),
            body_grain: grain,
            body_wall: Vec::new(),
        }
    }
}

/// Pair springs and the body's grain springs, keyed by stable ids, across a reordering.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Saved {
    pairs: SavedHistory,
    #[serde(default)]
    pairs_roll: SavedHistory,
    body: Vec<(u32, DVec3)>,
    #[serde(default)]
    body_roll: Vec<(u32, DVec3)>,
}

/// The pipeline's scratch: rewritten by every evaluation, never part of a checkpoint.
#[derive(Debug, Clone, Default)]
struct Workspace {
    /// The force pass's sums, block after block (`PairList`'s layout).
    acc: Vec<Acc>,
    /// The pair pass's touching pairs of each block.
    touching: Vec<u32>,
    /// Each pair's force of the last evaluation, when recorded (else empty).
    out: Vec<PairOut>,
    /// Each thread's run of blocks (`parallel::team`), from the work of the last evaluation.
    shares: Vec<std::ops::Range<usize>>,
}

/// What a checkpoint keeps: the grains, walls and body, the contact springs, time, the pair
/// list (whose order fixes the bits) with the positions it was built at, and the physics
/// (`WorldConfig`, the walls' and the body's materials) from which every law is derived.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct State {
    config: WorldConfig,
    particles: Particles,
    walls: Vec<Wall>,
    /// The walls made of triangle meshes, after `walls` in every per-wall list (laws, forces).
    meshes: Vec<MeshWall>,
    /// Tangential spring of each grain-wall contact, `stride` entries per grain: one per
    /// wall, then `mesh::SLOTS` per mesh.
    wall_hist: Vec<DVec3>,
    /// Rolling springs, as `wall_hist` (empty unless the law keeps them).
    wall_roll: Vec<DVec3>,
    /// Each mesh slot's normal at its last contact (zero: free), as `wall_hist` (zero for
    /// the walls' slots): how a spring follows its contact across triangles.
    wall_key: Vec<DVec3>,
    body: Option<Body>,
    body_material: BodyMaterial,
    body_list: BodyList,
    pairs: PairList,
    /// Grain positions at the last rebuild.
    x_ref: Vec<DVec3>,
    /// How much closer any listed pair may have come since the last rebuild (m): see `step`.
    reach: f64,
    /// How far the fastest moving mesh has moved since the last rebuild (m).
    mesh_moved: f64,
    pending: Option<Saved>,
    next_id: u32,
    primed: bool,
    /// Force received by each wall, then each mesh, in the last evaluation (N): what a world
    /// read back reports before its next step.
    wall_force: Vec<DVec3>,
    /// Torque about the origin received by each wall, then each mesh (zero for the walls).
    wall_torque: Vec<DVec3>,
    time: f64,
    steps: u64,
    /// The energy budget's work so far (`set_energy_budget`; zero while it is off).
    ledger: Ledger,
}

/// What follows from the state, rebuilt when a world is read back (`World::from_state`).
#[derive(Debug, Clone)]
struct Derived {
    /// Every contact kind's law, from the config, the walls and the body (`relaw`).
    laws: Laws,
    max_radius: f64,
    /// Per grain, non-zero if it was within a skin of some wall or mesh at the last rebuild
    /// (from `x_ref`).
    near_wall: Vec<u8>,
    /// Each mesh's triangles binned, and per grain the triangles within a skin of it at the
    /// last rebuild.
    meshes: Vec<MeshNear>,
}

/// A mesh's search structure and its triangles near each grain (`World::mesh_neighbours`).
#[derive(Debug, Clone, Default)]
pub(crate) struct MeshNear {
    pub bins: Bins,
    /// The cell size `bins` was built for.
    pub cell: f64,
    /// Grain k's triangles: `tris[start[k]..start[k + 1]]`.
    pub start: Vec<u32>,
    pub tris: Vec<u32>,
}

/// How the caller wants the world run; no effect on any result, not part of a checkpoint.
#[derive(Debug, Clone, Copy, Default)]
struct Options {
    /// Who runs the threads' shares of each pass (`DEM_PARALLEL` overrides it).
    parallel: Parallel,
    /// Read every listed pair each step (for tests: the results must not change).
    scan_all: bool,
    /// Keep each pair's force of every evaluation (`contacts()` exact, at some cost in speed).
    record_pair_forces: bool,
    /// Sum the contacts' losses into the state's ledger (`set_energy_budget`).
    energy_budget: bool,
}

/// The engine's world, in four parts: its state (what a checkpoint holds), what is derived
/// from it, the caller's options and the pipeline's workspace. Serialising a world writes its
/// state alone; reading one back rebuilds the rest and checks the state (`validate`).
#[derive(Debug, Clone)]
pub struct World {
    state: State,
    derived: Derived,
    options: Options,
    /// Whether the pair list has passed `validate` since it was built or read back.
    valid: bool,
    work: Workspace,
    /// Not part of the state: a resumed world starts its counters afresh.
    pub counters: StageTimes,
}

/// The version of `State`'s layout, written before it: a world of another version is refused
/// by name, not misread.
pub const STATE_VERSION: u32 = 7;

/// A world as written: the state under its layout's version.
#[derive(serde::Serialize)]
struct Written<'a> {
    state_version: u32,
    state: &'a State,
}

/// A world as read back.
#[derive(serde::Deserialize)]
struct Read {
    state_version: u32,
    state: State,
}

impl serde::Serialize for World {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Written {
            state_version: STATE_VERSION,
            state: &self.state,
        }
        .serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for World {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let r = Read::deserialize(d)?;
        if r.state_version != STATE_VERSION {
            return Err(D::Error::custom(format!(
                "world state version {}, this engine reads version {STATE_VERSION}",
                r.state_version
            )));
        }
        World::from_state(r.state).map_err(D::Error::custom)
    }
}

impl World {
    pub fn new(config: WorldConfig) -> Result<Self, DemError> {
        config.check()?;
        let grain = ContactLaw::of_models(
            &config.material,
            &config.material,
            config.shear_form,
            config.models,
            config.friction,
        )?;
        Ok(Self {
            state: State {
                config,
                particles: Particles::default(),
                walls: Vec::new(),
                meshes: Vec::new(),
                wall_hist: Vec::new(),
                wall_roll: Vec::new(),
                wall_key: Vec::new(),
                body: None,
                body_material: config.material.into(),
                body_list: BodyList::default(),
                pairs: PairList::default(),
                x_ref: Vec::new(),
                reach: 0.0,
                mesh_moved: 0.0,
                pending: None,
                next_id: 0,
                primed: false,
                wall_force: Vec::new(),
                wall_torque: Vec::new(),
                time: 0.0,
                steps: 0,
                ledger: Ledger::default(),
            },
            derived: Derived {
                laws: Laws::of_grains(grain),
                max_radius: 0.0,
                near_wall: Vec::new(),
                meshes: Vec::new(),
            },
            options: Options::default(),
            valid: true,
            work: Workspace::default(),
            counters: StageTimes::default(),
        })
    }

    /// A world from a state read back: its laws, largest radius and near-wall flags rebuilt.
    /// It is checked (`validate`) before it runs, so that no kernel runs on a crafted one.
    fn from_state(state: State) -> Result<Self, String> {
        let c = &state.config;
        c.check().map_err(|e| e.to_string())?;
        // Placeholders until `relaw` below derives every law from the state.
        let grain = ContactLaw::between(
            &c.material,
            &c.material,
            c.shear_form,
            c.models.damping,
            0.0,
        )
        .map_err(|e| e.to_string())?;
        let mut w = Self {
            derived: Derived {
                laws: Laws::of_grains(grain),
                max_radius: state.particles.radius.iter().copied().fold(0.0, f64::max),
                near_wall: Vec::new(),
                meshes: Vec::new(),
            },
            state,
            options: Options::default(),
            valid: false,
            work: Workspace::default(),
            counters: StageTimes::default(),
        };
        if w.surfaces() > MAX_WALLS {
            return Err(format!(
                "{} walls and meshes (at most {MAX_WALLS})",
                w.surfaces()
            ));
        }
        w.relaw()
            .map_err(|e| format!("its physics is invalid: {e}"))?;
        if w.state.x_ref.len() == w.state.particles.len() {
            w.mesh_neighbours();
            w.derived.near_wall = w.near_wall_flags();
        }
        // `valid` stays false: the first step checks the state (`validate`) unless the reader
        // has (as sandbag's checkpoints do, for a clean error instead of a panic).
        Ok(w)
    }

    /// Per grain, whether it lies within a skin of a wall at the positions of the last
    /// rebuild: until the next one no grain moves skin/2, so the others cannot touch one.
    fn near_wall_flags(&self) -> Vec<u8> {
        use rayon::prelude::*;
        let (walls, skin, p) = (
            &self.state.walls,
            self.state.config.skin,
            &self.state.particles,
        );
        let x = &self.state.x_ref;
        let meshes = &self.derived.meshes;
        (0..p.len())
            .into_par_iter()
            .map(|k| {
                (walls
                    .iter()
                    .any(|w| w.shape.touch(x[k], p.radius[k] + skin).is_some())
                    || meshes.iter().any(|m| m.start[k + 1] > m.start[k])) as u8
            })
            .collect()
    }

    /// Each mesh's triangles within a skin of each grain at the positions of the last rebuild
    /// (`x_ref`): until the next one no grain moves skin/2, so no other triangle can touch it.
    /// The bins are built again only when the largest grain changes their cell.
    fn mesh_neighbours(&mut self) {
        use rayon::prelude::*;
        let cell = 2.0 * self.derived.max_radius + self.state.config.skin;
        let (p, x, skin) = (
            &self.state.particles,
            &self.state.x_ref,
            self.state.config.skin,
        );
        self.derived
            .meshes
            .resize_with(self.state.meshes.len(), MeshNear::default);
        let body = self.state.body.as_ref();
        for (mw, near) in self.state.meshes.iter().zip(&mut self.derived.meshes) {
            // A body's surface is binned in the body's own frame, once: it turns, and the
            // grains are sought there (distances do not change with the frame).
            let local = body.filter(|_| mw.of_body).and_then(|b| {
                b.shape
                    .as_ref()
                    .map(|s| (&s.local, b.orientation.inverse(), b.pos))
            });
            let mesh = local.map_or(&mw.mesh, |l| l.0);
            if near.cell != cell || near.bins.is_empty() {
                near.bins = Bins::new(mesh, cell);
                near.cell = cell;
            }
            let bins = &near.bins;
            let lists: Vec<Vec<u32>> = (0..p.len())
                .into_par_iter()
                .map(|k| {
                    let mut out = Vec::new();
                    let at = local.map_or(x[k], |(_, inv, c)| inv * (x[k] - c));
                    bins.near(mesh, at, p.radius[k] + skin, &mut out);
                    out
                })
                .collect();
            near.start.clear();
            near.start.push(0);
            near.tris.clear();
            for l in &lists {
                near.tris.extend_from_slice(l);
                near.start.push(near.tris.len() as u32);
            }
        }
    }

    /// Who runs the threads' shares (no effect on the results).
    pub fn set_parallel(&mut self, parallel: Parallel) {
        self.options.parallel = parallel;
    }

    pub fn config(&self) -> &WorldConfig {
        &self.state.config
    }

    pub fn particles(&self) -> &Particles {
        &self.state.particles
    }

    /// Mutable access to the grains (positions, velocities...). Forces and neighbour lists
    /// are recomputed before the next step; contact springs are kept.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.invalidate();
        &mut self.state.particles
    }

    pub fn walls(&self) -> &[Wall] {
        &self.state.walls
    }

    /// The walls made of meshes (`add_mesh`).
    pub fn meshes(&self) -> &[MeshWall] {
        &self.state.meshes
    }

    /// Force received by mesh `m` in the last evaluation (N).
    pub fn mesh_force(&self, m: usize) -> DVec3 {
        self.wall_force(self.state.walls.len() + m)
    }

    /// Torque about the origin received by mesh `m` in the last evaluation (N m).
    pub fn mesh_torque(&self, m: usize) -> DVec3 {
        (self.state.wall_torque)
            .get(self.state.walls.len() + m)
            .copied()
            .unwrap_or(DVec3::ZERO)
    }

    pub fn body(&self) -> Option<&Body> {
        self.state.body.as_ref()
    }

    /// Mutable access to the body; its force is re-evaluated before the next step.
    pub fn body_mut(&mut self) -> Option<&mut Body> {
        self.state.primed = false;
        self.state.body.as_mut()
    }

    pub fn time(&self) -> f64 {
        self.state.time
    }

    pub fn set_time(&mut self, t: f64) {
        self.state.time = t;
    }

    pub fn steps(&self) -> u64 {
        self.state.steps
    }

    pub fn dt(&self) -> f64 {
        self.state.config.dt
    }

    /// The grain-grain law.
    pub fn law(&self) -> &ContactLaw {
        &self.derived.laws.grain
    }

    /// The law between the grains and wall `w`.
    pub fn wall_law(&self, w: usize) -> Option<&ContactLaw> {
        self.derived.laws.wall.get(w)
    }

    /// The laws of the body's contacts with the grains and with wall `w`.
    pub fn body_laws(&self, w: usize) -> (&ContactLaw, Option<&ContactLaw>) {
        (
            &self.derived.laws.body_grain,
            self.derived.laws.body_wall.get(w),
        )
    }

    /// Force received by wall `w` in the last evaluation (N): the sum of what the grains and
    /// the body push on it.
    ///
    /// (Walls first, then meshes: mesh `m` is `w = walls().len() + m`.)
    pub fn wall_force(&self, w: usize) -> DVec3 {
        self.state.wall_force.get(w).copied().unwrap_or(DVec3::ZERO)
    }

    /// Wall springs per grain: one per wall, `mesh::SLOTS` per mesh.
    fn stride(&self) -> usize {
        (self.state.walls.len() + SLOTS * self.state.meshes.len()).max(1)
    }

    /// The first of mesh `m`'s slots among a grain's wall springs.
    pub(crate) fn mesh_slot(&self, m: usize) -> usize {
        self.state.walls.len() + SLOTS * m
    }

    /// Walls and meshes.
    fn surfaces(&self) -> usize {
        self.state.walls.len() + self.state.meshes.len()
    }

    /// Whether the contacts keep the models' slot (`Springs::model`: a rolling spring or the
    /// normal model's history), carried as the rolling springs are (`wall_roll`, the lists'
    /// `roll`): every law of a world has the config's sub-models.
    fn model_slots(&self) -> bool {
        self.state.config.models.keeps_model_slot()
    }

    fn invalidate(&mut self) {
        if self.state.pending.is_none() {
            self.state.pending = Some(self.save());
        }
        self.state.primed = false;
    }

    /// Add a grain of the world's material. Returns its stable id.
    pub fn add_particle(&mut self, pos: DVec3, vel: DVec3, radius: f64) -> Result<u32, DemError> {
        positive("radius", radius)?;
        check("position", pos.length(), pos.is_finite(), "must be finite")?;
        check("velocity", vel.length(), vel.is_finite(), "must be finite")?;
        self.invalidate();
        let mass =
            self.state.config.material.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let id = self.state.next_id;
        self.state.next_id += 1;
        self.state.particles.push(pos, vel, radius, mass, id);
        self.derived.max_radius = self.derived.max_radius.max(radius);
        let stride = self.stride();
        let n = self.state.particles.len();
        self.state.wall_hist.resize(n * stride, DVec3::ZERO);
        self.state.wall_key.resize(n * stride, DVec3::ZERO);
        if self.model_slots() {
            self.state.wall_roll.resize(n * stride, DVec3::ZERO);
        }
        self.state.x_ref.push(pos);
        Ok(id)
    }

    /// Make room for `additional` more grains at once (avoids the doubling of repeated pushes).
    pub fn reserve(&mut self, additional: usize) {
        self.state.particles.reserve(additional);
        self.state.x_ref.reserve_exact(additional);
        self.state
            .wall_hist
            .reserve_exact(additional * self.state.walls.len().max(1));
    }

    /// Keep only the grains for which `keep(index)` is true.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        self.invalidate();
        let mask: Vec<bool> = (0..self.state.particles.len()).map(keep).collect();
        let stride = self.stride();
        let kept = |v: &[DVec3]| -> Vec<DVec3> {
            let mut out = Vec::with_capacity(v.len());
            for (k, &m) in mask.iter().enumerate() {
                if m && !v.is_empty() {
                    out.extend_from_slice(&v[k * stride..(k + 1) * stride]);
                }
            }
            out
        };
        self.state.wall_hist = kept(&self.state.wall_hist);
        self.state.wall_roll = kept(&self.state.wall_roll);
        self.state.wall_key = kept(&self.state.wall_key);
        self.state.x_ref = self
            .state
            .x_ref
            .iter()
            .zip(&mask)
            .filter(|(_, m)| **m)
            .map(|(x, _)| *x)
            .collect();
        self.state.particles.retain_mask(&mask);
        self.state.body_list.valid = false;
        self.state.pairs = PairList::default();
        self.derived.max_radius = self
            .state
            .particles
            .radius
            .iter()
            .copied()
            .fold(0.0, f64::max);
    }

    /// Add a wall of the grains' material.
    pub fn add_wall(&mut self, shape: WallShape, friction: f64) -> Result<usize, DemError> {
        self.add_wall_of(shape, friction, None, None)
    }

    /// Add a wall of its own `material` (None: the grains'), its contacts with the grains
    /// damped by `damping` (None: the grains' damping).
    pub fn add_wall_of(
        &mut self,
        shape: WallShape,
        friction: f64,
        material: Option<Material>,
        damping: Option<Damping>,
    ) -> Result<usize, DemError> {
        self.no_mesh_body("a wall")?;
        check("wall friction", friction, friction >= 0.0, "must be >= 0")?;
        if self.surfaces() >= MAX_WALLS {
            return Err(DemError::Invalid {
                name: "walls and meshes",
                value: self.surfaces() as f64 + 1.0,
                expected: "at most 8 walls and meshes",
            });
        }
        match shape {
            WallShape::Plane { point, normal } => {
                check(
                    "plane point",
                    point.length(),
                    point.is_finite(),
                    "must be finite",
                )?;
                check(
                    "plane normal",
                    normal.length(),
                    normal.is_finite() && (normal.length() - 1.0).abs() < 1e-9,
                    "must be a unit vector",
                )?;
            }
            WallShape::CylinderInside { x, y, radius } => {
                positive("cylinder radius", radius)?;
                check(
                    "cylinder axis",
                    x.hypot(y),
                    x.is_finite() && y.is_finite(),
                    "must be finite",
                )?;
            }
        }
        if let Some(m) = material {
            Material::new(m.young, m.poisson, m.density)?;
        }
        let old = self.stride();
        let at = self.state.walls.len();
        self.state.walls.push(Wall {
            shape,
            friction,
            material,
            damping,
        });
        if let Err(e) = self.relaw() {
            self.state.walls.pop();
            self.relaw()?;
            return Err(e);
        }
        self.relay_springs(old, at, 1);
        Ok(at)
    }

    /// Add a wall made of a triangle mesh; its index among the walls' forces and laws is
    /// `walls().len()` plus its index among the meshes (`mesh_force`).
    pub fn add_mesh(&mut self, mesh: MeshWall) -> Result<usize, DemError> {
        self.no_mesh_body("a mesh")?;
        check(
            "mesh friction",
            mesh.friction,
            mesh.friction >= 0.0,
            "must be >= 0",
        )?;
        check(
            "mesh smooth angle",
            mesh.smooth_angle,
            (0.0..std::f64::consts::FRAC_PI_2).contains(&mesh.smooth_angle),
            "must be in [0, pi/2) rad",
        )?;
        if self.surfaces() >= MAX_WALLS {
            return Err(DemError::Invalid {
                name: "walls and meshes",
                value: self.surfaces() as f64 + 1.0,
                expected: "at most 8 walls and meshes",
            });
        }
        if let Some(m) = mesh.material {
            Material::new(m.young, m.poisson, m.density)?;
        }
        let old = self.stride();
        let at = self.stride_used();
        self.state.meshes.push(mesh);
        if let Err(e) = self.relaw() {
            self.state.meshes.pop();
            self.relaw()?;
            return Err(e);
        }
        self.relay_springs(old, at, SLOTS);
        self.derived.meshes.clear();
        Ok(self.state.meshes.len() - 1)
    }

    /// Walls and meshes come before a mesh body (whose surface is the last mesh).
    fn no_mesh_body(&self, what: &'static str) -> Result<(), DemError> {
        if self.body_mesh().is_some() {
            return Err(DemError::Mesh(format!(
                "{what} added after a mesh body: add the walls and meshes first, then the body"
            )));
        }
        Ok(())
    }

    /// Wall springs per grain in use (`stride` without its floor of one).
    fn stride_used(&self) -> usize {
        self.state.walls.len() + SLOTS * self.state.meshes.len()
    }

    /// The wall springs re-laid for `count` new slots per grain at slot `at` (the grains', the
    /// body's), and the per-wall lists sized.
    fn relay_springs(&mut self, old: usize, at: usize, count: usize) {
        let new = self.stride();
        let n = self.state.particles.len();
        // The old slots in use (a stride of one with no wall holds none).
        let used = self.stride_used() - count;
        let relay = |v: &[DVec3], n: usize| {
            let mut out = vec![DVec3::ZERO; n * new];
            if !v.is_empty() {
                for k in 0..n {
                    let (src, dst) = (&v[k * old..(k + 1) * old], &mut out[k * new..]);
                    dst[..at].copy_from_slice(&src[..at]);
                    dst[at + count..used + count].copy_from_slice(&src[at..used]);
                }
            }
            out
        };
        self.state.wall_hist = relay(&self.state.wall_hist, n);
        self.state.wall_key = relay(&self.state.wall_key, n);
        if self.model_slots() {
            self.state.wall_roll = relay(&self.state.wall_roll, n);
        }
        let bl = &mut self.state.body_list;
        let body = |v: &[DVec3]| {
            if v.len() == old {
                relay(v, 1)
            } else {
                vec![DVec3::ZERO; new]
            }
        };
        bl.wall_hist = body(&bl.wall_hist);
        bl.wall_roll = body(&bl.wall_roll);
        bl.wall_key = body(&bl.wall_key);
        let surfaces = self.surfaces();
        self.state.wall_force.resize(surfaces, DVec3::ZERO);
        self.state.wall_torque.resize(surfaces, DVec3::ZERO);
        self.state.primed = false;
    }

    /// Derive every contact kind's law from the config, the walls and the body.
    fn relaw(&mut self) -> Result<(), DemError> {
        let c = &self.state.config;
        let law = |a: &Material, b: &Material, damping: Damping, mu: f64| {
            let models = SubModels {
                damping,
                ..c.models
            };
            ContactLaw::of_models(a, b, c.shear_form, models, mu)
        };
        let grain = law(&c.material, &c.material, c.models.damping, c.friction)?;
        // Every surface's material, damping and friction: the walls, then the meshes.
        let surfaces: Vec<(Option<Material>, Option<Damping>, f64)> = (self.state.walls.iter())
            .map(|w| (w.material, w.damping, w.friction))
            .chain((self.state.meshes.iter()).map(|m| (m.material, m.damping, m.friction)))
            .collect();
        let wall = surfaces
            .iter()
            .map(|&(m, d, mu)| {
                law(
                    &c.material,
                    &m.unwrap_or(c.material),
                    d.unwrap_or(c.models.damping),
                    mu,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let bm = &self.state.body_material;
        let (mu_g, mu_w) = self
            .state
            .body
            .as_ref()
            .map_or((c.friction, c.friction), |b| {
                (b.friction_grain, b.friction_wall)
            });
        let body_grain = law(
            &bm.material,
            &c.material,
            bm.damping_grain.unwrap_or(c.models.damping),
            mu_g,
        )?;
        let body_wall = surfaces
            .iter()
            .map(|&(m, _, _)| {
                law(
                    &bm.material,
                    &m.unwrap_or(c.material),
                    bm.damping_wall.unwrap_or(c.models.damping),
                    mu_w,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.derived.laws = Laws {
            grain,
            wall,
            body_grain,
            body_wall,
        };
        Ok(())
    }

    /// Put the large body in the world (replacing any earlier one), of `material` (its
    /// elastic constants; its mass is `body.mass`), its contacts damped as the grains' unless
    /// `BodyMaterial` says otherwise.
    pub fn set_body(
        &mut self,
        body: Body,
        material: impl Into<BodyMaterial>,
    ) -> Result<(), DemError> {
        let material = material.into();
        positive("body radius", body.radius)?;
        positive("body mass", body.mass)?;
        check(
            "body friction with grains",
            body.friction_grain,
            body.friction_grain >= 0.0,
            "must be >= 0",
        )?;
        check(
            "body friction with walls",
            body.friction_wall,
            body.friction_wall >= 0.0,
            "must be >= 0",
        )?;
        check(
            "body position",
            body.pos.length(),
            body.pos.is_finite(),
            "must be finite",
        )?;
        check(
            "body velocity",
            body.vel.length(),
            body.vel.is_finite(),
            "must be finite",
        )?;
        let m = &material.material;
        Material::new(m.young, m.poisson, m.density)?;
        let surface = match &body.shape {
            None => None,
            Some(s) => {
                check(
                    "body vertex radius",
                    s.vertex_radius,
                    s.vertex_radius.is_finite() && s.vertex_radius > 0.0,
                    "must be > 0 (m)",
                )?;
                check(
                    "body principal moment",
                    s.principal.min_element(),
                    s.principal.is_finite() && s.principal.min_element() > 0.0,
                    "must be > 0 (kg m^2)",
                )?;
                check(
                    "body angular momentum",
                    s.ang_mom.length(),
                    s.ang_mom.is_finite(),
                    "must be finite",
                )?;
                let posed = body.posed_mesh().expect("a mesh body");
                Some(MeshWall {
                    smooth_angle: s.smooth_angle,
                    material: Some(material.material),
                    damping: material.damping_grain,
                    of_body: true,
                    ..MeshWall::new("body", posed, body.friction_grain)
                })
            }
        };
        let old_material = self.state.body_material;
        self.remove_body();
        self.state.body_material = material;
        if let Some(mw) = surface {
            if let Err(e) = self.add_mesh(mw) {
                self.state.body_material = old_material;
                return Err(e);
            }
        }
        let mut body = body;
        if body.shape.is_some() {
            // The spin the angular momentum gives at this orientation.
            body.kick(0.0);
        }
        let spheres = body.wall_sphere_count();
        self.state.body = Some(body);
        if let Err(e) = self.relaw() {
            self.remove_body();
            self.state.body_material = old_material;
            self.relaw()?;
            return Err(e);
        }
        let slots = self.stride() * spheres;
        self.state.body_list = BodyList {
            wall_hist: vec![DVec3::ZERO; slots],
            wall_roll: vec![DVec3::ZERO; slots],
            wall_key: vec![DVec3::ZERO; slots],
            ..BodyList::default()
        };
        self.state.primed = false;
        Ok(())
    }

    /// Take the body out of the world (and its surface, if it is a mesh body).
    pub fn remove_body(&mut self) {
        if let Some(m) = self.body_mesh() {
            self.drop_mesh(m);
        }
        self.state.body = None;
        self.state.body_list = BodyList::default();
    }

    /// The index among the meshes of the body's surface, if the body is a mesh.
    pub fn body_mesh(&self) -> Option<usize> {
        self.state.meshes.iter().position(|m| m.of_body)
    }

    /// Mesh `m`, the last, taken out with its slots of every grain's wall springs.
    fn drop_mesh(&mut self, m: usize) {
        assert_eq!(m + 1, self.state.meshes.len(), "only the last mesh can go");
        let old = self.stride();
        self.state.meshes.pop();
        let (new, used) = (self.stride(), self.stride_used());
        let n = self.state.particles.len();
        let cut = |v: &[DVec3]| -> Vec<DVec3> {
            if v.is_empty() {
                return Vec::new();
            }
            let mut out = vec![DVec3::ZERO; n * new];
            for k in 0..n {
                out[k * new..k * new + used].copy_from_slice(&v[k * old..k * old + used]);
            }
            out
        };
        self.state.wall_hist = cut(&self.state.wall_hist);
        self.state.wall_key = cut(&self.state.wall_key);
        self.state.wall_roll = cut(&self.state.wall_roll);
        let surfaces = self.surfaces();
        self.state.wall_force.truncate(surfaces);
        self.state.wall_torque.truncate(surfaces);
        self.derived.meshes.truncate(self.state.meshes.len());
        // The laws of the surfaces left (cannot fail: they were derived with the mesh).
        self.relaw().expect("the laws without a mesh");
        self.state.primed = false;
    }

    /// Stop every grain that moves against the net force on it (v . F < 0: past the bottom of
    /// its well, on its way up the other side), and every spin against its torque or free of
    /// one, for a
    /// relaxation towards rest (kinetic damping grain by grain, as the quick-min and FIRE
    /// minimisers freeze a degree of freedom that goes uphill). Positions, springs and lists
    /// are kept, and the forces of the last step, their damping part from the velocities
    /// before, give the next half-kick. Not a step of the dynamics: use it to prepare a
    /// state, never inside a run that is measured. Returns how many grains it stopped.
    pub fn quench_uphill(&mut self) -> usize {
        let p = &mut self.state.particles;
        let mut stopped = 0;
        for k in 0..p.len() {
            if p.vel[k].dot(p.force[k]) < 0.0 {
                p.vel[k] = DVec3::ZERO;
                stopped += 1;
            }
            // `<=`: a spin no torque acts on (a frictionless grain's) is decoupled from
            // everything and would keep its energy for ever.
            if p.omega[k].dot(p.torque[k]) <= 0.0 {
                p.omega[k] = DVec3::ZERO;
            }
        }
        stopped
    }

    /// Run the grain-pair law in `precision` from the next step on (`Precision`; part of the
    /// state, so a checkpoint keeps it).
    pub fn set_precision(&mut self, precision: Precision) {
        self.state.config.precision = precision;
    }

    /// Change the grain-grain friction (e.g. after deposition, paper §4.1).
    pub fn set_friction(&mut self, friction: f64) -> Result<(), DemError> {
        self.derived.laws.grain = self.derived.laws.grain.with_friction(friction)?;
        self.state.config.friction = friction;
        Ok(())
    }

    pub fn set_wall_friction(&mut self, w: usize, friction: f64) -> Result<(), DemError> {
        if w >= self.state.walls.len() {
            return Err(DemError::Invalid {
                name: "wall index",
                value: w as f64,
                expected: "must name an existing wall",
            });
        }
        self.derived.laws.wall[w] = self.derived.laws.wall[w].with_friction(friction)?;
        self.state.walls[w].friction = friction;
        Ok(())
    }

    /// Change the damping of every contact kind (the walls' and the body's own too).
    pub fn set_damping(&mut self, damping: impl Into<Damping>) -> Result<(), DemError> {
        let d = damping.into();
        self.derived.laws.grain.with_damping(d)?;
        self.state.config.models.damping = d;
        for w in &mut self.state.walls {
            w.damping = None;
        }
        for m in &mut self.state.meshes {
            m.damping = None;
        }
        self.state.body_material.damping_grain = None;
        self.state.body_material.damping_wall = None;
        self.relaw()
    }

    /// Change the time step (e.g. between a softened settling stage and the real one).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), DemError> {
        self.state.config.dt = positive("dt", dt)?;
        Ok(())
    }

    /// Replace the grain material (e.g. a softened modulus while settling). Friction, damping
    /// and the shear form stay; the body and the walls of their own material keep theirs.
    pub fn set_material(&mut self, material: Material) -> Result<(), DemError> {
        let m = Material::new(material.young, material.poisson, material.density)?;
        let old = self.state.config.material;
        self.state.config.material = m;
        if let Err(e) = self.relaw() {
            self.state.config.material = old;
            return Err(e);
        }
        Ok(())
    }

    /// Replace the normal model of every contact (e.g. a Hooke spring softened with the
    /// modulus while a bed settles). Undone if the laws refuse it.
    pub fn set_normal(&mut self, normal: crate::contact::Normal) -> Result<(), DemError> {
        let old = self.state.config.models.normal;
        self.state.config.models.normal = normal;
        if let Err(e) = self.relaw() {
            self.state.config.models.normal = old;
            return Err(e);
        }
        Ok(())
    }

    /// Read every listed pair at each step, instead of only those that could touch given how
    /// far the grains have moved since the list was built. Results are the same either way
    /// (a test checks it); this is for that test.
    #[doc(hidden)]
    pub fn set_scan_all(&mut self, on: bool) {
        self.options.scan_all = on;
    }

    /// Keep every grain pair's force at each evaluation from the next one on, so that
    /// `contacts()` and `pair_contacts()` give them exactly (costs some speed: the pair pass
    /// then writes 48 bytes per contact). Off, they are evaluated again from the state.
    pub fn set_record_pair_forces(&mut self, on: bool) {
        self.options.record_pair_forces = on;
    }

    /// Number of listed pairs touching at the last evaluation.
    pub fn touching_pairs(&self) -> usize {
        self.state.pairs.touching()
    }

    /// Number of listed pairs (touching or within the skin).
    pub fn listed_pairs(&self) -> usize {
        self.state.pairs.len()
    }

    /// Check what the force pass assumes of the state (the pair list's indices, the springs'
    /// and the per-grain arrays' lengths), as a world read back from a file must be before it
    /// runs: both pair kernels index without checks on it. Runs by itself before the first step of
    /// a world read back; call it to get the error instead of a panic there.
    pub fn validate(&mut self) -> Result<(), ListError> {
        let n = self.state.particles.len();
        let bad = |why: String| Err(ListError(why));
        if let Some(why) = self.state.particles.inconsistency() {
            return bad(why);
        }
        let stride = self.stride();
        if self.state.wall_hist.len() != n * stride
            || self.state.wall_key.len() != n * stride
            || !(self.state.wall_roll.is_empty() || self.state.wall_roll.len() == n * stride)
        {
            return bad(format!(
                "{} wall springs for {n} grains and {} walls",
                self.state.wall_hist.len(),
                self.state.walls.len()
            ));
        }
        if self.state.x_ref.len() != n {
            return bad(format!(
                "{} reference positions for {n} grains",
                self.state.x_ref.len()
            ));
        }
        let surfaces = self.surfaces();
        if self.derived.laws.wall.len() != surfaces || self.derived.laws.body_wall.len() != surfaces
        {
            return bad("one law per wall and mesh expected".into());
        }
        if surfaces > MAX_WALLS
            || self.state.wall_force.len() != surfaces
            || self.state.wall_torque.len() != surfaces
        {
            return bad(format!("{surfaces} walls and meshes"));
        }
        if self.state.primed || self.state.pending.is_none() {
            // A list in use: it must be the one for these grains.
            if self.state.pairs.len() > 0 || n > 0 {
                self.state.pairs.validate(n, self.model_slots())?;
            }
            if !(self.derived.near_wall.is_empty() || self.derived.near_wall.len() == n) {
                return bad(format!(
                    "{} near-wall flags for {n} grains",
                    self.derived.near_wall.len()
                ));
            }
            if !self.derived.near_wall.is_empty()
                && (self.derived.meshes.len() != self.state.meshes.len()
                    || self.derived.meshes.iter().any(|m| m.start.len() != n + 1))
            {
                return bad("the meshes' triangles near the grains are out of date".into());
            }
            let bl = &self.state.body_list;
            let body_slots =
                (self.state.body.as_ref()).map_or(0, |b| stride * b.wall_sphere_count());
            if self.state.body.is_some()
                && (bl.wall_hist.len() != body_slots
                    || bl.wall_roll.len() != body_slots
                    || bl.wall_key.len() != body_slots)
            {
                return bad("the body's wall springs are inconsistent".into());
            }
            if bl.valid
                && (bl.idx.iter().any(|&k| k as usize >= n)
                    || bl.hist.len() != bl.idx.len()
                    || !(bl.roll.is_empty() || bl.roll.len() == bl.idx.len())
                    || bl.idx.windows(2).any(|w| w[1] <= w[0]))
            {
                return bad("the body's grain list is inconsistent".into());
            }
            let of_body = self.state.meshes.iter().filter(|m| m.of_body).count();
            let mesh_body = (self.state.body.as_ref()).is_some_and(|b| b.shape.is_some());
            if of_body != usize::from(mesh_body)
                || (mesh_body && !self.state.meshes.last().is_some_and(|m| m.of_body))
            {
                return bad("the body's surface is not the last mesh".into());
            }
        }
        self.valid = true;
        Ok(())
    }

    /// Approximate heap use of the world (bytes).
    pub fn memory_bytes(&self) -> usize {
        let w = &self.work;
        self.state.particles.memory_bytes()
            + self.state.x_ref.capacity() * 24
            + (self.state.wall_hist.capacity() + self.state.wall_roll.capacity()) * 24
            + self.state.pairs.memory_bytes()
            + w.out.capacity() * std::mem::size_of::<PairOut>()
            + w.acc.capacity() * std::mem::size_of::<Acc>()
            + w.touching.capacity() * 4
    }
}
