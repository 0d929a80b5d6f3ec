//! Several studies in one queue (as `sandbag paper` runs its four): each study's outputs are
//! the bytes it writes run alone, and a run of the same physics in a later study is copied
//! from the earlier one rather than run again.

mod common;

use common::{recording, tiny, tiny_packed};
use sandbag::study::runner::{self, Plan};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

#[test]
fn studies_in_one_queue_write_what_each_writes_alone_and_share_their_runs() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    // c: a packing target on two bed realisations, two searches (side by side).
    let mut c = tiny_packed("c", "[0.015]");
    c.realisations = 2;
    let studies = vec![
        (tiny("a", "[0.008, 0.015]"), PathBuf::from(".")),
        (tiny("b", "[0.008, 0.012]"), PathBuf::from(".")),
        (c, PathBuf::from(".")),
    ];
    let stop = AtomicBool::new(false);
    let said = Mutex::new(Vec::new());
    let collected = Mutex::new(Vec::new());
    let joint = t.path().join("joint");
    let (results, _) = runner::studies_in_one_queue(
        &joint,
        &studies,
        2,
        Some(&cache),
        &recording(&stop, &said),
        &|r, split| {
            assert!(
                split.drops_s > 0.0 && split.drop_particle_steps > 0.0,
                "{}: {split:?}",
                r.name
            );
            collected.lock().unwrap().push(r.name.clone())
        },
    )
    .unwrap();
    assert_eq!(*collected.lock().unwrap(), ["a", "b", "c"]);
    assert_eq!(results.len(), 3);
    let said = said.into_inner().unwrap().join("\n");
    // The 1.5 cm parent the three runs are cut from is prepared once, before them.
    assert!(said.contains("queue: "), "{said}");
    assert!(said.contains("shared bed H = 0.015 m"), "{said}");
    // b's 0.8 cm case is a's: copied.
    let copied = std::fs::read_to_string(
        joint
            .join("b")
            .join("cases")
            .join("case-000")
            .join("copied_from.txt"),
    )
    .unwrap();
    assert!(
        copied.contains(&joint.join("a").display().to_string()),
        "{copied}"
    );
    assert!(!joint.join("b/cases/case-001/copied_from.txt").exists());
    // One search per realisation, each reaching the target.
    assert_eq!(said.matches(" depositions)").count(), 2, "{said}");
    for r in &results[2].rows {
        assert!((r.packing_fraction_global - 0.53).abs() <= 0.005, "{r:?}");
    }
    // Each alone, one after the other: the same bytes.
    for (spec, base) in &studies {
        let alone = t.path().join("alone").join(&spec.name);
        let cases = spec.expand(base).unwrap();
        let plan = Plan {
            out: alone.clone(),
            jobs: 2,
            case: None,
            cache: Some(cache.clone()),
            reuse: vec![],
        };
        let said = Mutex::new(Vec::new());
        runner::run(spec, base, &cases, &plan, &recording(&stop, &said)).unwrap();
        for f in ["study.csv", "summary.csv"] {
            let read = |d: &Path| std::fs::read(d.join(f)).unwrap();
            assert_eq!(
                read(&joint.join(&spec.name)),
                read(&alone),
                "{}: {f}",
                spec.name
            );
        }
    }
}
