//! `[output]`: the animation's frame rate, length and size.

use super::{Errs, show};
use crate::output::{FPS_RANGE, OutputSettings, SECONDS_RANGE, SIZE_RANGE};
use crate::scenario::raw::RawOutput;

/// `[output]`: every key optional, each checked against its range.
pub(super) fn output(e: &mut Errs, raw: Option<&RawOutput>) -> Option<OutputSettings> {
    let d = OutputSettings::default();
    let Some(o) = raw else { return Some(d) };
    let whole = |e: &mut Errs,
                 field: &str,
                 v: Option<i64>,
                 range: std::ops::RangeInclusive<u32>,
                 unit: &str,
                 default: u32| match v {
        None => Some(default),
        Some(v) => match u32::try_from(v) {
            Ok(u) if range.contains(&u) => Some(u),
            _ => {
                e.push(
                    field,
                    format!(
                        "must be a whole number in {}..={}{unit}, got {v}",
                        range.start(),
                        range.end()
                    ),
                );
                None
            }
        },
    };
    let fps = whole(e, "output.fps", o.fps, FPS_RANGE, "", d.fps);
    let size = whole(
        e,
        "output.animation_size",
        o.animation_size,
        SIZE_RANGE,
        " px",
        d.size,
    );
    let seconds = match o.animation_seconds {
        None => Some(d.seconds),
        Some(v) => {
            let range = SECONDS_RANGE;
            if v.is_finite() && range.contains(&v) {
                Some(v)
            } else {
                e.push(
                    "output.animation_seconds",
                    format!(
                        "must be a number of seconds in {:?}..={:?}, got {}",
                        range.start(),
                        range.end(),
                        show(v)
                    ),
                );
                None
            }
        }
    };
    Some(OutputSettings {
        fps: fps?,
        seconds: seconds?,
        size: size?,
    })
}
