//! `[initial]`: where the agents start, given as positions or drawn at
//! random in a region from a seed (`initial.random`), and the record of a
//! draw beside given positions (`initial.generated_from`).

use formctl_core::Vec2;
use formctl_sim::{InitialSpec, Region, SimError, initial_positions};

use super::{Errs, sim_field};
use crate::scenario::RandomSpec;
use crate::scenario::raw::{RawInitial, RawRandom};

/// `[initial]`, read: the positions' spec, the seed recorded in every
/// output, and the random draw they came from.
pub(super) struct InitialOut {
    pub(super) spec: InitialSpec,
    pub(super) seed: Option<u64>,
    pub(super) generated_from: Option<RandomSpec>,
}

/// A random draw (`initial.random` or `initial.generated_from`): its region,
/// seed and stream.
fn random(e: &mut Errs, field: &str, r: &RawRandom) -> Option<RandomSpec> {
    let region = match r.region.as_deref() {
        None => {
            e.push(
                format!("{field}.region"),
                "missing: \"square\" (with half_width) or \"disk\" (with radius)",
            );
            None
        }
        Some("square") => {
            e.forbid(
                &format!("{field}.radius"),
                &r.radius,
                "not used by region square (give half_width)",
            );
            let w = e.required(
                &format!("{field}.half_width"),
                r.half_width,
                "region square needs half_width (> 0)",
            );
            w.and_then(|w| e.positive(&format!("{field}.half_width"), w))
                .map(|half_width| Region::Square { half_width })
        }
        Some("disk") => {
            e.forbid(
                &format!("{field}.half_width"),
                &r.half_width,
                "not used by region disk (give radius)",
            );
            let rr = e.required(
                &format!("{field}.radius"),
                r.radius,
                "region disk needs radius (> 0)",
            );
            rr.and_then(|rr| e.positive(&format!("{field}.radius"), rr))
                .map(|radius| Region::Disk { radius })
        }
        Some(other) => {
            e.push(
                format!("{field}.region"),
                format!("unknown region `{other}`: known regions are square, disk"),
            );
            None
        }
    };
    let seed = e
        .required(
            &format!("{field}.seed"),
            r.seed,
            "random positions need a seed (a whole number >= 0) so that runs are reproducible",
        )
        .and_then(|s| e.unsigned(&format!("{field}.seed"), s));
    let stream = match r.stream {
        None => Some(0),
        Some(s) => e.unsigned(&format!("{field}.stream"), s),
    };
    Some(RandomSpec {
        region: region?,
        seed: seed?,
        stream: stream?,
    })
}

/// `[initial]`: exactly one of random, positions.
pub(super) fn initial(e: &mut Errs, raw: Option<&RawInitial>) -> Option<InitialOut> {
    let Some(i) = raw else {
        e.push(
            "initial",
            "missing table [initial]: give exactly one of random, positions",
        );
        return None;
    };
    match (&i.random, &i.positions) {
        (Some(_), Some(_)) => {
            e.push(
                "initial",
                "give exactly one of random, positions; found both",
            );
            None
        }
        (None, None) => {
            e.push("initial", "none of random, positions is given");
            None
        }
        (Some(r), None) => {
            let why = "only allowed next to positions (it records where they came from); random positions take their seed from initial.random";
            e.forbid("initial.seed", &i.seed, why);
            e.forbid("initial.generated_from", &i.generated_from, why);
            let spec = random(e, "initial.random", r)?;
            if i.seed.is_some() || i.generated_from.is_some() {
                return None;
            }
            Some(InitialOut {
                spec: spec.to_initial_spec(),
                seed: Some(spec.seed),
                generated_from: Some(spec),
            })
        }
        (None, Some(p)) => {
            let positions = e.points("initial.positions", p);
            let seed = i.seed.and_then(|s| e.unsigned("initial.seed", s));
            let generated_from = i
                .generated_from
                .as_ref()
                .and_then(|g| random(e, "initial.generated_from", g));
            if i.seed.is_some() && seed.is_none()
                || i.generated_from.is_some() && generated_from.is_none()
            {
                return None;
            }
            if let (Some(s), Some(g)) = (seed, generated_from)
                && s != g.seed
            {
                e.push(
                    "initial.seed",
                    format!(
                        "= {s} but initial.generated_from.seed = {}: the two must agree",
                        g.seed
                    ),
                );
                return None;
            }
            Some(InitialOut {
                spec: InitialSpec::Positions(positions?),
                seed: seed.or(generated_from.map(|g| g.seed)),
                generated_from,
            })
        }
    }
}

/// The `n` start positions of `spec`; none may lie on the target.
fn concrete_positions(
    e: &mut Errs,
    spec: &InitialSpec,
    n: usize,
    start: Vec2,
) -> Option<Vec<Vec2>> {
    match initial_positions(spec, n, start) {
        Ok(p) => Some(p),
        Err(SimError::LengthMismatch {
            expected, found, ..
        }) => {
            e.push(
                "initial.positions",
                format!(
                    "has {found} entries but there are {expected} agents (N is set by [formation])"
                ),
            );
            None
        }
        Err(SimError::AgentOnTarget { agent, .. }) => match spec {
            InitialSpec::Positions(_) => {
                e.push(
                    format!("initial.positions[{}]", agent - 1),
                    format!(
                        "agent {agent} starts on the target, at ({:?}, {:?}): its local frame is undefined",
                        start.x, start.y
                    ),
                );
                None
            }
            InitialSpec::Random { .. } => {
                e.push(
                    "initial.random",
                    format!("agent {agent}'s random position falls exactly on the target's start, where its local frame is undefined: choose another seed"),
                );
                None
            }
        },
        Err(err) => {
            e.push(sim_field(&err, "initial"), err.to_string());
            None
        }
    }
}

/// The start positions of `[initial]` for `n` agents and the target's
/// start; a note when given positions differ from the draw they claim
/// (`initial.generated_from`).
pub(super) fn start_positions(
    e: &mut Errs,
    init: &InitialOut,
    n: usize,
    start: Vec2,
    notes: &mut Vec<String>,
) -> Option<Vec<Vec2>> {
    let positions = concrete_positions(e, &init.spec, n, start);
    if let (Some(p), Some(g)) = (&positions, &init.generated_from)
        && matches!(init.spec, InitialSpec::Positions(_))
        && initial_positions(&g.to_initial_spec(), n, start)
            .ok()
            .as_ref()
            != Some(p)
    {
        notes.push(
            "initial.generated_from: the positions are not the ones this random draw generates (edited by hand?); the file's positions are used"
                .to_string(),
        );
    }
    positions
}
