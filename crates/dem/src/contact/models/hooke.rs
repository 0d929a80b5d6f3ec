//! The linear spring-dashpot of LIGGGHTS `model hooke` and LAMMPS `gran/hooke/history`:
//! F = k_n x, a tangential spring of constant stiffness k_t.

use crate::contact::law::{Elastic, Model, NormalModel, Param, RootSpring};
use crate::error::{DemError, positive};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hooke {
    /// Normal stiffness k_n (N/m).
    pub kn: f64,
    /// Tangential stiffness k_t (N/m).
    pub kt: f64,
}

impl Hooke {
    /// LIGGGHTS' rule for k_n: the linear spring whose largest overlap in a head-on impact at
    /// `speed` is Hertz's, k_n = 16/15 sqrt(R*) E* (15 m* v^2 / (16 sqrt(R*) E*))^{1/5}; and
    /// k_t = 2/7 k_n (Silbert et al. 2001: equal normal and tangential periods for a sphere).
    pub fn matching_hertz(e_star: f64, r_star: f64, m_star: f64, speed: f64) -> Self {
        let s = r_star.sqrt() * e_star;
        let kn = 16.0 / 15.0 * s * (15.0 * m_star * speed * speed / (16.0 * s)).powf(0.2);
        Self::of_kn(kn)
    }
}

impl Hooke {
    /// k_t = 2/7 k_n.
    fn of_kn(kn: f64) -> Self {
        Self {
            kn,
            kt: 2.0 / 7.0 * kn,
        }
    }
}

impl Model for Hooke {
    const KEY: &'static str = "hooke";
    const ABOUT: &'static str =
        "linear spring-dashpot (LIGGGHTS model hooke): F = k_n x, tangential k_t";
    const PARAMS: &'static [Param] = &[Param {
        name: "hooke_stiffness",
        unit: "N/m",
        about: "k_n of the Hooke model (k_t = 2/7 k_n); 0: matched to Hertz at the impact speed",
        default: 0.0,
        min: 0.0,
        max: f64::MAX,
        expected: "must be a finite number >= 0 (N/m; 0: matched to Hertz at the impact speed)",
    }];
    /// k_n given; 0 leaves it to the front end to match it to Hertz (`NormalModel::matched`).
    fn from_params(values: &[f64]) -> Option<Result<Self, DemError>> {
        let kn = values.first().copied().unwrap_or(0.0);
        if kn == 0.0 {
            return None;
        }
        Some(
            Self::PARAMS[0]
                .check(kn)
                .map(Self::of_kn)
                .and_then(|h| h.check().map(|()| h)),
        )
    }
    fn check(&self) -> Result<(), DemError> {
        positive("Hooke normal stiffness", self.kn)?;
        positive("Hooke tangential stiffness", self.kt)?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!(
            "Hooke normal force, k_n = {:.4e} N/m, k_t = {:.4e} N/m",
            self.kn, self.kt
        )
    }
}

impl NormalModel for Hooke {
    /// k_n and k_t constant (`RootSpring` with w = 0), with LIGGGHTS' dashpots gamma =
    /// 2 |beta| sqrt(k m*): damping ratio |beta|, restitution e for a contact allowed to pull at
    /// its end. sandbag's never pulls (the force is clamped at 0, the contact ends when it
    /// vanishes), so the rebound is Schwager & Pöschel's (2007) for that ratio: 0.808 for
    /// e = 0.8, 0.550 for e = 0.5, the same at every speed (tested).
    type Kernel = RootSpring;
    fn kernel(&self) -> RootSpring {
        RootSpring {
            w: 0.0,
            kn: self.kn,
            kt: self.kt,
        }
    }
    const DASHPOT: bool = true;
    fn linear_stiffness(&self) -> Option<f64> {
        Some(self.kn)
    }
    fn energy(&self, _: &Elastic, _: f64, delta: f64) -> f64 {
        0.5 * self.kn * delta * delta
    }
    fn matched(e_star: f64, r_star: f64, m_star: f64, speed: f64) -> Option<Self> {
        Some(Self::matching_hertz(e_star, r_star, m_star, speed))
    }
    fn softened(&self, factor: f64) -> Self {
        Self {
            kn: self.kn * factor,
            kt: self.kt * factor,
        }
    }
}
