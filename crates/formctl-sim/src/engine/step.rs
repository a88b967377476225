//! The sampled law one sample at a time, for a loop closed outside the
//! engine: a ROS 2 node fed by real poses, or simulated robots fed by
//! commands that come from elsewhere.
//!
//! [`SampledStep`] wraps the very sampler `formctl run` steps (the
//! single-integrator [`super::sampled`] loop or the unicycle
//! [`super::unicycle`] one, with the law's variant, the barrier, the
//! robot's limits and a testbed profile), so that a loop closed through
//! it with `formctl run`'s stepping is `formctl run`'s loop:
//!
//! * [`SampledStep::set_pose`] replaces the state by measured poses;
//! * [`SampledStep::sample`] computes every command from them, tracking
//!   each `alphahat_ij` from the previous sample as the engine does;
//! * [`SampledStep::set_command`] and [`SampledStep::hold`] move the state
//!   by given commands with the scenario's stepping (simulated robots).

use super::closed_loop::OnTarget;
use super::run::{Halt, Sampler};
use super::sampled::Integrators;
use super::unicycle::Robots;
use super::{Divergence, Simulation, StateView};
use crate::config::Mode;
use crate::error::SimError;
use formctl_core::{Pose, Vec2};

/// One robot's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// A single integrator's global velocity.
    Velocity(Vec2),
    /// A unicycle's `(v, omega)` after its limits and a testbed's clipping
    /// (length/s, rad/s).
    Unicycle {
        /// Linear speed.
        v: f64,
        /// Turning rate.
        omega: f64,
    },
}

impl Command {
    /// The command that stops a robot.
    pub fn stop(unicycle: bool) -> Self {
        if unicycle {
            Command::Unicycle { v: 0.0, omega: 0.0 }
        } else {
            Command::Velocity(Vec2::ZERO)
        }
    }
}

enum Loop<'a> {
    Integrators(Box<Integrators<'a>>),
    Robots(Box<Robots<'a>>),
}

/// The sampled law of a simulation, stepped from outside.
pub struct SampledStep<'a> {
    inner: Loop<'a>,
    period: f64,
}

impl<'a> SampledStep<'a> {
    /// The law of `sim`, which must be sampled and synchronous (no noise,
    /// delay, phases, jitter or events: those are the simulator's, a real
    /// loop has its own). The state starts at the simulation's start.
    pub fn new(sim: &'a Simulation) -> Result<Self, SimError> {
        let Mode::Sampled { period } = sim.config().mode else {
            return Err(SimError::Unsupported {
                field: "simulation.mode".into(),
                reason: "a node steps the sampled law: set simulation.mode = \"sampled\"".into(),
            });
        };
        if !sim.variants().has_no_stress() {
            return Err(SimError::Unsupported {
                field: "noise".into(),
                reason: "a node runs the synchronous law: noise, delay, phases, jitter and [[events]] are the simulator's, not the robots'".into(),
            });
        }
        let inner = if sim.variants().robot.unicycle().is_some() {
            Loop::Robots(Box::new(Robots::new(sim, period)?))
        } else {
            Loop::Integrators(Box::new(Integrators::new(sim)?))
        };
        Ok(SampledStep { inner, period })
    }

    /// `simulation.period` (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Whether the robots are unicycles.
    pub fn is_unicycle(&self) -> bool {
        matches!(self.inner, Loop::Robots(_))
    }

    /// The number of robots.
    pub fn agents(&self) -> usize {
        match &self.inner {
            Loop::Integrators(l) => l.xs.len(),
            Loop::Robots(r) => r.xs.len(),
        }
    }

    /// Robot i's pose: a unicycle's axle and heading, a single
    /// integrator's position (heading 0).
    pub fn pose(&self, i: usize) -> Pose {
        match &self.inner {
            Loop::Integrators(l) => Pose::new(l.xs[i], l.ys[i], 0.0),
            Loop::Robots(r) => Pose::new(r.xs[i], r.ys[i], r.theta[i]),
        }
    }

    /// Sets robot i's pose as measured (a single integrator's heading is
    /// ignored).
    pub fn set_pose(&mut self, i: usize, pose: Pose) {
        match &mut self.inner {
            Loop::Integrators(l) => {
                l.xs[i] = pose.x;
                l.ys[i] = pose.y;
            }
            Loop::Robots(r) => {
                r.xs[i] = pose.x;
                r.ys[i] = pose.y;
                r.theta[i] = pose.theta;
            }
        }
    }

    /// Starts tracking every `alphahat_ij` afresh from the poses set (the
    /// raw readings in `[0, 2pi)`), target at `p0`: what the engine does at
    /// `t = 0`. Call it before the first [`SampledStep::sample`] of a loop
    /// whose poses are not the simulation's start.
    pub fn restart_tracking(&mut self, p0: Vec2) -> Result<(), SimError> {
        let on_target = |OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        };
        match &mut self.inner {
            Loop::Integrators(l) => l
                .law
                .raw_alphahat(&l.xs, &l.ys, p0, &mut l.alphahat)
                .map_err(on_target),
            Loop::Robots(r) => {
                r.c.points(&r.robot, &r.xs, &r.ys, &r.theta);
                r.law
                    .raw_alphahat(&r.c.px, &r.c.py, p0, &mut r.alphahat)
                    .map_err(on_target)
            }
        }
    }

    fn sampler(&mut self) -> &mut dyn Sampler {
        match &mut self.inner {
            Loop::Integrators(l) => l.as_mut(),
            Loop::Robots(r) => r.as_mut(),
        }
    }

    /// Every robot's command at time `t` from the poses set, the target at
    /// `p0` moving with `v0`: the engine's sample (measurements in each
    /// robot's frame, the law, the barrier, the limits).
    pub fn sample(&mut self, t: f64, p0: Vec2, v0: Vec2) -> Result<(), SimError> {
        self.sampler()
            .sample(t, p0, v0, true)
            .map_err(|halt| match halt {
                Halt::OnTarget(OnTarget { agent }) => SimError::AgentOnTarget {
                    agent: agent + 1,
                    distance: 0.0,
                },
                Halt::Barrier(row) => row.at(t),
                Halt::Source(d) => SimError::InvalidValue {
                    field: "command source".into(),
                    value: d.t,
                    reason: d.reason,
                },
            })
    }

    /// Robot i's command from the last [`SampledStep::sample`] (or
    /// [`SampledStep::set_command`]).
    pub fn command(&self, i: usize) -> Command {
        match &self.inner {
            Loop::Integrators(l) => Command::Velocity(l.u[i]),
            Loop::Robots(r) => Command::Unicycle {
                v: r.c.v[i],
                omega: r.c.omega[i],
            },
        }
    }

    /// Replaces robot i's held command (a command received from outside);
    /// a command of the other model is refused.
    pub fn set_command(&mut self, i: usize, command: Command) -> Result<(), Command> {
        match (&mut self.inner, command) {
            (Loop::Integrators(l), Command::Velocity(u)) => l.u[i] = u,
            (Loop::Robots(r), Command::Unicycle { v, omega }) => {
                r.c.v[i] = v;
                r.c.omega[i] = omega;
            }
            (_, c) => return Err(c),
        }
        Ok(())
    }

    /// Holds the commands over `[t, t + dt]` with the scenario's stepping
    /// (the exact hold, the exact arc, or a testbed's Euler step); the
    /// first robot that went bad at `t + dt` (target then at `p_next`).
    pub fn hold(&mut self, t: f64, dt: f64, p_next: Vec2) -> Option<Divergence> {
        self.sampler().hold(t, dt, p_next)
    }

    /// The state as the engines show it to an observer (the errors, the
    /// tracked `alphahat`): controlled points for unicycles. Valid after a
    /// [`SampledStep::sample`].
    pub fn view(&self, t: f64, p0: Vec2) -> StateView<'_> {
        match &self.inner {
            Loop::Integrators(l) => l.view(t, p0),
            Loop::Robots(r) => r.view(t, p0),
        }
    }
}
