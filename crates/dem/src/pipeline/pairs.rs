//! The grain-pair pass over one block of the neighbour list (see `neighbor::PairList`): which
//! listed pairs touch, the contact law on the touching ones, and their forces summed into the
//! block's accumulators in pair order.
//!
//! The pass is written once (`skeleton::pass`); this file holds the portable kernel's way of
//! loading and storing a group of lanes (`Portable`: eight lanes of `wide::f64x8`, any CPU) and
//! the scalar pass 1 it shares with the single-precision kernel. The AVX-512 kernel
//! (`avx512::Avx512`, chosen at run time) gives the same bits.

use crate::contact::geometry;
use crate::contact::lanes::{F8, V3};
use crate::contact::law::{Exerted, Losses, Springs, Touch, TypedLaw};
use crate::neighbor::PairOut;
use crate::pipeline::block::{PairBlock, add_lanes};
use crate::pipeline::skeleton::{Lanes, Loaded, pass};
use glam::DVec3;

/// Contacts per group of the portable kernel.
const LANES: usize = 8;

/// The portable kernel. Inlined into the block's force pass: measured 4 % fewer instructions
/// there than called (callgrind, 8 cm bed, 300 steps: 5.16 -> 4.97 G in the pass).
///
/// Returns the block's losses (zero unless `b.losses`): the touching pairs' summed in their
/// order, as the AVX-512 kernel sums them.
///
/// Indexes without bounds checks, each of which cost a compare and a branch per grain read:
/// 18 % fewer instructions in the force pass without them (callgrind, 8 cm bed:
/// `results/portable-mix-2026-12-22/`).
///
/// # Safety
/// The block's indices are in range, as `PairList::validate` checks: i and j below the grain
/// count, i - g0 and `target` below the accumulators' count. `PairBlock::check` (called by the
/// pass) checks the slices' lengths.
#[inline(always)]
pub(crate) unsafe fn portable<L: TypedLaw>(c: &L, b: PairBlock) -> Losses<f64> {
    // SAFETY: the caller's.
    unsafe {
        if b.losses {
            portable_losses(c, b)
        } else {
            pass::<Portable, L, false>(c, b)
        }
    }
}

/// The pass with its losses, called rather than inlined: a second copy of the pass inlined
/// into the block's force pass cost the pass without them 1.6 % more instructions
/// (callgrind, 8 cm bed), as the inliner then left more of the loop's helpers out of line.
///
/// # Safety
/// As `portable`.
#[inline(never)]
unsafe fn portable_losses<L: TypedLaw>(c: &L, b: PairBlock) -> Losses<f64> {
    // SAFETY: the caller's.
    unsafe { pass::<Portable, L, true>(c, b) }
}

/// Pass 1, branch-free (about half the listed pairs touch, at random): the touching ones
/// listed in `touching`, each pair's touching bits shifted. Returns how many touch.
///
/// # Safety
/// Every index in `ii` and `jj` is below `pos.len()` and `radius.len()`.
#[inline(always)]
pub(crate) unsafe fn touching_pass<L: TypedLaw>(
    pos: &[DVec3],
    radius: &[f64],
    ii: &[u32],
    jj: &[u32],
    state: &mut [u8],
    touching: &mut [u32],
) -> usize {
    let m = state.len();
    assert!(ii.len() == m && jj.len() == m && touching.len() > m);
    let mut nt = 0;
    for k in 0..m {
        // SAFETY: k < m, the length of ii, jj and state (asserted), nt <= k < the length of
        // `touching`; the grains' indices are the caller's.
        unsafe {
            let (a, b) = (*ii.get_unchecked(k) as usize, *jj.get_unchecked(k) as usize);
            let d = *pos.get_unchecked(b) - *pos.get_unchecked(a);
            let t = L::touches(
                d.length_squared(),
                *radius.get_unchecked(a) + *radius.get_unchecked(b),
            );
            let s = state.get_unchecked_mut(k);
            *s = ((*s & 1) << 1) | t as u8;
            *touching.get_unchecked_mut(nt) = k as u32;
            nt += t as usize;
        }
    }
    nt
}

/// The group's pairs (the touching entries `g..g + LANES`, a short last group repeating its
/// last pair in the spare lanes, whose results are not used).
#[inline(always)]
pub(crate) unsafe fn group_pairs(b: &PairBlock, g: usize, count: usize) -> [usize; LANES] {
    // SAFETY: g + l < g + count, entries pass 1 wrote.
    std::array::from_fn(|l| unsafe { *b.touching.get_unchecked(g + l.min(count - 1)) } as usize)
}

/// The portable kernel's lanes: each lane's grains read one by one, the law on `F8`.
pub(crate) struct Portable;

// SAFETY: its unchecked reads and writes are of pairs k < m (entries pass 1 wrote), their
// grains and accumulators, in range by the caller's contract.
unsafe impl Lanes for Portable {
    type R = F8;
    type Group = [usize; LANES];
    type Scratch = ();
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
        _: &mut (),
    ) -> Loaded<F8, Self::Group> {
        // SAFETY: the caller's.
        let ks = unsafe { group_pairs(b, g, count) };
        let mut d = [DVec3::ZERO; LANES];
        let mut vlin = [DVec3::ZERO; LANES];
        let mut spin = [DVec3::ZERO; LANES];
        let mut wrel = [DVec3::ZERO; LANES];
        let mut h = [DVec3::ZERO; LANES];
        let mut hr = [DVec3::ZERO; LANES];
        let mut ra = [0.0; LANES];
        let mut rb = [0.0; LANES];
        let mut sr = [0.0; LANES];
        let mut ms = [0.0; LANES];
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
                let (ra_, rb_) = (*b.radius.get_unchecked(a), *b.radius.get_unchecked(j));
                d[l] = pb - pa;
                vlin[l] = *b.vel.get_unchecked(a) - *b.vel.get_unchecked(j);
                spin[l] = ra_ * wa + rb_ * wb;
                // A contact that just began starts from zero springs (+0, as the AVX-512
                // kernel's masked load gives).
                let was = (*b.state.get_unchecked(k) >> 1) & 1 != 0;
                h[l] = if was {
                    *b.hist.get_unchecked(k)
                } else {
                    DVec3::ZERO
                };
                if L::ROLLING {
                    wrel[l] = wa - wb;
                }
                if L::MODEL_HISTORY {
                    hr[l] = if was {
                        *b.roll.get_unchecked(k)
                    } else {
                        DVec3::ZERO
                    };
                }
                if L::NEEDS_MASS {
                    let (ma, mb) = (*b.mass.get_unchecked(a), *b.mass.get_unchecked(j));
                    ms[l] = ma * mb / (ma + mb);
                }
                ra[l] = ra_;
                rb[l] = rb_;
                sr[l] = *b.sqrt_r_star.get_unchecked(k);
            }
        }
        let (ra, rb) = (F8::new(ra), F8::new(rb));
        let (delta, n) = geometry::spheres(V3::from_lanes(d), ra + rb);
        let v_rel = V3::from_lanes(vlin).add(V3::from_lanes(spin).cross(n));
        Loaded {
            group: ks,
            touch: Touch {
                delta,
                n,
                sqrt_r_star: F8::new(sr),
                v_rel,
                w_rel: V3::from_lanes(wrel),
                m_star: F8::new(ms),
            },
            springs: Springs {
                tangential: V3::from_lanes(h),
                model: V3::from_lanes(hr),
            },
            ra,
            rb,
        }
    }

    #[inline(always)]
    fn add_losses(sum: &mut Losses<f64>, l: &Losses<F8>, count: usize) {
        let a = |x: F8| x.to_array();
        add_lanes(
            sum,
            [a(l.damping), a(l.friction), a(l.rolling), a(l.stiffening)],
            count,
        );
    }

    #[inline(always)]
    unsafe fn store<L: TypedLaw>(
        b: &mut PairBlock,
        group: &Self::Group,
        s: &Springs<F8>,
        e: &Exerted<F8>,
        ta: V3<F8>,
        tb: V3<F8>,
        count: usize,
    ) {
        let ks = group;
        let (ta, tb) = (ta.to_lanes(), tb.to_lanes());
        let (f, h4) = (e.force.to_lanes(), s.tangential.to_lanes());
        let r4 = if L::MODEL_HISTORY {
            s.model.to_lanes()
        } else {
            [DVec3::ZERO; LANES]
        };
        // In pair order, so that each sum's order is fixed.
        for l in 0..count {
            let k = ks[l];
            // SAFETY: as for the impl.
            unsafe {
                let (a, t) = (
                    *b.i.get_unchecked(k) as usize - b.g0,
                    *b.target.get_unchecked(k) as usize,
                );
                let acc_a = b.acc.get_unchecked_mut(a);
                acc_a.force += f[l];
                acc_a.torque += ta[l];
                let acc_b = b.acc.get_unchecked_mut(t);
                acc_b.force -= f[l];
                acc_b.torque += tb[l];
                *b.hist.get_unchecked_mut(k) = h4[l];
                if L::MODEL_HISTORY {
                    *b.roll.get_unchecked_mut(k) = r4[l];
                }
            }
        }
        if !b.out.is_empty() {
            let lv = e.lever.to_lanes();
            for l in 0..count {
                b.out[ks[l]] = PairOut {
                    force: f[l],
                    lever: lv[l],
                };
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::contact::{ContactLaw, Damping, Rolling};
    use crate::material::{Material, ShearForm};
    use crate::neighbor::Acc;
    use crate::pipeline::block::TOUCH_SLACK;

    /// Random grains in a box, the pairs of the first `own` grains within a skin, laid out as
    /// one block (j beyond the block goes to a slot), random springs and touching bits.
    pub(crate) struct Case {
        pub pos: Vec<DVec3>,
        pub vel: Vec<DVec3>,
        pub omega: Vec<DVec3>,
        pub radius: Vec<f64>,
        pub mass: Vec<f64>,
        pub i: Vec<u32>,
        pub j: Vec<u32>,
        pub sr: Vec<f64>,
        pub target: Vec<u32>,
        pub state: Vec<u8>,
        pub hist: Vec<DVec3>,
        pub roll: Vec<DVec3>,
        pub acc: Vec<Acc>,
        pub out: Vec<PairOut>,
    }

    pub(crate) fn case(seed: u64, slow: bool) -> Case {
        let mut s = seed;
        let mut u = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 700;
        let own = 500;
        let mut c = Case {
            pos: Vec::new(),
            vel: Vec::new(),
            omega: Vec::new(),
            radius: Vec::new(),
            mass: Vec::new(),
            i: Vec::new(),
            j: Vec::new(),
            sr: Vec::new(),
            target: Vec::new(),
            state: Vec::new(),
            hist: Vec::new(),
            roll: Vec::new(),
            acc: Vec::new(),
            out: Vec::new(),
        };
        let v = if slow { 1e-4 } else { 0.5 };
        for _ in 0..n {
            c.pos.push(DVec3::new(u(), u(), u()) * 0.02);
            c.vel.push((DVec3::new(u(), u(), u()) - 0.5) * v);
            c.omega.push((DVec3::new(u(), u(), u()) - 0.5) * 100.0 * v);
            c.radius.push(1.0e-3 * (1.0 + 0.3 * u()));
            c.mass.push(1.0e-5 * (1.0 + u()));
        }
        let mut slots = own as u32;
        for a in 0..own {
            for b in a + 1..n {
                let reach = c.radius[a] + c.radius[b] + 3e-4;
                if (c.pos[b] - c.pos[a]).length() < reach {
                    c.i.push(a as u32);
                    c.j.push(b as u32);
                    let (ra, rb) = (c.radius[a], c.radius[b]);
                    c.sr.push((ra * rb / (ra + rb)).sqrt());
                    if b < own {
                        c.target.push(b as u32);
                    } else {
                        c.target.push(slots);
                        slots += 1;
                    }
                    c.state.push((u() * 4.0) as u8);
                    let h = if u() < 0.2 {
                        DVec3::ZERO
                    } else {
                        (DVec3::new(u(), u(), u()) - 0.5) * if slow { 1e-9 } else { 2e-5 }
                    };
                    c.hist.push(h);
                    c.roll.push((DVec3::new(u(), u(), u()) - 0.5) * 1e-9);
                }
            }
        }
        c.acc = (0..slots)
            .map(|k| {
                let f = DVec3::new(k as f64, -1.0, 0.5) * 1e-3;
                Acc::new(if k < own as u32 { f } else { DVec3::ZERO }, -f)
            })
            .collect();
        c.out = vec![PairOut::default(); c.i.len()];
        c
    }

    pub(crate) type Kernel = fn(&ContactLaw, PairBlock) -> Losses<f64>;

    pub(crate) fn run(c: &mut Case, law: &ContactLaw, kernel: Kernel, losses: bool) -> Losses<f64> {
        let mut touching = vec![0; c.i.len() + TOUCH_SLACK];
        let mut none = Vec::new();
        let roll = if law.models.keeps_model_slot() {
            &mut c.roll
        } else {
            &mut none
        };
        kernel(
            law,
            PairBlock {
                hist_dt: 1.5e-6,
                losses,
                g0: 0,
                pos: &c.pos,
                vel: &c.vel,
                omega: &c.omega,
                radius: &c.radius,
                mass: &c.mass,
                i: &c.i,
                j: &c.j,
                sqrt_r_star: &c.sr,
                target: &c.target,
                state: &mut c.state,
                hist: &mut c.hist,
                roll,
                touching: &mut touching,
                acc: &mut c.acc,
                out: &mut c.out,
            },
        )
    }

    /// The pass written plainly, pair by pair with the scalar law: what both kernels must give,
    /// the losses summed in pair order.
    pub(crate) fn reference(law: &ContactLaw, b: PairBlock) -> Losses<f64> {
        let mut lost = Losses::zero();
        for k in 0..b.state.len() {
            let (a, j) = (b.i[k] as usize, b.j[k] as usize);
            let (ra, rb) = (b.radius[a], b.radius[j]);
            let d = b.pos[j] - b.pos[a];
            let touch = d.length_squared() < (ra + rb) * (ra + rb);
            let prev = b.state[k] & 1;
            b.state[k] = (prev << 1) | touch as u8;
            if !touch {
                continue;
            }
            let dist = d.length();
            let n = if dist > 0.0 {
                d * (1.0 / dist)
            } else {
                DVec3::Z
            };
            let v_rel = b.vel[a] - b.vel[j] + (ra * b.omega[a] + rb * b.omega[j]).cross(n);
            let zero = |v: DVec3| if prev != 0 { v } else { DVec3::ZERO };
            let rolling = law.models.keeps_model_slot();
            let t = Touch {
                delta: ra + rb - dist,
                n: n.into(),
                sqrt_r_star: b.sqrt_r_star[k],
                v_rel: v_rel.into(),
                w_rel: (b.omega[a] - b.omega[j]).into(),
                m_star: b.mass[a] * b.mass[j] / (b.mass[a] + b.mass[j]),
            };
            let mut s = Springs {
                tangential: zero(b.hist[k]).into(),
                model: if rolling {
                    zero(b.roll[k])
                } else {
                    DVec3::ZERO
                }
                .into(),
            };
            let (e, l) = law.evaluate_losses(&t, &mut s, b.hist_dt);
            if b.losses {
                lost.add(&l);
            }
            let c: crate::contact::ContactForce = e.into();
            b.hist[k] = s.tangential.into();
            if rolling {
                b.roll[k] = s.model.into();
            }
            let (ia, tg) = (a - b.g0, b.target[k] as usize);
            let active = law.models.rolling.is_active();
            b.acc[ia].force += c.force;
            b.acc[ia].torque += if active {
                c.lever * ra + c.roll
            } else {
                c.lever * ra
            };
            b.acc[tg].force -= c.force;
            b.acc[tg].torque += if active {
                c.lever * rb - c.roll
            } else {
                c.lever * rb
            };
            if !b.out.is_empty() {
                b.out[k] = PairOut {
                    force: c.force,
                    lever: c.lever,
                };
            }
        }
        lost
    }

    /// The portable kernel, and the AVX-512 one where this CPU has it, against `reference`,
    /// bit for bit, over three steps of random blocks with fast (sliding) and slow (sticking)
    /// contacts, springs carried over and pairs crossing the block.
    #[test]
    fn kernels_give_the_bits_of_the_plain_pass() {
        let m = Material::paper_glass();
        let paper = ContactLaw::between(&m, &m, ShearForm::Mindlin, 3e-6, 0.5).unwrap();
        let laws = [
            paper,
            ContactLaw::between(
                &m,
                &m,
                ShearForm::Mindlin,
                Damping::tsuji(0.8).unwrap(),
                0.5,
            )
            .unwrap()
            .with_rolling(Rolling::Epsd2(crate::contact::Epsd2 { mu_r: 0.05 }))
            .unwrap(),
            paper
                .with_rolling(Rolling::ConstantTorque(crate::contact::ConstantTorque {
                    mu_r: 0.1,
                }))
                .unwrap(),
        ];
        // SAFETY: the cases' indices are in range (`case`).
        let portable: Kernel = |l, b| crate::contact::dispatch!(*l, |c| unsafe { portable(&c, b) });
        let mut kernels: Vec<(&str, Kernel)> = vec![("portable", portable)];
        #[cfg(target_arch = "x86_64")]
        if crate::pipeline::avx512::available() {
            kernels.push(("avx512", |l, b| {
                crate::contact::dispatch!(*l, |c| unsafe { crate::pipeline::avx512::pairs(&c, b) })
            }));
        }
        let bits = |v: &[DVec3]| -> Vec<[u64; 3]> {
            v.iter()
                .map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
                .collect()
        };
        let forces = |c: &Case| {
            bits(
                &c.acc
                    .iter()
                    .flat_map(|x| [x.force, x.torque])
                    .collect::<Vec<_>>(),
            )
        };
        let outs = |c: &Case| {
            bits(
                &c.out
                    .iter()
                    .flat_map(|x| [x.force, x.lever])
                    .collect::<Vec<_>>(),
            )
        };
        let mut cases = vec![
            (1, false, 0),
            (2, false, 0),
            (3, true, 0),
            (4, true, 0),
            (5, false, 1),
            (6, true, 1),
            (7, false, 2),
        ];
        // Every normal and damping model of the registry that can go together, each set as
        // its `Setting` says, on a fast and a slow block: a model added to the list is checked
        // here without a line of its own.
        let mut laws = laws.to_vec();
        for normal in crate::contact::Normal::KEYS {
            let normal = crate::contact::Normal::from_params(normal, &[])
                .unwrap_or(Ok(crate::contact::Normal::Hooke(crate::contact::Hooke {
                    kn: 2e5,
                    kt: 2.0 / 7.0 * 2e5,
                })))
                .unwrap();
            for key in Damping::KEYS {
                use crate::contact::{Set, Setting};
                let defaults: Vec<f64> = Damping::params(key)
                    .unwrap()
                    .iter()
                    .map(|p| p.default)
                    .collect();
                let damping = match Damping::setting(key, &defaults).unwrap() {
                    Setting::Calibrated => Damping::build(key, Set::Coefficient(3e-6)),
                    Setting::Restitution => Damping::build(key, Set::Restitution(0.8)),
                    Setting::Given => Damping::build(key, Set::Params(&defaults)),
                }
                .unwrap();
                if !damping.fits(&normal) {
                    continue;
                }
                let law = paper
                    .with_normal(normal)
                    .unwrap()
                    .with_damping(damping)
                    .unwrap();
                laws.push(law);
                cases.push((11 + laws.len() as u64, false, laws.len() - 1));
                cases.push((12 + laws.len() as u64, true, laws.len() - 1));
            }
        }
        for (seed, slow, law) in cases {
            let law = laws[law];
            // A pair count that leaves a short last group.
            let seed = (seed..)
                .step_by(1000)
                .find(|&s| !case(s, slow).i.len().is_multiple_of(8))
                .unwrap();
            let mut want = case(seed, slow);
            assert!(
                want.i.len() > 500 && !want.i.len().is_multiple_of(8),
                "{} pairs",
                want.i.len()
            );
            let mut want_lost = Vec::new();
            for _ in 0..3 {
                want_lost.push(run(&mut want, &law, reference, true));
            }
            let lost_bits = |l: &[Losses<f64>]| -> Vec<[u64; 4]> {
                l.iter()
                    .map(|x| [x.damping, x.friction, x.rolling, x.stiffening].map(f64::to_bits))
                    .collect()
            };
            // Damping took energy each step, sliding did where contacts are fast, and no
            // mechanism did negative work.
            for l in &want_lost {
                assert!(
                    l.damping > 0.0 && l.friction >= 0.0 && l.rolling >= 0.0,
                    "{l:?}"
                );
            }
            let slid: f64 = want_lost.iter().map(|l| l.friction).sum();
            assert!(slow || slid > 0.0, "seed {seed}: no sliding");
            let touching = want.state.iter().filter(|&&s| s & 1 != 0).count();
            let crossing = want.target.iter().filter(|&&t| t >= 500).count();
            assert!(
                touching > 100 && crossing > 20,
                "{touching} touching, {crossing} crossing"
            );
            for &(name, kernel) in &kernels {
                for losses in [false, true] {
                    let mut got = case(seed, slow);
                    // Three steps, so that springs carry over and touching bits shift.
                    let lost: Vec<_> = (0..3)
                        .map(|_| run(&mut got, &law, kernel, losses))
                        .collect();
                    if losses {
                        assert_eq!(
                            lost_bits(&lost),
                            lost_bits(&want_lost),
                            "{name}, seed {seed}"
                        );
                    } else {
                        assert!(lost.iter().all(|l| *l == Losses::zero()), "{name}");
                    }
                    assert_eq!(got.state, want.state, "{name}, seed {seed}");
                    assert_eq!(bits(&got.hist), bits(&want.hist), "{name}, seed {seed}");
                    assert_eq!(bits(&got.roll), bits(&want.roll), "{name}, seed {seed}");
                    assert_eq!(forces(&got), forces(&want), "{name}, seed {seed}");
                    assert_eq!(outs(&got), outs(&want), "{name}, seed {seed}");
                }
            }
        }
    }
}
