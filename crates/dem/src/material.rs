//! Materials and the constants of the contact law (paper eqs. 4-5).

use crate::error::{DemError, check, positive};
use serde::{Deserialize, Serialize};

/// An isotropic elastic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson's ratio nu (-).
    pub poisson: f64,
    /// Density rho (kg/m^3).
    pub density: f64,
}

impl Material {
    pub fn new(young: f64, poisson: f64, density: f64) -> Result<Self, DemError> {
        positive("young", young)?;
        check(
            "poisson",
            poisson,
            poisson > -1.0 && poisson < 0.5,
            "must lie in (-1, 0.5)",
        )?;
        positive("density", density)?;
        Ok(Self {
            young,
            poisson,
            density,
        })
    }

    /// Table 1 of the paper: glass beads, E = 5 GPa, nu = 0.22, rho = 2650 kg/m^3.
    pub fn paper_glass() -> Self {
        Self {
            young: 5.0e9,
            poisson: 0.22,
            density: 2650.0,
        }
    }

    /// Shear modulus G = E / (2 (1 + nu)).
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }
}

/// Which effective shear modulus G* the tangential stiffness (eq. 5) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShearForm {
    /// Mindlin's two-body form, 1/G* = (2 - nu_A)/G_A + (2 - nu_B)/G_B, i.e. G/(2(2 - nu)) for
    /// one material. K_s/K_n = 0.876 for nu = 0.22, inside Mindlin's physical range [2/3, 1].
    #[default]
    Mindlin,
    /// The paper's printed G* = G/(2(1 - nu)) (1/G* = (1-nu_A)/G_A + (1-nu_B)/G_B), which
    /// gives K_s/K_n = 2: kept for comparison with the paper as printed.
    AsPrinted,
}

/// Everything one kind of contact (particle-particle, particle-wall, ...) needs, with the
/// radius-dependent factor sqrt(R*) left out: K_n = kn_coef sqrt(R*), K_s = ks_coef sqrt(R*).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// 4/3 E* (Pa), eq. (4).
    pub kn_coef: f64,
    /// 8 G* (Pa), eq. (5).
    pub ks_coef: f64,
    /// Damping A of eq. (1), in the paper's convention F_n = K_n x^{3/2} + A K_n x^{1/2} dx/dt
    /// (seconds). Brilliantov / MercuryDPM write (3/2) A' instead of A: A = 1.5 A'.
    pub damping: f64,
    /// Coulomb friction coefficient mu (eq. 3).
    pub friction: f64,
}

impl ContactLaw {
    /// The law between bodies of materials `a` and `b`. A wall is a sphere of infinite radius
    /// of its own material; the paper gives walls the particles' material.
    pub fn between(
        a: &Material,
        b: &Material,
        form: ShearForm,
        damping: f64,
        friction: f64,
    ) -> Result<Self, DemError> {
        check("damping", damping, damping >= 0.0, "must be >= 0 (seconds)")?;
        check("friction", friction, friction >= 0.0, "must be >= 0")?;
        let inv_e =
            (1.0 - a.poisson * a.poisson) / a.young + (1.0 - b.poisson * b.poisson) / b.young;
        let e_star = 1.0 / inv_e;
        let shear = |m: &Material| match form {
            ShearForm::Mindlin => (2.0 - m.poisson) / m.shear_modulus(),
            ShearForm::AsPrinted => (1.0 - m.poisson) / m.shear_modulus(),
        };
        let g_star = 1.0 / (shear(a) + shear(b));
        Ok(Self {
            kn_coef: 4.0 / 3.0 * e_star,
            ks_coef: 8.0 * g_star,
            damping,
            friction,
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

    pub fn with_damping(mut self, damping: f64) -> Result<Self, DemError> {
        check("damping", damping, damping >= 0.0, "must be >= 0 (seconds)")?;
        self.damping = damping;
        Ok(self)
    }
}

/// Effective radius R* = R_A R_B / (R_A + R_B); a wall (infinite radius) gives R_A.
pub fn effective_radius(ra: f64, rb: f64) -> f64 {
    if rb.is_infinite() {
        ra
    } else {
        ra * rb / (ra + rb)
    }
}

/// Effective mass m* = m_A m_B / (m_A + m_B); a wall (infinite mass) gives m_A.
pub fn effective_mass(ma: f64, mb: f64) -> f64 {
    if mb.is_infinite() {
        ma
    } else {
        ma * mb / (ma + mb)
    }
}
