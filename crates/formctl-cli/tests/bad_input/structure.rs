//! Bad structure: lengths, agent numbers and the graph; modes, motions,
//! regions and presets.

use super::*;

// Lengths and agent numbers.

#[test]
fn radii_angles_length_mismatch() {
    refused(
        "radii_angles",
        &base_with("angles = [0.0, 2.0, 4.0]", "angles = [0.0, 2.0]"),
        "formation.angles",
        &["2", "3"],
    );
}

#[test]
fn positions_count_mismatch() {
    refused(
        "positions_count",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "positions = [[1.0, 0.5], [-1.0, 1.0]]",
        ),
        "initial.positions",
        &["2 entries", "3 agents"],
    );
}

#[test]
fn points_vs_positions_count_mismatch() {
    // star.toml has five formation points; give four positions.
    let text = std::fs::read_to_string(shipped("star")).unwrap();
    refused_with(
        "points_positions",
        &text,
        &["initial.positions=[[3.0, 1.0], [-1.0, 4.0], [-4.0, -1.0], [0.5, -3.5]]"],
        "initial.positions",
        &["4 entries", "5 agents"],
    );
}

#[test]
fn agent_zero_is_not_an_agent() {
    refused(
        "agent_zero",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3], [3, 0]]",
        ),
        "topology.measures[2]",
        &["agent 0", "target"],
    );
}

#[test]
fn agent_n_plus_one_does_not_exist() {
    refused(
        "agent_n_plus_one",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3], [3, 1], [4, 1]]",
        ),
        "topology.measures[3]",
        &["agent 4", "1..=3"],
    );
}

#[test]
fn self_loop_is_refused() {
    refused(
        "self_loop",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3], [3, 1], [2, 2]]",
        ),
        "topology.measures[3]",
        &["agent 2", "self-loop"],
    );
}

#[test]
fn duplicate_edge_is_refused() {
    refused(
        "duplicate_edge",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3], [3, 1], [1, 2, 2.0]]",
        ),
        "topology.measures[3]",
        &["duplicate", "topology.measures[0]"],
    );
}

#[test]
fn no_spanning_tree_names_best_root_and_unreachable_agents() {
    // Agent 1 measures 2, 2 measures 3, 5 measures 4: information from
    // agent 3 reaches 2 and 1, from agent 4 only 5; the best root is 3 and
    // agents 4 and 5 are out of its reach.
    let text = base_with(
        "radii = [1.0, 1.5, 2.0]\nangles = [0.0, 2.0, 4.0]",
        "preset = \"polygon\"\ncount = 5\nradius = 1.0",
    )
    .replace(
        "measures = [[1, 2], [2, 3], [3, 1]]",
        "measures = [[1, 2], [2, 3], [5, 4]]",
    )
    .replace(
        "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
        "random = { region = \"disk\", radius = 3.0, seed = 1 }",
    );
    let j = refused(
        "no_spanning_tree",
        &text,
        "topology",
        &["spanning tree", "agent 3", "4, 5"],
    );
    let st = &j["spanning_tree"];
    assert_keys(st, &["exists", "roots", "unreachable"], "spanning_tree");
    assert_eq!(st["exists"], false);
    assert_eq!(st["roots"], serde_json::json!([]));
    assert_eq!(st["unreachable"], serde_json::json!([4, 5]));
    // A forest is trivially admissible.
    assert_eq!(j["admissible"], true);
    assert_eq!(j["bounds"], Value::Null);
}

#[test]
fn empty_graph_has_no_spanning_tree() {
    let j = refused(
        "empty_graph",
        &base_with("measures = [[1, 2], [2, 3], [3, 1]]", "measures = []"),
        "topology",
        &["spanning tree"],
    );
    assert_eq!(j["spanning_tree"]["exists"], false);
    assert_eq!(
        j["spanning_tree"]["unreachable"].as_array().unwrap().len(),
        2,
        "from any root the two other agents are unreachable: {}",
        j["spanning_tree"]
    );
}

#[test]
fn inadmissible_spacings_are_refused() {
    // Around the ring the spacings add up to 6 rad, not a whole turn.
    let j = refused(
        "inadmissible",
        &base_with(
            "angles = [0.0, 2.0, 4.0]",
            "spacing = [[1, 2, 2.0], [2, 3, 2.0], [3, 1, 2.0]]",
        ),
        "formation.spacing",
        &["admissible", "cycle"],
    );
    assert_eq!(j["admissible"], false);
    assert_eq!(j["spanning_tree"]["exists"], true);
}

#[test]
fn admissible_spacings_are_accepted() {
    // The same ring with spacings adding up to exactly one turn.
    let s = Scratch::new("admissible");
    let file = s.write(
        "scenario.toml",
        &base_with(
            "angles = [0.0, 2.0, 4.0]",
            "spacing = [[1, 2, 2.0], [2, 3, 2.0], [3, 1, 2.2831853071795862]]",
        ),
    );
    let out = formctl(&["check".as_ref(), "--json".as_ref(), file.as_os_str()]);
    out.expect_code(0);
    assert_eq!(out.json()["admissible"], true);
}

#[test]
fn spacing_off_the_graph_is_refused() {
    refused(
        "spacing_off_graph",
        &base_with(
            "angles = [0.0, 2.0, 4.0]",
            "spacing = [[1, 2, 2.0], [2, 3, 2.0], [3, 1, 2.2831853071795862], [1, 3, 1.0]]",
        ),
        "formation.spacing[3]",
        &["agent 1", "agent 3"],
    );
}

#[test]
fn agent_starting_on_the_target_is_refused() {
    refused(
        "on_target",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "positions = [[1.0, 0.5], [0.0, 0.0], [0.5, -2.0]]",
        ),
        "initial.positions[1]",
        &["agent 2", "target"],
    );
}

#[test]
fn agent_starting_on_a_moved_target_is_refused() {
    refused(
        "on_moved_target",
        &base_with("start = [0.0, 0.0]", "start = [0.5, -2.0]"),
        "initial.positions[2]",
        &["agent 3", "target"],
    );
}

// Modes, motions, regions, presets.

#[test]
fn sampled_mode_without_period_is_refused() {
    refused(
        "sampled_no_period",
        &base_with("mode = \"continuous\"", "mode = \"sampled\""),
        "simulation.period",
        &["missing", "sampled"],
    );
}

#[test]
fn run_mode_sampled_without_period_is_refused() {
    // --mode sampled on a file without a period: the same error.
    let s = Scratch::new("mode_sampled_no_period");
    let out_dir = s.path("out");
    let out = formctl(&[
        "run".as_ref(),
        shipped("polygon-chain").as_os_str(),
        "--mode".as_ref(),
        "sampled".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    out.expect_code(1)
        .stderr_has(&["simulation.period", "missing"]);
    assert!(!out_dir.exists());
}

#[test]
fn unknown_mode_is_refused() {
    refused(
        "unknown_mode",
        &base_with("mode = \"continuous\"", "mode = \"hybrid\""),
        "simulation.mode",
        &["hybrid", "continuous", "sampled"],
    );
}

#[test]
fn unknown_motion_is_refused() {
    refused(
        "unknown_motion",
        &base_with("motion = \"static\"", "motion = \"teleport\""),
        "target.motion",
        &["teleport", "sine"],
    );
}

#[test]
fn key_of_another_motion_is_refused() {
    refused(
        "other_motion_key",
        &base_with("start = [0.0, 0.0]", "start = [0.0, 0.0]\nomega = 1.0"),
        "target.omega",
        &["not used", "static"],
    );
}

#[test]
fn unknown_region_is_refused() {
    refused(
        "unknown_region",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "random = { region = \"cube\", half_width = 2.0, seed = 1 }",
        ),
        "initial.random.region",
        &["cube", "square", "disk"],
    );
}

#[test]
fn unknown_formation_preset_is_refused() {
    refused(
        "unknown_formation_preset",
        &base_with(
            "radii = [1.0, 1.5, 2.0]\nangles = [0.0, 2.0, 4.0]",
            "preset = \"hexagram\"",
        ),
        "formation.preset",
        &["hexagram", "big-dipper", "polygon"],
    );
}

#[test]
fn unknown_topology_preset_is_refused() {
    refused(
        "unknown_topology_preset",
        &base_with("measures = [[1, 2], [2, 3], [3, 1]]", "preset = \"tree\""),
        "topology.preset",
        &["tree", "ring", "chain", "star", "complete"],
    );
}

#[test]
fn two_alternatives_are_refused() {
    refused(
        "two_alternatives",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3], [3, 1]]\npreset = \"ring\"",
        ),
        "topology",
        &["preset", "measures"],
    );
}

#[test]
fn no_alternative_is_refused() {
    refused(
        "no_alternative",
        &base_with("measures = [[1, 2], [2, 3], [3, 1]]", ""),
        "topology",
        &["preset", "measures"],
    );
}
