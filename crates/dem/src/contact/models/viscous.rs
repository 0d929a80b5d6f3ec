//! A normal dashpot of constant coefficient, F_n = k(x) x + eta dx/dt (LAMMPS `gran/*`
//! `damping velocity`, Cundall & Strack's linear dashpot): the same eta at every overlap.
//! On a linear spring (Hooke) it is the damped oscillator, the same restitution at every
//! speed; on Hertz's the restitution rises with the impact speed, faster than the paper's
//! damping's does. eta is given (`material.viscous_damping`, N s/m) or, at 0, calibrated so
//! that a grain pair rebounds with `material.restitution` at `material.calibration_speed`.
//! No tangential damping.

use crate::contact::law::{
    DampingModel, Elastic, LinearDashpot, Model, NormalModel, Param, Set, Setting,
};
use crate::error::{DemError, check};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Viscous {
    /// eta (N s/m).
    pub eta: f64,
}

impl Model for Viscous {
    const KEY: &'static str = "viscous";
    const ABOUT: &'static str = "a constant dashpot eta dx/dt (LAMMPS damping velocity): eta given by material.viscous_damping, or at 0 calibrated to the restitution";
    const PARAMS: &'static [Param] = &[Param {
        name: "viscous_damping",
        unit: "N s/m",
        about: "the viscous damping's coefficient eta (0: calibrated to material.restitution at material.calibration_speed)",
        default: 0.0,
        min: 0.0,
        max: f64::MAX,
        expected: "must be >= 0 (N s/m; 0 calibrates it)",
    }];
    fn check(&self) -> Result<(), DemError> {
        check("viscous damping", self.eta, self.eta >= 0.0, "must be >= 0 (N s/m)")?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!("viscous damping, eta = {:.6e} N s/m", self.eta)
    }
}

impl DampingModel for Viscous {
    /// k x + eta dx/dt: the linear dashpots' kernel with a = 0, to the bit (no compiled copy
    /// of its own).
    type Kernel = LinearDashpot;
    fn kernel(&self) -> LinearDashpot {
        LinearDashpot {
            a: 0.0,
            eta: self.eta,
        }
    }
    fn setting(params: &[f64]) -> Setting {
        if params.first().copied().unwrap_or(0.0) > 0.0 {
            Setting::Given
        } else {
            Setting::Calibrated
        }
    }
    fn build(from: Set) -> Result<Self, DemError> {
        let eta = match from {
            Set::Coefficient(a) => a,
            Set::Params(p) => Self::PARAMS[0].check(p.first().copied().unwrap_or(f64::NAN))?,
            Set::Restitution(_) => {
                return Err(DemError::Calibration(
                    "the viscous damping is set by its coefficient".into(),
                ));
            }
        };
        let m = Self { eta };
        m.check()?;
        Ok(m)
    }
    fn coefficient(&self) -> Option<f64> {
        Some(self.eta)
    }
    fn restitution<N: NormalModel>(
        &self,
        n: &N,
        _: &Elastic,
        _: f64,
        m_star: f64,
        _: f64,
    ) -> Option<f64> {
        n.linear_stiffness()
            .and_then(|k| super::oscillator_restitution(self.eta, k, m_star))
    }
}
