//! `formctl run`: what it writes, and that the same scenario gives the same
//! bytes.

use crate::common::*;
use serde_json::Value;
use std::path::Path;

const FIGURES: [&str; 3] = ["trajectories", "errors", "topology"];

/// Runs `formctl run FILE --out DIR ARGS...` and expects exit code 0.
#[track_caller]
fn run_ok(file: &Path, out_dir: &Path, args: &[&str]) -> Output {
    let mut all: Vec<std::ffi::OsString> =
        vec!["run".into(), file.into(), "--out".into(), out_dir.into()];
    all.extend(args.iter().map(std::ffi::OsString::from));
    let out = formctl(&all);
    out.expect_code(0);
    out
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// metrics.json without the one machine-dependent key.
fn metrics_without_wall_time(dir: &Path) -> Value {
    let mut m = read_json(&dir.join("metrics.json"));
    m.as_object_mut().unwrap().remove("wall_time_s");
    m
}

/// Everything a run directory must hold for a scenario of `n` agents with
/// the `edges` (1-based, in file order), checked against each other.
/// Returns metrics.json.
#[track_caller]
fn check_run_directory(dir: &Path, n: usize, edges: &[(usize, usize)], plots: bool) -> Value {
    for f in [
        "scenario.toml",
        "trajectory.csv",
        "errors.csv",
        "metrics.json",
    ] {
        assert!(dir.join(f).is_file(), "{} has no {f}", dir.display());
    }

    // trajectory.csv
    let traj = Csv::read(&dir.join("trajectory.csv"));
    assert_eq!(traj.header, ["t", "agent", "x", "y"]);
    assert!(!traj.rows.is_empty());
    assert_eq!(
        traj.rows.len() % (n + 1),
        0,
        "trajectory rows are not a whole number of records of N + 1 = {}",
        n + 1
    );
    let records = traj.rows.len() / (n + 1);
    for r in 0..records {
        let t = &traj.rows[r * (n + 1)][0];
        for a in 0..=n {
            let row = &traj.rows[r * (n + 1) + a];
            assert_eq!(&row[0], t, "record {r} mixes times");
            assert_eq!(row[1], a.to_string(), "record {r}: agent order");
            for k in [0, 2, 3] {
                let v: f64 = row[k].parse().unwrap();
                assert!(v.is_finite(), "record {r} agent {a}: {row:?}");
            }
        }
    }
    assert_eq!(traj.num(0, 0), 0.0, "the first record is at t = 0");
    let times: Vec<f64> = (0..records).map(|r| traj.num(r * (n + 1), 0)).collect();
    assert!(
        times.windows(2).all(|w| w[0] < w[1]),
        "record times do not increase"
    );

    // errors.csv
    let errs = Csv::read(&dir.join("errors.csv"));
    let mut header = vec!["t".to_string()];
    header.extend((1..=n).map(|i| format!("radial_error_{i}")));
    header.extend(edges.iter().map(|(i, j)| format!("spacing_error_{i}_{j}")));
    header.push("min_pair_distance".into());
    assert_eq!(errs.header, header);
    assert_eq!(
        errs.rows.len(),
        records,
        "errors.csv has one row per record"
    );
    for (r, t) in times.iter().enumerate() {
        assert_eq!(errs.num(r, 0), *t, "errors.csv row {r} time");
    }
    // min_pair_distance recomputed from the trajectory, at the first record.
    let pos = |r: usize, a: usize| (traj.num(r * (n + 1) + a, 2), traj.num(r * (n + 1) + a, 3));
    let mut min0 = f64::INFINITY;
    for i in 1..=n {
        for j in (i + 1)..=n {
            let (p, q) = (pos(0, i), pos(0, j));
            min0 = min0.min(((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt());
        }
    }
    let col_min = errs.column("min_pair_distance");
    assert!(
        (errs.num(0, col_min) - min0).abs() < 1e-9,
        "min_pair_distance at t = 0: {} vs {min0} from the trajectory",
        errs.num(0, col_min)
    );

    // metrics.json
    let m = read_json(&dir.join("metrics.json"));
    assert_keys(
        &m,
        &[
            "formctl_version",
            "scenario",
            "mode",
            "engine",
            "method",
            "angle_error",
            "agents",
            "edges",
            "duration",
            "seed",
            "final",
            "min_pair_distance",
            "convergence_time",
            "tolerance",
            "diverged",
            "chattering",
            "events",
            "noise_seed",
            "sampling_seed",
            "solver",
            "robot",
            "safety",
            "robotarium",
            "wall_time_s",
        ],
        "metrics.json",
    );
    assert_keys(
        &m["final"],
        &[
            "t",
            "radius",
            "radial_error",
            "spacing_error",
            "radial_error_max",
            "spacing_error_max",
        ],
        "metrics.json final",
    );
    assert_keys(
        &m["min_pair_distance"],
        &["value", "t", "agents"],
        "metrics.json min_pair_distance",
    );
    assert_keys(
        &m["solver"],
        &["steps", "rejected", "rhs_evaluations", "switches"],
        "metrics.json solver",
    );
    assert_eq!(m["formctl_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["agents"], n);
    assert_eq!(m["edges"], edges.len());
    assert!(f(&m["wall_time_s"], "wall_time_s") >= 0.0);
    assert!(f(&m["tolerance"], "tolerance") > 0.0);
    for k in ["steps", "rejected", "rhs_evaluations"] {
        assert!(m["solver"][k].is_u64(), "solver.{k}: {}", m["solver"][k]);
    }
    assert!(m["solver"]["steps"].as_u64().unwrap() > 0);
    // The paper's law is covered by the fast engine, which `auto` picks.
    assert_eq!(m["engine"], "fast");
    assert_eq!(m["chattering"], serde_json::Value::Null);

    // final: the last row of errors.csv.
    let fin = &m["final"];
    let last = records - 1;
    assert_eq!(f(&fin["t"], "final.t"), times[last]);
    let radial = fin["radial_error"].as_array().unwrap();
    assert_eq!(radial.len(), n);
    assert_eq!(fin["radius"].as_array().unwrap().len(), n);
    let mut rmax = 0.0f64;
    for (i, v) in radial.iter().enumerate() {
        let v = f(v, "final.radial_error");
        assert!(
            close(v, errs.num(last, 1 + i)),
            "final radial error of agent {}: {v} vs errors.csv {}",
            i + 1,
            errs.num(last, 1 + i)
        );
        // rho_i from the trajectory.
        let (p, q) = (pos(last, i + 1), pos(last, 0));
        let rho = ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt();
        assert!(
            (rho - f(&fin["radius"][i], "final.radius")).abs() < 1e-9,
            "final radius of agent {}",
            i + 1
        );
        rmax = rmax.max(v.abs());
    }
    assert!(close(rmax, f(&fin["radial_error_max"], "radial_error_max")));
    let spacing = fin["spacing_error"].as_array().unwrap();
    assert_eq!(spacing.len(), edges.len());
    let mut smax = 0.0f64;
    for (k, (e, (i, j))) in spacing.iter().zip(edges).enumerate() {
        assert_keys(e, &["i", "j", "value"], "final.spacing_error[]");
        assert_eq!((&e["i"], &e["j"]), (&Value::from(*i), &Value::from(*j)));
        let v = f(&e["value"], "spacing value");
        assert!(
            close(v, errs.num(last, 1 + n + k)),
            "final spacing error {i}->{j}: {v} vs errors.csv {}",
            errs.num(last, 1 + n + k)
        );
        smax = smax.max(v.abs());
    }
    assert!(close(
        smax,
        f(&fin["spacing_error_max"], "spacing_error_max")
    ));

    // min_pair_distance: the smallest of the column, at its time.
    let mp = &m["min_pair_distance"];
    let (best_row, best) = (0..records)
        .map(|r| (r, errs.num(r, col_min)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(
        close(f(&mp["value"], "min_pair_distance.value"), best),
        "metrics min pair {} vs errors.csv {best}",
        mp["value"]
    );
    assert_eq!(f(&mp["t"], "min_pair_distance.t"), times[best_row]);
    let agents = mp["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 2);
    let (a, b) = (agents[0].as_u64().unwrap(), agents[1].as_u64().unwrap());
    assert!(1 <= a && a < b && b <= n as u64, "agents {a}, {b}");

    // convergence_time by its definition, from errors.csv.
    let tol = f(&m["tolerance"], "tolerance");
    let within = |r: usize| (1..col_min).all(|c| errs.num(r, c).abs() < tol);
    let mut expected = None;
    for r in (0..records).rev() {
        if within(r) {
            expected = Some(times[r]);
        } else {
            break;
        }
    }
    match expected {
        Some(t) => assert_eq!(f(&m["convergence_time"], "convergence_time"), t),
        None => assert_eq!(m["convergence_time"], Value::Null),
    }

    // Figures.
    for fig in FIGURES {
        let png = dir.join(format!("{fig}.png"));
        let svg = dir.join(format!("{fig}.svg"));
        if plots {
            assert!(
                read(&png).starts_with(PNG_SIGNATURE),
                "{} is not a PNG",
                png.display()
            );
            let text = String::from_utf8(read(&svg)).expect("the SVG is not UTF-8");
            assert!(text.contains("<svg"), "{} is not an SVG", svg.display());
        } else {
            assert!(!png.exists(), "--no-plots wrote {}", png.display());
            assert!(!svg.exists(), "--no-plots wrote {}", svg.display());
        }
    }
    // The animation and the viewer, next to the figures.
    let (gif, html) = (dir.join("animation.gif"), dir.join("view.html"));
    if plots {
        assert!(
            read(&gif).starts_with(b"GIF89a"),
            "{} is not a GIF",
            gif.display()
        );
        let page = String::from_utf8(read(&html)).expect("view.html is not UTF-8");
        assert!(
            page.contains("window.formctl"),
            "{} is not the viewer",
            html.display()
        );
    } else {
        assert!(
            !gif.exists() && !html.exists(),
            "--no-plots wrote the animation or the viewer"
        );
    }
    m
}

fn ring(n: usize) -> Vec<(usize, usize)> {
    (1..=n).map(|k| (k, k % n + 1)).collect()
}

fn chain(n: usize) -> Vec<(usize, usize)> {
    (1..n).map(|k| (k, k + 1)).collect()
}

#[test]
fn run_paper_sampled_writes_everything_and_reproduces() {
    let s = Scratch::new("run_paper_sampled");
    let file = shipped("paper-sampled");
    let dir = s.path("a");
    let out = run_ok(&file, &dir, &[]);
    // Not quiet: the summary on stdout, the h_max warning on stderr.
    assert!(out.stdout.contains("paper-sampled"), "{}", out.stdout);
    assert!(out.stderr.contains("h_max"), "{}", out.stderr);
    let m = check_run_directory(&dir, 7, &ring(7), true);
    assert_eq!(m["scenario"], "paper-sampled");
    assert_eq!(m["mode"], "sampled");
    assert_eq!(f(&m["duration"], "duration"), 60.0);
    assert_eq!(m["seed"], 7);
    assert_eq!(f(&m["final"]["t"], "final.t"), 60.0);
    assert_eq!(m["diverged"], false);
    assert!(close(f(&m["tolerance"], "tolerance"), 1e-3));
    // The paper's case settles near the hold map's relative equilibrium,
    // not at R_i: rho*_i^2 = R_i^2 + (1 - sqrt(1 - b^2)) / kappa with
    // b = h lambda mu c, kappa = h lambda gamma c (up to 2.185e-2 off R_i).
    // The target's sinusoid moves it a little (under 10% of the offset, the
    // moving target's held feed-forward), so a loop settling at R_i, or the
    // paper's first-order polar model (no offset), fails here.
    let (h, l, g, mu, c) = (0.1, 0.5, 1.0, -1.0, 1.1);
    let (b, kappa) = (h * l * mu * c, h * l * g * c);
    let lift: f64 = (1.0 - (1.0f64 - b * b).sqrt()) / kappa;
    for (i, (e, rho)) in m["final"]["radial_error"]
        .as_array()
        .unwrap()
        .iter()
        .zip(m["final"]["radius"].as_array().unwrap())
        .enumerate()
    {
        let (e, rho) = (f(e, "radial_error"), f(rho, "radius"));
        let r = rho - e;
        let offset = (r * r + lift).sqrt() - r;
        assert!(
            (e - offset).abs() < 0.1 * offset,
            "agent {}: settled {e} off R_i, the hold map's equilibrium {offset}",
            i + 1
        );
    }
    assert!(f(&m["min_pair_distance"]["value"], "min pair") > 0.0);
    // output_interval 0.05 over 60 s in sampled mode (h = 0.1): a record
    // every period, 601 in all.
    let errs = Csv::read(&dir.join("errors.csv"));
    assert_eq!(errs.rows.len(), 601);
    let traj = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert_eq!(traj.lines().count(), 1 + 601 * 8);
    // The resolved scenario records the seed and its draw.
    let resolved = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    assert!(resolved.contains("name = \"paper-sampled\""), "{resolved}");
    assert!(resolved.contains("positions"), "{resolved}");
    assert!(resolved.contains("seed = 7"), "{resolved}");

    // The resolved scenario reproduces the run, byte for byte.
    let again = s.path("b");
    run_ok(
        &dir.join("scenario.toml"),
        &again,
        &["--no-plots", "--quiet"],
    );
    for f in ["trajectory.csv", "errors.csv", "scenario.toml"] {
        assert!(
            read(&dir.join(f)) == read(&again.join(f)),
            "rerunning the resolved scenario.toml changed {f}"
        );
    }
    assert_eq!(
        metrics_without_wall_time(&dir),
        metrics_without_wall_time(&again)
    );
}

#[test]
fn run_polygon_chain_short() {
    let s = Scratch::new("run_polygon_chain");
    let file = shipped("polygon-chain");
    let dir = s.path("a");
    let out = run_ok(&file, &dir, &["--set", "simulation.duration=5", "--quiet"]);
    assert!(out.stdout.is_empty(), "--quiet printed: {}", out.stdout);
    let m = check_run_directory(&dir, 6, &chain(6), true);
    assert_eq!(m["scenario"], "polygon-chain");
    assert_eq!(m["mode"], "continuous");
    assert_eq!(f(&m["duration"], "duration"), 5.0);
    assert_eq!(f(&m["final"]["t"], "final.t"), 5.0);
    assert_eq!(m["seed"], 11);
    assert_eq!(m["diverged"], false);
    // Default output_interval 0.05 over 5 s: 101 records of 7 rows.
    let traj = Csv::read(&dir.join("trajectory.csv"));
    assert_eq!(traj.rows.len(), 101 * 7);
    // The target is static at the origin.
    for r in 0..101 {
        assert_eq!(traj.rows[r * 7][1], "0");
        assert_eq!(traj.num(r * 7, 2), 0.0);
        assert_eq!(traj.num(r * 7, 3), 0.0);
    }
    // The override is in the resolved scenario.
    let resolved = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    assert!(resolved.contains("duration = 5.0"), "{resolved}");
}

#[test]
fn same_scenario_twice_gives_the_same_bytes() {
    let s = Scratch::new("reproducible");
    for (stem, sets) in [
        ("polygon-chain", "simulation.duration=5"),
        ("paper-continuous", "simulation.duration=5"),
        ("circling-target", "simulation.duration=5"),
        ("star", "simulation.duration=5"),
        ("waypoints", "simulation.duration=5"),
    ] {
        let file = shipped(stem);
        let a = s.path(&format!("{stem}-a"));
        let b = s.path(&format!("{stem}-b"));
        let c = s.path(&format!("{stem}-c"));
        // The first two runs draw their figures: those too are the same
        // bytes, PNG and SVG.
        let args = ["--set", sets, "--quiet"];
        run_ok(&file, &a, &args);
        run_ok(&file, &b, &args);
        for fig in FIGURES {
            for ext in ["png", "svg"] {
                let name = format!("{fig}.{ext}");
                let bytes = read(&a.join(&name));
                assert!(
                    bytes.len() > 1000,
                    "{stem}: {name} is {} bytes",
                    bytes.len()
                );
                assert!(
                    bytes == read(&b.join(&name)),
                    "{stem}: two runs drew different {name}"
                );
            }
        }
        for f in ["trajectory.csv", "errors.csv", "scenario.toml"] {
            assert!(
                read(&a.join(f)) == read(&b.join(f)),
                "{stem}: two runs wrote different {f}"
            );
        }
        assert_eq!(
            metrics_without_wall_time(&a),
            metrics_without_wall_time(&b),
            "{stem}: metrics.json differs beyond wall_time_s"
        );
        // The resolved file reproduces the run and resolves to itself.
        run_ok(&a.join("scenario.toml"), &c, &["--no-plots", "--quiet"]);
        for f in ["trajectory.csv", "errors.csv", "scenario.toml"] {
            assert!(
                read(&a.join(f)) == read(&c.join(f)),
                "{stem}: running the resolved scenario.toml changed {f}"
            );
        }
    }
}

#[test]
fn no_plots_writes_no_figures() {
    let s = Scratch::new("no_plots");
    let dir = s.path("out");
    run_ok(
        &shipped("star"),
        &dir,
        &["--set", "simulation.duration=2", "--no-plots", "--quiet"],
    );
    check_run_directory(&dir, 5, &[(2, 1), (3, 1), (4, 1), (5, 1)], false);
    let images: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect();
    assert!(images.is_empty(), "--no-plots wrote {images:?}");
}

#[test]
fn mode_flag_switches_the_mode() {
    let s = Scratch::new("mode_flag");
    // paper-continuous keeps period = 0.1 for exactly this.
    let dir = s.path("sampled");
    run_ok(
        &shipped("paper-continuous"),
        &dir,
        &[
            "--mode",
            "sampled",
            "--set",
            "simulation.duration=2",
            "--no-plots",
            "--quiet",
        ],
    );
    let m = read_json(&dir.join("metrics.json"));
    assert_eq!(m["mode"], "sampled");
    let resolved = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    assert!(resolved.contains("mode = \"sampled\""), "{resolved}");
    assert!(resolved.contains("period = 0.1"), "{resolved}");
    // With h = 0.1 records fall on whole periods: 0, 0.1, ..., 2.
    assert_eq!(Csv::read(&dir.join("errors.csv")).rows.len(), 21);

    let dir = s.path("continuous");
    run_ok(
        &shipped("paper-sampled"),
        &dir,
        &[
            "--mode",
            "continuous",
            "--set",
            "simulation.duration=2",
            "--no-plots",
            "--quiet",
        ],
    );
    assert_eq!(read_json(&dir.join("metrics.json"))["mode"], "continuous");
}

#[test]
fn mode_flag_matches_set_and_file() {
    // --mode sampled on paper-continuous is the same run as paper-sampled.
    let s = Scratch::new("mode_equiv");
    let a = s.path("flag");
    let b = s.path("file");
    let args = ["--set", "simulation.duration=3", "--no-plots", "--quiet"];
    let mut with_mode = vec!["--mode", "sampled"];
    with_mode.extend(args);
    run_ok(&shipped("paper-continuous"), &a, &with_mode);
    run_ok(&shipped("paper-sampled"), &b, &args);
    assert!(
        read(&a.join("trajectory.csv")) == read(&b.join("trajectory.csv")),
        "--mode sampled on paper-continuous differs from paper-sampled"
    );
}

#[test]
fn default_output_directory_is_runs_name() {
    let s = Scratch::new("default_out");
    let out = formctl_in(
        Some(&s.dir),
        &[
            "run".as_ref(),
            shipped("polygon-chain").as_os_str(),
            "--set".as_ref(),
            "simulation.duration=1".as_ref(),
            "--no-plots".as_ref(),
            "--quiet".as_ref(),
        ],
    );
    out.expect_code(0);
    let dir = s.dir.join("runs").join("polygon-chain");
    for f in [
        "scenario.toml",
        "trajectory.csv",
        "errors.csv",
        "metrics.json",
    ] {
        assert!(dir.join(f).is_file(), "no {f} in {}", dir.display());
    }
    // Nothing else next to runs/.
    let top: Vec<_> = std::fs::read_dir(&s.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(top, vec![std::ffi::OsString::from("runs")]);
}

#[test]
fn rerun_into_the_same_directory_overwrites() {
    let s = Scratch::new("rerun_same_dir");
    let dir = s.path("out");
    let file = shipped("polygon-chain");
    run_ok(
        &file,
        &dir,
        &["--set", "simulation.duration=2", "--no-plots", "--quiet"],
    );
    run_ok(
        &file,
        &dir,
        &["--set", "simulation.duration=1", "--no-plots", "--quiet"],
    );
    let m = read_json(&dir.join("metrics.json"));
    assert_eq!(f(&m["duration"], "duration"), 1.0);
    assert_eq!(Csv::read(&dir.join("errors.csv")).rows.len(), 21);
}

/// `formctl run --format parquet FILE` with `out` as the output directory.
fn run_parquet(out: &Path) -> Output {
    let o = formctl(&[
        "run".as_ref(),
        shipped("polygon-chain").as_os_str(),
        "--set".as_ref(),
        "simulation.duration=1".as_ref(),
        "--format".as_ref(),
        "parquet".as_ref(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    o.no_panic();
    o
}

/// Built with Parquet (the default): `--format parquet` writes the
/// trajectory as Parquet instead of CSV, and the rest as usual. (The
/// Parquet content itself is read back in formctl-io's writer tests.)
#[cfg(feature = "parquet")]
#[test]
fn parquet_format_writes_a_parquet_trajectory() {
    let s = Scratch::new("parquet");
    let dir = s.path("out");
    run_parquet(&dir).expect_code(0);
    let bytes = read(&dir.join("trajectory.parquet"));
    // A Parquet file opens and ends with the magic "PAR1".
    assert!(bytes.len() > 8 && bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"));
    assert!(!dir.join("trajectory.csv").exists());
    // errors.csv and metrics.json are still written, for the same run.
    let errs = Csv::read(&dir.join("errors.csv"));
    assert_eq!(errs.rows.len(), 21);
    assert_eq!(
        read_json(&dir.join("metrics.json"))["scenario"],
        "polygon-chain"
    );
}

/// Built without Parquet (`--no-default-features`): `--format parquet` is
/// refused before running, naming the format, and nothing is written.
/// `scripts/test-all` runs this build too.
#[cfg(not(feature = "parquet"))]
#[test]
fn parquet_without_the_feature_is_refused_before_running() {
    let s = Scratch::new("parquet");
    let dir = s.path("out");
    run_parquet(&dir).expect_code(1).stderr_has(&["parquet"]);
    assert!(
        !dir.exists(),
        "refused parquet but created {}",
        dir.display()
    );
}

#[test]
fn scenario_name_cannot_escape_the_runs_directory() {
    let s = Scratch::new("name_escape");
    let escape = s.dir.join("escaped");
    let text = base_with("name = \"t-base\"", "name = \"../escaped\"");
    let file = s.write("scenario.toml", &text);
    let out = formctl_in(
        Some(&s.dir),
        &[
            "run".as_ref(),
            file.as_os_str(),
            "--no-plots".as_ref(),
            "--quiet".as_ref(),
        ],
    );
    out.no_panic();
    assert!(
        !escape.exists(),
        "the default output directory runs/<name> escaped runs/: {} was written",
        escape.display()
    );
    if out.code == 0 {
        assert!(s.dir.join("runs").is_dir());
    } else {
        out.expect_code(1).stderr_has(&["name"]);
    }
}

/// The run summary prints times as the output interval resolves them: the
/// paper's continuous case converges at the recorded time 786 x 0.05, which
/// is 39.300000000000004 in floating point.
#[test]
fn run_summary_prints_times_rounded_to_the_output_interval() {
    let s = Scratch::new("run-summary-times");
    let out = formctl(&[
        "run".as_ref(),
        shipped("paper-continuous").as_os_str(),
        "--out".as_ref(),
        s.path("r").as_os_str(),
        "--no-plots".as_ref(),
    ]);
    out.expect_code(0);
    let m = read_json(&s.path("r").join("metrics.json"));
    let t = f(&m["convergence_time"], "convergence_time");
    assert_eq!(
        t.to_string(),
        "39.300000000000004",
        "the recorded time itself"
    );
    assert!(
        out.stdout
            .contains("converged (both errors < 0.001) from t = 39.30\n"),
        "{}",
        out.stdout
    );
    assert!(!out.stdout.contains("39.300000000000004"), "{}", out.stdout);
}

/// The README's table row for `metrics.json` names exactly the file's
/// top-level keys, in its order of listing, and every object's keys.
#[test]
fn readme_lists_exactly_the_metrics_keys() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let row = readme
        .lines()
        .find(|l| l.starts_with("| `metrics.json` |"))
        .expect("README has a metrics.json row");
    let list = row.split('`').nth(3).expect("the key list in backticks");
    // Top-level names and the names inside each `{...}` at depth 1.
    let (mut top, mut inner) = (Vec::new(), std::collections::BTreeMap::new());
    let (mut depth, mut word, mut owner) = (0, String::new(), String::new());
    for c in list.chars().chain([',']) {
        match c {
            '{' | '[' => {
                if depth == 0 && !word.trim().is_empty() {
                    owner = word.trim().to_string();
                    top.push(owner.clone());
                } else if depth == 1 && !word.trim().is_empty() {
                    inner
                        .entry(owner.clone())
                        .or_insert_with(Vec::new)
                        .push(word.trim().to_string());
                }
                word.clear();
                depth += 1;
            }
            '}' | ']' => {
                if depth == 1 && !word.trim().is_empty() {
                    inner
                        .entry(owner.clone())
                        .or_insert_with(Vec::new)
                        .push(word.trim().to_string());
                }
                word.clear();
                depth -= 1;
            }
            ',' => {
                let w = word.trim().to_string();
                if depth == 0 && !w.is_empty() {
                    top.push(w);
                } else if depth == 1 && !w.is_empty() {
                    inner.entry(owner.clone()).or_insert_with(Vec::new).push(w);
                }
                word.clear();
            }
            c => word.push(c),
        }
    }
    let s = Scratch::new("readme-metrics");
    let dir = s.path("out");
    formctl(&[
        "run".as_ref(),
        shipped("agent-failures").as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
    .expect_code(0);
    let m = read_json(&dir.join("metrics.json"));
    let mut listed = top.clone();
    listed.sort();
    let mut actual: Vec<String> = m.as_object().unwrap().keys().cloned().collect();
    actual.sort();
    assert_eq!(listed, actual, "README's metrics.json keys");
    // The robots' keys (`robot`, `safety`, `robotarium`) are null above: a
    // run of the shipped Robotarium scenario (a profile and a barrier) has
    // them, shortened to 3 s.
    let robots = s.path("robots");
    formctl(&[
        "run".as_ref(),
        shipped("robotarium").as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--set".as_ref(),
        "simulation.duration=3".as_ref(),
        "--out".as_ref(),
        robots.as_os_str(),
    ])
    .expect_code(0);
    let mr = read_json(&robots.join("metrics.json"));
    for owner in ["robot", "safety", "robotarium"] {
        assert!(mr[owner].is_object(), "{owner}: {}", mr[owner]);
    }
    for (owner, keys) in inner {
        let v = if m[owner.as_str()].is_null() {
            &mr[owner.as_str()]
        } else {
            &m[owner.as_str()]
        };
        let obj = match v {
            serde_json::Value::Array(a) => a.first().and_then(|x| x.as_object()),
            v => v.as_object(),
        };
        let Some(obj) = obj else { continue };
        let mut keys = keys.clone();
        keys.sort();
        let mut got: Vec<String> = obj.keys().cloned().collect();
        got.sort();
        // `final` lists spacing_error's item keys in brackets: compare the
        // object's own keys only.
        assert_eq!(keys, got, "README's keys of {owner}");
    }
}
