//! The mass properties of the solid a closed mesh bounds, at a uniform density: its mass,
//! centre of mass and inertia tensor about that centre (what a free body of the mesh's shape
//! needs). Eberly, "Polyhedral Mass Properties (Revisited)" (2002): the volume integrals of
//! 1, x, y, z, x^2, y^2, z^2, xy, yz, zx by the divergence theorem, triangle by triangle, in
//! closed form. The mesh must be closed with its normals out (`TriMesh::why_not_closed`,
//! `signed_volume` > 0): refused otherwise, by name.

use super::trimesh::TriMesh;
use crate::error::DemError;
use glam::{DMat3, DVec3};

/// A solid's mass (kg), centre of mass (m) and inertia tensor about it (kg m^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    pub mass: f64,
    pub centre: DVec3,
    pub inertia: DMat3,
}

/// The mass properties of the solid `mesh` bounds at `density` (kg/m^3).
pub fn mass_properties(mesh: &TriMesh, density: f64) -> Result<MassProperties, DemError> {
    if !(density.is_finite() && density > 0.0) {
        return Err(DemError::Mesh(format!(
            "density {density} must be a finite number > 0"
        )));
    }
    if let Some(why) = mesh.why_not_closed() {
        return Err(DemError::Mesh(format!(
            "bounds no volume, so it has no mass or inertia: {why}"
        )));
    }
    // About the box's centre, for accuracy far from the origin.
    let (lo, hi) = mesh.bounds();
    let o = 0.5 * (lo + hi);
    let mut intg = [0.0f64; 10];
    let sub = |w0: f64, w1: f64, w2: f64| {
        let t0 = w0 + w1;
        let f1 = t0 + w2;
        let t1 = w0 * w0;
        let t2 = t1 + w1 * t0;
        let f2 = t2 + w2 * f1;
        let f3 = w0 * t1 + w1 * t2 + w2 * f2;
        let g0 = f2 + w0 * (f1 + w0);
        let g1 = f2 + w1 * (f1 + w1);
        let g2 = f2 + w2 * (f1 + w2);
        (f1, f2, f3, g0, g1, g2)
    };
    for t in 0..mesh.len() {
        let [p0, p1, p2] = mesh.corners(t).map(|p| p - o);
        let d = (p1 - p0).cross(p2 - p0);
        let (f1x, f2x, f3x, g0x, g1x, g2x) = sub(p0.x, p1.x, p2.x);
        let (_, f2y, f3y, g0y, g1y, g2y) = sub(p0.y, p1.y, p2.y);
        let (_, f2z, f3z, g0z, g1z, g2z) = sub(p0.z, p1.z, p2.z);
        intg[0] += d.x * f1x;
        intg[1] += d.x * f2x;
        intg[2] += d.y * f2y;
        intg[3] += d.z * f2z;
        intg[4] += d.x * f3x;
        intg[5] += d.y * f3y;
        intg[6] += d.z * f3z;
        intg[7] += d.x * (p0.y * g0x + p1.y * g1x + p2.y * g2x);
        intg[8] += d.y * (p0.z * g0y + p1.z * g1y + p2.z * g2y);
        intg[9] += d.z * (p0.x * g0z + p1.x * g1z + p2.x * g2z);
    }
    let scale = [
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 120.0,
        1.0 / 120.0,
        1.0 / 120.0,
    ];
    for (v, s) in intg.iter_mut().zip(scale) {
        *v *= s;
    }
    let volume = intg[0];
    if !(volume > 0.0) {
        return Err(DemError::Mesh(format!(
            "bounds a volume of {volume:e} m^3: its normals point inwards (turn every triangle)"
        )));
    }
    let mass = density * volume;
    let c = DVec3::new(intg[1], intg[2], intg[3]) / volume;
    // Second moments about the centre of mass (shifted from the box's centre).
    let xx = density * (intg[5] + intg[6]) - mass * (c.y * c.y + c.z * c.z);
    let yy = density * (intg[4] + intg[6]) - mass * (c.z * c.z + c.x * c.x);
    let zz = density * (intg[4] + intg[5]) - mass * (c.x * c.x + c.y * c.y);
    let xy = -(density * intg[7] - mass * c.x * c.y);
    let yz = -(density * intg[8] - mass * c.y * c.z);
    let zx = -(density * intg[9] - mass * c.z * c.x);
    Ok(MassProperties {
        mass,
        centre: c + o,
        inertia: DMat3::from_cols(
            DVec3::new(xx, xy, zx),
            DVec3::new(xy, yy, yz),
            DVec3::new(zx, yz, zz),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::trimesh::tests::cube;
    use glam::DQuat;

    fn close(a: DMat3, b: DMat3, tol: f64) -> bool {
        (0..3).all(|i| (a.col(i) - b.col(i)).abs().max_element() <= tol)
    }

    #[test]
    fn a_box_has_the_closed_forms_mass_centre_and_inertia_wherever_it_is_turned() {
        // The unit cube stretched to a x b x c, turned and moved.
        let (a, b, c, rho) = (0.02, 0.03, 0.05, 7800.0);
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let shift = DVec3::new(1.0, -2.0, 0.5);
        let v: Vec<DVec3> = cube()
            .vertices()
            .iter()
            .map(|p| q * (*p * DVec3::new(a, b, c)) + shift)
            .collect();
        let m = TriMesh::new(v, cube().triangles().to_vec()).unwrap();
        let p = mass_properties(&m, rho).unwrap();
        let mass = rho * a * b * c;
        assert!((p.mass - mass).abs() < 1e-12 * mass);
        let centre = q * DVec3::new(0.5 * a, 0.5 * b, 0.5 * c) + shift;
        assert!((p.centre - centre).length() < 1e-12, "{}", p.centre);
        let body = DMat3::from_diagonal(DVec3::new(
            mass * (b * b + c * c) / 12.0,
            mass * (a * a + c * c) / 12.0,
            mass * (a * a + b * b) / 12.0,
        ));
        let r = DMat3::from_quat(q);
        let world = r * body * r.transpose();
        assert!(
            close(p.inertia, world, 1e-10 * body.col(0).x),
            "{:?} vs {world:?}",
            p.inertia
        );
    }

    #[test]
    fn a_cone_of_many_facets_approaches_the_round_cones_closed_forms() {
        // Apex at the origin, base of radius R at z = h, 256 facets (normals out).
        let (r, h, n) = (0.02, 0.03, 256u32);
        let mut v = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, h)];
        v.extend((0..n).map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            DVec3::new(r * a.cos(), r * a.sin(), h)
        }));
        let t: Vec<[u32; 3]> = (0..n)
            .flat_map(|k| {
                let (a, b) = (2 + k, 2 + (k + 1) % n);
                [[0, b, a], [1, a, b]]
            })
            .collect();
        let cone = TriMesh::new(v, t).unwrap();
        let p = mass_properties(&cone, 1000.0).unwrap();
        let mass = 1000.0 * std::f64::consts::PI * r * r * h / 3.0;
        // The polygon's area falls short of the circle's by (2 pi / n)^2 / 6: 1e-4 here.
        assert!((p.mass / mass - 1.0).abs() < 2e-4, "{} vs {mass}", p.mass);
        assert!((p.centre - DVec3::new(0.0, 0.0, 0.75 * h)).length() < 1e-12);
        let axial = 0.3 * mass * r * r;
        let across = mass * (3.0 / 20.0 * r * r + 3.0 / 80.0 * h * h);
        assert!((p.inertia.col(2).z / axial - 1.0).abs() < 5e-4);
        assert!((p.inertia.col(0).x / across - 1.0).abs() < 5e-4);
        assert!((p.inertia.col(1).y / across - 1.0).abs() < 5e-4);
        assert!(p.inertia.col(0).y.abs() < 1e-12 * axial);
    }

    #[test]
    fn an_open_or_inside_out_mesh_or_a_bad_density_has_no_mass() {
        let c = cube();
        let open = TriMesh::new(c.vertices().to_vec(), c.triangles()[1..].to_vec()).unwrap();
        assert!(
            mass_properties(&open, 1.0)
                .unwrap_err()
                .to_string()
                .contains("bounds no volume")
        );
        let inv: Vec<[u32; 3]> = c.triangles().iter().map(|t| [t[0], t[2], t[1]]).collect();
        let inv = TriMesh::new(c.vertices().to_vec(), inv).unwrap();
        assert!(
            mass_properties(&inv, 1.0)
                .unwrap_err()
                .to_string()
                .contains("inwards")
        );
        assert!(mass_properties(&c, -1.0).is_err());
        assert!(mass_properties(&c, f64::NAN).is_err());
    }
}
