//! The paper's container: a bottom plate at z = 0 and a vertical cylinder about the z axis;
//! or a container of meshes (`setup::meshes`) with the same indices among the world's walls
//! and meshes (the plate's force is the plate force).

use crate::setup::meshes::MeshContainer;
use dem::{DVec3, DemError, WallShape, World};

/// Index of the bottom plate among the world's walls.
pub const PLATE: usize = 0;
/// Index of the cylinder among the world's walls.
pub const CYLINDER: usize = 1;

/// Add the plate (wall 0, friction `plate_friction`) and the cylinder (wall 1,
/// `wall_friction`).
pub fn add_container(
    world: &mut World,
    radius: f64,
    plate_friction: f64,
    wall_friction: f64,
) -> Result<(), DemError> {
    let p = world.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        plate_friction,
    )?;
    let c = world.add_wall(
        WallShape::CylinderInside {
            x: 0.0,
            y: 0.0,
            radius,
        },
        wall_friction,
    )?;
    debug_assert_eq!((p, c), (PLATE, CYLINDER));
    Ok(())
}

/// Add a container of meshes: its plate (surface `PLATE`; the analytic plate where the mesh
/// has no flat bottom) and its wall (surface `CYLINDER`).
pub fn add_mesh_container(
    world: &mut World,
    c: &MeshContainer,
    plate_friction: f64,
    wall_friction: f64,
) -> Result<(), DemError> {
    if c.plate.is_none() {
        world.add_wall(
            WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            plate_friction,
        )?;
    }
    for m in c.walls(plate_friction, wall_friction) {
        world.add_mesh(m)?;
    }
    Ok(())
}
