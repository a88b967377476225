//! Screening the hard program's rows: the program is solved on the rows
//! near `uhat` alone, and the others are checked at its solution.
//!
//! The centralized program has a row per pair, `N (N - 1) / 2` of them
//! (1225 at 50 agents), and the interior-point solver's work grows with
//! every row. Far pairs' rows cannot be active (the cubic makes their
//! bounds enormous), but [`super::prune`] can drop them only when `u = 0`
//! is feasible; a single pair inside the radius (a negative bound) keeps
//! every row in the program.
//!
//! **Why the answer is the full program's.** Let `F` be the set of
//! velocities that satisfy every row, `F_S ⊇ F` the set that satisfies a
//! subset `S` of them, and `u_S` the minimiser of `|u - uhat|^2` over
//! `F_S` (one point: the objective is strictly convex). If `u_S` lies in
//! `F`, then every `u` in `F` lies in `F_S` too, so
//! `|u - uhat| >= |u_S - uhat|`: `u_S` is the minimiser over `F`, the full
//! program's one solution. No row of `S`'s complement is assumed inactive;
//! each is checked.
//!
//! In floating point: `u_S` is used only when the solver converged on `S`
//! and the refinement turned its point into a verified KKT point of `S`
//! ([`super::program`]'s `polish`: every multiplier `>= 0`, every row
//! outside its active set held to [`JOIN_TOLERANCE`] of its scale, every
//! row to [`super::CHECK_TOLERANCE`]), and only when every row outside `S`
//! holds at `u_S` to [`JOIN_TOLERANCE`] of the same scale. With zero
//! multipliers on those rows, `u_S` is then a KKT point of the full program
//! by the refinement's own test: the point the full program's polish
//! accepts, to its rounding.
//!
//! Rows outside `S` that fail the check join `S` and the program is solved
//! again, at most [`ROUNDS`] times. Any other ending (the solver stopped
//! short, the refinement failed, the program on `S` is infeasible or
//! unusable) gives up screening: the full cascade then runs on every row
//! as before, so infeasibility, every relaxation and every failure is the
//! full program's. What screening does change is the solver's status when
//! it succeeds: it is the status of the program on `S`, and that program
//! converges where the full one might have stopped short.
//!
//! Which rows are near is a guess, not a bound (the check makes the answer
//! exact whatever the guess): row `k` is posed when its distance from
//! `uhat`, `d_k = (b_k - a_k . uhat) / |a_k|`, is at most
//! `2 (|uhat| + max_k (-d_k))` (norms over the stacked velocities): twice
//! the step to `u = 0` plus the step the most violated row needs alone.
//! A row without coefficients is posed when its bound is `<= 0`.

use super::program::{JOIN_TOLERANCE, Row, Solve, check_scale, solve, stacked_norm};
use formctl_core::Vec2;

/// How many times rows may join the screened program before the full
/// program is solved instead.
pub const ROUNDS: usize = 4;

/// The hard program's solution from the rows near `uhat` (the module's
/// guess), or `None` when screening drops no row or does not end in a
/// verified solution.
pub fn screened(uhat: &[Vec2], rows: &[Row], iterations: u32) -> Option<Vec<Vec2>> {
    let norms: Vec<f64> = rows.iter().map(Row::norm).collect();
    let posed = near(uhat, rows, &norms);
    screen(uhat, rows, &norms, iterations, posed)
}

/// [`screened`] from the rows `posed` picks (one flag per row) rather than
/// the module's guess.
pub fn screened_from(
    uhat: &[Vec2],
    rows: &[Row],
    iterations: u32,
    posed: Vec<bool>,
) -> Option<Vec<Vec2>> {
    let norms: Vec<f64> = rows.iter().map(Row::norm).collect();
    screen(uhat, rows, &norms, iterations, posed)
}

/// The screening rounds from `posed`, each row's `|a_k|` in `norms`.
fn screen(
    uhat: &[Vec2],
    rows: &[Row],
    norms: &[f64],
    iterations: u32,
    mut posed: Vec<bool>,
) -> Option<Vec<Vec2>> {
    let scale = check_scale(uhat);
    for _ in 0..ROUNDS {
        if posed.iter().all(|&p| p) {
            return None;
        }
        let program: Vec<(&Row, bool)> = rows
            .iter()
            .zip(&posed)
            .filter(|(_, p)| **p)
            .map(|(r, _)| (r, false))
            .collect();
        let Solve::Exact(u) = solve(uhat, &program, iterations) else {
            return None;
        };
        let mut missed = false;
        for (k, r) in rows.iter().enumerate() {
            let size = norms[k] * scale + r.bound.abs();
            let v = r.violation(&u);
            // NaN counts as missed.
            if !posed[k] && (v.is_nan() || v > JOIN_TOLERANCE * size) {
                posed[k] = true;
                missed = true;
            }
        }
        if !missed {
            return Some(u);
        }
    }
    None
}

/// Which rows are near `uhat` (the module's guess).
fn near(uhat: &[Vec2], rows: &[Row], norms: &[f64]) -> Vec<bool> {
    let violations: Vec<f64> = rows.iter().map(|r| r.violation(uhat)).collect();
    let deepest = violations
        .iter()
        .zip(norms)
        .filter(|(_, n)| **n > 0.0)
        .map(|(v, n)| v / n)
        .fold(0.0, f64::max);
    let reach = 2.0 * (stacked_norm(uhat) + deepest);
    violations
        .iter()
        .zip(norms)
        .map(|(v, n)| v + n * reach >= 0.0)
        .collect()
}
