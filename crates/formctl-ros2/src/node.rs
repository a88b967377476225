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

use crate::intake::{Filed, Intake};
use crate::msg::{
    Float64MultiArray, Header, Odometry, PoseStamped, RosMessage, Time, Twist, TwistStamped,
    Vector3,
};
use crate::record::{Channel, Recorder};
use crate::run_mcap::{error_labels, errors_message};
use crate::topics::{NodePlan, split_name};
use formctl_core::Vec2;
use formctl_io::scenario::Scenario;
use formctl_io::scenario::ros2::{PoseType, TargetSource};
use formctl_sim::engine::step::{Command, SampledStep};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use rustdds::mio1::{Events, Interest, Poll, Token};
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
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

fn dds_err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> NodeError + '_ {
    move |e| NodeError::Dds(format!("{what}: {e:?}"))
}

enum PoseSub {
    Stamped(Subscription<PoseStamped>),
    Odometry(Subscription<Odometry>),
}

/// One pose message taken: header, pose, and its encoding for a recording.
type Taken = Result<Option<(Header, crate::msg::Pose, Vec<u8>)>, ()>;

impl PoseSub {
    fn take(&self) -> Taken {
        fn enc<M: serde::Serialize>(m: &M) -> Vec<u8> {
            crate::cdr::encode(m).unwrap_or_default()
        }
        match self {
            PoseSub::Stamped(s) => match s.take() {
                Ok(Some((m, _))) => Ok(Some((m.header.clone(), m.pose, enc(&m)))),
                Ok(None) => Ok(None),
                Err(_) => Err(()),
            },
            PoseSub::Odometry(s) => match s.take() {
                Ok(Some((m, _))) => Ok(Some((m.header.clone(), m.pose.pose, enc(&m)))),
                Ok(None) => Ok(None),
                Err(_) => Err(()),
            },
        }
    }

    fn register(&mut self, poll: &Poll, token: Token) -> std::io::Result<()> {
        match self {
            PoseSub::Stamped(s) => poll.registry().register(s, token, Interest::READABLE),
            PoseSub::Odometry(s) => poll.registry().register(s, token, Interest::READABLE),
        }
    }
}

enum CmdPub {
    Twist(Publisher<Twist>),
    Stamped(Publisher<TwistStamped>),
}

/// A command as the robot's Twist: unicycles `(v, omega)` as `linear.x`,
/// `angular.z`; single integrators the world-frame velocity as
/// `linear.x`, `linear.y`.
pub fn twist_of(c: Command) -> Twist {
    let (linear, wz) = match c {
        Command::Velocity(u) => (
            Vector3 {
                x: u.x,
                y: u.y,
                z: 0.0,
            },
            0.0,
        ),
        Command::Unicycle { v, omega } => (
            Vector3 {
                x: v,
                y: 0.0,
                z: 0.0,
            },
            omega,
        ),
    };
    Twist {
        linear,
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: wz,
        },
    }
}

/// The best-effort QoS of the pose subscriptions (ROS 2's sensor data
/// QoS: best effort, volatile, keep last 5), which matches both best-effort
/// and reliable publishers.
pub fn pose_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}

/// The commands' QoS: reliable, volatile, keep last 10 (ROS 2's default).
pub fn command_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

pub(crate) fn message_type<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::package(), M::type_name())
}

pub(crate) fn topic_name(full: &str) -> Result<Name, NodeError> {
    let (ns, base) = split_name(full);
    Name::new(ns, base).map_err(|e| NodeError::Scenario(format!("{full}: {e:?}")))
}

struct Dds {
    _context: Context,
    _node: Node,
    poses: Vec<(usize, PoseSub)>,
    target: Option<Subscription<PoseStamped>>,
    commands: Vec<(usize, CmdPub)>,
}

impl Dds {
    fn new(scenario: &Scenario, plan: &NodePlan, domain: u16) -> Result<Self, NodeError> {
        let context = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(dds_err("context"))?;
        let name = match &plan.robot {
            Some(i) => format!(
                "formctl_formation_{}",
                scenario.ros2().robots[*i].replace('/', "_")
            ),
            None => "formctl_formation".into(),
        };
        let mut node = context
            .new_node(
                NodeName::new("/", &name).map_err(dds_err("node name"))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(dds_err("node"))?;
        let r = scenario.ros2();
        let mut poses = Vec::new();
        for &i in &plan.listens {
            let topic = r.pose_topic_of(i);
            let sub = match r.pose_type {
                PoseType::PoseStamped => {
                    let t = node
                        .create_topic(
                            &topic_name(&topic)?,
                            message_type::<PoseStamped>(),
                            &pose_qos(),
                        )
                        .map_err(dds_err("pose topic"))?;
                    PoseSub::Stamped(
                        node.create_subscription(&t, None)
                            .map_err(dds_err("pose subscription"))?,
                    )
                }
                PoseType::Odometry => {
                    let t = node
                        .create_topic(
                            &topic_name(&topic)?,
                            message_type::<Odometry>(),
                            &pose_qos(),
                        )
                        .map_err(dds_err("pose topic"))?;
                    PoseSub::Odometry(
                        node.create_subscription(&t, None)
                            .map_err(dds_err("pose subscription"))?,
                    )
                }
            };
            poses.push((i, sub));
        }
        let target = match r.target {
            TargetSource::Scenario => None,
            TargetSource::Topic => {
                let t = node
                    .create_topic(
                        &topic_name(&r.target_topic)?,
                        message_type::<PoseStamped>(),
                        &pose_qos(),
                    )
                    .map_err(dds_err("target topic"))?;
                Some(
                    node.create_subscription(&t, None)
                        .map_err(dds_err("target subscription"))?,
                )
            }
        };
        let mut commands = Vec::new();
        for &i in &plan.commands {
            let topic = topic_name(&r.cmd_topic_of(i))?;
            let p = if r.stamped {
                let t = node
                    .create_topic(&topic, message_type::<TwistStamped>(), &command_qos())
                    .map_err(dds_err("command topic"))?;
                CmdPub::Stamped(
                    node.create_publisher(&t, None)
                        .map_err(dds_err("command publisher"))?,
                )
            } else {
                let t = node
                    .create_topic(&topic, message_type::<Twist>(), &command_qos())
                    .map_err(dds_err("command topic"))?;
                CmdPub::Twist(
                    node.create_publisher(&t, None)
                        .map_err(dds_err("command publisher"))?,
                )
            };
            commands.push((i, p));
        }
        Ok(Dds {
            _context: context,
            _node: node,
            poses,
            target,
            commands,
        })
    }
}

/// The recording of a node's run (`--record`).
struct NodeRecording {
    out: Recorder<BufWriter<File>>,
    poses: Vec<Option<Channel>>,
    commands: Vec<Option<Channel>>,
    errors: Channel,
    labels: Vec<String>,
}

impl NodeRecording {
    fn new(
        path: &std::path::Path,
        scenario: &Scenario,
        plan: &NodePlan,
    ) -> Result<Self, NodeError> {
        let file = File::create(path)
            .map_err(|e| NodeError::Scenario(format!("--record: {}: {e}", path.display())))?;
        let mut out = Recorder::new(BufWriter::new(file))?;
        let r = scenario.ros2();
        let n = scenario.agents();
        let mut poses = vec![None; n];
        for &i in &plan.listens {
            poses[i] = Some(match r.pose_type {
                PoseType::PoseStamped => out.channel::<PoseStamped>(&r.pose_topic_of(i))?,
                PoseType::Odometry => out.channel::<Odometry>(&r.pose_topic_of(i))?,
            });
        }
        let mut commands = vec![None; n];
        for &i in &plan.commands {
            commands[i] = Some(if r.stamped {
                out.channel::<TwistStamped>(&r.cmd_topic_of(i))?
            } else {
                out.channel::<Twist>(&r.cmd_topic_of(i))?
            });
        }
        let errors = out.channel::<Float64MultiArray>("/formation/errors")?;
        Ok(NodeRecording {
            out,
            poses,
            commands,
            errors,
            labels: error_labels(scenario),
        })
    }
}

/// Publishes robot i's command; records it.
fn publish(
    dds: &Dds,
    rec: &mut Option<NodeRecording>,
    stamp: Time,
    log_ns: u64,
    i: usize,
    command: Command,
) -> u64 {
    let twist = twist_of(command);
    let mut sent = 0;
    for (k, p) in &dds.commands {
        if *k != i {
            continue;
        }
        let ok = match p {
            CmdPub::Twist(p) => p.publish(twist).is_ok(),
            CmdPub::Stamped(p) => p
                .publish(TwistStamped {
                    header: Header {
                        stamp,
                        frame_id: String::new(),
                    },
                    twist,
                })
                .is_ok(),
        };
        sent += u64::from(ok);
        if let Some(r) = rec
            && let Some(ch) = r.commands[i]
        {
            let _ = match p {
                CmdPub::Twist(_) => r.out.write(ch, log_ns, &twist),
                CmdPub::Stamped(_) => r.out.write(
                    ch,
                    log_ns,
                    &TwistStamped {
                        header: Header {
                            stamp,
                            frame_id: String::new(),
                        },
                        twist,
                    },
                ),
            };
        }
    }
    sent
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
    let mut law = SampledStep::new(&sim).map_err(|e| NodeError::Scenario(e.to_string()))?;
    let plan = NodePlan::new(scenario, opts.robot.as_deref()).map_err(NodeError::Scenario)?;
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .map_err(|e| NodeError::Dds(format!("signal handler: {e}")))?;
    }
    let domain = domain_of(scenario, opts.domain)?;
    let mut dds = Dds::new(scenario, &plan, domain)?;
    let mut rec = match &opts.record {
        Some(p) => Some(NodeRecording::new(p, scenario, &plan)?),
        None => None,
    };
    let mut poll = Poll::new().map_err(dds_err("poll"))?;
    for (k, (_, sub)) in dds.poses.iter_mut().enumerate() {
        sub.register(&poll, Token(k)).map_err(dds_err("poll"))?;
    }
    let mut events = Events::with_capacity(64);
    let n = scenario.agents();
    let h = law.period();
    let mut intake = Intake::new(n, h);
    let mut summary = NodeSummary::default();
    let mut target = TargetTrack::default();
    let started = Instant::now();
    let status = !opts.quiet && std::io::stderr().is_terminal();
    let mut next: u64 = 0;
    let mut stale = vec![false; n];
    let mut last_commands: Vec<Command> = vec![Command::stop(law.is_unicycle()); n];
    let mut last_status = Instant::now();
    let errors_of = |law: &SampledStep, t: f64, p0: Vec2| {
        let v = law.view(t, p0);
        let radial: Vec<f64> = (0..n).map(|i| v.radial_error(i)).collect();
        let spacing: Vec<f64> = (0..v.alphahat.len()).map(|k| v.spacing_error(k)).collect();
        (radial, spacing)
    };
    let mut last_pose = Instant::now();
    let mut failure: Option<NodeError> = None;
    // A failure inside the loop ends it like a signal: the robots are
    // stopped first, then the error is returned.
    macro_rules! or_stop {
        ($e:expr) => {
            match $e {
                Ok(v) => v,
                Err(e) => {
                    failure = Some(e.into());
                    break;
                }
            }
        };
    }
    loop {
        if stop.load(Ordering::Relaxed) {
            summary.signalled = true;
            break;
        }
        if opts.steps.is_some_and(|s| next >= s) {
            break;
        }
        let t_next = next as f64 * h;
        if opts.duration.is_some_and(|d| t_next > d + 1e-9 * h) {
            break;
        }
        let timeout = if opts.lockstep {
            Duration::from_millis(20)
        } else {
            let due = started + Duration::from_secs_f64(t_next);
            due.saturating_duration_since(Instant::now())
                .min(Duration::from_millis(20))
        };
        let _ = poll.poll(&mut events, Some(timeout));
        // Drain every subscription (edge triggered): the poses into the
        // intake, repeats answered again.
        for k in 0..dds.poses.len() {
            loop {
                let i = dds.poses[k].0;
                let taken = dds.poses[k].1.take();
                match taken {
                    Ok(Some((header, pose, bytes))) => {
                        if let Some(r) = &mut rec
                            && let Some(ch) = r.poses[i]
                        {
                            let log = if opts.lockstep {
                                header.stamp.nanos()
                            } else {
                                crate::msg::nanos(started.elapsed().as_secs_f64())
                            };
                            let _ = r.out.write_encoded(ch, log, &bytes);
                        }
                        match intake.receive(i, &header, &pose, next) {
                            Filed::Repeat(s) if opts.lockstep => {
                                let stamp = Time::from_seconds(s as f64 * h);
                                summary.commands += publish(
                                    &dds,
                                    &mut rec,
                                    stamp,
                                    stamp.nanos(),
                                    i,
                                    last_commands[i],
                                );
                            }
                            Filed::Step(s) if s == next => last_pose = Instant::now(),
                            _ => {}
                        }
                    }
                    Ok(None) => break,
                    Err(()) => {
                        intake.refused.undecodable += 1;
                        break;
                    }
                }
            }
        }
        if let Some(sub) = &dds.target {
            while let Ok(Some((m, _))) = sub.take() {
                if let Some(p) = intake.check(&m.header, &m.pose) {
                    target.push(m.header.stamp.seconds(), Vec2::new(p.x, p.y));
                }
            }
        }
        let computed = if opts.lockstep {
            if !intake.ready(plan.listens.iter().copied(), next) {
                false
            } else {
                for &i in &plan.listens {
                    if let Some(p) = intake.take(i, next) {
                        law.set_pose(i, p);
                    }
                }
                true
            }
        } else {
            let now = started.elapsed().as_secs_f64();
            if now + 1e-4 < t_next {
                false
            } else {
                // Every listened-to robot needs a pose once; then a stale
                // robot is stopped (and named) but keeps its last pose for
                // its neighbours.
                if plan.listens.iter().any(|&i| intake.latest[i].is_none()) {
                    next += 1;
                    continue;
                }
                for &i in &plan.listens {
                    let l = intake.latest[i].expect("checked above");
                    law.set_pose(i, l.pose);
                    let old = l.received.elapsed().as_secs_f64() > scenario.ros2().stale_after;
                    if old && !stale[i] {
                        summary.stale_warnings += 1;
                        if !opts.quiet {
                            eprintln!(
                                "warning: {}: no pose for {:.3} s (ros2.stale_after): commanding it to stop",
                                scenario.ros2().robots[i],
                                l.received.elapsed().as_secs_f64()
                            );
                        }
                    }
                    stale[i] = old;
                }
                true
            }
        };
        if !computed {
            continue;
        }
        let t = t_next;
        let (p0, v0) = match scenario.ros2().target {
            TargetSource::Scenario => (sim.target().position(t), sim.target().velocity(t)),
            TargetSource::Topic => match target.now() {
                Some(pv) => pv,
                None => {
                    next += u64::from(!opts.lockstep);
                    continue;
                }
            },
        };
        if summary.steps == 0 {
            or_stop!(
                law.restart_tracking(p0)
                    .map_err(|e| NodeError::Scenario(e.to_string()))
            );
        }
        or_stop!(
            law.sample(t, p0, v0)
                .map_err(|e| NodeError::Scenario(e.to_string()))
        );
        let stamp = Time::from_seconds(t);
        let log = if opts.lockstep {
            stamp.nanos()
        } else {
            crate::msg::nanos(started.elapsed().as_secs_f64())
        };
        for &i in &plan.commands {
            let c = if stale[i] {
                Command::stop(law.is_unicycle())
            } else {
                law.command(i)
            };
            last_commands[i] = c;
            summary.commands += publish(&dds, &mut rec, stamp, log, i, c);
        }
        let (radial, spacing) = errors_of(&law, t, p0);
        let last_errors = (
            radial.iter().fold(0.0, |m: f64, e| m.max(e.abs())),
            spacing.iter().fold(0.0, |m: f64, e| m.max(e.abs())),
        );
        if let Some(r) = &mut rec {
            let msg = errors_message(&r.labels, &radial, &spacing);
            or_stop!(r.out.write(r.errors, log, &msg));
        }
        if opts.lockstep && summary.latency.len() < MAX_LATENCIES {
            summary.latency.push(last_pose.elapsed().as_secs_f64());
        }
        summary.steps += 1;
        next += 1;
        if status && last_status.elapsed() > Duration::from_millis(250) {
            last_status = Instant::now();
            let seen = intake.latest.iter().filter(|l| l.is_some()).count();
            let rate = summary.steps as f64 / started.elapsed().as_secs_f64().max(1e-9);
            eprint!(
                "\rrobots seen {seen}/{}  step {}  {rate:.1} steps/s  max |radial| {:.4}  max |spacing| {:.4}  refused {}   ",
                plan.listens.len(),
                summary.steps,
                last_errors.0,
                last_errors.1,
                intake.refused.total()
            );
        }
    }
    // Zero command to every robot commanded, whatever stopped the loop.
    let t = next as f64 * h;
    let stamp = Time::from_seconds(t);
    for &i in &plan.commands {
        summary.commands += publish(
            &dds,
            &mut rec,
            stamp,
            stamp.nanos(),
            i,
            Command::stop(law.is_unicycle()),
        );
    }
    // Reliable delivery of the last commands: give the writers a moment.
    std::thread::sleep(Duration::from_millis(300));
    if status {
        eprintln!();
    }
    summary.poses = intake.accepted;
    summary.refused = intake.refused;
    if let Some(r) = rec {
        let mut sink = r.out.finish()?;
        let _ = sink.flush();
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(summary),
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
