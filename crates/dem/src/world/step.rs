//! The step, as its list of stages (`World::run_watching`), each timed by its counter.

use super::World;
use crate::contact::law::Losses;
use crate::counters::Lap;
use crate::mesh::{SLOTS, contacts};
use crate::neighbor::{Acc, PairOut};
use crate::parallel::team;
use crate::pipeline::block::TOUCH_SLACK;
use crate::pipeline::forces::{self, BodyNow, Bounds, Item, MeshView, Partial, torque_on_a};
use crate::pipeline::gather::{self, Kicks, Slots};
use crate::state::body::Body;
use glam::DVec3;

/// The end of a step as `World::run_watching` shows it.
pub struct StepEnd<'a> {
    /// The time after the step (s).
    pub time: f64,
    pub body: Option<&'a Body>,
    /// Force received by each wall in the step (N), then by each mesh.
    pub wall_force: &'a [DVec3],
    /// Torque about the origin received by each mesh (after the walls' zeros; N m).
    pub wall_torque: &'a [DVec3],
}

impl World {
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
        let dt = self.state.config.dt;
        let mut lap = Lap::start();
        let mut moved2 = self.kick_and_drift();
        lap.lap(&mut self.counters.integrate);
        for left in (0..n).rev() {
            let reach = self.neighbours(moved2);
            lap.lap(&mut self.counters.neighbour);
            self.forces(dt, reach);
            lap.lap(&mut self.counters.forces);
            self.body_walls(dt);
            self.moving_walls_work(dt);
            lap.lap(&mut self.counters.body);
            moved2 = if left > 0 {
                self.gather_and_kick::<true>(0.5 * dt)
            } else {
                self.gather_and_kick::<false>(0.5 * dt)
            };
            lap.lap(&mut self.counters.gather);
            self.end_step();
            watch(&StepEnd {
                time: self.state.time,
                body: self.state.body.as_ref(),
                wall_force: &self.state.wall_force,
                wall_torque: &self.state.wall_torque,
            });
            if left > 0 {
                self.body_kick_and_drift();
            }
        }
    }

    /// Evaluate the forces of the current state (neighbour lists, contacts, wall forces)
    /// without advancing anything, if they are not current. `step()` does this itself.
    pub fn prime(&mut self) {
        if !self.state.primed {
            self.rebuild();
            // Forces at the current state, without advancing any spring.
            self.forces(0.0, self.state.reach);
            self.body_walls(0.0);
            self.gather_and_kick::<false>(0.0);
            self.state.primed = true;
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
        let half_skin = 0.5 * self.state.config.skin;
        // Twice the largest displacement since the lists were built: how much closer any
        // listed pair can have come. Never less than at an earlier step since the build, so
        // that a pair once read is read until the next build (its state stays current).
        self.state.reach = self.state.reach.max(2.0 * moved2.sqrt());
        // A moving mesh's triangles near each grain hold while no grain and mesh have closed
        // a skin between them since the lists were built.
        let meshes_close = self.state.mesh_moved > 0.0
            && moved2.sqrt() + self.state.mesh_moved > self.state.config.skin;
        if moved2 > half_skin * half_skin || moved2.is_nan() || meshes_close {
            self.rebuild();
        } else if let Some(b) = &self.state.body
            && (b.pos - self.state.body_list.x_ref).length_squared() > half_skin * half_skin
        {
            // Only the body's springs: the grain pairs' stay where they are.
            let saved = self.save_body();
            self.build_body_list(&saved);
        }
        if self.options.scan_all {
            f64::INFINITY
        } else {
            self.state.reach
        }
    }

    fn end_step(&mut self) {
        self.state.time += self.state.config.dt;
        self.state.steps += 1;
        self.counters.steps += 1;
        self.counters.particle_steps += self.state.particles.len() as u64;
    }

    /// Where each block of grains ends; and the threads' shares of the blocks (`team`) made
    /// valid: those of the last evaluation, or equal runs when there is none for this thread
    /// count.
    fn block_ends(&mut self) -> Vec<usize> {
        let n = self.state.particles.len();
        let nb = self.state.pairs.blocks();
        let threads = rayon::current_num_threads();
        let shares = &mut self.work.shares;
        if shares.len() != threads || shares.last().map(|r| r.end) != Some(nb) {
            *shares = team::shares(&vec![1; nb], threads);
        }
        let bs = self.state.pairs.view().block.max(1);
        // The list is rebuilt whenever grains come or go (`prime`), so its blocks cover them.
        assert_eq!(nb, n.div_ceil(bs), "blocks of the pair list out of date");
        (0..nb).map(|b| ((b + 1) * bs).min(n)).collect()
    }

    /// First half kick and drift; returns the largest squared displacement since the last
    /// rebuild.
    fn kick_and_drift(&mut self) -> f64 {
        let dt = self.state.config.dt;
        let h = 0.5 * dt;
        // Block by block, each thread mostly its own (`team`). The largest displacement does
        // not depend on who did which block.
        let ends = self.block_ends();
        let p = &mut self.state.particles;
        let parts: Vec<_> = team::split_mut(&mut p.pos, &ends)
            .into_iter()
            .zip(team::split_mut(&mut p.vel, &ends))
            .zip(team::split_mut(&mut p.omega, &ends))
            .zip(team::split(&p.force, &ends))
            .zip(team::split(&p.torque, &ends))
            .zip(team::split(&p.inv_mass, &ends))
            .zip(team::split(&p.inv_inertia, &ends))
            .zip(team::split(&self.state.x_ref, &ends))
            .map(|(((((((x, v), w), f), t), im), ii), xr)| (x, v, w, f, t, im, ii, xr))
            .collect();
        let mode = self.options.parallel.effective();
        let moved = team::for_each_block(
            mode,
            &self.work.shares,
            parts,
            |(x, v, w, f, t, im, ii, xr)| {
                let mut m = 0.0f64;
                for k in 0..x.len() {
                    let d2 = gather::kick_drift(
                        h, dt, im[k], ii[k], f[k], t[k], &mut v[k], &mut w[k], &mut x[k], xr[k],
                    );
                    m = gather::farther(m, d2);
                }
                m
            },
        )
        .into_iter()
        .fold(0.0f64, gather::farther);
        self.body_kick_and_drift();
        moved
    }

    /// The body's half kick and drift, and the moving meshes' drift.
    fn body_kick_and_drift(&mut self) {
        self.move_meshes();
        let dt = self.state.config.dt;
        let h = 0.5 * dt;
        let own = self.body_mesh();
        if let Some(b) = &mut self.state.body {
            b.kick(h);
            b.drift(dt);
            // A mesh body's surface where it is now; the lists hold while no grain and the
            // surface have closed a skin (`neighbours`): its points move at most this far.
            if let (Some(m), Some(s)) = (own, &b.shape) {
                self.state.meshes[m]
                    .mesh
                    .pose_from(&s.local, b.orientation, b.pos);
                let reach = b.vel.length() + b.omega.length() * b.radius;
                self.state.mesh_moved += reach * dt;
            }
        }
    }

    /// The work the moving meshes do on the grains and the body over a step of `dt`, into the
    /// ledger where the budget is summed: the force they exert (less the force they receive)
    /// along their velocity.
    fn moving_walls_work(&mut self, dt: f64) {
        if !self.options.energy_budget {
            return;
        }
        let walls = self.state.walls.len();
        let power: f64 = (self.state.meshes.iter().enumerate())
            .filter(|(_, m)| m.velocity != DVec3::ZERO && !m.of_body)
            .map(|(m, mw)| -self.state.wall_force[walls + m].dot(mw.velocity))
            .sum();
        self.state.ledger.add_moving_walls(dt * power);
    }

    /// Each mesh with a velocity moved by it over a step (its bins with it).
    fn move_meshes(&mut self) {
        let dt = self.state.config.dt;
        let mut fastest = 0.0f64;
        for (m, mw) in self.state.meshes.iter_mut().enumerate() {
            if mw.velocity != DVec3::ZERO && !mw.of_body {
                let d = dt * mw.velocity;
                mw.mesh.translated(d);
                if let Some(near) = self.derived.meshes.get_mut(m) {
                    near.bins.translate(d);
                }
                fastest = fastest.max(mw.velocity.length());
            }
        }
        self.state.mesh_moved += fastest * dt;
    }

    /// Every contact force on the grains: per block of grains (see `PairList`), gravity, the
    /// walls and the body first, then the grain pairs that could touch after displacements of
    /// at most `reach` / 2 since the lists were built; the body's and the walls' totals.
    fn forces(&mut self, hist_dt: f64, reach: f64) {
        if !self.valid {
            // A world read back: the kernels' unchecked accesses rest on this check.
            if let Err(e) = self.validate() {
                panic!("{e} (call World::validate after reading a world back)");
            }
        }
        let at = self.force_setup(reach);
        let stride = self.stride();
        let record = !self.work.out.is_empty();
        let rolling = self.model_slots();
        let p = &self.state.particles;
        let body = self.state.body.as_ref();
        let meshes: Vec<MeshView> = (self.state.meshes.iter())
            .zip(&self.derived.meshes)
            .enumerate()
            .map(|(m, (mw, near))| MeshView {
                mesh: &mw.mesh,
                start: &near.start,
                tris: &near.tris,
                slot: self.mesh_slot(m),
                surface: self.state.walls.len() + m,
                smooth_cos: mw.smooth_cos(),
                match_cos: mw.match_cos(),
                velocity: mw.velocity,
                body: body.filter(|_| mw.of_body).map(|b| forces::MeshBody {
                    centre: b.pos,
                    vel: b.vel,
                    omega: b.omega,
                    mass: b.mass,
                }),
            })
            .collect();
        let (list, springs) = self.state.pairs.view_and_springs();
        let ctx = forces::Forces {
            law: &self.derived.laws.grain,
            precision: self.state.config.precision,
            hist_dt,
            losses: self.options.energy_budget,
            gravity: self.state.config.gravity,
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
            mass: &p.mass,
            walls: &self.state.walls,
            wall_laws: &self.derived.laws.wall,
            stride,
            near_wall: &self.derived.near_wall,
            body: self.state.body.as_ref().map(|b| BodyNow {
                pos: b.pos,
                vel: b.vel,
                omega: b.omega,
                radius: b.radius,
                mass: b.mass,
            }),
            body_law: &self.derived.laws.body_grain,
            body_idx: &self.state.body_list.idx,
            list,
            meshes: &meshes,
        };
        // One work item per block: its slices of everything it writes.
        let mut items = Vec::with_capacity(at.len());
        {
            let w = &mut self.work;
            let (mut acc, mut touching) = (&mut w.acc[..], &mut w.touching[..]);
            let (mut hist, mut state) = (&mut springs.hist[..], &mut springs.state[..]);
            let mut roll = &mut springs.roll[..];
            let mut out = &mut w.out[..];
            let mut wall_hist = &mut self.state.wall_hist[..];
            let mut wall_roll = &mut self.state.wall_roll[..];
            let mut wall_key = &mut self.state.wall_key[..];
            let mut body_hist = &mut self.state.body_list.hist[..];
            let mut body_roll = &mut self.state.body_list.roll[..];
            fn take<'a, T>(s: &mut &'a mut [T], len: usize) -> &'a mut [T] {
                let (head, rest) = std::mem::take(s).split_at_mut(len);
                *s = rest;
                head
            }
            fn take_if<'a, T>(on: bool, s: &mut &'a mut [T], len: usize) -> &'a mut [T] {
                if on { take(s, len) } else { &mut [] }
            }
            let body_rolling = !body_roll.is_empty();
            for &a in &at {
                let m = a.k1 - a.k0;
                let own = a.g1 - a.g0;
                items.push(Item {
                    at: a,
                    acc: take(&mut acc, a.r1 - a.r0),
                    hist: take(&mut hist, m),
                    roll: take_if(rolling, &mut roll, m),
                    state: take(&mut state, m),
                    touching: take(&mut touching, m + TOUCH_SLACK),
                    out: take_if(record, &mut out, m),
                    wall_hist: take(&mut wall_hist, own * stride),
                    wall_roll: take_if(rolling, &mut wall_roll, own * stride),
                    wall_key: take(&mut wall_key, own * stride),
                    body_hist: take(&mut body_hist, a.m1 - a.m0),
                    body_roll: take_if(body_rolling, &mut body_roll, a.m1 - a.m0),
                });
            }
        }
        // This evaluation's work per block decides the next step's shares (`team`).
        let weights: Vec<u64> = at.iter().map(Bounds::weight).collect();
        let shares = team::shares(&weights, rayon::current_num_threads());
        let mode = self.options.parallel.effective();
        let partial = team::for_each_block(mode, &shares, items, |it| ctx.block(it));
        self.work.shares = shares;
        self.take_partials(&partial);
    }

    /// The force pass's workspace sized, and each block's bounds for pairs read up to `reach`.
    fn force_setup(&mut self, reach: f64) -> Vec<Bounds> {
        let n = self.state.particles.len();
        let pl = &self.state.pairs;
        let w = &mut self.work;
        let regions = pl.regions();
        if w.acc.len() != regions {
            // A new list (or one read back from a checkpoint): the crossing slots must start
            // zero (each gather leaves them so).
            w.acc = vec![Acc::default(); regions];
        }
        let touching = pl.touching_len();
        if w.touching.len() != touching {
            w.touching = vec![0; touching];
        }
        if self.options.record_pair_forces {
            w.out.resize(pl.len(), PairOut::default());
        } else {
            w.out = Vec::new();
        }
        let body_idx: &[u32] = if self.state.body.is_some() {
            &self.state.body_list.idx
        } else {
            &[]
        };
        Bounds::all(&pl.view(), n, body_idx, &pl.scan_ends(reach))
    }

    /// The walls' and the body's totals from the blocks' parts, in block order.
    fn take_partials(&mut self, partial: &[Partial]) {
        let g = self.state.config.gravity;
        for w in 0..self.surfaces() {
            self.state.wall_force[w] = partial.iter().fold(DVec3::ZERO, |s, a| s + a.on_wall[w]);
            self.state.wall_torque[w] = partial
                .iter()
                .fold(DVec3::ZERO, |s, a| s + a.wall_torque[w]);
        }
        let own = self.body_mesh().map(|m| self.state.walls.len() + m);
        if let Some(b) = &mut self.state.body {
            b.force = b.mass * g + partial.iter().fold(DVec3::ZERO, |s, a| s + a.on_body);
            b.torque = partial.iter().fold(DVec3::ZERO, |s, a| s + a.body_torque);
            if let Some(w) = own {
                // A mesh body: the grains' push on its surface, its torque about the centre.
                let f = self.state.wall_force[w];
                b.force += f;
                b.torque += self.state.wall_torque[w] - b.pos.cross(f);
            }
        }
        if self.options.energy_budget {
            self.state.ledger.add(partial.iter().map(|a| a.losses));
        }
    }

    /// The body's wall contacts, added to its force and to the walls': the sphere's, or a
    /// mesh body's vertices' (each a sphere of `MeshShape::vertex_radius`, its springs in a
    /// run of `stride` slots of its own; the body's own surface skipped).
    fn body_walls(&mut self, hist_dt: f64) {
        let own = self.body_mesh();
        let stride = self.stride();
        let walls = self.state.walls.len();
        let Some(b) = &mut self.state.body else {
            return;
        };
        let bl = &mut self.state.body_list;
        let mesh_body = b.shape.is_some();
        let mut near = Vec::new();
        for (i, (c, r)) in b.wall_spheres().into_iter().enumerate() {
            let run = i * stride;
            // The sphere's own velocity, or the vertex's (the body's at that point).
            let v = if mesh_body { b.velocity_at(c) } else { b.vel };
            // About the body's centre, a vertex's force has its lever too.
            let lever = c - b.pos;
            for (wi, wall) in self.state.walls.iter().enumerate() {
                let h = &mut bl.wall_hist[run + wi];
                match wall.shape.touch(c, r) {
                    Some((delta, n)) => {
                        let law = &self.derived.laws.body_wall[wi];
                        let t = forces::wall_touch(delta, n, r, v, b.omega, b.mass);
                        let roll = law
                            .models
                            .keeps_model_slot()
                            .then(|| &mut bl.wall_roll[run + wi]);
                        let mut lost = Losses::zero();
                        let sum = self.options.energy_budget.then_some(&mut lost);
                        let cf = forces::contact(law, &t, h, roll, hist_dt, sum);
                        self.state.ledger.add_wall(&lost);
                        b.force += cf.force;
                        b.torque += torque_on_a(law, r, &cf);
                        if mesh_body {
                            b.torque += lever.cross(cf.force);
                        }
                        self.state.wall_force[wi] -= cf.force;
                    }
                    None => {
                        *h = DVec3::ZERO;
                        if let Some(x) = bl.wall_roll.get_mut(run + wi) {
                            *x = DVec3::ZERO;
                        }
                    }
                }
            }
            // The meshes: the triangles near the sphere found afresh each step (a few cells
            // of the mesh's bins).
            for (m, (mw, mn)) in (self.state.meshes.iter().zip(&self.derived.meshes))
                .enumerate()
                .filter(|(m, _)| Some(*m) != own)
            {
                near.clear();
                mn.bins.near(&mw.mesh, c, r, &mut near);
                let touches = contacts::touches(&mw.mesh, &near, c, r, mw.smooth_cos());
                let base = run + walls + SLOTS * m; // `mesh_slot(m)`, `self` being borrowed
                let keys = &mut bl.wall_key[base..base + SLOTS];
                let (slots, free) = contacts::take_slots(&touches, keys, mw.match_cos());
                let law = &self.derived.laws.body_wall[walls + m];
                for (t, &s) in touches.as_slice().iter().zip(&slots) {
                    let touch =
                        forces::wall_touch(t.delta, t.n, r, v - mw.velocity, b.omega, b.mass);
                    let roll = law
                        .models
                        .keeps_model_slot()
                        .then(|| &mut bl.wall_roll[base + s]);
                    let mut lost = Losses::zero();
                    let sum = self.options.energy_budget.then_some(&mut lost);
                    let h = &mut bl.wall_hist[base + s];
                    let cf = forces::contact(law, &touch, h, roll, hist_dt, sum);
                    self.state.ledger.add_wall(&lost);
                    b.force += cf.force;
                    b.torque += torque_on_a(law, r, &cf);
                    if mesh_body {
                        b.torque += lever.cross(cf.force);
                    }
                    self.state.wall_force[walls + m] -= cf.force;
                    self.state.wall_torque[walls + m] -= t.point.cross(cf.force);
                }
                for s in (0..SLOTS).filter(|&s| free[s]) {
                    bl.wall_hist[base + s] = DVec3::ZERO;
                    bl.wall_roll[base + s] = DVec3::ZERO;
                }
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
        let dt = self.state.config.dt;
        let kicks = Kicks {
            kick,
            h: 0.5 * dt,
            dt,
        };
        let acc = Slots::new(&mut self.work.acc);
        let pl = self.state.pairs.view();
        let p = &mut self.state.particles;
        let parts: Vec<_> = team::split_mut(&mut p.vel, &ends)
            .into_iter()
            .zip(team::split_mut(&mut p.omega, &ends))
            .zip(team::split_mut(&mut p.force, &ends))
            .zip(team::split_mut(&mut p.torque, &ends))
            .zip(team::split_mut(&mut p.pos, &ends))
            .zip(team::split(&self.state.x_ref, &ends))
            .enumerate()
            .collect();
        let (inv_mass, inv_inertia) = (&p.inv_mass, &p.inv_inertia);
        let base: Vec<usize> = std::iter::once(0).chain(ends.iter().copied()).collect();
        let mode = self.options.parallel.effective();
        let moved = team::for_each_block(
            mode,
            &self.work.shares,
            parts,
            |(b, (((((v, w), f), t), x), xr))| {
                // SAFETY: `self.state.pairs` passed `validate` (`self.valid`, checked before every
                // evaluation), `acc` is laid out for it, and `for_each_block` runs each block
                // once, on one thread.
                unsafe {
                    gather::gather::<DRIFT>(
                        &pl,
                        acc,
                        b,
                        base[b],
                        kicks,
                        (v, w, f, t),
                        (x, xr),
                        inv_mass,
                        inv_inertia,
                    )
                }
            },
        )
        .into_iter()
        .fold(0.0f64, gather::farther);
        self.body_kick(kick);
        moved
    }

    /// The body's second half kick.
    fn body_kick(&mut self, kick: f64) {
        if let Some(b) = &mut self.state.body {
            b.kick(kick);
        }
    }
}
