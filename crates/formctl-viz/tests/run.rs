//! RunData's unicycle and barrier parts: checked against the records,
//! headings wrapped without losing a turn's direction, labels that say the
//! numbers.

use std::f64::consts::{PI, TAU};

use formctl_core::Vec2;
use formctl_viz::run::{short_number, wrap_angle};
use formctl_viz::{Robots, RunData, SafetyRadius};

#[test]
fn wrapped_headings_keep_their_direction_and_wrapped_ones_are_unchanged() {
    for k in -2000..=2000 {
        let th = f64::from(k) * 0.0137;
        let w = wrap_angle(th);
        assert!((-PI..=PI).contains(&w), "{th} -> {w}");
        assert!(
            (th - w).sin().abs() < 1e-12
                && ((th - w) / TAU - ((th - w) / TAU).round()).abs() < 1e-12,
            "{th} -> {w}"
        );
        if (-PI..=PI).contains(&th) {
            assert_eq!(w.to_bits(), th.to_bits(), "{th} moved");
        }
    }
}

#[test]
fn labels_say_the_distance_with_four_digits() {
    assert_eq!(short_number(0.135 + 0.05), "0.185");
    assert_eq!(short_number(0.3), "0.3");
    assert_eq!(short_number(300.0), "300");
    assert_eq!(short_number(12345.6), "12346");
    assert_eq!(short_number(1.23456e-5), "0.00001235");
    assert_eq!(short_number(-2.5), "-2.5");
    let robots = SafetyRadius {
        distance: 0.135 + 0.05,
        safety_radius: 0.135,
        projection: Some(0.05),
    };
    assert_eq!(robots.circle_radius(), 0.5 * (0.135 + 0.05));
    assert_eq!(
        robots.label(),
        "safety radius D_s + l = 0.185 (○ radius half)"
    );
    assert!(robots.description().starts_with(
        "safety radius D_s + l = 0.135 + 0.05 = 0.185 between controlled points: a circle of radius 0.0925 around each point"
    ));
    let points = SafetyRadius {
        distance: 0.3,
        safety_radius: 0.3,
        projection: None,
    };
    assert_eq!(points.label(), "safety radius D_s = 0.3 (○ radius D_s/2)");
    assert!(
        points
            .description()
            .starts_with("safety radius D_s = 0.3: a circle of radius 0.15")
    );
}

#[test]
fn headings_and_the_safety_distance_are_checked_against_the_run() {
    let t = [0.0, 1.0];
    let target = [Vec2::new(0.0, 0.0); 2];
    let positions = [Vec2::new(1.0, 0.0); 4];
    let headings = [0.0, 1.0, 2.0, 3.0];
    let run = RunData {
        title: "",
        t: &t,
        target: &target,
        positions: &positions,
        agents: 2,
        formation: &[],
        robots: Some(Robots {
            headings: &headings,
            projection: 0.05,
        }),
        safety: Some(SafetyRadius {
            distance: 0.2,
            safety_radius: 0.15,
            projection: Some(0.05),
        }),
    };
    run.validate().unwrap();
    assert_eq!(
        run.heading(1, 0),
        Some(2.0),
        "record-major, as the positions"
    );
    assert_eq!(
        RunData {
            robots: None,
            ..run
        }
        .heading(1, 0),
        None
    );
    let short = RunData {
        robots: Some(Robots {
            headings: &headings[..3],
            projection: 0.05,
        }),
        ..run
    };
    assert!(
        short
            .validate()
            .unwrap_err()
            .to_string()
            .contains("3 headings for 2 records of 2 robots")
    );
    for l in [0.0, -1.0, f64::NAN] {
        let bad = RunData {
            robots: Some(Robots {
                headings: &headings,
                projection: l,
            }),
            ..run
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("projection"),
            "{l}"
        );
    }
    for d in [0.0, -0.1, f64::INFINITY] {
        let bad = RunData {
            safety: Some(SafetyRadius {
                distance: d,
                safety_radius: 0.15,
                projection: None,
            }),
            ..run
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("safety distance"),
            "{d}"
        );
    }
}
