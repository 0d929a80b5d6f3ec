//! The damping of LIGGGHTS `model hertz` (Tsuji et al. 1992, the coefficients of Antypov &
//! Elliott): the normal model's dashpot for restitution e (`NormalKernel::restitution_dashpot`),
//! the same e at every speed, and a tangential dashpot while the contact sticks (LIGGGHTS
//! `tangential history`). beta = ln e / sqrt(ln^2 e + pi^2).

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{
    DampingKernel, DampingModel, Elastic, Model, NormalKernel, NormalModel, Set, Setting, Touch,
};
use crate::error::{DemError, check};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tsuji {
    pub restitution: f64,
    /// |beta| of `restitution`.
    pub beta: f64,
}

impl Tsuji {
    /// The form for restitution `e` in (0, 1].
    pub fn of_restitution(e: f64) -> Result<Self, DemError> {
        check("restitution", e, e > 0.0 && e <= 1.0, "must lie in (0, 1]")?;
        let l = e.ln();
        Ok(Self {
            restitution: e,
            beta: (l / (l * l + std::f64::consts::PI.powi(2)).sqrt()).abs(),
        })
    }
}

impl Model for Tsuji {
    const KEY: &'static str = "tsuji";
    const ABOUT: &'static str = "LIGGGHTS model hertz: the restitution material.restitution at every speed, tangential damping while sticking";
    fn check(&self) -> Result<(), DemError> {
        let want = Self::of_restitution(self.restitution)?;
        check(
            "Tsuji beta",
            self.beta,
            self.beta == want.beta,
            "must be that of its restitution (Tsuji::of_restitution)",
        )?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!(
            "Tsuji damping, e = {} at every speed (beta = {:.6})",
            self.restitution, self.beta
        )
    }
}

impl DampingModel for Tsuji {
    type Kernel = Self;
    fn kernel(&self) -> Self {
        *self
    }
    fn setting(_: &[f64]) -> Setting {
        Setting::Restitution
    }
    fn build(from: Set) -> Result<Self, DemError> {
        match from {
            Set::Restitution(e) => Self::of_restitution(e),
            _ => Err(DemError::Calibration(
                "the Tsuji damping is set by its restitution".into(),
            )),
        }
    }
    /// The normal model's own dashpot for e.
    fn fits<N: NormalModel>() -> bool {
        N::DASHPOT
    }
    /// Its restitution, the same at every speed: on a linear spring the clamped oscillator's
    /// for damping ratio |beta| (LIGGGHTS' gamma_n = 2 |beta| sqrt(k_n m*)), not e itself,
    /// since the contact never pulls; on Hertz's e.
    fn restitution<N: NormalModel>(
        &self,
        n: &N,
        _: &Elastic,
        _: f64,
        m_star: f64,
        _: f64,
    ) -> Option<f64> {
        match n.linear_stiffness() {
            Some(k) => super::oscillator_restitution(2.0 * self.beta * (k * m_star).sqrt(), k, m_star),
            None => Some(self.restitution),
        }
    }
}

impl DampingKernel for Tsuji {
    const NEEDS_MASS: bool = true;
    #[inline(always)]
    fn normal<R: Real, N: NormalKernel>(
        &self,
        n: &N,
        e: &Elastic,
        t: &Touch<R>,
        k: R,
        sd: R,
        vn: R,
    ) -> R {
        let gamma = n.restitution_dashpot(e, t, sd, self.beta);
        k * t.delta + gamma * vn
    }
    #[inline(always)]
    fn sticking<R: Real, N: NormalKernel>(
        &self,
        n: &N,
        ft: V3<R>,
        ks_sd: R,
        t: &Touch<R>,
        vt: V3<R>,
    ) -> V3<R> {
        ft.sub(vt.scale(n.tangential_dashpot(ks_sd, t, self.beta)))
    }
}
