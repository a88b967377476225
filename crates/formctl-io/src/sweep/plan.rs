//! Every run of a sweep, validated before any starts.

use super::definition::SweepDefinition;
use super::spec::MAX_RUNS;
use crate::check::check_scenario_with;
use crate::scenario::{
    Scenario, ScenarioError, ScenarioErrors, apply_override, scenario_from_table,
};
use formctl_sim::{InitialSpec, SimError, Simulation, analysis, initial_positions};
use toml::{Table, Value};

/// At most this many invalid grid points are reported one by one.
const REPORTED_POINTS: usize = 10;

/// What the paper's theorems (and formctl's analysis) predict at a grid
/// point, from its scenario alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// `c`.
    pub c: f64,
    /// Theorem 1's `c_min = |mu| max_i sum_j a_ij`.
    pub c_min: f64,
    /// `c > c_min`.
    pub theorem1: bool,
    /// The sampling period `h`, in sampled mode.
    pub period: Option<f64>,
    /// Theorem 2's sufficient bound `h_max`.
    pub h_max: f64,
    /// `h < h_max` (sampled mode).
    pub theorem2: Option<bool>,
    /// The true local stability boundary `h*` of the hold map (`None` when
    /// it cannot be computed, or above the analysis limit of `check`).
    pub h_star: Option<f64>,
    /// `h < h*` (sampled mode, when `h*` is known).
    pub within_h_star: Option<bool>,
    /// The largest offset `rho*_i - R_i` of the hold map's relative
    /// equilibrium (sampled mode, when it exists): the radial error the
    /// sampled loop keeps even when it settles.
    pub settled_offset: Option<f64>,
}

/// One point of the grid.
#[derive(Debug, Clone)]
pub struct Point {
    /// Its index `p` (runs `p S .. p S + S`).
    pub index: u64,
    /// The value index of each varied key.
    pub indices: Vec<usize>,
    /// The base document with the point's values set.
    pub doc: Table,
    /// The point's scenario, validated (with the first seed under
    /// `--seeds`).
    pub scenario: Scenario,
    /// Its simulation, built once: run `k`'s is this one from the run's
    /// own start when the seed changes nothing else (see
    /// [`Plan::simulation`]).
    pub simulation: Simulation,
    /// What the theorems say here.
    pub prediction: Prediction,
}

impl Point {
    /// `R_min = min_i R_i` of the point's formation.
    pub fn r_min(&self) -> f64 {
        self.scenario
            .formation()
            .radii()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }
}

/// One kind of warning and how many runs raised it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WarningCount {
    /// The key the warning is about (`simulation.period`, `initial`).
    pub kind: String,
    /// Runs that raised it.
    pub runs: u64,
    /// The first such warning, in full.
    pub first: String,
}

/// A validated sweep: every grid point's scenario, every run's start
/// checked, the warnings counted.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The sweep.
    pub definition: SweepDefinition,
    /// Every grid point, in order.
    pub points: Vec<Point>,
    /// Per run: whether the initial winding of every cycle matches the
    /// formation (see `formctl_sim::analysis::winding`).
    pub winding_ok: Vec<bool>,
    /// Warnings, once per kind, in order of first appearance.
    pub warnings: Vec<WarningCount>,
}

fn describe(def: &SweepDefinition, indices: &[usize]) -> String {
    def.vary
        .iter()
        .zip(indices)
        .map(|(v, &i)| format!("{} = {}", v.key, super::spec::display(&v.values[i])))
        .collect::<Vec<_>>()
        .join(", ")
}

fn has_random_initial(doc: &Table) -> bool {
    doc.get("initial")
        .and_then(Value::as_table)
        .is_some_and(|t| t.contains_key("random"))
}

/// What checking one grid point found: its errors when it does not
/// validate (`invalid`), else the point, the errors of its seeds, its
/// warnings (`(kind, first text, runs)`) and each run's winding.
struct PointCheck {
    invalid: Option<Vec<ScenarioError>>,
    point: Option<Point>,
    errors: Vec<ScenarioError>,
    warnings: Vec<(String, String, u64)>,
    winding_ok: Vec<bool>,
}

/// Grid point `p` of `def` validated like `formctl run` (with the first
/// seed under `--seeds`), checked as `formctl check` checks it, and every
/// seed's random start drawn and checked.
fn check_point(def: &SweepDefinition, p: u64) -> PointCheck {
    let indices = def.point_indices(p);
    let desc = describe(def, &indices);
    let at = if desc.is_empty() {
        String::new()
    } else {
        format!(" (at {desc})")
    };
    let mut check = PointCheck {
        invalid: None,
        point: None,
        errors: Vec::new(),
        warnings: Vec::new(),
        winding_ok: Vec::new(),
    };
    let (doc, scenario) = match point_scenario(def, &indices, &at) {
        Ok(found) => found,
        Err(invalid) => {
            check.invalid = Some(invalid);
            return check;
        }
    };
    let report = check_scenario_with(&scenario, false, false);
    // Every warning but the winding applies to all runs of the point,
    // counted once per kind however many warnings of the kind the point
    // raises (a count of runs, not of warnings); the winding depends on
    // the seed and is counted below.
    let mut warn = |kind: &str, text: String, n: u64| {
        if !check.warnings.iter().any(|w| w.0 == kind) {
            check.warnings.push((kind.to_string(), text, n));
        }
    };
    for w in &report.warnings {
        if w.starts_with("initial: ") && report.winding.as_ref().is_some_and(|r| !r.consistent) {
            continue;
        }
        let kind = w.split(':').next().unwrap_or("warning");
        warn(kind, format!("{w}{at}"), def.seeds_per_point());
    }
    match (def.seeds, scenario.initial_spec()) {
        (Some(seeds), InitialSpec::Random { region, stream, .. }) => {
            let spec = |seed| InitialSpec::Random {
                region: *region,
                seed,
                stream: *stream,
            };
            let (ok, unreachable, errors) = check_seeds(&scenario, seeds, spec, &at);
            check.winding_ok = ok;
            check.errors = errors;
            if let Some((seed, count, why)) = unreachable {
                let place = if desc.is_empty() {
                    format!("seed {seed}")
                } else {
                    format!("seed {seed}, at {desc}")
                };
                warn("initial", format!("initial: {why} ({place})"), count);
            }
        }
        _ => {
            let ok = report.winding.as_ref().is_none_or(|r| r.consistent);
            if !ok && let Some(r) = &report.winding {
                warn("initial", format!("initial: {}{at}", r.explain()), 1);
            }
            check.winding_ok.push(ok);
        }
    }
    let prediction = prediction(&scenario, &report);
    match crate::runner::simulation(&scenario) {
        Ok(simulation) => {
            check.point = Some(Point {
                index: p,
                indices,
                doc,
                scenario,
                simulation,
                prediction,
            })
        }
        Err(e) => check
            .errors
            .push(ScenarioError::new("simulation", format!("{e}{at}"))),
    }
    check
}

/// Grid point `indices`' document (the base with the point's values and
/// the first seed set) and its scenario, validated; or its errors, each
/// naming the point's values (`at`).
fn point_scenario(
    def: &SweepDefinition,
    indices: &[usize],
    at: &str,
) -> Result<(Table, Scenario), Vec<ScenarioError>> {
    let mut doc = def.base.clone();
    let mut errors = Vec::new();
    for (v, &i) in def.vary.iter().zip(indices) {
        if let Err(e) = apply_override(&mut doc, &v.assignment(i)) {
            errors.push(e);
        }
    }
    if let Some(seeds) = def.seeds {
        if !has_random_initial(&doc) {
            errors.push(ScenarioError::new(
                "--seeds",
                format!("the scenario{at} has explicit initial positions (initial.positions), so there is no initial.random.seed to vary: give [initial] random = {{ region, half_width or radius, seed }}"),
            ));
        } else if let Err(e) =
            apply_override(&mut doc, &format!("initial.random.seed={}", seeds.start))
        {
            errors.push(e);
        }
    }
    if errors.is_empty() {
        match scenario_from_table(&doc) {
            Ok(s) => return Ok((doc, s)),
            Err(es) => errors.extend(es),
        }
    }
    Err(errors
        .into_iter()
        .map(|e| ScenarioError::new(e.field, format!("{}{at}", e.message)))
        .collect())
}

/// Every seed's start drawn by `spec(seed)` and its winding checked, in
/// parallel (a million seeds took seconds serially), the verdicts in seed
/// order; the first unreachable start (`(seed, how many, why)`, its
/// explanation written once) and the errors of the first seeds whose
/// start is refused.
#[allow(clippy::type_complexity)]
fn check_seeds(
    scenario: &Scenario,
    seeds: super::spec::Seeds,
    spec: impl Fn(u64) -> InitialSpec + Sync,
    at: &str,
) -> (Vec<bool>, Option<(u64, u64, String)>, Vec<ScenarioError>) {
    use rayon::prelude::*;
    let start = scenario.target().position(0.0);
    let n = scenario.agents();
    let winding = |seed| -> Result<analysis::WindingReport, SimError> {
        let init = initial_positions(&spec(seed), n, start)?;
        Ok(analysis::winding(scenario.problem(), &init, start, 1))
    };
    let verdicts: Vec<Result<bool, SimError>> = (0..seeds.count() as usize)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| winding(seeds.start + i as u64).map(|w| w.consistent))
        .collect();
    let mut ok = Vec::with_capacity(verdicts.len());
    let mut unreachable: Option<(u64, u64)> = None;
    let mut errors = Vec::new();
    let mut refused = 0;
    for (seed, verdict) in (seeds.start..seeds.end).zip(verdicts) {
        match verdict {
            Ok(consistent) => {
                if !consistent {
                    unreachable.get_or_insert((seed, 0)).1 += 1;
                }
                ok.push(consistent);
            }
            Err(e) => {
                refused += 1;
                if refused <= REPORTED_POINTS {
                    let message = match e {
                        SimError::AgentOnTarget { agent, .. } => format!(
                            "agent {agent}'s random position falls exactly on the target's start with seed {seed}{at}, where its local frame is undefined: leave that seed out"
                        ),
                        other => format!("seed {seed}{at}: {other}"),
                    };
                    errors.push(ScenarioError::new("initial.random", message));
                }
                ok.push(false);
            }
        }
    }
    let unreachable = unreachable
        .and_then(|(seed, count)| winding(seed).ok().map(|w| (seed, count, w.explain())));
    (ok, unreachable, errors)
}

/// What the theorems and the analysis predict at a point from its
/// scenario and its check.
fn prediction(scenario: &Scenario, report: &crate::check::CheckReport) -> Prediction {
    let b = scenario.problem().bounds();
    let period = scenario.simulation().mode.period();
    let h_star = report.stability_boundary;
    Prediction {
        c: b.c,
        c_min: b.c_min,
        theorem1: b.c_satisfied,
        period,
        h_max: b.h_max,
        theorem2: period.map(|h| b.period_within_h_max(h)),
        h_star,
        within_h_star: period.zip(h_star).map(|(h, hs)| h < hs),
        settled_offset: report
            .equilibrium
            .as_ref()
            .map(|e| e.radial_offset.iter().cloned().fold(0.0, f64::max)),
    }
}

impl Plan {
    /// Validates every grid point like `formctl run` (with the first seed
    /// under `--seeds`) and every run's random start (each seed's draw,
    /// checked as the scenario check does: no agent on the target). Errors
    /// name the key, the point's values and the reason; `strict` turns
    /// every warning into an error.
    pub fn new(mut definition: SweepDefinition, strict: bool) -> Result<Plan, ScenarioErrors> {
        let def = &definition;
        let points = def.points();
        let runs = def.runs();
        if runs > MAX_RUNS {
            let field = if def.seeds.is_some() && def.vary.is_empty() {
                "--seeds"
            } else {
                "--vary"
            };
            return Err(ScenarioError::new(
                field,
                format!(
                    "{points} grid point(s) x {} seed(s) = {runs} runs, more than a sweep may run ({MAX_RUNS}); split it",
                    def.seeds_per_point()
                ),
            )
            .into());
        }
        // The grid points checked in parallel (each runs the scenario
        // check, whose stability analysis is tens of milliseconds), their
        // findings taken in point order.
        use rayon::prelude::*;
        let checks: Vec<PointCheck> = (0..points as usize)
            .into_par_iter()
            .map(|p| check_point(def, p as u64))
            .collect();
        let mut errors: Vec<ScenarioError> = Vec::new();
        let mut bad_points = 0usize;
        let mut out = Vec::with_capacity(points as usize);
        let mut warnings: Vec<WarningCount> = Vec::new();
        let mut winding_ok = Vec::with_capacity(runs as usize);
        for check in checks {
            if let Some(invalid) = check.invalid {
                bad_points += 1;
                if bad_points <= REPORTED_POINTS {
                    errors.extend(invalid);
                }
                continue;
            }
            errors.extend(check.errors);
            for (kind, text, n) in check.warnings {
                match warnings.iter_mut().find(|w| w.kind == kind) {
                    Some(w) => w.runs += n,
                    None => warnings.push(WarningCount {
                        kind,
                        runs: n,
                        first: text,
                    }),
                }
            }
            winding_ok.extend(check.winding_ok);
            out.extend(check.point);
        }
        if bad_points > REPORTED_POINTS {
            errors.push(ScenarioError::new(
                "--vary",
                format!(
                    "{} more grid point(s) are invalid (of {points})",
                    bad_points - REPORTED_POINTS
                ),
            ));
        }
        if strict && errors.is_empty() {
            for w in &warnings {
                errors.push(ScenarioError::new(
                    w.kind.clone(),
                    format!(
                        "--strict: {} run(s) raise this warning; the first: {}",
                        w.runs, w.first
                    ),
                ));
            }
        }
        if !errors.is_empty() {
            return Err(ScenarioErrors(errors));
        }
        // The mode is part of the resolved sweep: write it out when the
        // file leaves it to the default (every point runs in the same mode
        // unless simulation.mode is varied, when the base's value is unused).
        if let Some(first) = out.first()
            && let Some(Value::Table(sim)) = definition.base.get_mut("simulation")
            && !sim.contains_key("mode")
        {
            sim.insert(
                "mode".into(),
                Value::String(first.scenario.simulation().mode.name().into()),
            );
        }
        Ok(Plan {
            definition,
            points: out,
            winding_ok,
            warnings,
        })
    }

    /// How many runs.
    pub fn runs(&self) -> u64 {
        self.definition.runs()
    }

    /// Run `k`'s scenario: the base with its overrides, validated like
    /// `formctl run` (exactly what `formctl run BASE --set ...` with the
    /// same overrides would run).
    pub fn scenario(&self, k: u64) -> Result<Scenario, ScenarioErrors> {
        let (p, seed) = self.definition.run_point(k);
        let point = &self.points[p as usize];
        match seed {
            None => Ok(point.scenario.clone()),
            Some(s) => {
                let mut doc = point.doc.clone();
                apply_override(&mut doc, &format!("initial.random.seed={s}"))?;
                scenario_from_table(&doc)
            }
        }
    }

    /// Run `k`'s simulation: what [`Plan::scenario`] gives, built cheaply.
    ///
    /// A seed changes only the random start (`initial.random.seed`; single
    /// integrators, whose headings it does not draw), and [`Plan::new`]
    /// has checked every seed's start as the scenario check does (no agent
    /// on the target), so run `k`'s simulation is its point's, validated
    /// once, from the run's own start: the verdict of validating the
    /// run's whole scenario again, without the parse and the checks (they
    /// were most of a small run's set-up; a test compares the two routes
    /// on every shipped scenario). Otherwise the run's scenario is built
    /// and validated in full.
    pub fn simulation(&self, k: u64) -> Result<Simulation, SimError> {
        let (p, seed) = self.definition.run_point(k);
        let point = &self.points[p as usize];
        let single = point.scenario.variants().robot.unicycle().is_none();
        if let (Some(seed), true, InitialSpec::Random { region, stream, .. }) =
            (seed, single, point.scenario.initial_spec())
        {
            let spec = InitialSpec::Random {
                region: *region,
                seed,
                stream: *stream,
            };
            let start = point.scenario.target().position(0.0);
            let initial = initial_positions(&spec, point.scenario.agents(), start)?;
            return point.simulation.with_initial(initial);
        }
        self.simulation_validated(k)
    }

    /// Run `k`'s simulation from its scenario validated in full (what
    /// [`Plan::simulation`] gives, by the long route).
    pub fn simulation_validated(&self, k: u64) -> Result<Simulation, SimError> {
        let s = self.scenario(k).map_err(|e| SimError::Unsupported {
            field: e.iter().next().map(|e| e.field.clone()).unwrap_or_default(),
            reason: format!("run {k} no longer validates: {e}"),
        })?;
        crate::runner::simulation(&s)
    }
}
