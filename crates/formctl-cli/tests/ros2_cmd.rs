//! `formctl ros2` and `formctl run --mcap` in a build without DDS
//! (`--no-default-features`; `scripts/test-all` runs this build too). The
//! commands over DDS are tested against Cyclone DDS in formctl-py's
//! tests/test_ros2.py, the MCAP's content in tests/test_mcap.py.

#[cfg(not(feature = "dds"))]
use crate::common::{Scratch, formctl, shipped};

/// Without DDS, `formctl ros2 node` and `formctl ros2 robots` exit 1 and
/// say that this build has no DDS, before reading the scenario.
#[cfg(not(feature = "dds"))]
#[test]
fn ros2_without_dds_is_refused_naming_the_feature() {
    for cmd in ["node", "robots"] {
        let o = formctl(&["ros2", cmd, "no-such-file.toml"]);
        o.expect_code(1).stderr_has(&[
            &format!("formctl ros2 {cmd}"),
            "built without DDS",
            "--features dds",
        ]);
    }
}

/// Without DDS, `formctl run --mcap` still writes `run.mcap` (the MCAP
/// writer needs no DDS): an MCAP file, with a pose channel per robot.
#[cfg(not(feature = "dds"))]
#[test]
fn run_mcap_without_dds_writes_run_mcap() {
    let s = Scratch::new("mcap_without_dds");
    let dir = s.path("out");
    let scenario = shipped("polygon-chain");
    formctl(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--set".as_ref(),
        "simulation.duration=1".as_ref(),
        "--mcap".as_ref(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
    .expect_code(0);
    let bytes = std::fs::read(dir.join("run.mcap")).expect("run.mcap written");
    let magic = b"\x89MCAP0\r\n";
    assert!(bytes.starts_with(magic) && bytes.ends_with(magic));
    let has = |s: &str| bytes.windows(s.len()).any(|w| w == s.as_bytes());
    assert!(has("/robot1/pose") && has("geometry_msgs/msg/PoseStamped"));
}
