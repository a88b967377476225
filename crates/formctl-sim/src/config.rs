//! How a run is carried out: mode, duration, output, tolerances.

use crate::error::{SimError, require_positive};

/// Which closed loop to simulate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// The continuous-time law \[control:local\], integrated by adaptive
    /// Dormand-Prince 5(4).
    Continuous {
        /// Relative tolerance of the integrator (default `1e-9`: the paper's
        /// scenario is then exact to plotting precision many times over).
        rtol: f64,
        /// Absolute tolerance (default `1e-12`, in length units and radians).
        atol: f64,
    },
    /// The sampled-data law \[control:local_sd\] under zero-order hold,
    /// simulated exactly: `p_i(kh + h) = p_i(kh) + h u_i(kh)`.
    Sampled {
        /// The sampling period `h` (s, > 0).
        period: f64,
    },
}

impl Mode {
    /// `"continuous"` or `"sampled"`.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Continuous { .. } => "continuous",
            Mode::Sampled { .. } => "sampled",
        }
    }

    /// The sampling period, in sampled mode.
    pub fn period(&self) -> Option<f64> {
        match self {
            Mode::Sampled { period } => Some(*period),
            Mode::Continuous { .. } => None,
        }
    }
}

/// Default relative tolerance of the continuous engine.
pub const DEFAULT_RTOL: f64 = 1e-9;
/// Default absolute tolerance of the continuous engine.
pub const DEFAULT_ATOL: f64 = 1e-12;
/// Default tolerance of the convergence time (on both the radial error,
/// length units, and the spacing error, radians).
pub const DEFAULT_CONVERGENCE_TOLERANCE: f64 = 1e-3;
/// Default run-away factor: a run is declared diverged when an agent gets
/// farther from the target than this many times the problem's scale
/// (the largest of `R_max` and the initial distances).
pub const DEFAULT_RUNAWAY_FACTOR: f64 = 1e3;

/// Default step budget of the continuous engines (`simulation.max_steps`),
/// accepted and rejected steps together. The paper's run at `rtol = 1e-9`
/// takes about 3 500; a budget a million steps deep is reached only by a
/// problem the explicit methods cannot integrate (a stiff or ill-scaled
/// one), which it stops. Sampled runs must need no more samples than this.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

/// The continuous engines' integration method (`simulation.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// Dormand-Prince 5(4) with 4th-order dense output, formctl's own
    /// allocation-free implementation (the default: the cheapest per step,
    /// and it runs in parallel above a size).
    #[default]
    Dopri5,
    /// The same Dormand-Prince 5(4) pair from the `differential-equations`
    /// crate: formctl's integrator before 0.2, kept as an option and as the
    /// independent second implementation the tests compare with.
    Dopri5De,
    /// Dormand-Prince 8(5,3) with 7th-order dense output, from
    /// `differential-equations`: fewer steps at tight tolerances, more
    /// evaluations per step (see docs/benchmark-history.md for when it pays).
    Dop853,
}

impl Method {
    /// Every method with its scenario name.
    pub const ALL: [(Method, &'static str); 3] = [
        (Method::Dopri5, "dopri5"),
        (Method::Dopri5De, "dopri5-de"),
        (Method::Dop853, "dop853"),
    ];

    /// The scenario name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(m, _)| *m == self)
            .map(|(_, n)| *n)
            .unwrap_or("dopri5")
    }

    /// The method of a scenario name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(m, _)| *m)
    }
}

/// Which engine runs a simulation (`simulation.engine`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EngineChoice {
    /// The fast engine when it covers the simulation, the reference engine
    /// otherwise (the default).
    #[default]
    Auto,
    /// The fast (vectorised, structure-of-arrays) engine; refused when the
    /// simulation uses something it does not cover.
    Fast,
    /// The reference engine: every agent's law evaluated from its own local
    /// measurements through `formctl-core`.
    Reference,
}

impl EngineChoice {
    /// Every choice with its scenario name.
    pub const ALL: [(EngineChoice, &'static str); 3] = [
        (EngineChoice::Auto, "auto"),
        (EngineChoice::Fast, "fast"),
        (EngineChoice::Reference, "reference"),
    ];

    /// The scenario name.
    pub fn name(self) -> &'static str {
        match self {
            EngineChoice::Auto => "auto",
            EngineChoice::Fast => "fast",
            EngineChoice::Reference => "reference",
        }
    }

    /// The choice of a scenario name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(m, _)| *m)
    }
}

/// A validated run configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationConfig {
    /// The closed loop and its numerical parameters.
    pub mode: Mode,
    /// Simulated time (s, > 0).
    pub duration: f64,
    /// Interval between recorded states (s, > 0). In sampled mode it is
    /// rounded to a whole number of periods (at least one).
    pub output_interval: f64,
    /// Tolerance of the convergence time (see [`DEFAULT_CONVERGENCE_TOLERANCE`]).
    pub tolerance: f64,
    /// Run-away factor (see [`DEFAULT_RUNAWAY_FACTOR`]).
    pub runaway_factor: f64,
    /// The continuous engines' integration method.
    pub method: Method,
    /// Step budget (see [`DEFAULT_MAX_STEPS`]).
    pub max_steps: u64,
    /// Which engine runs it.
    pub engine: EngineChoice,
}

impl SimulationConfig {
    /// Validates: duration, output interval, tolerances and period finite
    /// and `> 0`.
    pub fn new(mode: Mode, duration: f64, output_interval: f64) -> Result<Self, SimError> {
        let c = SimulationConfig {
            mode,
            duration,
            output_interval,
            tolerance: DEFAULT_CONVERGENCE_TOLERANCE,
            runaway_factor: DEFAULT_RUNAWAY_FACTOR,
            method: Method::default(),
            max_steps: DEFAULT_MAX_STEPS,
            engine: EngineChoice::default(),
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks every field; the error names it as in scenario files.
    pub fn validate(&self) -> Result<(), SimError> {
        require_positive("simulation.duration", self.duration)?;
        require_positive("simulation.output_interval", self.output_interval)?;
        require_positive("simulation.tolerance", self.tolerance)?;
        require_positive("simulation.runaway_factor", self.runaway_factor)?;
        match self.mode {
            Mode::Continuous { rtol, atol } => {
                require_positive("simulation.rtol", rtol)?;
                require_positive("simulation.atol", atol)?;
            }
            Mode::Sampled { period } => {
                require_positive("simulation.period", period)?;
                let samples = (self.duration / period).ceil();
                if samples.is_nan() || samples > self.max_steps as f64 {
                    return Err(SimError::InvalidValue {
                        field: "simulation.max_steps".into(),
                        value: self.max_steps as f64,
                        reason: format!(
                            "the run needs {samples:e} samples (duration / period), more than the step budget; raise simulation.max_steps or the period, or shorten the duration"
                        ),
                    });
                }
            }
        }
        if self.max_steps == 0 {
            return Err(SimError::InvalidValue {
                field: "simulation.max_steps".into(),
                value: 0.0,
                reason: "the step budget must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// The continuous engines' step limits for this run.
    pub fn step_limits(&self) -> crate::engine::integrator::StepLimits {
        crate::engine::integrator::StepLimits::for_run(self.max_steps, self.duration)
    }

    /// In sampled mode: record every this many samples.
    pub fn record_every(&self) -> u64 {
        match self.mode {
            Mode::Sampled { period } => ((self.output_interval / period).round() as u64).max(1),
            Mode::Continuous { .. } => 1,
        }
    }
}
