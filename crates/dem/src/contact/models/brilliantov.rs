//! The paper's damping, eq. (1): A times the elastic stiffness times dx/dt (for Hertz,
//! A K_n x^{1/2} dx/dt: Brilliantov et al. 1996, with A = 1.5 A' of their and MercuryDPM's
//! convention). No tangential damping (eqs. 2-3). The restitution falls with speed.

use crate::contact::law::{DampingModel, Elastic, LinearDashpot, Model, NormalModel, Set, Setting};
use crate::error::{DemError, check};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Brilliantov {
    /// A (s).
    pub a: f64,
}

impl Model for Brilliantov {
    const KEY: &'static str = "brilliantov";
    const ABOUT: &'static str = "the paper's eq. (1): A K_n x^{1/2} dx/dt, A calibrated to the restitution at material.calibration_speed";
    fn check(&self) -> Result<(), DemError> {
        check("damping", self.a, self.a >= 0.0, "must be >= 0 (seconds)")?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!("damping A = {:.6e} s (Brilliantov, the paper's eq. 1)", self.a)
    }
}

impl DampingModel for Brilliantov {
    /// k (x + A dx/dt): the linear dashpots' kernel with eta = 0, to the bit.
    type Kernel = LinearDashpot;
    fn kernel(&self) -> LinearDashpot {
        LinearDashpot { a: self.a, eta: 0.0 }
    }
    fn setting(_: &[f64]) -> Setting {
        Setting::Calibrated
    }
    fn build(from: Set) -> Result<Self, DemError> {
        match from {
            Set::Coefficient(a) => {
                let m = Self { a };
                m.check()?;
                Ok(m)
            }
            _ => Err(DemError::Calibration(
                "the Brilliantov damping is set by its coefficient A".into(),
            )),
        }
    }
    fn coefficient(&self) -> Option<f64> {
        Some(self.a)
    }
    /// A linear spring (gamma = A k_n): the damped oscillator's whose force is clamped at
    /// zero, the same at every speed.
    /// Hertz: Müller & Pöschel's (2011) Padé form of the series of Ramírez et al. 1999 /
    /// Schwager & Pöschel 2008, beta = A (K_n/m*)^{2/5} in the paper's convention for A.
    fn restitution<N: NormalModel>(
        &self,
        n: &N,
        e: &Elastic,
        r_star: f64,
        m_star: f64,
        v: f64,
    ) -> Option<f64> {
        if let Some(k) = n.linear_stiffness() {
            return super::oscillator_restitution(self.a * k, k, m_star);
        }
        if !N::HERTZIAN {
            return None;
        }
        let beta = self.a * (e.kn * r_star.sqrt() / m_star).powf(0.4);
        let vs = beta.sqrt() * v.powf(0.1);
        let c = 0.501086 * vs;
        Some(
            (1.0 + c)
                / (1.0 + c + 1.15345 * vs.powi(2) + 0.577977 * vs.powi(3) + 0.532178 * vs.powi(4)),
        )
    }
}
