//! The contact springs by stable grain id: what a settled bed keeps besides its positions.

use super::World;
use crate::neighbor::PairList;
use glam::DVec3;

/// The springs of a world's grain contacts, keyed by stable ids: what a settled bed must keep
/// besides positions so that, loaded again, it is still at rest (without them every
/// frictional contact has to slip again before it holds, and the bed creeps).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Histories {
    /// (lower id << 32 | higher id, x_s in the lower-id grain's frame), sorted by key.
    pub pairs: Vec<(u64, DVec3)>,
    /// (grain id, wall index, x_s).
    pub walls: Vec<(u32, u32, DVec3)>,
    /// The rolling springs, keyed as `pairs` (empty without rolling resistance).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pairs_rolling: Vec<(u64, DVec3)>,
    /// The grain-wall rolling springs, as `walls`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls_rolling: Vec<(u32, u32, DVec3)>,
}

impl Histories {
    /// The same springs with each id replaced by `map(id)`, which must keep the ids' order
    /// (so that the lower id stays the lower); entries whose grain maps to None are dropped.
    pub fn remap(&self, map: impl Fn(u32) -> Option<u32>) -> Histories {
        let pairs = |v: &[(u64, DVec3)]| {
            v.iter()
                .filter_map(|&(k, h)| {
                    let (a, b) = ((k >> 32) as u32, k as u32);
                    Some(((((map(a)?) as u64) << 32) | map(b)? as u64, h))
                })
                .collect()
        };
        let walls = |v: &[(u32, u32, DVec3)]| {
            v.iter()
                .filter_map(|&(a, w, h)| Some((map(a)?, w, h)))
                .collect()
        };
        Histories {
            pairs: pairs(&self.pairs),
            walls: walls(&self.walls),
            pairs_rolling: pairs(&self.pairs_rolling),
            walls_rolling: walls(&self.walls_rolling),
        }
    }
}

impl World {
    /// The springs of every grain-grain and grain-wall contact.
    pub fn histories(&self) -> Histories {
        let saved = self.state.pending.clone().unwrap_or_else(|| self.save());
        let stride = self.stride();
        let walls = |springs: &[DVec3]| {
            let mut walls = Vec::new();
            if springs.is_empty() {
                return walls;
            }
            for (k, &id) in self.state.particles.id.iter().enumerate() {
                for w in 0..self.state.walls.len() {
                    let h = springs[k * stride + w];
                    if h != DVec3::ZERO {
                        walls.push((id, w as u32, h));
                    }
                }
            }
            walls.sort_unstable_by_key(|e| (e.0, e.1));
            walls
        };
        Histories {
            pairs: saved.pairs,
            walls: walls(&self.state.wall_hist),
            pairs_rolling: saved.pairs_roll,
            walls_rolling: walls(&self.state.wall_roll),
        }
    }

    /// Restore springs saved by `histories()` (ids as in this world), in place of the ones it
    /// holds. Takes effect at the next step or `prime()`.
    pub fn set_histories(&mut self, h: &Histories) {
        self.invalidate();
        let sorted = |v: &[(u64, DVec3)]| {
            let mut v = v.to_vec();
            v.sort_unstable_by_key(|e| e.0);
            v
        };
        if let Some(p) = &mut self.state.pending {
            p.pairs = sorted(&h.pairs);
            p.pairs_roll = sorted(&h.pairs_rolling);
        }
        let stride = self.stride();
        let mut index: Vec<(u32, usize)> = self
            .state
            .particles
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        index.sort_unstable();
        let nwalls = self.state.walls.len();
        let restore = |springs: &mut Vec<DVec3>, saved: &[(u32, u32, DVec3)]| {
            springs.iter_mut().for_each(|x| *x = DVec3::ZERO);
            if springs.is_empty() {
                return;
            }
            for &(id, w, hist) in saved {
                if let Ok(i) = index.binary_search_by_key(&id, |e| e.0)
                    && (w as usize) < nwalls
                {
                    springs[index[i].1 * stride + w as usize] = hist;
                }
            }
        };
        restore(&mut self.state.wall_hist, &h.walls);
        restore(&mut self.state.wall_roll, &h.walls_rolling);
        self.state.pairs = PairList::default();
    }
}
