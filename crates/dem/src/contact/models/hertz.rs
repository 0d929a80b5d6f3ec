//! Hertz elasticity (the paper's eqs. 1, 4): F = K_n x^{3/2}, K_n = 4/3 E* sqrt(R*), and with
//! it Mindlin's tangential stiffness K_s x^{1/2}, K_s = 8 G* sqrt(R*) (eqs. 2, 5).

use crate::contact::law::{Elastic, Model, NormalModel, RootSpring};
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
    /// `RootSpring::HERTZ`: K_n x^{1/2} and Mindlin's K_s x^{1/2}, with Tsuji's dashpots of
    /// LIGGGHTS `model hertz`.
    type Kernel = RootSpring;
    fn kernel(&self) -> RootSpring {
        RootSpring::HERTZ
    }
    const DASHPOT: bool = true;
    const HERTZIAN: bool = true;
    fn energy(&self, e: &Elastic, sqrt_r_star: f64, delta: f64) -> f64 {
        0.4 * e.kn * sqrt_r_star * delta * delta * delta.sqrt()
    }
}
