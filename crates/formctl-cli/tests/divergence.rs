//! A diverging run: exit code 3, the divergence in metrics.json, and only
//! finite numbers written.

use crate::common::*;
use std::path::Path;

/// Runs a scenario expected to diverge, with figures, and checks the
/// outputs. Returns metrics.json.
#[track_caller]
fn diverges(test: &str, file: &Path, sets: &[&str]) -> serde_json::Value {
    let s = Scratch::new(test);
    let dir = s.path("out");
    let mut args: Vec<std::ffi::OsString> = vec![
        "run".into(),
        file.into(),
        "--out".into(),
        dir.clone().into(),
    ];
    for set in sets {
        args.push("--set".into());
        args.push(set.into());
    }
    let out = formctl(&args);
    out.expect_code(3);
    assert!(out.stdout.contains("DIVERGED"), "{}", out.stdout);
    for f in [
        "scenario.toml",
        "trajectory.csv",
        "errors.csv",
        "metrics.json",
    ] {
        assert!(dir.join(f).is_file(), "a diverged run still writes {f}");
    }
    let m = read_json(&dir.join("metrics.json"));
    let d = &m["diverged"];
    assert!(d.is_object(), "diverged is not an object: {d}");
    let t = f(&d["t"], "diverged.t");
    assert!(
        t > 0.0 && t <= f(&m["duration"], "duration"),
        "diverged.t = {t}"
    );
    let reason = d["reason"].as_str().expect("diverged.reason is a string");
    assert!(!reason.is_empty());
    assert!(
        d["agent"].is_null()
            || d["agent"]
                .as_u64()
                .is_some_and(|a| a >= 1 && a <= m["agents"].as_u64().unwrap()),
        "diverged.agent = {}",
        d["agent"]
    );
    // What was recorded stops at (or before) the divergence.
    assert!(f(&m["final"]["t"], "final.t") <= t);
    for name in ["trajectory.csv", "errors.csv"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let lower = text.to_ascii_lowercase();
        assert!(
            !lower.contains("nan") && !lower.contains("inf"),
            "{name} of a diverged run holds a non-finite number"
        );
        let csv = Csv::read(&dir.join(name));
        assert!(!csv.rows.is_empty(), "{name} has no record");
        for (r, row) in csv.rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                if v.is_empty() {
                    continue;
                }
                let x: f64 = v
                    .parse()
                    .unwrap_or_else(|_| panic!("{name} row {r} column {c}: {v:?}"));
                assert!(x.is_finite(), "{name} row {r} column {c}: {v}");
            }
        }
    }
    // metrics.json is valid JSON (no NaN literal) and its numbers finite or null.
    fn finite(v: &serde_json::Value) {
        match v {
            serde_json::Value::Number(n) => assert!(n.as_f64().unwrap().is_finite()),
            serde_json::Value::Array(a) => a.iter().for_each(finite),
            serde_json::Value::Object(o) => o.values().for_each(finite),
            _ => {}
        }
    }
    finite(&m);
    assert!(read(&dir.join("trajectories.png")).starts_with(PNG_SIGNATURE));
    m
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

#[test]
fn negative_c_diverges_with_exit_3() {
    let m = diverges(
        "diverge_c",
        &shipped("paper-continuous"),
        &["controller.c=-0.5"],
    );
    assert_eq!(m["mode"], "continuous");
}

#[test]
fn huge_period_diverges_with_exit_3() {
    let m = diverges(
        "diverge_period",
        &shipped("paper-sampled"),
        &["simulation.period=3"],
    );
    assert_eq!(m["mode"], "sampled");
}

#[test]
fn diverged_run_is_reproducible() {
    let s = Scratch::new("diverge_repro");
    let file = shipped("paper-continuous");
    let mut outputs = Vec::new();
    for name in ["a", "b"] {
        let dir = s.path(name);
        formctl(&[
            "run".as_ref(),
            file.as_os_str(),
            "--set".as_ref(),
            "controller.c=-0.5".as_ref(),
            "--no-plots".as_ref(),
            "--quiet".as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
        ])
        .expect_code(3);
        outputs.push(read(&dir.join("trajectory.csv")));
    }
    assert!(outputs[0] == outputs[1], "two diverging runs differ");
}
