//! Our small integrator trait, and its implementation by the adaptive
//! Dormand-Prince 5(4) pair of the `differential-equations` crate.

use crate::error::SimError;
use differential_equations::ode::solve_ode;
use differential_equations::prelude::*;
use std::ops::ControlFlow;

/// `y' = f(t, y)` on a flat state vector.
pub trait OdeSystem {
    /// The state's length.
    fn dimension(&self) -> usize;
    /// Writes `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
}

/// What the integrator tells its caller while it runs.
pub trait StepSink {
    /// The (dense, interpolated) state at one of the requested output times.
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()>;
    /// The state at the end of every accepted step.
    fn accepted(&mut self, t: f64, y: &[f64]) -> ControlFlow<()>;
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

/// An adaptive integrator with dense output.
pub trait Integrator {
    /// Integrates from `(t0, y0)` to `t1`, reporting the interpolated state
    /// at each of `outputs` that lies in `(t0, t1]` (ascending), and every
    /// accepted step. A sink returning `Break` ends the integration there.
    fn integrate(
        &mut self,
        system: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError>;
}

/// Dormand-Prince 5(4) with its 4th-order dense output (the `dopri5` of
/// Hairer, Norsett and Wanner), from `differential-equations`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The most accepted steps one integration may take before it is
    /// declared failed (default 50 million: far beyond any sane run, it only
    /// stops a solver that has stalled).
    pub max_steps: usize,
}

impl DormandPrince {
    /// With the given tolerances.
    pub fn new(rtol: f64, atol: f64) -> Self {
        DormandPrince {
            rtol,
            atol,
            max_steps: 50_000_000,
        }
    }
}

struct Wrapped<'a>(&'a dyn OdeSystem);

impl ODE<f64, Vec<f64>> for Wrapped<'_> {
    fn diff(&self, t: f64, y: &Vec<f64>, dydt: &mut Vec<f64>) {
        self.0.rhs(t, y, dydt);
    }
}

struct Sink<'a> {
    outputs: &'a [f64],
    next: usize,
    sink: &'a mut dyn StepSink,
    stopped: bool,
    /// The last accepted (or reported) time and state; the state buffer is
    /// reused, so stepping allocates nothing here.
    last_t: Option<f64>,
    last_y: Vec<f64>,
}

impl Sink<'_> {
    fn remember(&mut self, t: f64, y: &[f64]) {
        self.last_t = Some(t);
        self.last_y.clear();
        self.last_y.extend_from_slice(y);
    }
}

impl Solout<f64, Vec<f64>> for Sink<'_> {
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
        while self.next < self.outputs.len() && self.outputs[self.next] <= t_curr {
            let t = self.outputs[self.next];
            self.next += 1;
            let y = if t == t_curr {
                y_curr.clone()
            } else {
                // Outside the step only by rounding: the step's end is exact.
                interpolator
                    .interpolate(t)
                    .unwrap_or_else(|_| y_curr.clone())
            };
            if self.sink.output(t, &y).is_break() {
                self.stopped = true;
                self.remember(t, &y);
                return ControlFlag::Terminate;
            }
        }
        self.remember(t_curr, y_curr);
        if self.sink.accepted(t_curr, y_curr).is_break() {
            self.stopped = true;
            return ControlFlag::Terminate;
        }
        ControlFlag::Continue
    }
}

impl Integrator for DormandPrince {
    fn integrate(
        &mut self,
        system: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError> {
        let first = outputs.partition_point(|&t| t <= t0);
        let mut method = ExplicitRungeKutta::dopri5()
            .rtol(self.rtol)
            .atol(self.atol)
            .max_steps(self.max_steps);
        let ode = Wrapped(system);
        let y0v = y0.to_vec();
        let mut s = Sink {
            outputs: &outputs[first..],
            next: 0,
            sink,
            stopped: false,
            last_t: None,
            last_y: Vec::with_capacity(y0.len()),
        };
        let solution = solve_ode(&mut method, &ode, t0, t1, &y0v, &mut s).map_err(|e| {
            SimError::Integrator {
                t: t0,
                reason: describe(&e),
            }
        })?;
        let stats = IntegrationStats {
            accepted: solution.steps.accepted as u64,
            rejected: solution.steps.rejected as u64,
            evaluations: solution.evals.function as u64,
        };
        let (t, y) = match s.last_t {
            Some(t) => (t, std::mem::take(&mut s.last_y)),
            None => (t0, y0v),
        };
        // Outputs at t1 itself that rounding left unreported.
        let mut stopped = s.stopped;
        if !stopped {
            while s.next < s.outputs.len() && s.outputs[s.next] <= t1 {
                let to = s.outputs[s.next];
                s.next += 1;
                if s.sink.output(to, &y).is_break() {
                    stopped = true;
                    break;
                }
            }
        }
        Ok(IntegrationEnd {
            t,
            y,
            stopped,
            stats,
        })
    }
}

fn describe(e: &differential_equations::error::Error<f64, Vec<f64>>) -> String {
    use differential_equations::error::Error as E;
    match e {
        E::StepSize { t, .. } => format!("step size underflow at t = {t}"),
        E::MaxSteps { t, .. } => format!("too many steps (stopped at t = {t})"),
        E::Stiffness { t, .. } => format!("the problem became stiff at t = {t}"),
        E::BadInput { msg } => format!("bad input: {msg}"),
        other => format!("{other:?}").chars().take(200).collect(),
    }
}
