//! One block of grains (see `neighbor::PairList`) through the force pass: gravity, the walls,
//! the body, then its grain pairs (`pairs`). `World` runs the pass over all blocks, the
//! threads sharing them (`parallel::team`).
//! (Both passes of a block back to back on one thread, its grains still in cache for the
//! gather, measured no faster at 26k or 415k grains: not kept.)

use crate::contact::geometry;
use crate::contact::lanes::V3;
use crate::contact::law::{Losses, Springs, Touch, TypedLaw};
use crate::contact::precision::Precision;
use crate::contact::{ContactForce, ContactLaw, dispatch};
use crate::mesh::{SLOTS, TriMesh, contacts};
use crate::neighbor::{Acc, ListView, PairOut};
use crate::pipeline::block::{PairBlock, TOUCH_SLACK};
use crate::state::walls::{MAX_WALLS, Wall};
use glam::DVec3;

/// The body's state as the force pass reads it.
#[derive(Clone, Copy)]
pub(crate) struct BodyNow {
    pub pos: DVec3,
    pub vel: DVec3,
    pub omega: DVec3,
    pub radius: f64,
    pub mass: f64,
}

/// What the force pass of any block reads: the grains whole, the walls, the body, the pairs.
pub(crate) struct Forces<'a> {
    pub law: &'a ContactLaw,
    pub precision: Precision,
    pub hist_dt: f64,
    /// Whether each contact's losses are summed (the energy budget).
    pub losses: bool,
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
    pub body: Option<BodyNow>,
    pub body_law: &'a ContactLaw,
    pub body_idx: &'a [u32],
    pub list: ListView<'a>,
    pub meshes: &'a [MeshView<'a>],
}

/// A mesh as the force pass reads it.
pub(crate) struct MeshView<'a> {
    pub mesh: &'a TriMesh,
    /// Grain k's triangles near it: `tris[start[k]..start[k + 1]]`.
    pub start: &'a [u32],
    pub tris: &'a [u32],
    /// Its first slot among a grain's wall springs, and its index among the walls' laws and
    /// forces.
    pub slot: usize,
    pub surface: usize,
    pub smooth_cos: f64,
    pub match_cos: f64,
    /// Its prescribed velocity (the contacts' relative velocity is the grain's less it).
    pub velocity: DVec3,
    /// The body it is the surface of, if any: its contacts move with the body's points, their
    /// effective mass is the pair's and their losses are the body's.
    pub body: Option<MeshBody>,
}

/// A mesh body's motion as its surface's contacts see it.
#[derive(Clone, Copy)]
pub(crate) struct MeshBody {
    pub centre: DVec3,
    pub vel: DVec3,
    pub omega: DVec3,
    pub mass: f64,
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
    pub fn all(pl: &ListView, n: usize, body_idx: &[u32], scans: &[usize]) -> Vec<Bounds> {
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

    /// The work of its force pass, for the threads' shares (`parallel::team`).
    pub fn weight(&self) -> u64 {
        (self.g1 - self.g0 + self.scan) as u64
    }
}

/// One block's slices of what its force pass writes (the rolling springs' empty where the
/// laws keep none).
pub(crate) struct Item<'a> {
    pub at: Bounds,
    pub acc: &'a mut [Acc],
    pub hist: &'a mut [DVec3],
    pub roll: &'a mut [DVec3],
    pub state: &'a mut [u8],
    pub touching: &'a mut [u32],
    /// Empty unless pair forces are recorded.
    pub out: &'a mut [PairOut],
    pub wall_hist: &'a mut [DVec3],
    pub wall_roll: &'a mut [DVec3],
    pub wall_key: &'a mut [DVec3],
    pub body_hist: &'a mut [DVec3],
    pub body_roll: &'a mut [DVec3],
}

/// A block's forces on the walls, its force and torque on the body, and its contacts' losses
/// (zero unless summed).
pub(crate) struct Partial {
    /// Walls, then meshes.
    pub on_wall: [DVec3; MAX_WALLS],
    /// The meshes' torques about the origin (zero for the walls).
    pub wall_torque: [DVec3; MAX_WALLS],
    pub on_body: DVec3,
    pub body_torque: DVec3,
    pub losses: KindLosses,
}

/// Losses (`law::Losses`) by kind of contact, each summed in the pass's order.
#[derive(Clone, Copy)]
pub(crate) struct KindLosses {
    pub pairs: Losses<f64>,
    /// The grains' contacts with the walls (and, in `World`, the body's).
    pub walls: Losses<f64>,
    /// The grains' contacts with the body.
    pub body: Losses<f64>,
}

impl Default for KindLosses {
    fn default() -> Self {
        Self {
            pairs: Losses::zero(),
            walls: Losses::zero(),
            body: Losses::zero(),
        }
    }
}

/// The law with its losses, added to `sum`: out of line, so that the block's force pass,
/// which inlines `contact_typed` at each of its wall and body sites, keeps the code it had
/// without the budget (`pairs::portable_losses`).
#[inline(never)]
fn evaluate_adding_losses<L: TypedLaw>(
    c: &L,
    t: &Touch<f64>,
    s: &mut Springs<f64>,
    dt: f64,
    sum: &mut Losses<f64>,
) -> crate::contact::Exerted<f64> {
    let (e, l) = c.evaluate_losses(t, s, dt);
    sum.add(&l);
    e
}

/// The law on one scalar contact with its springs (`roll`: the rolling spring, if kept); its
/// losses added to `lost` if given.
#[inline(always)]
pub(crate) fn contact(
    law: &ContactLaw,
    t: &Touch<f64>,
    hist: &mut DVec3,
    roll: Option<&mut DVec3>,
    dt: f64,
    lost: Option<&mut Losses<f64>>,
) -> ContactForce {
    dispatch!(*law, |c| contact_called(&c, t, hist, roll, dt, lost))
}

/// `contact_typed` called from `contact`'s arms (one copy per kernel type: `block_typed`).
#[inline(never)]
fn contact_called<L: TypedLaw>(
    c: &L,
    t: &Touch<f64>,
    hist: &mut DVec3,
    roll: Option<&mut DVec3>,
    dt: f64,
    lost: Option<&mut Losses<f64>>,
) -> ContactForce {
    contact_typed(c, t, hist, roll, dt, lost)
}

/// `contact` with the law's sub-models as types.
#[inline(always)]
pub(crate) fn contact_typed<L: TypedLaw>(
    c: &L,
    t: &Touch<f64>,
    hist: &mut DVec3,
    roll: Option<&mut DVec3>,
    dt: f64,
    lost: Option<&mut Losses<f64>>,
) -> ContactForce {
    let mut s = Springs {
        tangential: (*hist).into(),
        model: roll.as_ref().map_or(V3::zero(), |r| (**r).into()),
    };
    let e = match lost {
        Some(sum) => evaluate_adding_losses(c, t, &mut s, dt, sum),
        None => c.evaluate(t, &mut s, dt),
    };
    *hist = s.tangential.into();
    if let Some(r) = roll {
        *r = s.model.into();
    }
    e.into()
}

/// A grain's contact with a wall.
#[inline(always)]
pub(crate) fn wall_touch(
    delta: f64,
    n: DVec3,
    r: f64,
    vel: DVec3,
    omega: DVec3,
    mass: f64,
) -> Touch<f64> {
    Touch {
        delta,
        n: n.into(),
        sqrt_r_star: r.sqrt(),
        v_rel: (vel + (r * omega).cross(n)).into(),
        w_rel: omega.into(),
        m_star: mass,
    }
}

/// A grain (A) touching the body (B): the touch, if they overlap.
#[inline(always)]
pub(crate) fn body_touch(
    pos: DVec3,
    vel: DVec3,
    omega: DVec3,
    ra: f64,
    ma: f64,
    b: &BodyNow,
) -> Option<Touch<f64>> {
    let d = b.pos - pos;
    let sum = ra + b.radius;
    if !geometry::spheres_touch(d, sum) {
        return None;
    }
    let (delta, n) = geometry::spheres::<f64>(d.into(), sum);
    let nd: DVec3 = n.into();
    Some(Touch {
        delta,
        n,
        sqrt_r_star: (ra * b.radius / sum).sqrt(),
        v_rel: (vel - b.vel + (ra * omega + b.radius * b.omega).cross(nd)).into(),
        w_rel: (omega - b.omega).into(),
        m_star: ma * b.mass / (ma + b.mass),
    })
}

/// The torque a contact gives its body A of radius `r`: r (n x F_t), plus the rolling torque
/// where the law has one (not added otherwise: +0 would turn a -0 into +0).
#[inline(always)]
pub(crate) fn torque_on_a(law: &ContactLaw, r: f64, c: &ContactForce) -> DVec3 {
    if !law.models.rolling.is_active() {
        r * c.lever
    } else {
        r * c.lever + c.roll
    }
}

/// The torque on B (radius `r`).
#[inline(always)]
pub(crate) fn torque_on_b(law: &ContactLaw, r: f64, c: &ContactForce) -> DVec3 {
    if !law.models.rolling.is_active() {
        r * c.lever
    } else {
        r * c.lever - c.roll
    }
}

impl Forces<'_> {
    /// The block's grains start from gravity, their walls and the body; then its pairs. Each
    /// combination of the grain law's sub-model kernels is a copy of this pass of its own
    /// (`dispatch!`).
    pub fn block(&self, it: Item) -> Partial {
        let law = *self.law;
        // The precision chosen here, once per block, so that the `f64` pass is the code it was
        // without the option (a test of it in the pass cost that 2.4 % more instructions).
        match self.precision {
            Precision::F64 => dispatch!(law, |c| self.block_typed::<_, false>(&c, it)),
            Precision::F32 => dispatch!(law, |c| self.block_typed::<_, true>(&c, it)),
        }
    }

    /// `block_with` called, not inlined into `dispatch!`'s arms: models that share a kernel
    /// type (`NormalModel::Kernel`, ...) then share this compiled copy of the pass, where an arm of
    /// its own per model would copy the whole pass into each.
    #[inline(never)]
    fn block_typed<L: TypedLaw, const SINGLE: bool>(&self, c: &L, it: Item) -> Partial {
        self.block_with::<L, SINGLE>(c, it)
    }

    #[inline(always)]
    fn block_with<L: TypedLaw, const SINGLE: bool>(&self, c: &L, it: Item) -> Partial {
        // The walls' and the body's laws with the grain law's sub-model types where they are of
        // the same kinds (always, unless set otherwise), so that their contacts are not
        // dispatched one by one.
        let typed_walls: [Option<L>; MAX_WALLS] =
            std::array::from_fn(|w| self.wall_laws.get(w).and_then(L::of));
        let typed_body: Option<L> = L::of(self.body_law);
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
        let wall_roll = !it.wall_roll.is_empty();
        let mut on_wall = [DVec3::ZERO; MAX_WALLS];
        let mut wall_torque = [DVec3::ZERO; MAX_WALLS];
        let (mut on_body, mut body_torque) = (DVec3::ZERO, DVec3::ZERO);
        let mut lost = KindLosses::default();
        let summed = self.losses;
        // The next block's grains are read by this block's pairs into it (half of the
        // crossing pairs, measured at 415k grains) before that block's own pass brings them
        // in: fetch them into L2 meanwhile, one grain per grain of this block. 415k grains,
        // 7 interleaved pairs: force pass 64.3 -> 59.7 ns per particle-step (medians, lower
        // in 6 of 7); 26k and 7k: no change.
        let next = pos.len().saturating_sub(g1).min(own);
        // The block's own slices, as long as `acc[..own]`, so that its loop's reads need no
        // bounds check.
        let (mass, near_wall) = (&self.mass[g0..g1], &self.near_wall[g0..g1]);
        for (l, a) in acc[..own].iter_mut().enumerate() {
            let k = g0 + l;
            if l < next {
                prefetch(pos.as_ptr().wrapping_add(g1 + l));
                prefetch(vel.as_ptr().wrapping_add(g1 + l));
                prefetch(omega.as_ptr().wrapping_add(g1 + l));
                prefetch(radius.as_ptr().wrapping_add(g1 + l));
            }
            let mut fk = mass[l] * self.gravity;
            let mut tk = DVec3::ZERO;
            // Only grains within a skin of a wall at the last rebuild can touch it; the
            // others' wall springs are zero already.
            if near_wall[l] != 0 {
                for (wi, wall) in self.walls.iter().enumerate() {
                    let s = l * self.stride + wi;
                    let h = &mut it.wall_hist[s];
                    match wall.shape.touch(pos[k], radius[k]) {
                        Some((delta, nrm)) => {
                            let law = &self.wall_laws[wi];
                            let t = wall_touch(delta, nrm, radius[k], vel[k], omega[k], mass[l]);
                            let roll = wall_roll.then(|| &mut it.wall_roll[s]);
                            let sum = summed.then_some(&mut lost.walls);
                            let c = match &typed_walls[wi] {
                                Some(cw) => contact_typed(cw, &t, h, roll, hist_dt, sum),
                                None => contact(law, &t, h, roll, hist_dt, sum),
                            };
                            fk += c.force;
                            tk += torque_on_a(law, radius[k], &c);
                            on_wall[wi] -= c.force;
                        }
                        None => {
                            *h = DVec3::ZERO;
                            if wall_roll {
                                it.wall_roll[s] = DVec3::ZERO;
                            }
                        }
                    }
                }
                for mv in self.meshes {
                    let base = l * self.stride + mv.slot;
                    let tris = &mv.tris[mv.start[k] as usize..mv.start[k + 1] as usize];
                    let touches =
                        contacts::touches(mv.mesh, tris, pos[k], radius[k], mv.smooth_cos);
                    let keys = &mut it.wall_key[base..base + SLOTS];
                    if touches.len == 0 && keys.iter().all(|k| *k == DVec3::ZERO) {
                        // No contact now nor at the last step: its springs are zero already.
                        continue;
                    }
                    let (slots, free) = contacts::take_slots(&touches, keys, mv.match_cos);
                    let law = &self.wall_laws[mv.surface];
                    for (m, &s) in touches.as_slice().iter().zip(&slots) {
                        let t = match &mv.body {
                            None => {
                                let v = vel[k] - mv.velocity;
                                wall_touch(m.delta, m.n, radius[k], v, omega[k], mass[l])
                            }
                            Some(b) => {
                                let v = vel[k] - (b.vel + b.omega.cross(m.point - b.centre));
                                let m_star = mass[l] * b.mass / (mass[l] + b.mass);
                                wall_touch(m.delta, m.n, radius[k], v, omega[k], m_star)
                            }
                        };
                        let h = &mut it.wall_hist[base + s];
                        let roll = wall_roll.then(|| &mut it.wall_roll[base + s]);
                        let sum = summed.then_some(if mv.body.is_some() {
                            &mut lost.body
                        } else {
                            &mut lost.walls
                        });
                        let c = match &typed_walls[mv.surface] {
                            Some(cw) => contact_typed(cw, &t, h, roll, hist_dt, sum),
                            None => contact(law, &t, h, roll, hist_dt, sum),
                        };
                        fk += c.force;
                        tk += torque_on_a(law, radius[k], &c);
                        on_wall[mv.surface] -= c.force;
                        wall_torque[mv.surface] -= m.point.cross(c.force);
                    }
                    for s in (0..SLOTS).filter(|&s| free[s]) {
                        it.wall_hist[base + s] = DVec3::ZERO;
                        if wall_roll {
                            it.wall_roll[base + s] = DVec3::ZERO;
                        }
                    }
                }
            }
            *a = Acc::new(fk, tk);
        }
        if let Some(b) = &self.body {
            let body_roll = !it.body_roll.is_empty();
            for (m, h) in it.body_hist.iter_mut().enumerate() {
                let k = self.body_idx[m0 + m] as usize;
                let ra = radius[k];
                let Some(t) = body_touch(pos[k], vel[k], omega[k], ra, self.mass[k], b) else {
                    *h = DVec3::ZERO;
                    if body_roll {
                        it.body_roll[m] = DVec3::ZERO;
                    }
                    continue;
                };
                let law = self.body_law;
                let roll = body_roll.then(|| &mut it.body_roll[m]);
                let sum = summed.then_some(&mut lost.body);
                let c = match &typed_body {
                    Some(cb) => contact_typed(cb, &t, h, roll, hist_dt, sum),
                    None => contact(law, &t, h, roll, hist_dt, sum),
                };
                let a = &mut acc[k - g0];
                a.force += c.force;
                a.torque += torque_on_a(law, ra, &c);
                on_body -= c.force;
                body_torque += torque_on_b(law, b.radius, &c);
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
        let roll = if it.roll.is_empty() {
            it.roll
        } else {
            &mut it.roll[..m]
        };
        let l = &self.list;
        lost.pairs = pair_pass::<L, SINGLE>(
            c,
            PairBlock {
                hist_dt,
                losses: summed,
                g0,
                pos,
                vel,
                omega,
                radius,
                mass: self.mass,
                i: &l.i[k0..k0 + m],
                j: &l.j[k0..k0 + m],
                sqrt_r_star: &l.sqrt_r_star[k0..k0 + m],
                target: &l.target[k0..k0 + m],
                state: &mut it.state[..m],
                hist: &mut it.hist[..m],
                roll,
                touching: &mut it.touching[..m + TOUCH_SLACK],
                acc,
                out,
            },
        );
        Partial {
            on_wall,
            wall_torque,
            on_body,
            body_torque,
            losses: lost,
        }
    }
}

/// Ask for the line holding `x` in L2 (a hint: no effect on any value). A pointer, not a
/// reference: a prefetch faults on no address, so its index needs no bounds check.
#[inline(always)]
fn prefetch<T>(x: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing into the program and faults on no address.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T1>(x as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}
/// The pair pass on one block with the law `c`: in single precision, the one kernel of that
/// precision; in `f64`, the fastest kernel this CPU runs.
#[inline(always)]
fn pair_pass<L: TypedLaw, const SINGLE: bool>(c: &L, b: PairBlock) -> Losses<f64> {
    if SINGLE {
        // SAFETY: the block's indices are in range (the list passed `PairList::validate`,
        // `World::validate`).
        return unsafe { crate::pipeline::pairs_f32::pairs(c, b) };
    }
    #[cfg(target_arch = "x86_64")]
    if crate::pipeline::avx512::available() {
        // SAFETY: the CPU has the features (checked above); the block's indices are in range
        // (as above).
        return unsafe { crate::pipeline::avx512::pairs(c, b) };
    }
    // SAFETY: the block's indices are in range (as above).
    unsafe { crate::pipeline::pairs::portable(c, b) }
}
