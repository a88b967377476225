//! Differential-drive robots (`[robot] model = "unicycle"`): the reference
//! engines for unicycles.
//!
//! Each robot has pose `(x_i, y_i, theta_i)` (axle and heading) and its
//! **controlled point** `p_i = (x_i, y_i) + l (cos theta_i, sin theta_i)` is
//! the law's agent: every measurement, every metric and every `x, y` handed
//! to the observer is that point's. At each evaluation the law gives the
//! point's single-integrator velocity `u_i` from its local measurements
//! (through the same `ClosedLoop` as the single-integrator engines), and
//! [`formctl_core::Unicycle::command`] maps it to `(v_i, omega_i)` with the
//! limits. Without limits the point moves with `u_i` exactly.
//!
//! * **Continuous**: state `[x (N), y (N), alpha (N), theta (N)]`, the axle,
//!   each point's unwrapped angle around the target (as in
//!   [`super::continuous`], `alpha_i' = (r_i x (p_i' - v_0)) / |r_i|^2`,
//!   which keeps `alphahat_ij` exact for any step) and the heading;
//!   `x' = v cos theta`, `y' = v sin theta`, `theta' = omega`. Integrated by
//!   the simulation's integrator (dopri5, dopri5-de, dop853).
//! * **Sampled**: `(v_i, omega_i)` computed at `k h` and held, so each axle
//!   drives an exact circular arc ([`arc`]).
//!
//! Time at each limit ([`RobotReport`]): sampled, exact (each held command
//! counts its interval); continuous, each accepted step counts its length
//! with the limits active at its end.

#![allow(clippy::needless_range_loop)]

use super::closed_loop::{ClosedLoop, OnTarget};
use super::continuous::{Diverges, edge_sources, integrate_piecewise};
use super::integrator::{Dense, Integrator, OdeSystem, StepSink, StepVerdict};
use super::metrics::MetricsTracker;
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView, output_times};
use crate::error::SimError;
use crate::initial::initial_headings;
use crate::target::Target;
use crate::variants::RobotModel;
use formctl_core::robot::uni_to_si;
use formctl_core::{ContinuousAngle, LimitFlags, Pose, Unicycle, Vec2, controlled_point};
use std::cell::Cell;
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
    /// Heading (rad, unwrapped).
    pub theta: &'a [f64],
    /// Linear speed `v` after the limits (length/s).
    pub v: &'a [f64],
    /// Angular speed `omega` after the limits (rad/s).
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

/// How long each robot spent at each limit.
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
    /// Per robot: time with any limit active (s).
    pub at_any: Vec<f64>,
}

impl RobotReport {
    fn new(model: Unicycle, n: usize) -> Self {
        RobotReport {
            model,
            at_linear: vec![0.0; n],
            at_angular: vec![0.0; n],
            at_wheel: vec![0.0; n],
            at_any: vec![0.0; n],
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

/// The robot model and initial headings of a unicycle simulation.
fn model_of(sim: &Simulation) -> Result<(Unicycle, Vec<f64>), SimError> {
    match &sim.variants().robot {
        RobotModel::Unicycle { robot, headings } => Ok((
            *robot,
            initial_headings(headings, sim.initial(), sim.target().position(0.0)),
        )),
        RobotModel::SingleIntegrator => Err(SimError::InvalidValue {
            field: "robot.model".into(),
            value: f64::NAN,
            reason: "the unicycle engine runs unicycles only".into(),
        }),
    }
}

/// Per-robot buffers of the commands at one state.
struct Commands {
    px: Vec<f64>,
    py: Vec<f64>,
    v: Vec<f64>,
    omega: Vec<f64>,
    limits: Vec<u8>,
}

impl Commands {
    fn new(n: usize) -> Self {
        Commands {
            px: vec![0.0; n],
            py: vec![0.0; n],
            v: vec![0.0; n],
            omega: vec![0.0; n],
            limits: vec![0; n],
        }
    }

    /// The controlled points of poses `(xs, ys, theta)`.
    fn points(&mut self, robot: &Unicycle, xs: &[f64], ys: &[f64], theta: &[f64]) {
        for i in 0..xs.len() {
            let p = controlled_point(Pose::new(xs[i], ys[i], theta[i]), robot.projection());
            self.px[i] = p.x;
            self.py[i] = p.y;
        }
    }
}

/// Every robot's limited command at the state whose controlled points are
/// in `c.px, c.py`; `error(i, k, raw)` gives edge k's spacing error.
fn commands<F>(
    law: &ClosedLoop,
    robot: &Unicycle,
    theta: &[f64],
    p0: Vec2,
    v0: Vec2,
    c: &mut Commands,
    mut error: F,
) -> Result<(), OnTarget>
where
    F: FnMut(usize, usize, f64) -> f64,
{
    for i in 0..law.agents() {
        let u = law.command(i, &c.px, &c.py, p0, v0, |k, raw| error(i, k, raw))?;
        let cmd = robot.command(theta[i], u);
        c.v[i] = cmd.v;
        c.omega[i] = cmd.omega;
        c.limits[i] = cmd.limits.0;
    }
    Ok(())
}

// ---------------------------------------------------------------- continuous

struct System<'a> {
    law: &'a ClosedLoop,
    robot: Unicycle,
    target: &'a Target,
    branch: &'a [f64],
    on_target: &'a Cell<Option<(f64, usize)>>,
}

impl System<'_> {
    /// The commands at state `y` (time `t`) into `c`.
    fn evaluate(&self, t: f64, y: &[f64], c: &mut Commands) -> Result<(), OnTarget> {
        let n = self.law.agents();
        let (xs, rest) = y.split_at(n);
        let (ys, rest) = rest.split_at(n);
        let (alpha, theta) = rest.split_at(n);
        c.points(&self.robot, xs, ys, theta);
        let p0 = self.target.position(t);
        let v0 = self.target.velocity(t);
        let law = self.law;
        let branch = self.branch;
        commands(law, &self.robot, theta, p0, v0, c, |i, k, raw| {
            let j = law.measured[k];
            let a = ContinuousAngle::track_near(raw, alpha[j] - alpha[i] + branch[k]);
            a - law.spacing[k]
        })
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
            Ok(()) => {
                let p0 = self.target.position(t);
                let v0 = self.target.velocity(t);
                for i in 0..n {
                    let th = y[3 * n + i];
                    let (s, co) = libm::sincos(th);
                    dy[i] = c.v[i] * co;
                    dy[n + i] = c.v[i] * s;
                    let pdot = uni_to_si(th, c.v[i], c.omega[i], l);
                    let r = Vec2::new(c.px[i], c.py[i]) - p0;
                    dy[2 * n + i] = r.cross(pdot - v0) / r.norm_squared();
                    dy[3 * n + i] = c.omega[i];
                }
            }
            Err(OnTarget { agent }) => {
                if self.on_target.get().is_none() {
                    self.on_target.set(Some((t, agent)));
                }
                dy.iter_mut().for_each(|d| *d = 0.0);
            }
        }
    }
}

struct Reporter<'a> {
    sim: &'a Simulation,
    system: &'a System<'a>,
    commands: Commands,
    alphahat: Vec<f64>,
    src: Vec<usize>,
    metrics: MetricsTracker,
    report: RobotReport,
    observer: &'a mut dyn Observer,
    runaway: f64,
    divergence: Option<Divergence>,
    observer_stopped: bool,
    last_t: f64,
}

impl Reporter<'_> {
    fn check(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if let Some((when, agent)) = self.system.on_target.get() {
            self.divergence = Some(Divergence::reached_target(when, agent));
            return ControlFlow::Break(());
        }
        let n = self.system.law.agents();
        let p0 = self.sim.target().position(t);
        for i in 0..n {
            if (0..4).any(|q| !y[q * n + i].is_finite()) {
                self.divergence = Some(Divergence::non_finite(t, i));
                return ControlFlow::Break(());
            }
            let d = (Vec2::new(y[i], y[n + i]) - p0).norm();
            if d > self.runaway {
                self.divergence = Some(Divergence::ran_away(t, i, d, self.runaway));
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }

    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if self.check(t, y).is_break() {
            return ControlFlow::Break(());
        }
        let n = self.system.law.agents();
        if let Err(OnTarget { agent }) = self.system.evaluate(t, y, &mut self.commands) {
            self.divergence = Some(Divergence::reached_target(t, agent));
            return ControlFlow::Break(());
        }
        let p0 = self.sim.target().position(t);
        let mut raw = vec![0.0; self.alphahat.len()];
        let law = self.system.law;
        if law
            .raw_alphahat(&self.commands.px, &self.commands.py, p0, &mut raw)
            .is_err()
        {
            return ControlFlow::Break(());
        }
        let alpha = &y[2 * n..3 * n];
        for k in 0..raw.len() {
            let (i, j) = (self.src[k], law.measured[k]);
            self.alphahat[k] =
                ContinuousAngle::track_near(raw[k], alpha[j] - alpha[i] + self.system.branch[k]);
        }
        let c = &self.commands;
        let robot = RobotView {
            model: &self.system.robot,
            axle_x: &y[..n],
            axle_y: &y[n..2 * n],
            theta: &y[3 * n..],
            v: &c.v,
            omega: &c.omega,
            limits: &c.limits,
        };
        let view = StateView {
            t,
            target: p0,
            xs: &c.px,
            ys: &c.py,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: law.angle_error,
            active: None,
            robot: Some(robot),
        };
        self.metrics.update(&view);
        self.last_t = t;
        if self.observer.observe(&view).is_break() {
            self.observer_stopped = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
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
        let mut c = Commands::new(self.system.law.agents());
        if self.system.evaluate(t1, y1, &mut c).is_ok() {
            self.report.credit(&c.limits, t1 - t0);
        }
        StepVerdict::Continue
    }
}

impl Diverges for Reporter<'_> {
    fn last_t(&self) -> f64 {
        self.last_t
    }
    fn diverge(&mut self, d: Divergence) {
        self.divergence = Some(d);
    }
}

/// Checks that no controlled point starts on the target.
fn check_points(px: &[f64], py: &[f64], p0: Vec2) -> Result<(), SimError> {
    for i in 0..px.len() {
        let d = (Vec2::new(px[i], py[i]) - p0).norm();
        if d == 0.0 {
            return Err(SimError::AgentOnTarget {
                agent: i + 1,
                distance: d,
            });
        }
    }
    Ok(())
}

/// Runs the continuous unicycle closed loop with `integrator`.
pub fn run_continuous(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let (robot, theta0) = model_of(sim)?;
    let variant = sim.variants().law;
    let law = ClosedLoop::new(
        sim.problem(),
        &variant,
        variant.radii_squared(sim.problem(), &sim.config().mode)?,
    );
    let n = law.agents();
    let cfg = sim.config();
    let p0 = sim.target().position(0.0);
    let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let mut c = Commands::new(n);
    c.points(&robot, &xs, &ys, &theta0);
    check_points(&c.px, &c.py, p0)?;
    let (alpha0, _, branch) = super::continuous::initial_angles(&law, &c.px, &c.py, p0)?;
    let mut y = Vec::with_capacity(4 * n);
    y.extend_from_slice(&xs);
    y.extend_from_slice(&ys);
    y.extend_from_slice(&alpha0);
    y.extend_from_slice(&theta0);
    let on_target = Cell::new(None);
    let system = System {
        law: &law,
        robot,
        target: sim.target(),
        branch: &branch,
        on_target: &on_target,
    };
    let mut reporter = Reporter {
        sim,
        system: &system,
        commands: Commands::new(n),
        alphahat: vec![0.0; law.edges()],
        src: edge_sources(&law),
        metrics: MetricsTracker::new(cfg.tolerance),
        report: RobotReport::new(robot, n),
        observer,
        runaway: sim.runaway_distance(),
        divergence: None,
        observer_stopped: false,
        last_t: 0.0,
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
    let t_end = match &reporter.divergence {
        Some(d) => d.t,
        None if reporter.observer_stopped => t,
        None => cfg.duration,
    };
    Ok(RunReport {
        mode: "continuous",
        engine: "reference",
        t_end,
        metrics: reporter.metrics.finish(),
        solver: stats,
        divergence: reporter.divergence,
        stopped_by_observer: reporter.observer_stopped,
        chattering: None,
        events: Vec::new(),
        robot: Some(reporter.report),
    })
}

// ------------------------------------------------------------------- sampled

/// Runs the sampled unicycle closed loop with period `h`: every robot
/// samples at `k h`, holds its limited `(v, omega)` and drives the exact arc.
pub fn run_sampled(
    sim: &Simulation,
    h: f64,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let (robot, mut theta) = model_of(sim)?;
    let variant = sim.variants().law;
    let law = ClosedLoop::new(
        sim.problem(),
        &variant,
        variant.radii_squared(sim.problem(), &sim.config().mode)?,
    );
    let mode = law.angle_error;
    let n = law.agents();
    let cfg = sim.config();
    let record_every = cfg.record_every();
    let duration = cfg.duration;
    let full = (duration / h * (1.0 + 1e-12)).floor() as u64;
    let partial = duration - full as f64 * h > 1e-9 * h;
    let last_k = if partial { full + 1 } else { full };
    let time_of = |k: u64| if k >= last_k { duration } else { k as f64 * h };

    let mut xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let mut c = Commands::new(n);
    c.points(&robot, &xs, &ys, &theta);
    let p_start = sim.target().position(0.0);
    check_points(&c.px, &c.py, p_start)?;
    let mut alphahat = vec![0.0; law.edges()];
    law.raw_alphahat(&c.px, &c.py, p_start, &mut alphahat)
        .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        })?;
    let runaway = sim.runaway_distance();
    let mut metrics = MetricsTracker::new(cfg.tolerance);
    let mut report = RobotReport::new(robot, n);
    let mut stats = SolverStats::default();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;

    for k in 0..=last_k {
        let t = time_of(k);
        t_end = t;
        let p0 = sim.target().position(t);
        let v0 = sim.target().velocity(t);
        c.points(&robot, &xs, &ys, &theta);
        let spacing = &law.spacing;
        let sampled = commands(&law, &robot, &theta, p0, v0, &mut c, |_, e, raw| {
            alphahat[e] = ContinuousAngle::track_near(raw, alphahat[e]);
            mode.from_reading(raw, alphahat[e], spacing[e])
        });
        if let Err(OnTarget { agent }) = sampled {
            divergence = Some(Divergence {
                t,
                agent: Some(agent + 1),
                reason: "landed on the target (its local frame is undefined)".into(),
            });
            break;
        }
        stats.rhs_evaluations += 1;
        if k % record_every == 0 || k == last_k {
            let view = StateView {
                t,
                target: p0,
                xs: &c.px,
                ys: &c.py,
                alphahat: &alphahat,
                problem: sim.problem(),
                angle_error: mode,
                active: None,
                robot: Some(RobotView {
                    model: &robot,
                    axle_x: &xs,
                    axle_y: &ys,
                    theta: &theta,
                    v: &c.v,
                    omega: &c.omega,
                    limits: &c.limits,
                }),
            };
            metrics.update(&view);
            if observer.observe(&view).is_break() {
                observer_stopped = true;
                break;
            }
        }
        if k == last_k {
            break;
        }
        let dt = time_of(k + 1) - t;
        report.credit(&c.limits, dt);
        for i in 0..n {
            let next = arc(Pose::new(xs[i], ys[i], theta[i]), c.v[i], c.omega[i], dt);
            xs[i] = next.x;
            ys[i] = next.y;
            theta[i] = next.theta;
        }
        stats.steps += 1;
        let p_next = sim.target().position(t + dt);
        for i in 0..n {
            let d = (Vec2::new(xs[i], ys[i]) - p_next).norm();
            if !(d.is_finite() && theta[i].is_finite()) {
                divergence = Some(Divergence::non_finite(t + dt, i));
                break;
            }
            if d > runaway {
                divergence = Some(Divergence::ran_away(t + dt, i, d, runaway));
                break;
            }
        }
        if let Some(d) = &divergence {
            t_end = d.t;
            break;
        }
    }
    Ok(RunReport {
        mode: "sampled",
        engine: "reference",
        chattering: None,
        events: Vec::new(),
        t_end,
        metrics: metrics.finish(),
        solver: stats,
        divergence,
        stopped_by_observer: observer_stopped,
        robot: Some(report),
    })
}
