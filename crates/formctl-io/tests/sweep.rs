//! The sweep library: value specs, the run rule, the definition file, the
//! statistics and the Parquet table.

use formctl_io::scenario::{PAPER_SAMPLED, apply_overrides};
use formctl_io::sweep::stats::{Z95, quantile, wilson};
use formctl_io::sweep::{
    Plan, RunRow, Spacing, SweepArgs, SweepDefinition, SweepStatus, parse_vary,
};
use toml::Value;

fn doc() -> toml::Table {
    apply_overrides(PAPER_SAMPLED, &[]).unwrap()
}

fn floats(vs: &[Value]) -> Vec<f64> {
    vs.iter()
        .map(|v| formctl_io::sweep::spec::as_number(v).expect("a number"))
        .collect()
}

#[test]
fn ranges_include_both_ends_and_are_tidy() {
    let v = parse_vary(&doc(), "simulation.period=0.05:0.2:4").unwrap();
    assert_eq!(v.spacing, Spacing::Linear);
    assert_eq!(floats(&v.values), [0.05, 0.1, 0.15, 0.2]);
    let v = parse_vary(&doc(), "simulation.period=0.001:10:5:log").unwrap();
    assert_eq!(v.spacing, Spacing::Log);
    assert_eq!(floats(&v.values), [0.001, 0.01, 0.1, 1.0, 10.0]);
    // Geometric: equal ratios to round-off.
    let v = parse_vary(&doc(), "controller.c=1.5:6:3:log").unwrap();
    let x = floats(&v.values);
    assert!((x[1] - 3.0).abs() < 1e-14, "{x:?}");
    let v = parse_vary(&doc(), "controller.c=-100:-1:3:log").unwrap();
    assert_eq!(
        v.values,
        [
            Value::Integer(-100),
            Value::Integer(-10),
            Value::Integer(-1)
        ]
    );
    // Integer ends: whole values stay integers (for keys such as
    // formation.count), others become floats.
    let v = parse_vary(&doc(), "formation.count=3:9:4").unwrap();
    let ints: Vec<i64> = v.values.iter().map(|v| v.as_integer().unwrap()).collect();
    assert_eq!(ints, [3, 5, 7, 9]);
    let v = parse_vary(&doc(), "controller.c=1:2:3").unwrap();
    assert_eq!(
        v.values,
        [Value::Integer(1), Value::Float(1.5), Value::Integer(2)]
    );
    // A list keeps what --set would read: numbers, words.
    let v = parse_vary(&doc(), "topology.preset=ring, star").unwrap();
    assert_eq!(
        v.values,
        [Value::String("ring".into()), Value::String("star".into())]
    );
    assert_eq!(v.assignment(1), "topology.preset=\"star\"");
    // 1 and 1.0 are the same value.
    assert!(parse_vary(&doc(), "controller.c=1,1.0").is_err());
}

#[test]
fn run_k_is_point_k_div_s_with_seed_a_plus_k_mod_s() {
    let args = SweepArgs {
        vary: vec![
            "controller.c=1.1,1.5".into(),
            "simulation.period=0.05,0.1,0.2".into(),
        ],
        seeds: Some("10..14".into()),
        ..SweepArgs::default()
    };
    let def = SweepDefinition::parse(PAPER_SAMPLED, &args).unwrap();
    assert_eq!(
        (def.points(), def.seeds_per_point(), def.runs()),
        (6, 4, 24)
    );
    // Run 17: point 4 = (c index 1, period index 1), seed 10 + 1.
    assert_eq!(def.run_point(17), (4, Some(11)));
    assert_eq!(def.point_indices(4), [1, 1]);
    assert_eq!(
        def.run_overrides(17),
        [
            "controller.c=1.5",
            "simulation.period=0.1",
            "initial.random.seed=11"
        ]
    );
    // The plan's scenario of run 17 is `--set` of those overrides.
    let plan = Plan::new(def.clone(), false).unwrap();
    let direct =
        formctl_io::scenario::parse_scenario_with_overrides(PAPER_SAMPLED, &def.run_overrides(17))
            .unwrap();
    let s = plan.scenario(17).unwrap();
    assert_eq!(s.to_resolved_toml(), direct.to_resolved_toml());
    assert_eq!(s.seed(), Some(11));
}

/// Unicycles with random headings: each seed of `--seeds` redraws the
/// headings with the positions (they are drawn from `initial.random.seed`),
/// so the runs of a Monte Carlo differ in both, and run k's headings are
/// those `formctl run` draws with that seed.
#[test]
fn seeds_redraw_random_headings_too() {
    use formctl_sim::variants::{Headings, RobotModel};
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/robotarium.toml"
    ))
    .unwrap();
    let args = SweepArgs {
        sets: vec!["initial.random.headings=\"random\"".into()],
        seeds: Some("3..6".into()),
        ..SweepArgs::default()
    };
    let def = SweepDefinition::parse(&base, &args).unwrap();
    let plan = Plan::new(def.clone(), false).unwrap();
    let mut drawn = Vec::new();
    for k in 0..3u64 {
        let sim = plan.simulation(k).unwrap();
        let RobotModel::Unicycle { headings, .. } = &sim.variants().robot else {
            panic!("run {k} is not of unicycles");
        };
        assert!(
            matches!(headings, Headings::Random { seed, .. } if *seed == 3 + k),
            "run {k}: {headings:?}"
        );
        let theta = formctl_sim::initial::initial_headings(
            headings,
            sim.initial(),
            sim.target().position(0.0),
        );
        // What `formctl run` draws with the sweep's `--set` and run k's
        // overrides (`initial.random.seed=...`).
        let mut sets = args.sets.clone();
        sets.extend(def.run_overrides(k));
        let direct = formctl_io::scenario::parse_scenario_with_overrides(&base, &sets).unwrap();
        let direct = formctl_io::runner::simulation(&direct).unwrap();
        let RobotModel::Unicycle { headings: h2, .. } = &direct.variants().robot else {
            panic!("not unicycles");
        };
        assert_eq!(h2, headings, "run {k}");
        let theta2 = formctl_sim::initial::initial_headings(
            h2,
            direct.initial(),
            direct.target().position(0.0),
        );
        assert_eq!(theta, theta2, "run {k}");
        drawn.push(theta);
    }
    assert_ne!(drawn[0], drawn[1]);
    assert_ne!(drawn[1], drawn[2]);
}

#[test]
fn the_definition_file_reads_back_to_the_same_definition_and_bytes() {
    let args = SweepArgs {
        sets: vec!["simulation.duration=12.5".into()],
        mode: Some("continuous".into()),
        vary: vec![
            "controller.c=1.05:3:7:log".into(),
            "topology.preset=ring,complete".into(),
        ],
        seeds: Some("0..3".into()),
    };
    let def = SweepDefinition::parse(PAPER_SAMPLED, &args).unwrap();
    let status = SweepStatus {
        shard: None,
        complete: true,
        runs_done: 42,
    };
    let text = def.to_toml(&status);
    let again = SweepDefinition::parse(&text, &SweepArgs::default()).unwrap();
    assert_eq!(again, def, "{text}");
    assert_eq!(again.to_toml(&status), text);
    assert_eq!(
        formctl_io::sweep::definition::read_status(&text),
        Some(status)
    );
    // The file is no scenario: [sweep] is read and removed first, and an
    // unknown key in it is refused by name.
    let bad = text.replace("runs_done = 42", "runs_done = 42\nthreads = 3");
    let e = SweepDefinition::parse(&bad, &SweepArgs::default()).unwrap_err();
    assert!(e.find("sweep.threads").is_some(), "{e}");
}

#[test]
fn wilson_interval_matches_its_closed_forms() {
    // k = 0: [0, z^2 / (n + z^2)]; k = n: [n / (n + z^2), 1].
    for n in [1u64, 10, 1000] {
        let z2 = Z95 * Z95;
        let (lo, hi) = wilson(0, n, Z95).unwrap();
        assert!((0.0..1e-15).contains(&lo), "{lo}");
        assert!((hi - z2 / (n as f64 + z2)).abs() < 1e-15);
        let (lo, hi) = wilson(n, n, Z95).unwrap();
        assert!((lo - n as f64 / (n as f64 + z2)).abs() < 1e-15);
        assert!((hi - 1.0).abs() < 1e-15 && hi <= 1.0);
    }
    // Symmetric about 1/2 at k = n/2; 5 of 10 by hand: 0.236593..0.763407.
    let (lo, hi) = wilson(5, 10, Z95).unwrap();
    assert!((lo + hi - 1.0).abs() < 1e-15);
    assert!((lo - 0.236_593).abs() < 1e-6, "{lo}");
    // It narrows as 1/sqrt(n): the half-width at p = 1/2 tends to z/(2 sqrt n).
    let (lo, hi) = wilson(500_000, 1_000_000, Z95).unwrap();
    assert!(((hi - lo) / 2.0 / (Z95 / 2000.0) - 1.0).abs() < 1e-5);
    assert_eq!(wilson(0, 0, Z95), None);
}

#[test]
fn quantiles_interpolate_like_numpy() {
    // numpy.percentile([1, 2, 3, 4], [5, 50, 95]) = [1.15, 2.5, 3.85].
    let x = [1.0, 2.0, 3.0, 4.0];
    assert!((quantile(&x, 0.05).unwrap() - 1.15).abs() < 1e-15);
    assert_eq!(quantile(&x, 0.5), Some(2.5));
    assert!((quantile(&x, 0.95).unwrap() - 3.85).abs() < 1e-15);
    assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
    assert_eq!(quantile(&[], 0.5), None);
    assert_eq!(quantile(&x, 0.0), Some(1.0));
    assert_eq!(quantile(&x, 1.0), Some(4.0));
}

fn sample_rows() -> Vec<RunRow> {
    vec![
        RunRow {
            run: 0,
            values: vec!["0.1".into(), "ring".into()],
            seed: Some(3),
            converged: true,
            convergence_time: Some(39.300000000000004),
            final_radial_error_max: 1.0e-4,
            final_spacing_error_max: 2.0e-5,
            min_pair_distance: Some(0.123456789),
            min_pair_t: Some(0.05),
            diverged: None,
            diverged_t: None,
            winding_ok: true,
            steps: 600,
            engine: "ensemble".into(),
            wall_time_s: 0.001,
        },
        RunRow {
            run: 1,
            values: vec!["0.3".into(), "complete".into()],
            seed: None,
            converged: false,
            convergence_time: None,
            final_radial_error_max: f64::NAN,
            final_spacing_error_max: 12.5,
            min_pair_distance: None,
            min_pair_t: None,
            diverged: Some("agent 2: ran away: distance 1e3, beyond \"x\"".into()),
            diverged_t: Some(7.25),
            winding_ok: false,
            steps: 72,
            engine: "reference".into(),
            wall_time_s: 0.5,
        },
    ]
}

fn same(a: &RunRow, b: &RunRow) -> bool {
    let f = |x: f64, y: f64| x.to_bits() == y.to_bits();
    let o = |x: Option<f64>, y: Option<f64>| x.map(f64::to_bits) == y.map(f64::to_bits);
    a.run == b.run
        && a.seed == b.seed
        && a.converged == b.converged
        && o(a.convergence_time, b.convergence_time)
        && f(a.final_radial_error_max, b.final_radial_error_max)
        && f(a.final_spacing_error_max, b.final_spacing_error_max)
        && o(a.min_pair_distance, b.min_pair_distance)
        && o(a.min_pair_t, b.min_pair_t)
        && a.diverged == b.diverged
        && o(a.diverged_t, b.diverged_t)
        && a.winding_ok == b.winding_ok
        && a.steps == b.steps
        && a.engine == b.engine
        && f(a.wall_time_s, b.wall_time_s)
}

#[test]
fn the_csv_table_reads_back_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("formctl-io-sweep-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("runs.csv");
    let keys = vec![
        "simulation.period".to_string(),
        "topology.preset".to_string(),
    ];
    let rows = sample_rows();
    formctl_io::sweep::table::write_csv(&path, &keys, &rows).unwrap();
    let back = formctl_io::sweep::table::read_csv(&path, &keys).unwrap();
    assert_eq!(back.len(), 2);
    for (a, b) in rows.iter().zip(&back) {
        assert!(same(a, b), "{a:?}\n{b:?}");
        assert_eq!(a.values, b.values);
    }
    // A reader expecting other keys refuses the file, naming the columns.
    let e = formctl_io::sweep::table::read_csv(&path, &keys[..1]).unwrap_err();
    assert!(e.contains("has the columns"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "parquet")]
#[test]
fn the_parquet_table_reads_back_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("formctl-io-sweep-parquet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("runs.parquet");
    let keys = vec![
        "simulation.period".to_string(),
        "topology.preset".to_string(),
    ];
    let rows = sample_rows();
    formctl_io::sweep::table::write_parquet(&path, &keys, &[true, false], &rows).unwrap();
    let back = formctl_io::sweep::table::read_parquet(&path, &keys).unwrap();
    assert_eq!(back.len(), 2);
    for (a, b) in rows.iter().zip(&back) {
        assert!(same(a, b), "{a:?}\n{b:?}");
        assert_eq!(
            a.values, b.values,
            "numbers written as DOUBLE read back to the same text"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Recorded times are printed with the decimals their output interval
/// resolves (`39.30`, not `39.300000000000004`).
#[test]
fn time_decimals_resolve_the_output_interval() {
    use formctl_io::runner::time_decimals;
    use formctl_sim::{Mode, SimulationConfig};
    let cont = |dt: f64| {
        SimulationConfig::new(
            Mode::Continuous {
                rtol: 1e-9,
                atol: 1e-12,
            },
            10.0,
            dt,
        )
        .unwrap()
    };
    assert_eq!(time_decimals(&cont(0.05)), 2);
    assert_eq!(time_decimals(&cont(0.1)), 1);
    assert_eq!(time_decimals(&cont(1.0)), 0);
    assert_eq!(time_decimals(&cont(0.025)), 3);
    assert_eq!(time_decimals(&cont(2.5)), 1);
    // Sampled: records every round(dt / h) periods, here 3 x 0.1 = 0.3.
    let s = SimulationConfig::new(Mode::Sampled { period: 0.1 }, 10.0, 0.29).unwrap();
    assert_eq!(time_decimals(&s), 1);
    // 39.300000000000004 is a recorded time of the paper's run.
    assert_eq!(
        format!("{:.*}", time_decimals(&cont(0.05)), 786.0 * 0.05),
        "39.30"
    );
}

/// Shards prepare one output directory at the same time: each probe of
/// `prepare_directory` is its own, so none fails on another's removal.
#[test]
fn prepare_directory_is_safe_to_call_concurrently() {
    let dir = std::env::temp_dir().join(format!("formctl-io-prepare-race-{}", std::process::id()));
    std::thread::scope(|s| {
        for _ in 0..8 {
            s.spawn(|| {
                for _ in 0..300 {
                    formctl_io::output::prepare_directory(&dir).expect("prepare_directory");
                }
            });
        }
    });
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "probe files left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn value_lists_are_checked_as_vary_checks_them() {
    use formctl_io::sweep::Vary;
    let d = doc();
    let v = Vary::list(
        &d,
        "controller.c",
        vec![Value::Float(1.2), Value::Integer(2)],
    )
    .unwrap();
    assert_eq!(
        (v.spacing, v.assignment(1)),
        (Spacing::List, "controller.c=2".into())
    );
    let refused = |key: &str, values: Vec<Value>, fragment: &str| {
        let e = Vary::list(&d, key, values).unwrap_err();
        assert_eq!(e.field, key);
        assert!(e.message.contains(fragment), "{key}: {}", e.message);
    };
    refused("controller.c", vec![], "no values");
    refused(
        "controller.c",
        vec![Value::Integer(1), Value::Float(1.0)],
        "listed twice",
    );
    refused(
        "controller.c",
        vec![Value::Float(f64::INFINITY)],
        "not finite",
    );
    refused(
        "controller.c",
        vec![Value::Array(vec![])],
        "not a number or a word",
    );
    refused("initial.random.seed", vec![Value::Integer(1)], "--seeds");
    refused(
        "formation.radii",
        vec![Value::Integer(1)],
        "formation.radii[0]",
    );
    assert!(Vary::list(&d, "controller.cc", vec![Value::Integer(1)]).is_err());
}

/// `run_rows` (what `runs.csv` is written from, and what the Python
/// module returns) gives each run's row as a run of its own scenario does.
#[test]
fn rows_in_memory_are_each_runs_own_metrics() {
    use formctl_io::sweep::{run_rows, shard_runs};
    use formctl_sim::batch::BatchOptions;
    let args = SweepArgs {
        sets: vec!["simulation.duration=8".into()],
        vary: vec!["simulation.period=0.05,3".into()],
        seeds: Some("2..4".into()),
        ..SweepArgs::default()
    };
    let plan = Plan::new(SweepDefinition::parse(PAPER_SAMPLED, &args).unwrap(), false).unwrap();
    let runs = shard_runs(plan.runs(), None);
    let out = run_rows(&plan, &runs[1..], &BatchOptions::default()).unwrap();
    assert!(out.failures.is_empty());
    assert_eq!(
        out.rows.iter().map(|r| r.run).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    for row in &out.rows {
        let sets = plan.definition.run_overrides(row.run);
        let sc = formctl_io::scenario::parse_scenario_with_overrides(
            PAPER_SAMPLED,
            &[&args.sets[..], &sets[..]].concat(),
        )
        .unwrap();
        let report = formctl_io::runner::simulation(&sc)
            .unwrap()
            .run(&mut formctl_sim::engine::NoObserver)
            .unwrap();
        let mut want = RunRow::new(
            row.run,
            row.values.clone(),
            sc.seed(),
            row.winding_ok,
            &report,
            row.wall_time_s,
        );
        // The batch ran them together on the ensemble engine (the three
        // in one batch, their periods 0.05 and 3 in their own lanes), the
        // run alone on the fast engine: the same numbers.
        assert_eq!((row.engine.as_str(), report.engine), ("ensemble", "fast"));
        want.engine = row.engine.clone();
        assert_eq!(*row, want);
        assert_eq!(row.seed, Some(2 + row.run % 2));
    }
    // Period 3 diverges, 0.05 does not.
    assert!(out.rows[0].diverged.is_none() && out.rows[1].diverged.is_some());
}

/// A run's simulation, built from its grid point's by the run's own
/// start (`Plan::simulation`), is the one its scenario gives validated in
/// full: on every shipped scenario with a random start, over seeds and a
/// varied key, compared field by field (their `Debug` text, every number
/// in shortest round-trip form).
#[test]
fn the_cheap_run_simulation_is_the_validated_one() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let args = SweepArgs {
            sets: vec!["simulation.duration=2".into()],
            vary: vec!["controller.c=1.5,2".into()],
            seeds: Some("3..6".into()),
            ..SweepArgs::default()
        };
        let Ok(plan) = SweepDefinition::parse(&text, &args).and_then(|d| Plan::new(d, false))
        else {
            // Explicit initial positions: no seeds to vary.
            continue;
        };
        for k in 0..plan.runs() {
            let cheap = plan.simulation(k).unwrap();
            let full = plan.simulation_validated(k).unwrap();
            assert_eq!(
                format!("{cheap:?}"),
                format!("{full:?}"),
                "{}, run {k}",
                path.display()
            );
        }
        checked += 1;
    }
    assert!(checked >= 5, "{checked} scenarios checked");
}

/// A sweep's warnings count runs: 16 periods x 50 seeds are 800 runs,
/// and a period warning raised twice by one grid point (beyond `h_max`
/// and beyond `h*`) counts its 50 runs once (the count was 1100).
#[test]
fn warnings_count_runs_not_warnings() {
    let args = SweepArgs {
        vary: vec!["simulation.period=0.05:0.2:16".into()],
        seeds: Some("0..50".into()),
        ..SweepArgs::default()
    };
    let plan = Plan::new(SweepDefinition::parse(PAPER_SAMPLED, &args).unwrap(), false).unwrap();
    let period = plan
        .warnings
        .iter()
        .find(|w| w.kind == "simulation.period")
        .expect("a period warning");
    // Every point warns about the period (all are above h_max).
    let warned = plan
        .points
        .iter()
        .filter(|p| {
            formctl_io::check::check_scenario(&p.scenario, false)
                .warnings
                .iter()
                .any(|w| w.starts_with("simulation.period:"))
        })
        .count() as u64;
    assert_eq!(period.runs, 50 * warned);
    assert!(period.runs <= plan.runs());
    for w in &plan.warnings {
        assert!(w.runs <= plan.runs(), "{w:?}");
    }
}
