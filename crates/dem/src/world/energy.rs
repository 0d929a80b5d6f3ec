//! The energy budget: the work the contacts' dissipative parts took out of the motion since
//! the world began (`Ledger`, summed in the force pass where `set_energy_budget` asks, kept
//! in the state so that a checkpoint carries it on), and the energy each part of the world
//! holds now (`Budget`).
//!
//! What closes: the kinetic, gravitational and stored energies plus the ledger's work stay
//! the energy the world started with, up to the integrator's error (velocity Verlet with
//! forces at the half-step velocities: first order in dt, measured 1 % of the work done at the
//! paper's dt and halving with it, `tests/energy_budget.rs`). The Mindlin spring's own
//! non-conservation (its stiffness k_t follows the overlap, so 1/2 k_t |x_s|^2 changes with no
//! work done when x_n does) is a ledger line of its own, `stiffening`. `Budget::total` is
//! that sum.

use super::World;
use crate::contact::Stored;
use crate::contact::law::Losses;
use crate::pipeline::forces::KindLosses;
use serde::{Deserialize, Serialize};

/// The work one kind of contact took out of the motion (J, since the ledger began), by
/// mechanism (`contact::Losses`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Dissipated {
    /// The normal dashpot's (and a sticking contact's tangential dashpot's).
    pub damping: f64,
    /// Sliding friction's: the spring energy the Coulomb cap removed.
    pub friction: f64,
    /// The rolling torques' work on the relative rotation; of it, what rolling springs hold
    /// now (`Stored::rolling`) is stored, the rest dissipated.
    pub rolling: f64,
    /// Not dissipated: what the tangential springs' energy gained as their stiffness followed
    /// the overlap, no work done (`contact::Losses::stiffening`; may be negative).
    pub stiffening: f64,
}

impl Dissipated {
    /// The work taken out of the motion, less what the springs' stiffening put in.
    pub fn total(&self) -> f64 {
        self.damping + self.friction + self.rolling - self.stiffening
    }

    fn add(&mut self, l: &Losses<f64>) {
        self.damping += l.damping;
        self.friction += l.friction;
        self.rolling += l.rolling;
        self.stiffening += l.stiffening;
    }
}

/// The work taken out by each kind of contact since the ledger began.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Ledger {
    /// Grain-grain contacts.
    pub pairs: Dissipated,
    /// Grains' and the body's contacts with the walls (the plate and the cylinder).
    pub walls: Dissipated,
    /// Grains' contacts with the body.
    pub body: Dissipated,
    /// Not dissipated: the work the meshes moving at a prescribed velocity did on the grains
    /// and the body (J; energy put in from outside, `MeshWall::velocity`).
    pub moving_walls: f64,
}

impl Ledger {
    /// Every kind's, by mechanism.
    pub fn all(&self) -> Dissipated {
        let (p, w, b) = (&self.pairs, &self.walls, &self.body);
        Dissipated {
            damping: p.damping + w.damping + b.damping,
            friction: p.friction + w.friction + b.friction,
            rolling: p.rolling + w.rolling + b.rolling,
            stiffening: p.stiffening + w.stiffening + b.stiffening,
        }
    }

    /// One evaluation's losses, in block order (the sums' order fixed by the blocks alone).
    pub(crate) fn add(&mut self, blocks: impl Iterator<Item = KindLosses>) {
        for k in blocks {
            self.pairs.add(&k.pairs);
            self.walls.add(&k.walls);
            self.body.add(&k.body);
        }
    }

    pub(crate) fn add_wall(&mut self, l: &Losses<f64>) {
        self.walls.add(l);
    }

    pub(crate) fn add_moving_walls(&mut self, work: f64) {
        self.moving_walls += work;
    }
}

/// Where a world's energy is now (J).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// The grains' translation.
    pub grains_translation: f64,
    /// The grains' rotation.
    pub grains_rotation: f64,
    /// The body's (translation and rotation).
    pub body_kinetic: f64,
    /// -m g . x of the grains and the body.
    pub potential: f64,
    /// What the contacts store, by where.
    pub stored_normal: f64,
    pub stored_tangential: f64,
    pub stored_rolling: f64,
    pub stored_cohesion: f64,
    /// The work dissipative parts took out since the ledger began.
    pub ledger: Ledger,
}

impl Budget {
    /// The kinetic energy of grains and body.
    pub fn kinetic(&self) -> f64 {
        self.grains_translation + self.grains_rotation + self.body_kinetic
    }

    /// What the contacts store (rolling springs included).
    pub fn stored(&self) -> f64 {
        self.stored_normal + self.stored_tangential + self.stored_rolling + self.stored_cohesion
    }

    /// What is still mechanical energy (kinetic, potential, stored).
    pub fn mechanical(&self) -> f64 {
        self.kinetic() + self.potential + self.stored()
    }

    /// What rolling resistance dissipated: its torques' work less what its springs hold.
    pub fn rolling_dissipated(&self) -> f64 {
        self.ledger.all().rolling - self.stored_rolling
    }

    /// The mechanical energy plus the ledger's work, the rolling springs counted once (inside
    /// the rolling work), less what moving meshes put in: constant where the budget closes.
    pub fn total(&self) -> f64 {
        self.mechanical() - self.stored_rolling + self.ledger.all().total()
            - self.ledger.moving_walls
    }
}

impl World {
    /// Sum each contact's losses (`contact::Losses`) into the ledger from the next evaluation
    /// on: costs a few per cent of the force pass (the law's losses and their sums); changes
    /// no bit of the dynamics. Not part of a checkpoint (the ledger is).
    pub fn set_energy_budget(&mut self, on: bool) {
        self.options.energy_budget = on;
    }

    /// Whether the ledger is being summed.
    pub fn energy_budget_on(&self) -> bool {
        self.options.energy_budget
    }

    /// The work taken out of the motion since the world began (zero while the budget is off).
    pub fn ledger(&self) -> Ledger {
        self.state.ledger
    }

    /// Where the energy is now. O(grains + contacts).
    pub fn budget(&self) -> Budget {
        let p = &self.state.particles;
        let (mut tr, mut rot) = (0.0, 0.0);
        for k in 0..p.len() {
            // A fixed grain does not move (as `Particles::kinetic_energy`).
            if p.inv_inertia[k] == 0.0 {
                continue;
            }
            tr += 0.5 * p.mass[k] * p.vel[k].length_squared();
            rot += 0.5 * p.omega[k].length_squared() / p.inv_inertia[k];
        }
        let mut s = Stored::default();
        self.visit(|c| {
            let e = c
                .law
                .stored(c.touch.sqrt_r_star, c.delta(), c.tangential, c.rolling);
            s.normal += e.normal;
            s.tangential += e.tangential;
            s.rolling += e.rolling;
            s.cohesion += e.cohesion;
        });
        Budget {
            grains_translation: tr,
            grains_rotation: rot,
            body_kinetic: self.state.body.as_ref().map_or(0.0, |b| b.kinetic_energy()),
            potential: self.potential_energy(),
            stored_normal: s.normal,
            stored_tangential: s.tangential,
            stored_rolling: s.rolling,
            stored_cohesion: s.cohesion,
            ledger: self.state.ledger,
        }
    }
}
