//! What several of this crate's test binaries share (each uses some of it).
#![allow(dead_code)]

use sandbag::study::runner::StudyHooks;
use sandbag::study::spec::StudySpec;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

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

/// `tiny`'s study asking for a global packing fraction of 0.53 (a search of a few trial
/// depositions of its 1.5 cm bed).
pub fn tiny_packed(name: &str, thicknesses: &str) -> StudySpec {
    let mut s = tiny(name, thicknesses);
    for (k, v) in [
        ("bed.packing_fraction", toml::Value::Float(0.53)),
        ("bed.packing_measure", toml::Value::String("global".into())),
    ] {
        s.set.insert(k.into(), v);
    }
    s
}

/// Hooks that keep every line said in `said` and stop on `stop`.
pub fn recording<'a>(stop: &'a AtomicBool, said: &'a Mutex<Vec<String>>) -> StudyHooks<'a> {
    StudyHooks {
        say: Box::new(move |l| said.lock().unwrap().push(l.to_string())),
        running: Box::new(|_| {}),
        finished: Box::new(|_, _, _| {}),
        stop,
    }
}
