//! `[robot]`: what the agents are, and the one validator of the robot's
//! own keys (projection, limits, wheels), shared by the robots a profile
//! sets and the robots given key by key.
//!
//! A profile (`robot.profile`) names a testbed's robots and sets every
//! robot key to the testbed's value (projection 0.05 m, the limits and
//! wheels of [`formctl_core::testbed`]); a key given beside it overrides
//! that value, in the robot the run models and in the testbed's rules
//! alike. The robot's own controller then enforces each limit
//! `limit_margin` below it.

use formctl_core::testbed::{Profile, Testbed};
use formctl_core::{Unicycle, Wheels};
use formctl_sim::variants::{Headings, RobotModel, Stepping, TestbedRobots};

use super::{Errs, show};
use crate::scenario::raw::{RawInitial, RawRobot};

/// The robot's own keys, resolved. One rule for every key, with or
/// without a profile: a given key must be a finite number > 0; a missing
/// one takes the profile's value, or without a profile means "no limit"
/// (`max_linear`, `max_angular`), "no wheels" (`wheel_radius`,
/// `axle_length`, `max_wheel_speed`) or is required (`projection`).
/// Wheels need both `wheel_radius` and `axle_length`, and
/// `max_wheel_speed` needs wheels.
#[derive(Debug, Clone, Copy)]
pub(super) struct RobotKeys {
    /// `robot.projection` (length).
    pub projection: f64,
    /// `robot.max_linear` (length/s; infinite for none).
    pub max_linear: f64,
    /// `robot.max_angular` (rad/s; infinite for none).
    pub max_angular: f64,
    /// The wheels, if any.
    pub wheels: Option<Wheels>,
}

/// Reads the robot's own keys of `r` over `base`, a profile's testbed.
pub(super) fn robot_keys(e: &mut Errs, r: &RawRobot, base: Option<&Testbed>) -> Option<RobotKeys> {
    let key = |e: &mut Errs, name: &str, v: Option<f64>, default: Option<f64>| match v {
        Some(v) => e.positive(name, v).map(Some),
        None => Some(default),
    };
    let projection = match (r.projection, base) {
        (Some(l), _) => e.positive("robot.projection", l),
        (None, Some(_)) => Some(PROFILE_PROJECTION),
        (None, None) => e.required(
            "robot.projection",
            None,
            "a unicycle needs projection (> 0, length units): the distance of the controlled point ahead of the axle (the Robotarium uses 0.05 m)",
        ),
    };
    let max_linear = key(
        e,
        "robot.max_linear",
        r.max_linear,
        base.map(|t| t.max_linear),
    );
    let max_angular = key(
        e,
        "robot.max_angular",
        r.max_angular,
        base.map(|t| t.max_angular),
    );
    let radius = key(
        e,
        "robot.wheel_radius",
        r.wheel_radius,
        base.map(|t| t.wheel_radius),
    );
    let axle = key(
        e,
        "robot.axle_length",
        r.axle_length,
        base.map(|t| t.axle_length),
    );
    let speed = key(
        e,
        "robot.max_wheel_speed",
        r.max_wheel_speed,
        base.map(|t| t.max_wheel_speed),
    );
    let wheels = match (radius?, axle?) {
        (None, None) => {
            e.forbid(
                "robot.max_wheel_speed",
                &r.max_wheel_speed,
                "a wheel speed limit needs the wheels: give wheel_radius and axle_length",
            );
            Some(None)
        }
        (Some(_), None) => {
            e.push(
                "robot.axle_length",
                "missing: wheel_radius is given, and wheel speeds need both wheel_radius and axle_length",
            );
            None
        }
        (None, Some(_)) => {
            e.push(
                "robot.wheel_radius",
                "missing: axle_length is given, and wheel speeds need both wheel_radius and axle_length",
            );
            None
        }
        (Some(wheel_radius), Some(axle_length)) => Some(Some(Wheels {
            wheel_radius,
            axle_length,
            max_wheel_speed: speed?,
        })),
    };
    Some(RobotKeys {
        projection: projection?,
        max_linear: max_linear?.unwrap_or(f64::INFINITY),
        max_angular: max_angular?.unwrap_or(f64::INFINITY),
        wheels: wheels?,
    })
}

impl RobotKeys {
    /// The unicycle of these keys (its own checks' errors named `robot`).
    pub(super) fn unicycle(&self, e: &mut Errs) -> Option<Unicycle> {
        let built =
            Unicycle::new(self.projection, self.max_linear, self.max_angular).and_then(|u| {
                match self.wheels {
                    Some(w) => u.with_wheels(w),
                    None => Ok(u),
                }
            });
        match built {
            Ok(u) => Some(u),
            Err(err) => {
                e.push("robot", err.to_string());
                None
            }
        }
    }

    /// `base` with these keys' limits and wheels (a profile's testbed, with
    /// the keys given beside the profile).
    pub(super) fn over(&self, mut base: Testbed) -> Testbed {
        base.max_linear = self.max_linear;
        base.max_angular = self.max_angular;
        if let Some(w) = self.wheels {
            base.wheel_radius = w.wheel_radius;
            base.axle_length = w.axle_length;
            if let Some(m) = w.max_wheel_speed {
                base.max_wheel_speed = m;
            }
        }
        base
    }
}

/// `[robot]` with the unicycles' initial headings (`initial.headings`,
/// `initial.random.headings`). Every key that does not belong to the model
/// is refused, naming it.
pub(super) fn robot(
    e: &mut Errs,
    raw: Option<&RawRobot>,
    init: Option<&RawInitial>,
    profile: Option<Profile>,
    stepping: Option<Stepping>,
) -> Option<RobotModel> {
    let empty = RawRobot::default();
    let r = raw.unwrap_or(&empty);
    if profile.is_none() {
        e.forbid(
            "robot.limit_margin",
            &r.limit_margin,
            "only with robot.profile: it keeps the commands below a testbed's limits (without a profile, give the limits themselves)",
        );
    }
    let given = init.and_then(|i| i.headings.as_ref());
    let drawn = init
        .and_then(|i| i.random.as_ref())
        .and_then(|r| r.headings.as_deref());
    if init
        .and_then(|i| i.generated_from.as_ref())
        .is_some_and(|g| g.headings.is_some())
    {
        e.push(
            "initial.generated_from.headings",
            "not used: generated_from records where the positions came from; give the headings as initial.headings",
        );
    }
    match r.model.as_deref() {
        Some("single-integrator") if profile.is_some() => {
            e.push(
                "robot.model",
                "robot.profile names a testbed's differential-drive robots: leave robot.model out or set it to \"unicycle\"",
            );
            None
        }
        None | Some("unicycle") if profile.is_some() => {
            let headings = headings_of(e, given, drawn, init)?;
            profile_robots(e, r, profile?, headings, stepping)
        }
        None | Some("single-integrator") => single_integrator(e, r, stepping, given, drawn),
        Some("unicycle") => {
            let keys = robot_keys(e, r, None);
            let headings = headings_of(e, given, drawn, init);
            let robot = keys?.unicycle(e);
            Some(RobotModel::Unicycle {
                robot: robot?,
                headings: headings?,
                stepping: stepping.unwrap_or_default(),
                testbed: None,
            })
        }
        Some(other) => {
            e.push(
                "robot.model",
                format!("unknown model `{other}`: \"single-integrator\" (the default, the paper's) or \"unicycle\""),
            );
            None
        }
    }
}

/// The paper's agents, single integrators: every unicycle key refused.
fn single_integrator(
    e: &mut Errs,
    r: &RawRobot,
    stepping: Option<Stepping>,
    given: Option<&Vec<f64>>,
    drawn: Option<&str>,
) -> Option<RobotModel> {
    let why = "only for robot.model = \"unicycle\" (a single integrator has no heading, projection or wheels)";
    e.forbid(
        "simulation.stepping",
        &stepping,
        "applies to unicycles: a single integrator's hold is exact",
    );
    for (key, v) in [
        ("robot.projection", r.projection),
        ("robot.max_linear", r.max_linear),
        ("robot.max_angular", r.max_angular),
        ("robot.wheel_radius", r.wheel_radius),
        ("robot.axle_length", r.axle_length),
        ("robot.max_wheel_speed", r.max_wheel_speed),
    ] {
        e.forbid(key, &v, why);
    }
    e.forbid("initial.headings", &given, why);
    e.forbid("initial.random.headings", &drawn, why);
    Some(RobotModel::SingleIntegrator)
}

/// Unicycles' initial headings: `initial.headings`, or
/// `initial.random.headings` (`"facing-target"`, the default, or
/// `"random"`, drawn from the positions' seed).
fn headings_of(
    e: &mut Errs,
    given: Option<&Vec<f64>>,
    drawn: Option<&str>,
    init: Option<&RawInitial>,
) -> Option<Headings> {
    match (given, drawn) {
        (Some(_), Some(_)) => {
            e.push(
                "initial.headings",
                "give either initial.headings or initial.random.headings, not both",
            );
            None
        }
        (Some(list), None) => {
            let mut ok = true;
            for (k, &h) in list.iter().enumerate() {
                ok &= e.finite(&format!("initial.headings[{k}]"), h).is_some();
            }
            ok.then(|| Headings::Given(list.clone()))
        }
        (None, None) | (None, Some("facing-target")) => Some(Headings::FacingTarget),
        (None, Some("random")) => {
            let rr = init.and_then(|i| i.random.as_ref());
            let seed = rr.and_then(|r| r.seed).and_then(|s| u64::try_from(s).ok());
            let stream = rr
                .map(|r| r.stream.unwrap_or(0))
                .and_then(|s| u64::try_from(s).ok());
            // A bad seed or stream is reported by initial.random.
            match (seed, stream) {
                (Some(seed), Some(stream)) => Some(Headings::Random { seed, stream }),
                _ => None,
            }
        }
        (None, Some(other)) => {
            e.push(
                "initial.random.headings",
                format!(
                    "unknown headings `{other}`: \"facing-target\" (the default) or \"random\""
                ),
            );
            None
        }
    }
}

/// `robot.profile`: `Some(None)` without one, `None` on an error.
pub(super) fn profile(e: &mut Errs, raw: Option<&RawRobot>) -> Option<Option<Profile>> {
    let Some(name) = raw.and_then(|r| r.profile.as_deref()) else {
        return Some(None);
    };
    match Profile::from_name(name) {
        Some(p) => Some(Some(p)),
        None => {
            let known: Vec<&str> = Profile::ALL.iter().map(|p| p.name()).collect();
            e.push(
                "robot.profile",
                format!(
                    "unknown profile `{name}`: known are {} (the current Robotarium simulator's robots, and those of the simulator on PyPI)",
                    known.join(", ")
                ),
            );
            None
        }
    }
}

/// The Robotarium's projection distance (`create_si_to_uni_mapping`), a
/// profile's default `robot.projection` (m).
pub const PROFILE_PROJECTION: f64 = 0.05;

/// A profile's unicycles: the testbed with the keys given beside it, the
/// robot's controller `limit_margin` below its limits, Euler stepping
/// unless `simulation.stepping` says otherwise.
fn profile_robots(
    e: &mut Errs,
    r: &RawRobot,
    profile: Profile,
    headings: Headings,
    stepping: Option<Stepping>,
) -> Option<RobotModel> {
    let base = profile.testbed();
    let keys = robot_keys(e, r, Some(&base));
    let margin = match r.limit_margin {
        None => Some(TestbedRobots::DEFAULT_MARGIN),
        Some(m) if m.is_finite() && (0.0..0.5).contains(&m) => Some(m),
        Some(m) => {
            e.push(
                "robot.limit_margin",
                format!(
                    "must be a fraction in [0, 0.5) (the share each limit is kept below the testbed's), got {}",
                    show(m)
                ),
            );
            None
        }
    };
    let (keys, margin) = (keys?, margin?);
    let tb = keys.over(base);
    let robot = match tb.controller(keys.projection, margin) {
        Ok(robot) => robot,
        Err(err) => {
            e.push("robot", err.to_string());
            return None;
        }
    };
    Some(RobotModel::Unicycle {
        robot,
        headings,
        stepping: stepping.unwrap_or(Stepping::Euler),
        testbed: Some(TestbedRobots {
            testbed: tb,
            margin,
        }),
    })
}
