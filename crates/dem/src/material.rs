//! Materials and how two of them mix into the constants of a contact (paper eqs. 4-5).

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

/// The effective modulus of two materials: 1/E* = (1 - nu_A^2)/E_A + (1 - nu_B^2)/E_B (for one
/// material E / (2 (1 - nu^2)), the paper's E*).
pub fn e_star(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson * a.poisson) / a.young + (1.0 - b.poisson * b.poisson) / b.young)
}

/// The effective shear modulus of two materials by `form` (eq. 5).
pub fn g_star(a: &Material, b: &Material, form: ShearForm) -> f64 {
    let shear = |m: &Material| match form {
        ShearForm::Mindlin => (2.0 - m.poisson) / m.shear_modulus(),
        ShearForm::AsPrinted => (1.0 - m.poisson) / m.shear_modulus(),
    };
    1.0 / (shear(a) + shear(b))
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
