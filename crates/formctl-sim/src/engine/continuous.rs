//! The continuous-time closed loop \[control:local\] with \[eq:u_f\]: the
//! reference engine.
//!
//! State, in structure-of-arrays form: `y = [x_1..x_N, y_1..y_N,
//! theta_1..theta_N]`, global positions and each agent's *unwrapped* global
//! angle around the target, `theta_i' = ((p_i - p_0) x (u_i - v_0)) / rho_i^2`.
//! The auxiliary angles make `alphahat_ij` continuous for any step the
//! integrator takes, however large: the law reads `alphahat_ij` in
//! `[0, 2pi)` from agent i's local measurements and takes the branch nearest
//! `theta_j - theta_i + 2 pi n_ij` (`n_ij` fixed at `t = 0` so that the
//! branch starts in `[0, 2pi)`). Both describe the same angle, so the branch
//! is exact; the law itself never sees a global quantity.
//!
//! With the wrapped or shortest angle error the law switches branch where
//! the error jumps; [`super::switching`] locates those switches and the
//! integrator restarts at each.

use super::EventOutcome;
use super::closed_loop::{ClosedLoop, OnTarget};
use super::integrator::{Dense, Integrator, OdeSystem, StepSink, StepVerdict};
use super::noise::Sensors;
use super::run::{Tally, first_bad_agent};
use super::safety::SafetyFilter;
use super::sampled_events::{drop_edges_of, remaining_spanning_tree};
use super::switching::{EdgeAngles, Switching};
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView, output_times};
use crate::error::SimError;
use crate::target::Target;
use crate::variants::{EventKind, Noise};
use formctl_core::{TWO_PI, Vec2};
use std::cell::{Cell, RefCell};
use std::ops::ControlFlow;

struct System<'a> {
    law: &'a ClosedLoop,
    target: &'a Target,
    /// `2 pi n_ij` per edge.
    branch: &'a [f64],
    /// The held branches of the angle-error mode.
    switching: &'a Switching,
    /// Set when a right-hand-side evaluation found an agent exactly on the
    /// target; the next accepted step then ends the run.
    on_target: &'a Cell<Option<(f64, usize)>>,
    /// The agents' current noise draws (held between draws).
    sensors: Option<&'a RefCell<Sensors>>,
    /// Which agents still move and which edges are still measured.
    dynamics: &'a RefCell<Dynamics>,
    /// The barrier certificate (`[safety]`), with its scratch.
    filter: Option<&'a RefCell<SafetyFilter>>,
    /// The first barrier error an evaluation met; the run ends with it.
    halted: &'a RefCell<Option<SimError>>,
}

/// What `[[events]]` changed so far.
#[derive(Debug, Clone)]
pub(crate) struct Dynamics {
    pub moving: Vec<bool>,
    pub present: Vec<bool>,
    pub edge_active: Vec<bool>,
    /// Whether any agent left (so edges must be filtered).
    pub any_removed: bool,
}

impl Dynamics {
    pub fn new(agents: usize, edges: usize) -> Self {
        Dynamics {
            moving: vec![true; agents],
            present: vec![true; agents],
            edge_active: vec![true; edges],
            any_removed: false,
        }
    }
}

impl OdeSystem for System<'_> {
    fn dimension(&self) -> usize {
        3 * self.law.agents()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.law.agents();
        let (xs, rest) = y.split_at(n);
        let (ys, theta) = rest.split_at(n);
        let p0 = self.target.position(t);
        let v0 = self.target.velocity(t);
        let bias = self.switching.bias.borrow();
        let dynamics = self.dynamics.borrow();
        let sensors = self.sensors.map(|s| s.borrow());
        for i in 0..n {
            if !dynamics.moving[i] {
                // Stopped (or gone): it does not move; its angle around the
                // moving target still changes.
                let r = Vec2::new(xs[i], ys[i]) - p0;
                dy[i] = 0.0;
                dy[n + i] = 0.0;
                dy[2 * n + i] = if dynamics.present[i] {
                    r.cross(-v0) / r.norm_squared()
                } else {
                    0.0
                };
                continue;
            }
            // e_ij = alphahat_ij - d_ij - 2 pi m_ij, alphahat the branch of
            // the local reading nearest the auxiliary angles' value.
            let error = |k: usize, raw: f64, _exact: f64| {
                let j = self.law.measured[k];
                formctl_core::ContinuousAngle::track_near(raw, theta[j] - theta[i] + self.branch[k])
                    - bias[k]
            };
            let draws = sensors.as_ref().map(|s| s.of(i));
            let command = self.law.command_with(
                i,
                |j| Vec2::new(xs[j], ys[j]),
                p0,
                v0,
                draws.as_ref(),
                dynamics.any_removed.then_some(&dynamics.edge_active[..]),
                error,
            );
            match command {
                Ok(u) => {
                    let r = Vec2::new(xs[i], ys[i]) - p0;
                    dy[i] = u.x;
                    dy[n + i] = u.y;
                    dy[2 * n + i] = r.cross(u - v0) / r.norm_squared();
                }
                Err(OnTarget { agent }) => {
                    if self.on_target.get().is_none() {
                        self.on_target.set(Some((t, agent)));
                    }
                    // Keep the integrator finite; the run ends at the next
                    // accepted step.
                    dy[i] = 0.0;
                    dy[n + i] = 0.0;
                    dy[2 * n + i] = 0.0;
                }
            }
        }
        if let Some(filter) = self.filter {
            // The filtered velocities, and the angles' rates they give
            // (barrier runs have every agent moving: no events). Every
            // stage's program is counted, rejected steps' too.
            let mut filter = filter.borrow_mut();
            match self.filtered(xs, ys, p0, dy, &mut filter) {
                Ok(outcome) => filter.tally(t, outcome),
                Err(row) => {
                    self.halted.borrow_mut().get_or_insert_with(|| row.at(t));
                    dy.iter_mut().for_each(|d| *d = 0.0);
                    return;
                }
            }
            for i in 0..n {
                let r = Vec2::new(xs[i], ys[i]) - p0;
                if r.norm_squared() > 0.0 {
                    let u = Vec2::new(dy[i], dy[n + i]);
                    dy[2 * n + i] = r.cross(u - v0) / r.norm_squared();
                }
            }
        }
    }
}

impl System<'_> {
    /// The commands in `dy[..2N]` passed through the barrier certificate at
    /// the positions `(xs, ys)`; what it did.
    fn filtered(
        &self,
        xs: &[f64],
        ys: &[f64],
        p0: Vec2,
        dy: &mut [f64],
        filter: &mut SafetyFilter,
    ) -> Result<super::safety::FilterOutcome, super::safety::NonFiniteRow> {
        let n = xs.len();
        let points: Vec<Vec2> = (0..n).map(|i| Vec2::new(xs[i], ys[i])).collect();
        let mut u: Vec<Vec2> = (0..n).map(|i| Vec2::new(dy[i], dy[n + i])).collect();
        let outcome = filter.apply(&points, &[], p0, &mut u)?;
        for (i, v) in u.iter().enumerate() {
            dy[i] = v.x;
            dy[n + i] = v.y;
        }
        Ok(outcome)
    }
}

struct Reporter<'a> {
    sim: &'a Simulation,
    law: &'a ClosedLoop,
    system: &'a System<'a>,
    angles: &'a EdgeAngles,
    switching: &'a Switching,
    raw: Vec<f64>,
    alphahat: Vec<f64>,
    tally: Tally<'a>,
    runaway: f64,
}

/// The checks a continuous engine makes of state `y` at time `t` (after
/// every accepted step and at every output): an agent found on the target
/// by an evaluation, then the first agent whose `components` entries
/// (`y[q N + i]`, `q < components`) are not all finite or whose position
/// `(y[i], y[N + i])` is farther than `runaway` from the target at `p0`.
pub(crate) fn state_check(
    on_target: &Cell<Option<(f64, usize)>>,
    t: f64,
    n: usize,
    components: usize,
    p0: Vec2,
    runaway: f64,
    y: &[f64],
) -> Option<Divergence> {
    if let Some((when, agent)) = on_target.get() {
        return Some(Divergence::reached_target(when, agent));
    }
    first_bad_agent(
        t,
        n,
        p0,
        runaway,
        |i| Vec2::new(y[i], y[n + i]),
        |i| (0..components).all(|q| y[q * n + i].is_finite()),
    )
}

impl Reporter<'_> {
    fn check(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if self.system.halted.borrow().is_some() {
            return ControlFlow::Break(());
        }
        let n = self.law.agents();
        let p0 = self.sim.target().position(t);
        match state_check(self.system.on_target, t, n, 3, p0, self.runaway, y) {
            Some(d) => self.tally.diverge(d),
            None => ControlFlow::Continue(()),
        }
    }

    fn report(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.check(t, y)?;
        let n = self.law.agents();
        let (xs, rest) = y.split_at(n);
        let (ys, _) = rest.split_at(n);
        let p0 = self.sim.target().position(t);
        if let Err(OnTarget { agent }) = self.law.raw_alphahat(xs, ys, p0, &mut self.raw) {
            return self.tally.diverge(Divergence::reached_target(t, agent));
        }
        let angles = self.angles;
        ClosedLoop::track_all(&self.raw, |k| angles.alphahat(y, k), &mut self.alphahat);
        if let Some(f) = self.system.filter {
            let points: Vec<Vec2> = (0..n).map(|i| Vec2::new(xs[i], ys[i])).collect();
            f.borrow_mut().observe(t, &points);
        }
        let dynamics = self.system.dynamics.borrow();
        let view = StateView {
            t,
            target: p0,
            xs,
            ys,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: self.law.angle_error,
            active: dynamics.any_removed.then_some(&dynamics.present[..]),
            robot: None,
        };
        self.tally.record(&view)
    }

    /// Notes the closest pair at an accepted step's end `(t, y)` in the
    /// barrier's report (its programs were counted stage by stage).
    fn observe_safety(&self, t: f64, y: &[f64]) {
        if let Some(filter) = self.system.filter {
            let n = self.law.agents();
            let points: Vec<Vec2> = (0..n).map(|i| Vec2::new(y[i], y[n + i])).collect();
            filter.borrow_mut().observe(t, &points);
        }
    }
}

impl StepSink for Reporter<'_> {
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.report(t, y)
    }

    fn step(&mut self, t0: f64, t1: f64, y1: &[f64], dense: &mut dyn Dense) -> StepVerdict {
        if self.check(t1, y1).is_break() {
            return StepVerdict::Stop;
        }
        self.observe_safety(t1, y1);
        match self
            .switching
            .after_step(t0, t1, y1, dense, self.angles, self.system)
        {
            Some(t) => StepVerdict::Truncate(t),
            None => StepVerdict::Continue,
        }
    }
}

/// `(theta_i(0), alphahat_k(0), 2 pi n_k)`: see [`initial_angles`].
pub(crate) type InitialAngles = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The unwrapped angles of the initial positions and the branch offsets
/// `2 pi n_ij` that make `theta_j - theta_i + 2 pi n_ij` equal the local
/// reading `alphahat_ij(0)` in `[0, 2pi)`: what both continuous engines
/// start from.
pub(crate) fn initial_angles(
    law: &ClosedLoop,
    xs: &[f64],
    ys: &[f64],
    p0: Vec2,
) -> Result<InitialAngles, SimError> {
    let n = law.agents();
    let theta: Vec<f64> = (0..n)
        .map(|i| libm::atan2(ys[i] - p0.y, xs[i] - p0.x))
        .collect();
    let mut raw = vec![0.0; law.edges()];
    law.raw_alphahat(xs, ys, p0, &mut raw)
        .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        })?;
    let mut branch = vec![0.0; law.edges()];
    for i in 0..n {
        for k in law.offsets[i]..law.offsets[i + 1] {
            let j = law.measured[k];
            let diff = theta[j] - theta[i];
            branch[k] = TWO_PI * ((raw[k] - diff) / TWO_PI).round();
        }
    }
    Ok((theta, raw, branch))
}

/// The measuring agent of every edge.
pub(crate) fn edge_sources(law: &ClosedLoop) -> Vec<usize> {
    let mut src = vec![0; law.edges()];
    for i in 0..law.agents() {
        for s in &mut src[law.offsets[i]..law.offsets[i + 1]] {
            *s = i;
        }
    }
    src
}

/// The reference engine's rates at the simulation's initial positions taken
/// as the state at time `t`: `[u_x (N), u_y (N), theta' (N)]`. For the tests
/// that compare the engines evaluation by evaluation.
pub fn rates_at(sim: &Simulation, t: f64) -> Result<Vec<f64>, SimError> {
    let law = ClosedLoop::of(sim)?;
    let n = law.agents();
    let p0 = sim.target().position(t);
    let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let (theta, _, branch) = initial_angles(&law, &xs, &ys, p0)?;
    let mut y = Vec::with_capacity(3 * n);
    y.extend_from_slice(&xs);
    y.extend_from_slice(&ys);
    y.extend_from_slice(&theta);
    let angles = EdgeAngles {
        theta: 2 * n,
        src: edge_sources(&law),
        dst: law.measured.clone(),
        offset: branch.clone(),
    };
    let switching = Switching::new(
        law.angle_error,
        &law.spacing,
        &angles,
        &y,
        sim.config().duration,
    );
    let on_target = Cell::new(None);
    let dynamics = RefCell::new(Dynamics::new(n, law.edges()));
    let filter = safety_filter(sim);
    let system = System {
        law: &law,
        target: sim.target(),
        branch: &branch,
        switching: &switching,
        on_target: &on_target,
        sensors: None,
        dynamics: &dynamics,
        filter: filter.as_ref(),
        halted: &RefCell::new(None),
    };
    let mut dy = vec![0.0; 3 * n];
    system.rhs(t, &y, &mut dy);
    Ok(dy)
}

/// Runs the continuous closed loop with `integrator`, reporting to
/// `observer` at `t = 0`, every output interval and the end.
pub fn run(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let law = ClosedLoop::of(sim)?;
    let n = law.agents();
    let cfg = sim.config();
    let p0 = sim.target().position(0.0);
    let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let (theta, raw, branch) = initial_angles(&law, &xs, &ys, p0)?;
    let mut y = Vec::with_capacity(3 * n);
    y.extend_from_slice(&xs);
    y.extend_from_slice(&ys);
    y.extend_from_slice(&theta);
    let angles = EdgeAngles {
        theta: 2 * n,
        src: edge_sources(&law),
        dst: law.measured.clone(),
        offset: branch.clone(),
    };
    let switching = Switching::new(law.angle_error, &law.spacing, &angles, &y, cfg.duration);
    let on_target = Cell::new(None);
    let variants = sim.variants();
    let noise = variants.noise.filter(|n| !n.is_zero());
    let sensors = noise.map(|spec| {
        let mut s = Sensors::new(spec, &law.offsets);
        s.draw_all();
        RefCell::new(s)
    });
    let dynamics = RefCell::new(Dynamics::new(n, law.edges()));
    let filter = safety_filter(sim);
    let halted = RefCell::new(None);
    let system = System {
        law: &law,
        target: sim.target(),
        branch: &branch,
        switching: &switching,
        on_target: &on_target,
        sensors: sensors.as_ref(),
        dynamics: &dynamics,
        filter: filter.as_ref(),
        halted: &halted,
    };
    let knots = knots(sim, noise);
    let mut outcomes = Vec::new();
    let mut next_event = 0;
    let mut on_knot = |t: f64, _y: &[f64]| {
        if let (Some(s), Some(spec)) = (&sensors, noise) {
            let k = (t / spec.interval).round();
            if k >= 1.0 && k * spec.interval == t {
                s.borrow_mut().draw_all();
            }
        }
        while next_event < variants.events.len() && variants.events[next_event].t <= t {
            let e = variants.events[next_event];
            next_event += 1;
            let mut d = dynamics.borrow_mut();
            d.moving[e.agent] = false;
            if e.kind == EventKind::Remove {
                d.present[e.agent] = false;
                d.any_removed = true;
                drop_edges_of(&law, &angles.src, e.agent, &mut d.edge_active);
            }
            outcomes.push(EventOutcome {
                t: e.t,
                agent: e.agent,
                kind: e.kind,
                spanning_tree: remaining_spanning_tree(sim, &d.present, &d.edge_active),
            });
        }
    };
    let mut reporter = Reporter {
        sim,
        law: &law,
        system: &system,
        angles: &angles,
        switching: &switching,
        raw,
        alphahat: vec![0.0; law.edges()],
        tally: Tally::new(cfg.tolerance, observer),
        runaway: sim.runaway_distance(),
    };
    let outputs = output_times(cfg.duration, cfg.output_interval);
    let mut stats = SolverStats::default();
    let stopped = reporter.report(0.0, &y).is_break();
    let t = integrate_piecewise(
        sim,
        integrator,
        &system,
        &mut y,
        &outputs,
        &mut reporter,
        &mut stats,
        stopped,
        &knots,
        &mut on_knot,
    )?;
    if let Some(e) = halted.take() {
        return Err(e);
    }
    let chattering = switching.chattering();
    let t_end = reporter.tally.t_end(t, cfg.duration);
    let solver = SolverStats {
        switches: switching.switches(),
        ..stats
    };
    Ok(RunReport {
        chattering,
        events: outcomes,
        safety: filter.as_ref().map(|f| f.borrow().report()),
        ..reporter.tally.finish("continuous", t_end, solver)
    })
}

/// The instants the integrator stops at: every agent event and every
/// noise draw.
fn knots(sim: &Simulation, noise: Option<Noise>) -> Vec<f64> {
    let mut knots: Vec<f64> = sim.variants().events.iter().map(|e| e.t).collect();
    if let Some(spec) = noise {
        let draws = (sim.config().duration / spec.interval).floor() as u64;
        knots.extend((1..=draws).map(|k| k as f64 * spec.interval));
    }
    knots
}

/// The barrier certificate of a single-integrator simulation, if any.
fn safety_filter(sim: &Simulation) -> Option<RefCell<SafetyFilter>> {
    sim.variants()
        .safety
        .map(|s| RefCell::new(SafetyFilter::new(&s).per_stage()))
}

/// What the continuous engines' reporters share: where divergence is noted.
pub(crate) trait Diverges {
    /// The last recorded time.
    fn last_t(&self) -> f64;
    /// Records a divergence.
    fn diverge(&mut self, d: Divergence);
}

impl Diverges for Reporter<'_> {
    fn last_t(&self) -> f64 {
        self.tally.last_t
    }
    fn diverge(&mut self, d: Divergence) {
        let _ = self.tally.diverge(d);
    }
}

/// What a run reports when its integrator gave up at `at` (the step
/// budget, the smallest step; `reason` says which), its last record at
/// `last_t`.
pub(crate) fn integrator_gave_up(at: f64, reason: &str, last_t: f64) -> Divergence {
    Divergence {
        t: at.max(last_t),
        agent: None,
        reason: format!("the integrator gave up: {reason}"),
    }
}

/// Integrates piecewise between the target's velocity jumps, so no step
/// straddles a discontinuity of the right-hand side; an integrator failure
/// (step budget, smallest step) ends the run as a divergence at the time it
/// happened. Returns the time reached.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_piecewise<S: StepSink + Diverges>(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    system: &dyn OdeSystem,
    y: &mut Vec<f64>,
    outputs: &[f64],
    sink: &mut S,
    stats: &mut SolverStats,
    mut stopped: bool,
    extra_knots: &[f64],
    on_knot: &mut dyn FnMut(f64, &[f64]),
) -> Result<f64, SimError> {
    let cfg = sim.config();
    let mut knots = vec![0.0];
    knots.extend(sim.target().breakpoints(cfg.duration));
    knots.extend(
        extra_knots
            .iter()
            .copied()
            .filter(|&t| t > 0.0 && t < cfg.duration),
    );
    knots.sort_by(f64::total_cmp);
    knots.dedup();
    knots.push(cfg.duration);
    let mut t = 0.0;
    for w in knots.windows(2) {
        if stopped {
            break;
        }
        if w[0] > 0.0 {
            on_knot(w[0], y);
        }
        let end = match integrator.integrate(system, w[0], y, w[1], outputs, sink) {
            Ok(end) => end,
            Err(SimError::Integrator {
                t: at,
                reason,
                work,
            }) => {
                if let Some(w) = work {
                    stats.steps += w.accepted;
                    stats.rejected += w.rejected;
                    stats.rhs_evaluations += w.evaluations;
                }
                sink.diverge(integrator_gave_up(at, &reason, sink.last_t()));
                break;
            }
            Err(other) => return Err(other),
        };
        stats.steps += end.stats.accepted;
        stats.rejected += end.stats.rejected;
        stats.rhs_evaluations += end.stats.evaluations;
        *y = end.y;
        t = end.t;
        stopped = end.stopped;
    }
    Ok(t)
}
