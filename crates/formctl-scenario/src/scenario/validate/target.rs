//! `[target]`: how the target moves (`target.motion` and the keys each
//! motion uses).

use formctl_core::Vec2;
use formctl_sim::{Target, TargetMotion};

use super::{Errs, sim_field};
use crate::scenario::raw::RawTarget;

/// The target motions of `target.motion`: `(name, required keys, optional
/// keys)`.
pub const MOTIONS: [(&str, &[&str], &[&str]); 5] = [
    ("static", &[], &["start"]),
    ("linear", &["velocity"], &["start"]),
    ("sine", &["speed", "amplitude", "omega"], &["start"]),
    ("circle", &["center", "radius", "omega"], &["phase"]),
    ("waypoints", &["points", "speed"], &[]),
];

/// The keys a motion uses: every motion's required and optional keys, and
/// `motion` itself.
pub(in crate::scenario) fn motion_keys(motion: &str) -> Option<Vec<&'static str>> {
    MOTIONS
        .iter()
        .find(|(n, _, _)| *n == motion)
        .map(|(_, r, o)| {
            let mut keys = vec!["motion"];
            keys.extend_from_slice(r);
            keys.extend_from_slice(o);
            keys
        })
}

/// `[target]`: a motion with exactly the keys it uses, checked.
pub(super) fn target(e: &mut Errs, raw: Option<&RawTarget>) -> Option<Target> {
    let Some(t) = raw else {
        e.push(
            "target",
            "missing table [target] with motion and its parameters",
        );
        return None;
    };
    let known: Vec<&str> = MOTIONS.iter().map(|(n, _, _)| *n).collect();
    let Some(motion) = &t.motion else {
        e.push(
            "target.motion",
            format!("missing: one of {}", known.join(", ")),
        );
        return None;
    };
    let Some((_, required, optional)) = MOTIONS.iter().find(|(n, _, _)| n == motion) else {
        e.push(
            "target.motion",
            format!(
                "unknown motion `{motion}`: known motions are {}",
                known.join(", ")
            ),
        );
        return None;
    };
    let ok = keys_fit(e, t, motion, required, optional);
    let motion = motion_of(e, t, motion)?;
    if !ok {
        return None;
    }
    match Target::new(motion) {
        Ok(t) => Some(t),
        Err(err) => {
            e.push(sim_field(&err, "target"), err.to_string());
            None
        }
    }
}

/// Whether `t` gives every key `motion` requires and none it does not use
/// (each wrong key reported).
fn keys_fit(
    e: &mut Errs,
    t: &RawTarget,
    motion: &str,
    required: &[&str],
    optional: &[&str],
) -> bool {
    let present: [(&str, bool); 9] = [
        ("start", t.start.is_some()),
        ("velocity", t.velocity.is_some()),
        ("speed", t.speed.is_some()),
        ("amplitude", t.amplitude.is_some()),
        ("omega", t.omega.is_some()),
        ("center", t.center.is_some()),
        ("radius", t.radius.is_some()),
        ("phase", t.phase.is_some()),
        ("points", t.points.is_some()),
    ];
    let mut ok = true;
    for (key, is) in present {
        if is && !required.contains(&key) && !optional.contains(&key) {
            let hint = match (motion, key) {
                ("circle", "start") => {
                    " (a circling target starts at center + radius (cos phase, sin phase))"
                }
                ("waypoints", "start") => " (the first waypoint is the start)",
                _ => "",
            };
            e.push(
                format!("target.{key}"),
                format!("not used by motion `{motion}`{hint}"),
            );
            ok = false;
        }
        if !is && required.contains(&key) {
            e.push(
                format!("target.{key}"),
                format!("missing: motion `{motion}` needs {key}"),
            );
            ok = false;
        }
    }
    ok
}

/// The motion `motion` (a known name) of `t`'s keys, each checked.
fn motion_of(e: &mut Errs, t: &RawTarget, motion: &str) -> Option<TargetMotion> {
    let start = match &t.start {
        None => Some(Vec2::ZERO),
        Some(s) => e.point("target.start", s),
    };
    match motion {
        "static" => Some(TargetMotion::Static { start: start? }),
        "linear" => {
            let velocity = t
                .velocity
                .as_ref()
                .and_then(|v| e.point("target.velocity", v));
            Some(TargetMotion::Linear {
                start: start?,
                velocity: velocity?,
            })
        }
        "sine" => {
            let speed = t.speed.and_then(|v| e.finite("target.speed", v));
            let amplitude = t.amplitude.and_then(|v| e.finite("target.amplitude", v));
            let omega = t.omega.and_then(|v| e.finite("target.omega", v));
            Some(TargetMotion::Sine {
                start: start?,
                speed: speed?,
                amplitude: amplitude?,
                omega: omega?,
            })
        }
        "circle" => {
            let center = t.center.as_ref().and_then(|v| e.point("target.center", v));
            let radius = t.radius.and_then(|v| e.positive("target.radius", v));
            let omega = t.omega.and_then(|v| e.finite("target.omega", v));
            let phase = match t.phase {
                None => Some(0.0),
                Some(p) => e.finite("target.phase", p),
            };
            Some(TargetMotion::Circle {
                center: center?,
                radius: radius?,
                omega: omega?,
                phase: phase?,
            })
        }
        _ => {
            // waypoints
            let speed = t.speed.and_then(|v| e.positive("target.speed", v));
            let points = t.points.as_ref().and_then(|p| waypoints(e, p));
            Some(TargetMotion::Waypoints {
                points: points?,
                speed: speed?,
            })
        }
    }
}

/// `target.points`: a path of at least two waypoints, consecutive ones
/// distinct.
fn waypoints(e: &mut Errs, p: &[Vec<f64>]) -> Option<Vec<Vec2>> {
    if p.len() < 2 {
        e.push(
            "target.points",
            format!("a path needs at least 2 waypoints, got {}", p.len()),
        );
        return None;
    }
    let pts = e.points("target.points", p)?;
    let mut good = true;
    for k in 1..pts.len() {
        if pts[k] == pts[k - 1] {
            e.push(
                format!("target.points[{k}]"),
                format!(
                    "coincides with target.points[{}]: consecutive waypoints must differ",
                    k - 1
                ),
            );
            good = false;
        }
    }
    good.then_some(pts)
}
