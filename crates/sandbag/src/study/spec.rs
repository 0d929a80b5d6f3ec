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
//!
//! `[[variants]]`, each a `name` and dotted keys (a variant may also set `analysis.force`),
//! run every point of the sweep once per variant (`sandbag study sensitivity`): the keys of
//! `[set]`, then the variant's, then the swept values.
//!
//! `realisations = N` runs every case on N beds: realisation 0 with the case's `run.seed`,
//! realisation k with a seed derived from it (`realisation_seed`), so that the study is the
//! same bits however it is run, split or resumed.

use crate::setup::scenario::Scenario;

/// Realisations a chosen case gets in one round of `realisations = "auto"` (`study::auto`).
pub const STEP: usize = 2;

/// The looks of an auto study that starts at `start` realisations and stops at `cap`: the
/// first, and one per round of `STEP` more.
pub fn looks(start: usize, cap: usize) -> usize {
    1 + cap.saturating_sub(start).div_ceil(STEP)
}

/// The level every look of an auto study judges at: the 5 % split evenly over its looks
/// (Bonferroni), so that the chance of deciding a row wrongly at any look stays under 5 %
/// however the rows fall. A single 95 % at every look is optional stopping: on one case's mean
/// with a truth on the tolerance's edge it decides wrongly more often than 5 % (`sandbag
/// coverage`, docs/validation.md).
pub fn level(start: usize, cap: usize) -> f64 {
    1.0 - (1.0 - crate::study::stats::LEVEL) / looks(start, cap) as f64
}

/// Why a study file cannot be used (its text names the key and the value).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct StudyError(pub String);

impl From<String> for StudyError {
    fn from(s: String) -> Self {
        StudyError(s)
    }
}

impl From<&str> for StudyError {
    fn from(s: &str) -> Self {
        StudyError(s.to_string())
    }
}

impl From<StudyError> for crate::Error {
    fn from(e: StudyError) -> Self {
        crate::Error::Study(e.0)
    }
}

impl From<crate::setup::scenario::ScenarioError> for StudyError {
    fn from(e: crate::setup::scenario::ScenarioError) -> Self {
        StudyError(e.to_string())
    }
}

type SResult<T> = Result<T, StudyError>;
use crate::study::analysis::{AnalysisKeys, ForceSignal};
pub use crate::study::builtin::{BUILTINS, builtin_text};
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
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub set: toml::Table,
    /// Swept keys: a list of values, or a range `{ from, to, step }` / `{ from, to, count }`.
    /// Not written when empty (a study of `[[cases]]`), as it is not given then.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub sweep: toml::Table,
    /// Instead of a sweep: an explicit list of cases, each a table of dotted keys.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<toml::Table>,
    /// Variants of the base, each `name = "..."` and dotted keys: every point of the sweep
    /// (or every case) is run for each.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<toml::Table>,
    /// Bed realisations of every case (1: one bed per case); with `auto_realisations`, those
    /// of the first round.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub realisations: usize,
    /// `realisations = "auto"` in a study file: a case gets more realisations, cheapest first,
    /// while a comparison it feeds is undecided (`study::auto`), up to `max_realisations`.
    #[serde(default, skip_serializing_if = "is_false")]
    pub auto_realisations: bool,
    #[serde(default = "default_cap", skip_serializing_if = "is_default_cap")]
    pub max_realisations: usize,
    #[serde(default)]
    pub analysis: AnalysisKeys,
}

fn default_base() -> String {
    "paper".into()
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// `max_realisations` unless given: enough that a 95 % interval of a case's mean shrinks to
/// about a third of its width at 3 realisations.
pub const AUTO_CAP: usize = 12;

/// The realisations of every case in the first round of `realisations = "auto"`.
pub const AUTO_START: usize = 3;

fn default_cap() -> usize {
    AUTO_CAP
}

fn is_default_cap(n: &usize) -> bool {
    *n == AUTO_CAP
}

/// The most realisations a case may have.
pub const MAX_REALISATIONS: usize = 1000;

pub use crate::setup::scenario::realisation_seed;

/// The most cases a study may have (a typo in a range should not start a million runs).
pub const MAX_CASES: usize = 10_000;

/// One run of a study: a case (a point of the sweep, `point`) on one bed realisation, with
/// its swept values and its resolved scenario (`run.seed` that of the realisation).
#[derive(Debug, Clone)]
pub struct Case {
    /// The run's index in the study: point x realisations + realisation (what `--case`
    /// takes and Slurm's array task runs).
    pub index: usize,
    /// The point of the sweep (a row of summary.csv).
    pub point: usize,
    pub realisation: usize,
    pub values: Vec<(String, toml::Value)>,
    pub scenario: Scenario,
    /// The force the analysis reads, where the case's variant sets `analysis.force`.
    pub force: Option<ForceSignal>,
}

impl Case {
    /// The run's name everywhere: its folder under `cases/` (`case-002`, `case-002-r1` for
    /// realisation 1 of point 2: study.csv's `case` and `realisation`), the lines of the log,
    /// and what `--case` takes besides the run's index.
    pub fn id(&self) -> String {
        if self.realisation == 0 {
            format!("case-{:03}", self.point)
        } else {
            format!("case-{:03}-r{}", self.point, self.realisation)
        }
    }

    /// "bed.thickness = 0.008, material.friction = 0.5", with ", realisation 2" after the
    /// first realisation.
    pub fn label(&self) -> String {
        let mut s = self
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        if s.is_empty() {
            s = "the scenario".into();
        }
        if self.realisation > 0 {
            s += &format!(", realisation {}", self.realisation);
        }
        s
    }
}

/// The run `--case` names: its index (what a Slurm array task passes) or its id
/// (`case-002-r1`).
pub fn case_index(cases: &[Case], asked: &str) -> Result<usize, String> {
    let asked = asked.trim();
    if let Ok(i) = asked.parse::<usize>() {
        return Ok(i);
    }
    cases.iter().find(|c| c.id() == asked).map(|c| c.index).ok_or_else(|| {
        format!(
            "no run of the study is named so: give a run's index (0 to {}) or its folder's name ({} to {})",
            cases.len().saturating_sub(1),
            cases.first().map_or(String::new(), Case::id),
            cases.last().map_or(String::new(), Case::id)
        )
    })
}

impl StudySpec {
    pub fn from_toml(text: &str) -> SResult<Self> {
        let mut t: toml::Table =
            toml::from_str(text).map_err(|e: toml::de::Error| StudyError(e.to_string()))?;
        match t.get("realisations") {
            Some(toml::Value::String(a)) if a == "auto" => {
                t.insert("realisations".into(), (AUTO_START as i64).into());
                t.insert("auto_realisations".into(), true.into());
            }
            Some(toml::Value::String(other)) => {
                return Err(format!(
                    "realisations = {other:?}: expected a number of realisations or \"auto\""
                )
                .into());
            }
            _ => {}
        }
        t.try_into()
            .map_err(|e: toml::de::Error| StudyError(e.to_string()))
    }

    /// `realisations` as a command line gives it: a number, or "auto".
    pub fn set_realisations(&mut self, arg: &str) -> SResult<()> {
        if arg == "auto" {
            self.auto_realisations = true;
            self.realisations = AUTO_START;
            return Ok(());
        }
        match arg.parse::<usize>() {
            Ok(n) => {
                self.realisations = n;
                self.auto_realisations = false;
                Ok(())
            }
            Err(_) => Err(format!(
                "--realisations {arg}: expected a number of realisations or \"auto\""
            )
            .into()),
        }
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a study serialises")
    }

    /// A built-in study by name, or a study file. Returns the spec and the folder relative to
    /// which its `base` file is read.
    pub fn load(name_or_path: &str) -> SResult<(Self, PathBuf)> {
        if let Some(t) = builtin_text(name_or_path) {
            return Ok((
                Self::from_toml(t).expect("built-ins parse"),
                PathBuf::from("."),
            ));
        }
        let p = Path::new(name_or_path);
        let text =
            crate::files::read_input_text(p, crate::files::MAX_TEXT_INPUT_BYTES).map_err(|e| {
                format!(
                    "{name_or_path}: not a built-in study ({}) and not a readable file: {e}",
                    BUILTINS.join(", ")
                )
            })?;
        let mut s = Self::from_toml(&text)
            .map_err(|e| crate::setup::scenario::in_words(&format!("{}: {e}", p.display())))?;
        if s.name.is_empty() {
            // The file's stem, with what may not name a file (see `check_name`) replaced.
            s.name = p
                .file_stem()
                .map_or("study".into(), |x| x.to_string_lossy().into_owned())
                .chars()
                .map(|c| if name_char(c) { c } else { '_' })
                .collect::<String>()
                .trim_start_matches('.')
                .chars()
                .take(100)
                .collect();
        }
        let dir = p.parent().map_or(PathBuf::from("."), Path::to_path_buf);
        s.anchor_paths(&dir);
        Ok((s, dir))
    }

    /// Every file path the study gives (`scenario::PATH_KEYS`: `bed.from`, `container.mesh`; in `[set]`, `[sweep]`, `[[cases]]`, `[[variants]]`,
    /// dotted or nested) made absolute against `dir`, the study file's folder, as its `base`
    /// is read: a study run from another folder reads the same files, and so does its copy in
    /// the study folder.
    pub fn anchor_paths(&mut self, dir: &Path) {
        use crate::setup::scenario::PATH_KEYS;
        fn walk(t: &mut toml::Table, prefix: &str, dir: &Path) {
            for (k, v) in t.iter_mut() {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    toml::Value::Table(inner) => walk(inner, &key, dir),
                    toml::Value::String(p) if PATH_KEYS.contains(&key.as_str()) => {
                        *p = crate::setup::scenario::anchor(dir, p);
                    }
                    toml::Value::Array(a) if PATH_KEYS.contains(&key.as_str()) => {
                        for x in a {
                            if let toml::Value::String(p) = x {
                                *p = crate::setup::scenario::anchor(dir, p);
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        walk(&mut self.set, "", dir);
        walk(&mut self.sweep, "", dir);
        for t in self.cases.iter_mut().chain(self.variants.iter_mut()) {
            walk(t, "", dir);
        }
    }

    /// The runs: the base with `set` applied, one case per point of the sweep's grid (keys in
    /// sorted order, the last varying fastest), each on `realisations` beds (the realisation
    /// varying fastest).
    pub fn expand(&self, base_dir: &Path) -> SResult<Vec<Case>> {
        self.check_name()?;
        self.check_analysis()?;
        if !(1..=MAX_REALISATIONS).contains(&self.realisations) {
            return Err(format!(
                "realisations = {}: must be 1 to {MAX_REALISATIONS}",
                self.realisations
            )
            .into());
        }
        if self.auto_realisations
            && !(self.realisations..=MAX_REALISATIONS).contains(&self.max_realisations)
        {
            return Err(format!(
                "max_realisations = {}: must be {} to {MAX_REALISATIONS} (at least the first round's realisations)",
                self.max_realisations, self.realisations
            )
            .into());
        }
        let n = self.points(base_dir)?.len();
        self.expand_counts(base_dir, &vec![self.realisations; n])
    }

    /// Realisations per point of the sweep when a round of `realisations = "auto"` runs more.
    /// The run's index is point x `max_realisations` + realisation then (point x
    /// realisations + realisation with a fixed number), so that it does not move between
    /// rounds.
    pub fn expand_counts(&self, base_dir: &Path, counts: &[usize]) -> SResult<Vec<Case>> {
        let points = self.points(base_dir)?;
        let stride = if self.auto_realisations {
            self.max_realisations
        } else {
            self.realisations
        };
        let n = counts.iter().copied().max().unwrap_or(0).max(stride);
        if points.len().saturating_mul(n) > MAX_CASES {
            return Err(format!(
                "{} cases x {n} realisations is more than {MAX_CASES} runs",
                points.len()
            )
            .into());
        }
        let mut out = Vec::with_capacity(points.len() * n);
        for (point, (values, scenario, force)) in points.into_iter().enumerate() {
            for k in 0..counts.get(point).copied().unwrap_or(0) {
                let mut scenario = scenario.clone();
                scenario.run.seed = realisation_seed(scenario.run.seed, k);
                out.push(Case {
                    index: point * stride + k,
                    point,
                    realisation: k,
                    values: values.clone(),
                    scenario,
                    force,
                });
            }
        }
        Ok(out)
    }

    /// The name becomes part of file names and of `slurm.sh`: letters, digits and `._+-`, not
    /// starting with a dot.
    fn check_name(&self) -> SResult<()> {
        let ok = self.name.chars().all(name_char)
            && !self.name.starts_with('.')
            && self.name.len() <= 100;
        if ok {
            Ok(())
        } else {
            Err(format!(
                "name = {:?}: use letters, digits and . _ + - only (at most 100, not starting with a dot): it names files",
                self.name
            )
            .into())
        }
    }

    fn check_analysis(&self) -> SResult<()> {
        let a = &self.analysis;
        let bad = |k: &str, v: f64, why: &str| -> SResult<()> {
            Err(format!("analysis.{k} = {v}: {why}").into())
        };
        if !(a.p0 >= 0.0 && a.p0.is_finite()) {
            return bad(
                "p0",
                a.p0,
                "must be >= 0 (N; 0: from the study's H = 0 case)",
            );
        }
        if !(a.band > 0.0 && a.band <= 1.0) {
            return bad("band", a.band, "must lie in (0, 1] (a fraction of P0)");
        }
        if !(a.duration_fraction > 0.0 && a.duration_fraction < 1.0) {
            return bad(
                "duration_fraction",
                a.duration_fraction,
                "must lie in (0, 1) (a fraction of the force's rise)",
            );
        }
        // Each heap is minutes of pouring: as many as `sandbag repose` takes.
        if a.repose_heaps > crate::setup::scenario::MAX_HEAPS {
            return bad(
                "repose_heaps",
                a.repose_heaps as f64,
                &format!(
                    "must be 0 (none) to {} (each heap is a pour of minutes; 10 give the angle to about 0.5 deg)",
                    crate::setup::scenario::MAX_HEAPS
                ),
            );
        }
        Ok(())
    }

    /// The points of the sweep (or the explicit cases), for each variant: the values that
    /// tell them apart (`variant` first), the scenario, and the variant's force signal.
    #[allow(clippy::type_complexity)]
    fn points(
        &self,
        base_dir: &Path,
    ) -> SResult<Vec<(Vec<(String, toml::Value)>, Scenario, Option<ForceSignal>)>> {
        let base_path = base_dir.join(&self.base);
        let base = if crate::setup::scenario::PRESETS.contains(&self.base.as_str()) {
            Scenario::preset_or_file(&self.base)?
        } else {
            Scenario::preset_or_file(&base_path.to_string_lossy())?
        };
        let set = flatten(&self.set)?;
        if self.variants.is_empty() {
            return Ok(self
                .grid(&base, &set, "")?
                .into_iter()
                .map(|(v, s)| (v, s, None))
                .collect());
        }
        let mut out = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (i, v) in self.variants.iter().enumerate() {
            let mut keys = flatten(v)?;
            let name = match keys.iter().position(|(k, _)| k == "name") {
                Some(p) => match keys.remove(p).1 {
                    toml::Value::String(n) if !n.trim().is_empty() => n,
                    other => {
                        return Err(format!(
                            "variants[{i}].name = {other}: expected a non-empty string"
                        )
                        .into());
                    }
                },
                None => return Err(format!("variants[{i}]: give it a name = \"...\"").into()),
            };
            if names.contains(&name) {
                return Err(
                    format!("variants[{i}].name = {name:?}: two variants of that name").into(),
                );
            }
            names.push(name.clone());
            let mut force = None;
            if let Some(p) = keys.iter().position(|(k, _)| k == "analysis.force") {
                let v = keys.remove(p).1;
                force = Some(v.clone().try_into::<ForceSignal>().map_err(|_| {
                    format!(
                        "variants[{i}] ({name}): analysis.force = {v}: expected \"bottom\", \"container\" or \"projectile\""
                    )
                })?);
            }
            let all: Vec<(String, toml::Value)> = set.iter().chain(&keys).cloned().collect();
            let context = format!("variant {name:?}: ");
            for (mut values, scenario) in self.grid(&base, &all, &context)? {
                values.insert(0, ("variant".into(), toml::Value::String(name.clone())));
                out.push((values, scenario, force));
            }
        }
        if out.len() > MAX_CASES {
            return Err(format!("{} cases is more than {MAX_CASES}", out.len()).into());
        }
        Ok(out)
    }

    /// The sweep's grid (or the explicit cases) over `base` with the fixed keys `set`.
    fn grid(
        &self,
        base: &Scenario,
        set: &[(String, toml::Value)],
        context: &str,
    ) -> SResult<Vec<(Vec<(String, toml::Value)>, Scenario)>> {
        // [set] and the swept values are applied together, then checked: a fixed value may be
        // valid only with the swept ones (a parent bed thicker than the base's bed, say).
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
                    .map_err(|e| format!("{context}[[cases]] {index}: {e}"))?;
                out.push((values, scenario));
            }
            return Ok(out);
        }
        let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
        for (k, v) in flatten_sweep("", &self.sweep)? {
            if set.iter().any(|(s, _)| *s == k) {
                return Err(format!(
                    "{context}{k} is both fixed ([set] or the variant) and swept ([sweep]): give it in one place"
                )
                .into());
            }
            axes.push((k, v));
        }
        if axes.is_empty() && (self.realisations > 1 || !self.variants.is_empty()) {
            // One case on several beds (or one per variant).
            let scenario = base
                .with_values(set)
                .map_err(|e| format!("{context}[set]: {e}"))?;
            return Ok(vec![(Vec::new(), scenario)]);
        }
        if axes.is_empty() {
            return Err(
                "[sweep]: no key to sweep (e.g. \"bed.thickness\" = [0.0, 0.01]), no [[cases]], and one realisation"
                    .into(),
            );
        }
        let total = axes.iter().fold(1usize, |n, a| n.saturating_mul(a.1.len()));
        if total > MAX_CASES {
            return Err(format!("[sweep]: {total} cases is more than {MAX_CASES}").into());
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
                    "{context}case {index} ([set] with {}): {e}",
                    values
                        .iter()
                        .map(|(k, v)| format!("{k} = {v}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
            cases.push((values, scenario));
        }
        Ok(cases)
    }
}

/// A character a study's name may hold (it names files and goes into `slurm.sh`).
fn name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || "._+-".contains(c)
}

/// `[set]` as dotted keys: `"run.seed" = 7`, `run.seed = 7` and `[set.run] seed = 7` alike.
fn flatten(t: &toml::Table) -> SResult<Vec<(String, toml::Value)>> {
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
fn flatten_sweep(prefix: &str, t: &toml::Table) -> SResult<Vec<(String, Vec<toml::Value>)>> {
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
                    return Err(format!("sweep.{key} = []: give at least one value").into());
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
                )
                .into());
            }
        }
    }
    Ok(out)
}

/// `x` to `digits` significant digits (through its decimal text, which is exact).
fn round_significant(x: f64, digits: usize) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{:.*e}", digits - 1, x).parse().unwrap_or(x)
}

fn is_range(t: &toml::Table) -> bool {
    t.contains_key("from") || t.contains_key("to")
}

/// `{ from, to, step }` or `{ from, to, count }`, both ends included.
fn range_values(key: &str, t: &toml::Table) -> SResult<Vec<toml::Value>> {
    let num = |name: &str| -> SResult<Option<f64>> {
        match t.get(name) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(format!("sweep.{key}.{name} = {v}: expected a number").into()),
        }
    };
    for k in t.keys() {
        if !["from", "to", "step", "count"].contains(&k.as_str()) {
            return Err(format!(
                "sweep.{key}.{k}: unknown range key (a range has from, to and step or count)"
            )
            .into());
        }
    }
    let (Some(from), Some(to)) = (num("from")?, num("to")?) else {
        return Err(format!("sweep.{key}: a range needs both from and to").into());
    };
    let n = match (num("step")?, num("count")?) {
        (Some(step), None) => {
            if step.is_nan() || step <= 0.0 || !step.is_finite() {
                return Err(format!("sweep.{key}.step = {step}: must be > 0").into());
            }
            if to < from {
                return Err(format!("sweep.{key}: to = {to} is below from = {from}").into());
            }
            // Tolerate rounding: 0 to 0.3 by 0.1 has four values.
            (((to - from) / step + 1e-9).floor().min(1e12) as usize).saturating_add(1)
        }
        (None, Some(c)) => {
            if !(c >= 1.0 && c.fract() == 0.0 && c <= MAX_CASES as f64) {
                return Err(format!("sweep.{key}.count = {c}: must be a whole number >= 1").into());
            }
            c as usize
        }
        _ => {
            return Err(format!("sweep.{key}: a range needs exactly one of step and count").into());
        }
    };
    if n > MAX_CASES {
        return Err(format!("sweep.{key}: {n} values is more than {MAX_CASES}").into());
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
            // 0.30000000000000004 (0.1 + 2 x 0.1) is 0.3: the nearest number of 12 significant
            // digits, so that a range of 1e-12 values keeps them.
            toml::Value::Float(round_significant(x, 12))
        })
        .collect())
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
                .0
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
    fn swept_ranges_are_the_values_asked_for() {
        let s = StudySpec::from_toml(
            "[sweep]\n\"material.young\" = { from = 1.4e9, to = 2.6e9, count = 3 }\n\"run.skin\" = { from = 1.4e-12, to = 2.6e-12, count = 3 }\n",
        );
        let v = range_values(
            "k",
            &toml::from_str("from = 1.4e-12\nto = 2.6e-12\ncount = 3").unwrap(),
        )
        .unwrap();
        assert_eq!(
            v,
            vec![
                toml::Value::Float(1.4e-12),
                toml::Value::Float(2.0e-12),
                toml::Value::Float(2.6e-12)
            ]
        );
        let v = range_values(
            "k",
            &toml::from_str("from = 0.0\nto = 0.3\nstep = 0.1").unwrap(),
        )
        .unwrap();
        assert_eq!(v[3], toml::Value::Float(0.3));
        assert!(s.is_ok());
    }

    #[test]
    fn names_analysis_keys_and_doubly_given_keys_are_checked() {
        let e = |t: &str| {
            StudySpec::from_toml(t)
                .and_then(|s| s.expand(Path::new(".")).map(|_| ()))
                .unwrap_err()
                .0
        };
        let sweep = "[sweep]\n\"bed.thickness\" = [0.0]\n";
        assert!(e(&format!("name = \"../x\"\n{sweep}")).contains("name = \"../x\""));
        assert!(e(&format!("name = \"a\\nb\"\n{sweep}")).contains("name ="));
        for (k, v) in [
            ("band", "nan"),
            ("band", "7.0"),
            ("p0", "-5.0"),
            ("duration_fraction", "1.0"),
        ] {
            let m = e(&format!("{sweep}[analysis]\n{k} = {v}\n"));
            assert!(m.contains(&format!("analysis.{k}")), "{m}");
        }
        let m = e(&format!("[set]\n\"bed.thickness\" = 0.01\n{sweep}"));
        assert!(m.contains("bed.thickness is both fixed"), "{m}");
    }

    #[test]
    fn builtins_expand() {
        for n in BUILTINS {
            let (s, d) = StudySpec::load(n).unwrap();
            assert!(s.expand(&d).unwrap().len() >= 6, "{n}");
        }
        let (t, d) = StudySpec::load("thickness").unwrap();
        let runs = t.expand(&d).unwrap();
        assert_eq!(runs.len(), 21 * 3, "21 thicknesses on 3 realisations");
        let h: Vec<f64> = runs
            .iter()
            .filter(|c| c.realisation == 0)
            .map(|c| c.scenario.bed.thickness)
            .collect();
        assert!(h.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn realisations_derive_their_seeds_from_the_cases_seed() {
        let s = StudySpec::from_toml(
            "realisations = 3\n[set]\n\"run.seed\" = 7\n[sweep]\n\"bed.thickness\" = [0.01, 0.02]\n",
        )
        .unwrap();
        let c = s.expand(Path::new(".")).unwrap();
        assert_eq!(c.len(), 6);
        // Realisation 0 keeps the seed; the others are the same for every case.
        assert_eq!(c[0].scenario.run.seed, 7);
        assert_eq!(c[1].scenario.run.seed, realisation_seed(7, 1));
        assert_eq!(c[4].scenario.run.seed, c[1].scenario.run.seed);
        assert_ne!(c[1].scenario.run.seed, c[2].scenario.run.seed);
        assert!(c.iter().all(|c| c.scenario.run.seed < 1 << 53));
        assert_eq!((c[5].point, c[5].realisation, c[5].index), (1, 2, 5));
        assert!(c[5].label().ends_with(", realisation 2"));
        // One case on several beds needs no sweep; one bed does.
        let one = StudySpec::from_toml("realisations = 4\n").unwrap();
        assert_eq!(one.expand(Path::new(".")).unwrap().len(), 4);
        let bad = StudySpec::from_toml("realisations = 0\n[sweep]\n\"bed.thickness\" = [0.01]\n")
            .unwrap()
            .expand(Path::new("."))
            .unwrap_err();
        assert!(bad.0.contains("realisations = 0"), "{bad}");
    }

    #[test]
    fn a_run_is_named_by_its_folder_and_found_by_that_name_or_its_index() {
        let spec = StudySpec::from_toml(
            "base = \"paper\"\nrealisations = 2\n[sweep]\n\"bed.thickness\" = [0.0, 0.01, 0.02]\n",
        )
        .unwrap();
        let cases = spec.expand(Path::new(".")).unwrap();
        let ids: Vec<String> = cases.iter().map(Case::id).collect();
        assert_eq!(
            ids,
            [
                "case-000",
                "case-000-r1",
                "case-001",
                "case-001-r1",
                "case-002",
                "case-002-r1"
            ]
        );
        for c in &cases {
            assert_eq!(case_index(&cases, &c.id()), Ok(c.index));
            assert_eq!(case_index(&cases, &c.index.to_string()), Ok(c.index));
        }
        let e = case_index(&cases, "case-003").unwrap_err();
        assert!(
            e.contains("0 to 5") && e.contains("case-000 to case-002-r1"),
            "{e}"
        );
    }
}
