//! `formctl init` and `formctl presets`.

use crate::common::*;

#[test]
fn init_prints_a_scenario_that_checks() {
    let s = Scratch::new("init_default");
    let out = formctl(&["init"]);
    out.expect_code(0);
    assert!(out.stdout.contains("[controller]"), "{}", out.stdout);
    let file = s.write("init.toml", &out.stdout);
    formctl(&["check".as_ref(), file.as_os_str()]).expect_code(0);
    // The default starter is the paper's continuous case.
    let shipped_text = std::fs::read_to_string(shipped("paper-continuous")).unwrap();
    assert_eq!(out.stdout, shipped_text);
}

#[test]
fn every_starter_listed_by_presets_checks() {
    let s = Scratch::new("init_all");
    let presets = formctl(&["presets"]);
    presets.expect_code(0);
    let starters: Vec<String> = presets
        .stdout
        .lines()
        .skip_while(|l| !l.starts_with("starter scenarios"))
        .skip(1)
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty())
        .collect();
    assert!(starters.len() >= 6, "starters: {starters:?}");
    for name in &starters {
        let out = formctl(&["init", "--preset", name]);
        out.expect_code(0);
        let file = s.write(&format!("{name}.toml"), &out.stdout);
        let check = formctl(&["check".as_ref(), "--json".as_ref(), file.as_os_str()]);
        check.expect_code(0);
        assert_eq!(check.json()["ok"], true, "{name}");
        // The starter is the shipped file of that name.
        let shipped_text = std::fs::read_to_string(shipped(name)).unwrap();
        assert_eq!(out.stdout, shipped_text, "init --preset {name}");
    }
    // `NAME.toml` is accepted too.
    formctl(&["init", "--preset", "star.toml"]).expect_code(0);
}

#[test]
fn init_unknown_preset_exits_1() {
    let out = formctl(&["init", "--preset", "nope"]);
    out.expect_code(1).stderr_has(&["nope", "paper-continuous"]);
    assert!(out.stdout.is_empty(), "{}", out.stdout);
}

#[test]
fn presets_lists_every_shape_graph_and_motion() {
    let out = formctl(&["presets"]);
    out.expect_code(0);
    let names: Vec<&str> = out
        .stdout
        .lines()
        .filter(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for want in [
        "big-dipper",
        "polygon",
        "ring",
        "chain",
        "star",
        "complete",
        "static",
        "linear",
        "sine",
        "circle",
        "waypoints",
        "paper-continuous",
        "paper-sampled",
    ] {
        assert!(
            names.contains(&want),
            "presets does not list {want}:\n{}",
            out.stdout
        );
    }
}
