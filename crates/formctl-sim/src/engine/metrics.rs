//! What the paper plots, measured over the recorded states.

use super::StateView;

/// Above this many agents the `O(N^2)` pairwise distances are not computed
/// (the minimum pair distance is then `None`).
pub const PAIRWISE_LIMIT: usize = 2048;

/// The smallest distance between two agents over the recorded states (the
/// paper's collision-avoidance remark: it stays positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinPairDistance {
    /// The distance.
    pub value: f64,
    /// When (s).
    pub t: f64,
    /// The two agents (1-based).
    pub agents: (usize, usize),
}

/// The metrics of a run. Radial errors `rho_i - R_i` are in length units,
/// spacing errors `alphahat_ij - d_ij` in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Time of the last recorded state (s).
    pub final_t: f64,
    /// `rho_i` at the end.
    pub final_radius: Vec<f64>,
    /// `rho_i - R_i` at the end.
    pub final_radial_error: Vec<f64>,
    /// `alphahat_ij - d_ij` at the end, per edge.
    pub final_spacing_error: Vec<f64>,
    /// `max_i |rho_i - R_i|` at the end.
    pub radial_error_max: f64,
    /// `max_k |alphahat_k - d_k|` at the end.
    pub spacing_error_max: f64,
    /// The minimum pairwise distance over the recorded states (`None` above
    /// [`PAIRWISE_LIMIT`] agents).
    pub min_pair_distance: Option<MinPairDistance>,
    /// The first recorded time after which the largest radial and spacing
    /// errors both stay below `tolerance` until the end; `None` when the
    /// final state is not within it.
    pub convergence_time: Option<f64>,
    /// The tolerance used for `convergence_time`.
    pub tolerance: f64,
    /// How many states were recorded.
    pub records: u64,
}

/// Accumulates [`Metrics`] state by state.
#[derive(Debug, Clone)]
pub struct MetricsTracker {
    tolerance: f64,
    streak_start: Option<f64>,
    min_pair: Option<MinPairDistance>,
    last: Option<Metrics>,
    records: u64,
}

impl MetricsTracker {
    /// A tracker with the convergence tolerance.
    pub fn new(tolerance: f64) -> Self {
        MetricsTracker {
            tolerance,
            streak_start: None,
            min_pair: None,
            last: None,
            records: 0,
        }
    }

    /// The largest radial and spacing errors of a state.
    pub fn max_errors(s: &StateView<'_>) -> (f64, f64) {
        let n = s.xs.len();
        let radial = (0..n).map(|i| s.radial_error(i).abs()).fold(0.0, f64::max);
        let spacing = (0..s.alphahat.len())
            .map(|k| s.spacing_error(k).abs())
            .fold(0.0, f64::max);
        (radial, spacing)
    }

    /// Takes one recorded state.
    pub fn update(&mut self, s: &StateView<'_>) {
        self.records += 1;
        let n = s.xs.len();
        let (radial_max, spacing_max) = Self::max_errors(s);
        if radial_max < self.tolerance && spacing_max < self.tolerance {
            if self.streak_start.is_none() {
                self.streak_start = Some(s.t);
            }
        } else {
            self.streak_start = None;
        }
        if n <= PAIRWISE_LIMIT {
            for i in 0..n {
                for j in (i + 1)..n {
                    let d = (s.position(i) - s.position(j)).norm();
                    if self.min_pair.is_none_or(|m| d < m.value) {
                        self.min_pair = Some(MinPairDistance {
                            value: d,
                            t: s.t,
                            agents: (i + 1, j + 1),
                        });
                    }
                }
            }
        }
        let final_radius: Vec<f64> = (0..n).map(|i| s.radius(i)).collect();
        self.last = Some(Metrics {
            final_t: s.t,
            final_radial_error: (0..n).map(|i| s.radial_error(i)).collect(),
            final_radius,
            final_spacing_error: (0..s.alphahat.len()).map(|k| s.spacing_error(k)).collect(),
            radial_error_max: radial_max,
            spacing_error_max: spacing_max,
            min_pair_distance: None,
            convergence_time: None,
            tolerance: self.tolerance,
            records: 0,
        });
    }

    /// The metrics over everything taken so far.
    pub fn finish(&self) -> Metrics {
        let mut m = self.last.clone().unwrap_or(Metrics {
            final_t: 0.0,
            final_radius: Vec::new(),
            final_radial_error: Vec::new(),
            final_spacing_error: Vec::new(),
            radial_error_max: f64::NAN,
            spacing_error_max: f64::NAN,
            min_pair_distance: None,
            convergence_time: None,
            tolerance: self.tolerance,
            records: 0,
        });
        m.min_pair_distance = self.min_pair;
        m.convergence_time = self.streak_start;
        m.records = self.records;
        m
    }
}
