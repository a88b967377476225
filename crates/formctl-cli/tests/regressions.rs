//! Regression tests of the bugs found when formctl was tried as a new user
//! would (issue 13), each named after what broke, through the real binary.

use crate::common::*;

/// A random ring of 100 000 agents: what used to overflow the main
/// thread's stack (a recursive search of the graph as deep as the ring is
/// long), for `check` and for `run`.
const RING_100K: &str = r#"
name = "ring-100k"
[controller]
lambda = 0.5
gamma = 1.0
mu = 1.0
c = 1.1
[formation]
preset = "polygon"
count = 100000
radius = 2.0
[topology]
preset = "ring"
[target]
motion = "static"
start = [0.0, 0.0]
[initial]
random = { region = "disk", radius = 3.0, seed = 11 }
[simulation]
mode = "sampled"
period = 0.1
duration = 0.2
output_interval = 0.2
"#;

#[test]
fn check_and_run_on_a_ring_of_100_000_agents_do_not_overflow_the_stack() {
    let s = Scratch::new("ring-100k");
    let file = s.write("ring.toml", RING_100K);
    let out = formctl(&["check".as_ref(), "--json".as_ref(), file.as_os_str()]);
    out.no_panic().expect_code(0);
    let j = out.json();
    assert_eq!(j["ok"], true, "{}", out.stdout);
    assert_eq!(j["admissible"], true);
    // The random start winds the ring: the one warning is the winding's.
    let warnings = j["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].as_str().unwrap().contains("(100000 agents)"));
    let dir = s.path("run");
    formctl(&[
        "run".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
    ])
    .no_panic()
    .expect_code(0);
    let m = read_json(&dir.join("metrics.json"));
    assert_eq!(m["agents"], 100_000);
    assert_eq!(m["final"]["radius"].as_array().unwrap().len(), 100_000);
    // Two records (t = 0 and t = 0.2) of 100 001 rows each, and a header.
    let rows = std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 2 * 100_001);
    // The closest pair is found at this size too (by the sweep line).
    assert!(m["min_pair_distance"]["value"].as_f64().unwrap() > 0.0);
}

/// The winding warning on that ring used to print the whole cycle, 1 -> 2
/// -> ... -> 100000 -> 1 (hundreds of kilobytes on one line): a long cycle
/// is named by its length and its first and last agents.
#[test]
fn winding_warning_names_a_long_cycle_by_its_length_and_ends() {
    let s = Scratch::new("ring-100k-winding");
    let file = s.write("ring.toml", RING_100K);
    let out = formctl(&["check".as_ref(), file.as_os_str()]);
    out.no_panic().expect_code(0);
    let line = out
        .stdout
        .lines()
        .chain(out.stderr.lines())
        .find(|l| l.starts_with("  warning initial:") || l.starts_with("warning: initial:"))
        .unwrap_or_else(|| panic!("no winding warning in\n{}", out.stdout));
    assert!(
        line.contains("1 -> 2 -> 3 -> ... -> 99999 -> 100000 -> 1 (100000 agents)"),
        "{line}"
    );
    assert!(line.len() < 600, "{} bytes: {line}", line.len());
    // A short cycle is named in full.
    let out = formctl(&["check".as_ref(), shipped("paper-continuous").as_os_str()]);
    out.expect_code(0);
    assert!(!out.stdout.contains("..."), "{}", out.stdout);
}

/// Extreme but valid gains used to make the continuous integrator shrink
/// its step without end (the run never finished). Now the run stops at the
/// smallest step allowed, or at the step budget, with `diverged` naming
/// the cause, exit code 3, and everything up to then written.
#[test]
fn extreme_gains_and_the_step_budget_stop_the_run_as_diverged() {
    let s = Scratch::new("extreme");
    let paper = shipped("paper-continuous");
    for (k, (set, cause)) in [
        ("controller.gamma=1e308", "the step size fell to"),
        ("controller.lambda=1e308", "the step size fell to"),
        ("simulation.max_steps=50", "50 steps"),
    ]
    .into_iter()
    .enumerate()
    {
        let dir = s.path(&format!("run{k}"));
        formctl(&[
            "run".as_ref(),
            paper.as_os_str(),
            "--set".as_ref(),
            set.as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
            "--no-plots".as_ref(),
            "--quiet".as_ref(),
        ])
        .no_panic()
        .expect_code(3);
        let m = read_json(&dir.join("metrics.json"));
        let reason = m["diverged"]["reason"].as_str().unwrap_or_default();
        assert!(reason.contains(cause), "{set}: {reason}");
        assert!(m["diverged"]["t"].as_f64().unwrap().is_finite(), "{set}");
        assert!(dir.join("trajectory.csv").is_file(), "{set}");
        assert!(dir.join("errors.csv").is_file(), "{set}");
    }
}

/// A random square start of half width 1e308 (the fuzzer's) panicked in
/// the draw (its side overflows to infinity); it is refused naming the key,
/// the largest value that works, and the value in exponent form, not as 309
/// digits. The largest half width is accepted.
#[test]
fn a_square_start_too_wide_to_draw_is_refused_not_a_panic() {
    let s = Scratch::new("huge-square");
    let file = shipped("saturated");
    let dir = s.path("out");
    let out = formctl(&[
        "run".as_ref(),
        file.as_os_str(),
        "--set".as_ref(),
        "initial.random.half_width=1e308".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--quiet".as_ref(),
    ]);
    out.no_panic().expect_code(1).stderr_has(&[
        "initial.random.half_width",
        "= 1e308 is invalid",
        "too large",
    ]);
    assert!(!dir.exists(), "nothing written");
    let largest = format!("initial.random.half_width={:e}", f64::MAX / 2.0);
    let out = formctl(&[
        "check".as_ref(),
        file.as_os_str(),
        "--set".as_ref(),
        largest.as_ref(),
    ]);
    out.no_panic();
    assert!(!out.stdout.contains("half_width"), "{}", out.stdout);
}

/// A run stopped at the step budget reports the work done up to there (its
/// solver counts read 0 steps and 0 evaluations, the failing call's work
/// lost): with formctl's Dormand-Prince every attempt counts against the
/// budget, so steps + rejected = the budget and evaluations = 6 per attempt
/// plus 2 (the first evaluation and the first-step estimate's); the
/// `differential-equations` pairs count the accepted steps our sink saw.
#[test]
fn a_run_stopped_at_the_step_budget_reports_the_work_done() {
    let s = Scratch::new("budget-work");
    let paper = shipped("paper-continuous");
    for method in ["dopri5", "dopri5-de", "dop853"] {
        for engine in ["fast", "reference"] {
            let dir = s.path(&format!("{method}-{engine}"));
            let sets = [
                "simulation.max_steps=50".to_string(),
                format!("simulation.method=\"{method}\""),
                format!("simulation.engine=\"{engine}\""),
            ];
            let os = std::ffi::OsStr::new;
            let mut args = vec![os("run"), paper.as_os_str()];
            for set in &sets {
                args.extend([os("--set"), os(set)]);
            }
            args.extend([
                os("--out"),
                dir.as_os_str(),
                os("--no-plots"),
                os("--quiet"),
            ]);
            formctl(&args).no_panic().expect_code(3);
            let m = read_json(&dir.join("metrics.json"));
            let solver = &m["solver"];
            let count = |k: &str| solver[k].as_u64().unwrap();
            let (steps, rejected, evals) =
                (count("steps"), count("rejected"), count("rhs_evaluations"));
            if method == "dopri5" {
                assert_eq!(steps + rejected, 50, "{method} {engine}: {solver}");
                assert_eq!(evals, 6 * 50 + 2, "{method} {engine}: {solver}");
            } else {
                assert!((50..=51).contains(&steps), "{method} {engine}: {solver}");
                assert!(evals >= 6 * steps, "{method} {engine}: {solver}");
            }
        }
    }
}

/// A hundred thousand agents recorded every 0.05 s for 60 s (what the
/// fuzzer found: 1.2e8 trajectory rows, minutes of writing and gigabytes of
/// memory) are refused by `run` before anything is written, naming the key
/// and the interval that would do; `check` warns of it; the same scenario
/// recorded at the start and the end only is accepted.
#[test]
fn a_recording_too_large_for_memory_is_refused_with_the_interval_to_use() {
    let s = Scratch::new("too-large");
    let text = std::fs::read_to_string(shipped("polygon-chain"))
        .unwrap()
        .replace("count = 6", "count = 100000");
    let file = s.write("big.toml", &text);
    let dir = s.path("out");
    let out = formctl(&[
        "run".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--quiet".as_ref(),
    ]);
    out.no_panic()
        .expect_code(1)
        .stderr_has(&["simulation.output_interval", "output_interval >= "]);
    assert!(!dir.exists(), "nothing written");
    let j = formctl(&["check".as_ref(), "--json".as_ref(), file.as_os_str()]).json();
    assert!(
        j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("`formctl run` will refuse")),
        "{}",
        j["warnings"]
    );
    // The interval the message asks for is enough.
    let at = out.stderr.find("output_interval >= ").unwrap() + "output_interval >= ".len();
    let needed: f64 = out.stderr[at..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let sets = [format!("simulation.output_interval={}", needed * 1.01)];
    let s2 = formctl_io::scenario::load_scenario_with_overrides(&file, &sets).unwrap();
    assert!(formctl_io::runner::recording_too_large(&s2).is_none());
    let s3 = formctl_io::scenario::load_scenario(&file).unwrap();
    assert!(formctl_io::runner::records(&s3) >= 1201);
}
