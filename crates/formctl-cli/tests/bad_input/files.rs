//! Bad files, output directories and `--set` overrides.

use super::*;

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
        crate::check_cmd::TOP_KEYS,
        "check --json of a missing file",
    );
    assert_eq!(j["ok"], false);
    assert_eq!(j["errors"][0]["field"], "file");
    assert!(
        j["errors"][0]["message"].as_str().unwrap().contains(&name),
        "{j:#}"
    );
}

/// `check --json` of an unreadable file is the report of a scenario that
/// did not validate (`CheckReport::invalid`), so its keys, and its error's,
/// are those of a real report: a valid scenario's and an invalid one's.
/// What a file it cannot read cannot say is null.
#[test]
fn missing_file_json_has_the_keys_of_a_real_report() {
    let s = Scratch::new("missing_file_keys");
    let check_json = |file: &std::path::Path, code: i32| {
        let out = formctl(&["check".as_ref(), "--json".as_ref(), file.as_os_str()]);
        out.expect_code(code);
        out.json()
    };
    let unread = check_json(&s.path("no-such-scenario.toml"), 1);
    let valid = check_json(&s.write("valid.toml", BASE), 0);
    let invalid = check_json(
        &s.write("invalid.toml", &base_with("lambda = 0.5", "lambda = -0.5")),
        1,
    );
    assert_eq!(keys(&unread), keys(&valid), "{unread:#}\n{valid:#}");
    assert_eq!(keys(&unread), keys(&invalid), "{unread:#}\n{invalid:#}");
    assert_eq!(
        keys(&unread["errors"][0]),
        keys(&invalid["errors"][0]),
        "{unread:#}\n{invalid:#}"
    );
    for key in keys(&valid) {
        if !["ok", "errors", "warnings"].contains(&key.as_str()) {
            assert!(unread[&key].is_null(), "{key}: {unread:#}");
            assert!(!valid[&key].is_null(), "{key}: {valid:#}");
        }
    }
    assert_eq!(unread["ok"], false);
    assert_eq!(unread["warnings"], Value::Array(Vec::new()));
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
