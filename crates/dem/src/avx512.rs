//! The pair pass of `pairs::PairBlock` with AVX-512, chosen at run time where the CPU has it.
//!
//! Why by hand: the portable kernel spends most of its instructions moving data, not on the
//! law (measured on the 8 cm bed: ~240 instructions per contact, of which the law is a sixth):
//! each lane's grains are loaded one by one and transposed through the stack, and the sixteen
//! AVX2 registers spill. Here the lanes come in with gather instructions, the law stays in
//! 32 registers, and the sums go out as one 256-bit add per vector. Every floating-point
//! operation is the portable kernel's, in the same order (no FMA), so both give the same bits
//! (tested in `pairs::tests`). `DEM_KERNEL=portable` in the environment turns this one off.

use crate::neighbor::PairOut;
use crate::pairs::PairBlock;
use std::arch::x86_64::*;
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

/// Two groups of eight lanes whose instructions alternate, so that their law chains (about
/// 200 cycles of latency each: three roots and three divisions in a row) overlap. Measured
/// gain: 2 % (a group of eight took ~330 cycles; the gathers, not the chain, bound it).
#[derive(Clone, Copy)]
struct Z([__m512d; 2]);
/// A mask per group.
type M = [__mmask8; 2];

macro_rules! each {
    ($f:ident($($a:ident),*)) => {
        Z([$f($($a.0[0]),*), $f($($a.0[1]),*)])
    };
}

#[inline]
#[target_feature(enable = "avx512f")]
fn zadd(a: Z, b: Z) -> Z {
    each!(_mm512_add_pd(a, b))
}

#[inline]
#[target_feature(enable = "avx512f")]
fn zsub(a: Z, b: Z) -> Z {
    each!(_mm512_sub_pd(a, b))
}

#[inline]
#[target_feature(enable = "avx512f")]
fn zmul(a: Z, b: Z) -> Z {
    each!(_mm512_mul_pd(a, b))
}

#[inline]
#[target_feature(enable = "avx512f")]
fn zdiv(a: Z, b: Z) -> Z {
    each!(_mm512_div_pd(a, b))
}

#[inline]
#[target_feature(enable = "avx512f")]
fn zsqrt(a: Z) -> Z {
    each!(_mm512_sqrt_pd(a))
}

/// vmaxpd(a, b): b where either is NaN, as `wide`'s `fast_max` and `f64::max(a, 0.0)`.
#[inline]
#[target_feature(enable = "avx512f")]
fn zmax(a: Z, b: Z) -> Z {
    each!(_mm512_max_pd(a, b))
}

/// Exact negation (sign flip).
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn zneg(a: Z) -> Z {
    let m = _mm512_set1_pd(-0.0);
    Z([_mm512_xor_pd(a.0[0], m), _mm512_xor_pd(a.0[1], m)])
}

#[inline]
#[target_feature(enable = "avx512f")]
fn splat(x: f64) -> Z {
    Z([_mm512_set1_pd(x); 2])
}

/// a > b (ordered, as Rust's `>`).
#[inline]
#[target_feature(enable = "avx512f")]
fn zgt(a: Z, b: Z) -> M {
    [
        _mm512_cmp_pd_mask(a.0[0], b.0[0], _CMP_GT_OQ),
        _mm512_cmp_pd_mask(a.0[1], b.0[1], _CMP_GT_OQ),
    ]
}

/// a != b (unordered, as Rust's `!=`).
#[inline]
#[target_feature(enable = "avx512f")]
fn zne(a: Z, b: Z) -> M {
    [
        _mm512_cmp_pd_mask(a.0[0], b.0[0], _CMP_NEQ_UQ),
        _mm512_cmp_pd_mask(a.0[1], b.0[1], _CMP_NEQ_UQ),
    ]
}

/// `t` where `m` is set, else `f`.
#[inline]
#[target_feature(enable = "avx512f")]
fn zsel(m: M, t: Z, f: Z) -> Z {
    Z([
        _mm512_mask_blend_pd(m[0], f.0[0], t.0[0]),
        _mm512_mask_blend_pd(m[1], f.0[1], t.0[1]),
    ])
}

/// Sixteen 3-vectors, one per lane.
#[derive(Clone, Copy)]
struct V {
    x: Z,
    y: Z,
    z: Z,
}

#[inline]
#[target_feature(enable = "avx512f")]
fn add(a: V, b: V) -> V {
    V {
        x: zadd(a.x, b.x),
        y: zadd(a.y, b.y),
        z: zadd(a.z, b.z),
    }
}

#[inline]
#[target_feature(enable = "avx512f")]
fn sub(a: V, b: V) -> V {
    V {
        x: zsub(a.x, b.x),
        y: zsub(a.y, b.y),
        z: zsub(a.z, b.z),
    }
}

#[inline]
#[target_feature(enable = "avx512f")]
fn scale(a: V, s: Z) -> V {
    V {
        x: zmul(a.x, s),
        y: zmul(a.y, s),
        z: zmul(a.z, s),
    }
}

/// (x x') + (y y') + (z z'), glam's order.
#[inline]
#[target_feature(enable = "avx512f")]
fn dot(a: V, b: V) -> Z {
    zadd(zadd(zmul(a.x, b.x), zmul(a.y, b.y)), zmul(a.z, b.z))
}

/// glam's `cross`, term for term.
#[inline]
#[target_feature(enable = "avx512f")]
fn cross(a: V, b: V) -> V {
    V {
        x: zsub(zmul(a.y, b.z), zmul(b.y, a.z)),
        y: zsub(zmul(a.z, b.x), zmul(b.z, a.x)),
        z: zsub(zmul(a.x, b.y), zmul(b.x, a.y)),
    }
}

#[inline]
#[target_feature(enable = "avx512f")]
fn select(m: M, t: V, f: V) -> V {
    V {
        x: zsel(m, t.x, f.x),
        y: zsel(m, t.y, f.y),
        z: zsel(m, t.z, f.z),
    }
}

/// Sixteen indices, eight per group.
type I = [__m256i; 2];

/// `base[idx]` per lane, `mask`ed lanes only (the others +0).
///
/// # Safety
/// Every masked-in index is in the array.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn gather(base: *const f64, idx: I, mask: M) -> Z {
    let zero = _mm512_setzero_pd();
    unsafe {
        Z([
            _mm512_mask_i32gather_pd(zero, mask[0], idx[0], base, 8),
            _mm512_mask_i32gather_pd(zero, mask[1], idx[1], base, 8),
        ])
    }
}

/// The vectors at `base + 3 idx` (an array of `DVec3`).
///
/// # Safety
/// Every masked-in `3 idx + 2` indexes the array.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn gather3(base: *const f64, idx3: I, mask: M) -> V {
    unsafe {
        V {
            x: gather(base, idx3, mask),
            y: gather(base.add(1), idx3, mask),
            z: gather(base.add(2), idx3, mask),
        }
    }
}

/// # Safety
/// Every index is in the array.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn gather_u32(base: &[u32], idx: I) -> I {
    let p = base.as_ptr() as *const i32;
    unsafe {
        [
            _mm256_i32gather_epi32(p, idx[0], 4),
            _mm256_i32gather_epi32(p, idx[1], 4),
        ]
    }
}

#[inline]
#[target_feature(enable = "avx2")]
fn times3(v: I) -> I {
    v.map(|v| _mm256_add_epi32(_mm256_add_epi32(v, v), v))
}

/// Lane l of `v` (one group) as (x, y, z, 0), for l in 0..8.
#[inline]
#[target_feature(enable = "avx512f")]
fn lanes(x: __m512d, y: __m512d, z: __m512d) -> [__m256d; 8] {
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

/// The pair pass on one block (same contract and results as `pairs::portable`).
///
/// # Safety
/// The CPU has AVX-512 F, VL and DQ (`available()`).
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
pub(crate) unsafe fn pairs(b: PairBlock) {
    // The gathers and stores below are unchecked; these are the bounds they rely on.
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
    let m = state.len();
    let (posp, velp, omp) = (
        pos.as_ptr() as *const f64,
        vel.as_ptr() as *const f64,
        omega.as_ptr() as *const f64,
    );
    let radp = radius.as_ptr();
    let one = _mm256_set1_epi32(1);

    // Pass 1: eight listed pairs at a time. A touching pair's entry is its index, with its
    // previous touching bit in bit 31.
    let mut nt = 0usize;
    let mut k = 0usize;
    unsafe {
        let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let gather3 = |idx: __m256i| {
            let i3 = _mm256_add_epi32(_mm256_add_epi32(idx, idx), idx);
            [0, 1, 2].map(|c| _mm512_i32gather_pd(i3, posp.add(c), 8))
        };
        while k + 8 <= m {
            let ia = _mm256_loadu_si256(ii.as_ptr().add(k) as *const __m256i);
            let jb = _mm256_loadu_si256(jj.as_ptr().add(k) as *const __m256i);
            let (pa, pb) = (gather3(ia), gather3(jb));
            let ra = _mm512_i32gather_pd(ia, radp, 8);
            let rb = _mm512_i32gather_pd(jb, radp, 8);
            let d = [0, 1, 2].map(|c| _mm512_sub_pd(pb[c], pa[c]));
            let d2 = _mm512_add_pd(
                _mm512_add_pd(_mm512_mul_pd(d[0], d[0]), _mm512_mul_pd(d[1], d[1])),
                _mm512_mul_pd(d[2], d[2]),
            );
            let sum = _mm512_add_pd(ra, rb);
            let t = _mm512_cmp_pd_mask(d2, _mm512_mul_pd(sum, sum), _CMP_LT_OQ);
            let s = _mm256_cvtepu8_epi32(_mm_loadl_epi64(state.as_ptr().add(k) as *const __m128i));
            let prev = _mm256_and_si256(s, one);
            let new = _mm256_or_si256(_mm256_slli_epi32(prev, 1), _mm256_maskz_mov_epi32(t, one));
            _mm_storel_epi64(
                state.as_mut_ptr().add(k) as *mut __m128i,
                _mm256_cvtepi32_epi8(new),
            );
            let entry = _mm256_or_si256(
                _mm256_add_epi32(_mm256_set1_epi32(k as i32), iota),
                _mm256_slli_epi32(prev, 31),
            );
            _mm256_storeu_si256(
                touching.as_mut_ptr().add(nt) as *mut __m256i,
                _mm256_maskz_compress_epi32(t, entry),
            );
            nt += t.count_ones() as usize;
            k += 8;
        }
    }
    for k in k..m {
        let (a, b) = (ii[k] as usize, jj[k] as usize);
        let sum = radius[a] + radius[b];
        let t = (pos[b] - pos[a]).length_squared() < sum * sum;
        let prev = (state[k] & 1) as u32;
        state[k] = ((prev as u8) << 1) | t as u8;
        touching[nt] = k as u32 | prev << 31;
        nt += t as usize;
    }

    // Pass 2: the law on sixteen touching pairs at a time, two groups of eight.
    let zero = splat(0.0);
    let (kn, ks) = (splat(law.kn_coef), splat(law.ks_coef));
    let (damping, friction, dt) = (splat(law.damping), splat(law.friction), splat(hist_dt));
    let up = V {
        x: zero,
        y: zero,
        z: splat(1.0),
    };
    let histp = hist.as_mut_ptr() as *mut f64;
    let accp = acc.as_mut_ptr() as *mut f64;
    let all: M = [0xff; 2];
    let mut g = 0;
    while g < nt {
        let valid = (nt - g).min(16);
        let count = [valid.min(8), valid.saturating_sub(8)];
        let vm: M = count.map(|c| (0xffu32 >> (8 - c) & 0xff) as __mmask8);
        unsafe {
            let raw0 = _mm256_loadu_si256(touching.as_ptr().add(g) as *const __m256i);
            let raw1 = _mm256_loadu_si256(touching.as_ptr().add(g + 8) as *const __m256i);
            // Spare lanes of a short last group repeat the first pair; their results are
            // not stored.
            let first = _mm256_broadcastd_epi32(_mm256_castsi256_si128(raw0));
            let raw = [
                _mm256_mask_blend_epi32(vm[0], first, raw0),
                _mm256_mask_blend_epi32(vm[1], first, raw1),
            ];
            let was_touching: M = raw.map(|r| _mm256_movepi32_mask(r));
            let kk: I = raw.map(|r| _mm256_and_si256(r, _mm256_set1_epi32(0x7fff_ffff)));
            let ia = gather_u32(ii, kk);
            let jb = gather_u32(jj, kk);
            let tg = gather_u32(target, kk);
            let (ia3, jb3, kk3) = (times3(ia), times3(jb), times3(kk));
            let pa = gather3(posp, ia3, all);
            let pb = gather3(posp, jb3, all);
            let va = gather3(velp, ia3, all);
            let vb = gather3(velp, jb3, all);
            let wa = gather3(omp, ia3, all);
            let wb = gather3(omp, jb3, all);
            let ra = gather(radp, ia, all);
            let rb = gather(radp, jb, all);
            let sr = gather(srs.as_ptr(), kk, all);
            // A contact that just began starts from a zero (+0) spring.
            let h_old = gather3(histp, kk3, was_touching);

            let d = sub(pb, pa);
            let vlin = sub(va, vb);
            let spin = add(scale(wa, ra), scale(wb, rb));
            let dist = zsqrt(dot(d, d));
            let n = select(zgt(dist, zero), scale(d, zdiv(splat(1.0), dist)), up);
            let v_rel = add(vlin, cross(spin, n));
            let delta = zsub(zadd(ra, rb), dist);

            // simd::hertz_mindlin_lanes, operation for operation.
            let sd = zsqrt(delta);
            let vn = dot(v_rel, n);
            let kn_sd = zmul(zmul(kn, sr), sd);
            let fn_ = zmax(zmul(kn_sd, zadd(delta, zmul(damping, vn))), zero);
            let mut h = sub(h_old, scale(n, dot(h_old, n)));
            let old2 = dot(h_old, h_old);
            let new2 = dot(h, h);
            let (pos2, changed) = (zgt(new2, zero), zne(new2, old2));
            let turn = [pos2[0] & changed[0], pos2[1] & changed[1]];
            h = select(turn, scale(h, zsqrt(zdiv(old2, new2))), h);
            let vt = sub(v_rel, scale(n, vn));
            h = add(h, scale(vt, dt));
            let ks_sd = zmul(zmul(ks, sr), sd);
            let mut ft = scale(h, zneg(ks_sd));
            let fmax = zmul(friction, fn_);
            let ft2 = dot(ft, ft);
            let slide = zgt(ft2, zmul(fmax, fmax));
            if slide[0] | slide[1] != 0 {
                let s = zdiv(fmax, zsqrt(ft2));
                h = select(slide, scale(h, s), h);
                ft = select(slide, scale(ft, s), ft);
            }
            let force = sub(ft, scale(n, fn_));
            let lever = cross(n, ft);
            let (ta, tb) = (scale(lever, ra), scale(lever, rb));

            for q in 0..2 {
                if count[q] == 0 {
                    continue;
                }
                for (c, hc) in [h.x, h.y, h.z].iter().enumerate() {
                    _mm512_mask_i32scatter_pd(histp.add(c), vm[q], kk3[q], hc.0[q], 8);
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
                if !out.is_empty() {
                    let mut ki = [0u32; 8];
                    _mm256_storeu_si256(ki.as_mut_ptr() as *mut __m256i, kk[q]);
                    let lv = lanes(lever.x.0[q], lever.y.0[q], lever.z.0[q]);
                    for l in 0..count[q] {
                        let (mut fo, mut lo) = ([0.0; 4], [0.0; 4]);
                        _mm256_storeu_pd(fo.as_mut_ptr(), f[l]);
                        _mm256_storeu_pd(lo.as_mut_ptr(), lv[l]);
                        out[ki[l] as usize] = PairOut {
                            force: glam::DVec3::new(fo[0], fo[1], fo[2]),
                            lever: glam::DVec3::new(lo[0], lo[1], lo[2]),
                        };
                    }
                }
            }
        }
        g += 16;
    }
}
