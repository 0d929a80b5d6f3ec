//! Rigid walls: planes and the inside of a vertical cylinder. Each is "a sphere of infinite
//! radius" in the contact law, of its own material, with its own friction.

use crate::contact::geometry;
use crate::material::Material;
use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum WallShape {
    /// A plane through `point`; `normal` (unit) points into the region the particles occupy.
    Plane { point: DVec3, normal: DVec3 },
    /// The inner surface of a cylinder of `radius` with its axis parallel to z through
    /// (`x`, `y`); particles are inside.
    CylinderInside { x: f64, y: f64, radius: f64 },
}

impl WallShape {
    /// Overlap and unit normal from the sphere (centre `c`, radius `r`) towards the wall, if
    /// they touch.
    #[inline(always)]
    pub fn touch(&self, c: DVec3, r: f64) -> Option<(f64, DVec3)> {
        match *self {
            WallShape::Plane { point, normal } => geometry::plane(c, r, point, normal),
            WallShape::CylinderInside { x, y, radius } => {
                geometry::cylinder_inside(c, r, x, y, radius)
            }
        }
    }

    /// Whether a sphere's centre has gone through the wall (more than its radius behind it).
    pub fn passed(&self, c: DVec3, r: f64) -> bool {
        match *self {
            WallShape::Plane { point, normal } => (c - point).dot(normal) < -r,
            WallShape::CylinderInside { x, y, radius } => (c.x - x).hypot(c.y - y) > radius + r,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    pub shape: WallShape,
    /// Friction between this wall and the grains.
    pub friction: f64,
    /// The wall's material (None: the grains', as the paper has it).
    #[serde(default)]
    pub material: Option<Material>,
    /// The damping of its contacts with the grains (None: the grains' own).
    #[serde(default)]
    pub damping: Option<crate::contact::Damping>,
}

/// The most walls a world holds (per-block wall sums live on the stack).
pub const MAX_WALLS: usize = 8;
