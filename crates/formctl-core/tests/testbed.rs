//! The barrier's rows and the testbed's rules against what they mean: the
//! rows as rates of the barrier function along a motion, one agent's half
//! adding up to the pair's row, a wall row closing at the margin, the
//! robots' limit rows agreeing with the limiter; the simulator's clipping,
//! wheels and Euler step against second statements of them.

use formctl_core::barrier::{
    self, ACTUATOR_ROWS, Arena, Constraint, WALL_GAIN_FACTOR, actuator_rows, clip_magnitude,
};
use formctl_core::testbed::{Profile, Testbed, euler};
use formctl_core::{Pose, Unicycle, Vec2, Wheels, wheel_speeds};
use proptest::prelude::*;

fn v2() -> impl Strategy<Value = Vec2> {
    (-2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y)| Vec2::new(x, y))
}

proptest! {
    /// The pair row's left side is `-dh/dt`, measured by a central
    /// difference of `h = |p_i - p_j|^2 - D^2` along the motion, and its
    /// bound is `gamma h^3`.
    #[test]
    fn the_pair_row_is_the_barrier_functions_rate(
        pi in v2(), pj in v2(), ui in v2(), uj in v2(), d in 0.05..1.0f64, gain in 1.0..1e3f64,
    ) {
        let row = barrier::pair(pi, pj, d, gain);
        let h = |t: f64| {
            let e = (pi + t * ui) - (pj + t * uj);
            e.x * e.x + e.y * e.y - d * d
        };
        let eps = 1e-6;
        let rate = (h(eps) - h(-eps)) / (2.0 * eps);
        let lhs = row.on_i.dot(ui) + row.on_j.dot(uj);
        prop_assert!((lhs + rate).abs() <= 1e-6 * (1.0 + rate.abs()), "{lhs} vs -{rate}");
        prop_assert!((row.h - h(0.0)).abs() <= 1e-12);
        prop_assert!((row.bound - gain * h(0.0).powi(3)).abs() <= 1e-9 * (1.0 + row.bound.abs()));
        prop_assert_eq!(row.violation(ui, uj), lhs - row.bound);
    }

    /// Each agent's half, from its own measurement of the other, adds up to
    /// the pair's row: the same left side, the same bound.
    #[test]
    fn the_two_halves_add_up_to_the_pair_row(
        pi in v2(), pj in v2(), ui in v2(), uj in v2(), d in 0.05..1.0f64, gain in 1.0..1e3f64,
    ) {
        let pair = barrier::pair(pi, pj, d, gain);
        let mine = barrier::half_pair(pj - pi, d, gain);
        let theirs = barrier::half_pair(pi - pj, d, gain);
        let sum = mine.normal.dot(ui) + theirs.normal.dot(uj);
        let whole = pair.on_i.dot(ui) + pair.on_j.dot(uj);
        prop_assert!((sum - whole).abs() <= 1e-12 * (1.0 + whole.abs()));
        prop_assert!((mine.bound + theirs.bound - pair.bound).abs() <= 1e-12 * (1.0 + pair.bound.abs()));
    }

    /// A robot's limit rows say exactly what its limiter does: a point
    /// velocity inside every row passes `Unicycle::command` untouched, one
    /// outside some row is limited.
    #[test]
    fn the_limit_rows_are_the_limiters_limits(
        theta in -4.0..4.0f64, u in v2(), v_max in 0.05..0.5f64, w_max in 0.5..6.0f64,
        wheel in 2.0..20.0f64,
    ) {
        let robot = Unicycle::new(0.05, v_max, w_max)
            .unwrap()
            .with_wheels(Wheels { wheel_radius: 0.016, axle_length: 0.11, max_wheel_speed: Some(wheel) })
            .unwrap();
        let mut rows = [Constraint { normal: Vec2::ZERO, bound: 0.0 }; ACTUATOR_ROWS];
        let k = actuator_rows(theta, &robot, &mut rows);
        prop_assert!(k >= 4 && k.is_multiple_of(2));
        let worst = rows[..k].iter().map(|r| r.violation(u) / r.bound).fold(f64::MIN, f64::max);
        prop_assume!(worst.abs() > 1e-6);
        let limited = robot.command(theta, u).limits.any();
        prop_assert_eq!(limited, worst > 0.0, "worst row {}", worst);
    }

    /// `set_velocities` clips `|v|` and `|omega|` on their own; the wheels'
    /// speeds are the robot's `(v -+ omega b / 2) / r`; without clipping the
    /// wheel round trip returns the command (to rounding), with it the
    /// wheels sit at their limit.
    #[test]
    fn the_simulators_clipping_and_wheels(v in -0.5..0.5f64, w in -8.0..8.0f64) {
        let tb = Profile::Gternal.testbed();
        let (vs, ws) = tb.set_velocities(v, w);
        prop_assert_eq!(vs, v.clamp(-tb.max_linear, tb.max_linear));
        prop_assert_eq!(ws, w.clamp(-tb.max_angular, tb.max_angular));
        let (left, right) = tb.wheel_speeds(vs, ws);
        let wheels = Wheels { wheel_radius: tb.wheel_radius, axle_length: tb.axle_length, max_wheel_speed: None };
        let (r2, l2) = wheel_speeds(vs, ws, &wheels);
        prop_assert!((left - l2).abs() <= 1e-12 && (right - r2).abs() <= 1e-12);
        let over = left.abs() > tb.max_wheel_speed || right.abs() > tb.max_wheel_speed;
        prop_assert_eq!(tb.over_wheel_limit(vs, ws), over);
        let (va, wa, clipped) = tb.actuate(vs, ws);
        prop_assert_eq!(clipped, over);
        let (la, ra) = tb.wheel_speeds(va, wa);
        if over {
            prop_assert!(la.abs().max(ra.abs()) <= tb.max_wheel_speed * (1.0 + 1e-12));
            prop_assert!((la.abs().max(ra.abs()) - tb.max_wheel_speed).abs() <= 1e-9);
        } else {
            prop_assert!((va - vs).abs() <= 1e-15 && (wa - ws).abs() <= 1e-14);
        }
        let plain = Profile::Gritsbot.testbed();
        prop_assert_eq!(plain.actuate(vs, ws), (vs, ws, false));
    }

    /// The Euler step against the closed-form motion: of order `dt^2` from
    /// the exact arc, its heading wrapped into `(-pi, pi]` and otherwise the
    /// same angle.
    #[test]
    fn the_euler_step_is_first_order(x in v2(), th in -7.0..7.0f64, v in -0.2..0.2f64, w in -3.0..3.0f64) {
        let pose = Pose::new(x.x, x.y, th);
        for dt in [1e-2, 1e-3] {
            let e = euler(pose, v, w, dt);
            // The exact arc of (v, w) over dt.
            let (ex, ey) = if w.abs() < 1e-12 {
                (x.x + v * dt * th.cos(), x.y + v * dt * th.sin())
            } else {
                (x.x + v / w * ((th + w * dt).sin() - th.sin()), x.y - v / w * ((th + w * dt).cos() - th.cos()))
            };
            let err = (e.x - ex).hypot(e.y - ey);
            prop_assert!(err <= 0.6 * v.abs() * w.abs() * dt * dt + 1e-15, "dt {dt}: {err}");
            prop_assert!(e.theta > -std::f64::consts::PI && e.theta <= std::f64::consts::PI);
            let turned = (e.theta - (th + w * dt)).rem_euclid(std::f64::consts::TAU);
            prop_assert!(turned < 1e-12 || std::f64::consts::TAU - turned < 1e-12);
        }
    }
}

/// A wall row closes exactly at the margin `D / 2` from the wall and
/// allows leaving it; outside the margin its bound pushes back in.
#[test]
fn a_wall_row_closes_at_the_margin() {
    let a = Arena::ROBOTARIUM;
    let d = 0.2;
    let gain = 100.0;
    let at = |y: f64| barrier::walls(Vec2::new(0.0, y), &a, d, gain)[0];
    assert!(
        at(a.y_max - d / 2.0).bound.abs() < 1e-40,
        "zero at the margin, to rounding"
    );
    let inside = at(0.5);
    let m = a.y_max - 0.5 - d / 2.0;
    assert!((inside.bound - WALL_GAIN_FACTOR * gain * m * m * m).abs() < 1e-12);
    assert_eq!(inside.normal, Vec2::new(0.0, 1.0));
    assert!(
        at(a.y_max - d / 4.0).bound < 0.0,
        "beyond the margin: must move away"
    );
    // The four walls' normals point out of the arena.
    let rows = barrier::walls(Vec2::ZERO, &a, d, gain);
    let normals: Vec<Vec2> = rows.iter().map(|r| r.normal).collect();
    assert_eq!(
        normals,
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, -1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(-1.0, 0.0)
        ]
    );
    assert!(rows.iter().all(|r| r.bound > 0.0));
    assert!(!a.is_outside(Vec2::new(1.6, -1.0)), "on the wall is inside");
    assert!(a.is_outside(Vec2::new(1.6000001, 0.0)) && a.is_outside(Vec2::new(0.0, -1.0000001)));
    assert!((a.clearance(Vec2::new(1.5, 0.2)) - 0.1).abs() < 1e-12);
}

/// Clipping keeps the direction and the limit, and leaves a slow command.
#[test]
fn clipping_keeps_the_direction() {
    let u = Vec2::new(3.0, 4.0);
    let c = clip_magnitude(u, 1.0);
    assert!((c.norm() - 1.0).abs() < 1e-15 && (c.x / c.y - 0.75).abs() < 1e-15);
    assert_eq!(clip_magnitude(u, 5.0), u);
    assert_eq!(clip_magnitude(u, f64::INFINITY), u);
}

/// The profiles' constants and what a controller a margin below them is.
#[test]
fn the_profiles_and_their_controllers() {
    for p in Profile::ALL {
        assert_eq!(Profile::from_name(p.name()), Some(p));
        let tb = p.testbed();
        assert_eq!(tb.time_step, 0.033);
        assert_eq!(tb.max_wheel_speed, 12.5);
        assert!((tb.max_angular - 2.0 * 0.2 / 0.11).abs() < 1e-12);
        let c = tb.controller(0.05, 0.01).unwrap();
        assert_eq!(c.max_linear(), 0.99 * 0.2);
        assert_eq!(c.max_angular(), 0.99 * tb.max_angular);
        assert_eq!(c.wheels().unwrap().max_wheel_speed, Some(0.99 * 12.5));
        assert!(tb.controller(0.05, 1.0).is_err() && tb.controller(0.05, f64::NAN).is_err());
        assert!(tb.controller(0.0, 0.0).is_err());
        // The steady turning rate the wheels allow a formation of radius R.
        let r = 0.85;
        assert!((tb.max_turn_rate(r) - 0.2 / (r + tb.axle_length / 2.0)).abs() < 1e-15);
    }
    assert_eq!(Profile::from_name("khepera"), None);
    let (g, r) = (Profile::Gternal.testbed(), Profile::Gritsbot.testbed());
    assert_eq!((g.axle_length, r.axle_length), (0.11, 0.105));
    assert!(g.clip_wheels && !r.clip_wheels);
    // gternal: points 0.025 m ahead, 0.135 m; gritsbot: the axles, 0.11 m.
    let pose = Pose::new(0.3, -0.2, 1.0);
    let ahead = g.collision_point(pose);
    assert!(((ahead - pose.axle()).norm() - 0.025).abs() < 1e-15);
    assert_eq!(r.collision_point(pose), pose.axle());
    assert!(g.collides(Vec2::ZERO, Vec2::new(0.135, 0.0)));
    assert!(!g.collides(Vec2::ZERO, Vec2::new(0.1351, 0.0)));
    assert_eq!(Testbed::MAX_ROBOTS, 50);
}

/// The arena's verdicts at its walls, as the simulator tests a pose
/// (strictly beyond a wall is outside), and its clearance to the nearest
/// wall, each wall in turn the nearest; a row's violation in closed form.
#[test]
fn the_arena_at_its_walls_and_a_rows_violation() {
    let a = Arena::ROBOTARIUM;
    let beyond = |x: f64, outward: f64| x + outward * 1e-12;
    for (p, out) in [
        (
            Vec2::new(a.x_min, 0.0),
            Vec2::new(beyond(a.x_min, -1.0), 0.0),
        ),
        (
            Vec2::new(a.x_max, 0.0),
            Vec2::new(beyond(a.x_max, 1.0), 0.0),
        ),
        (
            Vec2::new(0.0, a.y_min),
            Vec2::new(0.0, beyond(a.y_min, -1.0)),
        ),
        (
            Vec2::new(0.0, a.y_max),
            Vec2::new(0.0, beyond(a.y_max, 1.0)),
        ),
    ] {
        assert!(!a.is_outside(p), "on the wall is inside: {p:?}");
        assert!(a.is_outside(out), "beyond the wall is outside: {out:?}");
    }
    assert!(!a.is_outside(Vec2::ZERO));
    // Nearest wall: left, right, bottom, top in turn (x range 3.2, y range 2).
    for (p, want) in [
        (Vec2::new(-1.5, 0.0), 0.1),
        (Vec2::new(1.3, 0.0), 0.3),
        (Vec2::new(0.0, -0.75), 0.25),
        (Vec2::new(0.0, 0.4), 0.6),
        (Vec2::new(2.0, 0.0), -0.4),
    ] {
        assert!(
            (a.clearance(p) - want).abs() < 1e-15,
            "{p:?}: {}",
            a.clearance(p)
        );
    }
    let row = Constraint {
        normal: Vec2::new(1.0, 2.0),
        bound: 3.0,
    };
    assert_eq!(row.violation(Vec2::new(4.0, 5.0)), 11.0);
    assert_eq!(row.violation(Vec2::new(1.0, 1.0)), 0.0);
}

/// The four wall rows in closed form: `n . u <= 0.4 gamma (w - D/2)^3`,
/// top, bottom, right, left.
#[test]
fn the_wall_rows_in_closed_form() {
    let a = Arena::ROBOTARIUM;
    let (p, d, gain) = (Vec2::new(1.0, 0.5), 0.2, 100.0);
    let rows = barrier::walls(p, &a, d, gain);
    let g = WALL_GAIN_FACTOR * gain;
    let want = [
        (Vec2::new(0.0, 1.0), g * 0.4f64.powi(3)),
        (Vec2::new(0.0, -1.0), g * 1.4f64.powi(3)),
        (Vec2::new(1.0, 0.0), g * 0.5f64.powi(3)),
        (Vec2::new(-1.0, 0.0), g * 2.5f64.powi(3)),
    ];
    for (k, (row, (normal, bound))) in rows.iter().zip(want).enumerate() {
        assert_eq!(row.normal, normal, "row {k}");
        assert!(
            (row.bound - bound).abs() <= 1e-12 * bound,
            "row {k}: {} vs {bound}",
            row.bound
        );
    }
}

/// Which of a robot's limits become rows: with exact numbers (r = 0.5,
/// w_max = 4, b = 0.5: the wheels imply |v| <= 2 and |omega| <= 8), a limit
/// at least as loose as the wheels' is left out, a tighter one is a pair of
/// rows; every bound is the limit shrunk by 1e-9, so it stays strictly
/// inside the limiter; the wheel rows' normals are `+-(hd +- (b/2) n)`.
#[test]
fn the_actuator_rows_that_are_kept() {
    let wheels = Wheels {
        wheel_radius: 0.5,
        axle_length: 0.5,
        max_wheel_speed: Some(4.0),
    };
    let (theta, projection) = (0.3f64, 0.1);
    let rows_of = |v_max: f64, w_max: f64, wheels: Option<Wheels>| {
        let mut robot = Unicycle::new(projection, v_max, w_max).unwrap();
        if let Some(w) = wheels {
            robot = robot.with_wheels(w).unwrap();
        }
        let mut rows = [Constraint {
            normal: Vec2::ZERO,
            bound: 0.0,
        }; ACTUATOR_ROWS];
        let k = actuator_rows(theta, &robot, &mut rows);
        rows[..k].to_vec()
    };
    let bounds = |rows: &[Constraint]| rows.iter().map(|r| r.bound).collect::<Vec<_>>();
    let keep = 1.0 - 1e-9;
    // Both exactly the wheels' implied limits: the wheel rows alone.
    let rows = rows_of(2.0, 8.0, Some(wheels));
    assert_eq!(bounds(&rows), vec![keep * 2.0; 4]);
    let hd = Vec2::new(theta.cos(), theta.sin());
    let n = (1.0 / projection) * Vec2::new(-theta.sin(), theta.cos());
    for (row, want) in rows.iter().zip([
        hd + 0.25 * n,
        -(hd + 0.25 * n),
        hd - 0.25 * n,
        -(hd - 0.25 * n),
    ]) {
        assert!(
            (row.normal - want).norm() < 1e-12,
            "{:?} vs {want:?}",
            row.normal
        );
    }
    assert_eq!(rows_of(3.0, 9.0, Some(wheels)).len(), 4);
    // A tighter |v|, a tighter |omega|, both.
    assert_eq!(
        bounds(&rows_of(1.0, 8.0, Some(wheels))),
        [vec![keep; 2], vec![keep * 2.0; 4]].concat()
    );
    assert_eq!(
        bounds(&rows_of(2.0, 6.0, Some(wheels))),
        [vec![keep * 6.0; 2], vec![keep * 2.0; 4]].concat()
    );
    assert_eq!(rows_of(1.0, 6.0, Some(wheels)).len(), 8);
    // No wheel limit: the v and omega rows only.
    let free = Wheels {
        max_wheel_speed: None,
        ..wheels
    };
    assert_eq!(
        bounds(&rows_of(2.0, 8.0, Some(free))),
        vec![keep * 2.0, keep * 2.0, keep * 8.0, keep * 8.0]
    );
    assert_eq!(rows_of(2.0, 8.0, None).len(), 4);
    assert!(keep * 8.0 < 8.0);
}

/// A testbed with exact numbers: r = 0.25, b = 0.5, wheels at most 4 rad/s
/// (so v = 1, omega = 0 puts both wheels exactly on the limit).
fn exact_testbed() -> Testbed {
    Testbed {
        wheel_radius: 0.25,
        axle_length: 0.5,
        max_wheel_speed: 4.0,
        max_linear: 2.0,
        max_angular: 20.0,
        clip_wheels: true,
        ..Profile::Gternal.testbed()
    }
}

/// On the wheel limit is not over it (the simulator counts `> max`), the
/// next float above is; the clipping flag says the same, and a clipped
/// command comes back on the limit.
#[test]
fn the_wheel_limit_is_strict() {
    let tb = exact_testbed();
    assert_eq!(tb.wheel_speeds(1.0, 0.0), (4.0, 4.0));
    let above = f64::from_bits(1.0f64.to_bits() + 1);
    assert!(!tb.over_wheel_limit(1.0, 0.0));
    assert!(tb.over_wheel_limit(above, 0.0));
    assert!(tb.over_wheel_limit(-above, 0.0));
    // omega alone: l = -b omega / (2 r) = -omega, r = +omega.
    assert!(!tb.over_wheel_limit(0.0, 4.0) && tb.over_wheel_limit(0.0, 4.5));
    assert_eq!(tb.actuate(1.0, 0.0), (1.0, 0.0, false));
    let (v, w, clipped) = tb.actuate(1.5, 0.0);
    assert!(clipped);
    assert_eq!((v, w), (1.0, 0.0));
    let (v, w, clipped) = tb.actuate(-1.5, 0.0);
    assert!(clipped && v == -1.0 && w == 0.0);
    // One wheel over: the left at -6 clips to -4, the right at 2 stays.
    let (v, w, clipped) = tb.actuate(-0.5, 4.0);
    assert!(clipped);
    assert_eq!((v, w), (0.125 * (-4.0 + 2.0), 0.5 * (2.0 + 4.0)));
    // set_velocities: |v| and |omega| on their own, on the limit kept.
    assert_eq!(tb.set_velocities(2.0, -20.0), (2.0, -20.0));
    assert_eq!(tb.set_velocities(3.0, -25.0), (2.0, -20.0));
}

/// The collision point lies ahead along the heading (not behind), and the
/// collision test measures the difference of two points anywhere.
#[test]
fn the_collision_point_is_ahead_and_the_test_is_a_difference() {
    let g = Profile::Gternal.testbed();
    let pose = Pose::new(0.3, -0.2, 1.0);
    let ahead = g.collision_point(pose);
    let off = g.collision_offset;
    assert!((ahead.x - (0.3 + off * 1.0f64.cos())).abs() < 1e-15);
    assert!((ahead.y - (-0.2 + off * 1.0f64.sin())).abs() < 1e-15);
    let a = Vec2::new(1.0, 0.5);
    assert!(g.collides(a, a + Vec2::new(0.0, 0.135)));
    assert!(!g.collides(a, a + Vec2::new(0.0, 0.1351)));
}

/// A margin outside `[0, 1)` is refused, a negative one too; the turning
/// rate is set by the wheels when they are the tighter limit.
#[test]
fn margins_and_the_wheels_turning_rate() {
    let tb = exact_testbed();
    for m in [-0.5, 1.0, 1.5, f64::NAN, f64::INFINITY] {
        assert!(tb.controller(0.05, m).is_err(), "margin {m}");
    }
    // The wheels allow 4 x 0.25 = 1 m/s, below max_linear = 2.
    let r = 0.75;
    assert_eq!(tb.max_turn_rate(r), 1.0 / (r + 0.25));
}
