//! The contact law for four contacts at once (`wide::f64x4`), for the grain-pair loop, where
//! the law's chain of square roots and divisions is the cost. Every operation mirrors
//! `contact::hertz_mindlin` in the same order, so each lane gives the scalar result (tested).

use crate::material::ContactLaw;
use glam::DVec3;
use wide::f64x4;

/// Four 3-vectors, one per lane.
#[derive(Clone, Copy)]
pub(crate) struct V3x4 {
    pub x: f64x4,
    pub y: f64x4,
    pub z: f64x4,
}

impl V3x4 {
    #[inline(always)]
    pub fn from_lanes(v: [DVec3; 4]) -> Self {
        Self {
            x: f64x4::new([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: f64x4::new([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: f64x4::new([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    #[inline(always)]
    pub fn to_lanes(self) -> [DVec3; 4] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        [0, 1, 2, 3].map(|k| DVec3::new(x[k], y[k], z[k]))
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
    pub fn dot(self, o: Self) -> f64x4 {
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
    pub fn scale(self, s: f64x4) -> Self {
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
    pub fn select(mask: f64x4, t: Self, f: Self) -> Self {
        Self {
            x: mask.select(t.x, f.x),
            y: mask.select(t.y, f.y),
            z: mask.select(t.z, f.z),
        }
    }
}

/// `contact::hertz_mindlin` for four contacts: returns (force on A, n x F_t) per lane and
/// updates the histories.
#[inline(always)]
pub(crate) fn hertz_mindlin_x4(
    law: &ContactLaw,
    sqrt_r_star: f64x4,
    delta: f64x4,
    n: V3x4,
    v_rel: V3x4,
    hist: &mut V3x4,
    dt: f64,
) -> (V3x4, V3x4) {
    let zero = f64x4::ZERO;
    let sd = delta.sqrt();
    let vn = v_rel.dot(n);
    let kn_sd = f64x4::splat(law.kn_coef) * sqrt_r_star * sd;
    let fn_ = (kn_sd * (delta + f64x4::splat(law.damping) * vn)).fast_max(zero);

    let h_old = *hist;
    let mut h = h_old.sub(n.scale(h_old.dot(n)));
    let old2 = h_old.dot(h_old);
    let new2 = h.dot(h);
    let turn = new2.simd_gt(zero) & new2.simd_ne(old2);
    h = V3x4::select(turn, h.scale((old2 / new2).sqrt()), h);
    let vt = v_rel.sub(n.scale(vn));
    h = h.add(vt.scale(f64x4::splat(dt)));
    let ks_sd = f64x4::splat(law.ks_coef) * sqrt_r_star * sd;
    let mut ft = h.scale(-ks_sd);
    let fmax = f64x4::splat(law.friction) * fn_;
    let ft2 = ft.dot(ft);
    let slide = ft2.simd_gt(fmax * fmax);
    let s = fmax / ft2.sqrt();
    h = V3x4::select(slide, h.scale(s), h);
    ft = V3x4::select(slide, ft.scale(s), ft);
    *hist = h;
    (ft.sub(n.scale(fn_)), n.cross(ft))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::hertz_mindlin;
    use crate::material::{Material, ShearForm};

    #[test]
    fn four_lanes_give_the_scalar_law_exactly() {
        let m = Material::paper_glass();
        let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 3e-6, 0.5).unwrap();
        let mut seed = 12345u64;
        let mut u = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..2000 {
            let mut lanes = Vec::new();
            for _ in 0..4 {
                let n = DVec3::new(u(), u(), u()).normalize();
                let v = DVec3::new(u(), u(), u()) * 2.0;
                // Some histories large enough to slide, some zero.
                let h = if case % 3 == 0 {
                    DVec3::ZERO
                } else {
                    DVec3::new(u(), u(), u()) * 1e-5
                };
                lanes.push((1e-3 * (0.6 + u()), 1e-6 * (0.55 + u()), n, v, h));
            }
            let sr = f64x4::new([0, 1, 2, 3].map(|k| lanes[k].0.sqrt()));
            let dl = f64x4::new([0, 1, 2, 3].map(|k| lanes[k].1));
            let n4 = V3x4::from_lanes([0, 1, 2, 3].map(|k| lanes[k].2));
            let v4 = V3x4::from_lanes([0, 1, 2, 3].map(|k| lanes[k].3));
            let mut h4 = V3x4::from_lanes([0, 1, 2, 3].map(|k| lanes[k].4));
            let (f4, l4) = hertz_mindlin_x4(&law, sr, dl, n4, v4, &mut h4, 1.5e-6);
            for (k, &(rs, d, n, v, h)) in lanes.iter().enumerate() {
                let mut hs = h;
                let c = hertz_mindlin(&law, rs.sqrt(), d, n, v, &mut hs, 1.5e-6);
                assert_eq!(f4.lane(k), c.force, "case {case} lane {k}");
                assert_eq!(l4.lane(k), c.lever, "case {case} lane {k}");
                assert_eq!(h4.lane(k), hs, "case {case} lane {k}");
            }
        }
    }
}
