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
    ])
    .expect_code(0);
    // Every number of summary.md, recomputed from the run's own files and
    // by independent routes (see claims.rs).
    crate::claims::check_summary(&dir);
    // Without figures, the summary neither lists nor shows any.
    let summary = std::fs::read_to_string(dir.join("summary.md")).expect("no summary.md");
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
