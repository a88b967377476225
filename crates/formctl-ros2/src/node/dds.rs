//! The node's side of DDS: its participant and node, one pose
//! subscription per robot it listens to (PoseStamped or Odometry), the
//! target's subscription when it comes from a topic, and one command
//! publisher per robot it commands (Twist or TwistStamped).

use super::NodeError;
use super::recording::NodeRecording;
use crate::msg::{Header, Odometry, PoseStamped, RosMessage, Time, Twist, TwistStamped, Vector3};
use crate::topics::{NodePlan, split_name};
use formctl_io::scenario::Scenario;
use formctl_io::scenario::ros2::{PoseType, TargetSource};
use formctl_sim::engine::step::Command;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use rustdds::mio1::{Interest, Poll, Token};

pub(super) fn dds_err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> NodeError + '_ {
    move |e| NodeError::Dds(format!("{what}: {e:?}"))
}

pub(super) enum PoseSub {
    Stamped(Subscription<PoseStamped>),
    Odometry(Subscription<Odometry>),
}

/// One pose message taken: header, pose, and its encoding for a recording.
type Taken = Result<Option<(Header, crate::msg::Pose, Vec<u8>)>, ()>;

impl PoseSub {
    pub(super) fn take(&self) -> Taken {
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

    pub(super) fn register(&mut self, poll: &Poll, token: Token) -> std::io::Result<()> {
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

pub(super) struct Dds {
    _context: Context,
    _node: Node,
    pub(super) poses: Vec<(usize, PoseSub)>,
    pub(super) target: Option<Subscription<PoseStamped>>,
    commands: Vec<(usize, CmdPub)>,
}

impl Dds {
    pub(super) fn new(
        scenario: &Scenario,
        plan: &NodePlan,
        domain: u16,
    ) -> Result<Self, NodeError> {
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
            let topic = topic_name(&r.pose_topic_of(i))?;
            poses.push((i, pose_subscription(&mut node, &topic, r.pose_type)?));
        }
        let target = match r.target {
            TargetSource::Scenario => None,
            TargetSource::Topic => {
                let topic = topic_name(&r.target_topic)?;
                Some(subscribe(&mut node, &topic, &pose_qos(), "target")?)
            }
        };
        let mut commands = Vec::new();
        for &i in &plan.commands {
            let topic = topic_name(&r.cmd_topic_of(i))?;
            commands.push((i, command_publisher(&mut node, &topic, r.stamped)?));
        }
        Ok(Dds {
            _context: context,
            _node: node,
            poses,
            target,
            commands,
        })
    }

    /// Publishes robot i's command; records it. How many were sent.
    pub(super) fn publish(
        &self,
        rec: &mut Option<NodeRecording>,
        stamp: Time,
        log_ns: u64,
        i: usize,
        command: Command,
    ) -> u64 {
        let twist = twist_of(command);
        let stamped = || TwistStamped {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            twist,
        };
        let mut sent = 0;
        for (k, p) in &self.commands {
            if *k != i {
                continue;
            }
            let ok = match p {
                CmdPub::Twist(p) => p.publish(twist).is_ok(),
                CmdPub::Stamped(p) => p.publish(stamped()).is_ok(),
            };
            sent += u64::from(ok);
            if let Some(r) = rec
                && let Some(ch) = r.commands[i]
            {
                let _ = match p {
                    CmdPub::Twist(_) => r.out.write(ch, log_ns, &twist),
                    CmdPub::Stamped(_) => r.out.write(ch, log_ns, &stamped()),
                };
            }
        }
        sent
    }
}

/// Robot i's pose subscription on `topic`, of the scenario's pose type.
fn pose_subscription(node: &mut Node, topic: &Name, kind: PoseType) -> Result<PoseSub, NodeError> {
    Ok(match kind {
        PoseType::PoseStamped => PoseSub::Stamped(subscribe(node, topic, &pose_qos(), "pose")?),
        PoseType::Odometry => PoseSub::Odometry(subscribe(node, topic, &pose_qos(), "pose")?),
    })
}

/// Robot i's command publisher on `topic`: TwistStamped or Twist.
fn command_publisher(node: &mut Node, topic: &Name, stamped: bool) -> Result<CmdPub, NodeError> {
    Ok(if stamped {
        CmdPub::Stamped(advertise(node, topic, &command_qos(), "command")?)
    } else {
        CmdPub::Twist(advertise(node, topic, &command_qos(), "command")?)
    })
}

/// A subscription to `topic` carrying `M` with `qos`; errors name `what`
/// ("`what` topic", "`what` subscription").
pub(crate) fn subscribe<M: RosMessage + 'static>(
    node: &mut Node,
    topic: &Name,
    qos: &QosProfile,
    what: &str,
) -> Result<Subscription<M>, NodeError> {
    let t = node
        .create_topic(topic, message_type::<M>(), qos)
        .map_err(dds_err(&format!("{what} topic")))?;
    node.create_subscription(&t, None)
        .map_err(dds_err(&format!("{what} subscription")))
}

/// A publisher on `topic` carrying `M` with `qos`; errors name `what`
/// ("`what` topic", "`what` publisher").
pub(crate) fn advertise<M: RosMessage + serde::Serialize>(
    node: &mut Node,
    topic: &Name,
    qos: &QosProfile,
    what: &str,
) -> Result<Publisher<M>, NodeError> {
    let t = node
        .create_topic(topic, message_type::<M>(), qos)
        .map_err(dds_err(&format!("{what} topic")))?;
    node.create_publisher(&t, None)
        .map_err(dds_err(&format!("{what} publisher")))
}
