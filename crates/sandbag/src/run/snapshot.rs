//! Contact snapshots (paper §5): every contact of the world at one moment, with the grains'
//! and the projectile's state, and when to take them (`output.snapshots`).

pub use crate::setup::scenario::When;
use dem::{Contact, DVec3, Partner, World};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Grains {
    pub id: Vec<u32>,
    pub pos: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    /// Total force of the last evaluation (N).
    pub force: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    pub pos: [f64; 3],
    pub vel: [f64; 3],
    pub radius: f64,
    pub force: [f64; 3],
}

/// A mesh of the world where it is (a moving one, a mesh projectile's surface), with the force
/// on each of its triangles: the sum of its contacts', each on the triangle it lies on (an
/// edge's or a vertex's on the lowest triangle that has it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshState {
    /// Its index among the world's walls and meshes; -1: the projectile's surface.
    pub wall: i64,
    pub name: String,
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: the force it receives (N) and the sum of its contacts' normal forces (N).
    pub force: Vec<[f64; 3]>,
    pub normal_force: Vec<f64>,
}

impl MeshState {
    /// Per triangle, the normal force over its area (Pa).
    pub fn pressure(&self) -> Vec<f64> {
        (self.triangles.iter().zip(&self.normal_force))
            .map(|(t, f)| {
                let [a, b, c] = t.map(|i| glam::DVec3::from_array(self.vertices[i as usize]));
                f / (0.5 * (b - a).cross(c - a).length())
            })
            .collect()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// "peak", "P_a", "P_b", or "t=<seconds>".
    pub label: String,
    /// Time since release (s).
    pub time_s: f64,
    /// Bottom-plate force at that moment (N).
    pub bottom_force_n: f64,
    pub grains: Grains,
    pub body: Option<BodyState>,
    pub contacts: Vec<Contact>,
    /// The world's meshes (the container's, `[[meshes]]`, a mesh projectile's) where they are.
    #[serde(default)]
    pub meshes: Vec<MeshState>,
}

/// The state of `w` now, with every contact.
pub fn take(w: &World, label: String, time_s: f64, bottom_force_n: f64) -> Snapshot {
    let p = w.particles();
    let contacts = w.contacts();
    let a = |v: &[DVec3]| v.iter().map(|x| x.to_array()).collect::<Vec<_>>();
    Snapshot {
        label,
        time_s,
        bottom_force_n,
        grains: Grains {
            id: p.id.clone(),
            pos: a(&p.pos),
            vel: a(&p.vel),
            radius: p.radius.clone(),
            force: a(&p.force),
        },
        body: w.body().map(|b| BodyState {
            pos: b.pos.to_array(),
            vel: b.vel.to_array(),
            radius: b.radius,
            force: b.force.to_array(),
        }),
        meshes: mesh_states(w, &contacts),
        contacts,
    }
}

/// Every mesh of `w` where it is, with its triangles' forces from `contacts`.
fn mesh_states(w: &World, contacts: &[Contact]) -> Vec<MeshState> {
    let walls = w.walls().len();
    let own = w.body_mesh();
    let mut out: Vec<MeshState> = (w.meshes().iter().enumerate())
        .map(|(m, mw)| MeshState {
            wall: if Some(m) == own {
                -1
            } else {
                (walls + m) as i64
            },
            name: mw.name.clone(),
            vertices: mw.mesh.vertices().iter().map(|v| v.to_array()).collect(),
            triangles: mw.mesh.triangles().to_vec(),
            force: vec![[0.0; 3]; mw.mesh.len()],
            normal_force: vec![0.0; mw.mesh.len()],
        })
        .collect();
    for c in contacts {
        let m = match (c.b, c.triangle) {
            (dem::Partner::Wall(w), Some(_)) if w as usize >= walls => w as usize - walls,
            (dem::Partner::Body, Some(_)) => match own {
                Some(m) => m,
                None => continue,
            },
            _ => continue,
        };
        let t = c.triangle.expect("matched") as usize;
        // The force on b: a's reversed (the normal runs from a to b).
        let f = c.normal_force * c.normal - c.tangential_force;
        let ms = &mut out[m];
        for (x, v) in ms.force[t].iter_mut().zip(f.to_array()) {
            *x += v;
        }
        ms.normal_force[t] += c.normal_force;
    }
    out
}

impl Snapshot {
    /// Centre of a grain by id (None: the projectile).
    pub fn centres(&self) -> impl Fn(Option<u32>) -> [f64; 3] + '_ {
        let mut index: Vec<(u32, usize)> = self
            .grains
            .id
            .iter()
            .enumerate()
            .map(|(k, &i)| (i, k))
            .collect();
        index.sort_unstable();
        move |id| match id {
            None => self.body.as_ref().map_or([0.0; 3], |b| b.pos),
            Some(i) => index
                .binary_search_by_key(&i, |e| e.0)
                .map_or([f64::NAN; 3], |k| self.grains.pos[index[k].1]),
        }
    }

    /// Normal forces of the grain-grain contacts.
    pub fn grain_forces(&self) -> Vec<f64> {
        self.contacts
            .iter()
            .filter(|c| c.a.is_some() && matches!(c.b, Partner::Grain(_)))
            .map(|c| c.normal_force)
            .collect()
    }

    /// The grain contacts with the plate (wall `plate`): (x, y, |F_n|).
    pub fn plate_forces(&self, plate: u32) -> Vec<(f64, f64, f64)> {
        self.contacts
            .iter()
            .filter(|c| c.a.is_some() && c.b == Partner::Wall(plate))
            .map(|c| (c.point.x, c.point.y, c.normal_force))
            .collect()
    }
}
