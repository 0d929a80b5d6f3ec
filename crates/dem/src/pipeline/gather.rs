//! The gather of a step, per block of grains: each grain's force and torque summed from the
//! accumulators (its block's entry, then its slots in earlier blocks), the second half kick,
//! and within `World::run` the next step's first half kick and drift in the same pass.

use crate::neighbor::{Acc, ListView};
use glam::DVec3;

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
/// threads touch one entry. It holds the exclusive borrow of the accumulators for as long as
/// it lives (`'a`), so nothing else reads or writes them meanwhile.
#[derive(Clone, Copy)]
pub(crate) struct Slots<'a> {
    ptr: *mut Acc,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [Acc]>,
}

// SAFETY: a `Slots` is only dereferenced by `gather`, whose callers promise (its `# Safety`)
// that the threads sharing it touch disjoint entries; the borrow it holds outlives them.
unsafe impl Send for Slots<'_> {}
unsafe impl Sync for Slots<'_> {}

impl<'a> Slots<'a> {
    pub fn new(acc: &'a mut [Acc]) -> Self {
        Self {
            ptr: acc.as_mut_ptr(),
            len: acc.len(),
            _borrow: std::marker::PhantomData,
        }
    }
}

/// One block's grains (its slices of the grain arrays, `base` its first grain; `inv_mass`
/// and `inv_inertia` whole): each grain's sum from its block's region, plus its pairs' slots
/// in earlier blocks in pair order (left zero); then the second half kick, and with `DRIFT`
/// the next step's first half kick and drift. Returns the largest squared displacement since
/// the last rebuild with `DRIFT`, else 0.
///
/// # Safety
/// `pl` is the list `acc` was laid out for, and it passed `PairList::validate` (its crossing
/// slots unique, none a block's own entry, all within `acc`); no other call runs on block `b`
/// at the same time. Then the entries this call writes (block `b`'s own, its grains' slots)
/// are written by no other call of the pass: the threads' writes are disjoint. The indices
/// are checked here as well (`assert!`), so only the disjointness rests on the caller.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) unsafe fn gather<const DRIFT: bool>(
    pl: &ListView,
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
        // SAFETY: in bounds (above); this block's own entries are this call's alone (the
        // caller's promise: one call per block, `validate`'s disjoint slots).
        let own = unsafe { &*acc.ptr.add(home + k) };
        let (mut fk, mut tk) = (own.force, own.torque);
        for &s in &pl.cross[pl.cross_start[a] as usize..pl.cross_start[a + 1] as usize] {
            let s = s as usize;
            assert!(s < acc.len);
            // SAFETY: in bounds (above); grain a's slot, which `validate` found listed once and
            // no block's own entry, so no other grain's gather touches it.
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
