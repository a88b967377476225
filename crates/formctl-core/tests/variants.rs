//! The law's variants: angle-error modes, the compensated hold, saturation,
//! each against an independent computation.

use core::f64::consts::PI;
use formctl_core::law::{self, compensated_radius_squared, hold_lift, saturate};
use formctl_core::{
    AgentController, AngleError, ContinuousAngle, Gains, LocalFrame, LocalMeasurement,
    NeighbourSpec, TWO_PI, Vec2, wrap_shortest, wrap_to_two_pi,
};
use proptest::prelude::*;

/// Whether `a - b` is a whole number of turns (to `tol` radians).
fn whole_turns_apart(a: f64, b: f64, tol: f64) -> bool {
    let q = (a - b) / TWO_PI;
    (q - q.round()).abs() * TWO_PI <= tol
}

proptest! {
    #[test]
    fn shortest_wrap_is_in_range_and_a_whole_turn_away(x in -1e3..1e3f64) {
        let w = wrap_shortest(x);
        prop_assert!((-PI..PI).contains(&w), "{x} -> {w}");
        prop_assert!(whole_turns_apart(w, x, 1e-12 * x.abs().max(1.0)));
        // The shortest representative: nothing closer to 0 in its class.
        prop_assert!(w.abs() <= PI);
    }

    #[test]
    fn every_mode_is_the_error_minus_its_branch(a in -60.0..60.0f64, d in 0.0..TWO_PI) {
        for (mode, _) in AngleError::ALL {
            let e = mode.error(a, d);
            let m = mode.branch(a, d);
            prop_assert_eq!(m, m.round());
            prop_assert!((e - (a - d - TWO_PI * m)).abs() <= 1e-12 * a.abs().max(1.0),
                "{:?}: e = {}, a - d - 2 pi m = {}", mode, e, a - d - TWO_PI * m);
            // Each mode is the same angle up to whole turns.
            prop_assert!(whole_turns_apart(e, a - d, 1e-11));
            match mode {
                AngleError::Continuous => prop_assert_eq!(e, a - d),
                AngleError::Wrapped => {
                    prop_assert!(e > -TWO_PI && e < TWO_PI);
                    prop_assert!((0.0..TWO_PI).contains(&(e + d)) || (e + d - TWO_PI).abs() < 1e-12);
                }
                AngleError::Shortest => prop_assert!((-PI..PI).contains(&e)),
            }
            // From the reading an agent has, the same number.
            let raw = wrap_to_two_pi(a);
            prop_assert!((mode.from_reading(raw, a, d) - e).abs() <= 1e-12 * a.abs().max(1.0));
        }
    }

    #[test]
    fn saturation_caps_the_norm_and_keeps_the_direction(
        x in -100.0..100.0f64, y in -100.0..100.0f64, cap in 0.01..50.0f64,
    ) {
        let v = Vec2::new(x, y);
        let s = saturate(v, cap);
        prop_assert!(s.norm() <= cap * (1.0 + 1e-15));
        if v.norm() <= cap {
            prop_assert_eq!(s, v);
        } else {
            prop_assert!((s.norm() - cap).abs() <= 1e-12 * cap);
            prop_assert!(v.cross(s).abs() <= 1e-9 * v.norm() * cap);
            prop_assert!(v.dot(s) > 0.0);
        }
    }

    /// With compensation, one hold from rho = R at the formation (f = c,
    /// static target) lands at rho = R again and turns by atan2(b,
    /// sqrt(1 - b^2)): the relative equilibrium is R itself. The hold is
    /// computed here in global coordinates, not through the law's algebra.
    #[test]
    fn compensated_hold_returns_to_the_circle(
        lambda in 0.1..2.0f64, gamma in 0.1..2.0f64, mu in prop_oneof![-2.0..-0.1f64, 0.1..2.0f64],
        c in 0.2..3.0f64, radius in 1.0..5.0f64, h in 0.001..0.3f64, angle in 0.0..TWO_PI,
    ) {
        let gains = Gains::new(lambda, gamma, mu, c).unwrap();
        let b = h * lambda * mu * c;
        prop_assume!(b.abs() < 0.95);
        let Ok(r2) = compensated_radius_squared(&gains, radius, h) else {
            // Refused only when the compensated radius would not be positive.
            prop_assert!(radius * radius <= hold_lift(&gains, h).unwrap());
            return Ok(());
        };
        let target = Vec2::new(0.3, -1.2);
        let p = target + radius * Vec2::new(angle.cos(), angle.sin());
        let frame = LocalFrame::of_agent(p, target).unwrap();
        let m = LocalMeasurement { target: frame.measure_point(p, target), target_velocity: Vec2::ZERO };
        let u = frame.to_global(law::command_sq(&gains, r2, &m, c));
        let q = p + h * u;
        let rho = (q - target).norm();
        prop_assert!((rho - radius).abs() <= 1e-12 * radius, "rho = {rho}, R = {radius}");
        let turned = (p - target).cross(q - target).atan2((p - target).dot(q - target));
        let expected = b.atan2((1.0 - b * b).sqrt());
        prop_assert!((turned - expected).abs() <= 1e-12, "{turned} vs {expected}");
        // Without compensation the same hold leaves the circle outwards
        // (mu != 0): the bias the compensation removes.
        let u0 = frame.to_global(law::command(&gains, radius, &m, c));
        prop_assert!((p + h * u0 - target).norm() > radius);
    }
}

#[test]
fn the_half_turn_counts_as_minus_pi() {
    assert_eq!(wrap_shortest(PI), -PI);
    assert_eq!(wrap_shortest(-PI), -PI);
    assert!((wrap_shortest(3.0 * PI) + PI).abs() < 1e-12);
    assert_eq!(wrap_shortest(0.0), 0.0);
    assert!((wrap_shortest(TWO_PI - 0.1) + 0.1).abs() < 1e-12);
}

#[test]
fn modes_have_names_and_branches() {
    for (mode, name) in AngleError::ALL {
        assert_eq!(AngleError::from_name(name), Some(mode));
        assert_eq!(mode.name(), name);
    }
    assert_eq!(AngleError::from_name("unwrapped"), None);
    assert_eq!(AngleError::default(), AngleError::Continuous);
    assert!(AngleError::Continuous.is_continuous());
    assert!(!AngleError::Wrapped.is_continuous() && !AngleError::Shortest.is_continuous());
    // alphahat = 2pi + 0.1 with d = 0.2: the paper's error is 2pi - 0.1, the
    // reading's 0.1 - 0.2, the shortest -0.1.
    let a = TWO_PI + 0.1;
    assert!((AngleError::Continuous.error(a, 0.2) - (TWO_PI - 0.1)).abs() < 1e-12);
    assert!((AngleError::Wrapped.error(a, 0.2) + 0.1).abs() < 1e-12);
    assert!((AngleError::Shortest.error(a, 0.2) + 0.1).abs() < 1e-12);
    assert_eq!(AngleError::Wrapped.branch(a, 0.2), 1.0);
    assert_eq!(AngleError::Shortest.branch(a, 0.2), 1.0);
    assert_eq!(AngleError::Shortest.branch(0.2 + PI - 1e-9, 0.2), 0.0);
    assert_eq!(AngleError::Shortest.branch(0.2 + PI, 0.2), 1.0);
}

#[test]
fn hold_compensation_is_refused_where_it_cannot_exist() {
    let g = Gains::paper();
    // b = h lambda mu c: |b| >= 1 at h >= 1 / 0.55.
    assert!(hold_lift(&g, 1.0 / 0.55).is_none());
    assert!(hold_lift(&g, 0.0).is_none());
    assert!(compensated_radius_squared(&g, 1.0, 2.0).is_err());
    // c <= 0: no equilibrium.
    let g0 = Gains::new(0.5, 1.0, -1.0, 0.0).unwrap();
    assert!(hold_lift(&g0, 0.1).is_none());
    // A radius smaller than the lift: Rtilde^2 <= 0.
    let lift = hold_lift(&g, 1.5).unwrap();
    let err = compensated_radius_squared(&g, 0.9 * lift.sqrt(), 1.5).unwrap_err();
    assert!(format!("{err}").contains("radius"), "{err}");
    // The lift itself: (1 - sqrt(1 - b^2)) / (h lambda gamma c).
    let (h, mu) = (0.1, -1.0);
    let b = h * 0.5 * mu * 1.1;
    let direct = (1.0 - (1.0f64 - b * b).sqrt()) / (h * 0.5 * 1.0 * 1.1);
    assert!((hold_lift(&g, h).unwrap() - direct).abs() <= 1e-12 * direct);
}

/// The controller in each mode against the law written out from global
/// angles: f_i = c + mu sum_j a_ij tanh(e_ij), e_ij per the mode's own
/// definition, with the saturation and the compensation applied.
#[test]
fn controller_modes_match_the_law_from_global_angles() {
    let gains = Gains::new(0.7, 1.3, -0.8, 2.5).unwrap();
    let target = Vec2::new(1.0, 2.0);
    let me = target + Vec2::new(2.0, 0.5);
    let others = [
        target + Vec2::new(-1.0, 2.0),
        target + Vec2::new(0.3, -1.7),
        target + Vec2::new(2.5, 0.9),
    ];
    let specs = [
        NeighbourSpec {
            weight: 1.0,
            spacing: 5.9,
        },
        NeighbourSpec {
            weight: 0.5,
            spacing: 0.2,
        },
        NeighbourSpec {
            weight: 2.0,
            spacing: 3.3,
        },
    ];
    let theta = |p: Vec2| (p - target).y.atan2((p - target).x);
    let frame = LocalFrame::of_agent(me, target).unwrap();
    let m = LocalMeasurement {
        target: frame.measure_point(me, target),
        target_velocity: frame.to_local(Vec2::new(0.1, -0.2)),
    };
    let locals: Vec<Vec2> = others.iter().map(|p| frame.measure_point(me, *p)).collect();
    let h = 0.2;
    for (mode, _) in AngleError::ALL {
        for compensate in [false, true] {
            let mut storage = [ContinuousAngle::start(0.0); 3];
            let mut ctl = AgentController::new(gains, 2.0, &specs, &mut storage)
                .unwrap()
                .with_angle_error(mode)
                .with_max_speed(1.5)
                .unwrap();
            if compensate {
                ctl = ctl.with_hold_compensation(h).unwrap();
            }
            let got = ctl.command(&m, &locals).unwrap();
            // Independently: the global angle differences in [0, 2pi).
            let mut sum = 0.0;
            for (p, s) in others.iter().zip(&specs) {
                let raw = wrap_to_two_pi(theta(*p) - theta(me));
                let e = match mode {
                    AngleError::Continuous | AngleError::Wrapped => raw - s.spacing,
                    AngleError::Shortest => {
                        let x = raw - s.spacing;
                        x - TWO_PI * ((x + PI) / TWO_PI).floor()
                    }
                };
                sum += s.weight * e.tanh();
            }
            let f = 2.5 - 0.8 * sum;
            assert!((got.spacing_factor - f).abs() < 1e-12, "{mode:?}");
            let rho = (me - target).norm();
            let b = h * 0.7 * -0.8 * 2.5;
            let r2 = if compensate {
                4.0 - (1.0 - (1.0f64 - b * b).sqrt()) / (h * 0.7 * 1.3 * 2.5)
            } else {
                4.0
            };
            let er = (me - target) * (1.0 / rho);
            let u = 0.7 * rho * f * (1.3 * (r2 - rho * rho) * er + -0.8 * er.perp())
                + Vec2::new(0.1, -0.2);
            let u = if u.norm() > 1.5 {
                u * (1.5 / u.norm())
            } else {
                u
            };
            let got_global = frame.to_global(got.velocity);
            assert!(
                (got_global - u).norm() < 1e-12,
                "{mode:?} compensate={compensate}: {got_global:?} vs {u:?}"
            );
        }
    }
}

/// An angle already in `[-pi, pi)` comes back bit for bit (the slow path,
/// `wrap_to_two_pi(x + pi) - pi`, would round it: 0.1 becomes
/// 0.10000000000000009).
#[test]
fn shortest_wrap_keeps_an_angle_in_range_exactly() {
    for x in [0.1, -0.1, 1e-300, -PI, PI - 1e-15, 3.0, -3.0] {
        assert_eq!(wrap_shortest(x).to_bits(), x.to_bits(), "{x}");
    }
    assert_eq!(wrap_shortest(PI), -PI, "the half turn counts as -pi");
}

/// The controller's limits and radius as configured: the speed limit must
/// be finite and positive; the radius the radial term uses is `R_i^2`, or
/// the compensated one.
#[test]
fn controller_configuration_is_checked_and_kept() {
    let gains = Gains::paper();
    let specs = [NeighbourSpec {
        weight: 1.0,
        spacing: 1.0,
    }];
    let mut storage = [ContinuousAngle::start(0.0)];
    let ctl = AgentController::new(gains, 2.0, &specs, &mut storage).unwrap();
    assert_eq!(ctl.radius_squared(), 4.0);
    for bad in [0.0, -1.0, -0.5, f64::INFINITY, f64::NAN] {
        let mut storage = [ContinuousAngle::start(0.0)];
        let ctl = AgentController::new(gains, 2.0, &specs, &mut storage).unwrap();
        assert!(ctl.with_max_speed(bad).is_err(), "max_speed {bad}");
    }
    let mut storage = [ContinuousAngle::start(0.0)];
    let ctl = AgentController::new(gains, 2.0, &specs, &mut storage)
        .unwrap()
        .with_hold_compensation(0.1)
        .unwrap();
    let expected = compensated_radius_squared(&gains, 2.0, 0.1).unwrap();
    assert_eq!(ctl.radius_squared(), expected);
    assert!(expected < 4.0 && expected > 3.9);
}

/// A radius whose square is exactly the hold's lift leaves no compensated
/// radius (`Rtilde^2 = 0` is refused, not returned).
#[test]
fn compensation_refuses_a_zero_compensated_radius() {
    let gains = Gains::paper();
    // A period and a radius whose square is its lift exactly (squares of
    // floats hit about every other float: a few periods suffice).
    let (h, r) = (1..200)
        .map(|k| 0.001 * k as f64)
        .find_map(|h| {
            let lift = hold_lift(&gains, h)?;
            let r0 = lift.sqrt();
            [r0.next_down(), r0, r0.next_up()]
                .into_iter()
                .find(|&r| r * r - lift == 0.0)
                .map(|r| (h, r))
        })
        .expect("some period has a radius with r^2 == lift");
    assert!(compensated_radius_squared(&gains, r, h).is_err());
    assert!(compensated_radius_squared(&gains, r * (1.0 + 1e-9), h).is_ok());
}
