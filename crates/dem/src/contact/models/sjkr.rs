//! Simplified JKR cohesion (LIGGGHTS `cohesion sjkr`, to first order in the overlap): an
//! attraction k_c A over the contact area A = pi a^2, a^2 = 2 R* x (the two spheres'
//! intersection circle for a small overlap x), i.e. F_c = 2 pi k_c R* x, while they overlap.
//! With Hertz the net force K x^{3/2} - c x (c = 2 pi k_c R*) is most attractive at
//! x* = (2c / 3K)^2, where it pulls with 4 c^3 / (27 K^2): the pull-off force. The Coulomb cap
//! and the rolling cap read the repulsive part alone.

use crate::contact::law::{CohesionModel, LinearPull, Model, Param};
use crate::error::{DemError, positive};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sjkr {
    /// Cohesion energy density k_c (J/m^3).
    pub energy_density: f64,
}

impl Sjkr {
    /// c of F_c = c x (N/m) for effective radius `r_star`.
    pub fn coefficient(&self, r_star: f64) -> f64 {
        2.0 * std::f64::consts::PI * self.energy_density * r_star
    }

    /// With Hertz's K_n = `kn` (N/m^{3/2}): the overlap of the strongest pull and that pull
    /// (N, > 0), the pull-off force.
    pub fn hertz_pull_off(&self, kn: f64, r_star: f64) -> (f64, f64) {
        let c = self.coefficient(r_star);
        (
            (2.0 * c / (3.0 * kn)).powi(2),
            4.0 * c.powi(3) / (27.0 * kn * kn),
        )
    }
}

impl Model for Sjkr {
    const KEY: &'static str = "sjkr";
    const ABOUT: &'static str =
        "simplified JKR (LIGGGHTS cohesion sjkr): F_c = k_c pi a^2, a^2 = 2 R* x, while touching";
    const PARAMS: &'static [Param] = &[Param {
        name: "cohesion_energy_density",
        unit: "J/m^3",
        about: "SJKR cohesion k_c of every contact; 0: none (the paper)",
        default: 0.0,
        min: 0.0,
        max: 1e9,
        expected: "must lie in [0, 1e9] J/m^3 (0: no cohesion)",
    }];
    /// k_c > 0 selects it; 0 is no cohesion (None: the front end's default, `NoCohesion`).
    fn from_params(values: &[f64]) -> Option<Result<Self, DemError>> {
        let k = values.first().copied().unwrap_or(0.0);
        if k == 0.0 {
            return None;
        }
        Some(Self::PARAMS[0].check(k).and_then(|energy_density| {
            let c = Self { energy_density };
            c.check().map(|()| c)
        }))
    }
    fn check(&self) -> Result<(), DemError> {
        positive("cohesion energy density", self.energy_density)?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!("SJKR cohesion, k_c = {:.4e} J/m^3", self.energy_density)
    }
}

impl CohesionModel for Sjkr {
    /// F_c = c R* x with c = 2 pi k_c.
    type Kernel = LinearPull;
    fn kernel(&self) -> LinearPull {
        LinearPull {
            c: 2.0 * std::f64::consts::PI * self.energy_density,
        }
    }
    /// -c x^2 / 2: the work the attraction has done since the contact began.
    fn energy(&self, sqrt_r_star: f64, delta: f64) -> f64 {
        -0.5 * self.coefficient(sqrt_r_star * sqrt_r_star) * delta * delta
    }
}
