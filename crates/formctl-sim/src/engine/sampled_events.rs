//! The sampled-data loop event by event: asynchronous and jittered
//! sampling, a computation delay, measurement noise and agents that stop or
//! leave (the reference engine's general sampled path).
//!
//! Every agent moves on a straight line between events, with the velocity
//! it last applied (an agent is at rest until its first command takes
//! effect). The events, in time order (at equal times: commands taking
//! effect, agent events, samples in agent order, then the record):
//!
//! * agent i **samples** at `phi_i + k h + j_ik` (`j_ik` its jitter): it
//!   measures what its sensors report at that instant (noisy if asked) and
//!   computes its command, which takes effect at once, or `delay` later;
//! * a **command takes effect**: the agent's velocity changes;
//! * an agent **stops** (velocity zero, no more samples, still measured) or
//!   **leaves** (no longer measured: the edges to and from it drop out);
//! * a state is **recorded** every `record_every` periods and at the end.
//!
//! Positions are kept as `p_i(t_ref) + (t - t_ref) v_i` from each agent's
//! last velocity change, so an event costs what the agents involved cost.
//! With every phase 0, no jitter, no delay, no noise and no events this is
//! the synchronous zero-order hold exactly: the same instants, the same
//! arithmetic (`p + (t_{k+1} - t_k) u`), the same bits (a test holds it).

use super::closed_loop::{ClosedLoop, OnTarget};
use super::metrics::MetricsTracker;
use super::noise::Sensors;
use super::{Divergence, EventOutcome, Observer, RunReport, Simulation, SolverStats, StateView};
use crate::error::SimError;
use crate::topology::{Edge, Topology};
use crate::variants::EventKind;
use formctl_core::{ContinuousAngle, Vec2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};

/// What happens at an instant, in the order it is processed at equal times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum What {
    Apply,
    AgentEvent(usize),
    Sample,
    Record,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Event {
    t: f64,
    what: What,
    agent: usize,
}

impl Eq for Event {}

impl Ord for Event {
    fn cmp(&self, o: &Self) -> Ordering {
        // A min-heap on (t, what, agent).
        o.t.total_cmp(&self.t)
            .then_with(|| o.what.cmp(&self.what))
            .then_with(|| o.agent.cmp(&self.agent))
    }
}

impl PartialOrd for Event {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// One agent's motion and its sampler.
#[derive(Debug, Clone)]
struct Agent {
    x: f64,
    y: f64,
    t_ref: f64,
    vx: f64,
    vy: f64,
    /// Commands waiting to take effect (time, velocity).
    pending: VecDeque<(f64, f64, f64)>,
    /// Samples taken (the next is number `k`).
    k: u64,
    phase: f64,
    jitter: ChaCha8Rng,
    last_sample: f64,
    moving: bool,
    present: bool,
}

impl Agent {
    #[inline]
    fn at(&self, t: f64) -> Vec2 {
        let dt = t - self.t_ref;
        Vec2::new(self.x + dt * self.vx, self.y + dt * self.vy)
    }

    /// The time of the next sample, number `k`: `phi_i + k h`, moved by
    /// this agent's next jitter draw, a `fraction` of `h` (never before 0).
    fn next_sample_time(&mut self, h: f64, fraction: f64) -> f64 {
        let base = self.phase + self.k as f64 * h;
        if fraction > 0.0 {
            let u: f64 = self.jitter.random();
            (base + (u - 0.5) * fraction * h).max(0.0)
        } else {
            base
        }
    }

    /// Moves the reference point to `t` (before a change of velocity).
    fn rebase(&mut self, t: f64) {
        if t != self.t_ref {
            let dt = t - self.t_ref;
            self.x += dt * self.vx;
            self.y += dt * self.vy;
            self.t_ref = t;
        }
    }
}

/// Runs the sampled loop event by event (see the module notes).
pub fn run(sim: &Simulation, h: f64, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
    let duration = sim.config().duration;
    let mut state = EventLoop::new(sim, h)?;
    let mut heap = state.schedule();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;
    let mut last_t = f64::NEG_INFINITY;
    while let Some(ev) = heap.pop() {
        let t = ev.t;
        if t > duration {
            break;
        }
        if t != last_t {
            last_t = t;
            state.stats.steps += 1;
        }
        t_end = t;
        let step = match ev.what {
            What::Apply => {
                state.apply(ev.agent, t);
                Ok(())
            }
            What::AgentEvent(m) => {
                state.agent_event(m, t);
                Ok(())
            }
            What::Sample => state.sample(ev.agent, t, &mut heap),
            What::Record => state.record(t, observer),
        };
        match step {
            Ok(()) => {}
            Err(Stop::Diverged(d)) => {
                divergence = Some(d);
                break;
            }
            Err(Stop::Observer) => {
                observer_stopped = true;
                break;
            }
        }
    }
    if let Some(d) = &divergence {
        t_end = d.t;
    }
    Ok(RunReport {
        robot: None,
        safety: None,
        mode: "sampled",
        engine: "reference",
        t_end,
        metrics: state.metrics.finish(),
        solver: state.stats,
        divergence,
        stopped_by_observer: observer_stopped,
        chattering: None,
        events: state.outcomes,
    })
}

/// Why the loop ends before the duration.
enum Stop {
    Diverged(Divergence),
    Observer,
}

/// The loop's state between events: the agents, what they measure, and
/// what the run reports.
struct EventLoop<'a> {
    sim: &'a Simulation,
    law: ClosedLoop,
    h: f64,
    agents: Vec<Agent>,
    sensors: Option<Sensors>,
    /// The measuring agent of each edge.
    src: Vec<usize>,
    /// The edges still measured (both ends present).
    edge_active: Vec<bool>,
    /// The agents still present.
    active: Vec<bool>,
    /// The exact continuous alphahat per edge (recorded).
    exact: Vec<f64>,
    /// Each agent's own tracked reading, what its law uses (the same as
    /// `exact` without noise).
    own: Vec<f64>,
    runaway: f64,
    /// The recorded positions.
    xs: Vec<f64>,
    ys: Vec<f64>,
    metrics: MetricsTracker,
    stats: SolverStats,
    outcomes: Vec<EventOutcome>,
}

impl<'a> EventLoop<'a> {
    /// The agents at their starts, at rest, each with its phase and its
    /// jitter stream; the angles measured at the start.
    fn new(sim: &'a Simulation, h: f64) -> Result<Self, SimError> {
        let variants = sim.variants();
        let law = ClosedLoop::of(sim)?;
        let n = law.agents();
        let seed = variants.sampling.seed;
        let phases = variants.phases(n, h);
        let agents: Vec<Agent> = sim
            .initial()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i as u64);
                Agent {
                    x: p.x,
                    y: p.y,
                    t_ref: 0.0,
                    vx: 0.0,
                    vy: 0.0,
                    pending: VecDeque::new(),
                    k: 0,
                    phase: phases[i],
                    jitter: rng,
                    last_sample: f64::NEG_INFINITY,
                    moving: true,
                    present: true,
                }
            })
            .collect();
        let sensors = variants
            .noise
            .filter(|n| !n.is_zero())
            .map(|spec| Sensors::new(spec, &law.offsets));
        let mut exact = vec![0.0; law.edges()];
        law.raw_alphahat(
            &agents.iter().map(|a| a.x).collect::<Vec<_>>(),
            &agents.iter().map(|a| a.y).collect::<Vec<_>>(),
            sim.target().position(0.0),
            &mut exact,
        )
        .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        })?;
        Ok(EventLoop {
            sim,
            src: super::continuous::edge_sources(&law),
            edge_active: vec![true; law.edges()],
            active: vec![true; n],
            own: exact.clone(),
            exact,
            runaway: sim.runaway_distance(),
            xs: vec![0.0; n],
            ys: vec![0.0; n],
            metrics: MetricsTracker::new(sim.config().tolerance),
            stats: SolverStats::default(),
            outcomes: Vec::new(),
            law,
            h,
            agents,
            sensors,
        })
    }

    /// The first events: every agent's first sample, the agent events, a
    /// record every `record_every` periods and one at the end.
    fn schedule(&mut self) -> BinaryHeap<Event> {
        let cfg = self.sim.config();
        let (h, duration, jitter) = (self.h, cfg.duration, self.sim.variants().sampling.jitter);
        let mut heap = BinaryHeap::new();
        for (i, a) in self.agents.iter_mut().enumerate() {
            let t = a.next_sample_time(h, jitter);
            if t <= duration {
                heap.push(Event {
                    t,
                    what: What::Sample,
                    agent: i,
                });
            }
        }
        for (m, e) in self.sim.variants().events.iter().enumerate() {
            heap.push(Event {
                t: e.t,
                what: What::AgentEvent(m),
                agent: e.agent,
            });
        }
        let record_step = cfg.record_every() as f64 * h;
        let records = (duration / record_step * (1.0 + 1e-12)).floor() as u64;
        for r in 0..=records {
            let t = ((r as f64) * cfg.record_every() as f64) * h;
            if t < duration {
                heap.push(Event {
                    t: (r * cfg.record_every()) as f64 * h,
                    what: What::Record,
                    agent: 0,
                });
            }
        }
        heap.push(Event {
            t: duration,
            what: What::Record,
            agent: 0,
        });
        heap
    }

    /// Agent `i`'s oldest pending command takes effect at `t`.
    fn apply(&mut self, i: usize, t: f64) {
        let a = &mut self.agents[i];
        if let Some(&(_, vx, vy)) = a.pending.front() {
            a.pending.pop_front();
            if a.moving && a.present {
                a.rebase(t);
                a.vx = vx;
                a.vy = vy;
            }
        }
    }

    /// Agent event `m` at `t`: its agent stops, or leaves with its edges.
    fn agent_event(&mut self, m: usize, t: f64) {
        let e = self.sim.variants().events[m];
        let a = &mut self.agents[e.agent];
        a.rebase(t);
        a.vx = 0.0;
        a.vy = 0.0;
        a.pending.clear();
        a.moving = false;
        if e.kind == EventKind::Remove {
            a.present = false;
            self.active[e.agent] = false;
            drop_edges_of(&self.law, &self.src, e.agent, &mut self.edge_active);
        }
        self.outcomes.push(EventOutcome {
            t,
            agent: e.agent,
            kind: e.kind,
            spanning_tree: remaining_spanning_tree(self.sim, &self.active, &self.edge_active),
        });
    }

    /// Agent `i` samples at `t`: it checks its own position as the hold
    /// check does, measures (noisy if asked), computes its command, which
    /// takes effect now or `delay` later, and schedules its next sample.
    fn sample(&mut self, i: usize, t: f64, heap: &mut BinaryHeap<Event>) -> Result<(), Stop> {
        if !(self.agents[i].moving && self.agents[i].present) {
            return Ok(());
        }
        self.agents[i].rebase(t);
        let me = Vec2::new(self.agents[i].x, self.agents[i].y);
        let p0 = self.sim.target().position(t);
        let d = (me - p0).norm();
        if let Some(d) = Divergence::of_distance(t, i, d, self.runaway) {
            return Err(Stop::Diverged(d));
        }
        let v0 = self.sim.target().velocity(t);
        if let Some(s) = self.sensors.as_mut() {
            s.draw(i);
        }
        let draws = self.sensors.as_ref().map(|s| s.of(i));
        let agents = &self.agents;
        let pos = |j: usize| agents[j].at(t);
        let (own, exact, law) = (&mut self.own, &mut self.exact, &self.law);
        let u = law.command_with(
            i,
            pos,
            p0,
            v0,
            draws.as_ref(),
            Some(&self.edge_active),
            |k, raw, exact_raw| {
                own[k] = ContinuousAngle::track_near(raw, own[k]);
                exact[k] = ContinuousAngle::track_near(exact_raw, exact[k]);
                law.angle_error.from_reading(raw, own[k], law.spacing[k])
            },
        );
        let u = u.map_err(|OnTarget { agent }| {
            Stop::Diverged(Divergence {
                t,
                agent: Some(agent + 1),
                reason: "landed on the target (its local frame is undefined)".into(),
            })
        })?;
        self.stats.rhs_evaluations += 1;
        let sampling = &self.sim.variants().sampling;
        let a = &mut self.agents[i];
        a.last_sample = t;
        if sampling.delay == 0.0 {
            a.vx = u.x;
            a.vy = u.y;
        } else {
            a.pending.push_back((t + sampling.delay, u.x, u.y));
            heap.push(Event {
                t: t + sampling.delay,
                what: What::Apply,
                agent: i,
            });
        }
        a.k += 1;
        let next = a.next_sample_time(self.h, sampling.jitter);
        if next <= self.sim.config().duration {
            heap.push(Event {
                t: next,
                what: What::Sample,
                agent: i,
            });
        }
        Ok(())
    }

    /// The record at `t`: every position checked, the angles of the edges
    /// not sampled now brought to `t`, the metrics updated and the state
    /// shown to the observer.
    fn record(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), Stop> {
        let p0 = self.sim.target().position(t);
        for (i, a) in self.agents.iter().enumerate() {
            let p = a.at(t);
            self.xs[i] = p.x;
            self.ys[i] = p.y;
            if a.present
                && let Some(d) = Divergence::of_distance(t, i, (p - p0).norm(), self.runaway)
            {
                return Err(Stop::Diverged(d));
            }
        }
        self.track_unsampled_edges(t, p0);
        let view = StateView {
            t,
            target: p0,
            xs: &self.xs,
            ys: &self.ys,
            alphahat: &self.exact,
            problem: self.sim.problem(),
            angle_error: self.law.angle_error,
            active: if self.active.iter().all(|&a| a) {
                None
            } else {
                Some(&self.active)
            },
            robot: None,
        };
        self.metrics.update(&view);
        if observer.observe(&view).is_break() {
            return Err(Stop::Observer);
        }
        Ok(())
    }

    /// Edges whose measuring agent did not sample at `t`: the exact angle
    /// at this instant (of the recorded positions), tracked on.
    fn track_unsampled_edges(&mut self, t: f64, p0: Vec2) {
        let (xs, ys, src) = (&self.xs, &self.ys, &self.src);
        for k in 0..self.law.edges() {
            if !self.edge_active[k] || self.agents[src[k]].last_sample == t {
                continue;
            }
            let (pi, pj) = (
                Vec2::new(xs[src[k]], ys[src[k]]),
                Vec2::new(xs[self.law.measured[k]], ys[self.law.measured[k]]),
            );
            if let Ok(frame) = formctl_core::LocalFrame::of_agent(pi, p0) {
                let raw = formctl_core::alphahat(
                    frame.measure_point(pi, p0),
                    frame.measure_point(pi, pj),
                );
                self.exact[k] = ContinuousAngle::track_near(raw, self.exact[k]);
            }
        }
    }
}

/// Drops the edges to and from `agent` (it left): `src` the measuring agent
/// of each edge.
pub(crate) fn drop_edges_of(
    law: &ClosedLoop,
    src: &[usize],
    agent: usize,
    edge_active: &mut [bool],
) {
    for k in 0..law.edges() {
        if src[k] == agent || law.measured[k] == agent {
            edge_active[k] = false;
        }
    }
}

/// Whether the agents still present, with the edges between them, contain a
/// directed spanning tree.
pub(crate) fn remaining_spanning_tree(
    sim: &Simulation,
    active: &[bool],
    edge_active: &[bool],
) -> bool {
    let index: Vec<Option<usize>> = {
        let mut next = 0;
        active
            .iter()
            .map(|&a| {
                a.then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect()
    };
    let count = active.iter().filter(|&&a| a).count();
    if count < 2 {
        return count == 1;
    }
    let edges = sim
        .problem()
        .topology()
        .edges()
        .iter()
        .zip(edge_active)
        .filter(|(_, a)| **a)
        .filter_map(|(e, _)| {
            Some(Edge {
                i: index[e.i]?,
                j: index[e.j]?,
                weight: e.weight,
            })
        });
    Topology::new(count, edges).is_ok_and(|t| t.spanning_tree().exists)
}
