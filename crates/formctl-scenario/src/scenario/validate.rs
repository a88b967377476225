//! The validation step: a [`RawScenario`] into a [`Scenario`], collecting
//! every error.
//!
//! Each section has its own module and validator, which pushes every error
//! it finds onto [`Errs`] and returns `None` where its value cannot be
//! built. [`from_raw`] reads every section (so that one run reports every
//! mistake), then, when none failed, builds the problem and checks what
//! only the sections together can tell: the variants against the problem,
//! and the starts against the robots and the barrier's arena.

mod controller;
mod errs;
mod formation;
mod initial;
mod output;
mod robot;
mod safety;
mod simulation;
mod stresses;
mod target;
mod topology;

use formctl_core::{Gains, Vec2};
use formctl_sim::variants::{
    AgentEvent, LawVariant, Noise, RobotModel, Safety, Sampling, Variants,
};
use formctl_sim::{Formation, FormationSpec, Mode, Problem, SimError, Target, Topology};

use self::initial::InitialOut;
use self::simulation::SimOut;
use super::raw::{RawSafety, RawScenario};
use super::{Ros2Settings, Scenario, ScenarioError, ScenarioErrors};
use crate::output::OutputSettings;

use self::errs::agent_number;
pub(super) use self::errs::{Errs, show};
pub use self::robot::PROFILE_PROJECTION;
pub use self::safety::profile_safety_radius;
pub use self::target::MOTIONS;
pub(super) use self::target::motion_keys;
pub use self::topology::Inspection;
pub(super) use self::topology::inspect;

/// Every section of a file, read: `None` where it has an error (which the
/// [`Errs`] it was read with holds).
struct Sections {
    name: Option<String>,
    gains: Option<Gains>,
    law: Option<LawVariant>,
    stress: Option<(Option<Noise>, Sampling, Vec<AgentEvent>)>,
    spec: Option<FormationSpec>,
    topology: Option<Topology>,
    /// The formation resolved on the graph, a check only: the problem
    /// resolves it again.
    formation: Option<Formation>,
    target: Option<Target>,
    initial: Option<InitialOut>,
    positions: Option<Vec<Vec2>>,
    sim: Option<SimOut>,
    output: Option<OutputSettings>,
    robot: Option<RobotModel>,
    safety: Option<Option<Safety>>,
    ros2: Option<Ros2Settings>,
}

/// The scenario of `raw`, or every error found in it.
pub(super) fn from_raw(raw: RawScenario) -> Result<Scenario, ScenarioErrors> {
    let mut e = Errs::default();
    let mut notes = Vec::new();
    let sections = read_sections(&mut e, &raw, &mut notes);
    if !e.0.is_empty() {
        return Err(ScenarioErrors(e.0));
    }
    let Sections {
        name: Some(name),
        gains: Some(gains),
        law: Some(law),
        stress: Some((noise, sampling, events)),
        spec: Some(spec),
        topology: Some(topology),
        formation: Some(_),
        target: Some(target),
        initial: Some(init),
        positions: Some(positions),
        sim: Some(sim),
        output: Some(output),
        robot: Some(robot),
        safety: Some(safety),
        ros2,
    } = sections
    else {
        // Every `None` above comes with an error; this is a safety net.
        return Err(ScenarioError::new("document", "invalid scenario").into());
    };
    let problem = Problem::new(gains, topology, &spec)
        .map_err(|err| ScenarioError::new(sim_field(&err, "formation"), err.to_string()))?;
    let sampled = matches!(sim.config.mode, Mode::Sampled { .. });
    notes.extend(ignored_notes(raw.safety.as_ref(), &law, sampled, &sampling));
    let variants = Variants {
        law,
        noise,
        sampling: if sampled {
            sampling
        } else {
            Sampling::default()
        },
        events,
        robot,
        safety,
    };
    variants
        .validate(&problem, &sim.config.mode, sim.config.duration)
        .map_err(|err| ScenarioError::new(sim_field(&err, "controller"), err.to_string()))?;
    check_starts(&variants, &positions, target.position(0.0))?;
    Ok(Scenario {
        name,
        formation_spec: spec,
        problem: problem.into(),
        target,
        initial_spec: init.spec,
        initial_positions: positions.into(),
        variants,
        simulation: sim.config,
        rtol: sim.rtol,
        atol: sim.atol,
        period: sim.period,
        seed: init.seed,
        generated_from: init.generated_from,
        notes,
        output,
        ros2: ros2.unwrap_or_else(|| Ros2Settings::defaults(0)),
    })
}

/// Every section of `raw`, each checked even after errors in the others
/// (in the order the errors are reported). The sections that depend on
/// others (the formation on the graph, the start positions on `N` and the
/// target, the robots on the profile and the stepping, the barrier on the
/// robots) are read when those could be.
fn read_sections(e: &mut Errs, raw: &RawScenario, notes: &mut Vec<String>) -> Sections {
    let name = name(e, raw.name.as_deref());
    let gains = controller::controller(e, raw.controller.as_ref());
    let law = controller::law_variant(e, raw.controller.as_ref());
    let stress = stresses::stresses(
        e,
        raw.noise.as_ref(),
        raw.simulation.as_ref(),
        raw.events.as_deref(),
    );
    let (n, spec) = formation::formation(e, raw.formation.as_ref());
    let topology = topology::topology(e, raw.topology.as_ref(), n);
    let formation = match (&spec, &topology) {
        (Some(spec), Some(t)) => formation::resolve_formation(e, spec, t),
        _ => None,
    };
    let target = target::target(e, raw.target.as_ref());
    let initial = initial::initial(e, raw.initial.as_ref());
    let positions = match (&initial, n, &target) {
        (Some(init), Some(n), Some(target)) => {
            initial::start_positions(e, init, n, target.position(0.0), notes)
        }
        _ => None,
    };
    let profile = robot::profile(e, raw.robot.as_ref());
    let sim = simulation::simulation(e, raw.simulation.as_ref(), profile.flatten());
    let output = output::output(e, raw.output.as_ref());
    let stepping = sim.as_ref().and_then(|s| s.stepping);
    let robot = profile.and_then(|profile| {
        robot::robot(
            e,
            raw.robot.as_ref(),
            raw.initial.as_ref(),
            profile,
            stepping,
        )
    });
    let safety = robot
        .as_ref()
        .and_then(|m| safety::safety(e, raw.safety.as_ref(), m));
    let ros2 = super::ros2::settings(e, raw.ros2.as_ref(), n);
    Sections {
        name,
        gains,
        law,
        stress,
        spec,
        topology,
        formation,
        target,
        initial,
        positions,
        sim,
        output,
        robot,
        safety,
        ros2,
    }
}

/// `name`: required, and a single plain path component, since it is the
/// default output directory `runs/<name>`.
fn name(e: &mut Errs, name: Option<&str>) -> Option<String> {
    match name {
        None => {
            e.push(
                "name",
                "missing: every scenario needs a name (it labels every output)",
            );
            None
        }
        Some(s) if s.trim().is_empty() => {
            e.push("name", "must not be empty");
            None
        }
        Some(s)
            if s == "."
                || s == ".."
                || s.chars()
                    .any(|c| matches!(c, '/' | '\\' | ':') || c.is_control()) =>
        {
            e.push(
                "name",
                format!(
                    "`{}` cannot name the output directory runs/<name>: no `/`, `\\`, `:` or control characters, and not `.` or `..`",
                    s.escape_debug()
                ),
            );
            None
        }
        Some(s) => Some(s.to_string()),
    }
}

/// The notes on keys a valid scenario gives but its run ignores: the
/// `[safety]` keys without a barrier, and the sampled law's variants in a
/// continuous run.
fn ignored_notes(
    raw_safety: Option<&RawSafety>,
    law: &LawVariant,
    sampled: bool,
    sampling: &Sampling,
) -> Vec<String> {
    let mut notes = Vec::new();
    let ignored = safety::ignored_keys(raw_safety);
    if !ignored.is_empty() {
        notes.push(format!(
            "safety.barrier: without a barrier (\"none\") the run ignores safety.{}",
            ignored.join(", safety.")
        ));
    }
    if law.compensate_hold && !sampled {
        notes.push(
            "controller.compensate_hold: the hold compensation applies to the sampled law only; this continuous run ignores it".to_string(),
        );
    }
    if !sampled && !sampling.is_synchronous() {
        notes.push(
            "simulation.delay: delay, phases and jitter apply to the sampled law only; this continuous run ignores them".to_string(),
        );
    }
    notes
}

/// The points the law acts on at the start (for unicycles, their
/// controlled points): none on the target's start, none outside the
/// barrier's arena.
fn check_starts(variants: &Variants, positions: &[Vec2], start: Vec2) -> Result<(), ScenarioError> {
    let points = safety::start_points(&variants.robot, positions, start);
    if let RobotModel::Unicycle { .. } = &variants.robot
        && let Some(k) = points.iter().position(|&p| p == start)
    {
        return Err(ScenarioError::new(
            "robot.projection",
            format!(
                "robot {}'s controlled point, projection ahead of its axle, starts on the target: its local frame is undefined",
                k + 1
            ),
        ));
    }
    match safety::arena_holds_starts(variants.safety.as_ref(), &points) {
        Some(err) => Err(err),
        None => Ok(()),
    }
}

/// The field a library error names, for the errors the scenario checks do
/// not catch first.
fn sim_field(err: &SimError, fallback: &str) -> String {
    match err {
        SimError::InvalidValue { field, .. }
        | SimError::Unsupported { field, .. }
        | SimError::LengthMismatch { field, .. } => field.clone(),
        SimError::NoSpanningTree { .. } => "topology".into(),
        SimError::Inadmissible { .. } | SimError::SpacingEdge { .. } => "formation.spacing".into(),
        SimError::Waypoints { .. } => "target.points".into(),
        _ => fallback.into(),
    }
}
