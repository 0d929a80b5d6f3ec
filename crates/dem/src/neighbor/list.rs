//! The half Verlet list (each pair once, i < j in the cell-sorted order) as flat arrays, in
//! blocks of grains whose forces are summed apart (`Acc` regions), with the contacts' springs
//! kept with their entries and carried over rebuilds (`Carry`).
//!
//! Its fields are private: the force pass reads it through `PairList::view`, and every list
//! passes `validate` after its build and after it is read back from a checkpoint, so that the
//! pair kernels' unchecked indices are known to be in range.

use super::grid::Grid;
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

/// What a listed pair exerts on its i side (48 bytes: the normal magnitude is left out to keep
/// entries small; it is -force . n). Kept only when asked (`World::set_record_pair_forces`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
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

/// Counts of one force pass over a list (`PairList::pass_counts`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PassCounts {
    /// Pairs read (the gap classes that could touch).
    pub scanned: usize,
    /// Of those, touching at the last evaluation.
    pub touching: usize,
    /// Of those, with the j side in a later block (summed into a crossing slot).
    pub touching_crossing: usize,
    /// Crossing slots of the list (each read and zeroed by the gather).
    pub crossing_slots: usize,
    /// Groups of eight lanes the portable kernel runs the law on (each block's touching pairs
    /// eight at a time, its last group filled up with copies).
    pub groups_of_8: usize,
}

/// The half neighbour list in flat arrays. Pair k joins `i[k] < j[k]`. The pairs of the grains
/// of a block (below) are `fwd_start[g0]..fwd_start[g1]` (`fwd_start` is meaningful at block
/// boundaries only), in gap classes (`GAP_CLASSES`), each class in order of i.
///
/// Forces are summed per block of `block` grains into `acc` (the pipeline's workspace), laid
/// out block after block: the block's grains, then one slot per pair of the block whose j lies
/// in a later block. `target[k]` is where pair k's j side goes, relative to its block's start;
/// `cross[cross_start[a]..cross_start[a+1]]` are the slots (absolute) holding grain a's j sides.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct PairList {
    i: Vec<u32>,
    j: Vec<u32>,
    /// Tangential springs; meaningful only where `touching(state)` held at the last evaluation
    /// (a pair that comes apart keeps a stale value, ignored and replaced at the next touch).
    hist: Vec<DVec3>,
    /// Rolling springs, as `hist` (empty unless the law keeps them).
    #[serde(default)]
    roll: Vec<DVec3>,
    /// Bit 0: touching at the last evaluation; bit 1: at the one before. One byte per pair
    /// instead of zeroing the history of every pair apart.
    state: Vec<u8>,
    /// sqrt(R*) of each pair (radii do not change between rebuilds).
    sqrt_r_star: Vec<f64>,
    fwd_start: Vec<u32>,
    /// Per block, the end of each gap class (absolute pair index).
    class_end: Vec<[u32; GAP_CLASSES]>,
    /// The smallest gap (m) of each class but the first, at the build.
    gap_bounds: [f64; GAP_CLASSES - 1],
    target: Vec<u32>,
    /// Grains per block (`block_size`).
    block: usize,
    /// Start of each block's region in `acc` (one entry per block, plus the end).
    region_start: Vec<u32>,
    cross_start: Vec<u32>,
    cross: Vec<u32>,
}

/// The list's arrays as the force pass and the gather read them.
pub(crate) struct ListView<'a> {
    pub i: &'a [u32],
    pub j: &'a [u32],
    pub sqrt_r_star: &'a [f64],
    pub target: &'a [u32],
    pub fwd_start: &'a [u32],
    pub region_start: &'a [u32],
    pub cross_start: &'a [u32],
    pub cross: &'a [u32],
    pub block: usize,
}

/// What the force pass writes of the list: the springs and the touching bits.
pub(crate) struct ListSprings<'a> {
    pub hist: &'a mut [DVec3],
    pub roll: &'a mut [DVec3],
    pub state: &'a mut [u8],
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

/// A contact's spring under a key that survives reordering: the pair of stable ids, smaller
/// first, with the spring as seen from the smaller id (both springs flip sign with the pair).
pub(crate) type SavedHistory = Vec<(u64, DVec3)>;

/// Where a new list finds the springs of the contacts it keeps.
pub(crate) enum Carry<'a> {
    /// Saved by stable ids (the grains were added, removed or edited since): the tangential
    /// springs, and the rolling ones (empty if none).
    Keyed(&'a SavedHistory, &'a SavedHistory),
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

/// Why a list is not one the force pass may run on (see `PairList::validate`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("inconsistent neighbour list: {0}")]
pub struct ListError(pub String);

/// The pairs within `skin` of touching (each once, from its lower index; in cell order, then
/// index order), chunk by chunk of `CHUNK` grains: each chunk's list in parallel, their order
/// the chunks'.
fn find_pairs(
    grid: &Grid,
    cell: &[u32],
    pos: &[DVec3],
    radius: &[f64],
    skin: f64,
) -> Vec<Vec<(u32, u32)>> {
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
    let [dx, dy, dz] = grid.dims();
    let n = pos.len();
    (0..n.div_ceil(CHUNK))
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
        .collect()
}

impl PairList {
    pub fn len(&self) -> usize {
        self.i.len()
    }

    pub fn view(&self) -> ListView<'_> {
        ListView {
            i: &self.i,
            j: &self.j,
            sqrt_r_star: &self.sqrt_r_star,
            target: &self.target,
            fwd_start: &self.fwd_start,
            region_start: &self.region_start,
            cross_start: &self.cross_start,
            cross: &self.cross,
            block: self.block,
        }
    }

    /// The view beside the springs, borrowed apart.
    pub fn view_and_springs(&mut self) -> (ListView<'_>, ListSprings<'_>) {
        (
            ListView {
                i: &self.i,
                j: &self.j,
                sqrt_r_star: &self.sqrt_r_star,
                target: &self.target,
                fwd_start: &self.fwd_start,
                region_start: &self.region_start,
                cross_start: &self.cross_start,
                cross: &self.cross,
                block: self.block,
            },
            ListSprings {
                hist: &mut self.hist,
                roll: &mut self.roll,
                state: &mut self.state,
            },
        )
    }

    /// Pair k: (i, j, touching at the last evaluation, tangential spring, rolling spring).
    #[inline]
    pub fn pair(&self, k: usize) -> (usize, usize, bool, DVec3, DVec3) {
        (
            self.i[k] as usize,
            self.j[k] as usize,
            self.state[k] & 1 != 0,
            self.hist[k],
            self.roll.get(k).copied().unwrap_or(DVec3::ZERO),
        )
    }

    pub fn sqrt_r_star(&self, k: usize) -> f64 {
        self.sqrt_r_star[k]
    }

    /// Number of blocks.
    pub fn blocks(&self) -> usize {
        self.class_end.len()
    }

    /// The length of the force pass's accumulators (`Acc`) for this list.
    pub fn regions(&self) -> usize {
        *self.region_start.last().unwrap_or(&0) as usize
    }

    /// Number of listed pairs touching at the last evaluation.
    pub fn touching(&self) -> usize {
        self.state.iter().filter(|&&s| s & 1 != 0).count()
    }

    /// What a force pass reading pairs up to `reach` goes through (`World::step_cost`): the
    /// pairs it reads, those of them touching at the last evaluation, and of those the ones
    /// whose j side goes to a crossing slot.
    pub fn pass_counts(&self, reach: f64) -> PassCounts {
        let mut c = PassCounts::default();
        for (b, (grains, pairs)) in block_ranges(&self.fwd_start, self.block.max(1))
            .into_iter()
            .enumerate()
        {
            let own = grains.len() as u32;
            let end = self.scan_end(b, reach);
            c.scanned += end - pairs.start;
            let before = c.touching;
            for k in pairs.start..end {
                if self.state[k] & 1 != 0 {
                    c.touching += 1;
                    c.touching_crossing += (self.target[k] >= own) as usize;
                }
            }
            c.groups_of_8 += (c.touching - before).div_ceil(8);
        }
        c.crossing_slots = self.cross.len();
        c
    }

    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.i.capacity() * 8
            + self.state.capacity()
            + self.sqrt_r_star.capacity() * 8
            + (self.hist.capacity() + self.roll.capacity()) * 24
            + self.target.capacity() * 4
            + (self.cross.capacity() + self.region_start.capacity()) * 4
            + (self.fwd_start.capacity() + self.cross_start.capacity()) * 4
    }

    /// The non-zero springs of the touching pairs, keyed by stable ids, sorted by key: the
    /// tangential ones and the rolling ones (empty if the list keeps none).
    pub fn save_history(&self, id: &[u32]) -> (SavedHistory, SavedHistory) {
        let saved = |springs: &[DVec3]| {
            let mut saved: SavedHistory = (0..springs.len())
                .filter(|&k| self.state[k] & 1 != 0 && springs[k] != DVec3::ZERO)
                .map(|k| {
                    let (key, flip) = key(id[self.i[k] as usize], id[self.j[k] as usize]);
                    (key, if flip { -springs[k] } else { springs[k] })
                })
                .collect();
            // Keys are unique, so an unstable sort gives one answer.
            saved.par_sort_unstable_by_key(|e| e.0);
            saved
        };
        (saved(&self.hist), saved(&self.roll))
    }

    /// The scan end of every block (see `scan_end`).
    pub fn scan_ends(&self, reach: f64) -> Vec<usize> {
        (0..self.class_end.len())
            .map(|b| self.scan_end(b, reach))
            .collect()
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

    /// Everything the force pass and the gather assume of a list of `n` grains whose law
    /// keeps rolling springs or not (`rolling`), checked: O(pairs + grains + accumulators),
    /// run after every build and on every list read back. Both pair kernels (unchecked) rest
    /// on the indices' ranges; the gather's threads, on the crossing slots being unique and
    /// none of them a block's own entry (no two threads write one accumulator).
    pub fn validate(&self, n: usize, rolling: bool) -> Result<(), ListError> {
        let bad = |why: String| Err(ListError(why));
        let m = self.i.len();
        if n == 0 && m == 0 && self.class_end.is_empty() {
            return Ok(());
        }
        for (name, len) in [
            ("j", self.j.len()),
            ("springs", self.hist.len()),
            ("touching bits", self.state.len()),
            ("sqrt(R*)", self.sqrt_r_star.len()),
            ("targets", self.target.len()),
        ] {
            if len != m {
                return bad(format!("{len} {name} for {m} pairs"));
            }
        }
        let want_roll = if rolling { m } else { 0 };
        if self.roll.len() != want_roll {
            return bad(format!(
                "{} rolling springs for {m} pairs (the law {} them)",
                self.roll.len(),
                if rolling { "keeps" } else { "keeps none of" }
            ));
        }
        // The AVX-512 kernel gathers pair arrays at 3 k (i32 indices) and flags bit 31 of a
        // pair index; a block cannot be that large, but a crafted list could.
        if 3 * m >= i32::MAX as usize {
            return bad(format!("{m} pairs: too many for 32-bit indices"));
        }
        if self.block != block_size(n) {
            return bad(format!(
                "blocks of {} grains for {n} grains (expected {})",
                self.block,
                block_size(n)
            ));
        }
        let nb = n.div_ceil(self.block.max(1));
        if self.fwd_start.len() != n + 1
            || self.fwd_start[n] as usize != m
            || self.fwd_start.windows(2).any(|w| w[1] < w[0])
        {
            return bad(format!(
                "pair starts of {} entries ending at {:?} for {n} grains and {m} pairs",
                self.fwd_start.len(),
                self.fwd_start.last()
            ));
        }
        if self.class_end.len() != nb || self.region_start.len() != nb + 1 {
            return bad(format!(
                "{} class tables and {} regions for {nb} blocks",
                self.class_end.len(),
                self.region_start.len()
            ));
        }
        if self.region_start[0] != 0 || self.region_start.windows(2).any(|w| w[1] < w[0]) {
            return bad("regions out of order".into());
        }
        let regions = self.regions();
        for b in 0..nb {
            let (g0, g1) = (b * self.block, ((b + 1) * self.block).min(n));
            let (k0, k1) = (self.fwd_start[g0] as usize, self.fwd_start[g1] as usize);
            let ends = self.class_end[b];
            if k0 > k1 || ends[GAP_CLASSES - 1] as usize != k1 {
                return bad(format!(
                    "block {b}: pairs {k0}..{k1}, classes end at {ends:?}"
                ));
            }
            if ends.windows(2).any(|w| w[1] < w[0]) || (ends[0] as usize) < k0 {
                return bad(format!("block {b}: classes {ends:?} out of order"));
            }
            let span = (self.region_start[b + 1] - self.region_start[b]) as usize;
            if span < g1 - g0 {
                return bad(format!(
                    "block {b}: region of {span} for {} grains",
                    g1 - g0
                ));
            }
            for k in k0..k1 {
                let (a, c) = (self.i[k] as usize, self.j[k] as usize);
                if !(g0 <= a && a < g1 && a < c && c < n) {
                    return bad(format!(
                        "pair {k} joins grains {a} and {c} (block {b} holds {g0}..{g1} of {n})"
                    ));
                }
                let t = self.target[k] as usize;
                let want_home = c < g1;
                if t >= span || (want_home && t != c - g0) || (!want_home && t < g1 - g0) {
                    return bad(format!(
                        "pair {k}: target {t} in block {b}'s region of {span}"
                    ));
                }
            }
        }
        if self.cross_start.len() != n + 1
            || self.cross_start[0] != 0
            || self.cross_start.windows(2).any(|w| w[1] < w[0])
            || self.cross_start[n] as usize != self.cross.len()
        {
            return bad("crossing slots' starts inconsistent".into());
        }
        if let Some(s) = self.cross.iter().find(|&&s| s as usize >= regions) {
            return bad(format!(
                "crossing slot {s} beyond the {regions} accumulators"
            ));
        }
        // Each accumulator belongs to one grain: its block's own entry, or one crossing slot.
        let mut taken = vec![false; regions];
        for b in 0..nb {
            let own = ((b + 1) * self.block).min(n) - b * self.block;
            let r0 = self.region_start[b] as usize;
            taken[r0..r0 + own].fill(true);
        }
        for &s in &self.cross {
            let s = s as usize;
            if std::mem::replace(&mut taken[s], true) {
                return bad(format!(
                    "crossing slot {s} is another grain's (a block's own entry, or listed twice)"
                ));
            }
        }
        Ok(())
    }

    /// Free all but what `Carry::Reordered` reads (pairs, springs, touching bits, where each
    /// grain's and block's pairs start).
    pub fn keep_for_carry(&mut self) {
        let (i, j, hist, roll, state, fwd_start) = (
            std::mem::take(&mut self.i),
            std::mem::take(&mut self.j),
            std::mem::take(&mut self.hist),
            std::mem::take(&mut self.roll),
            std::mem::take(&mut self.state),
            std::mem::take(&mut self.fwd_start),
        );
        *self = PairList {
            i,
            j,
            hist,
            roll,
            state,
            fwd_start,
            block: self.block,
            ..PairList::default()
        };
    }

    /// Whether the list is for `n` grains (else it must be built again).
    pub fn is_for(&self, n: usize) -> bool {
        self.fwd_start.len() == n + 1
    }

    /// Build the list for particles already sorted by `cell`, then restore saved springs
    /// (the models' slots too, with `rolling`: a rolling spring or a normal model's history).
    /// In its phases: the pairs within the skin found cell by cell (`find_pairs`), placed
    /// block by block by gap class (`place`), their springs carried from the old list or the
    /// saved ones (`carry_springs`), their sqrt(R*) and touching bits (`mark_kept`), and the
    /// accumulators' layout (`layout`).
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        grid: &Grid,
        cell: &[u32],
        pos: &[DVec3],
        radius: &[f64],
        id: &[u32],
        skin: f64,
        rolling: bool,
        carry: Carry,
    ) {
        let n = pos.len();
        let chunks = find_pairs(grid, cell, pos, radius, skin);
        self.place(chunks, pos, radius, skin);
        self.carry_springs(carry, id, rolling);
        self.mark_kept(radius);
        self.layout(n);
    }

    /// The pairs found (`find_pairs`, chunk by chunk) as the list's `i` and `j`: each grain's
    /// from `fwd_start`, each block's in its own range, reordered by gap class (`class_end`).
    fn place(&mut self, chunks: Vec<Vec<(u32, u32)>>, pos: &[DVec3], radius: &[f64], skin: f64) {
        let n = pos.len();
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
            .zip(crate::parallel::team::split_mut(&mut self.i, &ends))
            .zip(crate::parallel::team::split_mut(&mut self.j, &ends));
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
    }

    /// Each pair's springs: zero, or carried from the list before (`carry`).
    fn carry_springs(&mut self, carry: Carry, id: &[u32], rolling: bool) {
        let total = self.len();
        self.hist.clear();
        self.hist.reserve_exact(total);
        self.hist.resize(total, DVec3::ZERO);
        self.roll.clear();
        if rolling {
            self.roll.reserve_exact(total);
            self.roll.resize(total, DVec3::ZERO);
        }
        let (ii, jj) = (&self.i, &self.j);
        match carry {
            Carry::Keyed(saved, saved_roll) => {
                let restore = |springs: &mut Vec<DVec3>, saved: &SavedHistory| {
                    if saved.is_empty() {
                        return;
                    }
                    springs.par_iter_mut().enumerate().for_each(|(k, h)| {
                        let (key, flip) = key(id[ii[k] as usize], id[jj[k] as usize]);
                        if let Ok(pos) = saved.binary_search_by_key(&key, |e| e.0) {
                            let s = saved[pos].1;
                            *h = if flip { -s } else { s };
                        }
                    });
                };
                restore(&mut self.hist, saved);
                restore(&mut self.roll, saved_roll);
            }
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
                    .zip(crate::parallel::team::split_mut(&mut of_grain, &ends))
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
                // Pair k's index in the old list, if it was there and touching.
                let old_pair = |k: usize| -> Option<(usize, bool)> {
                    let (oa, ob) = (old_of_new[ii[k] as usize], old_of_new[jj[k] as usize]);
                    let (lo, hi, flip) = if oa < ob {
                        (oa, ob, false)
                    } else {
                        (ob, oa, true)
                    };
                    let mine =
                        &of_grain[first[lo as usize] as usize..first[lo as usize + 1] as usize];
                    mine.iter()
                        .find(|&&q| old.j[q as usize] == hi)
                        .filter(|&&q| old.state[q as usize] & 1 != 0)
                        .map(|&q| (q as usize, flip))
                };
                let keep_roll = rolling && old.roll.len() == old.len();
                if keep_roll {
                    self.hist
                        .par_iter_mut()
                        .zip(self.roll.par_iter_mut())
                        .enumerate()
                        .for_each(|(k, (h, r))| {
                            if let Some((q, flip)) = old_pair(k) {
                                let (s, t) = (old.hist[q], old.roll[q]);
                                (*h, *r) = if flip { (-s, -t) } else { (s, t) };
                            }
                        });
                } else {
                    self.hist.par_iter_mut().enumerate().for_each(|(k, h)| {
                        if let Some((q, flip)) = old_pair(k) {
                            let s = old.hist[q];
                            *h = if flip { -s } else { s };
                        }
                    });
                }
            }
        }
    }

    /// Each pair's sqrt(R*), and its touching bits: a restored history counts as touching.
    fn mark_kept(&mut self, radius: &[f64]) {
        let total = self.len();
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
        let (hist, roll) = (&self.hist, &self.roll);
        crate::parallel::team::split_mut(&mut self.state, &ends)
            .into_par_iter()
            .zip(&self.class_end)
            .for_each(|(state, class_end)| {
                let start = class_end[GAP_CLASSES - 1] as usize - state.len();
                for (k, s) in (start..class_end[0] as usize).zip(state.iter_mut()) {
                    let kept =
                        hist[k] != DVec3::ZERO || roll.get(k).is_some_and(|r| *r != DVec3::ZERO);
                    *s = kept as u8;
                }
            });
    }

    /// The block layout of the accumulators (see the type's comment) for `n` grains.
    fn layout(&mut self, n: usize) {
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
            .zip(crate::parallel::team::split_mut(&mut self.target, &ends))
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
    }

    /// The length of the pair pass's touching scratch for this list (`block::TOUCH_SLACK`
    /// more per block).
    pub fn touching_len(&self) -> usize {
        self.len() + crate::pipeline::block::TOUCH_SLACK * self.blocks()
    }
}
