//! Bad arguments and bad shards refused with the key named and nothing
//! written; Ctrl-C writes what finished, marked incomplete.

use super::*;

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
