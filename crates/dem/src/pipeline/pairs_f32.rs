//! The pair pass in single precision (`Precision::F32`, an accuracy option): the portable
//! kernel's pass 1 and order (`pairs`), the law on eight contacts at a time in `f32`
//! (`lanes::S8`). Everything the law does not read stays `f64`: the grains' state, the springs
//! kept between steps, the sums into the accumulators, and each contact's overlap and normal,
//! computed in `f64` as the lanes are filled (the overlap is the small difference of two near
//! sums, which single precision could make negative for a pair pass 1 found touching).
//!
//! With the energy budget, each contact's losses are computed in `f64` from the same state
//! (the forces stay the `f32` law's, the same bits as without the budget).
//!
//! One kernel on every CPU (the AVX-512 one is `f64` only), so the bits are the same on every
//! machine and for every thread count, as for `f64`; they are not `f64`'s bits. The pass is
//! `skeleton::pass`; this file is how `Single` loads, evaluates and stores its lanes.

use crate::contact::geometry;
use crate::contact::lanes::{F8, S8, V3};
use crate::contact::law::{Exerted, Losses, Springs, Touch, TypedLaw};
use crate::neighbor::PairOut;
use crate::pipeline::block::{PairBlock, add_lanes};
use crate::pipeline::pairs::{group_pairs, touching_pass};
use crate::pipeline::skeleton::{Lanes, Loaded, pass};
use glam::DVec3;

const LANES: usize = 8;

/// Eight contacts' quantities, lane by lane (one array per component, so that each loads as
/// whole vectors), in `f64` as read: the overlap and normal are computed from them in `f64`
/// lanes, and everything goes to `f32` eight lanes at a time.
#[derive(Default)]
struct Fill {
    d: [[f64; LANES]; 3],
    vlin: [[f64; LANES]; 3],
    spin: [[f64; LANES]; 3],
    wrel: [[f64; LANES]; 3],
    h: [[f64; LANES]; 3],
    hr: [[f64; LANES]; 3],
    ra: [f64; LANES],
    rb: [f64; LANES],
    sr: [f64; LANES],
    ms: [f64; LANES],
    /// The step's time for the springs, in `f64` for the losses.
    dt: f64,
}

#[inline(always)]
fn put(v: &mut [[f64; LANES]; 3], l: usize, x: DVec3) {
    v[0][l] = x.x;
    v[1][l] = x.y;
    v[2][l] = x.z;
}

#[inline(always)]
fn single(a: [f64; LANES]) -> S8 {
    S8::new(a.map(|x| x as f32))
}

#[inline(always)]
fn load(v: &[[f64; LANES]; 3]) -> V3<S8> {
    V3::new(single(v[0]), single(v[1]), single(v[2]))
}

#[inline(always)]
fn double(v: &[[f64; LANES]; 3]) -> V3<F8> {
    V3::new(F8::new(v[0]), F8::new(v[1]), F8::new(v[2]))
}

#[inline(always)]
fn to_single(v: V3<F8>) -> V3<S8> {
    V3::new(
        single(v.x.to_array()),
        single(v.y.to_array()),
        single(v.z.to_array()),
    )
}

#[inline(always)]
fn lanes(v: V3<S8>) -> [[f64; LANES]; 3] {
    let d = |x: S8| x.to_array().map(f64::from);
    [d(v.x), d(v.y), d(v.z)]
}

/// The overlap and normal in `f64` from the lanes as read (what the law's `f32` lanes and the
/// losses' `f64` ones both start from).
#[inline(always)]
fn spheres64(w: &Fill) -> (F8, V3<F8>) {
    geometry::spheres(double(&w.d), F8::new(w.ra) + F8::new(w.rb))
}

#[inline(always)]
fn at(v: &[[f64; LANES]; 3], l: usize) -> DVec3 {
    DVec3::new(v[0][l], v[1][l], v[2][l])
}

/// The block's pair pass in single precision; returns its losses (zero unless `b.losses`).
///
/// # Safety
/// As `pairs::portable`: the block's indices are in range (`PairList::validate`).
#[inline(never)]
pub(crate) unsafe fn pairs<L: TypedLaw>(c: &L, b: PairBlock) -> Losses<f64> {
    // SAFETY: the caller's.
    unsafe {
        if b.losses {
            pass::<Single, L, true>(c, b)
        } else {
            pass::<Single, L, false>(c, b)
        }
    }
}

/// The single-precision kernel's lanes.
struct Single;

// SAFETY: as `pairs::Portable`'s: pairs pass 1 wrote, their grains and accumulators.
unsafe impl Lanes for Single {
    type R = S8;
    /// The group's pairs.
    type Group = [usize; LANES];
    /// The group's `f64` lanes, reused group after group (as read: the losses' source).
    type Scratch = Fill;
    const WIDTH: usize = LANES;

    #[inline(always)]
    unsafe fn touching<L: TypedLaw>(b: &mut PairBlock) -> usize {
        // SAFETY: the caller's.
        unsafe { touching_pass::<L>(b.pos, b.radius, b.i, b.j, b.state, b.touching) }
    }

    #[inline(always)]
    unsafe fn load<L: TypedLaw>(
        b: &PairBlock,
        g: usize,
        count: usize,
        w: &mut Fill,
    ) -> Loaded<S8, [usize; LANES]> {
        // SAFETY: the caller's.
        let ks = unsafe { group_pairs(b, g, count) };
        w.dt = b.hist_dt;
        for l in 0..LANES {
            let k = ks[l];
            // SAFETY: as for the impl.
            unsafe {
                let (a, j) = (
                    *b.i.get_unchecked(k) as usize,
                    *b.j.get_unchecked(k) as usize,
                );
                let (pa, pb) = (*b.pos.get_unchecked(a), *b.pos.get_unchecked(j));
                let (wa, wb) = (*b.omega.get_unchecked(a), *b.omega.get_unchecked(j));
                let (ra, rb) = (*b.radius.get_unchecked(a), *b.radius.get_unchecked(j));
                put(&mut w.d, l, pb - pa);
                put(
                    &mut w.vlin,
                    l,
                    *b.vel.get_unchecked(a) - *b.vel.get_unchecked(j),
                );
                put(&mut w.spin, l, ra * wa + rb * wb);
                let was = (*b.state.get_unchecked(k) >> 1) & 1 != 0;
                let h = if was {
                    *b.hist.get_unchecked(k)
                } else {
                    DVec3::ZERO
                };
                put(&mut w.h, l, h);
                if L::ROLLING {
                    put(&mut w.wrel, l, wa - wb);
                }
                if L::MODEL_HISTORY {
                    let hr = if was {
                        *b.roll.get_unchecked(k)
                    } else {
                        DVec3::ZERO
                    };
                    put(&mut w.hr, l, hr);
                }
                if L::NEEDS_MASS {
                    let (ma, mb) = (*b.mass.get_unchecked(a), *b.mass.get_unchecked(j));
                    w.ms[l] = ma * mb / (ma + mb);
                }
                w.ra[l] = ra;
                w.rb[l] = rb;
                w.sr[l] = *b.sqrt_r_star.get_unchecked(k);
            }
        }
        let (delta, n64) = spheres64(w);
        let n = to_single(n64);
        Loaded {
            touch: Touch {
                delta: single(delta.to_array()),
                n,
                sqrt_r_star: single(w.sr),
                v_rel: load(&w.vlin).add(load(&w.spin).cross(n)),
                w_rel: load(&w.wrel),
                m_star: single(w.ms),
            },
            springs: Springs {
                tangential: load(&w.h),
                model: load(&w.hr),
            },
            ra: single(w.ra),
            rb: single(w.rb),
            group: ks,
        }
    }

    /// The losses in f64, from the same state: a damping loss is the small difference of the
    /// normal force and its elastic part, which single precision makes wrong by about 1 % in a
    /// bed at rest. The forces are the f32 law's, as without the budget.
    #[inline(always)]
    fn evaluate<L: TypedLaw, const LOSSES: bool>(
        c: &L,
        w: &Fill,
        t: &Touch<S8>,
        s: &mut Springs<S8>,
        dt: S8,
        lost: &mut Losses<f64>,
        count: usize,
    ) -> Exerted<S8> {
        if LOSSES {
            let (delta, n) = spheres64(w);
            let t64 = Touch {
                delta,
                n,
                sqrt_r_star: F8::new(w.sr),
                v_rel: double(&w.vlin).add(double(&w.spin).cross(n)),
                w_rel: double(&w.wrel),
                m_star: F8::new(w.ms),
            };
            let mut s64 = Springs {
                tangential: double(&w.h),
                model: double(&w.hr),
            };
            let (_, l) = c.evaluate_losses(&t64, &mut s64, F8::splat(w.dt));
            let a = |x: F8| x.to_array();
            add_lanes(
                lost,
                [a(l.damping), a(l.friction), a(l.rolling), a(l.stiffening)],
                count,
            );
        }
        c.evaluate(t, s, dt)
    }

    #[inline(always)]
    fn add_losses(_: &mut Losses<f64>, _: &Losses<S8>, _: usize) {
        unreachable!("the single-precision kernel sums its losses in f64 (`evaluate`)")
    }

    #[inline(always)]
    unsafe fn store<L: TypedLaw>(
        b: &mut PairBlock,
        group: &[usize; LANES],
        s: &Springs<S8>,
        e: &Exerted<S8>,
        ta: V3<S8>,
        tb: V3<S8>,
        count: usize,
    ) {
        let ks = group;
        let (f, ta, tb) = (lanes(e.force), lanes(ta), lanes(tb));
        let (h, hr) = (lanes(s.tangential), lanes(s.model));
        // In pair order, so that each sum's order is fixed.
        for l in 0..count {
            let k = ks[l];
            let fl = at(&f, l);
            // SAFETY: as for the impl.
            unsafe {
                let (a, t) = (
                    *b.i.get_unchecked(k) as usize - b.g0,
                    *b.target.get_unchecked(k) as usize,
                );
                let acc_a = b.acc.get_unchecked_mut(a);
                acc_a.force += fl;
                acc_a.torque += at(&ta, l);
                let acc_b = b.acc.get_unchecked_mut(t);
                acc_b.force -= fl;
                acc_b.torque += at(&tb, l);
                *b.hist.get_unchecked_mut(k) = at(&h, l);
                if L::MODEL_HISTORY {
                    *b.roll.get_unchecked_mut(k) = at(&hr, l);
                }
            }
        }
        if !b.out.is_empty() {
            let lv = lanes(e.lever);
            for l in 0..count {
                b.out[ks[l]] = PairOut {
                    force: at(&f, l),
                    lever: at(&lv, l),
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactLaw, Damping, Rolling};
    use crate::material::{Material, ShearForm};
    use crate::pipeline::pairs::tests::{Case, Kernel, case, reference, run};

    /// The largest difference between `a` and `b`, over the largest size in `b`.
    fn worst(a: &[DVec3], b: &[DVec3]) -> f64 {
        let scale = b.iter().map(|x| x.abs().max_element()).fold(0.0, f64::max);
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (*x - *y).abs().max_element())
            .fold(0.0, f64::max);
        d / scale
    }

    fn forces(c: &Case) -> Vec<DVec3> {
        c.acc.iter().flat_map(|x| [x.force, x.torque]).collect()
    }

    /// The single-precision pass against the plain pass in `f64`, over three steps of random
    /// blocks (sliding and sticking contacts, springs carried over, pairs crossing the block):
    /// the same touching pairs, forces, torques and springs within single precision's
    /// rounding, not `f64`'s bits; and the same bits with the energy budget summed as
    /// without.
    #[test]
    fn the_single_precision_pass_is_the_plain_pass_within_its_rounding() {
        let m = Material::paper_glass();
        let paper = ContactLaw::between(&m, &m, ShearForm::Mindlin, 3e-6, 0.5).unwrap();
        let tsuji_rolling = ContactLaw::between(
            &m,
            &m,
            ShearForm::Mindlin,
            Damping::tsuji(0.8).unwrap(),
            0.5,
        )
        .unwrap()
        .with_rolling(Rolling::Epsd2(crate::contact::Epsd2 { mu_r: 0.05 }))
        .unwrap();
        // SAFETY: the cases' indices are in range (`case`).
        let single: Kernel = |l, b| crate::contact::dispatch!(*l, |c| unsafe { pairs(&c, b) });
        for (seed, slow, law) in [
            (1, false, paper),
            (3, true, paper),
            (5, false, tsuji_rolling),
        ] {
            let mut want = case(seed, slow);
            let mut want_lost = Losses::zero();
            for _ in 0..3 {
                want_lost.add(&run(&mut want, &law, reference, true));
            }
            let mut plain = case(seed, slow);
            for _ in 0..3 {
                run(&mut plain, &law, single, false);
            }
            let mut summed = case(seed, slow);
            let mut lost = Losses::zero();
            for _ in 0..3 {
                lost.add(&run(&mut summed, &law, single, true));
            }
            let bits = |v: &[DVec3]| -> Vec<[u64; 3]> {
                v.iter().map(|x| x.to_array().map(f64::to_bits)).collect()
            };
            assert_eq!(bits(&forces(&plain)), bits(&forces(&summed)), "seed {seed}");
            assert_eq!(bits(&plain.hist), bits(&summed.hist), "seed {seed}");
            assert_eq!(plain.state, want.state, "seed {seed}");
            assert!(
                bits(&forces(&plain)) != bits(&forces(&want)),
                "seed {seed}: f64's bits"
            );
            let (f, h) = (
                worst(&forces(&plain), &forces(&want)),
                worst(&plain.hist, &want.hist),
            );
            assert!(
                f < 1e-5 && h < 1e-5,
                "seed {seed}: forces {f:e}, springs {h:e}"
            );
            if law.models.keeps_model_slot() {
                let r = worst(&plain.roll, &want.roll);
                assert!(r < 1e-5, "seed {seed}: rolling springs {r:e}");
            }
            let outs = |c: &Case| -> Vec<DVec3> { c.out.iter().map(|o| o.force).collect() };
            assert!(worst(&outs(&plain), &outs(&want)) < 1e-5, "seed {seed}");
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            assert!(
                rel(lost.damping, want_lost.damping) < 1e-4
                    && (lost.friction - want_lost.friction).abs()
                        <= 1e-4 * want_lost.friction.max(want_lost.damping),
                "seed {seed}: {lost:?} against {want_lost:?}"
            );
        }
    }
}
