//! `formctl reproduce`: the paper's Section V, both cases and the summary.

use crate::common::*;

#[test]
fn reproduce_writes_both_cases_and_the_summary() {
    let s = Scratch::new("reproduce");
    let dir = s.path("rep");
    formctl(&[
        "reproduce".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--no-studies".as_ref(),
    ])
    .expect_code(0);
    // Every number of summary.md, recomputed from the run's own files and
    // by independent routes (see claims.rs).
    crate::claims::check_summary(&dir);
    // Without figures, the summary neither lists nor shows any.
    let summary = std::fs::read_to_string(dir.join("summary.md")).expect("no summary.md");
    assert!(!dir.join("studies").exists(), "--no-studies ran studies");
    assert!(
        !summary.contains(".png") && summary.contains("no figures"),
        "{summary}"
    );
    for (case, mode) in [("continuous", "continuous"), ("sampled", "sampled")] {
        let m = read_json(&dir.join(case).join("metrics.json"));
        assert_eq!(m["mode"], mode, "{case}/metrics.json");
        assert_eq!(m["diverged"], false, "{case}");
        assert_eq!(m["agents"], 7);
        for f in ["scenario.toml", "trajectory.csv", "errors.csv"] {
            assert!(dir.join(case).join(f).is_file(), "no {case}/{f}");
        }
        let pngs: Vec<_> = std::fs::read_dir(dir.join(case))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
            .collect();
        assert!(pngs.is_empty(), "--no-plots wrote {pngs:?}");
    }
    // The reproduction runs the shipped scenarios: the same bytes as `run`.
    let run_dir = s.path("run");
    formctl(&[
        "run".as_ref(),
        shipped("paper-continuous").as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        run_dir.as_os_str(),
    ])
    .expect_code(0);
    for f in ["trajectory.csv", "scenario.toml"] {
        assert!(
            std::fs::read(run_dir.join(f)).unwrap()
                == std::fs::read(dir.join("continuous").join(f)).unwrap(),
            "reproduce's continuous/{f} differs from `run paper-continuous`"
        );
    }
}

/// The studies section, at 4 seeds per grid point: every number it quotes
/// is recomputed here from the studies' own runs.csv, and each study is a
/// sweep that `formctl sweep` reruns to the same rows.
#[test]
fn reproduce_studies_are_measured_from_their_sweeps() {
    let s = Scratch::new("reproduce-studies");
    let dir = s.path("rep");
    formctl(&[
        "reproduce".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--study-seeds".as_ref(),
        "4".as_ref(),
    ])
    .expect_code(0);
    let summary = std::fs::read_to_string(dir.join("summary.md")).expect("no summary.md");
    assert!(summary.contains("## The studies the paper is missing, measured"));
    let studies = dir.join("studies");
    // The sampled law against h: the converged and diverged shares of
    // every period, from runs.csv.
    let h = Csv::read(&studies.join("sampling-period/runs.csv"));
    assert_eq!(h.rows.len(), 17 * 4, "17 periods x 4 seeds");
    let (col_h, col_c, col_d) = (
        h.column("simulation.period"),
        h.column("converged"),
        h.column("diverged"),
    );
    for chunk in h.rows.chunks(4) {
        let period = &chunk[0][col_h];
        let conv = chunk.iter().filter(|r| r[col_c] == "true").count();
        let div = chunk.iter().filter(|r| !r[col_d].is_empty()).count();
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("| {period} |")))
            .unwrap_or_else(|| panic!("no row for h = {period}"));
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert!(
            cells[4].starts_with(&format!("{:.1}% (", 25.0 * conv as f64)),
            "h = {period}: converged {conv} of 4, the summary says {line}"
        );
        assert_eq!(
            cells[6],
            format!("{:.1}%", 25.0 * div as f64),
            "h = {period}: {line}"
        );
    }
    // The closest approach: the share within 10% of R_min, from runs.csv.
    let r_min: f64 = summary
        .split("R_min = min_i R_i = ")
        .nth(1)
        .and_then(|t| {
            t.split(['.', ' '])
                .take(2)
                .collect::<Vec<_>>()
                .join(".")
                .parse()
                .ok()
        })
        .expect("R_min is quoted");
    for law in ["continuous", "sampled"] {
        let c = Csv::read(&studies.join(format!("closest-approach-{law}/runs.csv")));
        assert_eq!(c.rows.len(), 4);
        let col = c.column("min_pair_distance");
        let within = (0..4).filter(|&r| c.num(r, col) < 0.1 * r_min).count();
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("| {law} | 4 |")))
            .unwrap_or_else(|| panic!("no closest-approach row for {law}"));
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert!(
            cells[7].starts_with(&format!("{:.1}% (", 25.0 * within as f64)),
            "{law}: {within} of 4 within 10% of R_min; the summary says {line}"
        );
    }
    // A study is a sweep: its sweep.toml reruns to the same rows.
    let again = s.path("again");
    formctl(&[
        "sweep".as_ref(),
        studies.join("sampling-period/sweep.toml").as_os_str(),
        "--out".as_ref(),
        again.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
    ])
    .expect_code(0);
    let strip = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(
        strip(&studies.join("sampling-period/runs.csv")),
        strip(&again.join("runs.csv"))
    );
}
