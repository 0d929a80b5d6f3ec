//! `sandbag`: the granular-impact experiment of Ji, Fan & Liang (2016) on the `dem` engine.
//!
//! Data flows one way: `setup` (scenario, bed, cache) -> `run` (the drop, its snapshots and
//! checkpoints) -> `output` (the run folder, VTK, plots) -> `pipeline` (one run from a
//! scenario to its folder) -> `study` (cases, analysis, report, the study runner) -> `app`
//! (the requests the command line and Python make, one flow for both). `paper`
//! holds the paper's reported numbers, `files` safe writes and the framed binary format,
//! `fit` the least-squares line, `error` the errors by kind.

pub mod app;
pub mod bench;
pub mod error;
pub mod files;
pub mod fit;
pub mod output;
pub mod paper;
pub mod pipeline;
pub mod run;
pub mod setup;
pub mod stats;
pub mod study;

/// Reference speed (m/s) at which the damping A is calibrated on a mean-size (4.5 mm) grain
/// pair to the paper's e = 0.8, making A a material constant. The paper does not name it;
/// 0.1-1 m/s is the plausible range of grain speeds in the bed, and within it the bare-plate
/// peak moves by < 1 % (docs/physics.md). 0.5 m/s sits in the middle (log scale) of that range.
pub const REFERENCE_SPEED: f64 = 0.5;

pub use error::{Error, Result};
