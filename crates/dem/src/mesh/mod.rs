//! Triangle meshes as walls: the mesh (`trimesh`), the closest point of a triangle
//! (`closest`), the triangles binned for the search near a grain (`bins`), a sphere's
//! contacts with a mesh counted once and the springs that follow them (`contacts`), and
//! `MeshWall`, a mesh as a wall of the world.

pub mod bins;
pub mod closest;
pub mod contacts;
pub mod mass;
pub mod trimesh;

pub use contacts::{Feature, MeshTouch, SLOTS, Touches};
pub use trimesh::TriMesh;

use crate::material::Material;
use glam::DVec3;

/// A mesh as a wall: its triangles, its friction with the grains, its material and damping
/// (None: the grains'), and the angle within which two of its contacts' normals are one
/// contact (`contacts`; ~0 for a mesh of flat faces, the facets' angle for a curved surface
/// made of facets).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshWall {
    pub name: String,
    pub mesh: TriMesh,
    pub friction: f64,
    #[serde(default)]
    pub material: Option<Material>,
    #[serde(default)]
    pub damping: Option<crate::contact::Damping>,
    /// Radians.
    pub smooth_angle: f64,
    /// Its prescribed velocity (m/s): it moves by `velocity * dt` each step, carrying the
    /// grains it touches (a plate or a cone pushed into a bed). Zero: fixed.
    #[serde(default)]
    pub velocity: DVec3,
    /// The surface of the world's body (`Body::shape`): it moves with the body, and the grains
    /// it touches are the body's contacts. Set by `World::set_body`, never by a caller.
    #[serde(default)]
    pub of_body: bool,
}

impl MeshWall {
    /// A fixed mesh of the grains' material and damping, with no smooth angle.
    pub fn new(name: impl Into<String>, mesh: TriMesh, friction: f64) -> Self {
        Self {
            name: name.into(),
            mesh,
            friction,
            material: None,
            damping: None,
            smooth_angle: 0.0,
            velocity: DVec3::ZERO,
            of_body: false,
        }
    }
}

/// Two contacts whose normals are this close are one even at a smooth angle of zero: the
/// same plane met on both sides of a shared edge, its normals differing in their last bits.
pub const SAME_PLANE: f64 = 1e-6;

/// A contact keeps its spring from one step to the next if its normal turned less than this
/// (or than the smooth angle, if larger) in the step.
pub const MATCH_ANGLE: f64 = 0.5;

impl MeshWall {
    /// The cosine two contacts' normals must exceed to be one.
    pub fn smooth_cos(&self) -> f64 {
        self.smooth_angle.max(SAME_PLANE).cos()
    }

    /// The cosine a contact's normal must exceed to keep a slot's spring.
    pub fn match_cos(&self) -> f64 {
        self.smooth_angle.max(MATCH_ANGLE).cos()
    }
}
