//! One block of grains (see `neighbor::PairList`) through a step: its force pass (gravity, the
//! walls, the body, then its grain pairs) and its gather (each grain's sum, the half kicks,
//! the drift). `World` runs each pass over all blocks, the threads sharing them (`team`).
//! (Both passes of a block back to back on one thread, its grains still in cache for the
//! gather, measured no faster at 26k or 415k grains: not kept.)

use crate::contact::hertz_mindlin;
use crate::material::ContactLaw;
use crate::neighbor::{Acc, PairList, PairOut};
use crate::pairs::{self, PairBlock, TOUCH_SLACK};
use crate::walls::{MAX_WALLS, Wall};
use glam::DVec3;

/// What the force pass of any block reads: the grains whole, the walls, the body, the pairs.
pub(crate) struct Forces<'a> {
    pub law: &'a ContactLaw,
    pub hist_dt: f64,
    pub gravity: DVec3,
    pub pos: &'a [DVec3],
    pub vel: &'a [DVec3],
    pub omega: &'a [DVec3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub walls: &'a [Wall],
    pub wall_laws: &'a [ContactLaw],
    /// Wall springs per grain.
    pub stride: usize,
    pub near_wall: &'a [u8],
    /// The body's position, velocity, spin and radius.
    pub body: Option<(DVec3, DVec3, DVec3, f64)>,
    pub body_law: &'a ContactLaw,
    pub body_idx: &'a [u32],
    pub i: &'a [u32],
    pub j: &'a [u32],
    pub sqrt_r_star: &'a [f64],
    pub target: &'a [u32],
}

/// Where one block's part of every per-block array lies, and how many of its pairs to read.
#[derive(Clone, Copy)]
pub(crate) struct Bounds {
    pub g0: usize,
    pub g1: usize,
    /// Its pairs start here.
    pub k0: usize,
    pub k1: usize,
    /// Its pairs read: those of the gap classes that could touch.
    pub scan: usize,
    /// Its region of `acc`.
    pub r0: usize,
    pub r1: usize,
    /// Its part of the body's list.
    pub m0: usize,
    pub m1: usize,
}

impl Bounds {
    /// Every block's bounds, for `scans[b]` (the end of the pairs block `b` reads).
    pub fn all(pl: &PairList, n: usize, body_idx: &[u32], scans: &[usize]) -> Vec<Bounds> {
        let bs = pl.block.max(1);
        let mut m0 = 0;
        (0..scans.len())
            .map(|b| {
                let (g0, g1) = (b * bs, ((b + 1) * bs).min(n));
                let (k0, k1) = (pl.fwd_start[g0] as usize, pl.fwd_start[g1] as usize);
                // The body's list is in grain order.
                let m1 = m0 + body_idx[m0..].partition_point(|&k| (k as usize) < g1);
                let r = Bounds {
                    g0,
                    g1,
                    k0,
                    k1,
                    scan: scans[b] - k0,
                    r0: pl.region_start[b] as usize,
                    r1: pl.region_start[b + 1] as usize,
                    m0,
                    m1,
                };
                m0 = m1;
                r
            })
            .collect()
    }

    /// The work of its force pass, for the threads' shares (`team`).
    pub fn weight(&self) -> u64 {
        (self.g1 - self.g0 + self.scan) as u64
    }
}

/// One block's slices of what its force pass writes.
pub(crate) struct Item<'a> {
    pub at: Bounds,
    pub acc: &'a mut [Acc],
    pub hist: &'a mut [DVec3],
    pub state: &'a mut [u8],
    pub touching: &'a mut [u32],
    /// Empty unless pair forces are recorded.
    pub out: &'a mut [PairOut],
    pub wall_hist: &'a mut [DVec3],
    pub body_hist: &'a mut [DVec3],
}

/// A block's forces on the walls, and its force and torque on the body.
pub(crate) type Partial = ([DVec3; MAX_WALLS], DVec3, DVec3);

impl Forces<'_> {
    /// The block's grains start from gravity, their walls and the body; then its pairs.
    pub fn block(&self, it: Item) -> Partial {
        let Bounds {
            g0,
            g1,
            k0,
            scan,
            m0,
            ..
        } = it.at;
        let (pos, vel, omega, radius) = (self.pos, self.vel, self.omega, self.radius);
        let hist_dt = self.hist_dt;
        let own = g1 - g0;
        let acc = it.acc;
        let mut on_wall = [DVec3::ZERO; MAX_WALLS];
        let (mut on_body, mut body_torque) = (DVec3::ZERO, DVec3::ZERO);
        // The next block's grains are read by this block's pairs into it (half of the
        // crossing pairs, measured at 415k grains) before that block's own pass brings them
        // in: fetch them into L2 meanwhile, one grain per grain of this block. 415k grains,
        // 7 interleaved pairs: force pass 64.3 -> 59.7 ns per particle-step (medians, lower
        // in 6 of 7); 26k and 7k: no change.
        let next = pos.len().saturating_sub(g1).min(own);
        for (l, a) in acc[..own].iter_mut().enumerate() {
            let k = g0 + l;
            if l < next {
                prefetch(&pos[g1 + l]);
                prefetch(&vel[g1 + l]);
                prefetch(&omega[g1 + l]);
                prefetch(&radius[g1 + l]);
            }
            let mut fk = self.mass[k] * self.gravity;
            let mut tk = DVec3::ZERO;
            // Only grains within a skin of a wall at the last rebuild can touch it; the
            // others' wall springs are zero already.
            if self.near_wall[k] != 0 {
                for (wi, wall) in self.walls.iter().enumerate() {
                    let h = &mut it.wall_hist[l * self.stride + wi];
                    match wall.shape.touch(pos[k], radius[k]) {
                        Some((delta, nrm)) => {
                            let v_rel = vel[k] + (radius[k] * omega[k]).cross(nrm);
                            let c = hertz_mindlin(
                                &self.wall_laws[wi],
                                radius[k].sqrt(),
                                delta,
                                nrm,
                                v_rel,
                                h,
                                hist_dt,
                            );
                            fk += c.force;
                            tk += radius[k] * c.lever;
                            on_wall[wi] -= c.force;
                        }
                        None => *h = DVec3::ZERO,
                    }
                }
            }
            *a = Acc::new(fk, tk);
        }
        if let Some((xb, vb, wb, rb)) = self.body {
            for (m, h) in it.body_hist.iter_mut().enumerate() {
                let k = self.body_idx[m0 + m] as usize;
                let ra = radius[k];
                let d = xb - pos[k];
                let dist2 = d.length_squared();
                let sum = ra + rb;
                if dist2 >= sum * sum {
                    *h = DVec3::ZERO;
                    continue;
                }
                let dist = dist2.sqrt();
                let nrm = d * (1.0 / dist);
                let v_rel = vel[k] - vb + (ra * omega[k] + rb * wb).cross(nrm);
                let sr = (ra * rb / sum).sqrt();
                let c = hertz_mindlin(self.body_law, sr, sum - dist, nrm, v_rel, h, hist_dt);
                let a = &mut acc[k - g0];
                a.force += c.force;
                a.torque += ra * c.lever;
                on_body -= c.force;
                body_torque += rb * c.lever;
            }
        }
        // The crossing slots, `acc[own..]`, are zero: a new list starts so, and each gather
        // leaves them so (`gather`).
        //
        // The pairs that cannot touch yet keep their state (apart, never touched since the
        // build) and spring (zero).
        let m = scan;
        let out = if it.out.is_empty() {
            it.out
        } else {
            &mut it.out[..m]
        };
        pairs::evaluate(PairBlock {
            law: self.law,
            hist_dt,
            g0,
            pos,
            vel,
            omega,
            radius,
            i: &self.i[k0..k0 + m],
            j: &self.j[k0..k0 + m],
            sqrt_r_star: &self.sqrt_r_star[k0..k0 + m],
            target: &self.target[k0..k0 + m],
            state: &mut it.state[..m],
            hist: &mut it.hist[..m],
            touching: &mut it.touching[..m + TOUCH_SLACK],
            acc,
            out,
        });
        (on_wall, on_body, body_torque)
    }
}

/// The half kicks and the drift of a gather (`kick` = dt / 2, or 0 to kick nothing).
#[derive(Clone, Copy)]
pub(crate) struct Kicks {
    pub kick: f64,
    pub h: f64,
    pub dt: f64,
}

/// The accumulators as the threads of a gather share them. Each grain's gather reads its
/// block's entry for it and its slots in earlier blocks, and zeroes those slots for the next
/// force pass (instead of that pass writing every slot before its pairs add to them, a store
/// to lines no longer in cache); every slot belongs to one grain (`PairList`), so no two
/// threads touch one entry.
#[derive(Clone, Copy)]
pub(crate) struct Slots {
    ptr: *mut Acc,
    len: usize,
}

// SAFETY: the threads sharing a `Slots` touch disjoint entries (above), and the borrow it was
// made from outlives the pass.
unsafe impl Send for Slots {}
unsafe impl Sync for Slots {}

impl Slots {
    pub fn new(acc: &mut [Acc]) -> Self {
        Self {
            ptr: acc.as_mut_ptr(),
            len: acc.len(),
        }
    }
}

/// One block's grains (its slices of the grain arrays, `base` its first grain; `inv_mass`
/// and `inv_inertia` whole): each grain's sum from its block's region, plus its pairs' slots
/// in earlier blocks in pair order (left zero); then the second half kick, and with `DRIFT`
/// the next step's first half kick and drift. Returns the largest squared displacement since
/// the last rebuild with `DRIFT`, else 0.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn gather<const DRIFT: bool>(
    pl: &PairList,
    acc: Slots,
    b: usize,
    base: usize,
    kicks: Kicks,
    (v, w, f, t): (&mut [DVec3], &mut [DVec3], &mut [DVec3], &mut [DVec3]),
    (x, xr): (&mut [DVec3], &[DVec3]),
    inv_mass: &[f64],
    inv_inertia: &[f64],
) -> f64 {
    let Kicks { kick, h, dt } = kicks;
    // A block's sums are at the start of its region.
    let home = pl.region_start[b] as usize;
    assert!(home + v.len() <= acc.len);
    let mut m = 0.0f64;
    for k in 0..v.len() {
        let a = base + k;
        // SAFETY: in bounds (above); this block's entries are this thread's alone.
        let own = unsafe { &*acc.ptr.add(home + k) };
        let (mut fk, mut tk) = (own.force, own.torque);
        for &s in &pl.cross[pl.cross_start[a] as usize..pl.cross_start[a + 1] as usize] {
            let s = s as usize;
            assert!(s < acc.len);
            // SAFETY: in bounds; grain a's slot, touched by no other grain's gather.
            let slot = unsafe { &mut *acc.ptr.add(s) };
            fk += slot.force;
            tk += slot.torque;
            *slot = Acc::default();
        }
        // Within a run only the next kick reads the sums (here); the grains' force and
        // torque are the run's last evaluation (stored by its last gather, without `DRIFT`).
        // Not storing them each step spares 48 bytes and their lines' reads per grain-step.
        if !DRIFT {
            f[k] = fk;
            t[k] = tk;
        }
        let (im, ii) = (inv_mass[a], inv_inertia[a]);
        v[k] += (kick * im) * fk;
        w[k] += (kick * ii) * tk;
        if DRIFT {
            let d2 = kick_drift(
                h, dt, im, ii, fk, tk, &mut v[k], &mut w[k], &mut x[k], xr[k],
            );
            m = farther(m, d2);
        }
    }
    m
}

/// One grain's first half kick and drift; its squared displacement since the last rebuild.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn kick_drift(
    h: f64,
    dt: f64,
    inv_mass: f64,
    inv_inertia: f64,
    f: DVec3,
    t: DVec3,
    v: &mut DVec3,
    w: &mut DVec3,
    x: &mut DVec3,
    x_ref: DVec3,
) -> f64 {
    *v += (h * inv_mass) * f;
    *w += (h * inv_inertia) * t;
    *x += dt * *v;
    (*x - x_ref).length_squared()
}

/// The larger squared displacement, NaN winning (it must trigger the rebuild test too).
#[inline(always)]
pub(crate) fn farther(a: f64, b: f64) -> f64 {
    if a.is_nan() || a > b { a } else { b }
}

/// Ask for the line holding `x` in L2 (a hint: no effect on any value).
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing into the program and faults on no address; this one
    // is of a live reference.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T1>(x as *const T as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}
