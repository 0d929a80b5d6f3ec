//! One drop: the simulation (`drop`), its contact snapshots, its checkpoints.

pub mod checkpoint;
pub mod drop;
pub mod end;
pub mod energy;
pub mod heap;
pub mod snapshot;
