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
    let variants = sim.variants();
    let law = ClosedLoop::new(
        sim.problem(),
        &variants.law,
        variants
            .law
            .radii_squared(sim.problem(), &sim.config().mode)?,
    );
    let mode = law.angle_error;
    let n = law.agents();
    let cfg = sim.config();
    let duration = cfg.duration;
    let sampling = &variants.sampling;
    let delay = sampling.delay;
    let jitter = sampling.jitter;
    let phases = variants.phases(n, h);
    let mut agents: Vec<Agent> = sim
        .initial()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut rng = ChaCha8Rng::seed_from_u64(sampling.seed);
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
    let mut sensors = variants
        .noise
        .filter(|n| !n.is_zero())
        .map(|spec| Sensors::new(spec, &law.offsets));
    let src = super::continuous::edge_sources(&law);
    let mut edge_active = vec![true; law.edges()];
    let mut active = vec![true; n];
    // The exact continuous alphahat per edge (recorded), and each agent's
    // own tracked reading (what its law uses; the same without noise).
    let p0 = sim.target().position(0.0);
    let mut exact = vec![0.0; law.edges()];
    law.raw_alphahat(
        &agents.iter().map(|a| a.x).collect::<Vec<_>>(),
        &agents.iter().map(|a| a.y).collect::<Vec<_>>(),
        p0,
        &mut exact,
    )
    .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
        agent: agent + 1,
        distance: 0.0,
    })?;
    let mut own = exact.clone();
    let runaway = sim.runaway_distance();
    let record_step = cfg.record_every() as f64 * h;
    let records = (duration / record_step * (1.0 + 1e-12)).floor() as u64;

    let sample_time = |a: &mut Agent| -> f64 {
        let base = a.phase + a.k as f64 * h;
        if jitter > 0.0 {
            let u: f64 = a.jitter.random();
            (base + (u - 0.5) * jitter * h).max(0.0)
        } else {
            base
        }
    };
    let mut heap = BinaryHeap::new();
    for (i, a) in agents.iter_mut().enumerate() {
        let t = sample_time(a);
        if t <= duration {
            heap.push(Event {
                t,
                what: What::Sample,
                agent: i,
            });
        }
    }
    for (m, e) in variants.events.iter().enumerate() {
        heap.push(Event {
            t: e.t,
            what: What::AgentEvent(m),
            agent: e.agent,
        });
    }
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

    let mut metrics = MetricsTracker::new(cfg.tolerance);
    let mut stats = SolverStats::default();
    let mut outcomes = Vec::new();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;
    let mut last_t = f64::NEG_INFINITY;
    let mut xs = vec![0.0; n];
    let mut ys = vec![0.0; n];

    while let Some(ev) = heap.pop() {
        let t = ev.t;
        if t > duration {
            break;
        }
        if t != last_t {
            last_t = t;
            stats.steps += 1;
        }
        t_end = t;
        match ev.what {
            What::Apply => {
                let a = &mut agents[ev.agent];
                if let Some(&(_, vx, vy)) = a.pending.front() {
                    a.pending.pop_front();
                    if a.moving && a.present {
                        a.rebase(t);
                        a.vx = vx;
                        a.vy = vy;
                    }
                }
            }
            What::AgentEvent(m) => {
                let e = variants.events[m];
                let a = &mut agents[e.agent];
                a.rebase(t);
                a.vx = 0.0;
                a.vy = 0.0;
                a.pending.clear();
                a.moving = false;
                if e.kind == EventKind::Remove {
                    a.present = false;
                    active[e.agent] = false;
                    for k in 0..law.edges() {
                        if src[k] == e.agent || law.measured[k] == e.agent {
                            edge_active[k] = false;
                        }
                    }
                }
                outcomes.push(EventOutcome {
                    t,
                    agent: e.agent,
                    kind: e.kind,
                    spanning_tree: remaining_spanning_tree(sim, &active, &edge_active),
                });
            }
            What::Sample => {
                let i = ev.agent;
                if !(agents[i].moving && agents[i].present) {
                    continue;
                }
                // The agent's own position at t: check it as the hold check.
                agents[i].rebase(t);
                let me = Vec2::new(agents[i].x, agents[i].y);
                let p0 = sim.target().position(t);
                let d = (me - p0).norm();
                if !d.is_finite() || d > runaway {
                    divergence = Some(Divergence {
                        t,
                        agent: Some(i + 1),
                        reason: if d.is_finite() {
                            format!(
                                "ran away: distance {d:.6e} to the target exceeds {runaway:.6e}"
                            )
                        } else {
                            "the state became non-finite".into()
                        },
                    });
                    break;
                }
                let v0 = sim.target().velocity(t);
                if let Some(s) = sensors.as_mut() {
                    s.draw(i);
                }
                let draws = sensors.as_ref().map(|s| s.of(i));
                let agents_ref = &agents;
                let pos = |j: usize| agents_ref[j].at(t);
                let (own_ref, exact_ref) = (&mut own, &mut exact);
                let u = law.command_with(
                    i,
                    pos,
                    p0,
                    v0,
                    draws.as_ref(),
                    Some(&edge_active),
                    |k, raw, exact_raw| {
                        own_ref[k] = ContinuousAngle::track_near(raw, own_ref[k]);
                        exact_ref[k] = ContinuousAngle::track_near(exact_raw, exact_ref[k]);
                        mode.from_reading(raw, own_ref[k], law.spacing[k])
                    },
                );
                let u = match u {
                    Ok(u) => u,
                    Err(OnTarget { agent }) => {
                        divergence = Some(Divergence {
                            t,
                            agent: Some(agent + 1),
                            reason: "landed on the target (its local frame is undefined)".into(),
                        });
                        break;
                    }
                };
                stats.rhs_evaluations += 1;
                let a = &mut agents[i];
                a.last_sample = t;
                if delay == 0.0 {
                    a.vx = u.x;
                    a.vy = u.y;
                } else {
                    a.pending.push_back((t + delay, u.x, u.y));
                    heap.push(Event {
                        t: t + delay,
                        what: What::Apply,
                        agent: i,
                    });
                }
                a.k += 1;
                let next = sample_time(a);
                if next <= duration {
                    heap.push(Event {
                        t: next,
                        what: What::Sample,
                        agent: i,
                    });
                }
            }
            What::Record => {
                let p0 = sim.target().position(t);
                for (i, a) in agents.iter().enumerate() {
                    let p = a.at(t);
                    xs[i] = p.x;
                    ys[i] = p.y;
                    if a.present {
                        let d = (p - p0).norm();
                        if !d.is_finite() || d > runaway {
                            divergence = Some(Divergence {
                                t,
                                agent: Some(i + 1),
                                reason: if d.is_finite() {
                                    format!(
                                        "ran away: distance {d:.6e} to the target exceeds {runaway:.6e}"
                                    )
                                } else {
                                    "the state became non-finite".into()
                                },
                            });
                            break;
                        }
                    }
                }
                if divergence.is_some() {
                    break;
                }
                // Edges whose measuring agent did not sample now: the exact
                // angle at this instant, tracked on.
                for k in 0..law.edges() {
                    if !edge_active[k] || agents[src[k]].last_sample == t {
                        continue;
                    }
                    let (pi, pj) = (
                        Vec2::new(xs[src[k]], ys[src[k]]),
                        Vec2::new(xs[law.measured[k]], ys[law.measured[k]]),
                    );
                    if let Ok(frame) = formctl_core::LocalFrame::of_agent(pi, p0) {
                        let raw = formctl_core::alphahat(
                            frame.measure_point(pi, p0),
                            frame.measure_point(pi, pj),
                        );
                        exact[k] = ContinuousAngle::track_near(raw, exact[k]);
                    }
                }
                let view = StateView {
                    t,
                    target: p0,
                    xs: &xs,
                    ys: &ys,
                    alphahat: &exact,
                    problem: sim.problem(),
                    angle_error: mode,
                    active: if active.iter().all(|&a| a) {
                        None
                    } else {
                        Some(&active)
                    },
                    robot: None,
                };
                metrics.update(&view);
                if observer.observe(&view).is_break() {
                    observer_stopped = true;
                    break;
                }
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
        metrics: metrics.finish(),
        solver: stats,
        divergence,
        stopped_by_observer: observer_stopped,
        chattering: None,
        events: outcomes,
    })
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
