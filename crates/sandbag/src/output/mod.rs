//! What a run and a study write: the run folder (`run_folder`) and its record of what the
//! run wrote (`record`), contact snapshots (`snapshots`), VTK files, plots (`plot`, written compact by `svg`), the §5 pictures.

pub mod chains;
pub mod energy;
pub mod fields;
pub mod plot;
pub mod record;
pub mod repose;
pub mod run_folder;
pub mod snapshots;
pub mod svg;
pub mod vtk;
