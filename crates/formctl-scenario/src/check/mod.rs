//! `formctl check`: the scenario against the paper's conditions, as a report
//! for people and as JSON.

use crate::scenario::{Scenario, ScenarioError, inspect_scenario, parse_scenario_with_overrides};
use formctl_sim::analysis::{self, SampledEquilibrium, Stiffness, WindingReport};
use formctl_sim::testbed::TestbedFit;
use formctl_sim::variants::{AngleError, Safety};
use formctl_sim::{SpanningTree, TheoremBounds};

mod json;
mod steps;
mod text;

pub use text::short;

/// Above this much estimated work (floating-point operations, see
/// [`analysis::boundary_work`]) `check` skips a true stability boundary
/// and says why and about how long it would take: about 30 s at
/// [`DEVELOPMENT_FLOP_RATE`]. Equal radii stay below it up to about 1950
/// agents, unequal ones up to about 360.
pub const BOUNDARY_FLOPS: f64 = 7.5e10;

/// The rate (estimated operations per second) of the boundary's dense
/// eigenvalue problems on the development machine (2 cores, load 13):
/// 4.7 s at 200 agents, 47 s at 400 (a ring with unequal radii).
pub const DEVELOPMENT_FLOP_RATE: f64 = 2.5e9;

/// Above this many agents `check` does not simulate each angle-error mode
/// (it runs the scenario three times).
pub const MODE_TRIAL_LIMIT: usize = 256;

/// Above this much work (agents x recorded states, see
/// [`crate::recording::records`]) `check` does not simulate each angle-error
/// mode either: three runs of a very long scenario (a duration of 10^5 s
/// took 13 s) are not a check. The paper's scenario is about 8.4e3.
pub const MODE_TRIAL_WORK: u64 = 1_000_000;

/// The step budget of each mode trial (`simulation.max_steps` when that is
/// smaller): ample for any run that is quick to simulate (the paper's
/// continuous run takes 3 496 steps), so that `check` stays quick on one
/// whose integrator crawls for a reason the stiffness estimate does not see
/// (the fuzzer: a target on a sine of 10^6 rad/s made the three trials
/// take 11.6 s). A trial that runs out of it, or whose integrator gives up
/// otherwise, gives no verdict: the modes are left out of the report.
pub const MODE_TRIAL_STEPS: u64 = 100_000;

/// How close to the formation a mode's trial run must end to count as
/// reaching it: every spacing error and every radial error below this (rad,
/// length). Loose on purpose: the sampled loop settles up to 2e-2 off `R_i`
/// and a moving target keeps the spacings a few thousandths off, while a
/// start that cannot reach the formation is off by a tenth of a turn or
/// more.
pub const MODE_TRIAL_TOLERANCE: f64 = 0.05;

/// What a run of the scenario with one angle-error mode reached.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeTrial {
    /// The mode.
    pub angle_error: AngleError,
    /// Whether the run ended within the convergence tolerance.
    pub reaches_formation: bool,
    /// Its largest spacing error at the end (rad).
    pub spacing_error_max: f64,
    /// Whether it diverged.
    pub diverged: bool,
}

/// Everything `check` found.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The scenario's name, when it validated.
    pub name: Option<String>,
    /// Every validation error (and, under `--strict`, every warning).
    pub errors: Vec<ScenarioError>,
    /// Conditions of the paper that fail without making the scenario
    /// unrunnable.
    pub warnings: Vec<String>,
    /// Definition 1 (`None` when the formation or graph could not be read).
    pub admissible: Option<bool>,
    /// The spanning-tree check (`None` when the graph could not be read).
    pub spanning_tree: Option<SpanningTree>,
    /// The theorems' bounds (valid scenarios only).
    pub bounds: Option<TheoremBounds>,
    /// The sampling period, in sampled mode.
    pub period: Option<f64>,
    /// The winding check from the initial positions.
    pub winding: Option<WindingReport>,
    /// The largest period for which the true hold map's relative equilibrium
    /// is locally stable (`None` when its work is above [`BOUNDARY_FLOPS`]).
    pub stability_boundary: Option<f64>,
    /// Why a true stability boundary was not computed, and how long it
    /// would take (`None` when it was, or was not asked for).
    pub boundary_skipped: Option<String>,
    /// The hold map's relative equilibrium at `period`.
    pub equilibrium: Option<SampledEquilibrium>,
    /// The boundary for the scenario's own sampled law when it differs from
    /// the paper's (hold compensation, a delay): `(label, h*)`.
    pub variant_boundary: Option<(String, f64)>,
    /// The engine a run uses, and why not the fast one when it does not.
    pub engine: Option<(String, Option<String>)>,
    /// The robot model and its limits (`None`: the paper's single
    /// integrators).
    pub robot: Option<String>,
    /// The scenario run once in each angle-error mode (`None` above
    /// [`MODE_TRIAL_LIMIT`] agents or [`MODE_TRIAL_WORK`], for an extremely
    /// stiff problem, and when a trial's integrator gives up, e.g. at
    /// [`MODE_TRIAL_STEPS`]).
    pub modes: Option<Vec<ModeTrial>>,
    /// Why the angle-error modes were not simulated, when `check` would
    /// have (`None` when they were, or for `formctl run`'s own check).
    pub modes_skipped: Option<String>,
    /// The barrier certificate, described (`None` without one).
    pub safety: Option<SafetyCheck>,
    /// Whether the scenario fits its robots' testbed (`robot.profile`).
    pub testbed: Option<TestbedFit>,
    /// The continuous law's stiffness.
    pub stiffness: Option<Stiffness>,
    /// Whether the sampled law compensates the hold (it then settles at
    /// `R_i`).
    pub compensated: bool,
}

/// The barrier certificate as `check` reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyCheck {
    /// The scenario's `[safety]`.
    pub safety: Safety,
    /// The radius the rows keep between the points (with the projection
    /// for unicycles).
    pub radius: f64,
    /// The formation's closest pair `(distance, i, j)`, 1-based.
    pub formation_closest: Option<(f64, usize, usize)>,
}

impl CheckReport {
    /// The report of a scenario that did not validate: its errors, and
    /// nothing found (`formctl check` of an unreadable file uses it, so
    /// that its JSON has the keys of every other report).
    pub fn invalid(errors: Vec<ScenarioError>) -> Self {
        CheckReport {
            name: None,
            errors,
            warnings: Vec::new(),
            admissible: None,
            spanning_tree: None,
            bounds: None,
            period: None,
            winding: None,
            stability_boundary: None,
            boundary_skipped: None,
            equilibrium: None,
            variant_boundary: None,
            engine: None,
            robot: None,
            modes: None,
            modes_skipped: None,
            safety: None,
            testbed: None,
            stiffness: None,
            compensated: false,
        }
    }

    /// Whether the scenario can run (warnings allowed).
    pub fn ok(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Checks a scenario text with `--set` overrides; `strict` turns every
/// warning into an error.
pub fn check_text(text: &str, sets: &[String], strict: bool) -> CheckReport {
    match parse_scenario_with_overrides(text, sets) {
        Ok(s) => check_scenario(&s, strict),
        Err(errors) => {
            let inspection = inspect_scenario(text, sets);
            CheckReport {
                admissible: inspection.as_ref().and_then(|i| i.admissible),
                spanning_tree: inspection.and_then(|i| i.spanning_tree),
                ..CheckReport::invalid(errors.0)
            }
        }
    }
}

/// Checks a validated scenario.
pub fn check_scenario(s: &Scenario, strict: bool) -> CheckReport {
    check_scenario_with(s, strict, true)
}

/// [`check_scenario`], with the angle-error mode trials (three runs of the
/// scenario) only when `mode_trials` is true: `formctl run` and the sweep's
/// validation of each grid point need the errors and warnings, not three
/// extra simulations (the report's `modes` is then `None`).
pub fn check_scenario_with(s: &Scenario, strict: bool, mode_trials: bool) -> CheckReport {
    check_scenario_opts(s, strict, mode_trials, true)
}

/// [`check_scenario_with`], with the true stability boundaries (the
/// paper's hold map's and the scenario's own law's: about 20 spectra,
/// milliseconds at 100 agents with equal radii, under a second with
/// unequal ones) only when `boundaries` is true; without them `stability_boundary` and
/// `variant_boundary` are `None` and their warning is not raised. The
/// playground checks every edit this way and computes the boundaries
/// apart.
pub fn check_scenario_opts(
    s: &Scenario,
    strict: bool,
    mode_trials: bool,
    boundaries: bool,
) -> CheckReport {
    let problem = s.problem();
    let period = s.simulation().mode.period();
    let v = s.variants();
    let mut warnings = s.warnings();
    warnings.extend(steps::recording_warning(s));
    let winding = analysis::winding(problem, s.initial_positions(), s.target().position(0.0), 8);
    if !winding.consistent {
        warnings.push(format!("initial: {}", winding.explain()));
    }
    let true_boundaries = if boundaries {
        steps::true_boundaries(s, period)
    } else {
        steps::TrueBoundaries::default()
    };
    let equilibrium = period.and_then(|h| analysis::sampled_equilibrium(problem, h));
    warnings.extend(steps::period_warning(s, period, &true_boundaries));
    let sim = s.simulation_spec().ok();
    let engine = sim.as_ref().and_then(steps::engine);
    let stiffness = steps::stiffness(s);
    let too_stiff = steps::too_stiff(s, period, &stiffness);
    let (modes, modes_skipped) = if mode_trials {
        steps::modes(s, too_stiff)
    } else {
        (None, None)
    };
    warnings.extend(too_stiff.then(|| steps::stiffness_warning(s, &stiffness)));
    warnings.extend(steps::target_warning(s, &engine, period));
    let safety = steps::safety_check(s);
    if safety.is_some()
        && let Some(sim) = &sim
        && let Some(why) = steps::barrier_infeasible_at_start(sim)
    {
        warnings.push(why);
    }
    let testbed = sim.as_ref().and_then(formctl_sim::testbed::fit);
    if let Some(fit) = &testbed {
        warnings.extend(steps::testbed_warnings(fit, safety.is_some()));
    }
    CheckReport {
        name: Some(s.name().to_string()),
        errors: if strict {
            steps::strict_errors(&warnings)
        } else {
            Vec::new()
        },
        warnings,
        admissible: Some(true),
        spanning_tree: Some(problem.topology().spanning_tree()),
        bounds: Some(problem.bounds()),
        period,
        winding: Some(winding),
        stability_boundary: true_boundaries.paper,
        boundary_skipped: true_boundaries.skipped,
        equilibrium,
        variant_boundary: true_boundaries.variant,
        engine,
        robot: text::describe_model(&v.robot),
        modes,
        modes_skipped,
        safety,
        testbed,
        stiffness: Some(stiffness),
        compensated: v.law.compensate_hold && period.is_some(),
    }
}
