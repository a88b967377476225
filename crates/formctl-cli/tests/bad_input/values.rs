//! Bad values: TOML itself, non-finite numbers, gains, non-positive values,
//! and the `[robot]` keys.

use super::*;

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
