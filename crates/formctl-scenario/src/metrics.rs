//! `metrics.json`: the one construction of its keys and values, for
//! `formctl run` (which writes it), the Python module, the viewer and the
//! playground (which shows it). It builds JSON values only and writes no
//! file, so it builds for wasm.
//!
//! Every number is Rust's shortest round-trip form; a number that is not
//! finite is `null`.

use crate::scenario::Scenario;
use formctl_sim::RunReport;
use serde_json::{Value, json};

/// A finite number, or JSON `null`.
pub fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// `metrics.json`, with exactly the documented keys.
pub fn metrics_json(scenario: &Scenario, report: &RunReport, wall_time_s: f64) -> Value {
    let m = &report.metrics;
    let edges = scenario.problem().topology().edges();
    let mut v = metrics_skeleton(scenario, report, wall_time_s);
    let spacing: Vec<Value> = edges
        .iter()
        .zip(&m.final_spacing_error)
        .map(|(e, v)| json!({"i": e.i + 1, "j": e.j + 1, "value": num(*v)}))
        .collect();
    let fin = &mut v["final"];
    fin["radius"] = m.final_radius.iter().map(|v| num(*v)).collect();
    fin["radial_error"] = m.final_radial_error.iter().map(|v| num(*v)).collect();
    fin["spacing_error"] = Value::Array(spacing);
    v
}

/// `metrics.json` without the per-agent and per-edge arrays of `final`
/// (the keys `radius`, `radial_error` and `spacing_error`): every other key, with its value.
pub fn metrics_skeleton(scenario: &Scenario, report: &RunReport, wall_time_s: f64) -> Value {
    let m = &report.metrics;
    let edges = scenario.problem().topology().edges();
    let min_pair = match &m.min_pair_distance {
        Some(p) => {
            json!({"value": num(p.value), "t": num(p.t), "agents": [p.agents.0, p.agents.1]})
        }
        None => Value::Null,
    };
    let diverged = match &report.divergence {
        None => json!(false),
        Some(d) => json!({"t": num(d.t), "agent": d.agent, "reason": d.reason}),
    };
    let chattering = match &report.chattering {
        None => Value::Null,
        Some(c) => {
            let e = &edges[c.edge];
            json!({"t": num(c.t), "edge": [e.i + 1, e.j + 1]})
        }
    };
    let sim = scenario.simulation();
    let events: Vec<Value> = report
        .events
        .iter()
        .map(|e| {
            json!({
                "t": num(e.t),
                "agent": e.agent + 1,
                "kind": e.kind.name(),
                "spanning_tree": e.spanning_tree,
            })
        })
        .collect();
    let noise_seed = scenario
        .variants()
        .noise
        .filter(|n| !n.is_zero())
        .map(|n| n.seed);
    let sampling = &scenario.variants().sampling;
    let sampling_seed = (sampling.phases == formctl_sim::variants::Phases::Random
        || sampling.jitter > 0.0)
        .then_some(sampling.seed);
    json!({
        "formctl_version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario.name(),
        "mode": report.mode,
        "engine": report.engine,
        "method": if report.mode == "continuous" { json!(sim.method.name()) } else { Value::Null },
        "angle_error": scenario.variants().law.angle_error.name(),
        "agents": scenario.agents(),
        "edges": edges.len(),
        "duration": num(scenario.simulation().duration),
        "seed": scenario.seed(),
        "final": {
            "t": num(m.final_t),
            "radial_error_max": num(m.radial_error_max),
            "spacing_error_max": num(m.spacing_error_max),
        },
        "min_pair_distance": min_pair,
        "convergence_time": m.convergence_time.map(num),
        "tolerance": num(m.tolerance),
        "diverged": diverged,
        "chattering": chattering,
        "events": events,
        "noise_seed": noise_seed,
        "sampling_seed": sampling_seed,
        "solver": {
            "steps": report.solver.steps,
            "rejected": report.solver.rejected,
            "rhs_evaluations": report.solver.rhs_evaluations,
            "switches": report.solver.switches,
        },
        "robot": robot_json(report),
        "safety": safety_json(report),
        "robotarium": robotarium_json(report),
        "wall_time_s": num(wall_time_s),
    })
}

/// `metrics.json`'s `safety`: what the barrier certificate did (null
/// without one). Each count is of evaluations, `unit` says which: control
/// steps (`"step"`, sampled) or right-hand-side evaluations (`"stage"`,
/// continuous, rejected steps included). `active_fraction`: the share at
/// which it changed a command; `min_distance`: the closest two agents'
/// points came at the steps and the records, against `radius`, the
/// distance the rows keep; `infeasible_steps`: a full program was
/// infeasible (then relaxed, never the law's command); `polished_steps`: a
/// solve stopped short and polishing recovered its exact solution;
/// `failed_steps`: a solve failed otherwise (`last_failure` names the
/// solver's status); `relaxed_steps`: solved only without the actuator
/// rows, with soft walls, or with soft walls and pairs; `stopped_steps`:
/// no program was usable, and every command was zero.
pub fn safety_json(report: &RunReport) -> Value {
    let Some(s) = &report.safety else {
        return Value::Null;
    };
    let (i, j) = s.min_distance_agents;
    json!({
        "barrier": s.barrier,
        "radius": num(s.radius),
        "unit": s.unit,
        "steps": s.steps,
        "active_fraction": num(s.active_fraction()),
        "min_distance": if s.min_distance.is_finite() { json!(num(s.min_distance)) } else { Value::Null },
        "min_distance_t": num(s.min_distance_t),
        "min_distance_agents": [i + 1, j + 1],
        "infeasible_steps": s.infeasible_steps,
        "polished_steps": s.polished_steps,
        "failed_steps": s.failed_steps,
        "last_failure": s.last_failure.map(|(status, t)| json!({"status": status, "t": num(t)})),
        "relaxed_steps": {
            "actuator": s.relaxed_steps.actuator,
            "walls": s.relaxed_steps.walls,
            "pairs": s.relaxed_steps.pairs,
        },
        "stopped_steps": s.stopped_steps,
    })
}

/// `metrics.json`'s `robotarium`: what the testbed's simulator would count
/// and say (null without `robot.profile`).
pub fn robotarium_json(report: &RunReport) -> Value {
    let Some(v) = report.robot.as_ref().and_then(|r| r.testbed.as_ref()) else {
        return Value::Null;
    };
    json!({
        "profile": v.profile().name(),
        "robots": v.robots,
        "iterations": v.iterations,
        "too_close": v.too_close,
        "outside": v.outside,
        "actuator": v.actuator,
        "verdict": v.verdict().name(),
    })
}

/// The `robot` object of `metrics.json` (`null` for single integrators):
/// the model, its projection and limits (`null`: none) and the time each
/// robot spent at each limit (s), with the largest and the total over
/// robots.
pub fn robot_json(report: &RunReport) -> Value {
    let Some(r) = &report.robot else {
        return Value::Null;
    };
    let m = &r.model;
    let lim = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let wheels = match m.wheels() {
        None => Value::Null,
        Some(w) => json!({
            "wheel_radius": num(w.wheel_radius),
            "axle_length": num(w.axle_length),
            "max_wheel_speed": w.max_wheel_speed.map(num),
        }),
    };
    let series = |v: &[f64]| {
        json!({
            "per_robot": v.iter().map(|x| num(*x)).collect::<Vec<_>>(),
            "max": num(v.iter().copied().fold(0.0, f64::max)),
            "total": num(v.iter().sum()),
        })
    };
    json!({
        "model": "unicycle",
        "projection": num(m.projection()),
        "max_linear": lim(m.max_linear()),
        "max_angular": lim(m.max_angular()),
        "wheels": wheels,
        "time_at_limit": {
            "linear": series(&r.at_linear),
            "angular": series(&r.at_angular),
            "wheel": series(&r.at_wheel),
            "testbed": series(&r.at_testbed),
            "any": series(&r.at_any),
        },
    })
}
