//! What several of this crate's test binaries share.

use sandbag::study::spec::StudySpec;

/// A study named `name` over `thicknesses` (a TOML array, m): beds cut from one 1.5 cm bed in
/// a 3 cm cylinder, a light projectile, short runs.
pub fn tiny(name: &str, thicknesses: &str) -> StudySpec {
    let mut s = StudySpec::from_toml(&format!(
        r#"base = "paper"
[set]
"container.radius" = 0.03
"projectile.diameter" = 0.02
"projectile.mass" = 0.02
"run.duration" = 0.01
"bed.parent_thickness" = 0.015
[sweep]
"bed.thickness" = {thicknesses}
"#
    ))
    .unwrap();
    s.name = name.into();
    s
}
