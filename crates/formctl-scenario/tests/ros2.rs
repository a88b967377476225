//! `[ros2]`: every default, a full table resolved and read back, and bad
//! input refused with the key named.

use formctl_scenario::scenario::ros2::{PoseType, TargetSource};
use formctl_scenario::scenario::{
    PAPER_SAMPLED, Ros2Settings, parse_scenario, parse_scenario_with_overrides,
};

fn with(sets: &[&str]) -> Result<formctl_scenario::scenario::Scenario, Vec<(String, String)>> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    parse_scenario_with_overrides(PAPER_SAMPLED, &sets).map_err(|e| {
        e.errors()
            .iter()
            .map(|x| (x.field.clone(), x.message.clone()))
            .collect()
    })
}

fn refused(sets: &[&str], field: &str) -> String {
    let errors = with(sets).expect_err("refused");
    let hit = errors.iter().find(|(f, _)| f == field);
    hit.unwrap_or_else(|| panic!("{sets:?}: no error on {field}: {errors:?}"))
        .1
        .clone()
}

#[test]
fn without_the_table_every_default_holds() {
    let s = parse_scenario(PAPER_SAMPLED).unwrap();
    let r = s.ros2();
    assert_eq!(*r, Ros2Settings::defaults(7));
    assert_eq!(r.robots[6], "robot7");
    assert_eq!(r.pose_topic_of(0), "/robot1/pose");
    assert_eq!(r.cmd_topic_of(6), "/robot7/cmd_vel");
    assert_eq!(r.pose_type, PoseType::PoseStamped);
    assert_eq!(r.target, TargetSource::Scenario);
    assert_eq!(r.target_topic, "/formation/target");
    assert!(!r.stamped && r.domain_id.is_none() && r.stale_after == 0.5);
    // The resolved file leaves the table out, as before it existed.
    assert!(!s.to_resolved_toml().contains("[ros2]"));
}

#[test]
fn a_full_table_resolves_and_reads_back() {
    let s = with(&[
        r#"ros2.robots=["/tb1", "tb2", "tb3", "tb4", "tb5", "tb6", "lab/tb7"]"#,
        "ros2.pose_topic=mocap/pose",
        "ros2.pose_type=odometry",
        "ros2.cmd_topic=cmd_vel_unstamped",
        "ros2.stamped=true",
        "ros2.target=topic",
        "ros2.target_topic=leader/pose",
        "ros2.domain_id=42",
        "ros2.stale_after=0.25",
    ])
    .unwrap();
    let r = s.ros2();
    assert_eq!(r.robots[0], "tb1");
    assert_eq!(r.pose_topic_of(6), "/lab/tb7/mocap/pose");
    assert_eq!(r.target_topic, "/leader/pose");
    assert_eq!(
        (r.pose_type, r.stamped, r.domain_id, r.stale_after),
        (PoseType::Odometry, true, Some(42), 0.25)
    );
    let text = s.to_resolved_toml();
    let again = parse_scenario(&text).unwrap();
    assert_eq!(again.ros2(), r);
    assert_eq!(again.to_resolved_toml(), text);
}

#[test]
fn bad_ros2_input_is_refused_naming_the_key() {
    let m = refused(&[r#"ros2.robots=["a", "b"]"#], "ros2.robots");
    assert!(m.contains("2 namespaces for 7 agents"), "{m}");
    let m = refused(
        &[r#"ros2.robots=["a", "b", "c", "d", "e", "f", "a"]"#],
        "ros2.robots[6]",
    );
    assert!(m.contains("agent 1's namespace already"), "{m}");
    refused(
        &[r#"ros2.robots=["a", "b", "c", "d", "e", "f", "7g"]"#],
        "ros2.robots[6]",
    );
    for bad in ["pose//x", "pose-x", "pose/", "2pose", "po__se"] {
        refused(&[&format!("ros2.pose_topic={bad}")], "ros2.pose_topic");
        refused(&[&format!("ros2.cmd_topic={bad}")], "ros2.cmd_topic");
    }
    let m = refused(&["ros2.cmd_topic=/cmd_vel"], "ros2.cmd_topic");
    assert!(m.contains("relative"), "{m}");
    refused(&["ros2.target_topic=a b"], "ros2.target_topic");
    let m = refused(&["ros2.stale_after=-1"], "ros2.stale_after");
    assert!(m.contains("positive"), "{m}");
    refused(&["ros2.stale_after=0"], "ros2.stale_after");
    refused(&["ros2.pose_type=pose"], "ros2.pose_type");
    refused(&["ros2.target=leader"], "ros2.target");
    refused(&["ros2.domain_id=233"], "ros2.domain_id");
    refused(&["ros2.domain_id=-1"], "ros2.domain_id");
    // Every error at once.
    let errors = with(&["ros2.stale_after=-1", "ros2.pose_topic=a//b"]).unwrap_err();
    assert!(errors.len() >= 2, "{errors:?}");
}
