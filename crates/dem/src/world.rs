//! The world: grains, walls, one optional large body, and `step()`.
//!
//! A step is velocity Verlet (as LAMMPS `nve/sphere`): half kick + drift, neighbour upkeep,
//! forces (per block of grains: gravity, walls, the body, then the grain pairs that could
//! touch), the body's wall contacts, then the per-grain gather and the second half kick.
//! The passes over the grains (forces; gather, kicks and drift) go block by block, each thread
//! mostly its own run of blocks (`team`). Every parallel loop writes only its own elements, and every sum runs in a
//! fixed order over blocks and chunks whose sizes depend on the grain count alone, so the
//! result is bit-identical for any number of threads.

use crate::block;
use crate::body::{Body, BodyList};
use crate::contact::{ContactForce, contact_energy, hertz_mindlin};
use crate::counters::{Lap, StageTimes};
use crate::error::{DemError, check, positive};
use crate::material::{ContactLaw, Material, ShearForm};
use crate::neighbor::{Acc, Carry, Grid, PairList, PairOut, SavedHistory};
use crate::pairs::TOUCH_SLACK;
use crate::particles::Particles;
use crate::team;
use crate::walls::{MAX_WALLS, Wall, WallShape};
use glam::DVec3;
use rayon::prelude::*;

/// Everything that defines the dynamics apart from the bodies themselves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorldConfig {
    /// Material of the grains (and of the walls: the paper gives them the same).
    pub material: Material,
    pub shear_form: ShearForm,
    /// Damping A of eq. (1), seconds, paper convention (see `ContactLaw::damping`).
    pub damping: f64,
    /// Grain-grain friction.
    pub friction: f64,
    /// Time step (s).
    pub dt: f64,
    /// Verlet skin (m): pairs closer than r_a + r_b + skin are listed; the list is rebuilt when
    /// a grain has moved more than skin / 2.
    pub skin: f64,
    pub gravity: DVec3,
}

/// Why a world is no longer a trustworthy simulation: found by `World::health`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Divergence {
    pub step: u64,
    pub time: f64,
    /// The grain's stable id, or None for the body.
    pub id: Option<u32>,
    pub position: DVec3,
    pub cause: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let who = self
            .id
            .map_or("the body".to_string(), |i| format!("grain {i}"));
        write!(
            f,
            "step {}, t = {:.6e} s: {who} at ({:.4e}, {:.4e}, {:.4e}) m: {}",
            self.step, self.time, self.position.x, self.position.y, self.position.z, self.cause
        )
    }
}

/// The tangential histories of a world's grain contacts, keyed by stable ids: what a settled
/// bed must keep besides positions so that, loaded again, it is still at rest (without them
/// every frictional contact has to slip again before it holds, and the bed creeps).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Histories {
    /// (lower id << 32 | higher id, x_s in the lower-id grain's frame), sorted by key.
    pub pairs: Vec<(u64, DVec3)>,
    /// (grain id, wall index, x_s).
    pub walls: Vec<(u32, u32, DVec3)>,
}

impl Histories {
    /// The same histories with each id replaced by `map(id)`, which must keep the ids' order
    /// (so that the lower id stays the lower); entries whose grain maps to None are dropped.
    pub fn remap(&self, map: impl Fn(u32) -> Option<u32>) -> Histories {
        let pairs = self
            .pairs
            .iter()
            .filter_map(|&(k, h)| {
                let (a, b) = ((k >> 32) as u32, k as u32);
                Some(((((map(a)?) as u64) << 32) | map(b)? as u64, h))
            })
            .collect();
        let walls = self
            .walls
            .iter()
            .filter_map(|&(a, w, h)| Some((map(a)?, w, h)))
            .collect();
        Histories { pairs, walls }
    }
}

/// The other side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Partner {
    Grain(u32),
    Wall(u32),
    Body,
}

/// One contact in touch (see `World::contacts`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    /// The grain's id; None for the body (in a body-wall contact).
    pub a: Option<u32>,
    pub b: Partner,
    /// Middle of the overlap (m).
    pub point: DVec3,
    /// Unit normal from a to b.
    pub normal: DVec3,
    /// |F_n| (N).
    pub normal_force: f64,
    /// Tangential force on a (N).
    pub tangential_force: DVec3,
    /// Overlap (m).
    pub overlap: f64,
}

/// Pair histories and the body's grain histories, keyed by stable ids, across a reordering.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Saved {
    pairs: SavedHistory,
    body: Vec<(u32, DVec3)>,
}

/// The end of a step as `World::run_watching` shows it.
pub struct StepEnd<'a> {
    /// The time after the step (s).
    pub time: f64,
    pub body: Option<&'a Body>,
    /// Force received by each wall in the step (N).
    pub wall_force: &'a [DVec3],
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct World {
    config: WorldConfig,
    law_pp: ContactLaw,
    particles: Particles,
    walls: Vec<Wall>,
    wall_laws: Vec<ContactLaw>,
    /// Tangential history of each grain-wall contact, `stride` entries per grain.
    wall_hist: Vec<DVec3>,
    body: Option<Body>,
    body_material: Material,
    body_law: ContactLaw,
    body_wall_laws: Vec<ContactLaw>,
    body_list: BodyList,
    pairs: PairList,
    /// Grain positions at the last rebuild.
    x_ref: Vec<DVec3>,
    /// How much closer any listed pair may have come since the last rebuild (m): see `step`.
    reach: f64,
    /// Read every listed pair each step (for tests: the results must not change).
    #[serde(default)]
    scan_all: bool,
    /// Each thread's run of blocks (`team`), from the work of the last evaluation.
    #[serde(skip)]
    shares: Vec<std::ops::Range<usize>>,
    /// Per grain, non-zero if it was within a skin of some wall at the last rebuild.
    #[serde(default)]
    near_wall: Vec<u8>,
    pending: Option<Saved>,
    next_id: u32,
    primed: bool,
    /// Keep each pair's force of every evaluation (`contacts()` exact, at some cost in speed).
    #[serde(default)]
    record_pair_forces: bool,
    max_radius: f64,
    /// Force received by each wall in the last evaluation (N).
    wall_force: Vec<DVec3>,
    time: f64,
    steps: u64,
    /// Not part of the state: a resumed world starts its counters afresh.
    #[serde(skip)]
    pub counters: StageTimes,
}

/// The force pass's view of a world (`block::Forces`), borrowing only the fields it reads, so
/// that the blocks' slices of the fields it writes can be borrowed beside it.
macro_rules! forces_of {
    ($w:ident, $hist_dt:expr) => {
        block::Forces {
            law: &$w.law_pp,
            hist_dt: $hist_dt,
            gravity: $w.config.gravity,
            pos: &$w.particles.pos,
            vel: &$w.particles.vel,
            omega: &$w.particles.omega,
            radius: &$w.particles.radius,
            mass: &$w.particles.mass,
            walls: &$w.walls,
            wall_laws: &$w.wall_laws,
            stride: $w.stride(),
            near_wall: &$w.near_wall,
            body: $w.body.as_ref().map(|b| (b.pos, b.vel, b.omega, b.radius)),
            body_law: &$w.body_law,
            body_idx: &$w.body_list.idx,
            i: &$w.pairs.i,
            j: &$w.pairs.j,
            sqrt_r_star: &$w.pairs.sqrt_r_star,
            target: &$w.pairs.target,
        }
    };
}

impl World {
    pub fn new(config: WorldConfig) -> Result<Self, DemError> {
        let law_pp = ContactLaw::between(
            &config.material,
            &config.material,
            config.shear_form,
            config.damping,
            config.friction,
        )?;
        positive("dt", config.dt)?;
        check("skin", config.skin, config.skin >= 0.0, "must be >= 0 (m)")?;
        check(
            "gravity",
            config.gravity.length(),
            config.gravity.is_finite(),
            "must be finite",
        )?;
        Ok(Self {
            config,
            law_pp,
            particles: Particles::default(),
            walls: Vec::new(),
            wall_laws: Vec::new(),
            wall_hist: Vec::new(),
            body: None,
            body_material: config.material,
            body_law: law_pp,
            body_wall_laws: Vec::new(),
            body_list: BodyList::default(),
            pairs: PairList::default(),
            x_ref: Vec::new(),
            reach: 0.0,
            scan_all: false,
            shares: Vec::new(),
            near_wall: Vec::new(),
            pending: None,
            next_id: 0,
            primed: false,
            record_pair_forces: false,
            max_radius: 0.0,
            wall_force: Vec::new(),
            time: 0.0,
            steps: 0,
            counters: StageTimes::default(),
        })
    }

    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable access to the grains (positions, velocities...). Forces and neighbour lists
    /// are recomputed before the next step; contact histories are kept.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.invalidate();
        &mut self.particles
    }

    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    pub fn body(&self) -> Option<&Body> {
        self.body.as_ref()
    }

    /// Mutable access to the body; its force is re-evaluated before the next step.
    pub fn body_mut(&mut self) -> Option<&mut Body> {
        self.primed = false;
        self.body.as_mut()
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn dt(&self) -> f64 {
        self.config.dt
    }

    pub fn law(&self) -> &ContactLaw {
        &self.law_pp
    }

    /// Force received by wall `w` in the last evaluation (N): the sum of what the grains and
    /// the body push on it.
    pub fn wall_force(&self, w: usize) -> DVec3 {
        self.wall_force.get(w).copied().unwrap_or(DVec3::ZERO)
    }

    fn stride(&self) -> usize {
        self.walls.len().max(1)
    }

    fn invalidate(&mut self) {
        if self.pending.is_none() {
            self.pending = Some(self.save());
        }
        self.primed = false;
    }

    fn save(&self) -> Saved {
        let id = &self.particles.id;
        Saved {
            pairs: if self.pairs.len() > 0 {
                self.pairs.save_history(id)
            } else {
                Vec::new()
            },
            body: self.save_body(),
        }
    }

    /// The body's grain histories by stable grain id, sorted.
    fn save_body(&self) -> Vec<(u32, DVec3)> {
        let id = &self.particles.id;
        let mut body: Vec<(u32, DVec3)> = if self.body_list.valid {
            self.body_list
                .idx
                .iter()
                .zip(&self.body_list.hist)
                .filter(|(_, h)| **h != DVec3::ZERO)
                .map(|(&k, &h)| (id[k as usize], h))
                .collect()
        } else {
            Vec::new()
        };
        body.sort_unstable_by_key(|e| e.0);
        body
    }

    /// Add a grain of the world's material. Returns its stable id.
    pub fn add_particle(&mut self, pos: DVec3, vel: DVec3, radius: f64) -> Result<u32, DemError> {
        positive("radius", radius)?;
        check("position", pos.length(), pos.is_finite(), "must be finite")?;
        check("velocity", vel.length(), vel.is_finite(), "must be finite")?;
        self.invalidate();
        let mass = self.config.material.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let id = self.next_id;
        self.next_id += 1;
        self.particles.push(pos, vel, radius, mass, id);
        self.max_radius = self.max_radius.max(radius);
        let stride = self.stride();
        self.wall_hist
            .resize(self.particles.len() * stride, DVec3::ZERO);
        self.x_ref.push(pos);
        Ok(id)
    }

    /// Make room for `additional` more grains at once (avoids the doubling of repeated pushes).
    pub fn reserve(&mut self, additional: usize) {
        let p = &mut self.particles;
        for v in [
            &mut p.pos,
            &mut p.vel,
            &mut p.omega,
            &mut p.force,
            &mut p.torque,
        ] {
            v.reserve_exact(additional);
        }
        for v in [
            &mut p.radius,
            &mut p.mass,
            &mut p.inv_mass,
            &mut p.inv_inertia,
        ] {
            v.reserve_exact(additional);
        }
        p.id.reserve_exact(additional);
        self.x_ref.reserve_exact(additional);
        self.wall_hist
            .reserve_exact(additional * self.walls.len().max(1));
    }

    /// Keep only the grains for which `keep(index)` is true.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        self.invalidate();
        let mask: Vec<bool> = (0..self.particles.len()).map(keep).collect();
        let stride = self.stride();
        let mut wh = Vec::with_capacity(self.wall_hist.len());
        for (k, &m) in mask.iter().enumerate() {
            if m {
                wh.extend_from_slice(&self.wall_hist[k * stride..(k + 1) * stride]);
            }
        }
        self.wall_hist = wh;
        self.x_ref = self
            .x_ref
            .iter()
            .zip(&mask)
            .filter(|(_, m)| **m)
            .map(|(x, _)| *x)
            .collect();
        self.particles.retain_mask(&mask);
        self.body_list.valid = false;
        self.pairs = PairList::default();
        self.max_radius = self.particles.radius.iter().copied().fold(0.0, f64::max);
    }

    pub fn add_wall(&mut self, shape: WallShape, friction: f64) -> Result<usize, DemError> {
        check("wall friction", friction, friction >= 0.0, "must be >= 0")?;
        if self.walls.len() >= MAX_WALLS {
            return Err(DemError::Invalid {
                name: "walls",
                value: self.walls.len() as f64 + 1.0,
                expected: "at most 8 walls",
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
        let law = self.law_pp.with_friction(friction)?;
        // Re-lay the histories with one more slot per grain.
        let old = self.stride();
        self.walls.push(Wall { shape, friction });
        self.wall_laws.push(law);
        let new = self.stride();
        if new != old {
            let n = self.particles.len();
            let mut wh = vec![DVec3::ZERO; n * new];
            for k in 0..n {
                wh[k * new..k * new + self.walls.len() - 1]
                    .copy_from_slice(&self.wall_hist[k * old..k * old + self.walls.len() - 1]);
            }
            self.wall_hist = wh;
        }
        let bw = ContactLaw::between(
            &self.body_material,
            &self.config.material,
            self.config.shear_form,
            self.config.damping,
            self.body.as_ref().map_or(friction, |b| b.friction_wall),
        )?;
        self.body_wall_laws.push(bw);
        self.body_list
            .wall_hist
            .resize(self.walls.len(), DVec3::ZERO);
        self.wall_force.resize(self.walls.len(), DVec3::ZERO);
        self.primed = false;
        Ok(self.walls.len() - 1)
    }

    /// Put the large body in the world (replacing any earlier one). `material` gives its
    /// elastic constants; its mass is `body.mass`.
    pub fn set_body(&mut self, body: Body, material: Material) -> Result<(), DemError> {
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
        let m = Material::new(material.young, material.poisson, material.density)?;
        let f = |mu| {
            ContactLaw::between(
                &m,
                &self.config.material,
                self.config.shear_form,
                self.config.damping,
                mu,
            )
        };
        self.body_law = f(body.friction_grain)?;
        self.body_wall_laws = (0..self.walls.len())
            .map(|_| f(body.friction_wall))
            .collect::<Result<_, _>>()?;
        self.body_material = m;
        self.body = Some(body);
        self.body_list = BodyList {
            wall_hist: vec![DVec3::ZERO; self.walls.len()],
            ..BodyList::default()
        };
        self.primed = false;
        Ok(())
    }

    pub fn remove_body(&mut self) {
        self.body = None;
        self.body_list = BodyList::default();
    }

    /// Change the grain-grain friction (e.g. after deposition, paper §4.1).
    pub fn set_friction(&mut self, friction: f64) -> Result<(), DemError> {
        self.law_pp = self.law_pp.with_friction(friction)?;
        self.config.friction = friction;
        Ok(())
    }

    pub fn set_wall_friction(&mut self, w: usize, friction: f64) -> Result<(), DemError> {
        if w >= self.walls.len() {
            return Err(DemError::Invalid {
                name: "wall index",
                value: w as f64,
                expected: "must name an existing wall",
            });
        }
        self.wall_laws[w] = self.wall_laws[w].with_friction(friction)?;
        self.walls[w].friction = friction;
        Ok(())
    }

    /// Change the damping A of every contact kind.
    pub fn set_damping(&mut self, damping: f64) -> Result<(), DemError> {
        self.law_pp = self.law_pp.with_damping(damping)?;
        for l in self
            .wall_laws
            .iter_mut()
            .chain(self.body_wall_laws.iter_mut())
        {
            *l = l.with_damping(damping)?;
        }
        self.body_law = self.body_law.with_damping(damping)?;
        self.config.damping = damping;
        Ok(())
    }

    /// Change the time step (e.g. between a softened settling stage and the real one).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), DemError> {
        self.config.dt = positive("dt", dt)?;
        Ok(())
    }

    /// Replace the grain material (e.g. a softened modulus while settling). Friction, damping
    /// and the shear form stay; the body keeps its own material.
    pub fn set_material(&mut self, material: Material) -> Result<(), DemError> {
        let m = Material::new(material.young, material.poisson, material.density)?;
        let c = &self.config;
        self.law_pp = ContactLaw::between(&m, &m, c.shear_form, c.damping, c.friction)?;
        for (w, wall) in self.walls.iter().enumerate() {
            self.wall_laws[w] = self.law_pp.with_friction(wall.friction)?;
        }
        self.config.material = m;
        if let Some(b) = self.body.clone() {
            let bm = self.body_material;
            self.set_body(b, bm)?;
        }
        Ok(())
    }

    /// Advance `n` steps: the bits of `n` calls of `step()`, faster. Between two of its steps
    /// nobody looks at the grains, so one pass ends a step and starts the next (second half
    /// kick, then the next first half kick and drift), instead of two passes over every grain.
    pub fn run(&mut self, n: u64) {
        self.run_watching(n, |_| {});
    }

    /// As `run`, showing `watch` the body, the walls' forces and the time at the end of each
    /// step (the grains are already on their way into the next step, so they are not shown).
    pub fn run_watching(&mut self, n: u64, mut watch: impl FnMut(&StepEnd)) {
        if n == 0 {
            return;
        }
        self.prime();
        let dt = self.config.dt;
        let mut lap = Lap::start();
        let mut moved2 = self.kick_and_drift();
        lap.lap(&mut self.counters.integrate);
        for left in (0..n).rev() {
            let reach = self.neighbours(moved2);
            lap.lap(&mut self.counters.neighbour);
            self.forces(dt, reach);
            lap.lap(&mut self.counters.forces);
            self.body_walls(dt);
            lap.lap(&mut self.counters.body);
            moved2 = if left > 0 {
                self.gather_and_kick::<true>(0.5 * dt)
            } else {
                self.gather_and_kick::<false>(0.5 * dt)
            };
            lap.lap(&mut self.counters.gather);
            self.end_step();
            watch(&StepEnd {
                time: self.time,
                body: self.body.as_ref(),
                wall_force: &self.wall_force,
            });
            if left > 0 {
                self.body_kick_and_drift();
            }
        }
    }

    /// Evaluate the forces of the current state (neighbour lists, contacts, wall forces)
    /// without advancing anything, if they are not current. `step()` does this itself.
    pub fn prime(&mut self) {
        if !self.primed {
            self.rebuild();
            // Forces at the current state, without advancing any history.
            self.forces(0.0, self.reach);
            self.body_walls(0.0);
            self.gather_and_kick::<false>(0.0);
            self.primed = true;
        }
    }

    /// One velocity-Verlet step: kick and drift, lists, forces, gather and kick (`run` of one
    /// step, whose passes are all separate).
    pub fn step(&mut self) {
        self.run(1);
    }

    /// After the drift (`moved2`: the largest squared displacement since the last rebuild):
    /// the lists rebuilt if a grain may have crossed half the skin, the body's if it has;
    /// returns how far apart the pairs to read may have been at the build.
    fn neighbours(&mut self, moved2: f64) -> f64 {
        let half_skin = 0.5 * self.config.skin;
        // Twice the largest displacement since the lists were built: how much closer any
        // listed pair can have come. Never less than at an earlier step since the build, so
        // that a pair once read is read until the next build (its state stays current).
        self.reach = self.reach.max(2.0 * moved2.sqrt());
        if moved2 > half_skin * half_skin || moved2.is_nan() {
            self.rebuild();
        } else if let Some(b) = &self.body
            && (b.pos - self.body_list.x_ref).length_squared() > half_skin * half_skin
        {
            // Only the body's springs: the grain pairs' stay where they are.
            let saved = self.save_body();
            self.build_body_list(&saved);
        }
        if self.scan_all {
            f64::INFINITY
        } else {
            self.reach
        }
    }

    fn end_step(&mut self) {
        self.time += self.config.dt;
        self.steps += 1;
        self.counters.steps += 1;
        self.counters.particle_steps += self.particles.len() as u64;
    }

    /// Where each block of grains ends; and the threads' shares of the blocks (`team`) made
    /// valid: those of the last evaluation, or equal runs when there is none for this thread
    /// count.
    fn block_ends(&mut self) -> Vec<usize> {
        let n = self.particles.len();
        let nb = self.pairs.class_end.len();
        let threads = rayon::current_num_threads();
        if self.shares.len() != threads || self.shares.last().map(|r| r.end) != Some(nb) {
            self.shares = team::shares(&vec![1; nb], threads);
        }
        let bs = self.pairs.block.max(1);
        // The list is rebuilt whenever grains come or go (`prime`), so its blocks cover them.
        assert_eq!(nb, n.div_ceil(bs), "blocks of the pair list out of date");
        (0..nb).map(|b| ((b + 1) * bs).min(n)).collect()
    }

    /// First half kick and drift; returns the largest squared displacement since the last
    /// rebuild.
    fn kick_and_drift(&mut self) -> f64 {
        let dt = self.config.dt;
        let h = 0.5 * dt;
        // Block by block, each thread mostly its own (`team`). The largest displacement does
        // not depend on who did which block.
        let ends = self.block_ends();
        let p = &mut self.particles;
        let parts: Vec<_> = team::split_mut(&mut p.pos, &ends)
            .into_iter()
            .zip(team::split_mut(&mut p.vel, &ends))
            .zip(team::split_mut(&mut p.omega, &ends))
            .zip(team::split(&p.force, &ends))
            .zip(team::split(&p.torque, &ends))
            .zip(team::split(&p.inv_mass, &ends))
            .zip(team::split(&p.inv_inertia, &ends))
            .zip(team::split(&self.x_ref, &ends))
            .map(|(((((((x, v), w), f), t), im), ii), xr)| (x, v, w, f, t, im, ii, xr))
            .collect();
        let moved = team::for_each_block(&self.shares, parts, |(x, v, w, f, t, im, ii, xr)| {
            let mut m = 0.0f64;
            for k in 0..x.len() {
                let d2 = block::kick_drift(
                    h, dt, im[k], ii[k], f[k], t[k], &mut v[k], &mut w[k], &mut x[k], xr[k],
                );
                m = block::farther(m, d2);
            }
            m
        })
        .into_iter()
        .fold(0.0f64, block::farther);
        self.body_kick_and_drift();
        moved
    }

    fn body_kick_and_drift(&mut self) {
        let dt = self.config.dt;
        let h = 0.5 * dt;
        if let Some(b) = &mut self.body {
            let (m, i) = (b.mass, b.inertia());
            b.vel += (h / m) * b.force;
            b.omega += (h / i) * b.torque;
            b.pos += dt * b.vel;
        }
    }

    /// Sort the grains by cell, rebuild the pair list (carrying histories over) and the
    /// body's list.
    fn rebuild(&mut self) {
        // Grains added, removed or edited since the last list: their histories by stable id.
        let pending = self.pending.take();
        let body_saved = match &pending {
            Some(s) => s.body.clone(),
            None => self.save_body(),
        };
        let n = self.particles.len();
        let grid = Grid::new(
            &self.particles.pos,
            2.0 * self.max_radius + self.config.skin,
        );
        let key: Vec<u64> = self
            .particles
            .pos
            .par_iter()
            .map(|&x| grid.morton(x))
            .collect();
        let mut perm: Vec<u32> = (0..n as u32).collect();
        // Stable sort: the order within a cell is the previous order, so the result is unique.
        perm.par_sort_by_key(|&k| key[k as usize]);
        self.particles.permute(&perm);
        let stride = self.stride();
        let mut wh = vec![DVec3::ZERO; self.wall_hist.len()];
        let old_wh = &self.wall_hist;
        wh.par_chunks_mut(stride)
            .zip(&perm)
            .for_each(|(h, &p)| h.copy_from_slice(&old_wh[p as usize * stride..][..stride]));
        self.wall_hist = wh;
        let cell: Vec<u32> = self
            .particles
            .pos
            .par_iter()
            .map(|&x| grid.index(x))
            .collect();
        let mut old = std::mem::take(&mut self.pairs);
        let same_grains = old.fwd_start.len() == n + 1;
        old.keep_for_carry();
        let carry = match &pending {
            Some(s) => Carry::Keyed(&s.pairs),
            None if same_grains => Carry::Reordered {
                old: &old,
                old_of_new: &perm,
            },
            None => Carry::Keyed(&Vec::new()),
        };
        self.pairs.build(
            &grid,
            &cell,
            &self.particles.pos,
            &self.particles.radius,
            &self.particles.id,
            self.config.skin,
            carry,
        );
        drop(old);
        // A fresh vector: exact capacity, whatever the pushes before the first rebuild left.
        self.x_ref = self.particles.pos.clone();
        self.reach = 0.0;
        // Until the next rebuild no grain moves skin/2, so a grain farther than a skin from
        // every wall cannot touch one.
        let (walls, skin, p) = (&self.walls, self.config.skin, &self.particles);
        self.near_wall = (0..n)
            .into_par_iter()
            .map(|k| {
                walls
                    .iter()
                    .any(|w| w.shape.touch(p.pos[k], p.radius[k] + skin).is_some())
                    as u8
            })
            .collect();
        self.build_body_list(&body_saved);
        self.counters.rebuilds += 1;
    }

    fn build_body_list(&mut self, saved: &[(u32, DVec3)]) {
        let Some(b) = &self.body else {
            return;
        };
        let (xb, rb, skin) = (b.pos, b.radius, self.config.skin);
        let p = &self.particles;
        // A scan of all grains, done only when the body has moved skin/2 or the grains were
        // reordered: a few tens of ns per grain every ~50 steps, cheaper than a cell query of
        // a sphere ten grains wide.
        self.body_list.idx = (0..p.len() as u32)
            .into_par_iter()
            .filter(|&k| {
                let reach = rb + p.radius[k as usize] + skin;
                (p.pos[k as usize] - xb).length_squared() < reach * reach
            })
            .collect();
        self.body_list.hist = self
            .body_list
            .idx
            .iter()
            .map(|&k| {
                let id = p.id[k as usize];
                saved
                    .binary_search_by_key(&id, |e| e.0)
                    .map_or(DVec3::ZERO, |s| saved[s].1)
            })
            .collect();
        self.body_list.x_ref = xb;
        self.body_list.valid = true;
    }

    /// Every contact force on the grains: per block of grains (see `PairList`), gravity, the
    /// walls and the body first, then the grain pairs that could touch after displacements of
    /// at most `reach` / 2 since the lists were built; the body's and the walls' totals.
    fn forces(&mut self, hist_dt: f64, reach: f64) {
        let at = self.force_setup(reach);
        let stride = self.stride();
        let record = !self.pairs.out.is_empty();
        let ctx = forces_of!(self, hist_dt);
        // One work item per block: its slices of everything it writes.
        let mut items = Vec::with_capacity(at.len());
        {
            let (mut acc, mut hist, mut state, mut touching) = (
                &mut self.pairs.acc[..],
                &mut self.pairs.hist[..],
                &mut self.pairs.state[..],
                &mut self.pairs.touching[..],
            );
            let mut out = &mut self.pairs.out[..];
            let mut wall_hist = &mut self.wall_hist[..];
            let mut body_hist = &mut self.body_list.hist[..];
            fn take<'a, T>(s: &mut &'a mut [T], len: usize) -> &'a mut [T] {
                let (head, rest) = std::mem::take(s).split_at_mut(len);
                *s = rest;
                head
            }
            for &a in &at {
                let m = a.k1 - a.k0;
                items.push(block::Item {
                    at: a,
                    acc: take(&mut acc, a.r1 - a.r0),
                    hist: take(&mut hist, m),
                    state: take(&mut state, m),
                    touching: take(&mut touching, m + TOUCH_SLACK),
                    out: if record { take(&mut out, m) } else { &mut [] },
                    wall_hist: take(&mut wall_hist, (a.g1 - a.g0) * stride),
                    body_hist: take(&mut body_hist, a.m1 - a.m0),
                });
            }
        }
        // This evaluation's work per block decides the next step's shares (`team`).
        let weights: Vec<u64> = at.iter().map(block::Bounds::weight).collect();
        let shares = team::shares(&weights, rayon::current_num_threads());
        let partial = team::for_each_block(&shares, items, |it| ctx.block(it));
        self.shares = shares;
        self.take_partials(&partial);
    }

    /// The force pass's scratch sized, and each block's bounds for pairs read up to `reach`.
    fn force_setup(&mut self, reach: f64) -> Vec<block::Bounds> {
        let n = self.particles.len();
        let pl = &mut self.pairs;
        let regions = *pl.region_start.last().unwrap_or(&0) as usize;
        if pl.acc.len() != regions {
            // A world read back from a checkpoint: the scratch is not stored.
            pl.acc = vec![Acc::default(); regions];
            pl.touching = vec![0; pl.len() + TOUCH_SLACK * (pl.region_start.len() - 1)];
        }
        if self.record_pair_forces {
            pl.out.resize(pl.len(), PairOut::default());
        } else {
            pl.out = Vec::new();
        }
        let scans: Vec<usize> = (0..pl.class_end.len())
            .map(|b| pl.scan_end(b, reach))
            .collect();
        let body_idx: &[u32] = if self.body.is_some() {
            &self.body_list.idx
        } else {
            &[]
        };
        block::Bounds::all(pl, n, body_idx, &scans)
    }

    /// The walls' and the body's totals from the blocks' parts, in block order.
    fn take_partials(&mut self, partial: &[block::Partial]) {
        let g = self.config.gravity;
        for w in 0..self.walls.len() {
            self.wall_force[w] = partial.iter().fold(DVec3::ZERO, |s, a| s + a.0[w]);
        }
        if let Some(b) = &mut self.body {
            b.force = b.mass * g + partial.iter().fold(DVec3::ZERO, |s, a| s + a.1);
            b.torque = partial.iter().fold(DVec3::ZERO, |s, a| s + a.2);
        }
    }

    /// The body's wall contacts, added to its force and to the walls'.
    fn body_walls(&mut self, hist_dt: f64) {
        let Some(b) = &mut self.body else {
            return;
        };
        let (xb, vb, wb, rb) = (b.pos, b.vel, b.omega, b.radius);
        for (wi, wall) in self.walls.iter().enumerate() {
            let h = &mut self.body_list.wall_hist[wi];
            match wall.shape.touch(xb, rb) {
                Some((delta, n)) => {
                    let v_rel = vb + (rb * wb).cross(n);
                    let c = hertz_mindlin(
                        &self.body_wall_laws[wi],
                        rb.sqrt(),
                        delta,
                        n,
                        v_rel,
                        h,
                        hist_dt,
                    );
                    b.force += c.force;
                    b.torque += rb * c.lever;
                    self.wall_force[wi] -= c.force;
                }
                None => *h = DVec3::ZERO,
            }
        }
    }

    /// Each grain's sum from its block, plus its pairs' slots from earlier blocks (in pair
    /// order); then the second half kick. With `DRIFT`, also the grains' first half kick and
    /// drift of the next step (as `kick_and_drift`, whose result it returns; else 0); the
    /// body's is left to the caller.
    fn gather_and_kick<const DRIFT: bool>(&mut self, kick: f64) -> f64 {
        // Block by block, each thread mostly those it summed (`team`).
        let ends = self.block_ends();
        let kicks = self.kicks(kick);
        let acc = block::Slots::new(&mut self.pairs.acc);
        let pl = &self.pairs;
        let p = &mut self.particles;
        let parts: Vec<_> = team::split_mut(&mut p.vel, &ends)
            .into_iter()
            .zip(team::split_mut(&mut p.omega, &ends))
            .zip(team::split_mut(&mut p.force, &ends))
            .zip(team::split_mut(&mut p.torque, &ends))
            .zip(team::split_mut(&mut p.pos, &ends))
            .zip(team::split(&self.x_ref, &ends))
            .enumerate()
            .collect();
        let (inv_mass, inv_inertia) = (&p.inv_mass, &p.inv_inertia);
        let base: Vec<usize> = std::iter::once(0).chain(ends.iter().copied()).collect();
        let moved =
            team::for_each_block(&self.shares, parts, |(b, (((((v, w), f), t), x), xr))| {
                block::gather::<DRIFT>(
                    pl,
                    acc,
                    b,
                    base[b],
                    kicks,
                    (v, w, f, t),
                    (x, xr),
                    inv_mass,
                    inv_inertia,
                )
            })
            .into_iter()
            .fold(0.0f64, block::farther);
        self.body_kick(kick);
        moved
    }

    fn kicks(&self, kick: f64) -> block::Kicks {
        let dt = self.config.dt;
        block::Kicks {
            kick,
            h: 0.5 * dt,
            dt,
        }
    }

    /// The body's second half kick.
    fn body_kick(&mut self, kick: f64) {
        if let Some(b) = &mut self.body {
            let (m, i) = (b.mass, b.inertia());
            b.vel += (kick / m) * b.force;
            b.omega += (kick / i) * b.torque;
        }
    }

    /// Check the state: every value finite, no grain through a wall, no overlap above
    /// `max_overlap` times the smaller radius. A failure names the grain and the likely cause.
    /// O(grains + listed pairs): call it every few hundred steps, not every step.
    pub fn health(&self, max_overlap: f64) -> Result<(), Divergence> {
        let p = &self.particles;
        let dt = self.config.dt;
        let hint = format!(
            "likely cause: a time step (dt = {dt:.3e} s) too large for the stiffness, or grains that started overlapping"
        );
        let fail = |k: Option<usize>, pos: DVec3, cause: String| Divergence {
            step: self.steps,
            time: self.time,
            id: k.map(|k| p.id[k]),
            position: pos,
            cause: format!("{cause}; {hint}"),
        };
        for k in 0..p.len() {
            let (x, r) = (p.pos[k], p.radius[k]);
            if !(x.is_finite() && p.vel[k].is_finite() && p.omega[k].is_finite()) {
                return Err(fail(
                    Some(k),
                    x,
                    "position or velocity is not finite (NaN or inf)".into(),
                ));
            }
            for (w, wall) in self.walls.iter().enumerate() {
                let through = match wall.shape {
                    WallShape::Plane { point, normal } => (x - point).dot(normal) < -r,
                    WallShape::CylinderInside {
                        x: cx,
                        y: cy,
                        radius,
                    } => (x.x - cx).hypot(x.y - cy) > radius + r,
                };
                if through {
                    return Err(fail(Some(k), x, format!("passed through wall {w}")));
                }
                if let Some((delta, _)) = wall.shape.touch(x, r)
                    && delta > max_overlap * r
                {
                    return Err(fail(
                        Some(k),
                        x,
                        format!(
                            "overlaps wall {w} by {:.1} % of its radius",
                            100.0 * delta / r
                        ),
                    ));
                }
            }
        }
        let pl = &self.pairs;
        for k in 0..pl.len() {
            let (a, b) = (pl.i[k] as usize, pl.j[k] as usize);
            let (ra, rb) = (p.radius[a], p.radius[b]);
            let delta = ra + rb - (p.pos[b] - p.pos[a]).length();
            if delta > max_overlap * ra.min(rb) {
                let cause = format!(
                    "overlaps grain {} by {:.1} % of the smaller radius",
                    p.id[b],
                    100.0 * delta / ra.min(rb)
                );
                return Err(fail(Some(a), p.pos[a], cause));
            }
        }
        if let Some(b) = &self.body {
            if !(b.pos.is_finite() && b.vel.is_finite() && b.omega.is_finite()) {
                return Err(fail(
                    None,
                    b.pos,
                    "position or velocity is not finite (NaN or inf)".into(),
                ));
            }
            for &k in &self.body_list.idx {
                let k = k as usize;
                let delta = p.radius[k] + b.radius - (b.pos - p.pos[k]).length();
                if delta > max_overlap * p.radius[k] {
                    let cause = format!(
                        "overlaps the body by {:.1} % of its radius",
                        100.0 * delta / p.radius[k]
                    );
                    return Err(fail(Some(k), p.pos[k], cause));
                }
            }
        }
        Ok(())
    }

    /// Kinetic energy of the grains and the body (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.particles.kinetic_energy() + self.body.as_ref().map_or(0.0, Body::kinetic_energy)
    }

    /// Gravitational potential energy -m g . x of the grains and the body (J).
    pub fn potential_energy(&self) -> f64 {
        let g = self.config.gravity;
        let p = &self.particles;
        let grains: f64 = (0..p.len()).map(|k| -p.mass[k] * g.dot(p.pos[k])).sum();
        grains + self.body.as_ref().map_or(0.0, |b| -b.mass * g.dot(b.pos))
    }

    /// Elastic energy stored in all contacts (J), from the current positions and histories.
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for k in 0..self.pairs.len() {
            let (a, b) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            let (ra, rb) = (p.radius[a], p.radius[b]);
            let delta = ra + rb - (p.pos[b] - p.pos[a]).length();
            // A pair apart holds a stale history (see `PairList::state`).
            let h = if self.pairs.state[k] & 1 != 0 {
                self.pairs.hist[k]
            } else {
                DVec3::ZERO
            };
            e += contact_energy(&self.law_pp, (ra * rb / (ra + rb)).sqrt(), delta, h);
        }
        let stride = self.stride();
        for k in 0..p.len() {
            for (w, wall) in self.walls.iter().enumerate() {
                if let Some((delta, _)) = wall.shape.touch(p.pos[k], p.radius[k]) {
                    e += contact_energy(
                        &self.wall_laws[w],
                        p.radius[k].sqrt(),
                        delta,
                        self.wall_hist[k * stride + w],
                    );
                }
            }
        }
        if let Some(b) = &self.body {
            for (m, &k) in self.body_list.idx.iter().enumerate() {
                let k = k as usize;
                let ra = p.radius[k];
                let delta = ra + b.radius - (b.pos - p.pos[k]).length();
                e += contact_energy(
                    &self.body_law,
                    (ra * b.radius / (ra + b.radius)).sqrt(),
                    delta,
                    self.body_list.hist[m],
                );
            }
            for (w, wall) in self.walls.iter().enumerate() {
                if let Some((delta, _)) = wall.shape.touch(b.pos, b.radius) {
                    e += contact_energy(
                        &self.body_wall_laws[w],
                        b.radius.sqrt(),
                        delta,
                        self.body_list.wall_hist[w],
                    );
                }
            }
        }
        e
    }

    /// Read every listed pair at each step, instead of only those that could touch given how
    /// far the grains have moved since the list was built. Results are the same either way
    /// (a test checks it); this is for that test.
    #[doc(hidden)]
    pub fn set_scan_all(&mut self, on: bool) {
        self.scan_all = on;
    }

    /// Keep every grain pair's force at each evaluation from the next one on, so that
    /// `contacts()` and `pair_contacts()` give them exactly (costs some speed: the pair pass
    /// then writes 48 bytes per contact). Off, they are evaluated again from the state.
    pub fn set_record_pair_forces(&mut self, on: bool) {
        self.record_pair_forces = on;
    }

    /// The force of listed pair k at the last evaluation: recorded, or else evaluated again
    /// from the state (its spring as stored, no new slip; the damping then uses the velocities
    /// after the final half kick, a difference of order dt in the damping term only).
    fn pair_force(&self, k: usize) -> ContactForce {
        let p = &self.particles;
        let pl = &self.pairs;
        let (a, b) = (pl.i[k] as usize, pl.j[k] as usize);
        let d = p.pos[b] - p.pos[a];
        let n = d.normalize_or_zero();
        if pl.out.len() == pl.len() {
            let o = pl.out[k];
            return ContactForce {
                force: o.force,
                lever: o.lever,
                normal: (-o.force.dot(n)).max(0.0),
            };
        }
        let (ra, rb) = (p.radius[a], p.radius[b]);
        let v_rel = p.vel[a] - p.vel[b] + (ra * p.omega[a] + rb * p.omega[b]).cross(n);
        let mut h = pl.hist[k];
        hertz_mindlin(
            &self.law_pp,
            pl.sqrt_r_star[k],
            ra + rb - d.length(),
            n,
            v_rel,
            &mut h,
            0.0,
        )
    }

    /// Every grain-grain contact now in touch: (id_a, id_b, force on a), as of the last
    /// evaluation (see `set_record_pair_forces`).
    pub fn pair_contacts(&self) -> Vec<(u32, u32, ContactForce)> {
        let p = &self.particles;
        let pl = &self.pairs;
        (0..pl.len())
            .filter(|&k| pl.state[k] & 1 != 0)
            .map(|k| {
                let (a, b) = (pl.i[k] as usize, pl.j[k] as usize);
                (p.id[a], p.id[b], self.pair_force(k))
            })
            .collect()
    }

    /// Every contact in touch: grain-grain (the forces of the last evaluation, exactly, when
    /// recorded: `set_record_pair_forces`), grain-wall, grain-body and body-wall. The others
    /// are evaluated again from the state (their tangential springs as stored, no new slip),
    /// so their damping uses the velocities after the step's final half kick rather than the
    /// mid-step ones: a difference of order dt in the damping term only.
    pub fn contacts(&self) -> Vec<Contact> {
        let p = &self.particles;
        let pl = &self.pairs;
        let split = |f: DVec3, n: DVec3| {
            let fn_ = f.dot(n);
            ((-fn_).max(0.0), f - fn_ * n)
        };
        let mut out = Vec::new();
        for k in 0..pl.len() {
            if pl.state[k] & 1 == 0 {
                continue;
            }
            let (a, b) = (pl.i[k] as usize, pl.j[k] as usize);
            let d = p.pos[b] - p.pos[a];
            let dist = d.length();
            let n = d / dist;
            let delta = p.radius[a] + p.radius[b] - dist;
            let (f_n, f_t) = split(self.pair_force(k).force, n);
            out.push(Contact {
                a: Some(p.id[a]),
                b: Partner::Grain(p.id[b]),
                point: p.pos[a] + (p.radius[a] - 0.5 * delta) * n,
                normal: n,
                normal_force: f_n,
                tangential_force: f_t,
                overlap: delta,
            });
        }
        let stride = self.stride();
        for k in 0..p.len() {
            for (wi, wall) in self.walls.iter().enumerate() {
                if let Some((delta, n)) = wall.shape.touch(p.pos[k], p.radius[k]) {
                    let r = p.radius[k];
                    let v_rel = p.vel[k] + (r * p.omega[k]).cross(n);
                    let mut h = self.wall_hist[k * stride + wi];
                    let c =
                        hertz_mindlin(&self.wall_laws[wi], r.sqrt(), delta, n, v_rel, &mut h, 0.0);
                    let (f_n, f_t) = split(c.force, n);
                    out.push(Contact {
                        a: Some(p.id[k]),
                        b: Partner::Wall(wi as u32),
                        point: p.pos[k] + (r - 0.5 * delta) * n,
                        normal: n,
                        normal_force: f_n,
                        tangential_force: f_t,
                        overlap: delta,
                    });
                }
            }
        }
        if let Some(b) = &self.body {
            let bl = &self.body_list;
            for (m, &k) in bl.idx.iter().enumerate() {
                let k = k as usize;
                let ra = p.radius[k];
                let d = b.pos - p.pos[k];
                let dist = d.length();
                let sum = ra + b.radius;
                if dist >= sum {
                    continue;
                }
                let n = d / dist;
                let v_rel = p.vel[k] - b.vel + (ra * p.omega[k] + b.radius * b.omega).cross(n);
                let mut h = bl.hist[m];
                let sr = (ra * b.radius / sum).sqrt();
                let c = hertz_mindlin(&self.body_law, sr, sum - dist, n, v_rel, &mut h, 0.0);
                let (f_n, f_t) = split(c.force, n);
                out.push(Contact {
                    a: Some(p.id[k]),
                    b: Partner::Body,
                    point: p.pos[k] + (ra - 0.5 * (sum - dist)) * n,
                    normal: n,
                    normal_force: f_n,
                    tangential_force: f_t,
                    overlap: sum - dist,
                });
            }
            for (wi, wall) in self.walls.iter().enumerate() {
                if let Some((delta, n)) = wall.shape.touch(b.pos, b.radius) {
                    let v_rel = b.vel + (b.radius * b.omega).cross(n);
                    let mut h = bl.wall_hist[wi];
                    let c = hertz_mindlin(
                        &self.body_wall_laws[wi],
                        b.radius.sqrt(),
                        delta,
                        n,
                        v_rel,
                        &mut h,
                        0.0,
                    );
                    let (f_n, f_t) = split(c.force, n);
                    out.push(Contact {
                        a: None,
                        b: Partner::Wall(wi as u32),
                        point: b.pos + (b.radius - 0.5 * delta) * n,
                        normal: n,
                        normal_force: f_n,
                        tangential_force: f_t,
                        overlap: delta,
                    });
                }
            }
        }
        out
    }

    /// The tangential histories of every grain-grain and grain-wall contact.
    pub fn histories(&self) -> Histories {
        let saved = self.pending.clone().unwrap_or_else(|| self.save());
        let stride = self.stride();
        let mut walls = Vec::new();
        for (k, &id) in self.particles.id.iter().enumerate() {
            for w in 0..self.walls.len() {
                let h = self.wall_hist[k * stride + w];
                if h != DVec3::ZERO {
                    walls.push((id, w as u32, h));
                }
            }
        }
        walls.sort_unstable_by_key(|e| (e.0, e.1));
        Histories {
            pairs: saved.pairs,
            walls,
        }
    }

    /// Restore histories saved by `histories()` (ids as in this world), in place of the ones
    /// it holds. Takes effect at the next step or `prime()`.
    pub fn set_histories(&mut self, h: &Histories) {
        self.invalidate();
        let mut pairs = h.pairs.clone();
        pairs.sort_unstable_by_key(|e| e.0);
        if let Some(p) = &mut self.pending {
            p.pairs = pairs;
        }
        let stride = self.stride();
        let mut index: Vec<(u32, usize)> = self
            .particles
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        index.sort_unstable();
        self.wall_hist.iter_mut().for_each(|x| *x = DVec3::ZERO);
        for &(id, w, hist) in &h.walls {
            if let Ok(i) = index.binary_search_by_key(&id, |e| e.0)
                && (w as usize) < self.walls.len()
            {
                self.wall_hist[index[i].1 * stride + w as usize] = hist;
            }
        }
        self.pairs = PairList::default();
    }

    /// Number of listed pairs touching at the last evaluation.
    pub fn touching_pairs(&self) -> usize {
        self.pairs.state.iter().filter(|&&s| s & 1 != 0).count()
    }

    /// Number of listed pairs (touching or within the skin).
    pub fn listed_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Approximate heap use of the world (bytes).
    pub fn memory_bytes(&self) -> usize {
        let p = &self.particles;
        let n = p.len();
        n * (5 * 24 + 4 * 8 + 4)
            + self.x_ref.capacity() * 24
            + self.wall_hist.capacity() * 24
            + self.pairs.i.capacity() * 8
            + self.pairs.state.capacity()
            + self.pairs.sqrt_r_star.capacity() * 8
            + self.pairs.hist.capacity() * 24
            + self.pairs.out.capacity() * std::mem::size_of::<PairOut>()
            + self.pairs.acc.capacity() * std::mem::size_of::<Acc>()
            + (self.pairs.target.capacity() + self.pairs.touching.capacity()) * 4
            + (self.pairs.cross.capacity() + self.pairs.region_start.capacity()) * 4
            + (self.pairs.fwd_start.capacity() + self.pairs.cross_start.capacity()) * 4
    }
}
