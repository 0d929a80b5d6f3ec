//! LIGGGHTS `rolling_friction epsd2` (Iwashita & Oda 1998; Ai et al. 2011): a spring whose
//! torque grows by k_r (omega_rel, rolling part) dt with k_r = K_s x^{1/2} R*^2 (the
//! tangential stiffness times R*^2), capped at mu_r R* F_n (full mobilisation), no dashpot.
//! As in LIGGGHTS the stored torque is not turned with the contact.

use super::rolling_rate;
use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Model, Param, RollingModel, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Epsd2 {
    pub mu_r: f64,
}

impl Model for Epsd2 {
    const KEY: &'static str = "epsd2";
    const ABOUT: &'static str =
        "LIGGGHTS epsd2: an elastic-plastic spring, torque up to mu_r R* F_n";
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
        format!("rolling resistance epsd2, mu_r = {}", self.mu_r)
    }
}

impl RollingModel for Epsd2 {
    const HISTORY: bool = true;
    #[inline(always)]
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, ks_sd: R, dt: R, spring: &mut V3<R>) -> V3<R> {
        let r_star = t.sqrt_r_star * t.sqrt_r_star;
        let kr = ks_sd * r_star * r_star;
        let m = spring.add(rolling_rate(t).scale(kr * dt));
        let cap = R::splat(self.mu_r) * r_star * fn_;
        let m2 = m.dot(m);
        let over = m2.gt(cap * cap);
        let m = V3::select(over, m.scale(cap / m2.sqrt()), m);
        *spring = m;
        m.neg()
    }
    fn energy(&self, ks_sd: f64, r_star: f64, spring: glam::DVec3) -> f64 {
        let kr = ks_sd * r_star * r_star;
        if kr > 0.0 {
            0.5 * spring.length_squared() / kr
        } else {
            0.0
        }
    }
}
