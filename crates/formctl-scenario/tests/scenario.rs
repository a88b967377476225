//! Scenario files: every refusal names its key and reason; shipped files
//! parse; the resolved TOML round-trips; `--set` overrides.

use std::path::{Path, PathBuf};

use formctl_core::{Gains, Vec2};
use formctl_scenario::scenario::{
    KNOWN_KEYS, PAPER_CONTINUOUS, PAPER_SAMPLED, SHIPPED, Scenario, ScenarioErrors, apply_override,
    apply_overrides, load_scenario, load_scenario_with_overrides, paper_scenario, parse_scenario,
    parse_scenario_with_overrides,
};
use formctl_sim::{FormationSpec, InitialSpec, Mode, Region, TargetMotion};

// ---------------------------------------------------------------- helpers

const SECTIONS: [(&str, &str); 7] = [
    ("name", "name = \"test\"\n"),
    (
        "controller",
        "lambda = 0.5\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
    ),
    (
        "formation",
        "points = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]\n",
    ),
    ("topology", "preset = \"ring\"\n"),
    ("target", "motion = \"static\"\n"),
    (
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.5]]\n",
    ),
    ("simulation", "duration = 10.0\n"),
];

/// A valid three-agent document with some sections replaced (`None`: the
/// section is left out).
fn doc(replace: &[(&str, Option<&str>)]) -> String {
    let mut out = String::new();
    for (name, body) in SECTIONS {
        let body = match replace.iter().find(|(n, _)| *n == name) {
            Some((_, None)) => continue,
            Some((_, Some(b))) => b,
            None => body,
        };
        if name == "name" {
            out.push_str(body);
        } else {
            out.push_str(&format!("[{name}]\n{body}"));
        }
    }
    out
}

fn with(section: &str, body: &str) -> String {
    doc(&[(section, Some(body))])
}

fn errors(text: &str) -> ScenarioErrors {
    match parse_scenario(text) {
        Ok(_) => panic!("expected errors, the scenario was accepted:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts some error names `field` and has `fragment` in its message.
#[track_caller]
fn assert_error(text: &str, field: &str, fragment: &str) -> ScenarioErrors {
    let errs = errors(text);
    assert!(!errs.is_empty());
    assert!(
        errs.iter()
            .any(|e| e.field == field && e.message.contains(fragment)),
        "no error on `{field}` containing {fragment:?}; got:\n{errs}\n--- document:\n{text}"
    );
    errs
}

fn ok(text: &str) -> Scenario {
    match parse_scenario(text) {
        Ok(s) => s,
        Err(e) => panic!("expected a valid scenario, got:\n{e}\n--- document:\n{text}"),
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bits(points: &[Vec2]) -> Vec<(u64, u64)> {
    points
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect()
}

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn base_document_is_valid() {
    let s = ok(&doc(&[]));
    assert_eq!(s.name(), "test");
    assert_eq!(s.agents(), 3);
    assert_eq!(s.topology().edges().len(), 3);
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
}

// ------------------------------------------------------ TOML-level errors

#[test]
fn syntax_error_has_line_and_column() {
    let text = "name = \"t\"\n[controller\nlambda = 1\n";
    assert_error(text, "syntax", "line 2, column");
}

#[test]
fn syntax_error_duplicate_key() {
    let text = with(
        "controller",
        "lambda = 0.5\nlambda = 0.6\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
    );
    assert_error(&text, "syntax", "line 4");
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = with(
        "controller",
        "lambda = 0.5\ngamma = 1.0\nmu = -1.0\nc = 1.1\nlamda = 0.5\n",
    );
    let line = text.lines().position(|l| l.starts_with("lamda")).unwrap() + 1;
    let errs = assert_error(&text, "controller.lamda", "unknown field `lamda`");
    assert!(
        errs.errors()[0]
            .message
            .contains(&format!("line {line}, column 1")),
        "{errs}"
    );
    assert_eq!(errs.len(), 1);
}

#[test]
fn unknown_top_level_key_and_table() {
    assert_error(
        &format!("colour = 1\n{}", doc(&[])),
        "colour",
        "unknown field `colour`",
    );
    assert_error(
        &format!("{}[extras]\nx = 1\n", doc(&[])),
        "extras",
        "unknown field `extras`",
    );
}

#[test]
fn unknown_key_inside_inline_table() {
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 3.0, seed = 1, sead = 2 }\n",
    );
    assert_error(&text, "initial.random.sead", "unknown field `sead`");
}

#[test]
fn wrong_type_is_located() {
    let text = with("simulation", "duration = \"long\"\n");
    assert_error(&text, "simulation.duration", "line ");
    let text = with(
        "formation",
        "preset = \"polygon\"\ncount = 6.5\nradius = 1.0\n",
    );
    assert_error(&text, "formation.count", "line ");
    let text = with(
        "formation",
        "radii = [1.0, \"two\", 3.0]\nangles = [0.0, 1.0, 2.0]\n",
    );
    assert_error(&text, "formation.radii[1]", "line ");
}

// ------------------------------------------------------ non-finite numbers

#[test]
fn nan_and_infinity_are_refused_by_key() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = 1.0\nmu = nan\nc = 1.1\n",
        ),
        "controller.mu",
        "finite",
    );
    assert_error(
        &with(
            "controller",
            "lambda = inf\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.lambda",
        "finite",
    );
    assert_error(
        &with(
            "formation",
            "radii = [1.0, inf, 1.0]\nangles = [0.0, 2.0, 4.0]\n",
        ),
        "formation.radii[1]",
        "finite",
    );
    assert_error(
        &with(
            "formation",
            "points = [[-inf, 0.0], [0.0, 1.0], [-1.0, 0.0]]\n",
        ),
        "formation.points[0]",
        "finite",
    );
    assert_error(
        &with("simulation", "duration = nan\n"),
        "simulation.duration",
        "finite",
    );
    assert_error(
        &with("target", "motion = \"linear\"\nvelocity = [0.1, nan]\n"),
        "target.velocity",
        "finite",
    );
    assert_error(
        &with(
            "initial",
            "positions = [[2.0, 0.0], [0.0, inf], [-2.0, 0.0]]\n",
        ),
        "initial.positions[1]",
        "finite",
    );
}

// -------------------------------------------------------------- gains

#[test]
fn non_positive_lambda_and_gamma() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.0\ngamma = 1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.lambda",
        "> 0",
    );
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = -1.0\nmu = -1.0\nc = 1.1\n",
        ),
        "controller.gamma",
        "> 0",
    );
}

#[test]
fn mu_zero_is_refused() {
    assert_error(
        &with(
            "controller",
            "lambda = 0.5\ngamma = 1.0\nmu = 0.0\nc = 1.1\n",
        ),
        "controller.mu",
        "non-zero",
    );
}

#[test]
fn missing_gain_and_missing_table() {
    assert_error(
        &with("controller", "lambda = 0.5\ngamma = 1.0\nmu = -1.0\n"),
        "controller.c",
        "missing",
    );
    assert_error(&doc(&[("controller", None)]), "controller", "missing table");
    assert_error(&doc(&[("name", None)]), "name", "missing");
}

// ------------------------------------------------------------ formation

#[test]
fn non_positive_radius() {
    assert_error(
        &with(
            "formation",
            "radii = [1.0, 2.0, 0.0]\nangles = [0.0, 2.0, 4.0]\n",
        ),
        "formation.radii[2]",
        "R_3 = 0.0 must be > 0",
    );
    assert_error(
        &with(
            "formation",
            "preset = \"polygon\"\ncount = 3\nradius = -1.0\n",
        ),
        "formation.radius",
        "> 0",
    );
}

#[test]
fn desired_point_on_the_target() {
    assert_error(
        &with(
            "formation",
            "points = [[1.0, 0.0], [0.0, 0.0], [-1.0, 0.0]]\n",
        ),
        "formation.points[1]",
        "target itself",
    );
}

#[test]
fn radii_and_angles_length_mismatch() {
    assert_error(
        &with(
            "formation",
            "radii = [1.0, 1.0, 1.0]\nangles = [0.0, 2.0]\n",
        ),
        "formation.angles",
        "has 2 entries but formation.radii has 3",
    );
}

#[test]
fn unknown_formation_preset() {
    assert_error(
        &with("formation", "preset = \"heart\"\n"),
        "formation.preset",
        "unknown preset `heart`",
    );
}

#[test]
fn polygon_needs_count_and_radius() {
    assert_error(
        &with("formation", "preset = \"polygon\"\nradius = 1.0\n"),
        "formation.count",
        "missing",
    );
    assert_error(
        &with("formation", "preset = \"polygon\"\ncount = 3\n"),
        "formation.radius",
        "missing",
    );
    assert_error(
        &with(
            "formation",
            "preset = \"polygon\"\ncount = 1\nradius = 1.0\n",
        ),
        "formation.count",
        "at least 2",
    );
    assert_error(
        &with(
            "formation",
            "preset = \"polygon\"\ncount = -4\nradius = 1.0\n",
        ),
        "formation.count",
        "at least 2",
    );
}

#[test]
fn preset_only_keys_outside_presets() {
    let text = with(
        "formation",
        "points = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]\nscale = 2.0\n",
    );
    assert_error(&text, "formation.scale", "presets only");
    let text = with(
        "formation",
        "points = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]\nradii = [1.0, 1.0, 1.0]\n",
    );
    assert_error(&text, "formation.radii", "not used with points");
    let text = with("formation", "preset = \"big-dipper\"\ncount = 7\n");
    assert_error(&text, "formation.count", "not used by preset big-dipper");
    let text = with("formation", "preset = \"big-dipper\"\nscale = 0.0\n");
    assert_error(&text, "formation.scale", "> 0");
}

#[test]
fn formation_alternatives_two_given() {
    let text = with(
        "formation",
        "preset = \"big-dipper\"\npoints = [[1.0, 0.0], [0.0, 1.0]]\n",
    );
    assert_error(&text, "formation", "found preset and points");
    let text = with(
        "formation",
        "radii = [1.0, 1.0, 1.0]\nangles = [0.0, 2.0, 4.0]\nspacing = [[1, 2, 2.0], [2, 3, 2.0], [3, 1, 2.2831853071795862]]\n",
    );
    assert_error(
        &text,
        "formation",
        "found radii + angles and radii + spacing",
    );
}

#[test]
fn formation_alternatives_none_given() {
    assert_error(
        &with("formation", ""),
        "formation",
        "none of preset, points",
    );
    assert_error(
        &with("formation", "radii = [1.0, 1.0, 1.0]\n"),
        "formation.radii",
        "angles",
    );
    assert_error(
        &with("formation", "angles = [0.0, 1.0, 2.0]\n"),
        "formation.radii",
        "missing",
    );
    assert_error(&doc(&[("formation", None)]), "formation", "missing table");
}

#[test]
fn too_few_agents() {
    let text = doc(&[
        ("formation", Some("points = [[1.0, 0.0]]\n")),
        ("initial", Some("positions = [[2.0, 0.0]]\n")),
    ]);
    assert_error(&text, "formation", "at least 2 agents, got 1");
}

#[test]
fn spacing_must_be_admissible() {
    // Around the ring 1 -> 2 -> 3 -> 1 the spacings add up to 3 rad, not 2 pi.
    let text = with(
        "formation",
        "radii = [1.0, 1.0, 1.0]\nspacing = [[1, 2, 1.0], [2, 3, 1.0], [3, 1, 1.0]]\n",
    );
    assert_error(&text, "formation.spacing", "not admissible");
}

#[test]
fn admissible_spacing_is_accepted() {
    let d = std::f64::consts::TAU / 3.0;
    let text = with(
        "formation",
        &format!(
            "radii = [1.0, 1.0, 1.0]\nspacing = [[1, 2, {d:?}], [2, 3, {d:?}], [3, 1, {d:?}]]\n"
        ),
    );
    let s = ok(&text);
    assert!(matches!(s.formation_spec(), FormationSpec::Spacings { .. }));
}

#[test]
fn spacing_on_edges_of_the_graph_only() {
    let text = with(
        "formation",
        "radii = [1.0, 1.0, 1.0]\nspacing = [[1, 2, 2.0], [2, 3, 2.0], [1, 3, 2.0]]\n",
    );
    let errs = assert_error(&text, "formation.spacing[2]", "does not measure");
    assert!(
        errs.iter()
            .any(|e| e.field == "formation.spacing"
                && e.message.contains("agent 3 measures agent 1"))
    );
    let text = with(
        "formation",
        "radii = [1.0, 1.0, 1.0]\nspacing = [[1, 2, 7.0], [2, 3, 2.0], [3, 1, 2.0]]\n",
    );
    assert_error(&text, "formation.spacing[0]", "[0, 2pi)");
    let text = with(
        "formation",
        "radii = [1.0, 1.0, 1.0]\nspacing = [[1, 4, 1.0], [2, 3, 2.0], [3, 1, 2.0]]\n",
    );
    assert_error(&text, "formation.spacing[0]", "agent 4 does not exist");
}

#[test]
fn presets_set_n() {
    let text = doc(&[
        ("formation", Some("preset = \"big-dipper\"\n")),
        (
            "initial",
            Some("random = { region = \"disk\", radius = 3.0, seed = 1 }\n"),
        ),
    ]);
    let s = ok(&text);
    assert_eq!(s.agents(), 7);
    assert_eq!(s.initial_positions().len(), 7);
    assert_eq!(
        s.formation_spec(),
        &FormationSpec::Points(formctl_sim::presets::big_dipper())
    );
    let text = doc(&[
        (
            "formation",
            Some("preset = \"polygon\"\ncount = 5\nradius = 2.0\nscale = 1.5\nrotation = 0.25\n"),
        ),
        ("topology", Some("preset = \"complete\"\n")),
        (
            "initial",
            Some("random = { region = \"square\", half_width = 3.0, seed = 1 }\n"),
        ),
    ]);
    let s = ok(&text);
    assert_eq!(s.agents(), 5);
    assert_eq!(s.topology().edges().len(), 20);
    for (k, (&r, &a)) in s
        .formation()
        .radii()
        .iter()
        .zip(s.formation().angles())
        .enumerate()
    {
        assert!((r - 3.0).abs() < 1e-12);
        let want = std::f64::consts::TAU * k as f64 / 5.0 + 0.25;
        assert!(
            (formctl_core::wrap_to_pi(a - want)).abs() < 1e-12,
            "agent {k}: {a} vs {want}"
        );
    }
}

// ------------------------------------------------------------- topology

#[test]
fn agent_index_zero_and_above_n() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3, 0]]\n"),
        "topology.measures[2]",
        "0 is the target",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3, 1], [4, 1]]\n"),
        "topology.measures[3]",
        "agent 4 does not exist: the formation has 3 agents",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3.5], [3, 1]]\n"),
        "topology.measures[1]",
        "whole numbers",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3], [3]]\n"),
        "topology.measures[2]",
        "[i, j]",
    );
}

#[test]
fn self_loop_is_refused() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 2], [3, 1]]\n"),
        "topology.measures[1]",
        "measures itself",
    );
}

#[test]
fn duplicate_edge_is_refused() {
    assert_error(
        &with(
            "topology",
            "measures = [[1, 2], [2, 3], [3, 1], [1, 2, 2.0]]\n",
        ),
        "topology.measures[3]",
        "twice (also topology.measures[0])",
    );
}

#[test]
fn non_positive_weight_is_refused() {
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3, 0.0], [3, 1]]\n"),
        "topology.measures[1]",
        "weight a_23 = 0.0",
    );
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 3, -2.0], [3, 1]]\n"),
        "topology.measures[1]",
        "> 0",
    );
}

#[test]
fn weights_default_to_one() {
    let s = ok(&with(
        "topology",
        "measures = [[1, 2], [2, 3, 2.5], [3, 1]]\n",
    ));
    let w: Vec<(usize, usize, f64)> = s
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    assert_eq!(w, vec![(0, 1, 1.0), (1, 2, 2.5), (2, 0, 1.0)]);
}

#[test]
fn no_spanning_tree() {
    // Agent 3 measures no one and is measured by no one.
    assert_error(
        &with("topology", "measures = [[1, 2], [2, 1]]\n"),
        "topology",
        "no directed spanning tree",
    );
    assert_error(
        &with("topology", "measures = []\n"),
        "topology",
        "no directed spanning tree",
    );
}

#[test]
fn unknown_topology_preset() {
    assert_error(
        &with("topology", "preset = \"tree\"\n"),
        "topology.preset",
        "unknown preset `tree`",
    );
}

#[test]
fn topology_alternatives() {
    assert_error(
        &with("topology", "preset = \"ring\"\nmeasures = [[1, 2]]\n"),
        "topology",
        "found both",
    );
    assert_error(
        &with("topology", ""),
        "topology",
        "none of preset, measures",
    );
    assert_error(&doc(&[("topology", None)]), "topology", "missing table");
}

#[test]
fn star_preset_everyone_measures_agent_one() {
    let s = ok(&with("topology", "preset = \"star\"\n"));
    let e: Vec<(usize, usize)> = s.topology().edges().iter().map(|e| (e.i, e.j)).collect();
    assert_eq!(e, vec![(1, 0), (2, 0)]);
}

// ---------------------------------------------------------------- target

#[test]
fn unknown_motion() {
    assert_error(
        &with("target", "motion = \"zigzag\"\n"),
        "target.motion",
        "unknown motion `zigzag`",
    );
    assert_error(
        &with("target", "start = [0.0, 0.0]\n"),
        "target.motion",
        "missing",
    );
}

#[test]
fn motion_keys_are_checked() {
    let circle =
        "motion = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\nomega = 0.1\nstart = [1.0, 0.0]\n";
    assert_error(
        &with("target", circle),
        "target.start",
        "not used by motion `circle`",
    );
    let wp = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0\nstart = [0.0, 0.0]\n";
    assert_error(&with("target", wp), "target.start", "first waypoint");
    assert_error(
        &with(
            "target",
            "motion = \"sine\"\nspeed = 0.2\namplitude = 1.0\n",
        ),
        "target.omega",
        "missing",
    );
    assert_error(
        &with(
            "target",
            "motion = \"linear\"\nvelocity = [1.0, 0.0]\namplitude = 1.0\n",
        ),
        "target.amplitude",
        "not used by motion `linear`",
    );
    assert_error(
        &with(
            "target",
            "motion = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.0\nomega = 0.1\n",
        ),
        "target.radius",
        "> 0",
    );
    assert_error(
        &with("target", "motion = \"static\"\nstart = [1.0]\n"),
        "target.start",
        "[x, y]",
    );
}

#[test]
fn waypoints_are_checked() {
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0\n";
    assert_error(
        &with("target", t),
        "target.points[1]",
        "consecutive waypoints must differ",
    );
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0]]\nspeed = 1.0\n";
    assert_error(&with("target", t), "target.points", "at least 2");
    let t = "motion = \"waypoints\"\npoints = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 0.0\n";
    assert_error(&with("target", t), "target.speed", "> 0");
}

#[test]
fn circle_starts_on_its_circle() {
    let t = "motion = \"circle\"\ncenter = [1.0, 2.0]\nradius = 3.0\nomega = 0.1\nphase = 1.0\n";
    let s = ok(&doc(&[
        ("target", Some(t)),
        (
            "initial",
            Some("random = { region = \"disk\", radius = 2.0, seed = 4 }\n"),
        ),
    ]));
    let p0 = s.target().position(0.0);
    assert!((p0.x - (1.0 + 3.0 * 1f64.cos())).abs() < 1e-15);
    assert!((p0.y - (2.0 + 3.0 * 1f64.sin())).abs() < 1e-15);
    // Random positions are drawn around the target's start.
    for p in s.initial_positions() {
        assert!((*p - p0).norm() <= 2.0);
    }
}

// --------------------------------------------------------------- initial

#[test]
fn positions_length_mismatch() {
    assert_error(
        &with("initial", "positions = [[2.0, 0.0], [0.0, 2.0]]\n"),
        "initial.positions",
        "has 2 entries but there are 3 agents",
    );
}

#[test]
fn agent_on_the_target() {
    assert_error(
        &with(
            "initial",
            "positions = [[2.0, 0.0], [0.0, 0.0], [-2.0, 0.0]]\n",
        ),
        "initial.positions[1]",
        "agent 2 starts on the target",
    );
    let text = doc(&[
        ("target", Some("motion = \"static\"\nstart = [2.0, 0.0]\n")),
        (
            "initial",
            Some("positions = [[2.0, 0.0], [0.0, 1.0], [-2.0, 0.0]]\n"),
        ),
    ]);
    assert_error(
        &text,
        "initial.positions[0]",
        "agent 1 starts on the target",
    );
}

#[test]
fn unknown_region_and_region_keys() {
    assert_error(
        &with("initial", "random = { region = \"triangle\", seed = 1 }\n"),
        "initial.random.region",
        "unknown region `triangle`",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", radius = 1.0, half_width = 1.0, seed = 1 }\n",
        ),
        "initial.random.radius",
        "not used by region square",
    );
    assert_error(
        &with("initial", "random = { region = \"disk\", seed = 1 }\n"),
        "initial.random.radius",
        "missing",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"disk\", radius = -1.0, seed = 1 }\n",
        ),
        "initial.random.radius",
        "> 0",
    );
}

#[test]
fn seed_is_required_and_non_negative() {
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0 }\n",
        ),
        "initial.random.seed",
        "missing",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0, seed = -3 }\n",
        ),
        "initial.random.seed",
        ">= 0",
    );
    assert_error(
        &with(
            "initial",
            "random = { region = \"square\", half_width = 1.0, seed = 3, stream = -1 }\n",
        ),
        "initial.random.stream",
        ">= 0",
    );
}

#[test]
fn initial_alternatives() {
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 1.0, seed = 1 }\npositions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\n",
    );
    assert_error(&text, "initial", "found both");
    assert_error(&with("initial", ""), "initial", "none of random, positions");
    assert_error(&doc(&[("initial", None)]), "initial", "missing table");
    let text = with(
        "initial",
        "random = { region = \"square\", half_width = 1.0, seed = 1 }\nseed = 1\n",
    );
    assert_error(&text, "initial.seed", "only allowed next to positions");
}

#[test]
fn recorded_seed_next_to_positions() {
    let s = ok(&with(
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\nseed = 42\n",
    ));
    assert_eq!(s.seed(), Some(42));
    assert!(matches!(s.initial_spec(), InitialSpec::Positions(_)));
    let text = with(
        "initial",
        "positions = [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]\nseed = 42\ngenerated_from = { region = \"disk\", radius = 1.0, seed = 41 }\n",
    );
    assert_error(&text, "initial.seed", "must agree");
}

// ------------------------------------------------------------ simulation

#[test]
fn non_positive_simulation_numbers() {
    for (key, fragment) in [
        ("duration = 0.0", "simulation.duration"),
        ("duration = 10.0\nperiod = -0.1", "simulation.period"),
        (
            "duration = 10.0\noutput_interval = 0.0",
            "simulation.output_interval",
        ),
        ("duration = 10.0\ntolerance = 0.0", "simulation.tolerance"),
        ("duration = 10.0\nrtol = -1e-9", "simulation.rtol"),
        ("duration = 10.0\natol = 0.0", "simulation.atol"),
        ("duration = 10.0\nruntime = 1.0", "simulation.runtime"),
        (
            "duration = 10.0\nrunaway_factor = 0.0",
            "simulation.runaway_factor",
        ),
    ] {
        let text = with("simulation", &format!("{key}\n"));
        let want = if fragment == "simulation.runtime" {
            "unknown field"
        } else {
            "> 0"
        };
        assert_error(&text, fragment, want);
    }
    assert_error(
        &with("simulation", "mode = \"continuous\"\n"),
        "simulation.duration",
        "missing",
    );
}

#[test]
fn sampled_needs_a_period() {
    assert_error(
        &with("simulation", "mode = \"sampled\"\nduration = 10.0\n"),
        "simulation.period",
        "mode sampled needs",
    );
    // Continuous mode keeps an unused period.
    let s = ok(&with("simulation", "duration = 10.0\nperiod = 0.1\n"));
    assert_eq!(s.period(), Some(0.1));
    assert!(matches!(s.simulation().mode, Mode::Continuous { .. }));
}

#[test]
fn unknown_mode() {
    assert_error(
        &with("simulation", "mode = \"discrete\"\nduration = 10.0\n"),
        "simulation.mode",
        "unknown mode `discrete`",
    );
}

#[test]
fn simulation_defaults() {
    let s = ok(&doc(&[]));
    let sim = s.simulation();
    assert_eq!(
        sim.mode,
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12
        }
    );
    assert_eq!(sim.duration, 10.0);
    assert_eq!(sim.output_interval, 0.05);
    assert_eq!(sim.tolerance, 1e-3);
    assert_eq!(sim.runaway_factor, 1e3);
    assert_eq!(s.period(), None);
}

// ------------------------------------------------------ all errors at once

#[test]
fn every_error_is_reported_at_once() {
    let text = doc(&[
        (
            "controller",
            Some("lambda = 0.0\ngamma = 1.0\nmu = 0.0\nc = 1.1\n"),
        ),
        ("topology", Some("measures = [[1, 1], [2, 3], [3, 9]]\n")),
        ("target", Some("motion = \"zigzag\"\n")),
        ("simulation", Some("mode = \"sampled\"\nduration = -1.0\n")),
    ]);
    let errs = errors(&text);
    let fields: Vec<&str> = errs.iter().map(|e| e.field.as_str()).collect();
    for f in [
        "controller.lambda",
        "controller.mu",
        "topology.measures[0]",
        "topology.measures[2]",
        "target.motion",
        "simulation.duration",
        "simulation.period",
    ] {
        assert!(fields.contains(&f), "missing {f} in {fields:?}");
    }
    // Display: one line per error, `field: message`.
    let shown = errs.to_string();
    assert_eq!(shown.lines().count(), errs.len());
    assert!(shown.lines().any(|l| l.starts_with("controller.mu: ")));
}

#[test]
fn empty_document() {
    let errs = errors("");
    for f in [
        "name",
        "controller",
        "formation",
        "topology",
        "target",
        "initial",
        "simulation",
    ] {
        assert!(errs.find(f).is_some(), "{errs}");
    }
}

#[test]
fn missing_file_names_the_path() {
    let path = repo().join("scenarios/does-not-exist.toml");
    let errs = load_scenario(&path).unwrap_err();
    assert_eq!(errs.errors()[0].field, "file");
    assert!(
        errs.errors()[0].message.contains("does-not-exist.toml"),
        "{errs}"
    );
}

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
