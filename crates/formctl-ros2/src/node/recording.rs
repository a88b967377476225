//! The recording of a node's run (`--record`): every pose received and
//! every command sent, in ROS 2's encoding, and the formation's errors.

use super::NodeError;
use crate::msg::{Float64MultiArray, Odometry, PoseStamped, Twist, TwistStamped};
use crate::record::{Channel, Recorder};
use crate::run_mcap::error_labels;
use crate::topics::NodePlan;
use formctl_io::scenario::Scenario;
use formctl_io::scenario::ros2::PoseType;
use std::fs::File;
use std::io::BufWriter;

/// The recording: one channel per pose and command topic the node uses
/// (by agent), and `/formation/errors`.
pub(super) struct NodeRecording {
    pub(super) out: Recorder<BufWriter<File>>,
    pub(super) poses: Vec<Option<Channel>>,
    pub(super) commands: Vec<Option<Channel>>,
    pub(super) errors: Channel,
    pub(super) labels: Vec<String>,
}

impl NodeRecording {
    pub(super) fn new(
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
