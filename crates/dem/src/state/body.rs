//! The large body (the projectile): a sphere far bigger than the grains, kept out of the
//! grain grid so that it does not set the cell size. It has its own near-grain list.

use glam::DVec3;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    pub pos: DVec3,
    pub vel: DVec3,
    pub omega: DVec3,
    pub radius: f64,
    pub mass: f64,
    /// Force and torque of the last evaluation.
    pub force: DVec3,
    pub torque: DVec3,
    /// Friction with the grains and with the walls.
    pub friction_grain: f64,
    pub friction_wall: f64,
}

impl Body {
    pub fn inertia(&self) -> f64 {
        0.4 * self.mass * self.radius * self.radius
    }

    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.vel.length_squared()
            + 0.5 * self.inertia() * self.omega.length_squared()
    }
}

/// The grains within reach of the body: indices into the particle arrays (valid until the next
/// grain rebuild), with the tangential history of each contact.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct BodyList {
    pub idx: Vec<u32>,
    pub hist: Vec<DVec3>,
    /// Rolling springs, as `hist` (empty unless the law keeps them).
    #[serde(default)]
    pub roll: Vec<DVec3>,
    /// Body position when the list was built.
    pub x_ref: DVec3,
    pub valid: bool,
    /// Springs of each wall contact of the body, laid out as a grain's (`World::stride`).
    pub wall_hist: Vec<DVec3>,
    #[serde(default)]
    pub wall_roll: Vec<DVec3>,
    /// Each slot's last normal, as a grain's (`World::wall_key`).
    #[serde(default)]
    pub wall_key: Vec<DVec3>,
}
