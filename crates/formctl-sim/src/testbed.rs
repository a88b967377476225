//! Whether a scenario fits a testbed, before any run: what `formctl check`
//! reports for a `robot.profile`, and what `formctl export robotarium`
//! refuses on.
//!
//! Each item is a rule of the testbed or a measured rule of this law on its
//! robots:
//! * the robot count (at most [`Testbed::MAX_ROBOTS`]);
//! * the starts: every axle inside the arena, no pair of collision points
//!   too close (the simulator counts both from the first step);
//! * the path: the formation turns around the target, so each robot sweeps
//!   a circle of radius `R_i` about it, its axle up to the projection
//!   farther; over the target's path (every output instant) the largest
//!   such circle must stay inside the arena;
//! * the wheels: at the formation the pattern turns at `lambda |mu| c`, the
//!   outermost point at radius `R_max` moving at `lambda |mu| c R_max`; with
//!   the outer wheel `axle / 2` farther out, the wheels allow at most
//!   `max_linear / (R_max + axle / 2)` (the README's measured rule:
//!   converged at 0.22 rad/s below 0.2214, not at 0.2255);
//! * the barrier: its radius on the points against the formation's closest
//!   pair (refused by validation when it does not fit) and against what
//!   the testbed's collision test needs (`collision_distance + 2 |l - o|`,
//!   `o` the collision point's offset: see
//!   `formctl_scenario`'s profile default).

use crate::engine::{Simulation, output_times};
use crate::variants::RobotModel;
use formctl_core::testbed::Testbed;
use formctl_core::{Pose, Vec2};

/// What [`fit`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct TestbedFit {
    /// The testbed (with the scenario's robot keys).
    pub testbed: Testbed,
    /// Robots in the scenario.
    pub robots: usize,
    /// Robots (1-based) whose axle starts outside the arena.
    pub starts_outside: Vec<usize>,
    /// Pairs (1-based) whose collision points start too close.
    pub starts_too_close: Vec<(usize, usize)>,
    /// Pairs (1-based) whose controlled points start closer than the
    /// barrier's radius (the certificate then pushes them apart first).
    pub starts_within_barrier: Vec<(usize, usize)>,
    /// Whole steps of the testbed's time step in the duration.
    pub iterations: u64,
    /// Whether the duration is a whole number of steps (else the run stops
    /// at the last whole step).
    pub whole_duration: bool,
    /// How far from the target the outermost axle sweeps: `R_max + l` (m).
    pub reach: f64,
    /// The robots' projection `l` (m).
    pub projection: f64,
    /// The smallest distance from the largest swept circle to a wall over
    /// the target's path (negative: the formation leaves the arena) (m).
    pub path_margin: f64,
    /// When the path margin is smallest (s).
    pub path_margin_t: f64,
    /// `lambda |mu| c` (rad/s).
    pub turn_rate_needed: f64,
    /// `max_linear / (R_max + axle / 2)` with the robot's own limits
    /// (rad/s).
    pub turn_rate_allowed: f64,
    /// The barrier's radius on the points (m), when there is a barrier.
    pub barrier_radius: Option<f64>,
    /// The radius on the points that keeps the testbed's collision test
    /// clean whatever the headings: `collision_distance + 2 |l - o|` (m).
    pub barrier_radius_needed: f64,
    /// The formation's closest pair of desired positions (m; infinite for
    /// one agent).
    pub formation_closest: f64,
}

impl TestbedFit {
    /// Whether every hard rule holds: the count, the starts, the path. (The
    /// turning rate and the barrier's guarantee are warnings: a run may
    /// still be accepted.)
    pub fn fits(&self) -> bool {
        self.robots <= Testbed::MAX_ROBOTS
            && self.starts_outside.is_empty()
            && self.starts_too_close.is_empty()
            && self.path_margin >= 0.0
    }

    /// Whether the pattern's turning rate is within what the wheels allow.
    pub fn wheels_keep_up(&self) -> bool {
        self.turn_rate_needed < self.turn_rate_allowed
    }

    /// The smallest distance the barrier's radius guarantees between the
    /// collision points whatever the headings: `radius - 2 |l - o|`.
    pub fn collision_points_kept(&self) -> Option<f64> {
        let slack = self.barrier_radius_needed - self.testbed.collision_distance;
        self.barrier_radius.map(|r| r - slack)
    }

    /// The `safety_radius` that makes [`TestbedFit::barrier_guarantees`]
    /// hold: the needed radius on the points less the projection.
    pub fn safety_radius_needed(&self) -> f64 {
        self.barrier_radius_needed - self.projection
    }

    /// Whether the barrier (if any) keeps the collision test clean.
    pub fn barrier_guarantees(&self) -> Option<bool> {
        self.barrier_radius
            .map(|r| r >= self.barrier_radius_needed * (1.0 - 1e-12))
    }
}

/// The testbed fit of a simulation whose robots have a testbed
/// (`robot.profile`); `None` otherwise.
pub fn fit(sim: &Simulation) -> Option<TestbedFit> {
    let RobotModel::Unicycle {
        robot,
        headings,
        testbed: Some(t),
        ..
    } = &sim.variants().robot
    else {
        return None;
    };
    let tb = t.testbed;
    let axles = sim.initial();
    let theta = crate::initial::initial_headings(headings, axles, sim.target().position(0.0));
    let poses: Vec<Pose> = axles
        .iter()
        .zip(&theta)
        .map(|(a, &th)| Pose::new(a.x, a.y, th))
        .collect();
    let starts_outside = poses
        .iter()
        .enumerate()
        .filter(|(_, p)| tb.arena.is_outside(p.axle()))
        .map(|(i, _)| i + 1)
        .collect();
    let points: Vec<Vec2> = poses.iter().map(|&p| tb.collision_point(p)).collect();
    let mut starts_too_close = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            if tb.collides(points[i], points[j]) {
                starts_too_close.push((i + 1, j + 1));
            }
        }
    }
    let l = robot.projection();
    let barrier_radius = sim.variants().barrier_radius();
    let controlled: Vec<Vec2> = poses
        .iter()
        .map(|&p| formctl_core::controlled_point(p, l))
        .collect();
    let mut starts_within_barrier = Vec::new();
    if let Some(r) = barrier_radius {
        for i in 0..controlled.len() {
            for j in i + 1..controlled.len() {
                if (controlled[i] - controlled[j]).norm() < r {
                    starts_within_barrier.push((i + 1, j + 1));
                }
            }
        }
    }
    let h = sim.config().mode.period().unwrap_or(tb.time_step);
    let duration = sim.config().duration;
    let iterations = (duration / h + 1e-9).floor() as u64;
    let whole_duration = (iterations as f64 * h - duration).abs() <= 1e-9 * duration;
    let formation = sim.problem().formation();
    let reach = formation.r_max() + l;
    let cfg = sim.config();
    let (mut path_margin, mut path_margin_t) = (f64::INFINITY, 0.0);
    for t in output_times(cfg.duration, cfg.output_interval) {
        let m = tb.arena.clearance(sim.target().position(t)) - reach;
        if m < path_margin {
            (path_margin, path_margin_t) = (m, t);
        }
    }
    let g = sim.problem().gains();
    let turn_rate_needed = g.lambda() * g.mu().abs() * g.c();
    let wheel_linear = robot
        .wheels()
        .and_then(|w| w.max_wheel_speed.map(|m| m * w.wheel_radius))
        .unwrap_or(f64::INFINITY);
    let turn_rate_allowed =
        robot.max_linear().min(wheel_linear) / (formation.r_max() + tb.axle_length / 2.0);
    Some(TestbedFit {
        testbed: tb,
        robots: poses.len(),
        starts_outside,
        starts_too_close,
        starts_within_barrier,
        iterations,
        whole_duration,
        reach,
        projection: l,
        path_margin,
        path_margin_t,
        turn_rate_needed,
        turn_rate_allowed,
        barrier_radius,
        barrier_radius_needed: tb.collision_distance + 2.0 * (l - tb.collision_offset).abs(),
        formation_closest: formation
            .closest_pair()
            .map_or(f64::INFINITY, |(d, _, _)| d),
    })
}
