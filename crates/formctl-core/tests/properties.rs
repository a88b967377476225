//! Algebraic properties of the core's building blocks, each checked against
//! what it means rather than against the implementation's own output:
//! wrapping lands in range and moves by whole turns, the tracker's turns are
//! the floor of its value over a turn, the frame is a rotation with the
//! documented axes, the vector operations obey the identities of the plane,
//! the gains give back what they were built from and turn the settled
//! pattern at the rate the law makes it turn, and the controller refuses
//! every non-finite measurement, not only the ones where all are bad.
//!
//! These are the properties whose absence `cargo mutants` showed (see
//! TESTING.md): each test below fails on some one-operator change to the
//! crate.

use core::f64::consts::PI;
use formctl_core::{
    AgentController, ContinuousAngle, CoreError, Direction, Gains, HeldCommand, LocalFrame,
    LocalMeasurement, NeighbourSpec, TWO_PI, Vec2, alphahat, law, wrap_to_pi, wrap_to_two_pi,
};
use proptest::prelude::*;

/// `(x - wrapped) / 2pi`, which must be a whole number.
fn turns_between(x: f64, wrapped: f64) -> f64 {
    (x - wrapped) / TWO_PI
}

/// Whether `v` is within `tol` of a whole number.
fn is_whole(v: f64, tol: f64) -> bool {
    (v - v.round()).abs() <= tol
}

fn vec2() -> impl Strategy<Value = Vec2> {
    (-1e3..1e3f64, -1e3..1e3f64).prop_map(|(x, y)| Vec2::new(x, y))
}

proptest! {
    /// `[0, 2pi)` and `(-pi, pi]`, moved by whole turns only, on values far
    /// outside the ranges as well as inside them.
    #[test]
    fn wrapping_moves_by_whole_turns_into_its_range(x in -1e4..1e4f64) {
        let w = wrap_to_two_pi(x);
        prop_assert!((0.0..TWO_PI).contains(&w), "wrap_to_two_pi({x}) = {w}");
        prop_assert!(is_whole(turns_between(x, w), 1e-9), "wrap_to_two_pi({x}) = {w}");
        let p = wrap_to_pi(x);
        prop_assert!(p > -PI && p <= PI, "wrap_to_pi({x}) = {p}");
        prop_assert!(is_whole(turns_between(x, p), 1e-9), "wrap_to_pi({x}) = {p}");
        // The two ranges agree on the angle: they differ by 0 or one turn.
        let gap = w - p;
        prop_assert!(gap.abs() < 1e-9 || (gap - TWO_PI).abs() < 1e-9, "{w} vs {p}");
    }

    /// Values already in range come back bit for bit (the tracker relies
    /// on it for small differences: `track_near` adds `wrap_to_pi(raw -
    /// reference)` to the reference).
    #[test]
    fn wrapping_keeps_in_range_values_exactly(u in 0.0..1.0f64, tiny in -1e-12..1e-12f64) {
        let x = u * TWO_PI;
        prop_assume!(x < TWO_PI);
        prop_assert_eq!(wrap_to_two_pi(x).to_bits(), x.to_bits());
        let y = (u - 0.5) * TWO_PI;
        prop_assume!(y > -PI);
        prop_assert_eq!(wrap_to_pi(y).to_bits(), y.to_bits());
        prop_assert_eq!(wrap_to_pi(tiny).to_bits(), tiny.to_bits());
    }

    /// `turns` is `floor(value / 2pi)`: the value minus that many turns lies
    /// in `[0, 2pi)`, whichever way and however far the tracker has moved.
    #[test]
    fn tracker_turns_count_whole_turns(start in 0.0..TWO_PI, steps in proptest::collection::vec(-3.0..3.0f64, 0..80)) {
        let mut truth = start;
        let mut tracker = ContinuousAngle::start(start);
        for s in steps {
            truth += s;
            tracker.update(wrap_to_two_pi(truth));
            let k = tracker.turns();
            let rest = tracker.value() - k as f64 * TWO_PI;
            prop_assert!((-1e-9..TWO_PI + 1e-9).contains(&rest), "value {}, turns {k}", tracker.value());
            prop_assert_eq!(k, (truth / TWO_PI).floor() as i64);
        }
    }

    /// `perp` is the quarter turn counter-clockwise: orthogonal, the same
    /// length, positive cross product, and four of them are the identity.
    #[test]
    fn perp_is_the_counter_clockwise_quarter_turn(v in vec2()) {
        prop_assume!(v.norm() > 1e-6);
        let p = v.perp();
        prop_assert_eq!(v.dot(p), 0.0);
        prop_assert!((p.norm() - v.norm()).abs() <= 1e-12 * v.norm());
        prop_assert!(v.cross(p) > 0.0);
        prop_assert_eq!(p.perp().perp().perp(), v);
        prop_assert_eq!(p.perp(), -v);
        // The frame at angle pi/2 maps the global x axis to local -y: a
        // local (0, 1) is the global perp of the frame's x axis.
        let f = LocalFrame::from_angle(v.y.atan2(v.x));
        let y_axis = f.to_global(Vec2::new(0.0, 1.0));
        let expected = (1.0 / v.norm()) * p;
        prop_assert!((y_axis - expected).norm() <= 1e-12);
    }

    /// Addition, subtraction, negation and both scalar products agree with
    /// each other and with the components.
    #[test]
    fn vector_operations_obey_the_identities(a in vec2(), b in vec2(), s in -10.0..10.0f64) {
        let sum = a + b;
        prop_assert_eq!((sum.x, sum.y), (a.x + b.x, a.y + b.y));
        let diff = a - b;
        prop_assert_eq!((diff.x, diff.y), (a.x - b.x, a.y - b.y));
        let mut acc = a;
        acc += b;
        prop_assert_eq!(acc, sum);
        let n = -a;
        prop_assert_eq!((n.x, n.y), (-a.x, -a.y));
        prop_assert_eq!(a + n, Vec2::ZERO);
        let left = s * a;
        let right = a * s;
        prop_assert_eq!(left, right);
        prop_assert_eq!((left.x, left.y), (s * a.x, s * a.y));
        // The inner product is bilinear and its square root is the norm.
        let scale = 1.0 + s.abs() * a.norm() * b.norm();
        prop_assert!(((s * a).dot(b) - s * a.dot(b)).abs() <= 1e-12 * scale);
        prop_assert_eq!(a.norm_squared(), a.x * a.x + a.y * a.y);
        prop_assert!((a.norm() - a.x.hypot(a.y)).abs() <= 1e-12 * a.norm().max(1.0));
        // cross: antisymmetric, |a x b|^2 + (a . b)^2 = |a|^2 |b|^2.
        prop_assert_eq!(a.cross(b), -b.cross(a));
        let lagrange = a.cross(b).powi(2) + a.dot(b).powi(2);
        let product = a.norm_squared() * b.norm_squared();
        prop_assert!((lagrange - product).abs() <= 1e-9 * product.max(1.0));
        prop_assert_eq!(a.dot(b), a.x * b.x + a.y * b.y);
    }

    /// The frame's `cos` and `sin` are the direction cosines of `p_i - p_0`,
    /// computed here from the positions.
    #[test]
    fn frame_holds_the_direction_cosines(agent in vec2(), target in vec2()) {
        let r = agent - target;
        let rho = (r.x * r.x + r.y * r.y).sqrt();
        prop_assume!(rho > 1e-6);
        let f = LocalFrame::of_agent(agent, target).unwrap();
        prop_assert!((f.cos() - r.x / rho).abs() <= 1e-12);
        prop_assert!((f.sin() - r.y / rho).abs() <= 1e-12);
        prop_assert!((f.cos().powi(2) + f.sin().powi(2) - 1.0).abs() <= 1e-12);
        let alpha = r.y.atan2(r.x);
        let g = LocalFrame::from_angle(alpha);
        prop_assert!((g.cos() - alpha.cos()).abs() <= 1e-15);
        prop_assert!((g.sin() - alpha.sin()).abs() <= 1e-15);
        prop_assert!((g.angle() - alpha).abs() <= 1e-12 || (g.angle() - alpha).abs() >= TWO_PI - 1e-12);
    }

    /// The gains give back what they were built from, and `rotation_rate`
    /// is the angular velocity the law gives an agent whose spacing factor
    /// is `c` (read from the command's tangential part: `alpha' = u_t / rho`).
    #[test]
    fn gains_give_back_their_values_and_turn_at_the_laws_rate(
        lambda in 0.01..5.0f64, gamma in 0.01..5.0f64,
        mu in prop_oneof![-5.0..-0.01f64, 0.01..5.0f64], c in -5.0..5.0f64,
        rho in 0.1..10.0f64,
    ) {
        let g = Gains::new(lambda, gamma, mu, c).unwrap();
        prop_assert_eq!((g.lambda(), g.gamma(), g.mu(), g.c()), (lambda, gamma, mu, c));
        let m = LocalMeasurement { target: Vec2::new(-rho, 0.0), target_velocity: Vec2::ZERO };
        let u = law::command(&g, rho, &m, g.c());
        // At rho = R the radial part vanishes; the tangential speed over
        // rho is the angular velocity.
        prop_assert_eq!(u.x, 0.0);
        let omega = u.y / rho;
        prop_assert!((g.rotation_rate() - omega).abs() <= 1e-12 * omega.abs().max(1.0));
        let expected = if omega > 0.0 {
            Some(Direction::Counterclockwise)
        } else if omega < 0.0 {
            Some(Direction::Clockwise)
        } else {
            None
        };
        prop_assert_eq!(g.direction(), expected);
    }

    /// `f_i = c + mu sum_j a_ij tanh(e_ij)`, and two of its consequences:
    /// doubling every weight doubles `f - c`, and flipping every error
    /// flips it (tanh is odd).
    #[test]
    fn spacing_factor_is_the_weighted_tanh_sum(
        terms in proptest::collection::vec((0.01..5.0f64, -4.0..4.0f64), 0..6),
        mu in prop_oneof![-3.0..-0.1f64, 0.1..3.0f64], c in -3.0..3.0f64,
    ) {
        let g = Gains::new(0.5, 1.0, mu, c).unwrap();
        let expected = c + mu * terms.iter().map(|(a, e)| a * e.tanh()).sum::<f64>();
        let f = law::spacing_factor(&g, terms.iter().copied());
        prop_assert!((f - expected).abs() <= 1e-12 * expected.abs().max(1.0));
        let doubled = law::spacing_factor(&g, terms.iter().map(|&(a, e)| (2.0 * a, e)));
        prop_assert!((doubled - c - 2.0 * (f - c)).abs() <= 1e-12 * (f - c).abs().max(1.0));
        let flipped = law::spacing_factor(&g, terms.iter().map(|&(a, e)| (a, -e)));
        prop_assert!((flipped - c + (f - c)).abs() <= 1e-12 * (f - c).abs().max(1.0));
    }
}

#[test]
fn wrapping_beyond_the_fast_path() {
    // Below -pi, above pi, several turns out, on both sides.
    for (x, two_pi, pi) in [
        (-4.0, TWO_PI - 4.0, TWO_PI - 4.0),
        (4.0, 4.0, 4.0 - TWO_PI),
        (-7.0, 2.0 * TWO_PI - 7.0, TWO_PI - 7.0),
        (20.0, 20.0 - 3.0 * TWO_PI, 20.0 - 3.0 * TWO_PI),
        (-20.0, 4.0 * TWO_PI - 20.0, 3.0 * TWO_PI - 20.0),
    ] {
        assert!(
            (wrap_to_two_pi(x) - two_pi).abs() < 1e-12,
            "wrap_to_two_pi({x})"
        );
        assert!((wrap_to_pi(x) - pi).abs() < 1e-12, "wrap_to_pi({x})");
    }
    // The boundaries: pi stays, -pi becomes pi, 2 pi becomes 0.
    assert_eq!(wrap_to_pi(PI), PI);
    assert_eq!(wrap_to_pi(-PI), PI);
    assert_eq!(wrap_to_pi(3.0 * PI), PI);
    assert_eq!(wrap_to_two_pi(TWO_PI), 0.0);
}

#[test]
fn tracker_starts_in_range_and_counts_turns_both_ways() {
    let a = ContinuousAngle::start(7.0);
    assert!((a.value() - (7.0 - TWO_PI)).abs() < 1e-15);
    assert_eq!(a.turns(), 0);
    assert_eq!(ContinuousAngle::start(-0.25).value(), TWO_PI - 0.25);
    // Walk two and a half turns up, then four down: turns follows.
    let mut t = ContinuousAngle::start(0.1);
    let mut truth = 0.1;
    let mut seen = Vec::new();
    for _ in 0..50 {
        truth += 0.3 * PI;
        t.update(wrap_to_two_pi(truth));
        seen.push(t.turns());
    }
    assert_eq!(t.turns(), (truth / TWO_PI).floor() as i64);
    assert!(t.turns() >= 7, "{seen:?}");
    for _ in 0..120 {
        truth -= 0.3 * PI;
        t.update(wrap_to_two_pi(truth));
    }
    assert!(t.turns() < -5, "turns {}", t.turns());
    assert_eq!(t.turns(), (truth / TWO_PI).floor() as i64);
    // update returns the value it stores.
    let v = t.update(wrap_to_two_pi(truth + 0.2));
    assert_eq!(v, t.value());
    assert!((v - (truth + 0.2)).abs() < 1e-9);
    // track_near picks the branch nearest the reference, far from [0, 2pi).
    let near = ContinuousAngle::track_near(0.5, 100.0);
    assert!(is_whole((near - 0.5) / TWO_PI, 1e-12));
    assert!((near - 100.0).abs() <= PI);
}

#[test]
fn alphahat_of_a_neighbour_on_the_target_is_zero_and_of_the_ray_behind_is_pi() {
    let p0 = Vec2::new(-2.0, 0.0);
    assert_eq!(alphahat(p0, p0), 0.0);
    // A neighbour on the far side of the target, on the line through i.
    assert!((alphahat(p0, Vec2::new(-5.0, 0.0)) - PI).abs() < 1e-15);
}

#[test]
fn is_finite_needs_both_components() {
    assert!(Vec2::new(1.0, -2.0).is_finite());
    for v in [
        Vec2::new(f64::NAN, 0.0),
        Vec2::new(0.0, f64::NAN),
        Vec2::new(f64::INFINITY, 1.0),
        Vec2::new(1.0, f64::NEG_INFINITY),
    ] {
        assert!(!v.is_finite(), "{v:?}");
    }
}

#[test]
fn frame_refuses_a_distance_that_overflows() {
    // Finite coordinates whose distance overflows: no frame can be built
    // from an infinite norm (cos and sin would be 0).
    let e = LocalFrame::of_agent(Vec2::new(1e308, 1e308), Vec2::ZERO);
    assert!(e.is_err(), "{e:?}");
    // Just finite is fine.
    let f = LocalFrame::of_agent(Vec2::new(1e150, 0.0), Vec2::ZERO).unwrap();
    assert_eq!((f.cos(), f.sin()), (1.0, 0.0));
}

#[test]
fn direction_names_and_the_non_turning_pattern() {
    assert_eq!(Direction::Clockwise.as_str(), "clockwise");
    assert_eq!(Direction::Counterclockwise.as_str(), "counterclockwise");
    // c = 0: the settled pattern does not turn.
    let g = Gains::new(0.5, 1.0, -1.0, 0.0).unwrap();
    assert_eq!(g.rotation_rate(), 0.0);
    assert_eq!(g.direction(), None);
    // The four sign combinations of mu and c.
    for (mu, c, d) in [
        (1.0, 1.0, Direction::Counterclockwise),
        (-1.0, 1.0, Direction::Clockwise),
        (1.0, -1.0, Direction::Clockwise),
        (-1.0, -1.0, Direction::Counterclockwise),
    ] {
        assert_eq!(
            Gains::new(0.5, 1.0, mu, c).unwrap().direction(),
            Some(d),
            "mu {mu}, c {c}"
        );
    }
}

#[test]
fn held_command_counts_its_samples_and_keeps_its_period() {
    let mut hold = HeldCommand::new(0.25).unwrap();
    assert_eq!(hold.period(), 0.25);
    assert_eq!(hold.samples(), 0);
    assert_eq!(hold.next_sample_time(), 0.0);
    for k in 1..=7u64 {
        assert!(hold.is_due(hold.next_sample_time()));
        hold.hold(Vec2::new(k as f64, 0.0));
        assert_eq!(hold.samples(), k);
        assert_eq!(hold.next_sample_time(), k as f64 * 0.25);
        assert!(!hold.is_due(k as f64 * 0.25 - 0.01));
        assert!(hold.is_due(k as f64 * 0.25 + 0.01));
    }
    assert_eq!(hold.velocity(), Vec2::new(7.0, 0.0));
}

/// A one-neighbour controller for the refusal tests.
fn with_controller(check: impl FnOnce(&mut AgentController<'_>)) {
    let specs = [NeighbourSpec {
        weight: 1.0,
        spacing: 1.0,
    }];
    let mut slots = [ContinuousAngle::start(0.0)];
    let mut ctl = AgentController::new(Gains::paper(), 1.5, &specs, &mut slots).unwrap();
    check(&mut ctl);
}

#[test]
fn controller_refuses_any_one_non_finite_measurement() {
    let good = LocalMeasurement {
        target: Vec2::new(-1.0, 0.0),
        target_velocity: Vec2::new(0.1, 0.2),
    };
    let neighbour = [Vec2::new(-1.0, 1.0)];
    for bad in [f64::NAN, f64::INFINITY] {
        for m in [
            LocalMeasurement {
                target: Vec2::new(bad, 0.0),
                ..good
            },
            LocalMeasurement {
                target_velocity: Vec2::new(0.0, bad),
                ..good
            },
        ] {
            with_controller(|ctl| {
                assert_eq!(
                    ctl.command(&m, &neighbour),
                    Err(CoreError::NonFinite {
                        field: "measurement"
                    }),
                    "{m:?}"
                );
            });
        }
        with_controller(|ctl| {
            assert_eq!(
                ctl.command(&good, &[Vec2::new(bad, 1.0)]),
                Err(CoreError::NonFinite {
                    field: "neighbour_positions"
                })
            );
        });
    }
    // And the finite measurement is accepted.
    with_controller(|ctl| {
        let u = ctl.command(&good, &neighbour).unwrap();
        assert!(u.velocity.is_finite());
    });
}

#[test]
fn controller_refuses_each_bad_configuration_by_name() {
    let g = Gains::paper();
    let mut one = [ContinuousAngle::start(0.0)];
    let spec = |weight, spacing| [NeighbourSpec { weight, spacing }];
    let field = |r: Result<AgentController<'_>, CoreError>| match r {
        Err(CoreError::InvalidGain { field, .. }) => field,
        other => panic!("expected InvalidGain, got {other:?}"),
    };
    for radius in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field(AgentController::new(g, radius, &spec(1.0, 0.5), &mut one)),
            "radius"
        );
    }
    for w in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field(AgentController::new(g, 1.0, &spec(w, 0.5), &mut one)),
            "weight"
        );
    }
    for d in [-0.1, TWO_PI, 7.0, f64::NAN] {
        assert_eq!(
            field(AgentController::new(g, 1.0, &spec(1.0, d), &mut one)),
            "spacing"
        );
    }
    // The range's ends: 0 is a valid spacing, the largest value below 2 pi too.
    assert!(AgentController::new(g, 1.0, &spec(1.0, 0.0), &mut one).is_ok());
    let below = f64::from_bits(TWO_PI.to_bits() - 1);
    assert!(AgentController::new(g, 1.0, &spec(1.0, below), &mut one).is_ok());
}
