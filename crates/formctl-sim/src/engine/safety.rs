//! The barrier certificate as the engines apply it: the law's commands
//! replaced by the closest ones that satisfy every row of
//! [`formctl_core::barrier`].
//!
//! Each evaluation:
//!
//! 1. clips every agent's command to `magnitude_limit`, giving `uhat`;
//! 2. builds the rows at the agents' current points;
//! 3. when `uhat` already satisfies every row it is the program's solution
//!    (the unconstrained minimiser is feasible) and is returned bit for bit;
//! 4. otherwise solves `min sum_i |u_i - uhat_i|^2` subject to the rows with
//!    Clarabel (an interior-point solver; pure Rust, deterministic).
//!
//! **Centralized** (`Barrier::Centralized`): one program over all `2N`
//! velocities with a row per pair and per agent and wall, as the
//! Robotarium's `create_single_integrator_barrier_certificate_with_boundary`
//! poses it. Whenever the program is feasible, every pair's
//! `dh/dt >= -gamma_b h^3` holds, so in continuous time no pair that starts
//! `D_s` apart ever comes closer.
//!
//! **Local** (`Barrier::Local`): each agent solves a program over its own
//! velocity alone, with [`formctl_core::barrier::half_pair`] for every agent
//! it senses within `sensing_radius` (their positions taken in its own local
//! frame) and its wall rows. When both agents of a pair solve feasible
//! programs and apply what they solved, the two halves add up to the pair's
//! row, so the centralized guarantee holds; it needs no communication. What
//! it does not give: an agent's half is more conservative than the joint
//! program (it cannot lean on the other agent doing more than half), an
//! agent that cannot do its half (its own program infeasible, or its command
//! changed afterwards by actuator limits) breaks the guarantee for its
//! pairs, and a pair enters the program only once within `sensing_radius`
//! (in continuous time still in time, as `h` is positive there).
//!
//! A program that is infeasible (or that the solver fails on) is counted;
//! the step then uses the solver's last iterate when it failed for another
//! reason with a finite one, else the clipped law command.

use crate::variants::{Barrier, Safety};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use formctl_core::barrier::{self, Constraint, clip_magnitude};
use formctl_core::{LocalFrame, Unicycle, Vec2};

/// What one evaluation of the filter did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilterOutcome {
    /// Whether some row was violated by the clipped law command, so a
    /// program was solved (the command changed).
    pub active: bool,
    /// Whether a program was infeasible or the solver failed.
    pub infeasible: bool,
}

/// What the filter did over a run, at every control step (sampled) or
/// accepted step (continuous).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyReport {
    /// `"centralized"` or `"local"`.
    pub barrier: &'static str,
    /// The radius the rows keep between the points they act on (length).
    pub radius: f64,
    /// Steps counted.
    pub steps: u64,
    /// Steps at which the filter changed some command.
    pub active_steps: u64,
    /// Steps at which a program was infeasible or the solver failed.
    pub infeasible_steps: u64,
    /// The smallest distance between two agents' points at those steps and
    /// the recorded states (length; infinite for one agent).
    pub min_distance: f64,
    /// When (s).
    pub min_distance_t: f64,
    /// Between which agents (0-based, `i < j`).
    pub min_distance_agents: (usize, usize),
}

impl SafetyReport {
    /// `active_steps / steps` (0 for no step).
    pub fn active_fraction(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.active_steps as f64 / self.steps as f64
        }
    }
}

/// The filter: the spec, the radius on the points, scratch and the report.
#[derive(Debug)]
pub struct SafetyFilter {
    spec: Safety,
    radius: f64,
    robot: Option<Unicycle>,
    uhat: Vec<Vec2>,
    report: SafetyReport,
}

impl SafetyFilter {
    /// The filter of `spec` for single integrators.
    pub fn new(spec: &Safety) -> Self {
        Self::build(spec, None)
    }

    /// The filter of `spec` for unicycles: rows on the controlled points,
    /// with the radius `safety_radius + projection`, and each robot's own
    /// limits as rows ([`barrier::actuator_rows`]).
    pub fn for_unicycles(spec: &Safety, robot: &Unicycle) -> Self {
        Self::build(spec, Some(*robot))
    }

    fn build(spec: &Safety, robot: Option<Unicycle>) -> Self {
        let radius = spec.point_radius(robot.map_or(0.0, |r| r.projection()));
        SafetyFilter {
            spec: *spec,
            radius,
            robot,
            uhat: Vec::new(),
            report: SafetyReport {
                barrier: spec.barrier.name(),
                radius,
                steps: 0,
                active_steps: 0,
                infeasible_steps: 0,
                min_distance: f64::INFINITY,
                min_distance_t: 0.0,
                min_distance_agents: (0, 0),
            },
        }
    }

    /// The radius the rows keep between points.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Filters the commands `u` of agents at `points` in place; `target` is
    /// where each agent's local frame points from (the law's target);
    /// `headings` are the unicycles' (empty for single integrators).
    pub fn apply(
        &mut self,
        points: &[Vec2],
        headings: &[f64],
        target: Vec2,
        u: &mut [Vec2],
    ) -> FilterOutcome {
        debug_assert_eq!(points.len(), u.len());
        self.uhat.clear();
        self.uhat.extend(
            u.iter()
                .map(|&c| clip_magnitude(c, self.spec.magnitude_limit)),
        );
        let robot = self.robot;
        let limits = Limits {
            robot: robot.as_ref(),
            headings,
        };
        match self.spec.barrier {
            Barrier::Centralized => self.centralized(points, &limits, u),
            Barrier::Local { sensing_radius } => {
                self.local(points, &limits, target, sensing_radius, u)
            }
        }
    }

    /// Counts one step with its outcome and notes the closest pair of
    /// `points` at time `t`.
    pub fn count(&mut self, t: f64, points: &[Vec2], outcome: FilterOutcome) {
        self.report.steps += 1;
        self.report.active_steps += u64::from(outcome.active);
        self.report.infeasible_steps += u64::from(outcome.infeasible);
        self.observe(t, points);
    }

    /// Notes the closest pair of `points` at time `t` (a recorded state).
    pub fn observe(&mut self, t: f64, points: &[Vec2]) {
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                let d = (points[i] - points[j]).norm();
                if d < self.report.min_distance {
                    self.report.min_distance = d;
                    self.report.min_distance_t = t;
                    self.report.min_distance_agents = (i, j);
                }
            }
        }
    }

    /// The report so far.
    pub fn report(&self) -> SafetyReport {
        self.report
    }

    fn centralized(
        &mut self,
        points: &[Vec2],
        limits: &Limits<'_>,
        u: &mut [Vec2],
    ) -> FilterOutcome {
        let mut rows = centralized_rows(&self.spec, self.radius, points);
        limits.append_all(&mut rows);
        let violated = rows.iter().any(|r| r.violation(&self.uhat) > 0.0);
        if !violated {
            u.copy_from_slice(&self.uhat);
            return FilterOutcome::default();
        }
        prune(&mut rows, &self.uhat);
        let (solution, infeasible) = solve(&self.uhat, &rows);
        u.copy_from_slice(&solution);
        FilterOutcome {
            active: true,
            infeasible,
        }
    }

    fn local(
        &mut self,
        points: &[Vec2],
        limits: &Limits<'_>,
        target: Vec2,
        sensing_radius: f64,
        u: &mut [Vec2],
    ) -> FilterOutcome {
        let mut outcome = FilterOutcome::default();
        for i in 0..points.len() {
            let Ok(frame) = LocalFrame::of_agent(points[i], target) else {
                // On the target: the law has already failed there.
                u[i] = self.uhat[i];
                continue;
            };
            let mut rows = local_rows(&self.spec, self.radius, sensing_radius, points, i, &frame);
            limits.append_own(i, &frame, &mut rows);
            let own = frame.to_local(self.uhat[i]);
            if rows.iter().all(|r| r.violation(own) <= 0.0) {
                u[i] = self.uhat[i];
                continue;
            }
            let mut sparse: Vec<Row> = rows
                .iter()
                .map(|r| Row {
                    entries: vec![(0, r.normal)],
                    bound: r.bound,
                })
                .collect();
            prune(&mut sparse, &[own]);
            let (solution, infeasible) = solve(&[own], &sparse);
            u[i] = frame.to_global(solution[0]);
            outcome.active = true;
            outcome.infeasible |= infeasible;
        }
        outcome
    }
}

/// The robots' own limits at their current headings, as rows.
struct Limits<'a> {
    robot: Option<&'a Unicycle>,
    headings: &'a [f64],
}

impl Limits<'_> {
    /// Robot i's limit rows (global frame); none for single integrators.
    fn of(&self, i: usize) -> impl Iterator<Item = Constraint> {
        let mut rows = [Constraint {
            normal: Vec2::ZERO,
            bound: 0.0,
        }; barrier::ACTUATOR_ROWS];
        let k = match self.robot {
            Some(robot) => barrier::actuator_rows(self.headings[i], robot, &mut rows),
            None => 0,
        };
        rows.into_iter().take(k)
    }

    /// Every robot's limit rows, appended to the centralized program.
    fn append_all(&self, rows: &mut Vec<Row>) {
        for i in 0..self.headings.len() {
            rows.extend(self.of(i).map(|c| Row {
                entries: vec![(i, c.normal)],
                bound: c.bound,
            }));
        }
    }

    /// Robot i's limit rows in its local frame, appended to its program.
    fn append_own(&self, i: usize, frame: &LocalFrame, rows: &mut Vec<Constraint>) {
        if i < self.headings.len() {
            rows.extend(self.of(i).map(|c| Constraint {
                normal: frame.to_local(c.normal),
                bound: c.bound,
            }));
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
}

impl Row {
    /// `lhs(u) - bound`: positive where `u` violates the row.
    pub fn violation(&self, u: &[Vec2]) -> f64 {
        self.entries.iter().map(|&(a, c)| c.dot(u[a])).sum::<f64>() - self.bound
    }
}

/// Every row of the centralized program at `points`: the pairs `(i, j)`,
/// `i < j` in order, then each agent's four walls (when there is an arena).
pub fn centralized_rows(spec: &Safety, radius: f64, points: &[Vec2]) -> Vec<Row> {
    let n = points.len();
    let mut rows = Vec::with_capacity(n * (n - 1) / 2 + 4 * n);
    for i in 0..n {
        for j in i + 1..n {
            let c = barrier::pair(points[i], points[j], radius, spec.gain);
            rows.push(Row {
                entries: vec![(i, c.on_i), (j, c.on_j)],
                bound: c.bound,
            });
        }
    }
    if let Some(arena) = &spec.arena {
        for (i, &p) in points.iter().enumerate() {
            for w in barrier::walls(p, arena, radius, spec.gain) {
                rows.push(Row {
                    entries: vec![(i, w.normal)],
                    bound: w.bound,
                });
            }
        }
    }
    rows
}

/// Agent i's rows in its local `frame`: half of every pair with an agent it
/// senses (at most `sensing_radius` away, measured in the frame), then its
/// walls with their normals turned into the frame.
pub fn local_rows(
    spec: &Safety,
    radius: f64,
    sensing_radius: f64,
    points: &[Vec2],
    i: usize,
    frame: &LocalFrame,
) -> Vec<Constraint> {
    let mut rows = Vec::new();
    for (j, &p) in points.iter().enumerate() {
        if j == i {
            continue;
        }
        let r = frame.measure_point(points[i], p);
        if r.norm() <= sensing_radius {
            rows.push(barrier::half_pair(r, radius, spec.gain));
        }
    }
    if let Some(arena) = &spec.arena {
        for w in barrier::walls(points[i], arena, radius, spec.gain) {
            rows.push(Constraint {
                normal: frame.to_local(w.normal),
                bound: w.bound,
            });
        }
    }
    rows
}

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
fn prune(rows: &mut Vec<Row>, uhat: &[Vec2]) {
    if rows.iter().any(|r| r.bound < 0.0) {
        return;
    }
    let reach = 2.0 * uhat.iter().map(|u| u.norm_squared()).sum::<f64>().sqrt();
    rows.retain(|r| {
        let a = r
            .entries
            .iter()
            .map(|(_, c)| c.norm_squared())
            .sum::<f64>()
            .sqrt();
        // A little slack over the bound, so that rounding in `reach` never
        // drops a row that could just touch.
        a * reach * (1.0 + 1e-9) >= r.bound
    });
}

/// Clarabel's settings for the filter: quiet, one thread, no time limit (so
/// the iterates do not depend on the machine's speed), its default
/// tolerances (1e-8).
fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_threads: 1,
        ..DefaultSettings::default()
    }
}

/// Solves `min sum_a |u_a - uhat_a|^2` subject to `rows` (Clarabel, the
/// objective as `1/2 x^T x - uhat^T x`). Returns the velocities and whether
/// the program was infeasible or the solver failed (then the solver's
/// finite last iterate when it failed for another reason than
/// infeasibility, else `uhat`).
pub fn solve(uhat: &[Vec2], rows: &[Row]) -> (Vec<Vec2>, bool) {
    let n = 2 * uhat.len();
    let p = CscMatrix::identity(n);
    let q: Vec<f64> = uhat.iter().flat_map(|u| [-u.x, -u.y]).collect();
    let a = row_matrix(n, rows);
    let b: Vec<f64> = rows.iter().map(|r| r.bound).collect();
    let cones = [NonnegativeConeT(rows.len())];
    let fallback = || (uhat.to_vec(), true);
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings()) else {
        return fallback();
    };
    solver.solve();
    let sol = &solver.solution;
    let as_velocities =
        |x: &[f64]| -> Vec<Vec2> { x.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect() };
    let finite = sol.x.iter().all(|v| v.is_finite());
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved if finite => {
            let x = polish(uhat, rows, &sol.z, &sol.s).unwrap_or_else(|| sol.x.clone());
            (as_velocities(&x), false)
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => fallback(),
        _ if finite => (as_velocities(&sol.x), true),
        _ => fallback(),
    }
}

/// The interior-point solution refined to the rounding of its active set.
/// The rows whose multiplier `z` exceeds their slack `s` start as the
/// active set; the equality-constrained program on it is solved exactly,
/// `u = uhat - A^T lambda` with `(A A^T) lambda = A uhat - b` (Cholesky);
/// then, a few times at most, the row with the most negative multiplier
/// leaves the set, or else the most violated row joins it, until the point
/// is a KKT point of the whole program (every `lambda >= 0`, every row
/// satisfied to 1e-12 of its scale). `None` when that does not happen (a
/// degenerate set, too many swaps), and the interior-point solution
/// (accurate to ~1e-6 at Clarabel's default tolerances) stands. This makes
/// the filtered command a piecewise smooth function of the state, which the
/// continuous integrator needs, and agree with any other exact solver to
/// the last digits.
fn polish(uhat: &[Vec2], rows: &[Row], z: &[f64], s: &[f64]) -> Option<Vec<f64>> {
    use nalgebra::{DMatrix, DVector};
    let n = 2 * uhat.len();
    let flat = DVector::from_iterator(n, uhat.iter().flat_map(|u| [u.x, u.y]));
    let dense = |r: &Row| {
        let mut a = vec![0.0; n];
        for &(agent, c) in &r.entries {
            a[2 * agent] += c.x;
            a[2 * agent + 1] += c.y;
        }
        a
    };
    let scale = 1.0 + flat.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let size: Vec<f64> = rows
        .iter()
        .map(|r| {
            let norm = r.entries.iter().map(|(_, c)| c.norm_squared()).sum::<f64>();
            norm.sqrt() * scale + r.bound.abs()
        })
        .collect();
    let mut active: Vec<usize> = (0..rows.len()).filter(|&k| z[k] > s[k]).collect();
    for _ in 0..=2 * rows.len().min(8) {
        let m = active.len();
        let a = DMatrix::from_fn(m, n, |k, j| dense(&rows[active[k]])[j]);
        let rhs = &a * &flat - DVector::from_iterator(m, active.iter().map(|&k| rows[k].bound));
        let lambda = (&a * a.transpose()).cholesky()?.solve(&rhs);
        if let Some((worst, _)) = lambda
            .iter()
            .enumerate()
            .filter(|(_, l)| !(**l >= 0.0))
            .min_by(|x, y| x.1.total_cmp(y.1))
        {
            active.remove(worst);
            continue;
        }
        let u = &flat - a.transpose() * &lambda;
        let velocities: Vec<Vec2> = u
            .as_slice()
            .chunks_exact(2)
            .map(|c| Vec2::new(c[0], c[1]))
            .collect();
        let worst = (0..rows.len())
            .map(|k| (k, rows[k].violation(&velocities) / size[k]))
            .filter(|&(_, v)| v > 1e-12)
            .max_by(|x, y| x.1.total_cmp(&y.1));
        match worst {
            None => return Some(u.as_slice().to_vec()),
            Some((k, _)) => active.push(k),
        }
    }
    None
}

/// The rows as a compressed-sparse-column matrix with `n` columns (two per
/// agent: x then y).
fn row_matrix(n: usize, rows: &[Row]) -> CscMatrix<f64> {
    let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (r, row) in rows.iter().enumerate() {
        for &(agent, c) in &row.entries {
            columns[2 * agent].push((r, c.x));
            columns[2 * agent + 1].push((r, c.y));
        }
    }
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for col in &columns {
        for &(r, v) in col {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows.len(), n, colptr, rowval, nzval)
}
