//! The shipped scenarios and the docs: every file parses and passes the
//! whole check, the theorem's conditions are warnings, every key is
//! documented.

use super::*;

// ------------------------------------------------------------- warnings

#[test]
fn theorem_conditions_are_warnings() {
    let s = ok(&with(
        "controller",
        "lambda = 0.5\ngamma = 1.0\nmu = -1.0\nc = 1.0\n",
    ));
    let w = s.warnings();
    assert!(
        w.iter()
            .any(|w| w.starts_with("controller.c:") && w.contains("Theorem 1")),
        "{w:?}"
    );
    let s = ok(&with(
        "simulation",
        "mode = \"sampled\"\nperiod = 0.5\nduration = 10.0\n",
    ));
    let w = s.warnings();
    assert!(
        w.iter()
            .any(|w| w.starts_with("simulation.period:") && w.contains("h_max")),
        "{w:?}"
    );
    let s = ok(&with(
        "simulation",
        "mode = \"sampled\"\nperiod = 0.001\nduration = 10.0\n",
    ));
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
}

#[test]
fn paper_scenarios() {
    let c = paper_scenario(false);
    let s = paper_scenario(true);
    for sc in [&c, &s] {
        assert_eq!(sc.agents(), 7);
        assert_eq!(sc.gains(), &Gains::paper());
        assert_eq!(sc.seed(), Some(7));
        let ring: Vec<(usize, usize)> = sc.topology().edges().iter().map(|e| (e.i, e.j)).collect();
        assert_eq!(ring, (0..7).map(|i| (i, (i + 1) % 7)).collect::<Vec<_>>());
        assert!(matches!(
            sc.target().motion(),
            TargetMotion::Sine { speed, amplitude, omega, .. } if *speed == 0.2 && *amplitude == 1.0 && *omega == 0.2
        ));
        assert_eq!(
            sc.generated_from().map(|g| g.region),
            Some(Region::Square { half_width: 3.0 })
        );
        assert_eq!(sc.simulation().duration, 60.0);
    }
    assert_eq!(c.simulation().mode.name(), "continuous");
    assert!(c.warnings().is_empty(), "{:?}", c.warnings());
    assert_eq!(s.simulation().mode, Mode::Sampled { period: 0.1 });
    let h_max = s.problem().bounds().h_max;
    assert!((h_max - 0.0379).abs() < 1e-4, "h_max = {h_max}");
    assert!(
        s.warnings()
            .iter()
            .any(|w| w.starts_with("simulation.period:"))
    );
    // Same random start in both files.
    assert_eq!(bits(c.initial_positions()), bits(s.initial_positions()));
}

// ------------------------------------------------------- shipped files

#[test]
fn every_shipped_file_parses() {
    let dir = repo().join("scenarios");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    let mut shipped: Vec<String> = SHIPPED.iter().map(|(n, _)| n.to_string()).collect();
    shipped.sort();
    assert_eq!(on_disk, shipped, "scenarios/ and SHIPPED disagree");
    for name in &on_disk {
        let path = dir.join(name);
        let s = load_scenario(&path).unwrap_or_else(|e| panic!("{name}:\n{e}"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(SHIPPED.iter().find(|(n, _)| n == name).unwrap().1, text);
        assert_eq!(
            format!("{}.toml", s.name()),
            *name,
            "the name key should match the file name"
        );
        // The sampled files at the paper's h = 0.1 > h_max carry exactly the
        // h_max warning; every other shipped file has none.
        let sampled_at_paper_h =
            text.contains("mode = \"sampled\"") && text.contains("period = 0.1 ");
        if sampled_at_paper_h {
            assert_eq!(s.warnings().len(), 1, "{name}: {:?}", s.warnings());
        } else {
            assert!(s.warnings().is_empty(), "{name}: {:?}", s.warnings());
        }
    }
    // The paper's constants are the files of those names on disk, and
    // `paper_scenario` picks the right one for each mode.
    for (file, text, sampled) in [
        ("paper-continuous.toml", PAPER_CONTINUOUS, false),
        ("paper-sampled.toml", PAPER_SAMPLED, true),
    ] {
        let on_disk = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(text == on_disk, "the constant for {file} is not the file");
        let s = paper_scenario(sampled);
        assert_eq!(format!("{}.toml", s.name()), file);
        assert_eq!(s.simulation().mode.period().is_some(), sampled, "{file}");
    }
    assert!(PAPER_CONTINUOUS != PAPER_SAMPLED);
}

#[test]
fn shipped_files_cover_their_brief() {
    let get = |n: &str| parse_scenario(SHIPPED.iter().find(|(f, _)| *f == n).unwrap().1).unwrap();
    let chain = get("polygon-chain.toml");
    assert_eq!(chain.agents(), 6);
    assert!(chain.target().is_static());
    let star = get("star.toml");
    assert_eq!(star.agents(), 5);
    assert!(star.topology().edges().iter().all(|e| e.j == 0));
    assert!(matches!(
        star.target().motion(),
        TargetMotion::Linear { .. }
    ));
    let circ = get("circling-target.toml");
    assert_eq!(circ.agents(), 6);
    assert_eq!(circ.topology().edges().len(), 30);
    assert!(matches!(
        circ.target().motion(),
        TargetMotion::Circle { .. }
    ));
    let wp = get("waypoints.toml");
    assert!(matches!(
        wp.target().motion(),
        TargetMotion::Waypoints { .. }
    ));
}

// ----------------------------------------------------------------- docs

#[test]
fn every_key_is_documented() {
    let docs = std::fs::read_to_string(repo().join("docs/scenario.md")).unwrap();
    for (table, keys) in KNOWN_KEYS {
        for key in keys {
            let full = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            assert!(
                docs.contains(&format!("`{full}`")),
                "docs/scenario.md does not document `{full}`"
            );
        }
    }
}

/// Every shipped scenario passes the whole `check`, the winding from its
/// initial positions included: no warning at all, but for the sampled ones
/// at the paper's h = 0.1 > h_max, which have exactly that one.
#[test]
fn shipped_scenarios_pass_the_whole_check() {
    for (name, text) in SHIPPED {
        let report = formctl_scenario::check::check_text(text, &[], false);
        assert!(report.ok(), "{name}: {:?}", report.errors);
        let w = report
            .winding
            .as_ref()
            .expect("a valid scenario has a winding check");
        assert!(w.consistent, "{name}: {}", w.explain());
        let sampled_at_paper_h =
            text.contains("mode = \"sampled\"") && text.contains("period = 0.1 ");
        if !sampled_at_paper_h {
            assert!(report.warnings.is_empty(), "{name}: {:?}", report.warnings);
        } else {
            assert_eq!(report.warnings.len(), 1, "{:?}", report.warnings);
            assert!(
                report.stability_boundary.unwrap() > 0.1,
                "the paper's h = 0.1 is inside the true boundary"
            );
        }
    }
}

/// The library's `formctl_sim::paper` (used by its own tests, benchmarks and
/// example) is the shipped paper scenario, value for value.
#[test]
fn library_paper_scenario_is_the_shipped_one() {
    for (sampled, mode) in [
        (
            false,
            formctl_sim::Mode::Continuous {
                rtol: 1e-9,
                atol: 1e-12,
            },
        ),
        (
            true,
            formctl_sim::Mode::Sampled {
                period: formctl_sim::paper::PERIOD,
            },
        ),
    ] {
        let file = paper_scenario(sampled);
        let lib = formctl_sim::paper::simulation(mode);
        assert_eq!(file.gains(), lib.problem().gains());
        assert_eq!(file.topology().edges(), lib.problem().topology().edges());
        assert_eq!(file.formation(), lib.problem().formation());
        assert_eq!(file.target(), lib.target());
        assert_eq!(bits(file.initial_positions()), bits(lib.initial()));
        assert_eq!(file.simulation(), lib.config());
        assert_eq!(file.seed(), Some(formctl_sim::paper::SEED));
    }
}

/// A table where a value belongs, as a `[header]` or inline: the error
/// names that key (found by the parser property test, which had
/// `document` here).
#[test]
fn a_table_in_place_of_a_value_names_its_key() {
    let text = format!("[name]\n{}", doc(&[("name", None)]));
    assert_error(&text, "name", "expected a string");
    let text = format!(
        "{}[controller.gamma]\nx = 1\n",
        doc(&[("controller", Some("lambda = 0.5\nmu = -1.0\nc = 1.1\n"))])
    );
    assert_error(&text, "controller.gamma", "expected f64");
    assert_error(
        &with("simulation", "duration = { seconds = 10 }\n"),
        "simulation.duration",
        "expected f64",
    );
}

/// The README's million-agent example is a valid scenario of 10^6 agents
/// whose states are recorded at the start and the end only (what its
/// memory figure assumes).
#[test]
fn the_million_agent_example_is_valid() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/swarm/million.toml");
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.agents(), 1_000_000);
    assert_eq!(s.simulation().mode.period(), Some(0.1));
    assert_eq!(s.simulation().output_interval, s.simulation().duration);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
}
