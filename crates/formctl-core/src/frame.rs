//! Agent i's local frame and the rotation `Phi(alpha_i)` \[def:rotateM\].
//!
//! The frame is fixed on agent i: origin at the agent, x-axis along the ray
//! from the target through the agent (pointing *away* from the target), y-axis
//! 90 degrees counter-clockwise of it. `alpha_i` is the global angle of
//! `p_i - p_0`, and
//!
//! ```text
//! Phi(alpha) = [  cos(alpha)  sin(alpha) ]
//!              [ -sin(alpha)  cos(alpha) ]
//! ```
//!
//! maps a global vector to its local components: `v^i = Phi(alpha_i) v`. In
//! particular `p_0^i = Phi(alpha_i) (p_0 - p_i) = (-rho_i, 0)`.
//!
//! An agent never builds its frame from global quantities: its sensors report
//! in it. The simulator does build it, to produce what the sensors would report
//! and to turn the agent's command back into a global velocity, as the agent's
//! own actuators would.

use crate::real::{self, Float};
use crate::{CoreError, Vec2};

/// The rotation between the global frame and one agent's local frame, stored
/// as `(cos alpha_i, sin alpha_i)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    cos: Float,
    sin: Float,
}

impl LocalFrame {
    /// The frame whose x-axis has global angle `alpha` (radians).
    pub fn from_angle(alpha: Float) -> Self {
        let (sin, cos) = real::sincos(alpha);
        LocalFrame { cos, sin }
    }

    /// The frame whose x-axis has direction `(cos, sin)` (a unit vector,
    /// as [`LocalFrame::cos`] and [`LocalFrame::sin`] give it): the same
    /// frame on another machine, bit for bit.
    pub const fn from_cos_sin(cos: Float, sin: Float) -> Self {
        LocalFrame { cos, sin }
    }

    /// The frame of an agent at global position `agent` around a target at
    /// global position `target`. Refused when the two coincide (or are not
    /// finite), since the x-axis is then undefined.
    pub fn of_agent(agent: Vec2, target: Vec2) -> Result<Self, CoreError> {
        let r = agent - target;
        if !r.is_finite() {
            return Err(CoreError::NonFinite { field: "position" });
        }
        let rho = r.norm();
        if rho == 0.0 || !rho.is_finite() {
            return Err(CoreError::AgentOnTarget { distance: rho });
        }
        Ok(LocalFrame {
            cos: r.x / rho,
            sin: r.y / rho,
        })
    }

    /// `cos(alpha_i)`.
    pub fn cos(&self) -> Float {
        self.cos
    }

    /// `sin(alpha_i)`.
    pub fn sin(&self) -> Float {
        self.sin
    }

    /// The global angle `alpha_i` of the frame's x-axis, in `(-pi, pi]`.
    pub fn angle(&self) -> Float {
        real::atan2(self.sin, self.cos)
    }

    /// `Phi(alpha_i) v`: a global vector in local components.
    #[inline]
    pub fn to_local(&self, v: Vec2) -> Vec2 {
        Vec2::new(
            self.cos * v.x + self.sin * v.y,
            -self.sin * v.x + self.cos * v.y,
        )
    }

    /// `Phi(alpha_i)^-1 v = Phi(alpha_i)^T v`: local components back to global.
    #[inline]
    pub fn to_global(&self, v: Vec2) -> Vec2 {
        Vec2::new(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
        )
    }

    /// What an agent at global `agent` measures of a point at global `point`:
    /// `Phi(alpha_i) (point - agent)`.
    #[inline]
    pub fn measure_point(&self, agent: Vec2, point: Vec2) -> Vec2 {
        self.to_local(point - agent)
    }
}
