//! The critical time step of the paper's eq. (6) (the Rayleigh-wave time).

use crate::Material;
use crate::error::{DemError, check, positive};

/// t_max = pi R_min / (0.163 nu + 0.8766) sqrt(rho / G), eq. (6).
pub fn rayleigh_time(r_min: f64, material: &Material) -> Result<f64, DemError> {
    positive("r_min", r_min)?;
    Ok(
        std::f64::consts::PI * r_min / (0.163 * material.poisson + 0.8766)
            * (material.density / material.shear_modulus()).sqrt(),
    )
}

/// dt = alpha t_max; alpha = 0.2 is the paper's value for dense beds.
pub fn time_step(r_min: f64, material: &Material, alpha: f64) -> Result<f64, DemError> {
    check(
        "alpha",
        alpha,
        alpha > 0.0 && alpha <= 1.0,
        "must lie in (0, 1]",
    )?;
    Ok(alpha * rayleigh_time(r_min, material)?)
}

/// dt = alpha t_max for any alpha > 0, past the stability limit too (the caller has asked for
/// it explicitly).
pub fn time_step_unchecked(r_min: f64, material: &Material, alpha: f64) -> Result<f64, DemError> {
    check("alpha", alpha, alpha > 0.0, "must be > 0")?;
    Ok(alpha * rayleigh_time(r_min, material)?)
}
