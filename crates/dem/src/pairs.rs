//! The grain-pair pass over one block of the neighbour list (see `neighbor::PairList`): which
//! listed pairs touch, the contact law on the touching ones, and their forces summed into the
//! block's accumulators in pair order.
//!
//! Two kernels give the same bits: `portable` (eight lanes of `wide::f64x8`, any CPU) and
//! `avx512::pairs` (x86-64 with AVX-512, chosen at run time), which loads its lanes with gather
//! instructions and keeps the law in 512-bit registers. `evaluate` picks one.

use crate::material::ContactLaw;
use crate::neighbor::{Acc, PairOut};
use crate::simd::{LANES, V3, hertz_mindlin_lanes};
use glam::DVec3;
use wide::f64x8 as F;

/// Entries a kernel may read past the touching count in `PairBlock::touching` (vector loads
/// of two whole groups).
pub(crate) const TOUCH_SLACK: usize = 16;

/// One block's pairs: the grain arrays whole, the block's slices of the pair arrays.
pub(crate) struct PairBlock<'a> {
    pub law: &'a ContactLaw,
    pub hist_dt: f64,
    /// First grain of the block: `acc[i - g0]` is grain i's sum.
    pub g0: usize,
    pub pos: &'a [DVec3],
    pub vel: &'a [DVec3],
    pub omega: &'a [DVec3],
    pub radius: &'a [f64],
    pub i: &'a [u32],
    pub j: &'a [u32],
    pub sqrt_r_star: &'a [f64],
    pub target: &'a [u32],
    pub state: &'a mut [u8],
    pub hist: &'a mut [DVec3],
    /// Scratch, `TOUCH_SLACK` longer than the block's pairs.
    pub touching: &'a mut [u32],
    pub acc: &'a mut [Acc],
    /// Each pair's force, when recorded (else empty).
    pub out: &'a mut [PairOut],
}

/// The pair pass on one block, with the fastest kernel this CPU runs.
pub(crate) fn evaluate(b: PairBlock) {
    #[cfg(target_arch = "x86_64")]
    if crate::avx512::available() {
        // SAFETY: the CPU has the features (checked above); the block's indices are in range
        // by construction of the list (`PairBlock::check`).
        unsafe { crate::avx512::pairs(b) };
        return;
    }
    portable(b);
}

impl PairBlock<'_> {
    /// The invariants the unchecked kernels rely on (debug builds check them).
    pub fn check(&self) {
        let (m, n) = (self.state.len(), self.pos.len());
        assert!(self.i.len() == m && self.j.len() == m && self.hist.len() == m);
        assert!(self.sqrt_r_star.len() >= m && self.target.len() >= m);
        assert!(self.touching.len() >= m + TOUCH_SLACK && (m as u64) < 1 << 31);
        assert!(self.vel.len() == n && self.omega.len() == n && self.radius.len() == n);
        assert!(self.out.is_empty() || self.out.len() == m);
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

/// The portable kernel: scalar pass 1, the law `LANES` pairs at a time.
pub(crate) fn portable(b: PairBlock) {
    b.check();
    let PairBlock {
        law,
        hist_dt,
        g0,
        pos,
        vel,
        omega,
        radius,
        i: ii,
        j: jj,
        sqrt_r_star: srs,
        target,
        state,
        hist,
        touching,
        acc,
        out,
    } = b;
    // Pass 1, branch-free (about half the listed pairs touch, at random): the touching ones,
    // and each pair's touching bits shifted.
    let mut nt = 0;
    for k in 0..state.len() {
        let (a, b) = (ii[k] as usize, jj[k] as usize);
        let sum = radius[a] + radius[b];
        let t = (pos[b] - pos[a]).length_squared() < sum * sum;
        state[k] = ((state[k] & 1) << 1) | t as u8;
        touching[nt] = k as u32;
        nt += t as usize;
    }
    // Pass 2: the law on LANES touching pairs at a time; a short last group repeats its last
    // pair in the spare lanes, whose results are not used.
    for g in (0..nt).step_by(LANES) {
        let ks: [usize; LANES] = std::array::from_fn(|l| touching[(g + l).min(nt - 1)] as usize);
        let mut d = [DVec3::ZERO; LANES];
        let mut vlin = [DVec3::ZERO; LANES];
        let mut spin = [DVec3::ZERO; LANES];
        let mut h = [DVec3::ZERO; LANES];
        let mut ra = [0.0; LANES];
        let mut rb = [0.0; LANES];
        let mut sr = [0.0; LANES];
        for l in 0..LANES {
            let (a, b) = (ii[ks[l]] as usize, jj[ks[l]] as usize);
            d[l] = pos[b] - pos[a];
            vlin[l] = vel[a] - vel[b];
            spin[l] = radius[a] * omega[a] + radius[b] * omega[b];
            // A contact that just began starts from zero history (+0, as the AVX-512 kernel's
            // masked load gives).
            h[l] = if (state[ks[l]] >> 1) & 1 != 0 {
                hist[ks[l]]
            } else {
                DVec3::ZERO
            };
            ra[l] = radius[a];
            rb[l] = radius[b];
            sr[l] = srs[ks[l]];
        }
        let d = V3::from_lanes(d);
        let (ra, rb) = (F::new(ra), F::new(rb));
        let dist = d.dot(d).sqrt();
        // One division, not three; a zero distance gets the normal +z.
        let n = V3::select(
            dist.simd_gt(F::ZERO),
            d.scale(F::ONE / dist),
            V3::from_lanes([DVec3::Z; LANES]),
        );
        let v_rel = V3::from_lanes(vlin).add(V3::from_lanes(spin).cross(n));
        let sum = ra + rb;
        let sr = F::new(sr);
        let mut h4 = V3::from_lanes(h);
        let (f, lever) = hertz_mindlin_lanes(law, sr, sum - dist, n, v_rel, &mut h4, hist_dt);
        let (ta, tb) = (lever.scale(ra).to_lanes(), lever.scale(rb).to_lanes());
        let (f, h4) = (f.to_lanes(), h4.to_lanes());
        // In pair order, so that each sum's order is fixed.
        for l in 0..LANES.min(nt - g) {
            let k = ks[l];
            let (a, b) = (ii[k] as usize - g0, target[k] as usize);
            acc[a].force += f[l];
            acc[a].torque += ta[l];
            acc[b].force -= f[l];
            acc[b].torque += tb[l];
            hist[k] = h4[l];
        }
        if !out.is_empty() {
            let lv = lever.to_lanes();
            for l in 0..LANES.min(nt - g) {
                out[ks[l]] = PairOut {
                    force: f[l],
                    lever: lv[l],
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Material, ShearForm};

    /// Random grains in a box, the pairs of the first `own` grains within a skin, laid out as
    /// one block (j beyond the block goes to a slot), random springs and touching bits.
    struct Case {
        pos: Vec<DVec3>,
        vel: Vec<DVec3>,
        omega: Vec<DVec3>,
        radius: Vec<f64>,
        i: Vec<u32>,
        j: Vec<u32>,
        sr: Vec<f64>,
        target: Vec<u32>,
        state: Vec<u8>,
        hist: Vec<DVec3>,
        acc: Vec<Acc>,
        out: Vec<PairOut>,
    }

    fn case(seed: u64, slow: bool) -> Case {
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
            i: Vec::new(),
            j: Vec::new(),
            sr: Vec::new(),
            target: Vec::new(),
            state: Vec::new(),
            hist: Vec::new(),
            acc: Vec::new(),
            out: Vec::new(),
        };
        let v = if slow { 1e-4 } else { 0.5 };
        for _ in 0..n {
            c.pos.push(DVec3::new(u(), u(), u()) * 0.02);
            c.vel.push((DVec3::new(u(), u(), u()) - 0.5) * v);
            c.omega.push((DVec3::new(u(), u(), u()) - 0.5) * 100.0 * v);
            c.radius.push(1.0e-3 * (1.0 + 0.3 * u()));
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

    fn run(c: &mut Case, law: &ContactLaw, kernel: fn(PairBlock)) {
        let mut touching = vec![0; c.i.len() + TOUCH_SLACK];
        kernel(PairBlock {
            law,
            hist_dt: 1.5e-6,
            g0: 0,
            pos: &c.pos,
            vel: &c.vel,
            omega: &c.omega,
            radius: &c.radius,
            i: &c.i,
            j: &c.j,
            sqrt_r_star: &c.sr,
            target: &c.target,
            state: &mut c.state,
            hist: &mut c.hist,
            touching: &mut touching,
            acc: &mut c.acc,
            out: &mut c.out,
        });
    }

    /// The pass written plainly, pair by pair with the scalar law: what both kernels must give.
    fn reference(b: PairBlock) {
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
            let mut h = if prev != 0 { b.hist[k] } else { DVec3::ZERO };
            let c = crate::contact::hertz_mindlin(
                b.law,
                b.sqrt_r_star[k],
                ra + rb - dist,
                n,
                v_rel,
                &mut h,
                b.hist_dt,
            );
            b.hist[k] = h;
            let (ia, t) = (a - b.g0, b.target[k] as usize);
            b.acc[ia].force += c.force;
            b.acc[ia].torque += c.lever * ra;
            b.acc[t].force -= c.force;
            b.acc[t].torque += c.lever * rb;
            if !b.out.is_empty() {
                b.out[k] = PairOut {
                    force: c.force,
                    lever: c.lever,
                };
            }
        }
    }

    /// The portable kernel, and the AVX-512 one where this CPU has it, against `reference`,
    /// bit for bit, over three steps of random blocks with fast (sliding) and slow (sticking)
    /// contacts, springs carried over and pairs crossing the block.
    #[test]
    fn kernels_give_the_bits_of_the_plain_pass() {
        let m = Material::paper_glass();
        let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 3e-6, 0.5).unwrap();
        type Kernel = fn(PairBlock);
        let mut kernels: Vec<(&str, Kernel)> = vec![("portable", portable)];
        #[cfg(target_arch = "x86_64")]
        if crate::avx512::available() {
            kernels.push(("avx512", |b: PairBlock| unsafe { crate::avx512::pairs(b) }));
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
        for (seed, slow) in [(1, false), (2, false), (3, true), (4, true)] {
            let mut want = case(seed, slow);
            assert!(
                want.i.len() > 500 && !want.i.len().is_multiple_of(8),
                "{} pairs",
                want.i.len()
            );
            for _ in 0..3 {
                run(&mut want, &law, reference);
            }
            let touching = want.state.iter().filter(|&&s| s & 1 != 0).count();
            let crossing = want.target.iter().filter(|&&t| t >= 500).count();
            assert!(
                touching > 100 && crossing > 20,
                "{touching} touching, {crossing} crossing"
            );
            for &(name, kernel) in &kernels {
                let mut got = case(seed, slow);
                // Three steps, so that springs carry over and touching bits shift.
                for _ in 0..3 {
                    run(&mut got, &law, kernel);
                }
                assert_eq!(got.state, want.state, "{name}, seed {seed}");
                assert_eq!(bits(&got.hist), bits(&want.hist), "{name}, seed {seed}");
                assert_eq!(forces(&got), forces(&want), "{name}, seed {seed}");
                assert_eq!(outs(&got), outs(&want), "{name}, seed {seed}");
            }
        }
    }
}
