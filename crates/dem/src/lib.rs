//! `dem`: a soft-sphere discrete element engine with the contact law of Ji, Fan & Liang (2016):
//! Hertz normal elasticity with Brilliantov nonlinear damping, a Mindlin tangential spring with
//! a Coulomb cap, rigid walls as spheres of infinite radius, and one large body.
//!
//! No file I/O, no printing: the experiment lives in the `sandbag` crate.

#[cfg(target_arch = "x86_64")]
mod avx512;
mod block;
pub mod body;
pub mod contact;
pub mod counters;
mod crew;
pub mod error;
pub mod material;
mod neighbor;
mod pairs;
pub mod particles;
pub mod restitution;
mod simd;
mod team;
pub mod timestep;
pub mod walls;
pub mod world;

pub use body::Body;
pub use contact::{ContactForce, hertz_mindlin};
pub use counters::StageTimes;
pub use error::DemError;
pub use glam::DVec3;
pub use material::{ContactLaw, Material, ShearForm, effective_mass, effective_radius};
pub use particles::Particles;
pub use walls::{Wall, WallShape};
pub use world::{Contact, Divergence, Histories, Partner, StepEnd, World, WorldConfig};
