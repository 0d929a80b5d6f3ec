//! The large body (the projectile): a sphere far bigger than the grains, kept out of the
//! grain grid so that it does not set the cell size, with its own near-grain list; or a rigid
//! body of any shape, a closed triangle mesh (`MeshShape`), whose triangles meet the grains as
//! a mesh wall does and whose motion is integrated in six degrees of freedom.

use crate::error::DemError;
use crate::mesh::TriMesh;
use crate::mesh::mass::mass_properties;
use glam::{DMat3, DQuat, DVec3};

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    /// The centre (of mass, for a mesh body).
    pub pos: DVec3,
    pub vel: DVec3,
    pub omega: DVec3,
    /// The sphere's radius; a mesh body's reach: its farthest vertex from the centre.
    pub radius: f64,
    pub mass: f64,
    /// Force and torque (about the centre) of the last evaluation.
    pub force: DVec3,
    pub torque: DVec3,
    /// Friction with the grains and with the walls.
    pub friction_grain: f64,
    pub friction_wall: f64,
    /// From the body's frame to the world's (a mesh body's principal axes; a sphere's is
    /// carried along by its spin, for the record only).
    #[serde(default = "identity")]
    pub orientation: DQuat,
    /// The body's shape when it is not a sphere.
    #[serde(default)]
    pub shape: Option<MeshShape>,
}

fn identity() -> DQuat {
    DQuat::IDENTITY
}

/// A rigid body's shape: a closed mesh in its principal frame about its centre of mass, its
/// principal moments, its angular momentum (the state the rotation is integrated in: with no
/// torque it is kept exactly) and the radius of the spheres its vertices meet walls with.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshShape {
    pub local: TriMesh,
    /// Principal moments of inertia (kg m^2), along the local axes.
    pub principal: DVec3,
    /// Angular momentum about the centre, in the world's frame (kg m^2/s).
    pub ang_mom: DVec3,
    /// The body meets walls (plane, cylinder, meshes) with a sphere of this radius at each
    /// vertex; its faces and edges meet only the grains.
    pub vertex_radius: f64,
    /// Its surface's smooth angle (radians; `MeshWall::smooth_angle`).
    #[serde(default)]
    pub smooth_angle: f64,
}

impl Body {
    /// A sphere at rest (no spin), of `radius` and `mass`, at `pos` moving at `vel`.
    pub fn sphere(pos: DVec3, vel: DVec3, radius: f64, mass: f64, friction: (f64, f64)) -> Self {
        Self {
            pos,
            vel,
            omega: DVec3::ZERO,
            radius,
            mass,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            friction_grain: friction.0,
            friction_wall: friction.1,
            orientation: DQuat::IDENTITY,
            shape: None,
        }
    }

    /// The rigid body of the solid `mesh` bounds (in the world's frame, where it starts), of
    /// `mass` spread uniformly (its inertia from the shape: `mesh::mass`), moving at `vel`
    /// without spin; its vertices meet walls as spheres of `vertex_radius`.
    pub fn of_mesh(
        mesh: &TriMesh,
        mass: f64,
        vel: DVec3,
        vertex_radius: f64,
        friction: (f64, f64),
    ) -> Result<Self, DemError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(DemError::Mesh(format!("body mass {mass} must be > 0 (kg)")));
        }
        if !(vertex_radius.is_finite() && vertex_radius > 0.0) {
            return Err(DemError::Mesh(format!(
                "vertex radius {vertex_radius} must be > 0 (m)"
            )));
        }
        let unit = mass_properties(mesh, 1.0)?;
        let inertia = unit.inertia * (mass / unit.mass);
        let (principal, axes) = principal_axes(inertia);
        let q = DQuat::from_mat3(&axes).normalize();
        let inv = q.inverse();
        let local = TriMesh::new(
            mesh.vertices()
                .iter()
                .map(|&v| inv * (v - unit.centre))
                .collect(),
            mesh.triangles().to_vec(),
        )?;
        let radius = local
            .vertices()
            .iter()
            .map(|v| v.length())
            .fold(0.0, f64::max);
        Ok(Self {
            orientation: q,
            shape: Some(MeshShape {
                local,
                principal,
                ang_mom: DVec3::ZERO,
                vertex_radius,
                smooth_angle: 0.0,
            }),
            ..Self::sphere(unit.centre, vel, radius, mass, friction)
        })
    }

    /// A sphere's moment of inertia.
    pub fn inertia(&self) -> f64 {
        0.4 * self.mass * self.radius * self.radius
    }

    pub fn kinetic_energy(&self) -> f64 {
        let spin = match &self.shape {
            None => 0.5 * self.inertia() * self.omega.length_squared(),
            Some(s) => 0.5 * self.omega.dot(s.ang_mom),
        };
        0.5 * self.mass * self.vel.length_squared() + spin
    }

    /// Angular momentum about the centre (kg m^2/s).
    pub fn angular_momentum(&self) -> DVec3 {
        match &self.shape {
            None => self.inertia() * self.omega,
            Some(s) => s.ang_mom,
        }
    }

    /// Set the spin (rad/s, world frame): a mesh body's angular momentum follows.
    pub fn set_omega(&mut self, omega: DVec3) {
        self.omega = omega;
        if let Some(s) = &mut self.shape {
            let q = self.orientation;
            s.ang_mom = q * (s.principal * (q.inverse() * omega));
        }
    }

    /// The lowest point of the body (m): the sphere's bottom, or a mesh body's lowest vertex.
    pub fn bottom(&self) -> f64 {
        match &self.shape {
            None => self.pos.z - self.radius,
            Some(s) => {
                (s.local.vertices().iter())
                    .map(|&v| (self.orientation * v).z)
                    .fold(f64::INFINITY, f64::min)
                    + self.pos.z
            }
        }
    }

    /// How many spheres the body meets walls with (`wall_spheres`), without placing them.
    pub(crate) fn wall_sphere_count(&self) -> usize {
        self.shape.as_ref().map_or(1, |s| s.local.vertices().len())
    }

    /// The spheres the body meets walls with (centre, radius): itself, or one per vertex.
    pub(crate) fn wall_spheres(&self) -> Vec<(DVec3, f64)> {
        match &self.shape {
            None => vec![(self.pos, self.radius)],
            Some(s) => (s.local.vertices().iter())
                .map(|&v| (self.pos + self.orientation * v, s.vertex_radius))
                .collect(),
        }
    }

    /// The velocity of the body's point `p` (m/s).
    pub fn velocity_at(&self, p: DVec3) -> DVec3 {
        self.vel + self.omega.cross(p - self.pos)
    }

    /// The mesh in the world's frame where the body is now.
    pub fn posed_mesh(&self) -> Option<TriMesh> {
        let s = self.shape.as_ref()?;
        let mut m = s.local.clone();
        m.pose_from(&s.local, self.orientation, self.pos);
        Some(m)
    }

    /// A mesh body's half kick of `h` (s) with its force and torque; `omega` follows.
    pub(crate) fn kick(&mut self, h: f64) {
        match &mut self.shape {
            None => {
                let (m, i) = (self.mass, self.inertia());
                self.vel += (h / m) * self.force;
                self.omega += (h / i) * self.torque;
            }
            Some(s) => {
                self.vel += (h / self.mass) * self.force;
                s.ang_mom += h * self.torque;
                self.omega = spin(self.orientation, s.principal, s.ang_mom);
            }
        }
    }

    /// The drift over `dt`: the centre moved; a mesh body turned as a free rigid body with
    /// its angular momentum (the splitting of Dullweber, Leimkuhler & McLachlan, J. Chem.
    /// Phys. 107, 5840 (1997), as LAMMPS's `fix rigid` NO_SQUISH: exact rotations about the
    /// principal axes in the order 1, 2, 3, 2, 1; symplectic, time-reversible, second order,
    /// the angular momentum kept exactly and the energy to O(dt^2) without drift).
    pub(crate) fn drift(&mut self, dt: f64) {
        self.pos += dt * self.vel;
        let Some(s) = &self.shape else {
            if self.omega != DVec3::ZERO {
                // A sphere's orientation, for the record (no force depends on it).
                self.orientation =
                    (DQuat::from_scaled_axis(dt * self.omega) * self.orientation).normalize();
            }
            return;
        };
        let mut q = self.orientation;
        for (axis, part) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            // The angular momentum in the body's frame, about this axis.
            let pi = q.inverse() * s.ang_mom;
            let angle = part * dt * pi[axis] / s.principal[axis];
            let mut e = DVec3::ZERO;
            e[axis] = 1.0;
            q = q * DQuat::from_axis_angle(e, angle);
        }
        self.orientation = q.normalize();
        self.omega = spin(self.orientation, s.principal, s.ang_mom);
    }
}

/// The angular velocity of a body turned by `q` with principal moments `principal` and
/// angular momentum `l` (world frame).
fn spin(q: DQuat, principal: DVec3, l: DVec3) -> DVec3 {
    q * ((q.inverse() * l) / principal)
}

/// A symmetric matrix's eigenvalues and its eigenvectors as the columns of a rotation
/// (determinant +1), by cyclic Jacobi rotations. Written here: a 3 x 3 matrix once per body
/// is not worth a linear-algebra crate.
pub fn principal_axes(m: DMat3) -> (DVec3, DMat3) {
    let mut a = [[0.0f64; 3]; 3];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m.col(j)[i];
        }
    }
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale = (0..3)
        .map(|i| a[i][i].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for _sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= 1e-15 * scale {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() <= 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let col = |j: usize| DVec3::new(v[0][j], v[1][j], v[2][j]);
    let (c0, c1) = (col(0), col(1));
    // The third axis from the first two: a right-handed frame.
    let axes = DMat3::from_cols(c0, c1, c0.cross(c1));
    (DVec3::new(a[0][0], a[1][1], a[2][2]), axes)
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
    /// Springs of each wall contact of the body, laid out as a grain's (`World::stride`), one
    /// such run per sphere it meets walls with (`Body::wall_spheres`).
    pub wall_hist: Vec<DVec3>,
    #[serde(default)]
    pub wall_roll: Vec<DVec3>,
    /// Each slot's last normal, as a grain's (`World::wall_key`).
    #[serde(default)]
    pub wall_key: Vec<DVec3>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_principal_axes_diagonalise_a_turned_diagonal_tensor() {
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -1.2, 0.7);
        let r = DMat3::from_quat(q);
        let d = DMat3::from_diagonal(DVec3::new(1.0, 2.5, 4.0));
        let (m, axes) = principal_axes(r * d * r.transpose());
        assert!((axes.determinant() - 1.0).abs() < 1e-12);
        let back = axes.transpose() * (r * d * r.transpose()) * axes;
        for i in 0..3 {
            assert!((back.col(i)[i] - m[i]).abs() < 1e-12);
            for j in 0..3 {
                if i != j {
                    assert!(back.col(i)[j].abs() < 1e-12, "{back:?}");
                }
            }
        }
        let mut sorted = m.to_array();
        sorted.sort_by(f64::total_cmp);
        assert!((sorted[0] - 1.0).abs() < 1e-12 && (sorted[2] - 4.0).abs() < 1e-12);
    }
}
