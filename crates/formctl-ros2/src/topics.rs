//! What a node subscribes to and publishes, from the scenario's `[ros2]`
//! table and `--robot`: one plan, used by the node and said by `check`.

use formctl_io::scenario::Scenario;
use formctl_io::scenario::ros2::TargetSource;

/// `/a/b/c` as ROS 2's namespace and base name, `("/a/b", "c")`.
pub fn split_name(full: &str) -> (&str, &str) {
    match full.rsplit_once('/') {
        Some(("", base)) => ("/", base),
        Some((ns, base)) => (ns, base),
        None => ("/", full),
    }
}

/// Which robots a node listens to and commands (0-based agents).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodePlan {
    /// `--robot`'s agent, when the node runs for one robot alone.
    pub robot: Option<usize>,
    /// The robots whose poses the node needs, ascending.
    pub listens: Vec<usize>,
    /// The robots it commands.
    pub commands: Vec<usize>,
}

impl NodePlan {
    /// The plan for every robot, or for the robot with namespace `robot`
    /// alone: its own pose and those of the agents it measures (its
    /// neighbours in the graph), its own command.
    pub fn new(scenario: &Scenario, robot: Option<&str>) -> Result<Self, String> {
        let n = scenario.agents();
        let Some(ns) = robot else {
            return Ok(NodePlan {
                robot: None,
                listens: (0..n).collect(),
                commands: (0..n).collect(),
            });
        };
        let robots = &scenario.ros2().robots;
        let ns = ns.trim_start_matches('/');
        let Some(i) = robots.iter().position(|r| r == ns) else {
            return Err(format!(
                "--robot {ns}: not one of ros2.robots ({})",
                robots.join(", ")
            ));
        };
        if scenario.variants().safety.is_some() {
            return Err(format!(
                "--robot {ns}: the barrier certificate ([safety]) needs every robot's pose; run one node for all robots"
            ));
        }
        let mut listens: Vec<usize> = scenario
            .topology()
            .edges()
            .iter()
            .filter(|e| e.i == i)
            .map(|e| e.j)
            .chain([i])
            .collect();
        listens.sort_unstable();
        listens.dedup();
        Ok(NodePlan {
            robot: Some(i),
            listens,
            commands: vec![i],
        })
    }

    /// What the node subscribes to and publishes, one line each.
    pub fn describe(&self, scenario: &Scenario) -> Vec<String> {
        let r = scenario.ros2();
        let pose_type = match r.pose_type {
            formctl_io::scenario::ros2::PoseType::PoseStamped => "geometry_msgs/msg/PoseStamped",
            formctl_io::scenario::ros2::PoseType::Odometry => "nav_msgs/msg/Odometry",
        };
        let cmd_type = if r.stamped {
            "geometry_msgs/msg/TwistStamped"
        } else {
            "geometry_msgs/msg/Twist"
        };
        let mut out: Vec<String> = self
            .listens
            .iter()
            .map(|&i| {
                format!(
                    "subscribes {} ({pose_type}, best effort, frame world)",
                    r.pose_topic_of(i)
                )
            })
            .collect();
        if r.target == TargetSource::Topic {
            out.push(format!(
                "subscribes {} (geometry_msgs/msg/PoseStamped, best effort): the target",
                r.target_topic
            ));
        }
        out.extend(self.commands.iter().map(|&i| {
            format!(
                "publishes {} ({cmd_type}, reliable, keep last 10)",
                r.cmd_topic_of(i)
            )
        }));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::split_name;

    #[test]
    fn names_split_into_namespace_and_base() {
        assert_eq!(split_name("/robot1/pose"), ("/robot1", "pose"));
        assert_eq!(split_name("/lab/r1/cmd_vel"), ("/lab/r1", "cmd_vel"));
        assert_eq!(split_name("/target"), ("/", "target"));
    }
}
