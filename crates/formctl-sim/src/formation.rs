//! The desired formation `(d_ij, R)` and its admissibility (Definition 1).

use crate::cycles::{Cycle, Forest};
use crate::error::SimError;
use crate::topology::Topology;
use formctl_core::{TWO_PI, Vec2, wrap_to_pi, wrap_to_two_pi};

/// How far (radians) a cycle's spacings may miss a whole number of turns and
/// still count as admissible: spacings written with 12 significant digits
/// pass, a real inconsistency does not.
pub const ADMISSIBILITY_TOLERANCE: f64 = 1e-9;

/// A formation as the user states it. Agent indices are 0-based.
#[derive(Debug, Clone, PartialEq)]
pub enum FormationSpec {
    /// Desired positions `q_i` relative to the target: `R_i = |q_i|`,
    /// `d_i = atan2(q_i)`.
    Points(Vec<Vec2>),
    /// Radii `R_i > 0` and absolute polar angles `d_i` (radians, any real;
    /// reduced to `[0, 2pi)`).
    Polar {
        /// `R_i`.
        radii: Vec<f64>,
        /// `d_i`.
        angles: Vec<f64>,
    },
    /// Radii and explicit spacings `(i, j, d_ij)` on the graph's edges, `d_ij`
    /// in `[0, 2pi)`: checked for admissibility.
    Spacings {
        /// `R_i`.
        radii: Vec<f64>,
        /// `(i, j, d_ij)`: the desired counter-clockwise angle from agent i to
        /// agent j, one per edge of the graph.
        spacing: Vec<(usize, usize, f64)>,
    },
}

/// An admissible formation on a given graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Formation {
    radii: Vec<f64>,
    angles: Vec<f64>,
    spacing: Vec<f64>,
}

/// The admissibility verdict of a set of spacings.
#[derive(Debug, Clone, PartialEq)]
pub enum Admissibility {
    /// A vector `d` exists; here it is (each component's smallest agent at 0).
    Admissible(Vec<f64>),
    /// The first fundamental cycle whose spacings miss a whole number of
    /// turns, and by how much (radians, in `(-pi, pi]`).
    Inadmissible {
        /// The cycle.
        cycle: Cycle,
        /// Signed sum of `d_ij` around it, minus the nearest multiple of 2 pi.
        mismatch: f64,
    },
}

/// Definition 1 on any graph: is there `d` with `d_ij = (d_j - d_i) mod 2pi`
/// on every edge? `spacing` is indexed like [`Topology::edges`].
pub fn admissibility(topology: &Topology, spacing: &[f64]) -> Admissibility {
    let forest = Forest::new(topology);
    let phi = forest.potentials(spacing);
    for (k, e) in topology.edges().iter().enumerate() {
        if forest.is_tree_edge(k) {
            continue;
        }
        let residual = wrap_to_pi(spacing[k] - (phi[e.j] - phi[e.i]));
        if residual.abs() > ADMISSIBILITY_TOLERANCE {
            return Admissibility::Inadmissible {
                cycle: forest.cycle(topology, k),
                mismatch: residual,
            };
        }
    }
    Admissibility::Admissible(phi.into_iter().map(wrap_to_two_pi).collect())
}

fn check_radii(radii: &[f64], agents: usize) -> Result<(), SimError> {
    if radii.len() != agents {
        return Err(SimError::LengthMismatch {
            field: "formation.radii".into(),
            expected: agents,
            found: radii.len(),
        });
    }
    for (k, &r) in radii.iter().enumerate() {
        if !(r.is_finite() && r > 0.0) {
            return Err(SimError::InvalidValue {
                field: format!("formation.radii[{}] (R_{})", k, k + 1),
                value: r,
                reason: "the desired distance to the target must be a finite number > 0".into(),
            });
        }
    }
    Ok(())
}

/// A formation as `(R_i, d_i, given spacings d_ij)`, before the spacings
/// of the angles are taken on the graph's edges.
type Polar = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);

/// `formation.points`: `n` finite points, none on the target, as radii and
/// angles.
fn polar_of_points(points: &[Vec2], n: usize) -> Result<Polar, SimError> {
    if points.len() != n {
        return Err(SimError::LengthMismatch {
            field: "formation.points".into(),
            expected: n,
            found: points.len(),
        });
    }
    for (k, p) in points.iter().enumerate() {
        if !p.is_finite() {
            return Err(SimError::InvalidValue {
                field: format!("formation.points[{k}]"),
                value: if p.x.is_finite() { p.y } else { p.x },
                reason: "must be finite".into(),
            });
        }
        if p.norm() == 0.0 {
            return Err(SimError::InvalidValue {
                field: format!("formation.points[{k}]"),
                value: 0.0,
                reason: format!(
                    "agent {}'s desired position is the target itself (R_{} would be 0)",
                    k + 1,
                    k + 1
                ),
            });
        }
    }
    // hypot, not sqrt(x^2 + y^2): exact to the last bit for axis-aligned and
    // symmetric points (a polygon of radius 2 has R_i = 2 exactly).
    let radii: Vec<f64> = points.iter().map(|p| libm::hypot(p.x, p.y)).collect();
    let angles = points
        .iter()
        .map(|p| wrap_to_two_pi(libm::atan2(p.y, p.x)))
        .collect();
    Ok((radii, angles, None))
}

/// `formation.radii` and `formation.angles`: `n` of each, the angles
/// wrapped to `[0, 2 pi)`.
fn polar_of_angles(radii: &[f64], angles: &[f64], n: usize) -> Result<Polar, SimError> {
    check_radii(radii, n)?;
    if angles.len() != n {
        return Err(SimError::LengthMismatch {
            field: "formation.angles".into(),
            expected: n,
            found: angles.len(),
        });
    }
    for (k, &a) in angles.iter().enumerate() {
        crate::error::require_finite(&format!("formation.angles[{k}]"), a)?;
    }
    Ok((
        radii.to_vec(),
        angles.iter().map(|&a| wrap_to_two_pi(a)).collect(),
        None,
    ))
}

/// `formation.radii` and `formation.spacing`: spacings in `[0, 2 pi)` on
/// exactly the graph's edges, admissible (Definition 1); the angles are
/// the admissible ones.
fn spacings_on_edges(
    radii: &[f64],
    spacing: &[(usize, usize, f64)],
    topology: &Topology,
) -> Result<Polar, SimError> {
    let n = topology.agents();
    check_radii(radii, n)?;
    let mut values = vec![f64::NAN; topology.edges().len()];
    for &(i, j, d) in spacing {
        if i >= n || j >= n {
            return Err(SimError::AgentOutOfRange {
                i: i + 1,
                j: j + 1,
                agent: if i >= n { i + 1 } else { j + 1 },
                count: n,
            });
        }
        if !(d.is_finite() && (0.0..TWO_PI).contains(&d)) {
            return Err(SimError::InvalidValue {
                field: format!("formation.spacing d_{}{}", i + 1, j + 1),
                value: d,
                reason: "d_ij must lie in [0, 2pi)".into(),
            });
        }
        let Some(k) = topology.edge_index(i, j) else {
            return Err(SimError::SpacingEdge {
                i: i + 1,
                j: j + 1,
                reason: "the graph has no such edge".into(),
            });
        };
        if !values[k].is_nan() {
            return Err(SimError::SpacingEdge {
                i: i + 1,
                j: j + 1,
                reason: "given twice".into(),
            });
        }
        values[k] = d;
    }
    if let Some(k) = values.iter().position(|v| v.is_nan()) {
        let e = topology.edges()[k];
        return Err(SimError::SpacingEdge {
            i: e.i + 1,
            j: e.j + 1,
            reason: "the graph has this edge but no spacing is given for it".into(),
        });
    }
    match admissibility(topology, &values) {
        Admissibility::Admissible(d) => Ok((radii.to_vec(), d, Some(values))),
        Admissibility::Inadmissible { cycle, mismatch } => Err(SimError::Inadmissible {
            cycle: cycle.agents.iter().map(|a| a + 1).collect(),
            mismatch,
        }),
    }
}

impl Formation {
    /// Resolves a spec on a graph: lengths must match the graph, radii be
    /// finite and `> 0`, explicit spacings lie in `[0, 2pi)`, cover exactly
    /// the graph's edges and be admissible.
    pub fn resolve(spec: &FormationSpec, topology: &Topology) -> Result<Self, SimError> {
        let n = topology.agents();
        let (radii, angles, given) = match spec {
            FormationSpec::Points(points) => polar_of_points(points, n)?,
            FormationSpec::Polar { radii, angles } => polar_of_angles(radii, angles, n)?,
            FormationSpec::Spacings { radii, spacing } => {
                spacings_on_edges(radii, spacing, topology)?
            }
        };
        let spacing = given.unwrap_or_else(|| {
            topology
                .edges()
                .iter()
                .map(|e| wrap_to_two_pi(angles[e.j] - angles[e.i]))
                .collect()
        });
        Ok(Formation {
            radii,
            angles,
            spacing,
        })
    }

    /// `R_i`, the desired distances to the target.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// `d_i` in `[0, 2pi)`: absolute angles reproducing the spacings (for a
    /// spec given by spacings, one solution, each component's smallest agent
    /// at 0).
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// `d_ij` per edge, indexed like [`Topology::edges`].
    pub fn spacing(&self) -> &[f64] {
        &self.spacing
    }

    /// `R = max_i R_i` (Theorem 2).
    pub fn r_max(&self) -> f64 {
        self.radii.iter().copied().fold(0.0, f64::max)
    }

    /// The closest pair of desired positions, `(distance, i, j)` with
    /// `i < j` (0-based), or `None` for fewer than two agents. The formation
    /// turns rigidly, so this is the closest the agents come once formed.
    /// Quadratic in the number of agents.
    pub fn closest_pair(&self) -> Option<(f64, usize, usize)> {
        let p = self.points();
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let d = (p[i] - p[j]).norm();
                if best.is_none_or(|(b, _, _)| d < b) {
                    best = Some((d, i, j));
                }
            }
        }
        best
    }

    /// The desired positions relative to the target, `R_i (cos d_i, sin d_i)`.
    pub fn points(&self) -> Vec<Vec2> {
        self.radii
            .iter()
            .zip(&self.angles)
            .map(|(r, a)| Vec2::new(r * libm::cos(*a), r * libm::sin(*a)))
            .collect()
    }
}
