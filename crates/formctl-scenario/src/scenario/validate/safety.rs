//! `[safety]`: the barrier certificates that keep the agents apart
//! (none, centralized or local), their radius, gain, limits and arena,
//! with a profile's testbed values as defaults; and the checks of the
//! starts against them.

use formctl_core::barrier::Arena;
use formctl_core::testbed::Testbed;
use formctl_core::{Pose, Vec2, controlled_point};
use formctl_sim::variants::{Barrier, RobotModel, Safety};

use super::Errs;
use crate::scenario::ScenarioError;
use crate::scenario::raw::RawSafety;

/// The default safety radius of a profile: the smallest `D_s` for which
/// the certificate keeps the testbed's collision test clean whatever the
/// robots' headings. The rows keep the controlled points (`l` ahead of the
/// axle) `D_s + l` apart; the collision points sit `o` ahead, so they are
/// at least `D_s + l - 2 |l - o|` apart, which must exceed the collision
/// distance `c`: `D_s = c + 2 |l - o| - l`. (The Robotarium's own helper
/// defaults to 0.12 m, which guarantees only 0.12 m between the gternal's
/// collision points, less than its 0.135, and 0.07 m between gritsbot
/// axles, less than 0.11.)
pub fn profile_safety_radius(tb: &Testbed, projection: f64) -> f64 {
    tb.collision_distance + 2.0 * (projection - tb.collision_offset).abs() - projection
}

/// `[safety]`: `Some(None)` for `barrier = "none"` (the default), `None`
/// on an error. Defaults come from the robots' profile when there is one.
pub(super) fn safety(
    e: &mut Errs,
    raw: Option<&RawSafety>,
    model: &RobotModel,
) -> Option<Option<Safety>> {
    let empty = RawSafety::default();
    let s = raw.unwrap_or(&empty);
    let (testbed, projection) = match model {
        RobotModel::Unicycle { robot, testbed, .. } => {
            (testbed.map(|t| t.testbed), robot.projection())
        }
        RobotModel::SingleIntegrator => (None, 0.0),
    };
    let barrier = match s.barrier.as_deref() {
        None | Some("none") => {
            // Kept but unused (like `period` in continuous mode), so that a
            // file with a barrier can be run without one by `--set
            // safety.barrier=none` or swept over `barrier`; `ignored_keys`
            // says so.
            for (key, v) in [
                ("safety.safety_radius", s.safety_radius),
                ("safety.barrier_gain", s.barrier_gain),
                ("safety.magnitude_limit", s.magnitude_limit),
                ("safety.sensing_radius", s.sensing_radius),
            ] {
                if let Some(v) = v {
                    e.finite(key, v);
                }
            }
            return Some(None);
        }
        Some(name) => barrier(e, s, name),
    };
    let safety_radius = match (s.safety_radius, &testbed) {
        (Some(r), _) => e.finite("safety.safety_radius", r),
        (None, Some(tb)) => Some(profile_safety_radius(tb, projection)),
        (None, None) => e.required(
            "safety.safety_radius",
            None,
            "a barrier needs the distance it keeps between agents (length, > 0; with robot.profile it defaults to what the testbed's collision test needs)",
        ),
    };
    let gain = match s.barrier_gain {
        None => Some(Safety::ROBOTARIUM_GAIN),
        Some(g) => e.finite("safety.barrier_gain", g),
    };
    let magnitude_limit = match (s.magnitude_limit, &testbed) {
        (Some(m), _) => e.finite("safety.magnitude_limit", m),
        (None, Some(_)) => Some(Safety::ROBOTARIUM_MAGNITUDE_LIMIT),
        (None, None) => Some(f64::INFINITY),
    };
    let max_iterations = match s.max_iterations {
        None => Some(Safety::DEFAULT_MAX_ITERATIONS),
        Some(k) if (1..=MAX_ITERATIONS_CAP).contains(&k) => u32::try_from(k).ok(),
        Some(k) => {
            e.push(
                "safety.max_iterations",
                format!(
                    "must be a whole number from 1 to {MAX_ITERATIONS_CAP} (the program solver's iteration limit), got {k}"
                ),
            );
            None
        }
    };
    let arena = match (&s.arena, &testbed) {
        (Some(a), _) => arena(e, a).map(Some),
        (None, Some(tb)) => Some(Some(tb.arena)),
        (None, None) => Some(None),
    };
    Some(Some(Safety {
        barrier: barrier?,
        safety_radius: safety_radius?,
        gain: gain?,
        magnitude_limit: magnitude_limit?,
        arena: arena?,
        max_iterations: max_iterations?,
    }))
}

/// `safety.barrier` other than "none": centralized, or local with its
/// sensing radius.
fn barrier(e: &mut Errs, s: &RawSafety, name: &str) -> Option<Barrier> {
    match name {
    "centralized" => {
        e.forbid(
            "safety.sensing_radius",
            &s.sensing_radius,
            "only for barrier = \"local\" (the centralized program sees every pair)",
        );
        Some(Barrier::Centralized)
    }
    "local" => e
        .required(
            "safety.sensing_radius",
            s.sensing_radius,
            "barrier = \"local\" needs how far an agent senses the others (length, > the barrier's radius)",
        )
        .and_then(|r| e.finite("safety.sensing_radius", r))
        .map(|sensing_radius| Barrier::Local { sensing_radius }),
    other => {
        e.push(
            "safety.barrier",
            format!(
                "unknown barrier `{other}`: \"none\" (the default, the paper's law), \"centralized\" or \"local\""
            ),
        );
        None
    }
    }
}

/// The largest `safety.max_iterations` accepted: far beyond what an
/// interior-point method needs, small enough that a step cannot stall.
const MAX_ITERATIONS_CAP: i64 = 100_000;

/// `safety.arena`: `[x_min, x_max, y_min, y_max]`, four finite numbers.
fn arena(e: &mut Errs, a: &[f64]) -> Option<Arena> {
    if a.len() != 4 || a.iter().any(|v| !v.is_finite()) {
        e.push(
            "safety.arena",
            format!(
                "must be four finite numbers [x_min, x_max, y_min, y_max], got {:?}",
                a
            ),
        );
        return None;
    }
    Some(Arena {
        x_min: a[0],
        x_max: a[1],
        y_min: a[2],
        y_max: a[3],
    })
}

/// The points the law and the barrier act on at the start: the positions
/// themselves, or for unicycles the controlled points of the axles at
/// their initial headings.
pub(super) fn start_points(
    model: &RobotModel,
    positions: &[Vec2],
    target_start: Vec2,
) -> Vec<Vec2> {
    match model {
        RobotModel::SingleIntegrator => positions.to_vec(),
        RobotModel::Unicycle {
            robot, headings, ..
        } => {
            let theta = formctl_sim::initial::initial_headings(headings, positions, target_start);
            positions
                .iter()
                .zip(&theta)
                .map(|(a, &th)| controlled_point(Pose::new(a.x, a.y, th), robot.projection()))
                .collect()
        }
    }
}

/// The first start (as [`start_points`] gives them) outside the barrier's
/// arena, as the error naming `safety.arena`.
pub(super) fn arena_holds_starts(
    safety: Option<&Safety>,
    points: &[Vec2],
) -> Option<ScenarioError> {
    let arena = safety?.arena?;
    let k = points.iter().position(|&p| arena.is_outside(p))?;
    Some(ScenarioError::new(
        "safety.arena",
        format!(
            "agent {} starts outside the arena [{}, {}] x [{}, {}], at ({}, {})",
            k + 1,
            arena.x_min,
            arena.x_max,
            arena.y_min,
            arena.y_max,
            points[k].x,
            points[k].y
        ),
    ))
}

/// The `[safety]` keys a scenario without a barrier gives (and ignores).
pub(super) fn ignored_keys(raw: Option<&RawSafety>) -> Vec<&'static str> {
    let Some(s) = raw else { return Vec::new() };
    if !matches!(s.barrier.as_deref(), None | Some("none")) {
        return Vec::new();
    }
    [
        ("safety_radius", s.safety_radius.is_some()),
        ("barrier_gain", s.barrier_gain.is_some()),
        ("magnitude_limit", s.magnitude_limit.is_some()),
        ("arena", s.arena.is_some()),
        ("sensing_radius", s.sensing_radius.is_some()),
        ("max_iterations", s.max_iterations.is_some()),
    ]
    .into_iter()
    .filter(|(_, given)| *given)
    .map(|(k, _)| k)
    .collect()
}
