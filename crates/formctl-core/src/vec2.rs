//! A plain two-dimensional vector: the only linear algebra the law needs.

use crate::real::{self, Float};
use core::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A vector in the plane, in whatever frame the caller says (global, or an
/// agent's local frame). Units are those of the positions (metres, say) or
/// velocities (metres per second).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec2 {
    /// First component.
    pub x: Float,
    /// Second component.
    pub y: Float,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// A vector from its components.
    #[inline]
    pub const fn new(x: Float, y: Float) -> Self {
        Vec2 { x, y }
    }

    /// Inner product `a . b`.
    #[inline]
    pub fn dot(self, other: Vec2) -> Float {
        self.x * other.x + self.y * other.y
    }

    /// Scalar cross product `a x b = a_x b_y - a_y b_x` (positive when `b` is
    /// counter-clockwise of `a`).
    #[inline]
    pub fn cross(self, other: Vec2) -> Float {
        self.x * other.y - self.y * other.x
    }

    /// Squared Euclidean norm.
    #[inline]
    pub fn norm_squared(self) -> Float {
        self.dot(self)
    }

    /// Euclidean norm `sqrt(x^2 + y^2)`. (Not `hypot`: it is several times
    /// slower, and its protection against overflow matters only beyond
    /// `1e154`, far outside any formation; the simulators stop a run that
    /// runs away long before.)
    #[inline]
    pub fn norm(self) -> Float {
        real::sqrt(self.norm_squared())
    }

    /// The vector turned 90 degrees counter-clockwise.
    #[inline]
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }

    /// Whether both components are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl AddAssign for Vec2 {
    #[inline]
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl Mul<Vec2> for Float {
    type Output = Vec2;
    #[inline]
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2::new(self * v.x, self * v.y)
    }
}

impl Mul<Float> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, s: Float) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}
