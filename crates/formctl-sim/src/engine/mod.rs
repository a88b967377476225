//! The closed-loop engines.
//!
//! * [`continuous`]: the continuous-time law, integrated by adaptive
//!   Dormand-Prince 5(4) behind the [`integrator::Integrator`] trait, with
//!   each agent's unwrapped angle around the target carried as an auxiliary
//!   state so `alphahat_ij` stays continuous for any step the integrator
//!   takes.
//! * [`sampled`]: the sampled-data law under the true zero-order hold,
//!   `p_i(kh + h) = p_i(kh) + h u_i(kh)`, target on its exact trajectory.
//!
//! Both build each agent's local measurements from the global state, call
//! `formctl-core` for the command, and rotate it back: the law never sees a
//! global quantity. Both report every recorded state to an [`Observer`] and
//! return a [`RunReport`] with the metrics; they do no I/O.

pub(crate) mod closed_loop;
pub mod continuous;
pub mod dopri5;
pub mod integrator;
pub mod metrics;
pub mod sampled;

use crate::config::{Mode, SimulationConfig};
use crate::error::SimError;
use crate::problem::Problem;
use crate::target::Target;
use formctl_core::{Vec2, wrap_to_two_pi};
pub use metrics::{Metrics, MinPairDistance};
use std::ops::ControlFlow;

/// One recorded state of the closed loop, as the engines hand it to an
/// [`Observer`]. Positions are global, in structure-of-arrays form.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    /// Time (s).
    pub t: f64,
    /// The target's position `p_0(t)`.
    pub target: Vec2,
    /// Agents' x coordinates.
    pub xs: &'a [f64],
    /// Agents' y coordinates.
    pub ys: &'a [f64],
    /// The continuous `alphahat_ij(t)` of every edge (radians), indexed like
    /// the topology's edges.
    pub alphahat: &'a [f64],
    /// The problem being simulated.
    pub problem: &'a Problem,
}

impl StateView<'_> {
    /// Agent i's position.
    pub fn position(&self, i: usize) -> Vec2 {
        Vec2::new(self.xs[i], self.ys[i])
    }

    /// `rho_i = |p_i - p_0|`.
    pub fn radius(&self, i: usize) -> f64 {
        (self.position(i) - self.target).norm()
    }

    /// The radial error `rho_i - R_i`.
    pub fn radial_error(&self, i: usize) -> f64 {
        self.radius(i) - self.problem.formation().radii()[i]
    }

    /// The spacing error `alphahat_ij - d_ij` of edge k (radians; the
    /// continuous angle, so a whole-turn offset shows as such).
    pub fn spacing_error(&self, k: usize) -> f64 {
        self.alphahat[k] - self.problem.formation().spacing()[k]
    }

    /// Agent i's global angle around the target, in `[0, 2pi)`.
    pub fn angle(&self, i: usize) -> f64 {
        let r = self.position(i) - self.target;
        wrap_to_two_pi(r.y.atan2(r.x))
    }
}

/// Receives every recorded state; returning `ControlFlow::Break(())` stops
/// the run early (the report then says so).
pub trait Observer {
    /// Called at `t = 0`, at every output instant, and at the end.
    fn observe(&mut self, state: &StateView<'_>) -> ControlFlow<()>;
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _: &StateView<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<F: FnMut(&StateView<'_>) -> ControlFlow<()>> Observer for F {
    fn observe(&mut self, state: &StateView<'_>) -> ControlFlow<()> {
        self(state)
    }
}

/// Records every observed state in memory.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Recording {
    /// Times (s).
    pub t: Vec<f64>,
    /// Target positions.
    pub target: Vec<Vec2>,
    /// Agent positions, `positions[r * N + i]` for record r, agent i.
    pub positions: Vec<Vec2>,
    /// Continuous `alphahat`, `alphahat[r * E + k]` for record r, edge k.
    pub alphahat: Vec<f64>,
    /// Number of agents.
    pub agents: usize,
    /// Number of edges.
    pub edges: usize,
}

impl Recording {
    /// Number of records.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Agent i's position in record r.
    pub fn position(&self, r: usize, i: usize) -> Vec2 {
        self.positions[r * self.agents + i]
    }

    /// Edge k's `alphahat` in record r.
    pub fn alphahat(&self, r: usize, k: usize) -> f64 {
        self.alphahat[r * self.edges + k]
    }
}

impl Observer for Recording {
    fn observe(&mut self, s: &StateView<'_>) -> ControlFlow<()> {
        self.agents = s.xs.len();
        self.edges = s.alphahat.len();
        self.t.push(s.t);
        self.target.push(s.target);
        self.positions
            .extend(s.xs.iter().zip(s.ys).map(|(&x, &y)| Vec2::new(x, y)));
        self.alphahat.extend_from_slice(s.alphahat);
        ControlFlow::Continue(())
    }
}

/// Two observers in turn (e.g. a recorder and a progress bar); stops when
/// either asks to.
pub struct Both<'a, A: Observer + ?Sized, B: Observer + ?Sized>(pub &'a mut A, pub &'a mut B);

impl<A: Observer + ?Sized, B: Observer + ?Sized> Observer for Both<'_, A, B> {
    fn observe(&mut self, s: &StateView<'_>) -> ControlFlow<()> {
        let a = self.0.observe(s);
        let b = self.1.observe(s);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Counts of the work an engine did.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SolverStats {
    /// Accepted integration steps (continuous) or holds (sampled).
    pub steps: u64,
    /// Rejected integration steps (always 0 in sampled mode).
    pub rejected: u64,
    /// Evaluations of the whole closed loop's right-hand side (continuous)
    /// or of every agent's law at a sample (sampled).
    pub rhs_evaluations: u64,
}

/// Why a run stopped before its end.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// When it was detected (s).
    pub t: f64,
    /// The agent concerned (1-based, as in files), when one is to blame.
    pub agent: Option<usize>,
    /// What happened.
    pub reason: String,
}

/// What a run produced besides the observed states.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// `"continuous"` or `"sampled"`.
    pub mode: &'static str,
    /// The time the run reached (the duration unless it stopped early).
    pub t_end: f64,
    /// The metrics over the recorded states.
    pub metrics: Metrics,
    /// Integrator or sampler work.
    pub solver: SolverStats,
    /// Set when the run was stopped by a non-finite state, a run-away
    /// distance or an agent reaching the target.
    pub divergence: Option<Divergence>,
    /// Whether the observer stopped the run.
    pub stopped_by_observer: bool,
}

/// A problem with its target, initial positions and run configuration:
/// everything an engine needs, validated.
#[derive(Debug, Clone)]
pub struct Simulation {
    problem: Problem,
    target: Target,
    initial: Vec<Vec2>,
    config: SimulationConfig,
}

impl Simulation {
    /// Validates the initial positions against the problem (one per agent,
    /// finite, none on the target's start) and the configuration.
    pub fn new(
        problem: Problem,
        target: Target,
        initial: Vec<Vec2>,
        config: SimulationConfig,
    ) -> Result<Self, SimError> {
        config.validate()?;
        if initial.len() != problem.agents() {
            return Err(SimError::LengthMismatch {
                field: "initial.positions".into(),
                expected: problem.agents(),
                found: initial.len(),
            });
        }
        let p0 = target.position(0.0);
        for (k, p) in initial.iter().enumerate() {
            if !p.is_finite() {
                return Err(SimError::InvalidValue {
                    field: format!("initial.positions[{k}]"),
                    value: if p.x.is_finite() { p.y } else { p.x },
                    reason: "must be finite".into(),
                });
            }
            let d = (*p - p0).norm();
            if d == 0.0 {
                return Err(SimError::AgentOnTarget {
                    agent: k + 1,
                    distance: d,
                });
            }
        }
        Ok(Simulation {
            problem,
            target,
            initial,
            config,
        })
    }

    /// The problem.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The target.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The initial positions.
    pub fn initial(&self) -> &[Vec2] {
        &self.initial
    }

    /// The run configuration.
    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    /// The same simulation in another mode.
    pub fn with_mode(&self, mode: Mode) -> Result<Self, SimError> {
        let mut s = self.clone();
        s.config.mode = mode;
        s.config.validate()?;
        Ok(s)
    }

    /// The distance beyond which an agent counts as run away:
    /// `runaway_factor * max(R_max, max_i |p_i(0) - p_0(0)|)`.
    pub fn runaway_distance(&self) -> f64 {
        let p0 = self.target.position(0.0);
        let start = self
            .initial
            .iter()
            .map(|p| (*p - p0).norm())
            .fold(0.0, f64::max);
        self.config.runaway_factor * start.max(self.problem.formation().r_max())
    }

    /// Runs the configured engine, reporting to `observer`.
    pub fn run(&self, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
        match self.config.mode {
            Mode::Continuous { rtol, atol } => continuous::run(
                self,
                &mut integrator::DormandPrince::new(rtol, atol),
                observer,
            ),
            Mode::Sampled { period } => sampled::run(self, period, observer),
        }
    }
}

/// The output instants `0, dt, 2 dt, ...` up to `duration`, always ending
/// exactly at `duration`. Computed as `k dt`, never accumulated.
pub fn output_times(duration: f64, dt: f64) -> Vec<f64> {
    let count = (duration / dt * (1.0 + 1e-12)).floor() as u64;
    let mut times: Vec<f64> = (0..=count)
        .map(|k| k as f64 * dt)
        .filter(|&t| t <= duration)
        .collect();
    match times.last() {
        Some(&last) if duration - last <= 1e-9 * dt => {
            let n = times.len();
            times[n - 1] = duration;
        }
        _ => times.push(duration),
    }
    times
}
