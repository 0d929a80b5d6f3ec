//! Hertz elasticity (the paper's eqs. 1, 4): F = K_n x^{3/2}, K_n = 4/3 E* sqrt(R*), and with
//! it Mindlin's tangential stiffness K_s x^{1/2}, K_s = 8 G* sqrt(R*) (eqs. 2, 5).

use crate::contact::lanes::Real;
use crate::contact::law::{Elastic, Model, NormalModel, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Hertz;

impl Model for Hertz {
    const KEY: &'static str = "hertz";
    const ABOUT: &'static str =
        "Hertz: F = 4/3 E* sqrt(R*) x^{3/2}, tangential 8 G* sqrt(R* x) (the paper)";
    fn from_params(_: &[f64]) -> Option<Result<Self, DemError>> {
        Some(Ok(Self))
    }
    fn check(&self) -> Result<(), DemError> {
        Ok(())
    }
    fn describe(&self) -> String {
        "Hertz normal force".into()
    }
}

impl NormalModel for Hertz {
    const DASHPOT: bool = true;
    const HERTZIAN: bool = true;
    #[inline(always)]
    fn stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R {
        R::splat(e.kn) * t.sqrt_r_star * sd
    }
    #[inline(always)]
    fn tangential_stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R {
        R::splat(e.ks) * t.sqrt_r_star * sd
    }
    /// Tsuji et al. (1992) with the coefficients of LIGGGHTS `model hertz`: gamma_n =
    /// sqrt(5) |beta| sqrt(K_n m*) x^{1/4}, which keeps e the same at every speed.
    #[inline(always)]
    fn restitution_dashpot<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R, beta: f64) -> R {
        R::splat(5f64.sqrt() * beta)
            * (R::splat(e.kn) * t.sqrt_r_star * t.m_star).sqrt()
            * sd.sqrt()
    }
    /// gamma_t = 2 sqrt(5/6) |beta| sqrt(K_s x^{1/2} m*) (LIGGGHTS `tangential history`).
    #[inline(always)]
    fn tangential_dashpot<R: Real>(&self, ks_sd: R, t: &Touch<R>, beta: f64) -> R {
        R::splat(2.0 * (5.0f64 / 6.0).sqrt() * beta) * (ks_sd * t.m_star).sqrt()
    }
    fn energy(&self, e: &Elastic, sqrt_r_star: f64, delta: f64) -> f64 {
        0.4 * e.kn * sqrt_r_star * delta * delta * delta.sqrt()
    }
}
