//! Where a sampled reference engine takes each agent's command from.
//!
//! By default an engine evaluates the law itself ([`Simulation::run`]).
//! [`Simulation::run_with_source`] runs the same engine, with the same
//! records, stopping rules and metrics, but asks a [`CommandSource`] for
//! every agent's command at every sample: the engine builds agent i's
//! local measurements exactly as it would for its own law, hands them over
//! ([`Reading`]), and applies the answer as the agent's actuators would (the
//! local command rotated back to the global frame; a unicycle's `(v,
//! omega)` driven). A firmware in the loop is such a source (the
//! `formctl-hil` crate); this crate opens no port.
//!
//! Carried: the sampled mode, single integrators and unicycles (exact or
//! Euler stepping, a testbed's clipping and verdict, which stay the host's),
//! every `[controller]` variant (angle error, compensated hold, saturation:
//! the source runs them). Refused ([`uncovered`]): the continuous mode,
//! measurement noise, delayed or asynchronous sampling, agent events and
//! barrier certificates (the barrier couples every agent's command).

use super::closed_loop::ClosedLoop;
use super::run::Halt;
use super::{Divergence, Observer, RunReport, Simulation};
use crate::config::Mode;
use crate::error::SimError;
use formctl_core::{LocalFrame, LocalMeasurement, UnicycleCommand, Vec2};

/// A unicycle's heading and its law frame's direction in the global frame
/// (what its odometry would give): what the mapping to `(v, omega)` needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    /// `theta_i` (rad).
    pub theta: f64,
    /// Agent i's local frame (the ray from the target through its point).
    pub frame: LocalFrame,
}

/// What agent i measures at one sample, in its own local frame.
#[derive(Debug, Clone, Copy)]
pub struct Reading<'a> {
    /// The agent (0-based).
    pub agent: usize,
    /// The sample index `k`.
    pub step: u64,
    /// The sample time `t_k` (s).
    pub t: f64,
    /// `p_0^i` and `v_0^i`.
    pub measurement: LocalMeasurement,
    /// `p_j^i` of each neighbour, in the topology's edge order.
    pub neighbours: &'a [Vec2],
    /// Unicycles only.
    pub heading: Option<Heading>,
}

/// A source's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SourcedCommand {
    /// A single integrator's `u_i^i`, in its local frame.
    Local(Vec2),
    /// A unicycle's `(v, omega)` after its own limits.
    Unicycle(UnicycleCommand),
}

/// Gives each agent's command from its local measurements.
pub trait CommandSource {
    /// Agent `reading.agent`'s command at sample `reading.step`. An error
    /// (why, in words) stops the run at that sample: the report's
    /// divergence names the agent, the time and the reason.
    fn command(&mut self, reading: &Reading<'_>) -> Result<SourcedCommand, String>;

    /// Every agent's command at one sample (`readings` in agent order),
    /// one answer per reading. By default [`CommandSource::command`] in
    /// turn; a source may ask all its agents at once (a firmware per agent
    /// computes in parallel).
    fn commands(&mut self, readings: &[Reading<'_>]) -> Vec<Result<SourcedCommand, String>> {
        readings.iter().map(|r| self.command(r)).collect()
    }
}

/// Every agent's local measurements at one sample (positions through
/// `pos`, headings `theta` for unicycles), each edge's `alphahat` tracked
/// into `tracked`, handed to `source` at once; each agent's frame and
/// answer, or the first failure in agent order.
#[allow(clippy::too_many_arguments)]
pub(crate) fn ask_all<P: Fn(usize) -> Vec2>(
    source: &mut dyn CommandSource,
    law: &ClosedLoop,
    pos: P,
    (p0, v0): (Vec2, Vec2),
    t: f64,
    step: u64,
    theta: Option<&[f64]>,
    tracked: &mut [f64],
) -> Result<Vec<(LocalFrame, SourcedCommand)>, Halt> {
    let n = law.agents();
    let mut flat = Vec::with_capacity(law.edges());
    let mut taken = Vec::with_capacity(n);
    let mut scratch = Vec::new();
    for i in 0..n {
        taken.push(law.measure(i, &pos, p0, v0, &mut scratch, tracked)?);
        flat.extend_from_slice(&scratch);
    }
    // Edges are sorted by measuring agent: agent i's are offsets[i]..[i+1].
    let readings: Vec<Reading<'_>> = (0..n)
        .map(|i| Reading {
            agent: i,
            step,
            t,
            measurement: taken[i].1,
            neighbours: &flat[law.offsets[i]..law.offsets[i + 1]],
            heading: theta.map(|th| Heading {
                theta: th[i],
                frame: taken[i].0,
            }),
        })
        .collect();
    let answers = source.commands(&readings);
    answers
        .into_iter()
        .zip(taken)
        .enumerate()
        .map(|(i, (answer, (frame, _)))| {
            answer
                .map(|c| (frame, c))
                .map_err(|why| Halt::Source(failed(t, i, why)))
        })
        .collect()
}

/// What keeps a simulation from running with a command source (`None`
/// when it can), naming the scenario key.
pub fn uncovered(sim: &Simulation) -> Option<String> {
    let v = sim.variants();
    if !matches!(sim.config().mode, Mode::Sampled { .. }) {
        return Some("simulation.mode = \"continuous\" (only the sampled loop is carried)".into());
    }
    if v.noise.is_some_and(|n| !n.is_zero()) {
        return Some("[noise] (measurement noise is not carried)".into());
    }
    if !v.sampling.is_synchronous() {
        return Some(
            "simulation.delay / jitter / phases (only synchronous sampling is carried)".into(),
        );
    }
    if !v.events.is_empty() {
        return Some("[[events]] (agent events are not carried)".into());
    }
    if v.safety.is_some() {
        return Some(
            "[safety] barrier (it couples every agent's command; set safety.barrier = \"none\")"
                .into(),
        );
    }
    None
}

/// The divergence that ends a run when the source fails.
pub(crate) fn failed(t: f64, agent: usize, reason: String) -> Divergence {
    Divergence {
        t,
        agent: Some(agent + 1),
        reason: format!("command source: {reason}"),
    }
}

impl Simulation {
    /// Runs the sampled reference engine with every agent's command from
    /// `source` (see the module). Refused, naming the key, when the
    /// simulation is one [`uncovered`] lists.
    pub fn run_with_source(
        &self,
        source: &mut dyn CommandSource,
        observer: &mut dyn Observer,
    ) -> Result<RunReport, SimError> {
        let (Some(period), None) = (self.config().mode.period(), uncovered(self)) else {
            return Err(SimError::Unsupported {
                field: "simulation".into(),
                reason: format!(
                    "a command source cannot run {}",
                    uncovered(self).unwrap_or_default()
                ),
            });
        };
        if self.variants().robot.unicycle().is_some() {
            super::unicycle::run_sampled_from(self, period, Some(source), observer)
        } else {
            super::sampled::run_from(self, period, Some(source), observer)
        }
    }
}
