//! Bad input is refused before anything runs: exit code 1, the key and the
//! reason on stderr (`run`) and in `errors[].field` (`check --json`), no
//! panic, and no output directory.

use crate::common::*;
use serde_json::Value;

/// `run` and `check --json` both refuse the scenario `text` (with `sets`
/// applied): exit code 1, no panic; `run`'s stderr contains `field` and
/// every fragment and it creates no output directory; `check --json` has an
/// error on exactly `field` whose message contains every fragment. Returns
/// the JSON report.
#[track_caller]
fn refused_with(test: &str, text: &str, sets: &[&str], field: &str, fragments: &[&str]) -> Value {
    let s = Scratch::new(test);
    let file = s.write("scenario.toml", text);
    let out_dir = s.path("out");
    let mut args: Vec<std::ffi::OsString> = vec![
        "run".into(),
        file.clone().into(),
        "--out".into(),
        out_dir.clone().into(),
    ];
    for set in sets {
        args.push("--set".into());
        args.push(set.into());
    }
    let run = formctl(&args);
    run.expect_code(1)
        .stderr_has(&[field])
        .stderr_has(fragments);
    assert!(
        !out_dir.exists(),
        "run refused the scenario but created {}",
        out_dir.display()
    );
    assert!(
        run.stdout.is_empty(),
        "run printed on stdout: {}",
        run.stdout
    );

    let mut args: Vec<std::ffi::OsString> = vec!["check".into(), "--json".into(), file.into()];
    for set in sets {
        args.push("--set".into());
        args.push(set.into());
    }
    let check = formctl(&args);
    check.expect_code(1);
    let j = check.json();
    assert_keys(
        &j,
        &[
            "ok",
            "errors",
            "warnings",
            "admissible",
            "spanning_tree",
            "bounds",
            "analysis",
        ],
        "check --json of a bad scenario",
    );
    assert_eq!(j["ok"], false);
    let errors = j["errors"].as_array().expect("errors is an array");
    let hit = errors
        .iter()
        .find(|e| e["field"] == field)
        .unwrap_or_else(|| panic!("no error on field {field:?}: {errors:#?}"));
    assert_keys(hit, &["field", "message"], "an error");
    let message = hit["message"].as_str().unwrap();
    for f in fragments {
        assert!(
            message.contains(f),
            "the message on {field} does not contain {f:?}: {message}"
        );
    }
    // The text report too.
    let text_check = formctl(&["check".as_ref(), s.path("scenario.toml").as_os_str()]);
    if sets.is_empty() {
        text_check.expect_code(1);
        assert!(
            text_check.stdout.contains(field),
            "check's text report does not name {field}:\n{}",
            text_check.stdout
        );
    }
    j
}

#[track_caller]
fn refused(test: &str, text: &str, field: &str, fragments: &[&str]) -> Value {
    refused_with(test, text, &[], field, fragments)
}

#[test]
fn base_scenario_is_valid() {
    // Every case below breaks this one; it must itself pass.
    let s = Scratch::new("base_valid");
    let file = s.write("scenario.toml", BASE);
    formctl(&["check".as_ref(), file.as_os_str()]).expect_code(0);
}

// TOML itself.

#[test]
fn toml_syntax_error_has_line_and_column() {
    let j = refused(
        "syntax",
        &base_with("lambda = 0.5", "lambda = 0.5 x"),
        "syntax",
        &["line 4, column "],
    );
    assert_eq!(j["spanning_tree"], Value::Null);
    assert_eq!(j["bounds"], Value::Null);
}

#[test]
fn duplicate_key_is_a_syntax_error() {
    refused(
        "duplicate_key",
        &base_with("duration = 1.0", "duration = 1.0\nduration = 2.0"),
        "syntax",
        &["line 26, column ", "duplicate"],
    );
}

#[test]
fn unknown_key_is_named() {
    refused(
        "unknown_key",
        &base_with("lambda = 0.5", "lambdaa = 0.5"),
        "controller.lambdaa",
        &["lambdaa", "line 4, column 1"],
    );
}

#[test]
fn unknown_table_is_named() {
    refused(
        "unknown_table",
        &base_with("[simulation]", "[simulations]"),
        "simulations",
        &["simulations"],
    );
}

#[test]
fn unknown_key_in_inline_table_is_named() {
    refused(
        "unknown_inline",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "random = { region = \"square\", half_width = 2.0, seed = 1, sede = 2 }",
        ),
        "initial.random.sede",
        &["sede"],
    );
}

#[test]
fn wrong_type_string_for_number() {
    refused(
        "wrong_type",
        &base_with("lambda = 0.5", "lambda = \"big\""),
        "controller.lambda",
        &["line 4", "invalid type"],
    );
}

#[test]
fn wrong_type_float_for_agent_number() {
    refused(
        "wrong_type_index",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1.5, 2], [2, 3], [3, 1]]",
        ),
        "topology.measures[0]",
        &["whole number"],
    );
}

// Non-finite numbers.

#[test]
fn nan_gain_is_refused() {
    refused(
        "nan_gain",
        &base_with("lambda = 0.5", "lambda = nan"),
        "controller.lambda",
        &["finite", "nan"],
    );
}

#[test]
fn inf_gain_is_refused() {
    refused(
        "inf_gain",
        &base_with("gamma = 1.0", "gamma = inf"),
        "controller.gamma",
        &["finite", "inf"],
    );
}

#[test]
fn nan_c_is_refused() {
    refused(
        "nan_c",
        &base_with("c = 1.1", "c = nan"),
        "controller.c",
        &["finite"],
    );
}

#[test]
fn inf_radius_is_refused() {
    refused(
        "inf_radius",
        &base_with("radii = [1.0, 1.5, 2.0]", "radii = [1.0, inf, 2.0]"),
        "formation.radii[1]",
        &["finite"],
    );
}

#[test]
fn nan_position_is_refused() {
    refused(
        "nan_position",
        &base_with("positions = [[1.0, 0.5]", "positions = [[nan, 0.5]"),
        "initial.positions[0]",
        &["finite"],
    );
}

#[test]
fn negative_inf_target_is_refused() {
    refused(
        "ninf_target",
        &base_with("start = [0.0, 0.0]", "start = [0.0, -inf]"),
        "target.start",
        &["finite", "-inf"],
    );
}

#[test]
fn nan_duration_is_refused() {
    refused(
        "nan_duration",
        &base_with("duration = 1.0", "duration = nan"),
        "simulation.duration",
        &["finite"],
    );
}

// Gains.

#[test]
fn lambda_zero_is_refused() {
    refused(
        "lambda_zero",
        &base_with("lambda = 0.5", "lambda = 0.0"),
        "controller.lambda",
        &["> 0"],
    );
}

#[test]
fn lambda_negative_is_refused() {
    refused(
        "lambda_negative",
        &base_with("lambda = 0.5", "lambda = -0.5"),
        "controller.lambda",
        &["> 0", "-0.5"],
    );
}

#[test]
fn gamma_zero_is_refused() {
    refused(
        "gamma_zero",
        &base_with("gamma = 1.0", "gamma = 0.0"),
        "controller.gamma",
        &["> 0"],
    );
}

#[test]
fn gamma_negative_is_refused() {
    refused(
        "gamma_negative",
        &base_with("gamma = 1.0", "gamma = -2.0"),
        "controller.gamma",
        &["> 0"],
    );
}

#[test]
fn mu_zero_is_refused() {
    refused(
        "mu_zero",
        &base_with("mu = -1.0", "mu = 0.0"),
        "controller.mu",
        &["zero"],
    );
}

// Non-positive values.

#[test]
fn zero_radius_is_refused() {
    refused(
        "zero_radius",
        &base_with("radii = [1.0, 1.5, 2.0]", "radii = [1.0, 0.0, 2.0]"),
        "formation.radii[1]",
        &["> 0", "agent 2"],
    );
}

#[test]
fn negative_radius_is_refused() {
    refused(
        "negative_radius",
        &base_with("radii = [1.0, 1.5, 2.0]", "radii = [1.0, 1.5, -2.0]"),
        "formation.radii[2]",
        &["> 0", "agent 3"],
    );
}

#[test]
fn zero_polygon_radius_is_refused() {
    let text = std::fs::read_to_string(shipped("polygon-chain")).unwrap();
    refused_with(
        "zero_polygon_radius",
        &text,
        &["formation.radius=0.0"],
        "formation.radius",
        &["> 0"],
    );
}

#[test]
fn zero_weight_is_refused() {
    refused(
        "zero_weight",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2, 0.0], [2, 3], [3, 1]]",
        ),
        "topology.measures[0]",
        &["weight", "> 0"],
    );
}

#[test]
fn negative_weight_is_refused() {
    refused(
        "negative_weight",
        &base_with(
            "measures = [[1, 2], [2, 3], [3, 1]]",
            "measures = [[1, 2], [2, 3, -1.0], [3, 1]]",
        ),
        "topology.measures[1]",
        &["weight", "> 0"],
    );
}

#[test]
fn zero_duration_is_refused() {
    refused(
        "zero_duration",
        &base_with("duration = 1.0", "duration = 0.0"),
        "simulation.duration",
        &["> 0"],
    );
}

#[test]
fn negative_duration_is_refused() {
    refused(
        "negative_duration",
        &base_with("duration = 1.0", "duration = -1.0"),
        "simulation.duration",
        &["> 0"],
    );
}

#[test]
fn zero_period_is_refused() {
    refused(
        "zero_period",
        &base_with(
            "mode = \"continuous\"\nduration = 1.0",
            "mode = \"sampled\"\nduration = 1.0\nperiod = 0.0",
        ),
        "simulation.period",
        &["> 0"],
    );
}

#[test]
fn negative_period_is_refused_even_in_continuous_mode() {
    refused(
        "negative_period",
        &base_with("duration = 1.0", "duration = 1.0\nperiod = -0.1"),
        "simulation.period",
        &["> 0"],
    );
}

#[test]
fn zero_output_interval_is_refused() {
    refused(
        "zero_output_interval",
        &base_with("duration = 1.0", "duration = 1.0\noutput_interval = 0.0"),
        "simulation.output_interval",
        &["> 0"],
    );
}

#[test]
fn zero_tolerance_is_refused() {
    refused(
        "zero_tolerance",
        &base_with("duration = 1.0", "duration = 1.0\ntolerance = 0.0"),
        "simulation.tolerance",
        &["> 0"],
    );
}

#[test]
fn zero_rtol_is_refused() {
    refused(
        "zero_rtol",
        &base_with("duration = 1.0", "duration = 1.0\nrtol = 0.0"),
        "simulation.rtol",
        &["> 0"],
    );
}

#[test]
fn negative_rtol_is_refused() {
    refused(
        "negative_rtol",
        &base_with("duration = 1.0", "duration = 1.0\nrtol = -1e-9"),
        "simulation.rtol",
        &["> 0"],
    );
}

#[test]
fn zero_atol_is_refused() {
    refused(
        "zero_atol",
        &base_with("duration = 1.0", "duration = 1.0\natol = 0.0"),
        "simulation.atol",
        &["> 0"],
    );
}

#[test]
fn zero_runaway_factor_is_refused() {
    refused(
        "zero_runaway",
        &base_with("duration = 1.0", "duration = 1.0\nrunaway_factor = 0.0"),
        "simulation.runaway_factor",
        &["> 0"],
    );
}

#[test]
fn zero_random_radius_is_refused() {
    refused(
        "zero_random_radius",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "random = { region = \"disk\", radius = 0.0, seed = 1 }",
        ),
        "initial.random.radius",
        &["> 0"],
    );
}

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

// Files, output directories and overrides.

#[test]
fn missing_file_is_named() {
    let s = Scratch::new("missing_file");
    let missing = s.path("no-such-scenario.toml");
    let out_dir = s.path("out");
    let name = missing.display().to_string();

    let run = formctl(&[
        "run".as_ref(),
        missing.as_os_str(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    run.expect_code(1).stderr_has(&[&name, "cannot read"]);
    assert!(!out_dir.exists());

    formctl(&["check".as_ref(), missing.as_os_str()])
        .expect_code(1)
        .stderr_has(&[&name]);

    let check = formctl(&["check".as_ref(), "--json".as_ref(), missing.as_os_str()]);
    check.expect_code(1);
    let j = check.json();
    assert_keys(
        &j,
        &[
            "ok",
            "errors",
            "warnings",
            "admissible",
            "spanning_tree",
            "bounds",
            "analysis",
        ],
        "check --json of a missing file",
    );
    assert_eq!(j["ok"], false);
    assert_eq!(j["errors"][0]["field"], "file");
    assert!(
        j["errors"][0]["message"].as_str().unwrap().contains(&name),
        "{j:#}"
    );
}

#[test]
fn output_directory_under_a_regular_file_is_refused() {
    let s = Scratch::new("out_under_file");
    let file = s.write("plain-file", "not a directory\n");
    let out_dir = file.join("run");
    let out = formctl(&[
        "run".as_ref(),
        shipped("polygon-chain").as_os_str(),
        "--set".as_ref(),
        "simulation.duration=1".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    out.expect_code(1)
        .stderr_has(&["--out", &out_dir.display().to_string()]);
    // The file is untouched.
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory\n");
}

#[test]
fn output_directory_that_is_a_regular_file_is_refused() {
    let s = Scratch::new("out_is_file");
    let file = s.write("plain-file", "not a directory\n");
    let out = formctl(&[
        "run".as_ref(),
        shipped("polygon-chain").as_os_str(),
        "--set".as_ref(),
        "simulation.duration=1".as_ref(),
        "--out".as_ref(),
        file.as_os_str(),
    ]);
    out.expect_code(1)
        .stderr_has(&[&file.display().to_string()]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory\n");
}

#[test]
fn reproduce_into_an_unwritable_directory_is_refused() {
    let s = Scratch::new("reproduce_unwritable");
    let file = s.write("plain-file", "x");
    let out_dir = file.join("rep");
    formctl(&[
        "reproduce".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
    ])
    .expect_code(1)
    .stderr_has(&[&out_dir.display().to_string()]);
}

#[test]
fn set_unknown_key_is_refused() {
    let j = refused_with(
        "set_unknown",
        BASE,
        &["controller.kappa=1"],
        "controller.kappa",
        &["unknown key", "kappa", "lambda"],
    );
    assert_eq!(j["bounds"], Value::Null);
}

#[test]
fn set_unknown_table_is_refused() {
    refused_with(
        "set_unknown_table",
        BASE,
        &["solver.steps=3"],
        "solver.steps",
        &["unknown key", "solver"],
    );
}

#[test]
fn set_without_equals_is_refused() {
    refused_with(
        "set_no_equals",
        BASE,
        &["controller.lambda"],
        "--set",
        &["key.path=value"],
    );
}

#[test]
fn set_to_a_bad_value_is_validated() {
    refused_with(
        "set_bad_value",
        BASE,
        &["controller.mu=0"],
        "controller.mu",
        &["zero"],
    );
}

#[test]
fn set_index_out_of_range_is_refused() {
    refused_with(
        "set_index_range",
        BASE,
        &["formation.radii[3]=1.0"],
        "formation.radii[3]",
        &["out of range", "3 entries"],
    );
}

#[test]
fn every_error_is_listed_at_once() {
    // Three independent mistakes: all three are reported.
    let text = base_with("lambda = 0.5", "lambda = -0.5")
        .replace("mu = -1.0", "mu = 0.0")
        .replace("duration = 1.0", "duration = 0.0");
    let j = refused("all_errors", &text, "controller.lambda", &["> 0"]);
    let fields: Vec<&str> = j["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap())
        .collect();
    for want in ["controller.lambda", "controller.mu", "simulation.duration"] {
        assert!(fields.contains(&want), "{want} missing from {fields:?}");
    }
}

#[test]
fn set_with_empty_key_names_set() {
    let s = Scratch::new("set_empty_key");
    let file = s.write("scenario.toml", BASE);
    let check = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        file.as_os_str(),
        "--set".as_ref(),
        "=5".as_ref(),
    ]);
    check.expect_code(1);
    let j = check.json();
    let field = j["errors"][0]["field"].as_str().unwrap();
    assert!(!field.is_empty(), "the error names no field: {j:#}");
}

/// The `[robot]` table and the headings: each bad value refused with its
/// key named, by `run` (nothing written) and `check --json`.
#[test]
fn bad_robot_keys_are_refused_with_the_key_named() {
    let text = std::fs::read_to_string(shipped("robotarium")).unwrap();
    for (k, (set, field, fragment)) in [
        ("robot.projection=0", "robot.projection", "must be > 0"),
        ("robot.projection=-0.05", "robot.projection", "must be > 0"),
        ("robot.max_linear=-1", "robot.max_linear", "must be > 0"),
        ("robot.max_angular=0", "robot.max_angular", "must be > 0"),
        ("robot.axle_length=0.0", "robot.axle_length", "must be > 0"),
        (
            "initial.headings=[0.0, 1.0]",
            "initial.headings",
            "has 2 entries but there are 7 agents",
        ),
        (
            "robot.model=\"single-integrator\"",
            "robot.model",
            "robot.profile names a testbed's differential-drive robots",
        ),
        (
            "robot.profile=\"khepera\"",
            "robot.profile",
            "unknown profile",
        ),
        ("robot.limit_margin=0.7", "robot.limit_margin", "[0, 0.5)"),
        ("robot.bogus=1", "robot.bogus", "unknown key"),
    ]
    .into_iter()
    .enumerate()
    {
        refused_with(&format!("robot-{k}"), &text, &[set], field, &[fragment]);
    }
}
