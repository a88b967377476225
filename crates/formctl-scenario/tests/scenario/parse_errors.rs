//! Refusals before the meaning: TOML syntax, unknown keys and wrong types
//! (with line and column), non-finite numbers by key, and every error of a
//! document reported at once.

use super::*;

// ------------------------------------------------------ TOML-level errors

#[test]
fn syntax_error_has_line_and_column() {
    let text = "name = \"t\"\n[controller\nlambda = 1\n";
    assert_error(text, "syntax", "line 2, column");
}

#[test]
fn syntax_error_duplicate_key() {
    let text = with(
        "controller",
        "lambda = 0.5\nlambda = 0.6\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
    );
    assert_error(&text, "syntax", "line 4");
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = with(
        "controller",
        "lambda = 0.5\ngamma = 1.0\nmu = -1.0\nc = 1.1\nlamda = 0.5\n",
    );
    let line = text.lines().position(|l| l.starts_with("lamda")).unwrap() + 1;
    let errs = assert_error(&text, "controller.lamda", "unknown field `lamda`");
    assert!(
        errs.errors()[0]
            .message
            .contains(&format!("line {line}, column 1")),
        "{errs}"
    );
    assert_eq!(errs.len(), 1);
}

#[test]
fn unknown_top_level_key_and_table() {
    assert_error(
        &format!("colour = 1\n{}", doc(&[])),
        "colour",
        "unknown field `colour`",
    );
    assert_error(
        &format!("{}[extras]\nx = 1\n", doc(&[])),
        "extras",
        "unknown field `extras`",
    );
}

#[test]
fn unknown_key_inside_inline_table() {
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 3.0, seed = 1, sead = 2 }\n",
    );
    assert_error(&text, "initial.random.sead", "unknown field `sead`");
}

#[test]
fn wrong_type_is_located() {
    let text = with("simulation", "duration = \"long\"\n");
    assert_error(&text, "simulation.duration", "line ");
    let text = with(
        "formation",
        "preset = \"polygon\"\ncount = 6.5\nradius = 1.0\n",
    );
    assert_error(&text, "formation.count", "line ");
    let text = with(
        "formation",
        "radii = [1.0, \"two\", 3.0]\nangles = [0.0, 1.0, 2.0]\n",
    );
    assert_error(&text, "formation.radii[1]", "line ");
}

// ------------------------------------------------------ non-finite numbers

#[test]
fn nan_and_infinity_are_refused_by_key() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = 1.0\nmu = nan\nc = 1.1\n",
        ),
        "controller.mu",
        "finite",
    );
    assert_error(
        &with(
            "controller",
            "lambda = inf\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.lambda",
        "finite",
    );
    assert_error(
        &with(
            "formation",
            "radii = [1.0, inf, 1.0]\nangles = [0.0, 2.0, 4.0]\n",
        ),
        "formation.radii[1]",
        "finite",
    );
    assert_error(
        &with(
            "formation",
            "points = [[-inf, 0.0], [0.0, 1.0], [-1.0, 0.0]]\n",
        ),
        "formation.points[0]",
        "finite",
    );
    assert_error(
        &with("simulation", "duration = nan\n"),
        "simulation.duration",
        "finite",
    );
    assert_error(
        &with("target", "motion = \"linear\"\nvelocity = [0.1, nan]\n"),
        "target.velocity",
        "finite",
    );
    assert_error(
        &with(
            "initial",
            "positions = [[2.0, 0.0], [0.0, inf], [-2.0, 0.0]]\n",
        ),
        "initial.positions[1]",
        "finite",
    );
}

// ------------------------------------------------------ all errors at once

#[test]
fn every_error_is_reported_at_once() {
    let text = doc(&[
        (
            "controller",
            Some("lambda = 0.0\ngamma = 1.0\nmu = 0.0\nc = 1.1\n"),
        ),
        ("topology", Some("measures = [[1, 1], [2, 3], [3, 9]]\n")),
        ("target", Some("motion = \"zigzag\"\n")),
        ("simulation", Some("mode = \"sampled\"\nduration = -1.0\n")),
    ]);
    let errs = errors(&text);
    let fields: Vec<&str> = errs.iter().map(|e| e.field.as_str()).collect();
    for f in [
        "controller.lambda",
        "controller.mu",
        "topology.measures[0]",
        "topology.measures[2]",
        "target.motion",
        "simulation.duration",
        "simulation.period",
    ] {
        assert!(fields.contains(&f), "missing {f} in {fields:?}");
    }
    // Display: one line per error, `field: message`.
    let shown = errs.to_string();
    assert_eq!(shown.lines().count(), errs.len());
    assert!(shown.lines().any(|l| l.starts_with("controller.mu: ")));
}

#[test]
fn empty_document() {
    let errs = errors("");
    for f in [
        "name",
        "controller",
        "formation",
        "topology",
        "target",
        "initial",
        "simulation",
    ] {
        assert!(errs.find(f).is_some(), "{errs}");
    }
}

#[test]
fn missing_file_names_the_path() {
    let path = repo().join("scenarios/does-not-exist.toml");
    let errs = load_scenario(&path).unwrap_err();
    assert_eq!(errs.errors()[0].field, "file");
    assert!(
        errs.errors()[0].message.contains("does-not-exist.toml"),
        "{errs}"
    );
}
