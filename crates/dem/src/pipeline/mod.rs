//! The passes of a step over one block of grains: the force pass (`forces`: gravity, walls,
//! the body, then the grain pairs with one of two kernels, `pairs` and `avx512`) and the
//! gather with the kicks and drift (`gather`). `World::run_watching` (`world/step.rs`) runs
//! them over every block in turn.

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
pub(crate) mod block;
pub(crate) mod forces;
pub(crate) mod gather;
pub(crate) mod pairs;
pub(crate) mod pairs_f32;
pub(crate) mod skeleton;
