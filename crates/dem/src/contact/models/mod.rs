//! The contact sub-models, one file each: its parameters, key, check, description, energy and
//! the force it adds (the trait of its kind, `law::{NormalModel, DampingModel, RollingModel,
//! CohesionModel}`), and the list of them below: the one place a model is named. From it come
//! the models' modules, the runtime enums (`Normal`, `Damping`, `Rolling`, `Cohesion`, each
//! variant holding its model's parameters, written by key), their keys (what a scenario
//! writes, what `sandbag show` lists) and declared parameters, their checks and descriptions,
//! and the `with_*!` macros from which `dispatch!` builds the typed law, one compiled copy per
//! combination of the models' kernels (`NormalModel::Kernel`, ...: the kernels' static
//! dispatch; models that share a kernel share its copies).
//!
//! Adding a model: its file here (its type, `Model` and its kind's trait), and one line in the
//! list. Nothing else in the engine, nor in sandbag, names it (docs/adding-a-model.md).

registry! {$
    /// How the elastic normal force grows with the overlap (and with it the tangential
    /// spring's stiffness and the dashpot that gives a restitution).
    Normal, with_normal, normal_type, NormalModel {
        Hertz => hertz::Hertz,
        Hooke => hooke::Hooke,
        WaltonBraun => walton_braun::WaltonBraun,
    }
    /// How the normal force is damped.
    Damping, with_damping, damping_type, DampingModel {
        Brilliantov => brilliantov::Brilliantov,
        Tsuji => tsuji::Tsuji,
        Viscous => viscous::Viscous,
    }
    /// Rolling resistance.
    Rolling, with_rolling, rolling_type, RollingModel {
        None => no_rolling::NoRolling,
        Epsd2 => epsd2::Epsd2,
        ConstantTorque => constant_torque::ConstantTorque,
    }
    /// An attraction between touching bodies.
    Cohesion, with_cohesion, cohesion_type, CohesionModel {
        None => no_cohesion::NoCohesion,
        Sjkr => sjkr::Sjkr,
    }
}

use super::lanes::{Real, V3};
use super::law::Touch;

/// The rolling models' one parameter (a front end reads it as `material.rolling_friction`).
pub(crate) const ROLLING_FRICTION: crate::contact::law::Param = crate::contact::law::Param {
    name: "rolling_friction",
    unit: "",
    about: "rolling friction mu_r of every contact",
    default: 0.0,
    min: 0.0,
    max: f64::MAX,
    expected: "must be > 0",
};

/// A rolling friction coefficient's check (the models that take one).
pub(crate) fn check_mu_r(mu_r: f64) -> Result<(), crate::error::DemError> {
    crate::error::check("rolling friction", mu_r, mu_r > 0.0, "must be > 0")?;
    Ok(())
}

/// The restitution of a linear spring `k` with a dashpot `gamma` for reduced mass `m_star`
/// (damping ratio zeta = gamma / (2 sqrt(k m*))), the same at every speed. The contact ends
/// when its force, clamped at zero, vanishes (sandbag's contacts never pull), before the
/// overlap does: Schwager & Pöschel's (Granular Matter 9, 465, 2007) exp(-zeta/w (pi -
/// atan(2 zeta w / (1 - 2 zeta^2)))), w = sqrt(1 - zeta^2), not the exp(-pi zeta / w) of a
/// contact that pulls at its end (0.808 against 0.8 at zeta = 0.07). None when overdamped.
pub(crate) fn oscillator_restitution(gamma: f64, k: f64, m_star: f64) -> Option<f64> {
    let zeta = 0.5 * gamma / (k * m_star).sqrt();
    if !(zeta < 1.0) {
        return None;
    }
    let w = (1.0 - zeta * zeta).sqrt();
    let (num, den) = (2.0 * zeta * w, 1.0 - 2.0 * zeta * zeta);
    let phase = if den > 0.0 {
        std::f64::consts::PI - (num / den).atan()
    } else {
        (num / -den).atan()
    };
    Some((-zeta / w * phase).exp())
}

/// The rolling part of omega_A - omega_B: its component along n (twisting) removed.
#[inline(always)]
pub(crate) fn rolling_rate<R: Real>(t: &Touch<R>) -> V3<R> {
    t.w_rel.sub(t.n.scale(t.w_rel.dot(t.n)))
}
