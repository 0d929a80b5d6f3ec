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

/// The scenario's `[[meshes]]`, read and placed as walls of the drop (in their order).
pub fn named(s: &Scenario) -> Result<Vec<dem::MeshWall>, String> {
    use crate::setup::meshes::{read_stl, rotation};
    s.meshes
        .iter()
        .map(|m| {
            let bad = |e: &dyn std::fmt::Display| {
                format!("[[meshes]] {:?}: file = {:?}: {e}", m.name, m.file)
            };
            let mesh = read_stl(
                std::path::Path::new(&m.file),
                crate::files::available_memory_bytes(),
            )
            .map_err(|e| bad(&e))?;
            let placed = mesh
                .transformed(
                    m.scale,
                    rotation(m.rotation),
                    dem::DVec3::from_array(m.offset),
                )
                .map_err(|e| bad(&e))?;
            Ok(dem::MeshWall {
                smooth_angle: m.smooth_angle.to_radians(),
                velocity: dem::DVec3::from_array(m.velocity),
                ..dem::MeshWall::new(m.name.clone(), placed, m.friction)
            })
        })
        .collect()
}

/// The content hashes of the scenario's `[[meshes]]` files, for the physics key.
pub fn named_hashes(s: &Scenario) -> Vec<String> {
    (s.meshes.iter())
        .map(|m| {
            crate::setup::lammps::content_hash(std::path::Path::new(&m.file))
                .unwrap_or_else(|e| e.to_string())
        })
        .collect()
}
