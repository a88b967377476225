//! `formctl.Scenario`: a validated scenario together with the document it
//! came from, so that `with_values` edits the document exactly as `--set`
//! edits the file.

use crate::scenario_error;
use formctl_io::scenario::{
    SHIPPED, Scenario, ScenarioError, ScenarioErrors, apply_override, apply_overrides,
    parse_scenario, scenario_from_table,
};
use numpy::{IntoPyArray, PyArray2, ndarray::Array2};
use pyo3::exceptions::{PyOverflowError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyString};
use std::path::Path;
use toml::{Table, Value};

/// A validated scenario: a formation problem (gains, graph, formation), its
/// target, its initial positions and its run settings.
///
/// Make one with `Scenario.load(path)`, `Scenario.from_toml(text)` or
/// `Scenario.preset(name)`; derive others with `with_values`. Invalid input
/// raises `ScenarioError`, whose `.errors` names every key that is wrong.
/// A Scenario is immutable.
#[pyclass(frozen, module = "formctl", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    /// The document as read, with every override applied so far.
    doc: Table,
    /// What it validates to.
    inner: Scenario,
}

/// Reads a scenario file; a file that cannot be read is an error on the
/// key `file`, as `formctl run` reports it.
pub fn read_file(path: &Path) -> Result<String, ScenarioErrors> {
    std::fs::read_to_string(path).map_err(|e| {
        ScenarioError::new(
            "file",
            format!("cannot read scenario file `{}`: {e}", path.display()),
        )
        .into()
    })
}

/// The shipped scenarios' names (file names without `.toml`).
pub fn preset_names() -> Vec<String> {
    SHIPPED
        .iter()
        .map(|(file, _)| file.trim_end_matches(".toml").to_string())
        .collect()
}

impl PyScenario {
    /// Validates a scenario text, keeping its document.
    pub fn parse(text: &str) -> Result<PyScenario, ScenarioErrors> {
        // Validation from the text itself, so errors carry line numbers.
        let inner = parse_scenario(text)?;
        let doc = apply_overrides(text, &[])?;
        Ok(PyScenario { doc, inner })
    }

    /// The validated scenario.
    pub fn inner(&self) -> &Scenario {
        &self.inner
    }

    /// The document (with the overrides applied so far).
    pub fn document(&self) -> &Table {
        &self.doc
    }

    /// This document with `key=value` overrides applied in order (as
    /// `--set` applies them); every malformed override is reported.
    pub fn document_with(&self, sets: &[String]) -> Result<Table, ScenarioErrors> {
        let mut doc = self.doc.clone();
        let errors: Vec<ScenarioError> = sets
            .iter()
            .filter_map(|s| apply_override(&mut doc, s).err())
            .collect();
        if errors.is_empty() {
            Ok(doc)
        } else {
            Err(ScenarioErrors(errors))
        }
    }

    /// Validates an edited document.
    pub fn from_document(doc: Table) -> Result<PyScenario, ScenarioErrors> {
        let inner = scenario_from_table(&doc)?;
        Ok(PyScenario { doc, inner })
    }

    /// A new scenario: [`PyScenario::document_with`], validated.
    pub fn with_sets(&self, sets: &[String]) -> Result<PyScenario, ScenarioErrors> {
        PyScenario::from_document(self.document_with(sets)?)
    }
}

/// A Python value as the TOML value `--set` would be given: bools, ints,
/// floats, strings, sequences (lists, tuples, NumPy arrays) and mappings
/// (inline tables), nested.
pub(crate) fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> Result<Value, ScenarioError> {
    let bad = |what: String| ScenarioError::new(key, what);
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract::<bool>().unwrap_or_default()));
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v
            .extract()
            .map_err(|e| bad(format!("cannot read the number: {e}")))?;
        return Ok(Value::Float(f));
    }
    if v.is_instance_of::<PyString>() {
        let s: String = v
            .extract()
            .map_err(|e| bad(format!("cannot read the string: {e}")))?;
        return Ok(Value::String(s));
    }
    if let Ok(b) = v.extract::<bool>() {
        // NumPy's bool_.
        return Ok(Value::Boolean(b));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = Table::new();
        for (k, item) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| bad(format!("a table's keys must be strings, not {k}")))?;
            let item = toml_value(&format!("{key}.{k}"), &item)?;
            t.insert(k, item);
        }
        return Ok(Value::Table(t));
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        let values = items
            .iter()
            .enumerate()
            .map(|(k, item)| toml_value(&format!("{key}[{k}]"), item))
            .collect::<Result<Vec<_>, _>>()?;
        return Ok(Value::Array(values));
    }
    match v.extract::<i64>() {
        Ok(i) => return Ok(Value::Integer(i)),
        Err(e) if e.is_instance_of::<PyOverflowError>(v.py()) => {
            return Err(bad(format!("the integer {v} does not fit in 64 bits")));
        }
        Err(_) => {}
    }
    if let Ok(f) = v.extract::<f64>() {
        // Other real numbers (NumPy's float32, ...).
        return Ok(Value::Float(f));
    }
    let type_name = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    Err(bad(format!(
        "cannot set a value of type {type_name} ({v}): give a bool, int, float, str, list or dict"
    )))
}

/// `key=value` for `apply_override`, the value written as TOML.
pub fn assignment(key: &str, v: &Bound<'_, PyAny>) -> Result<String, ScenarioError> {
    Ok(format!("{key}={}", toml_value(key, v)?))
}

/// The entries of a mapping, in its order, keyed by dotted scenario keys; a
/// key that is not a string is an error in `errors`.
pub fn keyed_items<'py>(
    mapping: &Bound<'py, PyAny>,
    errors: &mut Vec<ScenarioError>,
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let mut out = Vec::new();
    for item in mapping.call_method0("items")?.try_iter()? {
        let (k, v): (Bound<'py, PyAny>, Bound<'py, PyAny>) = item?.extract()?;
        match k.extract::<String>() {
            Ok(key) => out.push((key, v)),
            Err(_) => errors.push(ScenarioError::new(
                k.to_string(),
                "a key must be a string such as \"controller.c\"",
            )),
        }
    }
    Ok(out)
}

/// The `key=value` overrides of a mapping, in its order.
pub fn assignments(values: &Bound<'_, PyAny>) -> PyResult<Result<Vec<String>, ScenarioErrors>> {
    let mut errors = Vec::new();
    let mut sets = Vec::new();
    for (key, v) in keyed_items(values, &mut errors)? {
        match assignment(&key, &v) {
            Ok(s) => sets.push(s),
            Err(e) => errors.push(e),
        }
    }
    Ok(if errors.is_empty() {
        Ok(sets)
    } else {
        Err(ScenarioErrors(errors))
    })
}

#[pymethods]
impl PyScenario {
    /// Scenario.load(path) -> Scenario
    ///
    /// Reads and validates a scenario file (TOML; every key is documented
    /// in docs/scenario.md). Raises ScenarioError naming every key that is
    /// wrong, or the key `file` when the file cannot be read.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyScenario> {
        read_file(&path)
            .and_then(|text| PyScenario::parse(&text))
            .map_err(|e| scenario_error(py, &e))
    }

    /// Scenario.from_toml(text) -> Scenario
    ///
    /// Validates a scenario given as TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<PyScenario> {
        PyScenario::parse(text).map_err(|e| scenario_error(py, &e))
    }

    /// Scenario.preset(name) -> Scenario
    ///
    /// One of the scenarios shipped in scenarios/, by name:
    /// "paper-continuous", "paper-sampled" (the paper's Section V), and the
    /// others formctl.presets() lists.
    #[staticmethod]
    fn preset(py: Python<'_>, name: &str) -> PyResult<PyScenario> {
        let file = format!("{}.toml", name.trim_end_matches(".toml"));
        let Some((_, text)) = SHIPPED.iter().find(|(f, _)| *f == file) else {
            return Err(PyValueError::new_err(format!(
                "no shipped scenario `{name}`: the presets are {}",
                preset_names().join(", ")
            )));
        };
        PyScenario::parse(text).map_err(|e| scenario_error(py, &e))
    }

    /// with_values(values) -> Scenario
    ///
    /// A new Scenario with keys set as `formctl run --set KEY=VALUE` sets
    /// them, in the mapping's order, then validated; this one is unchanged.
    /// Keys are dotted paths (`"simulation.period"`, `"controller.c"`,
    /// `"formation.radii[2]"`, `"initial.random.seed"`; formctl.known_keys()
    /// lists them); values are bools, numbers, strings, lists or dicts.
    /// Raises ScenarioError naming each key that is unknown, malformed or
    /// invalid.
    fn with_values(&self, py: Python<'_>, values: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        assignments(values)?
            .and_then(|sets| self.with_sets(&sets))
            .map_err(|e| scenario_error(py, &e))
    }

    /// to_toml() -> str
    ///
    /// The resolved scenario, as `formctl run` writes it to scenario.toml:
    /// presets as points, random initial positions written out with their
    /// seed, every default explicit. Loading it gives the same scenario,
    /// bit for bit.
    fn to_toml(&self) -> String {
        self.inner.to_resolved_toml()
    }

    /// The scenario's `name`.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// N, the number of agents.
    #[getter]
    fn agents(&self) -> usize {
        self.inner.agents()
    }

    /// The measurement graph's edges, shape (E, 2), int64: row k is
    /// (i, j), agent i measures agent j, numbered 1..N as in files.
    #[getter]
    fn edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        edge_array(py, &self.inner)
    }

    /// The simulation mode: "continuous" or "sampled".
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.simulation().mode.name()
    }

    /// The seed of the initial positions (None for explicit positions
    /// without a recorded seed).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.inner.seed()
    }

    /// What is allowed but questionable, as `formctl run` prints it:
    /// Theorem 1's `c > c_min` failing, a period outside Theorem 2's bound,
    /// and the like (formctl.check adds the winding and the true sampled
    /// stability boundary).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.warnings()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, agents={}, edges={}, mode={:?})",
            self.inner.name(),
            self.inner.agents(),
            self.inner.topology().edges().len(),
            self.mode()
        )
    }
}

/// The edges of a scenario's graph, (E, 2), 1-based.
pub fn edge_array<'py>(py: Python<'py>, s: &Scenario) -> Bound<'py, PyArray2<i64>> {
    let edges = s.topology().edges();
    let flat: Vec<i64> = edges
        .iter()
        .flat_map(|e| [e.i as i64 + 1, e.j as i64 + 1])
        .collect();
    Array2::from_shape_vec((edges.len(), 2), flat)
        .expect("two entries per edge")
        .into_pyarray(py)
}
