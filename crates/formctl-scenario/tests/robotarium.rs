//! The Robotarium's robots and the barrier certificates as scenario keys:
//! what a profile sets, what a key beside it overrides, every refusal with
//! its key; and the runs against second statements of the testbed's rules
//! (its Euler step, its counts), written here from the simulator's code,
//! not through formctl's.

use formctl_core::testbed::{Profile, Testbed};
use formctl_core::{Pose, Vec2};
use formctl_scenario::scenario::{SHIPPED, Scenario, parse_scenario_with_overrides};
use formctl_sim::engine::Recording;
use formctl_sim::variants::{Barrier, RobotModel, Stepping};
use formctl_sim::{Mode, Simulation};

fn shipped() -> &'static str {
    SHIPPED
        .iter()
        .find(|(n, _)| *n == "robotarium.toml")
        .map(|(_, t)| *t)
        .expect("robotarium.toml is shipped")
}

fn load(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    parse_scenario_with_overrides(shipped(), &sets).unwrap_or_else(|e| panic!("{sets:?}:\n{e}"))
}

#[track_caller]
fn refused(sets: &[&str], key: &str, fragment: &str) {
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match parse_scenario_with_overrides(shipped(), &owned) {
        Ok(_) => panic!("{sets:?} was accepted"),
        Err(errors) => assert!(
            errors
                .iter()
                .any(|e| e.field == key && e.message.contains(fragment)),
            "{sets:?}: no error on `{key}` with {fragment:?}:\n{errors}"
        ),
    }
}

/// The shipped file is the gternal profile with a centralized barrier: the
/// profile sets the mode, the period, Euler stepping and every robot key,
/// the robot's own limits a margin below the testbed's; the resolved file
/// writes it all and reads back to the same bytes.
#[test]
fn a_profile_sets_the_testbeds_robots_and_the_resolved_file_round_trips() {
    let s = load(&[]);
    assert_eq!(
        s.simulation().mode,
        Mode::Sampled {
            period: Testbed::TIME_STEP
        }
    );
    let RobotModel::Unicycle {
        robot,
        stepping,
        testbed: Some(t),
        ..
    } = &s.variants().robot
    else {
        panic!("a profile makes unicycles with a testbed")
    };
    assert_eq!(*stepping, Stepping::Euler);
    assert_eq!(t.testbed, Profile::Gternal.testbed());
    let keep = 1.0 - t.margin;
    assert_eq!(t.margin, 1e-3);
    assert_eq!(robot.max_linear(), keep * 0.2);
    assert_eq!(
        robot.max_angular(),
        keep * 2.0 * (0.016 / 0.11) * (0.2 / 0.016)
    );
    let w = robot.wheels().unwrap();
    assert_eq!((w.wheel_radius, w.axle_length), (0.016, 0.11));
    assert_eq!(w.max_wheel_speed, Some(keep * 12.5));
    assert_eq!(robot.projection(), 0.05);
    let safety = s.variants().safety.expect("the shipped file has a barrier");
    assert_eq!(safety.barrier, Barrier::Centralized);
    // gternal: 0.135 + 2 |0.05 - 0.025| - 0.05.
    assert!((safety.safety_radius - 0.135).abs() < 1e-15);
    assert_eq!(safety.magnitude_limit, 0.2);
    assert_eq!(safety.arena, Some(formctl_core::barrier::Arena::ROBOTARIUM));
    let resolved = s.to_resolved_toml();
    for line in [
        "profile = \"gternal\"",
        "limit_margin = 0.001",
        "stepping = \"euler\"",
        "axle_length = 0.11",
        "barrier = \"centralized\"",
        "arena = [-1.6, 1.6, -1.0, 1.0]",
    ] {
        assert!(resolved.contains(line), "{line} missing:\n{resolved}");
    }
    let again = formctl_scenario::scenario::parse_scenario(&resolved).unwrap();
    assert_eq!(again.to_resolved_toml(), resolved);
    assert_eq!(again.variants().safety, s.variants().safety);
}

/// A key beside a profile overrides it in the robot and the testbed's rules
/// alike; the gritsbot's own defaults differ where the simulators do.
#[test]
fn keys_beside_a_profile_override_it() {
    let s = load(&["robot.axle_length=0.105", "robot.limit_margin=0.01"]);
    let RobotModel::Unicycle {
        robot,
        testbed: Some(t),
        ..
    } = &s.variants().robot
    else {
        panic!()
    };
    assert_eq!(t.testbed.axle_length, 0.105);
    assert_eq!(robot.wheels().unwrap().axle_length, 0.105);
    assert_eq!(robot.max_linear(), 0.99 * 0.2);
    let g = load(&["robot.profile=gritsbot"]);
    let RobotModel::Unicycle {
        testbed: Some(t), ..
    } = &g.variants().robot
    else {
        panic!()
    };
    assert_eq!(t.testbed, Profile::Gritsbot.testbed());
    assert!(!t.testbed.clip_wheels);
    assert_eq!(
        (t.testbed.collision_offset, t.testbed.collision_distance),
        (0.0, 0.11)
    );
    // gritsbot: 0.11 + 2 |0.05 - 0| - 0.05.
    assert!((g.variants().safety.unwrap().safety_radius - 0.16).abs() < 1e-15);
    let exact = load(&["simulation.stepping=exact"]);
    let RobotModel::Unicycle { stepping, .. } = &exact.variants().robot else {
        panic!()
    };
    assert_eq!(*stepping, Stepping::Exact);
}

/// Every bad key is refused with its name and the reason.
#[test]
fn bad_profile_and_safety_keys_are_refused_with_the_key() {
    refused(
        &["robot.profile=khepera"],
        "robot.profile",
        "unknown profile",
    );
    refused(
        &["robot.model=single-integrator"],
        "robot.model",
        "differential-drive",
    );
    refused(
        &["simulation.mode=continuous"],
        "simulation.mode",
        "steps the robots every 0.033 s",
    );
    refused(
        &["robot.limit_margin=0.5"],
        "robot.limit_margin",
        "[0, 0.5)",
    );
    refused(
        &["robot.limit_margin=-0.1"],
        "robot.limit_margin",
        "[0, 0.5)",
    );
    refused(&["robot.max_wheel_speed=0"], "robot.max_wheel_speed", "> 0");
    refused(
        &["simulation.stepping=rk4"],
        "simulation.stepping",
        "unknown stepping",
    );
    refused(&["safety.barrier=cbf"], "safety.barrier", "unknown barrier");
    refused(
        &["safety.safety_radius=0"],
        "safety.safety_radius",
        "must be a finite number > 0",
    );
    refused(
        &["safety.safety_radius=-0.1"],
        "safety.safety_radius",
        "must be a finite number > 0",
    );
    refused(
        &["safety.safety_radius=0.3"],
        "safety.safety_radius",
        "larger than the formation allows",
    );
    refused(
        &["safety.barrier=local"],
        "safety.sensing_radius",
        "missing",
    );
    refused(
        &["safety.barrier=local", "safety.sensing_radius=0.1"],
        "safety.sensing_radius",
        "farther than the barrier's radius",
    );
    refused(&["safety.barrier_gain=0"], "safety.barrier_gain", "> 0");
    refused(
        &["safety.arena=[0.0, 1.0, -1.0, 1.0]"],
        "safety.arena",
        "starts outside the arena",
    );
    refused(
        &["safety.arena=[0.0, 1.0, 1.0]"],
        "safety.arena",
        "four finite numbers",
    );
    // Without a profile: the margin means nothing, nor does Euler stepping
    // for single integrators.
    let paper = formctl_scenario::scenario::PAPER_SAMPLED;
    let bad = |sets: &[&str], key: &str| {
        let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = parse_scenario_with_overrides(paper, &owned).unwrap_err();
        assert!(e.iter().any(|x| x.field == key), "{sets:?}: {e}");
    };
    bad(&["robot.limit_margin=0.01"], "robot.limit_margin");
    bad(&["simulation.stepping=euler"], "simulation.stepping");
    bad(&["safety.barrier=centralized"], "safety.safety_radius");
}

/// Without a barrier the other `[safety]` keys are kept, unused, and said
/// to be: `--set safety.barrier=none` runs a file with a barrier without it.
#[test]
fn safety_keys_without_a_barrier_are_ignored_and_said_to_be() {
    let s = load(&["safety.barrier=none"]);
    assert!(s.variants().safety.is_none());
    assert!(
        s.warnings()
            .iter()
            .any(|w| w.starts_with("safety.barrier:") && w.contains("safety.barrier_gain")),
        "{:?}",
        s.warnings()
    );
}

fn record(s: &Scenario) -> (formctl_sim::RunReport, Recording) {
    let sim: Simulation = s.simulation_spec().unwrap();
    let mut rec = Recording::default();
    let report = sim.run(&mut rec).unwrap();
    (report, rec)
}

/// The Euler stepping is the simulator's step, restated here from its code
/// (`poses[0] + time_step * cos(poses[2]) * v`, ..., `arctan2(sin, cos)`):
/// every recorded pose follows from the one before and the command the
/// robot drove, bit for bit; the run takes whole steps of 0.033 s.
#[test]
fn every_step_is_the_testbeds_euler_step() {
    let s = load(&["simulation.output_interval=0.033", "simulation.duration=20"]);
    let (report, rec) = record(&s);
    assert!(report.divergence.is_none());
    let robots = rec.robot.as_ref().unwrap();
    let n = s.agents();
    let dt = 0.033;
    assert_eq!(rec.len(), 606 + 1, "floor(20 / 0.033) = 606 whole steps");
    assert_eq!(rec.t[606], 606.0 * dt);
    for r in 0..rec.len() - 1 {
        assert_eq!(rec.t[r], r as f64 * dt);
        for i in 0..n {
            let k = r * n + i;
            let (a, th) = (robots.axle[k], robots.theta[k]);
            let (v, w) = (robots.v[k], robots.omega[k]);
            let th1 = th + dt * w;
            let next = (
                a.x + dt * libm::cos(th) * v,
                a.y + dt * libm::sin(th) * v,
                libm::atan2(libm::sin(th1), libm::cos(th1)),
            );
            let got = (
                robots.axle[k + n].x,
                robots.axle[k + n].y,
                robots.theta[k + n],
            );
            assert_eq!(
                (next.0.to_bits(), next.1.to_bits(), next.2.to_bits()),
                (got.0.to_bits(), got.1.to_bits(), got.2.to_bits()),
                "record {r}, robot {}",
                i + 1
            );
        }
    }
}

/// The verdict's counts, recounted from the recorded poses and commands by
/// the simulator's rules restated here: robots outside the arena summed over
/// robots, pairs of collision points at most the collision distance apart
/// summed over pairs, steps with a wheel over its limit (the simulator's
/// `(1 / (2 r)) (2 v -+ b omega)`); over runs that collide, leave the arena
/// and exceed the wheels.
#[test]
fn the_testbeds_counts_recounted_from_the_recording() {
    let cases: [&[&str]; 3] = [
        // gternal, no barrier, a start that collides.
        &["safety.barrier=none", "initial.random.seed=0"],
        // gritsbot, no barrier, no margin: commands on the wheel limit.
        &[
            "robot.profile=gritsbot",
            "safety.barrier=none",
            "robot.limit_margin=0",
        ],
        // The target near a wall: the formation leaves the arena.
        &[
            "safety.barrier=none",
            "target.start=[1.2, 0.3]",
            "initial.random.half_width=0.3",
        ],
    ];
    let mut seen = [0u64; 3];
    for sets in cases {
        let mut all = vec!["simulation.output_interval=0.033", "simulation.duration=40"];
        all.extend_from_slice(sets);
        let s = load(&all);
        let (report, rec) = record(&s);
        let v = report
            .robot
            .as_ref()
            .unwrap()
            .testbed
            .expect("a profile's verdict");
        let RobotModel::Unicycle {
            testbed: Some(t), ..
        } = &s.variants().robot
        else {
            panic!()
        };
        let tb = t.testbed;
        let robots = rec.robot.as_ref().unwrap();
        let n = s.agents();
        let (mut outside, mut close, mut actuator) = (0u64, 0u64, 0u64);
        for r in 0..rec.len() - 1 {
            let poses: Vec<Pose> = (0..n)
                .map(|i| {
                    let k = r * n + i;
                    Pose::new(robots.axle[k].x, robots.axle[k].y, robots.theta[k])
                })
                .collect();
            outside += poses
                .iter()
                .filter(|p| p.x < -1.6 || p.x > 1.6 || p.y < -1.0 || p.y > 1.0)
                .count() as u64;
            let point = |p: &Pose| {
                Vec2::new(
                    p.x + tb.collision_offset * libm::cos(p.theta),
                    p.y + tb.collision_offset * libm::sin(p.theta),
                )
            };
            for i in 0..n {
                for j in i + 1..n {
                    let d = point(&poses[i]) - point(&poses[j]);
                    close += u64::from(libm::sqrt(d.x * d.x + d.y * d.y) <= tb.collision_distance);
                }
            }
            let over = (0..n).any(|i| {
                let k = r * n + i;
                let (vv, w) = (robots.v[k], robots.omega[k]);
                let f = 1.0 / (2.0 * tb.wheel_radius);
                let left = f * (2.0 * vv - tb.axle_length * w);
                let right = f * (2.0 * vv + tb.axle_length * w);
                left.abs() > 12.5 || right.abs() > 12.5
            });
            actuator += u64::from(over);
        }
        assert_eq!(v.iterations, (rec.len() - 1) as u64);
        assert_eq!(
            (v.outside, v.too_close, v.actuator),
            (outside, close, actuator),
            "{sets:?}"
        );
        seen[0] += outside;
        seen[1] += close;
        seen[2] += actuator;
    }
    assert!(
        seen.iter().all(|&c| c > 0),
        "every count was exercised: {seen:?}"
    );
}

/// With the barrier, the shipped file's robots never come within its radius
/// at a control step, and the testbed counts nothing.
#[test]
fn the_shipped_barrier_keeps_the_robots_apart() {
    let s = load(&[]);
    let (report, _) = record(&s);
    let f = report.safety.unwrap();
    assert!(f.min_distance >= f.radius, "{f:?}");
    assert_eq!(f.infeasible_steps, 0);
    let v = report.robot.unwrap().testbed.unwrap();
    assert_eq!((v.too_close, v.outside, v.actuator), (0, 0, 0));
}
