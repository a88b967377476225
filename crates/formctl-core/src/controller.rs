//! One agent's whole controller, as a robot would run it: its configuration
//! and tracker storage are borrowed from the caller, nothing is allocated.

use crate::{
    ContinuousAngle, CoreError, Gains, Vec2, alphahat,
    law::{self, LocalCommand, LocalMeasurement},
};

/// What agent i knows of one neighbour j it measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourSpec {
    /// `a_ij > 0`, the weight of the edge "i measures j".
    pub weight: f64,
    /// `d_ij` in `[0, 2pi)`, the desired counter-clockwise angle from agent i
    /// to agent j around the target (radians).
    pub spacing: f64,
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
    radius: f64,
    neighbours: &'a [NeighbourSpec],
    angles: &'a mut [ContinuousAngle],
    started: bool,
}

impl<'a> AgentController<'a> {
    /// Builds the controller. `radius` is `R_i > 0`; `angles` must have one
    /// slot per neighbour (its contents are overwritten at the first call).
    pub fn new(
        gains: Gains,
        radius: f64,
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
            neighbours,
            angles,
            started: false,
        })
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
        for (slot, p) in self.angles.iter_mut().zip(neighbour_positions) {
            let raw = alphahat(measurement.target, *p);
            if self.started {
                slot.update(raw);
            } else {
                *slot = ContinuousAngle::start(raw);
            }
        }
        self.started = true;
        let f = law::spacing_factor(
            &self.gains,
            self.neighbours
                .iter()
                .zip(self.angles.iter())
                .map(|(n, a)| (n.weight, a.value() - n.spacing)),
        );
        Ok(LocalCommand {
            velocity: law::command(&self.gains, self.radius, measurement, f),
            spacing_factor: f,
        })
    }
}
