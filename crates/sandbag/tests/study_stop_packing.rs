//! A stop (Ctrl-C) during the packing searches that a study runs before its queue (each
//! search deposits trial beds): the study must say it was interrupted, as a stop in the
//! queue does, and end with `Error::Interrupted` (exit 130), keeping the trial beds already
//! deposited; the same command then finishes the search from them.

mod common;

use common::{recording, tiny_packed};
use sandbag::Error;
use sandbag::study::runner::{self, Plan, StudyHooks};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

#[test]
fn a_stop_during_a_packing_search_interrupts_the_study_and_keeps_its_trials() {
    let t = tempfile::tempdir().unwrap();
    let spec = tiny_packed("search", "[0.015]");
    let base = Path::new(".");
    let cases = spec.expand(base).unwrap();
    // The study's own bed cache (no shared one).
    let out = t.path().join("study");
    let plan = Plan {
        out: out.clone(),
        jobs: 1,
        case: None,
        cache: None,
        reuse: vec![],
    };

    let stop = AtomicBool::new(false);
    let said = Mutex::new(Vec::<String>::new());
    let hooks = StudyHooks {
        // Raised once the search's first trial bed is deposited and measured.
        say: Box::new(|l| {
            if l.starts_with("packing: ") {
                stop.store(true, Ordering::SeqCst);
            }
            said.lock().unwrap().push(l.to_string())
        }),
        running: Box::new(|_| {}),
        finished: Box::new(|_, _, _| {}),
        stop: &stop,
    };
    let got = runner::run(&spec, base, &cases, &plan, &hooks);
    let said_text = said.lock().unwrap().join("\n");
    assert!(
        matches!(got, Err(Error::Interrupted)),
        "{:?}\n{said_text}",
        got.err()
    );
    assert!(
        said_text.contains("study interrupted")
            && said_text.contains("rerun the same command to continue"),
        "{said_text}"
    );
    assert_eq!(said_text.matches("packing: ").count(), 1, "{said_text}");
    assert!(!out.join("study.csv").exists(), "collected after a stop");

    // The same command again: the first trial comes from the cache, the search and the run
    // finish.
    let again = AtomicBool::new(false);
    let said = Mutex::new(Vec::<String>::new());
    runner::run(&spec, base, &cases, &plan, &recording(&again, &said)).unwrap();
    let said_text = said.lock().unwrap().join("\n");
    assert!(said_text.contains("bed: cache hit"), "{said_text}");
    assert!(out.join("study.csv").exists());
}
