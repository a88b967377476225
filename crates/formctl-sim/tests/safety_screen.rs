//! Screening the centralized program's rows (`engine::safety::screen`): on
//! a set of crowded states, with some pair already inside the radius (so
//! that `prune` drops nothing), the screened solve must be the full
//! program's: the same command as the cascade on every row to 1e-12, the
//! same outcome, and a KKT point of every row by the solver-independent
//! test of `safety_hard`.

use super::safety::spec;
use super::safety_hard::{assert_kkt, dense_rows, flat};
use formctl_core::barrier::{self, ACTUATOR_ROWS, Arena, Constraint};
use formctl_core::{Unicycle, Vec2};
use formctl_sim::engine::safety::screen::{screened, screened_from};
use formctl_sim::engine::safety::{
    Row, RowKind, centralized_rows, filter, filter_every_row, prune,
};
use formctl_sim::variants::{Barrier, Safety};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` agents uniform in a square of half-width `half`, and law commands
/// of components uniform in `[-0.3, 0.3]`; but agents 1 and 2 are
/// `radius / 2` apart (inside the radius) and closing in at 0.2 each.
fn crowd(n: usize, half: f64, radius: f64, seed: u64) -> (Vec<Vec2>, Vec<Vec2>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random_range(-half..half), rng.random_range(-half..half)))
        .collect();
    points[1] = points[0] + Vec2::new(0.5 * radius, 0.0);
    let mut uhat: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)))
        .collect();
    uhat[0] = Vec2::new(0.2, 0.0);
    uhat[1] = Vec2::new(-0.2, 0.0);
    (points, uhat)
}

/// The test set: 7 and 50 agents, with and without an arena, 12 seeds
/// each; with `robot`, each agent's actuator rows at a heading of its own.
/// Only the states whose law command breaks some row are kept (the others
/// pose no program): all of them, as the closing pair breaks its own.
fn cases(robot: Option<&Unicycle>) -> Vec<(Safety, Vec<Vec2>, Vec<Row>)> {
    let arena = Arena {
        x_min: -3.2,
        x_max: 3.2,
        y_min: -3.2,
        y_max: 3.2,
    };
    let mut out = Vec::new();
    for n in [7, 50] {
        let half = if n == 7 { 0.8 } else { 3.0 };
        for walls in [None, Some(arena)] {
            for seed in 0..12 {
                let spec = spec(Barrier::Centralized, 0.15, walls);
                let (points, uhat) = crowd(n, half, spec.safety_radius, seed);
                let mut rows = centralized_rows(&spec, spec.safety_radius, &points);
                if let Some(robot) = robot {
                    for i in 0..n {
                        let mut own = [Constraint {
                            normal: Vec2::ZERO,
                            bound: 0.0,
                        }; ACTUATOR_ROWS];
                        let k = barrier::actuator_rows(0.7 * i as f64, robot, &mut own);
                        rows.extend(own[..k].iter().map(|c| Row {
                            entries: vec![(i, c.normal)],
                            bound: c.bound,
                            kind: RowKind::Actuator,
                        }));
                    }
                }
                if rows.iter().any(|r| r.violation(&uhat) > 0.0) {
                    out.push((spec, uhat, rows));
                }
            }
        }
    }
    assert_eq!(out.len(), 48, "every state poses a program");
    out
}

fn largest_difference(a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).norm())
        .fold(0.0, f64::max)
}

/// Screening on its own guess: it answers (it did drop rows) on nearly
/// every case, and [`filter`] gives the reference cascade's command and
/// outcome.
fn screened_equals_the_full_program(robot: Option<&Unicycle>) {
    let cases = cases(robot);
    let mut answered = 0;
    for (k, (spec, uhat, rows)) in cases.iter().enumerate() {
        let mut kept = rows.clone();
        prune(&mut kept, uhat);
        assert_eq!(
            kept.len(),
            rows.len(),
            "{k}: a pair inside the radius keeps every row"
        );
        let (reference, ref_outcome) = filter_every_row(uhat, rows.clone(), spec.max_iterations);
        let (u, outcome) = filter(uhat, rows.clone(), spec.max_iterations);
        assert_eq!(outcome, ref_outcome, "{k}");
        let d = largest_difference(&u, &reference);
        assert!(
            d <= 1e-12,
            "{k}: screened differs from the full program by {d:e}"
        );
        if let Some(s) = screened(uhat, rows, spec.max_iterations) {
            answered += 1;
            assert_eq!(s, u, "{k}: filter used the screened answer");
        }
    }
    assert!(
        answered * 10 >= cases.len() * 9,
        "screening answered only {answered} of {} cases",
        cases.len()
    );
}

#[test]
fn screening_gives_the_full_programs_command_for_single_integrators() {
    screened_equals_the_full_program(None);
}

#[test]
fn screening_gives_the_full_programs_command_with_actuator_rows() {
    let robot = Unicycle::new(0.05, 0.2, 3.0).unwrap();
    screened_equals_the_full_program(Some(&robot));
}

/// Started from the violated rows alone, the rows the solution breaks join
/// round by round; the answer is a KKT point of every row (the test written
/// out in `safety_hard`, independent of the solver) and the full program's.
#[test]
fn rows_missed_by_the_first_guess_join_and_the_answer_is_every_rows_kkt_point() {
    let mut answered = 0;
    let cases = cases(None);
    for (k, (spec, uhat, rows)) in cases.iter().enumerate() {
        let violated: Vec<bool> = rows.iter().map(|r| r.violation(uhat) > 0.0).collect();
        let Some(u) = screened_from(uhat, rows, spec.max_iterations, violated) else {
            continue;
        };
        answered += 1;
        let (_, dense) = dense_rows(uhat.len(), rows, |_| false);
        assert_kkt(&flat(uhat), &dense, &flat(&u));
        let (reference, _) = filter_every_row(uhat, rows.clone(), spec.max_iterations);
        let d = largest_difference(&u, &reference);
        assert!(d <= 1e-12, "{k}: {d:e}");
    }
    assert!(answered * 2 >= cases.len(), "{answered} of {}", cases.len());
}
