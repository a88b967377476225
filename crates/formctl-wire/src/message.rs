//! The messages. Vectors are `[x, y]` pairs of `f64` (postcard writes each
//! `f64` as its 8 IEEE bytes, little-endian, so values cross bit for bit).

use crate::{Bounded, MAX_NEIGHBOURS};
use serde::{Deserialize, Serialize};

/// A vector `[x, y]`.
pub type Pair = [f64; 2];

/// How the law forms its spacing error (`controller.angle_error`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngleErrorMode {
    /// The paper's: `alphahat` continuous in time.
    #[default]
    Continuous,
    /// The reading in `[0, 2pi)`.
    Wrapped,
    /// The shortest signed angle.
    Shortest,
}

/// A differential drive's wheels (`robot.wheel_radius`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct WheelsConfig {
    /// Wheel radius `r` (length).
    pub wheel_radius: f64,
    /// Axle length `b` (length).
    pub axle_length: f64,
    /// Wheel speed limit (rad/s), if any.
    pub max_wheel_speed: Option<f64>,
}

/// A unicycle robot: projection and limits (`[robot]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct RobotConfig {
    /// Projection `l` (length, `> 0`).
    pub projection: f64,
    /// `|v|` limit (length/s; infinite for none).
    pub max_linear: f64,
    /// `|omega|` limit (rad/s; infinite for none).
    pub max_angular: f64,
    /// The wheels, when modelled.
    pub wheels: Option<WheelsConfig>,
}

/// One neighbour's entry of the formation: `(a_ij, d_ij)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Edge {
    /// `a_ij > 0`.
    pub weight: f64,
    /// `d_ij` in `[0, 2pi)` (rad).
    pub spacing: f64,
}

/// Sent once at the start: everything robot i's controller needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Config {
    /// The agent (1-based, as in files).
    pub agent: u16,
    /// `[lambda, gamma, mu, c]`.
    pub gains: [f64; 4],
    /// `R_i > 0`.
    pub radius: f64,
    /// `(a_ij, d_ij)` of each neighbour, in the order of the measurements.
    pub edges: Bounded<Edge, MAX_NEIGHBOURS>,
    /// `controller.angle_error`.
    pub angle_error: AngleErrorMode,
    /// `Some(h)`: the compensated hold for period `h` (s)
    /// (`controller.compensate_hold`).
    pub compensate_hold: Option<f64>,
    /// `controller.max_speed` (length/s).
    pub max_speed: Option<f64>,
    /// A unicycle's profile and limits (`None`: a single integrator).
    pub robot: Option<RobotConfig>,
}

/// A unicycle's heading and its law frame's direction, in one common
/// frame (what its odometry gives).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Heading {
    /// `theta_i` (rad).
    pub theta: f64,
    /// `(cos alpha_i, sin alpha_i)`: the direction of the ray from the
    /// target through the controlled point.
    pub frame: Pair,
}

/// One control step's local measurements of robot i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Measurement {
    /// The step index `k` (`t = k h`).
    pub step: u32,
    /// The time `t` (s).
    pub t: f64,
    /// `p_0^i`: the target, in the local frame.
    pub target: Pair,
    /// `v_0^i`: the target's velocity, in the local frame.
    pub target_velocity: Pair,
    /// `p_j^i` of each neighbour, in the order of the configuration.
    pub neighbours: Bounded<Pair, MAX_NEIGHBOURS>,
    /// Unicycles: the heading the mapping to `(v, omega)` needs.
    pub heading: Option<Heading>,
}

/// What the host sends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum HostMessage {
    /// Configure (or reconfigure) the controller; its trackers restart.
    Configure(Config),
    /// One control step.
    Measure(Measurement),
    /// Ask for the firmware's counters.
    Stats,
}

/// A unicycle's limited command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct UnicycleReply {
    /// `v` (length/s).
    pub v: f64,
    /// `omega` (rad/s).
    pub omega: f64,
    /// `formctl_core::LimitFlags` bits.
    pub limits: u8,
}

/// The command of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Command {
    /// The step it answers.
    pub step: u32,
    /// `u_i^i` in the local frame (saturated when configured).
    pub velocity: Pair,
    /// `f_i`.
    pub spacing_factor: f64,
    /// Unicycles: `(v, omega)` after the robot's limits.
    pub unicycle: Option<UnicycleReply>,
    /// SysTick ticks the step took on the firmware (0 when not counted).
    pub ticks: u32,
}

/// Why the firmware refused a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ErrorKind {
    /// Bad length (empty, too short, too long).
    Length,
    /// Bad COBS stuffing.
    Cobs,
    /// CRC mismatch.
    Crc,
    /// Another protocol version (`detail`: the version received).
    Version,
    /// A good frame whose body is not a message.
    Body,
    /// A configuration the controller refuses (`detail`: which field,
    /// see [`ConfigField`]).
    BadConfig,
    /// More neighbours than the firmware holds (`detail`: how many).
    Capacity,
    /// A measurement before any configuration.
    NotConfigured,
    /// The measurement does not fit the configuration (neighbour count,
    /// heading missing) or is not finite, or the agent is on the target.
    BadMeasurement,
}

/// The configuration fields a [`ErrorKind::BadConfig`] names (its
/// `detail`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ConfigField {
    /// One of `lambda, gamma, mu, c`.
    Gains = 1,
    /// `R_i`.
    Radius = 2,
    /// An edge's `a_ij` or `d_ij`.
    Edge = 3,
    /// The compensated hold's period (or the radius it leaves).
    CompensateHold = 4,
    /// `max_speed`.
    MaxSpeed = 5,
    /// The robot's projection, limits or wheels.
    Robot = 6,
}

impl ConfigField {
    /// The scenario key(s) of a `detail` value.
    pub fn name_of(detail: u32) -> &'static str {
        match detail {
            1 => "controller.lambda/gamma/mu/c",
            2 => "formation radius R_i",
            3 => "an edge's weight a_ij or spacing d_ij",
            4 => "controller.compensate_hold (with simulation.period)",
            5 => "controller.max_speed",
            6 => "robot.projection / limits / wheels",
            _ => "unknown field",
        }
    }
}

/// The firmware's answer to a frame it refused. Counted, never fatal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ErrorFrame {
    /// What was wrong.
    pub kind: ErrorKind,
    /// A number saying more (see [`ErrorKind`]).
    pub detail: u32,
    /// Bad frames received so far, this one included.
    pub bad_frames: u32,
}

/// The firmware's counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Stats {
    /// Frames received (good and bad).
    pub received: u32,
    /// Frames refused.
    pub bad: u32,
    /// Frames sent.
    pub sent: u32,
    /// The deepest the stack has been, by stack painting (bytes; 0 when
    /// the firmware does not paint).
    pub stack_peak: u32,
    /// The stack's size (bytes).
    pub stack_size: u32,
}

/// What the firmware sends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FirmwareMessage {
    /// The configuration was accepted for `agent` with `neighbours`.
    Configured {
        /// The agent (1-based).
        agent: u16,
        /// Its neighbours.
        neighbours: u8,
        /// The most neighbours the firmware holds.
        capacity: u8,
        /// The width of the law's arithmetic, in bits: 64 (the host's
        /// `f64`, so commands are the engine's to the bit) or 32 (a
        /// firmware built with `f32`, to measure single precision).
        float_bits: u8,
    },
    /// One step's command.
    Command(Command),
    /// A refused frame.
    Error(ErrorFrame),
    /// The counters.
    Stats(Stats),
}
