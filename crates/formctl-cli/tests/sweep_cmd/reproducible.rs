//! The bytes do not depend on shards, threads, the SIMD level, the engine,
//! or a sweep.toml run again.

use super::*;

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
