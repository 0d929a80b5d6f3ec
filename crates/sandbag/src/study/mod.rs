//! Studies: many cases of one scenario, their analysis and the report.

pub mod analysis;
pub mod report;
pub mod spec;
