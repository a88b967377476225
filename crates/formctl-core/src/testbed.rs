//! The Robotarium's robots as its own simulator steps and judges them.
//!
//! The Robotarium (Georgia Tech) accepts an experiment when its Python
//! simulator (`rps`) finds no robot outside the arena and no two robots too
//! close. Each call of its `step()`:
//!
//! 1. counts, on the poses before the move: every robot whose axle is
//!    outside the arena ([`Arena::is_outside`]), every pair whose collision
//!    points are at most the collision distance apart
//!    ([`Testbed::collides`]), and whether any wheel of the commands
//!    `set_velocities` stored exceeds its limit ([`Testbed::over_wheel_limit`]);
//! 2. (version 2) clips each wheel's speed to its limit on its own
//!    ([`Testbed::actuate`]);
//! 3. moves every robot by one Euler step of `time_step` ([`euler`]) and
//!    wraps its heading with `atan2(sin, cos)`.
//!
//! `set_velocities` itself clips `|v|` and `|omega|` to their limits on their
//! own, before anything is counted. Every formula here is written in the
//! simulator's operation order, so that a command far from a threshold gives
//! the simulator's verdict whatever the last bits.
//!
//! Two profiles ([`Profile`]):
//! * `gternal`, the robots of the current simulator (`rps` version 2): axle
//!   0.11 m, each wheel clipped on its own, a collision when the points 0.025
//!   m ahead of two axles are at most 0.135 m apart;
//! * `gritsbot`, the robots of the simulator on PyPI
//!   (`robotarium_python_simulator` 0.0.0): axle 0.105 m, only `|v|` and
//!   `|omega|` clipped, a collision when two axle centres are at most 0.11 m
//!   apart.
//!
//! Both: time step 0.033 s, wheel radius 0.016 m, `|v| <= 0.2` m/s, wheel
//! speeds `<= 0.2 / 0.016 = 12.5` rad/s, `|omega| <= 2 (0.016 / 0.11) (0.2 /
//! 0.016) = 3.636` rad/s (the simulator's formula, with its robot diameter
//! 0.11 m), the arena `[-1.6, 1.6] x [-1, 1]` m, at most 50 robots.

use crate::barrier::Arena;
use crate::real::{self, Float};
use crate::robot::{Pose, Unicycle, Wheels};
use crate::{CoreError, Vec2};

/// A testbed robot profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Profile {
    /// The current Robotarium simulator's robots (`rps` version 2).
    Gternal,
    /// The robots of `robotarium_python_simulator` 0.0.0 on PyPI.
    Gritsbot,
}

impl Profile {
    /// Every profile, in the order of [`Profile::name`]'s documentation.
    pub const ALL: [Profile; 2] = [Profile::Gternal, Profile::Gritsbot];

    /// `"gternal"` or `"gritsbot"`, as scenario files spell it.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Gternal => "gternal",
            Profile::Gritsbot => "gritsbot",
        }
    }

    /// The profile named `name`, if any.
    pub fn from_name(name: &str) -> Option<Profile> {
        Profile::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The profile's testbed.
    pub fn testbed(self) -> Testbed {
        let axle = match self {
            Profile::Gternal => Testbed::GTERNAL_AXLE,
            Profile::Gritsbot => Testbed::GRITSBOT_AXLE,
        };
        let (collision_offset, collision_distance, clip_wheels) = match self {
            Profile::Gternal => (0.025, 0.135, true),
            Profile::Gritsbot => (0.0, Testbed::ROBOT_DIAMETER, false),
        };
        Testbed {
            profile: self,
            time_step: Testbed::TIME_STEP,
            max_linear: Testbed::MAX_LINEAR,
            max_angular: Testbed::MAX_ANGULAR,
            wheel_radius: Testbed::WHEEL_RADIUS,
            axle_length: axle,
            max_wheel_speed: Testbed::MAX_WHEEL_SPEED,
            clip_wheels,
            collision_offset,
            collision_distance,
            arena: Arena::ROBOTARIUM,
        }
    }
}

/// A testbed's robots and its simulator's rules. Built from a [`Profile`];
/// every field may then be overridden (a scenario's robot keys do).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Testbed {
    /// The profile this testbed started from.
    pub profile: Profile,
    /// The simulator's step (s): 0.033.
    pub time_step: Float,
    /// `|v|` limit of `set_velocities` (m/s).
    pub max_linear: Float,
    /// `|omega|` limit of `set_velocities` (rad/s).
    pub max_angular: Float,
    /// Wheel radius `r` (m).
    pub wheel_radius: Float,
    /// Distance between the wheels, the simulator's `base_length` (m).
    pub axle_length: Float,
    /// Wheel speed limit (rad/s).
    pub max_wheel_speed: Float,
    /// Whether `step()` clips each wheel to its limit (version 2).
    pub clip_wheels: bool,
    /// How far ahead of the axle, along the heading, the collision point sits
    /// (m).
    pub collision_offset: Float,
    /// Two collision points at most this far apart count as too close (m).
    pub collision_distance: Float,
    /// The arena.
    pub arena: Arena,
}

impl Testbed {
    /// The simulator's `time_step` (s).
    pub const TIME_STEP: Float = 0.033;
    /// `wheel_radius` (m).
    pub const WHEEL_RADIUS: Float = 0.016;
    /// `robot_diameter` (m).
    pub const ROBOT_DIAMETER: Float = 0.11;
    /// `max_linear_velocity` (m/s).
    pub const MAX_LINEAR: Float = 0.2;
    /// `max_wheel_velocity = max_linear_velocity / wheel_radius` (rad/s).
    pub const MAX_WHEEL_SPEED: Float = Self::MAX_LINEAR / Self::WHEEL_RADIUS;
    /// `max_angular_velocity = 2 (wheel_radius / robot_diameter)
    /// (max_linear_velocity / wheel_radius)` (rad/s), in the simulator's
    /// operation order.
    pub const MAX_ANGULAR: Float =
        2.0 * (Self::WHEEL_RADIUS / Self::ROBOT_DIAMETER) * (Self::MAX_LINEAR / Self::WHEEL_RADIUS);
    /// The GTernal's axle (m).
    pub const GTERNAL_AXLE: Float = 0.11;
    /// The GRITSbot's `base_length` (m).
    pub const GRITSBOT_AXLE: Float = 0.105;
    /// The most robots the testbed runs.
    pub const MAX_ROBOTS: usize = 50;

    /// `set_velocities`' thresholds: `|v|` and `|omega|` clipped on their
    /// own to `max * sign`.
    #[inline]
    pub fn set_velocities(&self, v: Float, omega: Float) -> (Float, Float) {
        let clip = |x: Float, max: Float| if x.abs() > max { max * sign(x) } else { x };
        (clip(v, self.max_linear), clip(omega, self.max_angular))
    }

    /// The wheel speeds `(left, right)` (rad/s) of `(v, omega)` in the
    /// simulator's form, `(1 / (2 r)) (2 v -+ b omega)`.
    #[inline]
    pub fn wheel_speeds(&self, v: Float, omega: Float) -> (Float, Float) {
        let k = 1.0 / (2.0 * self.wheel_radius);
        let b = self.axle_length;
        (k * (2.0 * v - b * omega), k * (2.0 * v + b * omega))
    }

    /// Whether a wheel of the stored command `(v, omega)` exceeds its limit
    /// (the simulator's actuator count).
    #[inline]
    pub fn over_wheel_limit(&self, v: Float, omega: Float) -> bool {
        let (l, r) = self.wheel_speeds(v, omega);
        l.abs() > self.max_wheel_speed || r.abs() > self.max_wheel_speed
    }

    /// What `step()` applies of a stored command, and whether it clipped a
    /// wheel: with `clip_wheels`, the command goes to wheel speeds, each is
    /// clipped to `max * sign` on its own, and it comes back as
    /// `v = (r / 2)(w_l + w_r)`, `omega = (r / b)(w_r - w_l)` (the round trip
    /// moves the last bits even when nothing is clipped, as in the
    /// simulator); without, the command itself.
    #[inline]
    pub fn actuate(&self, v: Float, omega: Float) -> (Float, Float, bool) {
        if !self.clip_wheels {
            return (v, omega, false);
        }
        let max = self.max_wheel_speed;
        let clip = |w: Float| if w.abs() > max { max * sign(w) } else { w };
        let (l, r) = self.wheel_speeds(v, omega);
        let clipped = l.abs() > max || r.abs() > max;
        let (l, r) = (clip(l), clip(r));
        let rad = self.wheel_radius;
        (
            rad / 2.0 * (l + r),
            rad / self.axle_length * (r - l),
            clipped,
        )
    }

    /// The point the collision test measures: `collision_offset` ahead of
    /// the axle along the heading.
    #[inline]
    pub fn collision_point(&self, pose: Pose) -> Vec2 {
        if self.collision_offset == 0.0 {
            return pose.axle();
        }
        let (s, c) = real::sincos(pose.theta);
        Vec2::new(
            pose.x + self.collision_offset * c,
            pose.y + self.collision_offset * s,
        )
    }

    /// Whether two robots' collision points are at most the collision
    /// distance apart.
    #[inline]
    pub fn collides(&self, a: Vec2, b: Vec2) -> bool {
        (a - b).norm() <= self.collision_distance
    }

    /// The robot's own limits for a controller that stays a fraction
    /// `margin` (in `[0, 1)`) below this testbed's: `|v|`, `|omega|` and the
    /// wheel speeds each at `(1 - margin)` of the testbed's, the wheels
    /// scaled together ([`Unicycle::limit`]), for the controlled point
    /// `projection` ahead of the axle. With a margin the testbed's own
    /// clipping never acts: a command the controller put exactly on a limit
    /// would otherwise cross it by rounding in the simulator's formulas.
    pub fn controller(&self, projection: Float, margin: Float) -> Result<Unicycle, CoreError> {
        if !(margin.is_finite() && (0.0..1.0).contains(&margin)) {
            return Err(CoreError::InvalidGain {
                field: "limit_margin",
                value: margin,
                reason: "a margin below the limits must be a fraction in [0, 1)",
            });
        }
        let keep = 1.0 - margin;
        Unicycle::new(projection, keep * self.max_linear, keep * self.max_angular)?.with_wheels(
            Wheels {
                wheel_radius: self.wheel_radius,
                axle_length: self.axle_length,
                max_wheel_speed: Some(keep * self.max_wheel_speed),
            },
        )
    }

    /// The largest steady turning rate of a formation whose outermost robot
    /// runs at radius `r_max` (m): `max_linear / (r_max + axle / 2)`
    /// (rad/s), the outer wheel then at its limit.
    pub fn max_turn_rate(&self, r_max: Float) -> Float {
        let wheel_linear = self.max_wheel_speed * self.wheel_radius;
        self.max_linear.min(wheel_linear) / (r_max + self.axle_length / 2.0)
    }
}

/// numpy's `sign`: -1, 0 or 1 (NaN stays NaN).
#[inline]
fn sign(x: Float) -> Float {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// The simulator's step: `x += dt cos(theta) v`, `y += dt sin(theta) v`,
/// `theta += dt omega`, then `theta = atan2(sin theta, cos theta)` (in
/// `(-pi, pi]`), each in the simulator's operation order.
#[inline]
pub fn euler(pose: Pose, v: Float, omega: Float, dt: Float) -> Pose {
    // `sin` and `cos` apart, as numpy calls them (`sincos` may differ from
    // the pair in the last bit).
    let theta = pose.theta + dt * omega;
    Pose::new(
        pose.x + dt * real::cos(pose.theta) * v,
        pose.y + dt * real::sin(pose.theta) * v,
        real::atan2(real::sin(theta), real::cos(theta)),
    )
}
