//! `formctl ros2 node`: the formation law as a ROS 2 node over DDS
//! (ros2-client on RustDDS, no ROS installation).
//!
//! Each step it hands the latest poses to the engine's own sampled law
//! ([`formctl_sim::engine::step::SampledStep`], the code `formctl run`
//! steps) and publishes one command per robot. With `lockstep`, step k is
//! computed once every listened-to robot's pose stamped `k h` is held;
//! otherwise the node steps on its own clock at `1/h`, stopping robots
//! whose poses went stale. SIGINT and SIGTERM publish a zero command to
//! every robot before the node exits.

mod dds;
mod recording;

pub(crate) use dds::{advertise, subscribe, topic_name};
pub use dds::{command_qos, pose_qos, twist_of};

use crate::intake::{Filed, Intake};
use crate::msg::Time;
use crate::run_mcap::errors_message;
use crate::topics::NodePlan;
use dds::{Dds, dds_err};
use formctl_core::Vec2;
use formctl_io::scenario::Scenario;
use formctl_io::scenario::ros2::TargetSource;
use formctl_sim::Simulation;
use formctl_sim::engine::step::{Command, SampledStep};
use recording::NodeRecording;
use rustdds::mio1::{Events, Poll, Token};
use std::io::{IsTerminal, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How the node runs.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// The DDS domain (`None`: the scenario's, else `ROS_DOMAIN_ID`, else 0).
    pub domain: Option<u16>,
    /// Run for this one robot (its namespace) alone.
    pub robot: Option<String>,
    /// Step on stamps, not on the clock.
    pub lockstep: bool,
    /// Record poses, commands and errors here.
    pub record: Option<std::path::PathBuf>,
    /// Stop after this many steps.
    pub steps: Option<u64>,
    /// Stop after this node time (s).
    pub duration: Option<f64>,
    /// No status line.
    pub quiet: bool,
}

/// What a node's run did.
#[derive(Debug, Clone, Default)]
pub struct NodeSummary {
    /// Steps computed.
    pub steps: u64,
    /// Commands published (the zero commands at the end included).
    pub commands: u64,
    /// Poses accepted.
    pub poses: u64,
    /// Poses refused, by reason.
    pub refused: crate::intake::Refused,
    /// Whether a signal stopped it.
    pub signalled: bool,
    /// Stale-pose warnings given.
    pub stale_warnings: u64,
    /// Lockstep: each step's latency (s), from taking its last pose off
    /// DDS to handing its last command to DDS (at most
    /// [`MAX_LATENCIES`] steps kept).
    pub latency: Vec<f64>,
}

/// How many steps' latencies a run keeps.
pub const MAX_LATENCIES: usize = 1_000_000;

/// The `q`-quantile (0..=1, nearest rank) of `v`; `None` when empty.
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    Some(s[rank - 1])
}

/// A failure of the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario cannot be stepped by a node.
    #[error("{0}")]
    Scenario(String),
    /// DDS could not be set up.
    #[error("DDS: {0}")]
    Dds(String),
    /// The recording failed.
    #[error("--record: {0}")]
    Record(#[from] crate::record::RecordError),
}

/// The DDS domain: `--domain`, else `ros2.domain_id`, else `ROS_DOMAIN_ID`,
/// else 0.
pub fn domain_of(scenario: &Scenario, flag: Option<u16>) -> Result<u16, NodeError> {
    if let Some(d) = flag.or(scenario.ros2().domain_id) {
        return Ok(d);
    }
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(s) if !s.trim().is_empty() => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| {
                NodeError::Scenario(format!("ROS_DOMAIN_ID={s}: a DDS domain is 0 to 232"))
            }),
        _ => Ok(0),
    }
}

/// Runs the node until `--steps`, `--duration` or a signal.
pub fn run_node(scenario: &Scenario, opts: &RunOptions) -> Result<NodeSummary, NodeError> {
    let sim = scenario
        .simulation_spec()
        .map_err(|e| NodeError::Scenario(e.to_string()))?;
    let mut run = NodeRun::new(scenario, opts, &sim)?;
    let failure = run.run();
    run.finish(failure)
}

/// A node's run: the law, DDS, the recording, what has arrived, and the
/// step it waits for.
struct NodeRun<'a> {
    scenario: &'a Scenario,
    opts: &'a RunOptions,
    sim: &'a Simulation,
    law: SampledStep<'a>,
    plan: NodePlan,
    stop: Arc<AtomicBool>,
    dds: Dds,
    rec: Option<NodeRecording>,
    poll: Poll,
    events: Events,
    intake: Intake,
    summary: NodeSummary,
    target: TargetTrack,
    started: Instant,
    /// Whether a status line is shown.
    status: bool,
    /// The step the node computes next.
    next: u64,
    /// Which robots' poses are stale (commanded to stop).
    stale: Vec<bool>,
    /// Each robot's last command (answered again to a repeated stamp).
    last_commands: Vec<Command>,
    last_status: Instant,
    /// The last step's largest radial and spacing errors (the status line).
    last_errors: (f64, f64),
    /// When the last pose of step `next` arrived.
    last_pose: Instant,
}

impl<'a> NodeRun<'a> {
    /// The law of `sim`, the plan, the signal handlers, DDS, the recording
    /// and the poll, in that order.
    fn new(
        scenario: &'a Scenario,
        opts: &'a RunOptions,
        sim: &'a Simulation,
    ) -> Result<Self, NodeError> {
        let law = SampledStep::new(sim).map_err(|e| NodeError::Scenario(e.to_string()))?;
        let plan = NodePlan::new(scenario, opts.robot.as_deref()).map_err(NodeError::Scenario)?;
        let stop = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, Arc::clone(&stop))
                .map_err(|e| NodeError::Dds(format!("signal handler: {e}")))?;
        }
        let domain = domain_of(scenario, opts.domain)?;
        let mut dds = Dds::new(scenario, &plan, domain)?;
        let rec = match &opts.record {
            Some(p) => Some(NodeRecording::new(p, scenario, &plan)?),
            None => None,
        };
        let poll = Poll::new().map_err(dds_err("poll"))?;
        for (k, (_, sub)) in dds.poses.iter_mut().enumerate() {
            sub.register(&poll, Token(k)).map_err(dds_err("poll"))?;
        }
        let n = scenario.agents();
        let unicycle = law.is_unicycle();
        Ok(NodeRun {
            scenario,
            opts,
            sim,
            intake: Intake::new(n, law.period()),
            law,
            plan,
            stop,
            dds,
            rec,
            poll,
            events: Events::with_capacity(64),
            summary: NodeSummary::default(),
            target: TargetTrack::default(),
            started: Instant::now(),
            status: !opts.quiet && std::io::stderr().is_terminal(),
            next: 0,
            stale: vec![false; n],
            last_commands: vec![Command::stop(unicycle); n],
            last_status: Instant::now(),
            last_errors: (0.0, 0.0),
            last_pose: Instant::now(),
        })
    }

    /// The loop: wait, take what arrived, and compute every step that is
    /// due, until the end; a failure ends it like a signal (the robots are
    /// stopped first, then the error is returned).
    fn run(&mut self) -> Option<NodeError> {
        while !self.ends() {
            self.wait();
            self.take_poses();
            self.take_target();
            if !self.gather() {
                continue;
            }
            let t = self.next as f64 * self.law.period();
            let Some((p0, v0)) = self.target_at(t) else {
                continue;
            };
            if let Err(e) = self.step(t, p0, v0) {
                return Some(e);
            }
            self.show_status();
        }
        None
    }

    /// Whether a signal, `--steps` or `--duration` ends the run.
    fn ends(&mut self) -> bool {
        if self.stop.load(Ordering::Relaxed) {
            self.summary.signalled = true;
            return true;
        }
        if self.opts.steps.is_some_and(|s| self.next >= s) {
            return true;
        }
        let h = self.law.period();
        let t_next = self.next as f64 * h;
        self.opts.duration.is_some_and(|d| t_next > d + 1e-9 * h)
    }

    /// Waits for DDS at most 20 ms (on the clock: until the next step is
    /// due, if sooner).
    fn wait(&mut self) {
        let timeout = if self.opts.lockstep {
            Duration::from_millis(20)
        } else {
            let t_next = self.next as f64 * self.law.period();
            let due = self.started + Duration::from_secs_f64(t_next);
            due.saturating_duration_since(Instant::now())
                .min(Duration::from_millis(20))
        };
        let _ = self.poll.poll(&mut self.events, Some(timeout));
    }

    /// Drains every pose subscription (edge triggered) into the intake,
    /// recording each pose; a repeated stamp is answered again (lockstep).
    fn take_poses(&mut self) {
        let h = self.law.period();
        for k in 0..self.dds.poses.len() {
            loop {
                let i = self.dds.poses[k].0;
                let (header, pose, bytes) = match self.dds.poses[k].1.take() {
                    Ok(Some(taken)) => taken,
                    Ok(None) => break,
                    Err(()) => {
                        self.intake.refused.undecodable += 1;
                        break;
                    }
                };
                if let Some(r) = &mut self.rec
                    && let Some(ch) = r.poses[i]
                {
                    let log = if self.opts.lockstep {
                        header.stamp.nanos()
                    } else {
                        crate::msg::nanos(self.started.elapsed().as_secs_f64())
                    };
                    let _ = r.out.write_encoded(ch, log, &bytes);
                }
                match self.intake.receive(i, &header, &pose, self.next) {
                    Filed::Repeat(s) if self.opts.lockstep => {
                        let stamp = Time::from_seconds(s as f64 * h);
                        self.summary.commands += self.dds.publish(
                            &mut self.rec,
                            stamp,
                            stamp.nanos(),
                            i,
                            self.last_commands[i],
                        );
                    }
                    Filed::Step(s) if s == self.next => self.last_pose = Instant::now(),
                    _ => {}
                }
            }
        }
    }

    /// Drains the target's subscription (when it comes from a topic).
    fn take_target(&mut self) {
        if let Some(sub) = &self.dds.target {
            while let Ok(Some((m, _))) = sub.take() {
                if let Some(p) = self.intake.check(&m.header, &m.pose) {
                    self.target
                        .push(m.header.stamp.seconds(), Vec2::new(p.x, p.y));
                }
            }
        }
    }

    /// Hands the poses of step `next` to the law when it is due: in
    /// lockstep once every listened-to robot's pose for it is held; on the
    /// clock at its time, once every robot has sent a pose (until then the
    /// step is skipped), marking the robots whose poses went stale.
    fn gather(&mut self) -> bool {
        if self.opts.lockstep {
            if !self
                .intake
                .ready(self.plan.listens.iter().copied(), self.next)
            {
                return false;
            }
            for &i in &self.plan.listens {
                if let Some(p) = self.intake.take(i, self.next) {
                    self.law.set_pose(i, p);
                }
            }
            return true;
        }
        let t_next = self.next as f64 * self.law.period();
        if self.started.elapsed().as_secs_f64() + 1e-4 < t_next {
            return false;
        }
        // Every listened-to robot needs a pose once; then a stale robot is
        // stopped (and named) but keeps its last pose for its neighbours.
        if self
            .plan
            .listens
            .iter()
            .any(|&i| self.intake.latest[i].is_none())
        {
            self.next += 1;
            return false;
        }
        let stale_after = self.scenario.ros2().stale_after;
        for &i in &self.plan.listens {
            let l = self.intake.latest[i].expect("checked above");
            self.law.set_pose(i, l.pose);
            let old = l.received.elapsed().as_secs_f64() > stale_after;
            if old && !self.stale[i] {
                self.summary.stale_warnings += 1;
                if !self.opts.quiet {
                    eprintln!(
                        "warning: {}: no pose for {:.3} s (ros2.stale_after): commanding it to stop",
                        self.scenario.ros2().robots[i],
                        l.received.elapsed().as_secs_f64()
                    );
                }
            }
            self.stale[i] = old;
        }
        true
    }

    /// The target's position and velocity at `t`: the scenario's motion,
    /// or the topic's latest (none yet: the step waits in lockstep and is
    /// skipped on the clock).
    fn target_at(&mut self, t: f64) -> Option<(Vec2, Vec2)> {
        match self.scenario.ros2().target {
            TargetSource::Scenario => {
                Some((self.sim.target().position(t), self.sim.target().velocity(t)))
            }
            TargetSource::Topic => {
                let now = self.target.now();
                if now.is_none() {
                    self.next += u64::from(!self.opts.lockstep);
                }
                now
            }
        }
    }

    /// Step `next` at time `t` with the target at `p0` moving at `v0`: the
    /// law sampled, one command per robot published (a stale robot's is
    /// the stop), the errors recorded, the latency kept.
    fn step(&mut self, t: f64, p0: Vec2, v0: Vec2) -> Result<(), NodeError> {
        let scenario_err = |e: formctl_sim::SimError| NodeError::Scenario(e.to_string());
        if self.summary.steps == 0 {
            self.law.restart_tracking(p0).map_err(scenario_err)?;
        }
        self.law.sample(t, p0, v0).map_err(scenario_err)?;
        let stamp = Time::from_seconds(t);
        let log = if self.opts.lockstep {
            stamp.nanos()
        } else {
            crate::msg::nanos(self.started.elapsed().as_secs_f64())
        };
        for &i in &self.plan.commands {
            let c = if self.stale[i] {
                Command::stop(self.law.is_unicycle())
            } else {
                self.law.command(i)
            };
            self.last_commands[i] = c;
            self.summary.commands += self.dds.publish(&mut self.rec, stamp, log, i, c);
        }
        let (radial, spacing) = self.errors(t, p0);
        let largest = |v: &[f64]| v.iter().fold(0.0, |m: f64, e| m.max(e.abs()));
        self.last_errors = (largest(&radial), largest(&spacing));
        if let Some(r) = &mut self.rec {
            let msg = errors_message(&r.labels, &radial, &spacing);
            r.out.write(r.errors, log, &msg)?;
        }
        if self.opts.lockstep && self.summary.latency.len() < MAX_LATENCIES {
            self.summary
                .latency
                .push(self.last_pose.elapsed().as_secs_f64());
        }
        self.summary.steps += 1;
        self.next += 1;
        Ok(())
    }

    /// Every agent's radial error and every edge's spacing error at `t`.
    fn errors(&self, t: f64, p0: Vec2) -> (Vec<f64>, Vec<f64>) {
        let v = self.law.view(t, p0);
        let radial: Vec<f64> = (0..self.scenario.agents())
            .map(|i| v.radial_error(i))
            .collect();
        let spacing: Vec<f64> = (0..v.alphahat.len()).map(|k| v.spacing_error(k)).collect();
        (radial, spacing)
    }

    /// The status line, at most every 250 ms: robots seen, the rate, the
    /// largest errors, the poses refused.
    fn show_status(&mut self) {
        if !self.status || self.last_status.elapsed() <= Duration::from_millis(250) {
            return;
        }
        self.last_status = Instant::now();
        let seen = self.intake.latest.iter().filter(|l| l.is_some()).count();
        let rate = self.summary.steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        eprint!(
            "\rrobots seen {seen}/{}  step {}  {rate:.1} steps/s  max |radial| {:.4}  max |spacing| {:.4}  refused {}   ",
            self.plan.listens.len(),
            self.summary.steps,
            self.last_errors.0,
            self.last_errors.1,
            self.intake.refused.total()
        );
    }

    /// The zero command to every robot commanded, whatever ended the loop;
    /// a moment for reliable delivery; the summary, or `failure`.
    fn finish(mut self, failure: Option<NodeError>) -> Result<NodeSummary, NodeError> {
        let t = self.next as f64 * self.law.period();
        let stamp = Time::from_seconds(t);
        for &i in &self.plan.commands {
            self.summary.commands += self.dds.publish(
                &mut self.rec,
                stamp,
                stamp.nanos(),
                i,
                Command::stop(self.law.is_unicycle()),
            );
        }
        // Reliable delivery of the last commands: give the writers a moment.
        std::thread::sleep(Duration::from_millis(300));
        if self.status {
            eprintln!();
        }
        self.summary.poses = self.intake.accepted;
        self.summary.refused = self.intake.refused;
        if let Some(r) = self.rec {
            let mut sink = r.out.finish()?;
            let _ = sink.flush();
        }
        match failure {
            Some(e) => Err(e),
            None => Ok(self.summary),
        }
    }
}

/// The target from its topic: the latest position, and its velocity by
/// the difference of the last two.
#[derive(Default)]
struct TargetTrack {
    last: Option<(f64, Vec2)>,
    before: Option<(f64, Vec2)>,
}

impl TargetTrack {
    fn push(&mut self, t: f64, p: Vec2) {
        if self.last.is_some_and(|(tl, _)| t <= tl) {
            return;
        }
        self.before = self.last;
        self.last = Some((t, p));
    }

    fn now(&self) -> Option<(Vec2, Vec2)> {
        let (t1, p1) = self.last?;
        let v = match self.before {
            Some((t0, p0)) if t1 > t0 => (1.0 / (t1 - t0)) * (p1 - p0),
            _ => Vec2::ZERO,
        };
        Some((p1, v))
    }
}
