//! The paper's damping, eq. (1): A times the elastic stiffness times dx/dt (for Hertz,
//! A K_n x^{1/2} dx/dt: Brilliantov et al. 1996, with A = 1.5 A' of their and MercuryDPM's
//! convention). No tangential damping (eqs. 2-3). The restitution falls with speed.

use crate::contact::lanes::Real;
use crate::contact::law::{DampingModel, Elastic, Model, NormalModel, Touch};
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
        format!("Brilliantov damping, A = {:.6e} s", self.a)
    }
}

impl DampingModel for Brilliantov {
    const NEEDS_MASS: bool = false;
    #[inline(always)]
    fn normal<R: Real, N: NormalModel>(
        &self,
        _: &N,
        _: &Elastic,
        t: &Touch<R>,
        k: R,
        _: R,
        vn: R,
    ) -> R {
        k * (t.delta + R::splat(self.a) * vn)
    }
}
