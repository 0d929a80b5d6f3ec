//! The command line as a user runs it.

use assert_cmd::Command;
use std::path::Path;

mod common;
use common::lattice_bed_of;

fn sandbag(cache: &Path) -> Command {
    let mut c = Command::cargo_bin("sandbag").unwrap();
    c.env("SANDBAG_CACHE", cache);
    c
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn calibrate_prints_a_and_the_restitution_it_gives() {
    let t = tempfile::tempdir().unwrap();
    let out = sandbag(t.path())
        .args([
            "calibrate",
            "--restitution",
            "0.8",
            "--diameter",
            "4.5e-3",
            "--speed",
            "1.0",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let a: f64 = text.split_whitespace().nth(2).unwrap().parse().unwrap();
    // docs/physics.md, Padé: A = 3.115e-6 s gives e = 0.759 at 1 m/s, so e = 0.8 at 1 m/s needs less.
    assert!(a > 1.5e-6 && a < 3.115e-6, "A = {a}");
    assert!(text.contains("simulated e = 0.800000"), "{text}");
}

#[test]
fn bare_plate_run_peaks_at_the_papers_13_46_kn_and_writes_the_run_folder() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("h0");
    sandbag(t.path())
        .args([
            "run",
            "--preset",
            "paper",
            "--set",
            "bed.thickness=0",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    let s = summary(&dir);
    let peak = s["peak_bottom_force_N"].as_f64().unwrap();
    let p0 = sandbag::paper::P0_N;
    assert!(
        (peak - p0).abs() < 0.01 * p0,
        "peak {peak} N against the paper's {p0}"
    );
    // Contact at the end of the analytic fall: (sqrt(25 + 2 g 0.3) - 5) / g = 56.8 ms.
    let tc = s["contact_time_s"].as_f64().unwrap();
    assert!((tc - 56.8e-3).abs() < 0.1e-3, "contact at {tc}");
    assert_eq!(s["particles"], 0);
    for f in [
        "scenario.toml",
        "timeseries.csv",
        "summary.json",
        "bottom_force.png",
        "bottom_force.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("time_s,bottom_force_N,projectile_force_N,projectile_z_m,projectile_vz_m_s,kinetic_energy_J,container_force_N,projectile_bottom_m,projectile_qw,projectile_qx,projectile_qy,projectile_qz,projectile_wx_rad_s,projectile_wy_rad_s,projectile_wz_rad_s\n"));
    let max_csv = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(
        max_csv.to_bits(),
        format!("{:.9e}", peak).parse::<f64>().unwrap().to_bits(),
        "the CSV keeps the peak"
    );

    // The written scenario reruns as is and gives the same peak.
    let again = t.path().join("again");
    sandbag(t.path())
        .args(["run"])
        .arg(dir.join("scenario.toml"))
        .args(["--quiet", "--out"])
        .arg(&again)
        .assert()
        .success();
    assert_eq!(
        summary(&again)["peak_bottom_force_N"],
        s["peak_bottom_force_N"]
    );
}

#[test]
fn thin_bed_cushions_the_impact() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("h08");
    sandbag(t.path())
        .args([
            "run",
            "--preset",
            "paper",
            "--set",
            "bed.thickness=0.008",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    let s = summary(&dir);
    let peak = s["peak_bottom_force_N"].as_f64().unwrap();
    assert!(
        peak < 0.6 * sandbag::paper::P0_N,
        "peak {peak} N with an 8 mm bed"
    );
    let h = s["bed_thickness_m"].as_f64().unwrap();
    assert!(
        (h - 0.008).abs() < 4.5e-3,
        "surface at {h} m, target 0.008 m"
    );
    assert!(s["particles"].as_u64().unwrap() > 1000);
    // A second run reuses the cached bed.
    let dir2 = t.path().join("h08b");
    let out = sandbag(t.path())
        .args(["run", "--set", "bed.thickness=0.008", "--out"])
        .arg(&dir2)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cache hit"));
    assert_eq!(
        summary(&dir2)["peak_bottom_force_N"],
        s["peak_bottom_force_N"],
        "same scenario and seed, same result"
    );
    // The engine's portable kernel (any CPU) gives the bytes of the AVX-512 one (where the
    // CPU has it and the runs above used it).
    let dir4 = t.path().join("h08-portable");
    sandbag(t.path())
        .env("DEM_KERNEL", "portable")
        .args(["run", "--set", "bed.thickness=0.008", "--quiet", "--out"])
        .arg(&dir4)
        .assert()
        .success();
    let series = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(series(&dir).len() > 1000);
    assert!(series(&dir) == series(&dir4), "the kernels differ");
    // A corrupt cache entry is reported and the bed prepared again, to the same result.
    let spec = sandbag::setup::scenario::Scenario::paper()
        .with_sets(&["bed.thickness=0.008".into()])
        .unwrap()
        .bed_spec();
    let entry = sandbag::setup::cache::path_for(t.path(), &spec);
    assert!(entry.is_file(), "{} missing", entry.display());
    std::fs::write(&entry, "{ \"spec\": truncated").unwrap();
    let dir3 = t.path().join("h08c");
    let out = sandbag(t.path())
        .args(["run", "--set", "bed.thickness=0.008", "--out"])
        .arg(&dir3)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("unreadable cache entry") && err.contains("preparing it again"),
        "{err}"
    );
    assert_eq!(
        summary(&dir3)["peak_bottom_force_N"],
        s["peak_bottom_force_N"]
    );
}

#[test]
fn show_round_trips_a_scenario_file() {
    let t = tempfile::tempdir().unwrap();
    let out = sandbag(t.path())
        .args([
            "show",
            "--preset",
            "paper-validation",
            "--set",
            "material.friction=0.2",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("friction = 0.2")
            && text.contains("mass = 0.167")
            && text.contains("# dt = 1.566"),
        "{text}"
    );
    let file = t.path().join("s.toml");
    std::fs::write(&file, &text).unwrap();
    let back = sandbag(t.path()).arg("show").arg(&file).output().unwrap();
    assert_eq!(String::from_utf8(back.stdout).unwrap(), text);
}

#[test]
fn bad_input_names_the_key_and_exits_2() {
    let t = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["show", "--set", "bed.thicknes=0.01"],
            "did you mean `bed.thickness`",
        ),
        (
            &["show", "--set", "material.poisson=0.7"],
            "material.poisson = 0.7",
        ),
        (
            &["show", "--set", "material.restitution=1.2"],
            "material.restitution",
        ),
        (
            &["show", "--set", "material.friction=-1"],
            "material.friction",
        ),
        (
            &["show", "--set", "projectile.mass=heavy"],
            "projectile.mass",
        ),
        (&["show", "--set", "bed.thickness"], "KEY=VALUE"),
        (&["show", "--preset", "nope"], "unknown preset `nope`"),
        (&["show", "/no/such/file.toml"], "/no/such/file.toml"),
        (
            &["run", "--set", "output.sample_interval=1e-9"],
            "output.sample_interval",
        ),
        (
            &["run", "--set", "projectile.diameter=0.5"],
            "projectile.diameter",
        ),
    ];
    for (args, needle) in cases {
        let out = sandbag(t.path())
            .args(*args)
            .current_dir(t.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{err}` lacks `{needle}`");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(
        !t.path().join("runs").exists(),
        "no run folder for refused input"
    );
}

#[test]
fn a_non_empty_output_folder_is_refused_and_left_alone() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("out");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    let out = sandbag(t.path())
        .args(["run", "--set", "bed.thickness=0", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
        "mine"
    );
    assert!(!dir.join("summary.json").exists());
}

/// `bench --dem8`: the DEM8 material's two beds, each thread count's rate also in LAMMPS's
/// unit (particle-steps/s over 1e6 and the threads), the larger bed the more grains.
#[test]
fn bench_dem8_times_both_beds_in_lammps_units() {
    let t = tempfile::tempdir().unwrap();
    let mut pos = Vec::new();
    for i in -6..=6 {
        for j in -6..=6 {
            for k in 0..3 {
                pos.push([
                    i as f64 * 4.6e-3,
                    j as f64 * 4.6e-3,
                    2.25e-3 + k as f64 * 4.5e-3,
                ]);
            }
        }
    }
    let file = t.path().join("bed.data");
    let dia = vec![4.5e-3; pos.len()];
    std::fs::write(
        &file,
        sandbag::setup::lammps::write(&pos, &dia, 2650.0, "test bed"),
    )
    .unwrap();
    let out = sandbag(t.path())
        .args([
            "bench",
            "--dem8",
            "--steps",
            "20",
            "--threads-list",
            "1,2",
            "--bed",
        ])
        .arg(&file)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("dt = 5e-7 s") && text.contains("E = 1e9 Pa"),
        "{text}"
    );
    let mut grains = Vec::new();
    for row in ["25k", "100k"] {
        for threads in [1.0, 2.0] {
            let line = text
                .lines()
                .find(|l| {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    w.first() == Some(&row)
                        && w.get(3).and_then(|x| x.parse().ok()) == Some(threads)
                })
                .unwrap_or_else(|| panic!("no {row} row on {threads} threads: {text}"));
            let w: Vec<f64> = line
                .split_whitespace()
                .skip(1)
                .take(5)
                .map(|x| x.parse().unwrap())
                .collect();
            let (n, pps, unit) = (w[0], w[3], w[4]);
            assert!(
                pps > 0.0 && (unit - pps / 1e6 / threads).abs() <= 0.006,
                "{line}"
            );
            grains.push(n);
        }
    }
    assert_eq!(grains[0], pos.len() as f64, "{text}");
    assert!(grains[2] > 2.0 * grains[0], "{text}");
}

#[test]
fn bench_runs_on_a_lammps_data_file() {
    let t = tempfile::tempdir().unwrap();
    // A small lattice of touching grains resting on the plate.
    let mut pos = Vec::new();
    let mut dia = Vec::new();
    for i in -6..=6 {
        for j in -6..=6 {
            for k in 0..4 {
                pos.push([
                    i as f64 * 4.6e-3,
                    j as f64 * 4.6e-3,
                    2.25e-3 + k as f64 * 4.5e-3,
                ]);
                dia.push(4.5e-3);
            }
        }
    }
    let file = t.path().join("bed.data");
    std::fs::write(
        &file,
        sandbag::setup::lammps::write(&pos, &dia, 2650.0, "test bed"),
    )
    .unwrap();
    let out = sandbag(t.path())
        .args(["bench", "--steps", "100", "--threads-list", "1,2", "--bed"])
        .arg(&file)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains(&format!("{} grains", pos.len())), "{text}");
    assert!(text.matches("particle-steps/s").count() >= 2, "{text}");
    // Each thread count's rate in LAMMPS's unit, per core: the particle-steps/s over 1e6 and
    // over the threads.
    let lines: Vec<&str> = text.lines().collect();
    for t in [1.0, 2.0] {
        let k = lines
            .iter()
            .position(|l| l.starts_with(&format!("threads = {t}:")))
            .unwrap_or_else(|| panic!("{text}"));
        let pps: f64 = lines[k].split_whitespace().nth(3).unwrap().parse().unwrap();
        let unit = lines[k + 1];
        assert!(unit.starts_with("in LAMMPS's unit: "), "{unit}");
        let m: f64 = unit.split_whitespace().nth(3).unwrap().parse().unwrap();
        assert!(
            (m - pps / 1e6 / t).abs() <= 0.006,
            "{m} against {pps} / 1e6 / {t}"
        );
    }
    assert!(text.contains("peak memory"), "{text}");
    // The roofline of each thread count. One block of 676 grains has no crossing slots, so
    // the gather moves exactly its arrays per grain: a 64-byte accumulator, its 4-byte index,
    // velocity, spin and position read and written (6 x 24), the reference position (24),
    // inverse mass and inertia (2 x 8): 252 bytes.
    assert_eq!(text.matches("roofline, ").count(), 2, "{text}");
    let lines: Vec<&str> = text.lines().collect();
    let heads: Vec<usize> = (0..lines.len())
        .filter(|&k| lines[k].contains("bytes/grain"))
        .collect();
    assert_eq!(heads.len(), 2, "{text}");
    for k in heads {
        let row = lines[k + 2];
        assert!(row.starts_with("gather+kick"), "{row}");
        let bytes: f64 = row.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert_eq!(bytes, 252.0, "{row}");
    }
    assert!(
        text.contains("memory roof") && text.contains("compute roof"),
        "{text}"
    );
}

#[test]
fn the_static_bench_measures_the_thread_counts_in_turn_and_reports_medians() {
    let t = tempfile::tempdir().unwrap();
    let file = lattice_bed(t.path());
    let out = sandbag(t.path())
        .args([
            "bench",
            "--rounds",
            "3",
            "--steps",
            "10",
            "--threads-list",
            "1,2",
        ])
        .arg("--bed")
        .arg(&file)
        .output()
        .unwrap();
    let (text, err) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{err}");
    // 1, 2, 1, 2, 1, 2 threads.
    let rounds: Vec<&str> = err.lines().filter(|l| l.starts_with("round ")).collect();
    assert_eq!(rounds.len(), 6, "{err}");
    assert!(rounds[0].contains(": 1 threads") && rounds[1].contains(": 2 threads"));
    // Each count's reported rate is the middle of its three rounds.
    let rate = |l: &str| -> f64 {
        let w: Vec<&str> = l.split_whitespace().collect();
        w[w.len() - 2].parse().unwrap()
    };
    for (k, threads) in [1, 2].into_iter().enumerate() {
        let mut r: Vec<f64> = rounds.iter().skip(k).step_by(2).map(|l| rate(l)).collect();
        r.sort_by(f64::total_cmp);
        let head = format!("threads = {threads}: {:.3e} particle-steps/s", r[1]);
        assert!(text.contains(&head), "{head} in\n{text}");
    }
    assert_eq!(text.matches("the median's stages").count(), 2, "{text}");
    let speedup = text
        .lines()
        .find(|l| l.starts_with("speedup 1 -> 2"))
        .unwrap();
    assert_eq!(
        speedup.matches(", ").count(),
        2,
        "three rounds' ratios: {speedup}"
    );
    assert!(
        text.lines()
            .last()
            .unwrap()
            .starts_with("sandbag_pps static_1=")
    );
}

#[test]
fn the_scaling_run_measures_the_rows_asked_for_in_rounds() {
    let t = tempfile::tempdir().unwrap();
    let file = lattice_bed(t.path());
    let out = sandbag(t.path())
        .args([
            "bench",
            "--scaling",
            "--sizes",
            "7k",
            "--rounds",
            "2",
            "--steps",
            "10",
            "--threads-list",
            "1",
            "--bed",
        ])
        .arg(&file)
        .output()
        .unwrap();
    let (text, err) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{err}");
    // One row (7k), measured twice; its line gives the two rounds' range.
    assert_eq!(err.matches("round ").count(), 2, "{err}");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("thread-seconds"))
        .collect();
    assert_eq!(rows.len(), 1, "{text}");
    assert!(
        rows[0].contains("(7k; 1.00x") && rows[0].contains("rounds "),
        "{text}"
    );
    // grains, R, p-steps/s, ns, forces, gather, stream, peak and engine bytes per grain: each
    // a positive number (the peak from the row's own process).
    let cols: Vec<f64> = rows[0]
        .split_whitespace()
        .take(9)
        .map(|c| c.parse().unwrap())
        .collect();
    assert!(cols.iter().all(|&c| c > 0.0), "{text}");
    // The process's peak holds at least the engine's arrays.
    assert!(cols[7] >= cols[8], "{text}");
    // The stream pass moves only the gather's bytes: cheaper than the whole step.
    assert!(cols[6] < cols[3], "{text}");
    for (args, named) in [
        (["--sizes", "50k"], "'50k' for '--sizes"),
        (["--rounds", "0"], "'0' for '--rounds"),
    ] {
        let out = sandbag(t.path())
            .args(["bench", "--scaling", "--bed"])
            .arg(&file)
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(named), "{err}");
    }
}

#[test]
fn a_lammps_bed_runs_through_bed_from_and_exports_back() {
    let t = tempfile::tempdir().unwrap();
    let file = lattice_bed(t.path());
    let pos = sandbag::setup::lammps::parse(&std::fs::read_to_string(&file).unwrap())
        .unwrap()
        .pos;
    let from = format!("bed.from={:?}", file.to_str().unwrap());
    let dir = t.path().join("run");
    sandbag(t.path())
        .args([
            "run",
            "--set",
            &from,
            "--set",
            "run.duration=0.002",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .assert()
        .success();
    let s = summary(&dir);
    assert_eq!(s["particles"].as_u64().unwrap() as usize, pos.len());
    // Top of the lattice: 2.25 mm + 4.5 mm + 2.25 mm.
    assert!(
        (s["bed_thickness_m"].as_f64().unwrap() - 9.0e-3).abs() < 1e-6,
        "{}",
        s["bed_thickness_m"]
    );
    let back = t.path().join("back.data");
    sandbag(t.path())
        .args(["export-bed", "--set", &from, "--out"])
        .arg(&back)
        .assert()
        .success();
    let d = sandbag::setup::lammps::parse(&std::fs::read_to_string(&back).unwrap()).unwrap();
    assert_eq!(d.pos.len(), pos.len());
    assert!(
        d.pos
            .iter()
            .zip(&pos)
            .all(|(a, b)| (0..3).all(|c| (a[c] - b[c]).abs() < 1e-12))
    );
    // A grain outside the cylinder is refused, naming the key.
    let bad = t.path().join("bad.data");
    std::fs::write(
        &bad,
        sandbag::setup::lammps::write(&[[0.2, 0.0, 0.01]], &[4.5e-3], 2650.0, "outside"),
    )
    .unwrap();
    let out = sandbag(t.path())
        .args([
            "run",
            "--quiet",
            "--set",
            &format!("bed.from={:?}", bad.to_str().unwrap()),
            "--out",
        ])
        .arg(t.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bed.from") && err.contains("not inside the cylinder"),
        "{err}"
    );
}

fn lattice_bed(dir: &Path) -> std::path::PathBuf {
    lattice_bed_of(dir, 2)
}

#[test]
fn a_time_step_past_the_stability_limit_needs_a_flag_and_a_blow_up_stops_with_exit_3() {
    let t = tempfile::tempdir().unwrap();
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    let out = sandbag(t.path())
        .args(["show", "--set", "run.alpha=2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("run.alpha = 2"));

    let dir = t.path().join("div");
    let out = sandbag(t.path())
        .args([
            "run",
            "--quiet",
            "--set",
            &from,
            "--set",
            "run.alpha=3",
            "--set",
            "run.allow_unstable_dt=true",
        ])
        .args(["--set", "output.sample_interval=1e-4", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("warning: run.alpha = 3"), "{err}");
    assert!(
        err.contains("diverged") && err.contains("grain") && err.contains("time step"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // What was computed up to the blow-up is kept.
    let s = summary(&dir);
    assert!(s["end_reason"].as_str().unwrap().starts_with("diverged"));
    let series = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(series.lines().count() > 1);
    // Its checkpoint is the state where it went wrong: not continued (a second, different
    // series of the same run), and the folder is left as it was.
    let out = sandbag(t.path()).arg("resume").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("diverged") && err.contains("not to be continued"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("timeseries.csv")).unwrap(),
        series
    );
}

/// A VTK frame that cannot be written (here: a file named `vtk` where the folder goes; a full
/// disk alike) keeps the run so far and its checkpoint, and says how to go on.
#[test]
fn a_frame_that_cannot_be_written_keeps_the_run_so_far() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("v");
    let args = ["--quiet", "--set", "bed.thickness=0", "--vtk", "0.0001"];
    // A run's folder (`--force` clears only one), where a file now stands at `vtk`.
    sandbag(t.path())
        .args(["run", "--quiet", "--set", "bed.thickness=0", "--out"])
        .arg(&dir)
        .assert()
        .success();
    std::fs::write(dir.join("vtk"), "not a folder").unwrap();
    let out = sandbag(t.path())
        .arg("run")
        .args(args)
        .args(["--force", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("sandbag resume"), "{err}");
    assert!(dir.join("checkpoint.bin").is_file() && dir.join("timeseries.csv").is_file());
    assert_eq!(summary(&dir)["end_reason"], "interrupted");
    assert_eq!(
        std::fs::read_to_string(dir.join("vtk")).unwrap(),
        "not a folder"
    );
    std::fs::remove_file(dir.join("vtk")).unwrap();
    sandbag(t.path())
        .arg("resume")
        .arg(&dir)
        .arg("--quiet")
        .assert()
        .success();
    assert!(dir.join("vtk").join("run.pvd").is_file());
}

#[test]
fn a_bed_thinner_than_the_smallest_grain_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let out = sandbag(t.path())
        .args(["run", "--quiet", "--set", "bed.thickness=0.003", "--out"])
        .arg(t.path().join("thin"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bed.thickness = 0.003") && err.contains("particles.diameter_min"),
        "{err}"
    );
    assert!(!t.path().join("thin").exists());
}

/// `sandbag run ARGS` whole into `dir/whole`, and again into `dir/cut` stopped after 150
/// samples as Ctrl-C stops it (exit 130): the two folders.
fn whole_and_stopped(dir: &Path, args: &[&str]) -> (std::path::PathBuf, std::path::PathBuf) {
    let whole = dir.join("whole");
    sandbag(dir)
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success();
    let cut = dir.join("cut");
    let out = sandbag(dir)
        .env("SANDBAG_STOP_AFTER_SAMPLES", "150")
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (whole, cut)
}

/// `sandbag resume` of the stopped run `cut` ends with the time series of `whole`, byte for
/// byte.
fn resumes_to_the_bytes_of(dir: &Path, whole: &Path, cut: &Path) {
    sandbag(dir)
        .arg("resume")
        .arg(cut)
        .arg("--quiet")
        .assert()
        .success();
    assert_eq!(
        std::fs::read(whole.join("timeseries.csv")).unwrap(),
        std::fs::read(cut.join("timeseries.csv")).unwrap(),
        "resumed run differs from the uninterrupted one"
    );
}

#[test]
fn an_interrupted_run_resumes_to_the_same_bytes_and_bad_checkpoints_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    let args = [
        "--quiet",
        "--set",
        &from,
        "--set",
        "output.checkpoint_interval=0.0002",
    ];
    let (whole, cut) = whole_and_stopped(t.path(), &args);
    assert!(
        !whole.join("checkpoint.bin").exists(),
        "a finished run leaves no checkpoint"
    );
    let partial = std::fs::read_to_string(cut.join("timeseries.csv")).unwrap();
    assert_eq!(
        partial.lines().count(),
        151,
        "the samples so far are written"
    );
    assert!(cut.join("checkpoint.bin").is_file());
    let ck = std::fs::read(cut.join("checkpoint.bin")).unwrap();
    resumes_to_the_bytes_of(t.path(), &whole, &cut);

    // Corrupt, truncated and foreign checkpoints: a clear error, exit 2, no panic.
    let mut flipped = ck.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0xff;
    let cases: [(&str, Vec<u8>); 3] = [
        ("checksum mismatch", flipped),
        ("truncated", ck[..ck.len() / 2].to_vec()),
        (
            "not a sandbag checkpoint",
            b"hello, not a checkpoint".to_vec(),
        ),
    ];
    for (needle, bytes) in cases {
        std::fs::write(cut.join("checkpoint.bin"), bytes).unwrap();
        let out = sandbag(t.path()).arg("resume").arg(&cut).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{needle}: {err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{needle}: {err}"
        );
    }

    // A crafted checkpoint: valid checksum, but a pair index past the grains (the AVX-512
    // kernel gathers without bounds checks, so this must never reach it).
    let good = sandbag::run::checkpoint::decode(&ck).expect("the checkpoint is sound");
    let mut v = serde_json::to_value(&good).unwrap();
    let j = &mut v["drop"]["world"]["state"]["pairs"]["j"];
    assert!(j.as_array().is_some_and(|a| !a.is_empty()), "pairs listed");
    j[0] = serde_json::json!(4_000_000_000u32);
    let bad: sandbag::run::checkpoint::Checkpoint = serde_json::from_value(v).unwrap();
    sandbag::run::checkpoint::save(&cut.join("checkpoint.bin"), &bad).unwrap();
    let bytes = std::fs::read(cut.join("checkpoint.bin")).unwrap();
    assert!(
        sandbag::run::checkpoint::decode_unchecked(&bytes).is_ok(),
        "checksum valid"
    );
    let out = sandbag(t.path()).arg("resume").arg(&cut).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot be run")
            && err.contains("inconsistent neighbour list")
            && err.contains("4000000000")
            && !err.contains("panicked"),
        "{err}"
    );
}

/// A normal model that keeps a history per contact (Walton & Braun's largest overlap, in the
/// contacts' model slot): the checkpoint holds it, and a resumed run ends with the bytes of
/// the uninterrupted one.
#[test]
fn an_elastic_plastic_run_keeps_its_largest_overlaps_through_a_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    let args = [
        "--quiet",
        "--set",
        &from,
        "--set",
        "output.checkpoint_interval=0.0002",
        "--set",
        "material.normal_model=walton-braun",
        "--set",
        "material.plastic_restitution=0.6",
    ];
    let (whole, cut) = whole_and_stopped(t.path(), &args);
    let ck = std::fs::read(cut.join("checkpoint.bin")).unwrap();
    let v = serde_json::to_value(sandbag::run::checkpoint::decode(&ck).unwrap()).unwrap();
    let slots = v["drop"]["world"]["state"]["pairs"]["roll"]
        .as_array()
        .expect("the pairs' model slots are written")
        .clone();
    let kept = slots
        .iter()
        .filter(|s| s[0].as_f64().is_some_and(|x| x > 0.0))
        .count();
    assert!(kept > 0, "{} slots, none holding an overlap", slots.len());
    resumes_to_the_bytes_of(t.path(), &whole, &cut);
}

/// Checkpoints crafted with valid checksums against what the unchecked AVX-512 kernel and the
/// gather's threads rely on: rolling springs the law reads but the list lacks, a crossing slot
/// listed twice (two threads would write it), one that is a block's own entry. Each is refused
/// with exit 2 and a message, on both kernels. (The third bound, 3 m < 2^31 pairs in a block,
/// is checked too but needs 700 million pairs to craft; a state of another layout is refused
/// by name in `dem`'s `a_world_of_another_state_version_is_refused_by_name`.)
#[test]
fn crafted_checkpoints_with_valid_checksums_are_refused_on_both_kernels() {
    let t = tempfile::tempdir().unwrap();
    // 15 layers: 4335 grains, four blocks, so that pairs cross blocks.
    let from = format!(
        "bed.from={:?}",
        lattice_bed_of(t.path(), 15).to_str().unwrap()
    );
    let dir = t.path().join("cut");
    let out = sandbag(t.path())
        .env("SANDBAG_STOP_AFTER_SAMPLES", "2")
        .args(["run", "--quiet", "--set", &from, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ck = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    let good = sandbag::run::checkpoint::decode(&ck).expect("the checkpoint is sound");
    // The world alone through JSON (the drop's statistics hold NaNs, which JSON has not).
    let v = serde_json::to_value(&good.drop.world).unwrap();
    let cross = v["state"]["pairs"]["cross"].as_array().unwrap().clone();
    assert!(cross.len() > 2, "pairs cross blocks: {} slots", cross.len());
    type Craft = fn(&mut serde_json::Value, &[serde_json::Value]);
    let cases: [(&str, Craft, &[&str]); 3] = [
        (
            "rolling springs",
            |w, _| {
                w["state"]["config"]["models"]["rolling"] =
                    serde_json::json!({"Epsd2": {"mu_r": 0.05}})
            },
            &[
                "cannot be run",
                "0 rolling springs for",
                "the law keeps them",
            ],
        ),
        (
            "a slot twice",
            |w, c| w["state"]["pairs"]["cross"][1] = c[0].clone(),
            &["cannot be run", "is another grain's"],
        ),
        (
            "a block's own entry",
            |w, _| w["state"]["pairs"]["cross"][0] = serde_json::json!(0),
            &["cannot be run", "crossing slot 0 is another grain's"],
        ),
    ];
    for (what, craft, needles) in cases {
        let mut w = v.clone();
        craft(&mut w, &cross);
        let mut bad = good.clone();
        bad.drop.world = serde_json::from_value(w).unwrap();
        sandbag::run::checkpoint::save(&dir.join("checkpoint.bin"), &bad).unwrap();
        let bytes = std::fs::read(dir.join("checkpoint.bin")).unwrap();
        assert!(
            sandbag::run::checkpoint::decode_unchecked(&bytes).is_ok(),
            "{what}: checksum valid"
        );
        check_refused(t.path(), &dir, what, needles);
    }
}

/// `sandbag resume DIR` on the AVX-512 kernel (where the CPU has it) and the portable one:
/// exit 2, every needle in the message, no panic.
fn check_refused(cwd: &Path, dir: &Path, what: &str, needles: &[&str]) {
    for kernel in ["avx512", "portable"] {
        let out = sandbag(cwd)
            .env("DEM_KERNEL", kernel)
            .arg("resume")
            .arg(dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what} ({kernel}): {err}");
        for n in needles {
            assert!(err.contains(n), "{what} ({kernel}): no {n:?} in {err}");
        }
        assert!(!err.contains("panicked"), "{what} ({kernel}): {err}");
        eprintln!("{what} ({kernel}): {}", err.trim());
    }
}

/// The registry's other models run as a user asks for them: the Hooke spring-dashpot (its
/// damping calibrated to the restitution like Hertz's) and SJKR cohesion, each a drop that
/// ends with its peaks, and `sandbag show` names them.
#[test]
fn the_hooke_and_cohesion_models_run_through_the_cli() {
    let t = tempfile::tempdir().unwrap();
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    for (name, sets, shown) in [
        (
            "hooke",
            vec!["material.normal_model=\"hooke\""],
            "Hooke normal force, k_n = ",
        ),
        (
            "sjkr",
            vec!["material.cohesion_energy_density=2e5"],
            "SJKR cohesion, k_c = 2.0000e5 J/m^3",
        ),
        (
            "sjkr-named",
            vec![
                "material.cohesion_model=\"sjkr\"",
                "material.cohesion_energy_density=2e5",
            ],
            "SJKR cohesion, k_c = 2.0000e5 J/m^3",
        ),
    ] {
        let mut args = vec!["--set", &from, "--set", "run.duration=0.003"];
        for s in &sets {
            args.extend(["--set", s]);
        }
        let out = sandbag(t.path()).arg("show").args(&args).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains(shown),
            "{name}: {text}"
        );
        let dir = t.path().join(name);
        let out = sandbag(t.path())
            .arg("run")
            .arg("--quiet")
            .args(&args)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = summary(&dir);
        let peak = s["peak_bottom_force_N"].as_f64().unwrap();
        assert!(peak > 100.0 && peak.is_finite(), "{name}: peak {peak} N");
    }
}

/// An output path that is not a regular file is refused and left as it is, `--force` or not
/// (as root, an atomic write would otherwise put a regular file where a device or a pipe was).
#[test]
fn an_output_that_is_not_a_regular_file_is_refused_and_left_alone() {
    let t = tempfile::tempdir().unwrap();
    let fifo = t.path().join("pipe");
    if !std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        return;
    }
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    let out = sandbag(t.path())
        .args(["export-bed", "--set", &from, "--force", "--out"])
        .arg(&fifo)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("not a regular file") && !err.contains("panicked"),
        "{err}"
    );
    let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(!ft.is_file(), "the pipe was replaced by a file");
}

/// Every validation rule, through the CLI: (overrides, text the message must hold).
#[test]
fn bad_scenarios_are_refused_before_any_work_with_the_key_named() {
    let t = tempfile::tempdir().unwrap();
    let sets: &[(&str, &str)] = &[
        ("container.radius=0", "container.radius = 0"),
        ("container.radius=-0.1", "container.radius = -0.1"),
        ("container.height=0", "container.height"),
        ("particles.diameter_min=0", "particles.diameter_min"),
        ("particles.diameter_max=-1e-3", "particles.diameter_max"),
        (
            "particles.diameter_min=0.006",
            "must be <= particles.diameter_max",
        ),
        (
            "particles.diameter_max=0.2",
            "smaller than container.radius",
        ),
        ("material.young=0", "material.young"),
        ("material.poisson=0.5", "material.poisson = 0.5"),
        ("material.poisson=-1", "(-1, 0.5)"),
        ("material.density=-2650", "material.density"),
        ("material.restitution=0", "material.restitution = 0"),
        ("material.restitution=1.01", "(0, 1]"),
        ("material.friction=-0.1", "material.friction = -0.1"),
        ("material.wall_friction=-1", "material.wall_friction"),
        ("material.calibration_speed=0", "material.calibration_speed"),
        ("material.shear_form=\"sideways\"", "shear_form"),
        (
            "material.normal_model=\"spring\"",
            "material.normal_model = \"spring\": no such normal model (the models: ",
        ),
        (
            "material.cohesion_model=\"jkr\"",
            "material.cohesion_model = \"jkr\": no such cohesion model (the models: none, sjkr)",
        ),
        (
            "material.cohesion_model=\"sjkr\"",
            "material.cohesion_model = \"sjkr\": is set by material.cohesion_energy_density",
        ),
        (
            "material.hooke_stiffness=-1",
            "material.hooke_stiffness = -1",
        ),
        (
            "material.normal_model=\"hooke\";material.hooke_stiffness=1e9",
            "gives contacts shorter than 10 time steps",
        ),
        (
            "material.cohesion_energy_density=-1",
            "material.cohesion_energy_density = -1",
        ),
        ("material.cohesion_energy_density=1e12", "[0, 1e9] J/m^3"),
        ("bed.thickness=-0.01", "bed.thickness = -0.01"),
        ("bed.thickness=0.4", "below container.height"),
        ("bed.deposition_friction=-1", "bed.deposition_friction"),
        ("bed.generation_fraction=0.5", "bed.generation_fraction"),
        ("bed.count_fraction=0.9", "bed.count_fraction"),
        ("container.radius=20", "more than the"),
        ("projectile.mass=0", "projectile.mass = 0"),
        ("projectile.diameter=0.2", "smaller than the cylinder"),
        ("projectile.release_height=0", "projectile.release_height"),
        (
            "projectile.release_height=-0.3",
            "projectile.release_height",
        ),
        ("projectile.friction=-0.5", "projectile.friction"),
        ("run.alpha=0", "run.alpha = 0"),
        ("run.alpha=1.5", "stability limit"),
        ("run.skin=0", "run.skin"),
        ("run.duration=0", "run.duration"),
        ("run.max_overlap=2", "run.max_overlap"),
        ("output.sample_interval=1e-7", "must be >= the time step"),
        (
            "output.checkpoint_interval=-1",
            "output.checkpoint_interval",
        ),
        ("run.seed=-1", "run.seed"),
        ("run.threads=1.5", "run.threads"),
        ("bed.thikness=0.01", "did you mean `bed.thickness`"),
        ("thickness=0.01", "did you mean `bed.thickness`"),
        ("projectile.mass=[1, 2]", "projectile.mass"),
        // Values that would give a run that never ends, or nonsense.
        ("output.sample_interval=1e308", "must be at most"),
        ("output.sample_interval=0.002", "Ctrl-C"),
        ("output.cg_width=1e-300", "output.cg_width = 1e-300"),
        ("output.cg_width=1e-9", "a tenth of particles.diameter_min"),
        ("output.cg_width=1e-4", "a tenth of particles.diameter_min"),
        ("run.duration=100", "run.duration = 100"),
        ("projectile.mass=1e308", "projectile.mass = 1e308"),
        ("projectile.mass=1e-300", "density"),
        ("run.threads=100000", "run.threads = 100000"),
        (
            "projectile.release_height_reference=\"middle\"",
            "projectile.release_height_reference",
        ),
        ("bed.surface=\"mean\"", "bed.surface"),
    ];
    let mut n = 0;
    for (set, needle) in sets {
        // `;` joins several overrides in one case.
        let overrides: Vec<&str> = set.split(';').flat_map(|o| ["--set", o]).collect();
        let out = sandbag(t.path())
            .args(["run", "--quiet"])
            .args(&overrides)
            .current_dir(t.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(needle), "{set}: `{err}` lacks `{needle}`");
        assert!(!err.contains("panicked"), "{set}: {err}");
        n += 1;
    }
    // An unknown model is refused with the registry's list, whatever it holds.
    let out = sandbag(t.path())
        .args([
            "run",
            "--quiet",
            "--set",
            "material.normal_model=\"spring\"",
        ])
        .current_dir(t.path())
        .output()
        .unwrap();
    let listed = format!("(the models: {})", dem::Normal::KEYS.join(", "));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains(&listed),
        "{out:?} lacks {listed}"
    );
    // Scenario files: syntax errors with line and column, wrong types, unknown keys.
    let files: &[(&str, &str)] = &[
        ("[bed]\nthickness = = 0.01\n", "line 2"),
        ("[bed]\nthickness = \"thick\"\n", "bed.thickness"),
        (
            "[projectile]\nmas = 0.2\n",
            "did you mean `projectile.mass`",
        ),
        ("[bead]\nthickness = 0.01\n", "bead"),
        ("thickness = 0.01\n", "thickness"),
    ];
    for (k, (text, needle)) in files.iter().enumerate() {
        let f = t.path().join(format!("bad{k}.toml"));
        std::fs::write(&f, text).unwrap();
        let out = sandbag(t.path())
            .args(["run", "--quiet"])
            .arg(&f)
            .current_dir(t.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {err}");
        assert!(
            err.contains(needle) && err.contains(f.to_str().unwrap()),
            "{text}: `{err}` lacks `{needle}` or the path"
        );
        assert!(!err.contains("panicked"), "{text}: {err}");
        n += 1;
    }
    // An unreadable file: its path and the OS reason.
    let out = sandbag(t.path())
        .args(["run", "--quiet", "missing.toml"])
        .current_dir(t.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() == Some(2)
            && err.contains("missing.toml")
            && err.contains("No such file"),
        "{err}"
    );
    n += 1;
    assert!(n >= 30, "{n} cases");
    assert!(
        !t.path().join("runs").exists(),
        "refused input wrote a run folder"
    );
}

/// What a careless or hostile user meets: each case ends within its time limit with the
/// expected exit code and the key (or file) named, and writes nothing outside its folder.
#[test]
fn hostile_inputs_end_with_a_clear_error_and_nothing_lost() {
    use std::time::Duration;
    let t = tempfile::tempdir().unwrap();
    let cwd = t.path().join("cwd");
    std::fs::create_dir_all(&cwd).unwrap();
    let run = |args: &[&str]| {
        sandbag(&t.path().join("cache"))
            .args(args)
            .current_dir(&cwd)
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap()
    };
    let expect = |args: &[&str], code: i32, needle: &str| {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{err}` lacks `{needle}`");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    };
    // Never reaches the bed; too many threads; a centre release inside the bed.
    expect(
        &[
            "run",
            "--set",
            "run.gravity=0",
            "--set",
            "projectile.speed=0",
            "--set",
            "bed.thickness=0",
        ],
        2,
        "projectile.speed",
    );
    // No gravity and a bed to deposit: its grains would float where they were made.
    expect(
        &[
            "run",
            "--set",
            "run.gravity=0",
            "--set",
            "projectile.speed=1",
        ],
        2,
        "run.gravity = 0.0: must be > 0 for a bed to be deposited",
    );
    expect(&["--threads", "100000", "show"], 2, "--threads = 100000");
    expect(
        &[
            "run",
            "--set",
            "projectile.release_height_reference=\"centre\"",
            "--set",
            "projectile.release_height=0.01",
        ],
        2,
        "projectile's radius",
    );
    // Grains smaller than the scenario's sizes: the time step would be theirs' too long.
    let small = cwd.join("small.data");
    std::fs::write(
        &small,
        sandbag::setup::lammps::write(&[[0.0, 0.0, 0.0005]], &[1e-3], 2650.0, "1 mm"),
    )
    .unwrap();
    expect(
        &["run", "--set", "bed.from=\"small.data\"", "--out", "s"],
        2,
        "particles.diameter_min",
    );
    // export-bed does not overwrite a file without --force.
    std::fs::write(cwd.join("keep.data"), "mine").unwrap();
    expect(
        &[
            "export-bed",
            "--set",
            "bed.thickness=0",
            "--out",
            "keep.data",
        ],
        2,
        "--force",
    );
    assert_eq!(
        std::fs::read_to_string(cwd.join("keep.data")).unwrap(),
        "mine"
    );
    // Study files: a name that would write elsewhere, analysis keys out of range, a key given
    // twice.
    for (text, needle) in [
        (
            "name = \"../../x\"\n[sweep]\n\"bed.thickness\" = [0.0]\n",
            "name = \"../../x\"",
        ),
        (
            "name = \"a\\nrm -rf /\"\n[sweep]\n\"bed.thickness\" = [0.0]\n",
            "name =",
        ),
        (
            "[sweep]\n\"bed.thickness\" = [0.0]\n[analysis]\nband = nan\n",
            "analysis.band",
        ),
        (
            "[sweep]\n\"bed.thickness\" = [0.0]\n[analysis]\np0 = -5.0\n",
            "analysis.p0",
        ),
        (
            "[set]\n\"bed.thickness\" = 0.0\n[sweep]\n\"bed.thickness\" = [0.0]\n",
            "both fixed",
        ),
    ] {
        let f = cwd.join("s.toml");
        std::fs::write(&f, text).unwrap();
        expect(&["study", "s.toml", "--emit-slurm", "slurm"], 2, needle);
        expect(&["study", "s.toml", "--out", "st"], 2, needle);
    }
    // Nothing was written but what the cases made on purpose.
    let mut left: Vec<String> = std::fs::read_dir(&cwd)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["keep.data", "s.toml", "small.data"], "{left:?}");
    for e in std::fs::read_dir(t.path()).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            name == "cwd" || name == "cache",
            "{name:?} written beside cwd"
        );
    }
    // A closed stdout ends the command quietly.
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sandbag"))
        .args(["show", "--preset", "paper"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Two processes that need the same uncached bed on one cache (Slurm tasks on a shared file
/// system): one prepares it, the other waits for it, and both run on the same bits.
#[test]
fn two_processes_share_one_preparation_of_a_bed() {
    let t = tempfile::tempdir().unwrap();
    let spawn = |name: &str| {
        std::process::Command::new(assert_cmd::cargo::cargo_bin("sandbag"))
            .env("SANDBAG_CACHE", t.path().join("cache"))
            .args([
                "--threads",
                "1",
                "run",
                "--quiet",
                "--set",
                "container.radius=0.03",
                "--set",
                "bed.thickness=0.02",
                "--set",
                "projectile.diameter=0.01",
                "--set",
                "projectile.mass=0.005",
                "--set",
                "run.duration=0.002",
                "--out",
            ])
            .arg(t.path().join(name))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("a"), spawn("b"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let (ea, eb) = (
        String::from_utf8_lossy(&a.stderr).to_string(),
        String::from_utf8_lossy(&b.stderr).to_string(),
    );
    assert!(a.status.success() && b.status.success(), "{ea}\n{eb}");
    let prepared = [&ea, &eb]
        .iter()
        .filter(|e| e.contains("bed: preparing"))
        .count();
    assert_eq!(prepared, 1, "one preparation:\n{ea}\n---\n{eb}");
    assert!(
        ea.contains("waiting for pid") || eb.contains("waiting for pid"),
        "{ea}\n{eb}"
    );
    let ts = |n: &str| std::fs::read(t.path().join(n).join("timeseries.csv")).unwrap();
    assert_eq!(ts("a"), ts("b"), "the same bits");
    let left: Vec<_> = std::fs::read_dir(t.path().join("cache").join("beds"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".lock"))
        .collect();
    assert!(left.is_empty(), "locks left: {left:?}");
}

/// A run killed with SIGKILL leaves a folder that `sandbag resume` finishes.
#[test]
fn a_killed_run_resumes() {
    use std::time::{Duration, Instant};
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("k");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sandbag"))
        .env("SANDBAG_CACHE", t.path().join("cache"))
        .args([
            "run",
            "--quiet",
            "--set",
            "container.radius=0.02",
            "--set",
            "bed.thickness=0.01",
            "--set",
            "projectile.diameter=0.01",
            "--set",
            "projectile.mass=0.005",
            "--set",
            "output.checkpoint_interval=0.0005",
            "--set",
            "run.duration=0.05",
            "--set",
            "run.rest_speed=1e-9",
            "--out",
        ])
        .arg(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !dir.join("checkpoint.bin").exists() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        dir.join("checkpoint.bin").exists(),
        "no checkpoint within 120 s"
    );
    assert!(
        dir.join("scenario.toml").exists(),
        "the checkpoint without its scenario"
    );
    sandbag(&t.path().join("cache"))
        .args(["resume", "--quiet"])
        .arg(&dir)
        .timeout(Duration::from_secs(300))
        .assert()
        .success();
    assert!(summary(&dir)["peak_bottom_force_N"].as_f64().unwrap() > 0.0);
}

/// `bed.packing_fraction`: a small bed (1.5 cm in a 3 cm cylinder, ~500 grains) is deposited
/// to a target C0 within the tolerance, the search is cached, and a target beyond what
/// deposition can reach is refused (exit 2) with the range it can.
#[test]
fn a_bed_is_deposited_to_a_packing_fraction_or_refused_with_the_reachable_range() {
    let t = tempfile::tempdir().unwrap();
    let small = |target: &str| -> Vec<String> {
        [
            "container.radius=0.03",
            "projectile.diameter=0.02",
            "projectile.mass=0.02",
            "run.duration=0.002",
            "bed.thickness=0.015",
            "bed.packing_measure=\"global\"",
            &format!("bed.packing_fraction={target}"),
        ]
        .iter()
        .flat_map(|s| ["--set".to_string(), s.to_string()])
        .collect()
    };
    let dir = t.path().join("c053");
    let r = sandbag(t.path())
        .arg("run")
        .args(small("0.53"))
        .args(["--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    let s = summary(&dir);
    let c0 = s["packing_fraction_global"].as_f64().unwrap();
    assert!((c0 - 0.53).abs() <= 0.005, "C0 {c0}: {err}");
    let mu = s["deposition_friction"].as_f64().unwrap();
    assert!(mu > 0.0 && mu < 0.5, "the friction found: {mu}");
    assert!(
        err.contains("depositions)"),
        "the search says what it did: {err}"
    );
    // The search is cached: again, no deposition.
    let r = sandbag(t.path())
        .arg("run")
        .args(small("0.53"))
        .args(["--quiet", "--out"])
        .arg(t.path().join("again"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(!err.contains("packing: deposition friction"), "{err}");
    assert_eq!(
        summary(&t.path().join("again"))["packing_fraction_global"],
        s["packing_fraction_global"]
    );
    // Beyond reach: exit 2, the range named.
    let r = sandbag(t.path())
        .arg("run")
        .args(small("0.45"))
        .args(["--quiet", "--out"])
        .arg(t.path().join("c045"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "bed.packing_fraction = 0.45: outside what deposition can reach (global C0 from 0."
        ),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!t.path().join("c045/summary.json").exists());
    // Out of any packing: refused before any work.
    let r = sandbag(t.path())
        .arg("run")
        .args(small("0.9"))
        .args(["--quiet", "--out"])
        .arg(t.path().join("c09"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("bed.packing_fraction = 0.9"));
}

/// A projectile that bores through a deep bed, bounces off the plate and flies back up its
/// channel: the run ends once that is plainly over (`run.rebound_quiet_time`), with the same
/// peaks, crater and impact duration as the whole window, its time series a prefix of the
/// whole window's, and an interrupted run resumes to the same bytes.
#[test]
fn a_run_ends_when_the_rebound_is_over_with_the_whole_windows_results() {
    let t = tempfile::tempdir().unwrap();
    let from = format!(
        "bed.from={:?}",
        lattice_bed_of(t.path(), 12).to_str().unwrap()
    );
    let run = |name: &str, extra: &[&str], env: Option<(&str, &str)>| {
        let dir = t.path().join(name);
        let mut c = sandbag(t.path());
        if let Some((k, v)) = env {
            c.env(k, v);
        }
        let out = c
            .args(["run", "--quiet", "--set", &from])
            .args(extra.iter().flat_map(|e| ["--set", e]))
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        (dir, out)
    };
    let (whole, _) = run("whole", &["run.rebound_quiet_time=0"], None);
    let (short, out) = run("short", &[], None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (sw, ss) = (summary(&whole), summary(&short));
    assert!(
        sw["end_reason"]
            .as_str()
            .unwrap()
            .starts_with("run.duration"),
        "{sw}"
    );
    assert!(
        ss["end_reason"]
            .as_str()
            .unwrap()
            .starts_with("rebounded: moving up"),
        "{ss}"
    );
    for k in [
        "peaks",
        "peak_bottom_force_N",
        "crater_depth_m",
        "reached_plate",
        "contact_time_s",
    ] {
        assert_eq!(sw[k], ss[k], "{k}");
    }
    assert!(ss["steps"].as_u64().unwrap() < sw["steps"].as_u64().unwrap() * 9 / 10);
    let (a, b) = (
        std::fs::read_to_string(whole.join("timeseries.csv")).unwrap(),
        std::fs::read_to_string(short.join("timeseries.csv")).unwrap(),
    );
    assert!(
        a.starts_with(&b),
        "the shorter series is the start of the whole one"
    );
    let samples = |text: &str| sandbag::output::run_folder::read_timeseries(text).unwrap();
    assert_eq!(
        sandbag::study::analysis::impact_duration(&samples(&a), 0.1),
        sandbag::study::analysis::impact_duration(&samples(&b), 0.1)
    );
    // Interrupted within the quiet stretch (it begins at sample 3792 of 4005), resumed:
    // the same bytes as the run in one go.
    let (cut, out) = run("cut", &[], Some(("SANDBAG_STOP_AFTER_SAMPLES", "3900")));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    sandbag(t.path())
        .arg("resume")
        .arg(&cut)
        .arg("--quiet")
        .assert()
        .success();
    assert_eq!(
        std::fs::read_to_string(cut.join("timeseries.csv")).unwrap(),
        b
    );
    assert_eq!(summary(&cut)["end_reason"], ss["end_reason"]);
}

#[test]
fn repose_refuses_bad_counts_naming_them_and_writes_nothing() {
    let t = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (vec!["--realisations", "0"], "--realisations = 0"),
        (vec!["--grains", "5"], "--grains = 5"),
        (vec!["--set", "material.friction=-1"], "material.friction"),
    ] {
        let out = t.path().join("r");
        let r = sandbag(t.path())
            .arg("repose")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "nothing written for {args:?}");
    }
}

#[test]
fn a_small_heap_through_the_cli_writes_its_folder_with_an_angle() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("heap");
    let r = sandbag(t.path())
        .args([
            "--threads",
            "1",
            "repose",
            "--grains",
            "800",
            "--realisations",
            "1",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{text} {}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(text.contains("angle of repose"), "{text}");
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("repose.json")).unwrap()).unwrap();
    let a = rep["angle_deg"].as_f64().unwrap();
    assert!((10.0..35.0).contains(&a), "{a}");
    for f in [
        "heaps.csv",
        "profiles.csv",
        "heap_profile.png",
        "heap_profile.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn bench_and_calibrate_check_their_values_as_the_scenario_keys_they_stand_for() {
    let t = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (
            vec!["bench", "--thickness", "1e308"],
            "--thickness: bed.thickness = 1e308",
        ),
        (
            vec!["bench", "--thickness", "nan"],
            "--thickness: bed.thickness",
        ),
        (vec!["bench", "--thickness", "0"], "--thickness = 0.0"),
        (
            vec!["bench", "--threads-list", "5000"],
            "--threads-list = 5000",
        ),
        (
            vec!["bench", "--steps", "100000000000"],
            "--steps = 100000000000",
        ),
        (
            vec!["bench", "--rolling-friction", "2"],
            "material.rolling_friction = 2",
        ),
        (
            vec!["calibrate", "--speed", "1e-300"],
            "speed = 1e-300 is invalid",
        ),
        (
            vec!["calibrate", "--restitution", "2"],
            "restitution = 2.0 is invalid",
        ),
        (vec!["calibrate", "--alpha", "5"], "alpha = 5.0 is invalid"),
        (
            vec!["calibrate", "--diameter", "2"],
            "diameter = 2.0 is invalid",
        ),
    ] {
        let t0 = std::time::Instant::now();
        let r = sandbag(t.path()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected {needle:?} in {err}"
        );
        assert!(
            t0.elapsed().as_secs() < 5,
            "{args:?} took {:?}",
            t0.elapsed()
        );
    }
}

#[test]
fn a_run_on_a_bed_not_at_rest_says_so() {
    let t = tempfile::tempdir().unwrap();
    let run = |name: &str, sets: &[&str]| {
        let dir = t.path().join(name);
        let mut c = sandbag(t.path());
        c.args(["run", "--quiet", "--set", "bed.thickness=0.008"]);
        c.args([
            "--set",
            "container.radius=0.04",
            "--set",
            "run.duration=0.004",
        ]);
        for s in sets {
            c.args(["--set", s]);
        }
        let out = c.arg("--out").arg(&dir).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            String::from_utf8_lossy(&out.stdout).to_string(),
            summary(&dir),
        )
    };
    // Released 2 ms into its settling: the grains are still falling.
    let (text, s) = run("early", &["bed.max_settle_time=0.002"]);
    assert!(text.contains("NOT AT REST"), "{text}");
    assert_eq!(s["bed_at_rest"], serde_json::json!(false), "{s}");
    assert!(s["bed_energy_per_grain_J"].as_f64().unwrap() > 1e-9, "{s}");
    // Settled: at rest, and the line says what it was hit with.
    let (text, s) = run("settled", &[]);
    assert!(!text.contains("NOT AT REST"), "{text}");
    assert!(text.contains("when hit"), "{text}");
    assert_eq!(s["bed_at_rest"], serde_json::json!(true), "{s}");
}

/// `--force` clears what an earlier run wrote and says so; a folder that never held a run (its
/// `snapshots/` the user's) is refused, and files the user put beside a run's stay.
#[test]
fn force_removes_only_what_a_run_wrote() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("mine");
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    std::fs::write(dir.join("snapshots").join("notes.txt"), "mine").unwrap();
    let attempt = |extra: &[&str]| {
        sandbag(t.path())
            .args([
                "run",
                "--quiet",
                "--set",
                "bed.thickness=0",
                "--force",
                "--out",
            ])
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let run = |extra: &[&str]| {
        let out = attempt(extra);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let out = attempt(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("never held a run"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("snapshots").join("notes.txt")).unwrap(),
        "mine"
    );
    // A run in the folder, then the user's notes put back beside it.
    std::fs::remove_dir_all(&dir).unwrap();
    let err = run(&[]);
    assert!(!err.contains("removed"), "{err}");
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    std::fs::write(dir.join("snapshots").join("notes.txt"), "mine").unwrap();
    // Now the folder holds a run: a second --force removes that run's files and keeps the
    // user's; a run with a snapshot and VTK frames writes its record of them.
    let err = run(&["--snapshots", "peak", "--vtk", "0.005"]);
    assert!(
        err.contains("--force: removed the earlier run's scenario.toml"),
        "{err}"
    );
    let record = std::fs::read_to_string(dir.join(".sandbag-files")).unwrap();
    assert!(
        record.contains("vtk/run.pvd") && record.contains("snapshots/"),
        "{record}"
    );
    assert!(dir.join("vtk").join("run.pvd").is_file());
    let theirs = dir.join("vtk").join("mine.vtp");
    std::fs::write(&theirs, "mine too").unwrap();
    let err = run(&[]);
    assert!(err.contains("files under snapshots/, vtk/"), "{err}");
    assert!(err.contains("kept vtk/"), "{err}");
    assert_eq!(std::fs::read_to_string(&theirs).unwrap(), "mine too");
    assert_eq!(
        std::fs::read_to_string(dir.join("snapshots").join("notes.txt")).unwrap(),
        "mine"
    );
    let frames: Vec<String> = std::fs::read_dir(dir.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("frame_") || n.starts_with("snapshot_"))
        .collect();
    assert!(
        frames.is_empty(),
        "the earlier run's frames removed: {frames:?}"
    );
    assert!(dir.join("summary.json").exists());
    // A record that reaches outside the trees is not followed.
    let outside = t.path().join("precious.txt");
    std::fs::write(&outside, "keep").unwrap();
    std::fs::write(
        dir.join(".sandbag-files"),
        "../precious.txt\nvtk/../../precious.txt\n",
    )
    .unwrap();
    run(&[]);
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep");
    // A run folder of an older sandbag (no record) with trees: refused, nothing removed.
    std::fs::remove_file(dir.join(".sandbag-files")).unwrap();
    let out = attempt(&[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no record") && err.contains(".sandbag-files"),
        "{err}"
    );
    assert!(dir.join("summary.json").exists() && theirs.exists());
}

/// Send `signal` to a child once `after` has passed; the time it then took to end, and its
/// exit code and stderr.
fn signal_after(
    mut child: std::process::Child,
    after: std::time::Duration,
    signal: i32,
) -> (std::time::Duration, Option<i32>, String) {
    std::thread::sleep(after);
    assert!(
        child.try_wait().unwrap().is_none(),
        "still running when signalled"
    );
    // libc, not the `kill` program: a minimal Debian has none.
    // SAFETY: kill(2) on the pid of a child this test spawned and has not reaped.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let t0 = std::time::Instant::now();
    let out = child.wait_with_output().unwrap();
    (
        t0.elapsed(),
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// A run waiting for another process's preparation of its bed (a live pid holds the cache
/// entry's lock) ends within a second of SIGTERM or Ctrl-C, exit 130, with the next step.
#[test]
fn a_run_waiting_for_a_bed_lock_ends_on_a_signal() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    let sets = ["bed.thickness=0.006".to_string()];
    let (s, _) = sandbag::app::scenario(None, None, &sets).unwrap();
    let lock = sandbag::setup::cache::path_for(&cache, &s.bed_spec()).with_extension("lock");
    std::fs::create_dir_all(lock.parent().unwrap()).unwrap();
    for (name, signal) in [("TERM", libc::SIGTERM), ("INT", libc::SIGINT)] {
        // pid 1 of this host is alive: the lock is held, not stale.
        std::fs::write(&lock, format!("{} 1", sandbag::files::host())).unwrap();
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sandbag"))
            .env("SANDBAG_CACHE", &cache)
            .args(["run", "--quiet", "--set", &sets[0], "--out"])
            .arg(t.path().join(format!("r{name}")))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let (took, code, err) = signal_after(child, std::time::Duration::from_millis(1500), signal);
        assert!(took.as_secs_f64() < 1.0, "{name}: ended {took:?} after it");
        assert_eq!(code, Some(130), "{name}: {err}");
        assert!(err.contains("waiting for pid 1"), "{err}");
        assert!(err.contains("run the same command again"), "{err}");
        assert!(lock.exists(), "the other process's lock is left alone");
        assert!(
            !t.path().join(format!("r{name}")).exists(),
            "no empty folder"
        );
    }
}

/// The damping's calibration (seconds for grains of very different sizes) ends on SIGTERM.
#[test]
fn a_long_calibration_ends_on_a_signal() {
    let t = tempfile::tempdir().unwrap();
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sandbag"))
        .env("SANDBAG_CACHE", t.path())
        .args([
            "run",
            "--quiet",
            "--set",
            "bed.thickness=0",
            "--set",
            "particles.diameter_min=1e-5",
            "--set",
            "material.restitution=0.001",
            "--out",
        ])
        .arg(t.path().join("r"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (took, code, err) =
        signal_after(child, std::time::Duration::from_millis(1500), libc::SIGTERM);
    assert!(took.as_secs_f64() < 1.0, "ended {took:?} after SIGTERM");
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("run the same command again"), "{err}");
}

/// A LAMMPS data file must agree with itself and lie inside the container; each refusal names
/// bed.from and the line, and writes nothing.
#[test]
fn a_bed_file_that_disagrees_with_itself_is_refused_naming_the_line() {
    let t = tempfile::tempdir().unwrap();
    let pos: Vec<[f64; 3]> = (0..6)
        .map(|k| [0.01 * (k % 3) as f64, 0.01 * (k / 3) as f64, 2.3e-3])
        .collect();
    let good = sandbag::setup::lammps::write(&pos, &[4.5e-3; 6], 2650.0, "six");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "short",
            good.replace("6 atoms", "9 atoms"),
            "header says 9 atoms",
        ),
        ("cut", good[..good.trim_end().len() - 14].to_string(), "cut"),
        (
            "typed",
            good.replacen("\n4 1 ", "\n4 2 ", 1),
            "atom type `2`",
        ),
        (
            "high",
            good.replacen("2.300000000000e-3 0 0 0", "2.3 0 0 0", 1),
            "above the container's top",
        ),
    ];
    for (name, text, says) in cases {
        let file = t.path().join(format!("{name}.data"));
        std::fs::write(&file, text).unwrap();
        let dir = t.path().join(format!("run-{name}"));
        let out = sandbag(t.path())
            .args(["run", "--quiet", "--set"])
            .arg(format!("bed.from={:?}", file.to_str().unwrap()))
            .arg("--out")
            .arg(&dir)
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains("bed.from") && err.contains(says) && err.contains("line"),
            "{name}: {err}"
        );
        assert!(!dir.exists(), "{name}: nothing written");
    }
}

/// A relative bed.from is read against the file that names it (a scenario file, a study
/// file), as a study's base is, whatever folder the command runs from; the run records the
/// file's content, and a study reruns its cases once the file changes.
#[test]
fn a_bed_file_is_read_against_the_file_that_names_it_and_its_content_counts() {
    let t = tempfile::tempdir().unwrap();
    let files = t.path().join("files");
    std::fs::create_dir_all(&files).unwrap();
    let pos: Vec<[f64; 3]> = (0..4)
        .map(|k| [0.01 * (k % 2) as f64, 0.01 * (k / 2) as f64, 2.3e-3])
        .collect();
    let bed = files.join("bed.data");
    std::fs::write(
        &bed,
        sandbag::setup::lammps::write(&pos, &[4.5e-3; 4], 2650.0, "four"),
    )
    .unwrap();
    std::fs::write(
        files.join("scenario.toml"),
        "[bed]\nfrom = \"bed.data\"\n[run]\nduration = 0.003\n",
    )
    .unwrap();
    // Run from another folder: the scenario file's folder is where bed.data is looked for.
    let elsewhere = t.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    sandbag(t.path())
        .current_dir(&elsewhere)
        .args(["run", "--quiet", "../files/scenario.toml", "--out", "r"])
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .success();
    let toml = std::fs::read_to_string(elsewhere.join("r").join("scenario.toml")).unwrap();
    assert!(
        toml.contains(&format!("from = {:?}", bed.to_str().unwrap())),
        "{toml}"
    );
    let hash = summary(&elsewhere.join("r"))["bed_file_fnv1a"].clone();
    assert!(hash.is_string(), "{hash}");
    // A study file beside the bed, run from elsewhere.
    std::fs::write(
        files.join("study.toml"),
        "[set]\n\"bed.from\" = \"bed.data\"\n\"run.duration\" = 0.003\n[sweep]\n\"projectile.mass\" = [0.2, 0.3]\n",
    )
    .unwrap();
    let study = |expect: &str| {
        let out = sandbag(t.path())
            .current_dir(&elsewhere)
            .args(["study", "../files/study.toml", "--out", "st", "--quiet"])
            .timeout(std::time::Duration::from_secs(120))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{err}");
        assert!(err.contains(expect), "{expect:?} not in {err}");
        err
    };
    study("");
    let csv = std::fs::read_to_string(elsewhere.join("st").join("study.csv")).unwrap();
    // The same file again: nothing to run.
    let again = study("");
    assert!(!again.contains("running it again"), "{again}");
    // The file changed (one grain moved): both cases run again, and the result differs.
    let moved: Vec<[f64; 3]> = pos.iter().map(|p| [p[0] + 0.001, p[1], p[2]]).collect();
    std::fs::write(
        &bed,
        sandbag::setup::lammps::write(&moved, &[4.5e-3; 4], 2650.0, "four, moved"),
    )
    .unwrap();
    let rerun = study("has changed since it ran: running it again");
    assert_eq!(rerun.matches("running it again").count(), 2, "{rerun}");
    let csv2 = std::fs::read_to_string(elsewhere.join("st").join("study.csv")).unwrap();
    assert_ne!(csv, csv2, "the runs of the new file");
}

#[test]
fn a_snapshot_the_run_cannot_take_is_warned_of_and_the_others_written() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let out = sandbag(&t.path().join("cache"))
        .args(["run", "--quiet", "--set", "bed.thickness=0"])
        .args(["--snapshots", "peak,0.5", "--out"])
        .arg(&dir)
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // The bare plate's run ends a few ms after contact, long before 0.5 s.
    assert!(
        err.contains("warning: output.snapshots t=500.0000ms was not written: t = 0.5 s is after the run ended"),
        "{err}"
    );
    assert!(!err.contains("output.snapshots peak"), "{err}");
    assert!(dir.join("snapshots").join("peak.json").is_file());
    assert!(!dir.join("snapshots").join("t=500.0000ms.json").exists());
}

/// Every file under `root`, relative to it.
fn files_under(root: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(root).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

/// A file's name as docs/usage.md writes it: a run's folder as `cases/<id>/`, a snapshot's
/// label as `<label>`, a frame's time as `<ns>`, a study's name as `<name>`; the SVG twin of
/// a PNG as `.svg` after it.
fn as_documented(file: &str, study: &str) -> String {
    let mut f = file.to_string();
    if let Some(rest) = f.strip_prefix("cases/") {
        // A case's own files are a run folder's.
        f = rest.split_once('/').map_or(rest, |x| x.1).to_string();
    }
    for label in ["peak", "P_a", "P_b"] {
        f = f.replace(&format!("snapshots/{label}"), "snapshots/<label>");
        f = f.replace(&format!("snapshot_{label}"), "snapshot_<label>");
    }
    let t_label = |s: &str| -> String {
        // t_57_0000ms -> <label>
        let mut out = String::new();
        let mut rest = s;
        while let Some(i) = rest.find("t_") {
            let tail = &rest[i + 2..];
            let n = tail
                .find("ms")
                .filter(|&n| tail[..n].chars().all(|c| c.is_ascii_digit() || c == '_'));
            match n {
                Some(n) if n > 0 => {
                    out += &rest[..i];
                    out += "<label>";
                    rest = &tail[n + 2..];
                }
                _ => {
                    out += &rest[..i + 2];
                    rest = tail;
                }
            }
        }
        out + rest
    };
    f = t_label(&f);
    if let Some(i) = f.find("frame_") {
        let digits = f[i + 6..]
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .count();
        f.replace_range(i + 6..i + 6 + digits, "<ns>");
    }
    if let Some(fig) = f.strip_prefix(&format!("figures/{study}_")) {
        let (kind, ext) = fig.rsplit_once('.').unwrap();
        f = format!("figures/<name>_<figure>.{ext}#{kind}");
    }
    f
}

#[test]
fn every_file_a_run_or_study_writes_is_documented() {
    let t = tempfile::tempdir().unwrap();
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/usage.md"))
        .unwrap();
    let outputs = &docs[docs.find("## Outputs").unwrap()..];
    let outputs = &outputs[..outputs[3..].find("\n## ").map_or(outputs.len(), |i| i + 3)];
    let bed = lattice_bed(t.path());
    let from = format!("bed.from={:?}", bed.to_str().unwrap());
    let run = t.path().join("run");
    let out = sandbag(&t.path().join("cache"))
        .args(["run", "--quiet", "--set", &from])
        .args(["--set", "output.energy_budget=true"])
        .args(["--snapshots", "peak,P_b,0.057", "--vtk", "0.0005", "--out"])
        .arg(&run)
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let study_file = t.path().join("speeds.toml");
    std::fs::write(
        &study_file,
        format!(
            "name = \"speeds\"\nbase = \"paper\"\nrealisations = 2\n[set]\n\"bed.from\" = {:?}\n\"output.energy_budget\" = true\n[sweep]\n\"projectile.speed\" = [3.0, 5.0]\n",
            bed.to_str().unwrap()
        ),
    )
    .unwrap();
    let study = t.path().join("study");
    let out = sandbag(&t.path().join("cache"))
        .args(["study", "--quiet", "--out"])
        .arg(&study)
        .arg(&study_file)
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files = files_under(&run);
    assert!(files.len() > 30, "{files:?}");
    files.extend(files_under(&study));
    let mut missing = Vec::new();
    for f in &files {
        let d = as_documented(f, "speeds");
        // A figure's kind is named in its row.
        let (d, kind) = d
            .split_once('#')
            .map_or((d.as_str(), None), |(d, k)| (d, Some(k)));
        // A PNG's SVG twin is written `.svg` after it.
        let twin = d
            .strip_suffix(".svg")
            .is_some_and(|stem| outputs.contains(&format!("`{stem}.png`, `.svg`")));
        let kind_named = kind.is_none_or(|k| outputs.contains(&format!("`{k}`")));
        if !(outputs.contains(&format!("`{d}`")) || twin) || !kind_named {
            missing.push(format!("{f} (as {d}, {kind:?})"));
        }
    }
    assert!(
        missing.is_empty(),
        "not in docs/usage.md's Outputs: {missing:#?}"
    );
}

#[test]
fn show_lists_every_key_with_its_unit_as_python_and_the_docs_do() {
    let t = tempfile::tempdir().unwrap();
    let out = sandbag(t.path()).arg("show").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let mut section = String::new();
    let mut shown = Vec::new();
    for line in text.lines() {
        if let Some(s) = line.strip_prefix('[').and_then(|x| x.strip_suffix(']')) {
            section = s.to_string();
        } else if line.starts_with("# derived") {
            break;
        } else if section.is_empty() {
            continue;
        } else if let Some((k, rest)) = line.trim_start_matches("# ").split_once(" = ") {
            if k.contains(' ') || k.is_empty() {
                continue;
            }
            // Each with its meaning after it.
            assert!(rest.contains("  # "), "{line}");
            shown.push(format!("{section}.{k}"));
        }
    }
    let mut keys = sandbag::setup::scenario::Scenario::keys();
    keys.sort();
    shown.sort();
    assert_eq!(
        shown, keys,
        "sandbag show against the keys Python's keys() returns"
    );
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/keys.md"))
        .unwrap();
    let mut documented: Vec<String> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`').map(|x| x.0.to_string()))
        .collect();
    documented.sort();
    assert_eq!(documented, keys, "docs/keys.md");
    // A unit shown is one --set takes.
    assert!(text.contains("thickness = 0.02  # m: "), "{text}");
    let out = sandbag(t.path())
        .args(["show", "--set", "bed.thickness=8mm"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("thickness = 0.008  # m"));
    let out = sandbag(t.path())
        .args(["show", "--set", "bed.thickness=8 furlongs"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("bed.thickness = 8 furlongs: \"furlongs\" is not a unit of this key; expected a number in m, or with a unit: 8mm"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn resume_where_there_is_no_drop_to_continue_says_what_to_run() {
    let t = tempfile::tempdir().unwrap();
    let finished = t.path().join("bare");
    let out = sandbag(t.path())
        .args(["run", "--quiet", "--set", "bed.thickness=0", "--out"])
        .arg(&finished)
        .output()
        .unwrap();
    assert!(out.status.success());
    for (dir, what) in [
        (t.path().join("never"), "no such folder"),
        (finished.clone(), "the run there has finished"),
    ] {
        let out = sandbag(t.path()).arg("resume").arg(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(what) && err.contains("continues with the command that started it"),
            "{err}"
        );
    }
    // Nothing of the finished run was touched.
    assert!(finished.join("summary.json").is_file());
}

/// Opt-in (about 30 s: an 8 cm bed's preparation): with stderr a file, not a terminal, a long
/// run writes a progress line every 10 s, so that a log shows it going on.
#[test]
#[ignore]
fn a_run_logged_to_a_file_writes_progress_lines() {
    let t = tempfile::tempdir().unwrap();
    let out = sandbag(&t.path().join("cache"))
        .args(["run", "--set", "bed.thickness=0.08", "--out"])
        .arg(t.path().join("run"))
        .timeout(std::time::Duration::from_secs(600))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // The bed's preparation takes over 10 s: at least one line of it between the first and
    // the last.
    let progress = err
        .lines()
        .filter(|l| l.starts_with("bed: ") && l.contains(" KE/grain "))
        .count();
    assert!(progress >= 1, "{err}");
}

/// `output.energy_budget`: the run prints where the energy went and the residual, writes the
/// budget's columns and `energy_budget.png`, and its forces are those of the run without it,
/// bit for bit (the budget reads the dynamics, never steers them).
#[test]
fn the_energy_budget_closes_and_changes_no_force() {
    let t = tempfile::tempdir().unwrap();
    let bed = lattice_bed_of(t.path(), 3);
    let from = format!("bed.from={:?}", bed.to_str().unwrap());
    let run = |dir: &str, budget: bool| {
        let out_dir = t.path().join(dir);
        let out = sandbag(&t.path().join("cache"))
            .args(["--threads", "2", "run", "--quiet", "--set", &from])
            .args(["--set", &format!("output.energy_budget={budget}")])
            .arg("--out")
            .arg(&out_dir)
            .timeout(std::time::Duration::from_secs(300))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (out_dir, String::from_utf8_lossy(&out.stdout).to_string())
    };
    let (on, stdout) = run("on", true);
    let (off, plain) = run("off", false);
    assert!(
        stdout.contains("energy: ") && stdout.contains("residual"),
        "{stdout}"
    );
    assert!(!plain.contains("energy: "), "{plain}");
    let csv = std::fs::read_to_string(on.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    // 7 columns, the budget's 14, the projectile's motion's 8.
    assert_eq!(header.len(), 29, "{header:?}");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let plain_csv = std::fs::read_to_string(off.join("timeseries.csv")).unwrap();
    assert_eq!(plain_csv.lines().next().unwrap().split(',').count(), 15);
    // The same forces, trajectory and attitude, sample by sample.
    for (a, b) in csv.lines().zip(plain_csv.lines()).skip(1) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        assert_eq!(a[..7], b[..7]);
        assert_eq!(a[21..], b[7..]);
    }
    let e = &summary(&on)["energy_budget"];
    let f = |k: &str| e[k].as_f64().unwrap();
    let energy_in = f("energy_in_J");
    assert!((4.0..5.0).contains(&energy_in), "{e}");
    // Every sample's residual within 3 % of what came in (measured about 1 %).
    let worst = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(col("residual_J"))
                .unwrap()
                .parse::<f64>()
                .unwrap()
                .abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 0.03 * energy_in,
        "residual {worst} J of {energy_in} J"
    );
    assert!(
        (f("worst_residual") - worst / energy_in).abs() < 1e-6,
        "{e}"
    );
    let sum = f("damping") + f("friction") + f("rolling") + f("kinetic") + f("stored");
    let want = 1.0 + f("stiffening") + f("residual");
    assert!((sum - want).abs() < 1e-9, "{sum} against {want}: {e}");
    assert!(f("damping") > 0.0 && f("friction") > 0.0, "{e}");
    assert!(summary(&off).get("energy_budget").is_none());
    assert!(on.join("energy_budget.png").is_file() && on.join("energy_budget.svg").is_file());
    assert!(!off.join("energy_budget.png").exists());
}

/// The budget's ledger is in the checkpoint: a run stopped part way and resumed writes the
/// uninterrupted run's budget columns to the byte.
#[test]
fn an_interrupted_run_with_the_energy_budget_resumes_to_the_same_bytes() {
    let t = tempfile::tempdir().unwrap();
    let from = format!("bed.from={:?}", lattice_bed(t.path()).to_str().unwrap());
    let args = [
        "--quiet",
        "--set",
        &from,
        "--set",
        "output.energy_budget=true",
    ];
    let (whole, cut) = whole_and_stopped(t.path(), &args);
    sandbag(t.path())
        .arg("resume")
        .arg(&cut)
        .arg("--quiet")
        .assert()
        .success();
    let a = std::fs::read_to_string(whole.join("timeseries.csv")).unwrap();
    assert!(a.starts_with("time_s,") && a.lines().next().unwrap().contains("residual_J"));
    assert_eq!(
        a,
        std::fs::read_to_string(cut.join("timeseries.csv")).unwrap()
    );
    assert_eq!(
        summary(&whole)["energy_budget"],
        summary(&cut)["energy_budget"]
    );
}

/// `sandbag coverage` as a user runs it: the table in Markdown and as JSON; bad options named,
/// exit 2, nothing written; a FIFO or a malformed file given as the pool refused at once.
#[test]
fn coverage_prints_the_table_and_refuses_bad_options_naming_them() {
    let t = tempfile::tempdir().unwrap();
    let json = t.path().join("coverage.json");
    let out = sandbag(t.path())
        .args(["coverage", "--draws", "8", "--n", "3", "--json"])
        .arg(&json)
        .timeout(std::time::Duration::from_secs(300))
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("| statistic | interval: what it must hold |"),
        "{text}"
    );
    assert!(text.contains("t-calibrated bootstrap (used)"), "{text}");
    assert!(text.contains("Bonferroni"), "{text}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(j["draws"], 8);
    // 24 of the thickness and factor studies, 17 of the impact-laws study.
    assert_eq!(j["rows"].as_array().unwrap().len(), 41);
    assert!(
        text.contains("| exponent of d against D (matched D/d) |"),
        "{text}"
    );
    for (args, named) in [
        (vec!["--draws", "0"], "--draws = 0"),
        (vec!["--n", "1"], "--n = 1"),
        (
            vec!["--n", "3", "--pool", "/nonexistent/pool.csv"],
            "--pool = /nonexistent/pool.csv",
        ),
    ] {
        let out = sandbag(t.path())
            .arg("coverage")
            .args(&args)
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(named), "{args:?}: {err}");
    }
    let bad = t.path().join("bad.csv");
    std::fs::write(&bad, "quantity,thickness_m,case,value\nP_b_N,oops,0,1\n").unwrap();
    let out = sandbag(t.path())
        .args(["coverage", "--pool"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("line 2"),
        "{out:?}"
    );
    let fifo = t.path().join("pipe");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let out = sandbag(t.path())
            .args(["coverage", "--pool"])
            .arg(&fifo)
            .timeout(std::time::Duration::from_secs(30))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("regular file"),
            "{out:?}"
        );
    }
    assert!(!t.path().join("coverage.json.tmp").exists());
}
