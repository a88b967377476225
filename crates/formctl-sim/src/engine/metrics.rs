//! What the paper plots, measured over the recorded states.

use super::StateView;
use super::team;
use formctl_core::AngleError;
use formctl_core::Vec2;

/// Up to this many agents the closest pair is found by comparing every
/// pair (`O(N^2)`, the clear reference); above it by a sweep line
/// ([`closest_active_pair_sweep`], `O(N log N)`), and from [`STRIPS_FROM`]
/// agents by the sweep in parallel strips
/// ([`closest_active_pair_strips`]); the tests check both against the
/// pairwise search.
pub const PAIRWISE_LIMIT: usize = 2048;

/// The closest pair among `n` agents at positions `pos(i)`: `(distance, i,
/// j)` with `i < j` (0-based; on ties the smallest `(i, j)`); `None` for
/// fewer than two agents.
pub fn closest_pair(n: usize, pos: impl Fn(usize) -> Vec2 + Sync) -> Option<(f64, usize, usize)> {
    closest_active_pair(n, pos, |_| true)
}

/// [`closest_pair`] among the agents `active(i)` says are present.
pub fn closest_active_pair(
    n: usize,
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
) -> Option<(f64, usize, usize)> {
    if n >= STRIPS_FROM {
        closest_active_pair_strips(n, pos, active, STRIP)
    } else if n > PAIRWISE_LIMIT {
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
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
) -> Option<(f64, usize, usize)> {
    sweep_sorted(&sorted_points(n, pos, active)).map(|(d2, i, j)| (d2.sqrt(), i, j))
}

/// [`closest_active_pair_sweep`] always with the window ordered by `y`
/// (what the sweep falls back to when many agents share an `x` range): the
/// layout-independent `O(N log N)` search, public for the tests that check
/// both against the pairwise search.
pub fn closest_active_pair_window(
    n: usize,
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
) -> Option<(f64, usize, usize)> {
    sweep_sorted_window(&sorted_points(n, pos, active)).map(|(d2, i, j)| (d2.sqrt(), i, j))
}

/// The agents of [`closest_active_pair_strips`] from which it is used (the
/// sort and the strips run on rayon's pool).
pub const STRIPS_FROM: usize = 32_768;
/// The strip of [`closest_active_pair_strips`] in production (agents).
pub const STRIP: usize = 8_192;

/// [`closest_active_pair_sweep`] divided and conquered, for large swarms:
/// the agents sorted by `x` (in parallel) and cut into strips of `strip`
/// agents, the sweep run on every strip (in parallel), then on the band of
/// agents within the best distance `d` so far of each cut. A pair that
/// crosses a cut has both ends in the band of the first cut it crosses
/// (their `x` differ by at most `d`), so the answer is the sweep's, ties
/// included (the same rule, smallest distance then smallest pair, decides
/// among the strips' and bands' answers, and it does not depend on the
/// order they are combined in). The strips are fixed by `strip`, not by the
/// thread count. When the bands hold more agents than the swarm (every
/// agent near every cut: a swarm on a vertical line), one sweep over all.
pub fn closest_active_pair_strips(
    n: usize,
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
    strip: usize,
) -> Option<(f64, usize, usize)> {
    let strip = strip.max(2);
    let order = sort_by_x(n, pos, active, true);
    let best = team::map(order.chunks(strip).collect(), sweep_sorted)
        .into_iter()
        .fold(None, nearer);
    let (d2, _, _) = best?;
    let reach = d2.sqrt() * (1.0 + 1e-9);
    let bands: Vec<(usize, usize)> = (strip..order.len())
        .step_by(strip)
        .map(|cut| {
            let xb = order[cut].0;
            let lo = order.partition_point(|p| p.0 < xb - reach);
            let hi = order.partition_point(|p| p.0 <= xb + reach);
            (lo, hi)
        })
        .collect();
    let banded: usize = bands.iter().map(|(lo, hi)| hi - lo).sum();
    let across = if banded > order.len() {
        sweep_sorted(&order)
    } else {
        team::map(bands, |(lo, hi)| sweep_sorted(&order[lo..hi]))
            .into_iter()
            .fold(None, nearer)
    };
    nearer(best, across).map(|(d2, i, j)| (d2.sqrt(), i, j))
}

/// The present agents with a finite position sorted by [`by_x`]
/// ([`sort_by_x`], serially).
fn sorted_points(
    n: usize,
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
) -> Vec<Point> {
    sort_by_x(n, pos, active, false)
}

/// Points of the sweeps, `(x, y, index)`.
type Point = (f64, f64, usize);

/// Points per bucket that [`sort_by_x`] aims at.
const BUCKET: usize = 256;

/// The present agents with a finite position, `(x, y, index)`, sorted by
/// [`by_x`], by buckets: each point goes to the bucket of
/// `floor((x - x_min) B / (x_max - x_min))` (clamped to the last), a
/// non-decreasing function of `x`, so the buckets sorted one by one (in
/// parallel when asked; each by one thread, so the order does not depend
/// on the thread count) and put end to end are sorted. A swarm's points
/// spread over many buckets of about [`BUCKET`] points, sorted in cache;
/// one sort of the whole swarm was most of its records' cost. Points
/// crowded in one bucket are one sort, as before. A spread that overflows
/// (`x_max - x_min` infinite) puts every point in the first bucket. The
/// points are read from `pos` straight into their buckets: one array of
/// exactly their number (the array collected first, grown by doubling,
/// then copied into buckets, was a third of a record's time in page
/// faults and copies at 10^5 agents).
fn sort_by_x(
    n: usize,
    pos: impl Fn(usize) -> Vec2 + Sync,
    active: impl Fn(usize) -> bool + Sync,
    parallel: bool,
) -> Vec<Point> {
    let present = |i: usize| {
        let p = pos(i);
        (active(i) && p.x.is_finite() && p.y.is_finite()).then_some((p.x, p.y, i))
    };
    // Agents `a..b`: how many are present, their least and largest `x`.
    let extent = |(a, b): (usize, usize)| {
        let (mut m, mut lo, mut hi) = (0usize, f64::INFINITY, f64::NEG_INFINITY);
        for p in (a..b).filter_map(present) {
            m += 1;
            lo = lo.min(p.0);
            hi = hi.max(p.0);
        }
        (m, lo, hi)
    };
    // A swarm's passes in chunks of agents (none for a serial sort).
    let spread = parallel && n >= 2 * SCATTER_CHUNK;
    let ranges: Vec<(usize, usize)> = if spread {
        (0..n)
            .step_by(SCATTER_CHUNK)
            .map(|a| (a, (a + SCATTER_CHUNK).min(n)))
            .collect()
    } else {
        Vec::new()
    };
    let (m, lo, hi) = if spread {
        // The sum, least and largest of the chunks' are the whole's.
        team::map(ranges.clone(), extent)
            .into_iter()
            .fold((0, f64::INFINITY, f64::NEG_INFINITY), |(m, lo, hi), c| {
                (m + c.0, lo.min(c.1), hi.max(c.2))
            })
    } else {
        extent((0, n))
    };
    let buckets = (m / BUCKET).clamp(1, 1 << 16);
    if buckets == 1 {
        let mut points = Vec::with_capacity(m);
        points.extend((0..n).filter_map(present));
        points.sort_unstable_by(by_x);
        return points;
    }
    let scale = buckets as f64 / (hi - lo);
    // `as usize` saturates (and maps NaN, from 0 * inf, to 0).
    let bucket = |x: f64| {
        let b = ((x - lo) * scale) as usize;
        b.min(buckets - 1)
    };
    let mut sorted = vec![(0.0, 0.0, 0); m];
    let start = if spread {
        scatter_in_chunks(&ranges, buckets, &present, &bucket, &mut sorted)
    } else {
        let mut start = vec![0usize; buckets + 1];
        for p in (0..n).filter_map(present) {
            start[bucket(p.0) + 1] += 1;
        }
        for b in 0..buckets {
            start[b + 1] += start[b];
        }
        let mut next = start.clone();
        for p in (0..n).filter_map(present) {
            let b = bucket(p.0);
            sorted[next[b]] = p;
            next[b] += 1;
        }
        start
    };
    let mut parts = Vec::with_capacity(buckets);
    let mut rest = sorted.as_mut_slice();
    for b in 0..buckets {
        let (head, tail) = rest.split_at_mut(start[b + 1] - start[b]);
        parts.push(head);
        rest = tail;
    }
    if parallel {
        team::map(parts.chunks_mut(16).collect(), |group| {
            for part in group {
                part.sort_unstable_by(by_x);
            }
        });
    } else {
        for part in parts {
            part.sort_unstable_by(by_x);
        }
    }
    sorted
}

/// Agents per job of [`scatter_in_chunks`].
const SCATTER_CHUNK: usize = 8192;

/// [`sort_by_x`]'s counting pass and scatter, over the chunks of agents
/// `ranges` as jobs of the team (or rayon's pool): each chunk counts its
/// points per bucket; bucket `b`'s slots are cut into the chunks' shares in
/// chunk order; each chunk writes its points into its shares in index
/// order. So every bucket holds its points in index order, the array the
/// serial scatter writes, whatever the thread count. Returns the buckets'
/// starts.
fn scatter_in_chunks(
    ranges: &[(usize, usize)],
    buckets: usize,
    present: &(impl Fn(usize) -> Option<Point> + Sync),
    bucket: &(impl Fn(f64) -> usize + Sync),
    sorted: &mut [Point],
) -> Vec<usize> {
    let counts: Vec<Vec<usize>> = team::map(ranges.to_vec(), |(a, b)| {
        let mut count = vec![0usize; buckets];
        for p in (a..b).filter_map(present) {
            count[bucket(p.0)] += 1;
        }
        count
    });
    let mut start = vec![0usize; buckets + 1];
    // Each chunk's share of every bucket, cut from `sorted` bucket by
    // bucket, chunk by chunk.
    let mut shares: Vec<Vec<&mut [Point]>> =
        counts.iter().map(|_| Vec::with_capacity(buckets)).collect();
    let mut rest = sorted;
    for b in 0..buckets {
        let mut size = 0;
        for (c, count) in counts.iter().enumerate() {
            let (share, tail) = rest.split_at_mut(count[b]);
            shares[c].push(share);
            rest = tail;
            size += count[b];
        }
        start[b + 1] = start[b] + size;
    }
    let jobs = ranges.iter().copied().zip(shares).collect();
    team::map(
        jobs,
        |((a, b), mut shares): ((usize, usize), Vec<&mut [Point]>)| {
            let mut next = vec![0usize; buckets];
            for p in (a..b).filter_map(present) {
                let k = bucket(p.0);
                shares[k][next[k]] = p;
                next[k] += 1;
            }
        },
    );
    start
}

/// The sweeps' order: by `x` alone. Points of equal `x` may come in any
/// order (an unstable sort's, which may depend on the thread count): the
/// sweeps examine every pair within the best distance of each other
/// whichever comes first, so the answer, ties included, does not depend
/// on it. Comparing `y` and the index too made every comparison three
/// (`Ordering::then` takes its argument evaluated), and the sort was most
/// of a swarm's record.
fn by_x(a: &(f64, f64, usize), b: &(f64, f64, usize)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0)
}

/// The nearer of two candidate pairs `(d2, i, j)`: the smaller squared
/// distance, then the smaller pair (the pairwise search's tie rule).
fn nearer(
    a: Option<(f64, usize, usize)>,
    b: Option<(f64, usize, usize)>,
) -> Option<(f64, usize, usize)> {
    match (a, b) {
        (Some(x), Some(y)) => {
            if y.0 < x.0 || (y.0 == x.0 && (y.1, y.2) < (x.1, x.2)) {
                Some(y)
            } else {
                Some(x)
            }
        }
        (x, None) => x,
        (None, y) => y,
    }
}

/// The sweep of [`closest_active_pair_sweep`] over points already sorted by
/// [`by_x`]; `(squared distance, i, j)` with `i < j`. First the
/// plain scan: each point against the points behind it within the best
/// distance so far in `x` (and in `y`), cheap when few points share an `x`
/// range (a formation, a cloud); when that scan has compared more than
/// [`SCAN_BUDGET`] points per point (many points in a narrow vertical band),
/// the window ordered by `y` ([`sweep_sorted_window`]), whose work does not
/// depend on the layout. Both give the same answer.
fn sweep_sorted(order: &[(f64, f64, usize)]) -> Option<(f64, usize, usize)> {
    let budget = SCAN_BUDGET * order.len() as u64;
    let mut work = 0u64;
    let mut best: Option<(f64, usize, usize)> = None;
    // The best distance, widened; recomputed only when the best changes
    // (a `sqrt` per point was a fifth of the sweep).
    let mut reach = f64::INFINITY;
    for k in 0..order.len() {
        let (x, y, i) = order[k];
        for m in (0..k).rev() {
            let (xj, yj, j) = order[m];
            if x - xj > reach {
                break;
            }
            work += 1;
            if (y - yj).abs() <= reach {
                let d2 = (Vec2::new(x, y) - Vec2::new(xj, yj)).norm_squared();
                let was = best;
                best = nearer(best, Some((d2, i.min(j), i.max(j))));
                if best != was {
                    reach = best.map_or(f64::INFINITY, |b| b.0.sqrt() * (1.0 + 1e-9));
                }
            }
        }
        if work > budget {
            return sweep_sorted_window(order);
        }
    }
    best
}

/// The points [`sweep_sorted`]'s plain scan may compare per point before it
/// hands over to the window ordered by `y`.
const SCAN_BUDGET: u64 = 64;

/// The sweep with its window ordered by `y` in a `BTreeSet`: each point
/// compared only with the window's points within the best distance of its
/// `y` (at most a few, by the packing argument), `O(N log N)` whatever the
/// layout.
fn sweep_sorted_window(order: &[(f64, f64, usize)]) -> Option<(f64, usize, usize)> {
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
    // The window holds `(y, index into order)`.
    let mut window: BTreeSet<(Y, usize)> = BTreeSet::new();
    let mut best: Option<(f64, usize, usize)> = None;
    let mut left = 0;
    for k in 0..order.len() {
        let (x, y, i) = order[k];
        let reach = best.map_or(f64::INFINITY, |b| b.0.sqrt() * (1.0 + 1e-9));
        while left < k && x - order[left].0 > reach {
            window.remove(&(Y(order[left].1), left));
            left += 1;
        }
        let lo = (Y(y - reach), 0);
        let hi = (Y(y + reach), usize::MAX);
        for &(_, m) in window.range(lo..=hi) {
            let (xj, yj, j) = order[m];
            let d2 = (Vec2::new(x, y) - Vec2::new(xj, yj)).norm_squared();
            best = nearer(best, Some((d2, i.min(j), i.max(j))));
        }
        window.insert((Y(y), k));
    }
    best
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

/// The radii and radial errors of agents `i0..` into `rho` and `err`; the
/// largest |error| among them.
fn radial_errors(s: &StateView<'_>, i0: usize, rho: &mut [f64], err: &mut [f64]) -> f64 {
    let m = rho.len();
    let radii = &s.problem.formation().radii()[i0..i0 + m];
    let (xs, ys) = (&s.xs[i0..i0 + m], &s.ys[i0..i0 + m]);
    let p0 = s.target;
    // `|p_i - p_0|` as `Vec2::norm` computes it (`sqrt(dx^2 + dy^2)`,
    // the same bits), in a loop without branches that vectorises; the
    // absent agents, then the maximum, after it (a record of a small run
    // was a third radii).
    for l in 0..m {
        let (dx, dy) = (xs[l] - p0.x, ys[l] - p0.y);
        rho[l] = (dx * dx + dy * dy).sqrt();
        err[l] = rho[l] - radii[l];
    }
    if s.active.is_some() {
        for l in 0..m {
            if !s.is_active(i0 + l) {
                // An agent that left: no radius, no error (null in files).
                rho[l] = f64::NAN;
                err[l] = f64::NAN;
            }
        }
    }
    // NaN (an absent agent) passes over as `f64::max` does.
    err.iter().fold(0.0f64, |max, e| max.max(e.abs()))
}

/// The spacing errors of edges `k0..` into `out`; the largest |error|.
fn spacing_errors(s: &StateView<'_>, k0: usize, out: &mut [f64]) -> f64 {
    let m = out.len();
    let ahat = &s.alphahat[k0..k0 + m];
    let d = &s.problem.formation().spacing()[k0..k0 + m];
    // The mode's error (`StateView::spacing_error`), the mode chosen once.
    match s.angle_error {
        AngleError::Continuous => {
            for l in 0..m {
                out[l] = ahat[l] - d[l];
            }
        }
        mode => {
            for l in 0..m {
                out[l] = mode.error(ahat[l], d[l]);
            }
        }
    }
    if s.active.is_some() {
        let edges = &s.problem.topology().edges()[k0..k0 + m];
        for (slot, e) in out.iter_mut().zip(edges) {
            if !(s.is_active(e.i) && s.is_active(e.j)) {
                *slot = f64::NAN;
            }
        }
    }
    out.iter().fold(0.0f64, |max, e| max.max(e.abs()))
}

/// `v` made `len` long for [`MetricsTracker::update`] to overwrite: a
/// fresh zeroed allocation when the length changes (the first record), so
/// that a swarm's buffers are first touched, and their pages faulted in, by
/// the parallel passes that write them (`resize` wrote the zeros serially:
/// 0.8 ms of the first record at 10^5 agents); kept otherwise.
fn fit(v: &mut Vec<f64>, len: usize) {
    if v.len() != len {
        *v = vec![0.0; len];
    }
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
        fit(&mut self.radius, n);
        fit(&mut self.radial_error, n);
        fit(&mut self.spacing_error, s.alphahat.len());
        let (radial_max, spacing_max) = if n >= STRIPS_FROM {
            self.errors_in_chunks(s)
        } else {
            (
                radial_errors(s, 0, &mut self.radius, &mut self.radial_error),
                spacing_errors(s, 0, &mut self.spacing_error),
            )
        };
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

    /// A swarm's radial and spacing errors in chunks on the team or
    /// rayon's pool (a maximum is the same whatever the order it is taken
    /// in); kept out of [`MetricsTracker::update`], whose small runs it
    /// slowed by 4% inline.
    #[inline(never)]
    fn errors_in_chunks(&mut self, s: &StateView<'_>) -> (f64, f64) {
        let agents = self
            .radius
            .chunks_mut(STRIP)
            .zip(self.radial_error.chunks_mut(STRIP))
            .enumerate()
            .collect();
        let radial_max = team::map(agents, |(c, (rho, err))| {
            radial_errors(s, c * STRIP, rho, err)
        })
        .into_iter()
        .fold(0.0f64, f64::max);
        let pieces = self.spacing_error.chunks_mut(STRIP).enumerate().collect();
        let spacing_max = team::map(pieces, |(c, out)| spacing_errors(s, c * STRIP, out))
            .into_iter()
            .fold(0.0f64, f64::max);
        (radial_max, spacing_max)
    }

    /// The metrics over everything taken (the final state's arrays are
    /// moved out, not copied: at 10^5 agents the copies were 0.3 ms of a
    /// 40 ms run, serial).
    pub fn finish(self) -> Metrics {
        Metrics {
            final_t: self.final_t,
            final_radius: self.radius,
            final_radial_error: self.radial_error,
            final_spacing_error: self.spacing_error,
            radial_error_max: self.radial_max,
            spacing_error_max: self.spacing_max,
            min_pair_distance: self.min_pair,
            convergence_time: self.streak_start,
            tolerance: self.tolerance,
            records: self.records,
        }
    }
}
