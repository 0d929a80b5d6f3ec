//! Studies: many cases of one scenario, their analysis and the report.

pub mod analysis;
pub mod auto;
pub mod builtin;
pub mod coverage;
pub mod folder;
pub mod impact_laws;
pub mod queue;
pub mod report;
pub mod result;
pub mod reuse;
pub mod runner;
pub mod sensitivity;
pub mod spec;
pub mod stiffness;
pub use crate::stats;
pub mod summary;
pub mod uncertainty;
