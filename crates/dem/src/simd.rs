//! The contact law for `LANES` contacts at once, for the grain-pair loop, where the law's
//! chain of square roots and divisions is the cost. Every operation mirrors
//! `contact::hertz_mindlin` in the same order, so each lane gives the scalar result (tested).
//!
//! Eight lanes, not four: one contact's law is a dependency chain of about 200 cycles (three
//! square roots and three divisions in a row), about what a group of four took on the 8 cm
//! bed. On AVX2, `wide::f64x8` is two 256-bit halves whose instructions alternate, so two
//! chains run at once. Measured gain: 4 % overall, less than the latency suggested (the
//! loading of the lanes costs as much as the law).

use crate::material::ContactLaw;
use glam::DVec3;
use wide::f64x8 as F;

/// Contacts per group in the pair loop.
pub(crate) const LANES: usize = 8;

/// `LANES` 3-vectors, one per lane.
#[derive(Clone, Copy)]
pub(crate) struct V3 {
    pub x: F,
    pub y: F,
    pub z: F,
}

impl V3 {
    #[inline(always)]
    pub fn from_lanes(v: [DVec3; LANES]) -> Self {
        Self {
            x: F::new(v.map(|v| v.x)),
            y: F::new(v.map(|v| v.y)),
            z: F::new(v.map(|v| v.z)),
        }
    }

    #[inline(always)]
    pub fn to_lanes(self) -> [DVec3; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|k| DVec3::new(x[k], y[k], z[k]))
    }

    #[cfg(test)]
    #[inline(always)]
    pub fn lane(&self, k: usize) -> DVec3 {
        DVec3::new(
            self.x.to_array()[k],
            self.y.to_array()[k],
            self.z.to_array()[k],
        )
    }

    /// Same order as glam: (x x') + (y y') + (z z').
    #[inline(always)]
    pub fn dot(self, o: Self) -> F {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// Same order as glam's `cross`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }

    #[inline(always)]
    pub fn scale(self, s: F) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    pub fn select(mask: F, t: Self, f: Self) -> Self {
        Self {
            x: mask.select(t.x, f.x),
            y: mask.select(t.y, f.y),
            z: mask.select(t.z, f.z),
        }
    }
}

/// `contact::hertz_mindlin` for `LANES` contacts: returns (force on A, n x F_t) per lane and
/// updates the histories.
#[inline(always)]
pub(crate) fn hertz_mindlin_lanes(
    law: &ContactLaw,
    sqrt_r_star: F,
    delta: F,
    n: V3,
    v_rel: V3,
    hist: &mut V3,
    dt: f64,
) -> (V3, V3) {
    let zero = F::ZERO;
    let sd = delta.sqrt();
    let vn = v_rel.dot(n);
    let kn_sd = F::splat(law.kn_coef) * sqrt_r_star * sd;
    let fn_ = (kn_sd * (delta + F::splat(law.damping) * vn)).fast_max(zero);

    let h_old = *hist;
    let mut h = h_old.sub(n.scale(h_old.dot(n)));
    let old2 = h_old.dot(h_old);
    let new2 = h.dot(h);
    let turn = new2.simd_gt(zero) & new2.simd_ne(old2);
    h = V3::select(turn, h.scale((old2 / new2).sqrt()), h);
    let vt = v_rel.sub(n.scale(vn));
    h = h.add(vt.scale(F::splat(dt)));
    let ks_sd = F::splat(law.ks_coef) * sqrt_r_star * sd;
    let mut ft = h.scale(-ks_sd);
    let fmax = F::splat(law.friction) * fn_;
    let ft2 = ft.dot(ft);
    let slide = ft2.simd_gt(fmax * fmax);
    // Most groups in a bed at rest have no sliding contact: skip the root and the division.
    if slide.any() {
        let s = fmax / ft2.sqrt();
        h = V3::select(slide, h.scale(s), h);
        ft = V3::select(slide, ft.scale(s), ft);
    }
    *hist = h;
    (ft.sub(n.scale(fn_)), n.cross(ft))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::hertz_mindlin;
    use crate::material::{Material, ShearForm};

    #[test]
    fn every_lane_gives_the_scalar_law_exactly() {
        let m = Material::paper_glass();
        let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 3e-6, 0.5).unwrap();
        let mut seed = 12345u64;
        let mut u = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // Groups where some contact slides and groups where none does (the law skips the
        // Coulomb scaling for those): both must be met, and give the scalar bits.
        let (mut sliding_groups, mut sticking_groups) = (0, 0);
        for case in 0..3000 {
            let mut lanes = Vec::new();
            for _ in 0..LANES {
                let n = DVec3::new(u(), u(), u()).normalize();
                // Every third group slow with small springs: all its contacts stick.
                let slow = case % 3 == 1;
                let v = DVec3::new(u(), u(), u()) * if slow { 1e-4 } else { 2.0 };
                // Some histories large enough to slide, some zero.
                let h = match case % 3 {
                    0 => DVec3::ZERO,
                    1 => DVec3::new(u(), u(), u()) * 1e-10,
                    _ => DVec3::new(u(), u(), u()) * 1e-5,
                };
                lanes.push((1e-3 * (0.6 + u()), 1e-6 * (0.55 + u()), n, v, h));
            }
            let sr = F::new(std::array::from_fn(|k| lanes[k].0.sqrt()));
            let dl = F::new(std::array::from_fn(|k| lanes[k].1));
            let n4 = V3::from_lanes(std::array::from_fn(|k| lanes[k].2));
            let v4 = V3::from_lanes(std::array::from_fn(|k| lanes[k].3));
            let mut h4 = V3::from_lanes(std::array::from_fn(|k| lanes[k].4));
            let (f4, l4) = hertz_mindlin_lanes(&law, sr, dl, n4, v4, &mut h4, 1.5e-6);
            let mut slid = false;
            for (k, &(rs, d, n, v, h)) in lanes.iter().enumerate() {
                let mut hs = h;
                let c = hertz_mindlin(&law, rs.sqrt(), d, n, v, &mut hs, 1.5e-6);
                assert_eq!(f4.lane(k), c.force, "case {case} lane {k}");
                assert_eq!(l4.lane(k), c.lever, "case {case} lane {k}");
                assert_eq!(h4.lane(k), hs, "case {case} lane {k}");
                let f_n = -c.force.dot(n);
                let f_t = (c.force + f_n * n).length();
                slid |= f_t > 0.0 && f_t >= law.friction * f_n * (1.0 - 1e-9);
            }
            if slid {
                sliding_groups += 1;
            } else {
                sticking_groups += 1;
            }
        }
        assert!(
            sliding_groups > 500 && sticking_groups > 500,
            "{sliding_groups} groups with a sliding contact, {sticking_groups} without"
        );
    }
}
