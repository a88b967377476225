//! `[target]`: the motions and the keys each uses.

use super::*;

// ---------------------------------------------------------------- target

#[test]
fn unknown_motion() {
    assert_error(
        &with("target", "motion = \"zigzag\"\n"),
        "target.motion",
        "unknown motion `zigzag`",
    );
    assert_error(
        &with("target", "start = [0.0, 0.0]\n"),
        "target.motion",
        "missing",
    );
}

#[test]
fn motion_keys_are_checked() {
    let circle =
        "motion = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\nomega = 0.1\nstart = [1.0, 0.0]\n";
    assert_error(
        &with("target", circle),
        "target.start",
        "not used by motion `circle`",
    );
    let wp = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0\nstart = [0.0, 0.0]\n";
    assert_error(&with("target", wp), "target.start", "first waypoint");
    assert_error(
        &with(
            "target",
            "motion = \"sine\"\nspeed = 0.2\namplitude = 1.0\n",
        ),
        "target.omega",
        "missing",
    );
    assert_error(
        &with(
            "target",
            "motion = \"linear\"\nvelocity = [1.0, 0.0]\namplitude = 1.0\n",
        ),
        "target.amplitude",
        "not used by motion `linear`",
    );
    assert_error(
        &with(
            "target",
            "motion = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.0\nomega = 0.1\n",
        ),
        "target.radius",
        "> 0",
    );
    assert_error(
        &with("target", "motion = \"static\"\nstart = [1.0]\n"),
        "target.start",
        "[x, y]",
    );
}

#[test]
fn waypoints_are_checked() {
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0\n";
    assert_error(
        &with("target", t),
        "target.points[1]",
        "consecutive waypoints must differ",
    );
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0]]\nspeed = 1.0\n";
    assert_error(&with("target", t), "target.points", "at least 2");
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 0.0\n";
    assert_error(&with("target", t), "target.speed", "> 0");
}

#[test]
fn circle_starts_on_its_circle() {
    let t = "motion = \"circle\"\ncenter = [1.0, 2.0]\nradius = 3.0\nomega = 0.1\nphase = 1.0\n";
    let s = ok(&doc(&[
        ("target", Some(t)),
        (
            "initial",
            Some("random = { region = \"disk\", radius = 2.0, seed = 4 }\n"),
        ),
    ]));
    let p0 = s.target().position(0.0);
    assert!((p0.x - (1.0 + 3.0 * 1f64.cos())).abs() < 1e-15);
    assert!((p0.y - (2.0 + 3.0 * 1f64.sin())).abs() < 1e-15);
    // Random positions are drawn around the target's start.
    for p in s.initial_positions() {
        assert!((*p - p0).norm() <= 2.0);
    }
}
