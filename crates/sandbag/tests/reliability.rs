//! What a careless or hostile user cannot break: the run folder's lock, hand-edited cache
//! entries, and random accepted scenarios, which must end with finite outputs.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use sandbag::pipeline::{Hooks, bed_for, lock_folder, scenario_bed};
use sandbag::run::drop;
use sandbag::setup::cache;
use sandbag::setup::scenario::Scenario;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

fn small(sets: &[String]) -> Scenario {
    let mut all: Vec<String> = [
        "container.radius=0.02",
        "projectile.diameter=0.01",
        "projectile.mass=0.005",
        "run.duration=0.004",
        "run.threads=1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    all.extend_from_slice(sets);
    Scenario::paper().with_sets(&all).unwrap()
}

#[test]
fn a_folder_held_by_a_live_process_is_refused_and_a_stale_lock_taken_over() {
    let t = tempfile::tempdir().unwrap();
    let lock = t.path().join(".sandbag.lock");
    // pid 1 is alive on any Linux machine.
    std::fs::write(&lock, "1").unwrap();
    let e = lock_folder(t.path()).err().expect("refused").to_string();
    assert!(e.contains("another sandbag (pid 1)"), "{e}");
    // A pid that no process has.
    std::fs::write(&lock, "4000000000").unwrap();
    let held = lock_folder(t.path()).expect("a stale lock is taken over");
    // "PID@START": the pid with its start time, which tells it from a later process that
    // the system gave the same pid.
    let text = std::fs::read_to_string(&lock).unwrap();
    let (pid, start) = text.split_once('@').expect("pid@start");
    assert_eq!(pid, std::process::id().to_string());
    assert!(start.parse::<u64>().is_ok(), "{text}");
    // The holder's pid now another process's (pid 1 started at another time): stale.
    drop(held);
    std::fs::write(&lock, "1@1").unwrap();
    let held = lock_folder(t.path()).expect("a pid reused since is not the holder");
    drop(held);
    assert!(!lock.exists(), "released when dropped");
}

#[test]
fn a_hand_edited_cache_entry_is_prepared_again_naming_the_file() {
    let t = tempfile::tempdir().unwrap();
    let s = small(&["bed.thickness=0.008".into()]);
    let stop = AtomicBool::new(false);
    let said = Mutex::new(Vec::<String>::new());
    let mut h = Hooks::plain(&stop);
    h.say = Box::new(|l| said.lock().unwrap().push(l.to_string()));
    let spec = s.bed_spec();
    let (bed, hit) = bed_for(&spec, Some(t.path()), &h).unwrap();
    assert!(!hit && !bed.pos.is_empty());
    let path = cache::path_for(t.path(), &spec);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Empty positions, checksum kept: the checksum catches it.
    v["bed"]["pos"] = serde_json::json!([]);
    std::fs::write(&path, v.to_string()).unwrap();
    let e = cache::load(t.path(), &spec)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("checksum") && e.contains(path.to_str().unwrap()),
        "{e}"
    );
    // Its checksum deleted, the bed itself untouched or edited: deleting the field does not
    // switch the check off.
    let edited = v.clone();
    let mut untouched: serde_json::Value = serde_json::from_str(&text).unwrap();
    for mut entry in [edited, untouched.take()] {
        entry.as_object_mut().unwrap().remove("checksum");
        std::fs::write(&path, entry.to_string()).unwrap();
        let e = cache::load(t.path(), &spec)
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("no checksum"), "{e}");
    }
    said.lock().unwrap().clear();
    let (again, hit) = bed_for(&spec, Some(t.path()), &h).unwrap();
    assert!(!hit, "prepared again");
    assert_eq!(again.pos, bed.pos, "the same bits as the first preparation");
    let lines = said.lock().unwrap().join("\n");
    assert!(lines.contains(path.to_str().unwrap()), "{lines}");
}

proptest! {
    // Few cases: each is a bed and a drop (about a second).
    #![proptest_config(ProptestConfig { cases: 8, rng_seed: RngSeed::Fixed(18), ..ProptestConfig::default() })]

    #[test]
    fn accepted_scenarios_end_with_finite_outputs(
        thickness in prop_oneof![Just(0.0), 0.004..0.012f64],
        friction in 0.0..1.5f64,
        restitution in 0.3..1.0f64,
        speed in 0.0..8.0f64,
        height in 0.001..0.3f64,
        mass in 0.001..0.05f64,
        gravity in prop_oneof![Just(0.0), 1.0..20.0f64],
        centre in any::<bool>(),
    ) {
        let sets = vec![
            format!("bed.thickness={thickness}"),
            format!("material.friction={friction}"),
            format!("material.restitution={restitution}"),
            format!("projectile.speed={speed}"),
            format!("projectile.release_height={height}"),
            format!("projectile.mass={mass}"),
            format!("run.gravity={gravity}"),
            format!(
                "projectile.release_height_reference=\"{}\"",
                if centre { "centre" } else { "bottom" }
            ),
        ];
        let all: Vec<String> = [
            "container.radius=0.02",
            "projectile.diameter=0.01",
            "run.duration=0.004",
            "run.threads=1",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain(sets)
        .collect();
        // Refused is fine (with the key named); accepted must end.
        let Ok(s) = Scenario::paper().with_sets(&all) else { return Ok(()); };
        let stop = AtomicBool::new(false);
        let mut h = Hooks::plain(&stop);
        h.say = Box::new(|_| {});
        let (bed, _) = scenario_bed(&s, None, &h).unwrap();
        let r = drop::run(&s, &bed, &mut |_| true).unwrap();
        // At most 1 s before contact and run.duration after it.
        let dt = r.dt_s;
        prop_assert!(r.steps as f64 <= (1.0 + s.run.duration) / dt + 2.0, "{} steps", r.steps);
        prop_assert!(!r.samples.is_empty());
        for x in &r.samples {
            prop_assert!(x.bottom_force_n.is_finite() && x.container_force_n.is_finite());
            prop_assert!(x.projectile_z_m.is_finite() && x.kinetic_energy_j.is_finite());
        }
        prop_assert!(r.diverged.is_none(), "{:?}", r.diverged);
    }
}
