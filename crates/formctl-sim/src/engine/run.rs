//! What every reference engine does around its law: the sampled schedule,
//! the sampled loop, the checks after a step, the observer and metrics, and
//! how a run's report is assembled. One copy, so that the single-integrator
//! and the unicycle engines stop, record and report alike.

use super::closed_loop::OnTarget;
use super::metrics::MetricsTracker;
use super::safety::NonFiniteRow;
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView};
use crate::error::SimError;
use formctl_core::Vec2;
use std::ops::ControlFlow;

/// The sampling instants of a sampled run: `t_k = k h` for `k = 0..=last`,
/// the last one the duration itself when the run keeps a shortened last
/// interval (the reference's default), or the last whole period when it
/// takes whole periods only (a testbed's steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Schedule {
    h: f64,
    end: f64,
    last: u64,
}

impl Schedule {
    /// The schedule of `duration` in periods `h`.
    pub fn new(duration: f64, h: f64, whole_periods: bool) -> Self {
        let full = (duration / h * (1.0 + 1e-12)).floor() as u64;
        let partial = duration - full as f64 * h > 1e-9 * h;
        if partial && !whole_periods {
            Schedule {
                h,
                end: duration,
                last: full + 1,
            }
        } else {
            Schedule {
                h,
                end: if partial { full as f64 * h } else { duration },
                last: full,
            }
        }
    }

    /// The index of the last instant (the number of holds).
    pub fn last(&self) -> u64 {
        self.last
    }

    /// `t_k`: `k h`, except that the last instant is the schedule's end.
    pub fn time_of(&self, k: u64) -> f64 {
        if k >= self.last {
            self.end
        } else {
            k as f64 * self.h
        }
    }
}

/// The metrics, the observer and how a run ended, as every engine keeps
/// them.
pub(crate) struct Tally<'a> {
    pub metrics: MetricsTracker,
    pub observer: &'a mut dyn Observer,
    pub divergence: Option<Divergence>,
    pub observer_stopped: bool,
    pub last_t: f64,
}

impl<'a> Tally<'a> {
    pub fn new(tolerance: f64, observer: &'a mut dyn Observer) -> Self {
        Tally {
            metrics: MetricsTracker::new(tolerance),
            observer,
            divergence: None,
            observer_stopped: false,
            last_t: 0.0,
        }
    }

    /// Hands a recorded state to the metrics and the observer.
    pub fn record(&mut self, view: &StateView<'_>) -> ControlFlow<()> {
        self.metrics.update(view);
        self.last_t = view.t;
        if self.observer.observe(view).is_break() {
            self.observer_stopped = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    /// Ends the run on `d`.
    pub fn diverge(&mut self, d: Divergence) -> ControlFlow<()> {
        self.divergence = Some(d);
        ControlFlow::Break(())
    }

    /// The time the run reached: the divergence's, the time `t` where the
    /// observer stopped it, or the planned `end`.
    pub fn t_end(&self, t: f64, end: f64) -> f64 {
        match &self.divergence {
            Some(d) => d.t,
            None if self.observer_stopped => t,
            None => end,
        }
    }

    /// The report of a run of the reference engine in `mode` that reached
    /// `t_end`; chattering, events, robot and safety left empty.
    pub fn finish(self, mode: &'static str, t_end: f64, solver: SolverStats) -> RunReport {
        RunReport {
            mode,
            engine: "reference",
            t_end,
            metrics: self.metrics.finish(),
            solver,
            divergence: self.divergence,
            stopped_by_observer: self.observer_stopped,
            chattering: None,
            events: Vec::new(),
            robot: None,
            safety: None,
        }
    }
}

/// The first agent whose state is not finite (`finite(i)` false) or whose
/// distance to the target `p0` (from `position(i)`) exceeds `runaway`, at
/// time `t`.
pub(crate) fn first_bad_agent(
    t: f64,
    n: usize,
    p0: Vec2,
    runaway: f64,
    position: impl Fn(usize) -> Vec2,
    finite: impl Fn(usize) -> bool,
) -> Option<Divergence> {
    (0..n).find_map(|i| {
        if !finite(i) {
            return Some(Divergence::non_finite(t, i));
        }
        let d = (position(i) - p0).norm();
        Divergence::of_distance(t, i, d, runaway)
    })
}

/// Why a sample could not give commands.
#[derive(Debug)]
pub(crate) enum Halt {
    /// An agent on the target: the run diverged there.
    OnTarget(OnTarget),
    /// The barrier's program had a non-finite row: the run's error.
    Barrier(NonFiniteRow),
    /// The command source failed ([`super::source`]).
    Source(Divergence),
}

impl From<OnTarget> for Halt {
    fn from(e: OnTarget) -> Self {
        Halt::OnTarget(e)
    }
}

impl From<NonFiniteRow> for Halt {
    fn from(e: NonFiniteRow) -> Self {
        Halt::Barrier(e)
    }
}

/// One sampled closed loop as [`run_sampled`] drives it.
pub(crate) trait Sampler {
    /// Samples at `t` (target at `p0`, moving with `v0`): every agent
    /// measures and computes the command it holds. `held` is false for the
    /// run's last sample, which only records (its barrier program is not
    /// counted: no step follows it).
    fn sample(&mut self, t: f64, p0: Vec2, v0: Vec2, held: bool) -> Result<(), Halt>;
    /// The sampled state as the observer sees it.
    fn view(&self, t: f64, p0: Vec2) -> StateView<'_>;
    /// Holds the commands over `[t, t + dt]`; the first bad agent at
    /// `t + dt` (target then at `p_next`), if any.
    fn hold(&mut self, t: f64, dt: f64, p_next: Vec2) -> Option<Divergence>;
}

/// Runs a sampled loop on `schedule`: sample, record every
/// `record_every` samples and at the end, hold, check; stops on the target,
/// a bad agent or the observer. Returns the report (mode `"sampled"`, the
/// reference engine), for the engine to add what it knows besides.
pub(crate) fn run_sampled(
    sim: &Simulation,
    schedule: Schedule,
    sampler: &mut dyn Sampler,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let cfg = sim.config();
    let record_every = cfg.record_every();
    let last = schedule.last();
    let mut tally = Tally::new(cfg.tolerance, observer);
    let mut stats = SolverStats::default();
    let mut t = 0.0;
    for k in 0..=last {
        t = schedule.time_of(k);
        let p0 = sim.target().position(t);
        match sampler.sample(t, p0, sim.target().velocity(t), k != last) {
            Ok(()) => {}
            Err(Halt::OnTarget(OnTarget { agent })) => {
                let _ = tally.diverge(Divergence {
                    t,
                    agent: Some(agent + 1),
                    reason: "landed on the target (its local frame is undefined)".into(),
                });
                break;
            }
            Err(Halt::Barrier(row)) => return Err(row.at(t)),
            Err(Halt::Source(d)) => {
                let _ = tally.diverge(d);
                break;
            }
        }
        stats.rhs_evaluations += 1;
        if (k % record_every == 0 || k == last) && tally.record(&sampler.view(t, p0)).is_break() {
            break;
        }
        if k == last {
            break;
        }
        let dt = schedule.time_of(k + 1) - t;
        let bad = sampler.hold(t, dt, sim.target().position(t + dt));
        stats.steps += 1;
        if let Some(d) = bad {
            let _ = tally.diverge(d);
            break;
        }
    }
    let t_end = tally.t_end(t, schedule.time_of(last));
    Ok(tally.finish("sampled", t_end, stats))
}
