//! Neighbour search: a cell grid sized by the largest grain plus the skin, and a half Verlet
//! list (each pair once, i < j in the cell-sorted order) kept as flat arrays. Tangential
//! histories live with the list entries and are carried over rebuilds by stable particle ids.

use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

/// Particles per parallel work item. Fixed (not derived from the thread count) so that every
/// chunked reduction adds in the same order whatever the number of threads.
pub(crate) const CHUNK: usize = 1024;
/// Grains per block of the pair pass, about. Each block sums the forces of the pairs it owns
/// (those whose i side is in it) into its own accumulators: both sides where j is in the
/// block too, else the j side into a slot of its own, which j's gather adds. The block size
/// depends on the grain count alone (`block_size`), so that the order of every sum is the
/// same whatever the number of threads. ~2048 grains (128 KiB of accumulators) leave 11 % of
/// the pairs crossing blocks on the shared 8 cm bed.
pub(crate) const BLOCK: usize = 2048;

/// Grains per block for `n` grains: blocks of nearly equal size, as many as a multiple of four
/// once there are more than two, so that two or four threads can share them evenly.
pub(crate) fn block_size(n: usize) -> usize {
    let nb = n.div_ceil(BLOCK);
    let nb = if nb <= 2 { nb } else { nb.next_multiple_of(4) };
    n.div_ceil(nb.max(1)).max(1)
}

/// Each block's pairs come in classes by their gap when the list was built, as fractions of the
/// skin: below 0.05 (the touching ones among them), then below 0.25, 0.5 and 1. A pair whose gap
/// was g cannot touch until its grains have moved g between them, at most twice the largest
/// displacement since the build; the pair pass reads only the classes that could (on the 8 cm
/// bed at rest, the first: 60 % of the listed pairs).
pub(crate) const GAP_CLASSES: usize = 4;
const GAP_BOUNDS: [f64; GAP_CLASSES - 1] = [0.05, 0.25, 0.5];

/// Upper bound on the number of cells; a sparse cloud gets larger cells instead of more.
const MAX_CELLS: usize = 1 << 22;

/// A uniform grid over the bounding box of the particles.
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    origin: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
}

impl Grid {
    pub fn new(pos: &[DVec3], min_cell: f64) -> Self {
        let (lo, hi) = pos
            .par_iter()
            .fold(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            )
            .reduce(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        if pos.is_empty() || !lo.is_finite() || !hi.is_finite() {
            return Self {
                origin: DVec3::ZERO,
                inv_cell: 1.0 / min_cell,
                dims: [1, 1, 1],
            };
        }
        let span = (hi - lo).max(DVec3::splat(min_cell));
        let mut cell = min_cell;
        loop {
            let d = (span / cell).floor() + DVec3::ONE;
            let n = d.x * d.y * d.z;
            if n <= MAX_CELLS as f64 {
                return Self {
                    origin: lo,
                    inv_cell: 1.0 / cell,
                    dims: [d.x as usize, d.y as usize, d.z as usize],
                };
            }
            cell *= 1.26;
        }
    }

    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    #[inline]
    fn coords(&self, p: DVec3) -> [usize; 3] {
        let c = (p - self.origin) * self.inv_cell;
        let f = |v: f64, d: usize| -> usize {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(d - 1)
            }
        };
        [
            f(c.x, self.dims[0]),
            f(c.y, self.dims[1]),
            f(c.z, self.dims[2]),
        ]
    }

    /// Morton (Z-order) key of the cell: grains near in space end up near in memory in all
    /// three directions, which keeps the pair loop's reads local on wide beds.
    #[inline]
    pub fn morton(&self, p: DVec3) -> u64 {
        fn spread(v: usize) -> u64 {
            // Insert two zero bits between each of the low 21 bits.
            let mut x = v as u64 & 0x1f_ffff;
            x = (x | x << 32) & 0x1f00000000ffff;
            x = (x | x << 16) & 0x1f0000ff0000ff;
            x = (x | x << 8) & 0x100f00f00f00f00f;
            x = (x | x << 4) & 0x10c30c30c30c30c3;
            (x | x << 2) & 0x1249249249249249
        }
        let [x, y, z] = self.coords(p);
        spread(x) | spread(y) << 1 | spread(z) << 2
    }

    /// Linear cell index, x fastest.
    #[inline]
    pub fn index(&self, p: DVec3) -> u32 {
        let [x, y, z] = self.coords(p);
        (x + self.dims[0] * (y + self.dims[1] * z)) as u32
    }
}

/// What a listed pair exerts on its i side (48 bytes: the normal magnitude is left out to keep
/// entries small; it is -force . n). Kept only when asked (`World::set_record_pair_forces`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct PairOut {
    pub force: DVec3,
    pub lever: DVec3,
}

/// A force and torque being summed for one grain (or one block-crossing pair's j side).
/// One cache line, each vector padded to 32 bytes so that a kernel adds it with one 256-bit
/// load and store (the pads stay zero).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Acc {
    pub force: DVec3,
    pad_f: f64,
    pub torque: DVec3,
    pad_t: f64,
}

impl Acc {
    pub fn new(force: DVec3, torque: DVec3) -> Self {
        Self {
            force,
            pad_f: 0.0,
            torque,
            pad_t: 0.0,
        }
    }
}

/// The half neighbour list in flat arrays. Pair k joins `i[k] < j[k]`. The pairs of the grains
/// of a block (below) are `fwd_start[g0]..fwd_start[g1]` (`fwd_start` is meaningful at block
/// boundaries only), in gap classes (`GAP_CLASSES`), each class in order of i.
///
/// Forces are summed per block of `block` grains into `acc`, laid out block after block: the
/// block's grains, then one slot per pair of the block whose j lies in a later block.
/// `target[k]` is where pair k's j side goes, relative to its block's start; `cross[
/// cross_start[a]..cross_start[a+1]]` are the slots (absolute) holding grain a's j sides.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct PairList {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    /// Tangential history; meaningful only where `touching(state)` held at the last evaluation
    /// (a pair that comes apart keeps a stale value, ignored and replaced at the next touch).
    pub hist: Vec<DVec3>,
    /// Bit 0: touching at the last evaluation; bit 1: at the one before. One byte per pair
    /// instead of zeroing the history of every pair apart.
    pub state: Vec<u8>,
    /// sqrt(R*) of each pair (radii do not change between rebuilds).
    pub sqrt_r_star: Vec<f64>,
    pub fwd_start: Vec<u32>,
    /// Per block, the end of each gap class (absolute pair index).
    pub class_end: Vec<[u32; GAP_CLASSES]>,
    /// The smallest gap (m) of each class but the first, at the build.
    pub gap_bounds: [f64; GAP_CLASSES - 1],
    pub target: Vec<u32>,
    /// Grains per block (`block_size`).
    pub block: usize,
    /// Start of each block's region in `acc` (one entry per block, plus the end).
    pub region_start: Vec<u32>,
    pub cross_start: Vec<u32>,
    pub cross: Vec<u32>,
    /// Not state: rewritten by every evaluation.
    #[serde(skip)]
    pub acc: Vec<Acc>,
    /// Scratch of the pair pass (the touching pairs of each block).
    #[serde(skip)]
    pub touching: Vec<u32>,
    /// Each pair's force of the last evaluation, when recorded (else empty).
    pub out: Vec<PairOut>,
}

/// Each block's grains and the range of its pairs, for a list whose grains' pairs start at
/// `fwd` (`fwd_start`) in blocks of `bs` grains.
fn block_ranges(fwd: &[u32], bs: usize) -> Vec<(Range<usize>, Range<usize>)> {
    let n = fwd.len().saturating_sub(1);
    (0..n)
        .step_by(bs)
        .map(|g0| {
            let g1 = (g0 + bs).min(n);
            (g0..g1, fwd[g0] as usize..fwd[g1] as usize)
        })
        .collect()
}

/// A contact's history under a key that survives reordering: the pair of stable ids, smaller
/// first, with the history as seen from the smaller id.
pub(crate) type SavedHistory = Vec<(u64, DVec3)>;

/// Where a new list finds the histories of the contacts it keeps.
pub(crate) enum Carry<'a> {
    /// Saved by stable ids (the grains were added, removed or edited since).
    Keyed(&'a SavedHistory),
    /// The list before a reordering of the same grains: `old_of_new[a]` is grain a's index in
    /// it. Each pair is looked up among the few of its grain in the old list, instead of
    /// saving, sorting and searching every history by key (measured: 3.5 of the 12 ms of a
    /// rebuild of the 8 cm bed on 2 threads); the same histories either way.
    Reordered {
        old: &'a PairList,
        old_of_new: &'a [u32],
    },
}

#[inline]
fn key(a: u32, b: u32) -> (u64, bool) {
    if a < b {
        (((a as u64) << 32) | b as u64, false)
    } else {
        (((b as u64) << 32) | a as u64, true)
    }
}

impl PairList {
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// The non-zero histories, keyed by stable ids, sorted by key.
    pub fn save_history(&self, id: &[u32]) -> SavedHistory {
        let mut saved: SavedHistory = (0..self.len())
            .filter(|&k| self.state[k] & 1 != 0 && self.hist[k] != DVec3::ZERO)
            .map(|k| {
                let (key, flip) = key(id[self.i[k] as usize], id[self.j[k] as usize]);
                (key, if flip { -self.hist[k] } else { self.hist[k] })
            })
            .collect();
        // Keys are unique, so an unstable sort gives one answer.
        saved.par_sort_unstable_by_key(|e| e.0);
        saved
    }

    /// Build the list for particles already sorted by `cell`, then restore saved histories.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        grid: &Grid,
        cell: &[u32],
        pos: &[DVec3],
        radius: &[f64],
        id: &[u32],
        skin: f64,
        carry: Carry,
    ) {
        let n = pos.len();
        let ncell = grid.cells();
        // Grains are sorted by Morton key, so each cell's grains are contiguous but cells are
        // not in linear order: keep each cell's range.
        let mut begin = vec![0u32; ncell];
        let mut end = vec![0u32; ncell];
        for (k, &c) in cell.iter().enumerate() {
            if k == 0 || cell[k - 1] != c {
                begin[c as usize] = k as u32;
            }
            end[c as usize] = k as u32 + 1;
        }
        let [dx, dy, dz] = grid.dims;
        let chunks: Vec<Vec<(u32, u32)>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|ch| {
                let mut found = Vec::with_capacity(CHUNK * 6);
                // The grains of one cell are consecutive and share their neighbour cells:
                // those cells' grains that can give this cell's grains a pair are copied once
                // per cell into one run of candidates (in cell order, then index order), which
                // each grain tests in one loop without branches instead of 27 short loops
                // (the same pairs in the same order; 2 cm drop on 1 thread, 5 interleaved
                // runs: neighbour stage 0.36-0.40 -> 0.31-0.34 s).
                let mut cand: Vec<(DVec3, f64, u32)> = Vec::with_capacity(128);
                let mut hits: Vec<(u32, u32)> = Vec::with_capacity(128);
                let mut near_of = usize::MAX;
                for a in ch * CHUNK..((ch + 1) * CHUNK).min(n) {
                    let c = cell[a] as usize;
                    if c != near_of {
                        near_of = c;
                        cand.clear();
                        let (cx, cy, cz) = (c % dx, (c / dx) % dy, c / (dx * dy));
                        for z in cz.saturating_sub(1)..=(cz + 1).min(dz - 1) {
                            for y in cy.saturating_sub(1)..=(cy + 1).min(dy - 1) {
                                for x in cx.saturating_sub(1)..=(cx + 1).min(dx - 1) {
                                    let c2 = x + dx * (y + dy * z);
                                    // A cell before this one holds only lower indices: no
                                    // pair of this cell's grains is found there.
                                    if begin[c2] < begin[c] {
                                        continue;
                                    }
                                    for b in begin[c2]..end[c2] {
                                        cand.push((pos[b as usize], radius[b as usize], b));
                                    }
                                }
                            }
                        }
                        hits.resize(cand.len(), (0, 0));
                    }
                    let pa = pos[a];
                    let ra = radius[a] + skin;
                    // Each pair once, from its lower index; in cell order, then index order.
                    let mut nh = 0;
                    for &(pb, rb, b) in &cand {
                        let reach = ra + rb;
                        let hit = (b as usize > a) & ((pb - pa).length_squared() < reach * reach);
                        hits[nh] = (a as u32, b);
                        nh += hit as usize;
                    }
                    found.extend_from_slice(&hits[..nh]);
                }
                found
            })
            .collect();
        let total: usize = chunks.iter().map(Vec::len).sum();
        // Exact capacities throughout: a rebuild's peak memory is the old list and the new.
        let mut all: Vec<(u32, u32)> = Vec::with_capacity(total);
        for c in chunks {
            all.extend(c);
        }
        self.fwd_start.clear();
        self.fwd_start.resize(n + 1, 0);
        for &(a, _) in &all {
            self.fwd_start[a as usize + 1] += 1;
        }
        for a in 0..n {
            self.fwd_start[a + 1] += self.fwd_start[a];
        }
        // Each block's pairs by gap class, each class in order of i.
        self.gap_bounds = GAP_BOUNDS.map(|f| f * skin);
        let bounds = self.gap_bounds;
        let class: Vec<u8> = all
            .par_iter()
            .map(|&(a, b)| {
                let (a, b) = (a as usize, b as usize);
                let gap = (pos[b] - pos[a]).length() - radius[a] - radius[b];
                bounds.iter().filter(|&&t| gap >= t).count() as u8
            })
            .collect();
        let bs = block_size(n).max(1);
        // A block's pairs stay in its own range, reordered by class: the blocks are placed
        // side by side, in parallel (a counting placement, stable within a class).
        self.i.clear();
        self.j.clear();
        self.i.reserve_exact(total);
        self.j.reserve_exact(total);
        self.i.resize(total, 0);
        self.j.resize(total, 0);
        let fwd = &self.fwd_start;
        let ranges: Vec<_> = block_ranges(fwd, bs).into_iter().map(|r| r.1).collect();
        let ends: Vec<usize> = ranges.iter().map(|r| r.end).collect();
        let parts = ranges
            .into_iter()
            .zip(crate::team::split_mut(&mut self.i, &ends))
            .zip(crate::team::split_mut(&mut self.j, &ends));
        self.class_end = parts
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|((range, i_b), j_b)| {
                let (pairs, classes) = (&all[range.clone()], &class[range.clone()]);
                let mut at = [0usize; GAP_CLASSES];
                for &c in classes {
                    at[c as usize] += 1;
                }
                let mut ends = [0u32; GAP_CLASSES];
                let mut start = 0;
                for c in 0..GAP_CLASSES {
                    let count = at[c];
                    at[c] = start;
                    start += count;
                    ends[c] = (range.start + start) as u32;
                }
                for (&(a, b), &c) in pairs.iter().zip(classes) {
                    let q = &mut at[c as usize];
                    (i_b[*q], j_b[*q]) = (a, b);
                    *q += 1;
                }
                ends
            })
            .collect();
        drop((all, class));
        self.hist.clear();
        self.hist.reserve_exact(total);
        self.hist.resize(total, DVec3::ZERO);
        let (ii, jj) = (&self.i, &self.j);
        match carry {
            Carry::Keyed(saved) if !saved.is_empty() => {
                self.hist.par_iter_mut().enumerate().for_each(|(k, h)| {
                    let (key, flip) = key(id[ii[k] as usize], id[jj[k] as usize]);
                    if let Ok(pos) = saved.binary_search_by_key(&key, |e| e.0) {
                        let s = saved[pos].1;
                        *h = if flip { -s } else { s };
                    }
                });
            }
            Carry::Keyed(_) => {}
            Carry::Reordered { old, old_of_new } => {
                // The old pairs of each old grain (its i side), in a list of their own: grain
                // a's from `first[a]` (its old `fwd_start`), placed block by block in parallel
                // (a block's pairs lie in its own range).
                let first = &old.fwd_start;
                let ranges = block_ranges(first, old.block.max(1));
                let ends: Vec<usize> = ranges.iter().map(|r| r.1.end).collect();
                let mut of_grain = vec![0u32; old.len()];
                let parts: Vec<_> = ranges
                    .into_iter()
                    .zip(crate::team::split_mut(&mut of_grain, &ends))
                    .collect();
                parts.into_par_iter().for_each(|((grains, pairs), mine)| {
                    let mut fill: Vec<u32> = first[grains.clone()]
                        .iter()
                        .map(|&f| f - pairs.start as u32)
                        .collect();
                    for q in pairs {
                        let a = old.i[q] as usize - grains.start;
                        mine[fill[a] as usize] = q as u32;
                        fill[a] += 1;
                    }
                });
                self.hist.par_iter_mut().enumerate().for_each(|(k, h)| {
                    let (oa, ob) = (old_of_new[ii[k] as usize], old_of_new[jj[k] as usize]);
                    let (lo, hi, flip) = if oa < ob {
                        (oa, ob, false)
                    } else {
                        (ob, oa, true)
                    };
                    let mine =
                        &of_grain[first[lo as usize] as usize..first[lo as usize + 1] as usize];
                    if let Some(&q) = mine.iter().find(|&&q| old.j[q as usize] == hi)
                        && old.state[q as usize] & 1 != 0
                    {
                        let q = q as usize;
                        let s = old.hist[q];
                        *h = if flip { -s } else { s };
                    }
                });
            }
        }
        self.out.clear();
        self.sqrt_r_star = self
            .i
            .par_iter()
            .zip(&self.j)
            .map(|(&a, &b)| {
                let (ra, rb) = (radius[a as usize], radius[b as usize]);
                (ra * rb / (ra + rb)).sqrt()
            })
            .collect();
        // A restored history counts as touching, so that the next evaluation uses it; but only
        // in the first gap class: the others are apart (and are not read until grains move).
        self.state.clear();
        self.state.reserve_exact(total);
        self.state.resize(total, 0);
        let ends: Vec<usize> = self
            .class_end
            .iter()
            .map(|e| e[GAP_CLASSES - 1] as usize)
            .collect();
        let hist = &self.hist;
        crate::team::split_mut(&mut self.state, &ends)
            .into_par_iter()
            .zip(&self.class_end)
            .for_each(|(state, class_end)| {
                let start = class_end[GAP_CLASSES - 1] as usize - state.len();
                for (k, s) in (start..class_end[0] as usize).zip(state.iter_mut()) {
                    *s = (hist[k] != DVec3::ZERO) as u8;
                }
            });

        self.blocks(n);
    }

    /// The block layout of `acc` (see the type's comment) for the current list of `n` grains.
    fn blocks(&mut self, n: usize) {
        let total = self.len();
        let bs = block_size(n);
        self.block = bs;
        self.target.clear();
        self.target.reserve_exact(total);
        self.target.resize(total, 0);
        let ranges = block_ranges(&self.fwd_start, bs.max(1));
        let ends: Vec<usize> = ranges.iter().map(|r| r.1.end).collect();
        let j = &self.j;
        // Per block, in parallel: its pairs' targets within the block, and its crossing pairs
        // (j in a later block), which get their slots in order of j (pair order among those
        // of one j), so that a later block's gather reads each earlier block's slots for it
        // as one run, grain after grain, instead of scattered lines.
        let crossings: Vec<Vec<(u32, u32)>> = ranges
            .into_iter()
            .zip(crate::team::split_mut(&mut self.target, &ends))
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|((grains, pairs), target)| {
                let own = grains.len() as u32;
                let mut crossing: Vec<(u32, u32)> = Vec::new();
                for (k, t) in pairs.clone().zip(target.iter_mut()) {
                    let jb = j[k] as usize;
                    if jb < grains.end {
                        *t = (jb - grains.start) as u32;
                    } else {
                        crossing.push((jb as u32, k as u32));
                    }
                }
                crossing.sort_unstable();
                for (rank, &(_, k)) in crossing.iter().enumerate() {
                    target[k as usize - pairs.start] = own + rank as u32;
                }
                crossing
            })
            .collect();
        self.region_start.clear();
        self.region_start.reserve_exact(crossings.len() + 1);
        self.region_start.push(0);
        let mut cross_count = vec![0u32; n + 1];
        for (b, crossing) in crossings.iter().enumerate() {
            let own = (((b + 1) * bs).min(n) - b * bs) as u32;
            self.region_start
                .push(self.region_start[b] + own + crossing.len() as u32);
            for &(jb, _) in crossing {
                cross_count[jb as usize + 1] += 1;
            }
        }
        for a in 0..n {
            cross_count[a + 1] += cross_count[a];
        }
        // Each grain's slots in earlier blocks, block after block, in pair order.
        let mut fill: Vec<u32> = cross_count[..n].to_vec();
        self.cross.clear();
        self.cross.resize(cross_count[n] as usize, 0);
        for (b, crossing) in crossings.iter().enumerate() {
            for &(jb, k) in crossing {
                let jb = jb as usize;
                self.cross[fill[jb] as usize] = self.region_start[b] + self.target[k as usize];
                fill[jb] += 1;
            }
        }
        self.cross_start = cross_count;
        let regions = *self.region_start.last().unwrap_or(&0) as usize;
        self.acc.clear();
        self.acc.reserve_exact(regions);
        self.acc.resize(regions, Acc::default());
        let scratch = total + crate::pairs::TOUCH_SLACK * crossings.len();
        self.touching.clear();
        self.touching.reserve_exact(scratch);
        self.touching.resize(scratch, 0);
    }

    /// The end of the pairs of block `b` that could touch when no grain has moved more than
    /// `reach` / 2 since the build.
    pub fn scan_end(&self, b: usize, reach: f64) -> usize {
        let ends = self.class_end[b];
        // A margin far above the rounding of positions, far below any gap that matters.
        let reach = reach + 1e-12;
        // Class c + 1 is read if its smallest gap, bound c, may have closed.
        let open = self
            .gap_bounds
            .iter()
            .filter(|&&g| g <= reach || reach.is_nan())
            .count();
        ends[open] as usize
    }

    /// Free all but what `Carry::Reordered` reads (pairs, springs, touching bits, where each
    /// grain's and block's pairs start).
    pub fn keep_for_carry(&mut self) {
        let (i, j, hist, state, fwd_start) = (
            std::mem::take(&mut self.i),
            std::mem::take(&mut self.j),
            std::mem::take(&mut self.hist),
            std::mem::take(&mut self.state),
            std::mem::take(&mut self.fwd_start),
        );
        *self = PairList {
            i,
            j,
            hist,
            state,
            fwd_start,
            block: self.block,
            ..PairList::default()
        };
    }
}
