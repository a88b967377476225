//! `[simulation]`: the mode (continuous, or sampled with period `h`), the
//! duration and output grid, the integrator's tolerances, method and
//! engine, and the unicycles' stepping.

use formctl_core::{Profile, Testbed};
use formctl_sim::config::{
    DEFAULT_ATOL, DEFAULT_CONVERGENCE_TOLERANCE, DEFAULT_MAX_STEPS, DEFAULT_RTOL,
    DEFAULT_RUNAWAY_FACTOR, EngineChoice, Method,
};
use formctl_sim::variants::Stepping;
use formctl_sim::{Mode, SimulationConfig};

use super::{Errs, sim_field};
use crate::scenario::raw::RawSimulation;

/// Default `simulation.output_interval` (s).
const DEFAULT_OUTPUT_INTERVAL: f64 = 0.05;

/// `[simulation]`, read.
pub(super) struct SimOut {
    pub(super) config: SimulationConfig,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    pub(super) period: Option<f64>,
    /// `simulation.stepping` when given.
    pub(super) stepping: Option<Stepping>,
}

/// `[simulation]`; a testbed's `profile` makes the mode sampled at its
/// time step and the stepping Euler unless given.
pub(super) fn simulation(
    e: &mut Errs,
    raw: Option<&RawSimulation>,
    profile: Option<Profile>,
) -> Option<SimOut> {
    let Some(s) = raw else {
        e.push(
            "simulation",
            "missing table [simulation] (at least duration)",
        );
        return None;
    };
    let sampled = sampled(e, s.mode.as_deref(), profile);
    let duration = e
        .required(
            "simulation.duration",
            s.duration,
            "the simulated time in seconds (> 0)",
        )
        .and_then(|d| e.positive("simulation.duration", d));
    let period = period(e, s.period, profile, sampled);
    let output_interval = e.positive_or(
        "simulation.output_interval",
        s.output_interval,
        DEFAULT_OUTPUT_INTERVAL,
    );
    let rtol = e.positive_or("simulation.rtol", s.rtol, DEFAULT_RTOL);
    let atol = e.positive_or("simulation.atol", s.atol, DEFAULT_ATOL);
    let tolerance = e.positive_or(
        "simulation.tolerance",
        s.tolerance,
        DEFAULT_CONVERGENCE_TOLERANCE,
    );
    let runaway_factor = e.positive_or(
        "simulation.runaway_factor",
        s.runaway_factor,
        DEFAULT_RUNAWAY_FACTOR,
    );
    let (rtol, atol, period) = (rtol?, atol?, period?);
    let mode = match (sampled?, period) {
        (true, Some(period)) => Mode::Sampled { period },
        (true, None) => return None,
        (false, _) => Mode::Continuous { rtol, atol },
    };
    let method = by_name(
        e,
        "simulation.method",
        "method",
        s.method.as_deref(),
        Method::from_name,
        Method::ALL.iter().map(|(_, n)| *n),
    );
    let engine = by_name(
        e,
        "simulation.engine",
        "engine",
        s.engine.as_deref(),
        EngineChoice::from_name,
        EngineChoice::ALL.iter().map(|(_, n)| *n),
    );
    let max_steps = match s.max_steps {
        None => Some(DEFAULT_MAX_STEPS),
        Some(k) if k >= 1 => Some(k as u64),
        Some(k) => {
            e.push(
                "simulation.max_steps",
                format!("must be a whole number >= 1, got {k}"),
            );
            None
        }
    };
    let stepping = stepping(e, s.stepping.as_deref(), &mode);
    let config = SimulationConfig {
        mode,
        duration: duration?,
        output_interval: output_interval?,
        tolerance: tolerance?,
        runaway_factor: runaway_factor?,
        method: method?,
        max_steps: max_steps?,
        engine: engine?,
    };
    if let Err(err) = config.validate() {
        e.push(sim_field(&err, "simulation"), err.to_string());
        return None;
    }
    Some(SimOut {
        config,
        rtol,
        atol,
        period,
        stepping: stepping?,
    })
}

/// Whether `simulation.mode` is sampled: by default continuous, but
/// sampled with a testbed's profile (which refuses continuous).
fn sampled(e: &mut Errs, mode: Option<&str>, profile: Option<Profile>) -> Option<bool> {
    match mode {
        None if profile.is_some() => Some(true),
        Some("continuous") if profile.is_some() => {
            e.push(
                "simulation.mode",
                "robot.profile models the testbed's simulator, which steps the robots every 0.033 s: a profile runs sampled (leave simulation.mode out, or set the robot's keys without a profile to run it continuously)",
            );
            None
        }
        None | Some("continuous") => Some(false),
        Some("sampled") => Some(true),
        Some(other) => {
            e.push(
                "simulation.mode",
                format!("unknown mode `{other}`: known modes are continuous, sampled"),
            );
            None
        }
    }
}

/// `simulation.period` `h`: required when sampled, the testbed's time
/// step by default with a profile; `Some(None)` when continuous without.
fn period(
    e: &mut Errs,
    period: Option<f64>,
    profile: Option<Profile>,
    sampled: Option<bool>,
) -> Option<Option<f64>> {
    match period {
        None if profile.is_some() => Some(Some(Testbed::TIME_STEP)),
        None => {
            if sampled == Some(true) {
                e.push(
                    "simulation.period",
                    "missing: mode sampled needs the sampling period h (s, > 0)",
                );
                None
            } else {
                Some(None)
            }
        }
        Some(p) => e.positive("simulation.period", p).map(Some),
    }
}

/// A named choice (`simulation.method`, `simulation.engine`): its default
/// when missing, an error listing the `known` names when unknown.
fn by_name<'a, T: Default>(
    e: &mut Errs,
    field: &str,
    what: &str,
    name: Option<&str>,
    from_name: impl Fn(&str) -> Option<T>,
    known: impl Iterator<Item = &'a str>,
) -> Option<T> {
    let Some(name) = name else {
        return Some(T::default());
    };
    from_name(name).or_else(|| {
        let known: Vec<&str> = known.collect();
        e.push(
            field,
            format!("unknown {what} `{name}`: known are {}", known.join(", ")),
        );
        None
    })
}

/// `simulation.stepping` of the unicycles' held commands, for sampled runs
/// only: `Some(None)` when not given.
fn stepping(e: &mut Errs, name: Option<&str>, mode: &Mode) -> Option<Option<Stepping>> {
    let stepping = match name {
        None => Some(None),
        Some("exact") => Some(Some(Stepping::Exact)),
        Some("euler") => Some(Some(Stepping::Euler)),
        Some(other) => {
            e.push(
                "simulation.stepping",
                format!("unknown stepping `{other}`: \"exact\" (the exact arc of each held command, the default) or \"euler\" (the Robotarium simulator's step)"),
            );
            None
        }
    };
    if stepping.flatten().is_some() && !matches!(mode, Mode::Sampled { .. }) {
        e.push(
            "simulation.stepping",
            "applies to sampled runs: a continuous run integrates the unicycles exactly",
        );
    }
    stepping
}
