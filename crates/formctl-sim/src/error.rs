//! The one error type of the simulation library.
//!
//! Agents are named by their number `1..N`, as in the paper and in every file
//! formctl reads or writes (the target is agent 0).

use formctl_core::CoreError;

/// Everything the library refuses or reports as a failure, with the field,
/// the value and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A gain, period, tolerance or other number is out of its range.
    #[error("`{field}` = {} is invalid: {reason}", shown(.value))]
    InvalidValue {
        /// The parameter's name (as in scenario files, e.g. `simulation.period`).
        field: String,
        /// The value given.
        value: f64,
        /// Why it is refused.
        reason: String,
    },
    /// A setting refused for what it is, not for a number: an engine that
    /// does not cover the run, a combination not carried, events out of
    /// order.
    #[error("`{field}`: {reason}")]
    Unsupported {
        /// The setting's name (as in scenario files, e.g. `simulation.engine`).
        field: String,
        /// Why it does not take the run, and what would.
        reason: String,
    },
    /// The core refused a gain or a measurement.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// Fewer than two agents.
    #[error("a formation needs at least 2 agents, got {count}")]
    TooFewAgents {
        /// How many were given.
        count: usize,
    },
    /// A list has the wrong number of entries.
    #[error("`{field}` has {found} entries but there are {expected} agents")]
    LengthMismatch {
        /// Which list.
        field: String,
        /// The number of agents.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// An edge names an agent that does not exist.
    #[error("edge {i} measures {j}: agent {agent} is out of range 1..={count}")]
    AgentOutOfRange {
        /// The measuring agent (1-based).
        i: usize,
        /// The measured agent (1-based).
        j: usize,
        /// The offending number.
        agent: usize,
        /// The number of agents.
        count: usize,
    },
    /// An agent measuring itself.
    #[error("agent {agent} measures itself: self-loops are not allowed")]
    SelfLoop {
        /// The agent (1-based).
        agent: usize,
    },
    /// The same edge twice.
    #[error("agent {i} measures agent {j} twice")]
    DuplicateEdge {
        /// The measuring agent (1-based).
        i: usize,
        /// The measured agent (1-based).
        j: usize,
    },
    /// An explicit spacing names an edge the graph does not have, or an edge
    /// of the graph has no spacing.
    #[error("spacing for agent {i} measuring agent {j}: {reason}")]
    SpacingEdge {
        /// The measuring agent (1-based).
        i: usize,
        /// The measured agent (1-based).
        j: usize,
        /// What is wrong.
        reason: String,
    },
    /// Definition 1 fails: no absolute angles `d` reproduce the spacings.
    #[error(
        "the formation is not admissible (Definition 1): around the cycle {} the spacings add up to {mismatch:+.6} rad off a whole number of turns",
        fmt_cycle(.cycle)
    )]
    Inadmissible {
        /// The agents of the inconsistent cycle, in order (1-based); the
        /// cycle closes back to the first.
        cycle: Vec<usize>,
        /// The signed sum of `d_ij` around the cycle, minus the nearest
        /// multiple of `2 pi` (radians).
        mismatch: f64,
    },
    /// The graph has no directed spanning tree.
    #[error(
        "the graph has no directed spanning tree: no agent's measurements reach everyone (from agent {best_root}, agents {} are unreachable)",
        fmt_list(.unreachable)
    )]
    NoSpanningTree {
        /// The agent that reaches the most others (1-based).
        best_root: usize,
        /// The agents it cannot reach (1-based).
        unreachable: Vec<usize>,
    },
    /// An agent starts on the target.
    #[error(
        "agent {agent} starts on the target (distance {distance:e}): its local frame is undefined"
    )]
    AgentOnTarget {
        /// The agent (1-based).
        agent: usize,
        /// Its distance to the target.
        distance: f64,
    },
    /// A waypoint path is unusable.
    #[error("target waypoints: {reason}")]
    Waypoints {
        /// What is wrong.
        reason: String,
    },
    /// The integrator failed (step size underflow, too many steps).
    #[error("the integrator failed at t = {t}: {reason}")]
    Integrator {
        /// When.
        t: f64,
        /// What the integrator reported.
        reason: String,
        /// The work of the call that failed, up to the failure (`None` when
        /// the solver did not say: the `differential-equations` pairs when
        /// they fail on their own), so that a run's solver counts include
        /// it.
        work: Option<crate::engine::integrator::IntegrationStats>,
    },
    /// The barrier's program could not be posed: a row with a NaN or
    /// infinite coefficient or bound (the state it was built from was not
    /// finite, or overflowed). The run ends here rather than drop the row.
    #[error("the barrier's program at t = {t} has a non-finite row: {reason}")]
    Barrier {
        /// When (s).
        t: f64,
        /// Which row, and what in it.
        reason: String,
    },
}

/// Cycles and lists of agents longer than this are shortened in messages.
pub const LONG_LIST: usize = 12;

/// A cycle of agents (agent numbers, 1-based) for a message, closed back to
/// its first agent: in full when it has at most [`LONG_LIST`] agents
/// (`1 -> 2 -> 3 -> 1`), otherwise by its length and its first and last
/// agents (`1 -> 2 -> 3 -> ... -> 49999 -> 50000 -> 1 (50000 agents)`), so that a swarm's ring does not print a line of hundreds of
/// kilobytes.
pub fn fmt_cycle(cycle: &[usize]) -> String {
    if cycle.len() <= LONG_LIST {
        let mut s: Vec<String> = cycle.iter().map(|a| a.to_string()).collect();
        if let Some(first) = cycle.first() {
            s.push(first.to_string());
        }
        return s.join(" -> ");
    }
    let n = cycle.len();
    format!(
        "{} -> {} -> {} -> ... -> {} -> {} -> {} ({n} agents)",
        cycle[0],
        cycle[1],
        cycle[2],
        cycle[n - 2],
        cycle[n - 1],
        cycle[0]
    )
}

/// A list of agents (agent numbers) for a message: in full up to
/// [`LONG_LIST`] entries, otherwise the first and last few and the count
/// (`1, 2, 3, 4, 5, ..., 99999, 100000 (100000 agents)`).
pub fn fmt_list(list: &[usize]) -> String {
    let show = |v: &[usize]| {
        v.iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if list.len() <= LONG_LIST {
        return show(list);
    }
    let n = list.len();
    format!(
        "{}, ..., {} ({n} agents)",
        show(&list[..5]),
        show(&list[n - 2..])
    )
}

/// Refuses a value that is not finite and strictly positive.
pub(crate) fn require_positive(field: &str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SimError::InvalidValue {
            field: field.to_string(),
            value,
            reason: "must be a finite number > 0".to_string(),
        })
    }
}

/// A value as a message shows it: as written for ordinary magnitudes,
/// in exponent form for huge and tiny ones (`1e308`, not 309 digits).
fn shown(v: &f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Refuses a value that is not finite.
pub(crate) fn require_finite(field: &str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SimError::InvalidValue {
            field: field.to_string(),
            value,
            reason: "must be a finite number".to_string(),
        })
    }
}
