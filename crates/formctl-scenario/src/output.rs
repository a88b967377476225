//! `[output]`: how `animation.gif` is made, as plain data.
//!
//! The scenario file owns these keys, their defaults and their ranges;
//! `formctl-viz`'s `animation::AnimationSettings` is the same three numbers
//! on the drawing side (`formctl-io` converts, and its tests check that both
//! sides agree on the defaults and ranges).

/// Default frames per second.
pub const DEFAULT_FPS: u32 = 20;
/// Default clip length (s).
pub const DEFAULT_SECONDS: f64 = 15.0;
/// Default size: the longer side of the frame, in pixels.
pub const DEFAULT_SIZE: u32 = 640;
/// Allowed frame rates.
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=50;
/// Allowed clip lengths (s).
pub const SECONDS_RANGE: std::ops::RangeInclusive<f64> = 0.5..=300.0;
/// Allowed sizes (px).
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 160..=2000;

/// The `[output]` table, validated (defaults when it is absent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputSettings {
    /// Frames per second (`output.fps`).
    pub fps: u32,
    /// Length of the clip in seconds (`output.animation_seconds`).
    pub seconds: f64,
    /// The longer side of the frame in pixels (`output.animation_size`).
    pub size: u32,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            fps: DEFAULT_FPS,
            seconds: DEFAULT_SECONDS,
            size: DEFAULT_SIZE,
        }
    }
}
