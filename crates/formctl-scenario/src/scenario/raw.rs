//! The scenario file as serde reads it: every key optional, every list a
//! plain list, so that nothing but TOML syntax, unknown keys and the basic
//! type of a value (number, string, array, table) is refused here. The
//! meaning of every value is checked afterwards, all at once, by
//! [`Scenario::from_raw`](super::Scenario::from_raw).
//!
//! Agent numbers are kept as numbers (`f64`) so that `0`, `-1` or `2.5` reach
//! the validation step and are refused there with the key and the reason.

use serde::Deserialize;

/// A whole scenario file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// `name`.
    pub name: Option<String>,
    /// `[controller]`.
    pub controller: Option<RawController>,
    /// `[formation]`.
    pub formation: Option<RawFormation>,
    /// `[topology]`.
    pub topology: Option<RawTopology>,
    /// `[target]`.
    pub target: Option<RawTarget>,
    /// `[initial]`.
    pub initial: Option<RawInitial>,
    /// `[simulation]`.
    pub simulation: Option<RawSimulation>,
    /// `[output]`.
    pub output: Option<RawOutput>,
    /// `[noise]`.
    pub noise: Option<RawNoise>,
    /// `[[events]]`.
    pub events: Option<Vec<RawEvent>>,
    /// `[robot]`.
    pub robot: Option<RawRobot>,
    /// `[safety]`.
    pub safety: Option<RawSafety>,
    /// `[ros2]`.
    pub ros2: Option<super::ros2::RawRos2>,
}

/// `[safety]`: barrier certificates.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSafety {
    /// `barrier`: `"none"` (default), `"centralized"` or `"local"`.
    pub barrier: Option<String>,
    /// `safety_radius` (length).
    pub safety_radius: Option<f64>,
    /// `barrier_gain` (1 / (length^4 s)).
    pub barrier_gain: Option<f64>,
    /// `magnitude_limit` (length/s).
    pub magnitude_limit: Option<f64>,
    /// `arena = [x_min, x_max, y_min, y_max]` (length).
    pub arena: Option<Vec<f64>>,
    /// `sensing_radius` (length, `local` only).
    pub sensing_radius: Option<f64>,
    /// `max_iterations`: the program solver's iteration limit.
    pub max_iterations: Option<i64>,
}

/// `[robot]`: what the agents are.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobot {
    /// `model`: `"single-integrator"` (default) or `"unicycle"`.
    pub model: Option<String>,
    /// `projection` (length): the controlled point's distance ahead of the
    /// axle.
    pub projection: Option<f64>,
    /// `max_linear` (length/s).
    pub max_linear: Option<f64>,
    /// `max_angular` (rad/s).
    pub max_angular: Option<f64>,
    /// `wheel_radius` (length).
    pub wheel_radius: Option<f64>,
    /// `axle_length` (length).
    pub axle_length: Option<f64>,
    /// `max_wheel_speed` (rad/s).
    pub max_wheel_speed: Option<f64>,
    /// `profile`: `"gternal"` or `"gritsbot"`, a testbed's robots.
    pub profile: Option<String>,
    /// `limit_margin`: the fraction the robot's own limits stay below a
    /// profile's.
    pub limit_margin: Option<f64>,
}

/// `[noise]`: measurement noise.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNoise {
    /// `bearing` (rad).
    pub bearing: Option<f64>,
    /// `range` (relative).
    pub range: Option<f64>,
    /// `target_velocity` (length/s).
    pub target_velocity: Option<f64>,
    /// `seed`.
    pub seed: Option<i64>,
    /// `interval` (s, continuous mode).
    pub interval: Option<f64>,
}

/// One `[[events]]` entry.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEvent {
    /// `t` (s).
    pub t: Option<f64>,
    /// `agent` (agent number).
    pub agent: Option<f64>,
    /// `kind`: `"stop"` or `"remove"`.
    pub kind: Option<String>,
}

/// `simulation.phases`: a name or one offset per agent.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RawPhases {
    /// `"aligned"` or `"random"`.
    Name(String),
    /// `[phi_1, ..., phi_N]` (s).
    List(Vec<f64>),
}

/// `[controller]`: the gains.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawController {
    /// `lambda`.
    pub lambda: Option<f64>,
    /// `gamma`.
    pub gamma: Option<f64>,
    /// `mu`.
    pub mu: Option<f64>,
    /// `c`.
    pub c: Option<f64>,
    /// `angle_error`: `"continuous"`, `"wrapped"` or `"shortest"`.
    pub angle_error: Option<String>,
    /// `compensate_hold`.
    pub compensate_hold: Option<bool>,
    /// `max_speed` (length/s).
    pub max_speed: Option<f64>,
}

/// `[formation]`: one of preset, points, radii + angles, radii + spacing.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFormation {
    /// `preset`: `"big-dipper"` or `"polygon"`.
    pub preset: Option<String>,
    /// `count` (polygon).
    pub count: Option<i64>,
    /// `radius` (polygon).
    pub radius: Option<f64>,
    /// `scale` (presets).
    pub scale: Option<f64>,
    /// `rotation` (presets, radians).
    pub rotation: Option<f64>,
    /// `points = [[x, y], ...]`.
    pub points: Option<Vec<Vec<f64>>>,
    /// `radii = [R_1, ...]`.
    pub radii: Option<Vec<f64>>,
    /// `angles = [d_1, ...]` (radians).
    pub angles: Option<Vec<f64>>,
    /// `spacing = [[i, j, d_ij], ...]`.
    pub spacing: Option<Vec<Vec<f64>>>,
}

/// `[topology]`: a preset or explicit measurements.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTopology {
    /// `preset`: `"ring"`, `"chain"`, `"star"` or `"complete"`.
    pub preset: Option<String>,
    /// `measures = [[i, j], [i, j, a_ij], ...]`.
    pub measures: Option<Vec<Vec<f64>>>,
}

/// `[target]`: the motion and its parameters.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTarget {
    /// `motion`.
    pub motion: Option<String>,
    /// `start = [x, y]` (static, linear, sine).
    pub start: Option<Vec<f64>>,
    /// `velocity = [vx, vy]` (linear).
    pub velocity: Option<Vec<f64>>,
    /// `speed` (sine, waypoints).
    pub speed: Option<f64>,
    /// `amplitude` (sine).
    pub amplitude: Option<f64>,
    /// `omega` (sine, circle).
    pub omega: Option<f64>,
    /// `center = [x, y]` (circle).
    pub center: Option<Vec<f64>>,
    /// `radius` (circle).
    pub radius: Option<f64>,
    /// `phase` (circle).
    pub phase: Option<f64>,
    /// `points = [[x, y], ...]` (waypoints).
    pub points: Option<Vec<Vec<f64>>>,
}

/// `[initial]`: random or explicit positions.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInitial {
    /// `random = { region, half_width | radius, seed, stream }`.
    pub random: Option<RawRandom>,
    /// `positions = [[x, y], ...]`.
    pub positions: Option<Vec<Vec<f64>>>,
    /// `seed`: informational, next to `positions` only.
    pub seed: Option<i64>,
    /// `generated_from = { region, ..., seed, stream }`: informational, next
    /// to `positions` only.
    pub generated_from: Option<RawRandom>,
    /// `headings = [theta_1, ..., theta_N]` (rad): unicycles' initial
    /// headings.
    pub headings: Option<Vec<f64>>,
}

/// A random draw: `{ region = "square", half_width, seed, stream }` or
/// `{ region = "disk", radius, seed, stream }`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRandom {
    /// `region`: `"square"` or `"disk"`.
    pub region: Option<String>,
    /// `half_width` (square).
    pub half_width: Option<f64>,
    /// `radius` (disk).
    pub radius: Option<f64>,
    /// `seed` (required).
    pub seed: Option<i64>,
    /// `stream` (default 0).
    pub stream: Option<i64>,
    /// `headings`: `"facing-target"` (default) or `"random"` (unicycles;
    /// `initial.random` only).
    pub headings: Option<String>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// `mode`: `"continuous"` or `"sampled"`.
    pub mode: Option<String>,
    /// `duration` (s).
    pub duration: Option<f64>,
    /// `period` (s).
    pub period: Option<f64>,
    /// `output_interval` (s).
    pub output_interval: Option<f64>,
    /// `rtol`.
    pub rtol: Option<f64>,
    /// `atol`.
    pub atol: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `runaway_factor`.
    pub runaway_factor: Option<f64>,
    /// `method`: `"dopri5"`, `"dopri5-de"` or `"dop853"`.
    pub method: Option<String>,
    /// `max_steps`.
    pub max_steps: Option<i64>,
    /// `engine`: `"auto"`, `"fast"` or `"reference"`.
    pub engine: Option<String>,
    /// `delay` (s, sampled mode).
    pub delay: Option<f64>,
    /// `phases` (sampled mode).
    pub phases: Option<RawPhases>,
    /// `jitter` (fraction of the period, sampled mode).
    pub jitter: Option<f64>,
    /// `sampling_seed`.
    pub sampling_seed: Option<i64>,
    /// `stepping`: `"exact"` or `"euler"` (sampled unicycles).
    pub stepping: Option<String>,
}

/// `[output]`: how the run is shown (the animation's settings).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// `fps`: frames per second of `animation.gif`.
    pub fps: Option<i64>,
    /// `animation_seconds`: length of `animation.gif` (s).
    pub animation_seconds: Option<f64>,
    /// `animation_size`: the longer side of `animation.gif` (px).
    pub animation_size: Option<i64>,
}
