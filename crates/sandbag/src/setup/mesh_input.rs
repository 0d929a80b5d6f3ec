//! The scenario's `container.mesh` read, placed and split (`setup::meshes`), its
//! `projectile.mesh` read and shaped, and their content hashes for the run's physics key.

use crate::setup::meshes::MeshContainer;
use crate::setup::scenario::Scenario;

/// The scenario's container mesh, read and placed (None: the analytic container).
pub fn container(s: &Scenario) -> Result<Option<MeshContainer>, String> {
    match s.mesh_placement() {
        None => Ok(None),
        Some(p) => p.load().map(|c| Some((*c).clone())),
    }
}

/// The content hash of the scenario's container mesh (None: none), for the run's physics key.
pub fn container_hash(s: &Scenario) -> Option<String> {
    s.mesh_placement().map(|p| p.fnv1a)
}

/// The content hash of the scenario's projectile mesh (None: the sphere), for the physics key.
pub fn projectile_hash(s: &Scenario) -> Option<String> {
    s.projectile_mesh().map(|p| p.fnv1a)
}
