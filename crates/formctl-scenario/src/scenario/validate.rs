//! The validation step: a [`RawScenario`] into a [`Scenario`], collecting
//! every error.

use std::collections::HashMap;

use formctl_core::{Gains, Profile, TWO_PI, Testbed, Vec2};
use formctl_sim::config::{
    DEFAULT_ATOL, DEFAULT_CONVERGENCE_TOLERANCE, DEFAULT_MAX_STEPS, DEFAULT_RTOL,
    DEFAULT_RUNAWAY_FACTOR, EngineChoice, Method,
};
use formctl_sim::presets::{SHAPES, big_dipper, polygon};
use formctl_sim::variants::{
    AgentEvent, AngleError, EventKind, LawVariant, Noise, Phases, RobotModel, Sampling, Stepping,
    Variants,
};
use formctl_sim::{
    Edge, Formation, FormationSpec, InitialSpec, Mode, Problem, Region, SimError, SimulationConfig,
    Target, TargetMotion, Topology, TopologyPreset, initial_positions,
};

use super::raw::{
    RawController, RawEvent, RawFormation, RawInitial, RawNoise, RawOutput, RawPhases, RawRandom,
    RawScenario, RawSimulation, RawTarget, RawTopology,
};
use super::testbed;
use super::{MAX_AGENTS, MAX_COMPLETE_AGENTS, RandomSpec, Scenario, ScenarioError, ScenarioErrors};
use crate::output::{FPS_RANGE, OutputSettings, SECONDS_RANGE, SIZE_RANGE};

/// Default `noise.interval` (s): the noise of continuous runs is drawn 100
/// times a second, well above the paper's rates (`lambda mu c = 0.55`).
pub(super) const DEFAULT_NOISE_INTERVAL: f64 = 0.01;

/// Default `simulation.output_interval` (s).
pub(super) const DEFAULT_OUTPUT_INTERVAL: f64 = 0.05;

/// The collected errors.
#[derive(Default)]
pub(super) struct Errs(pub(super) Vec<ScenarioError>);

impl Errs {
    pub(super) fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.0.push(ScenarioError::new(field, message));
    }

    /// `v` if finite.
    pub(super) fn finite(&mut self, field: &str, v: f64) -> Option<f64> {
        if v.is_finite() {
            Some(v)
        } else {
            self.push(field, format!("must be a finite number, got {}", show(v)));
            None
        }
    }

    /// `v` if finite and `> 0`.
    pub(super) fn positive(&mut self, field: &str, v: f64) -> Option<f64> {
        let v = self.finite(field, v)?;
        if v > 0.0 {
            Some(v)
        } else {
            self.push(field, format!("must be > 0, got {}", show(v)));
            None
        }
    }

    /// An optional positive value with a default.
    pub(super) fn positive_or(&mut self, field: &str, v: Option<f64>, default: f64) -> Option<f64> {
        match v {
            None => Some(default),
            Some(v) => self.positive(field, v),
        }
    }

    /// A required value.
    pub(super) fn required<T: Copy>(&mut self, field: &str, v: Option<T>, what: &str) -> Option<T> {
        if v.is_none() {
            self.push(field, format!("missing: {what}"));
        }
        v
    }

    /// A point `[x, y]` of finite numbers.
    pub(super) fn point(&mut self, field: &str, v: &[f64]) -> Option<Vec2> {
        if v.len() != 2 {
            self.push(
                field,
                format!("must be a point [x, y], got {} numbers", v.len()),
            );
            return None;
        }
        for (axis, &c) in ["x", "y"].iter().zip(v) {
            if !c.is_finite() {
                self.push(
                    field,
                    format!("coordinate {axis} must be a finite number, got {}", show(c)),
                );
                return None;
            }
        }
        Some(Vec2::new(v[0], v[1]))
    }

    /// A list of points, every entry checked.
    pub(super) fn points(&mut self, field: &str, list: &[Vec<f64>]) -> Option<Vec<Vec2>> {
        let mut out = Vec::with_capacity(list.len());
        let mut ok = true;
        for (k, p) in list.iter().enumerate() {
            match self.point(&format!("{field}[{k}]"), p) {
                Some(q) => out.push(q),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// A non-negative whole number (seeds, streams).
    pub(super) fn unsigned(&mut self, field: &str, v: i64) -> Option<u64> {
        match u64::try_from(v) {
            Ok(u) => Some(u),
            Err(_) => {
                self.push(field, format!("must be a whole number >= 0, got {v}"));
                None
            }
        }
    }

    /// A key that must not be there.
    pub(super) fn forbid<T>(&mut self, field: &str, v: &Option<T>, why: &str) {
        if v.is_some() {
            self.push(field, why.to_string());
        }
    }
}

/// A number as a message shows it.
pub(super) fn show(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// An agent number `1..=N` from the file, as a 0-based index. With `n`
/// unknown (the formation is broken) only the lower bound is checked.
fn agent_number(x: f64, n: Option<usize>) -> Result<usize, String> {
    if !x.is_finite() || x.fract() != 0.0 {
        return Err(format!(
            "agent numbers are whole numbers 1..=N, got {}",
            show(x)
        ));
    }
    // A whole number, shown without its `.0`.
    let shown = if x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        show(x)
    };
    let range = match n {
        Some(n) => format!("1..={n}"),
        None => "1..=N".into(),
    };
    if x < 1.0 {
        return Err(format!(
            "agent {shown} does not exist: agents are numbered {range} (0 is the target, which is not in the graph)"
        ));
    }
    if let Some(n) = n
        && x > n as f64
    {
        return Err(format!(
            "agent {shown} does not exist: the formation has {n} agents, numbered {range}"
        ));
    }
    Ok(x as usize - 1)
}

const FORMATION_ALTERNATIVES: &str = "preset, points, radii + angles, radii + spacing";

pub(super) fn from_raw(raw: RawScenario) -> Result<Scenario, ScenarioErrors> {
    let mut e = Errs::default();
    let mut notes = Vec::new();

    let name = match raw.name {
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
        // The name is the default output directory `runs/<name>`: it must
        // stay a single plain path component.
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
        Some(s) => Some(s),
    };
    let gains = controller(&mut e, raw.controller.as_ref());
    let law = law_variant(&mut e, raw.controller.as_ref());
    let stress = stresses(
        &mut e,
        raw.noise.as_ref(),
        raw.simulation.as_ref(),
        raw.events.as_deref(),
    );
    let (n, spec) = formation(&mut e, raw.formation.as_ref());
    let topology = topology(&mut e, raw.topology.as_ref(), n);
    let formation = match (&spec, &topology) {
        (Some(spec), Some(t)) => resolve_formation(&mut e, spec, t),
        _ => None,
    };
    let target = target(&mut e, raw.target.as_ref());
    let initial = initial(&mut e, raw.initial.as_ref());
    let positions = match (&initial, n, &target) {
        (Some(init), Some(n), Some(target)) => {
            let start = target.position(0.0);
            let positions = concrete_positions(&mut e, &init.spec, n, start);
            if let (Some(p), Some(g)) = (&positions, &init.generated_from)
                && matches!(init.spec, InitialSpec::Positions(_))
                && initial_positions(&g.to_initial_spec(), n, start)
                    .ok()
                    .as_ref()
                    != Some(p)
            {
                notes.push(
                    "initial.generated_from: the positions are not the ones this random draw generates (edited by hand?); the file's positions are used"
                        .to_string(),
                );
            }
            positions
        }
        _ => None,
    };
    let profile = testbed::profile(&mut e, raw.robot.as_ref());
    let sim = simulation(&mut e, raw.simulation.as_ref(), profile.flatten());
    let output = output(&mut e, raw.output.as_ref());
    let stepping = sim.as_ref().and_then(|s| s.stepping);
    let robot_model = profile.and_then(|profile| {
        super::robot::robot(
            &mut e,
            raw.robot.as_ref(),
            raw.initial.as_ref(),
            profile,
            stepping,
        )
    });
    let safety = robot_model
        .as_ref()
        .and_then(|m| testbed::safety(&mut e, raw.safety.as_ref(), m));
    let ros2 = super::ros2::settings(&mut e, raw.ros2.as_ref(), n);

    if !e.0.is_empty() {
        return Err(ScenarioErrors(e.0));
    }
    let (
        Some(name),
        Some(gains),
        Some(spec),
        Some(topology),
        Some(_formation),
        Some(target),
        Some(init),
        Some(positions),
        Some(sim),
        Some(law),
        Some(output),
        Some((noise, sampling, events)),
        Some(robot_model),
        Some(safety),
    ) = (
        name,
        gains,
        spec,
        topology,
        formation,
        target,
        initial,
        positions,
        sim,
        law,
        output,
        stress,
        robot_model,
        safety,
    )
    else {
        // Every `None` above comes with an error; this is a safety net.
        return Err(ScenarioError::new("document", "invalid scenario").into());
    };
    let problem = match Problem::new(gains, topology, &spec) {
        Ok(p) => p,
        Err(err) => {
            return Err(ScenarioError::new(sim_field(&err, "formation"), err.to_string()).into());
        }
    };
    let ignored = testbed::ignored_keys(raw.safety.as_ref());
    if !ignored.is_empty() {
        notes.push(format!(
            "safety.barrier: without a barrier (\"none\") the run ignores safety.{}",
            ignored.join(", safety.")
        ));
    }
    let sampled = matches!(sim.config.mode, Mode::Sampled { .. });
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
    let variants = Variants {
        law,
        noise,
        sampling: if sampled {
            sampling
        } else {
            Sampling::default()
        },
        events,
        robot: robot_model,
        safety,
    };
    if let Err(err) = variants.validate(&problem, &sim.config.mode, sim.config.duration) {
        return Err(ScenarioError::new(sim_field(&err, "controller"), err.to_string()).into());
    }
    let start = target.position(0.0);
    let points = testbed::start_points(&variants.robot, &positions, start);
    if let RobotModel::Unicycle { .. } = &variants.robot
        && let Some(k) = points.iter().position(|&p| p == start)
    {
        return Err(ScenarioError::new(
            "robot.projection",
            format!(
                "robot {}'s controlled point, projection ahead of its axle, starts on the target: its local frame is undefined",
                k + 1
            ),
        )
        .into());
    }
    if let Some(err) = testbed::arena_holds_starts(variants.safety.as_ref(), &points) {
        return Err(err.into());
    }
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
        ros2: ros2.unwrap_or_else(|| super::Ros2Settings::defaults(0)),
    })
}

/// The field a library error names, for the errors the scenario checks do
/// not catch first.
fn sim_field(err: &SimError, fallback: &str) -> String {
    match err {
        SimError::InvalidValue { field, .. } | SimError::LengthMismatch { field, .. } => {
            field.clone()
        }
        SimError::NoSpanningTree { .. } => "topology".into(),
        SimError::Inadmissible { .. } | SimError::SpacingEdge { .. } => "formation.spacing".into(),
        SimError::Waypoints { .. } => "target.points".into(),
        _ => fallback.into(),
    }
}

/// The stresses of `[noise]`, `[[events]]` and the sampling keys of
/// `[simulation]` (agent numbers checked against `n` later, with the
/// problem).
fn stresses(
    e: &mut Errs,
    raw_noise: Option<&RawNoise>,
    raw_sim: Option<&RawSimulation>,
    raw_events: Option<&[RawEvent]>,
) -> Option<(Option<Noise>, Sampling, Vec<AgentEvent>)> {
    let mut ok = true;
    let noise = match raw_noise {
        None => None,
        Some(nz) => {
            let mut sd = |field: &str, v: Option<f64>| match v {
                None => 0.0,
                Some(v) if v.is_finite() && v >= 0.0 => v,
                Some(v) => {
                    e.push(
                        field,
                        format!(
                            "a standard deviation must be a finite number >= 0, got {}",
                            show(v)
                        ),
                    );
                    ok = false;
                    0.0
                }
            };
            let bearing = sd("noise.bearing", nz.bearing);
            let range = sd("noise.range", nz.range);
            let target_velocity = sd("noise.target_velocity", nz.target_velocity);
            let interval = e.positive_or("noise.interval", nz.interval, DEFAULT_NOISE_INTERVAL);
            let any = bearing > 0.0 || range > 0.0 || target_velocity > 0.0;
            let seed = match nz.seed {
                Some(k) => e.unsigned("noise.seed", k),
                None if any => {
                    e.push("noise.seed", "missing: a seed is required when any noise is non-zero (it is recorded in every output)");
                    None
                }
                None => Some(0),
            };
            match (seed, interval) {
                (Some(seed), Some(interval)) => Some(Noise {
                    bearing,
                    range,
                    target_velocity,
                    seed,
                    interval,
                }),
                _ => {
                    ok = false;
                    None
                }
            }
        }
    };
    let mut sampling = Sampling::default();
    if let Some(sim) = raw_sim {
        if let Some(d) = sim.delay {
            match e.finite("simulation.delay", d) {
                Some(d) if d >= 0.0 => sampling.delay = d,
                Some(d) => {
                    e.push("simulation.delay", format!("must be >= 0, got {}", show(d)));
                    ok = false;
                }
                None => ok = false,
            }
        }
        if let Some(j) = sim.jitter {
            match e.finite("simulation.jitter", j) {
                Some(j) if (0.0..1.0).contains(&j) => sampling.jitter = j,
                Some(j) => {
                    e.push(
                        "simulation.jitter",
                        format!(
                            "must be a fraction of the period in [0, 1), got {}",
                            show(j)
                        ),
                    );
                    ok = false;
                }
                None => ok = false,
            }
        }
        match &sim.phases {
            None => {}
            Some(RawPhases::Name(n)) if n == "aligned" => {}
            Some(RawPhases::Name(n)) if n == "random" => sampling.phases = Phases::Random,
            Some(RawPhases::Name(n)) => {
                e.push(
                    "simulation.phases",
                    format!("unknown phases `{n}`: \"aligned\", \"random\", or one offset in [0, period) per agent"),
                );
                ok = false;
            }
            Some(RawPhases::List(list)) => sampling.phases = Phases::Given(list.clone()),
        }
        let needs_seed = sampling.phases == Phases::Random || sampling.jitter > 0.0;
        match sim.sampling_seed {
            Some(k) => match e.unsigned("simulation.sampling_seed", k) {
                Some(k) => sampling.seed = k,
                None => ok = false,
            },
            None if needs_seed => {
                e.push(
                    "simulation.sampling_seed",
                    "missing: random phases and jitter need a seed (it is recorded in every output)",
                );
                ok = false;
            }
            None => {}
        }
    }
    let mut events = Vec::new();
    for (k, ev) in raw_events.into_iter().flatten().enumerate() {
        let t = e.required(&format!("events[{k}].t"), ev.t, "the time of the event (s)");
        let t = t.and_then(|t| e.finite(&format!("events[{k}].t"), t));
        let agent = e.required(
            &format!("events[{k}].agent"),
            ev.agent,
            "the agent's number (1..N)",
        );
        let agent = agent.and_then(|a| match agent_number(a, None) {
            Ok(a) => Some(a),
            Err(m) => {
                e.push(format!("events[{k}].agent"), m);
                None
            }
        });
        let kind = match ev.kind.as_deref() {
            Some("stop") => Some(EventKind::Stop),
            Some("remove") => Some(EventKind::Remove),
            Some(other) => {
                e.push(
                    format!("events[{k}].kind"),
                    format!("unknown kind `{other}`: \"stop\" (it stops moving and stays measurable) or \"remove\" (it disappears)"),
                );
                None
            }
            None => {
                e.push(
                    format!("events[{k}].kind"),
                    "missing: \"stop\" or \"remove\"",
                );
                None
            }
        };
        match (t, agent, kind) {
            (Some(t), Some(agent), Some(kind)) => events.push(AgentEvent { t, agent, kind }),
            _ => ok = false,
        }
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    ok.then_some((noise, sampling, events))
}

/// The law's variant keys of `[controller]`.
fn law_variant(e: &mut Errs, raw: Option<&RawController>) -> Option<LawVariant> {
    let mut v = LawVariant::default();
    let Some(c) = raw else {
        return Some(v);
    };
    let mut ok = true;
    if let Some(name) = &c.angle_error {
        match AngleError::from_name(name) {
            Some(m) => v.angle_error = m,
            None => {
                let known: Vec<&str> = AngleError::ALL.iter().map(|(_, n)| *n).collect();
                e.push(
                    "controller.angle_error",
                    format!(
                        "unknown angle error `{name}`: known are {}",
                        known.join(", ")
                    ),
                );
                ok = false;
            }
        }
    }
    v.compensate_hold = c.compensate_hold.unwrap_or(false);
    if let Some(m) = c.max_speed {
        match e.positive("controller.max_speed", m) {
            Some(m) => v.max_speed = Some(m),
            None => ok = false,
        }
    }
    ok.then_some(v)
}

fn controller(e: &mut Errs, raw: Option<&RawController>) -> Option<Gains> {
    let Some(c) = raw else {
        e.push(
            "controller",
            "missing table [controller] with lambda, gamma, mu and c",
        );
        return None;
    };
    let lambda = e.required(
        "controller.lambda",
        c.lambda,
        "the overall gain lambda (> 0; the paper uses 0.5)",
    );
    let gamma = e.required(
        "controller.gamma",
        c.gamma,
        "the radial gain gamma (> 0; the paper uses 1)",
    );
    let mu = e.required(
        "controller.mu",
        c.mu,
        "the angular gain mu (non-zero, its sign the direction; the paper uses -1)",
    );
    let cc = e.required(
        "controller.c",
        c.c,
        "the constant c of f_i (Theorem 1 wants c > |mu| max_i sum_j a_ij; the paper uses 1.1)",
    );
    let lambda = lambda.and_then(|v| e.positive("controller.lambda", v));
    let gamma = gamma.and_then(|v| e.positive("controller.gamma", v));
    let mu = mu.and_then(|v| e.finite("controller.mu", v)).and_then(|v| {
        if v == 0.0 {
            e.push("controller.mu", "must be non-zero: mu = 0 switches the angular motion and the spacing consensus off (its sign sets the direction of rotation)");
            None
        } else {
            Some(v)
        }
    });
    let cc = cc.and_then(|v| e.finite("controller.c", v));
    let gains = Gains::new(lambda?, gamma?, mu?, cc?);
    match gains {
        Ok(g) => Some(g),
        Err(err) => {
            e.push("controller", err.to_string());
            None
        }
    }
}

/// `[formation]`: `N` (when it can be told) and the spec (0-based).
fn formation(e: &mut Errs, raw: Option<&RawFormation>) -> (Option<usize>, Option<FormationSpec>) {
    let Some(f) = raw else {
        e.push(
            "formation",
            format!("missing table [formation]: give exactly one of {FORMATION_ALTERNATIVES}"),
        );
        return (None, None);
    };
    let mut given = Vec::new();
    if f.preset.is_some() {
        given.push("preset");
    }
    if f.points.is_some() {
        given.push("points");
    }
    if f.angles.is_some() {
        given.push("radii + angles");
    }
    if f.spacing.is_some() {
        given.push("radii + spacing");
    }
    if given.len() > 1 {
        e.push(
            "formation",
            format!(
                "give exactly one of {FORMATION_ALTERNATIVES}; found {}",
                given.join(" and ")
            ),
        );
        return (None, None);
    }
    if given.is_empty() {
        if f.radii.is_some() {
            e.push(
                "formation.radii",
                "radii need either angles (absolute polar angles d_i) or spacing (explicit d_ij per edge)",
            );
        } else {
            e.push(
                "formation",
                format!("none of {FORMATION_ALTERNATIVES} is given"),
            );
        }
        return (None, None);
    }
    if let Some(alt) = given.first().filter(|a| **a == "preset" || **a == "points") {
        e.forbid(
            "formation.radii",
            &f.radii,
            &format!("not used with {alt}: radii come with angles or spacing"),
        );
    }
    if f.preset.is_none() {
        let why = "applies to presets only";
        e.forbid(
            "formation.count",
            &f.count,
            "applies to preset polygon only",
        );
        e.forbid(
            "formation.radius",
            &f.radius,
            "applies to preset polygon only (give radii instead)",
        );
        e.forbid("formation.scale", &f.scale, why);
        e.forbid("formation.rotation", &f.rotation, why);
        if (f.angles.is_some() || f.spacing.is_some()) && f.radii.is_none() {
            e.push(
                "formation.radii",
                "missing: angles and spacing come with radii, one R_i > 0 per agent",
            );
            return (None, None);
        }
    }
    let (n, spec) = if let Some(preset) = &f.preset {
        formation_preset(e, f, preset)
    } else if let Some(points) = &f.points {
        let n = points.len();
        let spec = e.points("formation.points", points).and_then(|pts| {
            let mut ok = true;
            for (k, p) in pts.iter().enumerate() {
                if p.norm() == 0.0 {
                    e.push(
                        format!("formation.points[{k}]"),
                        format!(
                            "agent {}'s desired position is the target itself (R_{} would be 0)",
                            k + 1,
                            k + 1
                        ),
                    );
                    ok = false;
                }
            }
            ok.then_some(FormationSpec::Points(pts))
        });
        (Some(n), spec)
    } else {
        let radii = f.radii.as_deref().unwrap_or(&[]);
        let n = radii.len();
        let mut ok = true;
        for (k, &r) in radii.iter().enumerate() {
            let field = format!("formation.radii[{k}]");
            if e.finite(&field, r).is_none() {
                ok = false;
            } else if r <= 0.0 {
                e.push(
                    field,
                    format!(
                        "R_{} = {} must be > 0 (the desired distance of agent {} to the target)",
                        k + 1,
                        show(r),
                        k + 1
                    ),
                );
                ok = false;
            }
        }
        if let Some(angles) = &f.angles {
            if angles.len() != n {
                e.push(
                    "formation.angles",
                    format!(
                        "has {} entries but formation.radii has {n}: one angle per agent",
                        angles.len()
                    ),
                );
                ok = false;
            }
            for (k, &a) in angles.iter().enumerate() {
                ok &= e.finite(&format!("formation.angles[{k}]"), a).is_some();
            }
            let spec = ok.then(|| FormationSpec::Polar {
                radii: radii.to_vec(),
                angles: angles.clone(),
            });
            (Some(n), spec)
        } else {
            let spacing = f.spacing.as_deref().unwrap_or(&[]);
            let mut list = Vec::with_capacity(spacing.len());
            for (k, s) in spacing.iter().enumerate() {
                let field = format!("formation.spacing[{k}]");
                if s.len() != 3 {
                    e.push(
                        field,
                        format!("must be [i, j, d_ij], got {} numbers", s.len()),
                    );
                    ok = false;
                    continue;
                }
                let i = agent_number(s[0], Some(n));
                let j = agent_number(s[1], Some(n));
                let (i, j) = match (i, j) {
                    (Ok(i), Ok(j)) => (i, j),
                    (Err(m), _) | (_, Err(m)) => {
                        e.push(field, m);
                        ok = false;
                        continue;
                    }
                };
                if i == j {
                    e.push(
                        field,
                        format!(
                            "agent {} to itself: a spacing needs two different agents",
                            i + 1
                        ),
                    );
                    ok = false;
                    continue;
                }
                let d = s[2];
                if !(d.is_finite() && (0.0..TWO_PI).contains(&d)) {
                    e.push(
                        field,
                        format!(
                            "d_{}{} = {} must lie in [0, 2pi) (radians)",
                            i + 1,
                            j + 1,
                            show(d)
                        ),
                    );
                    ok = false;
                    continue;
                }
                list.push((i, j, d));
            }
            let spec = ok.then(|| FormationSpec::Spacings {
                radii: radii.to_vec(),
                spacing: list,
            });
            (Some(n), spec)
        }
    };
    match n {
        Some(n) if n < 2 => {
            e.push(
                "formation",
                format!("a formation needs at least 2 agents, got {n}"),
            );
            (None, None)
        }
        Some(n) if n > MAX_AGENTS => {
            e.push(
                "formation",
                format!("{n} agents is more than the {MAX_AGENTS} a scenario may have"),
            );
            (None, None)
        }
        _ => (n, spec),
    }
}

fn formation_preset(
    e: &mut Errs,
    f: &RawFormation,
    preset: &str,
) -> (Option<usize>, Option<FormationSpec>) {
    let scale = e.positive_or("formation.scale", f.scale, 1.0);
    let rotation = match f.rotation {
        None => Some(0.0),
        Some(r) => e.finite("formation.rotation", r),
    };
    let (n, points) = match preset {
        "big-dipper" => {
            e.forbid(
                "formation.count",
                &f.count,
                "not used by preset big-dipper (it has 7 agents)",
            );
            e.forbid(
                "formation.radius",
                &f.radius,
                "not used by preset big-dipper (use scale)",
            );
            (Some(7), Some(big_dipper()))
        }
        "polygon" => {
            let count = e.required(
                "formation.count",
                f.count,
                "preset polygon needs count, the number of agents (>= 2)",
            );
            let radius = e.required(
                "formation.radius",
                f.radius,
                "preset polygon needs radius, the distance of every agent to the target (> 0)",
            );
            let radius = radius.and_then(|r| e.positive("formation.radius", r));
            let count = count.and_then(|c| {
                if c < 2 {
                    e.push(
                        "formation.count",
                        format!("a polygon needs at least 2 agents, got {c}"),
                    );
                    None
                } else if c as u64 > MAX_AGENTS as u64 {
                    e.push(
                        "formation.count",
                        format!("{c} agents is more than the {MAX_AGENTS} a scenario may have"),
                    );
                    None
                } else {
                    Some(c as usize)
                }
            });
            let points = match (count, radius) {
                (Some(c), Some(r)) => match polygon(c, r) {
                    Ok(p) => Some(p),
                    Err(err) => {
                        e.push("formation", err.to_string());
                        None
                    }
                },
                _ => None,
            };
            (count, points)
        }
        other => {
            let known: Vec<&str> = SHAPES.iter().map(|(n, _)| *n).collect();
            e.push(
                "formation.preset",
                format!(
                    "unknown preset `{other}`: known presets are {}",
                    known.join(", ")
                ),
            );
            return (None, None);
        }
    };
    let spec = match (points, scale, rotation) {
        (Some(points), Some(scale), Some(rotation)) => {
            let (s, c) = libm::sincos(rotation);
            let points = points
                .into_iter()
                .map(|q| {
                    let q = if rotation == 0.0 {
                        q
                    } else {
                        Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y)
                    };
                    scale * q
                })
                .collect();
            Some(FormationSpec::Points(points))
        }
        _ => None,
    };
    (n, spec)
}

fn topology(e: &mut Errs, raw: Option<&RawTopology>, n: Option<usize>) -> Option<Topology> {
    let topology = graph(e, raw, n)?;
    if let Err(err) = topology.require_spanning_tree() {
        e.push("topology", err.to_string());
        return None;
    }
    Some(topology)
}

/// What `formctl check` reports even of a scenario that fails validation:
/// the spanning-tree check of the graph and the admissibility of the
/// formation on it, when the `[formation]` and `[topology]` tables can be
/// read at all.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// The spanning-tree check, when the graph could be built.
    pub spanning_tree: Option<formctl_sim::SpanningTree>,
    /// Whether Definition 1 holds, when formation and graph could be built
    /// (`None` otherwise, or when the spacings fail for another reason).
    pub admissible: Option<bool>,
}

/// The graph and formation facts of a raw document, errors ignored.
pub(super) fn inspect(raw: &RawScenario) -> Inspection {
    let mut e = Errs::default();
    let (n, spec) = formation(&mut e, raw.formation.as_ref());
    let graph = graph(&mut e, raw.topology.as_ref(), n);
    let admissible = match (&spec, &graph) {
        (Some(spec), Some(t)) => match Formation::resolve(spec, t) {
            Ok(_) => Some(true),
            Err(SimError::Inadmissible { .. }) => Some(false),
            Err(_) => None,
        },
        _ => None,
    };
    Inspection {
        spanning_tree: graph.as_ref().map(Topology::spanning_tree),
        admissible,
    }
}

/// The `[topology]` table as a graph, without the spanning-tree requirement.
fn graph(e: &mut Errs, raw: Option<&RawTopology>, n: Option<usize>) -> Option<Topology> {
    let Some(t) = raw else {
        e.push(
            "topology",
            "missing table [topology]: give exactly one of preset, measures",
        );
        return None;
    };
    let topology = match (&t.preset, &t.measures) {
        (Some(_), Some(_)) => {
            e.push(
                "topology",
                "give exactly one of preset, measures; found both",
            );
            return None;
        }
        (None, None) => {
            e.push("topology", "none of preset, measures is given");
            return None;
        }
        (Some(name), None) => {
            let Some(preset) = TopologyPreset::from_name(name) else {
                let known: Vec<&str> = TopologyPreset::ALL.iter().map(|(_, n, _)| *n).collect();
                e.push(
                    "topology.preset",
                    format!(
                        "unknown preset `{name}`: known presets are {}",
                        known.join(", ")
                    ),
                );
                return None;
            };
            let n = n?;
            if preset == TopologyPreset::Complete && n > MAX_COMPLETE_AGENTS {
                e.push(
                    "topology.preset",
                    format!("a complete graph on {n} agents has {} edges: at most {MAX_COMPLETE_AGENTS} agents", n * (n - 1)),
                );
                return None;
            }
            match Topology::preset(preset, n) {
                Ok(t) => t,
                Err(err) => {
                    e.push("topology.preset", err.to_string());
                    return None;
                }
            }
        }
        (None, Some(measures)) => {
            let mut edges = Vec::with_capacity(measures.len());
            let mut seen: HashMap<(usize, usize), usize> = HashMap::new();
            let mut ok = true;
            for (k, m) in measures.iter().enumerate() {
                let field = format!("topology.measures[{k}]");
                if !(m.len() == 2 || m.len() == 3) {
                    e.push(
                        field,
                        format!("must be [i, j] or [i, j, a_ij], got {} numbers", m.len()),
                    );
                    ok = false;
                    continue;
                }
                let (i, j) = match (agent_number(m[0], n), agent_number(m[1], n)) {
                    (Ok(i), Ok(j)) => (i, j),
                    (Err(msg), _) | (_, Err(msg)) => {
                        e.push(field, msg);
                        ok = false;
                        continue;
                    }
                };
                if i == j {
                    e.push(
                        field,
                        format!(
                            "agent {} measures itself: self-loops are not allowed",
                            i + 1
                        ),
                    );
                    ok = false;
                    continue;
                }
                let weight = m.get(2).copied().unwrap_or(1.0);
                if !(weight.is_finite() && weight > 0.0) {
                    e.push(
                        field,
                        format!(
                            "weight a_{}{} = {} must be a finite number > 0",
                            i + 1,
                            j + 1,
                            show(weight)
                        ),
                    );
                    ok = false;
                    continue;
                }
                if let Some(first) = seen.insert((i, j), k) {
                    e.push(
                        field,
                        format!("agent {} measures agent {} twice (also topology.measures[{first}]): duplicate edge", i + 1, j + 1),
                    );
                    ok = false;
                    continue;
                }
                edges.push(Edge { i, j, weight });
            }
            let n = n?;
            if !ok {
                return None;
            }
            match Topology::new(n, edges) {
                Ok(t) => t,
                Err(err) => {
                    e.push("topology.measures", err.to_string());
                    return None;
                }
            }
        }
    };
    Some(topology)
}

/// The formation on the graph: explicit spacings must cover exactly the
/// graph's edges and be admissible.
fn resolve_formation(e: &mut Errs, spec: &FormationSpec, topology: &Topology) -> Option<Formation> {
    if let FormationSpec::Spacings { spacing, .. } = spec {
        let mut ok = true;
        let mut covered: HashMap<usize, usize> = HashMap::new();
        for (k, &(i, j, _)) in spacing.iter().enumerate() {
            let field = format!("formation.spacing[{k}]");
            match topology.edge_index(i, j) {
                None => {
                    e.push(
                        field,
                        format!("agent {} does not measure agent {} in [topology]: spacings are given on edges of the graph", i + 1, j + 1),
                    );
                    ok = false;
                }
                Some(edge) => {
                    if let Some(first) = covered.insert(edge, k) {
                        e.push(
                            field,
                            format!("the spacing of agent {} to agent {} is given twice (also formation.spacing[{first}])", i + 1, j + 1),
                        );
                        ok = false;
                    }
                }
            }
        }
        for (k, edge) in topology.edges().iter().enumerate() {
            if !covered.contains_key(&k) {
                e.push(
                    "formation.spacing",
                    format!(
                        "agent {} measures agent {} but no spacing d_{}{} is given for that edge",
                        edge.i + 1,
                        edge.j + 1,
                        edge.i + 1,
                        edge.j + 1
                    ),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
    }
    match Formation::resolve(spec, topology) {
        Ok(f) => Some(f),
        Err(err) => {
            e.push(sim_field(&err, "formation"), err.to_string());
            None
        }
    }
}

/// The target motions of `target.motion`: `(name, required keys, optional
/// keys)`.
pub const MOTIONS: [(&str, &[&str], &[&str]); 5] = [
    ("static", &[], &["start"]),
    ("linear", &["velocity"], &["start"]),
    ("sine", &["speed", "amplitude", "omega"], &["start"]),
    ("circle", &["center", "radius", "omega"], &["phase"]),
    ("waypoints", &["points", "speed"], &[]),
];

/// The keys a motion uses: every motion's required and optional keys, and
/// `motion` itself.
pub(super) fn motion_keys(motion: &str) -> Option<Vec<&'static str>> {
    MOTIONS
        .iter()
        .find(|(n, _, _)| *n == motion)
        .map(|(_, r, o)| {
            let mut keys = vec!["motion"];
            keys.extend_from_slice(r);
            keys.extend_from_slice(o);
            keys
        })
}

fn target(e: &mut Errs, raw: Option<&RawTarget>) -> Option<Target> {
    let Some(t) = raw else {
        e.push(
            "target",
            "missing table [target] with motion and its parameters",
        );
        return None;
    };
    let known: Vec<&str> = MOTIONS.iter().map(|(n, _, _)| *n).collect();
    let Some(motion) = &t.motion else {
        e.push(
            "target.motion",
            format!("missing: one of {}", known.join(", ")),
        );
        return None;
    };
    let Some((_, required, optional)) = MOTIONS.iter().find(|(n, _, _)| n == motion) else {
        e.push(
            "target.motion",
            format!(
                "unknown motion `{motion}`: known motions are {}",
                known.join(", ")
            ),
        );
        return None;
    };
    let present: [(&str, bool); 9] = [
        ("start", t.start.is_some()),
        ("velocity", t.velocity.is_some()),
        ("speed", t.speed.is_some()),
        ("amplitude", t.amplitude.is_some()),
        ("omega", t.omega.is_some()),
        ("center", t.center.is_some()),
        ("radius", t.radius.is_some()),
        ("phase", t.phase.is_some()),
        ("points", t.points.is_some()),
    ];
    let mut ok = true;
    for (key, is) in present {
        if is && !required.contains(&key) && !optional.contains(&key) {
            let hint = match (motion.as_str(), key) {
                ("circle", "start") => {
                    " (a circling target starts at center + radius (cos phase, sin phase))"
                }
                ("waypoints", "start") => " (the first waypoint is the start)",
                _ => "",
            };
            e.push(
                format!("target.{key}"),
                format!("not used by motion `{motion}`{hint}"),
            );
            ok = false;
        }
        if !is && required.contains(&key) {
            e.push(
                format!("target.{key}"),
                format!("missing: motion `{motion}` needs {key}"),
            );
            ok = false;
        }
    }
    let start = match &t.start {
        None => Some(Vec2::ZERO),
        Some(s) => e.point("target.start", s),
    };
    let motion = match motion.as_str() {
        "static" => Some(TargetMotion::Static { start: start? }),
        "linear" => {
            let velocity = t
                .velocity
                .as_ref()
                .and_then(|v| e.point("target.velocity", v));
            Some(TargetMotion::Linear {
                start: start?,
                velocity: velocity?,
            })
        }
        "sine" => {
            let speed = t.speed.and_then(|v| e.finite("target.speed", v));
            let amplitude = t.amplitude.and_then(|v| e.finite("target.amplitude", v));
            let omega = t.omega.and_then(|v| e.finite("target.omega", v));
            Some(TargetMotion::Sine {
                start: start?,
                speed: speed?,
                amplitude: amplitude?,
                omega: omega?,
            })
        }
        "circle" => {
            let center = t.center.as_ref().and_then(|v| e.point("target.center", v));
            let radius = t.radius.and_then(|v| e.positive("target.radius", v));
            let omega = t.omega.and_then(|v| e.finite("target.omega", v));
            let phase = match t.phase {
                None => Some(0.0),
                Some(p) => e.finite("target.phase", p),
            };
            Some(TargetMotion::Circle {
                center: center?,
                radius: radius?,
                omega: omega?,
                phase: phase?,
            })
        }
        _ => {
            // waypoints
            let speed = t.speed.and_then(|v| e.positive("target.speed", v));
            let points = t.points.as_ref().and_then(|p| {
                if p.len() < 2 {
                    e.push("target.points", format!("a path needs at least 2 waypoints, got {}", p.len()));
                    return None;
                }
                let pts = e.points("target.points", p)?;
                let mut good = true;
                for k in 1..pts.len() {
                    if pts[k] == pts[k - 1] {
                        e.push(
                            format!("target.points[{k}]"),
                            format!("coincides with target.points[{}]: consecutive waypoints must differ", k - 1),
                        );
                        good = false;
                    }
                }
                good.then_some(pts)
            });
            Some(TargetMotion::Waypoints {
                points: points?,
                speed: speed?,
            })
        }
    }?;
    if !ok {
        return None;
    }
    match Target::new(motion) {
        Ok(t) => Some(t),
        Err(err) => {
            e.push(sim_field(&err, "target"), err.to_string());
            None
        }
    }
}

struct InitialOut {
    spec: InitialSpec,
    seed: Option<u64>,
    generated_from: Option<RandomSpec>,
}

fn random(e: &mut Errs, field: &str, r: &RawRandom) -> Option<RandomSpec> {
    let region = match r.region.as_deref() {
        None => {
            e.push(
                format!("{field}.region"),
                "missing: \"square\" (with half_width) or \"disk\" (with radius)",
            );
            None
        }
        Some("square") => {
            e.forbid(
                &format!("{field}.radius"),
                &r.radius,
                "not used by region square (give half_width)",
            );
            let w = e.required(
                &format!("{field}.half_width"),
                r.half_width,
                "region square needs half_width (> 0)",
            );
            w.and_then(|w| e.positive(&format!("{field}.half_width"), w))
                .map(|half_width| Region::Square { half_width })
        }
        Some("disk") => {
            e.forbid(
                &format!("{field}.half_width"),
                &r.half_width,
                "not used by region disk (give radius)",
            );
            let rr = e.required(
                &format!("{field}.radius"),
                r.radius,
                "region disk needs radius (> 0)",
            );
            rr.and_then(|rr| e.positive(&format!("{field}.radius"), rr))
                .map(|radius| Region::Disk { radius })
        }
        Some(other) => {
            e.push(
                format!("{field}.region"),
                format!("unknown region `{other}`: known regions are square, disk"),
            );
            None
        }
    };
    let seed = e
        .required(
            &format!("{field}.seed"),
            r.seed,
            "random positions need a seed (a whole number >= 0) so that runs are reproducible",
        )
        .and_then(|s| e.unsigned(&format!("{field}.seed"), s));
    let stream = match r.stream {
        None => Some(0),
        Some(s) => e.unsigned(&format!("{field}.stream"), s),
    };
    Some(RandomSpec {
        region: region?,
        seed: seed?,
        stream: stream?,
    })
}

fn initial(e: &mut Errs, raw: Option<&RawInitial>) -> Option<InitialOut> {
    let Some(i) = raw else {
        e.push(
            "initial",
            "missing table [initial]: give exactly one of random, positions",
        );
        return None;
    };
    match (&i.random, &i.positions) {
        (Some(_), Some(_)) => {
            e.push(
                "initial",
                "give exactly one of random, positions; found both",
            );
            None
        }
        (None, None) => {
            e.push("initial", "none of random, positions is given");
            None
        }
        (Some(r), None) => {
            let why = "only allowed next to positions (it records where they came from); random positions take their seed from initial.random";
            e.forbid("initial.seed", &i.seed, why);
            e.forbid("initial.generated_from", &i.generated_from, why);
            let spec = random(e, "initial.random", r)?;
            if i.seed.is_some() || i.generated_from.is_some() {
                return None;
            }
            Some(InitialOut {
                spec: spec.to_initial_spec(),
                seed: Some(spec.seed),
                generated_from: Some(spec),
            })
        }
        (None, Some(p)) => {
            let positions = e.points("initial.positions", p);
            let seed = i.seed.and_then(|s| e.unsigned("initial.seed", s));
            let generated_from = i
                .generated_from
                .as_ref()
                .and_then(|g| random(e, "initial.generated_from", g));
            if i.seed.is_some() && seed.is_none()
                || i.generated_from.is_some() && generated_from.is_none()
            {
                return None;
            }
            if let (Some(s), Some(g)) = (seed, generated_from)
                && s != g.seed
            {
                e.push(
                    "initial.seed",
                    format!(
                        "= {s} but initial.generated_from.seed = {}: the two must agree",
                        g.seed
                    ),
                );
                return None;
            }
            Some(InitialOut {
                spec: InitialSpec::Positions(positions?),
                seed: seed.or(generated_from.map(|g| g.seed)),
                generated_from,
            })
        }
    }
}

fn concrete_positions(
    e: &mut Errs,
    spec: &InitialSpec,
    n: usize,
    start: Vec2,
) -> Option<Vec<Vec2>> {
    match initial_positions(spec, n, start) {
        Ok(p) => Some(p),
        Err(SimError::LengthMismatch {
            expected, found, ..
        }) => {
            e.push(
                "initial.positions",
                format!(
                    "has {found} entries but there are {expected} agents (N is set by [formation])"
                ),
            );
            None
        }
        Err(SimError::AgentOnTarget { agent, .. }) => match spec {
            InitialSpec::Positions(_) => {
                e.push(
                    format!("initial.positions[{}]", agent - 1),
                    format!(
                        "agent {agent} starts on the target, at ({:?}, {:?}): its local frame is undefined",
                        start.x, start.y
                    ),
                );
                None
            }
            InitialSpec::Random { .. } => {
                e.push(
                    "initial.random",
                    format!("agent {agent}'s random position falls exactly on the target's start, where its local frame is undefined: choose another seed"),
                );
                None
            }
        },
        Err(err) => {
            e.push(sim_field(&err, "initial"), err.to_string());
            None
        }
    }
}

struct SimOut {
    config: SimulationConfig,
    rtol: f64,
    atol: f64,
    period: Option<f64>,
    /// `simulation.stepping` when given.
    stepping: Option<Stepping>,
}

/// `[simulation]`; a testbed's `profile` makes the mode sampled at its
/// time step and the stepping Euler unless given.
fn simulation(
    e: &mut Errs,
    raw: Option<&RawSimulation>,
    profile: Option<Profile>,
) -> Option<SimOut> {
    let Some(s) = raw else {
        e.push(
            "simulation",
            "missing table [simulation] (at least duration)",
        );
        return None;
    };
    let sampled = match s.mode.as_deref() {
        None if profile.is_some() => Some(true),
        Some("continuous") if profile.is_some() => {
            e.push(
                "simulation.mode",
                "robot.profile models the testbed's simulator, which steps the robots every 0.033 s: a profile runs sampled (leave simulation.mode out, or set the robot's keys without a profile to run it continuously)",
            );
            None
        }
        None | Some("continuous") => Some(false),
        Some("sampled") => Some(true),
        Some(other) => {
            e.push(
                "simulation.mode",
                format!("unknown mode `{other}`: known modes are continuous, sampled"),
            );
            None
        }
    };
    let duration = e
        .required(
            "simulation.duration",
            s.duration,
            "the simulated time in seconds (> 0)",
        )
        .and_then(|d| e.positive("simulation.duration", d));
    let period = match s.period {
        None if profile.is_some() => Some(Some(Testbed::TIME_STEP)),
        None => {
            if sampled == Some(true) {
                e.push(
                    "simulation.period",
                    "missing: mode sampled needs the sampling period h (s, > 0)",
                );
                None
            } else {
                Some(None)
            }
        }
        Some(p) => e.positive("simulation.period", p).map(Some),
    };
    let output_interval = e.positive_or(
        "simulation.output_interval",
        s.output_interval,
        DEFAULT_OUTPUT_INTERVAL,
    );
    let rtol = e.positive_or("simulation.rtol", s.rtol, DEFAULT_RTOL);
    let atol = e.positive_or("simulation.atol", s.atol, DEFAULT_ATOL);
    let tolerance = e.positive_or(
        "simulation.tolerance",
        s.tolerance,
        DEFAULT_CONVERGENCE_TOLERANCE,
    );
    let runaway_factor = e.positive_or(
        "simulation.runaway_factor",
        s.runaway_factor,
        DEFAULT_RUNAWAY_FACTOR,
    );
    let (rtol, atol, period) = (rtol?, atol?, period?);
    let mode = match (sampled?, period) {
        (true, Some(period)) => Mode::Sampled { period },
        (true, None) => return None,
        (false, _) => Mode::Continuous { rtol, atol },
    };
    let method = match s.method.as_deref() {
        None => Some(Method::default()),
        Some(name) => Method::from_name(name).or_else(|| {
            let known: Vec<&str> = Method::ALL.iter().map(|(_, n)| *n).collect();
            e.push(
                "simulation.method",
                format!("unknown method `{name}`: known are {}", known.join(", ")),
            );
            None
        }),
    };
    let engine = match s.engine.as_deref() {
        None => Some(EngineChoice::default()),
        Some(name) => EngineChoice::from_name(name).or_else(|| {
            let known: Vec<&str> = EngineChoice::ALL.iter().map(|(_, n)| *n).collect();
            e.push(
                "simulation.engine",
                format!("unknown engine `{name}`: known are {}", known.join(", ")),
            );
            None
        }),
    };
    let max_steps = match s.max_steps {
        None => Some(DEFAULT_MAX_STEPS),
        Some(k) if k >= 1 => Some(k as u64),
        Some(k) => {
            e.push(
                "simulation.max_steps",
                format!("must be a whole number >= 1, got {k}"),
            );
            None
        }
    };
    let stepping = match s.stepping.as_deref() {
        None => Some(None),
        Some("exact") => Some(Some(Stepping::Exact)),
        Some("euler") => Some(Some(Stepping::Euler)),
        Some(other) => {
            e.push(
                "simulation.stepping",
                format!("unknown stepping `{other}`: \"exact\" (the exact arc of each held command, the default) or \"euler\" (the Robotarium simulator's step)"),
            );
            None
        }
    };
    if stepping.flatten().is_some() && !matches!(mode, Mode::Sampled { .. }) {
        e.push(
            "simulation.stepping",
            "applies to sampled runs: a continuous run integrates the unicycles exactly",
        );
    }
    let config = SimulationConfig {
        mode,
        duration: duration?,
        output_interval: output_interval?,
        tolerance: tolerance?,
        runaway_factor: runaway_factor?,
        method: method?,
        max_steps: max_steps?,
        engine: engine?,
    };
    if let Err(err) = config.validate() {
        e.push(sim_field(&err, "simulation"), err.to_string());
        return None;
    }
    Some(SimOut {
        config,
        rtol,
        atol,
        period,
        stepping: stepping?,
    })
}

/// `[output]`: every key optional, each checked against its range.
fn output(e: &mut Errs, raw: Option<&RawOutput>) -> Option<OutputSettings> {
    let d = OutputSettings::default();
    let Some(o) = raw else { return Some(d) };
    let whole = |e: &mut Errs,
                 field: &str,
                 v: Option<i64>,
                 range: std::ops::RangeInclusive<u32>,
                 unit: &str,
                 default: u32| match v {
        None => Some(default),
        Some(v) => match u32::try_from(v) {
            Ok(u) if range.contains(&u) => Some(u),
            _ => {
                e.push(
                    field,
                    format!(
                        "must be a whole number in {}..={}{unit}, got {v}",
                        range.start(),
                        range.end()
                    ),
                );
                None
            }
        },
    };
    let fps = whole(e, "output.fps", o.fps, FPS_RANGE, "", d.fps);
    let size = whole(
        e,
        "output.animation_size",
        o.animation_size,
        SIZE_RANGE,
        " px",
        d.size,
    );
    let seconds = match o.animation_seconds {
        None => Some(d.seconds),
        Some(v) => {
            let range = SECONDS_RANGE;
            if v.is_finite() && range.contains(&v) {
                Some(v)
            } else {
                e.push(
                    "output.animation_seconds",
                    format!(
                        "must be a number of seconds in {:?}..={:?}, got {}",
                        range.start(),
                        range.end(),
                        show(v)
                    ),
                );
                None
            }
        }
    };
    Some(OutputSettings {
        fps: fps?,
        seconds: seconds?,
        size: size?,
    })
}
