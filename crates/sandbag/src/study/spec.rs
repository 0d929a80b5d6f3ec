//! Studies (paper §3-4): a base scenario, fixed overrides and a sweep over scenario keys,
//! expanded into cases; the built-in studies of the paper; the study folder's layout.
//!
//! ```toml
//! base = "paper"                      # a preset name or a scenario file
//! [set]                               # fixed overrides, as with --set
//! "run.seed" = 7
//! [sweep]                             # one case per value (several keys: the full grid)
//! "bed.thickness" = [0.0, 0.004, 0.008]
//! "material.friction" = { from = 0.1, to = 0.5, step = 0.2 }
//! ```

use crate::setup::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Name for titles and folders (default: the file's stem or the built-in's name).
    #[serde(default)]
    pub name: String,
    /// A preset name or a scenario file (relative to the study file).
    #[serde(default = "default_base")]
    pub base: String,
    /// Fixed overrides, dotted keys.
    #[serde(default)]
    pub set: toml::Table,
    /// Swept keys: a list of values, or a range `{ from, to, step }` / `{ from, to, count }`.
    #[serde(default)]
    pub sweep: toml::Table,
    /// Instead of a sweep: an explicit list of cases, each a table of dotted keys.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<toml::Table>,
    #[serde(default)]
    pub analysis: AnalysisKeys,
}

fn default_base() -> String {
    "paper".into()
}

/// Settings of the study's analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisKeys {
    /// Peak bottom force with no bed (N), for lambda; 0: from the study's H = 0 case.
    pub p0: f64,
    /// Critical thickness: the smallest H beyond which every maximum peak stays within
    /// `band` x P0 of the plateau (the median maximum peak of the thicker half of the beds).
    pub band: f64,
    /// Impact duration: the span in which the bottom force stays above its value before the
    /// impact by more than this fraction of its rise to the maximum.
    pub duration_fraction: f64,
}

impl Default for AnalysisKeys {
    fn default() -> Self {
        Self {
            p0: 0.0,
            band: 0.05,
            duration_fraction: 0.1,
        }
    }
}

/// The most cases a study may have (a typo in a range should not start a million runs).
pub const MAX_CASES: usize = 10_000;

/// One case of a study: its index, the swept values, and the resolved scenario.
#[derive(Debug, Clone)]
pub struct Case {
    pub index: usize,
    pub values: Vec<(String, toml::Value)>,
    pub scenario: Scenario,
}

impl Case {
    /// "bed.thickness = 0.008, material.friction = 0.5"
    pub fn label(&self) -> String {
        self.values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The built-in studies of the paper.
pub const BUILTINS: [&str; 4] = ["thickness", "friction", "packing", "chains"];

/// §5, Figs. 13-16: contact snapshots at the bottom-force peak of H = 3, 5, 7 cm beds (and a
/// time series through the impact for 7 cm), of H = 8 cm beds at mu_pp = 0.2, 0.5, 1.0, and
/// of H = 8 cm beds deposited loose, medium (the mu_pp = 0.5 bed again, for the packing family)
/// and dense. Its beds are those of the other studies.
const CHAINS: &str = r#"name = "chains"
base = "paper"
[set]
"output.snapshots" = ["peak", "P_b"]
[[cases]]
"bed.thickness" = 0.03
"bed.parent_thickness" = 0.08
[[cases]]
"bed.thickness" = 0.05
"bed.parent_thickness" = 0.08
[[cases]]
"bed.thickness" = 0.07
"bed.parent_thickness" = 0.08
"output.snapshots" = ["peak", "P_b", "0.0569", "0.0572", "0.0575", "0.0578", "0.0582", "0.059"]
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 0.2
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 0.5
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 1.0
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 1.0
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 0.05
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 0.5
"#;

/// §3, Figs. 4-8: H = 0 to 8 cm, dense around the knee near 2 cm. Every bed is cut from one
/// settled H = 8 cm bed and re-settled (`bed.parent_thickness`).
const THICKNESS: &str = r#"name = "thickness"
base = "paper"
[set]
"bed.parent_thickness" = 0.08
[sweep]
"bed.thickness" = [0.0, 0.004, 0.008, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.06, 0.07, 0.08]
"#;

/// §4.1, Figs. 9-10: H = 8 cm, every bed deposited with the same friction (so the same C0),
/// then the friction changed slowly to mu_pp.
const FRICTION: &str = r#"name = "friction"
base = "paper"
[set]
"bed.thickness" = 0.08
"bed.deposition_friction" = 0.5
[sweep]
"material.friction" = [0.0, 0.1, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0]
"#;

/// §4.2, Figs. 11-12: H = 8 cm, the packing C0 set through the deposition friction, the run
/// at mu_pp = 0.5.
const PACKING: &str = r#"name = "packing"
base = "paper"
[set]
"bed.thickness" = 0.08
"material.friction" = 0.5
[sweep]
"bed.deposition_friction" = [0.05, 0.1, 0.2, 0.35, 0.5, 1.0]
"#;

/// The TOML text of a built-in study.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    match name {
        "thickness" => Some(THICKNESS),
        "friction" => Some(FRICTION),
        "packing" => Some(PACKING),
        "chains" => Some(CHAINS),
        _ => None,
    }
}

impl StudySpec {
    pub fn from_toml(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a study serialises")
    }

    /// A built-in study by name, or a study file. Returns the spec and the folder relative to
    /// which its `base` file is read.
    pub fn load(name_or_path: &str) -> Result<(Self, PathBuf), String> {
        if let Some(t) = builtin_text(name_or_path) {
            return Ok((
                Self::from_toml(t).expect("built-ins parse"),
                PathBuf::from("."),
            ));
        }
        let p = Path::new(name_or_path);
        let text = std::fs::read_to_string(p).map_err(|e| {
            format!(
                "{name_or_path}: not a built-in study ({}) and not a readable file: {e}",
                BUILTINS.join(", ")
            )
        })?;
        let mut s = Self::from_toml(&text).map_err(|e| format!("{}: {e}", p.display()))?;
        if s.name.is_empty() {
            s.name = p
                .file_stem()
                .map_or("study".into(), |x| x.to_string_lossy().into_owned());
        }
        let dir = p.parent().map_or(PathBuf::from("."), Path::to_path_buf);
        Ok((s, dir))
    }

    /// The cases: the base with `set` applied, then one case per point of the sweep's grid
    /// (keys in sorted order, the last varying fastest).
    pub fn expand(&self, base_dir: &Path) -> Result<Vec<Case>, String> {
        let base_path = base_dir.join(&self.base);
        let base = if crate::setup::scenario::PRESETS.contains(&self.base.as_str()) {
            Scenario::preset_or_file(&self.base)?
        } else {
            Scenario::preset_or_file(&base_path.to_string_lossy())?
        };
        // [set] and the swept values are applied together, then checked: a fixed value may be
        // valid only with the swept ones (a parent bed thicker than the base's bed, say).
        let set = flatten(&self.set)?;
        if !self.cases.is_empty() {
            if !self.sweep.is_empty() {
                return Err("[sweep] and [[cases]]: give one or the other".into());
            }
            let mut out = Vec::new();
            for (index, t) in self.cases.iter().enumerate() {
                let values = flatten(t)?;
                let all: Vec<(String, toml::Value)> = set.iter().chain(&values).cloned().collect();
                let scenario = base
                    .with_values(&all)
                    .map_err(|e| format!("[[cases]] {index}: {e}"))?;
                out.push(Case {
                    index,
                    values,
                    scenario,
                });
            }
            return Ok(out);
        }
        let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
        for (k, v) in flatten_sweep("", &self.sweep)? {
            axes.push((k, v));
        }
        if axes.is_empty() {
            return Err(
                "[sweep]: no key to sweep (e.g. \"bed.thickness\" = [0.0, 0.01]), and no [[cases]]"
                    .into(),
            );
        }
        let total = axes.iter().fold(1usize, |n, a| n.saturating_mul(a.1.len()));
        if total > MAX_CASES {
            return Err(format!("[sweep]: {total} cases is more than {MAX_CASES}"));
        }
        let mut cases = Vec::with_capacity(total);
        for index in 0..total {
            let mut rest = index;
            let mut values = vec![(String::new(), toml::Value::Boolean(false)); axes.len()];
            for (a, (k, vals)) in axes.iter().enumerate().rev() {
                values[a] = (k.clone(), vals[rest % vals.len()].clone());
                rest /= vals.len();
            }
            let all: Vec<(String, toml::Value)> = set.iter().chain(&values).cloned().collect();
            let scenario = base.with_values(&all).map_err(|e| {
                format!(
                    "case {index} ([set] with {}): {e}",
                    values
                        .iter()
                        .map(|(k, v)| format!("{k} = {v}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
            cases.push(Case {
                index,
                values,
                scenario,
            });
        }
        Ok(cases)
    }
}

/// `[set]` as dotted keys: `"run.seed" = 7`, `run.seed = 7` and `[set.run] seed = 7` alike.
fn flatten(t: &toml::Table) -> Result<Vec<(String, toml::Value)>, String> {
    let mut out = Vec::new();
    for (k, v) in t {
        match v {
            toml::Value::Table(inner) => {
                for (k2, v2) in flatten(inner)? {
                    out.push((format!("{k}.{k2}"), v2));
                }
            }
            v => out.push((k.clone(), v.clone())),
        }
    }
    Ok(out)
}

/// `[sweep]` as dotted keys with their list of values.
fn flatten_sweep(prefix: &str, t: &toml::Table) -> Result<Vec<(String, Vec<toml::Value>)>, String> {
    let mut out = Vec::new();
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Array(a) => {
                if a.is_empty() {
                    return Err(format!("sweep.{key} = []: give at least one value"));
                }
                out.push((key, a.clone()));
            }
            toml::Value::Table(inner) if is_range(inner) => {
                out.push((key.clone(), range_values(&key, inner)?));
            }
            toml::Value::Table(inner) => out.extend(flatten_sweep(&key, inner)?),
            v => {
                return Err(format!(
                    "sweep.{key} = {v}: expected a list of values or a range {{ from, to, step }}"
                ));
            }
        }
    }
    Ok(out)
}

fn is_range(t: &toml::Table) -> bool {
    t.contains_key("from") || t.contains_key("to")
}

/// `{ from, to, step }` or `{ from, to, count }`, both ends included.
fn range_values(key: &str, t: &toml::Table) -> Result<Vec<toml::Value>, String> {
    let num = |name: &str| -> Result<Option<f64>, String> {
        match t.get(name) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(format!("sweep.{key}.{name} = {v}: expected a number")),
        }
    };
    for k in t.keys() {
        if !["from", "to", "step", "count"].contains(&k.as_str()) {
            return Err(format!(
                "sweep.{key}.{k}: unknown range key (a range has from, to and step or count)"
            ));
        }
    }
    let (Some(from), Some(to)) = (num("from")?, num("to")?) else {
        return Err(format!("sweep.{key}: a range needs both from and to"));
    };
    let n = match (num("step")?, num("count")?) {
        (Some(step), None) => {
            if step.is_nan() || step <= 0.0 || !step.is_finite() {
                return Err(format!("sweep.{key}.step = {step}: must be > 0"));
            }
            if to < from {
                return Err(format!("sweep.{key}: to = {to} is below from = {from}"));
            }
            // Tolerate rounding: 0 to 0.3 by 0.1 has four values.
            (((to - from) / step + 1e-9).floor().min(1e12) as usize).saturating_add(1)
        }
        (None, Some(c)) => {
            if !(c >= 1.0 && c.fract() == 0.0 && c <= MAX_CASES as f64) {
                return Err(format!(
                    "sweep.{key}.count = {c}: must be a whole number >= 1"
                ));
            }
            c as usize
        }
        _ => {
            return Err(format!(
                "sweep.{key}: a range needs exactly one of step and count"
            ));
        }
    };
    if n > MAX_CASES {
        return Err(format!("sweep.{key}: {n} values is more than {MAX_CASES}"));
    }
    Ok((0..n)
        .map(|i| {
            let x = if n == 1 {
                from
            } else if t.contains_key("count") {
                from + (to - from) * i as f64 / (n - 1) as f64
            } else {
                let step = num("step").ok().flatten().unwrap_or(1.0);
                from + step * i as f64
            };
            // Print 0.30000000000000004 as 0.3 in folders and tables.
            toml::Value::Float((x * 1e12).round() / 1e12)
        })
        .collect())
}

/// Where case `index` of a study in `out` keeps its run folder.
pub fn case_dir(out: &Path, index: usize) -> PathBuf {
    out.join("cases").join(format!("case-{index:03}"))
}

/// The study file copied into the study folder (what `collect` and a rerun read).
pub const STUDY_FILE: &str = "study.toml";

/// A case's state on disk.
#[derive(Debug)]
pub enum CaseState {
    /// Finished: its summary.json.
    Done(serde_json::Value),
    /// Stopped part way with a checkpoint to continue from.
    Partial,
    /// Not started, or nothing usable left.
    Fresh,
}

pub fn case_state(dir: &Path) -> CaseState {
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    if let Some(s) = summary
        && s["end_reason"].as_str().is_some_and(|r| r != "interrupted")
    {
        return CaseState::Done(s);
    }
    if dir.join("checkpoint.bin").exists() {
        CaseState::Partial
    } else {
        CaseState::Fresh
    }
}

/// Copy `spec` into the study folder as `study.toml`, self-contained: a base scenario file is
/// copied beside it as `base.toml`. Returns the copy's spec.
pub fn store_spec(out: &Path, spec: &StudySpec, base_dir: &Path) -> Result<StudySpec, String> {
    let mut copy = spec.clone();
    if !crate::setup::scenario::PRESETS.contains(&spec.base.as_str()) {
        let base = base_dir.join(&spec.base);
        let s = Scenario::preset_or_file(&base.to_string_lossy())?;
        let text = format!(
            "# base scenario of study {:?}, copied from {}\n{}",
            spec.name,
            base.display(),
            s.to_toml()
        );
        crate::output::write_atomic(&out.join("base.toml"), text.as_bytes())
            .map_err(|e| format!("{}: {e}", out.join("base.toml").display()))?;
        copy.base = "base.toml".into();
    }
    let p = out.join(STUDY_FILE);
    crate::output::write_atomic(&p, copy.to_toml().as_bytes())
        .map_err(|e| format!("{}: {e}", p.display()))?;
    Ok(copy)
}

/// The study stored in `out` (by `store_spec`) and its cases.
pub fn load_stored(out: &Path) -> Result<(StudySpec, Vec<Case>), String> {
    let p = out.join(STUDY_FILE);
    let text = std::fs::read_to_string(&p)
        .map_err(|e| format!("{}: {e} (not a study folder?)", p.display()))?;
    let spec = StudySpec::from_toml(&text).map_err(|e| format!("{}: {e}", p.display()))?;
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
pub fn collect(out: &Path) -> Result<crate::study::report::StudyResult, String> {
    let (spec, cases) = load_stored(out)?;
    let mut rows = Vec::new();
    let mut histories = Vec::new();
    let mut missing = Vec::new();
    let mut snaps = Vec::new();
    let mut case_dirs = Vec::new();
    for c in &cases {
        let dir = case_dir(out, c.index);
        let CaseState::Done(summary) = case_state(&dir) else {
            missing.push(c.index);
            continue;
        };
        snaps.push(crate::study::report::read_snaps(&dir));
        case_dirs.push(dir.clone());
        let ts = dir.join("timeseries.csv");
        let text = std::fs::read_to_string(&ts).map_err(|e| format!("{}: {e}", ts.display()))?;
        let samples = crate::study::analysis::read_timeseries(&text)
            .map_err(|e| format!("{}: {e}", ts.display()))?;
        let values = c
            .values
            .iter()
            .map(|(k, v)| (k.clone(), v.to_string()))
            .collect();
        rows.push(crate::study::analysis::CaseMetrics::new(
            c.index,
            values,
            &c.scenario,
            &summary,
            &samples,
            &spec.analysis,
        ));
        histories.push(samples);
    }
    Ok(crate::study::report::StudyResult {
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
    })
}

/// `study.csv`, `study.json` (the analysis and the comparison with the paper), the figures and
/// `report.html` of a collected study.
pub fn write_outputs(
    out: &Path,
    r: &crate::study::report::StudyResult,
    total_wall_s: Option<f64>,
) -> Result<PathBuf, String> {
    let csv = crate::study::analysis::study_csv(&r.rows);
    let p = out.join("study.csv");
    crate::output::write_atomic(&p, csv.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    let json = serde_json::json!({
        "name": r.name,
        "cases": r.rows,
        "missing": r.missing,
        "thickness": r.thickness(),
        "seed_means": r.means(),
        "comparison_with_paper": crate::study::report::comparisons(std::slice::from_ref(r)),
    });
    let p = out.join("study.json");
    crate::output::write_atomic(
        &p,
        serde_json::to_string_pretty(&json)
            .expect("serialises")
            .as_bytes(),
    )
    .map_err(|e| format!("{}: {e}", p.display()))?;
    crate::study::report::write_report(
        out,
        &format!("sandbag study {}", r.name),
        std::slice::from_ref(r),
        &[],
        total_wall_s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_of_two_keys_last_varies_fastest() {
        let s = StudySpec::from_toml(
            "base = \"paper\"\n[set]\n\"run.seed\" = 7\n[sweep]\n\"bed.thickness\" = [0.0, 0.01]\nmaterial.friction = { from = 0.1, to = 0.3, step = 0.1 }\n",
        )
        .unwrap();
        let c = s.expand(Path::new(".")).unwrap();
        assert_eq!(c.len(), 6);
        assert!(c.iter().all(|c| c.scenario.run.seed == 7));
        assert_eq!(c[1].scenario.bed.thickness, 0.0);
        assert_eq!(c[1].scenario.material.friction, 0.2);
        assert_eq!(c[3].scenario.bed.thickness, 0.01);
        assert_eq!(c[5].scenario.material.friction, 0.3);
        assert_eq!(
            c[4].label(),
            "bed.thickness = 0.01, material.friction = 0.2"
        );
    }

    #[test]
    fn bad_sweeps_name_the_key() {
        let e = |t: &str| {
            StudySpec::from_toml(t)
                .and_then(|s| s.expand(Path::new(".")).map(|_| ()))
                .unwrap_err()
        };
        assert!(e("[sweep]\n\"bed.thicknes\" = [0.01]\n").contains("bed.thickness"));
        assert!(e("[sweep]\n\"bed.thickness\" = [0.01, -1.0]\n").contains("case 1"));
        assert!(e("[sweep]\n\"bed.thickness\" = 0.01\n").contains("sweep.bed.thickness"));
        assert!(e("[sweep]\n\"bed.thickness\" = { from = 0.0, to = 0.1 }\n").contains("step"));
        assert!(e("[sweep]\n").contains("no key"));
        assert!(e("[sweeps]\n").contains("sweeps"));
        assert!(
            e("[set]\n\"run.sed\" = 3\n[sweep]\n\"bed.thickness\" = [0.01]\n").contains("run.seed")
        );
    }

    #[test]
    fn builtins_expand() {
        for n in BUILTINS {
            let (s, d) = StudySpec::load(n).unwrap();
            assert!(s.expand(&d).unwrap().len() >= 6, "{n}");
        }
        let (t, d) = StudySpec::load("thickness").unwrap();
        let h: Vec<f64> = t
            .expand(&d)
            .unwrap()
            .iter()
            .map(|c| c.scenario.bed.thickness)
            .collect();
        assert_eq!(h.len(), 17);
        assert!(h.windows(2).all(|w| w[0] < w[1]));
    }
}
