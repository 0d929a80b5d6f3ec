//! The contact law: one composable law (`ContactLaw`: Hertz normal, a damping, a Mindlin
//! tangential spring with a Coulomb cap, a rolling resistance), written once over any number
//! of lanes (`law`, `lanes`), and the contact geometry (`geometry`). Grain pairs, walls and the
//! large body all go through it: a wall is the other body with infinite radius (R* = R), as in
//! LAMMPS GRANULAR.

pub mod geometry;
pub mod lanes;
pub mod law;

use crate::error::{DemError, check};
use crate::material::{Material, ShearForm};
use glam::DVec3;
pub use law::{Exerted, Springs, Touch};
use serde::{Deserialize, Serialize};

/// How the normal force is damped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Damping {
    /// The paper's eq. (1): A K_n x^{1/2} dx/dt, A in seconds (the paper's convention;
    /// Brilliantov's and MercuryDPM's A' = A / 1.5). The restitution falls with speed.
    Brilliantov { a: f64 },
    /// LIGGGHTS `model hertz`: restitution `restitution` at every speed, with its tangential
    /// damping while sticking (`law::Tsuji`). `beta` = |ln e| / sqrt(ln^2 e + pi^2).
    Tsuji { restitution: f64, beta: f64 },
}

impl Damping {
    /// The Tsuji form for restitution `e` in (0, 1].
    pub fn tsuji(e: f64) -> Result<Self, DemError> {
        check("restitution", e, e > 0.0 && e <= 1.0, "must lie in (0, 1]")?;
        Ok(Damping::Tsuji {
            restitution: e,
            beta: law::Tsuji::of_restitution(e).beta,
        })
    }

    /// A of the Brilliantov form (None for Tsuji).
    pub fn a(&self) -> Option<f64> {
        match *self {
            Damping::Brilliantov { a } => Some(a),
            Damping::Tsuji { .. } => None,
        }
    }

    fn checked(self) -> Result<Self, DemError> {
        match self {
            Damping::Brilliantov { a } => {
                check("damping", a, a >= 0.0, "must be >= 0 (seconds)")?;
            }
            Damping::Tsuji { restitution, .. } => {
                Damping::tsuji(restitution)?;
            }
        }
        Ok(self)
    }
}

/// A damping A (s) of the paper's form.
impl From<f64> for Damping {
    fn from(a: f64) -> Self {
        Damping::Brilliantov { a }
    }
}

/// Rolling resistance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Rolling {
    /// None (the paper).
    #[default]
    None,
    /// LIGGGHTS `epsd2`: an elastic-plastic spring, torque up to mu_r R* F_n.
    Epsd2 { mu_r: f64 },
    /// LIGGGHTS `cdt`: a constant torque mu_r R* F_n against the relative rolling.
    ConstantTorque { mu_r: f64 },
}

impl Rolling {
    /// Whether a contact keeps a rolling spring.
    pub fn has_spring(&self) -> bool {
        matches!(self, Rolling::Epsd2 { .. })
    }

    fn checked(self) -> Result<Self, DemError> {
        match self {
            Rolling::None => {}
            Rolling::Epsd2 { mu_r } | Rolling::ConstantTorque { mu_r } => {
                check("rolling friction", mu_r, mu_r > 0.0, "must be > 0")?;
            }
        }
        Ok(self)
    }
}

/// Everything one kind of contact (grain-grain, grain-wall, ...) needs, with the
/// radius-dependent factor sqrt(R*) left out: K_n = kn_coef sqrt(R*), K_s = ks_coef sqrt(R*).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// 4/3 E* (Pa), eq. (4).
    pub kn_coef: f64,
    /// 8 G* (Pa), eq. (5).
    pub ks_coef: f64,
    pub damping: Damping,
    /// Coulomb friction coefficient mu (eq. 3).
    pub friction: f64,
    pub rolling: Rolling,
}

impl ContactLaw {
    /// The law between bodies of materials `a` and `b`, mixed by the standard rules:
    /// 1/E* = (1 - nu_A^2)/E_A + (1 - nu_B^2)/E_B and G* by `form`. A wall is a sphere of
    /// infinite radius of its own material. No rolling resistance (`with_rolling`).
    pub fn between(
        a: &Material,
        b: &Material,
        form: ShearForm,
        damping: impl Into<Damping>,
        friction: f64,
    ) -> Result<Self, DemError> {
        let damping = damping.into().checked()?;
        check("friction", friction, friction >= 0.0, "must be >= 0")?;
        Ok(Self {
            kn_coef: 4.0 / 3.0 * crate::material::e_star(a, b),
            ks_coef: 8.0 * crate::material::g_star(a, b, form),
            damping,
            friction,
            rolling: Rolling::None,
        })
    }

    /// The effective modulus E* = 1 / ((1-nu_A^2)/E_A + (1-nu_B^2)/E_B).
    pub fn e_star(&self) -> f64 {
        0.75 * self.kn_coef
    }

    /// K_n of eq. (4) for effective radius `r_star` (N/m^{3/2}).
    pub fn kn(&self, r_star: f64) -> f64 {
        self.kn_coef * r_star.sqrt()
    }

    /// K_s of eq. (5) for effective radius `r_star` (N/m^{3/2}).
    pub fn ks(&self, r_star: f64) -> f64 {
        self.ks_coef * r_star.sqrt()
    }

    pub fn with_friction(mut self, friction: f64) -> Result<Self, DemError> {
        check("friction", friction, friction >= 0.0, "must be >= 0")?;
        self.friction = friction;
        Ok(self)
    }

    pub fn with_damping(mut self, damping: impl Into<Damping>) -> Result<Self, DemError> {
        self.damping = damping.into().checked()?;
        Ok(self)
    }

    pub fn with_rolling(mut self, rolling: Rolling) -> Result<Self, DemError> {
        self.rolling = rolling.checked()?;
        Ok(self)
    }

    /// The law for one contact (see `law::evaluate`).
    #[inline(always)]
    pub fn evaluate(&self, t: &Touch<f64>, s: &mut Springs<f64>, dt: f64) -> Exerted<f64> {
        dispatch!(self, |c| law::evaluate(&c, t, s, dt))
    }

    /// Elastic energy stored in one contact (J): the Hertz part 2/5 K_n x^{5/2}, the
    /// tangential spring 1/2 K_s x^{1/2} |x_s|^2 and the rolling spring |M|^2 / (2 k_r).
    pub fn energy(&self, sqrt_r_star: f64, delta: f64, tangential: DVec3, rolling: DVec3) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let sd = delta.sqrt();
        let ks_sd = self.ks_coef * sqrt_r_star * sd;
        let mut e = 0.4 * self.kn_coef * sqrt_r_star * delta * delta * sd
            + 0.5 * ks_sd * tangential.length_squared();
        if self.rolling.has_spring() {
            let r_star = sqrt_r_star * sqrt_r_star;
            let kr = ks_sd * r_star * r_star;
            if kr > 0.0 {
                e += 0.5 * rolling.length_squared() / kr;
            }
        }
        e
    }
}

/// `$body` with `$c` bound to the `law::Coefs` of `$law`'s sub-models, as types: one copy of
/// `$body` is compiled for each combination (the kernels' static dispatch).
macro_rules! dispatch {
    ($law:expr, |$c:ident| $body:expr) => {{
        use $crate::contact::law::{Brilliantov, Coefs, ConstantTorque, Epsd2, NoRolling, Tsuji};
        use $crate::contact::{Damping, Rolling};
        let l = $law;
        let (kn, ks, friction) = (l.kn_coef, l.ks_coef, l.friction);
        macro_rules! with {
            ($d:expr, $r:expr) => {{
                let $c = Coefs {
                    kn,
                    ks,
                    friction,
                    damping: $d,
                    rolling: $r,
                };
                $body
            }};
        }
        match (l.damping, l.rolling) {
            (Damping::Brilliantov { a }, Rolling::None) => with!(Brilliantov { a }, NoRolling),
            (Damping::Brilliantov { a }, Rolling::Epsd2 { mu_r }) => {
                with!(Brilliantov { a }, Epsd2 { mu_r })
            }
            (Damping::Brilliantov { a }, Rolling::ConstantTorque { mu_r }) => {
                with!(Brilliantov { a }, ConstantTorque { mu_r })
            }
            (Damping::Tsuji { beta, .. }, Rolling::None) => with!(Tsuji { beta }, NoRolling),
            (Damping::Tsuji { beta, .. }, Rolling::Epsd2 { mu_r }) => {
                with!(Tsuji { beta }, Epsd2 { mu_r })
            }
            (Damping::Tsuji { beta, .. }, Rolling::ConstantTorque { mu_r }) => {
                with!(Tsuji { beta }, ConstantTorque { mu_r })
            }
        }
    }};
}
pub(crate) use dispatch;

/// What one contact exerts on body A (the other body receives the opposite force).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForce {
    /// Total force on A (normal + tangential), N.
    pub force: DVec3,
    /// n x F_t (N): the torque on a body whose centre is at distance L from the contact point
    /// along -n (A) or +n (B) is L (n x F_t) for both bodies, so one vector serves both.
    pub lever: DVec3,
    /// Rolling-resistance torque on A (N m); B receives the opposite.
    pub roll: DVec3,
    /// |F_n| >= 0, N.
    pub normal: f64,
}

impl From<Exerted<f64>> for ContactForce {
    fn from(e: Exerted<f64>) -> Self {
        Self {
            force: e.force.into(),
            lever: e.lever.into(),
            roll: e.roll.into(),
            normal: e.normal,
        }
    }
}

/// The paper's law (eqs. 1-3, with `law`'s damping and no rolling spring) for one contact of
/// bodies at rest in rotation: overlap `delta`, unit normal `n` from A to B, `v_rel` the
/// velocity of A's contact point relative to B's, `hist` the tangential spring (updated).
pub fn hertz_mindlin(
    law: &ContactLaw,
    sqrt_r_star: f64,
    delta: f64,
    n: DVec3,
    v_rel: DVec3,
    hist: &mut DVec3,
    dt: f64,
) -> ContactForce {
    let t = Touch {
        delta,
        n: n.into(),
        sqrt_r_star,
        v_rel: v_rel.into(),
        w_rel: lanes::V3::zero(),
        m_star: 0.0,
    };
    let mut s = Springs {
        tangential: (*hist).into(),
        rolling: lanes::V3::zero(),
    };
    let e = law.evaluate(&t, &mut s, dt);
    *hist = s.tangential.into();
    e.into()
}
