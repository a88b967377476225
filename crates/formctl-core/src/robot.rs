//! Differential-drive robots: the law's single-integrator command turned
//! into a unicycle's `(v, omega)` and wheel speeds, with actuator limits.
//!
//! A unicycle has pose `(x, y, theta)` (the middle of its wheel axle and its
//! heading, radians counter-clockwise from the global x-axis) and moves by
//!
//! ```text
//! x' = v cos(theta),   y' = v sin(theta),   theta' = omega.
//! ```
//!
//! The law is evaluated for the **controlled point**
//! `p = (x, y) + l (cos theta, sin theta)`, a distance `l > 0` (the
//! *projection*) ahead of the axle. Its velocity is
//! `p' = R(theta) [v, l omega]^T`, `R(theta)` the rotation by `theta`, an
//! invertible map for `l > 0` (the near-identity diffeomorphism), so any
//! single-integrator velocity `u` of the point is produced exactly by
//!
//! ```text
//! v     =  cos(theta) u_x + sin(theta) u_y
//! omega = (-sin(theta) u_x + cos(theta) u_y) / l
//! ```
//!
//! ([`si_to_uni`]). This is the Robotarium's convention, formula for
//! formula and sign for sign: `create_si_to_uni_mapping(projection_distance
//! = 0.05, ...)` in `rps/utilities/transformations.py` of
//! `robotarium/robotarium_python_simulator` (`si_to_uni_dyn`:
//! `dxu[0] = cs*dxi[0] + ss*dxi[1]`, `dxu[1] = (1/projection_distance) *
//! (-ss*dxi[0] + cs*dxi[1])`; `uni_to_si_states`: the point
//! `projection_distance` ahead of the pose).
//!
//! Limits ([`Unicycle::limit`]) are applied in this order:
//!
//! 1. `|v|` is clipped to `max_linear` and `|omega|` to `max_angular`, each
//!    on its own (as the Robotarium's `set_velocities` thresholds them);
//! 2. with [`Wheels`], the wheel speeds
//!    `omega_{r,l} = (v +- omega b / 2) / r` (rad/s; `r` the wheel radius,
//!    `b` the axle length) are scaled *together* by one factor so that the
//!    faster wheel is at `max_wheel_speed`. Scaling both keeps the ratio
//!    `v / omega`, the turning radius, so the robot still drives the arc the
//!    law asked for, only slower. (The Robotarium clips each wheel on its
//!    own, which changes the arc; formctl does not.)
//!
//! The GRITSbot's constants ([`Unicycle::gritsbot`]) are those of the
//! Robotarium simulator's `rps/robotarium_abc.py`.

use crate::real::{self, Float};
use crate::{CoreError, Vec2};

/// A unicycle's pose: axle position (length) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Axle x (length).
    pub x: Float,
    /// Axle y (length).
    pub y: Float,
    /// Heading (rad, counter-clockwise from the global x-axis).
    pub theta: Float,
}

impl Pose {
    /// The pose `(x, y, theta)`.
    pub const fn new(x: Float, y: Float, theta: Float) -> Self {
        Pose { x, y, theta }
    }

    /// The axle position.
    pub fn axle(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// The controlled point `(x, y) + l (cos theta, sin theta)`, `l` ahead of
/// the axle along the heading (the Robotarium's `uni_to_si_states`).
#[inline]
pub fn controlled_point(pose: Pose, projection: Float) -> Vec2 {
    let (s, c) = real::sincos(pose.theta);
    Vec2::new(pose.x + projection * c, pose.y + projection * s)
}

/// The axle position of a unicycle whose controlled point is `point` at
/// heading `theta` (the inverse of [`controlled_point`]).
#[inline]
pub fn axle_of(point: Vec2, theta: Float, projection: Float) -> Vec2 {
    let (s, c) = real::sincos(theta);
    Vec2::new(point.x - projection * c, point.y - projection * s)
}

/// The single-integrator-to-unicycle map: the `(v, omega)` (m/s, rad/s)
/// that moves the point `l` ahead of a unicycle at heading `theta` with
/// velocity `u` (global frame):
/// `v = cos(theta) u_x + sin(theta) u_y`,
/// `omega = (-sin(theta) u_x + cos(theta) u_y) / l`. `l > 0`.
#[inline]
pub fn si_to_uni(theta: Float, u: Vec2, projection: Float) -> (Float, Float) {
    let (s, c) = real::sincos(theta);
    (c * u.x + s * u.y, (-s * u.x + c * u.y) / projection)
}

/// The same map for a velocity already in the robot's body frame (x ahead,
/// y to the left): `v = u_x`, `omega = u_y / l`. What firmware uses when
/// its sensors report in the body frame.
#[inline]
pub fn body_si_to_uni(u_body: Vec2, projection: Float) -> (Float, Float) {
    (u_body.x, u_body.y / projection)
}

/// The controlled point's velocity produced by `(v, omega)` at heading
/// `theta`: `R(theta) [v, l omega]^T` (the Robotarium's `uni_to_si_dyn`).
#[inline]
pub fn uni_to_si(theta: Float, v: Float, omega: Float, projection: Float) -> Vec2 {
    let (s, c) = real::sincos(theta);
    let w = projection * omega;
    Vec2::new(c * v - s * w, s * v + c * w)
}

/// A differential drive's wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    /// Wheel radius `r` (length, `> 0`).
    pub wheel_radius: Float,
    /// Distance `b` between the wheels (length, `> 0`).
    pub axle_length: Float,
    /// The largest wheel speed (rad/s, `> 0`); `None`: no wheel limit, the
    /// wheel speeds are only reported.
    pub max_wheel_speed: Option<Float>,
}

/// The wheel speeds `(right, left)` (rad/s) of `(v, omega)`:
/// `omega_r = (v + omega b / 2) / r`, `omega_l = (v - omega b / 2) / r`
/// (the Robotarium's `_uni_to_diff`, which lists the left wheel first).
#[inline]
pub fn wheel_speeds(v: Float, omega: Float, wheels: &Wheels) -> (Float, Float) {
    let half = 0.5 * omega * wheels.axle_length;
    (
        (v + half) / wheels.wheel_radius,
        (v - half) / wheels.wheel_radius,
    )
}

/// Which limits changed a command (bit set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct LimitFlags(pub u8);

impl LimitFlags {
    /// `|v|` was clipped to `max_linear`.
    pub const LINEAR: u8 = 1;
    /// `|omega|` was clipped to `max_angular`.
    pub const ANGULAR: u8 = 2;
    /// The wheel speeds were scaled to `max_wheel_speed`.
    pub const WHEEL: u8 = 4;
    /// A testbed's simulator changed the command the robot's own limits
    /// gave (`formctl_core::testbed::Testbed`'s clipping).
    pub const TESTBED: u8 = 8;

    /// Whether the limit `bit` was active.
    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }

    /// Whether any limit was active.
    pub fn any(self) -> bool {
        self.0 != 0
    }
}

/// What a unicycle is told to do after its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleCommand {
    /// Linear speed `v` (length/s).
    pub v: Float,
    /// Angular speed `omega` (rad/s, counter-clockwise positive).
    pub omega: Float,
    /// Which limits were active.
    pub limits: LimitFlags,
}

/// A differential-drive robot model: projection and actuator limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    projection: Float,
    max_linear: Float,
    max_angular: Float,
    wheels: Option<Wheels>,
}

fn positive(field: &'static str, value: Float, reason: &'static str) -> Result<(), CoreError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CoreError::InvalidGain {
            field,
            value,
            reason,
        })
    }
}

impl Unicycle {
    /// The GRITSbot wheel radius, `wheel_radius = 0.016` m.
    pub const GRITSBOT_WHEEL_RADIUS: Float = 0.016;
    /// The GRITSbot axle length, `base_length = 0.105` m.
    pub const GRITSBOT_AXLE_LENGTH: Float = 0.105;
    /// The GRITSbot body diameter, `robot_diameter = 0.11` m.
    pub const GRITSBOT_DIAMETER: Float = 0.11;
    /// `max_linear_velocity = 0.2` m/s.
    pub const GRITSBOT_MAX_LINEAR: Float = 0.2;
    /// `max_angular_velocity = 2 (r / diameter) (max_linear / r)
    /// = 2 * 0.2 / 0.11 = 3.636...` rad/s.
    pub const GRITSBOT_MAX_ANGULAR: Float =
        2.0 * Self::GRITSBOT_MAX_LINEAR / Self::GRITSBOT_DIAMETER;
    /// `max_wheel_velocity = max_linear / r = 12.5` rad/s.
    pub const GRITSBOT_MAX_WHEEL_SPEED: Float =
        Self::GRITSBOT_MAX_LINEAR / Self::GRITSBOT_WHEEL_RADIUS;
    /// `projection_distance = 0.05` m, the default of
    /// `create_si_to_uni_mapping`.
    pub const GRITSBOT_PROJECTION: Float = 0.05;

    /// A robot with projection `l` (length, `> 0`), `|v| <= max_linear`
    /// (length/s) and `|omega| <= max_angular` (rad/s), each `> 0`, finite or
    /// `f64::INFINITY` for no limit. Errors name the field.
    pub fn new(
        projection: Float,
        max_linear: Float,
        max_angular: Float,
    ) -> Result<Self, CoreError> {
        positive(
            "projection",
            projection,
            "the controlled point's distance ahead of the axle must be a finite number > 0",
        )?;
        for (field, value) in [("max_linear", max_linear), ("max_angular", max_angular)] {
            if value.is_nan() || value <= 0.0 {
                return Err(CoreError::InvalidGain {
                    field,
                    value,
                    reason: "a speed limit must be > 0 (infinite for none)",
                });
            }
        }
        Ok(Unicycle {
            projection,
            max_linear,
            max_angular,
            wheels: None,
        })
    }

    /// The same robot with wheels (radius and axle `> 0`, finite; the wheel
    /// limit, when given, `> 0`). Errors name the field.
    pub fn with_wheels(mut self, wheels: Wheels) -> Result<Self, CoreError> {
        positive(
            "wheel_radius",
            wheels.wheel_radius,
            "the wheel radius must be a finite number > 0",
        )?;
        positive(
            "axle_length",
            wheels.axle_length,
            "the axle length must be a finite number > 0",
        )?;
        if let Some(w) = wheels.max_wheel_speed {
            positive(
                "max_wheel_speed",
                w,
                "the wheel speed limit must be a finite number > 0",
            )?;
        }
        self.wheels = Some(wheels);
        Ok(self)
    }

    /// The Robotarium's GRITSbot: projection 0.05 m, `max_linear` 0.2 m/s,
    /// `max_angular` 3.636 rad/s, wheels of radius 0.016 m on a 0.105 m
    /// axle limited to 12.5 rad/s (`rps/robotarium_abc.py`).
    pub fn gritsbot() -> Self {
        Unicycle {
            projection: Self::GRITSBOT_PROJECTION,
            max_linear: Self::GRITSBOT_MAX_LINEAR,
            max_angular: Self::GRITSBOT_MAX_ANGULAR,
            wheels: Some(Wheels {
                wheel_radius: Self::GRITSBOT_WHEEL_RADIUS,
                axle_length: Self::GRITSBOT_AXLE_LENGTH,
                max_wheel_speed: Some(Self::GRITSBOT_MAX_WHEEL_SPEED),
            }),
        }
    }

    /// The projection `l` (length).
    pub fn projection(&self) -> Float {
        self.projection
    }

    /// The linear speed limit (length/s; infinite for none).
    pub fn max_linear(&self) -> Float {
        self.max_linear
    }

    /// The angular speed limit (rad/s; infinite for none).
    pub fn max_angular(&self) -> Float {
        self.max_angular
    }

    /// The wheels, when modelled.
    pub fn wheels(&self) -> Option<&Wheels> {
        self.wheels.as_ref()
    }

    /// Applies the limits, in the module's documented order, to a raw
    /// `(v, omega)`: clip `|v|`, clip `|omega|`, then scale both wheels by
    /// one factor so the faster is at its limit (turning radius kept).
    pub fn limit(&self, v: Float, omega: Float) -> UnicycleCommand {
        let mut flags = 0;
        let mut v = v;
        let mut omega = omega;
        if v.abs() > self.max_linear {
            v = real::copysign(self.max_linear, v);
            flags |= LimitFlags::LINEAR;
        }
        if omega.abs() > self.max_angular {
            omega = real::copysign(self.max_angular, omega);
            flags |= LimitFlags::ANGULAR;
        }
        if let Some(w) = &self.wheels
            && let Some(max) = w.max_wheel_speed
        {
            let (r, l) = wheel_speeds(v, omega, w);
            let fastest = r.abs().max(l.abs());
            if fastest > max {
                let k = max / fastest;
                v *= k;
                omega *= k;
                flags |= LimitFlags::WHEEL;
            }
        }
        UnicycleCommand {
            v,
            omega,
            limits: LimitFlags(flags),
        }
    }

    /// The limited command that moves the controlled point of a robot at
    /// heading `theta` with (global) velocity `u`: [`si_to_uni`], then
    /// [`Unicycle::limit`].
    pub fn command(&self, theta: Float, u: Vec2) -> UnicycleCommand {
        let (v, omega) = si_to_uni(theta, u, self.projection);
        self.limit(v, omega)
    }

    /// The wheel speeds `(right, left)` of a command (rad/s), when wheels
    /// are modelled.
    pub fn wheel_speeds(&self, command: &UnicycleCommand) -> Option<(Float, Float)> {
        self.wheels
            .as_ref()
            .map(|w| wheel_speeds(command.v, command.omega, w))
    }
}

/// One robot's controller on the robot: the law's [`crate::AgentController`]
/// evaluated for the controlled point, then mapped to `(v, omega)` and
/// limited. Nothing is allocated.
///
/// The robot measures in its **body frame** (origin at the controlled
/// point, x-axis along its heading). The law wants its measurements in the
/// *law's* local frame (x-axis along the ray from the target through the
/// point); the two differ by the rotation by `beta`, the angle from the body
/// x-axis to that ray, which the robot knows from its own measurement of
/// the target: `beta = atan2(-t_y, -t_x)` for the target at `t` in the body
/// frame. [`UnicycleController::command`] rotates the body measurements
/// into the law's frame, calls the law, and rotates `u` back into the body
/// frame, where `v = u_x`, `omega = u_y / l`.
#[derive(Debug)]
pub struct UnicycleController<'a> {
    law: crate::AgentController<'a>,
    robot: Unicycle,
}

/// What one control cycle produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleOutput {
    /// The limited `(v, omega)` and the active limits.
    pub command: UnicycleCommand,
    /// The wheel speeds `(right, left)` (rad/s), when wheels are modelled.
    pub wheels: Option<(Float, Float)>,
    /// The law's single-integrator command for the point, body frame.
    pub point_velocity: Vec2,
}

impl<'a> UnicycleController<'a> {
    /// Wraps the law's controller for a robot.
    pub fn new(law: crate::AgentController<'a>, robot: Unicycle) -> Self {
        UnicycleController { law, robot }
    }

    /// The robot model.
    pub fn robot(&self) -> &Unicycle {
        &self.robot
    }

    /// One control cycle: `target` (`p_0`), `target_velocity` (`v_0`) and
    /// `neighbours` (`p_j`, the neighbours' controlled points, in the specs'
    /// order), all in the body frame of this robot's controlled point; the
    /// neighbours are rotated into the law's frame in `scratch` (one slot
    /// per neighbour).
    pub fn command(
        &mut self,
        target: Vec2,
        target_velocity: Vec2,
        neighbours: &[Vec2],
        scratch: &mut [Vec2],
    ) -> Result<UnicycleOutput, CoreError> {
        if scratch.len() != neighbours.len() {
            return Err(CoreError::LengthMismatch {
                field: "scratch",
                expected: neighbours.len(),
                found: scratch.len(),
            });
        }
        if !target.is_finite() {
            return Err(CoreError::NonFinite { field: "target" });
        }
        // The law's frame has its x-axis along -target (body components).
        let frame = crate::LocalFrame::of_agent(Vec2::ZERO, target)?;
        for (s, p) in scratch.iter_mut().zip(neighbours) {
            *s = frame.to_local(*p);
        }
        let measurement = crate::LocalMeasurement {
            target: frame.to_local(target),
            target_velocity: frame.to_local(target_velocity),
        };
        let u_law = self.law.command(&measurement, scratch)?;
        let u_body = frame.to_global(u_law.velocity);
        let (v, omega) = body_si_to_uni(u_body, self.robot.projection);
        let command = self.robot.limit(v, omega);
        Ok(UnicycleOutput {
            command,
            wheels: self.robot.wheel_speeds(&command),
            point_velocity: u_body,
        })
    }
}
