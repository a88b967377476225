//! The barrier's quadratic program and what happens when it is hard.
//!
//! The program is `min sum_a |u_a - uhat_a|^2` subject to rows
//! `a . u <= b`. Each program ends in one of four ways:
//!
//! - **solved**: the solver converged; its point is refined on its active
//!   set to the exact KKT point ([`polish`]) when it can be, and is
//!   otherwise used once checked against every row;
//! - **polished**: the solver stopped short (its iteration limit, numerical
//!   trouble), and the refinement turned its iterate into a verified KKT
//!   point of the whole program;
//! - **failed, iterate checked**: the solver stopped short, no refinement
//!   worked, but its iterate satisfies every row; it is used;
//! - **unusable**: none of these. The program is then classified by a
//!   phase-1 program ([`infeasible`]): the smallest uniform violation
//!   `t*` any velocity can reach. `t* > 1e-6` means infeasible; otherwise
//!   the solver failed.
//!
//! An unusable program never hands back the law's command. The cascade
//! ([`filter`]) relaxes instead, in this order:
//!
//! 1. the full program (pairs, walls, the robots' own limits);
//! 2. without the actuator rows (the limiter clips afterwards);
//! 3. with the walls soft: each wall row gets its own slack `s >= 0`,
//!    `a . u - s <= b`, and `W s^2` joins the objective, `W = 1e6`;
//! 4. with the pairs soft as well.
//!
//! A level with nothing to relax (no actuator rows, no walls) is skipped.
//! The last level is always feasible. If even it is unusable, every
//! command is zero: the robots stop.
//!
//! The exported Robotarium script implements the same cascade, step for
//! step, on cvxopt (`formctl-io`'s `export/robotarium.py`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use formctl_core::Vec2;
use nalgebra::{DMatrix, DVector};

/// What a row keeps apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// Two agents (or one agent's half of a pair).
    Pair,
    /// An agent and one of the arena's walls.
    Wall,
    /// A robot's own limit (wheel speed, `|v|`, `|omega|`).
    Actuator,
}

impl RowKind {
    /// `"pair"`, `"wall"` or `"actuator"`.
    pub fn name(self) -> &'static str {
        match self {
            RowKind::Pair => "pair",
            RowKind::Wall => "wall",
            RowKind::Actuator => "actuator",
        }
    }
}

/// One row of a program: `sum over entries (agent, coefficients) . u_agent
/// <= bound`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `(agent, coefficients on its velocity)`.
    pub entries: Vec<(usize, Vec2)>,
    /// The right-hand side.
    pub bound: f64,
    /// What it keeps apart.
    pub kind: RowKind,
}

impl Row {
    /// `lhs(u) - bound`: positive where `u` violates the row.
    pub fn violation(&self, u: &[Vec2]) -> f64 {
        self.entries.iter().map(|&(a, c)| c.dot(u[a])).sum::<f64>() - self.bound
    }

    /// `|a|`: the norm of the row's coefficients over every velocity.
    pub fn norm(&self) -> f64 {
        self.entries
            .iter()
            .map(|(_, c)| c.norm_squared())
            .sum::<f64>()
            .sqrt()
    }

    /// Whether every coefficient and the bound are finite.
    pub fn is_finite(&self) -> bool {
        self.bound.is_finite()
            && self
                .entries
                .iter()
                .all(|(_, c)| c.x.is_finite() && c.y.is_finite())
    }
}

/// The deepest relaxation a program needed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Relaxation {
    /// Solved without the actuator rows.
    Actuator,
    /// Solved with soft walls (and no actuator rows).
    Walls,
    /// Solved with soft walls and soft pairs (and no actuator rows).
    Pairs,
}

impl Relaxation {
    /// `"actuator"`, `"walls"` or `"pairs"`.
    pub fn name(self) -> &'static str {
        match self {
            Relaxation::Actuator => "actuator",
            Relaxation::Walls => "walls",
            Relaxation::Pairs => "pairs",
        }
    }
}

/// What the programs of one control step (or stage) did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterOutcome {
    /// Some row was violated by the clipped law command, so a program was
    /// posed (the command changed).
    pub active: bool,
    /// A full program was infeasible (the phase-1 test).
    pub infeasible: bool,
    /// A solve stopped short and the refinement recovered its KKT point.
    pub polished: bool,
    /// A solve failed for another reason than infeasibility and was not
    /// recovered: the solver's status (its iterate was used after the
    /// check, or the cascade went on).
    pub failed: Option<&'static str>,
    /// The deepest relaxation used.
    pub relaxed: Option<Relaxation>,
    /// No program was usable: the commands were set to zero.
    pub stopped: bool,
}

impl FilterOutcome {
    /// Both outcomes at once (one agent's program after another's).
    pub fn merge(&mut self, other: FilterOutcome) {
        self.active |= other.active;
        self.infeasible |= other.infeasible;
        self.polished |= other.polished;
        self.failed = self.failed.or(other.failed);
        self.relaxed = self.relaxed.max(other.relaxed);
        self.stopped |= other.stopped;
    }
}

/// `1 / sqrt(W)`: a soft row's slack enters the program as `t = sqrt(W) s`,
/// so that the objective stays `|x - x0|^2`. `W = 1e6` weighs a squared
/// violation a million times a squared change of command.
pub const SLACK_SCALE: f64 = 1e-3;

/// Iterates checked against the rows must satisfy each to this share of
/// its scale ([`Dense::sizes`]).
pub const CHECK_TOLERANCE: f64 = 1e-9;

/// A row outside a refined active set must hold to this share of its
/// scale ([`Dense::sizes`]) for the point to be the program's KKT point.
pub const JOIN_TOLERANCE: f64 = 1e-12;

/// The program on `rows` (already known to be finite and violated by
/// `uhat`): the velocities and what happened. The rows that cannot be
/// active are pruned ([`prune`]); the hard program is then solved on the
/// rows near `uhat` alone when that provably gives its solution
/// ([`super::screen`]), and otherwise by the cascade of the module's list
/// on every row, as [`filter_every_row`] does.
pub fn filter(uhat: &[Vec2], mut rows: Vec<Row>, iterations: u32) -> (Vec<Vec2>, FilterOutcome) {
    prune(&mut rows, uhat);
    if let Some(u) = super::screen::screened(uhat, &rows, iterations) {
        return (u, active());
    }
    cascade(uhat, &rows, iterations)
}

/// The reference for [`filter`]: the cascade of the module's list on every
/// row that [`prune`] keeps, with no screening.
pub fn filter_every_row(
    uhat: &[Vec2],
    mut rows: Vec<Row>,
    iterations: u32,
) -> (Vec<Vec2>, FilterOutcome) {
    prune(&mut rows, uhat);
    cascade(uhat, &rows, iterations)
}

/// The outcome of a program that was posed and solved.
fn active() -> FilterOutcome {
    FilterOutcome {
        active: true,
        ..FilterOutcome::default()
    }
}

/// The cascade of the module's list on `rows`.
fn cascade(uhat: &[Vec2], rows: &[Row], iterations: u32) -> (Vec<Vec2>, FilterOutcome) {
    let mut outcome = active();
    let has = |kind| rows.iter().any(|r| r.kind == kind);
    let levels = [
        (None, true),
        (Some(Relaxation::Actuator), has(RowKind::Actuator)),
        (Some(Relaxation::Walls), has(RowKind::Wall)),
        (Some(Relaxation::Pairs), true),
    ];
    for (level, applies) in levels {
        if !applies {
            continue;
        }
        let posed: Vec<(&Row, bool)> = rows
            .iter()
            .filter(|r| level.is_none() || r.kind != RowKind::Actuator)
            .map(|r| (r, soft(level, r.kind)))
            .collect();
        match solve(uhat, &posed, iterations) {
            Solve::Exact(x) | Solve::Solved(x) => return (x, relaxed(outcome, level)),
            Solve::Polished(x) => {
                outcome.polished = true;
                return (x, relaxed(outcome, level));
            }
            Solve::Checked(x, status) => {
                outcome.failed = outcome.failed.or(Some(status));
                return (x, relaxed(outcome, level));
            }
            Solve::Unusable(status) => {
                let hard: Vec<&Row> = posed.iter().filter(|(_, s)| !s).map(|(r, _)| *r).collect();
                match infeasible(uhat.len(), &hard) {
                    Some(true) if level.is_none() => outcome.infeasible = true,
                    Some(true) => {}
                    _ => outcome.failed = outcome.failed.or(Some(status)),
                }
            }
        }
    }
    outcome.stopped = true;
    (vec![Vec2::ZERO; uhat.len()], outcome)
}

fn relaxed(mut outcome: FilterOutcome, level: Option<Relaxation>) -> FilterOutcome {
    outcome.relaxed = level;
    outcome
}

/// Whether a row of `kind` is soft at `level`.
fn soft(level: Option<Relaxation>, kind: RowKind) -> bool {
    match level {
        None | Some(Relaxation::Actuator) => false,
        Some(Relaxation::Walls) => kind == RowKind::Wall,
        Some(Relaxation::Pairs) => kind != RowKind::Actuator,
    }
}

/// How one solve ended (the module's list); `Exact` is solved and refined
/// to the program's KKT point, `Solved` solved and only checked.
#[derive(Debug)]
pub(super) enum Solve {
    Exact(Vec<Vec2>),
    Solved(Vec<Vec2>),
    Polished(Vec<Vec2>),
    Checked(Vec<Vec2>, &'static str),
    Unusable(&'static str),
}

/// A program in dense form over `x = (u, t)`: `u` two columns per agent,
/// then one slack column per soft row; the objective `|x - x0|^2` with
/// `x0 = (uhat, 0)`.
struct Dense {
    a: DMatrix<f64>,
    b: DVector<f64>,
    x0: DVector<f64>,
    agents: usize,
}

impl Dense {
    fn new(uhat: &[Vec2], rows: &[(&Row, bool)]) -> Self {
        let n = 2 * uhat.len();
        let slacks = rows.iter().filter(|(_, s)| *s).count();
        let mut a = DMatrix::zeros(rows.len(), n + slacks);
        let mut slack = n;
        for (k, (row, soft)) in rows.iter().enumerate() {
            for &(agent, c) in &row.entries {
                a[(k, 2 * agent)] += c.x;
                a[(k, 2 * agent + 1)] += c.y;
            }
            if *soft {
                a[(k, slack)] = -SLACK_SCALE;
                slack += 1;
            }
        }
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|(r, _)| r.bound));
        let x0 = DVector::from_iterator(
            n + slacks,
            uhat.iter()
                .flat_map(|u| [u.x, u.y])
                .chain(std::iter::repeat_n(0.0, slacks)),
        );
        Dense {
            a,
            b,
            x0,
            agents: uhat.len(),
        }
    }

    /// Each row's scale for the checks: `|a_k| (1 + max |x0|) + |b_k|`
    /// (the slacks' entries of `x0` are 0: [`check_scale`] of `uhat`).
    fn sizes(&self) -> Vec<f64> {
        let scale = check_scale(&self.velocities(self.x0.as_slice()));
        (0..self.a.nrows())
            .map(|k| self.a.row(k).norm() * scale + self.b[k].abs())
            .collect()
    }

    /// The worst scaled violation at `x`, and its row (`None` for no row;
    /// the first of equal ones, as NumPy's `argmax` in the exported script).
    fn worst(&self, x: &DVector<f64>, sizes: &[f64]) -> Option<(usize, f64)> {
        let viol = &self.a * x - &self.b;
        (0..viol.len())
            .rev()
            .map(|k| (k, viol[k] / sizes[k]))
            .max_by(|p, q| p.1.total_cmp(&q.1))
    }

    /// [`Dense::worst`] over the rows not in `active`.
    fn worst_outside(
        &self,
        x: &DVector<f64>,
        sizes: &[f64],
        active: &[usize],
    ) -> Option<(usize, f64)> {
        let viol = &self.a * x - &self.b;
        (0..viol.len())
            .rev()
            .filter(|k| !active.contains(k))
            .map(|k| (k, viol[k] / sizes[k]))
            .max_by(|p, q| p.1.total_cmp(&q.1))
    }

    fn velocities(&self, x: &[f64]) -> Vec<Vec2> {
        x[..2 * self.agents]
            .chunks_exact(2)
            .map(|c| Vec2::new(c[0], c[1]))
            .collect()
    }
}

/// `|uhat|` over the stacked velocities: the step from `uhat` to `u = 0`.
pub(super) fn stacked_norm(uhat: &[Vec2]) -> f64 {
    uhat.iter().map(|u| u.norm_squared()).sum::<f64>().sqrt()
}

/// `1 + max |uhat|` over every velocity's components: the factor on `|a_k|`
/// in a row's scale ([`Dense::sizes`]).
pub(super) fn check_scale(uhat: &[Vec2]) -> f64 {
    1.0 + uhat
        .iter()
        .flat_map(|u| [u.x.abs(), u.y.abs()])
        .fold(0.0, f64::max)
}

/// Clarabel's settings: quiet, one thread, no time limit (so the iterates
/// do not depend on the machine's speed), `iterations` at most, its default
/// tolerances (1e-8).
fn settings(iterations: u32) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_threads: 1,
        max_iter: iterations,
        ..DefaultSettings::default()
    }
}

/// A solver status as the outcome names it.
fn status_name(status: SolverStatus) -> &'static str {
    match status {
        SolverStatus::MaxIterations => "max_iterations",
        SolverStatus::MaxTime => "max_time",
        SolverStatus::NumericalError => "numerical_error",
        SolverStatus::InsufficientProgress => "insufficient_progress",
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            "primal_infeasible"
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => "dual_infeasible",
        _ => "unsolved",
    }
}

/// One program with Clarabel, then the module's list.
pub(super) fn solve(uhat: &[Vec2], rows: &[(&Row, bool)], iterations: u32) -> Solve {
    let dense = Dense::new(uhat, rows);
    let n = dense.x0.len();
    let p = CscMatrix::identity(n);
    let q: Vec<f64> = dense.x0.iter().map(|v| -v).collect();
    let a = csc(&dense.a);
    let b: Vec<f64> = dense.b.iter().copied().collect();
    let cones = [NonnegativeConeT(rows.len())];
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings(iterations)) else {
        return Solve::Unusable("setup_failed");
    };
    solver.solve();
    let sol = &solver.solution;
    if !sol.x.iter().all(|v| v.is_finite()) {
        return Solve::Unusable(status_name(sol.status));
    }
    let converged = matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    );
    if let Some(x) = polish(&dense, &sol.z, &sol.s) {
        let u = dense.velocities(&x);
        return if converged {
            Solve::Exact(u)
        } else {
            Solve::Polished(u)
        };
    }
    // Not refined: the solver's own point, used only once it is checked
    // against every row (a solver may call a barely infeasible program
    // almost solved).
    let x = DVector::from_column_slice(&sol.x);
    let holds = dense
        .worst(&x, &dense.sizes())
        .is_none_or(|(_, v)| v <= CHECK_TOLERANCE);
    match (holds, converged) {
        (true, true) => Solve::Solved(dense.velocities(&sol.x)),
        (true, false) => Solve::Checked(dense.velocities(&sol.x), status_name(sol.status)),
        (false, _) => Solve::Unusable(status_name(sol.status)),
    }
}

/// The phase-1 test of the hard `rows` over `agents` velocities:
/// `min t + (eps / 2) |u|^2` subject to `a_k . u - |a_k| t <= b_k` and
/// `t >= -1`, `eps` = [`PHASE1_REGULARISATION`] (it keeps the program's
/// matrix of full rank for cvxopt, and moves `t*` by at most
/// `eps |u|^2 / 2`). `t*` is the least uniform violation any velocity
/// reaches, in length/s. `Some(true)` when `t* > 1e-6`
/// ([`PHASE1_TOLERANCE`], above cvxopt's accuracy) , `Some(false)` when
/// not, `None` when the test itself failed.
pub fn infeasible(agents: usize, rows: &[&Row]) -> Option<bool> {
    // A row without coefficients holds or fails whatever the velocities
    // (two agents on one point): it is settled here, not by the program.
    let zero = |r: &&&Row| r.entries.iter().all(|(_, c)| *c == Vec2::ZERO);
    if rows.iter().filter(zero).any(|r| r.bound < 0.0) {
        return Some(true);
    }
    let rows: Vec<&Row> = rows.iter().filter(|r| !zero(r)).copied().collect();
    if rows.is_empty() {
        return Some(false);
    }
    let n = 2 * agents;
    let posed: Vec<(&Row, bool)> = rows.iter().map(|r| (*r, false)).collect();
    let dense = Dense::new(&vec![Vec2::ZERO; agents], &posed);
    let m = rows.len();
    // (Rows with coefficients but none on an agent's column leave that
    // column to the regularisation alone.)
    let mut a = DMatrix::zeros(m + 1, n + 1);
    for k in 0..m {
        for j in 0..n {
            a[(k, j)] = dense.a[(k, j)];
        }
        a[(k, n)] = -dense.a.row(k).norm();
    }
    a[(m, n)] = -1.0;
    let mut b: Vec<f64> = dense.b.iter().copied().collect();
    b.push(1.0);
    let mut q = vec![0.0; n + 1];
    q[n] = 1.0;
    let mut p = DMatrix::zeros(n + 1, n + 1);
    for j in 0..n {
        p[(j, j)] = PHASE1_REGULARISATION;
    }
    let cones = [NonnegativeConeT(m + 1)];
    let mut solver = DefaultSolver::new(&csc(&p), &q, &csc(&a), &b, &cones, settings(200)).ok()?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(sol.x[n] > PHASE1_TOLERANCE),
        _ => None,
    }
}

/// The phase-1 test's threshold on `t*` (length/s).
pub const PHASE1_TOLERANCE: f64 = 1e-6;

/// The phase-1 test's weight on `|u|^2 / 2`.
pub const PHASE1_REGULARISATION: f64 = 1e-9;

/// Drops the rows that cannot be active at the solution, which leaves the
/// solution unchanged and the program well scaled (the cubic makes far
/// pairs' bounds enormous beside the velocities).
///
/// When every bound is `>= 0`, `u = 0` is feasible, so the solution `u*`
/// is no farther from `uhat` than 0 is: `|u* - uhat| <= |uhat|`, hence
/// `|u*| <= 2 |uhat|` (norms over the whole stacked vector). A row
/// `a . u <= b` with `2 |a| |uhat| < b` then holds strictly at every such
/// `u`, so it is inactive and can be dropped. With a negative bound (a pair
/// inside the radius, an agent beyond a wall's margin) no row is dropped.
/// The same holds for every relaxed program: dropping rows or adding
/// slacks keeps `u = 0` feasible.
pub fn prune(rows: &mut Vec<Row>, uhat: &[Vec2]) {
    if rows.iter().any(|r| r.bound < 0.0) {
        return;
    }
    let reach = 2.0 * stacked_norm(uhat);
    // A little slack over the bound, so that rounding in `reach` never
    // drops a row that could just touch.
    rows.retain(|r| r.norm() * reach * (1.0 + 1e-9) >= r.bound);
}

/// The solver's point refined to the rounding of its active set. The rows
/// whose multiplier `z` exceeds their slack `s` start as the active set
/// ([`refine`]); when that set does not lead to a KKT point within its
/// budget, the refinement starts again from no active row at all, with a
/// larger budget (a primal active-set method from `x0`). `None` when
/// neither ends at a KKT point. Both starts end, when they end, at the
/// program's one solution: the solvers' different iterates give the same
/// command. This makes the filtered command a piecewise smooth function of
/// the state, which the continuous integrator needs, and agree with any
/// other exact solver to the last digits.
fn polish(dense: &Dense, z: &[f64], s: &[f64]) -> Option<Vec<f64>> {
    let rows = dense.a.nrows();
    let guess = z.len() == rows && s.len() == rows && z.iter().chain(s).all(|v| v.is_finite());
    let from_solver = guess
        .then(|| {
            let active = (0..rows).filter(|&k| z[k] > s[k]).collect();
            refine(dense, active, 2 * rows.min(8) + 1)
        })
        .flatten();
    from_solver.or_else(|| refine(dense, Vec::new(), 4 * rows.min(32) + 1))
}

/// From the active set `active`: the equality-constrained program on it is
/// solved exactly, `x = x0 - A^T lambda` with `(A A^T) lambda = A x0 - b`
/// (Cholesky); then, at most `budget` times, the row with the most
/// negative multiplier leaves the set, or else the most violated row joins
/// it, until the point is a KKT point of the whole program (every
/// `lambda >= 0`, every other row satisfied to [`JOIN_TOLERANCE`] of its
/// scale, and
/// every row, the active ones too, to [`CHECK_TOLERANCE`]: an
/// ill-conditioned set can solve badly). `None` when that does not happen
/// (a degenerate set, the budget spent).
fn refine(dense: &Dense, mut active: Vec<usize>, budget: usize) -> Option<Vec<f64>> {
    let sizes = dense.sizes();
    for _ in 0..budget {
        let a = dense.a.select_rows(&active);
        let rhs = &a * &dense.x0 - dense.b.select_rows(&active);
        let lambda = (&a * a.transpose()).cholesky()?.solve(&rhs);
        if let Some((worst, _)) = lambda
            .iter()
            .enumerate()
            .filter(|(_, l)| l.is_nan() || **l < 0.0)
            .min_by(|x, y| x.1.total_cmp(y.1))
        {
            active.remove(worst);
            continue;
        }
        let x = &dense.x0 - a.transpose() * &lambda;
        // The active rows hold with equality up to rounding: only the
        // others can join.
        match dense.worst_outside(&x, &sizes, &active) {
            Some((_, v)) if v.is_nan() => return None,
            Some((k, v)) if v > JOIN_TOLERANCE => active.push(k),
            // The equality solve is only as good as its conditioning: the
            // point must hold every row, the active ones too.
            _ => {
                let holds = dense
                    .worst(&x, &sizes)
                    .is_none_or(|(_, v)| v <= CHECK_TOLERANCE);
                return holds.then(|| x.as_slice().to_vec());
            }
        }
    }
    None
}

/// A dense matrix in compressed-sparse-column form (its nonzeros only).
fn csc(a: &DMatrix<f64>) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(a.ncols() + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = a[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(a.nrows(), a.ncols(), colptr, rowval, nzval)
}
