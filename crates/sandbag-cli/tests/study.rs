//! Studies through the command line: a small thickness study run whole, killed and rerun,
//! interrupted and rerun, as Slurm array tasks and collected; the report in a real browser.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

fn sandbag(cache: &Path) -> Command {
    let mut c = Command::cargo_bin("sandbag").unwrap();
    c.env("SANDBAG_CACHE", cache);
    c
}

/// Three beds cut from one 1.5 cm bed in a 3 cm cylinder, a light projectile, short runs:
/// about a second of simulation in all.
const TINY: &str = r#"base = "paper"
[set]
"container.radius" = 0.03
"projectile.diameter" = 0.02
"projectile.mass" = 0.02
"run.duration" = 0.01
"bed.parent_thickness" = 0.015
[sweep]
"bed.thickness" = [0.0, 0.008, 0.015]
"#;

fn tiny(dir: &Path) -> PathBuf {
    let p = dir.join("tiny.toml");
    std::fs::write(&p, TINY).unwrap();
    p
}

/// `sandbag study STUDY --out OUT --quiet [extra...]`, run to its end.
fn study_run(cache: &Path, study: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    sandbag(cache)
        .arg("study")
        .arg(study)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("study.csv")).unwrap()
}

/// The uninterrupted study, run once per test binary.
fn reference() -> &'static (tempfile::TempDir, String) {
    static R: std::sync::OnceLock<(tempfile::TempDir, String)> = std::sync::OnceLock::new();
    R.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let study = tiny(t.path());
        let out = t.path().join("a");
        let r = study_run(&t.path().join("cache"), &study, &out, &[]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let c = csv(&out);
        (t, c)
    })
}

/// A study of two variants over two thicknesses: every case run, each variant against the
/// paper in the report and on stdout, the variant a column of study.csv.
#[test]
fn a_study_of_variants_ranks_them_against_the_paper() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("variants.toml");
    let text = TINY.replace("[0.0, 0.008, 0.015]", "[0.0, 0.008]")
        + "[[variants]]\nname = \"baseline\"\n[[variants]]\nname = \"from-centre\"\n\"projectile.release_height_reference\" = \"centre\"\n";
    std::fs::write(&p, text).unwrap();
    let out = t.path().join("v");
    let r = study_run(&t.path().join("cache"), &p, &out, &[]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        stdout.contains("What would reproduce the paper"),
        "{stdout}"
    );
    assert!(
        stdout.contains("baseline") && stdout.contains("from-centre"),
        "{stdout}"
    );
    let c = csv(&out);
    assert_eq!(c.lines().count(), 1 + 4, "{c}");
    assert!(
        c.lines().next().unwrap().contains("variant,bed.thickness"),
        "{c}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let sec = &html[html
        .find("What would reproduce the paper")
        .expect("the section")..];
    let sec = &sec[..sec.find("</table>").unwrap()];
    assert!(
        sec.contains("<td>baseline</td>") && sec.contains("<td>from-centre</td>"),
        "{sec}"
    );
    // Released 1 cm lower, the projectile reaches the bare plate sooner after its release.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    let contact = |v: &str| {
        runs.iter()
            .find(|r| r["values"][0][1] == format!("\"{v}\"") && r["bed_thickness_target_m"] == 0.0)
            .unwrap()["contact_time_s"]
            .as_f64()
            .unwrap()
    };
    assert!(contact("from-centre") < contact("baseline"));
    assert!(json["sensitivity"]["rows"].as_array().unwrap().len() == 2);
}

#[test]
fn a_study_writes_one_row_per_case_with_the_peaks_told_apart() {
    let (t, c) = reference();
    let out = t.path().join("a");
    let lines: Vec<&str> = c.lines().collect();
    assert_eq!(lines.len(), 4, "{c}");
    let head: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &head[..4],
        &["case", "realisation", "seed", "bed.thickness"]
    );
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let row = |k: usize| -> Vec<&str> { lines[k + 1].split(',').collect() };
    // The bare plate: P_a only (the projectile starts on it), no P_b.
    assert_eq!(row(0)[col("P_b_N")], "");
    let p0: f64 = row(0)[col("P_a_N")].parse().unwrap();
    let pmax: f64 = row(0)[col("max_peak_N")].parse().unwrap();
    assert_eq!(p0, pmax);
    // The beds cushion: the maximum peak well below P0.
    for k in 1..3 {
        let m: f64 = row(k)[col("max_peak_N")].parse().unwrap();
        assert!(m < 0.5 * p0, "case {k}: {m} vs P0 {p0}");
        assert!(
            !row(k)[col("P_b_N")].is_empty(),
            "case {k} has a stress-wave peak"
        );
    }
    // Every case is a complete run folder.
    for k in 0..3 {
        let d = out.join(format!("cases/case-{k:03}"));
        for f in [
            "scenario.toml",
            "timeseries.csv",
            "summary.json",
            "bottom_force.png",
        ] {
            assert!(d.join(f).exists(), "{}", d.join(f).display());
        }
        assert!(!d.join("checkpoint.bin").exists());
    }
    for f in [
        "study.json",
        "report.html",
        "figures/tiny_histories.svg",
        "figures/tiny_max_peak_and_lambda.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Self-contained: figures inline, nothing fetched.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.matches("<svg").count() >= 5);
    for bad in ["<script", "<link", "src=", "url("] {
        assert!(!html.contains(bad), "report.html holds {bad}");
    }
    // Not the paper's set-up: no comparison with the paper's numbers.
    assert!(!html.contains("13.46 kN"));
    // The figures first, the numbers after them and folded (every run's row is in study.csv).
    let first_figure = html.find("<figure>").expect("a figure");
    let runs = html
        .find("<details><summary>Every run: 3 rows")
        .expect("the runs folded");
    assert!(first_figure < runs, "a figure before the table of runs");
    // A file that opens at once and can be mailed: this study's is about 0.3 MB.
    assert!(
        html.len() < 1_000_000,
        "report.html is {} bytes",
        html.len()
    );
}

#[test]
fn a_study_killed_at_any_point_completes_on_rerun_to_the_same_study_csv() {
    let (_, want) = reference();
    for delay_ms in [300u64, 900] {
        let t = tempfile::tempdir().unwrap();
        let study = tiny(t.path());
        let out = t.path().join("b");
        let cache = t.path().join("cache");
        let bin = assert_cmd::cargo::cargo_bin("sandbag");
        let mut child = std::process::Command::new(&bin)
            .env("SANDBAG_CACHE", &cache)
            .arg("study")
            .arg(&study)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        // SIGKILL: no handler runs.
        let _ = child.kill();
        let _ = child.wait();
        let r = study_run(&cache, &study, &out, &[]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(r.status.success(), "{err}");
        assert_eq!(&csv(&out), want, "killed after {delay_ms} ms");
    }
}

#[test]
fn an_interrupted_study_exits_130_keeps_its_cases_and_continues() {
    let (_, want) = reference();
    let t = tempfile::tempdir().unwrap();
    let study = tiny(t.path());
    let out = t.path().join("c");
    let cache = t.path().join("cache");
    // As if Ctrl-C came during the case that first has 300 samples.
    let r = sandbag(&cache)
        .env("SANDBAG_STOP_AFTER_SAMPLES", "300")
        .arg("study")
        .arg(&study)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--jobs", "1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(130), "{err}");
    assert!(err.contains("rerun the same command"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let partial = (0..3).any(|k| {
        out.join(format!("cases/case-{k:03}/checkpoint.bin"))
            .exists()
    });
    assert!(partial, "a checkpoint of the running case is kept");
    let r = study_run(&cache, &study, &out, &[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(
        err.contains("already done") || err.contains("resume"),
        "{err}"
    );
    assert_eq!(&csv(&out), want);
}

#[test]
fn slurm_array_tasks_then_collect_give_the_same_study_csv() {
    let (_, want) = reference();
    let t = tempfile::tempdir().unwrap();
    let study = tiny(t.path());
    let dir = t.path().join("slurm");
    let cache = t.path().join("cache");
    sandbag(&cache)
        .arg("study")
        .arg(&study)
        .arg("--emit-slurm")
        .arg(&dir)
        .assert()
        .success();
    let script = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2"), "{script}");
    let command = script.lines().last().unwrap();
    assert!(
        command.contains("--case \"$SLURM_ARRAY_TASK_ID\""),
        "{command}"
    );
    // The tasks as Slurm would start them (in another order, to show it does not matter).
    for i in [2, 0, 1] {
        let r = std::process::Command::new("bash")
            .arg("-c")
            .arg(command)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .env("SANDBAG_CACHE", &cache)
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "task {i}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    assert!(
        !dir.join("study.csv").exists(),
        "tasks alone do not collect"
    );
    sandbag(&cache)
        .args(["study", "collect"])
        .arg(&dir)
        .assert()
        .success();
    assert_eq!(&csv(&dir), want);
}

#[test]
fn bad_studies_are_refused_with_the_key_named() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    let cases: &[(&str, &str)] = &[
        ("[sweep]\n\"bed.thicknes\" = [0.01]\n", "bed.thickness"),
        (
            "[sweep]\n\"bed.thickness\" = [0.01, -0.02]\n",
            "bed.thickness = -0.02",
        ),
        (
            "[sweep]\n\"bed.thickness\" = { from = 0.0, to = 0.02 }\n",
            "step",
        ),
        (
            "[set]\n\"material.poisson\" = 0.7\n[sweep]\n\"bed.thickness\" = [0.01]\n",
            "material.poisson",
        ),
        (
            "base = \"nosuch.toml\"\n[sweep]\n\"bed.thickness\" = [0.01]\n",
            "nosuch.toml",
        ),
        ("[sweep]\n\"bed.thickness\" = [0.01\n", "line 2"),
        ("[sweeps]\n\"bed.thickness\" = [0.01]\n", "sweeps"),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let p = t.path().join(format!("bad{k}.toml"));
        std::fs::write(&p, text).unwrap();
        let r = sandbag(&cache)
            .arg("study")
            .arg(&p)
            .arg("--out")
            .arg(t.path().join(format!("o{k}")))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(needle), "{text}: expected {needle:?} in {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            !t.path().join(format!("o{k}")).exists(),
            "nothing written for {text}"
        );
    }
    let r = sandbag(&cache).args(["study", "nosuch"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("thickness, friction, packing"));
    // The impact-laws study lists its cases and emits a job array like any other.
    let r = sandbag(&cache)
        .args(["study", "impact-laws", "--show"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{text}");
    assert!(
        text.contains("repose_heaps = 5") && text.contains("(--case 38)"),
        "{text}"
    );
    // What a study will deposit and cost, before it runs: the thickness study's runs are cut
    // from one 8 cm bed per realisation.
    let r = sandbag(&cache)
        .args(["study", "thickness", "--show"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        text.contains("# deposits 3 beds of H = 0.08 m")
            && text.contains("# cost (estimate at ")
            && text.contains("particle-steps/s per thread")
            && text.contains("): 63 runs"),
        "{text}"
    );
    let slurm = t.path().join("laws-slurm");
    let r = sandbag(&cache)
        .args(["study", "impact-laws", "--emit-slurm"])
        .arg(&slurm)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let script = std::fs::read_to_string(slurm.join("slurm.sh")).unwrap();
    // 17 cases (the grain-size series among them) x 3 beds.
    assert!(script.contains("--array=0-50"), "{script}");
    // So does the stiffness study: 7 variants x 5 moduli x 3 beds.
    let slurm = t.path().join("stiffness-slurm");
    let r = sandbag(&cache)
        .args(["study", "stiffness", "--emit-slurm"])
        .arg(&slurm)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let script = std::fs::read_to_string(slurm.join("slurm.sh")).unwrap();
    assert!(script.contains("--array=0-104"), "{script}");
    let study = std::fs::read_to_string(slurm.join("study.toml")).unwrap();
    assert!(study.contains("\"material.young\" = [5"), "{study}");
    let r = sandbag(&cache)
        .args(["study", "thickness", "--case", "63", "--out"])
        .arg(t.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--case = 63") && err.contains("63 runs"),
        "{err}"
    );
    // A run named by its folder: a name no run has is refused, naming the range.
    let r = sandbag(&cache)
        .args(["study", "thickness", "--case", "case-099-r7", "--out"])
        .arg(t.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--case = case-099-r7: no run of the study is named so")
            && err.contains("case-000 to case-020-r2"),
        "{err}"
    );
    let r = sandbag(&cache)
        .args(["study", "collect"])
        .arg(t.path())
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("study.toml"));
    // Another study into a folder that holds one: refused, the folder left as it was.
    let (rt, _) = reference();
    let a = rt.path().join("a");
    let before = std::fs::read(a.join("study.csv")).unwrap();
    let other = t.path().join("other.toml");
    std::fs::write(&other, TINY.replace("0.008", "0.009")).unwrap();
    let r = sandbag(&cache)
        .arg("study")
        .arg(&other)
        .arg("--out")
        .arg(&a)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("another study"));
    assert_eq!(std::fs::read(a.join("study.csv")).unwrap(), before);
}

#[test]
fn builtin_studies_list_their_cases() {
    let t = tempfile::tempdir().unwrap();
    // `sandbag study NAME --show` with these arguments after it: its standard output.
    let show = |name: &str, more: &[&str]| {
        let out = sandbag(t.path())
            .args(["study", name, "--show"])
            .args(more)
            .output()
            .unwrap();
        assert!(out.status.success(), "{name} {more:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let text = show("thickness", &[]);
    // 21 thicknesses on 3 bed realisations, the first round of "auto" (up to 9).
    assert_eq!(text.matches("# case").count(), 63, "{text}");
    assert!(text.contains("bed.thickness = 0.0175, realisation 2"));
    assert!(text.contains("realisations = 3"));
    assert!(text.contains("auto_realisations = true"));
    assert!(text.contains("max_realisations = 9"));
    let text = show("thickness", &["--realisations", "1"]);
    assert_eq!(text.matches("# case").count(), 21, "{text}");
    // A study of [[cases]] is shown without the [sweep] it does not have.
    let text = show("packing", &["--realisations", "1"]);
    assert_eq!(text.matches("# case").count(), 8, "{text}");
    assert!(
        text.contains("[[cases]]") && !text.contains("[sweep]"),
        "{text}"
    );
    // Three friction protocols of five frictions.
    let text = show("friction", &["--realisations", "1"]);
    assert_eq!(text.matches("# case").count(), 15, "{text}");
    assert!(text.contains("variant = \"frozen\", material.friction = 0.0"));
    // "auto" is refused by a job array, a word that is neither by the option.
    let d = t.path().join("slurm");
    let out = sandbag(t.path())
        .args(["study", "thickness", "--emit-slurm"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("realisations = \"auto\""));
    let out = sandbag(t.path())
        .args(["study", "thickness", "--show", "--realisations", "many"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--realisations many"));
    for name in ["friction", "packing"] {
        show(name, &[]);
    }
}

/// The report as a program reads it: one HTML page, self-contained (no script, no link, no
/// remote resource; the figures inline as SVG), a figure for each file of `figures/`, each
/// caption's PNG and SVG links to files that exist, the cases' table one row per case.
#[test]
fn the_report_is_one_self_contained_page_with_every_figure() {
    let (t, _) = reference();
    let dir = t.path().join("a");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let dom = tl::parse(&html, tl::ParserOptions::default()).expect("the page parses");
    let p = dom.parser();
    let tags = |sel: &str| -> Vec<&tl::HTMLTag> {
        dom.query_selector(sel)
            .map(|q| q.filter_map(|h| h.get(p)?.as_tag()).collect())
            .unwrap_or_default()
    };
    assert_eq!(tags("html").len(), 1);
    assert_eq!(tags("style").len(), 1, "its style inline");
    for banned in ["script", "link", "img", "iframe"] {
        assert!(tags(banned).is_empty(), "a <{banned}> in the report");
    }
    assert!(
        !html.contains("http://") || html.contains("xmlns"),
        "no remote resource"
    );
    let figures = tags("figure");
    assert_eq!(
        figures.len(),
        tags("svg").len(),
        "each figure an inline SVG"
    );
    let mut linked = std::collections::BTreeSet::new();
    for a in tags("a") {
        let href = a
            .attributes()
            .get("href")
            .flatten()
            .unwrap()
            .as_utf8_str()
            .to_string();
        assert!(!href.contains("://"), "remote link {href}");
        if let Some(id) = href.strip_prefix('#') {
            assert!(
                dom.get_element_by_id(id).is_some(),
                "link to a missing section {href}"
            );
            continue;
        }
        assert!(dir.join(&href).is_file(), "link to a missing file {href}");
        linked.insert(href);
    }
    let on_disk: std::collections::BTreeSet<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| format!("figures/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    assert!(!on_disk.is_empty());
    assert_eq!(
        linked, on_disk,
        "every figure file is in the page, and only those"
    );
    // The cases' table: a header row and one row per case.
    let table = tags("table")[0];
    let rows = table.query_selector(p, "tr").map_or(0, |q| q.count());
    assert_eq!(rows, 1 + 3, "the case table");
}

/// The report as a person sees it: headless Chromium renders the page from the file (no
/// network) to a PNG, which must show the figures (many non-white pixels). Opt-in (`cargo test
/// -- --ignored`): needs /usr/bin/chromium, which `.ci/run` installs.
#[test]
#[ignore = "needs Chromium (apt-get install chromium); .ci/run installs it"]
fn the_report_renders_in_a_real_browser() {
    let chromium = [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .into_iter()
    .find(|p| Path::new(p).exists())
    .expect("no Chromium: install the Debian package chromium");
    let (t, _) = reference();
    let report = t.path().join("a/report.html");
    let shot = t.path().join("report.png");
    let profile = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let r = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1400,2400",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", report.display()))
        .output()
        .unwrap();
    assert!(
        shot.exists(),
        "no screenshot after {:?}: {}",
        start.elapsed(),
        String::from_utf8_lossy(&r.stderr)
    );
    let decoder = png::Decoder::new(std::fs::File::open(&shot).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(info.width >= 1000 && info.height >= 2000, "{info:?}");
    let px = info.color_type.samples();
    let bytes = &buf[..info.buffer_size()];
    let dark = bytes
        .chunks(px)
        .filter(|p| p.iter().take(3).any(|&c| c < 200))
        .count();
    let colored = bytes
        .chunks(px)
        .filter(|p| p.len() >= 3 && (p[0] as i32 - p[2] as i32).abs() > 60)
        .count();
    let n = bytes.len() / px;
    // Text, axes and curves: a few % of the page dark; the red/blue curves coloured.
    assert!(dark * 100 > n, "{dark} dark pixels of {n}: a blank page?");
    assert!(colored > 500, "{colored} coloured pixels: no figure drawn?");
}

#[test]
fn a_seed_by_thickness_grid_is_analysed_on_the_means_over_realisations() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("seeds.toml");
    std::fs::write(
        &p,
        TINY.replace(
            "\"bed.thickness\" = [0.0, 0.008, 0.015]",
            "\"bed.thickness\" = [0.0, 0.008]\n\"run.seed\" = [1, 2]",
        ),
    )
    .unwrap();
    let out = t.path().join("s");
    let r = study_run(&t.path().join("cache"), &p, &out, &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(csv(&out).lines().count(), 5, "four cases");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let means = j["case_means"].as_array().unwrap();
    assert_eq!(means.len(), 2, "one row per thickness");
    let peak = |k: usize| j["runs"][k]["max_peak_N"].as_f64().unwrap();
    let m1 = means[1]["max_peak_N"].as_f64().unwrap();
    assert!((m1 - 0.5 * (peak(2) + peak(3))).abs() < 1e-9 * m1, "{m1}");
    // The two seeds give two beds, so two different peaks.
    assert_ne!(peak(2), peak(3));
    // The thickness analysis runs on the means (P0 from the H = 0 mean).
    assert_eq!(j["thickness"]["rows"].as_array().unwrap().len(), 2);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Each case over its bed realisations"));
}

/// Two bed realisations of two thicknesses: the per-case statistics of summary.csv are those
/// of the per-run rows of study.csv, and a run killed part way and rerun writes the same
/// bytes.
#[test]
fn realisations_are_summarised_per_case_and_resume_to_the_same_bytes() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("two.toml");
    std::fs::write(
        &p,
        format!(
            "realisations = 2\n{}",
            TINY.replace("[0.0, 0.008, 0.015]", "[0.008, 0.015]")
        ),
    )
    .unwrap();
    let a = t.path().join("a");
    let r = study_run(&t.path().join("cache-a"), &p, &a, &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let runs = csv(&a);
    let summary = std::fs::read_to_string(a.join("summary.csv")).unwrap();
    let table = |text: &str| -> (Vec<String>, Vec<Vec<String>>) {
        let mut l = text.lines();
        let head = l.next().unwrap().split(',').map(String::from).collect();
        (
            head,
            l.map(|x| x.split(',').map(String::from).collect())
                .collect(),
        )
    };
    let (rh, rows) = table(&runs);
    let (sh, cases) = table(&summary);
    assert_eq!((rows.len(), cases.len()), (4, 2), "{runs}\n{summary}");
    let rcol = |n: &str| rh.iter().position(|h| h == n).unwrap();
    let scol = |n: &str| sh.iter().position(|h| h == n).unwrap();
    // t(0.975, 1) = 12.7062 (NIST/SEMATECH table; docs/stats_reference.py).
    let t975 = 12.706_204_736_174_7;
    for (k, case) in cases.iter().enumerate() {
        let mine: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| r[rcol("case")] == k.to_string())
            .collect();
        assert_eq!(mine.len(), 2);
        assert_eq!(case[scol("runs")], "2");
        for m in [
            "max_peak_N",
            "crater_depth_m",
            "packing_fraction",
            "coordination",
        ] {
            let v: Vec<f64> = mine.iter().map(|r| r[rcol(m)].parse().unwrap()).collect();
            let mean = 0.5 * (v[0] + v[1]);
            let sd = (v[0] - v[1]).abs() / 2f64.sqrt();
            let h = t975 * sd / 2f64.sqrt();
            let got = |part: &str| -> f64 { case[scol(&format!("{m}_{part}"))].parse().unwrap() };
            // study.csv rounds each value to 7 digits (coordination to 4 decimals), by up to
            // eps: the mean moves by eps at most, the sd by 2 eps, the interval by 20 eps.
            let eps = if m == "coordination" {
                5e-5
            } else {
                5e-7 * mean.abs()
            } + 1e-12;
            let close = |x: f64, y: f64, n: f64| (x - y).abs() <= n * eps;
            assert!(
                close(got("mean"), mean, 1.5),
                "case {k} {m}: mean {} vs {mean}",
                got("mean")
            );
            assert!(
                close(got("sd"), sd, 2.5),
                "case {k} {m}: sd {} vs {sd}",
                got("sd")
            );
            // None of these can be negative: the interval is taken on the log scale,
            // mean x/ exp(h / mean).
            let f = (h / mean).exp();
            let slack = 20.0 * (1.0 + h / mean) * f;
            assert!(
                close(got("ci_low"), mean / f, slack),
                "case {k} {m}: ci_low"
            );
            assert!(
                close(got("ci_high"), mean * f, slack),
                "case {k} {m}: ci_high"
            );
            assert!(close(got("min"), v[0].min(v[1]), 1.5), "case {k} {m}: min");
            assert!(close(got("max"), v[0].max(v[1]), 1.5), "case {k} {m}: max");
        }
    }
    // Two realisations give two beds.
    assert_ne!(rows[0][rcol("max_peak_N")], rows[1][rcol("max_peak_N")]);
    assert_ne!(rows[0][rcol("seed")], rows[1][rcol("seed")]);
    // Killed part way (SIGKILL: no handler runs), then rerun: the same bytes.
    let bin = assert_cmd::cargo::cargo_bin("sandbag");
    let mut killed = 0;
    let mut b = PathBuf::new();
    let mut cache = PathBuf::new();
    for delay_ms in [150u64, 400, 800] {
        b = t.path().join(format!("b{delay_ms}"));
        cache = t.path().join(format!("cache-b{delay_ms}"));
        let mut child = std::process::Command::new(&bin)
            .env("SANDBAG_CACHE", &cache)
            .arg("study")
            .arg(&p)
            .arg("--out")
            .arg(&b)
            .arg("--quiet")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        if child.try_wait().unwrap().is_none() {
            killed += 1;
        }
        let _ = child.kill();
        let _ = child.wait();
        let r = study_run(&cache, &p, &b, &[]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        for f in ["study.csv", "summary.csv", "study.json"] {
            assert_eq!(
                std::fs::read(a.join(f)).unwrap(),
                std::fs::read(b.join(f)).unwrap(),
                "{f} after a kill at {delay_ms} ms and a rerun"
            );
        }
    }
    assert!(
        killed >= 2,
        "only {killed} of the kills hit a running study"
    );
    // More realisations later: the runs done are kept, one more per case runs.
    let r = study_run(&cache, &p, &b, &["--realisations", "3"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("4 of 6 runs already done"), "{err}");
    assert_eq!(csv(&b).lines().count(), 7);
}

/// A study holds its folder: a second study into it while the first runs is refused, naming
/// the holder, and nothing of the folder changes.
#[test]
fn a_study_folder_held_by_another_process_is_refused_naming_it() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("tiny.toml");
    std::fs::write(&p, TINY).unwrap();
    let out = t.path().join("s");
    let r = study_run(&t.path().join("cache"), &p, &out, &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let before = std::fs::read(out.join("study.csv")).unwrap();
    // A live process (this test) holds the folder's lock.
    std::fs::write(out.join(".sandbag.lock"), std::process::id().to_string()).unwrap();
    let r = study_run(&t.path().join("cache"), &p, &out, &[]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!("another sandbag (pid {})", std::process::id())),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("study.csv")).unwrap(), before);
}

/// A variant's name with a quote, a comma and a line break stays one CSV field of
/// study.csv and summary.csv (RFC 4180 quoting).
#[test]
fn variant_names_are_quoted_as_csv() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("names.toml");
    std::fs::write(
        &p,
        "base = \"paper\"\n[set]\n\"bed.thickness\" = 0.0\n[[variants]]\nname = 'a \"b\",c'\n[[variants]]\nname = \"two\\nlines\"\n\"projectile.mass\" = 0.2\n",
    )
    .unwrap();
    let out = study_run(t.path(), &p, &t.path().join("st"), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in ["study.csv", "summary.csv"] {
        let csv = std::fs::read_to_string(t.path().join("st").join(file)).unwrap();
        assert!(csv.contains(",\"a \"\"b\"\",c\","), "{file}: {csv}");
        assert!(csv.contains(",\"two\nlines\","), "{file}: {csv}");
    }
}

#[test]
fn study_collect_has_help_of_its_own() {
    let t = tempfile::tempdir().unwrap();
    let r = sandbag(t.path())
        .args(["study", "collect", "--help"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{text}");
    assert!(
        text.contains("Usage: sandbag study collect") && text.contains("<DIR>"),
        "{text}"
    );
    assert!(
        !text.contains("--emit-slurm"),
        "study's options are not collect's: {text}"
    );
    let r = sandbag(t.path()).arg("study").output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("give a study"));
}

/// A stiffness study of one's own, as a user writes it: Young's modulus swept over three
/// values with a bare plate, a bed and an early-stage variant, in a 3 cm cylinder. Collected, it
/// is read as a stiffness study: `stiffness.csv`, each bed's table in `study.json` with the
/// exponent of P0 against E (Hertz: 2/5 within 1 %), the statement of what softening changes,
/// and the report's section.
#[test]
fn a_stiffness_study_of_ones_own() {
    let t = tempfile::tempdir().unwrap();
    let study = t.path().join("stiff.toml");
    std::fs::write(
        &study,
        r#"base = "paper"
realisations = 2
[set]
"container.radius" = 0.03
"projectile.diameter" = 0.02
"projectile.mass" = 0.02
"run.duration" = 0.012
[sweep]
"material.young" = [5.0e9, 1.5e10, 4.5e10]
[[variants]]
name = "bare"
"bed.thickness" = 0.0
[[variants]]
name = "bed"
"bed.thickness" = 0.012
[[variants]]
name = "early"
"bed.thickness" = 0.012
"projectile.speed" = 2.0
"projectile.release_height" = 0.001
"run.duration" = 0.003
"#,
    )
    .unwrap();
    let out = t.path().join("s");
    let r = study_run(&t.path().join("cache"), &study, &out, &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        text.contains("On the 1 cm bed, softening from 45 to 5 GPa changes"),
        "{text}"
    );
    let csv = std::fs::read_to_string(out.join("stiffness.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 9, "{csv}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let x = &json["stiffness"];
    let p0 = x["p0_exponent"]["estimate"].as_f64().unwrap();
    assert!((p0 - 0.4).abs() < 0.004, "P0 ~ E^{p0}");
    assert_eq!(x["beds"].as_array().unwrap().len(), 1);
    assert_eq!(x["early"].as_array().unwrap().len(), 6, "{x}");
    assert!(x["early"][0]["arrival"]["mean"].as_f64().unwrap() > 0.0);
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("What the softened stiffness changes"));
}
