//! The resolved TOML: it parses again into the same scenario.

use super::*;

// ---------------------------------------------------------- round trip

fn assert_same(a: &Scenario, b: &Scenario) {
    assert_eq!(a.name(), b.name());
    assert_eq!(a.gains(), b.gains());
    let edges = |s: &Scenario| -> Vec<(usize, usize, u64)> {
        s.topology()
            .edges()
            .iter()
            .map(|e| (e.i, e.j, e.weight.to_bits()))
            .collect()
    };
    assert_eq!(edges(a), edges(b));
    assert_eq!(a.formation_spec(), b.formation_spec());
    let fb = |s: &Scenario| -> Vec<u64> {
        let f = s.formation();
        f.radii()
            .iter()
            .chain(f.angles())
            .chain(f.spacing())
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(fb(a), fb(b));
    assert_eq!(bits(a.initial_positions()), bits(b.initial_positions()));
    assert_eq!(a.target(), b.target());
    assert_eq!(a.simulation(), b.simulation());
    assert_eq!(
        (a.period(), a.rtol(), a.atol()),
        (b.period(), b.rtol(), b.atol())
    );
    assert_eq!(a.seed(), b.seed());
    assert_eq!(a.generated_from(), b.generated_from());
    assert_eq!(a.warnings(), b.warnings());
}

fn round_trip(text: &str) {
    let a = ok(text);
    let resolved = a.to_resolved_toml();
    let b = parse_scenario(&resolved)
        .unwrap_or_else(|e| panic!("resolved TOML does not parse:\n{e}\n{resolved}"));
    assert_same(&a, &b);
    assert!(matches!(b.initial_spec(), InitialSpec::Positions(_)));
    let again = b.to_resolved_toml();
    assert_eq!(resolved, again, "resolving twice changed the bytes");
}

#[test]
fn resolved_toml_round_trips_every_shipped_file() {
    for (name, text) in SHIPPED {
        println!("{name}");
        round_trip(text);
    }
}

#[test]
fn resolved_toml_round_trips_other_forms() {
    let d = std::f64::consts::TAU / 3.0;
    round_trip(&with(
        "formation",
        &format!(
            "radii = [1.0, 2.0, 1.5]\nspacing = [[1, 2, {d:?}], [2, 3, {d:?}], [3, 1, {d:?}]]\n"
        ),
    ));
    round_trip(&with(
        "formation",
        "radii = [1e-7, 2.0, 1.5e300]\nangles = [-1.0, 10.0, 0.1]\n",
    ));
    round_trip(&with(
        "topology",
        "measures = [[1, 2, 0.3], [2, 3, 1e-5], [3, 1, 7.25], [1, 3]]\n",
    ));
    round_trip(&doc(&[
        // A backslash would be a path separator on Windows: names refuse it.
        ("name", Some("name = \"quote \\\" and # and \\u00e9\"\n")),
        (
            "formation",
            Some("preset = \"polygon\"\ncount = 3\nradius = 0.7\nscale = 3.3\nrotation = -2.1\n"),
        ),
        (
            "target",
            Some("motion = \"waypoints\"\npoints = [[0.1, 0.2], [3.0, -4.0]]\nspeed = 0.3\n"),
        ),
        (
            "initial",
            Some(
                "random = { region = \"disk\", radius = 2.5, seed = 9223372036854775807, stream = 3 }\n",
            ),
        ),
        (
            "simulation",
            Some("mode = \"sampled\"\nduration = 5.0\nperiod = 0.01\nrtol = 1e-6\n"),
        ),
    ]));
}

#[test]
fn resolved_toml_records_the_random_origin() {
    let s = paper_scenario(false);
    let text = s.to_resolved_toml();
    assert!(text.starts_with("# "));
    assert!(text.contains("seed = 7\n"), "{text}");
    assert!(text.contains(
        "generated_from = { region = \"square\", half_width = 3.0, seed = 7, stream = 0 }"
    ));
    assert!(text.contains("positions = [\n"));
    // Positions edited by hand no longer match their recorded origin.
    let edited = text.replacen(
        "positions = [\n    [",
        "positions = [\n    [1.25, 1.5], #",
        1,
    );
    let e = ok(&edited);
    assert!(
        e.warnings()
            .iter()
            .any(|w| w.starts_with("initial.generated_from:")),
        "{:?}",
        e.warnings()
    );
}
