//! # formctl-core
//!
//! The distributed formation-control law of Wang, Li, Xia, Sun and Xie,
//! *Formation control for multiple agents with local measurements:
//! continuous-time and sampled-data-based cases*, written for the agent that
//! runs it: `#![no_std]`, no allocation, nothing but what the agent measures
//! in its own local frame.
//!
//! The pieces, in the order an agent uses them:
//!
//! * [`Vec2`] and [`LocalFrame`]: the agent's local frame (origin at the
//!   agent, x-axis along the ray from the target through the agent, y-axis
//!   90 degrees counter-clockwise) and the rotation `Phi(alpha_i)` \[def:rotateM\].
//! * [`alphahat`]: the counter-clockwise angle from the ray target->i to the
//!   ray target->j, computed from local measurements only (Sec. II-A).
//! * [`ContinuousAngle`]: keeps `alphahat_ij(t)` continuous in time, as the
//!   paper requires: it starts in `[0, 2pi)` and is unwrapped afterwards.
//! * [`Gains`] and [`law`]: the spacing factor `f_i` \[eq:u_f\] and the command
//!   `u_i^i` \[control:local\]; the sampled law \[control:local_sd\] is the same
//!   evaluation taken at the sampling instants and held ([`law::HeldCommand`]).
//! * [`AgentController`]: all of the above for one agent, borrowing its
//!   configuration and tracker storage from the caller.
//! * [`robot`]: differential-drive robots: the single-integrator command of
//!   the point `l` ahead of the axle mapped to `(v, omega)` and wheel
//!   speeds with actuator limits ([`Unicycle`], [`UnicycleController`]).
//! * [`barrier`]: the rows of the safety barrier certificates that keep
//!   agents apart (pairs, one agent's half of a pair, the arena's walls).
//! * [`testbed`]: the Robotarium's robots as its simulator steps and judges
//!   them (profiles, actuator clipping, the Euler step, collisions).
//!
//! Every transcendental function comes from `libm`, so the law gives the same
//! bits on every platform.
#![no_std]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod angle;
pub mod barrier;
pub mod controller;
pub mod error;
pub mod frame;
pub mod gains;
pub mod law;
pub mod real;
pub mod robot;
pub mod testbed;
pub mod vec2;

pub use angle::{AngleError, ContinuousAngle, alphahat, wrap_shortest, wrap_to_pi, wrap_to_two_pi};
pub use controller::{AgentController, NeighbourSpec};
pub use error::CoreError;
pub use frame::LocalFrame;
pub use gains::{Direction, Gains};
pub use law::{HeldCommand, LocalCommand, LocalMeasurement};
pub use real::{FLOAT_BITS, Float};
pub use robot::{
    LimitFlags, Pose, Unicycle, UnicycleCommand, UnicycleController, UnicycleOutput, Wheels,
    controlled_point, si_to_uni, wheel_speeds,
};
pub use testbed::{Profile, Testbed};
pub use vec2::Vec2;

/// `2 pi`, the period of every angle here.
pub const TWO_PI: Float = real::TAU;
