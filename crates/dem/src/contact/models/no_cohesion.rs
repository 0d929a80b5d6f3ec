//! No cohesion (the paper): touching bodies only push.

use crate::contact::law::{CohesionModel, LinearPull, Model};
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
    /// The linear pull at zero (to the bit: F_n - 0 = F_n).
    type Kernel = LinearPull;
    fn kernel(&self) -> LinearPull {
        LinearPull { c: 0.0 }
    }
    fn energy(&self, _: f64, _: f64) -> f64 {
        0.0
    }
}
