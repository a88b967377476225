//! `formctl sweep` and `formctl sweep merge`: every row is what `formctl
//! run` measures, the bytes do not depend on shards or threads, bad
//! arguments are refused with the key named and nothing written.

use crate::common::*;
use serde_json::Value;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

mod refused;
mod reproducible;
mod rows;

fn args(items: &[&dyn AsRefOs]) -> Vec<OsString> {
    items.iter().map(|a| a.os()).collect()
}

/// `&str` and paths as command-line arguments.
trait AsRefOs {
    fn os(&self) -> OsString;
}
impl AsRefOs for &str {
    fn os(&self) -> OsString {
        OsString::from(self)
    }
}
impl AsRefOs for PathBuf {
    fn os(&self) -> OsString {
        self.clone().into_os_string()
    }
}

/// `formctl sweep FILE --out DIR --quiet ARGS...`, expecting `code`.
#[track_caller]
fn sweep(file: &Path, out: &Path, extra: &[&str], code: i32) -> Output {
    let mut a = args(&[
        &"sweep",
        &file.to_path_buf(),
        &"--out",
        &out.to_path_buf(),
        &"--quiet",
    ]);
    a.extend(extra.iter().map(OsString::from));
    let o = formctl(&a);
    o.expect_code(code);
    o
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// runs.csv without its last column, `wall_time_s` (checked to be last).
fn runs_without_wall_time(path: &Path) -> String {
    let t = text(path);
    let mut out = String::new();
    for (k, line) in t.lines().enumerate() {
        let (rest, last) = line.rsplit_once(',').expect("a row with commas");
        if k == 0 {
            assert_eq!(last, "wall_time_s", "the last column of {}", path.display());
        } else {
            let w: f64 = last.parse().expect("wall_time_s is a number");
            assert!(w >= 0.0);
        }
        out.push_str(rest);
        out.push('\n');
    }
    out
}

/// The bits of a number written by formctl (an empty field is `None`).
fn bits(field: &str) -> Option<u64> {
    (!field.is_empty()).then(|| field.parse::<f64>().expect("a number").to_bits())
}

fn json_bits(v: &Value) -> Option<u64> {
    v.as_f64().map(f64::to_bits)
}

/// Checks a runs.csv row against the metrics.json of `formctl run` of the
/// same scenario: every metric bit for bit.
#[track_caller]
fn row_matches_metrics(csv: &Csv, r: usize, m: &Value, seed: Option<u64>) {
    let col = |name: &str| csv.rows[r][csv.column(name)].as_str();
    let what = format!("runs.csv row {r}");
    match seed {
        Some(s) => assert_eq!(col("seed"), s.to_string(), "{what} seed"),
        None => assert_eq!(col("seed"), m["seed"].to_string(), "{what} seed"),
    }
    assert_eq!(
        m["seed"]
            .as_u64()
            .map(|s| s.to_string())
            .unwrap_or_default(),
        col("seed")
    );
    assert_eq!(
        bits(col("convergence_time")),
        json_bits(&m["convergence_time"]),
        "{what} convergence_time vs {}",
        m["convergence_time"]
    );
    assert_eq!(
        col("converged"),
        (!m["convergence_time"].is_null() && m["diverged"] == false).to_string(),
        "{what} converged"
    );
    assert_eq!(
        bits(col("final_radial_error_max")),
        json_bits(&m["final"]["radial_error_max"]),
        "{what} final_radial_error_max"
    );
    assert_eq!(
        bits(col("final_spacing_error_max")),
        json_bits(&m["final"]["spacing_error_max"]),
        "{what} final_spacing_error_max"
    );
    assert_eq!(
        bits(col("min_pair_distance")),
        json_bits(&m["min_pair_distance"]["value"]),
        "{what} min_pair_distance"
    );
    assert_eq!(
        bits(col("min_pair_t")),
        json_bits(&m["min_pair_distance"]["t"]),
        "{what} min_pair_t"
    );
    match &m["diverged"] {
        Value::Bool(false) => {
            assert_eq!(col("diverged"), "", "{what} diverged");
            assert_eq!(col("diverged_t"), "", "{what} diverged_t");
        }
        d => {
            let reason = d["reason"].as_str().unwrap();
            let expected = match d["agent"].as_u64() {
                Some(a) => format!("agent {a}: {reason}"),
                None => reason.to_string(),
            };
            assert_eq!(col("diverged"), expected, "{what} diverged");
            assert_eq!(
                bits(col("diverged_t")),
                json_bits(&d["t"]),
                "{what} diverged_t"
            );
        }
    }
    assert_eq!(
        col("steps"),
        m["solver"]["steps"].to_string(),
        "{what} steps"
    );
}

/// `formctl run FILE --set ...` into `dir`; its metrics.json.
fn run_metrics(file: &Path, dir: &Path, sets: &[String], code: i32) -> Value {
    let mut a = args(&[
        &"run",
        &file.to_path_buf(),
        &"--out",
        &dir.to_path_buf(),
        &"--no-plots",
        &"--quiet",
    ]);
    for s in sets {
        a.push("--set".into());
        a.push(s.into());
    }
    formctl(&a).expect_code(code);
    read_json(&dir.join("metrics.json"))
}
