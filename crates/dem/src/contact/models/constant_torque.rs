//! A constant torque mu_r R* F_n against the relative rolling (LIGGGHTS `rolling_friction
//! cdt`). It has no rest state: a body at rest on it is kicked back and forth by dt.

use super::rolling_rate;
use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Model, Param, RollingModel, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstantTorque {
    pub mu_r: f64,
}

impl Model for ConstantTorque {
    const KEY: &'static str = "constant-torque";
    const ABOUT: &'static str = "LIGGGHTS cdt: a constant torque mu_r R* F_n against the rolling";
    const PARAMS: &'static [Param] = &[super::ROLLING_FRICTION];
    fn from_params(values: &[f64]) -> Option<Result<Self, DemError>> {
        let m = Self {
            mu_r: values.first().copied().unwrap_or(f64::NAN),
        };
        Some(m.check().map(|_| m))
    }
    fn check(&self) -> Result<(), DemError> {
        super::check_mu_r(self.mu_r)
    }
    fn describe(&self) -> String {
        format!("rolling resistance constant torque, mu_r = {}", self.mu_r)
    }
}

impl RollingModel for ConstantTorque {
    const HISTORY: bool = false;
    #[inline(always)]
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, _: R, _: R, _: &mut V3<R>) -> V3<R> {
        let w = rolling_rate(t);
        let w2 = w.dot(w);
        let zero = R::splat(0.0);
        let size = R::splat(self.mu_r) * t.sqrt_r_star * t.sqrt_r_star * fn_;
        V3::select(w2.gt(zero), w.scale(-(size / w2.sqrt())), V3::zero())
    }
}
