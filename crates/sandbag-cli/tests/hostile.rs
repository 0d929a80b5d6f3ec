//! What a careless or hostile user does, through the command line, each class of defect
//! once (issue 57): `--force` kept inside its folder, relative paths of a study stored
//! absolute, absurd values refused before they allocate, a projectile through the plate
//! caught, the Hooke model end to end, every long loop stopped by a signal, inputs read only
//! from regular files. Each command runs under a time limit: a hang fails the test.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::Duration;

mod common;

const LIMIT: Duration = Duration::from_secs(120);

fn sandbag(cache: &Path) -> Command {
    let mut c = Command::cargo_bin("sandbag").unwrap();
    c.env("SANDBAG_CACHE", cache).timeout(LIMIT);
    c
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn mkfifo(p: &Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .is_ok_and(|s| s.success())
}

/// The two-layer lattice bed of `common`, as `DIR/lattice-2.data`.
fn lattice_bed(dir: &Path) -> PathBuf {
    common::lattice_bed_of(dir, 2)
}

/// `--force` on a run folder whose `snapshots/` is a link removes the link, never the files it
/// points to; a pipe at an output's name is refused and kept; a non-empty folder that never
/// held a run (here a folder of the user's; `/` the same) is refused with nothing touched.
#[test]
fn force_never_reaches_outside_the_run_folder() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let bare = ["run", "--quiet", "--set", "bed.thickness=0", "--out"];
    let forced = |dir: &Path| {
        sandbag(t.path())
            .args(bare)
            .arg(dir)
            .arg("--force")
            .output()
            .unwrap()
    };
    let out = sandbag(t.path())
        .args(bare)
        .arg(&dir)
        .args(["--snapshots", "peak"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let record = std::fs::read_to_string(dir.join(".sandbag-files")).unwrap();
    assert!(record.contains("snapshots/peak.json"), "{record}");
    // The user moves the snapshots away and links their new home in their place.
    let elsewhere = t.path().join("elsewhere");
    std::fs::rename(dir.join("snapshots"), &elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, dir.join("snapshots")).unwrap();
    let before = std::fs::read_dir(&elsewhere).unwrap().count();
    assert!(before > 3, "{before} files moved");
    let out = forced(&dir);
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(
        std::fs::read_dir(&elsewhere).unwrap().count(),
        before,
        "files at the link's target removed"
    );
    assert!(
        !std::fs::symlink_metadata(dir.join("snapshots")).is_ok_and(|m| m.is_symlink()),
        "the link itself is removed"
    );
    // A pipe where summary.json is: refused, the pipe kept, the run's other files too.
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    if mkfifo(&dir.join("summary.json")) {
        let out = forced(&dir);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("summary.json is a pipe") && err.contains("--out"),
            "{err}"
        );
        let m = std::fs::symlink_metadata(dir.join("summary.json")).unwrap();
        assert!(!m.is_file(), "the pipe replaced");
        assert!(dir.join("timeseries.csv").is_file(), "nothing removed");
    }
    // A folder of the user's, never a run's: refused, before even a lock is written there.
    let theirs = t.path().join("home");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("thesis.tex"), "mine").unwrap();
    let out = forced(&theirs);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("never held a run"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&theirs)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["thesis.tex"], "{left:?}");
}

/// A study named by its file alone (`sandbag study st.toml`, and `./st.toml`) whose base
/// names its bed relatively: rerun, it is the same study, and a case's scenario.toml runs on
/// its own from the case folder (its bed.from is stored absolute).
#[test]
fn a_study_named_without_a_folder_stores_its_paths_absolute() {
    let t = tempfile::tempdir().unwrap();
    let cwd = t.path();
    lattice_bed(cwd);
    std::fs::write(
        cwd.join("base.toml"),
        "[bed]\nfrom = \"lattice-2.data\"\n[run]\nduration = 0.002\n",
    )
    .unwrap();
    std::fs::write(
        cwd.join("st.toml"),
        "base = \"base.toml\"\n[sweep]\n\"projectile.speed\" = [1.0]\n",
    )
    .unwrap();
    for name in ["st.toml", "st.toml", "./st.toml"] {
        let out = sandbag(cwd)
            .current_dir(cwd)
            .args(["study", "--quiet", name])
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
    }
    let case = cwd.join("studies/st/cases/case-000");
    let stored = std::fs::read_to_string(case.join("scenario.toml")).unwrap();
    let bed = cwd.canonicalize().unwrap().join("lattice-2.data");
    assert!(
        stored.contains(&format!("from = {:?}", bed.to_str().unwrap())),
        "{stored}"
    );
    let out = sandbag(cwd)
        .current_dir(&case)
        .args(["run", "--quiet", "scenario.toml", "--out"])
        .arg(cwd.join("again"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
}

/// Values inside a key's range whose consequence is absurd: refused naming the key, before
/// anything is allocated or written.
#[test]
fn absurd_preparations_are_refused_naming_the_key() {
    let t = tempfile::tempdir().unwrap();
    for (sets, needles) in [
        // A cloud 6e6 m tall: its placement grid was a 17.5 TB allocation.
        (
            vec!["bed.thickness=0.01", "bed.generation_fraction=1e-9"],
            vec!["bed.generation_fraction = 1e-9", "GiB", "raise it"],
        ),
        // One grain for a 1 cm bed: refused once it has settled short.
        (
            vec!["bed.thickness=0.01", "bed.count_fraction=1e-9"],
            vec!["bed.count_fraction = 1e-9", "short of bed.thickness"],
        ),
        // No gravity: the cloud floated where it was made, reported as a bed at rest.
        (
            vec!["bed.thickness=0.01", "run.gravity=0"],
            vec!["run.gravity = 0.0", "deposited"],
        ),
    ] {
        let dir = t.path().join("r");
        let mut c = sandbag(t.path());
        c.args(["run", "--quiet"]);
        for s in &sets {
            c.args(["--set", s]);
        }
        let out = c.arg("--out").arg(&dir).output().unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{sets:?}: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.exists(), "{sets:?}: a folder was left");
    }
}

/// A projectile so fast the step cannot resolve its contact is refused naming the key; let
/// through (`run.allow_unstable_dt`), it goes half its radius into the plate within a step
/// and is caught as diverged (exit 3, the run kept), not reported as a rebound; the paper's
/// drop is neither.
#[test]
fn a_projectile_through_the_plate_is_caught_as_diverged() {
    let t = tempfile::tempdir().unwrap();
    for release in ["projectile.speed=1000", "projectile.release_height=1e5"] {
        let out = sandbag(t.path())
            .args([
                "run",
                "--quiet",
                "--set",
                "bed.thickness=0",
                "--set",
                release,
            ])
            .arg("--out")
            .arg(t.path().join("refused"))
            .output()
            .unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let key = release.split('=').next().unwrap();
        assert!(
            err.contains(&format!("{key} = ")) && err.contains("impact speed"),
            "{err}"
        );
        assert!(!t.path().join("refused").exists());
    }
    for (speed, code) in [("1000", 3), ("5", 0)] {
        let dir = t.path().join(format!("v{speed}"));
        let out = sandbag(t.path())
            .args(["run", "--quiet", "--set", "bed.thickness=0", "--set"])
            .args(["run.allow_unstable_dt=true", "--set"])
            .arg(format!("projectile.speed={speed}"))
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{speed} m/s: {err}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let end = s["end_reason"].as_str().unwrap();
        if code == 3 {
            assert!(
                end.contains("overlapped the plate") && end.contains("run.max_overlap"),
                "{end}"
            );
        } else {
            assert!(end.contains("rebounded"), "{end}");
        }
    }
}

/// The Hooke model prepares a bed and drops on it, with either damping: its spring is
/// softened with the modulus in the pour (unsoftened, the calibration failed and Tsuji's
/// pour went to NaN).
#[test]
fn a_hooke_bed_is_prepared_and_dropped_on_both_dampings() {
    let t = tempfile::tempdir().unwrap();
    for damping in ["brilliantov", "tsuji"] {
        let dir = t.path().join(damping);
        let out = sandbag(t.path())
            .args(["run", "--quiet"])
            .args([
                "--set",
                "bed.thickness=0.006",
                "--set",
                "container.radius=0.04",
            ])
            .args(["--set", "material.normal_model=\"hooke\"", "--set"])
            .arg(format!("material.damping_model=\"{damping}\""))
            .args(["--set", "run.duration=0.004", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{damping}: {}", text(&out.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["bed_at_rest"], serde_json::json!(true), "{damping}: {s}");
        let c0 = s["packing_fraction_global"].as_f64().unwrap();
        assert!((0.4..0.66).contains(&c0), "{damping}: C0 {c0}");
        let peak = s["peak_bottom_force_N"].as_f64().unwrap();
        assert!(peak.is_finite() && peak > 10.0, "{damping}: peak {peak}");
    }
}

/// Send SIGTERM to `child` once `after` has passed; how long it then took to end, its exit
/// code and its stderr.
fn terminate_after(
    mut child: std::process::Child,
    after: Duration,
) -> (Duration, Option<i32>, String) {
    std::thread::sleep(after);
    assert!(
        child.try_wait().unwrap().is_none(),
        "ended before the signal"
    );
    // SAFETY: kill(2) on the pid of a child this test spawned and has not reaped.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let t0 = std::time::Instant::now();
    let out = child.wait_with_output().unwrap();
    (t0.elapsed(), out.status.code(), text(&out.stderr))
}

/// Every long loop ends on SIGTERM within a second, exit 130: a calibration inside `repose`
/// (on its pool's threads), a benchmark's timed steps, a wide bed's generation.
#[test]
fn long_loops_end_on_a_signal() {
    let t = tempfile::tempdir().unwrap();
    lattice_bed(t.path());
    let exe = assert_cmd::cargo::cargo_bin("sandbag");
    let slow_calibration = [
        "--set",
        "particles.diameter_min=1e-5",
        "--set",
        "material.restitution=0.001",
    ];
    let cases: [(&str, Vec<&str>, u64); 3] = [
        (
            "repose",
            [
                &["repose", "--quiet"][..],
                &slow_calibration,
                &["--out", "rep"],
            ]
            .concat(),
            1500,
        ),
        (
            "bench",
            // A bed from a file: no preparation, the signal comes in the timed steps.
            vec![
                "bench",
                "--bed",
                "lattice-2.data",
                "--steps",
                "5000000",
                "--threads-list",
                "1",
            ],
            2000,
        ),
        (
            // 5 million grains to place: about 15 s of generation alone.
            "generation",
            vec![
                "run",
                "--quiet",
                "--set",
                "container.radius=5",
                "--set",
                "bed.thickness=0.005",
                "--out",
                "wide",
            ],
            3000,
        ),
    ];
    for (name, args, after) in cases {
        let child = std::process::Command::new(&exe)
            .env("SANDBAG_CACHE", t.path())
            .current_dir(t.path())
            .args(&args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let (took, code, err) = terminate_after(child, Duration::from_millis(after));
        assert!(
            took.as_secs_f64() < 1.0,
            "{name}: ended {took:?} after SIGTERM: {err}"
        );
        assert_eq!(code, Some(130), "{name}: {err}");
    }
}

/// A pipe or a device named as an input (a scenario for `show` or `run`, a study, `bed.from`)
/// is refused at once naming it; it used to block for ever, deaf to SIGTERM, or (`/dev/zero`)
/// be read until memory ran out.
#[test]
fn inputs_are_read_from_regular_files_only() {
    let t = tempfile::tempdir().unwrap();
    let fifo = t.path().join("pipe.toml");
    if !mkfifo(&fifo) {
        return;
    }
    let bed_fifo = format!("bed.from={:?}", fifo.to_str().unwrap());
    let zero = "bed.from=\"/dev/zero\"".to_string();
    let f = fifo.to_str().unwrap().to_string();
    for args in [
        vec!["show".to_string(), f.clone()],
        vec!["run".into(), f.clone(), "--out".into(), "x".into()],
        vec!["study".into(), f.clone()],
        vec![
            "run".into(),
            "--set".into(),
            bed_fifo,
            "--out".into(),
            "x".into(),
        ],
        vec![
            "run".into(),
            "--set".into(),
            zero,
            "--out".into(),
            "x".into(),
        ],
    ] {
        let out = sandbag(t.path())
            .current_dir(t.path())
            .timeout(Duration::from_secs(20))
            .args(&args)
            .output()
            .unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("regular files only"), "{args:?}: {err}");
        assert!(!t.path().join("x").exists(), "{args:?}: a folder was left");
    }
}

/// This process's start time as the locks write it (`/proc/self/stat`, field 22).
fn my_start_time() -> String {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = &stat[stat.rfind(')').unwrap() + 1..];
    rest.split_whitespace().nth(19).unwrap().to_string()
}

/// Locks: one naming a live pid that another program now has (pid 1 with another start time)
/// is taken over, not waited on for ever; one of a live holder (this test, start time and
/// all) makes `collect` and `run --force` refuse, naming its pid, and touch nothing.
#[test]
fn locks_tell_their_holder_from_a_reused_pid() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    let sets = [
        "bed.thickness=0.006".to_string(),
        "container.radius=0.04".to_string(),
    ];
    let (s, _) = sandbag::app::scenario(None, None, &sets).unwrap();
    let lock = sandbag::setup::cache::path_for(&cache, &s.bed_spec()).with_extension("lock");
    std::fs::create_dir_all(lock.parent().unwrap()).unwrap();
    std::fs::write(&lock, format!("{} 1@1", sandbag::files::host())).unwrap();
    let out = Command::cargo_bin("sandbag")
        .unwrap()
        .env("SANDBAG_CACHE", &cache)
        .timeout(LIMIT)
        .args(["run", "--quiet", "--set", &sets[0], "--set", &sets[1]])
        .args(["--set", "run.duration=0.002", "--out"])
        .arg(t.path().join("r"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    // A study folder and a run folder held by a live process: this one.
    let me = format!("{}@{}", std::process::id(), my_start_time());
    let study = t.path().join("study");
    std::fs::create_dir(&study).unwrap();
    std::fs::write(study.join(".sandbag.lock"), &me).unwrap();
    // Refused, exit 2, naming this process's pid.
    let refused = |out: std::process::Output| {
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
    };
    refused(
        sandbag(t.path())
            .args(["study", "collect"])
            .arg(&study)
            .output()
            .unwrap(),
    );
    let run = t.path().join("r");
    std::fs::write(run.join(".sandbag.lock"), &me).unwrap();
    refused(
        sandbag(t.path())
            .args([
                "run",
                "--quiet",
                "--set",
                "bed.thickness=0",
                "--force",
                "--out",
            ])
            .arg(&run)
            .output()
            .unwrap(),
    );
    assert!(
        run.join("summary.json").is_file(),
        "the held run's files kept"
    );
}
