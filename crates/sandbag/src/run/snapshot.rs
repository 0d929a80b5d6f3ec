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
    /// A mesh projectile's surface where it is (None: the sphere).
    #[serde(default)]
    pub surface: Option<Surface>,
}

/// Triangles: their corners' indices into the vertices (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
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
}

/// The state of `w` now, with every contact.
pub fn take(w: &World, label: String, time_s: f64, bottom_force_n: f64) -> Snapshot {
    let p = w.particles();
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
            surface: w.body_mesh().map(|m| {
                let mesh = &w.meshes()[m].mesh;
                Surface {
                    vertices: a(mesh.vertices()),
                    triangles: mesh.triangles().to_vec(),
                }
            }),
        }),
        contacts: w.contacts(),
    }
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
