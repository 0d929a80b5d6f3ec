//! The scenario's `container.mesh` read, placed and split (`setup::meshes`), and its content
//! hash for the run's physics key.

use crate::setup::meshes::{MAX_STL_BYTES, MeshContainer, parse_stl, rotation, split_bottom};
use crate::setup::scenario::Scenario;
use dem::DVec3;
use std::path::Path;

/// The scenario's container mesh, read and placed (None: the analytic container).
pub fn container(s: &Scenario) -> Result<Option<MeshContainer>, String> {
    let c = &s.container;
    let Some(path) = c.mesh.as_deref().filter(|p| !p.is_empty()) else {
        return Ok(None);
    };
    let bad = |e: &dyn std::fmt::Display| format!("container.mesh = {path:?}: {e}");
    let bytes = crate::files::read_input(Path::new(path), MAX_STL_BYTES).map_err(|e| bad(&e))?;
    let fnv1a = format!("{:016x}", crate::files::fnv1a(&bytes));
    let mesh =
        parse_stl(&bytes, crate::setup::scenario::available_memory_bytes()).map_err(|e| bad(&e))?;
    let placed = mesh
        .transformed(
            c.mesh_scale.unwrap_or(1.0),
            rotation(c.mesh_rotation.unwrap_or([0.0; 3])),
            DVec3::from_array(c.mesh_offset.unwrap_or([0.0; 3])),
        )
        .map_err(|e| bad(&e))?;
    let (lo, hi) = placed.bounds();
    if lo.z > 1e-9 * (hi - lo).length() + 1e-12 || hi.z <= 0.0 {
        return Err(bad(&format!(
            "placed, it spans z = {:.4e} to {:.4e} m: the container's bottom must lie at z = 0 (the bed rests on it), set container.mesh_offset",
            lo.z, hi.z
        )));
    }
    let (plate, wall) = split_bottom(&placed);
    Ok(Some(MeshContainer {
        plate,
        wall,
        smooth_angle: c.mesh_smooth_angle.unwrap_or(0.0).to_radians(),
        fnv1a,
    }))
}

/// The content hash of the scenario's container mesh (None: none), for the run's physics key.
pub fn container_hash(s: &Scenario) -> Option<String> {
    let path = s.container.mesh.as_deref().filter(|p| !p.is_empty())?;
    Some(crate::setup::lammps::content_hash(Path::new(path)).unwrap_or_else(|e| e.to_string()))
}
