//! Angles: `alphahat_ij` from local measurements, wrapping, and the tracker
//! that keeps `alphahat_ij(t)` continuous in time.

use crate::real::PI;
use crate::real::{self, Float};
use crate::{TWO_PI, Vec2};

/// `x` reduced to `[0, 2pi)`.
///
/// Exact for the common cases: values already in range are returned
/// unchanged, and the result is never `2pi` itself (a value that rounds up to
/// `2pi` is returned as `0`).
#[inline]
pub fn wrap_to_two_pi(x: Float) -> Float {
    if (0.0..TWO_PI).contains(&x) {
        return x;
    }
    let r = x - TWO_PI * real::floor(x / TWO_PI);
    if (0.0..TWO_PI).contains(&r) { r } else { 0.0 }
}

/// `x` reduced to `(-pi, pi]`.
#[inline]
pub fn wrap_to_pi(x: Float) -> Float {
    if x > -PI && x <= PI {
        return x;
    }
    let r = wrap_to_two_pi(x + PI) - PI;
    if r == -PI { PI } else { r }
}

/// `x` reduced to `[-pi, pi)`: the shortest signed angle, with the half
/// turn counted as `-pi` (the convention of the `"shortest"` angle error).
#[inline]
pub fn wrap_shortest(x: Float) -> Float {
    if (-PI..PI).contains(&x) {
        return x;
    }
    let r = wrap_to_two_pi(x + PI) - PI;
    if r < PI { r } else { -PI }
}

/// How agent i forms its spacing error `e_ij` from `alphahat_ij` and the
/// desired `d_ij` (scenario key `controller.angle_error`).
///
/// The paper's law is `f_i = c + mu sum_j a_ij tanh(e_ij)`; the paper takes
/// `e_ij = alphahat_ij - d_ij` with `alphahat_ij` *continuous in time*. The
/// other two are what implementations do instead, and they behave
/// differently: the sum of continuous `alphahat` around a cycle of the graph
/// never changes, so the paper's law cannot reach a formation whose cycles
/// need another winding; the other two can change it, at the price of a
/// law that is discontinuous where the error jumps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum AngleError {
    /// The paper: `e = alphahat - d` with `alphahat` continuous in time
    /// (any real number).
    #[default]
    Continuous,
    /// The reading as measured, in `[0, 2pi)`, without unwrapping:
    /// `e = alphahat mod 2pi - d`, in `(-2pi, 2pi)`. What a naive
    /// implementation on a robot computes. Jumps by `2pi` when agent j
    /// crosses the ray target->i.
    Wrapped,
    /// The shortest signed angle to the desired spacing,
    /// `e = (alphahat - d)` reduced to `[-pi, pi)`. Jumps by `2pi` when the
    /// error crosses a half turn.
    Shortest,
}

impl AngleError {
    /// Every mode with its scenario name.
    pub const ALL: [(AngleError, &'static str); 3] = [
        (AngleError::Continuous, "continuous"),
        (AngleError::Wrapped, "wrapped"),
        (AngleError::Shortest, "shortest"),
    ];

    /// The scenario name: `"continuous"`, `"wrapped"` or `"shortest"`.
    pub fn name(self) -> &'static str {
        match self {
            AngleError::Continuous => "continuous",
            AngleError::Wrapped => "wrapped",
            AngleError::Shortest => "shortest",
        }
    }

    /// The mode of a scenario name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(m, _)| *m)
    }

    /// The spacing error from the continuous `alphahat_ij` (radians) and
    /// `d_ij`. For `Wrapped` the reading is `alphahat` reduced to
    /// `[0, 2pi)`; an agent that has its raw reading at hand should use
    /// [`AngleError::from_reading`] instead (the two differ only by the
    /// rounding of the reduction).
    #[inline]
    pub fn error(self, continuous: Float, spacing: Float) -> Float {
        match self {
            AngleError::Continuous => continuous - spacing,
            AngleError::Wrapped => wrap_to_two_pi(continuous) - spacing,
            AngleError::Shortest => wrap_shortest(continuous - spacing),
        }
    }

    /// The spacing error from both readings an agent has: `raw` in
    /// `[0, 2pi)` as measured now, `continuous` its tracked value.
    #[inline]
    pub fn from_reading(self, raw: Float, continuous: Float, spacing: Float) -> Float {
        match self {
            AngleError::Continuous => continuous - spacing,
            AngleError::Wrapped => raw - spacing,
            AngleError::Shortest => wrap_shortest(raw - spacing),
        }
    }

    /// Whether the error is a continuous function of the continuous
    /// `alphahat` (only the paper's mode is).
    pub fn is_continuous(self) -> bool {
        self == AngleError::Continuous
    }

    /// The branch of the error: the whole number of turns `m` such that
    /// `error(alphahat, d) = alphahat - d - 2 pi m` (0 for `Continuous`;
    /// `floor(alphahat / 2pi)` for `Wrapped`; `floor((alphahat - d + pi) /
    /// 2pi)` for `Shortest`). An integrator holds `m` fixed over a step, so
    /// the law is smooth within it, and locates where `m` changes.
    #[inline]
    pub fn branch(self, continuous: Float, spacing: Float) -> Float {
        match self {
            AngleError::Continuous => 0.0,
            AngleError::Wrapped => real::floor(continuous / TWO_PI),
            AngleError::Shortest => real::floor((continuous - spacing + PI) / TWO_PI),
        }
    }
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
pub fn alphahat(target: Vec2, neighbour: Vec2) -> Float {
    let u = -target;
    let w = neighbour - target;
    wrap_to_two_pi(real::atan2(u.cross(w), u.dot(w)))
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
    value: Float,
}

impl ContinuousAngle {
    /// Starts the tracker from a first raw reading, reduced to `[0, 2pi)`.
    pub fn start(raw: Float) -> Self {
        ContinuousAngle {
            value: wrap_to_two_pi(raw),
        }
    }

    /// The current continuous value (radians, any real number).
    pub fn value(&self) -> Float {
        self.value
    }

    /// The whole turns the continuous value has moved from `[0, 2pi)`:
    /// `floor(value / 2pi)`.
    pub fn turns(&self) -> i64 {
        real::floor(self.value / TWO_PI) as i64
    }

    /// Takes a new raw reading and returns the continuous value: the branch
    /// `raw + 2 pi n` nearest the previous value.
    #[inline]
    pub fn update(&mut self, raw: Float) -> Float {
        self.value = Self::track_near(raw, self.value);
        self.value
    }

    /// The branch `raw + 2 pi n` nearest `reference`: `reference +
    /// wrap_to_pi(raw - reference)`.
    #[inline]
    pub fn track_near(raw: Float, reference: Float) -> Float {
        reference + wrap_to_pi(raw - reference)
    }
}
