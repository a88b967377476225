//! Every row of `runs.csv` is what `formctl run` measures: one point, every
//! override, the grid's order, the summary, and view.html's commands.

use super::*;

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
