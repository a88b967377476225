//! `--set key.path=value` overrides, applied before validation.

use super::*;

// ----------------------------------------------------------- overrides

#[test]
fn overrides_change_values() {
    let s = parse_scenario_with_overrides(
        PAPER_CONTINUOUS,
        &sets(&[
            "simulation.duration=30",
            "controller.mu=-2",
            "simulation.mode=sampled",
        ]),
    )
    .unwrap();
    assert_eq!(s.simulation().duration, 30.0);
    assert_eq!(s.gains().mu(), -2.0);
    assert_eq!(s.simulation().mode, Mode::Sampled { period: 0.1 });
    let s = parse_scenario_with_overrides(
        PAPER_SAMPLED,
        &sets(&[
            "simulation.mode=\"continuous\"",
            "initial.random.seed=8",
            "name = renamed run",
        ]),
    )
    .unwrap();
    assert_eq!(
        s.simulation().mode,
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12
        }
    );
    assert_eq!(s.seed(), Some(8));
    assert_eq!(s.name(), "renamed run");
    assert_ne!(
        bits(s.initial_positions()),
        bits(paper_scenario(false).initial_positions())
    );
}

#[test]
fn overrides_on_a_file() {
    let path = repo().join("scenarios/star.toml");
    let s = load_scenario_with_overrides(
        &path,
        &sets(&[
            "initial.positions[0]=[3.5, 1.0]",
            "formation.points[4][1]=-1.25",
        ]),
    )
    .unwrap();
    assert_eq!(s.initial_positions()[0], Vec2::new(3.5, 1.0));
    assert_eq!(
        s.formation_spec(),
        &FormationSpec::Points(vec![
            Vec2::new(2.0, 0.0),
            Vec2::new(0.0, 1.5),
            Vec2::new(-2.0, 0.5),
            Vec2::new(-1.0, -2.0),
            Vec2::new(1.5, -1.25),
        ])
    );
}

#[test]
fn overrides_switch_alternatives() {
    let s = parse_scenario_with_overrides(
        PAPER_CONTINUOUS,
        &sets(&[
            "topology.measures=[[1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 7]]",
            "target.motion=static",
            "formation.preset=polygon",
            "formation.count=7",
            "formation.radius=2",
            "initial.positions=[[1,1],[2,1],[3,1],[4,1],[5,1],[6,1],[7,1]]",
        ]),
    )
    .unwrap();
    assert_eq!(s.topology().edges().len(), 6);
    assert!(s.target().is_static());
    assert_eq!(s.formation().radii(), &[2.0; 7]);
    assert_eq!(s.seed(), None);
}

#[test]
fn override_to_an_unknown_key_is_refused() {
    let errs =
        parse_scenario_with_overrides(PAPER_CONTINUOUS, &sets(&["controller.muu=1"])).unwrap_err();
    assert_eq!(errs.errors()[0].field, "controller.muu");
    assert!(
        errs.errors()[0]
            .message
            .contains("unknown key `muu` in [controller]"),
        "{errs}"
    );
    let errs = apply_overrides(
        PAPER_CONTINUOUS,
        &sets(&["speed=1", "controller.mu.x=1", "simulation.duration"]),
    )
    .unwrap_err();
    assert_eq!(errs.len(), 3, "{errs}");
    assert_eq!(errs.errors()[0].field, "speed");
    assert!(errs.errors()[1].message.contains("not a table"), "{errs}");
    assert_eq!(errs.errors()[2].field, "--set");
    let errs =
        apply_overrides(PAPER_CONTINUOUS, &sets(&["formation.points[0]=[1, 1]"])).unwrap_err();
    assert!(
        errs.errors()[0].message.contains("not in the file"),
        "{errs}"
    );
    let errs = apply_overrides(PAPER_CONTINUOUS, &sets(&["target.start[5]=1"])).unwrap_err();
    assert!(errs.errors()[0].message.contains("out of range"), "{errs}");
}

#[test]
fn overridden_values_are_validated_by_key() {
    let errs = parse_scenario_with_overrides(PAPER_CONTINUOUS, &sets(&["controller.lambda=-1"]))
        .unwrap_err();
    assert!(errs.find("controller.lambda").is_some(), "{errs}");
    let errs =
        parse_scenario_with_overrides(PAPER_CONTINUOUS, &sets(&["controller.mu=nan"])).unwrap_err();
    assert!(
        errs.find("controller.mu")
            .unwrap()
            .message
            .contains("finite"),
        "{errs}"
    );
    let errs =
        parse_scenario_with_overrides(PAPER_CONTINUOUS, &sets(&["simulation.duration=true"]))
            .unwrap_err();
    let e = errs
        .find("simulation.duration")
        .unwrap_or_else(|| panic!("{errs}"));
    assert!(e.message.contains("after --set"), "{errs}");
}

#[test]
fn apply_override_on_a_table() {
    let mut t = toml::Table::new();
    apply_override(&mut t, "simulation.duration=5").unwrap();
    apply_override(
        &mut t,
        "initial.random={ region = \"disk\", radius = 1.0, seed = 2 }",
    )
    .unwrap();
    assert_eq!(t["simulation"]["duration"].as_integer(), Some(5));
    assert_eq!(t["initial"]["random"]["seed"].as_integer(), Some(2));
}
