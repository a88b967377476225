//! `[initial]`: given positions, random draws, seeds and their record.

use super::*;

// --------------------------------------------------------------- initial

#[test]
fn positions_length_mismatch() {
    assert_error(
        &with("initial", "positions = [[2.0, 0.0], [0.0, 2.0]]\n"),
        "initial.positions",
        "has 2 entries but there are 3 agents",
    );
}

#[test]
fn agent_on_the_target() {
    assert_error(
        &with(
            "initial",
            "positions = [[2.0, 0.0], [0.0, 0.0], [-2.0, 0.0]]\n",
        ),
        "initial.positions[1]",
        "agent 2 starts on the target",
    );
    let text = doc(&[
        ("target", Some("motion = \"static\"\nstart = [2.0, 0.0]\n")),
        (
            "initial",
            Some("positions = [[2.0, 0.0], [0.0, 1.0], [-2.0, 0.0]]\n"),
        ),
    ]);
    assert_error(
        &text,
        "initial.positions[0]",
        "agent 1 starts on the target",
    );
}

#[test]
fn unknown_region_and_region_keys() {
    assert_error(
        &with("initial", "random = { region = \"triangle\", seed = 1 }\n"),
        "initial.random.region",
        "unknown region `triangle`",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", radius = 1.0, half_width = 1.0, seed = 1 }\n",
        ),
        "initial.random.radius",
        "not used by region square",
    );
    assert_error(
        &with("initial", "random = { region = \"disk\", seed = 1 }\n"),
        "initial.random.radius",
        "missing",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"disk\", radius = -1.0, seed = 1 }\n",
        ),
        "initial.random.radius",
        "> 0",
    );
}

#[test]
fn seed_is_required_and_non_negative() {
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0 }\n",
        ),
        "initial.random.seed",
        "missing",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0, seed = -3 }\n",
        ),
        "initial.random.seed",
        ">= 0",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0, seed = 3, stream = -1 }\n",
        ),
        "initial.random.stream",
        ">= 0",
    );
}

#[test]
fn initial_alternatives() {
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 1.0, seed = 1 }\npositions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\n",
    );
    assert_error(&text, "initial", "found both");
    assert_error(&with("initial", ""), "initial", "none of random, positions");
    assert_error(&doc(&[("initial", None)]), "initial", "missing table");
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 1.0, seed = 1 }\nseed = 1\n",
    );
    assert_error(&text, "initial.seed", "only allowed next to positions");
}

#[test]
fn recorded_seed_next_to_positions() {
    let s = ok(&with(
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\nseed = 42\n",
    ));
    assert_eq!(s.seed(), Some(42));
    assert!(matches!(s.initial_spec(), InitialSpec::Positions(_)));
    let text = with(
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\nseed = 42\ngenerated_from = { region = \"disk\", radius = 1.0, seed = 41 }\n",
    );
    assert_error(&text, "initial.seed", "must agree");
}
