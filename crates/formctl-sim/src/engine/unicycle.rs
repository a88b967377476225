//! Differential-drive robots (`[robot] model = "unicycle"`): the reference
//! engines for unicycles.
//!
//! Each robot has pose `(x_i, y_i, theta_i)` (axle and heading) and its
//! **controlled point** `p_i = (x_i, y_i) + l (cos theta_i, sin theta_i)` is
//! the law's agent: every measurement, every metric and every `x, y` handed
//! to the observer is that point's. At each evaluation:
//!
//! 1. the law gives each point's single-integrator velocity `u_i` from its
//!    local measurements (the same `ClosedLoop` as the single-integrator
//!    engines);
//! 2. with `[safety]`, the barrier certificate filters the `u_i` at the
//!    points, with the radius `safety_radius + l` ([`super::safety`]);
//! 3. [`formctl_core::Unicycle::command`] maps each `u_i` to `(v_i,
//!    omega_i)` and applies the robot's own limits (without limits the
//!    point moves with `u_i` exactly);
//! 4. with a testbed (`robot.profile`), its simulator's handling of the
//!    stored command follows ([`formctl_core::testbed`]), and its verdict
//!    is counted at every step ([`TestbedVerdict`]).
//!
//! * **Continuous**: state `[x (N), y (N), alpha (N), theta (N)]`, the axle,
//!   each point's unwrapped angle around the target (as in
//!   [`super::continuous`], `alpha_i' = (r_i x (p_i' - v_0)) / |r_i|^2`,
//!   which keeps `alphahat_ij` exact for any step) and the heading;
//!   `x' = v cos theta`, `y' = v sin theta`, `theta' = omega`. Integrated by
//!   the simulation's integrator (dopri5, dopri5-de, dop853).
//! * **Sampled**: `(v_i, omega_i)` computed at `k h` and held; each axle
//!   drives the exact circular arc ([`arc`], `simulation.stepping =
//!   "exact"`) or the testbed's Euler step ([`formctl_core::testbed::euler`],
//!   `"euler"`, whole periods only). The loop itself is the single-integrator
//!   engine's ([`super::run::run_sampled`]).
//!
//! Time at each limit ([`RobotReport`]): sampled, exact (each held command
//! counts its interval); continuous, each accepted step counts its length
//! with the limits active at its end.

use super::closed_loop::{ClosedLoop, OnTarget};
use super::continuous::{Diverges, edge_sources, integrate_piecewise, state_check};
use super::integrator::{Dense, Integrator, OdeSystem, StepSink, StepVerdict};
use super::run::{self, Halt, Sampler, Schedule, Tally, first_bad_agent};
use super::safety::SafetyFilter;
use super::source::{CommandSource, SourcedCommand, ask_all, failed};
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView, output_times};
use crate::error::SimError;
use crate::initial::initial_headings;
use crate::target::Target;
use crate::variants::{AngleError, RobotModel, Stepping};
use formctl_core::robot::uni_to_si;
use formctl_core::testbed::{Profile, Testbed, euler};
use formctl_core::{ContinuousAngle, LimitFlags, Pose, Unicycle, Vec2, controlled_point};
use std::cell::{Cell, RefCell};
use std::ops::ControlFlow;

/// The robots' side of one recorded state (structure of arrays, one entry
/// per robot).
#[derive(Debug, Clone, Copy)]
pub struct RobotView<'a> {
    /// The robot model.
    pub model: &'a Unicycle,
    /// Axle x.
    pub axle_x: &'a [f64],
    /// Axle y.
    pub axle_y: &'a [f64],
    /// Heading (rad; unwrapped, or in `(-pi, pi]` with Euler stepping).
    pub theta: &'a [f64],
    /// Linear speed `v` the robot drives (length/s): after its limits and a
    /// testbed's clipping.
    pub v: &'a [f64],
    /// Angular speed `omega` the robot drives (rad/s).
    pub omega: &'a [f64],
    /// The active limits ([`LimitFlags`] bits).
    pub limits: &'a [u8],
}

/// Every recorded robot state of a run, `[r * N + i]` for record r, robot i.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotRecording {
    /// The robot model.
    pub model: Unicycle,
    /// Axle positions.
    pub axle: Vec<Vec2>,
    /// Headings (rad).
    pub theta: Vec<f64>,
    /// `v` (length/s).
    pub v: Vec<f64>,
    /// `omega` (rad/s).
    pub omega: Vec<f64>,
    /// [`LimitFlags`] bits.
    pub limits: Vec<u8>,
}

impl RobotRecording {
    /// An empty recording of `model`.
    pub fn new(model: Unicycle) -> Self {
        RobotRecording {
            model,
            axle: Vec::new(),
            theta: Vec::new(),
            v: Vec::new(),
            omega: Vec::new(),
            limits: Vec::new(),
        }
    }

    /// Appends one state.
    pub fn push(&mut self, r: &RobotView<'_>) {
        self.axle.extend(
            r.axle_x
                .iter()
                .zip(r.axle_y)
                .map(|(&x, &y)| Vec2::new(x, y)),
        );
        self.theta.extend_from_slice(r.theta);
        self.v.extend_from_slice(r.v);
        self.omega.extend_from_slice(r.omega);
        self.limits.extend_from_slice(r.limits);
    }

    /// The wheel speeds `(right, left)` of entry `k` (rad/s), when wheels
    /// are modelled.
    pub fn wheel_speeds(&self, k: usize) -> Option<(f64, f64)> {
        self.model
            .wheels()
            .map(|w| formctl_core::wheel_speeds(self.v[k], self.omega[k], w))
    }
}

/// What a testbed's simulator counts over a run, exactly as it counts it
/// (`rps`'s `_validate`, once per `step()`, on the poses before the move).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestbedVerdict {
    /// The testbed.
    pub testbed: Testbed,
    /// Robots in the run.
    pub robots: usize,
    /// `step()` calls: the run's holds.
    pub iterations: u64,
    /// Too-close pairs, summed over the pairs at every step.
    pub too_close: u64,
    /// Robots outside the arena, summed over the robots at every step.
    pub outside: u64,
    /// Steps at which a wheel of a stored command exceeded its limit.
    pub actuator: u64,
}

/// The testbed's judgement of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// No error: the simulator prints "No errors in your simulation!
    /// Acceptance of your experiment is likely!".
    Accepted,
    /// Actuator errors only: a warning, the experiment may still run.
    Warning,
    /// Robots too close or outside the arena, or more robots than the
    /// testbed has: the experiment is refused.
    Refused,
}

impl Verdict {
    /// `"accepted"`, `"warning"` or `"refused"`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Accepted => "accepted",
            Verdict::Warning => "warning",
            Verdict::Refused => "refused",
        }
    }
}

impl TestbedVerdict {
    fn new(testbed: Testbed, robots: usize) -> Self {
        TestbedVerdict {
            testbed,
            robots,
            iterations: 0,
            too_close: 0,
            outside: 0,
            actuator: 0,
        }
    }

    /// The profile judged by.
    pub fn profile(&self) -> Profile {
        self.testbed.profile
    }

    /// Hard errors (too close, outside, too many robots) refuse the
    /// experiment; actuator errors alone warn.
    pub fn verdict(&self) -> Verdict {
        if self.too_close > 0 || self.outside > 0 || self.robots > Testbed::MAX_ROBOTS {
            Verdict::Refused
        } else if self.actuator > 0 {
            Verdict::Warning
        } else {
            Verdict::Accepted
        }
    }

    /// One `step()`'s counts at the poses `(xs, ys, theta)` before the move;
    /// `over`: whether a stored command exceeded a wheel limit.
    fn count(&mut self, xs: &[f64], ys: &[f64], theta: &[f64], over: bool) {
        let tb = &self.testbed;
        self.iterations += 1;
        let poses = || (0..xs.len()).map(|i| Pose::new(xs[i], ys[i], theta[i]));
        self.outside += poses().filter(|p| tb.arena.is_outside(p.axle())).count() as u64;
        let points: Vec<Vec2> = poses().map(|p| tb.collision_point(p)).collect();
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                self.too_close += u64::from(tb.collides(points[i], points[j]));
            }
        }
        self.actuator += u64::from(over);
    }
}

/// How long each robot spent at each limit, and a testbed's verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotReport {
    /// The robot model.
    pub model: Unicycle,
    /// Per robot: time with `|v|` clipped to `max_linear` (s).
    pub at_linear: Vec<f64>,
    /// Per robot: time with `|omega|` clipped to `max_angular` (s).
    pub at_angular: Vec<f64>,
    /// Per robot: time with the wheel speeds scaled to `max_wheel_speed` (s).
    pub at_wheel: Vec<f64>,
    /// Per robot: time with a testbed's simulator changing the command
    /// the robot's limits gave (s).
    pub at_testbed: Vec<f64>,
    /// Per robot: time with any limit active (s).
    pub at_any: Vec<f64>,
    /// The testbed's counts (`robot.profile`; `None` without one).
    pub testbed: Option<TestbedVerdict>,
}

impl RobotReport {
    fn new(model: Unicycle, n: usize, testbed: Option<Testbed>) -> Self {
        RobotReport {
            model,
            at_linear: vec![0.0; n],
            at_angular: vec![0.0; n],
            at_wheel: vec![0.0; n],
            at_testbed: vec![0.0; n],
            at_any: vec![0.0; n],
            testbed: testbed.map(|t| TestbedVerdict::new(t, n)),
        }
    }

    fn credit(&mut self, flags: &[u8], dt: f64) {
        for (i, &f) in flags.iter().enumerate() {
            let f = LimitFlags(f);
            if f.has(LimitFlags::LINEAR) {
                self.at_linear[i] += dt;
            }
            if f.has(LimitFlags::ANGULAR) {
                self.at_angular[i] += dt;
            }
            if f.has(LimitFlags::WHEEL) {
                self.at_wheel[i] += dt;
            }
            if f.has(LimitFlags::TESTBED) {
                self.at_testbed[i] += dt;
            }
            if f.any() {
                self.at_any[i] += dt;
            }
        }
    }

    /// The largest time any robot spent at any limit (s).
    pub fn max_at_any(&self) -> f64 {
        self.at_any.iter().copied().fold(0.0, f64::max)
    }
}

/// `sin(x) / x`, accurate to the last bits everywhere: the series
/// `1 - x^2/6 + x^4/120` below `|x| = 1e-4` (its first dropped term is
/// `x^6 / 5040 < 2e-28`), the quotient above, which loses nothing there.
#[inline]
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)
    } else {
        libm::sin(x) / x
    }
}

/// The pose after holding `(v, omega)` for `dt` seconds from `pose`: the
/// exact circular arc,
///
/// ```text
/// x += v/omega (sin(theta + omega dt) - sin theta)
/// y -= v/omega (cos(theta + omega dt) - cos theta)
/// theta += omega dt
/// ```
///
/// evaluated without cancellation as `x += v dt cos(theta + phi/2)
/// sinc(phi/2)`, `y += v dt sin(theta + phi/2) sinc(phi/2)` with
/// `phi = omega dt`, which is the straight segment when `omega = 0`.
#[inline]
pub fn arc(pose: Pose, v: f64, omega: f64, dt: f64) -> Pose {
    let phi = omega * dt;
    let mid = pose.theta + 0.5 * phi;
    let chord = v * dt * sinc(0.5 * phi);
    let (s, c) = libm::sincos(mid);
    Pose::new(pose.x + chord * c, pose.y + chord * s, pose.theta + phi)
}

/// A unicycle simulation's model: the robot, the initial headings, the
/// stepping and the testbed.
struct Model {
    robot: Unicycle,
    theta0: Vec<f64>,
    stepping: Stepping,
    testbed: Option<Testbed>,
}

fn model_of(sim: &Simulation) -> Result<Model, SimError> {
    match &sim.variants().robot {
        RobotModel::Unicycle {
            robot,
            headings,
            stepping,
            testbed,
        } => Ok(Model {
            robot: *robot,
            theta0: initial_headings(headings, sim.initial(), sim.target().position(0.0)),
            stepping: *stepping,
            testbed: testbed.map(|t| t.testbed),
        }),
        RobotModel::SingleIntegrator => Err(SimError::Unsupported {
            field: "robot.model".into(),
            reason: "the unicycle engine runs unicycles only".into(),
        }),
    }
}

/// Per-robot buffers of the commands at one state.
pub(crate) struct Commands {
    pub(crate) px: Vec<f64>,
    pub(crate) py: Vec<f64>,
    points: Vec<Vec2>,
    u: Vec<Vec2>,
    pub(crate) v: Vec<f64>,
    pub(crate) omega: Vec<f64>,
    limits: Vec<u8>,
    /// Whether a stored command exceeded a testbed's wheel limit.
    over: bool,
}

impl Commands {
    fn new(n: usize) -> Self {
        Commands {
            px: vec![0.0; n],
            py: vec![0.0; n],
            points: vec![Vec2::ZERO; n],
            u: vec![Vec2::ZERO; n],
            v: vec![0.0; n],
            omega: vec![0.0; n],
            limits: vec![0; n],
            over: false,
        }
    }

    /// The controlled points of poses `(xs, ys, theta)`.
    pub(crate) fn points(&mut self, robot: &Unicycle, xs: &[f64], ys: &[f64], theta: &[f64]) {
        for i in 0..xs.len() {
            let p = controlled_point(Pose::new(xs[i], ys[i], theta[i]), robot.projection());
            self.px[i] = p.x;
            self.py[i] = p.y;
            self.points[i] = p;
        }
    }

    /// Every robot's command at the state whose controlled points are set
    /// (steps 1 to 4 of the module's list); `error(i, k, raw)` gives edge
    /// k's spacing error. Returns what the barrier did.
    #[allow(clippy::too_many_arguments)]
    fn evaluate<F>(
        &mut self,
        law: &ClosedLoop,
        robot: &Unicycle,
        testbed: Option<&Testbed>,
        filter: Option<&mut SafetyFilter>,
        theta: &[f64],
        p0: Vec2,
        v0: Vec2,
        mut error: F,
    ) -> Result<Option<super::safety::FilterOutcome>, Halt>
    where
        F: FnMut(usize, usize, f64) -> f64,
    {
        for i in 0..law.agents() {
            self.u[i] = law.command(i, &self.px, &self.py, p0, v0, |k, raw| error(i, k, raw))?;
        }
        let outcome = match filter {
            Some(f) => Some(f.apply(&self.points, theta, p0, &mut self.u)?),
            None => None,
        };
        self.over = false;
        for (i, &heading) in theta.iter().enumerate().take(law.agents()) {
            self.drive(i, robot.command(heading, self.u[i]), testbed);
        }
        Ok(outcome)
    }

    /// Robot i drives `cmd` (its own limits applied), through a testbed's
    /// handling of the stored command when there is one.
    fn drive(&mut self, i: usize, cmd: formctl_core::UnicycleCommand, testbed: Option<&Testbed>) {
        let mut limits = cmd.limits.0;
        let (mut v, mut omega) = (cmd.v, cmd.omega);
        if let Some(tb) = testbed {
            let stored = tb.set_velocities(v, omega);
            self.over |= tb.over_wheel_limit(stored.0, stored.1);
            let (va, wa, clipped) = tb.actuate(stored.0, stored.1);
            if clipped || stored != (v, omega) {
                limits |= LimitFlags::TESTBED;
            }
            (v, omega) = (va, wa);
        }
        self.v[i] = v;
        self.omega[i] = omega;
        self.limits[i] = limits;
    }
}

/// Checks that no controlled point starts on the target.
fn check_points(c: &Commands, p0: Vec2) -> Result<(), SimError> {
    match c.points.iter().position(|&p| p == p0) {
        Some(i) => Err(SimError::AgentOnTarget {
            agent: i + 1,
            distance: 0.0,
        }),
        None => Ok(()),
    }
}

// ---------------------------------------------------------------- continuous

struct System<'a> {
    law: &'a ClosedLoop,
    robot: Unicycle,
    target: &'a Target,
    branch: &'a [f64],
    on_target: &'a Cell<Option<(f64, usize)>>,
    filter: Option<&'a RefCell<SafetyFilter>>,
    /// The first barrier error an evaluation met; the run ends with it.
    halted: &'a RefCell<Option<SimError>>,
}

impl System<'_> {
    /// The commands at state `y` (time `t`) into `c`.
    fn evaluate(
        &self,
        t: f64,
        y: &[f64],
        c: &mut Commands,
    ) -> Result<Option<super::safety::FilterOutcome>, Halt> {
        let n = self.law.agents();
        let (xs, rest) = y.split_at(n);
        let (ys, rest) = rest.split_at(n);
        let (alpha, theta) = rest.split_at(n);
        c.points(&self.robot, xs, ys, theta);
        let law = self.law;
        let branch = self.branch;
        let mut filter = self.filter.map(|f| f.borrow_mut());
        c.evaluate(
            law,
            &self.robot,
            None,
            filter.as_deref_mut(),
            theta,
            self.target.position(t),
            self.target.velocity(t),
            |i, k, raw| {
                let j = law.measured[k];
                let a = ContinuousAngle::track_near(raw, alpha[j] - alpha[i] + branch[k]);
                a - law.spacing[k]
            },
        )
    }
}

impl OdeSystem for System<'_> {
    fn dimension(&self) -> usize {
        4 * self.law.agents()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.law.agents();
        let mut c = Commands::new(n);
        let l = self.robot.projection();
        match self.evaluate(t, y, &mut c) {
            Ok(outcome) => {
                // Every stage's program is counted, rejected steps' too.
                if let (Some(f), Some(o)) = (self.filter, outcome) {
                    f.borrow_mut().tally(t, o);
                }
                let p0 = self.target.position(t);
                let v0 = self.target.velocity(t);
                for i in 0..n {
                    let th = y[3 * n + i];
                    let (s, co) = libm::sincos(th);
                    dy[i] = c.v[i] * co;
                    dy[n + i] = c.v[i] * s;
                    let pdot = uni_to_si(th, c.v[i], c.omega[i], l);
                    let r = c.points[i] - p0;
                    dy[2 * n + i] = r.cross(pdot - v0) / r.norm_squared();
                    dy[3 * n + i] = c.omega[i];
                }
            }
            Err(Halt::OnTarget(OnTarget { agent })) => {
                if self.on_target.get().is_none() {
                    self.on_target.set(Some((t, agent)));
                }
                dy.iter_mut().for_each(|d| *d = 0.0);
            }
            Err(Halt::Barrier(row)) => {
                self.halted.borrow_mut().get_or_insert_with(|| row.at(t));
                dy.iter_mut().for_each(|d| *d = 0.0);
            }
            // Continuous runs take no command source: never reached.
            Err(Halt::Source(_)) => dy.iter_mut().for_each(|d| *d = 0.0),
        }
    }
}

struct Reporter<'a> {
    sim: &'a Simulation,
    system: &'a System<'a>,
    commands: Commands,
    alphahat: Vec<f64>,
    raw: Vec<f64>,
    src: Vec<usize>,
    tally: Tally<'a>,
    report: RobotReport,
    runaway: f64,
}

impl Reporter<'_> {
    fn check(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if self.system.halted.borrow().is_some() {
            return ControlFlow::Break(());
        }
        let n = self.system.law.agents();
        let p0 = self.sim.target().position(t);
        match state_check(self.system.on_target, t, n, 4, p0, self.runaway, y) {
            Some(d) => self.tally.diverge(d),
            None => ControlFlow::Continue(()),
        }
    }

    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.check(t, y)?;
        let n = self.system.law.agents();
        match self.system.evaluate(t, y, &mut self.commands) {
            Ok(_) => {}
            Err(Halt::OnTarget(OnTarget { agent })) => {
                return self.tally.diverge(Divergence::reached_target(t, agent));
            }
            Err(Halt::Barrier(row)) => {
                self.system
                    .halted
                    .borrow_mut()
                    .get_or_insert_with(|| row.at(t));
                return ControlFlow::Break(());
            }
            Err(Halt::Source(d)) => return self.tally.diverge(d),
        }
        let p0 = self.sim.target().position(t);
        let law = self.system.law;
        let c = &self.commands;
        if law.raw_alphahat(&c.px, &c.py, p0, &mut self.raw).is_err() {
            return ControlFlow::Break(());
        }
        let alpha = &y[2 * n..3 * n];
        let (src, branch) = (&self.src, self.system.branch);
        ClosedLoop::track_all(
            &self.raw,
            |k| alpha[law.measured[k]] - alpha[src[k]] + branch[k],
            &mut self.alphahat,
        );
        if let Some(f) = self.system.filter {
            f.borrow_mut().observe(t, &c.points);
        }
        let view = StateView {
            t,
            target: p0,
            xs: &c.px,
            ys: &c.py,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: law.angle_error,
            active: None,
            robot: Some(RobotView {
                model: &self.system.robot,
                axle_x: &y[..n],
                axle_y: &y[n..2 * n],
                theta: &y[3 * n..],
                v: &c.v,
                omega: &c.omega,
                limits: &c.limits,
            }),
        };
        self.tally.record(&view)
    }
}

impl StepSink for Reporter<'_> {
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        Reporter::output(self, t, y)
    }

    fn step(&mut self, t0: f64, t1: f64, y1: &[f64], _dense: &mut dyn Dense) -> StepVerdict {
        if self.check(t1, y1).is_break() {
            return StepVerdict::Stop;
        }
        // The commands at the step's end credit the robots' limits; the
        // barrier counted this evaluation's program as a stage already
        // (the last stage of a step is at its end), so it is not counted
        // again here.
        let mut c = Commands::new(self.system.law.agents());
        if self.system.evaluate(t1, y1, &mut c).is_ok() {
            self.report.credit(&c.limits, t1 - t0);
            if let Some(f) = self.system.filter {
                f.borrow_mut().observe(t1, &c.points);
            }
        }
        StepVerdict::Continue
    }
}

impl Diverges for Reporter<'_> {
    fn last_t(&self) -> f64 {
        self.tally.last_t
    }
    fn diverge(&mut self, d: Divergence) {
        let _ = self.tally.diverge(d);
    }
}

/// Runs the continuous unicycle closed loop with `integrator`.
pub fn run_continuous(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let model = model_of(sim)?;
    let robot = model.robot;
    let law = ClosedLoop::of(sim)?;
    let n = law.agents();
    let cfg = sim.config();
    let p0 = sim.target().position(0.0);
    let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let mut c = Commands::new(n);
    c.points(&robot, &xs, &ys, &model.theta0);
    check_points(&c, p0)?;
    let (alpha0, raw, branch) = super::continuous::initial_angles(&law, &c.px, &c.py, p0)?;
    let mut y = Vec::with_capacity(4 * n);
    for part in [&xs, &ys, &alpha0, &model.theta0] {
        y.extend_from_slice(part);
    }
    let on_target = Cell::new(None);
    let filter = sim
        .variants()
        .safety
        .map(|s| RefCell::new(SafetyFilter::for_unicycles(&s, &robot).per_stage()));
    let halted = RefCell::new(None);
    let system = System {
        law: &law,
        robot,
        target: sim.target(),
        branch: &branch,
        on_target: &on_target,
        filter: filter.as_ref(),
        halted: &halted,
    };
    let mut reporter = Reporter {
        sim,
        system: &system,
        commands: Commands::new(n),
        alphahat: vec![0.0; law.edges()],
        raw,
        src: edge_sources(&law),
        tally: Tally::new(cfg.tolerance, observer),
        report: RobotReport::new(robot, n, None),
        runaway: sim.runaway_distance(),
    };
    let outputs = output_times(cfg.duration, cfg.output_interval);
    let mut stats = SolverStats::default();
    let stopped = Reporter::output(&mut reporter, 0.0, &y).is_break();
    let t = integrate_piecewise(
        sim,
        integrator,
        &system,
        &mut y,
        &outputs,
        &mut reporter,
        &mut stats,
        stopped,
        &[],
        &mut |_, _| {},
    )?;
    if let Some(e) = halted.take() {
        return Err(e);
    }
    let t_end = reporter.tally.t_end(t, cfg.duration);
    let robot_report = reporter.report;
    Ok(RunReport {
        robot: Some(robot_report),
        safety: filter.as_ref().map(|f| f.borrow().report()),
        ..reporter.tally.finish("continuous", t_end, stats)
    })
}

// ------------------------------------------------------------------- sampled

/// The unicycle loop between two samples.
pub(crate) struct Robots<'a> {
    sim: &'a Simulation,
    pub(crate) law: ClosedLoop,
    mode: AngleError,
    pub(crate) robot: Unicycle,
    stepping: Stepping,
    period: f64,
    testbed: Option<Testbed>,
    pub(crate) xs: Vec<f64>,
    pub(crate) ys: Vec<f64>,
    pub(crate) theta: Vec<f64>,
    pub(crate) c: Commands,
    pub(crate) alphahat: Vec<f64>,
    filter: Option<SafetyFilter>,
    report: RobotReport,
    runaway: f64,
    /// Where the commands come from (`None`: the law, here).
    source: Option<&'a mut dyn CommandSource>,
    step: u64,
}

impl Robots<'_> {
    /// Every robot's limited command from the source, driven as the
    /// engine's own would be ([`super::source`]); the points are set.
    fn sample_from_source(&mut self, t: f64, p0: Vec2, v0: Vec2) -> Result<(), Halt> {
        let Some(source) = self.source.as_deref_mut() else {
            return Ok(());
        };
        let (px, py) = (&self.c.px, &self.c.py);
        let pos = |j: usize| Vec2::new(px[j], py[j]);
        let theta = Some(self.theta.as_slice());
        let answers = ask_all(
            source,
            &self.law,
            pos,
            (p0, v0),
            t,
            self.step,
            theta,
            &mut self.alphahat,
        )?;
        self.c.over = false;
        for (i, (_, command)) in answers.into_iter().enumerate() {
            match command {
                SourcedCommand::Unicycle(cmd) => self.c.drive(i, cmd, self.testbed.as_ref()),
                SourcedCommand::Local(_) => {
                    let why = "a single integrator's command for a unicycle".to_string();
                    return Err(Halt::Source(failed(t, i, why)));
                }
            }
        }
        Ok(())
    }
}

impl Sampler for Robots<'_> {
    fn sample(&mut self, t: f64, p0: Vec2, v0: Vec2, held: bool) -> Result<(), Halt> {
        self.c.points(&self.robot, &self.xs, &self.ys, &self.theta);
        if self.source.is_some() {
            self.sample_from_source(t, p0, v0)?;
            self.step += 1;
            return Ok(());
        }
        let (law, mode, alphahat) = (&self.law, self.mode, &mut self.alphahat);
        let outcome = self.c.evaluate(
            law,
            &self.robot,
            self.testbed.as_ref(),
            self.filter.as_mut(),
            &self.theta,
            p0,
            v0,
            |_, e, raw| {
                alphahat[e] = ContinuousAngle::track_near(raw, alphahat[e]);
                mode.from_reading(raw, alphahat[e], law.spacing[e])
            },
        )?;
        if let (Some(f), Some(o)) = (&mut self.filter, outcome) {
            if held {
                f.count(t, &self.c.points, o);
            } else {
                f.observe(t, &self.c.points);
            }
        }
        Ok(())
    }

    fn view(&self, t: f64, p0: Vec2) -> StateView<'_> {
        StateView {
            t,
            target: p0,
            xs: &self.c.px,
            ys: &self.c.py,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: self.mode,
            active: None,
            robot: Some(RobotView {
                model: &self.robot,
                axle_x: &self.xs,
                axle_y: &self.ys,
                theta: &self.theta,
                v: &self.c.v,
                omega: &self.c.omega,
                limits: &self.c.limits,
            }),
        }
    }

    fn hold(&mut self, t: f64, dt: f64, p_next: Vec2) -> Option<Divergence> {
        self.report.credit(&self.c.limits, dt);
        if let Some(v) = &mut self.report.testbed {
            v.count(&self.xs, &self.ys, &self.theta, self.c.over);
        }
        for i in 0..self.xs.len() {
            let pose = Pose::new(self.xs[i], self.ys[i], self.theta[i]);
            let (v, omega) = (self.c.v[i], self.c.omega[i]);
            let next = match self.stepping {
                Stepping::Exact => arc(pose, v, omega, dt),
                // The testbed's step is its time step exactly, whatever the
                // rounding of `t_{k+1} - t_k` (whole periods only here).
                Stepping::Euler => euler(pose, v, omega, self.period),
            };
            self.xs[i] = next.x;
            self.ys[i] = next.y;
            self.theta[i] = next.theta;
        }
        let (xs, ys, theta) = (&self.xs, &self.ys, &self.theta);
        first_bad_agent(
            t + dt,
            xs.len(),
            p_next,
            self.runaway,
            |i| Vec2::new(xs[i], ys[i]),
            |i| theta[i].is_finite(),
        )
    }
}

/// Runs the sampled unicycle closed loop with period `h`: every robot
/// samples at `k h`, holds its limited `(v, omega)` and drives the exact arc
/// or the testbed's Euler step.
pub fn run_sampled(
    sim: &Simulation,
    h: f64,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    run_sampled_from(sim, h, None, observer)
}

/// [`run_sampled`] with the commands from `source` when given.
pub(crate) fn run_sampled_from<'a>(
    sim: &'a Simulation,
    h: f64,
    source: Option<&'a mut dyn CommandSource>,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let mut robots = Robots::new(sim, h)?;
    robots.source = source;
    let whole = robots.stepping == Stepping::Euler;
    let schedule = Schedule::new(sim.config().duration, h, whole);
    let report = run::run_sampled(sim, schedule, &mut robots, observer)?;
    Ok(RunReport {
        robot: Some(robots.report),
        safety: robots.filter.map(|f| f.report()),
        ..report
    })
}

impl<'a> Robots<'a> {
    /// The robots at the simulation's start, sampled with period `h`.
    pub(crate) fn new(sim: &'a Simulation, h: f64) -> Result<Self, SimError> {
        let model = model_of(sim)?;
        let law = ClosedLoop::of(sim)?;
        let n = law.agents();
        let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
        let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
        let mut c = Commands::new(n);
        c.points(&model.robot, &xs, &ys, &model.theta0);
        let p_start = sim.target().position(0.0);
        check_points(&c, p_start)?;
        let mut alphahat = vec![0.0; law.edges()];
        law.raw_alphahat(&c.px, &c.py, p_start, &mut alphahat)
            .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
                agent: agent + 1,
                distance: 0.0,
            })?;
        Ok(Robots {
            sim,
            mode: law.angle_error,
            law,
            robot: model.robot,
            stepping: model.stepping,
            period: h,
            testbed: model.testbed,
            xs,
            ys,
            theta: model.theta0,
            c,
            alphahat,
            filter: sim
                .variants()
                .safety
                .map(|s| SafetyFilter::for_unicycles(&s, &model.robot)),
            report: RobotReport::new(model.robot, n, model.testbed),
            runaway: sim.runaway_distance(),
            source: None,
            step: 0,
        })
    }
}
