//! `[formation]`: radii, points, presets, the alternatives, and the
//! spacings on the graph.

use super::*;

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
