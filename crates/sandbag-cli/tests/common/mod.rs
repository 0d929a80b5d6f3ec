//! What the command line's test binaries share.

use std::path::Path;

/// A square lattice of 4.5 mm grains, `layers` high, in the paper's cylinder.
pub fn lattice_bed_of(dir: &Path, layers: usize) -> std::path::PathBuf {
    let mut pos = Vec::new();
    for i in -8..=8 {
        for j in -8..=8 {
            for k in 0..layers {
                let p = [
                    i as f64 * 4.6e-3,
                    j as f64 * 4.6e-3,
                    2.25e-3 + k as f64 * 4.5e-3,
                ];
                if p[0].hypot(p[1]) < 0.09 {
                    pos.push(p);
                }
            }
        }
    }
    let file = dir.join(format!("lattice-{layers}.data"));
    std::fs::write(
        &file,
        sandbag::setup::lammps::write(&pos, &vec![4.5e-3; pos.len()], 2650.0, "lattice"),
    )
    .unwrap();
    file
}
