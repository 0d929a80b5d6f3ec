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
//! machine and for every thread count, as for `f64`; they are not `f64`'s bits.

use crate::contact::geometry;
use crate::contact::lanes::{F8, Real, S8, V3};
use crate::contact::law::{Losses, Springs, Touch, TypedLaw};
use crate::neighbor::PairOut;
use crate::pipeline::block::{PairBlock, add_lanes};
use crate::pipeline::pairs::touching_pass;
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
    b.check(L::ROLLING_HISTORY);
    // SAFETY: the caller's.
    unsafe {
        if b.losses {
            pairs_with::<L, true>(c, b)
        } else {
            pairs_with::<L, false>(c, b)
        }
    }
}

/// # Safety
/// As `pairs`.
#[inline(always)]
unsafe fn pairs_with<L: TypedLaw, const LOSSES: bool>(c: &L, b: PairBlock) -> Losses<f64> {
    let PairBlock {
        hist_dt,
        losses: _,
        g0,
        pos,
        vel,
        omega,
        radius,
        mass,
        i: ii,
        j: jj,
        sqrt_r_star: srs,
        target,
        state,
        hist,
        roll,
        touching,
        acc,
        out,
    } = b;
    // SAFETY: the caller's (the grains' indices).
    let nt = unsafe { touching_pass::<L>(pos, radius, ii, jj, state, touching) };
    let mut lost = Losses::zero();
    let mut w = Fill::default();
    for g in (0..nt).step_by(LANES) {
        // SAFETY (this block's unchecked reads and writes): as in `pairs::portable`: g + l < nt
        // <= m, entries pass 1 wrote, each a pair below the pair slices' length (`check`),
        // its grains' and accumulators' indices the caller's.
        let ks: [usize; LANES] =
            std::array::from_fn(
                |l| unsafe { *touching.get_unchecked((g + l).min(nt - 1)) } as usize
            );
        for l in 0..LANES {
            let k = ks[l];
            // SAFETY: as for `ks`.
            unsafe {
                let (a, b) = (*ii.get_unchecked(k) as usize, *jj.get_unchecked(k) as usize);
                let (pa, pb) = (*pos.get_unchecked(a), *pos.get_unchecked(b));
                let (wa, wb) = (*omega.get_unchecked(a), *omega.get_unchecked(b));
                let (ra, rb) = (*radius.get_unchecked(a), *radius.get_unchecked(b));
                put(&mut w.d, l, pb - pa);
                put(
                    &mut w.vlin,
                    l,
                    *vel.get_unchecked(a) - *vel.get_unchecked(b),
                );
                put(&mut w.spin, l, ra * wa + rb * wb);
                let was = (*state.get_unchecked(k) >> 1) & 1 != 0;
                let h = if was {
                    *hist.get_unchecked(k)
                } else {
                    DVec3::ZERO
                };
                put(&mut w.h, l, h);
                if L::ROLLING {
                    put(&mut w.wrel, l, wa - wb);
                }
                if L::ROLLING_HISTORY {
                    let hr = if was {
                        *roll.get_unchecked(k)
                    } else {
                        DVec3::ZERO
                    };
                    put(&mut w.hr, l, hr);
                }
                if L::NEEDS_MASS {
                    let (ma, mb) = (*mass.get_unchecked(a), *mass.get_unchecked(b));
                    w.ms[l] = ma * mb / (ma + mb);
                }
                w.ra[l] = ra;
                w.rb[l] = rb;
                w.sr[l] = *srs.get_unchecked(k);
            }
        }
        let (delta, n) = geometry::spheres(
            V3::new(F8::new(w.d[0]), F8::new(w.d[1]), F8::new(w.d[2])),
            F8::new(w.ra) + F8::new(w.rb),
        );
        let n64 = n;
        let (ra, rb, n) = (single(w.ra), single(w.rb), to_single(n));
        let t = Touch {
            delta: single(delta.to_array()),
            n,
            sqrt_r_star: single(w.sr),
            v_rel: load(&w.vlin).add(load(&w.spin).cross(n)),
            w_rel: load(&w.wrel),
            m_star: single(w.ms),
        };
        let mut s = Springs {
            tangential: load(&w.h),
            rolling: load(&w.hr),
        };
        if LOSSES {
            // The losses in f64, from the same state: a damping loss is the small difference
            // of the normal force and its elastic part, which single precision makes wrong by
            // about 1 % in a bed at rest. The forces are the f32 law's, as without the budget.
            let double =
                |v: &[[f64; LANES]; 3]| V3::new(F8::new(v[0]), F8::new(v[1]), F8::new(v[2]));
            let t = Touch {
                delta,
                n: n64,
                sqrt_r_star: F8::new(w.sr),
                v_rel: double(&w.vlin).add(double(&w.spin).cross(n64)),
                w_rel: double(&w.wrel),
                m_star: F8::new(w.ms),
            };
            let mut s = Springs {
                tangential: double(&w.h),
                rolling: double(&w.hr),
            };
            let (_, l) = c.evaluate_losses(&t, &mut s, F8::splat(hist_dt));
            let a = |x: F8| x.to_array();
            add_lanes(
                &mut lost,
                [a(l.damping), a(l.friction), a(l.rolling), a(l.stiffening)],
                LANES.min(nt - g),
            );
        }
        let e = c.evaluate(&t, &mut s, <S8 as Real>::splat(hist_dt));
        let (mut ta, mut tb) = (e.lever.scale(ra), e.lever.scale(rb));
        if L::ROLLING {
            ta = ta.add(e.roll);
            tb = tb.sub(e.roll);
        }
        let (f, ta, tb, h) = (lanes(e.force), lanes(ta), lanes(tb), lanes(s.tangential));
        let hr = lanes(s.rolling);
        // In pair order, so that each sum's order is fixed.
        for l in 0..LANES.min(nt - g) {
            let k = ks[l];
            let fl = at(&f, l);
            // SAFETY: as for `ks`.
            unsafe {
                let (a, b) = (
                    *ii.get_unchecked(k) as usize - g0,
                    *target.get_unchecked(k) as usize,
                );
                let acc_a = acc.get_unchecked_mut(a);
                acc_a.force += fl;
                acc_a.torque += at(&ta, l);
                let acc_b = acc.get_unchecked_mut(b);
                acc_b.force -= fl;
                acc_b.torque += at(&tb, l);
                *hist.get_unchecked_mut(k) = at(&h, l);
                if L::ROLLING_HISTORY {
                    *roll.get_unchecked_mut(k) = at(&hr, l);
                }
            }
        }
        if !out.is_empty() {
            let lv = lanes(e.lever);
            for l in 0..LANES.min(nt - g) {
                out[ks[l]] = PairOut {
                    force: at(&f, l),
                    lever: at(&lv, l),
                };
            }
        }
    }
    lost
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
            if law.rolling.has_spring() {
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
