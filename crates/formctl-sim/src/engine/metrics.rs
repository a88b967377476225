//! What the paper plots, measured over the recorded states.

use super::StateView;
use formctl_core::Vec2;

/// Up to this many agents the closest pair is found by comparing every
/// pair (`O(N^2)`, the clear reference); above it by a sweep line
/// ([`closest_active_pair_sweep`], `O(N log N)`), which the tests check
/// against the pairwise search.
pub const PAIRWISE_LIMIT: usize = 2048;

/// The closest pair among `n` agents at positions `pos(i)`: `(distance, i,
/// j)` with `i < j` (0-based; on ties the smallest `(i, j)`); `None` for
/// fewer than two agents.
pub fn closest_pair(n: usize, pos: impl Fn(usize) -> Vec2) -> Option<(f64, usize, usize)> {
    closest_active_pair(n, pos, |_| true)
}

/// [`closest_pair`] among the agents `active(i)` says are present.
pub fn closest_active_pair(
    n: usize,
    pos: impl Fn(usize) -> Vec2,
    active: impl Fn(usize) -> bool,
) -> Option<(f64, usize, usize)> {
    if n > PAIRWISE_LIMIT {
        closest_active_pair_sweep(n, pos, active)
    } else {
        closest_active_pair_pairwise(n, pos, active)
    }
}

/// [`closest_active_pair`] by comparing every pair: `O(N^2)`, any `N`.
/// Pairs whose squared distance is not a number (a position not finite)
/// are passed over.
pub fn closest_active_pair_pairwise(
    n: usize,
    pos: impl Fn(usize) -> Vec2,
    active: impl Fn(usize) -> bool,
) -> Option<(f64, usize, usize)> {
    let mut best: Option<(f64, usize, usize)> = None;
    for i in 0..n {
        if !active(i) {
            continue;
        }
        let pi = pos(i);
        for j in (i + 1)..n {
            if !active(j) {
                continue;
            }
            let d2 = (pos(j) - pi).norm_squared();
            if d2.is_nan() {
                continue;
            }
            if best.is_none_or(|b| d2 < b.0) {
                best = Some((d2, i, j));
            }
        }
    }
    best.map(|(d2, i, j)| (d2.sqrt(), i, j))
}

/// [`closest_active_pair`] by a sweep line, `O(N log N)`: the agents in
/// order of `x`; a window of those within the best distance `d` so far
/// behind the sweep, kept ordered by `y`; each new agent compared only with
/// the window's agents within `d` of its `y` (at most a few, by the packing
/// argument). The same answer as the pairwise search, ties included (the
/// window is widened by a relative 1e-9 so that a pair at exactly the best
/// distance is never pruned by rounding). Agents whose position is not
/// finite are left out (the pairwise search passes over them too, but an
/// infinite coordinate with a finite one can give it an infinite distance).
pub fn closest_active_pair_sweep(
    n: usize,
    pos: impl Fn(usize) -> Vec2,
    active: impl Fn(usize) -> bool,
) -> Option<(f64, usize, usize)> {
    use std::collections::BTreeSet;
    /// `y` ordered totally (finite values only ever enter).
    #[derive(Clone, Copy)]
    struct Y(f64);
    impl PartialEq for Y {
        fn eq(&self, o: &Self) -> bool {
            self.0.total_cmp(&o.0).is_eq()
        }
    }
    impl Eq for Y {}
    impl PartialOrd for Y {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Y {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0)
        }
    }
    let mut order: Vec<(f64, f64, usize)> = (0..n)
        .filter(|&i| active(i))
        .filter_map(|i| {
            let p = pos(i);
            (p.x.is_finite() && p.y.is_finite()).then_some((p.x, p.y, i))
        })
        .collect();
    order.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
    });
    let mut window: BTreeSet<(Y, usize)> = BTreeSet::new();
    let mut best: Option<(f64, usize, usize)> = None;
    let mut left = 0;
    for k in 0..order.len() {
        let (x, y, i) = order[k];
        let reach = best.map_or(f64::INFINITY, |b| b.0.sqrt() * (1.0 + 1e-9));
        while left < k && x - order[left].0 > reach {
            window.remove(&(Y(order[left].1), order[left].2));
            left += 1;
        }
        let lo = (Y(y - reach), 0);
        let hi = (Y(y + reach), usize::MAX);
        for &(_, j) in window.range(lo..=hi) {
            let d2 = (Vec2::new(x, y) - pos(j)).norm_squared();
            let pair = (i.min(j), i.max(j));
            let better = match best {
                None => true,
                Some((b, bi, bj)) => d2 < b || (d2 == b && pair < (bi, bj)),
            };
            if better {
                best = Some((d2, pair.0, pair.1));
            }
        }
        window.insert((Y(y), i));
    }
    best.map(|(d2, i, j)| (d2.sqrt(), i, j))
}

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

/// Accumulates [`Metrics`] state by state; allocation-free after the first
/// state (the per-agent and per-edge buffers are reused).
#[derive(Debug, Clone)]
pub struct MetricsTracker {
    tolerance: f64,
    streak_start: Option<f64>,
    min_pair: Option<MinPairDistance>,
    records: u64,
    final_t: f64,
    radius: Vec<f64>,
    radial_error: Vec<f64>,
    spacing_error: Vec<f64>,
    radial_max: f64,
    spacing_max: f64,
}

impl MetricsTracker {
    /// A tracker with the convergence tolerance.
    pub fn new(tolerance: f64) -> Self {
        MetricsTracker {
            tolerance,
            streak_start: None,
            min_pair: None,
            records: 0,
            final_t: 0.0,
            radius: Vec::new(),
            radial_error: Vec::new(),
            spacing_error: Vec::new(),
            radial_max: f64::NAN,
            spacing_max: f64::NAN,
        }
    }

    /// Takes one recorded state.
    pub fn update(&mut self, s: &StateView<'_>) {
        self.records += 1;
        self.final_t = s.t;
        let n = s.xs.len();
        let radii = s.problem.formation().radii();
        self.radius.resize(n, 0.0);
        self.radial_error.resize(n, 0.0);
        self.spacing_error.resize(s.alphahat.len(), 0.0);
        let mut radial_max = 0.0f64;
        for (i, (rho, err)) in self
            .radius
            .iter_mut()
            .zip(self.radial_error.iter_mut())
            .enumerate()
        {
            if !s.is_active(i) {
                // An agent that left: no radius, no error (null in files).
                *rho = f64::NAN;
                *err = f64::NAN;
                continue;
            }
            *rho = s.radius(i);
            *err = *rho - radii[i];
            radial_max = radial_max.max(err.abs());
        }
        let mut spacing_max = 0.0f64;
        let edges = s.problem.topology().edges();
        for (k, slot) in self.spacing_error.iter_mut().enumerate() {
            if s.active.is_some() && !(s.is_active(edges[k].i) && s.is_active(edges[k].j)) {
                *slot = f64::NAN;
                continue;
            }
            *slot = s.spacing_error(k);
            spacing_max = spacing_max.max(slot.abs());
        }
        self.radial_max = radial_max;
        self.spacing_max = spacing_max;
        if radial_max < self.tolerance && spacing_max < self.tolerance {
            if self.streak_start.is_none() {
                self.streak_start = Some(s.t);
            }
        } else {
            self.streak_start = None;
        }
        if let Some((d, i, j)) = closest_active_pair(n, |k| s.position(k), |k| s.is_active(k))
            && self.min_pair.is_none_or(|m| d < m.value)
        {
            self.min_pair = Some(MinPairDistance {
                value: d,
                t: s.t,
                agents: (i + 1, j + 1),
            });
        }
    }

    /// The metrics over everything taken so far.
    pub fn finish(&self) -> Metrics {
        Metrics {
            final_t: self.final_t,
            final_radius: self.radius.clone(),
            final_radial_error: self.radial_error.clone(),
            final_spacing_error: self.spacing_error.clone(),
            radial_error_max: self.radial_max,
            spacing_error_max: self.spacing_max,
            min_pair_distance: self.min_pair,
            convergence_time: self.streak_start,
            tolerance: self.tolerance,
            records: self.records,
        }
    }
}
