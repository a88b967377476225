//! `formctl export robotarium`: a scenario as one Python script the
//! Robotarium accepts as a submission.
//!
//! The script (`export/robotarium.py`, here as a template) holds the law as
//! `formctl-core` evaluates it, the barrier certificate as
//! `formctl-sim::engine::safety` poses it, and the robots' own limits with
//! their margin; this module writes the scenario's numbers into it, every
//! float in Rust's shortest round-trip form (Python reads it back to the
//! same bits). The script then computes, step for step, what `formctl run`
//! computes with `simulation.stepping = "euler"`: only the last bits of
//! numpy's functions differ from `libm`'s.
//!
//! What the testbed cannot run is refused with the reason, and nothing is
//! written ([`Refusal`]).

use std::fmt::Write as _;

use formctl_core::testbed::Testbed;
use formctl_core::{Unicycle, Wheels};
use formctl_scenario::scenario::Scenario;
use formctl_sim::Mode;
use formctl_sim::TargetMotion;
use formctl_sim::variants::{Barrier, Headings, RobotModel, Safety, TestbedRobots};

/// The script's logic; `# @@HEADER@@` and `# @@SCENARIO@@` are replaced.
const TEMPLATE: &str = include_str!("export/robotarium.py");

/// Why a scenario cannot become a Robotarium submission.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct Refusal {
    /// The scenario key to change.
    pub key: String,
    /// Why.
    pub reason: String,
}

fn refuse(key: &str, reason: impl Into<String>) -> Refusal {
    Refusal {
        key: key.into(),
        reason: reason.into(),
    }
}

/// A float as Python reads it back bit for bit (`{:?}` is Rust's shortest
/// round trip; Python's float literals are IEEE doubles).
fn py(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "None".into()
    }
}

fn py_list(v: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = v.into_iter().map(py).collect();
    format!("[{}]", items.join(", "))
}

/// The Robotarium submission of `scenario`, or why there is none.
///
/// Refused: robots other than a testbed profile's unicycles (`robot.profile`
/// is what says which testbed and what its simulator does), continuous or
/// not 0.033 s sampled runs, more than 50 robots, noise, timing stresses or
/// events (the script carries the law, its angle-error modes, the
/// compensated hold, a speed limit and the barrier), waypoint targets, a
/// start outside the arena, and robot limits above the testbed's or wheels
/// other than its own (formctl's prediction would then not be the testbed's
/// run).
pub fn robotarium_script(scenario: &Scenario, source: &str) -> Result<String, Refusal> {
    let v = scenario.variants();
    let (robot, headings, t) = testbed_robots(&v.robot)?;
    let h = testbed_period(scenario)?;
    refuse_what_the_testbed_cannot_run(scenario, &t.testbed)?;
    let target = target_dict(scenario)?;
    let radii_sq = v
        .law
        .radii_squared(scenario.problem(), &scenario.simulation().mode)
        .map_err(|e| refuse("controller.compensate_hold", e.to_string()))?;
    let wheels = robot
        .wheels()
        .ok_or_else(|| refuse("robot", "a profile's robots have wheels"))?;

    let mut d = String::new();
    let _ = writeln!(d, "# ---- the scenario, resolved by formctl ----");
    write_graph(&mut d, scenario);
    write_law(&mut d, scenario, &radii_sq, &target);
    write_robots(&mut d, scenario, robot, wheels, t, h);
    write_initial_poses(&mut d, scenario, headings);
    write_barrier(&mut d, v.safety.as_ref(), robot.projection());
    let header = format!(
        "# formctl export robotarium: scenario `{}` (from {source}), written by formctl {}.",
        scenario.name(),
        env!("CARGO_PKG_VERSION")
    );
    Ok(TEMPLATE
        .replacen("# @@HEADER@@", &header, 1)
        .replacen("# @@SCENARIO@@", d.trim_end(), 1))
}

/// The robot, its initial headings and its testbed, or the refusal of
/// robots that are not a testbed profile's.
fn testbed_robots(model: &RobotModel) -> Result<(&Unicycle, &Headings, &TestbedRobots), Refusal> {
    match model {
        RobotModel::Unicycle {
            robot,
            headings,
            testbed: Some(t),
            ..
        } => Ok((robot, headings, t)),
        _ => Err(refuse(
            "robot.profile",
            "a Robotarium experiment runs the testbed's differential-drive robots: set robot.profile = \"gternal\" (the current simulator) or \"gritsbot\" (the simulator on PyPI)",
        )),
    }
}

/// The sampling period, which must be the testbed's step.
fn testbed_period(scenario: &Scenario) -> Result<f64, Refusal> {
    let h = match scenario.simulation().mode {
        Mode::Sampled { period } => period,
        Mode::Continuous { .. } => {
            return Err(refuse(
                "simulation.mode",
                "the testbed steps its robots every 0.033 s: the experiment is the sampled law",
            ));
        }
    };
    if h != Testbed::TIME_STEP {
        return Err(refuse(
            "simulation.period",
            format!(
                "the testbed steps every {} s and cannot sample at {h} s",
                Testbed::TIME_STEP
            ),
        ));
    }
    Ok(h)
}

/// Refuses, in this order: more robots than the testbed has, stresses the
/// script does not carry, limits above the testbed's (`tb` is the
/// scenario's, compared with its profile's own), other wheels, and starts
/// outside the arena.
fn refuse_what_the_testbed_cannot_run(scenario: &Scenario, tb: &Testbed) -> Result<(), Refusal> {
    let real = tb.profile.testbed();
    if scenario.agents() > Testbed::MAX_ROBOTS {
        return Err(refuse(
            "formation",
            format!(
                "{} robots: the testbed has at most {}",
                scenario.agents(),
                Testbed::MAX_ROBOTS
            ),
        ));
    }
    if !scenario.variants().has_no_stress() {
        return Err(refuse(
            "noise",
            "the script carries exact measurements and synchronous sampling: measurement noise, delay, phases, jitter and [[events]] are not exported",
        ));
    }
    for (key, mine, theirs) in [
        ("robot.max_linear", tb.max_linear, real.max_linear),
        ("robot.max_angular", tb.max_angular, real.max_angular),
        (
            "robot.max_wheel_speed",
            tb.max_wheel_speed,
            real.max_wheel_speed,
        ),
    ] {
        if mine > theirs {
            return Err(refuse(
                key,
                format!(
                    "{mine} exceeds the testbed's {theirs}: its simulator would clip the commands, and formctl's run would not be the testbed's"
                ),
            ));
        }
    }
    for (key, mine, theirs) in [
        ("robot.wheel_radius", tb.wheel_radius, real.wheel_radius),
        ("robot.axle_length", tb.axle_length, real.axle_length),
    ] {
        if mine != theirs {
            return Err(refuse(
                key,
                format!(
                    "{mine} is not the {} robots' {theirs}: the testbed's wheels are what they are",
                    tb.profile.name()
                ),
            ));
        }
    }
    let sim = scenario
        .simulation_spec()
        .map_err(|e| refuse("scenario", e.to_string()))?;
    if let Some(fit) = formctl_sim::testbed::fit(&sim)
        && !fit.starts_outside.is_empty()
    {
        return Err(refuse(
            "initial",
            format!(
                "robot(s) {} start outside the testbed's arena",
                formctl_sim::error::fmt_list(&fit.starts_outside)
            ),
        ));
    }
    Ok(())
}

/// `N`, `EDGES` (`(i, j, a_ij, d_ij)`, by `i`) and `OFFSETS` (where each
/// robot's edges start, then their count).
fn write_graph(d: &mut String, scenario: &Scenario) {
    let topo = scenario.topology();
    let spacing = scenario.formation().spacing();
    let _ = writeln!(d, "N = {}", scenario.agents());
    let _ = writeln!(
        d,
        "# (i, j, a_ij, d_ij): robot i measures robot j (0-based), edges by i."
    );
    let _ = writeln!(d, "EDGES = [");
    for (k, e) in topo.edges().iter().enumerate() {
        let _ = writeln!(
            d,
            "    ({}, {}, {}, {}),",
            e.i,
            e.j,
            py(e.weight),
            py(spacing[k])
        );
    }
    let _ = writeln!(d, "]");
    let offsets: Vec<String> = (0..scenario.agents())
        .map(|i| topo.edge_range(i).start.to_string())
        .chain(std::iter::once(topo.edges().len().to_string()))
        .collect();
    let _ = writeln!(d, "OFFSETS = [{}]", offsets.join(", "));
}

/// The gains, `R_i^2` (compensated for the hold when the law is), the
/// angle-error mode, the speed limit and the target's motion.
fn write_law(d: &mut String, scenario: &Scenario, radii_sq: &[f64], target: &str) {
    let law = scenario.variants().law;
    let g = scenario.gains();
    let _ = writeln!(
        d,
        "LAMBDA, GAMMA, MU, C = {}, {}, {}, {}",
        py(g.lambda()),
        py(g.gamma()),
        py(g.mu()),
        py(g.c())
    );
    let _ = writeln!(
        d,
        "# R_i^2{}",
        if law.compensate_hold {
            ", compensated for the hold (controller.compensate_hold)"
        } else {
            ""
        }
    );
    let _ = writeln!(d, "RADII_SQ = {}", py_list(radii_sq.iter().copied()));
    let _ = writeln!(d, "ANGLE_ERROR = \"{}\"", law.angle_error.name());
    let _ = writeln!(
        d,
        "MAX_SPEED = {}",
        law.max_speed.map_or("None".to_string(), py)
    );
    let _ = writeln!(d, "TARGET = {target}");
}

/// The robots' own limits (`margin` below the testbed's), their wheels,
/// the step `h` and how many whole steps the run lasts.
fn write_robots(
    d: &mut String,
    scenario: &Scenario,
    robot: &Unicycle,
    wheels: &Wheels,
    t: &TestbedRobots,
    h: f64,
) {
    let duration = scenario.simulation().duration;
    let whole = (duration / h + 1e-9).floor() as u64;
    let _ = writeln!(
        d,
        "# The robots ({}), their own limits {} below the testbed's.",
        t.testbed.profile.name(),
        py(t.margin)
    );
    let _ = writeln!(d, "PROJECTION = {}", py(robot.projection()));
    let _ = writeln!(d, "MAX_LINEAR = {}", py(robot.max_linear()));
    let _ = writeln!(d, "MAX_ANGULAR = {}", py(robot.max_angular()));
    let _ = writeln!(d, "WHEEL_RADIUS = {}", py(wheels.wheel_radius));
    let _ = writeln!(d, "AXLE_LENGTH = {}", py(wheels.axle_length));
    let _ = writeln!(
        d,
        "MAX_WHEEL_SPEED = {}",
        py(wheels.max_wheel_speed.unwrap_or(f64::INFINITY))
    );
    let _ = writeln!(d, "DT = {}", py(h));
    let _ = writeln!(
        d,
        "ITERATIONS = {whole}  # whole steps of DT in simulation.duration = {}",
        py(duration)
    );
}

/// `INITIAL_POSES`: the axles' `x`, `y` and the headings, one row each.
fn write_initial_poses(d: &mut String, scenario: &Scenario, headings: &Headings) {
    let axles = scenario.initial_positions();
    let theta =
        formctl_sim::initial::initial_headings(headings, axles, scenario.target().position(0.0));
    let _ = writeln!(d, "# Initial poses: axles and headings.");
    let _ = writeln!(d, "INITIAL_POSES = np.array([");
    let _ = writeln!(d, "    {},", py_list(axles.iter().map(|a| a.x)));
    let _ = writeln!(d, "    {},", py_list(axles.iter().map(|a| a.y)));
    let _ = writeln!(d, "    {},", py_list(theta.iter().copied()));
    let _ = writeln!(d, "])");
}

/// `BARRIER`: `None`, or the certificate's kind, its radius on the points
/// (`D_s` plus the `projection`), gain, magnitude limit, arena, sensing
/// radius and iteration cap.
fn write_barrier(d: &mut String, safety: Option<&Safety>, projection: f64) {
    let Some(s) = safety else {
        let _ = writeln!(d, "BARRIER = None");
        return;
    };
    let arena = s.arena.map_or("None".to_string(), |a| {
        format!(
            "({}, {}, {}, {})",
            py(a.x_min),
            py(a.x_max),
            py(a.y_min),
            py(a.y_max)
        )
    });
    let sensing = match s.barrier {
        Barrier::Local { sensing_radius } => py(sensing_radius),
        Barrier::Centralized => "None".into(),
    };
    let _ = writeln!(
        d,
        "# The barrier certificate: radius on the points = safety_radius + projection."
    );
    let _ = writeln!(
        d,
        "BARRIER = {{\"kind\": \"{}\", \"radius\": {}, \"gain\": {}, \"magnitude_limit\": {}, \"arena\": {arena}, \"sensing_radius\": {sensing}, \"max_iterations\": {}}}",
        s.barrier.name(),
        py(s.point_radius(projection)),
        py(s.gain),
        py(s.magnitude_limit),
        s.max_iterations
    );
}

/// The target's motion as the script's `TARGET` dict.
fn target_dict(scenario: &Scenario) -> Result<String, Refusal> {
    let p = |v: formctl_core::Vec2| format!("({}, {})", py(v.x), py(v.y));
    Ok(match scenario.target().motion() {
        TargetMotion::Static { start } => {
            format!("{{\"motion\": \"static\", \"start\": {}}}", p(*start))
        }
        TargetMotion::Linear { start, velocity } => format!(
            "{{\"motion\": \"linear\", \"start\": {}, \"velocity\": {}}}",
            p(*start),
            p(*velocity)
        ),
        TargetMotion::Sine {
            start,
            speed,
            amplitude,
            omega,
        } => format!(
            "{{\"motion\": \"sine\", \"start\": {}, \"speed\": {}, \"amplitude\": {}, \"omega\": {}}}",
            p(*start),
            py(*speed),
            py(*amplitude),
            py(*omega)
        ),
        TargetMotion::Circle {
            center,
            radius,
            omega,
            phase,
        } => format!(
            "{{\"motion\": \"circle\", \"center\": {}, \"radius\": {}, \"omega\": {}, \"phase\": {}}}",
            p(*center),
            py(*radius),
            py(*omega),
            py(*phase)
        ),
        TargetMotion::Waypoints { .. } => {
            return Err(refuse(
                "target.motion",
                "the script carries the closed-form motions (static, linear, sine, circle); waypoints are not exported",
            ));
        }
    })
}
