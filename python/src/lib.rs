//! `tendon._tendon`: the native half of the Python package. The Python half (`tendon/__init__.py`)
//! turns tables into DataFrames and results into objects; this half holds the library's values and
//! guards every call: a Rust panic becomes a Python exception, never an abort.

mod convert;
mod system;

use convert::{table_dict, to_toml};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;
use tendon::drive::{self, Cancel, RunOptions, Status};
use tendon::exit::{Classified, ErrorClass};
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

create_exception!(
    _tendon,
    TendonError,
    PyException,
    "A tendon command's failure; `exit_status` is the command line's."
);
create_exception!(
    _tendon,
    InputError,
    TendonError,
    "Bad input: a scenario, a key, a value, a file to read (exit status 2)."
);
create_exception!(
    _tendon,
    SolverError,
    TendonError,
    "A run that could not reach its end (exit status 1); `.results` holds what was computed."
);
create_exception!(_tendon, OutputError, TendonError, "Results that could not be written (exit status 3).");

/// The exception of an error class, with the command line's message.
fn class_error(class: ErrorClass, message: String) -> PyErr {
    match class {
        ErrorClass::Input => InputError::new_err(message),
        ErrorClass::Solver => SolverError::new_err(message),
        ErrorClass::Output => OutputError::new_err(message),
    }
}

/// A library error as the exception of its class.
fn raise(e: impl Classified) -> PyErr {
    class_error(e.class(), e.to_string())
}

fn input(message: String) -> PyErr {
    InputError::new_err(message)
}

/// The panic's message, for the exception that replaces it.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

fn internal(payload: &(dyn std::any::Any + Send)) -> PyErr {
    PyRuntimeError::new_err(format!("tendon: internal error (a bug, please report it): {}", panic_message(payload)))
}

/// Run `f`, a panic in it becoming a RuntimeError.
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| Err(internal(payload.as_ref())))
}

/// Run `work` on a thread of its own with the GIL released, checking Python's signals every 20 ms
/// on this one: a signal handler that raises (Ctrl-C's KeyboardInterrupt) sets `cancel`, the work
/// stops between two steps and returns what it has, and the exception comes back beside it.
fn watched<T: Send>(py: Python<'_>, cancel: &Cancel, work: impl FnOnce() -> T + Send) -> PyResult<(T, Option<PyErr>)> {
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        scope.spawn(move || {
            let _ = tx.send(catch_unwind(AssertUnwindSafe(work)));
        });
        // Behind a mutex only so that the closure run without the GIL may borrow it (it is Send).
        let rx = std::sync::Mutex::new(rx);
        let mut raised = None;
        loop {
            let received = py.allow_threads(|| match rx.lock() {
                Ok(rx) => rx.recv_timeout(Duration::from_millis(20)),
                Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
            });
            match received {
                Ok(Ok(value)) => return Ok((value, raised)),
                Ok(Err(payload)) => return Err(internal(payload.as_ref())),
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "tendon: internal error: the solve's thread ended without a result",
                    ))
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if raised.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.cancel(2);
                            raised = Some(e);
                        }
                    }
                }
            }
        }
    })
}

/// A validated scenario: its scene and its figure requests. Made only by the parser, changed only
/// by `replace`.
#[pyclass(module = "tendon._tendon", name = "Scene", frozen)]
pub struct PyScene {
    pub(crate) scenario: Scenario,
}

#[pymethods]
impl PyScene {
    /// Read and validate a scenario file (errors: InputError naming the file, key and what is allowed).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        guard(|| Ok(Self { scenario: Scenario::from_file(&path, &Overrides::default()).map_err(raise)? }))
    }

    /// Parse and validate scenario text; `file` names it in errors, `name` is the scene's name.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<text>", name = "scene"))]
    fn from_toml(text: &str, file: &str, name: &str) -> PyResult<Self> {
        guard(|| Ok(Self { scenario: Scenario::from_toml(text, file, name, &Overrides::default()).map_err(raise)? }))
    }

    /// A scenario from a dict of the file's tables and keys, validated as the file would be.
    #[staticmethod]
    #[pyo3(signature = (d, name = "scene"))]
    fn from_dict(d: &Bound<'_, PyDict>, name: &str) -> PyResult<Self> {
        guard(|| {
            let table = match to_toml(d.as_any(), "")? {
                toml::Value::Table(t) => t,
                _ => unreachable!("a dict is a table"),
            };
            let text = toml::to_string(&table).map_err(|e| input(format!("<dict>: {e}")))?;
            // The text is made here: errors name the dict's keys, not lines of that text.
            let scenario = Scenario::from_toml(&text, "<dict>", name, &Overrides::default()).map_err(|mut e| {
                e.file = "<dict>".into();
                raise(e)
            })?;
            Ok(Self { scenario })
        })
    }

    /// This scene with keys set by dotted path, {"material.E_f": 2.5, "mesh.cells": 800}: the same
    /// checks and messages as the command line.
    fn replace(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        guard(|| {
            let mut pairs = Vec::new();
            for (key, value) in values.iter() {
                let key: String =
                    key.extract().map_err(|_| input("replace: keys must be dotted key paths (str)".into()))?;
                let value = to_toml(&value, &key)?;
                pairs.push((key, value));
            }
            let pairs: Vec<(&str, toml::Value)> = pairs.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
            Ok(Self { scenario: self.scenario.replace(&pairs).map_err(raise)? })
        })
    }

    /// The scene's name (the file stem).
    #[getter]
    fn name(&self) -> &str {
        self.scenario.scene().name()
    }

    /// The file it was read from, as errors name it.
    #[getter]
    fn file(&self) -> &str {
        self.scenario.scene().file()
    }

    /// The scenario's text.
    #[getter]
    fn source(&self) -> &str {
        self.scenario.scene().source()
    }

    /// The stress laws it runs, in order.
    #[getter]
    fn models(&self) -> Vec<&'static str> {
        self.scenario.scene().models().iter().map(|m| m.name()).collect()
    }

    /// `[mesh] cells`.
    #[getter]
    fn cells(&self) -> usize {
        self.scenario.scene().cells()
    }

    /// The value the scenario's text gives at a dotted key path (None where the default applies).
    fn get(&self, py: Python<'_>, path: &str) -> PyResult<PyObject> {
        match self.scenario.scene().source_value(path) {
            Some(v) => convert::toml_to_py(py, &v),
            None => Ok(py.None()),
        }
    }

    /// The semi-discrete system of one model (the driver's own grid).
    fn system(&self, model: &str) -> PyResult<system::System> {
        guard(|| system::System::new(self.scenario.scene(), model))
    }

    fn __repr__(&self) -> String {
        let s = self.scenario.scene();
        format!("Scene({:?}, models={:?}, cells={})", s.name(), self.models(), s.cells())
    }
}

/// A run's results, as the library holds them (the Python `Results` wraps this).
#[pyclass(module = "tendon._tendon", frozen)]
pub struct RunResults {
    scenario: Scenario,
    options: RunOptions,
    results: drive::Results,
}

#[pymethods]
impl RunResults {
    /// Per model: name, status, t_reached, message and its tables as dicts of arrays.
    fn models<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for m in &self.results.models {
            let d = PyDict::new(py);
            d.set_item("name", m.model.name())?;
            // The library keeps its tables for `write`: numpy gets a copy, the crossing's only one.
            for (key, table) in m.tables() {
                d.set_item(key, table.clone().map(|t| table_dict(py, t)).transpose()?)?;
            }
            let dense = PyDict::new(py);
            for (kind, table) in &m.dense {
                dense.set_item(*kind, table_dict(py, table.clone())?)?;
            }
            d.set_item("dense", dense)?;
            match &m.status {
                Status::Completed => {
                    d.set_item("status", "completed")?;
                    d.set_item("t_reached", m.phases.last().map_or(0.0, |p| p.t_end))?;
                    d.set_item("message", py.None())?;
                }
                Status::Failed { t_reached, error } => {
                    let interrupted = error.kind() == drive::FailureKind::Interrupted;
                    d.set_item("status", if interrupted { "interrupted" } else { "failed" })?;
                    d.set_item("t_reached", *t_reached)?;
                    d.set_item("message", error.report(m.model.name(), *t_reached))?;
                }
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// run.json's content, as JSON text.
    fn record_json(&self) -> String {
        let record =
            tendon::output::run_record(self.scenario.scene(), &self.options, &self.results, serde_json::Value::Null);
        record.to_string()
    }

    /// Whether every model reached its end.
    fn completed(&self) -> bool {
        self.results.completed()
    }

    /// Write the result set into `dir` as `tendon run` does (claimed, staged, swapped into place);
    /// the folder where it went.
    #[pyo3(signature = (dir, force = false))]
    fn write(&self, dir: PathBuf, force: bool) -> PyResult<PathBuf> {
        guard(|| {
            let scene = self.scenario.scene();
            let content = tendon::output::scene_content(scene, &self.options, false);
            let writes = tendon::output::planned_files(scene, &self.options);
            let mut set = tendon::output::ResultSet::claim(
                &dir,
                &content,
                &tendon::output::content_hash(&content),
                &writes,
                force,
            )
            .map_err(raise)?;
            let failed =
                |e| OutputError::new_err(format!("{}; {} keeps what it held before", set.in_target(e), dir.display()));
            tendon::output::write_results(set.staging(), scene, &self.options, &self.results).map_err(failed)?;
            set.commit(self.results.completed()).map_err(|e| OutputError::new_err(e.to_string()))
        })
    }
}

/// Run every model of the scene (its models on two threads, as `tendon run`), the GIL released;
/// returns the results and the exception a signal handler raised meanwhile, if any.
#[pyfunction]
fn run(py: Python<'_>, scene: &PyScene) -> PyResult<(RunResults, Option<PyErr>)> {
    guard(|| {
        let scenario = scene.scenario.clone();
        if scenario.scene().models().is_empty() {
            return Err(input(format!(
                "{}: models: this scenario has no models to run (it tabulates laws: use tendon.laws)",
                scenario.scene().file()
            )));
        }
        let cancel = Cancel::new();
        let options = scenario.run_options(cancel.clone());
        let (results, raised) = watched(py, &cancel, || {
            use rayon::prelude::*;
            let s = &scenario.scene();
            drive::Results { models: s.models().par_iter().map(|&m| drive::run_model(s, m, &options)).collect() }
        })?;
        Ok((RunResults { scenario, options: RunOptions { cancel: Cancel::new(), ..options }, results }, raised))
    })
}

/// The `[laws]` tabulation: (labels, law names, the numeric columns as a dict of arrays).
#[pyfunction]
fn laws<'py>(py: Python<'py>, scene: &PyScene) -> PyResult<(Vec<String>, Vec<&'static str>, Bound<'py, PyDict>)> {
    guard(|| {
        let s = &scene.scenario.scene();
        let laws = s.laws().ok_or_else(|| {
            input(format!("{}: [laws]: missing: this scenario has no [laws] section to tabulate", s.file()))
        })?;
        let rows = tendon::output::tabulate_laws(laws);
        Ok((rows.labels, rows.laws, table_dict(py, rows.numbers)?))
    })
}

/// sweep.csv's path and the scenes ran, reused, failed and missing.
type SweepCounts = (PathBuf, usize, usize, usize, usize);

/// Run a sweep file into `out` as `tendon sweep` does; returns (sweep.csv's path, ran, reused,
/// failed, missing) and a signal's exception.
#[pyfunction]
#[pyo3(signature = (path, out, jobs = None, keep_all = false))]
fn sweep(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    keep_all: bool,
) -> PyResult<(SweepCounts, Option<PyErr>)> {
    guard(|| {
        let plan = tendon::sweep::read(&path).map_err(raise)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let jobs = match jobs {
            Some(0) => return Err(input("jobs: 0 is not allowed: give at least one thread".into())),
            Some(j) if j > 4 * cores => {
                return Err(input(format!("jobs: {j} is not allowed: at most {} threads (4 per core)", 4 * cores)))
            }
            Some(j) => j,
            None => cores,
        };
        let memory = tendon::scene::memory::bytes_needed;
        if let Some(largest) =
            plan.scenes().iter().min_by_key(|p| std::cmp::Reverse(memory(p.scene(), p.scene().cells())))
        {
            let at_once = jobs.min(plan.scenes().len());
            tendon::scene::memory::check_sweep(largest.scene(), largest.index(), at_once, &path.display().to_string())
                .map_err(raise)?;
        }
        let cancel = Cancel::new();
        let options = tendon::sweep::Options {
            out: out.clone(),
            jobs,
            shard: None,
            keep_all,
            progress: false,
            cancel: cancel.clone(),
        };
        let (outcome, raised) = watched(py, &cancel, || tendon::sweep::run(&plan, &options))?;
        let (_, summary) = outcome.map_err(raise)?;
        let counts = (out.join("sweep.csv"), summary.ran, summary.reused, summary.failed, summary.missing);
        Ok((counts, raised))
    })
}

/// Compare two result tables as `tendon compare` does: a dict of the comparison.
#[pyfunction]
#[pyo3(signature = (reference, other, columns = None, tol = None, allow_partial = false))]
fn compare<'py>(
    py: Python<'py>,
    reference: PathBuf,
    other: PathBuf,
    columns: Option<Vec<String>>,
    tol: Option<f64>,
    allow_partial: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use tendon::analysis::compare::{compare_files, format_report, CompareOptions};
    guard(|| {
        if let Some(tol) = tol.filter(|tol| !(tol.is_finite() && *tol >= 0.0)) {
            return Err(input(format!("tol: {tol} is not allowed: must be a finite number >= 0")));
        }
        let opts = CompareOptions { columns, tol, allow_partial };
        let c = compare_files(&reference, &other, &opts).map_err(raise)?;
        let d = PyDict::new(py);
        d.set_item("passes", c.passes())?;
        d.set_item("max_abs", c.max_abs())?;
        d.set_item("failures", c.failures())?;
        d.set_item("report", format_report(&c))?;
        let columns = PyDict::new(py);
        for col in &c.columns {
            let e = PyDict::new(py);
            e.set_item("max_abs", col.max_abs)?;
            e.set_item("max_rel", col.max_rel)?;
            e.set_item("rms", col.l2)?;
            e.set_item("at_t", col.at_t)?;
            e.set_item("at_Z", col.at_z)?;
            columns.set_item(&col.column, e)?;
        }
        d.set_item("columns", columns)?;
        Ok(d)
    })
}

/// Fit a fit file's parameters as `tendon fit` does (without writing): a dict of the fit.
#[pyfunction]
#[pyo3(signature = (path, jobs = None))]
fn fit<'py>(py: Python<'py>, path: PathBuf, jobs: Option<usize>) -> PyResult<(Bound<'py, PyDict>, Option<PyErr>)> {
    guard(|| {
        let file = tendon::fit::read(&path).map_err(raise)?;
        if jobs == Some(0) {
            return Err(input("jobs: 0 is not allowed: give at least one thread".into()));
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.unwrap_or(cores))
            .build()
            .map_err(|e| OutputError::new_err(format!("cannot start threads: {e}")))?;
        // A fit has no cancellation handle: a signal is reported once it ends.
        let (found, raised) = watched(py, &Cancel::new(), || pool.install(|| tendon::fit::fit(&file)))?;
        let d = PyDict::new(py);
        let s = &found.statistics;
        d.set_item("parameters", file.parameters.iter().map(|p| p.path.clone()).collect::<Vec<_>>())?;
        d.set_item("estimate", found.estimate.clone())?;
        d.set_item("std_error", s.std_error.clone())?;
        d.set_item("ci95", s.ci95.clone())?;
        d.set_item("chi2", s.chi2)?;
        d.set_item("dof", s.dof)?;
        d.set_item("unidentifiable", s.unidentifiable.clone())?;
        d.set_item("converged", found.converged())?;
        d.set_item("stop", found.outcome.stop.describe())?;
        d.set_item("iterations", found.outcome.iterations)?;
        d.set_item("runs", found.runs)?;
        Ok((d, raised))
    })
}

#[pymodule]
fn _tendon(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TendonError", py.get_type::<TendonError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add_class::<PyScene>()?;
    m.add_class::<RunResults>()?;
    m.add_class::<system::System>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(laws, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
