//! The closed-loop engines.
//!
//! Two engines run each law, the clear one and the fast one, side by side:
//!
//! * The **reference** engine ([`continuous`], [`sampled`]) builds each
//!   agent's local measurements from the global state, calls
//!   `formctl-core` for the command, and rotates it back: the law never sees
//!   a global quantity, exactly as on a robot. It covers every variant.
//! * The **fast** engine ([`fast`]) evaluates the same law on
//!   structure-of-arrays state in blocks of lanes that LLVM vectorises
//!   ([`simd`], [`math`]), in parallel above a size. It covers the paper's
//!   law, the angle-error modes, the compensated hold and saturation, both
//!   modes, every target; it is tested against the reference engine.
//!
//! [`Simulation::run`] picks the fast engine when it covers the simulation
//! (`simulation.engine = "auto"`), and [`RunReport::engine`] says which ran.
//! The continuous law is integrated by an adaptive pair behind the
//! [`integrator::Integrator`] trait, each agent's unwrapped angle around the
//! target carried as an auxiliary state so `alphahat_ij` stays continuous
//! for any step; the sampled law under the true zero-order hold,
//! `p_i(kh + h) = p_i(kh) + h u_i(kh)`, target on its exact trajectory.
//! Both report every recorded state to an [`Observer`] and return a
//! [`RunReport`] with the metrics; they do no I/O.

pub(crate) mod closed_loop;
pub mod continuous;
pub mod dopri5;
pub mod ensemble;
pub mod fast;
pub mod integrator;
pub mod math;
pub mod metrics;
pub(crate) mod noise;
pub(crate) mod run;
pub mod safety;
pub mod sampled;
pub mod sampled_events;
pub mod simd;
pub mod source;
pub mod step;
pub mod switching;
pub mod team;
pub mod unicycle;

use crate::config::{EngineChoice, Method, Mode, SimulationConfig};
use crate::error::SimError;
use crate::problem::Problem;
use crate::target::Target;
use crate::variants::{AngleError, Variants};
use formctl_core::{Vec2, wrap_to_two_pi};
pub use metrics::{Metrics, MinPairDistance};
use std::ops::ControlFlow;
use std::sync::Arc;
pub use switching::Chattering;
pub use unicycle::{RobotRecording, RobotReport, RobotView};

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
    /// How the law forms its spacing errors.
    pub angle_error: AngleError,
    /// Which agents are still present (`None`: all of them); an agent that
    /// left (an `[[events]]` removal) keeps its last position here and is
    /// skipped by the metrics and the writers.
    pub active: Option<&'a [bool]>,
    /// Unicycles: axles, headings and commands (`None` for single
    /// integrators). `xs`, `ys` are then the controlled points.
    pub robot: Option<RobotView<'a>>,
}

impl StateView<'_> {
    /// Whether agent i is still present.
    pub fn is_active(&self, i: usize) -> bool {
        self.active.is_none_or(|a| a[i])
    }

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

    /// The spacing error of edge k as the law forms it (radians): the
    /// paper's `alphahat_ij - d_ij` with the continuous angle (so a
    /// whole-turn offset shows as such), or the wrapped or shortest error
    /// (see [`AngleError::error`]).
    pub fn spacing_error(&self, k: usize) -> f64 {
        self.angle_error
            .error(self.alphahat[k], self.problem.formation().spacing()[k])
    }

    /// Agent i's global angle around the target, in `[0, 2pi)`.
    pub fn angle(&self, i: usize) -> f64 {
        let r = self.position(i) - self.target;
        wrap_to_two_pi(libm::atan2(r.y, r.x))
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
    /// How the law formed its spacing errors.
    pub angle_error: AngleError,
    /// When each agent left the run (`None`: it stayed); empty when none
    /// did. Records from that time on do not describe it.
    pub removed_at: Vec<Option<f64>>,
    /// Unicycles: axles, headings and commands of every record (`None` for
    /// single integrators; `positions` are then the controlled points).
    pub robot: Option<RobotRecording>,
}

impl Recording {
    /// Whether agent i is present in record r.
    pub fn is_active(&self, r: usize, i: usize) -> bool {
        match self.removed_at.get(i) {
            Some(Some(t)) => self.t[r] < *t,
            _ => true,
        }
    }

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
        self.angle_error = s.angle_error;
        if let Some(active) = s.active {
            self.removed_at.resize(self.agents, None);
            for (slot, &a) in self.removed_at.iter_mut().zip(active) {
                if !a && slot.is_none() {
                    *slot = Some(s.t);
                }
            }
        }
        self.t.push(s.t);
        self.target.push(s.target);
        self.positions
            .extend(s.xs.iter().zip(s.ys).map(|(&x, &y)| Vec2::new(x, y)));
        self.alphahat.extend_from_slice(s.alphahat);
        if let Some(r) = &s.robot {
            self.robot
                .get_or_insert_with(|| RobotRecording::new(*r.model))
                .push(r);
        }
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
    /// Branch switches of the wrapped or shortest angle error located by
    /// the continuous engines (each one truncates a step).
    pub switches: u64,
}

/// What an `[[events]]` entry did.
#[derive(Debug, Clone, PartialEq)]
pub struct EventOutcome {
    /// When (s).
    pub t: f64,
    /// The agent (0-based).
    pub agent: usize,
    /// Stop or removal.
    pub kind: crate::variants::EventKind,
    /// Whether the agents still present, with the edges left between them,
    /// still contain a directed spanning tree (the paper's standing
    /// assumption; without it the formation cannot be reached).
    pub spanning_tree: bool,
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

impl Divergence {
    /// Agent `i` (0-based) with a non-finite state at `t`.
    pub fn non_finite(t: f64, i: usize) -> Self {
        Divergence {
            t,
            agent: Some(i + 1),
            reason: "the state became non-finite".into(),
        }
    }

    /// Agent `i` (0-based) on the target at `t`, where its local frame is
    /// undefined.
    pub fn reached_target(t: f64, i: usize) -> Self {
        Divergence {
            t,
            agent: Some(i + 1),
            reason: "reached the target (its local frame is undefined)".into(),
        }
    }

    /// Agent `i` (0-based) at distance `d` from the target at `t`, farther
    /// than `runaway` allows.
    pub fn ran_away(t: f64, i: usize, d: f64, runaway: f64) -> Self {
        Divergence {
            t,
            agent: Some(i + 1),
            reason: format!("ran away: distance {d:.6e} to the target exceeds {runaway:.6e}"),
        }
    }

    /// What every engine checks of an agent at distance `d` from the
    /// target at `t`: not a number or infinite ([`Divergence::non_finite`]),
    /// or beyond `runaway` ([`Divergence::ran_away`]); `None` when neither.
    pub fn of_distance(t: f64, i: usize, d: f64, runaway: f64) -> Option<Self> {
        if !d.is_finite() {
            Some(Divergence::non_finite(t, i))
        } else if d > runaway {
            Some(Divergence::ran_away(t, i, d, runaway))
        } else {
            None
        }
    }
}

/// What a run produced besides the observed states.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// `"continuous"` or `"sampled"`.
    pub mode: &'static str,
    /// Which engine ran it: `"fast"` or `"reference"`.
    pub engine: &'static str,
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
    /// Continuous runs with the wrapped or shortest angle error: the first
    /// branch switch where the flow slid along the switching surface.
    pub chattering: Option<Chattering>,
    /// What each `[[events]]` entry did, in time order.
    pub events: Vec<EventOutcome>,
    /// Unicycles: the time each robot spent at each limit, and a testbed's
    /// verdict (`None` for single integrators).
    pub robot: Option<RobotReport>,
    /// What the barrier certificate did (`None` without one).
    pub safety: Option<safety::SafetyReport>,
}

/// A problem with its target, initial positions and run configuration:
/// everything an engine needs, validated.
#[derive(Debug, Clone)]
pub struct Simulation {
    problem: Arc<Problem>,
    target: Target,
    initial: Arc<Vec<Vec2>>,
    config: SimulationConfig,
    variants: Variants,
}

/// The engines a simulation can run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EngineKind {
    /// [`fast`].
    Fast,
    /// [`continuous`] and [`sampled`].
    Reference,
}

impl EngineKind {
    /// `"fast"` or `"reference"`.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Fast => "fast",
            EngineKind::Reference => "reference",
        }
    }
}

impl Simulation {
    /// Validates the initial positions against the problem (one per agent,
    /// finite, none on the target's start) and the configuration. The
    /// problem and the positions may be shared (`Arc`), so that many
    /// simulations of one problem, or a scenario and its simulation, hold
    /// one copy.
    pub fn new(
        problem: impl Into<Arc<Problem>>,
        target: Target,
        initial: impl Into<Arc<Vec<Vec2>>>,
        config: SimulationConfig,
    ) -> Result<Self, SimError> {
        let problem = problem.into();
        let initial = initial.into();
        config.validate()?;
        check_initial(&problem, &target, &initial)?;
        Ok(Simulation {
            problem,
            target,
            initial,
            config,
            variants: Variants::default(),
        })
    }

    /// The same simulation from other initial positions, checked as
    /// [`Simulation::new`] checks them (one per agent, finite, none on the
    /// target's start): what a sweep's runs of one grid point differ by.
    pub fn with_initial(&self, initial: impl Into<Arc<Vec<Vec2>>>) -> Result<Self, SimError> {
        let initial = initial.into();
        check_initial(&self.problem, &self.target, &initial)?;
        Ok(Simulation {
            initial,
            ..self.clone()
        })
    }

    /// The same simulation with the given variants, validated against the
    /// problem and the mode.
    pub fn with_variants(mut self, variants: Variants) -> Result<Self, SimError> {
        variants.validate(&self.problem, &self.config.mode, self.config.duration)?;
        self.variants = variants;
        Ok(self)
    }

    /// The variants (the paper's setting by default).
    pub fn variants(&self) -> &Variants {
        &self.variants
    }

    /// The shared problem.
    pub fn problem_arc(&self) -> &Arc<Problem> {
        &self.problem
    }

    /// The engine [`Simulation::run`] uses: `simulation.engine` resolved
    /// against what the fast engine covers. Refused when `"fast"` was asked
    /// for a simulation it does not cover (the error says what).
    pub fn engine(&self) -> Result<EngineKind, SimError> {
        let gap = fast::uncovered(self);
        match (self.config.engine, gap) {
            (EngineChoice::Reference, _) => Ok(EngineKind::Reference),
            (EngineChoice::Auto, None) | (EngineChoice::Fast, None) => Ok(EngineKind::Fast),
            (EngineChoice::Auto, Some(_)) => Ok(EngineKind::Reference),
            (EngineChoice::Fast, Some(what)) => Err(SimError::Unsupported {
                field: "simulation.engine".into(),
                reason: format!(
                    "the fast engine does not cover {what}; use \"auto\" or \"reference\""
                ),
            }),
        }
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

    /// The same simulation with another configuration, validated.
    pub fn with_config(&self, config: SimulationConfig) -> Result<Self, SimError> {
        let mut s = self.clone();
        s.config = config;
        s.config.validate()?;
        s.variants
            .validate(&s.problem, &s.config.mode, s.config.duration)?;
        Ok(s)
    }

    /// The same simulation in another mode.
    pub fn with_mode(&self, mode: Mode) -> Result<Self, SimError> {
        let mut s = self.clone();
        s.config.mode = mode;
        s.config.validate()?;
        s.variants
            .validate(&s.problem, &s.config.mode, s.config.duration)?;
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
        self.run_on(self.engine()?, observer)
    }

    /// Runs on the given engine (the fast one only where it covers the
    /// simulation; the reference one always).
    pub fn run_on(
        &self,
        engine: EngineKind,
        observer: &mut dyn Observer,
    ) -> Result<RunReport, SimError> {
        if engine == EngineKind::Fast
            && let Some(what) = fast::uncovered(self)
        {
            return Err(SimError::Unsupported {
                field: "simulation.engine".into(),
                reason: format!("the fast engine does not cover {what}"),
            });
        }
        let unicycle = self.variants.robot.unicycle().is_some();
        match (engine, self.config.mode) {
            (EngineKind::Reference, Mode::Continuous { .. }) if unicycle => {
                unicycle::run_continuous(self, self.integrator().as_mut(), observer)
            }
            (EngineKind::Reference, Mode::Sampled { period }) if unicycle => {
                unicycle::run_sampled(self, period, observer)
            }
            (EngineKind::Fast, Mode::Continuous { .. }) => {
                fast::continuous::run(self, self.integrator().as_mut(), observer)
            }
            (EngineKind::Fast, Mode::Sampled { period }) => {
                fast::sampled::run(self, period, observer)
            }
            (EngineKind::Reference, Mode::Continuous { .. }) => {
                continuous::run(self, self.integrator().as_mut(), observer)
            }
            (EngineKind::Reference, Mode::Sampled { period }) => {
                if self.variants.has_no_stress() {
                    sampled::run(self, period, observer)
                } else {
                    sampled_events::run(self, period, observer)
                }
            }
        }
    }

    /// The integrator `simulation.method` names, with this run's
    /// tolerances and step limits (continuous mode; in sampled mode the
    /// defaults).
    pub fn integrator(&self) -> Box<dyn integrator::Integrator> {
        let (rtol, atol) = match self.config.mode {
            Mode::Continuous { rtol, atol } => (rtol, atol),
            Mode::Sampled { .. } => (crate::config::DEFAULT_RTOL, crate::config::DEFAULT_ATOL),
        };
        let limits = self.config.step_limits();
        match self.config.method {
            Method::Dopri5 => Box::new(dopri5::DormandPrinceInPlace { rtol, atol, limits }),
            Method::Dopri5De => Box::new(integrator::DeIntegrator {
                method: integrator::DeMethod::Dopri5,
                rtol,
                atol,
                limits,
            }),
            Method::Dop853 => Box::new(integrator::DeIntegrator {
                method: integrator::DeMethod::Dop853,
                rtol,
                atol,
                limits,
            }),
        }
    }
}

/// Initial positions for `problem` around `target`: one per agent, finite,
/// none on the target's start.
fn check_initial(problem: &Problem, target: &Target, initial: &[Vec2]) -> Result<(), SimError> {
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
    Ok(())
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
