//! The one error type of the core crate.

use crate::real::Float;

/// What the core refuses, with the offending field and value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A gain is out of its admissible range.
    #[error("gain `{field}` = {value} is invalid: {reason}")]
    InvalidGain {
        /// Which gain (`lambda`, `gamma`, `mu`, `c`).
        field: &'static str,
        /// The value given.
        value: Float,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The agent sits on the target: its local frame (whose x-axis is the ray
    /// from the target through the agent) is undefined.
    #[error("agent is on the target (distance {distance}): its local frame is undefined")]
    AgentOnTarget {
        /// The distance between agent and target.
        distance: Float,
    },
    /// A measurement or parameter handed to the law is NaN or infinite.
    #[error("`{field}` is not finite")]
    NonFinite {
        /// Which input.
        field: &'static str,
    },
    /// The caller's slices disagree in length.
    #[error("`{field}` has length {found}, expected {expected}")]
    LengthMismatch {
        /// Which slice.
        field: &'static str,
        /// The length expected.
        expected: usize,
        /// The length given.
        found: usize,
    },
}
