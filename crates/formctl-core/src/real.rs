//! The float type the law computes in, and its functions from `libm`.
//!
//! `Float` is `f64` in every build but one: the firmware's `f32` build
//! (feature `f32`), which measures what double precision costs on a
//! Cortex-M4F, whose FPU is single precision. Everything in this crate is
//! written once, against `Float`: the `f32` build is the same law, not a
//! copy. The host's crates always get `f64` (they never enable `f32`; a
//! build that does fails to compile them, since they pass `f64`).
//!
//! Each function is `libm`'s of that width, so the bits are the same on
//! every platform in either build.

/// The float type of the law: `f64` (default) or `f32` (feature `f32`).
#[cfg(not(feature = "f32"))]
pub type Float = f64;
/// The float type of the law: `f64` (default) or `f32` (feature `f32`).
#[cfg(feature = "f32")]
pub type Float = f32;

/// `pi` in [`Float`].
#[cfg(not(feature = "f32"))]
pub const PI: Float = core::f64::consts::PI;
/// `pi` in [`Float`].
#[cfg(feature = "f32")]
pub const PI: Float = core::f32::consts::PI;

/// `2 pi` in [`Float`].
#[cfg(not(feature = "f32"))]
pub const TAU: Float = core::f64::consts::TAU;
/// `2 pi` in [`Float`].
#[cfg(feature = "f32")]
pub const TAU: Float = core::f32::consts::TAU;

/// The bits of the float width: 64 or 32.
pub const FLOAT_BITS: u8 = (core::mem::size_of::<Float>() * 8) as u8;

macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident => $d:ident, $s:ident;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: Float) -> Float {
            #[cfg(not(feature = "f32"))]
            return libm::$d(x);
            #[cfg(feature = "f32")]
            return libm::$s(x);
        }
    )*};
}

macro_rules! binary {
    ($($(#[$doc:meta])* $name:ident => $d:ident, $s:ident;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(a: Float, b: Float) -> Float {
            #[cfg(not(feature = "f32"))]
            return libm::$d(a, b);
            #[cfg(feature = "f32")]
            return libm::$s(a, b);
        }
    )*};
}

unary! {
    /// The square root.
    sqrt => sqrt, sqrtf;
    /// The hyperbolic tangent.
    tanh => tanh, tanhf;
    /// The largest whole number `<= x`.
    floor => floor, floorf;
    /// The sine (radians).
    sin => sin, sinf;
    /// The cosine (radians).
    cos => cos, cosf;
}

binary! {
    /// `atan2(y, x)`: the angle of `(x, y)` in `(-pi, pi]`.
    atan2 => atan2, atan2f;
    /// `|a|` with the sign of `b`.
    copysign => copysign, copysignf;
}

/// `(sin x, cos x)` together.
#[inline]
pub fn sincos(x: Float) -> (Float, Float) {
    #[cfg(not(feature = "f32"))]
    return libm::sincos(x);
    #[cfg(feature = "f32")]
    return libm::sincosf(x);
}
