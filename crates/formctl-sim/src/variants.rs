//! Beyond the paper's law: how the spacing error is formed, a sampled law
//! without the radius bias, actuator saturation — and (in later fields)
//! what real robots add.
//!
//! A [`Variants`] travels with a simulation; its default is the paper's law
//! exactly, and every engine gives bit-identical results for a default
//! `Variants` and for a simulation built without one.

use crate::config::Mode;
use crate::error::SimError;
use crate::problem::Problem;
pub use formctl_core::AngleError;
use formctl_core::law;

/// The law's variants, as the scenario's `[controller]` keys give them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LawVariant {
    /// `controller.angle_error`: how `e_ij` is formed from `alphahat_ij`.
    pub angle_error: AngleError,
    /// `controller.compensate_hold`: in sampled mode, every agent uses
    /// `Rtilde_i^2 = R_i^2 - (1 - sqrt(1 - b^2)) / (h lambda gamma c)` in
    /// place of `R_i^2`, so that the hold map settles at `R_i` itself.
    /// Ignored (with a warning from the scenario layer) in continuous mode.
    pub compensate_hold: bool,
    /// `controller.max_speed`: the norm of every agent's commanded velocity
    /// (feed-forward included) is clipped to this (length/s); `None` for no
    /// limit.
    pub max_speed: Option<f64>,
}

impl LawVariant {
    /// Whether this is the paper's law.
    pub fn is_paper(&self) -> bool {
        *self == LawVariant::default()
    }

    /// Checks the variant against the problem and the mode: a finite
    /// positive `max_speed`; for `compensate_hold` in sampled mode,
    /// `|h lambda mu c| < 1`, `c > 0` and every `Rtilde_i^2 > 0`.
    pub fn validate(&self, problem: &Problem, mode: &Mode) -> Result<(), SimError> {
        if let Some(v) = self.max_speed
            && !(v.is_finite() && v > 0.0)
        {
            return Err(SimError::InvalidValue {
                field: "controller.max_speed".into(),
                value: v,
                reason: "the speed limit must be a finite number > 0".into(),
            });
        }
        if self.compensate_hold
            && let Mode::Sampled { period } = mode
        {
            self.compensated_radii_squared(problem, *period)?;
        }
        Ok(())
    }

    /// The squared radii the radial term uses in sampled mode with period
    /// `period`: `R_i^2`, or `Rtilde_i^2` with compensation.
    pub fn radii_squared(&self, problem: &Problem, mode: &Mode) -> Result<Vec<f64>, SimError> {
        match mode {
            Mode::Sampled { period } if self.compensate_hold => {
                self.compensated_radii_squared(problem, *period)
            }
            _ => Ok(problem.formation().radii().iter().map(|r| r * r).collect()),
        }
    }

    fn compensated_radii_squared(
        &self,
        problem: &Problem,
        period: f64,
    ) -> Result<Vec<f64>, SimError> {
        let g = problem.gains();
        let b = period * g.lambda() * g.mu() * g.c();
        if law::hold_lift(g, period).is_none() {
            return Err(SimError::InvalidValue {
                field: "controller.compensate_hold".into(),
                value: b,
                reason: format!(
                    "the compensated hold needs c > 0 and |b| = |h lambda mu c| < 1 (simulation.period, controller.lambda, controller.mu, controller.c); here b = {b}"
                ),
            });
        }
        problem
            .formation()
            .radii()
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                law::compensated_radius_squared(g, r, period).map_err(|_| SimError::InvalidValue {
                    field: "controller.compensate_hold".into(),
                    value: r,
                    reason: format!(
                        "agent {}'s compensated radius Rtilde^2 = R^2 - (1 - sqrt(1 - b^2)) / (h lambda gamma c) is not positive (R = {r}, lift {}): the radius is too small for simulation.period",
                        i + 1,
                        law::hold_lift(g, period).unwrap_or(f64::NAN)
                    ),
                })
            })
            .collect()
    }
}

/// Everything a simulation may add to the paper's setting.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Variants {
    /// The law's variants.
    pub law: LawVariant,
}

impl Variants {
    /// Whether this is the paper's setting exactly.
    pub fn is_paper(&self) -> bool {
        self.law.is_paper()
    }
}
