//! `dem`: a soft-sphere discrete element engine with the contact law of Ji, Fan & Liang (2016):
//! Hertz normal elasticity with Brilliantov nonlinear damping (or the Tsuji form of LIGGGHTS),
//! a Mindlin tangential spring with a Coulomb cap, optional rolling resistance, rigid walls as
//! spheres of infinite radius, and one large body.
//!
//! No file I/O, no printing: the experiment lives in the `sandbag` crate.
//!
//! Layout: `contact` (the law, written once over any number of lanes, and the contact
//! geometry), `state` (grains, walls, body), `neighbor` (cell grid, pair list), `pipeline`
//! (a step's passes over one block of grains, and the two pair kernels), `parallel` (how the
//! threads share the blocks), `world` (`World`: state, stages, diagnostics).

pub mod cancel;
pub mod contact;
pub mod counters;
pub mod error;
pub mod material;
pub mod mesh;
mod neighbor;
pub mod parallel;
mod pipeline;
pub mod restitution;
pub mod roofline;
pub mod state;
pub mod timestep;
pub mod world;

pub use contact::precision::Precision;
pub use contact::{
    Cohesion, ContactForce, ContactLaw, Damping, Normal, Rolling, SubModels, hertz_mindlin,
};
pub use counters::StageTimes;
pub use error::DemError;
pub use glam::{DQuat, DVec3};
pub use material::{Material, ShearForm, effective_mass, effective_radius};
pub use mesh::{MeshWall, TriMesh};
pub use neighbor::ListError;
pub use parallel::Parallel;
pub use state::body::Body;
pub use state::particles::Particles;
pub use state::walls::{Wall, WallShape};
pub use world::{
    ArrayTraffic, BodyMaterial, Budget, Contact, Dissipated, Divergence, Histories, Ledger,
    Partner, StageCost, StepCost, StepEnd, World, WorldConfig,
};
