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
            }
        }
        Ok(())
    }

    /// In sampled mode: record every this many samples.
    pub fn record_every(&self) -> u64 {
        match self.mode {
            Mode::Sampled { period } => ((self.output_interval / period).round() as u64).max(1),
            Mode::Continuous { .. } => 1,
        }
    }
}
