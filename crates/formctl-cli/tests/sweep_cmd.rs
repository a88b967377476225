//! `formctl sweep` and `formctl sweep merge`: every row is what `formctl
//! run` measures, the bytes do not depend on shards or threads, bad
//! arguments are refused with the key named and nothing written.

use crate::common::*;
use serde_json::Value;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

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

#[test]
fn one_point_one_seed_equals_formctl_run_bit_for_bit() {
    let s = Scratch::new("sweep-one");
    let file = shipped("paper-continuous");
    // The base's own seed (no --seeds), and an explicit one-seed range.
    sweep(&file, &s.path("a"), &["--no-plots"], 0);
    sweep(&file, &s.path("b"), &["--no-plots", "--seeds", "7..8"], 0);
    let m = run_metrics(&file, &s.path("run"), &[], 0);
    assert!(
        !m["convergence_time"].is_null(),
        "the paper's continuous case converges, so the time is compared too"
    );
    for d in ["a", "b"] {
        let csv = Csv::read(&s.path(d).join("runs.csv"));
        assert_eq!(csv.rows.len(), 1);
        assert_eq!(csv.rows[0][0], "0", "run index");
        row_matches_metrics(&csv, 0, &m, Some(7));
        assert_eq!(
            csv.rows[0][csv.column("winding_ok")],
            "true",
            "seed 7's winding is the formation's (formctl check says so)"
        );
    }
}

#[test]
fn every_row_equals_formctl_run_with_its_overrides() {
    let s = Scratch::new("sweep-rows");
    let file = shipped("paper-sampled");
    // Two periods, one of which diverges, and three seeds: each row must be
    // the run with `--set simulation.period=h --set initial.random.seed=s`.
    sweep(
        &file,
        &s.path("sw"),
        &[
            "--no-plots",
            "--vary",
            "simulation.period=0.1,0.25",
            "--seeds",
            "5..8",
        ],
        0,
    );
    let csv = Csv::read(&s.path("sw").join("runs.csv"));
    assert_eq!(
        csv.header,
        [
            "run",
            "simulation.period",
            "seed",
            "converged",
            "convergence_time",
            "final_radial_error_max",
            "final_spacing_error_max",
            "min_pair_distance",
            "min_pair_t",
            "diverged",
            "diverged_t",
            "winding_ok",
            "steps",
            "engine",
            "wall_time_s"
        ]
    );
    assert_eq!(csv.rows.len(), 6);
    // All six on the ensemble engine (one batch, lanes of two periods).
    assert!(
        csv.rows
            .iter()
            .all(|r| r[csv.column("engine")] == "ensemble")
    );
    let mut diverged = 0;
    for r in 0..6 {
        let (h, seed) = (["0.1", "0.25"][r / 3], 5 + (r % 3) as u64);
        assert_eq!(csv.rows[r][0], r.to_string());
        assert_eq!(
            csv.rows[r][1], h,
            "run {r}: point-major order, seeds fastest"
        );
        let m = run_metrics(
            &file,
            &s.path(&format!("run{r}")),
            &[
                format!("simulation.period={h}"),
                format!("initial.random.seed={seed}"),
            ],
            if h == "0.25" { 3 } else { 0 },
        );
        row_matches_metrics(&csv, r, &m, Some(seed));
        diverged += usize::from(!csv.rows[r][csv.column("diverged")].is_empty());
    }
    assert_eq!(
        diverged, 3,
        "h = 0.25 is beyond h* = 0.1447: every seed diverges"
    );
}

#[test]
fn grid_is_the_cartesian_product_in_order() {
    let s = Scratch::new("sweep-grid");
    let file = shipped("paper-sampled");
    sweep(
        &file,
        &s.path("g"),
        &[
            "--no-plots",
            "--set",
            "simulation.duration=2",
            "--vary",
            "controller.c=1.5,1.1",
            "--vary",
            "simulation.period=0.01:1:3:log",
            "--vary",
            "topology.preset=ring,complete",
        ],
        0,
    );
    let csv = Csv::read(&s.path("g").join("runs.csv"));
    assert_eq!(
        &csv.header[1..4],
        ["controller.c", "simulation.period", "topology.preset"]
    );
    let mut expect = Vec::new();
    for c in ["1.5", "1.1"] {
        for h in ["0.01", "0.1", "1"] {
            for t in ["ring", "complete"] {
                expect.push(vec![c.to_string(), h.to_string(), t.to_string()]);
            }
        }
    }
    let got: Vec<Vec<String>> = csv.rows.iter().map(|r| r[1..4].to_vec()).collect();
    assert_eq!(
        got, expect,
        "the last key varies fastest; 0.01:1:3:log is 0.01, 0.1, 1"
    );
    // Without --seeds every run keeps the base's seed.
    assert!(csv.rows.iter().all(|r| r[csv.column("seed")] == "7"));
    let def = text(&s.path("g").join("sweep.toml"));
    assert!(def.contains("values = [0.01, 0.1, 1.0]"), "{def}");
    assert!(def.contains("values = [\"ring\", \"complete\"]"), "{def}");
}

#[test]
fn shards_merge_to_the_unsharded_bytes() {
    let s = Scratch::new("sweep-shards");
    let file = shipped("paper-sampled");
    let common = [
        "--set",
        "simulation.duration=20",
        "--vary",
        "simulation.period=0.05,0.1,0.16",
        "--seeds",
        "0..5",
    ];
    sweep(&file, &s.path("whole"), &common, 0);
    let sharded = s.path("sharded");
    for k in 0..4 {
        let shard = format!("{k}/4");
        let mut a = common.to_vec();
        a.extend(["--shard", &shard]);
        sweep(&file, &sharded, &a, 0);
        assert!(sharded.join(format!("runs.{k}-of-4.csv")).is_file());
        assert!(
            !sharded.join("summary.md").exists(),
            "a shard writes no summary"
        );
    }
    // Shard 1 of 4 holds runs 1, 5, 9, 13.
    let shard1 = Csv::read(&sharded.join("runs.1-of-4.csv"));
    let idx: Vec<&str> = shard1.rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(idx, ["1", "5", "9", "13"]);
    formctl(&args(&[&"sweep", &"merge", &sharded, &"--quiet"])).expect_code(0);
    let whole = s.path("whole");
    for f in ["sweep.toml", "summary.md"] {
        assert!(
            bytes(&whole.join(f)) == bytes(&sharded.join(f)),
            "{f} differs after merge"
        );
    }
    assert_eq!(
        runs_without_wall_time(&whole.join("runs.csv")),
        runs_without_wall_time(&sharded.join("runs.csv"))
    );
    let figures: Vec<String> = std::fs::read_dir(&whole)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect();
    for f in &figures {
        assert!(
            bytes(&whole.join(f)) == bytes(&sharded.join(f)),
            "figure {f} differs after merge"
        );
    }
}

#[test]
fn merge_refuses_missing_incomplete_and_foreign_shards() {
    let s = Scratch::new("sweep-merge-bad");
    let file = shipped("paper-sampled");
    let dir = s.path("d");
    let base = [
        "--no-plots",
        "--set",
        "simulation.duration=5",
        "--seeds",
        "0..4",
    ];
    let shard = |k: u64, extra: &[&str]| {
        let sh = format!("{k}/3");
        let mut a = base.to_vec();
        a.extend(extra);
        a.extend(["--shard", &sh]);
        sweep(&file, &dir, &a, 0);
    };
    shard(0, &[]);
    shard(2, &[]);
    formctl(&args(&[&"sweep", &"merge", &dir]))
        .expect_code(1)
        .stderr_has(&["shard(s) 1 of 3 are missing"]);
    assert!(
        !dir.join("runs.csv").exists(),
        "a refused merge writes nothing"
    );
    // Shard 1 of another sweep (another duration).
    shard(1, &["--set", "simulation.period=0.05"]);
    formctl(&args(&[&"sweep", &"merge", &dir]))
        .expect_code(1)
        .stderr_has(&["shard 1/3 is of another sweep"]);
    // The right shard 1, then marked incomplete by hand.
    shard(1, &[]);
    let p = dir.join("sweep.1-of-3.toml");
    let t = text(&p).replace("complete = true", "complete = false");
    std::fs::write(&p, t).unwrap();
    formctl(&args(&[&"sweep", &"merge", &dir]))
        .expect_code(1)
        .stderr_has(&["shard 1/3 is incomplete"]);
    shard(1, &[]);
    // A row removed from shard 2.
    let p = dir.join("runs.2-of-3.csv");
    let t = text(&p);
    let cut: Vec<&str> = t.lines().take(1).collect();
    std::fs::write(&p, cut.join("\n") + "\n").unwrap();
    formctl(&args(&[&"sweep", &"merge", &dir]))
        .expect_code(1)
        .stderr_has(&["runs.2-of-3.csv", "has 0 rows", "has 1"]);
    shard(2, &[]);
    formctl(&args(&[&"sweep", &"merge", &dir, &"--no-plots"])).expect_code(0);
    assert_eq!(Csv::read(&dir.join("runs.csv")).rows.len(), 4);
}

#[test]
fn thread_counts_give_the_same_bytes() {
    let s = Scratch::new("sweep-threads");
    let file = shipped("paper-sampled");
    let mut outs = Vec::new();
    for t in ["1", "2", "4"] {
        let d = s.path(&format!("t{t}"));
        sweep(
            &file,
            &d,
            &[
                "--no-plots",
                "--threads",
                t,
                "--set",
                "simulation.duration=20",
                "--vary",
                "simulation.period=0.08,0.16",
                "--seeds",
                "0..12",
            ],
            0,
        );
        outs.push((
            runs_without_wall_time(&d.join("runs.csv")),
            bytes(&d.join("summary.md")),
            bytes(&d.join("sweep.toml")),
        ));
    }
    assert!(
        outs[0] == outs[1] && outs[1] == outs[2],
        "threads 1, 2 and 4 differ"
    );
}

#[test]
fn sweep_toml_runs_again_to_the_same_bytes() {
    let s = Scratch::new("sweep-rerun");
    let file = shipped("paper-sampled");
    let first = s.path("first");
    sweep(
        &file,
        &first,
        &[
            "--no-plots",
            "--set",
            "simulation.duration=10",
            "--mode",
            "continuous",
            "--vary",
            "controller.c=1.1:2.1:3",
            "--seeds",
            "3..5",
        ],
        0,
    );
    let second = s.path("second");
    sweep(&first.join("sweep.toml"), &second, &["--no-plots"], 0);
    for f in ["sweep.toml", "summary.md"] {
        assert!(
            bytes(&first.join(f)) == bytes(&second.join(f)),
            "{f} differs on rerun"
        );
    }
    assert_eq!(
        runs_without_wall_time(&first.join("runs.csv")),
        runs_without_wall_time(&second.join("runs.csv"))
    );
    let def = text(&first.join("sweep.toml"));
    assert!(
        def.contains("mode = \"continuous\""),
        "--mode is folded into the base:\n{def}"
    );
    assert!(
        def.contains("duration = 10"),
        "--set is folded into the base:\n{def}"
    );
    // --seeds on the command line replaces the file's.
    let third = s.path("third");
    sweep(
        &first.join("sweep.toml"),
        &third,
        &["--no-plots", "--seeds", "4..5"],
        0,
    );
    let csv = Csv::read(&third.join("runs.csv"));
    assert_eq!(csv.rows.len(), 3);
    assert!(csv.rows.iter().all(|r| r[csv.column("seed")] == "4"));
}

#[test]
fn summary_numbers_agree_with_the_rows() {
    let s = Scratch::new("sweep-summary");
    let file = shipped("paper-continuous");
    let d = s.path("d");
    sweep(
        &file,
        &d,
        &[
            "--no-plots",
            "--set",
            "simulation.duration=40",
            "--seeds",
            "0..12",
        ],
        0,
    );
    let csv = Csv::read(&d.join("runs.csv"));
    let n = csv.rows.len() as f64;
    let k = csv
        .rows
        .iter()
        .filter(|r| r[csv.column("converged")] == "true")
        .count() as f64;
    let bad = csv
        .rows
        .iter()
        .filter(|r| r[csv.column("winding_ok")] == "false")
        .count() as f64;
    assert!(k > 0.0 && k < n, "a mixed sample: {k} of {n} converged");
    // Wilson's interval, computed here independently.
    let z = 1.959963984540054f64;
    let p = k / n;
    let c = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let h = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    let summary = text(&d.join("summary.md"));
    let expected = format!(
        "| 0 | 12 | {:.1}% | {:.1}–{:.1}% | 0.0% | {:.1}% | {:.1}% |",
        100.0 * p,
        100.0 * (c - h),
        100.0 * (c + h),
        100.0 * bad / n,
        100.0 * k / (n - bad)
    );
    assert!(summary.contains(&expected), "no {expected:?} in\n{summary}");
    // Every converging run has the winding of the formation (the converse
    // the paper-notes state: a wrong winding never converges).
    for r in &csv.rows {
        if r[csv.column("converged")] == "true" {
            assert_eq!(r[csv.column("winding_ok")], "true");
        }
    }
}

#[cfg(feature = "parquet")]
#[test]
fn parquet_shards_merge_to_the_csv_summary() {
    let s = Scratch::new("sweep-parquet");
    let file = shipped("paper-sampled");
    let common = [
        "--no-plots",
        "--set",
        "simulation.duration=10",
        "--vary",
        "simulation.period=0.05,0.1",
        "--seeds",
        "0..3",
    ];
    sweep(&file, &s.path("csv"), &common, 0);
    let pq = s.path("pq");
    for k in 0..2 {
        let sh = format!("{k}/2");
        let mut a = common.to_vec();
        a.extend(["--format", "parquet", "--shard", &sh]);
        sweep(&file, &pq, &a, 0);
    }
    formctl(&args(&[&"sweep", &"merge", &pq, &"--no-plots", &"--quiet"])).expect_code(0);
    assert!(pq.join("runs.parquet").is_file());
    assert!(
        bytes(&s.path("csv").join("summary.md")) == bytes(&pq.join("summary.md")),
        "the summary from Parquet shards differs from the CSV one"
    );
}

/// Refused: exit 1, the key (and any other fragment) on stderr, nothing
/// written.
#[track_caller]
fn refused(file: &Path, extra: &[&str], fragments: &[&str]) {
    let s = Scratch::new("sweep-refused");
    let out = s.path("never");
    let o = sweep(file, &out, extra, 1);
    o.stderr_has(fragments);
    assert!(!out.exists(), "a refused sweep created {}", out.display());
}

#[test]
fn bad_vary_is_refused_with_the_key_named() {
    let f = shipped("paper-sampled");
    for (vary, fragments) in [
        (
            "controler.c=1,2",
            &["controler.c", "unknown key `controler`"][..],
        ),
        (
            "controller.gain=1,2",
            &["controller.gain", "unknown key `gain`"],
        ),
        ("name=a,b", &["name: cannot be varied"]),
        (
            "output.fps=10,20",
            &["output.fps: cannot be varied", "animation"],
        ),
        (
            "initial.random.seed=1,2",
            &["initial.random.seed: cannot be varied", "--seeds"],
        ),
        (
            "controller=1,2",
            &["controller: cannot be varied: it is a table"],
        ),
        (
            "formation.radii=1,2",
            &[
                "formation.radii: cannot be varied as a whole",
                "formation.radii[0]",
            ],
        ),
        ("simulation.period=0.1,abc", &["simulation.period", "abc"]),
        (
            "simulation.period=0.1,,0.2",
            &["simulation.period", "value 2 of the list", "empty"],
        ),
        (
            "simulation.period=0.1,0.1",
            &["simulation.period", "listed twice"],
        ),
        ("simulation.period=0.1,-0.2", &["simulation.period", "-0.2"]),
        (
            "simulation.period=0.1,nan",
            &["simulation.period", "not finite"],
        ),
        (
            "simulation.period=0.2:0.1:3",
            &["simulation.period", "reversed"],
        ),
        (
            "simulation.period=0.1:0.1:3",
            &["simulation.period", "empty"],
        ),
        (
            "simulation.period=0.1:0.2:1",
            &["simulation.period", "n >= 2"],
        ),
        (
            "simulation.period=0.1:0.2:0",
            &["simulation.period", "n >= 2"],
        ),
        (
            "simulation.period=0.1:0.2:2.5",
            &["simulation.period", "`2.5` is not a whole number"],
        ),
        (
            "simulation.period=0.1:x:3",
            &[
                "simulation.period",
                "the end of the range `x` is not a number",
            ],
        ),
        (
            "simulation.period=-1:1:3:log",
            &["simulation.period", "cannot reach or cross 0"],
        ),
        (
            "simulation.period=0:1:3:log",
            &["simulation.period", "cannot reach or cross 0"],
        ),
        (
            "simulation.period=0.1:1:3:lin",
            &["simulation.period", "may only be `log`"],
        ),
        (
            "simulation.period=1:2:3:log:x",
            &["simulation.period", "is not a range"],
        ),
        ("simulation.period", &["--vary", "KEY=SPEC"]),
        ("simulation.period=", &["simulation.period", "no values"]),
        ("=0.1,0.2", &["--vary", "no key"]),
        ("formation.radii[9]=1,2", &["formation.radii[9]"]),
    ] {
        refused(&f, &["--vary", vary], fragments);
    }
    refused(
        &f,
        &[
            "--vary",
            "simulation.period=0.1,0.2",
            "--vary",
            "simulation.period=0.3,0.4",
        ],
        &["simulation.period: is varied twice"],
    );
    // A value that validates at one point but not at another names both.
    refused(
        &f,
        &[
            "--vary",
            "controller.lambda=0.5,-1",
            "--vary",
            "simulation.period=0.1,0.2",
        ],
        &[
            "controller.lambda",
            "(at controller.lambda = -1, simulation.period = 0.1)",
        ],
    );
}

#[test]
fn bad_seeds_shard_and_threads_are_refused() {
    let f = shipped("paper-sampled");
    for (seeds, fragment) in [
        ("5..5", "empty"),
        ("5..3", "reversed"),
        ("0-10", "not a range A..B"),
        ("a..3", "`a` is not a whole number"),
        ("0..-3", "`-3` is not a whole number"),
        ("0..9223372036854775809", "a TOML integer"),
        ("0..20000000", "more than a sweep may run"),
    ] {
        refused(&f, &["--seeds", seeds], &["--seeds", fragment]);
    }
    for (shard, fragment) in [
        ("3/3", "K must be below N"),
        ("0/0", "N must be at least 1"),
        ("1", "K/N"),
        ("a/2", "`a` is not a whole number"),
        ("-1/2", "not a whole number"),
    ] {
        refused(&f, &[&format!("--shard={shard}")], &["--shard", fragment]);
    }
    refused(&f, &["--threads", "0"], &["--threads", "at least 1"]);
    // Explicit positions: nothing to seed.
    let s = Scratch::new("sweep-explicit");
    let base = s.write("base.toml", BASE);
    refused(
        &base,
        &["--seeds", "0..3"],
        &["--seeds", "explicit initial positions"],
    );
    // --strict: the paper's h = 0.1 is beyond Theorem 2's h_max.
    refused(
        &f,
        &["--strict", "--seeds", "0..2"],
        &["simulation.period", "--strict", "2 run(s)"],
    );
    // A bad --set of the base.
    refused(&f, &["--set", "controller.mu=0"], &["controller.mu"]);
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_what_finished_marked_incomplete() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let s = Scratch::new("sweep-ctrl-c");
    let out = s.path("d");
    let child = Command::new(bin())
        .args(["sweep".as_ref(), shipped("paper-continuous").as_os_str()])
        .args(["--out".as_ref(), out.as_os_str()])
        .args([
            "--seeds",
            "0..20000",
            "--threads",
            "1",
            "--no-plots",
            "--quiet",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start formctl");
    // sweep.toml is written (marked incomplete) when the batch starts.
    let started = Instant::now();
    while !out.join("sweep.toml").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the sweep never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("cannot run kill");
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(130),
        "stdout {stdout}\nstderr {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("INTERRUPTED"), "{stdout}");
    let def = text(&out.join("sweep.toml"));
    assert!(def.contains("complete = false"), "{def}");
    let csv = Csv::read(&out.join("runs.csv"));
    let done = csv.rows.len();
    assert!(done > 0 && done < 20_000, "{done} runs finished");
    assert!(def.contains(&format!("runs_done = {done}")), "{def}");
    let summary = text(&out.join("summary.md"));
    assert!(
        summary.contains(&format!("INCOMPLETE: {done} of 20000 runs finished")),
        "{summary}"
    );
    // The finished rows are in run order and are what `run` measures.
    let runs: Vec<u64> = csv.rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(runs.windows(2).all(|w| w[0] < w[1]));
    let r = done - 1;
    let seed = runs[r];
    let m = run_metrics(
        &shipped("paper-continuous"),
        &s.path("run"),
        &[format!("initial.random.seed={seed}")],
        0,
    );
    row_matches_metrics(&csv, r, &m, Some(seed));
}

/// Shards run at the same time into one directory (as on a cluster) do not
/// get in each other's way.
#[test]
fn concurrent_shards_share_one_directory() {
    use std::process::Command;
    let s = Scratch::new("sweep-concurrent");
    let dir = s.path("d");
    let file = shipped("paper-sampled");
    let running: Vec<_> = (0..6)
        .map(|k| {
            Command::new(bin())
                .args([
                    "sweep".as_ref(),
                    file.as_os_str(),
                    "--out".as_ref(),
                    dir.as_os_str(),
                ])
                .args([
                    "--seeds",
                    "0..12",
                    "--set",
                    "simulation.duration=5",
                    "--no-plots",
                    "--quiet",
                ])
                .args(["--threads", "1", "--shard", &format!("{k}/6")])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("cannot start formctl")
        })
        .collect();
    for (k, c) in running.into_iter().enumerate() {
        let o = c.wait_with_output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "shard {k}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    formctl(&args(&[
        &"sweep",
        &"merge",
        &dir,
        &"--quiet",
        &"--no-plots",
    ]))
    .expect_code(0);
    assert_eq!(Csv::read(&dir.join("runs.csv")).rows.len(), 12);
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".formctl-write-test"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Built without Parquet, `--format parquet` is refused before anything
/// runs or is written.
#[cfg(not(feature = "parquet"))]
#[test]
fn sweep_parquet_without_the_feature_is_refused() {
    let s = Scratch::new("sweep-no-parquet");
    let out = s.path("never");
    sweep(
        &shipped("paper-sampled"),
        &out,
        &["--format", "parquet", "--seeds", "0..2"],
        1,
    )
    .stderr_has(&["--format parquet", "without Parquet support"]);
    assert!(!out.exists());
}

/// The words of a command as `page::shell_word` quotes them (plain words,
/// or single-quoted with `'\''` for a quote), split back.
fn shell_split(cmd: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut w = String::new();
    let mut chars = cmd.chars().peekable();
    let mut quoted = false;
    let mut any = false;
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            '\\' if !quoted => {
                if let Some(n) = chars.next() {
                    w.push(n);
                }
            }
            ' ' if !quoted => {
                if any || !w.is_empty() {
                    words.push(std::mem::take(&mut w));
                    any = false;
                }
            }
            c => w.push(c),
        }
    }
    if any || !w.is_empty() {
        words.push(w);
    }
    words
}

/// view.html lists each run with a `formctl run base.toml --set ...`
/// command; run in the sweep directory, that command measures the row of
/// runs.csv bit for bit (base.toml is the base scenario, the overrides the
/// run's, a string-valued key quoted for the shell).
#[test]
fn view_html_commands_regenerate_their_rows() {
    let s = Scratch::new("sweep-page");
    let file = shipped("paper-sampled");
    let out = s.path("sw");
    sweep(
        &file,
        &out,
        &[
            "--vary",
            "controller.c=1.2,2",
            "--vary",
            "controller.angle_error=continuous,shortest",
            "--seeds",
            "3..5",
        ],
        0,
    );
    let page = text(&out.join("view.html"));
    assert!(!page.contains("http"), "offline");
    let csv = Csv::read(&out.join("runs.csv"));
    assert_eq!(csv.rows.len(), 8);
    // Every run's command, in run order, from the runs table's <code> cells.
    let commands: Vec<String> = page
        .split("<code>")
        .skip(1)
        .map(|c| {
            c.split("</code>")
                .next()
                .unwrap()
                .replace("&#39;", "'")
                .replace("&quot;", "\"")
                .replace("&amp;", "&")
        })
        .filter(|c| c.starts_with("formctl run base.toml"))
        .collect();
    assert_eq!(commands.len(), 8, "one command per run");
    for r in [0usize, 5, 7] {
        let words = shell_split(&commands[r]);
        assert_eq!(words[..3], ["formctl", "run", "base.toml"]);
        assert_eq!(
            words.last().map(String::as_str),
            Some(format!("run-{r}").as_str())
        );
        let mut a: Vec<String> = words[1..].to_vec();
        a.extend(["--no-plots".into(), "--quiet".into()]);
        let o = formctl_in(Some(&out), &a);
        let m = read_json(&out.join(format!("run-{r}")).join("metrics.json"));
        assert!(o.code == 0 || o.code == 3, "{}", o.stderr);
        let seed = 3 + (r % 2) as u64;
        row_matches_metrics(&csv, r, &m, Some(seed));
        assert_eq!(
            m["angle_error"].as_str(),
            Some(csv.rows[r][csv.column("controller.angle_error")].as_str()),
            "run {r}"
        );
    }
}

/// runs.csv without its `engine` and `wall_time_s` columns (the last
/// two, checked), and the engines the rows name.
fn runs_without_engine(path: &Path) -> (String, Vec<String>) {
    let mut out = String::new();
    let mut engines = Vec::new();
    for (k, line) in runs_without_wall_time(path).lines().enumerate() {
        let (rest, engine) = line.rsplit_once(',').expect("a row with commas");
        if k == 0 {
            assert_eq!(engine, "engine", "the engine column of {}", path.display());
        } else {
            engines.push(engine.to_string());
        }
        out.push_str(rest);
        out.push('\n');
    }
    (out, engines)
}

/// `formctl sweep` with `FORMCTL_SIMD` set to `level`.
#[track_caller]
fn sweep_at(level: &str, file: &Path, out: &Path, extra: &[&str]) {
    let o = std::process::Command::new(bin())
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .env("FORMCTL_SIMD", level)
        .output()
        .expect("cannot start formctl");
    assert!(
        o.status.success(),
        "{level} {extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The ensemble engine (several runs at once, one per SIMD lane) changes
/// no number: `runs.csv` is the same bytes as every run alone on the fast
/// engine (`--no-ensemble`) but for its `engine` and `wall_time_s`
/// columns, at every SIMD level, on 1 and 2 threads and merged from
/// shards; `summary.md` the same bytes across levels, threads and shards.
/// Both laws: sampled runs of two periods (lanes of two clocks in a
/// batch), continuous runs more than a batch's lanes.
#[test]
fn the_bytes_do_not_depend_on_the_engine_level_threads_or_shards() {
    let s = Scratch::new("sweep-ensemble");
    let file = shipped("paper-sampled");
    let cases: [&[&str]; 2] = [
        &[
            "--no-plots",
            "--set",
            "simulation.duration=12",
            "--vary",
            "simulation.period=0.08,0.16",
            "--seeds",
            "0..13",
        ],
        &[
            "--no-plots",
            "--mode",
            "continuous",
            "--set",
            "simulation.duration=4",
            "--seeds",
            "0..11",
        ],
    ];
    for (c, common) in cases.iter().enumerate() {
        let alone = s.path(&format!("alone{c}"));
        let mut a = common.to_vec();
        a.extend(["--no-ensemble", "--threads", "1"]);
        sweep_at("avx2", &file, &alone, &a);
        let (want, engines) = runs_without_engine(&alone.join("runs.csv"));
        assert!(engines.iter().all(|e| e == "fast"), "{engines:?}");
        let mut summary: Option<Vec<u8>> = None;
        for level in ["portable", "avx2", "avx512"] {
            for threads in ["1", "2"] {
                let d = s.path(&format!("c{c}-{level}-{threads}"));
                let mut a = common.to_vec();
                a.extend(["--threads", threads]);
                sweep_at(level, &file, &d, &a);
                let (got, engines) = runs_without_engine(&d.join("runs.csv"));
                assert_eq!(got, want, "case {c}, {level}, {threads} thread(s)");
                assert!(engines.iter().all(|e| e == "ensemble"), "{engines:?}");
                let sm = bytes(&d.join("summary.md"));
                assert!(
                    summary.get_or_insert_with(|| sm.clone()) == &sm,
                    "{level} {threads}"
                );
            }
        }
        let sharded = s.path(&format!("sharded{c}"));
        for k in 0..3 {
            let shard = format!("{k}/3");
            let mut a = common.to_vec();
            a.extend(["--shard", &shard]);
            sweep_at("portable", &file, &sharded, &a);
        }
        formctl(&args(&[
            &"sweep",
            &"merge",
            &sharded,
            &"--quiet",
            &"--no-plots",
        ]))
        .expect_code(0);
        let (got, _) = runs_without_engine(&sharded.join("runs.csv"));
        assert_eq!(got, want, "case {c}, merged shards");
        assert!(summary.as_ref() == Some(&bytes(&sharded.join("summary.md"))));
        let text = String::from_utf8(summary.unwrap()).unwrap();
        assert!(text.contains("## Engines"), "{text}");
    }
}
