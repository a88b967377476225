//! `formctl._formctl`: the Python extension module behind the `formctl`
//! package (see `python/formctl/__init__.py` and the `.pyi` stubs).
//!
//! It has no simulation logic of its own. Scenarios are read, overridden
//! (the `--set` keys) and validated by `formctl_io::scenario`, checked by
//! `formctl_io::check`, run by `formctl_sim::Simulation::run` (whichever
//! engine the scenario selects), and written by `formctl_io::runner`; this
//! crate converts between those types and Python objects. Every array it
//! returns is a copy owned by Python, and every long computation releases
//! the GIL.
#![warn(missing_docs)]

mod json;
mod result;
mod scenario;
mod sweep;

use formctl_io::check::{check_scenario, check_text};
use formctl_io::output::ErrorSeries;
use formctl_io::scenario::ScenarioErrors;
use formctl_sim::{Recording, SimError};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::path::PathBuf;
use std::time::Instant;

use result::RunResult;
use scenario::PyScenario;

create_exception!(
    formctl,
    ScenarioError,
    PyValueError,
    "An invalid scenario (or override, or sweep): a `ValueError` whose `.errors` lists every problem as `(key, message)`, the key a dotted path such as `controller.mu` or `formation.radii[2]`."
);
create_exception!(
    formctl,
    SimulationError,
    PyRuntimeError,
    "The library refused to build or run a simulation: a `RuntimeError`. Not a divergence: a run that diverges returns normally, with `metrics[\"diverged\"]` set."
);

/// A `ScenarioError` carrying every error as `(key, message)` in `.errors`;
/// the message is one `key: message` line per error.
pub(crate) fn scenario_error(py: Python<'_>, errors: &ScenarioErrors) -> PyErr {
    let err = ScenarioError::new_err(errors.to_string());
    let list: Vec<(String, String)> = errors
        .iter()
        .map(|e| (e.field.clone(), e.message.clone()))
        .collect();
    match PyList::new(py, list).and_then(|l| err.value(py).setattr("errors", l)) {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// A `SimulationError` with the library's message.
pub(crate) fn simulation_error(e: &SimError) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// `check(scenario, strict=False)`: what `formctl check --json` prints, as
/// a dict.
///
/// `scenario` is a `Scenario`, or the path of a scenario file, which may be
/// invalid: its report then has `ok` false and every error in `errors`
/// (a `Scenario` is valid by construction). `strict` makes every warning
/// an error, as `--strict` does. Keys: `ok`, `errors` (a list of
/// `{"field", "message"}`), `warnings`, `admissible`, `spanning_tree`
/// (`exists`, `roots`, `unreachable`), `bounds` (`c`, `c_min`,
/// `c_satisfied`, `M`, `h_max_paper`, `period`, `period_within_h_max`,
/// `rotation_rate`, `direction`). The GIL is released while it checks.
#[pyfunction]
#[pyo3(signature = (scenario, strict = false))]
fn check<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    strict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let report = if let Ok(sc) = scenario.cast::<PyScenario>() {
        let sc = sc.get();
        py.detach(|| check_scenario(sc.inner(), strict))
    } else {
        let path: PathBuf = scenario.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(
                "check() takes a formctl.Scenario or the path of a scenario file",
            )
        })?;
        let text = scenario::read_file(&path).map_err(|e| scenario_error(py, &e))?;
        py.detach(|| check_text(&text, &[], strict))
    };
    json::to_python(py, &report.to_json())
}

/// `run(scenario, mode=None)`: runs the scenario and returns a `RunResult`.
///
/// `mode` (`"continuous"` or `"sampled"`, or any value `simulation.mode`
/// accepts) overrides the file's mode exactly as `formctl run --mode`
/// does. The engine is the one the scenario selects (`simulation.engine`).
/// The GIL is released while the simulation runs, so other Python threads
/// go on. A run that diverges returns normally: `metrics["diverged"]` is
/// `{"t", "agent", "reason"}` and the arrays stop at that time.
#[pyfunction]
#[pyo3(signature = (scenario, mode = None))]
fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyScenario>,
    mode: Option<&str>,
) -> PyResult<RunResult> {
    let sc = match mode {
        Some(m) => scenario
            .get()
            .with_sets(&[format!("simulation.mode={m}")])
            .map_err(|e| scenario_error(py, &e))?,
        None => scenario.get().clone(),
    };
    let finished = py.detach(|| {
        let sim = sc.inner().simulation_spec()?;
        let mut recording = Recording::default();
        let started = Instant::now();
        let report = sim.run(&mut recording)?;
        let wall_time_s = started.elapsed().as_secs_f64();
        let errors = ErrorSeries::of(&recording, sc.inner());
        let metrics = formctl_io::output::metrics_json(sc.inner(), &report, wall_time_s);
        Ok::<_, SimError>(result::Finished {
            report,
            recording,
            errors,
            metrics,
            wall_time_s,
        })
    });
    let finished = finished.map_err(|e| simulation_error(&e))?;
    RunResult::new(py, sc, finished)
}

/// Every key `Scenario.with_values` (and `--set`) accepts, as dotted paths
/// (`controller.c`, `initial.random.seed`, ...). Entries of an array are
/// set with an index after the key (`formation.radii[2]`).
#[pyfunction]
fn known_keys() -> Vec<String> {
    formctl_io::scenario::KNOWN_KEYS
        .iter()
        .flat_map(|(table, keys)| {
            keys.iter().filter_map(move |k| {
                let full = if table.is_empty() {
                    k.to_string()
                } else {
                    format!("{table}.{k}")
                };
                // A key that names a table is listed through its own keys.
                let is_table = formctl_io::scenario::KNOWN_KEYS
                    .iter()
                    .any(|(t, _)| *t == full);
                (!is_table).then_some(full)
            })
        })
        .collect()
}

/// The names `Scenario.preset` accepts: the scenarios shipped in
/// `scenarios/`.
#[pyfunction]
fn presets() -> Vec<String> {
    scenario::preset_names()
}

/// The extension module.
#[pymodule]
fn _formctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<RunResult>()?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_columns, m)?)?;
    m.add_function(wrap_pyfunction!(known_keys, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    Ok(())
}
