//! The barrier when its program is hard: infeasible, stopped short, or
//! posed from a state that is not finite. Each case is checked against
//! what it must mean: the rows that stay hard hold at the command, the
//! relaxed program's solution passes the KKT conditions of the program
//! with its slacks written out here, and an early stop that
//! polishing recovers gives the converged command.

use super::safety::{polygon_chain, spec, with_safety};
use formctl_core::barrier::{self, Arena};
use formctl_core::{Unicycle, Vec2};
use formctl_sim::SimError;
use formctl_sim::engine::safety::{
    Relaxation, Row, RowKind, SLACK_SCALE, SafetyFilter, centralized_rows,
};
use formctl_sim::variants::{Barrier, Safety};

/// The centralized rows at `points`, dense over `2N` velocity columns and
/// one slack column (coefficient `-SLACK_SCALE`) for each row `soft` picks.
fn dense_soft(
    spec: &Safety,
    points: &[Vec2],
    soft: impl Fn(RowKind) -> bool,
) -> (usize, Vec<(Vec<f64>, f64)>) {
    let rows = centralized_rows(spec, spec.safety_radius, points);
    dense_rows(points.len(), &rows, soft)
}

/// `rows` over `agents` velocities, dense over `2 agents` columns and one
/// slack column (coefficient `-SLACK_SCALE`) for each row `soft` picks.
pub(crate) fn dense_rows(
    agents: usize,
    rows: &[Row],
    soft: impl Fn(RowKind) -> bool,
) -> (usize, Vec<(Vec<f64>, f64)>) {
    let n = 2 * agents;
    let slacks = rows.iter().filter(|r| soft(r.kind)).count();
    let mut col = n;
    let dense = rows
        .iter()
        .map(|r| {
            let mut a = vec![0.0; n + slacks];
            for &(agent, c) in &r.entries {
                a[2 * agent] += c.x;
                a[2 * agent + 1] += c.y;
            }
            if soft(r.kind) {
                a[col] = -SLACK_SCALE;
                col += 1;
            }
            (a, r.bound)
        })
        .collect();
    (slacks, dense)
}

/// Checks that `x` solves `min |x - x0|^2` subject to `rows` (dense): it
/// satisfies every row, and `x0 - x` is a nonnegative combination of the
/// rows active at `x` (least squares on them, residual below 1e-9): the
/// KKT conditions, an optimality certificate independent of the solver.
pub(crate) fn assert_kkt(x0: &[f64], rows: &[(Vec<f64>, f64)], x: &[f64]) {
    use nalgebra::{DMatrix, DVector};
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let mut active = Vec::new();
    for (k, (a, b)) in rows.iter().enumerate() {
        let v = dot(a, x) - b;
        assert!(v <= 1e-9, "row {k} violated by {v}");
        if v > -1e-9 {
            active.push(k);
        }
    }
    let n = x.len();
    let at = DMatrix::from_fn(n, active.len(), |j, k| rows[active[k]].0[j]);
    let g = DVector::from_iterator(n, x0.iter().zip(x).map(|(p, q)| p - q));
    let lambda = at.clone().svd(true, true).solve(&g, 1e-14).unwrap();
    let residual = (&at * &lambda - &g).norm();
    assert!(
        residual < 1e-9,
        "x0 - x is not spanned by the active rows: {residual}"
    );
    assert!(
        lambda.iter().all(|&l| l >= -1e-9),
        "a negative multiplier: {lambda:?}"
    );
}

pub(crate) fn flat(u: &[Vec2]) -> Vec<f64> {
    u.iter().flat_map(|v| [v.x, v.y]).collect()
}

/// The largest violation of the `kind` rows at `u`.
fn worst(spec: &Safety, points: &[Vec2], u: &[Vec2], kind: RowKind) -> f64 {
    centralized_rows(spec, spec.safety_radius, points)
        .iter()
        .filter(|r| r.kind == kind)
        .map(|r| r.violation(u))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A corridor 0.2 wide for two agents 0.12 apart that must keep 0.15:
/// each is beyond its wall's margin (the wall rows say "move inwards") and
/// the pair's row says "move apart". No velocity satisfies both, so the
/// walls go soft and the pair stays hard.
#[test]
fn walls_that_cannot_hold_with_the_pairs_are_softened_and_the_pairs_kept() {
    let arena = Arena {
        x_min: -0.1,
        x_max: 0.1,
        y_min: -1.0,
        y_max: 1.0,
    };
    let spec = spec(Barrier::Centralized, 0.15, Some(arena));
    let points = [Vec2::new(-0.06, 0.0), Vec2::new(0.06, 0.0)];
    let law = [Vec2::new(0.05, 0.01), Vec2::new(-0.02, 0.03)];
    let mut u = law;
    let outcome = SafetyFilter::new(&spec)
        .apply(&points, &[], Vec2::new(0.0, 0.5), &mut u)
        .unwrap();
    assert!(outcome.active && outcome.infeasible, "{outcome:?}");
    assert_eq!(outcome.relaxed, Some(Relaxation::Walls));
    assert!(!outcome.stopped && outcome.failed.is_none());
    assert_ne!(u, law, "never the law's command");
    assert!(
        worst(&spec, &points, &u, RowKind::Pair) <= 1e-9,
        "the pair row stays hard"
    );
    assert!(
        worst(&spec, &points, &u, RowKind::Wall) > 0.0,
        "the walls could not all hold"
    );
    soft_optimum(&spec, &points, &law, &u, |k| k == RowKind::Wall);
}

/// Checks that `u` is the optimum of the program whose `soft` rows carry
/// slacks: the slacks each row needs at `u` completed, then the KKT test.
fn soft_optimum(
    spec: &Safety,
    points: &[Vec2],
    law: &[Vec2],
    u: &[Vec2],
    soft: impl Fn(RowKind) -> bool,
) {
    let (slacks, rows) = dense_soft(spec, points, soft);
    let n = 2 * points.len();
    let mut x0 = flat(law);
    x0.extend(std::iter::repeat_n(0.0, slacks));
    let mut x = flat(u);
    // The least slack each soft row needs at u: t = max(0, a.u - b) / 1e-3.
    for (a, b) in &rows {
        if let Some(j) = (n..n + slacks).find(|&j| a[j] != 0.0) {
            let au: f64 = a[..n].iter().zip(&x[..n]).map(|(p, q)| p * q).sum();
            x.push(((au - b).max(0.0)) / SLACK_SCALE);
            debug_assert_eq!(x.len() - 1, j);
        }
    }
    assert_kkt(&x0, &rows, &x);
}

/// Two agents on one point have a pair row with a zero normal and a
/// negative bound: no velocity satisfies it, so the pairs go soft (there
/// are no walls or actuator rows to relax first). The third agent, too
/// close to both, is pushed away as the soft program says.
#[test]
fn coincident_agents_leave_only_soft_pairs() {
    let spec = spec(Barrier::Centralized, 0.3, None);
    let points = [
        Vec2::new(0.5, 0.0),
        Vec2::new(0.5, 0.0),
        Vec2::new(0.7, 0.0),
    ];
    let law = [
        Vec2::new(0.1, 0.0),
        Vec2::new(0.0, 0.1),
        Vec2::new(-0.2, 0.0),
    ];
    let mut u = law;
    let outcome = SafetyFilter::new(&spec)
        .apply(&points, &[], Vec2::ZERO, &mut u)
        .unwrap();
    assert!(outcome.infeasible, "{outcome:?}");
    assert_eq!(outcome.relaxed, Some(Relaxation::Pairs));
    soft_optimum(&spec, &points, &law, &u, |k| k == RowKind::Pair);
    assert!(
        u[2].x > law[2].x,
        "agent 3 is slowed on its way in: {:?}",
        u[2]
    );
}

/// Two robots 0.1 apart that must keep 0.25 need to part at 0.072 m/s;
/// their limits allow about 0.011. The full program is infeasible, the
/// actuator rows are dropped, and the pair row then holds. The robots'
/// limiter cannot keep it: clipped to the limits, the command breaks the
/// row again (which is what "infeasible with the limits" means). The
/// limiter scales each robot on its own, so it keeps a pair's row only
/// when the row is slack enough; a row with a negative bound it breaks.
#[test]
fn limits_that_cannot_part_two_robots_are_dropped_and_the_pair_kept() {
    let robot = Unicycle::new(0.05, 0.01, 0.1).unwrap();
    let spec = Safety {
        magnitude_limit: f64::INFINITY,
        ..spec(Barrier::Centralized, 0.2, None)
    };
    let points = [Vec2::new(1.0, 0.0), Vec2::new(1.1, 0.0)];
    let headings = [0.0, 0.0];
    let law = [Vec2::new(0.005, 0.0), Vec2::new(-0.005, 0.0)];
    let mut u = law;
    let mut filter = SafetyFilter::for_unicycles(&spec, &robot);
    let outcome = filter
        .apply(&points, &headings, Vec2::ZERO, &mut u)
        .unwrap();
    assert!(outcome.infeasible, "{outcome:?}");
    assert_eq!(outcome.relaxed, Some(Relaxation::Actuator));
    let radius = spec.point_radius(robot.projection());
    let pair = barrier::pair(points[0], points[1], radius, spec.gain);
    let row = |u: &[Vec2]| pair.on_i.dot(u[0]) + pair.on_j.dot(u[1]) - pair.bound;
    assert!(
        pair.bound < 0.0 && row(&u) <= 1e-12,
        "the pair row holds: {}",
        row(&u)
    );
    // The command the robots execute, back in point velocities.
    let limited: Vec<Vec2> = (0..2)
        .map(|i| {
            let c = robot.command(headings[i], u[i]);
            formctl_core::robot::uni_to_si(headings[i], c.v, c.omega, robot.projection())
        })
        .collect();
    assert!(
        row(&limited) > 0.0,
        "the limiter breaks the negative-bound row: {}",
        row(&limited)
    );
}

/// Two agents closing in fast: a program whose solve is cut to a few
/// interior-point iterations is polished to the same command as the
/// converged solve (to 1e-12) and counted as polished, not failed.
#[test]
fn a_solve_stopped_short_is_polished_to_the_converged_command() {
    let base = spec(Barrier::Centralized, 0.2, None);
    let points = [
        Vec2::new(0.0, 0.0),
        Vec2::new(0.25, 0.02),
        Vec2::new(1.0, 1.0),
    ];
    let law = [
        Vec2::new(0.3, 0.0),
        Vec2::new(-0.3, 0.05),
        Vec2::new(0.1, -0.1),
    ];
    let mut converged = law;
    let full = SafetyFilter::new(&base)
        .apply(&points, &[], Vec2::ZERO, &mut converged)
        .unwrap();
    assert!(
        full.active && !full.polished && full.relaxed.is_none(),
        "{full:?}"
    );
    let mut polished = 0;
    for iterations in 1..=6 {
        let short = Safety {
            max_iterations: iterations,
            ..base
        };
        let mut u = law;
        let o = SafetyFilter::new(&short)
            .apply(&points, &[], Vec2::ZERO, &mut u)
            .unwrap();
        println!("{iterations} iterations: {o:?}");
        if o.failed.is_none() && o.relaxed.is_none() && !o.stopped {
            // Converged in time, or stopped short and polished: the
            // converged command either way.
            polished += u64::from(o.polished);
            for (a, b) in u.iter().zip(&converged) {
                assert!((*a - *b).norm() < 1e-12, "{iterations}: {a:?} vs {b:?}");
            }
        } else {
            assert!(!o.polished, "{iterations}: {o:?}");
        }
    }
    assert!(polished >= 1, "no short solve was recovered by polishing");
}

/// A NaN position makes NaN rows: the filter refuses them, naming the pair.
#[test]
fn a_row_that_is_not_finite_is_an_error_not_a_dropped_row() {
    let spec = spec(Barrier::Centralized, 0.2, None);
    let points = [Vec2::new(f64::NAN, 0.0), Vec2::new(1.0, 0.0)];
    let mut u = [Vec2::new(0.1, 0.0); 2];
    let err = SafetyFilter::new(&spec)
        .apply(&points, &[], Vec2::ZERO, &mut u)
        .unwrap_err();
    assert_eq!(err.kind, RowKind::Pair);
    assert_eq!(err.agents, vec![0, 1]);
    let msg = err.at(2.5).to_string();
    assert!(
        msg.contains("t = 2.5") && msg.contains("pair row of agent(s) 1 and 2"),
        "{msg}"
    );
}

/// A gain so large that the far pairs' bounds overflow to infinity ends a
/// run at its start with the barrier's error, in both modes, rather than
/// dropping those rows as satisfied.
#[test]
fn a_run_whose_rows_overflow_ends_with_the_barriers_error() {
    for sampled in [false, true] {
        let mut sim = polygon_chain(1.0, 0.1);
        if sampled {
            let mut cfg = *sim.config();
            cfg.mode = formctl_sim::Mode::Sampled { period: 0.1 };
            sim = sim.with_config(cfg).unwrap();
        }
        let safety = Safety {
            gain: 1e307,
            ..spec(Barrier::Centralized, 0.1, None)
        };
        let err = with_safety(sim, safety)
            .unwrap()
            .run(&mut formctl_sim::engine::NoObserver)
            .unwrap_err();
        match err {
            SimError::Barrier { t, ref reason } => {
                assert_eq!(t, 0.0, "{err}");
                assert!(reason.contains("pair row"), "{reason}");
            }
            other => panic!("sampled {sampled}: {other}"),
        }
    }
}

/// Continuous runs count every stage's program, each once: the filter's
/// count is the integrator's count of right-hand-side evaluations.
#[test]
fn continuous_runs_count_every_stage_once() {
    let safety = Safety {
        magnitude_limit: f64::INFINITY,
        ..spec(Barrier::Centralized, 0.6, None)
    };
    let sim = with_safety(polygon_chain(10.0, 0.5), safety).unwrap();
    let report = sim.run(&mut formctl_sim::engine::NoObserver).unwrap();
    let s = report.safety.unwrap();
    assert_eq!(s.unit, "stage");
    assert_eq!(
        s.steps, report.solver.rhs_evaluations,
        "{s:?} {:?}",
        report.solver
    );
    assert!(s.active_steps > 0 && s.active_steps < s.steps);
}
