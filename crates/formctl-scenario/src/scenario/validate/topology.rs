//! `[topology]`: the sensing graph, by a preset or by its edges (`i`
//! measures `j` with weight `a_ij`), which must contain a directed
//! spanning tree; and the graph facts `check` reports of a scenario that
//! fails validation.

use std::collections::HashMap;

use formctl_sim::{Edge, Formation, SimError, Topology, TopologyPreset};

use super::formation::formation;
use super::{Errs, agent_number, show};
use crate::scenario::MAX_COMPLETE_AGENTS;
use crate::scenario::raw::{RawScenario, RawTopology};

/// `[topology]` as a graph, which must contain a directed spanning tree.
pub(super) fn topology(
    e: &mut Errs,
    raw: Option<&RawTopology>,
    n: Option<usize>,
) -> Option<Topology> {
    let topology = graph(e, raw, n)?;
    if let Err(err) = topology.require_spanning_tree() {
        e.push("topology", err.to_string());
        return None;
    }
    Some(topology)
}

/// What `formctl check` reports even of a scenario that fails validation:
/// the spanning-tree check of the graph and the admissibility of the
/// formation on it, when the `[formation]` and `[topology]` tables can be
/// read at all.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// The spanning-tree check, when the graph could be built.
    pub spanning_tree: Option<formctl_sim::SpanningTree>,
    /// Whether Definition 1 holds, when formation and graph could be built
    /// (`None` otherwise, or when the spacings fail for another reason).
    pub admissible: Option<bool>,
}

/// The graph and formation facts of a raw document, errors ignored.
pub(in crate::scenario) fn inspect(raw: &RawScenario) -> Inspection {
    let mut e = Errs::default();
    let (n, spec) = formation(&mut e, raw.formation.as_ref());
    let graph = graph(&mut e, raw.topology.as_ref(), n);
    let admissible = match (&spec, &graph) {
        (Some(spec), Some(t)) => match Formation::resolve(spec, t) {
            Ok(_) => Some(true),
            Err(SimError::Inadmissible { .. }) => Some(false),
            Err(_) => None,
        },
        _ => None,
    };
    Inspection {
        spanning_tree: graph.as_ref().map(Topology::spanning_tree),
        admissible,
    }
}

/// The `[topology]` table as a graph, without the spanning-tree requirement.
fn graph(e: &mut Errs, raw: Option<&RawTopology>, n: Option<usize>) -> Option<Topology> {
    let Some(t) = raw else {
        e.push(
            "topology",
            "missing table [topology]: give exactly one of preset, measures",
        );
        return None;
    };
    match (&t.preset, &t.measures) {
        (Some(_), Some(_)) => {
            e.push(
                "topology",
                "give exactly one of preset, measures; found both",
            );
            None
        }
        (None, None) => {
            e.push("topology", "none of preset, measures is given");
            None
        }
        (Some(name), None) => preset_graph(e, name, n),
        (None, Some(measures)) => measured_graph(e, measures, n),
    }
}

/// `topology.preset` on `n` agents (a complete graph at most on
/// [`MAX_COMPLETE_AGENTS`]).
fn preset_graph(e: &mut Errs, name: &str, n: Option<usize>) -> Option<Topology> {
    let Some(preset) = TopologyPreset::from_name(name) else {
        let known: Vec<&str> = TopologyPreset::ALL.iter().map(|(_, n, _)| *n).collect();
        e.push(
            "topology.preset",
            format!(
                "unknown preset `{name}`: known presets are {}",
                known.join(", ")
            ),
        );
        return None;
    };
    let n = n?;
    if preset == TopologyPreset::Complete && n > MAX_COMPLETE_AGENTS {
        e.push(
            "topology.preset",
            format!(
                "a complete graph on {n} agents has {} edges: at most {MAX_COMPLETE_AGENTS} agents",
                n * (n - 1)
            ),
        );
        return None;
    }
    match Topology::preset(preset, n) {
        Ok(t) => Some(t),
        Err(err) => {
            e.push("topology.preset", err.to_string());
            None
        }
    }
}

/// `topology.measures`: every edge checked, none twice.
fn measured_graph(e: &mut Errs, measures: &[Vec<f64>], n: Option<usize>) -> Option<Topology> {
    let mut edges = Vec::with_capacity(measures.len());
    let mut seen: HashMap<(usize, usize), usize> = HashMap::new();
    let mut ok = true;
    for (k, m) in measures.iter().enumerate() {
        let field = format!("topology.measures[{k}]");
        let Some(edge) = measure(e, &field, m, n) else {
            ok = false;
            continue;
        };
        if let Some(first) = seen.insert((edge.i, edge.j), k) {
            e.push(
                field,
                format!("agent {} measures agent {} twice (also topology.measures[{first}]): duplicate edge", edge.i + 1, edge.j + 1),
            );
            ok = false;
            continue;
        }
        edges.push(edge);
    }
    let n = n?;
    if !ok {
        return None;
    }
    match Topology::new(n, edges) {
        Ok(t) => Some(t),
        Err(err) => {
            e.push("topology.measures", err.to_string());
            None
        }
    }
}

/// One entry `[i, j]` or `[i, j, a_ij]` of `topology.measures` as a
/// 0-based edge (weight 1 unless given; no self-loops).
fn measure(e: &mut Errs, field: &str, m: &[f64], n: Option<usize>) -> Option<Edge> {
    if !(m.len() == 2 || m.len() == 3) {
        e.push(
            field,
            format!("must be [i, j] or [i, j, a_ij], got {} numbers", m.len()),
        );
        return None;
    }
    let (i, j) = match (agent_number(m[0], n), agent_number(m[1], n)) {
        (Ok(i), Ok(j)) => (i, j),
        (Err(msg), _) | (_, Err(msg)) => {
            e.push(field, msg);
            return None;
        }
    };
    if i == j {
        e.push(
            field,
            format!(
                "agent {} measures itself: self-loops are not allowed",
                i + 1
            ),
        );
        return None;
    }
    let weight = m.get(2).copied().unwrap_or(1.0);
    if !(weight.is_finite() && weight > 0.0) {
        e.push(
            field,
            format!(
                "weight a_{}{} = {} must be a finite number > 0",
                i + 1,
                j + 1,
                show(weight)
            ),
        );
        return None;
    }
    Some(Edge { i, j, weight })
}
