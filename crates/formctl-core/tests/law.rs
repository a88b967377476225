//! The frame, alphahat, the tracker and the law, each checked against an
//! independent computation in global coordinates.

use approx::assert_abs_diff_eq;
use core::f64::consts::PI;
use formctl_core::{
    AgentController, ContinuousAngle, CoreError, Direction, Gains, HeldCommand, LocalFrame,
    LocalMeasurement, NeighbourSpec, TWO_PI, Vec2, alphahat, law, wrap_to_pi, wrap_to_two_pi,
};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Vec2> {
    (-50.0..50.0f64, -50.0..50.0f64).prop_map(|(x, y)| Vec2::new(x, y))
}

/// Circular distance between two angles.
fn angle_gap(a: f64, b: f64) -> f64 {
    let d = wrap_to_two_pi(a - b);
    d.min(TWO_PI - d)
}

fn gains() -> impl Strategy<Value = Gains> {
    (
        0.05..3.0f64,
        0.05..3.0f64,
        prop_oneof![-3.0..-0.05f64, 0.05..3.0f64],
        -3.0..3.0f64,
    )
        .prop_map(|(l, g, m, c)| Gains::new(l, g, m, c).unwrap())
}

proptest! {
    #[test]
    fn frame_maps_the_target_to_minus_rho_zero(agent in point(), target in point()) {
        let rho = (agent - target).norm();
        prop_assume!(rho > 1e-6);
        let frame = LocalFrame::of_agent(agent, target).unwrap();
        let p0 = frame.measure_point(agent, target);
        prop_assert!((p0.x + rho).abs() <= 1e-12 * rho.max(1.0));
        prop_assert!(p0.y.abs() <= 1e-12 * rho.max(1.0));
        // Phi is a rotation: to_global inverts to_local, norms are kept.
        let v = Vec2::new(agent.y - 3.0, target.x + 1.0);
        let back = frame.to_global(frame.to_local(v));
        prop_assert!((back - v).norm() <= 1e-12 * v.norm().max(1.0));
        prop_assert!((frame.to_local(v).norm() - v.norm()).abs() <= 1e-12 * v.norm().max(1.0));
        // The frame's angle is the global angle of p_i - p_0 [def:rotateM].
        let alpha = (agent.y - target.y).atan2(agent.x - target.x);
        prop_assert!(angle_gap(frame.angle(), alpha) <= 1e-12);
        let phi = LocalFrame::from_angle(alpha);
        prop_assert!((phi.cos() - frame.cos()).abs() <= 1e-12);
        prop_assert!((phi.sin() - frame.sin()).abs() <= 1e-12);
    }

    #[test]
    fn alphahat_is_the_global_angle_difference(i in point(), j in point(), target in point()) {
        prop_assume!((i - target).norm() > 1e-3 && (j - target).norm() > 1e-3);
        let frame = LocalFrame::of_agent(i, target).unwrap();
        let local = alphahat(frame.measure_point(i, target), frame.measure_point(i, j));
        prop_assert!((0.0..TWO_PI).contains(&local));
        let a_i = (i.y - target.y).atan2(i.x - target.x);
        let a_j = (j.y - target.y).atan2(j.x - target.x);
        let global = wrap_to_two_pi(a_j - a_i);
        prop_assert!(angle_gap(local, global) <= 1e-12, "local {local}, global {global}");
    }

    #[test]
    fn local_law_rotated_back_is_the_global_closed_form(
        g in gains(), agent in point(), target in point(), v0 in point(),
        radius in 0.1..20.0f64, f in -3.0..3.0f64,
    ) {
        prop_assume!((agent - target).norm() > 1e-3);
        let frame = LocalFrame::of_agent(agent, target).unwrap();
        let m = LocalMeasurement {
            target: frame.measure_point(agent, target),
            target_velocity: frame.to_local(v0),
        };
        let u = frame.to_global(law::command(&g, radius, &m, f));
        // [control:global]: u_i = -lambda f [[gamma l, -mu], [mu, gamma l]] p_i0 + v_0,
        // p_i0 = p_0 - p_i, l = R^2 - |p_i0|^2.
        let p = target - agent;
        let l = radius * radius - p.norm_squared();
        let gl = g.gamma() * l;
        let expected = Vec2::new(
            -g.lambda() * f * (gl * p.x - g.mu() * p.y) + v0.x,
            -g.lambda() * f * (g.mu() * p.x + gl * p.y) + v0.y,
        );
        let scale = expected.norm().max(1.0);
        prop_assert!((u - expected).norm() <= 1e-10 * scale, "{u:?} vs {expected:?}");
    }

    #[test]
    fn polar_rates_are_the_papers(
        g in gains(), agent in point(), target in point(), v0 in point(),
        radius in 0.1..20.0f64, f in -3.0..3.0f64,
    ) {
        prop_assume!((agent - target).norm() > 1e-2);
        let frame = LocalFrame::of_agent(agent, target).unwrap();
        let m = LocalMeasurement {
            target: frame.measure_point(agent, target),
            target_velocity: frame.to_local(v0),
        };
        let u = frame.to_global(law::command(&g, radius, &m, f));
        let r = agent - target;
        let rel = u - v0;
        let rho = r.norm();
        let rho_dot = r.dot(rel) / rho;
        let alpha_dot = r.cross(rel) / (rho * rho);
        // [system:rho], [system:alpha]
        let rho_expected = g.lambda() * g.gamma() * rho * (radius * radius - rho * rho) * f;
        let alpha_expected = g.lambda() * g.mu() * f;
        prop_assert!((rho_dot - rho_expected).abs() <= 1e-10 * rho_expected.abs().max(1.0));
        prop_assert!((alpha_dot - alpha_expected).abs() <= 1e-10 * alpha_expected.abs().max(1.0));
    }

    #[test]
    fn tracker_recovers_a_continuous_angle(start in -10.0..10.0f64, steps in proptest::collection::vec(-3.0..3.0f64, 1..200)) {
        // A true continuous angle moving by less than pi per reading is
        // recovered exactly from its wrapped readings.
        let mut truth = wrap_to_two_pi(start);
        let mut tracker = ContinuousAngle::start(truth);
        for s in steps {
            truth += s;
            let v = tracker.update(wrap_to_two_pi(truth));
            prop_assert!((v - truth).abs() <= 1e-9, "{v} vs {truth}");
        }
    }
}

#[test]
fn wrapping_stays_in_range_and_keeps_in_range_values() {
    assert_eq!(wrap_to_two_pi(1.25), 1.25);
    assert_eq!(wrap_to_two_pi(0.0), 0.0);
    assert_abs_diff_eq!(wrap_to_two_pi(-0.5), TWO_PI - 0.5, epsilon = 1e-15);
    assert_abs_diff_eq!(wrap_to_two_pi(7.0), 7.0 - TWO_PI, epsilon = 1e-15);
    // A tiny negative number would round up to 2 pi; it must come back as 0.
    let w = wrap_to_two_pi(-1e-18);
    assert!((0.0..TWO_PI).contains(&w));
    assert_eq!(wrap_to_pi(PI), PI);
    assert_abs_diff_eq!(wrap_to_pi(-PI), PI, epsilon = 1e-15);
    assert_abs_diff_eq!(wrap_to_pi(3.0 * PI / 2.0), -PI / 2.0, epsilon = 1e-15);
}

#[test]
fn alphahat_follows_the_papers_sign_rule() {
    // Agent i at angle 0, j at +90 degrees: counter-clockwise quarter turn.
    let target = Vec2::new(1.0, 2.0);
    let i = target + Vec2::new(2.0, 0.0);
    let frame = LocalFrame::of_agent(i, target).unwrap();
    let p0 = frame.measure_point(i, target);
    let up = frame.measure_point(i, target + Vec2::new(0.0, 5.0));
    let down = frame.measure_point(i, target + Vec2::new(0.0, -5.0));
    assert_abs_diff_eq!(alphahat(p0, up), PI / 2.0, epsilon = 1e-14);
    // Negative cross product: 2 pi minus the inner-product angle.
    assert_abs_diff_eq!(alphahat(p0, down), 3.0 * PI / 2.0, epsilon = 1e-14);
    // Same ray: 0, not 2 pi.
    assert_eq!(
        alphahat(p0, frame.measure_point(i, target + Vec2::new(7.0, 0.0))),
        0.0
    );
}

#[test]
fn gains_refuse_what_the_paper_excludes() {
    let bad = [
        (0.0, 1.0, 1.0, 1.0, "lambda"),
        (-1.0, 1.0, 1.0, 1.0, "lambda"),
        (1.0, 0.0, 1.0, 1.0, "gamma"),
        (1.0, 1.0, 0.0, 1.0, "mu"),
        (f64::NAN, 1.0, 1.0, 1.0, "lambda"),
        (1.0, f64::INFINITY, 1.0, 1.0, "gamma"),
        (1.0, 1.0, 1.0, f64::NAN, "c"),
    ];
    for (l, g, m, c, field) in bad {
        match Gains::new(l, g, m, c) {
            Err(CoreError::InvalidGain { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidGain, got {other:?}"),
        }
    }
    let g = Gains::new(0.5, 1.0, -1.0, 1.1).unwrap();
    assert_eq!(g, Gains::paper());
    assert_abs_diff_eq!(g.rotation_rate(), -0.55, epsilon = 1e-15);
    assert_eq!(g.direction(), Some(Direction::Clockwise));
    assert_eq!(
        Gains::new(0.5, 1.0, 2.0, 1.0).unwrap().direction(),
        Some(Direction::Counterclockwise)
    );
}

#[test]
fn frame_refuses_an_agent_on_the_target() {
    let p = Vec2::new(3.0, -1.0);
    assert!(matches!(
        LocalFrame::of_agent(p, p),
        Err(CoreError::AgentOnTarget { .. })
    ));
    assert!(matches!(
        LocalFrame::of_agent(Vec2::new(f64::NAN, 0.0), p),
        Err(CoreError::NonFinite { .. })
    ));
}

#[test]
fn spacing_factor_is_c_at_the_formation_and_bounded_by_m() {
    let g = Gains::paper();
    assert_eq!(law::spacing_factor(&g, [(1.0, 0.0), (2.0, 0.0)]), g.c());
    // Saturated errors: f within [c - |mu| sum a, c + |mu| sum a].
    let f_hi = law::spacing_factor(&g, [(1.0, -50.0)]);
    let f_lo = law::spacing_factor(&g, [(1.0, 50.0)]);
    assert_abs_diff_eq!(f_hi, 2.1, epsilon = 1e-12);
    assert_abs_diff_eq!(f_lo, 0.1, epsilon = 1e-12);
}

#[test]
fn agent_controller_matches_the_free_functions_and_unwraps() {
    let g = Gains::paper();
    let specs = [
        NeighbourSpec {
            weight: 1.0,
            spacing: 0.5,
        },
        NeighbourSpec {
            weight: 2.0,
            spacing: 6.0,
        },
    ];
    let mut slots = [ContinuousAngle::start(0.0); 2];
    let mut ctl = AgentController::new(g, 2.0, &specs, &mut slots).unwrap();
    let target = Vec2::ZERO;
    // Neighbour 2 starts just below the ray (alphahat near 2 pi) and crosses it.
    let me = Vec2::new(2.0, 0.0);
    let frame = LocalFrame::of_agent(me, target).unwrap();
    let n1 = Vec2::new(0.0, 3.0);
    let mut last = 0.0;
    for k in 0..5 {
        let a2 = -0.2 + 0.1 * k as f64; // global angle of neighbour 2
        let n2 = Vec2::new(3.0 * a2.cos(), 3.0 * a2.sin());
        let m = LocalMeasurement {
            target: frame.measure_point(me, target),
            target_velocity: Vec2::ZERO,
        };
        let cmd = ctl
            .command(
                &m,
                &[frame.measure_point(me, n1), frame.measure_point(me, n2)],
            )
            .unwrap();
        let cont2 = TWO_PI + a2; // continuous from its start near 2 pi
        assert_abs_diff_eq!(ctl.alphahat()[1].value(), cont2, epsilon = 1e-12);
        let f = g.c() + g.mu() * ((PI / 2.0 - 0.5).tanh() + 2.0 * (cont2 - 6.0).tanh());
        assert_abs_diff_eq!(cmd.spacing_factor, f, epsilon = 1e-12);
        // The velocity, turned back to the world, against the global closed
        // form [control:global] with the f computed above by hand:
        // u_i = -lambda f [[gamma l, -mu], [mu, gamma l]] p_i0, p_i0 = p_0 - p_i,
        // l = R^2 - |p_i0|^2 (static target, so no feed-forward).
        let p = target - me;
        let l = 2.0 * 2.0 - p.norm_squared();
        let expected = Vec2::new(
            -g.lambda() * f * (g.gamma() * l * p.x - g.mu() * p.y),
            -g.lambda() * f * (g.mu() * p.x + g.gamma() * l * p.y),
        );
        let u = frame.to_global(cmd.velocity);
        assert!((u - expected).norm() < 1e-12, "{u:?} vs {expected:?}");
        last = ctl.alphahat()[1].value();
    }
    assert!(last > TWO_PI, "the tracker must not re-wrap into [0, 2 pi)");
    // Wrong number of measurements.
    let m = LocalMeasurement {
        target: Vec2::new(-2.0, 0.0),
        target_velocity: Vec2::ZERO,
    };
    assert!(matches!(
        ctl.command(&m, &[Vec2::ZERO]),
        Err(CoreError::LengthMismatch { .. })
    ));
    let on = LocalMeasurement {
        target: Vec2::ZERO,
        target_velocity: Vec2::ZERO,
    };
    assert!(matches!(
        ctl.command(&on, &[Vec2::ZERO, Vec2::ZERO]),
        Err(CoreError::AgentOnTarget { .. })
    ));
}

#[test]
fn agent_controller_refuses_bad_configuration() {
    let g = Gains::paper();
    let mut slots = [ContinuousAngle::start(0.0); 1];
    let spec = [NeighbourSpec {
        weight: 1.0,
        spacing: 0.5,
    }];
    assert!(AgentController::new(g, 0.0, &spec, &mut slots).is_err());
    let spec_bad_w = [NeighbourSpec {
        weight: 0.0,
        spacing: 0.5,
    }];
    assert!(AgentController::new(g, 1.0, &spec_bad_w, &mut slots).is_err());
    let spec_bad_d = [NeighbourSpec {
        weight: 1.0,
        spacing: TWO_PI,
    }];
    assert!(AgentController::new(g, 1.0, &spec_bad_d, &mut slots).is_err());
    let mut two = [ContinuousAngle::start(0.0); 2];
    assert!(matches!(
        AgentController::new(g, 1.0, &spec, &mut two),
        Err(CoreError::LengthMismatch { .. })
    ));
}

#[test]
fn held_command_samples_at_multiples_of_h() {
    let mut hold = HeldCommand::new(0.1).unwrap();
    assert!(hold.is_due(0.0));
    hold.hold(Vec2::new(1.0, 2.0));
    assert!(!hold.is_due(0.05));
    assert_eq!(hold.velocity(), Vec2::new(1.0, 2.0));
    for _ in 0..999 {
        hold.hold(Vec2::ZERO);
    }
    // k h, not an accumulated sum of h.
    assert_eq!(hold.next_sample_time(), 1000.0 * 0.1);
    assert!(HeldCommand::new(0.0).is_err());
    assert!(HeldCommand::new(f64::NAN).is_err());
}
