//! `formctl ros2 robots`: simulated robots as a ROS 2 node, so that a lab
//! can try `formctl ros2 node`, or its own controller, before the real
//! robots. Each robot's pose is published on `/<ns>/<pose_topic>`
//! (PoseStamped, frame `world`, stamped with the simulation time) and its
//! command taken from `/<ns>/<cmd_topic>`; the robots move by the
//! scenario's model, profile, limits and stepping
//! ([`SampledStep::hold`], the engine's own hold). With `lockstep` a step
//! is taken only once a command has arrived for every robot.

use crate::msg::{Header, PoseStamped, Time, Twist, TwistStamped};
use crate::node::{NodeError, advertise, command_qos, subscribe, topic_name};
use crate::run_mcap::WORLD;
use formctl_core::Vec2;
use formctl_io::scenario::Scenario;
use formctl_sim::engine::step::{Command, SampledStep};
use ros2_client::{
    Context, ContextOptions, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How the robots run.
#[derive(Debug, Clone, Default)]
pub struct RobotsOptions {
    /// The DDS domain (`None`: as the node finds it).
    pub domain: Option<u16>,
    /// Step only when every robot has a command.
    pub lockstep: bool,
    /// Stop after this many steps.
    pub steps: Option<u64>,
}

/// What the robots did.
#[derive(Debug, Clone, Default)]
pub struct RobotsSummary {
    /// Steps taken.
    pub steps: u64,
    /// Commands received.
    pub commands: u64,
    /// Whether a signal stopped them.
    pub signalled: bool,
    /// Lockstep, from step 1 on: each step's round trip over DDS (s), from
    /// publishing the last pose to receiving the last command.
    pub round_trip: Vec<f64>,
}

enum CmdSub {
    Twist(Subscription<Twist>),
    Stamped(Subscription<TwistStamped>),
}

impl CmdSub {
    /// The first and the latest command waiting, if any (all taken).
    fn take_all(&self) -> Option<(Twist, Twist)> {
        let mut out: Option<(Twist, Twist)> = None;
        let mut push = |m: Twist| {
            out = Some(match out {
                None => (m, m),
                Some((first, _)) => (first, m),
            })
        };
        match self {
            CmdSub::Twist(s) => {
                while let Ok(Some((m, _))) = s.take() {
                    push(m);
                }
            }
            CmdSub::Stamped(s) => {
                while let Ok(Some((m, _))) = s.take() {
                    push(m.twist);
                }
            }
        }
        out
    }
}

/// A Twist as the command of a unicycle (`linear.x`, `angular.z`) or a
/// single integrator (`linear.x`, `linear.y`): the inverse of
/// [`crate::node::twist_of`].
pub fn command_of(t: &Twist, unicycle: bool) -> Command {
    if unicycle {
        Command::Unicycle {
            v: t.linear.x,
            omega: t.angular.z,
        }
    } else {
        Command::Velocity(Vec2::new(t.linear.x, t.linear.y))
    }
}

/// Runs the simulated robots until `steps` or a signal.
pub fn run_robots(scenario: &Scenario, opts: &RobotsOptions) -> Result<RobotsSummary, NodeError> {
    let sim = scenario
        .simulation_spec()
        .map_err(|e| NodeError::Scenario(e.to_string()))?;
    let mut robots = SampledStep::new(&sim).map_err(|e| NodeError::Scenario(e.to_string()))?;
    let unicycle = robots.is_unicycle();
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .map_err(|e| NodeError::Dds(format!("signal handler: {e}")))?;
    }
    let domain = crate::node::domain_of(scenario, opts.domain)?;
    let err = |what: &'static str| {
        move |e: ros2_client::CreateError| NodeError::Dds(format!("{what}: {e:?}"))
    };
    let context =
        Context::with_options(ContextOptions::new().domain_id(domain)).map_err(err("context"))?;
    let mut node = context
        .new_node(
            NodeName::new("/", "formctl_robots").map_err(|e| NodeError::Dds(format!("{e:?}")))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| NodeError::Dds(format!("node: {e:?}")))?;
    let r = scenario.ros2();
    let n = robots.agents();
    let pose_qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let mut poses: Vec<Publisher<PoseStamped>> = Vec::with_capacity(n);
    let mut commands = Vec::with_capacity(n);
    for i in 0..n {
        let pose = topic_name(&r.pose_topic_of(i))?;
        poses.push(advertise(&mut node, &pose, &pose_qos, "pose")?);
        let name = topic_name(&r.cmd_topic_of(i))?;
        let qos = command_qos();
        commands.push(if r.stamped {
            CmdSub::Stamped(subscribe(&mut node, &name, &qos, "command")?)
        } else {
            CmdSub::Twist(subscribe(&mut node, &name, &qos, "command")?)
        });
    }
    let h = robots.period();
    let mut summary = RobotsSummary::default();
    let publish_all = |robots: &SampledStep, t: f64| {
        let stamp = Time::from_seconds(t);
        for (i, p) in poses.iter().enumerate() {
            let pose = robots.pose(i);
            let _ = p.publish(PoseStamped {
                header: Header {
                    stamp,
                    frame_id: WORLD.into(),
                },
                pose: crate::msg::Pose::planar(pose.x, pose.y, pose.theta),
            });
        }
    };
    let started = Instant::now();
    let mut k: u64 = 0;
    let mut held: Vec<Option<Command>> = vec![None; n];
    while opts.steps.is_none_or(|s| k < s) {
        if stop.load(Ordering::Relaxed) {
            summary.signalled = true;
            break;
        }
        let t = k as f64 * h;
        publish_all(&robots, t);
        let mut fresh = vec![false; n];
        let mut last_sent = Instant::now();
        let due = started + Duration::from_secs_f64(t + h);
        loop {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            for (i, c) in commands.iter().enumerate() {
                if let Some((first, latest)) = c.take_all() {
                    summary.commands += 1;
                    // Lockstep: the first answer after the poses is this
                    // step's (a node's closing zero command may follow it).
                    if !opts.lockstep || !fresh[i] {
                        let tw = if opts.lockstep { first } else { latest };
                        held[i] = Some(command_of(&tw, unicycle));
                    }
                    fresh[i] = true;
                }
            }
            if opts.lockstep {
                if fresh.iter().all(|f| *f) {
                    if k > 0 && summary.round_trip.len() < crate::node::MAX_LATENCIES {
                        summary.round_trip.push(last_sent.elapsed().as_secs_f64());
                    }
                    break;
                }
                // Until discovery has matched everything, step 0 is sent
                // again (a repeated stamp gets the same answer).
                if k == 0 && last_sent.elapsed() > Duration::from_millis(200) {
                    publish_all(&robots, t);
                    last_sent = Instant::now();
                }
            } else if Instant::now() >= due {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        if stop.load(Ordering::Relaxed) {
            summary.signalled = true;
            break;
        }
        if opts.lockstep && k == 0 {
            // Let the repeats' answers arrive, then forget them.
            std::thread::sleep(Duration::from_millis(300));
            for c in &commands {
                let _ = c.take_all();
            }
        }
        for (i, c) in held.iter().enumerate() {
            let c = c.unwrap_or(Command::stop(unicycle));
            let _ = robots.set_command(i, c);
        }
        if let Some(d) = robots.hold(t, h, sim.target().position(t + h)) {
            return Err(NodeError::Scenario(format!(
                "t = {}: robot {:?} {}",
                d.t, d.agent, d.reason
            )));
        }
        summary.steps += 1;
        k += 1;
    }
    // The final poses, so that a node in lockstep computes its last step.
    publish_all(&robots, k as f64 * h);
    std::thread::sleep(Duration::from_millis(300));
    Ok(summary)
}
