//! The pair pass of `block::PairBlock` with AVX-512, chosen at run time where the CPU has it.
//!
//! Why by hand: the portable kernel spends most of its instructions moving data, not on the
//! law (measured on the 8 cm bed: ~240 instructions per contact, of which the law is a sixth):
//! each lane's grains are loaded one by one and transposed through the stack, and the sixteen
//! AVX2 registers spill. Here the lanes come in by vector loads: each grain's and each pair's
//! three-vectors read whole and eight transposed at a time (`load3`: AMD's CPUs split a gather
//! into one load per element, and transposing took the force pass from 0.81 to 0.64 s), the
//! scalars by gathers; the law
//! (`contact::law::evaluate` over `Z`, sixteen lanes) stays in 32 registers, and the sums go
//! out as one 256-bit add per vector. `Z`'s operations are the IEEE operations of the other
//! kernels in the same order (no FMA), so both give the same bits (tested in `pairs::tests`).
//! `DEM_KERNEL=portable` in the environment turns this one off.
//!
//! Its gathers and stores are unchecked: they rest on `PairBlock::check` (lengths) and on
//! `PairList::validate` (indices), both run in release builds.

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Exerted, Losses, Springs, Touch, TypedLaw};
use crate::neighbor::PairOut;
use crate::pipeline::block::{PairBlock, add_lanes};
use crate::pipeline::skeleton::{Lanes, Loaded, pass};
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};
use std::sync::OnceLock;

/// Whether this CPU runs the kernel (and the environment does not turn it off).
pub(crate) fn available() -> bool {
    static AVAILABLE: OnceLock<bool> = OnceLock::new();
    *AVAILABLE.get_or_init(|| {
        std::env::var("DEM_KERNEL").map_or(true, |v| v != "portable")
            && is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512vl")
            && is_x86_feature_detected!("avx512dq")
    })
}

/// `G` groups of eight lanes. Pass 2 runs on sixteen (`Z`): two groups whose instructions
/// alternate, so that their law chains (about 200 cycles of latency each: three roots and
/// three divisions in a row) overlap. Measured gain: 2 % (a group of eight took ~330 cycles;
/// the gathers, not the chain, bound it). Pass 1's touch test runs on one group (`Zn<1>`).
///
/// A `Zn` exists only inside `pairs` (the type is private to this module, and only `pairs`
/// makes one), which runs only where `available()` holds: its operations call AVX-512
/// intrinsics without a `target_feature` of their own, and are always inlined into `pairs`,
/// which has the features.
#[derive(Clone, Copy)]
struct Zn<const G: usize>([__m512d; G]);

/// Sixteen lanes, pass 2's (pass 1's touch test runs on `Zn<1>`).
type Z = Zn<2>;

/// A mask per group.
#[derive(Clone, Copy)]
struct Zm<const G: usize>([__mmask8; G]);

macro_rules! each {
    ($f:ident($($a:expr),*)) => {
        // SAFETY: see `Zn`: only ever executed inside `pairs`, on a CPU with AVX-512 F/VL/DQ.
        Zn(std::array::from_fn(|q| unsafe { $f($($a.0[q]),*) }))
    };
}

macro_rules! binary {
    ($trait:ident, $method:ident, $f:ident) => {
        impl<const G: usize> $trait for Zn<G> {
            type Output = Zn<G>;
            #[inline(always)]
            fn $method(self, o: Zn<G>) -> Zn<G> {
                each!($f(self, o))
            }
        }
    };
}

binary!(Add, add, _mm512_add_pd);
binary!(Sub, sub, _mm512_sub_pd);
binary!(Mul, mul, _mm512_mul_pd);
binary!(Div, div, _mm512_div_pd);

impl<const G: usize> Neg for Zn<G> {
    type Output = Zn<G>;
    /// Exact negation (sign flip).
    #[inline(always)]
    fn neg(self) -> Zn<G> {
        // SAFETY: see `Zn`.
        Zn(std::array::from_fn(|q| unsafe {
            _mm512_xor_pd(self.0[q], _mm512_set1_pd(-0.0))
        }))
    }
}

impl<const G: usize> BitAnd for Zm<G> {
    type Output = Zm<G>;
    #[inline(always)]
    fn bitand(self, o: Zm<G>) -> Zm<G> {
        Zm(std::array::from_fn(|q| self.0[q] & o.0[q]))
    }
}

impl<const G: usize> Real for Zn<G> {
    type Mask = Zm<G>;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: see `Zn`.
        Zn(std::array::from_fn(|_| unsafe { _mm512_set1_pd(x) }))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        each!(_mm512_sqrt_pd(self))
    }
    /// vmaxpd(a, 0): 0 where a is NaN or -0, as `wide`'s `fast_max` and `f64::max(a, 0.0)`.
    #[inline(always)]
    fn max0(self) -> Self {
        let zero = Zn::<G>::splat(0.0);
        each!(_mm512_max_pd(self, zero))
    }
    /// a > b (ordered, as Rust's `>`).
    #[inline(always)]
    fn gt(self, o: Self) -> Zm<G> {
        // SAFETY: see `Zn`.
        Zm(std::array::from_fn(|q| unsafe {
            _mm512_cmp_pd_mask(self.0[q], o.0[q], _CMP_GT_OQ)
        }))
    }
    /// a != b (unordered, as Rust's `!=`).
    #[inline(always)]
    fn ne(self, o: Self) -> Zm<G> {
        // SAFETY: see `Zn`.
        Zm(std::array::from_fn(|q| unsafe {
            _mm512_cmp_pd_mask(self.0[q], o.0[q], _CMP_NEQ_UQ)
        }))
    }
    #[inline(always)]
    fn select(m: Zm<G>, t: Self, f: Self) -> Self {
        // SAFETY: see `Zn`.
        Zn(std::array::from_fn(|q| unsafe {
            _mm512_mask_blend_pd(m.0[q], f.0[q], t.0[q])
        }))
    }
    #[inline(always)]
    fn any(m: Zm<G>) -> bool {
        m.0.iter().any(|&x| x != 0)
    }
}

/// Sixteen indices, eight per group.
type I = [__m256i; 2];

/// `base[idx]` per lane, `mask`ed lanes only (the others +0).
///
/// # Safety
/// Every masked-in index is in the array; the CPU has AVX-512 F.
#[inline(always)]
unsafe fn gather(base: *const f64, idx: I, mask: Zm<2>) -> Z {
    unsafe {
        let zero = _mm512_setzero_pd();
        Zn([
            _mm512_mask_i32gather_pd(zero, mask.0[0], idx[0], base, 8),
            _mm512_mask_i32gather_pd(zero, mask.0[1], idx[1], base, 8),
        ])
    }
}

/// # Safety
/// Every index is in the array; the CPU has AVX2.
#[inline(always)]
unsafe fn gather_u32(base: &[u32], idx: I) -> I {
    let p = base.as_ptr() as *const i32;
    unsafe {
        [
            _mm256_i32gather_epi32(p, idx[0], 4),
            _mm256_i32gather_epi32(p, idx[1], 4),
        ]
    }
}

#[inline(always)]
fn times3(v: I) -> I {
    // SAFETY: AVX2 (the build's baseline, x86-64-v3).
    unsafe {
        [
            _mm256_add_epi32(_mm256_add_epi32(v[0], v[0]), v[0]),
            _mm256_add_epi32(_mm256_add_epi32(v[1], v[1]), v[1]),
        ]
    }
}

/// The x, y and z of the `DVec3`s at `base + 3 ix[l]` for the eight lanes l, each vector read
/// whole (x, y, z in one masked 256-bit load, which does not touch the word after z) and the
/// eight transposed: what three gathers give, to the bit, in 19 operations where the three
/// gathers are 24 loads and their merges on CPUs that split a gather into its elements (AMD's).
///
/// # Safety
/// Every `3 ix[l] + 2` indexes the array; the CPU has AVX-512 F and VL.
#[inline(always)]
unsafe fn load3(base: *const f64, ix: &[u32; 8]) -> [__m512d; 3] {
    unsafe {
        // r[l] = (x_l, y_l, z_l, 0)
        let r: [__m256d; 8] =
            std::array::from_fn(|l| _mm256_maskz_loadu_pd(0b0111, base.add(3 * ix[l] as usize)));
        let two = |a: __m256d, b: __m256d| _mm512_insertf64x4(_mm512_castpd256_pd512(a), b, 1);
        let (a0, a1, a2, a3) = (
            two(r[0], r[4]),
            two(r[1], r[5]),
            two(r[2], r[6]),
            two(r[3], r[7]),
        );
        // (x0 x1 z0 z1 x4 x5 z4 z5), (y0 y1 0 0 y4 y5 0 0), and the same of lanes 2, 3, 6, 7.
        let (lo01, hi01) = (_mm512_unpacklo_pd(a0, a1), _mm512_unpackhi_pd(a0, a1));
        let (lo23, hi23) = (_mm512_unpacklo_pd(a2, a3), _mm512_unpackhi_pd(a2, a3));
        let even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
        let odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
        [
            _mm512_permutex2var_pd(lo01, even, lo23),
            _mm512_permutex2var_pd(hi01, even, hi23),
            _mm512_permutex2var_pd(lo01, odd, lo23),
        ]
    }
}

/// `load3` of both groups of sixteen lanes, as a `V3`.
///
/// # Safety
/// As `load3`.
#[inline(always)]
unsafe fn load3z(base: *const f64, ix: &[[u32; 8]; 2]) -> V3<Z> {
    unsafe {
        let (p, q) = (load3(base, &ix[0]), load3(base, &ix[1]));
        V3::new(Zn([p[0], q[0]]), Zn([p[1], q[1]]), Zn([p[2], q[2]]))
    }
}

/// The lanes of `v` as eight integers each.
#[inline(always)]
fn lanes_u32(v: I) -> [[u32; 8]; 2] {
    let mut o = [[0u32; 8]; 2];
    for q in 0..2 {
        // SAFETY: AVX (the build's baseline); `o[q]` holds 32 bytes.
        unsafe { _mm256_storeu_si256(o[q].as_mut_ptr() as *mut __m256i, v[q]) };
    }
    o
}

/// Lane l of `v` (one group) as (x, y, z, 0), for l in 0..8.
///
/// # Safety
/// The CPU has AVX-512 F.
#[inline(always)]
unsafe fn lanes(x: __m512d, y: __m512d, z: __m512d) -> [__m256d; 8] {
    unsafe {
        let zero = _mm512_setzero_pd();
        // (x0 y0 x2 y2 x4 y4 x6 y6), (x1 y1 x3 y3 ...), (z0 0 z2 0 ...), (z1 0 z3 0 ...)
        let t0 = _mm512_unpacklo_pd(x, y);
        let t1 = _mm512_unpackhi_pd(x, y);
        let u0 = _mm512_unpacklo_pd(z, zero);
        let u1 = _mm512_unpackhi_pd(z, zero);
        let lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
        let hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
        let p02 = _mm512_permutex2var_pd(t0, lo, u0);
        let p46 = _mm512_permutex2var_pd(t0, hi, u0);
        let p13 = _mm512_permutex2var_pd(t1, lo, u1);
        let p57 = _mm512_permutex2var_pd(t1, hi, u1);
        [
            _mm512_castpd512_pd256(p02),
            _mm512_castpd512_pd256(p13),
            _mm512_extractf64x4_pd(p02, 1),
            _mm512_extractf64x4_pd(p13, 1),
            _mm512_castpd512_pd256(p46),
            _mm512_castpd512_pd256(p57),
            _mm512_extractf64x4_pd(p46, 1),
            _mm512_extractf64x4_pd(p57, 1),
        ]
    }
}

/// Scatter a vector per lane of group `q` to `base + 3 idx3` (masked).
///
/// # Safety
/// Every masked-in `3 idx + 2` indexes the array; the CPU has AVX-512 F.
#[inline(always)]
unsafe fn scatter3(base: *mut f64, idx3: __m256i, mask: __mmask8, v: V3<Z>, q: usize) {
    unsafe {
        _mm512_mask_i32scatter_pd(base, mask, idx3, v.x.0[q], 8);
        _mm512_mask_i32scatter_pd(base.add(1), mask, idx3, v.y.0[q], 8);
        _mm512_mask_i32scatter_pd(base.add(2), mask, idx3, v.z.0[q], 8);
    }
}

/// The pair pass on one block (same contract and results as `pairs::portable`).
///
/// # Safety
/// The CPU has AVX-512 F, VL and DQ (`available()`).
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
pub(crate) unsafe fn pairs<L: TypedLaw>(c: &L, b: PairBlock) -> Losses<f64> {
    if b.losses {
        unsafe { pairs_losses(c, b) }
    } else {
        unsafe { pass::<Avx512, L, false>(c, b) }
    }
}

/// The pass with its losses, kept out of line as `pairs::portable_losses` is.
///
/// # Safety
/// As `pairs`.
#[inline(never)]
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
unsafe fn pairs_losses<L: TypedLaw>(c: &L, b: PairBlock) -> Losses<f64> {
    unsafe { pass::<Avx512, L, true>(c, b) }
}

/// The AVX-512 kernel's lanes: sixteen, two groups of eight, loaded by gathers. Its methods
/// run only inside `pairs`, which has the features (see `Zn`).
struct Avx512;

/// What a group keeps from its load for its store.
struct Group {
    /// The pairs, their three-times indices, the A grains and the B accumulators.
    kk: I,
    kk3: I,
    ia: I,
    tg: I,
    /// The valid lanes per group of eight, as masks and as counts.
    vm: [__mmask8; 2],
    count: [usize; 2],
}

/// The first `count` (of 16) lanes as a count and a mask per group of eight.
#[inline(always)]
fn valid(count: usize) -> ([usize; 2], [__mmask8; 2]) {
    let c = [count.min(8), count.saturating_sub(8)];
    (c, c.map(|c| (0xffu32 >> (8 - c) & 0xff) as __mmask8))
}

// SAFETY: AVX-512 (the caller, `pairs`). The pairs read are below m, the length of the pair
// slices (`check`); the touching entries read are below nt + 16 <= m + 16, the length of
// `touching`; each names a pair of the block, whose grains are in `pos` (`validate`), whose
// accumulators are in `acc` (i - g0 and `target`: `validate`).
unsafe impl Lanes for Avx512 {
    type R = Z;
    type Group = Group;
    type Scratch = ();
    const WIDTH: usize = 16;

    /// Eight listed pairs at a time. A touching pair's entry is its index, with its previous
    /// touching bit in bit 31.
    #[inline(always)]
    unsafe fn touching<L: TypedLaw>(b: &mut PairBlock) -> usize {
        let m = b.state.len();
        let (ii, jj, pos, radius) = (b.i, b.j, b.pos, b.radius);
        let posp = pos.as_ptr() as *const f64;
        let radp = radius.as_ptr();
        let mut nt = 0usize;
        let mut k = 0usize;
        // SAFETY: as for the impl; k + 8 <= m.
        unsafe {
            let one = _mm256_set1_epi32(1);
            let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            while k + 8 <= m {
                let ia = _mm256_loadu_si256(ii.as_ptr().add(k) as *const __m256i);
                let jb = _mm256_loadu_si256(jj.as_ptr().add(k) as *const __m256i);
                let (pa, pb) = (
                    load3(posp, &*(ii.as_ptr().add(k) as *const [u32; 8])),
                    load3(posp, &*(jj.as_ptr().add(k) as *const [u32; 8])),
                );
                let ra = _mm512_i32gather_pd(ia, radp, 8);
                let rb = _mm512_i32gather_pd(jb, radp, 8);
                let d = V3::new(Zn::<1>([pb[0]]), Zn::<1>([pb[1]]), Zn::<1>([pb[2]])).sub(V3::new(
                    Zn::<1>([pa[0]]),
                    Zn::<1>([pa[1]]),
                    Zn::<1>([pa[2]]),
                ));
                let t = L::touches(d.dot(d), Zn::<1>([ra]) + Zn::<1>([rb])).0[0];
                let s = _mm256_cvtepu8_epi32(_mm_loadl_epi64(
                    b.state.as_ptr().add(k) as *const __m128i
                ));
                let prev = _mm256_and_si256(s, one);
                let new =
                    _mm256_or_si256(_mm256_slli_epi32(prev, 1), _mm256_maskz_mov_epi32(t, one));
                _mm_storel_epi64(
                    b.state.as_mut_ptr().add(k) as *mut __m128i,
                    _mm256_cvtepi32_epi8(new),
                );
                let entry = _mm256_or_si256(
                    _mm256_add_epi32(_mm256_set1_epi32(k as i32), iota),
                    _mm256_slli_epi32(prev, 31),
                );
                _mm256_storeu_si256(
                    b.touching.as_mut_ptr().add(nt) as *mut __m256i,
                    _mm256_maskz_compress_epi32(t, entry),
                );
                nt += t.count_ones() as usize;
                k += 8;
            }
        }
        for k in k..m {
            let (a, j) = (ii[k] as usize, jj[k] as usize);
            let d = pos[j] - pos[a];
            let t = L::touches(d.length_squared(), radius[a] + radius[j]);
            let prev = (b.state[k] & 1) as u32;
            b.state[k] = ((prev as u8) << 1) | t as u8;
            b.touching[nt] = k as u32 | prev << 31;
            nt += t as usize;
        }
        nt
    }

    #[inline(always)]
    unsafe fn load<L: TypedLaw>(
        b: &PairBlock,
        g: usize,
        count: usize,
        _: &mut (),
    ) -> Loaded<Z, Group> {
        let (count, vm) = valid(count);
        let all = Zm([0xff; 2]);
        let (posp, velp, omp) = (
            b.pos.as_ptr() as *const f64,
            b.vel.as_ptr() as *const f64,
            b.omega.as_ptr() as *const f64,
        );
        let (histp, rollp) = (b.hist.as_ptr() as *const f64, b.roll.as_ptr() as *const f64);
        let (radp, massp) = (b.radius.as_ptr(), b.mass.as_ptr());
        // SAFETY: as for the impl.
        unsafe {
            let raw0 = _mm256_loadu_si256(b.touching.as_ptr().add(g) as *const __m256i);
            let raw1 = _mm256_loadu_si256(b.touching.as_ptr().add(g + 8) as *const __m256i);
            // Spare lanes of a short last group repeat the first pair; their results are
            // not stored.
            let first = _mm256_broadcastd_epi32(_mm256_castsi256_si128(raw0));
            let raw = [
                _mm256_mask_blend_epi32(vm[0], first, raw0),
                _mm256_mask_blend_epi32(vm[1], first, raw1),
            ];
            let was_touching = Zm([_mm256_movepi32_mask(raw[0]), _mm256_movepi32_mask(raw[1])]);
            let low = _mm256_set1_epi32(0x7fff_ffff);
            let kk: I = [_mm256_and_si256(raw[0], low), _mm256_and_si256(raw[1], low)];
            let ia = gather_u32(b.i, kk);
            let jb = gather_u32(b.j, kk);
            let tg = gather_u32(b.target, kk);
            let kk3 = times3(kk);
            // The grains' vectors loaded whole and transposed (`load3`), not gathered.
            let (ai, bj) = (lanes_u32(ia), lanes_u32(jb));
            let pa = load3z(posp, &ai);
            let pb = load3z(posp, &bj);
            let va = load3z(velp, &ai);
            let vb = load3z(velp, &bj);
            let wa = load3z(omp, &ai);
            let wb = load3z(omp, &bj);
            // The radii set lane by lane from the grains' indices, not gathered by them: a
            // gather by the gathered indices cost the force pass a third more on an AMD EPYC
            // (Zen 5; `ROUNDS=12 bench/ab.sh`, paired medians 0.65 and 1.34 in either order),
            // though the indices read one by one rather than gathered cost it as much again.
            let by_grain = |ix: &[[u32; 8]; 2]| {
                let r = |q: usize, l: usize| *radp.add(ix[q][l] as usize);
                Zn(std::array::from_fn(|q| {
                    _mm512_setr_pd(
                        r(q, 0),
                        r(q, 1),
                        r(q, 2),
                        r(q, 3),
                        r(q, 4),
                        r(q, 5),
                        r(q, 6),
                        r(q, 7),
                    )
                }))
            };
            let (ra, rb) = (by_grain(&ai), by_grain(&bj));
            let sr = gather(b.sqrt_r_star.as_ptr(), kk, all);
            // A contact that just began starts from zero (+0) springs.
            let ki = lanes_u32(kk);
            let was = |v: V3<Z>| {
                let z = |x: Z| {
                    Zn([
                        _mm512_maskz_mov_pd(was_touching.0[0], x.0[0]),
                        _mm512_maskz_mov_pd(was_touching.0[1], x.0[1]),
                    ])
                };
                V3::new(z(v.x), z(v.y), z(v.z))
            };
            let h_old = was(load3z(histp, &ki));
            let r_old = if L::MODEL_HISTORY {
                was(load3z(rollp, &ki))
            } else {
                V3::zero()
            };
            let m_star = if L::NEEDS_MASS {
                let (ma, mb) = (gather(massp, ia, all), gather(massp, jb, all));
                ma * mb / (ma + mb)
            } else {
                Z::splat(0.0)
            };
            let (delta, n) = crate::contact::geometry::spheres(pb.sub(pa), ra + rb);
            let spin = wa.scale(ra).add(wb.scale(rb));
            Loaded {
                group: Group {
                    kk,
                    kk3,
                    ia,
                    tg,
                    vm,
                    count,
                },
                touch: Touch {
                    delta,
                    n,
                    sqrt_r_star: sr,
                    v_rel: va.sub(vb).add(spin.cross(n)),
                    w_rel: wa.sub(wb),
                    m_star,
                },
                springs: Springs {
                    tangential: h_old,
                    model: r_old,
                },
                ra,
                rb,
            }
        }
    }

    /// Lane after lane, in pair order: the portable kernel's sum.
    #[inline(always)]
    fn add_losses(sum: &mut Losses<f64>, l: &Losses<Z>, count: usize) {
        let (count, _) = valid(count);
        for q in 0..2 {
            let a = |x: Z| {
                let mut o = [0.0; 8];
                // SAFETY: as for the impl.
                unsafe { _mm512_storeu_pd(o.as_mut_ptr(), x.0[q]) };
                o
            };
            add_lanes(
                sum,
                [a(l.damping), a(l.friction), a(l.rolling), a(l.stiffening)],
                count[q],
            );
        }
    }

    #[inline(always)]
    unsafe fn store<L: TypedLaw>(
        b: &mut PairBlock,
        group: &Group,
        s: &Springs<Z>,
        e: &Exerted<Z>,
        ta: V3<Z>,
        tb: V3<Z>,
        _: usize,
    ) {
        let Group {
            kk,
            kk3,
            ia,
            tg,
            vm,
            count,
        } = *group;
        let histp = b.hist.as_mut_ptr() as *mut f64;
        let rollp = b.roll.as_mut_ptr() as *mut f64;
        let accp = b.acc.as_mut_ptr() as *mut f64;
        let g0 = b.g0;
        let force = e.force;
        for q in 0..2 {
            if count[q] == 0 {
                continue;
            }
            // SAFETY: as for the impl.
            unsafe {
                // Scattered: stored transposed pair by pair, with masked 256-bit stores (the
                // inverse of `load3`), the force pass took 1.5x as long on an AMD EPYC (Zen 5),
                // as if the next group's loads of the neighbouring springs waited for them.
                scatter3(histp, kk3[q], vm[q], s.tangential, q);
                if L::MODEL_HISTORY {
                    scatter3(rollp, kk3[q], vm[q], s.model, q);
                }
                // The sums, lane by lane in pair order: one 256-bit add per vector.
                let f = lanes(force.x.0[q], force.y.0[q], force.z.0[q]);
                let fa = lanes(ta.x.0[q], ta.y.0[q], ta.z.0[q]);
                let fb = lanes(tb.x.0[q], tb.y.0[q], tb.z.0[q]);
                let mut ai = [0u32; 8];
                let mut ti = [0u32; 8];
                _mm256_storeu_si256(ai.as_mut_ptr() as *mut __m256i, ia[q]);
                _mm256_storeu_si256(ti.as_mut_ptr() as *mut __m256i, tg[q]);
                for l in 0..count[q] {
                    let pa = accp.add(8 * (ai[l] as usize - g0));
                    _mm256_store_pd(pa, _mm256_add_pd(_mm256_load_pd(pa), f[l]));
                    _mm256_store_pd(pa.add(4), _mm256_add_pd(_mm256_load_pd(pa.add(4)), fa[l]));
                    let pb = accp.add(8 * ti[l] as usize);
                    _mm256_store_pd(pb, _mm256_sub_pd(_mm256_load_pd(pb), f[l]));
                    _mm256_store_pd(pb.add(4), _mm256_add_pd(_mm256_load_pd(pb.add(4)), fb[l]));
                }
                if !b.out.is_empty() {
                    let mut ki = [0u32; 8];
                    _mm256_storeu_si256(ki.as_mut_ptr() as *mut __m256i, kk[q]);
                    let lv = lanes(e.lever.x.0[q], e.lever.y.0[q], e.lever.z.0[q]);
                    for l in 0..count[q] {
                        let (mut fo, mut lo) = ([0.0; 4], [0.0; 4]);
                        _mm256_storeu_pd(fo.as_mut_ptr(), f[l]);
                        _mm256_storeu_pd(lo.as_mut_ptr(), lv[l]);
                        b.out[ki[l] as usize] = PairOut {
                            force: glam::DVec3::new(fo[0], fo[1], fo[2]),
                            lever: glam::DVec3::new(lo[0], lo[1], lo[2]),
                        };
                    }
                }
            }
        }
    }
}
