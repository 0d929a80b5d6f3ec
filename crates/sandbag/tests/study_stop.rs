//! A stop (Ctrl-C) raised between two runs of a study's queue, when no run is going to see
//! it: the study must say it was interrupted and end with `Error::Interrupted` (exit 130),
//! leaving the runs it finished and collecting nothing; the same command then finishes it,
//! with the bytes of a study never stopped. (A stop inside a running case is the CLI's
//! Ctrl-C tests'.)

mod common;

use common::tiny;
use sandbag::Error;
use sandbag::study::folder::{self, CaseState};
use sandbag::study::runner::{self, Plan, StudyHooks};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

fn plan(out: &Path, cache: &Path) -> Plan {
    Plan {
        out: out.to_path_buf(),
        jobs: 1,
        case: None,
        cache: Some(cache.to_path_buf()),
        reuse: vec![],
    }
}

#[test]
fn a_stop_between_two_runs_interrupts_the_study_and_the_rerun_finishes_it() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    // Three beds cut from the one 1.5 cm bed.
    let spec = tiny("stop", "[0.008, 0.012, 0.015]");
    let base = Path::new(".");
    let cases = spec.expand(base).unwrap();
    assert_eq!(cases.len(), 3);

    let stopped = t.path().join("stopped");
    let stop = AtomicBool::new(false);
    let said = Mutex::new(Vec::<String>::new());
    let finished = Mutex::new(0usize);
    let hooks = StudyHooks {
        say: Box::new(|l| said.lock().unwrap().push(l.to_string())),
        running: Box::new(|_| {}),
        // Raised once the first run is done: the one worker sees it when it takes the next.
        finished: Box::new(|_, _, _| {
            *finished.lock().unwrap() += 1;
            stop.store(true, Ordering::SeqCst);
        }),
        stop: &stop,
    };
    let got = runner::run(&spec, base, &cases, &plan(&stopped, &cache), &hooks);
    let said_text = said.lock().unwrap().join("\n");
    assert!(
        matches!(got, Err(Error::Interrupted)),
        "{:?}\n{said_text}",
        got.err()
    );
    assert_eq!(Error::Interrupted.exit_code(), 130);
    assert!(
        said_text.contains("study interrupted")
            && said_text.contains("rerun the same command to continue"),
        "{said_text}"
    );
    assert_eq!(*finished.lock().unwrap(), 1);
    let states: Vec<bool> = cases
        .iter()
        .map(|c| {
            matches!(
                folder::case_state(&folder::case_dir(&stopped, c), &c.scenario),
                CaseState::Done(_)
            )
        })
        .collect();
    assert_eq!(states.iter().filter(|&&d| d).count(), 1, "{states:?}");
    assert!(
        !stopped.join("study.csv").exists(),
        "collected after a stop"
    );
    assert!(
        !stopped.join("summary.csv").exists(),
        "collected after a stop"
    );

    // The same command again: the two runs left, then the study.
    let again = AtomicBool::new(false);
    let quiet = |stop| StudyHooks {
        say: Box::new(|_| {}),
        running: Box::new(|_| {}),
        finished: Box::new(|_, _, _| {}),
        stop,
    };
    runner::run(&spec, base, &cases, &plan(&stopped, &cache), &quiet(&again)).unwrap();
    // Never stopped, in a folder of its own: the same bytes.
    let whole = t.path().join("whole");
    runner::run(&spec, base, &cases, &plan(&whole, &cache), &quiet(&again)).unwrap();
    for f in ["study.csv", "summary.csv"] {
        assert_eq!(
            std::fs::read(stopped.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}
