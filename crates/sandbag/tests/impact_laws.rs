//! The impact-laws study's measurements on small cases: the heap test (angle of repose) and
//! the deep-bed check (a deeper bed does not change the penetration depth).

mod common;

use sandbag::run::heap::{HeapSpec, pour};
use sandbag::setup::scenario::Scenario;
use sandbag::study::stats::{Stat, t_quantile};
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

fn heap(rolling: f64, seed: u64) -> f64 {
    let s = Scenario::paper()
        .with_sets(&[format!("material.rolling_friction={rolling}")])
        .unwrap();
    let h = pour(
        &s,
        &HeapSpec {
            grains: 800,
            base_radius: 0.09,
            seed,
            ..HeapSpec::default()
        },
        &|| false,
    )
    .unwrap();
    assert!(!h.touched_wall, "the heap of seed {seed} reached its wall");
    h.shape.angle_deg
}

#[test]
fn rolling_resistance_steepens_the_heap_and_a_heap_lies_within_the_spread_of_its_repeats() {
    // Six heaps of 800 grains (about 4 grains tall; a heap of 500 is too flat for its flank
    // to tell rolling resistance apart), two at a time: four repeats, a fifth to test against
    // them, one with rolling resistance.
    let runs: Vec<(f64, u64)> = (1..=5).map(|s| (0.0, s)).chain([(0.1, 1)]).collect();
    let angles: Vec<f64> = std::thread::scope(|sc| {
        let hs: Vec<_> = runs
            .iter()
            .map(|&(r, s)| sc.spawn(move || heap(r, s)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let repeats = &angles[..4];
    let st = Stat::of(repeats).unwrap();
    let sd = st.sd.unwrap();
    // The fifth heap of the same grains inside the 95 % prediction interval of the four.
    let half = t_quantile(0.975, 3.0) * sd * (1.0 + 1.0 / 4.0f64).sqrt();
    let fourth = angles[4];
    assert!(
        (fourth - st.mean).abs() <= half,
        "{fourth} deg against {repeats:?} (+-{half})"
    );
    // The paper's grains pile at some 20-27 degrees; rolling resistance holds a steeper one.
    assert!((15.0..32.0).contains(&st.mean), "{repeats:?}");
    let rolling = angles[5];
    assert!(
        rolling > st.max + 2.0,
        "with rolling resistance {rolling} deg, without {repeats:?}"
    );
}

/// A 2.5 cm steel-dense projectile dropped from rest into a bed of the paper's grains stops at
/// the same depth (about 2.6 cm by the law) whether the bed is 6 or 8 cm deep: the plate, 1.4
/// diameters below, is out of its reach (the study's check: 9.2 cm on 14 cm, 9.1 on 18 cm).
#[test]
fn a_deeper_bed_does_not_change_the_depth() {
    let out = tempfile::tempdir().unwrap();
    let mut spec = sandbag::study::spec::StudySpec::from_toml(
        r#"name = "deep"
base = "paper"
[set]
"container.radius" = 0.04
"projectile.diameter" = 0.025
"projectile.mass" = 0.06381
"projectile.speed" = 0.0
"projectile.release_height" = 0.05
"run.duration" = 0.3
"run.rest_speed" = 0.01
"run.rest_energy" = 1.0
"bed.parent_thickness" = 0.08
[sweep]
"bed.thickness" = [0.06, 0.08]
"#,
    )
    .unwrap();
    spec.name = "deep".into();
    let cases = spec.expand(std::path::Path::new(".")).unwrap();
    let stop = AtomicBool::new(false);
    let said = Mutex::new(Vec::new());
    let hooks = common::recording(&stop, &said);
    let plan = sandbag::study::runner::Plan {
        out: out.path().join("s"),
        jobs: 2,
        case: None,
        cache: None,
        reuse: vec![],
    };
    let done = sandbag::study::runner::run(&spec, std::path::Path::new("."), &cases, &plan, &hooks)
        .unwrap();
    let r = done.result.unwrap();
    let d: Vec<f64> = r.rows.iter().map(|x| x.crater_depth_m).collect();
    assert_eq!(d.len(), 2);
    assert!(r.rows.iter().all(|x| !x.reached_plate), "{d:?}");
    assert!(d[0] > 0.01, "the projectile went in: {d:?}");
    assert!(
        (d[1] - d[0]).abs() < 0.1 * d[1],
        "depth on 6 cm {} cm, on 8 cm {} cm",
        1e2 * d[0],
        1e2 * d[1]
    );
}
