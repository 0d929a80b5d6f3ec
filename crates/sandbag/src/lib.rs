//! `sandbag`: the granular-impact experiment of Ji, Fan & Liang (2016) on the `dem` engine.
//!
//! Data flow one way: `setup` (scenario, bed, cache) -> `run` (the drop, its checkpoints, the
//! run pipeline) -> `output` (the run folder, VTK, plots) -> `study` (cases, analysis,
//! report).

pub mod bench;
pub mod output;
pub mod run;
pub mod setup;
pub mod study;

/// Reference speed (m/s) at which the damping A is calibrated on a mean-size (4.5 mm) grain
/// pair to the paper's e = 0.8, making A a material constant. The paper does not name it;
/// 0.1-1 m/s is the plausible range of grain speeds in the bed, and within it the bare-plate
/// peak moves by < 1 % (PAPER.md). 0.5 m/s sits in the middle (log scale) of that range.
pub const REFERENCE_SPEED: f64 = 0.5;
