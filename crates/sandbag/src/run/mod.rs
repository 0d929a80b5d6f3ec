//! One drop: the simulation (`drop`), its contact snapshots, its checkpoints; the heaps of
//! the angle of repose (`heap`); the free surface's profile, a crater's rim (`surface`).

pub mod checkpoint;
pub mod drop;
pub mod end;
pub mod energy;
pub mod heap;
pub mod snapshot;
pub mod surface;
