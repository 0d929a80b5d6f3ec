//! The grains, as a structure of arrays: one Vec per quantity, indexed alike. The order is
//! changed at neighbour rebuilds (sorted by cell); `id` is the stable name of a particle.

use glam::DVec3;
use rayon::prelude::*;

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    pub pos: Vec<DVec3>,
    pub vel: Vec<DVec3>,
    /// Angular velocity (rad/s).
    pub omega: Vec<DVec3>,
    /// Force and torque of the last evaluation (N, N m): after `World::run`, its last step's (its
    /// other steps do not store them).
    pub force: Vec<DVec3>,
    pub torque: Vec<DVec3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1 / (2/5 m r^2).
    pub inv_inertia: Vec<f64>,
    /// Stable identity, unchanged by reordering.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    pub(crate) fn push(&mut self, pos: DVec3, vel: DVec3, radius: f64, mass: f64, id: u32) {
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / (0.4 * mass * radius * radius));
        self.id.push(id);
    }

    /// Make room for `additional` more grains in every array.
    pub(crate) fn reserve(&mut self, additional: usize) {
        for v in [
            &mut self.pos,
            &mut self.vel,
            &mut self.omega,
            &mut self.force,
            &mut self.torque,
        ] {
            v.reserve_exact(additional);
        }
        for v in [
            &mut self.radius,
            &mut self.mass,
            &mut self.inv_mass,
            &mut self.inv_inertia,
        ] {
            v.reserve_exact(additional);
        }
        self.id.reserve_exact(additional);
    }

    /// Heap bytes of the arrays (their lengths).
    pub(crate) fn memory_bytes(&self) -> usize {
        self.len() * (5 * 24 + 4 * 8 + 4)
    }

    /// Why the arrays are not one grain per index, if they are not.
    pub(crate) fn inconsistency(&self) -> Option<String> {
        let n = self.pos.len();
        let lens = [
            self.vel.len(),
            self.omega.len(),
            self.force.len(),
            self.torque.len(),
            self.radius.len(),
            self.mass.len(),
            self.inv_mass.len(),
            self.inv_inertia.len(),
            self.id.len(),
        ];
        lens.iter()
            .any(|&l| l != n)
            .then(|| format!("grain arrays of lengths {n} and {lens:?}"))
    }

    /// Reorder every array so that new index k holds old index `perm[k]`.
    pub(crate) fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[u32]) {
            let new: Vec<T> = perm.par_iter().map(|&p| v[p as usize]).collect();
            *v = new;
        }
        apply(&mut self.pos, perm);
        apply(&mut self.vel, perm);
        apply(&mut self.omega, perm);
        apply(&mut self.force, perm);
        apply(&mut self.torque, perm);
        apply(&mut self.radius, perm);
        apply(&mut self.mass, perm);
        apply(&mut self.inv_mass, perm);
        apply(&mut self.inv_inertia, perm);
        apply(&mut self.id, perm);
    }

    /// Keep the particles for which `keep[k]` is true, in order.
    pub(crate) fn retain_mask(&mut self, keep: &[bool]) {
        let perm: Vec<u32> = (0..self.len() as u32)
            .filter(|&k| keep[k as usize])
            .collect();
        self.permute(&perm);
    }

    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|k| {
                // A fixed grain (inv_mass = inv_inertia = 0) does not move: 0, not 0 / 0.
                if self.inv_inertia[k] == 0.0 {
                    return 0.0;
                }
                0.5 * self.mass[k] * self.vel[k].length_squared()
                    + 0.5 * self.omega[k].length_squared() / self.inv_inertia[k]
            })
            .sum()
    }

    /// Index of the particle with stable id `id`, if any (linear scan: not for hot paths).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }
}
