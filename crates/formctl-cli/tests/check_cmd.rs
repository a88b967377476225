//! `formctl check` on the shipped scenarios: the text and JSON reports, the
//! paper's bounds, `--strict`.

use crate::common::*;
use serde_json::Value;

/// The top-level keys of every `check --json` report, valid or not.
pub(crate) const TOP_KEYS: &[&str] = &[
    "ok",
    "errors",
    "warnings",
    "admissible",
    "spanning_tree",
    "bounds",
    "analysis",
];
const TREE_KEYS: &[&str] = &["exists", "roots", "unreachable"];
const BOUND_KEYS: &[&str] = &[
    "c",
    "c_min",
    "c_satisfied",
    "M",
    "h_max_paper",
    "period",
    "period_within_h_max",
    "rotation_rate",
    "direction",
];

/// Every `.toml` in `scenarios/`.
fn shipped_files() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(scenarios_dir())
        .expect("cannot list scenarios/")
        .map(|e| e.expect("cannot read scenarios/").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn check_json(path: &std::path::Path) -> Value {
    let out = formctl(&["check".as_ref(), "--json".as_ref(), path.as_os_str()]);
    out.expect_code(0);
    out.json()
}

#[test]
fn every_shipped_scenario_checks_ok() {
    let files = shipped_files();
    let stems: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "paper-continuous",
        "paper-sampled",
        "polygon-chain",
        "star",
        "circling-target",
        "waypoints",
    ] {
        assert!(
            stems.iter().any(|s| s == want),
            "{want}.toml is not in scenarios/"
        );
    }
    for file in &files {
        let text = formctl(&["check".as_ref(), file.as_os_str()]);
        text.expect_code(0);
        assert!(
            text.stdout.lines().last().unwrap_or("").starts_with("ok"),
            "{}: the text report does not end with ok:\n{}",
            file.display(),
            text.stdout
        );

        let j = check_json(file);
        let what = file.display().to_string();
        assert_keys(&j, TOP_KEYS, &what);
        assert_eq!(j["ok"], true, "{what}");
        assert_eq!(j["errors"], Value::Array(vec![]), "{what}");
        assert!(j["warnings"].is_array(), "{what}");
        assert_eq!(j["admissible"], true, "{what}");
        assert_keys(
            &j["spanning_tree"],
            TREE_KEYS,
            &format!("{what} spanning_tree"),
        );
        assert_eq!(j["spanning_tree"]["exists"], true, "{what}");
        assert!(
            !j["spanning_tree"]["roots"].as_array().unwrap().is_empty(),
            "{what}: a spanning tree has a root"
        );
        assert_eq!(
            j["spanning_tree"]["unreachable"],
            Value::Array(vec![]),
            "{what}"
        );
        assert_keys(&j["bounds"], BOUND_KEYS, &format!("{what} bounds"));
        let b = &j["bounds"];
        assert!(f(&b["h_max_paper"], "h_max_paper") > 0.0, "{what}");
        assert!(f(&b["M"], "M") > 0.0, "{what}");
        assert!(b["c_satisfied"].is_boolean(), "{what}");
        assert_eq!(
            b["c_satisfied"].as_bool().unwrap(),
            f(&b["c"], "c") > f(&b["c_min"], "c_min"),
            "{what}: c_satisfied is c > c_min"
        );
        let rate = f(&b["rotation_rate"], "rotation_rate");
        let expected = if rate < 0.0 {
            "clockwise"
        } else {
            "counterclockwise"
        };
        assert_eq!(
            b["direction"], expected,
            "{what}: direction against rotation rate {rate}"
        );
    }
}

#[test]
fn check_paper_sampled_json() {
    let j = check_json(&shipped("paper-sampled"));
    let b = &j["bounds"];
    assert_eq!(f(&b["period"], "period"), 0.1);
    assert_eq!(b["period_within_h_max"], false);
    assert_eq!(
        format!("{:.4}", f(&b["h_max_paper"], "h_max_paper")),
        "0.0379"
    );
    assert_eq!(b["direction"], "clockwise");
    // The paper's gains: c = 1.1, c_min = |mu| max in-degree = 1 on the ring,
    // rotation lambda mu c = -0.55 rad/s.
    assert!(close(f(&b["c"], "c"), 1.1));
    assert!(close(f(&b["c_min"], "c_min"), 1.0));
    assert_eq!(b["c_satisfied"], true);
    assert!(close(f(&b["rotation_rate"], "rotation_rate"), -0.55));
    assert_eq!(
        j["spanning_tree"]["roots"],
        serde_json::json!([1, 2, 3, 4, 5, 6, 7])
    );
    let warnings = j["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().is_some_and(|s| s.contains("h_max"))),
        "no warning mentions h_max: {warnings:?}"
    );
}

#[test]
fn check_paper_continuous_json() {
    let j = check_json(&shipped("paper-continuous"));
    let b = &j["bounds"];
    assert_eq!(b["period"], Value::Null);
    assert_eq!(b["period_within_h_max"], Value::Null);
    assert_eq!(
        format!("{:.4}", f(&b["h_max_paper"], "h_max_paper")),
        "0.0379"
    );
    assert_eq!(b["direction"], "clockwise");
    assert_eq!(
        j["warnings"],
        Value::Array(vec![]),
        "the continuous case has no warning"
    );
}

#[test]
fn counter_clockwise_when_mu_positive() {
    // polygon-chain has mu = 1.
    let j = check_json(&shipped("polygon-chain"));
    assert!(f(&j["bounds"]["rotation_rate"], "rotation_rate") > 0.0);
    assert_eq!(j["bounds"]["direction"], "counterclockwise");
    // The chain's only root is agent 6.
    assert_eq!(j["spanning_tree"]["roots"], serde_json::json!([6]));
}

#[test]
fn strict_turns_the_h_max_warning_into_an_error() {
    let file = shipped("paper-sampled");
    let out = formctl(&["check".as_ref(), "--strict".as_ref(), file.as_os_str()]);
    out.expect_code(1);
    assert!(out.stdout.contains("h_max"), "{}", out.stdout);

    let out = formctl(&[
        "check".as_ref(),
        "--strict".as_ref(),
        "--json".as_ref(),
        file.as_os_str(),
    ]);
    out.expect_code(1);
    let j = out.json();
    assert_keys(&j, TOP_KEYS, "check --strict --json");
    assert_eq!(j["ok"], false);
    let fields: Vec<&str> = j["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap())
        .collect();
    assert!(fields.contains(&"simulation.period"), "{fields:?}");

    // The continuous case has no warning: --strict changes nothing.
    let out = formctl(&[
        "check".as_ref(),
        "--strict".as_ref(),
        shipped("paper-continuous").as_os_str(),
    ]);
    out.expect_code(0);
}

#[test]
fn run_strict_refuses_paper_sampled_before_running() {
    let s = Scratch::new("run_strict");
    let out_dir = s.path("out");
    let out = formctl(&[
        "run".as_ref(),
        shipped("paper-sampled").as_os_str(),
        "--strict".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ]);
    out.expect_code(1)
        .stderr_has(&["simulation.period", "h_max"]);
    assert!(
        !out_dir.exists(),
        "--strict refused, yet {} exists",
        out_dir.display()
    );
}

#[test]
fn check_set_overrides_are_applied() {
    // c = 0.5 <= c_min = 1: a Theorem 1 warning, c_satisfied false.
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        shipped("paper-continuous").as_os_str(),
        "--set".as_ref(),
        "controller.c=0.5".as_ref(),
    ]);
    out.expect_code(0);
    let j = out.json();
    assert_eq!(j["bounds"]["c_satisfied"], false);
    assert!(close(f(&j["bounds"]["c"], "c"), 0.5));
    assert!(
        j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().starts_with("controller.c")),
        "{:#}",
        j["warnings"]
    );
    // --mode is not a check flag, but --set simulation.mode is.
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        shipped("paper-continuous").as_os_str(),
        "--set".as_ref(),
        "simulation.mode=sampled".as_ref(),
    ]);
    out.expect_code(0);
    assert_eq!(f(&out.json()["bounds"]["period"], "period"), 0.1);
}

#[test]
fn usage_errors_exit_2() {
    formctl::<&str>(&[]).expect_code(2);
    formctl(&["check"]).expect_code(2);
    formctl(&["frobnicate"]).expect_code(2);
    let f = shipped("polygon-chain");
    formctl(&[
        "run".as_ref(),
        f.as_os_str(),
        "--mode".as_ref(),
        "hybrid".as_ref(),
    ])
    .expect_code(2);
    formctl(&["check".as_ref(), f.as_os_str(), "--bogus".as_ref()]).expect_code(2);
}

/// A start whose ring winds twice (agents 2 and 3 swapped around the
/// target) where the formation winds once: `check` warns and names the
/// cycle and both windings, exits 0; `--strict` makes it an error of the
/// `initial` key; `run --strict` refuses before writing anything; and the
/// run itself, without `--strict`, is left with one turn of spacing error
/// around the ring, as the warning says.
#[test]
fn an_unreachable_winding_is_a_warning_and_strict_an_error() {
    let s = Scratch::new("winding");
    let good = s.write("good.toml", BASE);
    // Angles of [1, 0.5], [0.5, -2], [-1, 1] around the origin: the ring
    // 1 -> 2 -> 3 -> 1 turns through 4.49 + 3.68 + 4.39 = 4 pi.
    let bad = s.write(
        "bad.toml",
        &base_with(
            "positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]",
            "positions = [[1.0, 0.5], [0.5, -2.0], [-1.0, 1.0]]",
        ),
    );
    let ok = formctl(&["check".as_ref(), "--json".as_ref(), good.as_os_str()]);
    ok.expect_code(0);
    let warnings = ok.json()["warnings"].as_array().unwrap().clone();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().starts_with("initial")),
        "{warnings:?}"
    );

    let out = formctl(&["check".as_ref(), "--json".as_ref(), bad.as_os_str()]);
    out.expect_code(0);
    let j = out.json();
    assert_eq!(j["ok"], true);
    let w: Vec<&str> = j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .filter(|w| w.starts_with("initial:"))
        .collect();
    assert_eq!(w.len(), 1, "{:#}", j["warnings"]);
    for part in [
        "cannot be reached",
        "1 -> 2 -> 3 -> 1",
        "start at 2 turn(s)",
        "needs 1",
    ] {
        assert!(w[0].contains(part), "{part:?} not in {}", w[0]);
    }
    let text = formctl(&["check".as_ref(), bad.as_os_str()]);
    text.expect_code(0);
    assert!(text.stdout.contains("cannot be reached"), "{}", text.stdout);

    let strict = formctl(&[
        "check".as_ref(),
        "--strict".as_ref(),
        "--json".as_ref(),
        bad.as_os_str(),
    ]);
    strict.expect_code(1);
    let j = strict.json();
    assert_eq!(j["ok"], false);
    assert!(
        j["errors"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["field"] == "initial"
                && e["message"].as_str().unwrap().contains("cannot be reached")),
        "{:#}",
        j["errors"]
    );
    formctl(&["check".as_ref(), "--strict".as_ref(), good.as_os_str()]).expect_code(0);

    let out_dir = s.path("refused");
    formctl(&[
        "run".as_ref(),
        bad.as_os_str(),
        "--strict".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ])
    .expect_code(1)
    .stderr_has(&["initial", "cannot be reached"]);
    assert!(
        !out_dir.exists(),
        "--strict refused, yet {} exists",
        out_dir.display()
    );

    // Run it: the ring keeps the extra turn as spacing error.
    let out_dir = s.path("run");
    formctl(&[
        "run".as_ref(),
        bad.as_os_str(),
        "--set".as_ref(),
        "simulation.duration=60".as_ref(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
    ])
    .expect_code(0);
    let m = read_json(&out_dir.join("metrics.json"));
    let total: f64 = m["final"]["spacing_error"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| f(&e["value"], "spacing"))
        .sum();
    assert!(
        (total - std::f64::consts::TAU).abs() < 1e-6,
        "spacing errors add up to {total}"
    );
    assert_eq!(m["convergence_time"], serde_json::Value::Null);
}

/// `check`'s analysis: the angle-error modes run from the file's start agree
/// with the winding theorem (a start whose continuous winding cannot reach
/// the formation never does so in the paper's mode), the engine is named,
/// and an extremely stiff problem is flagged.
#[test]
fn check_reports_modes_engine_and_stiffness() {
    let paper = shipped("paper-continuous");
    for seed in [1, 7] {
        let out = formctl(&[
            "check".as_ref(),
            "--json".as_ref(),
            paper.as_os_str(),
            "--set".as_ref(),
            format!("initial.random.seed={seed}").as_ref(),
        ]);
        let j = out.json();
        let a = &j["analysis"];
        let winding_ok = a["winding_consistent"].as_bool().unwrap();
        let modes = a["modes"].as_array().unwrap();
        assert_eq!(modes.len(), 3);
        assert_eq!(modes[0]["angle_error"], "continuous");
        // The paper's law reaches the formation exactly when the winding allows.
        assert_eq!(
            modes[0]["reaches_formation"].as_bool().unwrap(),
            winding_ok,
            "seed {seed}"
        );
        assert_eq!(a["engine"], "fast");
        assert!(a["fast_engine_not_covering"].is_null());
        assert!(a["stiffness"]["steps_estimate"].as_f64().unwrap() < 1e5);
        assert!(
            j["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .all(|w| !w.as_str().unwrap().contains("stiff"))
        );
    }
    // Seed 7 reaches the Big Dipper in the paper's mode but the shortest
    // error settles in the twisted state, every edge 2 pi / 7 off.
    let j = formctl(&["check".as_ref(), "--json".as_ref(), paper.as_os_str()]).json();
    let shortest = &j["analysis"]["modes"][2];
    assert_eq!(shortest["reaches_formation"], false);
    let left = shortest["spacing_error_max"].as_f64().unwrap();
    assert!((left - std::f64::consts::TAU / 7.0).abs() < 0.02, "{left}");
    // Extremely stiff: gamma = 1e308.
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        paper.as_os_str(),
        "--set".as_ref(),
        "controller.gamma=1e300".as_ref(),
    ]);
    let j = out.json();
    assert!(
        j["warnings"].as_array().unwrap().iter().any(|w| w
            .as_str()
            .unwrap()
            .starts_with("simulation.duration: the problem is extremely stiff")),
        "{}",
        j["warnings"]
    );
    // ... and its angle-error mode trials are not run: each would spend the
    // whole step budget (the fuzzer's c = 1e6 took 11 s in them).
    assert!(
        j["analysis"]["modes"].is_null(),
        "{}",
        j["analysis"]["modes"]
    );
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        paper.as_os_str(),
        "--set".as_ref(),
        "controller.c=1000001".as_ref(),
    ]);
    assert!(out.json()["analysis"]["modes"].is_null());
    // A target on a sine of 10^6 rad/s with agent events (the reference
    // engine integrates absolute positions, so it must follow the target):
    // the stiffness estimate does not see it, the trials run out of their
    // own step budget and give no verdict, and check says so (the fuzzer
    // found the three trials spending the whole run's budget, 11.6 s).
    let failures = shipped("agent-failures");
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        failures.as_os_str(),
        "--set".as_ref(),
        "target.omega=1000001".as_ref(),
    ]);
    let j = out.json();
    assert!(j["analysis"]["modes"].is_null(), "{}", j["analysis"]);
    let why = j["analysis"]["modes_skipped"].as_str().unwrap();
    assert!(
        why.starts_with("the continuous trial's integrator gave up")
            && why.contains("at most 100000"),
        "{why}"
    );
    // The plain scenario's trials do run (so the budget is not what
    // leaves them out).
    let out = formctl(&["check".as_ref(), "--json".as_ref(), failures.as_os_str()]);
    let j = out.json();
    assert_eq!(j["analysis"]["modes"].as_array().unwrap().len(), 3);
    assert!(j["analysis"]["modes_skipped"].is_null());
    // Noise puts the run on the reference engine, and check says why.
    let out = formctl(&[
        "check".as_ref(),
        "--json".as_ref(),
        paper.as_os_str(),
        "--set".as_ref(),
        "noise.bearing=0.01".as_ref(),
        "--set".as_ref(),
        "noise.seed=3".as_ref(),
    ]);
    let j = out.json();
    assert_eq!(j["analysis"]["engine"], "reference");
    assert!(
        j["analysis"]["fast_engine_not_covering"]
            .as_str()
            .unwrap()
            .contains("noise")
    );
}

/// A continuous run whose integrator follows the target (the reference
/// engine, or a speed limit on either engine) gets a warning when the
/// target turns too fast for the step budget; a run on the fast engine
/// without a limit does not (its relative coordinates do not see the
/// target). The estimate is checked against a real run's steps.
#[test]
fn check_warns_when_the_integrator_must_follow_a_fast_target() {
    let omega_warning = |args: &[&str]| -> Option<String> {
        let mut all = vec!["check", "--json"];
        all.extend_from_slice(args);
        let j = formctl(&all).json();
        j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .find(|w| w.starts_with("target.omega:"))
    };
    let failures = shipped("agent-failures");
    let failures = failures.to_str().unwrap();
    let w = omega_warning(&[failures, "--set", "target.omega=1000001"]).expect("a warning");
    assert!(
        w.contains("the reference engine integrates absolute positions"),
        "{w}"
    );
    assert!(w.contains("4.16") && w.contains("e8 steps"), "{w}");
    // Within the budget: no warning.
    assert_eq!(
        omega_warning(&[failures, "--set", "target.omega=100"]),
        None
    );
    let saturated = shipped("saturated");
    let saturated = saturated.to_str().unwrap();
    let w = omega_warning(&[saturated, "--set", "target.omega=20000"]).expect("a warning");
    assert!(
        w.contains("the speed limit clips the absolute velocity"),
        "{w}"
    );
    // The fast engine without a limit: none, however fast the target.
    let paper = shipped("paper-continuous");
    let paper = paper.to_str().unwrap();
    assert_eq!(omega_warning(&[paper, "--set", "target.omega=1e7"]), None);
    // The estimate against a run's steps: 0.11 omega T rtol^(-1/5).
    let dir = Scratch::new("fast-target-steps");
    let out = dir.path("run");
    formctl(&[
        "run",
        failures,
        "--set",
        "target.omega=100",
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ])
    .expect_code(0);
    let m = read_json(&out.join("metrics.json"));
    assert_eq!(m["engine"], "reference");
    let steps = m["solver"]["steps"].as_f64().unwrap();
    let estimate = 0.11 * 100.0 * 60.0 * 1e-9f64.powf(-0.2);
    assert!(
        (steps / estimate - 1.0).abs() < 0.25,
        "{steps} steps against the estimate {estimate}"
    );
}

/// A profile's scenario: `check` says whether it fits the testbed and what
/// the barrier keeps, in text and JSON; a start that collides, a formation
/// that leaves the arena, a pattern faster than the wheels and a radius
/// that does not guarantee the collision test are warnings naming their key.
#[test]
fn check_reports_the_testbed_fit_and_the_barrier() {
    let file = shipped("robotarium");
    let j = check_json(&file);
    let t = &j["analysis"]["testbed"];
    assert_eq!(t["profile"], "gternal");
    assert_eq!(t["fits"], true);
    assert_eq!(t["robots"], 7);
    assert_eq!(t["iterations"], 6060);
    assert_eq!(t["barrier_guarantees_collision_test"], true);
    assert!(f(&t["turn_rate_needed"], "needed") < f(&t["turn_rate_allowed"], "allowed"));
    let s = &j["analysis"]["safety"];
    assert_eq!(s["barrier"], "centralized");
    assert!((f(&s["radius"], "radius") - 0.185).abs() < 1e-12);
    assert_eq!(
        s["formation_closest_pair"]["agents"],
        serde_json::json!([5, 6])
    );
    let text = formctl(&["check".as_ref(), file.as_os_str()]);
    text.expect_code(0);
    assert!(
        text.stdout.contains("testbed        gternal: fits"),
        "{}",
        text.stdout
    );
    assert!(
        text.stdout.contains("max |omega| 3.63273 rad/s"),
        "rounded for reading: {}",
        text.stdout
    );
    let warned = |sets: &[&str], key: &str| {
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["check".as_ref(), "--json".as_ref(), file.as_os_str()];
        for s in sets {
            args.push("--set".as_ref());
            args.push(s.as_ref());
        }
        let out = formctl(&args);
        out.expect_code(0);
        let j = out.json();
        let w: Vec<String> = j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .collect();
        assert!(w.iter().any(|w| w.starts_with(key)), "{sets:?}: {w:?}");
        j
    };
    let j = warned(&["initial.random.seed=1"], "initial: robots");
    assert_eq!(j["analysis"]["testbed"]["fits"], false);
    warned(&["controller.lambda=0.5"], "controller:");
    let j = warned(&["safety.safety_radius=0.12"], "safety.safety_radius:");
    assert_eq!(
        j["analysis"]["testbed"]["barrier_guarantees_collision_test"],
        false
    );
    warned(&["safety.barrier=none"], "safety.barrier:");
    let j = warned(
        &[
            "target.start=[1.2, 0.3]",
            "initial.random.half_width=0.3",
            "safety.barrier=none",
        ],
        "formation:",
    );
    assert!(f(&j["analysis"]["testbed"]["path_margin"], "margin") < 0.0);
}

/// A barrier whose program has no solution at the start (robots already
/// inside the radius, a gain that asks more than their limits give): `check`
/// warns before the run, and the run counts every such step in
/// `metrics.json` and says so in its summary.
#[test]
fn an_infeasible_barrier_is_said_by_check_and_counted_by_run() {
    let file = shipped("robotarium");
    let sets = [
        "initial.random.seed=1",
        "safety.barrier_gain=100000",
        "simulation.duration=2",
    ];
    let mut args: Vec<std::ffi::OsString> =
        vec!["check".into(), "--json".into(), file.clone().into()];
    for s in sets {
        args.extend(["--set".into(), s.into()]);
    }
    let out = formctl(&args);
    out.expect_code(0);
    let w = out.json()["warnings"].to_string();
    assert!(
        w.contains("safety.barrier: the barrier's program is hard at the start (")
            && w.contains("infeasible")
            && w.contains("relaxed"),
        "{w}"
    );
    let s = Scratch::new("infeasible-barrier");
    let dir = s.path("out");
    let mut args: Vec<std::ffi::OsString> = vec![
        "run".into(),
        file.into(),
        "--no-plots".into(),
        "--out".into(),
        dir.clone().into(),
    ];
    for s in sets {
        args.extend(["--set".into(), s.into()]);
    }
    let run = formctl(&args);
    run.expect_code(0);
    let m = read_json(&dir.join("metrics.json"));
    let safety = &m["safety"];
    let infeasible = safety["infeasible_steps"].as_u64().unwrap();
    assert!(infeasible > 0, "{safety}");
    // Every infeasible step was relaxed (never the law's command), and the
    // summary names both counts.
    let relaxed = &safety["relaxed_steps"];
    let total: u64 = ["actuator", "walls", "pairs"]
        .iter()
        .map(|k| relaxed[k].as_u64().unwrap())
        .sum();
    assert!(total >= infeasible, "{safety}");
    assert!(
        run.stdout.contains(&format!(
            "WARNING: {infeasible} step(s) infeasible; {total} relaxed ("
        )),
        "{}",
        run.stdout
    );
}
