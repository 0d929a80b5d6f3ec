//! What a run starts from: the scenario, the container, the settled bed and its cache, bed
//! files of LAMMPS/LIGGGHTS.

pub mod bed;
pub mod bed_models;
pub mod cache;
pub mod calibration;
pub mod container;
pub mod derived;
pub mod keys;
pub mod lammps;
pub mod mesh_input;
pub mod meshes;
pub mod models;
pub mod packing;
pub mod scenario;
pub mod speed;
