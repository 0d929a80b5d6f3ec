//! Neighbour upkeep: the grains sorted by cell, the pair list built again with its springs
//! carried over, the body's list of near grains.

use super::{Saved, World};
use crate::neighbor::{Carry, Grid};
use glam::DVec3;
use rayon::prelude::*;

/// Springs by stable grain id, sorted (the body's contacts with the grains).
pub(super) type ById = Vec<(u32, DVec3)>;

impl World {
    pub(super) fn save(&self) -> Saved {
        let id = &self.state.particles.id;
        let (pairs, pairs_roll) = if self.state.pairs.len() > 0 {
            self.state.pairs.save_history(id)
        } else {
            (Vec::new(), Vec::new())
        };
        let (body, body_roll) = self.save_body();
        Saved {
            pairs,
            pairs_roll,
            body,
            body_roll,
        }
    }

    /// The body's grain springs (tangential, rolling) by stable grain id, sorted.
    pub(super) fn save_body(&self) -> (ById, ById) {
        let id = &self.state.particles.id;
        let bl = &self.state.body_list;
        let saved = |springs: &[DVec3]| -> ById {
            if !bl.valid || springs.len() != bl.idx.len() {
                return Vec::new();
            }
            let mut s: ById = bl
                .idx
                .iter()
                .zip(springs)
                .filter(|(_, h)| **h != DVec3::ZERO)
                .map(|(&k, &h)| (id[k as usize], h))
                .collect();
            s.sort_unstable_by_key(|e| e.0);
            s
        };
        (saved(&bl.hist), saved(&bl.roll))
    }

    /// Sort the grains by cell, rebuild the pair list (carrying springs over) and the body's
    /// list; check the new list (`PairList::validate`: O(pairs), a few % of a rebuild).
    pub(super) fn rebuild(&mut self) {
        // Grains added, removed or edited since the last list: their springs by stable id.
        let pending = self.state.pending.take();
        let body_saved = match &pending {
            Some(s) => (s.body.clone(), s.body_roll.clone()),
            None => self.save_body(),
        };
        let n = self.state.particles.len();
        let grid = Grid::new(
            &self.state.particles.pos,
            2.0 * self.derived.max_radius + self.state.config.skin,
        );
        let key: Vec<u64> = self
            .state
            .particles
            .pos
            .par_iter()
            .map(|&x| grid.morton(x))
            .collect();
        let mut perm: Vec<u32> = (0..n as u32).collect();
        // Stable sort: the order within a cell is the previous order, so the result is unique.
        perm.par_sort_by_key(|&k| key[k as usize]);
        self.state.particles.permute(&perm);
        let stride = self.stride();
        let permuted = |v: &[DVec3]| -> Vec<DVec3> {
            let mut out = vec![DVec3::ZERO; v.len()];
            if !v.is_empty() {
                out.par_chunks_mut(stride)
                    .zip(&perm)
                    .for_each(|(h, &p)| h.copy_from_slice(&v[p as usize * stride..][..stride]));
            }
            out
        };
        self.state.wall_hist = permuted(&self.state.wall_hist);
        self.state.wall_key = permuted(&self.state.wall_key);
        if !self.state.wall_roll.is_empty() {
            self.state.wall_roll = permuted(&self.state.wall_roll);
        }
        let cell: Vec<u32> = self
            .state
            .particles
            .pos
            .par_iter()
            .map(|&x| grid.index(x))
            .collect();
        let mut old = std::mem::take(&mut self.state.pairs);
        let same_grains = old.is_for(n);
        old.keep_for_carry();
        let none = Vec::new();
        let carry = match &pending {
            Some(s) => Carry::Keyed(&s.pairs, &s.pairs_roll),
            None if same_grains => Carry::Reordered {
                old: &old,
                old_of_new: &perm,
            },
            None => Carry::Keyed(&none, &none),
        };
        let rolling = self.model_slots();
        self.state.pairs.build(
            &grid,
            &cell,
            &self.state.particles.pos,
            &self.state.particles.radius,
            &self.state.particles.id,
            self.state.config.skin,
            rolling,
            carry,
        );
        drop(old);
        if let Err(e) = self.state.pairs.validate(n, self.model_slots()) {
            panic!("the neighbour list just built is inconsistent: {e}");
        }
        self.valid = true;
        // The new layout's crossing slots must start zero: fresh accumulators, exact size.
        self.work.acc = Vec::new();
        // A fresh vector: exact capacity, whatever the pushes before the first rebuild left.
        self.state.x_ref = self.state.particles.pos.clone();
        self.state.reach = 0.0;
        self.state.mesh_moved = 0.0;
        // Until the next rebuild no grain moves skin/2, so a grain farther than a skin from
        // every wall cannot touch one.
        self.mesh_neighbours();
        self.derived.near_wall = self.near_wall_flags();
        self.build_body_list(&body_saved);
        self.counters.rebuilds += 1;
    }

    /// The grains within a skin of the body, with their springs from `saved` (by id).
    pub(super) fn build_body_list(&mut self, saved: &(ById, ById)) {
        let Some(b) = &self.state.body else {
            return;
        };
        let (xb, rb, skin) = (b.pos, b.radius, self.state.config.skin);
        if b.shape.is_some() {
            // A mesh body meets the grains through its surface, a mesh (`mesh_neighbours`).
            let bl = &mut self.state.body_list;
            (bl.idx, bl.hist, bl.roll) = (Vec::new(), Vec::new(), Vec::new());
            (bl.x_ref, bl.valid) = (xb, true);
            return;
        }
        let p = &self.state.particles;
        // A scan of all grains, done only when the body has moved skin/2 or the grains were
        // reordered: a few tens of ns per grain every ~50 steps, cheaper than a cell query of
        // a sphere ten grains wide.
        let idx: Vec<u32> = (0..p.len() as u32)
            .into_par_iter()
            .filter(|&k| {
                let reach = rb + p.radius[k as usize] + skin;
                (p.pos[k as usize] - xb).length_squared() < reach * reach
            })
            .collect();
        let restore = |saved: &ById| -> Vec<DVec3> {
            idx.iter()
                .map(|&k| {
                    let id = p.id[k as usize];
                    saved
                        .binary_search_by_key(&id, |e| e.0)
                        .map_or(DVec3::ZERO, |s| saved[s].1)
                })
                .collect()
        };
        let bl = &mut self.state.body_list;
        bl.hist = restore(&saved.0);
        bl.roll = if self.derived.laws.body_grain.models.keeps_model_slot() {
            restore(&saved.1)
        } else {
            Vec::new()
        };
        bl.idx = idx;
        bl.x_ref = xb;
        bl.valid = true;
    }
}
