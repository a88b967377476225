//! The control law itself: continuous \[control:local\] with \[eq:u_f\], and the
//! zero-order-hold sampled version \[control:local_sd\] with \[eq:u_f_sd\].

use crate::real::{self, Float};
use crate::{CoreError, Gains, Vec2};

/// What agent i measures of the target, in its local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalMeasurement {
    /// `p_0^i`: the target's position relative to the agent, in the agent's
    /// local frame. By construction of the frame it is `(-rho_i, 0)`; a
    /// sensor may report small deviations, and the law uses only its norm.
    pub target: Vec2,
    /// `v_0^i`: the target's velocity in the agent's local frame (the
    /// feed-forward term; zero for a static target).
    pub target_velocity: Vec2,
}

/// The command an agent computed, in its own local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalCommand {
    /// `u_i^i`: the velocity command in the local frame.
    pub velocity: Vec2,
    /// The spacing factor `f_i` used for it.
    pub spacing_factor: Float,
}

/// The spacing factor \[eq:u_f\]
/// `f_i = c + mu sum_{j in N_i} a_ij tanh(alphahat_ij - d_ij)`
/// from `(a_ij, alphahat_ij - d_ij)` pairs, one per neighbour.
///
/// `alphahat_ij` must be the *continuous* angle (see
/// [`crate::ContinuousAngle`]), not the one wrapped into `[0, 2pi)`.
#[inline]
pub fn spacing_factor<I>(gains: &Gains, terms: I) -> Float
where
    I: IntoIterator<Item = (Float, Float)>,
{
    let mut sum = 0.0;
    for (weight, spacing_error) in terms {
        sum += weight * real::tanh(spacing_error);
    }
    gains.c() + gains.mu() * sum
}

/// The command \[control:local\] in agent i's local frame:
///
/// ```text
/// u_i^i = lambda |p_0^i| f_i [ gamma (R_i^2 - |p_0^i|^2) ; mu ] + v_0^i
/// ```
///
/// `radius` is `R_i`, `f` the spacing factor. The first component points away
/// from the target (grow the radius when `|p_0^i| < R_i`), the second is the
/// tangential, counter-clockwise direction. The sampled law \[control:local_sd\]
/// is this same evaluation on the measurements taken at `t = kh`, then held.
#[inline]
pub fn command(gains: &Gains, radius: Float, measurement: &LocalMeasurement, f: Float) -> Vec2 {
    command_sq(gains, radius * radius, measurement, f)
}

/// [`command`] with the squared radius given: `R_i^2` for the paper's law,
/// or the compensated `Rtilde_i^2` of [`compensated_radius_squared`] for the
/// sampled law without the radius bias.
#[inline]
pub fn command_sq(
    gains: &Gains,
    radius_sq: Float,
    measurement: &LocalMeasurement,
    f: Float,
) -> Vec2 {
    let rho_sq = measurement.target.norm_squared();
    let rho = real::sqrt(rho_sq);
    let scale = gains.lambda() * rho * f;
    Vec2::new(
        scale * gains.gamma() * (radius_sq - rho_sq),
        scale * gains.mu(),
    ) + measurement.target_velocity
}

/// The lift of the sampled loop's settled radius,
/// `(1 - sqrt(1 - b^2)) / (h lambda gamma c)` with `b = h lambda mu c`
/// (length^2), computed without cancellation as
/// `b^2 / (1 + sqrt(1 - b^2)) / (h lambda gamma c)`.
///
/// A straight hold of length `h |u|` along the tangent leaves the circle, so
/// the true zero-order-hold loop settles where `rho*^2 = R^2 + lift` (see
/// `formctl-sim`'s analysis). Refused (`None`) when `|b| >= 1` (no relative
/// equilibrium exists), `c <= 0` or `h <= 0`.
pub fn hold_lift(gains: &Gains, period: Float) -> Option<Float> {
    let b = period * gains.lambda() * gains.mu() * gains.c();
    let kappa = period * gains.lambda() * gains.gamma() * gains.c();
    if !(period > 0.0 && period.is_finite() && b.abs() < 1.0) || gains.c() <= 0.0 {
        return None;
    }
    let lift = b * b / (1.0 + real::sqrt(1.0 - b * b)) / kappa;
    lift.is_finite().then_some(lift)
}

/// The compensated squared radius of the sampled law without the radius
/// bias (`controller.compensate_hold = true`):
///
/// ```text
/// Rtilde_i^2 = R_i^2 - (1 - sqrt(1 - b^2)) / (h lambda gamma c),   b = h lambda mu c
/// ```
///
/// An agent knows its gains and its period, so using `Rtilde_i^2` in place
/// of `R_i^2` in the radial term keeps the law local; the hold map's
/// relative equilibrium is then exactly `rho_i = R_i`. Refused when
/// [`hold_lift`] is (`|b| >= 1`, `c <= 0`) or when `Rtilde_i^2 <= 0` (the
/// radius is too small for the period).
pub fn compensated_radius_squared(
    gains: &Gains,
    radius: Float,
    period: Float,
) -> Result<Float, CoreError> {
    let Some(lift) = hold_lift(gains, period) else {
        return Err(CoreError::InvalidGain {
            field: "period",
            value: period,
            reason: "hold compensation needs c > 0 and |h lambda mu c| < 1",
        });
    };
    let r2 = radius * radius - lift;
    if r2 > 0.0 {
        Ok(r2)
    } else {
        Err(CoreError::InvalidGain {
            field: "radius",
            value: radius,
            reason: "hold compensation needs R_i^2 > (1 - sqrt(1 - b^2)) / (h lambda gamma c)",
        })
    }
}

/// Actuator saturation: `v` scaled down to norm `max_speed` when longer,
/// unchanged otherwise (direction kept). The norm is the same in every
/// frame, so an agent may saturate its local command. `max_speed` is in
/// length/s, `> 0`; `f64::INFINITY` means no limit.
#[inline]
pub fn saturate(v: Vec2, max_speed: Float) -> Vec2 {
    let n2 = v.norm_squared();
    if n2 > max_speed * max_speed {
        (max_speed / real::sqrt(n2)) * v
    } else {
        v
    }
}

/// The zero-order hold of the sampled-data law \[control:local_sd\].
///
/// Every agent samples at `t = k h` (`k = 0, 1, 2, ...`), computes its
/// command from the measurements of that instant, and holds it until
/// `k h + h`. Holding means the agent's actuators keep the *same velocity
/// in inertial terms* over the interval (a robot keeps its wheel speeds);
/// the local frame, which follows the ray from the target, is not re-read
/// until the next sample. The sample instants are computed as `k h`, never by
/// accumulating `h`, so they do not drift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldCommand {
    period: Float,
    samples: u64,
    velocity: Vec2,
}

impl HeldCommand {
    /// A hold with sampling period `h` seconds (`> 0`, finite), nothing held
    /// yet.
    pub fn new(period: Float) -> Result<Self, CoreError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(CoreError::InvalidGain {
                field: "period",
                value: period,
                reason: "the sampling period must be a finite number > 0",
            });
        }
        Ok(HeldCommand {
            period,
            samples: 0,
            velocity: Vec2::ZERO,
        })
    }

    /// The sampling period `h` (s).
    pub fn period(&self) -> Float {
        self.period
    }

    /// The instant of the next sample, `k h` with `k` the samples taken so far.
    pub fn next_sample_time(&self) -> Float {
        self.samples as Float * self.period
    }

    /// Whether a new sample is due at time `t` (s).
    pub fn is_due(&self, t: Float) -> bool {
        t >= self.next_sample_time()
    }

    /// Records the command computed at the due sample and holds it.
    pub fn hold(&mut self, velocity: Vec2) {
        self.velocity = velocity;
        self.samples += 1;
    }

    /// The velocity being held.
    pub fn velocity(&self) -> Vec2 {
        self.velocity
    }

    /// How many samples have been taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}
