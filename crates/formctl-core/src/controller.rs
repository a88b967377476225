//! One agent's whole controller, as a robot would run it: its configuration
//! and tracker storage are borrowed from the caller, nothing is allocated.

use crate::real::Float;
use crate::{
    AngleError, ContinuousAngle, CoreError, Gains, Vec2, alphahat,
    law::{self, LocalCommand, LocalMeasurement},
};

/// What agent i knows of one neighbour j it measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourSpec {
    /// `a_ij > 0`, the weight of the edge "i measures j".
    pub weight: Float,
    /// `d_ij` in `[0, 2pi)`, the desired counter-clockwise angle from agent i
    /// to agent j around the target (radians).
    pub spacing: Float,
}

/// Agent i's controller: gains, its desired radius `R_i`, its neighbours'
/// `(a_ij, d_ij)` and one [`ContinuousAngle`] per neighbour, all in storage
/// owned by the caller.
///
/// Each call to [`AgentController::command`] takes the agent's local
/// measurements (`p_0^i`, `v_0^i`, and `p_j^i` for each neighbour in the
/// order of the specs) and returns `u_i^i`. The first call starts every
/// `alphahat_ij` in `[0, 2pi)`; later calls unwrap against the previous
/// value, so the agent must call often enough that no neighbour moves by
/// `pi` or more around the target between calls.
#[derive(Debug)]
pub struct AgentController<'a> {
    gains: Gains,
    radius: Float,
    radius_sq: Float,
    angle_error: AngleError,
    max_speed: Float,
    neighbours: &'a [NeighbourSpec],
    angles: &'a mut [ContinuousAngle],
    started: bool,
}

impl<'a> AgentController<'a> {
    /// Builds the controller. `radius` is `R_i > 0`; `angles` must have one
    /// slot per neighbour (its contents are overwritten at the first call).
    pub fn new(
        gains: Gains,
        radius: Float,
        neighbours: &'a [NeighbourSpec],
        angles: &'a mut [ContinuousAngle],
    ) -> Result<Self, CoreError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(CoreError::InvalidGain {
                field: "radius",
                value: radius,
                reason: "the desired distance R_i must be a finite number > 0",
            });
        }
        if angles.len() != neighbours.len() {
            return Err(CoreError::LengthMismatch {
                field: "angles",
                expected: neighbours.len(),
                found: angles.len(),
            });
        }
        for n in neighbours {
            if !(n.weight.is_finite() && n.weight > 0.0) {
                return Err(CoreError::InvalidGain {
                    field: "weight",
                    value: n.weight,
                    reason: "a_ij must be a finite number > 0",
                });
            }
            if !(n.spacing.is_finite() && (0.0..crate::TWO_PI).contains(&n.spacing)) {
                return Err(CoreError::InvalidGain {
                    field: "spacing",
                    value: n.spacing,
                    reason: "d_ij must lie in [0, 2pi)",
                });
            }
        }
        Ok(AgentController {
            gains,
            radius,
            radius_sq: radius * radius,
            angle_error: AngleError::Continuous,
            max_speed: Float::INFINITY,
            neighbours,
            angles,
            started: false,
        })
    }

    /// Forms the spacing errors the given way (default: the paper's
    /// [`AngleError::Continuous`]).
    pub fn with_angle_error(mut self, mode: AngleError) -> Self {
        self.angle_error = mode;
        self
    }

    /// Uses the compensated radius of [`law::compensated_radius_squared`]
    /// for sampling period `period` (s), so that the sampled loop settles
    /// at `R_i` itself. Refused when no such radius exists.
    pub fn with_hold_compensation(mut self, period: Float) -> Result<Self, CoreError> {
        self.radius_sq = law::compensated_radius_squared(&self.gains, self.radius, period)?;
        Ok(self)
    }

    /// Saturates the command (feed-forward included) at `max_speed`
    /// (length/s, `> 0`, finite).
    pub fn with_max_speed(mut self, max_speed: Float) -> Result<Self, CoreError> {
        if !(max_speed.is_finite() && max_speed > 0.0) {
            return Err(CoreError::InvalidGain {
                field: "max_speed",
                value: max_speed,
                reason: "the speed limit must be a finite number > 0",
            });
        }
        self.max_speed = max_speed;
        Ok(self)
    }

    /// Continues from trackers an earlier controller on the same storage
    /// has started: the next call unwraps against their values instead of
    /// starting them (firmware that rebuilds its controller every cycle).
    pub fn resume(mut self) -> Self {
        self.started = true;
        self
    }

    /// The squared radius the radial term uses: `R_i^2`, or `Rtilde_i^2`
    /// with hold compensation.
    pub fn radius_squared(&self) -> Float {
        self.radius_sq
    }

    /// The continuous `alphahat_ij` of each neighbour after the last call.
    pub fn alphahat(&self) -> &[ContinuousAngle] {
        self.angles
    }

    /// Computes `u_i^i` from this instant's local measurements.
    pub fn command(
        &mut self,
        measurement: &LocalMeasurement,
        neighbour_positions: &[Vec2],
    ) -> Result<LocalCommand, CoreError> {
        if neighbour_positions.len() != self.neighbours.len() {
            return Err(CoreError::LengthMismatch {
                field: "neighbour_positions",
                expected: self.neighbours.len(),
                found: neighbour_positions.len(),
            });
        }
        if !measurement.target.is_finite() || !measurement.target_velocity.is_finite() {
            return Err(CoreError::NonFinite {
                field: "measurement",
            });
        }
        if neighbour_positions.iter().any(|p| !p.is_finite()) {
            return Err(CoreError::NonFinite {
                field: "neighbour_positions",
            });
        }
        let rho = measurement.target.norm();
        if rho == 0.0 {
            return Err(CoreError::AgentOnTarget { distance: rho });
        }
        let mode = self.angle_error;
        let started = self.started;
        let f = law::spacing_factor(
            &self.gains,
            self.angles
                .iter_mut()
                .zip(neighbour_positions)
                .zip(self.neighbours)
                .map(|((slot, p), n)| {
                    let raw = alphahat(measurement.target, *p);
                    if started {
                        slot.update(raw);
                    } else {
                        *slot = ContinuousAngle::start(raw);
                    }
                    (n.weight, mode.from_reading(raw, slot.value(), n.spacing))
                }),
        );
        self.started = true;
        let velocity = law::command_sq(&self.gains, self.radius_sq, measurement, f);
        Ok(LocalCommand {
            velocity: law::saturate(velocity, self.max_speed),
            spacing_factor: f,
        })
    }
}
