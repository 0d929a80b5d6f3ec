//! What the next step costs, counted from the world as it stands: the bytes each stage moves
//! (every entry of every array it reads and writes, from the arrays' own lengths and element
//! sizes) and its flops (`roofline`: the law counted as it runs). `sandbag bench` sets them
//! against the stage times and the machine's measured roofs.
//!
//! The bytes are a floor of the memory traffic: an entry counts once per stage however often
//! the stage reads it (a grain is read by each of its pairs; after the first from cache), and a
//! pair array read only where the pair touches counts the touching entries, though whole
//! 64-byte lines come in. What a stage writes and reads back itself (the block's own
//! accumulators, its list of touching pairs) counts once, as written.

use super::World;
use crate::contact::dispatch;
use crate::neighbor::{Acc, PairOut, PassCounts};
use crate::roofline::{self, Slip, Tally};
use glam::DVec3;
use std::mem::size_of;

/// One array's part in a stage (bytes).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayTraffic {
    pub array: &'static str,
    pub read: u64,
    pub written: u64,
}

/// One stage of the step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageCost {
    pub arrays: Vec<ArrayTraffic>,
    /// Adds, multiplies, divisions and roots (lanes of f64).
    pub flops: u64,
    /// Of those, divisions and roots.
    pub divsqrt: u64,
}

impl StageCost {
    /// Bytes read and written.
    pub fn bytes(&self) -> u64 {
        self.arrays.iter().map(|a| a.read + a.written).sum()
    }

    fn add(&mut self, array: &'static str, entries: usize, size: usize, read: bool, write: bool) {
        if entries == 0 {
            return;
        }
        let b = (entries * size) as u64;
        self.arrays.push(ArrayTraffic {
            array,
            read: if read { b } else { 0 },
            written: if write { b } else { 0 },
        });
    }

    fn count(&mut self, times: usize, t: Tally) {
        self.flops += times as u64 * t.flops();
        self.divsqrt += times as u64 * t.divsqrt();
    }
}

/// The step's two costly stages, and the counts they come from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepCost {
    pub grains: usize,
    pub pass: PassCounts,
    /// Grains within a skin of a wall (each tested against every wall).
    pub near_wall: usize,
    pub wall_contacts: usize,
    /// Grains on the body's list, and those touching it.
    pub body_listed: usize,
    pub body_contacts: usize,
    /// The force pass: gravity, walls, body, the grain pairs.
    pub forces: StageCost,
    /// The gather, with the kicks and the drift.
    pub gather: StageCost,
    /// Flops a group of lanes adds where one of its contacts slides (a root, a division and
    /// the rescaling), not in `forces.flops`, which counts every contact stuck.
    pub sliding_extra: u64,
}

impl StepCost {
    /// The mean of several steps' costs (each count and each array's bytes averaged; an array
    /// absent from a step counts zero there): the cost of a run whose contacts change, as an
    /// impact's do, from steps sampled through it.
    pub fn mean(samples: &[StepCost]) -> StepCost {
        let k = samples.len().max(1);
        let avg = |f: &dyn Fn(&StepCost) -> usize| samples.iter().map(f).sum::<usize>() / k;
        let stage = |f: &dyn Fn(&StepCost) -> &StageCost| {
            let mut out = StageCost::default();
            for s in samples {
                let st = f(s);
                out.flops += st.flops;
                out.divsqrt += st.divsqrt;
                for a in &st.arrays {
                    match out.arrays.iter_mut().find(|b| b.array == a.array) {
                        Some(b) => {
                            b.read += a.read;
                            b.written += a.written;
                        }
                        None => out.arrays.push(a.clone()),
                    }
                }
            }
            let k = k as u64;
            out.flops /= k;
            out.divsqrt /= k;
            for a in &mut out.arrays {
                a.read /= k;
                a.written /= k;
            }
            out
        };
        StepCost {
            grains: avg(&|s| s.grains),
            pass: PassCounts {
                scanned: avg(&|s| s.pass.scanned),
                touching: avg(&|s| s.pass.touching),
                touching_crossing: avg(&|s| s.pass.touching_crossing),
                crossing_slots: avg(&|s| s.pass.crossing_slots),
                groups_of_8: avg(&|s| s.pass.groups_of_8),
            },
            near_wall: avg(&|s| s.near_wall),
            wall_contacts: avg(&|s| s.wall_contacts),
            body_listed: avg(&|s| s.body_listed),
            body_contacts: avg(&|s| s.body_contacts),
            forces: stage(&|s| &s.forces),
            gather: stage(&|s| &s.gather),
            sliding_extra: samples.first().map_or(0, |s| s.sliding_extra),
        }
    }
}

impl World {
    /// What the next step will read, write and compute, counted from the current state: its
    /// pairs that the force pass reads and their touching bits of the last evaluation (before
    /// the first step, a world has neither: its pairs count zero).
    pub fn step_cost(&self) -> StepCost {
        let reach = if self.options.scan_all {
            f64::INFINITY
        } else {
            self.state.reach
        };
        let p = &self.state.particles;
        let n = p.len();
        let pass = self.state.pairs.pass_counts(reach);
        let stride = self.stride();
        // A world not yet stepped has no flags (and no pairs): nothing near a wall then.
        let near: Vec<usize> = (0..n)
            .filter(|&k| self.derived.near_wall.get(k).is_some_and(|&f| f != 0))
            .collect();
        let wall_contacts = near
            .iter()
            .map(|&k| {
                let s = &self.state.walls;
                s.iter()
                    .filter(|w| w.shape.touch(p.pos[k], p.radius[k]).is_some())
                    .count()
            })
            .sum();
        let body = self.state.body.as_ref();
        let body_listed = body.map_or(0, |_| self.state.body_list.idx.len());
        let body_contacts = body.map_or(0, |b| {
            self.state
                .body_list
                .idx
                .iter()
                .filter(|&&k| {
                    let k = k as usize;
                    (b.pos - p.pos[k]).length() < b.radius + p.radius[k]
                })
                .count()
        });
        let rolling = self.model_slots();
        let (v3, f8, u32_, u8_) = (size_of::<DVec3>(), 8, 4, 1);

        let mut forces = StageCost::default();
        forces.add("pos", n, v3, true, false);
        forces.add("vel", n, v3, true, false);
        forces.add("omega", n, v3, true, false);
        forces.add("radius", n, f8, true, false);
        forces.add("mass", n, f8, true, false);
        forces.add("near_wall", n, u8_, true, false);
        forces.add("acc (own)", n, size_of::<Acc>(), false, true);
        forces.add(
            "acc (crossing)",
            pass.touching_crossing,
            size_of::<Acc>(),
            true,
            true,
        );
        forces.add("pairs i, j", pass.scanned, 2 * u32_, true, false);
        forces.add("pair state", pass.scanned, u8_, true, true);
        forces.add("touching", pass.touching, u32_, false, true);
        forces.add("pair sqrt_r_star", pass.touching, f8, true, false);
        forces.add("pair target", pass.touching, u32_, true, false);
        forces.add("pair springs", pass.touching, v3, true, true);
        if rolling {
            forces.add("pair rolling springs", pass.touching, v3, true, true);
        }
        forces.add("wall springs", near.len() * stride, v3, true, true);
        if rolling {
            forces.add("wall rolling springs", near.len() * stride, v3, true, true);
        }
        forces.add("body list", body_listed, u32_, true, false);
        forces.add("body springs", body_listed, v3, true, true);
        if !self.work.out.is_empty() {
            forces.add(
                "pair forces",
                pass.scanned,
                size_of::<PairOut>(),
                false,
                true,
            );
        }
        let law = self.derived.laws.grain;
        let sliding_extra = dispatch!(law, |c| {
            let stuck = roofline::touching_pair(&c, Slip::Stuck);
            forces.count(n, flops(roofline::GRAIN_FORCES));
            forces.count(pass.scanned, roofline::scanned_pair(&c));
            forces.count(pass.touching, stuck);
            forces.count(
                near.len() * self.state.walls.len(),
                flops(roofline::WALL_TEST),
            );
            forces.count(wall_contacts, roofline::wall_contact(&c));
            forces.count(body_listed, roofline::scanned_pair(&c));
            forces.count(body_contacts, stuck);
            roofline::touching_pair(&c, Slip::Sliding).flops() - stuck.flops()
        });

        let slots = pass.crossing_slots;
        let mut gather = StageCost::default();
        gather.add("acc (own)", n, size_of::<Acc>(), true, false);
        gather.add("acc (crossing)", slots, size_of::<Acc>(), true, true);
        gather.add("cross_start", n + 1, u32_, true, false);
        gather.add("cross", slots, u32_, true, false);
        gather.add("vel", n, v3, true, true);
        gather.add("omega", n, v3, true, true);
        gather.add("pos", n, v3, true, true);
        gather.add("x_ref", n, v3, true, false);
        gather.add("inv_mass", n, f8, true, false);
        gather.add("inv_inertia", n, f8, true, false);
        gather.count(n, flops(roofline::GATHER_GRAIN));
        gather.count(slots, flops(roofline::GATHER_SLOT));

        StepCost {
            grains: n,
            pass,
            near_wall: near.len(),
            wall_contacts,
            body_listed,
            body_contacts,
            forces,
            gather,
            sliding_extra,
        }
    }
}

/// A hand count of adds and multiplies, as a tally (no division or root).
fn flops(n: u64) -> Tally {
    Tally {
        add: n,
        ..Tally::default()
    }
}
