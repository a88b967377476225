//! `[ros2]`: how `formctl ros2 node` meets a lab's ROS 2 graph (the
//! robots' namespaces, the pose and command topics and types, the target's
//! source, the DDS domain, when a pose is stale). Checked here, used by
//! `formctl-ros2`; the simulation never reads it.

use super::validate::Errs;

/// `[ros2]` as the file gives it.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRos2 {
    /// `robots`: the namespaces, in agent order.
    pub robots: Option<Vec<String>>,
    /// `pose_topic` (relative to each namespace).
    pub pose_topic: Option<String>,
    /// `pose_type`: `"pose_stamped"` or `"odometry"`.
    pub pose_type: Option<String>,
    /// `cmd_topic` (relative to each namespace).
    pub cmd_topic: Option<String>,
    /// `stamped`: TwistStamped instead of Twist.
    pub stamped: Option<bool>,
    /// `target`: `"scenario"` or `"topic"`.
    pub target: Option<String>,
    /// `target_topic`.
    pub target_topic: Option<String>,
    /// `domain_id`.
    pub domain_id: Option<i64>,
    /// `stale_after` (s).
    pub stale_after: Option<f64>,
}

/// The message a robot's pose arrives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseType {
    /// geometry_msgs/PoseStamped.
    #[default]
    PoseStamped,
    /// nav_msgs/Odometry.
    Odometry,
}

impl PoseType {
    /// The file's name.
    pub fn name(self) -> &'static str {
        match self {
            PoseType::PoseStamped => "pose_stamped",
            PoseType::Odometry => "odometry",
        }
    }
}

/// Where the target comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TargetSource {
    /// The scenario's motion at the node's time.
    #[default]
    Scenario,
    /// A PoseStamped topic.
    Topic,
}

impl TargetSource {
    /// The file's name.
    pub fn name(self) -> &'static str {
        match self {
            TargetSource::Scenario => "scenario",
            TargetSource::Topic => "topic",
        }
    }
}

/// The default `ros2.stale_after` (s).
pub const DEFAULT_STALE_AFTER: f64 = 0.5;

/// `[ros2]`, validated, every default filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct Ros2Settings {
    /// Each agent's namespace (no leading `/`), agent 1 first.
    pub robots: Vec<String>,
    /// The pose topic, relative to each namespace.
    pub pose_topic: String,
    /// The pose's message type.
    pub pose_type: PoseType,
    /// The command topic, relative to each namespace.
    pub cmd_topic: String,
    /// TwistStamped (true) or Twist.
    pub stamped: bool,
    /// Where the target comes from.
    pub target: TargetSource,
    /// The target's topic (absolute).
    pub target_topic: String,
    /// The DDS domain (`None`: `ROS_DOMAIN_ID`, else 0).
    pub domain_id: Option<u16>,
    /// A pose older than this is stale (s).
    pub stale_after: f64,
}

impl Ros2Settings {
    /// The defaults for `n` agents.
    pub fn defaults(n: usize) -> Self {
        Ros2Settings {
            robots: (1..=n).map(|i| format!("robot{i}")).collect(),
            pose_topic: "pose".into(),
            pose_type: PoseType::PoseStamped,
            cmd_topic: "cmd_vel".into(),
            stamped: false,
            target: TargetSource::Scenario,
            target_topic: "/formation/target".into(),
            domain_id: None,
            stale_after: DEFAULT_STALE_AFTER,
        }
    }

    /// Agent i's (0-based) pose topic, `/<ns>/<pose_topic>`.
    pub fn pose_topic_of(&self, i: usize) -> String {
        format!("/{}/{}", self.robots[i], self.pose_topic)
    }

    /// Agent i's (0-based) command topic, `/<ns>/<cmd_topic>`.
    pub fn cmd_topic_of(&self, i: usize) -> String {
        format!("/{}/{}", self.robots[i], self.cmd_topic)
    }
}

/// Why `name` breaks ROS 2's topic-name rules (design.ros2.org, "Topic
/// and Service name mapping"): empty; a character other than ASCII letters,
/// digits, `_` and `/`; a token starting with a digit; `//` or `__`; a
/// trailing `/`. `~` and `{}` substitutions are not taken here.
pub fn name_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("must not be empty".into());
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '/'))
    {
        return Some(format!(
            "`{}` is not a ROS 2 name: `{c}` is not allowed (letters, digits, `_` and `/` only)",
            name.escape_debug()
        ));
    }
    let bad = |why: &str| Some(format!("`{name}` is not a ROS 2 name: {why}"));
    if name.contains("//") {
        return bad("no empty token (`//`)");
    }
    if name.contains("__") {
        return bad("no repeated underscores (`__`)");
    }
    if name.len() > 1 && name.ends_with('/') {
        return bad("it must not end with `/`");
    }
    if name
        .split('/')
        .any(|t| t.starts_with(|c: char| c.is_ascii_digit()))
    {
        return bad("a token must not start with a digit");
    }
    if name == "/" {
        return bad("`/` alone names no topic");
    }
    None
}

fn relative(e: &mut Errs, field: &str, value: Option<&String>, default: &str) -> Option<String> {
    let v = value.map_or(default, |s| s.as_str());
    if let Some(why) = name_problem(v) {
        e.push(field, why);
        return None;
    }
    if v.starts_with('/') {
        e.push(
            field,
            format!(
                "`{v}` is absolute: give a name relative to each robot's namespace (`/<ns>/{}`)",
                v.trim_start_matches('/')
            ),
        );
        return None;
    }
    Some(v.to_string())
}

fn robots(e: &mut Errs, raw: Option<&Vec<String>>, n: Option<usize>) -> Option<Vec<String>> {
    let Some(list) = raw else {
        return n.map(|n| Ros2Settings::defaults(n).robots);
    };
    let mut ok = true;
    if let Some(n) = n
        && list.len() != n
    {
        e.push(
            "ros2.robots",
            format!(
                "{} namespaces for {n} agents: give one per agent, in agent order",
                list.len()
            ),
        );
        ok = false;
    }
    let mut out = Vec::with_capacity(list.len());
    for (k, ns) in list.iter().enumerate() {
        let field = format!("ros2.robots[{k}]");
        if let Some(why) = name_problem(ns) {
            e.push(&field, why);
            ok = false;
            continue;
        }
        let ns = ns.trim_start_matches('/').to_string();
        if let Some(first) = out.iter().position(|o: &String| *o == ns) {
            e.push(
                &field,
                format!(
                    "`{ns}` is agent {}'s namespace already: each robot needs its own",
                    first + 1
                ),
            );
            ok = false;
        }
        out.push(ns);
    }
    ok.then_some(out)
}

/// Checks `[ros2]` for `n` agents (`None` when the formation is already
/// wrong); every error names its key.
pub(super) fn settings(
    e: &mut Errs,
    raw: Option<&RawRos2>,
    n: Option<usize>,
) -> Option<Ros2Settings> {
    let empty = RawRos2::default();
    let raw = raw.unwrap_or(&empty);
    let before = e.0.len();
    let robots = robots(e, raw.robots.as_ref(), n);
    let pose_topic = relative(e, "ros2.pose_topic", raw.pose_topic.as_ref(), "pose");
    let cmd_topic = relative(e, "ros2.cmd_topic", raw.cmd_topic.as_ref(), "cmd_vel");
    let pose_type = match raw.pose_type.as_deref() {
        None | Some("pose_stamped") => PoseType::PoseStamped,
        Some("odometry") => PoseType::Odometry,
        Some(other) => {
            e.push(
                "ros2.pose_type",
                format!("`{other}`: use \"pose_stamped\" (geometry_msgs/PoseStamped) or \"odometry\" (nav_msgs/Odometry)"),
            );
            PoseType::PoseStamped
        }
    };
    let target = match raw.target.as_deref() {
        None | Some("scenario") => TargetSource::Scenario,
        Some("topic") => TargetSource::Topic,
        Some(other) => {
            e.push(
                "ros2.target",
                format!("`{other}`: use \"scenario\" (the scenario's motion) or \"topic\" (ros2.target_topic)"),
            );
            TargetSource::Scenario
        }
    };
    let target_topic = raw.target_topic.as_deref().unwrap_or("/formation/target");
    if let Some(why) = name_problem(target_topic) {
        e.push("ros2.target_topic", why);
    }
    let domain_id = match raw.domain_id {
        None => None,
        // DDS's port mapping (7400 + 250 d) leaves 0..=232 usable.
        Some(d) if (0..=232).contains(&d) => Some(d as u16),
        Some(d) => {
            e.push("ros2.domain_id", format!("{d}: a DDS domain is 0 to 232"));
            None
        }
    };
    let stale_after = raw.stale_after.unwrap_or(DEFAULT_STALE_AFTER);
    if stale_after.is_nan() || stale_after <= 0.0 {
        e.push(
            "ros2.stale_after",
            format!("{stale_after}: must be a positive time (s); `inf` never stops a silent robot"),
        );
    }
    if e.0.len() > before {
        return None;
    }
    Some(Ros2Settings {
        robots: robots?,
        pose_topic: pose_topic?,
        pose_type,
        cmd_topic: cmd_topic?,
        stamped: raw.stamped.unwrap_or(false),
        target,
        target_topic: format!("/{}", target_topic.trim_start_matches('/')),
        domain_id,
        stale_after,
    })
}

#[cfg(test)]
mod tests {
    use super::name_problem;

    #[test]
    fn ros2_names_follow_the_design_rules() {
        for ok in [
            "pose",
            "cmd_vel",
            "/formation/target",
            "robot_1",
            "lab/r2",
            "_x",
        ] {
            assert_eq!(name_problem(ok), None, "{ok}");
        }
        for bad in [
            "", "/", "a//b", "a__b", "pose/", "1robot", "lab/2r", "cmd-vel", "a b", "~/x", "{ns}",
        ] {
            assert!(name_problem(bad).is_some(), "{bad}");
        }
    }
}
