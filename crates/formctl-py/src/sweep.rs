//! `formctl.sweep`: a grid of `--set` values times a range of seeds, run in
//! parallel through `formctl_sim::batch`, one row per run with the columns
//! of the sweep command's `runs.csv` (issue 7).
//!
//! Run `k` is grid point `k / S` with the `k % S`-th seed (`S` seeds per
//! point); grid points are the cartesian product of the varied keys, the
//! last key varying fastest. Run `k`'s scenario is the base document with
//! each varied key set as `--set` sets it, then `initial.random.seed` set to
//! its seed, validated like `formctl run`, so its row is what
//! `formctl run BASE --set ...` measures, bit for bit, whatever the thread
//! count. Every run is validated before any starts.
//!
//! This is the interim implementation over the batch API; when the sweep
//! module of `formctl-io` lands it should build the plan and the rows.

use crate::scenario::{PyScenario, assignment, keyed_items};
use crate::{scenario_error, simulation_error};
use formctl_io::scenario::{ScenarioError, ScenarioErrors, apply_override};
use formctl_sim::analysis;
use formctl_sim::batch::{BatchOptions, run_simulations};
use numpy::IntoPyArray;
use numpy::ndarray::Array1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use toml::Value;

/// At most this many invalid runs are reported one by one.
const REPORTED: usize = 10;

/// One varied key: its values as given and as `--set` assignments.
struct Varied<'py> {
    key: String,
    given: Vec<Bound<'py, PyAny>>,
    sets: Vec<String>,
}

/// One run's row (see `runs.csv` in issue 7).
struct Row {
    seed: Option<u64>,
    converged: bool,
    convergence_time: Option<f64>,
    final_radial_error_max: f64,
    final_spacing_error_max: f64,
    min_pair_distance: Option<f64>,
    min_pair_t: Option<f64>,
    diverged: Option<String>,
    diverged_t: Option<f64>,
    winding_ok: bool,
    steps: u64,
    wall_time_s: f64,
}

fn read_vary<'py>(
    vary: Option<&Bound<'py, PyAny>>,
) -> PyResult<Result<Vec<Varied<'py>>, ScenarioErrors>> {
    let Some(vary) = vary else {
        return Ok(Ok(Vec::new()));
    };
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for (key, values) in keyed_items(vary, &mut errors)? {
        let given: Vec<Bound<'py, PyAny>> = match values.try_iter() {
            Ok(it) if !values.is_instance_of::<PyString>() => it.collect::<PyResult<_>>()?,
            _ => {
                errors.push(ScenarioError::new(
                    &key,
                    format!("vary: give a list of values for `{key}`, not {values}"),
                ));
                continue;
            }
        };
        if given.is_empty() {
            errors.push(ScenarioError::new(
                &key,
                "vary: the list of values is empty",
            ));
            continue;
        }
        let mut sets = Vec::with_capacity(given.len());
        for v in &given {
            match assignment(&key, v) {
                Ok(s) => sets.push(s),
                Err(e) => errors.push(e),
            }
        }
        out.push(Varied { key, given, sets });
    }
    Ok(if errors.is_empty() {
        Ok(out)
    } else {
        Err(ScenarioErrors(errors))
    })
}

fn read_seeds(
    seeds: Option<&Bound<'_, PyAny>>,
) -> PyResult<Result<Option<Vec<u64>>, ScenarioErrors>> {
    let Some(seeds) = seeds else {
        return Ok(Ok(None));
    };
    let bad = |m: String| Ok(Err(ScenarioError::new("seeds", m).into()));
    let Ok(it) = seeds.try_iter() else {
        return bad(format!(
            "give the seeds as a range or a list of whole numbers >= 0, not {seeds}"
        ));
    };
    let mut out = Vec::new();
    for s in it {
        let s = s?;
        match s.extract::<u64>() {
            Ok(v) => out.push(v),
            Err(_) => {
                return bad(format!(
                    "`{s}` is not a seed: seeds are whole numbers from 0 to 2^64 - 1"
                ));
            }
        }
    }
    if out.is_empty() {
        return bad("the range of seeds is empty".into());
    }
    Ok(Ok(Some(out)))
}

/// The value indices of grid point `p`, the last key fastest.
fn point_indices(vary: &[Varied<'_>], mut p: usize) -> Vec<usize> {
    let mut idx = vec![0; vary.len()];
    for (slot, v) in idx.iter_mut().zip(vary).rev() {
        *slot = p % v.given.len();
        p /= v.given.len();
    }
    idx
}

fn has_random_initial(doc: &toml::Table) -> bool {
    doc.get("initial")
        .and_then(Value::as_table)
        .is_some_and(|t| t.contains_key("random"))
}

/// _sweep(scenario, vary=None, seeds=None, threads=None, mode=None) -> dict
///
/// The columns of formctl.sweep's table, in order, as NumPy arrays or
/// lists; see formctl.sweep.
#[pyfunction]
#[pyo3(name = "_sweep", signature = (scenario, vary = None, seeds = None, threads = None, mode = None))]
pub fn sweep_columns<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    vary: Option<&Bound<'py, PyAny>>,
    seeds: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    mode: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let serr = |e: ScenarioErrors| scenario_error(py, &e);
    let base = match mode {
        Some(m) => scenario
            .get()
            .with_sets(&[format!("simulation.mode={m}")])
            .map_err(serr)?,
        None => scenario.get().clone(),
    };
    let vary = read_vary(vary)?.map_err(serr)?;
    // Unknown keys and malformed values once each, not once per run.
    let malformed: Vec<ScenarioError> = vary
        .iter()
        .flat_map(|v| v.sets.iter())
        .filter_map(|set| base.document_with(std::slice::from_ref(set)).err())
        .flatten()
        .fold(Vec::new(), |mut out, e| {
            if !out.contains(&e) {
                out.push(e);
            }
            out
        });
    if !malformed.is_empty() {
        return Err(serr(ScenarioErrors(malformed)));
    }
    let seeds = read_seeds(seeds)?.map_err(serr)?;
    if threads == Some(0) {
        return Err(serr(
            ScenarioError::new("threads", "a sweep needs at least one thread").into(),
        ));
    }
    let points: usize = vary.iter().map(|v| v.given.len()).product();
    let per_point = seeds.as_ref().map_or(1, Vec::len);
    let runs = points * per_point;
    // Each run's overrides (in the order they are applied), its seed, and
    // where it is in the grid, for messages.
    let overrides: Vec<(Vec<String>, Option<u64>)> = (0..runs)
        .map(|k| {
            let idx = point_indices(&vary, k / per_point);
            let sets = vary
                .iter()
                .zip(&idx)
                .map(|(v, &i)| v.sets[i].clone())
                .collect();
            (sets, seeds.as_ref().map(|s| s[k % per_point]))
        })
        .collect();
    let built = py.detach(|| {
        let mut errors: Vec<ScenarioError> = Vec::new();
        let mut bad = 0usize;
        let mut scenarios = Vec::with_capacity(runs);
        let mut bad_point = None;
        for (k, (sets, seed)) in overrides.iter().enumerate() {
            // A grid point that does not validate is reported once, not
            // once per seed.
            let point = k / per_point;
            if bad_point == Some(point) {
                continue;
            }
            let result = base.document_with(sets).and_then(|mut doc| {
                if let Some(seed) = seed {
                    if !has_random_initial(&doc) {
                        return Err(ScenarioError::new(
                            "seeds",
                            "the scenario has explicit initial positions (initial.positions), so there is no initial.random.seed to vary: give [initial] random = { region, half_width or radius, seed }",
                        )
                        .into());
                    }
                    apply_override(&mut doc, &format!("initial.random.seed={seed}"))?;
                }
                PyScenario::from_document(doc)
            });
            match result {
                Ok(s) => scenarios.push(s),
                Err(es) => {
                    bad += 1;
                    bad_point = Some(point);
                    if bad <= REPORTED {
                        let mut place: Vec<String> = sets
                            .iter()
                            .map(|s| s.replacen('=', " = ", 1))
                            .collect();
                        place.extend(seed.map(|s| format!("seed {s}")));
                        let at = if place.is_empty() {
                            String::new()
                        } else {
                            format!(" (at {})", place.join(", "))
                        };
                        errors.extend(
                            es.into_iter()
                                .map(|e| ScenarioError::new(e.field, format!("{}{at}", e.message))),
                        );
                    }
                }
            }
        }
        if bad > REPORTED {
            errors.push(ScenarioError::new("vary", format!("{} more invalid grid point(s) or run(s) not listed (of {runs} runs)", bad - REPORTED)));
        }
        if errors.is_empty() { Ok(scenarios) } else { Err(ScenarioErrors(errors)) }
    });
    let scenarios = built.map_err(serr)?;
    let rows = py.detach(|| run_rows(&scenarios, threads));
    let rows = rows.map_err(|e| simulation_error(&e))?;
    columns(py, &vary, runs, per_point, &rows)
}

fn run_rows(
    scenarios: &[PyScenario],
    threads: Option<usize>,
) -> Result<Vec<Row>, formctl_sim::SimError> {
    let sims = scenarios
        .iter()
        .map(|s| s.inner().simulation_spec())
        .collect::<Result<Vec<_>, _>>()?;
    let batch = run_simulations(
        &sims,
        &BatchOptions {
            threads,
            ..BatchOptions::default()
        },
    )?;
    let mut rows = Vec::with_capacity(batch.len());
    for (s, b) in scenarios.iter().zip(batch) {
        let Some(b) = b else {
            // Only a cancelled batch skips runs, and this one has no cancel flag.
            return Err(formctl_sim::SimError::InvalidValue {
                field: "sweep".into(),
                value: f64::NAN,
                reason: "a run was skipped".into(),
            });
        };
        let report = b.result?;
        let sc = s.inner();
        let start = sc.target().position(0.0);
        let winding_ok =
            analysis::winding(sc.problem(), sc.initial_positions(), start, 1).consistent;
        let m = &report.metrics;
        let d = report.divergence.as_ref();
        let convergence_time = if d.is_none() {
            m.convergence_time
        } else {
            None
        };
        rows.push(Row {
            seed: sc.seed(),
            converged: convergence_time.is_some(),
            convergence_time,
            final_radial_error_max: m.radial_error_max,
            final_spacing_error_max: m.spacing_error_max,
            min_pair_distance: m.min_pair_distance.map(|p| p.value),
            min_pair_t: m.min_pair_distance.map(|p| p.t),
            diverged: d.map(|d| match d.agent {
                Some(a) => format!("agent {a}: {}", d.reason),
                None => d.reason.clone(),
            }),
            diverged_t: d.map(|d| d.t),
            winding_ok,
            steps: report.solver.steps,
            wall_time_s: b.wall_time_s,
        });
    }
    Ok(rows)
}

fn columns<'py>(
    py: Python<'py>,
    vary: &[Varied<'py>],
    runs: usize,
    per_point: usize,
    rows: &[Row],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let f = |get: &dyn Fn(&Row) -> f64| Array1::from_iter(rows.iter().map(get)).into_pyarray(py);
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    out.set_item("run", Array1::from_iter(0..runs as i64).into_pyarray(py))?;
    for (j, v) in vary.iter().enumerate() {
        let col = PyList::empty(py);
        for k in 0..runs {
            col.append(&v.given[point_indices(vary, k / per_point)[j]])?;
        }
        out.set_item(&v.key, col)?;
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
    out.set_item("wall_time_s", f(&|r| r.wall_time_s))?;
    Ok(out)
}
