//! The stresses on the paper's law: measurement noise (`[noise]`), the
//! sampling's delay, phases and jitter (keys of `[simulation]`) and agents
//! that stop or leave (`[[events]]`).

use formctl_sim::variants::{AgentEvent, EventKind, Noise, Phases, Sampling};

use super::{Errs, agent_number, show};
use crate::scenario::raw::{RawEvent, RawNoise, RawPhases, RawSimulation};

/// Default `noise.interval` (s): the noise of continuous runs is drawn 100
/// times a second, well above the paper's rates (`lambda mu c = 0.55`).
const DEFAULT_NOISE_INTERVAL: f64 = 0.01;

/// The stresses of `[noise]`, `[[events]]` and the sampling keys of
/// `[simulation]` (agent numbers checked against `n` later, with the
/// problem). Every table is checked, even after an error in another.
pub(super) fn stresses(
    e: &mut Errs,
    raw_noise: Option<&RawNoise>,
    raw_sim: Option<&RawSimulation>,
    raw_events: Option<&[RawEvent]>,
) -> Option<(Option<Noise>, Sampling, Vec<AgentEvent>)> {
    let noise = match raw_noise {
        None => Some(None),
        Some(nz) => noise(e, nz).map(Some),
    };
    let sampling = raw_sim.map_or(Some(Sampling::default()), |sim| sampling(e, sim));
    let events = events(e, raw_events.unwrap_or(&[]));
    Some((noise?, sampling?, events?))
}

/// `[noise]`: standard deviations `>= 0` (missing: 0), the interval of the
/// draws, and a seed whenever any deviation is non-zero.
fn noise(e: &mut Errs, nz: &RawNoise) -> Option<Noise> {
    let mut ok = true;
    let mut sd = |field: &str, v: Option<f64>| match v {
        None => 0.0,
        Some(v) if v.is_finite() && v >= 0.0 => v,
        Some(v) => {
            e.push(
                field,
                format!(
                    "a standard deviation must be a finite number >= 0, got {}",
                    show(v)
                ),
            );
            ok = false;
            0.0
        }
    };
    let bearing = sd("noise.bearing", nz.bearing);
    let range = sd("noise.range", nz.range);
    let target_velocity = sd("noise.target_velocity", nz.target_velocity);
    let interval = e.positive_or("noise.interval", nz.interval, DEFAULT_NOISE_INTERVAL);
    let any = bearing > 0.0 || range > 0.0 || target_velocity > 0.0;
    let seed = match nz.seed {
        Some(k) => e.unsigned("noise.seed", k),
        None if any => {
            e.push("noise.seed", "missing: a seed is required when any noise is non-zero (it is recorded in every output)");
            None
        }
        None => Some(0),
    };
    let noise = Noise {
        bearing,
        range,
        target_velocity,
        seed: seed?,
        interval: interval?,
    };
    ok.then_some(noise)
}

/// The sampling keys of `[simulation]`: `delay >= 0`, `jitter` a fraction
/// of the period in `[0, 1)`, the phases, and the seed random phases and
/// jitter need.
fn sampling(e: &mut Errs, sim: &RawSimulation) -> Option<Sampling> {
    let mut ok = true;
    let mut sampling = Sampling::default();
    if let Some(d) = sim.delay {
        match e.finite("simulation.delay", d) {
            Some(d) if d >= 0.0 => sampling.delay = d,
            Some(d) => {
                e.push("simulation.delay", format!("must be >= 0, got {}", show(d)));
                ok = false;
            }
            None => ok = false,
        }
    }
    if let Some(j) = sim.jitter {
        match e.finite("simulation.jitter", j) {
            Some(j) if (0.0..1.0).contains(&j) => sampling.jitter = j,
            Some(j) => {
                e.push(
                    "simulation.jitter",
                    format!(
                        "must be a fraction of the period in [0, 1), got {}",
                        show(j)
                    ),
                );
                ok = false;
            }
            None => ok = false,
        }
    }
    match &sim.phases {
        None => {}
        Some(RawPhases::Name(n)) if n == "aligned" => {}
        Some(RawPhases::Name(n)) if n == "random" => sampling.phases = Phases::Random,
        Some(RawPhases::Name(n)) => {
            e.push(
                "simulation.phases",
                format!("unknown phases `{n}`: \"aligned\", \"random\", or one offset in [0, period) per agent"),
            );
            ok = false;
        }
        Some(RawPhases::List(list)) => sampling.phases = Phases::Given(list.clone()),
    }
    let needs_seed = sampling.phases == Phases::Random || sampling.jitter > 0.0;
    match sim.sampling_seed {
        Some(k) => match e.unsigned("simulation.sampling_seed", k) {
            Some(k) => sampling.seed = k,
            None => ok = false,
        },
        None if needs_seed => {
            e.push(
                "simulation.sampling_seed",
                "missing: random phases and jitter need a seed (it is recorded in every output)",
            );
            ok = false;
        }
        None => {}
    }
    ok.then_some(sampling)
}

/// `[[events]]`, sorted by time: each needs its time, its agent (`1..`,
/// checked against `N` with the problem) and its kind.
fn events(e: &mut Errs, raw: &[RawEvent]) -> Option<Vec<AgentEvent>> {
    let mut ok = true;
    let mut events = Vec::new();
    for (k, ev) in raw.iter().enumerate() {
        let t = e.required(&format!("events[{k}].t"), ev.t, "the time of the event (s)");
        let t = t.and_then(|t| e.finite(&format!("events[{k}].t"), t));
        let agent = e.required(
            &format!("events[{k}].agent"),
            ev.agent,
            "the agent's number (1..N)",
        );
        let agent = agent.and_then(|a| match agent_number(a, None) {
            Ok(a) => Some(a),
            Err(m) => {
                e.push(format!("events[{k}].agent"), m);
                None
            }
        });
        let kind = match ev.kind.as_deref() {
            Some("stop") => Some(EventKind::Stop),
            Some("remove") => Some(EventKind::Remove),
            Some(other) => {
                e.push(
                    format!("events[{k}].kind"),
                    format!("unknown kind `{other}`: \"stop\" (it stops moving and stays measurable) or \"remove\" (it disappears)"),
                );
                None
            }
            None => {
                e.push(
                    format!("events[{k}].kind"),
                    "missing: \"stop\" or \"remove\"",
                );
                None
            }
        };
        match (t, agent, kind) {
            (Some(t), Some(agent), Some(kind)) => events.push(AgentEvent { t, agent, kind }),
            _ => ok = false,
        }
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    ok.then_some(events)
}
