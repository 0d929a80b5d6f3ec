//! The study folder: `study.toml`, `cases/case-NNN/` (each a run folder), and what is
//! collected from them (`collect`) and written beside them (`write_outputs`: study.csv,
//! study.json, the report).

use crate::output::run_folder::{Summary, read_summary};
use crate::setup::scenario::Scenario;
use crate::study::result::StudyResult;
use crate::study::spec::{Case, StudySpec};
use std::path::{Path, PathBuf};

/// Where a run of a study in `out` keeps its run folder: `cases/case-NNN` for the first
/// realisation of case NNN, `cases/case-NNN-rK` for realisation K >= 1 (so that a study given
/// more realisations keeps the runs it has).
pub fn case_dir(out: &Path, c: &Case) -> PathBuf {
    out.join("cases").join(c.id())
}

/// The study file copied into the study folder (what `collect` and a rerun read).
pub const STUDY_FILE: &str = "study.toml";

/// A case's state on disk.
#[derive(Debug)]
pub enum CaseState {
    /// Finished: its summary.json.
    Done(Box<Summary>),
    /// Finished, but from a `bed.from` file whose content has changed since (or was not
    /// recorded): to be run again. The reason.
    Stale(String),
    /// Stopped part way with a checkpoint to continue from.
    Partial,
    /// Not started, or nothing usable left.
    Fresh,
}

/// The state of the case of scenario `expect` in `dir`. A finished run of another scenario
/// there (one forced into the case folder by hand: `run --force --out cases/case-003`) is not
/// the case's: stale, run again, never taken for it.
pub fn case_state(dir: &Path, expect: &Scenario) -> CaseState {
    if let Some(s) = read_summary(dir)
        && !s.interrupted()
    {
        if let Some(why) = foreign_run(dir, expect) {
            return CaseState::Stale(why);
        }
        // The run is of `expect` (above): its bed file is `expect`'s.
        if let Some(why) = stale_bed_file(expect, &s) {
            return CaseState::Stale(why);
        }
        return CaseState::Done(Box::new(s));
    }
    if dir.join("checkpoint.bin").exists() {
        CaseState::Partial
    } else {
        CaseState::Fresh
    }
}

/// Why the run in `dir` is not of the scenario `expect`, if it is not: its scenario.toml read
/// over the defaults (a folder of an older sandbag lacks the newer keys, which are then the
/// defaults, as when it ran) differs from the case's.
fn foreign_run(dir: &Path, expect: &Scenario) -> Option<String> {
    let p = dir.join("scenario.toml");
    let text = crate::files::read_input_text(&p, crate::files::MAX_TEXT_INPUT_BYTES);
    let ran = text
        .ok()
        .and_then(|t| Scenario::from_toml(&t, &Scenario::default()).ok());
    match ran {
        Some(r) if r.to_toml() == expect.to_toml() => None,
        Some(_) => Some("the run there is of another scenario than the case's (its scenario.toml differs): not taken for the case".into()),
        None => Some("the run there has no readable scenario.toml: not taken for the case".into()),
    }
}

/// Why the finished run of `scenario` (summary `s`) no longer stands for it, if it does not:
/// its `bed.from` file's content differs from what the run read.
fn stale_bed_file(scenario: &Scenario, s: &Summary) -> Option<String> {
    let from = &scenario.bed.from;
    if from.is_empty() {
        return None;
    }
    let now = crate::setup::lammps::content_hash(Path::new(from));
    match (&s.bed_file_fnv1a, now) {
        (Some(then), Ok(now)) if *then == now => None,
        (Some(_), Ok(_)) => Some(format!("bed.from {from:?} has changed since it ran")),
        (None, Ok(_)) => Some(format!(
            "ran before sandbag recorded the content of bed.from {from:?}"
        )),
        (_, Err(e)) => Some(format!("bed.from {from:?}: {e}")),
    }
}

/// Copy `spec` into the study folder as `study.toml`, self-contained: a base scenario file is
/// copied beside it as `base.toml`. Returns the copy's spec.
pub fn store_spec(out: &Path, spec: &StudySpec, base_dir: &Path) -> crate::Result<StudySpec> {
    let mut copy = spec.clone();
    if !crate::setup::scenario::PRESETS.contains(&spec.base.as_str()) {
        let base = base_dir.join(&spec.base);
        let s = Scenario::preset_or_file(&base.to_string_lossy())
            .map_err(|e| crate::Error::Study(e.to_string()))?;
        let text = format!(
            "# base scenario of study {:?}, copied from {}\n{}",
            spec.name,
            base.display(),
            s.to_toml()
        );
        let p = out.join("base.toml");
        crate::files::write_atomic(&p, text.as_bytes()).map_err(crate::Error::io(&p))?;
        copy.base = "base.toml".into();
    }
    let p = out.join(STUDY_FILE);
    crate::files::write_atomic(&p, copy.to_toml().as_bytes()).map_err(crate::Error::io(&p))?;
    Ok(copy)
}

/// The study stored in `out` (by `store_spec`) and its cases.
pub fn load_stored(out: &Path) -> crate::Result<(StudySpec, Vec<Case>)> {
    let p = out.join(STUDY_FILE);
    let text = crate::files::read_input_text(&p, crate::files::MAX_TEXT_INPUT_BYTES)
        .map_err(|e| crate::Error::Study(format!("{}: {e} (not a study folder?)", p.display())))?;
    let spec = StudySpec::from_toml(&text)
        .map_err(|e| crate::Error::Study(format!("{}: {e}", p.display())))?;
    let cases = spec.expand(out)?;
    Ok((spec, cases))
}

/// Whether two expansions are the same study (same cases, same scenarios).
pub fn same_cases(a: &[Case], b: &[Case]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.values == y.values && x.scenario == y.scenario)
}

/// Read every finished case of the study in `out`.
pub fn collect(out: &Path) -> crate::Result<StudyResult> {
    let (spec, cases) = load_stored(out)?;
    // realisations = "auto": whatever rounds ran; a realisation past the first round's that
    // no round asked for is not missing.
    let cases = if spec.auto_realisations {
        let points = cases.iter().map(|c| c.point + 1).max().unwrap_or(0);
        spec.expand_counts(out, &vec![spec.max_realisations; points])?
    } else {
        cases
    };
    let mut rows = Vec::new();
    let mut histories = Vec::new();
    let mut missing = Vec::new();
    let mut snaps = Vec::new();
    let mut case_dirs = Vec::new();
    let mut scenarios = Vec::new();
    for c in &cases {
        let dir = case_dir(out, c);
        let CaseState::Done(summary) = case_state(&dir, &c.scenario) else {
            if !(spec.auto_realisations && c.realisation >= spec.realisations && !dir.exists()) {
                missing.push(c.index);
            }
            continue;
        };
        snaps.push(crate::output::snapshots::read_snaps(&dir));
        case_dirs.push(dir.clone());
        let ts = dir.join("timeseries.csv");
        let text = std::fs::read_to_string(&ts).map_err(crate::Error::io(&ts))?;
        let samples = crate::output::run_folder::read_timeseries(&text)
            .map_err(|e| crate::Error::Study(format!("{}: {e}", ts.display())))?;
        let values = c
            .values
            .iter()
            .map(|(k, v)| (k.clone(), v.to_string()))
            .collect();
        let mut keys = spec.analysis.clone();
        if let Some(f) = c.force {
            keys.force = f;
        }
        let mut row = crate::study::analysis::CaseMetrics::new(
            c.point,
            values,
            &c.scenario,
            &summary,
            &samples,
            &keys,
        );
        row.realisation = c.realisation;
        rows.push(row);
        histories.push(samples);
        scenarios.push(c.scenario.clone());
    }
    Ok(StudyResult {
        name: spec.name.clone(),
        study_toml: spec.to_toml(),
        scenario_toml: cases
            .first()
            .map_or(String::new(), |c| c.scenario.to_toml()),
        rows,
        histories,
        keys: spec.analysis.clone(),
        missing,
        snaps,
        case_dirs,
        realisations: spec.realisations,
        scenarios,
        repose: crate::output::repose::read(&out.join(REPOSE_DIR)).ok(),
    })
}

/// The folder of a study's heaps (`analysis.repose_heaps`).
pub const REPOSE_DIR: &str = "repose";

/// Pour the study's heaps (`analysis.repose_heaps`, of the first case's grains) into
/// `out/repose/` unless they are there; `jobs` at a time.
pub fn ensure_repose(
    out: &Path,
    jobs: usize,
    stop: &(dyn Fn() -> bool + Sync),
    say: &(dyn Fn(&str) + Sync),
) -> crate::Result<()> {
    let (spec, cases) = load_stored(out)?;
    let n = spec.analysis.repose_heaps;
    let dir = out.join(REPOSE_DIR);
    if n == 0 || dir.join("repose.json").exists() {
        return Ok(());
    }
    let Some(c) = cases.first() else {
        return Ok(());
    };
    say(&format!(
        "repose: pouring {n} heaps of {} grains ({})",
        crate::run::heap::HeapSpec::default().grains,
        crate::run::heap::material_text(&c.scenario)
    ));
    let r = crate::run::heap::repose(
        &c.scenario,
        n,
        crate::run::heap::HeapSpec::default().grains,
        jobs.min(n),
        stop,
        &|h| {
            say(&format!(
                "repose: heap seed {}: {:.2} deg ({:.0} s)",
                h.seed, h.shape.angle_deg, h.wall_s
            ))
        },
    )?;
    crate::output::repose::write(&dir, &r)?;
    say(&format!("repose: angle of repose {}", r.angle_text()));
    Ok(())
}

/// `study.csv` (one row per run), `summary.csv` (one row per case, its statistics over the
/// realisations), `study.json` (both, the analysis with its intervals and the comparison with
/// the paper), the figures and `report.html` of a collected study.
pub fn write_outputs(
    out: &Path,
    r: &StudyResult,
    total_wall_s: Option<f64>,
) -> crate::Result<PathBuf> {
    let csv = crate::study::analysis::study_csv(&r.rows);
    let p = out.join("study.csv");
    crate::files::write_atomic(&p, csv.as_bytes()).map_err(crate::Error::io(&p))?;
    let summaries = r.summaries();
    let p = out.join("summary.csv");
    crate::files::write_atomic(
        &p,
        crate::study::summary::summary_csv(&summaries).as_bytes(),
    )
    .map_err(crate::Error::io(&p))?;
    // Each analysis once: their bootstraps are the costly part of a collect.
    let impact_laws = r.impact_laws();
    let stiffness = r.stiffness();
    let json = serde_json::json!({
        "name": r.name,
        "realisations": r.realisations,
        "runs": r.rows,
        "cases": summaries,
        "missing": r.missing,
        "P0_N": r.p0(),
        "thickness": r.thickness(),
        "thickness_intervals": r.thickness_uncertainty(),
        "sensitivity": crate::study::sensitivity::of(r),
        "impact_laws": impact_laws,
        "stiffness": stiffness,
        "case_means": r.means(),
        "comparison_with_paper": crate::study::report::comparisons(std::slice::from_ref(r)),
    });
    if let Some(x) = &impact_laws {
        let p = out.join("impact_laws.csv");
        crate::files::write_atomic(&p, crate::study::impact_laws::cases_csv(x).as_bytes())
            .map_err(crate::Error::io(&p))?;
    }
    if let Some(x) = &stiffness {
        let p = out.join("stiffness.csv");
        crate::files::write_atomic(&p, crate::study::stiffness::cases_csv(x).as_bytes())
            .map_err(crate::Error::io(&p))?;
    }
    let p = out.join("study.json");
    crate::files::write_atomic(
        &p,
        serde_json::to_string_pretty(&json)
            .expect("serialises")
            .as_bytes(),
    )
    .map_err(crate::Error::io(&p))?;
    crate::study::report::write_report(
        out,
        &format!("sandbag study {}", r.name),
        std::slice::from_ref(r),
        &[],
        total_wall_s,
    )
}
