//! Bad input is refused before anything runs: exit code 1, the key and the
//! reason on stderr (`run`) and in `errors[].field` (`check --json`), no
//! panic, and no output directory.

use crate::common::*;
use serde_json::Value;

mod files;
mod structure;
mod values;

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
        crate::check_cmd::TOP_KEYS,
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
