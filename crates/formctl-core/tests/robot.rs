//! Differential-drive robots: the Robotarium's single-integrator-to-unicycle
//! map against an independent evaluation, the limits, bad input.

use formctl_core::robot::{axle_of, body_si_to_uni, uni_to_si};
use formctl_core::{
    AgentController, ContinuousAngle, CoreError, Gains, LimitFlags, LocalFrame, LocalMeasurement,
    NeighbourSpec, Pose, Unicycle, UnicycleController, Vec2, Wheels, controlled_point, si_to_uni,
    wheel_speeds,
};
use proptest::prelude::*;

/// The controlled point's velocity of a unicycle, by differentiating
/// `p = (x, y) + l (cos theta, sin theta)` along `x' = v cos, y' = v sin,
/// theta' = omega` with std's trigonometry (not the crate's): the
/// Robotarium's `uni_to_si_dyn`, written out independently.
fn point_velocity(theta: f64, v: f64, omega: f64, l: f64) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    (v * c - l * omega * s, v * s + l * omega * c)
}

proptest! {
    #[test]
    fn the_map_produces_the_asked_point_velocity(
        theta in -10.0..10.0f64, ux in -5.0..5.0f64, uy in -5.0..5.0f64, l in 0.001..1.0f64,
    ) {
        let (v, omega) = si_to_uni(theta, Vec2::new(ux, uy), l);
        // The Robotarium's formulas, evaluated independently.
        let v_ref = theta.cos() * ux + theta.sin() * uy;
        let w_ref = (-theta.sin() * ux + theta.cos() * uy) / l;
        prop_assert!((v - v_ref).abs() <= 1e-12 * (1.0 + v_ref.abs()));
        prop_assert!((omega - w_ref).abs() <= 1e-12 * (1.0 + w_ref.abs()));
        // And the inverse: the point then moves with u exactly.
        let (px, py) = point_velocity(theta, v, omega, l);
        prop_assert!((px - ux).abs() <= 1e-12 && (py - uy).abs() <= 1e-12, "{px} {py} vs {ux} {uy}");
        let back = uni_to_si(theta, v, omega, l);
        prop_assert!((back.x - ux).abs() <= 1e-12 && (back.y - uy).abs() <= 1e-12);
    }

    #[test]
    fn the_controlled_point_is_l_ahead_and_back(
        x in -3.0..3.0f64, y in -3.0..3.0f64, theta in -7.0..7.0f64, l in 0.001..1.0f64,
    ) {
        let p = controlled_point(Pose::new(x, y, theta), l);
        prop_assert!(((p.x - x) - l * theta.cos()).abs() <= 1e-14);
        prop_assert!(((p.y - y) - l * theta.sin()).abs() <= 1e-14);
        let a = axle_of(p, theta, l);
        prop_assert!((a.x - x).abs() <= 1e-14 && (a.y - y).abs() <= 1e-14);
        prop_assert_eq!(Pose::new(x, y, theta).axle(), Vec2::new(x, y));
    }

    #[test]
    fn limits_are_never_exceeded_and_keep_the_turning_radius(
        v in -2.0..2.0f64, omega in -40.0..40.0f64,
        max_linear in 0.05..1.0f64, max_angular in 0.5..10.0f64,
        r in 0.005..0.05f64, b in 0.05..0.3f64, max_wheel in 2.0..30.0f64,
    ) {
        let robot = Unicycle::new(0.05, max_linear, max_angular).unwrap()
            .with_wheels(Wheels { wheel_radius: r, axle_length: b, max_wheel_speed: Some(max_wheel) })
            .unwrap();
        let c = robot.limit(v, omega);
        prop_assert!(c.v.abs() <= max_linear * (1.0 + 1e-15));
        prop_assert!(c.omega.abs() <= max_angular * (1.0 + 1e-15));
        let (wr, wl) = robot.wheel_speeds(&c).unwrap();
        prop_assert!(wr.abs() <= max_wheel * (1.0 + 1e-12) && wl.abs() <= max_wheel * (1.0 + 1e-12));
        // The wheel stage scales (v, omega) by one factor in (0, 1]: the
        // turning radius v / omega of the box-clipped command is kept.
        let vb = v.clamp(-max_linear, max_linear);
        let wb = omega.clamp(-max_angular, max_angular);
        prop_assert!((c.v * wb - c.omega * vb).abs() <= 1e-12 * (1.0 + vb.abs() * wb.abs()));
        prop_assert!(c.v * vb >= 0.0 && c.omega * wb >= 0.0);
        // Flags say exactly which limits acted.
        prop_assert_eq!(c.limits.has(LimitFlags::LINEAR), v.abs() > max_linear);
        prop_assert_eq!(c.limits.has(LimitFlags::ANGULAR), omega.abs() > max_angular);
        let (br, bl) = wheel_speeds(vb, wb, robot.wheels().unwrap());
        prop_assert_eq!(c.limits.has(LimitFlags::WHEEL), br.abs().max(bl.abs()) > max_wheel);
        if c.limits.has(LimitFlags::WHEEL) {
            // The faster wheel sits at its limit.
            prop_assert!((wr.abs().max(wl.abs()) - max_wheel).abs() <= 1e-12 * max_wheel);
        } else if !c.limits.any() {
            prop_assert_eq!((c.v, c.omega), (v, omega));
        }
    }
}

#[test]
fn wheel_speeds_follow_the_robotarium_uni_to_diff() {
    // _uni_to_diff: left = (2v - b w) / (2r), right = (2v + b w) / (2r).
    let w = Wheels {
        wheel_radius: 0.016,
        axle_length: 0.105,
        max_wheel_speed: None,
    };
    let (v, om) = (0.13, -1.7);
    let (r, l) = wheel_speeds(v, om, &w);
    assert!((l - (2.0 * v - 0.105 * om) / (2.0 * 0.016)).abs() < 1e-12);
    assert!((r - (2.0 * v + 0.105 * om) / (2.0 * 0.016)).abs() < 1e-12);
}

#[test]
fn gritsbot_constants_are_the_robotarium_simulators() {
    let g = Unicycle::gritsbot();
    assert_eq!(g.projection(), 0.05);
    assert_eq!(g.max_linear(), 0.2);
    assert!((g.max_angular() - 2.0 * (0.016 / 0.11) * (0.2 / 0.016)).abs() < 1e-12);
    let w = g.wheels().unwrap();
    assert_eq!((w.wheel_radius, w.axle_length), (0.016, 0.105));
    assert!((w.max_wheel_speed.unwrap() - 12.5).abs() < 1e-12);
    // At full forward speed both wheels are exactly at their limit.
    let c = g.limit(0.2, 0.0);
    assert!(!c.limits.any());
    let (r, l) = g.wheel_speeds(&c).unwrap();
    assert!((r - 12.5).abs() < 1e-12 && (l - 12.5).abs() < 1e-12);
}

#[test]
fn bad_robots_are_refused_naming_the_field() {
    let field = |e: CoreError| match e {
        CoreError::InvalidGain { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    for l in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(field(Unicycle::new(l, 1.0, 1.0).unwrap_err()), "projection");
    }
    for v in [0.0, -1.0, f64::NAN] {
        assert_eq!(
            field(Unicycle::new(0.05, v, 1.0).unwrap_err()),
            "max_linear"
        );
        assert_eq!(
            field(Unicycle::new(0.05, 1.0, v).unwrap_err()),
            "max_angular"
        );
    }
    let u = Unicycle::new(0.05, f64::INFINITY, f64::INFINITY).unwrap();
    let w = |r, b, m| Wheels {
        wheel_radius: r,
        axle_length: b,
        max_wheel_speed: m,
    };
    assert_eq!(
        field(u.with_wheels(w(0.0, 0.1, None)).unwrap_err()),
        "wheel_radius"
    );
    assert_eq!(
        field(u.with_wheels(w(0.01, -0.1, None)).unwrap_err()),
        "axle_length"
    );
    assert_eq!(
        field(u.with_wheels(w(0.01, 0.1, Some(0.0))).unwrap_err()),
        "max_wheel_speed"
    );
}

#[test]
fn the_body_frame_controller_agrees_with_the_global_evaluation() {
    // A robot at pose (x, y, theta) around a target, one neighbour: the
    // controller fed body-frame measurements must give the same (v, omega)
    // as the law evaluated in its own frame and mapped by si_to_uni.
    let gains = Gains::new(0.5, 1.0, -1.0, 1.1).unwrap();
    let specs = [NeighbourSpec {
        weight: 1.0,
        spacing: 0.9,
    }];
    let l = 0.05;
    let robot = Unicycle::new(l, f64::INFINITY, f64::INFINITY).unwrap();
    for (k, theta) in [0.3, -2.0, 2.9, 5.0].into_iter().enumerate() {
        let pose = Pose::new(1.2 - 0.3 * k as f64, -0.4 + 0.2 * k as f64, theta);
        let p = controlled_point(pose, l);
        let (p0, v0, q) = (
            Vec2::new(0.1, 0.2),
            Vec2::new(0.3, -0.1),
            Vec2::new(-0.5, 0.9),
        );
        // Reference: the law in its own frame, global u, the Robotarium map.
        let mut a1 = [ContinuousAngle::start(0.0)];
        let mut law = AgentController::new(gains, 1.5, &specs, &mut a1).unwrap();
        let frame = LocalFrame::of_agent(p, p0).unwrap();
        let m = LocalMeasurement {
            target: frame.measure_point(p, p0),
            target_velocity: frame.to_local(v0),
        };
        let u = frame.to_global(
            law.command(&m, &[frame.measure_point(p, q)])
                .unwrap()
                .velocity,
        );
        let (v_ref, w_ref) = si_to_uni(theta, u, l);
        // The robot: everything in its body frame.
        let body = LocalFrame::from_angle(theta);
        let mut a2 = [ContinuousAngle::start(0.0)];
        let law2 = AgentController::new(gains, 1.5, &specs, &mut a2).unwrap();
        let mut c = UnicycleController::new(law2, robot);
        let mut scratch = [Vec2::ZERO];
        let out = c
            .command(
                body.measure_point(p, p0),
                body.to_local(v0),
                &[body.measure_point(p, q)],
                &mut scratch,
            )
            .unwrap();
        assert!(
            (out.command.v - v_ref).abs() < 1e-12,
            "{} {}",
            out.command.v,
            v_ref
        );
        assert!(
            (out.command.omega - w_ref).abs() < 1e-11,
            "{} {}",
            out.command.omega,
            w_ref
        );
        assert_eq!(
            body_si_to_uni(out.point_velocity, l),
            (out.command.v, out.command.omega)
        );
    }
}

/// A command exactly at a limit is not clipped and the limit is not
/// reported as acting; just beyond it, it is.
#[test]
fn a_command_at_a_limit_does_not_count_as_limited() {
    let robot = Unicycle::new(0.05, 0.2, 3.0).unwrap();
    let at = robot.limit(0.2, -3.0);
    assert_eq!((at.v, at.omega), (0.2, -3.0));
    assert!(!at.limits.any(), "{:?}", at.limits);
    let beyond = robot.limit(0.2 + 1e-12, -3.0 - 1e-12);
    assert_eq!((beyond.v, beyond.omega), (0.2, -3.0));
    assert!(beyond.limits.has(LimitFlags::LINEAR) && beyond.limits.has(LimitFlags::ANGULAR));
}
