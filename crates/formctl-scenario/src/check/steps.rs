//! The steps of [`super::check_scenario_opts`]: each finds one part of the report
//! (the true boundaries, the engine, the mode trials, the barrier, the
//! testbed) or the warning of one condition.

use super::{
    BOUNDARY_FLOPS, DEVELOPMENT_FLOP_RATE, MODE_TRIAL_LIMIT, MODE_TRIAL_STEPS,
    MODE_TRIAL_TOLERANCE, MODE_TRIAL_WORK, ModeTrial, SafetyCheck, short,
};
use crate::scenario::{Scenario, ScenarioError};
use formctl_sim::analysis::{self, Stiffness};
use formctl_sim::testbed::TestbedFit;
use formctl_sim::variants::AngleError;

/// The warning that `formctl run` will refuse the scenario (its recording
/// is too large).
pub(super) fn recording_warning(s: &Scenario) -> Option<String> {
    crate::recording::recording_too_large(s).map(|(field, message)| {
        format!("{field}: `formctl run` will refuse this scenario: {message}")
    })
}

/// The true stability boundaries `check` computed, and why one was not.
#[derive(Debug, Default)]
pub(super) struct TrueBoundaries {
    /// The paper's hold map's `h*`.
    pub paper: Option<f64>,
    /// The scenario's own sampled law's `(label, h*)`, when it differs
    /// from the paper's (hold compensation, a delay).
    pub variant: Option<(String, f64)>,
    /// Why the first boundary above [`BOUNDARY_FLOPS`] was skipped, and
    /// how long it would take.
    pub skipped: Option<String>,
}

/// The true stability boundaries: the paper's hold map's, and in sampled
/// mode the scenario's own law's when it compensates the hold or delays
/// its commands; each only when its work is at most [`BOUNDARY_FLOPS`].
pub(super) fn true_boundaries(s: &Scenario, period: Option<f64>) -> TrueBoundaries {
    let problem = s.problem();
    let v = s.variants();
    let delay = v.sampling.delay;
    let mut skipped = None;
    let mut affordable = |delay: f64| {
        let work = analysis::boundary_work(problem, delay);
        let ok = work.flops <= BOUNDARY_FLOPS;
        if !ok && skipped.is_none() {
            skipped = Some(describe_skipped(problem.agents(), delay, work));
        }
        ok
    };
    let paper = if affordable(0.0) {
        analysis::stability_boundary(problem)
    } else {
        None
    };
    let variant = match period {
        Some(_) if (v.law.compensate_hold || delay > 0.0) && affordable(delay) => {
            let label = match (v.law.compensate_hold, delay > 0.0) {
                (true, true) => format!("compensated hold, delay {delay} s"),
                (true, false) => "compensated hold".to_string(),
                _ => format!("delay {delay} s"),
            };
            analysis::stability_boundary_with(problem, &v.law, delay).map(|h| (label, h))
        }
        _ => None,
    };
    TrueBoundaries {
        paper,
        variant,
        skipped,
    }
}

/// The warning that the sampling period is beyond the true boundary `h*`
/// of the law the run uses (the scenario's own when it differs from the
/// paper's; none when that one was not computed).
pub(super) fn period_warning(
    s: &Scenario,
    period: Option<f64>,
    b: &TrueBoundaries,
) -> Option<String> {
    let h = period?;
    let v = s.variants();
    let (label, boundary) = match &b.variant {
        Some((label, hb)) => (format!(" ({label})"), Some(*hb)),
        None if v.law.compensate_hold || v.sampling.delay > 0.0 => (String::new(), None),
        None => (String::new(), b.paper),
    };
    let hb = boundary.filter(|&hb| h > hb)?;
    Some(format!(
        "simulation.period: h = {h:?} is beyond the true local stability boundary of the sampled loop{label}, h* = {hb:.6} (from the eigenvalues of the exact hold map at its relative equilibrium): the formation is unstable at this period"
    ))
}

/// The engine a run uses, and what the fast engine does not cover when it
/// is not that one.
pub(super) fn engine(sim: &formctl_sim::Simulation) -> Option<(String, Option<String>)> {
    sim.engine().ok().map(|k| {
        (
            k.name().to_string(),
            formctl_sim::engine::fast::uncovered(sim),
        )
    })
}

/// The continuous law's stiffness from the initial positions, over the
/// run's duration.
pub(super) fn stiffness(s: &Scenario) -> Stiffness {
    analysis::stiffness(
        s.problem(),
        s.initial_positions(),
        s.target().position(0.0),
        s.simulation().duration,
    )
}

/// Half of `simulation.max_steps`: the steps a continuous run may expect
/// to need before `check` warns.
fn step_budget(s: &Scenario) -> f64 {
    s.simulation().max_steps as f64 / 2.0
}

/// Whether a continuous run is too stiff for its step budget (its step
/// estimate is above [`step_budget`], or unknown).
pub(super) fn too_stiff(s: &Scenario, period: Option<f64>, stiffness: &Stiffness) -> bool {
    period.is_none()
        && (stiffness.steps_estimate.is_nan() || stiffness.steps_estimate > step_budget(s))
}

/// The warning of an extremely stiff continuous run: its fastest rate and
/// the steps it needs against `simulation.max_steps`.
pub(super) fn stiffness_warning(s: &Scenario, stiffness: &Stiffness) -> String {
    format!(
        "simulation.duration: the problem is extremely stiff for an explicit integrator: its fastest rate is about {:.3e} 1/s, so the continuous run needs at least about {:.3e} steps over its {} s (simulation.max_steps = {}); the run will stop, reported as diverged, when the step budget or the smallest step is reached. Smaller gains or distances, a shorter duration, or sampled mode avoid it",
        stiffness.rate,
        stiffness.steps_estimate,
        s.simulation().duration,
        s.simulation().max_steps
    )
}

/// The angle-error mode trials `(modes, why not)`: not above
/// [`MODE_TRIAL_LIMIT`] agents or [`MODE_TRIAL_WORK`], nor when the problem
/// is too stiff.
pub(super) fn modes(s: &Scenario, too_stiff: bool) -> (Option<Vec<ModeTrial>>, Option<String>) {
    let agents = s.problem().agents();
    // A continuous run that exhausts its step budget says nothing about the
    // angle-error modes, and three of them took 11 s (fuzzer: c = 1e6).
    let work = (agents as u64).saturating_mul(crate::recording::records(s));
    let trials = if agents > MODE_TRIAL_LIMIT {
        Err(format!("more than {MODE_TRIAL_LIMIT} agents"))
    } else if work > MODE_TRIAL_WORK {
        Err(format!(
            "{work} agent-records (agents x recorded states), more than {MODE_TRIAL_WORK}"
        ))
    } else if too_stiff {
        Err("the problem is extremely stiff (see the warning)".into())
    } else {
        mode_trials(s)
    };
    match trials {
        Ok(m) => (Some(m), None),
        Err(why) => (None, Some(why)),
    }
}

/// The warning of a continuous run whose integrator follows a turning
/// target's motion (the reference engine, or a speed limit) with more
/// steps than its budget.
pub(super) fn target_warning(
    s: &Scenario,
    engine: &Option<(String, Option<String>)>,
    period: Option<f64>,
) -> Option<String> {
    // A continuous run whose integrator sees the target's motion must
    // resolve it: the reference engine integrates absolute positions, and
    // a speed limit clips the absolute velocity on either engine.
    let follows = match engine {
        Some((name, _)) if name == "reference" => {
            Some("the reference engine integrates absolute positions")
        }
        _ if s.variants().law.max_speed.is_some() => {
            Some("the speed limit clips the absolute velocity")
        }
        _ => None,
    };
    let duration = s.simulation().duration;
    if let (None, Some(why), Some(omega)) = (period, follows, s.target().turn_rate())
        && let steps = analysis::target_steps(omega, duration, s.rtol())
        && steps > step_budget(s)
    {
        Some(format!(
            "target.omega: the target's velocity turns at {omega:e} rad/s and this run's integrator follows it ({why}): it needs about {steps:.3e} steps over its {duration} s at simulation.rtol = {:e}, against simulation.max_steps = {} (the run stops, reported as diverged, if it reaches the budget). A slower target, a shorter duration, a looser rtol or sampled mode avoid it",
            s.rtol(),
            s.simulation().max_steps
        ))
    } else {
        None
    }
}

/// The barrier certificate of `[safety]`: the radius its rows keep and the
/// formation's closest pair (1-based).
pub(super) fn safety_check(s: &Scenario) -> Option<SafetyCheck> {
    let v = s.variants();
    v.safety.map(|safety| SafetyCheck {
        safety,
        radius: v.barrier_radius().unwrap_or(safety.safety_radius),
        formation_closest: s
            .problem()
            .formation()
            .closest_pair()
            .map(|(d, i, j)| (d, i + 1, j + 1)),
    })
}

/// Under `--strict`, every warning as an error on the key it names.
pub(super) fn strict_errors(warnings: &[String]) -> Vec<ScenarioError> {
    warnings
        .iter()
        .map(|w| {
            let field = w.split(':').next().unwrap_or("warning").to_string();
            ScenarioError::new(field, format!("--strict: {w}"))
        })
        .collect()
}

/// The scenario run once in each angle-error mode, for its whole duration;
/// the reason there is no verdict otherwise.
fn mode_trials(s: &Scenario) -> Result<Vec<ModeTrial>, String> {
    let sim = s.simulation_spec().map_err(|e| e.to_string())?;
    AngleError::ALL
        .iter()
        .map(|&(mode, _)| {
            let mut v = sim.variants().clone();
            v.law.angle_error = mode;
            let mut config = *sim.config();
            config.max_steps = config.max_steps.min(MODE_TRIAL_STEPS);
            let failed = |e: formctl_sim::SimError| format!("the {} trial: {e}", mode.name());
            let trial = sim
                .clone()
                .with_variants(v)
                .and_then(|t| t.with_config(config))
                .map_err(failed)?;
            let r = trial
                .run(&mut formctl_sim::engine::NoObserver)
                .map_err(failed)?;
            // The integrator gave up (no agent to blame): says nothing
            // about the mode.
            if let Some(d) = r.divergence.as_ref().filter(|d| d.agent.is_none()) {
                return Err(format!(
                    "the {} trial's integrator gave up at t = {:.6} s after {} steps (a trial gets at most {}; the run itself simulation.max_steps = {})",
                    mode.name(),
                    d.t,
                    r.solver.steps,
                    config.max_steps,
                    sim.config().max_steps
                ));
            }
            Ok(ModeTrial {
                angle_error: mode,
                reaches_formation: r.divergence.is_none()
                    && r.metrics.spacing_error_max < MODE_TRIAL_TOLERANCE
                    && r.metrics.radial_error_max < MODE_TRIAL_TOLERANCE,
                spacing_error_max: r.metrics.spacing_error_max,
                diverged: r.divergence.is_some(),
            })
        })
        .collect()
}

/// Why a boundary of `work` was skipped, in a sentence.
fn describe_skipped(agents: usize, delay: f64, work: analysis::BoundaryWork) -> String {
    let what = if work.structured {
        format!(
            "one eigenvalue problem of size {} (the graph's Laplacian; the radii are equal)",
            work.size
        )
    } else {
        format!(
            "about {} dense eigenvalue problems of size {} ({})",
            analysis::TYPICAL_PERIODS,
            work.size,
            if delay > 0.0 {
                "the delayed map's positions and held commands"
            } else {
                "the radii are not all equal"
            }
        )
    };
    format!(
        "the true stability boundary of {agents} agents needs {what}, about {:.1e} floating-point operations: about {:.0} s on the development machine, more than check's budget of {:.1e}",
        work.flops,
        work.flops / DEVELOPMENT_FLOP_RATE,
        BOUNDARY_FLOPS
    )
}

/// The barrier's program at the start: the run's first control step (a
/// sampled run's first hold, a continuous run's first accepted step), run
/// alone; a warning when a program there was hard (infeasible, relaxed,
/// failed or stopped), naming what the run will do about it.
pub(super) fn barrier_infeasible_at_start(sim: &formctl_sim::Simulation) -> Option<String> {
    let mut cfg = *sim.config();
    let first = cfg.mode.period().unwrap_or(cfg.output_interval);
    cfg.duration = first.min(cfg.duration);
    cfg.output_interval = cfg.duration;
    let report = sim
        .with_config(cfg)
        .ok()?
        .run(&mut formctl_sim::engine::NoObserver)
        .ok()?;
    let f = report.safety?;
    let hard = f.hard_programs()?;
    Some(format!(
        "safety.barrier: the barrier's program is hard at the start ({hard}; e.g. agents already inside the radius with the robots' limits): the run relaxes such programs, dropping the actuator rows, then softening the walls, then the pairs, and counts each kind"
    ))
}

/// What a testbed's fit warns of: each names the key to change.
pub(super) fn testbed_warnings(fit: &TestbedFit, barrier: bool) -> Vec<String> {
    let tb = &fit.testbed;
    let name = tb.profile.name();
    let mut w = Vec::new();
    if fit.robots > formctl_core::Testbed::MAX_ROBOTS {
        w.push(format!(
            "robot.profile: {} robots: the testbed ({name}) runs at most {}",
            fit.robots,
            formctl_core::Testbed::MAX_ROBOTS
        ));
    }
    if !fit.starts_outside.is_empty() {
        w.push(format!(
            "initial: robot(s) {} start outside the testbed's arena [{}, {}] x [{}, {}]: its simulator counts every step a robot is outside as an error",
            formctl_sim::error::fmt_list(&fit.starts_outside),
            tb.arena.x_min,
            tb.arena.x_max,
            tb.arena.y_min,
            tb.arena.y_max
        ));
    }
    if !fit.starts_too_close.is_empty() {
        let pairs: Vec<String> = fit
            .starts_too_close
            .iter()
            .map(|(i, j)| format!("{i} and {j}"))
            .collect();
        w.push(format!(
            "initial: robots {} start with their collision points within {} m: the testbed's simulator counts that as a collision from the first step",
            pairs.join(", "),
            short(tb.collision_distance)
        ));
    }
    if !fit.starts_within_barrier.is_empty() && fit.starts_too_close.is_empty() {
        let pairs: Vec<String> = fit
            .starts_within_barrier
            .iter()
            .map(|(i, j)| format!("{i} and {j}"))
            .collect();
        w.push(format!(
            "initial: robots {} start closer than the barrier's radius {} m: the certificate pushes them apart first, and the testbed may count collisions while it does",
            pairs.join(", "),
            short(fit.barrier_radius.unwrap_or(0.0))
        ));
    }
    if fit.path_margin < 0.0 {
        w.push(format!(
            "formation: the formation turning around the target (its outermost axle {} m from it) leaves the testbed's arena by {} m at t = {} s",
            short(fit.reach),
            short(-fit.path_margin),
            short(fit.path_margin_t)
        ));
    }
    if !fit.wheels_keep_up() {
        w.push(format!(
            "controller: the pattern turns at lambda |mu| c = {} rad/s, faster than the wheels allow the outermost robot, max_linear / (R_max + axle / 2) = {} rad/s: the robots cannot hold the formation (lower lambda, mu or c)",
            short(fit.turn_rate_needed),
            short(fit.turn_rate_allowed)
        ));
    }
    match fit.barrier_guarantees() {
        Some(false) => w.push(format!(
            "safety.safety_radius: the barrier keeps the controlled points {} m apart, which keeps the collision points only {} m apart when the headings oppose; the testbed ({name}) counts {} m as too close (safety_radius {} guarantees it)",
            short(fit.barrier_radius.unwrap_or(0.0)),
            short(fit.collision_points_kept().unwrap_or(0.0)),
            short(tb.collision_distance),
            short(fit.safety_radius_needed())
        )),
        None if !barrier => w.push(format!(
            "safety.barrier: no barrier certificate: nothing keeps the robots apart, and the testbed ({name}) refuses an experiment whose robots come within {} m (set safety.barrier = \"centralized\" or \"local\")",
            short(tb.collision_distance)
        )),
        _ => {}
    }
    w
}
