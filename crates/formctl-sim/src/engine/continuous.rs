//! The continuous-time closed loop \[control:local\] with \[eq:u_f\].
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

use super::closed_loop::{ClosedLoop, OnTarget};
use super::integrator::{Integrator, OdeSystem, StepSink};
use super::metrics::MetricsTracker;
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView, output_times};
use crate::error::SimError;
use crate::target::Target;
use formctl_core::{TWO_PI, Vec2};
use std::cell::Cell;
use std::ops::ControlFlow;

struct System<'a> {
    law: &'a ClosedLoop,
    target: &'a Target,
    /// `2 pi n_ij` per edge.
    branch: &'a [f64],
    /// Set when a right-hand-side evaluation found an agent exactly on the
    /// target; the next accepted step then ends the run.
    on_target: &'a Cell<Option<(f64, usize)>>,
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
        for i in 0..n {
            let track = |k: usize, raw: f64| {
                let j = self.law.measured[k];
                formctl_core::ContinuousAngle::track_near(raw, theta[j] - theta[i] + self.branch[k])
            };
            match self.law.command(i, xs, ys, p0, v0, track) {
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
    }
}

struct Reporter<'a> {
    sim: &'a Simulation,
    law: &'a ClosedLoop,
    branch: &'a [f64],
    raw: Vec<f64>,
    alphahat: Vec<f64>,
    metrics: MetricsTracker,
    observer: &'a mut dyn Observer,
    runaway: f64,
    on_target: &'a Cell<Option<(f64, usize)>>,
    divergence: Option<Divergence>,
    observer_stopped: bool,
    last_t: f64,
}

impl Reporter<'_> {
    fn check(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if let Some((when, agent)) = self.on_target.get() {
            self.divergence = Some(Divergence {
                t: when,
                agent: Some(agent + 1),
                reason: "reached the target (its local frame is undefined)".into(),
            });
            return ControlFlow::Break(());
        }
        let n = self.law.agents();
        let p0 = self.sim.target().position(t);
        for i in 0..n {
            let (x, yy, th) = (y[i], y[n + i], y[2 * n + i]);
            if !(x.is_finite() && yy.is_finite() && th.is_finite()) {
                self.divergence = Some(Divergence {
                    t,
                    agent: Some(i + 1),
                    reason: "the state became non-finite".into(),
                });
                return ControlFlow::Break(());
            }
            let d = (Vec2::new(x, yy) - p0).norm();
            if d > self.runaway {
                self.divergence = Some(Divergence {
                    t,
                    agent: Some(i + 1),
                    reason: format!(
                        "ran away: distance {d:.6e} to the target exceeds {:.6e}",
                        self.runaway
                    ),
                });
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }

    fn report(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if self.check(t, y).is_break() {
            return ControlFlow::Break(());
        }
        let n = self.law.agents();
        let (xs, rest) = y.split_at(n);
        let (ys, theta) = rest.split_at(n);
        let p0 = self.sim.target().position(t);
        if let Err(OnTarget { agent }) = self.law.raw_alphahat(xs, ys, p0, &mut self.raw) {
            self.divergence = Some(Divergence {
                t,
                agent: Some(agent + 1),
                reason: "reached the target (its local frame is undefined)".into(),
            });
            return ControlFlow::Break(());
        }
        let law = self.law;
        let branch = self.branch;
        ClosedLoop::track_all(
            &self.raw,
            |k| {
                let e = law.measured[k];
                let i = law.offsets.partition_point(|&o| o <= k) - 1;
                theta[e] - theta[i] + branch[k]
            },
            &mut self.alphahat,
        );
        let view = StateView {
            t,
            target: p0,
            xs,
            ys,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
        };
        self.metrics.update(&view);
        self.last_t = t;
        if self.observer.observe(&view).is_break() {
            self.observer_stopped = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

impl StepSink for Reporter<'_> {
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.report(t, y)
    }

    fn accepted(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.check(t, y)
    }
}

/// Runs the continuous closed loop with `integrator`, reporting to
/// `observer` at `t = 0`, every output interval and the end.
pub fn run(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let law = ClosedLoop::new(sim.problem());
    let n = law.agents();
    let cfg = sim.config();
    let p0 = sim.target().position(0.0);
    let mut y = vec![0.0; 3 * n];
    for (i, p) in sim.initial().iter().enumerate() {
        y[i] = p.x;
        y[n + i] = p.y;
        let r = *p - p0;
        y[2 * n + i] = r.y.atan2(r.x);
    }
    // n_ij: the branch offset that makes theta_j - theta_i + 2 pi n_ij equal
    // the local reading alphahat_ij(0) in [0, 2pi).
    let mut raw = vec![0.0; law.edges()];
    law.raw_alphahat(&y[..n], &y[n..2 * n], p0, &mut raw)
        .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        })?;
    let mut branch = vec![0.0; law.edges()];
    for i in 0..n {
        for k in law.offsets[i]..law.offsets[i + 1] {
            let j = law.measured[k];
            let diff = y[2 * n + j] - y[2 * n + i];
            branch[k] = TWO_PI * ((raw[k] - diff) / TWO_PI).round();
        }
    }
    let on_target = Cell::new(None);
    let system = System {
        law: &law,
        target: sim.target(),
        branch: &branch,
        on_target: &on_target,
    };
    let mut reporter = Reporter {
        sim,
        law: &law,
        branch: &branch,
        raw,
        alphahat: vec![0.0; law.edges()],
        metrics: MetricsTracker::new(cfg.tolerance),
        observer,
        runaway: sim.runaway_distance(),
        on_target: &on_target,
        divergence: None,
        observer_stopped: false,
        last_t: 0.0,
    };
    let mut stats = SolverStats::default();
    let outputs = output_times(cfg.duration, cfg.output_interval);
    let mut stopped = reporter.report(0.0, &y).is_break();
    // Integrate piecewise between the target's velocity jumps, so no step
    // straddles a discontinuity of the right-hand side.
    let mut knots = vec![0.0];
    knots.extend(sim.target().breakpoints(cfg.duration));
    knots.push(cfg.duration);
    let mut t = 0.0;
    for w in knots.windows(2) {
        if stopped {
            break;
        }
        let end = match integrator.integrate(&system, w[0], &y, w[1], &outputs, &mut reporter) {
            Ok(end) => end,
            Err(SimError::Integrator { t: at, reason }) => {
                // A state that blew up within one step makes the step size
                // collapse: report it as the divergence it is.
                reporter.divergence = Some(Divergence {
                    t: reporter.last_t.max(at),
                    agent: None,
                    reason: format!(
                        "the integrator failed after t = {}: {reason}",
                        reporter.last_t.max(at)
                    ),
                });
                break;
            }
            Err(other) => return Err(other),
        };
        stats.steps += end.stats.accepted;
        stats.rejected += end.stats.rejected;
        stats.rhs_evaluations += end.stats.evaluations;
        y = end.y;
        t = end.t;
        stopped = end.stopped;
    }
    if let Some(d) = &reporter.divergence {
        t = d.t;
    }
    Ok(RunReport {
        mode: "continuous",
        t_end: if reporter.divergence.is_some() || reporter.observer_stopped {
            t
        } else {
            cfg.duration
        },
        metrics: reporter.metrics.finish(),
        solver: stats,
        divergence: reporter.divergence,
        stopped_by_observer: reporter.observer_stopped,
    })
}
