//! No rolling resistance (the paper).

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Model, RollingModel, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct NoRolling;

impl Model for NoRolling {
    const KEY: &'static str = "none";
    const ABOUT: &'static str = "no rolling resistance (the paper)";
    fn from_params(_: &[f64]) -> Option<Result<Self, DemError>> {
        Some(Ok(Self))
    }
    fn check(&self) -> Result<(), DemError> {
        Ok(())
    }
    fn describe(&self) -> String {
        "no rolling resistance".into()
    }
}

impl RollingModel for NoRolling {
    const ACTIVE: bool = false;
    const HISTORY: bool = false;
    #[inline(always)]
    fn torque<R: Real>(&self, _: &Touch<R>, _: R, _: R, _: R, _: &mut V3<R>) -> V3<R> {
        V3::zero()
    }
}
