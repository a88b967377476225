//! `formctl.sweep`: the sweep of `formctl sweep`, from Python.
//!
//! The scenario (with `mode` folded in as `--mode` folds it), `vary` and
//! `seeds` make a [`SweepDefinition`]; [`Plan::new`] validates every grid
//! point and every seed's start, and [`formctl_io::sweep::run_rows`] runs
//! it through `formctl_sim::batch` and computes the rows, exactly as
//! `formctl sweep` does before it writes `runs.csv`. So run `k` is grid
//! point `k / S` with the `k % S`-th seed, its row is what
//! `formctl run BASE --set ...` measures, bit for bit, whatever the thread
//! count, and the columns are `runs.csv`'s. This module only converts
//! between Python objects and those types.

use crate::scenario::{PyScenario, keyed_items, toml_value};
use crate::{SimulationError, scenario_error};
use formctl_io::scenario::{ScenarioError, ScenarioErrors, apply_override};
use formctl_io::sweep::{
    Plan, RunRow, Seeds, SweepDefinition, Vary, parse_seeds, run_rows, shard_runs, spec,
};
use formctl_sim::batch::BatchOptions;
use numpy::IntoPyArray;
use numpy::ndarray::Array1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyRange, PyString};
use toml::{Table, Value};

/// The sweep module names the command line's options; Python names the
/// arguments.
fn python_field(e: ScenarioError) -> ScenarioError {
    match e.field.as_str() {
        "--seeds" => ScenarioError::new("seeds", e.message),
        "--vary" => ScenarioError::new("vary", e.message),
        _ => e,
    }
}

fn python_errors(e: ScenarioErrors) -> ScenarioErrors {
    ScenarioErrors(e.into_iter().map(python_field).collect())
}

/// `vary` as the sweep's varied keys, each checked against `base` as
/// `--vary` checks it.
fn read_vary(
    base: &Table,
    vary: Option<&Bound<'_, PyAny>>,
) -> PyResult<Result<Vec<Vary>, ScenarioErrors>> {
    let Some(vary) = vary else {
        return Ok(Ok(Vec::new()));
    };
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for (key, values) in keyed_items(vary, &mut errors)? {
        let given: Vec<Bound<'_, PyAny>> = match values.try_iter() {
            Ok(it) if !values.is_instance_of::<PyString>() => it.collect::<PyResult<_>>()?,
            _ => {
                errors.push(ScenarioError::new(
                    &key,
                    format!("vary: give a list of values for `{key}`, not {values}"),
                ));
                continue;
            }
        };
        let mut list = Vec::with_capacity(given.len());
        let mut ok = true;
        for v in &given {
            match toml_value(&key, v) {
                Ok(v) => list.push(v),
                Err(e) => {
                    errors.push(e);
                    ok = false;
                }
            }
        }
        if ok {
            match Vary::list(base, &key, list) {
                Ok(v) => out.push(v),
                Err(e) => errors.push(e),
            }
        }
    }
    Ok(if errors.is_empty() {
        Ok(out)
    } else {
        Err(ScenarioErrors(errors))
    })
}

/// `seeds` as `--seeds A..B`: a range of step 1, or consecutive whole
/// numbers in increasing order.
fn read_seeds(seeds: Option<&Bound<'_, PyAny>>) -> PyResult<Result<Option<Seeds>, ScenarioError>> {
    let Some(seeds) = seeds else {
        return Ok(Ok(None));
    };
    let bad = |m: String| Ok(Err(ScenarioError::new("seeds", m)));
    let (start, end) = if let Ok(r) = seeds.cast::<PyRange>() {
        let get = |name: &str| r.getattr(name).and_then(|v| v.extract::<i128>());
        let (start, stop, step) = (get("start")?, get("stop")?, get("step")?);
        if step != 1 && stop > start {
            return bad(format!(
                "{seeds} has step {step}: a sweep's seeds are consecutive, A, A + 1, ..., B - 1 (range(A, B), as --seeds A..B)"
            ));
        }
        (start, stop)
    } else {
        let Ok(it) = seeds.try_iter() else {
            return bad(format!(
                "give the seeds as a range or a list of consecutive whole numbers >= 0, not {seeds}"
            ));
        };
        let mut list: Vec<i128> = Vec::new();
        for s in it {
            let s = s?;
            match s.extract::<u64>() {
                Ok(v) => list.push(i128::from(v)),
                Err(_) => {
                    return bad(format!(
                        "`{s}` is not a seed: seeds are whole numbers from 0 to 2^63 - 1"
                    ));
                }
            }
        }
        let Some(&first) = list.first() else {
            return bad("the range of seeds is empty".into());
        };
        if let Some(k) = (1..list.len()).find(|&k| list[k] != first + k as i128) {
            return bad(format!(
                "the seeds must be consecutive, A, A + 1, ..., B - 1 (range(A, B), as --seeds A..B): {} follows {}",
                list[k],
                list[k - 1]
            ));
        }
        (first, first + list.len() as i128)
    };
    if start < 0 {
        return bad(format!(
            "`{start}` is not a seed: seeds are whole numbers from 0 to 2^63 - 1"
        ));
    }
    if end <= start {
        return bad("the range of seeds is empty".into());
    }
    Ok(parse_seeds(&format!("{start}..{end}"))
        .map(Some)
        .map_err(python_field))
}

/// _sweep(scenario, vary=None, seeds=None, threads=None, mode=None, ensemble=True) -> dict
///
/// The columns of formctl.sweep's table, in order, as NumPy arrays or
/// lists; see formctl.sweep.
#[pyfunction]
#[pyo3(name = "_sweep", signature = (scenario, vary = None, seeds = None, threads = None, mode = None, ensemble = true))]
pub fn sweep_columns<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    vary: Option<&Bound<'py, PyAny>>,
    seeds: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    mode: Option<&str>,
    ensemble: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let serr = |e: ScenarioErrors| scenario_error(py, &e);
    let mut base = scenario.get().document().clone();
    if let Some(m) = mode {
        apply_override(&mut base, &format!("simulation.mode={m}")).map_err(|e| serr(e.into()))?;
    }
    let vary = read_vary(&base, vary)?.map_err(serr)?;
    let seeds = read_seeds(seeds)?.map_err(|e| serr(e.into()))?;
    if threads == Some(0) {
        return Err(serr(
            ScenarioError::new("threads", "a sweep needs at least one thread").into(),
        ));
    }
    let definition = SweepDefinition { base, vary, seeds };
    let plan = py
        .detach(|| Plan::new(definition, false))
        .map_err(|e| serr(python_errors(e)))?;
    let computed = py.detach(|| {
        run_rows(
            &plan,
            &shard_runs(plan.runs(), None),
            &BatchOptions {
                threads,
                ensemble,
                ..BatchOptions::default()
            },
        )
    });
    let computed = computed.map_err(|e| SimulationError::new_err(e.to_string()))?;
    if !computed.failures.is_empty() {
        return Err(SimulationError::new_err(computed.failures.join("\n")));
    }
    columns(py, &plan, &computed.rows)
}

/// A varied key's column: int64 when every value is an integer, float64
/// when every value is a number, bool when every value is a boolean (as a
/// CSV reader types `runs.csv`'s column), else the values as written.
fn varied_column<'py>(
    py: Python<'py>,
    plan: &Plan,
    j: usize,
    rows: &[RunRow],
) -> PyResult<Bound<'py, PyAny>> {
    let def = &plan.definition;
    let values = &def.vary[j].values;
    let value = |r: &RunRow| {
        let (p, _) = def.run_point(r.run);
        &values[plan.points[p as usize].indices[j]]
    };
    if values.iter().all(Value::is_integer) {
        let col = rows
            .iter()
            .map(|r| value(r).as_integer().unwrap_or_default());
        return Ok(Array1::from_iter(col).into_pyarray(py).into_any());
    }
    if values.iter().all(|v| spec::as_number(v).is_some()) {
        let col = rows
            .iter()
            .map(|r| spec::as_number(value(r)).unwrap_or(f64::NAN));
        return Ok(Array1::from_iter(col).into_pyarray(py).into_any());
    }
    if values.iter().all(Value::is_bool) {
        let col = rows.iter().map(|r| value(r).as_bool().unwrap_or_default());
        return Ok(Array1::from_iter(col).into_pyarray(py).into_any());
    }
    Ok(PyList::new(py, rows.iter().map(|r| r.values[j].clone()))?.into_any())
}

fn columns<'py>(py: Python<'py>, plan: &Plan, rows: &[RunRow]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let f = |get: &dyn Fn(&RunRow) -> f64| Array1::from_iter(rows.iter().map(get)).into_pyarray(py);
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    out.set_item(
        "run",
        Array1::from_iter(rows.iter().map(|r| r.run as i64)).into_pyarray(py),
    )?;
    for (j, v) in plan.definition.vary.iter().enumerate() {
        out.set_item(&v.key, varied_column(py, plan, j, rows)?)?;
    }
    if rows.iter().all(|r| r.seed.is_some()) {
        out.set_item(
            "seed",
            Array1::from_iter(rows.iter().map(|r| r.seed.unwrap_or_default() as i64))
                .into_pyarray(py),
        )?;
    } else {
        out.set_item("seed", PyList::new(py, rows.iter().map(|r| r.seed))?)?;
    }
    out.set_item(
        "converged",
        Array1::from_iter(rows.iter().map(|r| r.converged)).into_pyarray(py),
    )?;
    out.set_item("convergence_time", f(&|r| opt(r.convergence_time)))?;
    out.set_item("final_radial_error_max", f(&|r| r.final_radial_error_max))?;
    out.set_item("final_spacing_error_max", f(&|r| r.final_spacing_error_max))?;
    out.set_item("min_pair_distance", f(&|r| opt(r.min_pair_distance)))?;
    out.set_item("min_pair_t", f(&|r| opt(r.min_pair_t)))?;
    out.set_item(
        "diverged",
        PyList::new(py, rows.iter().map(|r| r.diverged.clone()))?,
    )?;
    out.set_item("diverged_t", f(&|r| opt(r.diverged_t)))?;
    out.set_item(
        "winding_ok",
        Array1::from_iter(rows.iter().map(|r| r.winding_ok)).into_pyarray(py),
    )?;
    out.set_item(
        "steps",
        Array1::from_iter(rows.iter().map(|r| r.steps as i64)).into_pyarray(py),
    )?;
    out.set_item(
        "engine",
        PyList::new(py, rows.iter().map(|r| r.engine.clone()))?,
    )?;
    out.set_item("wall_time_s", f(&|r| r.wall_time_s))?;
    Ok(out)
}
