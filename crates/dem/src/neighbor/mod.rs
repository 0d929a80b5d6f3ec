//! Neighbour search: a cell grid (`grid`) and the half Verlet list with its contact springs
//! (`list`).

mod grid;
mod list;

pub(crate) use grid::Grid;
pub(crate) use list::{Acc, Carry, ListView, PairList, PairOut, SavedHistory};
pub use list::{ListError, PassCounts};
