//! Writes the fuzzer's seed checkpoint (`fuzz/corpus/checkpoint/small.bin`) anew, after a
//! change of the checkpoint's format: 25 grains with rolling springs in the paper's cylinder, a
//! few samples into the drop.
//!
//!     cargo run --release -p sandbag --example fuzz_seed [-- PATH]

use sandbag::run::checkpoint::{Checkpoint, save};
use sandbag::run::drop::{Control, Impact};
use sandbag::setup::scenario::Scenario;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fuzz/corpus/checkpoint/small.bin"
        )
        .into()
    });
    let s = Scenario::paper()
        .with_sets(&[
            "material.rolling_friction=0.05".into(),
            "projectile.release_height=0.01".into(),
        ])
        .expect("valid keys");
    let mut pos = Vec::new();
    for i in -2..=2 {
        for j in -2..=2 {
            pos.push(glam::DVec3::new(
                i as f64 * 4.4e-3,
                j as f64 * 4.4e-3,
                2.2e-3,
            ));
        }
    }
    let spec = s.bed_spec();
    let bed = sandbag::setup::bed::from_grains(&spec, &pos, &vec![2.25e-3; pos.len()])
        .expect("a bed of 25 grains");
    let mut d = Impact::start(&s, &bed).expect("the drop starts");
    let mut n = 0;
    let ended = d.advance(&s, &mut |_| {
        n += 1;
        if n >= 40 {
            Control::Pause
        } else {
            Control::Continue
        }
    });
    assert!(ended.is_none(), "paused before its end");
    save(
        std::path::Path::new(&path),
        &Checkpoint {
            scenario_toml: s.to_toml(),
            bed_stats: bed.stats.clone(),
            bed_deposition_rolling: bed.stats.deposition_rolling,
            bed_wall_s: 0.0,
            cache_hit: false,
            bed_file_fnv1a: None,
            drop: d,
        },
    )
    .expect("written");
    println!("wrote {path}");
}
