//! The contact sub-models, one file each: its parameters, key, check, description, energy and
//! the force it adds (the trait of its kind, `law::{NormalModel, DampingModel, RollingModel,
//! CohesionModel}`). `registry.rs` lists them.

mod brilliantov;
mod constant_torque;
mod epsd2;
mod hertz;
mod hooke;
mod no_cohesion;
mod no_rolling;
mod sjkr;
mod tsuji;

pub use brilliantov::Brilliantov;
pub use constant_torque::ConstantTorque;
pub use epsd2::Epsd2;
pub use hertz::Hertz;
pub use hooke::Hooke;
pub use no_cohesion::NoCohesion;
pub use no_rolling::NoRolling;
pub use sjkr::Sjkr;
pub use tsuji::Tsuji;

use super::lanes::{Real, V3};
use super::law::Touch;

/// A rolling friction coefficient's check (the models that take one).
pub(crate) fn check_mu_r(mu_r: f64) -> Result<(), crate::error::DemError> {
    crate::error::check("rolling friction", mu_r, mu_r > 0.0, "must be > 0")?;
    Ok(())
}

/// The rolling part of omega_A - omega_B: its component along n (twisting) removed.
#[inline(always)]
pub(crate) fn rolling_rate<R: Real>(t: &Touch<R>) -> V3<R> {
    t.w_rel.sub(t.n.scale(t.w_rel.dot(t.n)))
}
