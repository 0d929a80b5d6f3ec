//! The number types the contact law is written over, so that it is written once: one contact
//! (`f64`), eight at a time (`wide::f64x8`, any CPU: the portable pair kernel) and sixteen
//! (`pipeline::avx512::Z`, the AVX-512 kernel). Each implements `Real`; `V3` is a 3-vector of
//! any of them. The kernels only load lanes, call `law::evaluate`, and store.
//!
//! Bit-identity across the three rests on every operation being the same IEEE operation in
//! the same order: no FMA, `dot` and `cross` in glam's order, `max0` returning +0 for NaN and
//! for -0 (as `f64::max(x, 0.0)`, `vmaxpd(x, 0)`), divisions where the scalar law divides.

use glam::DVec3;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

/// A float, or a group of lanes of floats, with what the contact law needs.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// One bool per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    /// max(self, 0) per lane; +0 where self is NaN or -0.
    fn max0(self) -> Self;
    /// self > o per lane (false where either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// self != o per lane (true where either is NaN).
    fn ne(self, o: Self) -> Self::Mask;
    /// `t` where `m`, else `f`, per lane.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
    /// Whether any lane of `m` is set.
    fn any(m: Self::Mask) -> bool;
    /// Whether this is one contact, where a branch is cheaper than computing both sides of a
    /// select (`V3::select_with`). Lanes select without branching.
    const ONE: bool = false;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max0(self) -> Self {
        self.max(0.0)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(m: bool, t: Self, f: Self) -> Self {
        if m { t } else { f }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    const ONE: bool = true;
}

/// Eight lanes. On AVX2 `wide::f64x8` is two 256-bit halves whose instructions alternate, so
/// two of the law's dependency chains (three roots and three divisions in a row, ~200
/// cycles) run at once.
pub type F8 = wide::f64x8;

impl Real for F8 {
    type Mask = F8;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F8::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F8::sqrt(self)
    }
    #[inline(always)]
    fn max0(self) -> Self {
        self.fast_max(F8::ZERO)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> F8 {
        self.simd_gt(o)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> F8 {
        self.simd_ne(o)
    }
    #[inline(always)]
    fn select(m: F8, t: Self, f: Self) -> Self {
        m.select(t, f)
    }
    #[inline(always)]
    fn any(m: F8) -> bool {
        m.any()
    }
}

/// Eight lanes in single precision (`wide::f32x8`): the law of the `f32` precision
/// (`Precision::F32`, `pipeline::pairs_f32`), each quantity in one 256-bit register on AVX2
/// where `F8` takes two.
pub type S8 = wide::f32x8;

impl Real for S8 {
    type Mask = S8;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        S8::splat(x as f32)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        S8::sqrt(self)
    }
    #[inline(always)]
    fn max0(self) -> Self {
        self.fast_max(S8::ZERO)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> S8 {
        self.simd_gt(o)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> S8 {
        self.simd_ne(o)
    }
    #[inline(always)]
    fn select(m: S8, t: Self, f: Self) -> Self {
        m.select(t, f)
    }
    #[inline(always)]
    fn any(m: S8) -> bool {
        m.any()
    }
}

/// A 3-vector of `Real`s: one vector, or one per lane.
#[derive(Clone, Copy, Debug)]
pub struct V3<R> {
    pub x: R,
    pub y: R,
    pub z: R,
}

impl<R: Real> V3<R> {
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }

    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        Self::new(R::splat(v.x), R::splat(v.y), R::splat(v.z))
    }

    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(DVec3::ZERO)
    }

    /// (x x') + (y y') + (z z'), glam's order.
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// glam's `cross`, term for term.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    #[inline(always)]
    pub fn scale(self, s: R) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }

    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }

    #[inline(always)]
    pub fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }

    #[inline(always)]
    pub fn select(m: R::Mask, t: Self, f: Self) -> Self {
        Self::new(
            R::select(m, t.x, f.x),
            R::select(m, t.y, f.y),
            R::select(m, t.z, f.z),
        )
    }

    /// `select(m, t(), f)`; for one contact `t()` only where `m` holds (see `Real::ONE`).
    #[inline(always)]
    pub fn select_with(m: R::Mask, t: impl FnOnce() -> Self, f: Self) -> Self {
        if R::ONE && !R::any(m) {
            f
        } else {
            Self::select(m, t(), f)
        }
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

/// Lanes of `F8` vectors from and to one `DVec3` per lane.
impl V3<F8> {
    #[inline(always)]
    pub fn from_lanes(v: [DVec3; 8]) -> Self {
        Self::new(
            F8::new(v.map(|v| v.x)),
            F8::new(v.map(|v| v.y)),
            F8::new(v.map(|v| v.z)),
        )
    }

    #[inline(always)]
    pub fn to_lanes(self) -> [DVec3; 8] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|k| DVec3::new(x[k], y[k], z[k]))
    }
}
