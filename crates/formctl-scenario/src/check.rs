//! `formctl check`: the scenario against the paper's conditions, as a report
//! for people and as JSON.

use crate::scenario::{Scenario, ScenarioError, inspect_scenario, parse_scenario_with_overrides};
use formctl_sim::analysis::{self, SampledEquilibrium, Stiffness, WindingReport};
use formctl_sim::testbed::TestbedFit;
use formctl_sim::variants::{AngleError, Barrier, Safety};
use formctl_sim::{SpanningTree, TheoremBounds};
use serde_json::{Value, json};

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
    let bounds = problem.bounds();
    let period = s.simulation().mode.period();
    let mut warnings = s.warnings();
    if let Some((field, message)) = crate::recording::recording_too_large(s) {
        warnings.push(format!(
            "{field}: `formctl run` will refuse this scenario: {message}"
        ));
    }
    let winding = analysis::winding(problem, s.initial_positions(), s.target().position(0.0), 8);
    if !winding.consistent {
        warnings.push(format!("initial: {}", winding.explain()));
    }
    let mut boundary_skipped = None;
    let mut affordable = |delay: f64| {
        let work = analysis::boundary_work(problem, delay);
        let ok = work.flops <= BOUNDARY_FLOPS;
        if !ok && boundary_skipped.is_none() {
            boundary_skipped = Some(describe_skipped(problem.agents(), delay, work));
        }
        ok
    };
    let stability_boundary = if boundaries && affordable(0.0) {
        analysis::stability_boundary(problem)
    } else {
        None
    };
    let equilibrium = period.and_then(|h| analysis::sampled_equilibrium(problem, h));
    let v = s.variants();
    let delay = v.sampling.delay;
    let variant_boundary = match period {
        Some(_) if boundaries && (v.law.compensate_hold || delay > 0.0) && affordable(delay) => {
            let label = match (v.law.compensate_hold, delay > 0.0) {
                (true, true) => format!("compensated hold, delay {delay} s"),
                (true, false) => "compensated hold".to_string(),
                _ => format!("delay {delay} s"),
            };
            analysis::stability_boundary_with(problem, &v.law, delay).map(|h| (label, h))
        }
        _ => None,
    };
    if let Some(h) = period {
        let (label, boundary) = match &variant_boundary {
            Some((label, hb)) => (format!(" ({label})"), Some(*hb)),
            None if v.law.compensate_hold || delay > 0.0 => (String::new(), None),
            None => (String::new(), stability_boundary),
        };
        match boundary {
            Some(hb) if h > hb => warnings.push(format!(
                "simulation.period: h = {h:?} is beyond the true local stability boundary of the sampled loop{label}, h* = {hb:.6} (from the eigenvalues of the exact hold map at its relative equilibrium): the formation is unstable at this period"
            )),
            _ => {}
        }
    }
    let sim = s.simulation_spec().ok();
    let engine = sim.as_ref().and_then(|sim| {
        sim.engine().ok().map(|k| {
            (
                k.name().to_string(),
                formctl_sim::engine::fast::uncovered(sim),
            )
        })
    });
    let stiffness = analysis::stiffness(
        problem,
        s.initial_positions(),
        s.target().position(0.0),
        s.simulation().duration,
    );
    let budget = s.simulation().max_steps as f64 / 2.0;
    let too_stiff = period.is_none()
        && (stiffness.steps_estimate.is_nan() || stiffness.steps_estimate > budget);
    // A continuous run that exhausts its step budget says nothing about the
    // angle-error modes, and three of them took 11 s (fuzzer: c = 1e6).
    let work = (problem.agents() as u64).saturating_mul(crate::recording::records(s));
    let trials = if !mode_trials {
        None
    } else if problem.agents() > MODE_TRIAL_LIMIT {
        Some(Err(format!("more than {MODE_TRIAL_LIMIT} agents")))
    } else if work > MODE_TRIAL_WORK {
        Some(Err(format!(
            "{work} agent-records (agents x recorded states), more than {MODE_TRIAL_WORK}"
        )))
    } else if too_stiff {
        Some(Err(
            "the problem is extremely stiff (see the warning)".into()
        ))
    } else {
        Some(self::mode_trials(s))
    };
    let (modes, modes_skipped) = match trials {
        None => (None, None),
        Some(Ok(m)) => (Some(m), None),
        Some(Err(why)) => (None, Some(why)),
    };
    if too_stiff {
        warnings.push(format!(
            "simulation.duration: the problem is extremely stiff for an explicit integrator: its fastest rate is about {:.3e} 1/s, so the continuous run needs at least about {:.3e} steps over its {} s (simulation.max_steps = {}); the run will stop, reported as diverged, when the step budget or the smallest step is reached. Smaller gains or distances, a shorter duration, or sampled mode avoid it",
            stiffness.rate,
            stiffness.steps_estimate,
            s.simulation().duration,
            s.simulation().max_steps
        ));
    }
    // A continuous run whose integrator sees the target's motion must
    // resolve it: the reference engine integrates absolute positions, and
    // a speed limit clips the absolute velocity on either engine.
    let follows = match &engine {
        Some((name, _)) if name == "reference" => {
            Some("the reference engine integrates absolute positions")
        }
        _ if v.law.max_speed.is_some() => Some("the speed limit clips the absolute velocity"),
        _ => None,
    };
    let duration = s.simulation().duration;
    if let (None, Some(why), Some(omega)) = (period, follows, s.target().turn_rate())
        && let steps = analysis::target_steps(omega, duration, s.rtol())
        && steps > budget
    {
        warnings.push(format!(
            "target.omega: the target's velocity turns at {omega:e} rad/s and this run's integrator follows it ({why}): it needs about {steps:.3e} steps over its {duration} s at simulation.rtol = {:e}, against simulation.max_steps = {} (the run stops, reported as diverged, if it reaches the budget). A slower target, a shorter duration, a looser rtol or sampled mode avoid it",
            s.rtol(),
            s.simulation().max_steps
        ));
    }
    let safety = v.safety.map(|safety| SafetyCheck {
        safety,
        radius: v.barrier_radius().unwrap_or(safety.safety_radius),
        formation_closest: problem
            .formation()
            .closest_pair()
            .map(|(d, i, j)| (d, i + 1, j + 1)),
    });
    if safety.is_some()
        && let Some(sim) = &sim
        && let Some(why) = barrier_infeasible_at_start(sim)
    {
        warnings.push(why);
    }
    let testbed = sim.as_ref().and_then(formctl_sim::testbed::fit);
    if let Some(fit) = &testbed {
        warnings.extend(testbed_warnings(fit, safety.is_some()));
    }
    let mut errors = Vec::new();
    if strict {
        for w in &warnings {
            let field = w.split(':').next().unwrap_or("warning").to_string();
            errors.push(ScenarioError::new(field, format!("--strict: {w}")));
        }
    }
    CheckReport {
        name: Some(s.name().to_string()),
        errors,
        warnings,
        admissible: Some(true),
        spanning_tree: Some(problem.topology().spanning_tree()),
        bounds: Some(bounds),
        period,
        winding: Some(winding),
        stability_boundary,
        boundary_skipped,
        equilibrium,
        variant_boundary,
        engine,
        robot: describe_model(&v.robot),
        modes,
        modes_skipped,
        safety,
        testbed,
        stiffness: Some(stiffness),
        compensated: v.law.compensate_hold && period.is_some(),
    }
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
fn barrier_infeasible_at_start(sim: &formctl_sim::Simulation) -> Option<String> {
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
fn testbed_warnings(fit: &TestbedFit, barrier: bool) -> Vec<String> {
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

/// A number rounded for reading: six significant digits, trailing zeros
/// dropped.
pub fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = (5 - libm::floor(libm::log10(v.abs())) as i32).clamp(0, 15) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The robot line: the model, and for a profile its testbed and margin.
fn describe_model(model: &formctl_sim::variants::RobotModel) -> Option<String> {
    let formctl_sim::variants::RobotModel::Unicycle { robot, testbed, .. } = model else {
        return None;
    };
    let line = describe_robot(robot);
    Some(match testbed {
        Some(t) => line.replacen(
            "unicycle: ",
            &format!(
                "unicycle, the {} profile (each limit {}% below the testbed's): ",
                t.testbed.profile.name(),
                short(100.0 * t.margin)
            ),
            1,
        ),
        None => line,
    })
}

/// One line on a unicycle model: projection, limits, wheels (rounded for
/// reading; the resolved scenario has every digit).
fn describe_robot(u: &formctl_core::Unicycle) -> String {
    let lim = |v: f64, unit: &str| {
        if v.is_finite() {
            format!("{} {unit}", short(v))
        } else {
            "none".into()
        }
    };
    let wheels = match u.wheels() {
        None => "no wheels modelled".to_string(),
        Some(w) => format!(
            "wheels r = {}, axle {}, max wheel speed {}",
            short(w.wheel_radius),
            short(w.axle_length),
            w.max_wheel_speed
                .map_or("none".to_string(), |m| format!("{} rad/s", short(m)))
        ),
    };
    format!(
        "unicycle: projection l = {}, max |v| {}, max |omega| {}, {wheels}; metrics are the controlled points'",
        short(u.projection()),
        lim(u.max_linear(), "/s"),
        lim(u.max_angular(), "rad/s")
    )
}

impl SafetyCheck {
    fn describe(&self) -> String {
        let s = &self.safety;
        let radius = if self.radius == s.safety_radius {
            format!("points kept {} apart", short(self.radius))
        } else {
            format!(
                "points kept {} apart (safety_radius {} + projection {})",
                short(self.radius),
                short(s.safety_radius),
                short(self.radius - s.safety_radius)
            )
        };
        let clip = if s.magnitude_limit.is_finite() {
            format!(", commands first clipped to {}", short(s.magnitude_limit))
        } else {
            String::new()
        };
        let arena = s.arena.map_or(String::new(), |a| {
            format!(
                ", arena [{}, {}] x [{}, {}]",
                short(a.x_min),
                short(a.x_max),
                short(a.y_min),
                short(a.y_max)
            )
        });
        let sensing = match s.barrier {
            Barrier::Local { sensing_radius } => {
                format!(
                    ", each agent sensing others within {}",
                    short(sensing_radius)
                )
            }
            Barrier::Centralized => String::new(),
        };
        let closest = self.formation_closest.map_or(String::new(), |(d, i, j)| {
            format!(
                "; the formation's closest pair, agents {i} and {j}, is {} apart",
                short(d)
            )
        });
        format!(
            "{} barrier: {radius}, gain {}{clip}{arena}{sensing}{closest}",
            s.barrier.name(),
            short(s.gain)
        )
    }

    fn to_json(&self) -> Value {
        let s = &self.safety;
        json!({
            "barrier": s.barrier.name(),
            "safety_radius": num(s.safety_radius),
            "radius": num(self.radius),
            "barrier_gain": num(s.gain),
            "magnitude_limit": num(s.magnitude_limit),
            "arena": s.arena.map(|a| [a.x_min, a.x_max, a.y_min, a.y_max]),
            "sensing_radius": match s.barrier { Barrier::Local { sensing_radius } => num(sensing_radius), Barrier::Centralized => Value::Null },
            "formation_closest_pair": self.formation_closest.map(|(d, i, j)| json!({"distance": num(d), "agents": [i, j]})),
        })
    }
}

fn testbed_json(fit: &TestbedFit) -> Value {
    json!({
        "profile": fit.testbed.profile.name(),
        "fits": fit.fits(),
        "robots": fit.robots,
        "max_robots": formctl_core::Testbed::MAX_ROBOTS,
        "starts_outside": fit.starts_outside,
        "starts_too_close": fit.starts_too_close.iter().map(|(i, j)| [i, j]).collect::<Vec<_>>(),
        "starts_within_barrier": fit.starts_within_barrier.iter().map(|(i, j)| [i, j]).collect::<Vec<_>>(),
        "iterations": fit.iterations,
        "path_margin": num(fit.path_margin),
        "turn_rate_needed": num(fit.turn_rate_needed),
        "turn_rate_allowed": num(fit.turn_rate_allowed),
        "barrier_guarantees_collision_test": fit.barrier_guarantees(),
        "barrier_radius_needed": num(fit.barrier_radius_needed),
    })
}

fn describe_testbed(fit: &TestbedFit) -> String {
    let verdict = if fit.fits() { "fits" } else { "does NOT fit" };
    let starts = match (
        fit.starts_outside.is_empty(),
        fit.starts_too_close.is_empty(),
    ) {
        (true, true) => "starts inside the arena, none too close".to_string(),
        (false, _) => format!("{} start(s) outside the arena", fit.starts_outside.len()),
        (true, false) => format!("{} pair(s) start too close", fit.starts_too_close.len()),
    };
    let path = if fit.path_margin >= 0.0 {
        format!(
            "the turning formation stays {} m inside the walls",
            short(fit.path_margin)
        )
    } else {
        format!(
            "the turning formation leaves the arena by {} m",
            short(-fit.path_margin)
        )
    };
    let steps = if fit.whole_duration {
        format!(
            "{} steps of {} s",
            fit.iterations,
            short(fit.testbed.time_step)
        )
    } else {
        format!(
            "{} whole steps of {} s (the testbed's), to t = {}",
            fit.iterations,
            short(fit.testbed.time_step),
            short(fit.iterations as f64 * fit.testbed.time_step)
        )
    };
    format!(
        "{}: {verdict} ({} robots of at most {}; {starts}; {path}; turning {} rad/s {} the {} rad/s the wheels allow); {steps}",
        fit.testbed.profile.name(),
        fit.robots,
        formctl_core::Testbed::MAX_ROBOTS,
        short(fit.turn_rate_needed),
        if fit.wheels_keep_up() { "<" } else { ">=" },
        short(fit.turn_rate_allowed)
    )
}

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

impl CheckReport {
    /// The JSON of `check --json`, with exactly the documented keys.
    pub fn to_json(&self) -> Value {
        let spanning_tree = self.spanning_tree.as_ref().map(|st| {
            json!({
                "exists": st.exists,
                "roots": st.roots.iter().map(|r| r + 1).collect::<Vec<_>>(),
                "unreachable": st.best_root.as_ref().map(|(_, u)| u.iter().map(|k| k + 1).collect::<Vec<_>>()).unwrap_or_default(),
            })
        });
        let bounds = self.bounds.as_ref().map(|b| {
            json!({
                "c": num(b.c),
                "c_min": num(b.c_min),
                "c_satisfied": b.c_satisfied,
                "M": num(b.m),
                "h_max_paper": num(b.h_max),
                "period": self.period.map(num),
                "period_within_h_max": self.period.map(|h| b.period_within_h_max(h)),
                "rotation_rate": num(b.rotation_rate),
                "direction": b.direction.map(|d| d.as_str()),
            })
        });
        let analysis = self.name.as_ref().map(|_| {
            json!({
                "stability_boundary": self.stability_boundary.map(num),
                "stability_boundary_skipped": self.boundary_skipped,
                "variant_boundary": self.variant_boundary.as_ref().map(|(label, h)| json!({"law": label, "h": num(*h)})),
                "settled_radius_offset_max": self.equilibrium.as_ref().map(|eq| if self.compensated { json!(0.0) } else { num(eq.radial_offset.iter().cloned().fold(0.0, f64::max)) }),
                "engine": self.engine.as_ref().map(|(name, _)| name.clone()),
                "robot": self.robot,
                "fast_engine_not_covering": self.engine.as_ref().and_then(|(_, why)| why.clone()),
                "winding_consistent": self.winding.as_ref().map(|w| w.consistent),
                "modes": self.modes.as_ref().map(|m| m.iter().map(|t| json!({
                    "angle_error": t.angle_error.name(),
                    "reaches_formation": t.reaches_formation,
                    "spacing_error_max": num(t.spacing_error_max),
                    "diverged": t.diverged,
                })).collect::<Vec<_>>()),
                "modes_skipped": self.modes_skipped,
                "stiffness": self.stiffness.map(|st| json!({"rate": num(st.rate), "steps_estimate": num(st.steps_estimate)})),
                "safety": self.safety.as_ref().map(SafetyCheck::to_json),
                "testbed": self.testbed.as_ref().map(testbed_json),
            })
        });
        json!({
            "ok": self.ok(),
            "errors": self.errors.iter().map(|e| json!({"field": e.field, "message": e.message})).collect::<Vec<_>>(),
            "warnings": self.warnings,
            "admissible": self.admissible,
            "spanning_tree": spanning_tree,
            "bounds": bounds,
            "analysis": analysis,
        })
    }

    /// The report for a terminal.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let mut line = |s: String| {
            out.push_str(&s);
            out.push('\n');
        };
        match &self.name {
            Some(n) => line(format!("scenario `{n}`")),
            None => line("scenario: invalid".to_string()),
        }
        for e in &self.errors {
            line(format!("  error   {}: {}", e.field, e.message));
        }
        if let Some(a) = self.admissible {
            line(format!(
                "  formation      {}",
                if a {
                    "admissible (Definition 1)"
                } else {
                    "NOT admissible (Definition 1)"
                }
            ));
        }
        if let Some(st) = &self.spanning_tree {
            if st.exists {
                let roots: Vec<usize> = st.roots.iter().map(|r| r + 1).collect();
                line(format!(
                    "  spanning tree  yes; possible roots: {}",
                    formctl_sim::error::fmt_list(&roots)
                ));
            } else if let Some((root, unreachable)) = &st.best_root {
                let u: Vec<usize> = unreachable.iter().map(|k| k + 1).collect();
                line(format!(
                    "  spanning tree  NONE: from agent {} (the best root) agents {} are unreachable",
                    root + 1,
                    formctl_sim::error::fmt_list(&u)
                ));
            }
        }
        if let Some(b) = &self.bounds {
            line(format!(
                "  Theorem 1      c = {} {} c_min = |mu| d_max = {}  ({}); M = {}",
                b.c,
                if b.c_satisfied { ">" } else { "<=" },
                b.c_min,
                if b.c_satisfied {
                    "satisfied"
                } else {
                    "NOT satisfied"
                },
                b.m
            ));
            line(format!(
                "  Theorem 2      h_max = min(1/(2 gamma lambda R^2 M), 1/(lambda mu^2 d_max)) = min({:.6}, {:.6}) = {:.6}",
                b.h_max_radial, b.h_max_spacing, b.h_max
            ));
            if let Some(h) = self.period {
                line(format!(
                    "  period         h = {h} {} h_max{}",
                    if b.period_within_h_max(h) { "<" } else { ">=" },
                    if b.period_within_h_max(h) {
                        " (within Theorem 2)"
                    } else {
                        " (outside Theorem 2's sufficient bound)"
                    }
                ));
            }
            if let Some(hb) = self.stability_boundary {
                line(format!(
                    "  true boundary  the exact hold map's relative equilibrium is locally stable for h < {hb:.6} (Theorem 2's bound is {:.1}x smaller)",
                    hb / b.h_max
                ));
            }
            if let Some(why) = &self.boundary_skipped {
                line(format!("  true boundary  not computed: {why}"));
            }
            if let Some(eq) = &self.equilibrium {
                let worst = eq.radial_offset.iter().cloned().fold(0.0, f64::max);
                if self.compensated {
                    line(format!(
                        "  sampled loop   with the hold compensated, settles at R_i itself (uncompensated it would settle up to {worst:.3e} above); turns {:.6} rad per sample, {:.6} rad/s",
                        eq.angle_per_sample, eq.rotation_rate
                    ));
                } else {
                    line(format!(
                        "  sampled loop   settles at rho*_i > R_i, not at R_i (largest offset {worst:.3e}); turns {:.6} rad per sample, {:.6} rad/s",
                        eq.angle_per_sample, eq.rotation_rate
                    ));
                }
            }
            line(format!(
                "  rotation       lambda mu c = {} rad/s, {}",
                b.rotation_rate,
                b.direction
                    .map(|d| d.as_str())
                    .unwrap_or("not turning (c = 0)")
            ));
        }
        if let Some((label, hb)) = &self.variant_boundary {
            line(format!(
                "  this law       {label}: locally stable for h < {hb:.6}"
            ));
        }
        if let Some(w) = &self.winding {
            line(format!("  winding        {}", w.explain()));
        }
        if let Some(modes) = &self.modes {
            let parts: Vec<String> = modes
                .iter()
                .map(|m| {
                    format!(
                        "{} {}",
                        m.angle_error.name(),
                        if m.diverged {
                            "diverges".to_string()
                        } else if m.reaches_formation {
                            "reaches it".to_string()
                        } else {
                            format!(
                                "does not (spacing error {:.3} rad left)",
                                m.spacing_error_max
                            )
                        }
                    )
                })
                .collect();
            line(format!(
                "  angle errors   from this start, run for the duration (formation reached: errors below 0.05): {}",
                parts.join("; ")
            ));
        }
        if let Some(why) = &self.modes_skipped {
            line(format!("  angle errors   not simulated: {why}"));
        }
        if let Some(r) = &self.robot {
            line(format!("  robot          {r}"));
        }
        if let Some(sc) = &self.safety {
            line(format!("  safety         {}", sc.describe()));
        }
        if let Some(fit) = &self.testbed {
            line(format!("  testbed        {}", describe_testbed(fit)));
        }
        if let Some((name, why)) = &self.engine {
            line(format!(
                "  engine         {name}{}",
                why.as_ref()
                    .map(|w| format!(" (the fast engine does not cover {w})"))
                    .unwrap_or_default()
            ));
        }
        for w in &self.warnings {
            line(format!("  warning {w}"));
        }
        line(if self.ok() {
            if self.warnings.is_empty() {
                "ok".into()
            } else {
                format!("ok, with {} warning(s)", self.warnings.len())
            }
        } else {
            format!("{} error(s)", self.errors.len())
        });
        out
    }
}
