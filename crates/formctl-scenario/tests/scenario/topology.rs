//! `[topology]`: agent numbers, self-loops, duplicate edges, weights, the
//! spanning tree and the presets.

use super::*;

// ------------------------------------------------------------- topology

#[test]
fn agent_index_zero_and_above_n() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3, 0]]\n"),
        "topology.measures[2]",
        "0 is the target",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3, 1], [4, 1]]\n"),
        "topology.measures[3]",
        "agent 4 does not exist: the formation has 3 agents",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3.5], [3, 1]]\n"),
        "topology.measures[1]",
        "whole numbers",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3]]\n"),
        "topology.measures[2]",
        "[i, j]",
    );
}

#[test]
fn self_loop_is_refused() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 2], [3, 1]]\n"),
        "topology.measures[1]",
        "measures itself",
    );
}

#[test]
fn duplicate_edge_is_refused() {
    assert_error(
        &with(
            "topology",
            "measures = [[1, 2], [2, 3], [3, 1], [1, 2, 2.0]]\n",
        ),
        "topology.measures[3]",
        "twice (also topology.measures[0])",
    );
}

#[test]
fn non_positive_weight_is_refused() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3, 0.0], [3, 1]]\n"),
        "topology.measures[1]",
        "weight a_23 = 0.0",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3, -2.0], [3, 1]]\n"),
        "topology.measures[1]",
        "> 0",
    );
}

#[test]
fn weights_default_to_one() {
    let s = ok(&with(
        "topology",
        "measures = [[1, 2], [2, 3, 2.5], [3, 1]]\n",
    ));
    let w: Vec<(usize, usize, f64)> = s
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    assert_eq!(w, vec![(0, 1, 1.0), (1, 2, 2.5), (2, 0, 1.0)]);
}

#[test]
fn no_spanning_tree() {
    // Agent 3 measures no one and is measured by no one.
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 1]]\n"),
        "topology",
        "no directed spanning tree",
    );
    assert_error(
        &with("topology", "measures = []\n"),
        "topology",
        "no directed spanning tree",
    );
}

#[test]
fn unknown_topology_preset() {
    assert_error(
        &with("topology", "preset = \"tree\"\n"),
        "topology.preset",
        "unknown preset `tree`",
    );
}

#[test]
fn topology_alternatives() {
    assert_error(
        &with("topology", "preset = \"ring\"\nmeasures = [[1, 2]]\n"),
        "topology",
        "found both",
    );
    assert_error(
        &with("topology", ""),
        "topology",
        "none of preset, measures",
    );
    assert_error(&doc(&[("topology", None)]), "topology", "missing table");
}

#[test]
fn star_preset_everyone_measures_agent_one() {
    let s = ok(&with("topology", "preset = \"star\"\n"));
    let e: Vec<(usize, usize)> = s.topology().edges().iter().map(|e| (e.i, e.j)).collect();
    assert_eq!(e, vec![(1, 0), (2, 0)]);
}
