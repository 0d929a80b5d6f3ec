//! The linear spring-dashpot of LIGGGHTS `model hooke` and LAMMPS `gran/hooke/history`:
//! F = k_n x, a tangential spring of constant stiffness k_t.

use crate::contact::lanes::Real;
use crate::contact::law::{Elastic, Model, NormalModel, Touch};
use crate::error::{DemError, positive};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hooke {
    /// Normal stiffness k_n (N/m).
    pub kn: f64,
    /// Tangential stiffness k_t (N/m).
    pub kt: f64,
}

impl Hooke {
    /// LIGGGHTS' rule for k_n: the linear spring whose largest overlap in a head-on impact at
    /// `speed` is Hertz's, k_n = 16/15 sqrt(R*) E* (15 m* v^2 / (16 sqrt(R*) E*))^{1/5}; and
    /// k_t = 2/7 k_n (Silbert et al. 2001: equal normal and tangential periods for a sphere).
    pub fn matching_hertz(e_star: f64, r_star: f64, m_star: f64, speed: f64) -> Self {
        let s = r_star.sqrt() * e_star;
        let kn = 16.0 / 15.0 * s * (15.0 * m_star * speed * speed / (16.0 * s)).powf(0.2);
        Self {
            kn,
            kt: 2.0 / 7.0 * kn,
        }
    }
}

impl Model for Hooke {
    const KEY: &'static str = "hooke";
    const ABOUT: &'static str =
        "linear spring-dashpot (LIGGGHTS model hooke): F = k_n x, tangential k_t";
    fn check(&self) -> Result<(), DemError> {
        positive("Hooke normal stiffness", self.kn)?;
        positive("Hooke tangential stiffness", self.kt)?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!(
            "Hooke normal force, k_n = {:.4e} N/m, k_t = {:.4e} N/m",
            self.kn, self.kt
        )
    }
}

impl NormalModel for Hooke {
    const DASHPOT: bool = true;
    fn linear_stiffness(&self) -> Option<f64> {
        Some(self.kn)
    }
    #[inline(always)]
    fn stiffness<R: Real>(&self, _: &Elastic, _: &Touch<R>, _: R) -> R {
        R::splat(self.kn)
    }
    #[inline(always)]
    fn tangential_stiffness<R: Real>(&self, _: &Elastic, _: &Touch<R>, _: R) -> R {
        R::splat(self.kt)
    }
    /// LIGGGHTS' gamma_n = 2 |beta| sqrt(k_n m*): damping ratio |beta|, restitution e for a
    /// contact allowed to pull at its end. sandbag's never pulls (the force is clamped at 0,
    /// the contact ends when it vanishes), so the rebound is Schwager & Pöschel's (2007) for
    /// that ratio: 0.808 for e = 0.8, 0.550 for e = 0.5, the same at every speed (tested).
    #[inline(always)]
    fn restitution_dashpot<R: Real>(&self, _: &Elastic, t: &Touch<R>, _: R, beta: f64) -> R {
        R::splat(2.0 * beta * self.kn.sqrt()) * t.m_star.sqrt()
    }
    #[inline(always)]
    fn tangential_dashpot<R: Real>(&self, _: R, t: &Touch<R>, beta: f64) -> R {
        R::splat(2.0 * beta * self.kt.sqrt()) * t.m_star.sqrt()
    }
    fn energy(&self, _: &Elastic, _: f64, delta: f64) -> f64 {
        0.5 * self.kn * delta * delta
    }
}
