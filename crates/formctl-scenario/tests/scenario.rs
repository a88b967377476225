//! Scenario files: every refusal names its key and reason; shipped files
//! parse; the resolved TOML round-trips; `--set` overrides.

use std::path::{Path, PathBuf};

use formctl_core::{Gains, Vec2};
use formctl_scenario::scenario::{
    KNOWN_KEYS, PAPER_CONTINUOUS, PAPER_SAMPLED, SHIPPED, Scenario, ScenarioErrors, apply_override,
    apply_overrides, load_scenario, load_scenario_with_overrides, paper_scenario, parse_scenario,
    parse_scenario_with_overrides,
};
use formctl_sim::{FormationSpec, InitialSpec, Mode, Region, TargetMotion};

mod controller;
mod formation;
mod initial;
mod overrides;
mod parse_errors;
mod round_trip;
mod shipped;
mod simulation;
mod target;
mod topology;

// ---------------------------------------------------------------- helpers

const SECTIONS: [(&str, &str); 7] = [
    ("name", "name = \"test\"\n"),
    (
        "controller",
        "lambda = 0.5\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
    ),
    (
        "formation",
        "points = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]\n",
    ),
    ("topology", "preset = \"ring\"\n"),
    ("target", "motion = \"static\"\n"),
    (
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.5]]\n",
    ),
    ("simulation", "duration = 10.0\n"),
];

/// A valid three-agent document with some sections replaced (`None`: the
/// section is left out).
fn doc(replace: &[(&str, Option<&str>)]) -> String {
    let mut out = String::new();
    for (name, body) in SECTIONS {
        let body = match replace.iter().find(|(n, _)| *n == name) {
            Some((_, None)) => continue,
            Some((_, Some(b))) => b,
            None => body,
        };
        if name == "name" {
            out.push_str(body);
        } else {
            out.push_str(&format!("[{name}]\n{body}"));
        }
    }
    out
}

fn with(section: &str, body: &str) -> String {
    doc(&[(section, Some(body))])
}

fn errors(text: &str) -> ScenarioErrors {
    match parse_scenario(text) {
        Ok(_) => panic!("expected errors, the scenario was accepted:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts some error names `field` and has `fragment` in its message.
#[track_caller]
fn assert_error(text: &str, field: &str, fragment: &str) -> ScenarioErrors {
    let errs = errors(text);
    assert!(!errs.is_empty());
    assert!(
        errs.iter()
            .any(|e| e.field == field && e.message.contains(fragment)),
        "no error on `{field}` containing {fragment:?}; got:\n{errs}\n--- document:\n{text}"
    );
    errs
}

fn ok(text: &str) -> Scenario {
    match parse_scenario(text) {
        Ok(s) => s,
        Err(e) => panic!("expected a valid scenario, got:\n{e}\n--- document:\n{text}"),
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bits(points: &[Vec2]) -> Vec<(u64, u64)> {
    points
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect()
}

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn base_document_is_valid() {
    let s = ok(&doc(&[]));
    assert_eq!(s.name(), "test");
    assert_eq!(s.agents(), 3);
    assert_eq!(s.topology().edges().len(), 3);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
}
