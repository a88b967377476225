//! `[formation]`: the desired formation, by exactly one of a preset, the
//! points `p_i^*`, radii `R_i` with absolute angles, or radii with the
//! spacings `d_ij` on the graph's edges (Definition 1); and, once the graph
//! is known, the spacings resolved on it.

use std::collections::HashMap;

use formctl_core::{TWO_PI, Vec2};
use formctl_sim::presets::{SHAPES, big_dipper, polygon};
use formctl_sim::{Formation, FormationSpec, Topology};

use super::{Errs, agent_number, show, sim_field};
use crate::scenario::MAX_AGENTS;
use crate::scenario::raw::RawFormation;

const FORMATION_ALTERNATIVES: &str = "preset, points, radii + angles, radii + spacing";

/// `[formation]`: `N` (when it can be told) and the spec (0-based).
pub(super) fn formation(
    e: &mut Errs,
    raw: Option<&RawFormation>,
) -> (Option<usize>, Option<FormationSpec>) {
    let Some(f) = raw else {
        e.push(
            "formation",
            format!("missing table [formation]: give exactly one of {FORMATION_ALTERNATIVES}"),
        );
        return (None, None);
    };
    if !one_alternative(e, f) {
        return (None, None);
    }
    let (n, spec) = if let Some(preset) = &f.preset {
        formation_preset(e, f, preset)
    } else if let Some(points) = &f.points {
        (Some(points.len()), formation_points(e, points))
    } else {
        let radii = f.radii.as_deref().unwrap_or(&[]);
        (Some(radii.len()), formation_radii(e, f, radii))
    };
    match n {
        Some(n) if n < 2 => {
            e.push(
                "formation",
                format!("a formation needs at least 2 agents, got {n}"),
            );
            (None, None)
        }
        Some(n) if n > MAX_AGENTS => {
            e.push(
                "formation",
                format!("{n} agents is more than the {MAX_AGENTS} a scenario may have"),
            );
            (None, None)
        }
        _ => (n, spec),
    }
}

/// Whether `f` gives exactly one of the alternatives, without the keys
/// that belong to another.
fn one_alternative(e: &mut Errs, f: &RawFormation) -> bool {
    let mut given = Vec::new();
    if f.preset.is_some() {
        given.push("preset");
    }
    if f.points.is_some() {
        given.push("points");
    }
    if f.angles.is_some() {
        given.push("radii + angles");
    }
    if f.spacing.is_some() {
        given.push("radii + spacing");
    }
    if given.len() > 1 {
        e.push(
            "formation",
            format!(
                "give exactly one of {FORMATION_ALTERNATIVES}; found {}",
                given.join(" and ")
            ),
        );
        return false;
    }
    if given.is_empty() {
        if f.radii.is_some() {
            e.push(
                "formation.radii",
                "radii need either angles (absolute polar angles d_i) or spacing (explicit d_ij per edge)",
            );
        } else {
            e.push(
                "formation",
                format!("none of {FORMATION_ALTERNATIVES} is given"),
            );
        }
        return false;
    }
    if let Some(alt) = given.first().filter(|a| **a == "preset" || **a == "points") {
        e.forbid(
            "formation.radii",
            &f.radii,
            &format!("not used with {alt}: radii come with angles or spacing"),
        );
    }
    if f.preset.is_none() {
        let why = "applies to presets only";
        e.forbid(
            "formation.count",
            &f.count,
            "applies to preset polygon only",
        );
        e.forbid(
            "formation.radius",
            &f.radius,
            "applies to preset polygon only (give radii instead)",
        );
        e.forbid("formation.scale", &f.scale, why);
        e.forbid("formation.rotation", &f.rotation, why);
        if (f.angles.is_some() || f.spacing.is_some()) && f.radii.is_none() {
            e.push(
                "formation.radii",
                "missing: angles and spacing come with radii, one R_i > 0 per agent",
            );
            return false;
        }
    }
    true
}

/// `formation.points`: the desired positions `p_i^*` relative to the
/// target, none on the target itself.
fn formation_points(e: &mut Errs, points: &[Vec<f64>]) -> Option<FormationSpec> {
    e.points("formation.points", points).and_then(|pts| {
        let mut ok = true;
        for (k, p) in pts.iter().enumerate() {
            if p.norm() == 0.0 {
                e.push(
                    format!("formation.points[{k}]"),
                    format!(
                        "agent {}'s desired position is the target itself (R_{} would be 0)",
                        k + 1,
                        k + 1
                    ),
                );
                ok = false;
            }
        }
        ok.then_some(FormationSpec::Points(pts))
    })
}

/// Radii `R_i > 0` with the absolute angles or with the spacings `d_ij`.
fn formation_radii(e: &mut Errs, f: &RawFormation, radii: &[f64]) -> Option<FormationSpec> {
    let n = radii.len();
    let mut ok = true;
    for (k, &r) in radii.iter().enumerate() {
        let field = format!("formation.radii[{k}]");
        if e.finite(&field, r).is_none() {
            ok = false;
        } else if r <= 0.0 {
            e.push(
                field,
                format!(
                    "R_{} = {} must be > 0 (the desired distance of agent {} to the target)",
                    k + 1,
                    show(r),
                    k + 1
                ),
            );
            ok = false;
        }
    }
    if let Some(angles) = &f.angles {
        if angles.len() != n {
            e.push(
                "formation.angles",
                format!(
                    "has {} entries but formation.radii has {n}: one angle per agent",
                    angles.len()
                ),
            );
            ok = false;
        }
        for (k, &a) in angles.iter().enumerate() {
            ok &= e.finite(&format!("formation.angles[{k}]"), a).is_some();
        }
        ok.then(|| FormationSpec::Polar {
            radii: radii.to_vec(),
            angles: angles.clone(),
        })
    } else {
        let spacing = f.spacing.as_deref().unwrap_or(&[]);
        let mut list = Vec::with_capacity(spacing.len());
        for (k, s) in spacing.iter().enumerate() {
            match spacing_entry(e, &format!("formation.spacing[{k}]"), s, n) {
                Some(entry) => list.push(entry),
                None => ok = false,
            }
        }
        ok.then(|| FormationSpec::Spacings {
            radii: radii.to_vec(),
            spacing: list,
        })
    }
}

/// One entry `[i, j, d_ij]` of `formation.spacing`, 0-based, with
/// `d_ij` in `[0, 2 pi)`.
fn spacing_entry(e: &mut Errs, field: &str, s: &[f64], n: usize) -> Option<(usize, usize, f64)> {
    if s.len() != 3 {
        e.push(
            field,
            format!("must be [i, j, d_ij], got {} numbers", s.len()),
        );
        return None;
    }
    let i = agent_number(s[0], Some(n));
    let j = agent_number(s[1], Some(n));
    let (i, j) = match (i, j) {
        (Ok(i), Ok(j)) => (i, j),
        (Err(m), _) | (_, Err(m)) => {
            e.push(field, m);
            return None;
        }
    };
    if i == j {
        e.push(
            field,
            format!(
                "agent {} to itself: a spacing needs two different agents",
                i + 1
            ),
        );
        return None;
    }
    let d = s[2];
    if !(d.is_finite() && (0.0..TWO_PI).contains(&d)) {
        e.push(
            field,
            format!(
                "d_{}{} = {} must lie in [0, 2pi) (radians)",
                i + 1,
                j + 1,
                show(d)
            ),
        );
        return None;
    }
    Some((i, j, d))
}

/// A preset: big-dipper (7 agents) or polygon (`count` agents at
/// `radius`), scaled by `scale` and turned by `rotation`.
fn formation_preset(
    e: &mut Errs,
    f: &RawFormation,
    preset: &str,
) -> (Option<usize>, Option<FormationSpec>) {
    let scale = e.positive_or("formation.scale", f.scale, 1.0);
    let rotation = match f.rotation {
        None => Some(0.0),
        Some(r) => e.finite("formation.rotation", r),
    };
    let (n, points) = match preset {
        "big-dipper" => {
            e.forbid(
                "formation.count",
                &f.count,
                "not used by preset big-dipper (it has 7 agents)",
            );
            e.forbid(
                "formation.radius",
                &f.radius,
                "not used by preset big-dipper (use scale)",
            );
            (Some(7), Some(big_dipper()))
        }
        "polygon" => polygon_points(e, f),
        other => {
            let known: Vec<&str> = SHAPES.iter().map(|(n, _)| *n).collect();
            e.push(
                "formation.preset",
                format!(
                    "unknown preset `{other}`: known presets are {}",
                    known.join(", ")
                ),
            );
            return (None, None);
        }
    };
    let spec = match (points, scale, rotation) {
        (Some(points), Some(scale), Some(rotation)) => Some(FormationSpec::Points(
            turned_and_scaled(points, rotation, scale),
        )),
        _ => None,
    };
    (n, spec)
}

/// Preset polygon: `count` agents (2 to the maximum) on the circle of
/// `radius` around the target.
fn polygon_points(e: &mut Errs, f: &RawFormation) -> (Option<usize>, Option<Vec<Vec2>>) {
    let count = e.required(
        "formation.count",
        f.count,
        "preset polygon needs count, the number of agents (>= 2)",
    );
    let radius = e.required(
        "formation.radius",
        f.radius,
        "preset polygon needs radius, the distance of every agent to the target (> 0)",
    );
    let radius = radius.and_then(|r| e.positive("formation.radius", r));
    let count = count.and_then(|c| {
        if c < 2 {
            e.push(
                "formation.count",
                format!("a polygon needs at least 2 agents, got {c}"),
            );
            None
        } else if c as u64 > MAX_AGENTS as u64 {
            e.push(
                "formation.count",
                format!("{c} agents is more than the {MAX_AGENTS} a scenario may have"),
            );
            None
        } else {
            Some(c as usize)
        }
    });
    let points = match (count, radius) {
        (Some(c), Some(r)) => match polygon(c, r) {
            Ok(p) => Some(p),
            Err(err) => {
                e.push("formation", err.to_string());
                None
            }
        },
        _ => None,
    };
    (count, points)
}

/// A preset's points turned by `rotation` (exactly unchanged at 0), then
/// scaled by `scale`.
fn turned_and_scaled(points: Vec<Vec2>, rotation: f64, scale: f64) -> Vec<Vec2> {
    let (s, c) = libm::sincos(rotation);
    points
        .into_iter()
        .map(|q| {
            let q = if rotation == 0.0 {
                q
            } else {
                Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y)
            };
            scale * q
        })
        .collect()
}

/// The formation on the graph: explicit spacings must cover exactly the
/// graph's edges and be admissible.
pub(super) fn resolve_formation(
    e: &mut Errs,
    spec: &FormationSpec,
    topology: &Topology,
) -> Option<Formation> {
    if let FormationSpec::Spacings { spacing, .. } = spec {
        let mut ok = true;
        let mut covered: HashMap<usize, usize> = HashMap::new();
        for (k, &(i, j, _)) in spacing.iter().enumerate() {
            let field = format!("formation.spacing[{k}]");
            match topology.edge_index(i, j) {
                None => {
                    e.push(
                        field,
                        format!("agent {} does not measure agent {} in [topology]: spacings are given on edges of the graph", i + 1, j + 1),
                    );
                    ok = false;
                }
                Some(edge) => {
                    if let Some(first) = covered.insert(edge, k) {
                        e.push(
                            field,
                            format!("the spacing of agent {} to agent {} is given twice (also formation.spacing[{first}])", i + 1, j + 1),
                        );
                        ok = false;
                    }
                }
            }
        }
        for (k, edge) in topology.edges().iter().enumerate() {
            if !covered.contains_key(&k) {
                e.push(
                    "formation.spacing",
                    format!(
                        "agent {} measures agent {} but no spacing d_{}{} is given for that edge",
                        edge.i + 1,
                        edge.j + 1,
                        edge.i + 1,
                        edge.j + 1
                    ),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
    }
    match Formation::resolve(spec, topology) {
        Ok(f) => Some(f),
        Err(err) => {
            e.push(sim_field(&err, "formation"), err.to_string());
            None
        }
    }
}
