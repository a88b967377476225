//! The theorems' conditions and bounds, computed for a given problem.

use crate::formation::Formation;
use crate::topology::Topology;
use formctl_core::{Direction, Gains};

/// Theorem 1's `c` condition, Theorem 2's sampling bound and the pattern's
/// rotation, for one problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheoremBounds {
    /// The gain `c`.
    pub c: f64,
    /// `c_min = |mu| max_i sum_j a_ij`: Theorem 1 needs `c > c_min`.
    pub c_min: f64,
    /// Whether `c > c_min`, so that `0 < f_i <= M` along every trajectory.
    pub c_satisfied: bool,
    /// `M = c + |mu| d_max`, the upper bound of `f_i`.
    pub m: f64,
    /// `d_max = max_i sum_j a_ij`.
    pub d_max: f64,
    /// `R = max_i R_i`.
    pub r_max: f64,
    /// Theorem 2's radial bound `1 / (2 gamma lambda R^2 M)` (s).
    pub h_max_radial: f64,
    /// Theorem 2's spacing bound `1 / (lambda mu^2 d_max)` (s).
    pub h_max_spacing: f64,
    /// Theorem 2's `h_max`, the smaller of the two (s). A *sufficient* bound
    /// derived from the paper's first-order polar model; the true hold map's
    /// local stability boundary is computed in `analysis`.
    pub h_max: f64,
    /// `lambda mu c`, the angular velocity of the settled pattern (rad/s).
    pub rotation_rate: f64,
    /// Its direction (`None` when `c = 0`).
    pub direction: Option<Direction>,
}

impl TheoremBounds {
    /// The bounds for gains, graph and formation.
    pub fn compute(gains: &Gains, topology: &Topology, formation: &Formation) -> Self {
        let d_max = topology.d_max();
        let c_min = gains.mu().abs() * d_max;
        let m = gains.c() + c_min;
        let r_max = formation.r_max();
        let h_max_radial = 1.0 / (2.0 * gains.gamma() * gains.lambda() * r_max * r_max * m);
        let h_max_spacing = 1.0 / (gains.lambda() * gains.mu() * gains.mu() * d_max);
        TheoremBounds {
            c: gains.c(),
            c_min,
            c_satisfied: gains.c() > c_min,
            m,
            d_max,
            r_max,
            h_max_radial,
            h_max_spacing,
            h_max: h_max_radial.min(h_max_spacing),
            rotation_rate: gains.rotation_rate(),
            direction: gains.direction(),
        }
    }

    /// Whether a sampling period lies strictly inside Theorem 2's bound
    /// (`0 < h < h_max`).
    pub fn period_within_h_max(&self, period: f64) -> bool {
        period > 0.0 && period < self.h_max
    }
}
