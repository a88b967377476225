//! Our small integrator trait, and its implementation by the Runge-Kutta
//! pairs of the `differential-equations` crate.
//!
//! The trait is what the continuous engines need and nothing more: dense
//! output at requested times, a look at every accepted step (with dense
//! output inside it) so the engine can check the state and locate where the
//! law switches branch, the step *truncated* at such a switch (the
//! integrator restarts there, the right-hand side being different on the
//! other side), a step budget, and a smallest step relative to the time
//! scale, so that a stiff or ill-scaled problem stops instead of stalling.

use crate::error::SimError;
use differential_equations::ode::solve_ode;
use differential_equations::prelude::*;
use std::ops::ControlFlow;

/// `y' = f(t, y)` on a flat state vector.
pub trait OdeSystem {
    /// The state's length.
    fn dimension(&self) -> usize;
    /// How many components an error norm averages over: the state's length
    /// but for a system padded to whole SIMD blocks (the fast continuous
    /// engine), whose padding components stay zero and must not dilute
    /// the norm (see [`Integrator::honours_norm_dimension`]).
    fn norm_dimension(&self) -> usize {
        self.dimension()
    }
    /// Writes `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
}

/// Interpolation inside the step just taken.
pub trait Dense {
    /// Writes the state at `t` (within the step) into `out`.
    fn at(&mut self, t: f64, out: &mut [f64]);
    /// Component `index` of the state at `t`; `scratch` has the state's
    /// length (implementations may interpolate just that component).
    fn component(&mut self, t: f64, index: usize, scratch: &mut [f64]) -> f64 {
        self.at(t, scratch);
        scratch[index]
    }
}

/// What a [`StepSink`] says of an accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepVerdict {
    /// Keep the step and go on.
    Continue,
    /// Keep the step, report its outputs, then end the integration.
    Stop,
    /// End the step at this earlier time in `(t0, t1]` (the state there is
    /// the dense output); the right-hand side changes there, so the
    /// integrator restarts from it.
    Truncate(f64),
}

/// What the integrator tells its caller while it runs.
pub trait StepSink {
    /// The (dense, interpolated) state at one of the requested output times.
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()>;
    /// Every accepted step from `t0` to `t1` (state `y1` there), before any
    /// of its outputs are reported.
    fn step(&mut self, t0: f64, t1: f64, y1: &[f64], dense: &mut dyn Dense) -> StepVerdict;
}

/// Work counts of one integration.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// How an integration ended.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrationEnd {
    /// The time reached.
    pub t: f64,
    /// The state there.
    pub y: Vec<f64>,
    /// Whether the sink stopped it.
    pub stopped: bool,
    /// Work counts.
    pub stats: IntegrationStats,
}

/// Limits that end an integration that cannot finish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// The most steps (accepted and rejected) one integration may take.
    pub max_steps: u64,
    /// The smallest step allowed (s): below it the problem is declared
    /// stiff or ill-scaled for an explicit method.
    pub min_step: f64,
}

impl StepLimits {
    /// The engines' limits for a run of `duration` seconds: `max_steps` as
    /// given, and a smallest step of `1e-12` of the duration (or of 1 s for
    /// runs shorter than that).
    pub fn for_run(max_steps: u64, duration: f64) -> Self {
        StepLimits {
            max_steps,
            min_step: 1e-12 * duration.max(1.0),
        }
    }
}

impl Default for StepLimits {
    fn default() -> Self {
        StepLimits::for_run(crate::config::DEFAULT_MAX_STEPS, 1.0)
    }
}

/// Why an integration gave up (the engines report it as the run's
/// divergence, with its time).
pub fn step_budget_error(t: f64, limits: &StepLimits, work: Option<IntegrationStats>) -> SimError {
    SimError::Integrator {
        t,
        work,
        reason: format!(
            "the step budget of {} steps (simulation.max_steps) ran out at t = {t}: the problem is stiff or ill-scaled for an explicit method (very large gains or distances), or the budget is too small for this duration",
            limits.max_steps
        ),
    }
}

/// The smallest step was reached.
pub fn min_step_error(
    t: f64,
    h: f64,
    limits: &StepLimits,
    work: Option<IntegrationStats>,
) -> SimError {
    SimError::Integrator {
        t,
        work,
        reason: format!(
            "the step size fell to {h:e} s, below the smallest allowed {:e} s (1e-12 of the duration), at t = {t}: the problem is stiff or ill-scaled (very large gains or distances), or its state blew up",
            limits.min_step
        ),
    }
}

/// An adaptive integrator with dense output.
pub trait Integrator {
    /// Integrates from `(t0, y0)` to `t1`, reporting every accepted step to
    /// [`StepSink::step`] and then the interpolated state at each of
    /// `outputs` that lies in the (possibly truncated) step (ascending). A
    /// sink that stops ends the integration there.
    fn integrate(
        &mut self,
        system: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError>;

    /// Whether the error norm is averaged over
    /// [`OdeSystem::norm_dimension`] components, so that a padded system is
    /// integrated with the error control of its unpadded self; a system is
    /// padded only for an integrator that does.
    fn honours_norm_dimension(&self) -> bool {
        false
    }
}

/// Which pair of `differential-equations` to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeMethod {
    /// Dormand-Prince 5(4) with its 4th-order dense output (Hairer's
    /// `dopri5`).
    Dopri5,
    /// Dormand-Prince 8(5,3) with its 7th-order dense output (Hairer's
    /// `dop853`).
    Dop853,
}

/// A Runge-Kutta pair of `differential-equations` behind our trait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeIntegrator {
    /// The pair.
    pub method: DeMethod,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Step budget and smallest step.
    pub limits: StepLimits,
}

impl DeIntegrator {
    /// With the given tolerances and default limits.
    pub fn new(method: DeMethod, rtol: f64, atol: f64) -> Self {
        DeIntegrator {
            method,
            rtol,
            atol,
            limits: StepLimits::default(),
        }
    }
}

/// Dormand-Prince 5(4) of `differential-equations` (formctl's integrator
/// before its own in-place one), kept under its old name.
pub type DormandPrince = DeIntegrator;

struct Wrapped<'a>(&'a dyn OdeSystem);

impl ODE<f64, Vec<f64>> for Wrapped<'_> {
    fn diff(&self, t: f64, y: &Vec<f64>, dydt: &mut Vec<f64>) {
        self.0.rhs(t, y, dydt);
    }
}

/// What ended one call of the crate's solver.
enum Ended {
    /// It reached `t1` (or the sink stopped it).
    Done,
    /// The sink truncated a step: restart from this state.
    Restart(f64, Vec<f64>),
}

struct Sink<'a, 'b> {
    outputs: &'a [f64],
    next: &'a mut usize,
    sink: &'a mut dyn StepSink,
    stopped: bool,
    ended: Option<Ended>,
    steps: &'b mut u64,
    limits: StepLimits,
    failure: Option<SimError>,
    /// The last accepted (or reported) time and state.
    last_t: Option<f64>,
    last_y: Vec<f64>,
    scratch: Vec<f64>,
    out: Vec<f64>,
    t1: f64,
}

struct CrateDense<'i, I: ?Sized> {
    interpolator: &'i mut I,
    t1: f64,
    y1: &'i [f64],
}

impl<I> Dense for CrateDense<'_, I>
where
    I: Interpolation<f64, Vec<f64>> + ?Sized,
{
    fn at(&mut self, t: f64, out: &mut [f64]) {
        if t >= self.t1 {
            out.copy_from_slice(self.y1);
            return;
        }
        match self.interpolator.interpolate(t) {
            Ok(v) => out.copy_from_slice(&v),
            Err(_) => out.copy_from_slice(self.y1),
        }
    }
}

impl Sink<'_, '_> {
    fn remember(&mut self, t: f64, y: &[f64]) {
        self.last_t = Some(t);
        self.last_y.clear();
        self.last_y.extend_from_slice(y);
    }
}

impl Solout<f64, Vec<f64>> for Sink<'_, '_> {
    fn solout<I>(
        &mut self,
        t_curr: f64,
        t_prev: f64,
        y_curr: &Vec<f64>,
        _y_prev: &Vec<f64>,
        interpolator: &mut I,
        _solution: &mut Solution<f64, Vec<f64>>,
    ) -> ControlFlag<f64, Vec<f64>>
    where
        I: Interpolation<f64, Vec<f64>> + ?Sized,
    {
        if t_curr == t_prev {
            // The initial call at t0: nothing to report (the caller has the
            // initial state).
            return ControlFlag::Continue;
        }
        *self.steps += 1;
        if *self.steps > self.limits.max_steps {
            self.failure = Some(step_budget_error(t_curr, &self.limits, None));
            return ControlFlag::Terminate;
        }
        if t_curr - t_prev < self.limits.min_step && t_curr < self.t1 {
            self.failure = Some(min_step_error(t_prev, t_curr - t_prev, &self.limits, None));
            return ControlFlag::Terminate;
        }
        let mut dense = CrateDense {
            interpolator,
            t1: t_curr,
            y1: y_curr,
        };
        let verdict = self.sink.step(t_prev, t_curr, y_curr, &mut dense);
        let (t_end, restart) = match verdict {
            StepVerdict::Truncate(ts) if ts < t_curr => (ts.max(t_prev), true),
            StepVerdict::Truncate(_) => (t_curr, true),
            _ => (t_curr, false),
        };
        let mut y_end = std::mem::take(&mut self.scratch);
        y_end.resize(y_curr.len(), 0.0);
        dense.at(t_end, &mut y_end);
        let mut out = std::mem::take(&mut self.out);
        out.resize(y_curr.len(), 0.0);
        while *self.next < self.outputs.len() && self.outputs[*self.next] <= t_end {
            let t = self.outputs[*self.next];
            *self.next += 1;
            dense.at(t, &mut out);
            if self.sink.output(t, &out).is_break() {
                self.stopped = true;
                self.remember(t, &out);
                self.out = out;
                self.ended = Some(Ended::Done);
                self.scratch = y_end;
                return ControlFlag::Terminate;
            }
        }
        self.out = out;
        self.remember(t_end, &y_end);
        if verdict == StepVerdict::Stop {
            self.stopped = true;
            self.ended = Some(Ended::Done);
            self.scratch = y_end;
            return ControlFlag::Terminate;
        }
        if restart {
            self.ended = Some(Ended::Restart(t_end, y_end));
            return ControlFlag::Terminate;
        }
        self.scratch = y_end;
        ControlFlag::Continue
    }
}

impl Integrator for DeIntegrator {
    fn integrate(
        &mut self,
        system: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError> {
        assert_eq!(
            y0.len(),
            system.dimension(),
            "a state of the system's length"
        );
        let first = outputs.partition_point(|&t| t <= t0);
        let outputs = &outputs[first..];
        let mut next = 0usize;
        let mut steps = 0u64;
        let mut stats = IntegrationStats::default();
        let ode = Wrapped(system);
        let mut t_start = t0;
        let mut y_start = y0.to_vec();
        let mut last = (t0, y0.to_vec());
        let mut stopped = false;
        while t_start < t1 {
            let mut s = Sink {
                outputs,
                next: &mut next,
                sink: &mut *sink,
                stopped: false,
                ended: None,
                steps: &mut steps,
                limits: self.limits,
                failure: None,
                last_t: None,
                last_y: Vec::with_capacity(y0.len()),
                scratch: Vec::new(),
                out: Vec::new(),
                t1,
            };
            // The crate's own limit only as a backstop, well past ours (it
            // counts rejected steps too): our sink enforces the budget, and
            // then the crate's solution has the work done.
            let remaining = self
                .limits
                .max_steps
                .saturating_sub(*s.steps)
                .saturating_mul(2)
                .saturating_add(16)
                .min(usize::MAX as u64) as usize;
            let result = match self.method {
                DeMethod::Dopri5 => {
                    let mut m = ExplicitRungeKutta::dopri5()
                        .rtol(self.rtol)
                        .atol(self.atol)
                        .max_steps(remaining);
                    solve_ode(&mut m, &ode, t_start, t1, &y_start, &mut s)
                }
                DeMethod::Dop853 => {
                    let mut m = ExplicitRungeKutta::dop853()
                        .rtol(self.rtol)
                        .atol(self.atol)
                        .max_steps(remaining);
                    solve_ode(&mut m, &ode, t_start, t1, &y_start, &mut s)
                }
            };
            if let Some(mut f) = s.failure.take() {
                // Our sink stopped the solver: its solution has the work
                // up to there.
                if let (SimError::Integrator { work, .. }, Ok(solution)) = (&mut f, &result) {
                    stats.accepted += solution.steps.accepted as u64;
                    stats.rejected += solution.steps.rejected as u64;
                    stats.evaluations += solution.evals.function as u64;
                    *work = Some(stats);
                }
                return Err(f);
            }
            let solution = result.map_err(|e| match &e {
                differential_equations::error::Error::MaxSteps { t, .. } => {
                    step_budget_error(*t, &self.limits, None)
                }
                _ => SimError::Integrator {
                    t: t_start,
                    reason: describe(&e),
                    work: None,
                },
            })?;
            stats.accepted += solution.steps.accepted as u64;
            stats.rejected += solution.steps.rejected as u64;
            stats.evaluations += solution.evals.function as u64;
            stopped = s.stopped;
            let ended = s.ended.take();
            if let Some(t) = s.last_t {
                last = (t, std::mem::take(&mut s.last_y));
            }
            match ended {
                Some(Ended::Restart(t, y)) if !stopped => {
                    t_start = t;
                    y_start = y;
                }
                _ => break,
            }
        }
        // Outputs at t1 itself that rounding left unreported.
        if !stopped {
            while next < outputs.len() && outputs[next] <= t1 {
                let to = outputs[next];
                next += 1;
                if sink.output(to, &last.1).is_break() {
                    stopped = true;
                    break;
                }
            }
        }
        Ok(IntegrationEnd {
            t: last.0,
            y: last.1,
            stopped,
            stats,
        })
    }
}

fn describe(e: &differential_equations::error::Error<f64, Vec<f64>>) -> String {
    use differential_equations::error::Error as E;
    match e {
        E::StepSize { t, .. } => format!(
            "step size underflow at t = {t}: the problem is stiff or ill-scaled (very large gains or distances), or its state blew up"
        ),
        E::MaxSteps { t, .. } => format!("too many steps (stopped at t = {t})"),
        E::Stiffness { t, .. } => format!("the problem became stiff at t = {t}"),
        E::BadInput { msg } => format!("bad input: {msg}"),
        other => format!("{other:?}").chars().take(200).collect(),
    }
}
