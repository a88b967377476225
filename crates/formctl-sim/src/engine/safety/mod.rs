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
//!    Clarabel (an interior-point solver; pure Rust, deterministic), on
//!    the rows near `uhat` first when the others provably hold at that
//!    solution ([`screen`]), on every row otherwise.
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
//! Every program's outcome, and the relaxation when one is hard, are
//! [`program`]'s: a hard program never hands back the law's command.
//! A row with a NaN or infinite entry ends the run ([`NonFiniteRow`]).

mod program;
pub mod screen;

pub use program::{
    CHECK_TOLERANCE, FilterOutcome, JOIN_TOLERANCE, Relaxation, Row, RowKind, SLACK_SCALE, filter,
    filter_every_row, infeasible, prune,
};

use crate::variants::{Barrier, Safety};
use formctl_core::barrier::{self, Constraint, clip_magnitude};
use formctl_core::{LocalFrame, Unicycle, Vec2};

/// A row that could not be posed: a NaN or infinite coefficient or bound.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFiniteRow {
    /// What the row keeps apart.
    pub kind: RowKind,
    /// The agents it acts on (0-based).
    pub agents: Vec<usize>,
}

impl core::fmt::Display for NonFiniteRow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let agents: Vec<String> = self.agents.iter().map(|a| (a + 1).to_string()).collect();
        write!(
            f,
            "a {} row of agent(s) {}",
            self.kind.name(),
            agents.join(" and ")
        )
    }
}

impl NonFiniteRow {
    /// The run's error at time `t`.
    pub fn at(&self, t: f64) -> crate::error::SimError {
        crate::error::SimError::Barrier {
            t,
            reason: format!("{self} (the state is not finite, or overflowed)"),
        }
    }
}

/// The first row of `rows` that is not finite, as an error.
fn first_non_finite(rows: &[Row]) -> Result<(), NonFiniteRow> {
    match rows.iter().find(|r| !r.is_finite()) {
        Some(r) => Err(NonFiniteRow {
            kind: r.kind,
            agents: r.entries.iter().map(|(a, _)| *a).collect(),
        }),
        None => Ok(()),
    }
}

/// How many steps needed each relaxation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RelaxedSteps {
    /// Solved without the actuator rows.
    pub actuator: u64,
    /// Solved with soft walls.
    pub walls: u64,
    /// Solved with soft walls and soft pairs.
    pub pairs: u64,
}

impl RelaxedSteps {
    /// All of them.
    pub fn total(&self) -> u64 {
        self.actuator + self.walls + self.pairs
    }
}

/// What the filter did over a run. It counts every evaluation: each
/// control step (sampled), each right-hand-side evaluation (continuous:
/// every stage, rejected steps included). A step is counted under the
/// deepest relaxation any of its programs needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyReport {
    /// `"centralized"` or `"local"`.
    pub barrier: &'static str,
    /// The radius the rows keep between the points they act on (length).
    pub radius: f64,
    /// What a count counts: `"step"` (sampled) or `"stage"` (continuous).
    pub unit: &'static str,
    /// Evaluations counted.
    pub steps: u64,
    /// Evaluations at which the filter changed some command.
    pub active_steps: u64,
    /// Evaluations at which a full program was infeasible.
    pub infeasible_steps: u64,
    /// Evaluations at which a solve stopped short and polishing recovered it.
    pub polished_steps: u64,
    /// Evaluations at which a solve failed and was not recovered.
    pub failed_steps: u64,
    /// The last failed solve's status, and when (s).
    pub last_failure: Option<(&'static str, f64)>,
    /// Evaluations that needed a relaxation, by its kind.
    pub relaxed_steps: RelaxedSteps,
    /// Evaluations at which no program was usable (the robots stopped).
    pub stopped_steps: u64,
    /// The smallest distance between two agents' points at the counted
    /// steps (sampled) or the accepted steps (continuous) and the recorded
    /// states (length; infinite for one agent).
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

    /// The hard programs in words (`None` when every program was solved):
    /// how many evaluations were infeasible, relaxed (by kind), failed
    /// (with the last status), polished or stopped.
    pub fn hard_programs(&self) -> Option<String> {
        let unit = self.unit;
        let mut parts = Vec::new();
        if self.infeasible_steps > 0 {
            parts.push(format!("{} {unit}(s) infeasible", self.infeasible_steps));
        }
        let r = self.relaxed_steps;
        if r.total() > 0 {
            let kinds: Vec<String> = [
                ("actuator rows dropped", r.actuator),
                ("walls soft", r.walls),
                ("pairs soft", r.pairs),
            ]
            .iter()
            .filter(|(_, k)| *k > 0)
            .map(|(what, k)| format!("{k} {what}"))
            .collect();
            parts.push(format!("{} relaxed ({})", r.total(), kinds.join(", ")));
        }
        if let Some((status, t)) = self.last_failure {
            parts.push(format!(
                "{} failed (last: {status} at t = {t} s)",
                self.failed_steps
            ));
        }
        if self.polished_steps > 0 {
            parts.push(format!(
                "{} stopped short and polished",
                self.polished_steps
            ));
        }
        if self.stopped_steps > 0 {
            parts.push(format!(
                "{} with no usable program: the robots were stopped",
                self.stopped_steps
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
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
                unit: "step",
                steps: 0,
                active_steps: 0,
                infeasible_steps: 0,
                polished_steps: 0,
                failed_steps: 0,
                last_failure: None,
                relaxed_steps: RelaxedSteps::default(),
                stopped_steps: 0,
                min_distance: f64::INFINITY,
                min_distance_t: 0.0,
                min_distance_agents: (0, 0),
            },
        }
    }

    /// Counts stages rather than steps (the continuous engines).
    pub fn per_stage(mut self) -> Self {
        self.report.unit = "stage";
        self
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
    ) -> Result<FilterOutcome, NonFiniteRow> {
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

    /// Counts one evaluation's outcome at time `t`.
    pub fn tally(&mut self, t: f64, outcome: FilterOutcome) {
        let r = &mut self.report;
        r.steps += 1;
        r.active_steps += u64::from(outcome.active);
        r.infeasible_steps += u64::from(outcome.infeasible);
        r.polished_steps += u64::from(outcome.polished);
        r.stopped_steps += u64::from(outcome.stopped);
        if let Some(status) = outcome.failed {
            r.failed_steps += 1;
            r.last_failure = Some((status, t));
        }
        match outcome.relaxed {
            Some(Relaxation::Actuator) => r.relaxed_steps.actuator += 1,
            Some(Relaxation::Walls) => r.relaxed_steps.walls += 1,
            Some(Relaxation::Pairs) => r.relaxed_steps.pairs += 1,
            None => {}
        }
    }

    /// Counts one step with its outcome and notes the closest pair of
    /// `points` at time `t`.
    pub fn count(&mut self, t: f64, points: &[Vec2], outcome: FilterOutcome) {
        self.tally(t, outcome);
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
    ) -> Result<FilterOutcome, NonFiniteRow> {
        let mut rows = centralized_rows(&self.spec, self.radius, points);
        limits.append_all(&mut rows);
        first_non_finite(&rows)?;
        let violated = rows.iter().any(|r| r.violation(&self.uhat) > 0.0);
        if !violated {
            u.copy_from_slice(&self.uhat);
            return Ok(FilterOutcome::default());
        }
        let (solution, outcome) = program::filter(&self.uhat, rows, self.spec.max_iterations);
        u.copy_from_slice(&solution);
        Ok(outcome)
    }

    fn local(
        &mut self,
        points: &[Vec2],
        limits: &Limits<'_>,
        target: Vec2,
        sensing_radius: f64,
        u: &mut [Vec2],
    ) -> Result<FilterOutcome, NonFiniteRow> {
        let mut outcome = FilterOutcome::default();
        for i in 0..points.len() {
            let Ok(frame) = LocalFrame::of_agent(points[i], target) else {
                // On the target: the law has already failed there.
                u[i] = self.uhat[i];
                continue;
            };
            let mut rows = local_rows(&self.spec, self.radius, sensing_radius, points, i, &frame);
            limits.append_own(i, &frame, &mut rows);
            // Agent i's own program: one velocity, "agent" 0.
            let rows: Vec<Row> = rows
                .into_iter()
                .map(|(r, kind)| Row {
                    entries: vec![(0, r.normal)],
                    bound: r.bound,
                    kind,
                })
                .collect();
            first_non_finite(&rows).map_err(|mut e| {
                e.agents = vec![i];
                e
            })?;
            let own = frame.to_local(self.uhat[i]);
            if rows.iter().all(|r| r.violation(&[own]) <= 0.0) {
                u[i] = self.uhat[i];
                continue;
            }
            let (solution, o) = program::filter(&[own], rows, self.spec.max_iterations);
            u[i] = frame.to_global(solution[0]);
            outcome.merge(o);
        }
        Ok(outcome)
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
                kind: RowKind::Actuator,
            }));
        }
    }

    /// Robot i's limit rows in its local frame, appended to its program.
    fn append_own(&self, i: usize, frame: &LocalFrame, rows: &mut Vec<(Constraint, RowKind)>) {
        if i < self.headings.len() {
            rows.extend(self.of(i).map(|c| {
                let c = Constraint {
                    normal: frame.to_local(c.normal),
                    bound: c.bound,
                };
                (c, RowKind::Actuator)
            }));
        }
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
                kind: RowKind::Pair,
            });
        }
    }
    if let Some(arena) = &spec.arena {
        for (i, &p) in points.iter().enumerate() {
            for w in barrier::walls(p, arena, radius, spec.gain) {
                rows.push(Row {
                    entries: vec![(i, w.normal)],
                    bound: w.bound,
                    kind: RowKind::Wall,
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
) -> Vec<(Constraint, RowKind)> {
    let mut rows = Vec::new();
    for (j, &p) in points.iter().enumerate() {
        if j == i {
            continue;
        }
        let r = frame.measure_point(points[i], p);
        if r.norm() <= sensing_radius {
            rows.push((barrier::half_pair(r, radius, spec.gain), RowKind::Pair));
        }
    }
    if let Some(arena) = &spec.arena {
        for w in barrier::walls(points[i], arena, radius, spec.gain) {
            let c = Constraint {
                normal: frame.to_local(w.normal),
                bound: w.bound,
            };
            rows.push((c, RowKind::Wall));
        }
    }
    rows
}
