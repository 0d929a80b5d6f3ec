//! The list of contact sub-models: the one place a new model is named. From it come the
//! runtime enums (`Normal`, `Damping`, `Rolling`, `Cohesion`, each variant holding its model's
//! parameters), their keys (what a scenario writes, what `sandbag show` lists), their checks
//! and descriptions, and the `with_*!` macros from which `dispatch!` builds the typed law, one
//! compiled copy per combination (the kernels' static dispatch).
//!
//! Adding a model: its file in `models/` (its type, `Model` and its kind's trait), and one line
//! below. Nothing else in the engine names it.

use super::models::*;

registry! {$
    /// How the elastic normal force grows with the overlap (and with it the tangential
    /// spring's stiffness and the dashpot that gives a restitution).
    Normal, with_normal, NormalModel {
        Hertz => Hertz,
        Hooke => Hooke,
    }
    /// How the normal force is damped.
    Damping, with_damping, DampingModel {
        Brilliantov => Brilliantov,
        Tsuji => Tsuji,
    }
    /// Rolling resistance.
    Rolling, with_rolling, RollingModel {
        None => NoRolling,
        Epsd2 => Epsd2,
        ConstantTorque => ConstantTorque,
    }
    /// An attraction between touching bodies.
    Cohesion, with_cohesion, CohesionModel {
        None => NoCohesion,
        Sjkr => Sjkr,
    }
}
