//! Contact snapshots (paper §5): every contact of the world at one moment, with the grains'
//! and the projectile's state, and when to take them (`output.snapshots`).

use dem::{Contact, DVec3, Partner, World};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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

/// What `output.snapshots` asks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum When {
    /// The largest bottom force of the run.
    Peak,
    /// The largest bottom force while the projectile is on the plate (within d_max).
    PA,
    /// The largest bottom force before the projectile first gets there.
    PB,
    /// The first sample at or after this time since release (s).
    At(f64),
}

impl When {
    pub fn parse(token: &str) -> Result<Self, String> {
        match token.trim() {
            "peak" => Ok(When::Peak),
            "P_a" | "Pa" | "p_a" => Ok(When::PA),
            "P_b" | "Pb" | "p_b" => Ok(When::PB),
            t => match t.parse::<f64>() {
                Ok(x) if x > 0.0 && x.is_finite() => Ok(When::At(x)),
                _ => Err(format!(
                    "{t:?}: expected peak, P_a, P_b or a time since release in seconds (> 0)"
                )),
            },
        }
    }

    pub fn label(&self) -> String {
        match self {
            When::Peak => "peak".into(),
            When::PA => "P_a".into(),
            When::PB => "P_b".into(),
            When::At(t) => format!("t={:.4}ms", t * 1e3),
        }
    }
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

    /// Every contact as CSV: kind, ids, contact point, normal, |F_n|, F_t, overlap.
    pub fn contacts_csv(&self) -> String {
        let mut s = String::from(
            "kind,id_a,id_b,x_m,y_m,z_m,nx,ny,nz,normal_force_N,ftx_N,fty_N,ftz_N,overlap_m\n",
        );
        for c in &self.contacts {
            let (kind, b) = match (c.a, c.b) {
                (Some(_), Partner::Grain(j)) => ("grain-grain", j.to_string()),
                (Some(_), Partner::Wall(w)) => ("grain-wall", w.to_string()),
                (Some(_), Partner::Body) => ("grain-projectile", "projectile".into()),
                (None, Partner::Wall(w)) => ("projectile-wall", w.to_string()),
                (None, _) => ("projectile", String::new()),
            };
            let _ = writeln!(
                s,
                "{kind},{},{b},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e}",
                c.a.map_or("projectile".into(), |x| x.to_string()),
                c.point.x,
                c.point.y,
                c.point.z,
                c.normal.x,
                c.normal.y,
                c.normal.z,
                c.normal_force,
                c.tangential_force.x,
                c.tangential_force.y,
                c.tangential_force.z,
                c.overlap
            );
        }
        s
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
