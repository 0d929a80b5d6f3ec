//! `sandbag._sandbag`: the native half of the Python package. It resolves scenarios and runs
//! runs and studies through the same library calls as the command line (`sandbag::pipeline`,
//! `sandbag::study::runner`), so a run from Python writes the same run folder, to the bit.
//! What Python reads back (time series, tables) it reads from those folders
//! (`python/sandbag/__init__.py`); this module returns paths and JSON text.
//!
//! A simulation runs on a thread of its own, off the interpreter: the calling thread waits
//! with the GIL released, wakes every 50 ms to hand progress to the Python callback and to
//! look for Ctrl-C (Python sees signals only on its main thread, so the wait must be there).
//! Ctrl-C raises the run's stop flag, as the command line's handler does: the run writes its
//! checkpoint and outputs, then `KeyboardInterrupt` is raised.

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use sandbag::app;
use sandbag::output::run_folder::Summary;
use sandbag::run::drop::Sample;
use sandbag::setup::bed::Stage;
use sandbag::setup::scenario::Scenario;
use sandbag::study::spec::{Case, StudySpec};
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pyo3::create_exception!(
    _sandbag,
    DivergedError,
    PyRuntimeError,
    "The simulation stopped being trustworthy (NaN, a grain through a wall, a deep overlap); \
     what it wrote up to there is in the folder named by the message."
);

/// A library error as Python's kind of error: bad input is a `ValueError` (the message names
/// the key, the value and what is valid, as on the command line), a file problem an `OSError`,
/// a signal `KeyboardInterrupt`, a blown-up run `DivergedError`.
fn py_err(e: sandbag::Error) -> PyErr {
    use sandbag::Error as E;
    let text = e.in_words();
    match e.root() {
        E::Within { .. } => unreachable!("root is under every Within"),
        E::Interrupted => PyKeyboardInterrupt::new_err(text),
        E::Diverged(_) => DivergedError::new_err(text),
        E::Io { .. } => PyOSError::new_err(text),
        E::Plot { .. } => PyRuntimeError::new_err(text),
        E::Scenario(_)
        | E::Study(_)
        | E::Input(_)
        | E::Option { .. }
        | E::Engine(_)
        | E::Checkpoint(_)
        | E::Drop(_) => PyValueError::new_err(text),
    }
}

/// A Python value as the TOML value of scenario key `key`.
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    // bool before int: Python's True is an int.
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyValueError::new_err(format!(
                "{key} = {}: an integer beyond 64 bits, which no key takes",
                v.repr().map_or("?".into(), |r| r.to_string())
            ))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        return items
            .iter()
            .map(|x| toml_value(key, x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // NumPy's scalars and the like: a float if they say they are one.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyValueError::new_err(format!(
        "{key} = {}: not a bool, number, string or list",
        v.repr().map_or("?".into(), |r| r.to_string())
    )))
}

/// The scenario named by a preset, a scenario file and overrides (`set`: key -> value).
fn resolve(
    scenario: Option<PathBuf>,
    preset: Option<String>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Scenario, String)> {
    let (s, label) =
        sandbag::app::scenario(preset.as_deref(), scenario.as_deref(), &[]).map_err(py_err)?;
    let mut values = Vec::new();
    if let Some(d) = set {
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyValueError::new_err("set: keys must be strings such as \"bed.thickness\"")
            })?;
            values.push((k.clone(), toml_value(&k, &v)?));
        }
    }
    let mut s = s
        .with_values(&values)
        .map_err(|e| py_err(sandbag::Error::Scenario(e)))?;
    // A path given here is the current folder's, as on the command line.
    s.anchor_paths(std::path::Path::new("."));
    Ok((s, label))
}

/// A progress report: its kind ("bed", "drop"), its numbers by name, a stage's name (or "").
struct Report {
    kind: &'static str,
    values: Vec<(&'static str, f64)>,
    stage: String,
}

/// What the running simulation has to say, waiting for the calling thread to pass it on.
#[derive(Default)]
struct Outbox {
    lines: Vec<String>,
    /// The latest progress report (older ones are dropped: the callback sees at most one per
    /// wake-up).
    progress: Option<Report>,
    cases: Vec<(usize, String, String, f64, f64, String)>,
}

struct Channel {
    outbox: Mutex<Outbox>,
    stop: AtomicBool,
    done: AtomicBool,
}

/// The running simulation's side of the channel: what it says waits in the outbox.
impl app::Progress for Channel {
    fn say(&self, line: &str) {
        Channel::say(self, line);
    }
    fn stop(&self) -> &AtomicBool {
        &self.stop
    }
    fn bed(&self, stage: Stage, t: f64, e: f64) {
        self.progress(
            "bed",
            vec![("time_s", t), ("kinetic_energy_per_grain_J", e)],
            stage.name().to_string(),
        )
    }
    fn sample(&self, x: &Sample, done: f64) {
        self.progress(
            "drop",
            vec![
                ("time_s", x.time_s),
                ("bottom_force_N", x.bottom_force_n),
                ("projectile_z_m", x.projectile_z_m),
                ("fraction", done),
            ],
            String::new(),
        )
    }
    fn finished(&self, c: &Case, sum: &Summary, secs: f64) {
        self.outbox.lock().unwrap().cases.push((
            c.index,
            c.id(),
            c.label(),
            sum.peak_bottom_force_n,
            secs,
            sum.end_reason.text(),
        ))
    }
}

impl Channel {
    fn say(&self, line: &str) {
        self.outbox.lock().unwrap().lines.push(line.to_string());
    }

    fn progress(&self, kind: &'static str, values: Vec<(&'static str, f64)>, stage: String) {
        self.outbox.lock().unwrap().progress = Some(Report {
            kind,
            values,
            stage,
        });
    }

    /// Hand what is waiting to `on_event(kind, info)`; without a callback, the lines go to
    /// Python's `sys.stderr` (a notebook shows them; the process's own stderr it does not).
    fn flush(&self, py: Python<'_>, on_event: Option<&Py<PyAny>>) -> PyResult<()> {
        let o = std::mem::take(&mut *self.outbox.lock().unwrap());
        let Some(f) = on_event else {
            if !o.lines.is_empty() {
                let stderr = py.import("sys")?.getattr("stderr")?;
                for l in &o.lines {
                    stderr.call_method1("write", (format!("{l}\n"),))?;
                }
            }
            return Ok(());
        };
        for l in o.lines {
            let d = PyDict::new(py);
            d.set_item("message", l)?;
            f.call1(py, ("say", d))?;
        }
        for (index, id, label, peak, secs, end) in o.cases {
            let d = PyDict::new(py);
            d.set_item("index", index)?;
            d.set_item("id", id)?;
            d.set_item("label", label)?;
            d.set_item("peak_bottom_force_N", peak)?;
            d.set_item("wall_s", secs)?;
            d.set_item("end_reason", end)?;
            f.call1(py, ("case", d))?;
        }
        if let Some(r) = o.progress {
            let d = PyDict::new(py);
            for (k, v) in r.values {
                d.set_item(k, v)?;
            }
            if !r.stage.is_empty() {
                d.set_item("stage", r.stage)?;
            }
            f.call1(py, (r.kind, d))?;
        }
        Ok(())
    }
}

/// Run `work` on a thread of its own with the GIL released (its request sizes the worker
/// threads); pass its progress to `on_event` and stop it on Ctrl-C or when the callback
/// raises. The result is the work's, or the Python exception that stopped it.
fn drive<T: Send>(
    py: Python<'_>,
    on_event: Option<&Py<PyAny>>,
    work: impl FnOnce(&Channel) -> sandbag::Result<T> + Send,
) -> PyResult<T> {
    let ch = Channel {
        outbox: Mutex::default(),
        stop: AtomicBool::new(false),
        done: AtomicBool::new(false),
    };
    let mut raised: Option<PyErr> = None;
    let joined = std::thread::scope(|scope| {
        let chr = &ch;
        let worker = scope.spawn(move || {
            let r = work(chr);
            chr.done.store(true, Ordering::SeqCst);
            r
        });
        loop {
            let finished = py.detach(|| {
                for _ in 0..10 {
                    if ch.done.load(Ordering::SeqCst) {
                        return true;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                ch.done.load(Ordering::SeqCst)
            });
            let checked = ch.flush(py, on_event).and_then(|_| py.check_signals());
            if let Err(e) = checked
                && raised.is_none()
            {
                // Stop as Ctrl-C on the command line does; keep waiting for the checkpoint.
                ch.stop.store(true, Ordering::SeqCst);
                raised = Some(e);
            }
            if finished {
                break;
            }
        }
        worker.join()
    });
    // What was said last (the "interrupted ... continue with" line among it).
    let flushed = ch.flush(py, on_event);
    let r = match joined {
        Ok(r) => r,
        Err(_) => return Err(PyRuntimeError::new_err("the simulation thread panicked")),
    };
    if let Some(e) = raised {
        return Err(e);
    }
    flushed?;
    r.map_err(py_err)
}

/// Run one scenario into a run folder (or, with `realisations` > 1, a study of one case on
/// that many beds). Returns (the folder, the divergence message or None).
#[pyfunction]
#[pyo3(signature = (scenario=None, preset=None, set=None, out=None, force=false, no_cache=false, threads=None, realisations=1, on_event=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scenario: Option<PathBuf>,
    preset: Option<String>,
    set: Option<&Bound<'_, PyDict>>,
    out: Option<PathBuf>,
    force: bool,
    no_cache: bool,
    threads: Option<usize>,
    realisations: usize,
    on_event: Option<Py<PyAny>>,
) -> PyResult<(String, Option<String>)> {
    let (s, label) = resolve(scenario, preset, set)?;
    let req = app::RunRequest {
        out,
        force,
        cache: cache(no_cache),
        threads,
        realisations,
        ..app::RunRequest::new(s, &label)
    };
    match drive(py, on_event.as_ref(), |ch| req.execute(ch))? {
        app::RunOutcome::Run { dir, report } => Ok((
            dir.display().to_string(),
            report.result.diverged.map(|d| d.to_string()),
        )),
        app::RunOutcome::Realisations { dir, .. } => Ok((dir.display().to_string(), None)),
    }
}

/// Continue an interrupted run from its folder's checkpoint.
#[pyfunction]
#[pyo3(signature = (path, threads=None, on_event=None))]
fn resume(
    py: Python<'_>,
    path: PathBuf,
    threads: Option<usize>,
    on_event: Option<Py<PyAny>>,
) -> PyResult<(String, Option<String>)> {
    let req = app::ResumeRequest {
        dir: path.clone(),
        threads,
    };
    let (_, report) = drive(py, on_event.as_ref(), |ch| req.execute(ch))?;
    Ok((
        path.display().to_string(),
        report.result.diverged.map(|d| d.to_string()),
    ))
}

/// Run a study into `out` (default studies/<name>): a built-in name or a study file, or with
/// `spec_json` the study file's contents as JSON (its `base` read relative to the current
/// folder). Returns the study folder.
#[pyfunction]
#[pyo3(signature = (study=None, out=None, realisations=None, jobs=None, case=None, no_cache=false, threads=None, on_event=None, spec_json=None))]
#[allow(clippy::too_many_arguments)]
fn study(
    py: Python<'_>,
    study: Option<String>,
    out: Option<PathBuf>,
    realisations: Option<Bound<'_, PyAny>>,
    jobs: Option<usize>,
    case: Option<String>,
    no_cache: bool,
    threads: Option<usize>,
    on_event: Option<Py<PyAny>>,
    spec_json: Option<String>,
) -> PyResult<String> {
    let source = match (study, spec_json) {
        (Some(name), None) => app::StudySource::Named(name),
        (None, Some(json)) => {
            let bad = |e: String| PyValueError::new_err(format!("study: {e}"));
            let v: serde_json::Value =
                serde_json::from_str(&json).map_err(|e| bad(e.to_string()))?;
            let t = toml::Value::try_from(v).map_err(|e| bad(e.to_string()))?;
            let text = toml::to_string(&t).map_err(|e| bad(e.to_string()))?;
            let mut spec = StudySpec::from_toml(&text).map_err(|e| py_err(e.into()))?;
            if spec.name.is_empty() {
                spec.name = "study".into();
            }
            spec.anchor_paths(std::path::Path::new("."));
            app::StudySource::Spec {
                spec: Box::new(spec),
                base_dir: PathBuf::from("."),
            }
        }
        _ => {
            return Err(PyValueError::new_err(
                "give a study's name or file, or its spec",
            ));
        }
    };
    // "auto" as on the command line; a number is a number of realisations, also for a
    // study whose file says "auto".
    let realisations = match realisations {
        None => None,
        Some(r) => Some(if let Ok(text) = r.extract::<String>() {
            text
        } else {
            match r.extract::<usize>() {
                Ok(0) | Err(_) => {
                    return Err(PyValueError::new_err(format!(
                        "realisations = {}: expected a number of realisations (at least 1) or \"auto\"",
                        r.repr().map_or("?".into(), |x| x.to_string())
                    )));
                }
                Ok(n) => n.to_string(),
            }
        }),
    };
    let mut req = app::StudyRequest {
        source,
        out,
        realisations,
        jobs,
        case: None,
        cache: cache(no_cache),
        threads,
    };
    // Read and expanded here, so that a bad study raises before any thread starts.
    let plan = req.plan().map_err(py_err)?;
    if let Some(asked) = case {
        let i = sandbag::study::spec::case_index(&plan.cases, &asked)
            .map_err(|why| PyValueError::new_err(format!("case = {asked:?}: {why}")))?;
        req.case = Some(i);
    }
    let (plan, _) = drive(py, on_event.as_ref(), |ch| req.execute(plan, ch))?;
    Ok(plan.out.display().to_string())
}

/// Merge a study folder's finished cases into study.csv, summary.csv and the report (what
/// `sandbag study collect` does). Returns the report's path and the cases still missing.
#[pyfunction]
fn collect(py: Python<'_>, path: PathBuf) -> PyResult<(String, Vec<usize>)> {
    let req = app::CollectRequest {
        dir: path,
        threads: None,
    };
    let (r, report) = drive(py, None, |ch| req.execute(ch))?;
    Ok((report.display().to_string(), r.missing))
}

/// The resolved scenario as JSON text (sections of keys, as in scenario.toml).
#[pyfunction]
#[pyo3(signature = (scenario=None, preset=None, set=None))]
fn show(
    scenario: Option<PathBuf>,
    preset: Option<String>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let (s, _) = resolve(scenario, preset, set)?;
    let v: toml::Value = toml::from_str(&s.to_toml())
        .map_err(|e| PyRuntimeError::new_err(format!("scenario TOML: {e}")))?;
    serde_json::to_string(&v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// What the scenario derives (time step, each contact's law and damping, grain count, cost),
/// as JSON text: what `sandbag show` prints below the keys, by name.
#[pyfunction]
#[pyo3(signature = (scenario=None, preset=None, set=None))]
fn derived(
    scenario: Option<PathBuf>,
    preset: Option<String>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let (s, _) = resolve(scenario, preset, set)?;
    let v = sandbag::setup::derived::values(&s).map_err(py_err)?;
    serde_json::to_string(&v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The damping A for a grain pair, as JSON text (`sandbag calibrate`).
#[pyfunction]
#[pyo3(signature = (restitution=0.8, diameter=4.5e-3, speed=sandbag::REFERENCE_SPEED, alpha=0.2))]
fn calibrate(restitution: f64, diameter: f64, speed: f64, alpha: f64) -> PyResult<String> {
    let c = sandbag::setup::calibration::calibrate(restitution, diameter, speed, alpha)
        .map_err(py_err)?;
    serde_json::to_string(&c).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The user's bed cache, unless `no_cache`.
fn cache(no_cache: bool) -> Option<PathBuf> {
    (!no_cache).then(sandbag::setup::cache::cache_dir)
}

/// The bed cache's folder (`SANDBAG_CACHE`, else the user's cache folder).
#[pyfunction]
fn cache_dir() -> String {
    sandbag::setup::cache::cache_dir().display().to_string()
}

/// Every scenario key.
#[pyfunction]
fn keys() -> Vec<String> {
    Scenario::keys()
}

/// The study file of a built-in study, or None.
#[pyfunction]
fn builtin_study(name: &str) -> Option<&'static str> {
    sandbag::study::builtin::builtin_text(name)
}

#[pymodule]
fn _sandbag(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The memory profile the command line runs and is benchmarked with.
    app::one_heap();
    m.add("DivergedError", m.py().get_type::<DivergedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(collect, m)?)?;
    m.add_function(wrap_pyfunction!(show, m)?)?;
    m.add_function(wrap_pyfunction!(derived, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(cache_dir, m)?)?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_study, m)?)?;
    Ok(())
}
