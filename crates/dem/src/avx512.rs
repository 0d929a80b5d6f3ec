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

/// Eight 3-vectors, one per lane.
#[derive(Clone, Copy)]
struct V {
    x: __m512d,
    y: __m512d,
    z: __m512d,
}

#[inline]
#[target_feature(enable = "avx512f")]
fn add(a: V, b: V) -> V {
    V {
        x: _mm512_add_pd(a.x, b.x),
        y: _mm512_add_pd(a.y, b.y),
        z: _mm512_add_pd(a.z, b.z),
    }
}

#[inline]
#[target_feature(enable = "avx512f")]
fn sub(a: V, b: V) -> V {
    V {
        x: _mm512_sub_pd(a.x, b.x),
        y: _mm512_sub_pd(a.y, b.y),
        z: _mm512_sub_pd(a.z, b.z),
    }
}

#[inline]
#[target_feature(enable = "avx512f")]
fn scale(a: V, s: __m512d) -> V {
    V {
        x: _mm512_mul_pd(a.x, s),
        y: _mm512_mul_pd(a.y, s),
        z: _mm512_mul_pd(a.z, s),
    }
}

/// (x x') + (y y') + (z z'), glam's order.
#[inline]
#[target_feature(enable = "avx512f")]
fn dot(a: V, b: V) -> __m512d {
    _mm512_add_pd(
        _mm512_add_pd(_mm512_mul_pd(a.x, b.x), _mm512_mul_pd(a.y, b.y)),
        _mm512_mul_pd(a.z, b.z),
    )
}

/// glam's `cross`, term for term.
#[inline]
#[target_feature(enable = "avx512f")]
fn cross(a: V, b: V) -> V {
    V {
        x: _mm512_sub_pd(_mm512_mul_pd(a.y, b.z), _mm512_mul_pd(b.y, a.z)),
        y: _mm512_sub_pd(_mm512_mul_pd(a.z, b.x), _mm512_mul_pd(b.z, a.x)),
        z: _mm512_sub_pd(_mm512_mul_pd(a.x, b.y), _mm512_mul_pd(b.x, a.y)),
    }
}

/// `t` where `mask` is set, else `f`.
#[inline]
#[target_feature(enable = "avx512f")]
fn select(mask: __mmask8, t: V, f: V) -> V {
    V {
        x: _mm512_mask_blend_pd(mask, f.x, t.x),
        y: _mm512_mask_blend_pd(mask, f.y, t.y),
        z: _mm512_mask_blend_pd(mask, f.z, t.z),
    }
}

/// The three components of the vectors at `base + 3 idx` (an array of `DVec3`).
///
/// # Safety
/// Every `3 idx + 2` indexes the array.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn gather3(base: *const f64, idx3: __m256i) -> V {
    unsafe {
        V {
            x: _mm512_i32gather_pd(idx3, base, 8),
            y: _mm512_i32gather_pd(idx3, base.add(1), 8),
            z: _mm512_i32gather_pd(idx3, base.add(2), 8),
        }
    }
}

#[inline]
#[target_feature(enable = "avx2")]
fn times3(v: __m256i) -> __m256i {
    _mm256_add_epi32(_mm256_add_epi32(v, v), v)
}

/// Lane l of `v` as (x, y, z, 0), for l in 0..8.
#[inline]
#[target_feature(enable = "avx512f")]
fn lanes(v: V) -> [__m256d; 8] {
    let zero = _mm512_setzero_pd();
    // (x0 y0 x2 y2 x4 y4 x6 y6), (x1 y1 x3 y3 ...), (z0 0 z2 0 ...), (z1 0 z3 0 ...)
    let t0 = _mm512_unpacklo_pd(v.x, v.y);
    let t1 = _mm512_unpackhi_pd(v.x, v.y);
    let u0 = _mm512_unpacklo_pd(v.z, zero);
    let u1 = _mm512_unpackhi_pd(v.z, zero);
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
        while k + 8 <= m {
            let ia = _mm256_loadu_si256(ii.as_ptr().add(k) as *const __m256i);
            let jb = _mm256_loadu_si256(jj.as_ptr().add(k) as *const __m256i);
            let pa = gather3(posp, times3(ia));
            let pb = gather3(posp, times3(jb));
            let ra = _mm512_i32gather_pd(ia, radp, 8);
            let rb = _mm512_i32gather_pd(jb, radp, 8);
            let d = sub(pb, pa);
            let sum = _mm512_add_pd(ra, rb);
            let t = _mm512_cmp_pd_mask(dot(d, d), _mm512_mul_pd(sum, sum), _CMP_LT_OQ);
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

    // Pass 2: the law on eight touching pairs at a time.
    let zero = _mm512_setzero_pd();
    let kn = _mm512_set1_pd(law.kn_coef);
    let ks = _mm512_set1_pd(law.ks_coef);
    let damping = _mm512_set1_pd(law.damping);
    let friction = _mm512_set1_pd(law.friction);
    let dt = _mm512_set1_pd(hist_dt);
    let up = V {
        x: zero,
        y: zero,
        z: _mm512_set1_pd(1.0),
    };
    let histp = hist.as_mut_ptr() as *mut f64;
    let accp = acc.as_mut_ptr() as *mut f64;
    let mut g = 0;
    while g < nt {
        let valid = (nt - g).min(8);
        let vmask = (0xffu32 >> (8 - valid)) as __mmask8;
        unsafe {
            let raw = _mm256_loadu_si256(touching.as_ptr().add(g) as *const __m256i);
            // Spare lanes of a short last group repeat the first pair; their results are
            // not stored.
            let raw = _mm256_mask_blend_epi32(
                vmask,
                _mm256_broadcastd_epi32(_mm256_castsi256_si128(raw)),
                raw,
            );
            let was_touching = _mm256_movepi32_mask(raw);
            let kk = _mm256_and_si256(raw, _mm256_set1_epi32(0x7fff_ffff));
            let ia = _mm256_i32gather_epi32(ii.as_ptr() as *const i32, kk, 4);
            let jb = _mm256_i32gather_epi32(jj.as_ptr() as *const i32, kk, 4);
            let tg = _mm256_i32gather_epi32(target.as_ptr() as *const i32, kk, 4);
            let (ia3, jb3, kk3) = (times3(ia), times3(jb), times3(kk));
            let pa = gather3(posp, ia3);
            let pb = gather3(posp, jb3);
            let va = gather3(velp, ia3);
            let vb = gather3(velp, jb3);
            let wa = gather3(omp, ia3);
            let wb = gather3(omp, jb3);
            let ra = _mm512_i32gather_pd(ia, radp, 8);
            let rb = _mm512_i32gather_pd(jb, radp, 8);
            let sr = _mm512_i32gather_pd(kk, srs.as_ptr(), 8);
            // A contact that just began starts from a zero (+0) spring.
            let h_old = V {
                x: _mm512_mask_i32gather_pd(zero, was_touching, kk3, histp, 8),
                y: _mm512_mask_i32gather_pd(zero, was_touching, kk3, histp.add(1), 8),
                z: _mm512_mask_i32gather_pd(zero, was_touching, kk3, histp.add(2), 8),
            };

            let d = sub(pb, pa);
            let vlin = sub(va, vb);
            let spin = add(scale(wa, ra), scale(wb, rb));
            let dist = _mm512_sqrt_pd(dot(d, d));
            let n = select(
                _mm512_cmp_pd_mask(dist, zero, _CMP_GT_OQ),
                scale(d, _mm512_div_pd(_mm512_set1_pd(1.0), dist)),
                up,
            );
            let v_rel = add(vlin, cross(spin, n));
            let delta = _mm512_sub_pd(_mm512_add_pd(ra, rb), dist);

            // simd::hertz_mindlin_lanes, operation for operation.
            let sd = _mm512_sqrt_pd(delta);
            let vn = dot(v_rel, n);
            let kn_sd = _mm512_mul_pd(_mm512_mul_pd(kn, sr), sd);
            let fn_ = _mm512_max_pd(
                _mm512_mul_pd(kn_sd, _mm512_add_pd(delta, _mm512_mul_pd(damping, vn))),
                zero,
            );
            let mut h = sub(h_old, scale(n, dot(h_old, n)));
            let old2 = dot(h_old, h_old);
            let new2 = dot(h, h);
            let turn = _mm512_cmp_pd_mask(new2, zero, _CMP_GT_OQ)
                & _mm512_cmp_pd_mask(new2, old2, _CMP_NEQ_UQ);
            h = select(turn, scale(h, _mm512_sqrt_pd(_mm512_div_pd(old2, new2))), h);
            let vt = sub(v_rel, scale(n, vn));
            h = add(h, scale(vt, dt));
            let ks_sd = _mm512_mul_pd(_mm512_mul_pd(ks, sr), sd);
            let mut ft = scale(h, _mm512_xor_pd(ks_sd, _mm512_set1_pd(-0.0)));
            let fmax = _mm512_mul_pd(friction, fn_);
            let ft2 = dot(ft, ft);
            let slide = _mm512_cmp_pd_mask(ft2, _mm512_mul_pd(fmax, fmax), _CMP_GT_OQ);
            if slide != 0 {
                let s = _mm512_div_pd(fmax, _mm512_sqrt_pd(ft2));
                h = select(slide, scale(h, s), h);
                ft = select(slide, scale(ft, s), ft);
            }
            let force = sub(ft, scale(n, fn_));
            let lever = cross(n, ft);

            _mm512_mask_i32scatter_pd(histp, vmask, kk3, h.x, 8);
            _mm512_mask_i32scatter_pd(histp.add(1), vmask, kk3, h.y, 8);
            _mm512_mask_i32scatter_pd(histp.add(2), vmask, kk3, h.z, 8);

            // The sums, lane by lane in pair order: one 256-bit add per vector.
            let (f, ta, tb) = (
                lanes(force),
                lanes(scale(lever, ra)),
                lanes(scale(lever, rb)),
            );
            let mut ai = [0u32; 8];
            let mut ti = [0u32; 8];
            _mm256_storeu_si256(ai.as_mut_ptr() as *mut __m256i, ia);
            _mm256_storeu_si256(ti.as_mut_ptr() as *mut __m256i, tg);
            for l in 0..valid {
                let pa = accp.add(8 * (ai[l] as usize - g0));
                _mm256_store_pd(pa, _mm256_add_pd(_mm256_load_pd(pa), f[l]));
                _mm256_store_pd(pa.add(4), _mm256_add_pd(_mm256_load_pd(pa.add(4)), ta[l]));
                let pb = accp.add(8 * ti[l] as usize);
                _mm256_store_pd(pb, _mm256_sub_pd(_mm256_load_pd(pb), f[l]));
                _mm256_store_pd(pb.add(4), _mm256_add_pd(_mm256_load_pd(pb.add(4)), tb[l]));
            }
            if !out.is_empty() {
                let mut ki = [0u32; 8];
                _mm256_storeu_si256(ki.as_mut_ptr() as *mut __m256i, kk);
                let lv = lanes(lever);
                for l in 0..valid {
                    let (mut fa, mut la) = ([0.0; 4], [0.0; 4]);
                    _mm256_storeu_pd(fa.as_mut_ptr(), f[l]);
                    _mm256_storeu_pd(la.as_mut_ptr(), lv[l]);
                    out[ki[l] as usize] = PairOut {
                        force: glam::DVec3::new(fa[0], fa[1], fa[2]),
                        lever: glam::DVec3::new(la[0], la[1], la[2]),
                    };
                }
            }
        }
        g += 8;
    }
}
