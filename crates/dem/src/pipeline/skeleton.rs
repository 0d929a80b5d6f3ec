//! The pair pass over one block, written once (`pass`): pass 1 lists the touching pairs, then
//! group by group of lanes the law is evaluated and its forces, torques and springs stored.
//! What differs between the kernels is only how a group of lanes is loaded, evaluated and
//! stored (`Lanes`): the portable kernel (`pairs::Portable`, eight `f64` lanes filled pair by
//! pair), the AVX-512 one (`avx512::Avx512`, sixteen lanes by gathers and scatters) and the
//! single-precision one (`pairs_f32::Single`, eight `f32` lanes, its losses in `f64`).
//!
//! Every method of a `Lanes` is `#[inline(always)]` into `pass`, itself inlined into each
//! kernel's entry: the AVX-512 entry carries the target features, and its intrinsics are
//! compiled there.

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Exerted, Losses, Springs, Touch, TypedLaw};
use crate::pipeline::block::PairBlock;

/// One group of lanes as the law reads it, and what the kernel kept of it for the store.
pub(crate) struct Loaded<R, G> {
    /// The kernel's own record of the group (its pairs, their grains, masks).
    pub group: G,
    pub touch: Touch<R>,
    pub springs: Springs<R>,
    /// The two grains' radii (the lever arms of the tangential force's torques).
    pub ra: R,
    pub rb: R,
}

/// How a kernel loads, evaluates and stores a group of lanes.
///
/// # Safety
/// Implementations index without bounds checks; they rest on `PairBlock::check` (lengths) and
/// `PairList::validate` (the indices' ranges), as `pass`'s callers guarantee.
pub(crate) unsafe trait Lanes {
    /// The law's number type on one group.
    type R: Real;
    /// The kernel's record of one group, from `load` to `store`.
    type Group;
    /// What `load` fills for `evaluate` beyond the law's lanes, made once per pass and
    /// reused by every group (the single-precision kernel's `f64` lanes for its losses):
    /// built per group and moved into `Group`, it cost that kernel 26 % more instructions.
    type Scratch: Default;
    /// Contacts per group.
    const WIDTH: usize;

    /// Pass 1: which listed pairs touch, their entries in `b.touching` in pair order and each
    /// pair's touching bits shifted in `b.state`. Returns how many touch.
    ///
    /// # Safety
    /// The block's indices are in range.
    unsafe fn touching<L: TypedLaw>(b: &mut PairBlock) -> usize;

    /// The `count` (1..=WIDTH) touching pairs from entry `g`; spare lanes repeat a loaded pair.
    /// A contact that just began starts from zero (+0) springs.
    ///
    /// # Safety
    /// Entries g..g + count were written by `touching`.
    unsafe fn load<L: TypedLaw>(
        b: &PairBlock,
        g: usize,
        count: usize,
        scratch: &mut Self::Scratch,
    ) -> Loaded<Self::R, Self::Group>;

    /// The law on the group, its first `count` lanes' losses added to `lost` lane after lane
    /// where `LOSSES`. A kernel whose losses come otherwise (`pairs_f32`) says so here.
    #[inline(always)]
    fn evaluate<L: TypedLaw, const LOSSES: bool>(
        c: &L,
        _scratch: &Self::Scratch,
        t: &Touch<Self::R>,
        s: &mut Springs<Self::R>,
        dt: Self::R,
        lost: &mut Losses<f64>,
        count: usize,
    ) -> Exerted<Self::R> {
        if LOSSES {
            let (e, l) = c.evaluate_losses(t, s, dt);
            Self::add_losses(lost, &l, count);
            e
        } else {
            c.evaluate(t, s, dt)
        }
    }

    /// The first `count` lanes of `l` added to `sum`, lane after lane.
    fn add_losses(sum: &mut Losses<f64>, l: &Losses<Self::R>, count: usize);

    /// The first `count` lanes' force and torques summed into the accumulators in pair order
    /// (A gets `force` and `ta`, B `-force` and `tb`), their springs written back, and each
    /// pair's force recorded where `b.out` is not empty.
    ///
    /// # Safety
    /// `group` is what `load` gave for this block.
    unsafe fn store<L: TypedLaw>(
        b: &mut PairBlock,
        group: &Self::Group,
        s: &Springs<Self::R>,
        e: &Exerted<Self::R>,
        ta: V3<Self::R>,
        tb: V3<Self::R>,
        count: usize,
    );
}

/// The pair pass on one block with kernel `K`; returns the block's losses (zero unless
/// `LOSSES`), the touching pairs' summed in their order.
///
/// # Safety
/// The block's indices are in range (`PairList::validate`), and `K` runs on this CPU.
#[inline(always)]
pub(crate) unsafe fn pass<K: Lanes, L: TypedLaw, const LOSSES: bool>(
    c: &L,
    mut b: PairBlock,
) -> Losses<f64> {
    b.check(L::MODEL_HISTORY);
    // SAFETY: the caller's.
    let nt = unsafe { K::touching::<L>(&mut b) };
    let dt = K::R::splat(b.hist_dt);
    let mut lost = Losses::zero();
    let mut scratch = K::Scratch::default();
    let mut g = 0;
    while g < nt {
        let count = K::WIDTH.min(nt - g);
        // SAFETY: entries g..g + count were written by pass 1.
        // Taken apart, so that what the law reads is not kept as one struct in memory: built
        // whole and read back, it cost the portable pass 2 % more instructions (callgrind).
        let Loaded {
            group,
            touch,
            mut springs,
            ra,
            rb,
        } = unsafe { K::load::<L>(&b, g, count, &mut scratch) };
        let e = K::evaluate::<L, LOSSES>(c, &scratch, &touch, &mut springs, dt, &mut lost, count);
        let (mut ta, mut tb) = (e.lever.scale(ra), e.lever.scale(rb));
        if L::ROLLING {
            ta = ta.add(e.roll);
            tb = tb.sub(e.roll);
        }
        // SAFETY: `group` is this block's.
        unsafe { K::store::<L>(&mut b, &group, &springs, &e, ta, tb, count) };
        g += K::WIDTH;
    }
    lost
}
