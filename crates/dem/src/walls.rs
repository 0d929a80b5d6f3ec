//! Rigid walls: planes and the inside of a vertical cylinder. Each is "a sphere of infinite
//! radius" of the particles' material in the contact law, with its own friction.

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
            WallShape::Plane { point, normal } => {
                let delta = r - (c - point).dot(normal);
                (delta > 0.0).then_some((delta, -normal))
            }
            WallShape::CylinderInside { x, y, radius } => {
                let dx = c.x - x;
                let dy = c.y - y;
                let s2 = dx * dx + dy * dy;
                let reach = radius - r;
                if reach > 0.0 && s2 <= reach * reach {
                    return None;
                }
                let s = s2.sqrt();
                if s == 0.0 {
                    return None;
                }
                Some((s - reach, DVec3::new(dx / s, dy / s, 0.0)))
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    pub shape: WallShape,
    /// Friction between this wall and the grains.
    pub friction: f64,
}

/// The most walls a world holds (per-chunk wall sums live on the stack).
pub const MAX_WALLS: usize = 8;
