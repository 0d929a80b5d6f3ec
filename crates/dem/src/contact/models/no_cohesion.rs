//! No cohesion (the paper): touching bodies only push.

use crate::contact::lanes::Real;
use crate::contact::law::{CohesionModel, Model, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct NoCohesion;

impl Model for NoCohesion {
    const KEY: &'static str = "none";
    const ABOUT: &'static str = "no cohesion (the paper)";
    fn from_params(_: &[f64]) -> Option<Result<Self, DemError>> {
        Some(Ok(Self))
    }
    fn check(&self) -> Result<(), DemError> {
        Ok(())
    }
    fn describe(&self) -> String {
        "no cohesion".into()
    }
}

impl CohesionModel for NoCohesion {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn pull<R: Real>(&self, _: &Touch<R>) -> R {
        R::splat(0.0)
    }
    fn energy(&self, _: f64, _: f64) -> f64 {
        0.0
    }
}
