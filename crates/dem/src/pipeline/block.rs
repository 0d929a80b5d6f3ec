//! One block's pairs as the pair kernels see them (`PairBlock`), and the bounds both kernels'
//! unchecked indexing rests on (`PairBlock::check`). Apart from the kernels (`pairs`,
//! `avx512`) so that neither depends on the other.

use crate::contact::law::Losses;
use crate::neighbor::{Acc, PairOut};
use glam::DVec3;

/// Entries a kernel may read past the touching count in `PairBlock::touching` (vector loads
/// of two whole groups).
pub(crate) const TOUCH_SLACK: usize = 16;

/// One block's pairs: the grain arrays whole, the block's slices of the pair arrays.
pub(crate) struct PairBlock<'a> {
    pub hist_dt: f64,
    /// Whether the kernel sums the contacts' losses (`law::Losses`) for the energy budget.
    pub losses: bool,
    /// First grain of the block: `acc[i - g0]` is grain i's sum.
    pub g0: usize,
    pub pos: &'a [DVec3],
    pub vel: &'a [DVec3],
    pub omega: &'a [DVec3],
    pub radius: &'a [f64],
    /// Read by the Tsuji damping only.
    pub mass: &'a [f64],
    pub i: &'a [u32],
    pub j: &'a [u32],
    pub sqrt_r_star: &'a [f64],
    pub target: &'a [u32],
    pub state: &'a mut [u8],
    pub hist: &'a mut [DVec3],
    /// The rolling springs (empty unless the law keeps them).
    pub roll: &'a mut [DVec3],
    /// Scratch, `TOUCH_SLACK` longer than the block's pairs.
    pub touching: &'a mut [u32],
    pub acc: &'a mut [Acc],
    /// Each pair's force, when recorded (else empty).
    pub out: &'a mut [PairOut],
}

impl PairBlock<'_> {
    /// The bounds both kernels' unchecked indexing relies on, checked in every build: the slices'
    /// lengths here (O(1)), for a law that keeps rolling springs or not (`rolling`), and the
    /// indices' ranges by `PairList::validate`, which every list passes after its build and
    /// after it is read back (`World::validate`).
    pub fn check(&self, rolling: bool) {
        let (m, n) = (self.state.len(), self.pos.len());
        assert!(self.i.len() == m && self.j.len() == m && self.hist.len() == m);
        assert!(self.sqrt_r_star.len() >= m && self.target.len() >= m);
        // Pair indices times 3 are i32 gather indices; bit 31 of an entry is a flag.
        assert!(self.touching.len() >= m + TOUCH_SLACK && 3 * m < i32::MAX as usize);
        assert!(self.vel.len() == n && self.omega.len() == n && self.radius.len() == n);
        assert!(self.mass.len() == n);
        assert!(self.out.is_empty() || self.out.len() == m);
        // The kernels read and write the rolling springs where the law keeps them, else never.
        assert!(self.roll.len() == if rolling { m } else { 0 });
        assert!(3 * n < i32::MAX as usize);
        if cfg!(debug_assertions) {
            for k in 0..m {
                let (a, b) = (self.i[k] as usize, self.j[k] as usize);
                assert!(a < n && b < n && a >= self.g0);
                assert!(a - self.g0 < self.acc.len() && (self.target[k] as usize) < self.acc.len());
            }
        }
    }
}

/// Add the first `count` lanes of a group's losses to `sum`, lane after lane.
#[inline(always)]
pub(crate) fn add_lanes(sum: &mut Losses<f64>, l: [[f64; 8]; 4], count: usize) {
    for k in 0..count {
        sum.damping += l[0][k];
        sum.friction += l[1][k];
        sum.rolling += l[2][k];
        sum.stiffening += l[3][k];
    }
}
