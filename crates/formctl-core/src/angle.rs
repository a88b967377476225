//! Angles: `alphahat_ij` from local measurements, wrapping, and the tracker
//! that keeps `alphahat_ij(t)` continuous in time.

use crate::{TWO_PI, Vec2};
use core::f64::consts::PI;

/// `x` reduced to `[0, 2pi)`.
///
/// Exact for the common cases: values already in range are returned
/// unchanged, and the result is never `2pi` itself (a value that rounds up to
/// `2pi` is returned as `0`).
#[inline]
pub fn wrap_to_two_pi(x: f64) -> f64 {
    if (0.0..TWO_PI).contains(&x) {
        return x;
    }
    let r = x - TWO_PI * libm::floor(x / TWO_PI);
    if (0.0..TWO_PI).contains(&r) { r } else { 0.0 }
}

/// `x` reduced to `(-pi, pi]`.
#[inline]
pub fn wrap_to_pi(x: f64) -> f64 {
    if x > -PI && x <= PI {
        return x;
    }
    let r = wrap_to_two_pi(x + PI) - PI;
    if r == -PI { PI } else { r }
}

/// `alphahat_ij` in `[0, 2pi)`: the counter-clockwise angle from the ray
/// target->i to the ray target->j, from agent i's local measurements only
/// (Sec. II-A of the paper):
///
/// ```text
/// u = -p_0^i            (target -> agent i)
/// w = p_j^i - p_0^i     (target -> agent j)
/// alphahat_ij = atan2(u x w, u . w)   taken in [0, 2pi)
/// ```
///
/// This is the paper's rule (the inner-product angle when `u x w >= 0`, and
/// `2pi` minus it otherwise) in one `atan2`, which is accurate for all angles
/// (the `acos` of a normalised inner product loses half the digits near 0 and
/// `pi`). `target` is `p_0^i`, `neighbour` is `p_j^i`. When agent j sits on
/// the target the angle is undefined and `atan2(0, 0) = 0` is returned.
#[inline]
pub fn alphahat(target: Vec2, neighbour: Vec2) -> f64 {
    let u = -target;
    let w = neighbour - target;
    wrap_to_two_pi(libm::atan2(u.cross(w), u.dot(w)))
}

/// An angle kept continuous in time.
///
/// The paper requires `alphahat_ij(t)` to start in `[0, 2pi)` and then vary
/// continuously: it is *not* re-wrapped into `[0, 2pi)` when agent j passes
/// the ray target->i. Each new raw reading (in `[0, 2pi)`, from [`alphahat`])
/// is moved by the whole number of turns that brings it closest to the
/// previous value. This is exact as long as the true angle moves by less
/// than `pi` between two readings; the caller is responsible for reading
/// often enough (the simulator's continuous engine supplies an exact
/// reference instead, see [`ContinuousAngle::track_near`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousAngle {
    value: f64,
}

impl ContinuousAngle {
    /// Starts the tracker from a first raw reading, reduced to `[0, 2pi)`.
    pub fn start(raw: f64) -> Self {
        ContinuousAngle {
            value: wrap_to_two_pi(raw),
        }
    }

    /// The current continuous value (radians, any real number).
    pub fn value(&self) -> f64 {
        self.value
    }

    /// The whole turns the continuous value has moved from `[0, 2pi)`:
    /// `floor(value / 2pi)`.
    pub fn turns(&self) -> i64 {
        libm::floor(self.value / TWO_PI) as i64
    }

    /// Takes a new raw reading and returns the continuous value: the branch
    /// `raw + 2 pi n` nearest the previous value.
    #[inline]
    pub fn update(&mut self, raw: f64) -> f64 {
        self.value = Self::track_near(raw, self.value);
        self.value
    }

    /// The branch `raw + 2 pi n` nearest `reference`: `reference +
    /// wrap_to_pi(raw - reference)`.
    #[inline]
    pub fn track_near(raw: f64, reference: f64) -> f64 {
        reference + wrap_to_pi(raw - reference)
    }
}
