//! The metrics of an ensemble's runs, one run per lane: what
//! [`MetricsTracker`](crate::engine::metrics::MetricsTracker) computes of
//! each recorded state, with the same operations in the same order, for
//! the lanes that record at once (a mask), so that every lane's
//! [`Metrics`] are the single run's bits (the tests compare them).

// The lane loops index several blocks at once; index loops read like the
// formulas.
#![allow(clippy::needless_range_loop)]
use super::{blend, mask, per_block};
use crate::engine::Metrics;
use crate::engine::metrics::{MinPairDistance, closest_active_pair_pairwise};
use crate::engine::simd::Block;
use crate::variants::AngleError;
use formctl_core::Vec2;

/// One recorded state of the lanes: positions, the continuous `alphahat`
/// of every edge, the target, all per lane.
pub(super) struct LaneState<'a, const L: usize> {
    pub t: &'a Block<L>,
    pub p0x: &'a Block<L>,
    pub p0y: &'a Block<L>,
    pub xs: &'a [Block<L>],
    pub ys: &'a [Block<L>],
    pub alphahat: &'a [Block<L>],
}

/// What each lane's run needs to measure its states: the formation's
/// radii `R_i` (per agent) and spacings `d_k` (per edge), the tolerance,
/// the angle-error mode.
pub(super) struct Measures<'a, const L: usize> {
    pub radii: &'a [Block<L>],
    pub spacing: &'a [Block<L>],
    pub tolerance: &'a Block<L>,
    pub mode: AngleError,
}

/// The metrics so far of every lane's run.
pub(super) struct LaneMetrics<const L: usize> {
    records: [u64; L],
    final_t: Block<L>,
    /// The start of the current streak below the tolerance, where `streak`.
    streak_start: Block<L>,
    streak: [bool; L],
    /// The closest pair so far, where `paired`: distance, time, agents.
    pair: Block<L>,
    pair_t: Block<L>,
    pair_i: [usize; L],
    pair_j: [usize; L],
    paired: [bool; L],
    radius: Vec<Block<L>>,
    radial_error: Vec<Block<L>>,
    spacing_error: Vec<Block<L>>,
    radial_max: Block<L>,
    spacing_max: Block<L>,
}

impl<const L: usize> LaneMetrics<L> {
    /// Nothing recorded yet, `n` agents and `e` edges.
    pub fn new(n: usize, e: usize) -> Self {
        LaneMetrics {
            records: [0; L],
            final_t: [0.0; L],
            streak_start: [0.0; L],
            streak: [false; L],
            pair: [0.0; L],
            pair_t: [0.0; L],
            pair_i: [0; L],
            pair_j: [0; L],
            paired: [false; L],
            radius: vec![[0.0; L]; n],
            radial_error: vec![[0.0; L]; n],
            spacing_error: vec![[0.0; L]; e],
            radial_max: [f64::NAN; L],
            spacing_max: [f64::NAN; L],
        }
    }

    /// Lane `l` back to nothing recorded (a new run in it).
    pub fn reset(&mut self, l: usize) {
        self.records[l] = 0;
        self.final_t[l] = 0.0;
        self.streak[l] = false;
        self.paired[l] = false;
        self.radial_max[l] = f64::NAN;
        self.spacing_max[l] = f64::NAN;
    }

    /// Takes the state `s` in the lanes `rec`.
    #[inline(always)]
    pub fn update(&mut self, rec: &[bool; L], s: &LaneState<'_, L>, m: &Measures<'_, L>) {
        for l in 0..L {
            self.records[l] += u64::from(rec[l]);
        }
        let on = mask(rec);
        self.final_t = blend(&on, s.t, &self.final_t);
        let radial_max = self.radial(&on, s, m);
        let spacing_max = self.spacing(&on, s, m);
        self.radial_max = blend(&on, &radial_max, &self.radial_max);
        self.spacing_max = blend(&on, &spacing_max, &self.spacing_max);
        for l in 0..L {
            let within = radial_max[l] < m.tolerance[l] && spacing_max[l] < m.tolerance[l];
            let starts = within && !self.streak[l];
            let start = if starts { s.t[l] } else { self.streak_start[l] };
            self.streak_start[l] = if rec[l] { start } else { self.streak_start[l] };
            self.streak[l] = if rec[l] { within } else { self.streak[l] };
        }
        self.closest_pair(rec, s);
    }

    /// `rho_i = |p_i - p_0|` and `rho_i - R_i` into the lanes of `on`; the
    /// largest `|rho_i - R_i|` of each lane (as `f64::max` folds it from 0).
    #[inline(always)]
    fn radial(&mut self, on: &[u64; L], s: &LaneState<'_, L>, m: &Measures<'_, L>) -> Block<L> {
        let mut max = [0.0f64; L];
        for a in 0..s.xs.len() {
            per_block();
            let (mut rho, mut err) = ([0.0; L], [0.0; L]);
            for l in 0..L {
                let (dx, dy) = (s.xs[a][l] - s.p0x[l], s.ys[a][l] - s.p0y[l]);
                rho[l] = (dx * dx + dy * dy).sqrt();
                err[l] = rho[l] - m.radii[a][l];
                max[l] = max[l].max(err[l].abs());
            }
            self.radius[a] = blend(on, &rho, &self.radius[a]);
            self.radial_error[a] = blend(on, &err, &self.radial_error[a]);
        }
        max
    }

    /// The mode's spacing error of every edge into the lanes of `on`; the
    /// largest `|error|` of each lane.
    #[inline(always)]
    fn spacing(&mut self, on: &[u64; L], s: &LaneState<'_, L>, m: &Measures<'_, L>) -> Block<L> {
        let mut max = [0.0f64; L];
        for k in 0..s.alphahat.len() {
            per_block();
            let (ahat, d) = (&s.alphahat[k], &m.spacing[k]);
            let mut err = [0.0; L];
            match m.mode {
                AngleError::Continuous => {
                    for l in 0..L {
                        err[l] = ahat[l] - d[l];
                    }
                }
                mode => {
                    for l in 0..L {
                        err[l] = mode.error(ahat[l], d[l]);
                    }
                }
            }
            for l in 0..L {
                max[l] = max[l].max(err[l].abs());
            }
            self.spacing_error[k] = blend(on, &err, &self.spacing_error[k]);
        }
        max
    }

    /// The closest pair of the state (every pair `i < j` in order, the
    /// first smallest squared distance, pairs not a number passed over),
    /// and the closest so far where it is nearer.
    #[inline(always)]
    fn closest_pair(&mut self, rec: &[bool; L], s: &LaneState<'_, L>) {
        let n = s.xs.len();
        if n < 2 {
            return;
        }
        // Branch-free and in `f64` alone (selects of mixed types kept the
        // loop scalar), the pair `i n + j` a whole number: the first pair
        // of the smallest finite squared distance. A lane with none (every
        // pair infinite or NaN: positions beyond 1e154, which no recorded
        // state of a run that has not run away holds) is searched again
        // by the pairwise rule itself below.
        let (xs, ys) = (s.xs, s.ys);
        let mut best = [f64::INFINITY; L];
        let mut pair = [0.0f64; L];
        for i in 0..n {
            let (xi, yi): (Block<L>, Block<L>) = (xs[i], ys[i]);
            for j in i + 1..n {
                per_block();
                let (xj, yj): (Block<L>, Block<L>) = (xs[j], ys[j]);
                let index = (i * n + j) as f64;
                for l in 0..L {
                    let (dx, dy) = (xj[l] - xi[l], yj[l] - yi[l]);
                    let d2 = dx * dx + dy * dy;
                    let take = d2 < best[l];
                    best[l] = if take { d2 } else { best[l] };
                    pair[l] = if take { index } else { pair[l] };
                }
            }
        }
        let mut found = [true; L];
        let mut dist = [0.0; L];
        for l in 0..L {
            dist[l] = best[l].sqrt();
        }
        for l in 0..L {
            if best[l] == f64::INFINITY && rec[l] {
                let pos = |k: usize| Vec2::new(xs[k][l], ys[k][l]);
                let exact = closest_active_pair_pairwise(n, pos, |_| true);
                found[l] = exact.is_some();
                if let Some((d, i, j)) = exact {
                    dist[l] = d;
                    pair[l] = (i * n + j) as f64;
                }
            }
        }
        let (mut bi, mut bj) = ([0usize; L], [0usize; L]);
        for l in 0..L {
            let p = pair[l] as usize;
            (bi[l], bj[l]) = (p / n, p % n);
        }
        for l in 0..L {
            let d = dist[l];
            if rec[l] && found[l] && (!self.paired[l] || d < self.pair[l]) {
                self.pair[l] = d;
                self.pair_t[l] = s.t[l];
                self.pair_i[l] = bi[l];
                self.pair_j[l] = bj[l];
                self.paired[l] = true;
            }
        }
    }

    /// Lane `l`'s metrics, as [`MetricsTracker::finish`] gives them
    /// (`tolerance` its run's).
    ///
    /// [`MetricsTracker::finish`]: crate::engine::metrics::MetricsTracker::finish
    pub fn finish(&self, l: usize, tolerance: f64) -> Metrics {
        let recorded = self.records[l] > 0;
        let lane = |v: &[Block<L>]| -> Vec<f64> {
            if recorded {
                v.iter().map(|b| b[l]).collect()
            } else {
                Vec::new()
            }
        };
        Metrics {
            final_t: self.final_t[l],
            final_radius: lane(&self.radius),
            final_radial_error: lane(&self.radial_error),
            final_spacing_error: lane(&self.spacing_error),
            radial_error_max: self.radial_max[l],
            spacing_error_max: self.spacing_max[l],
            min_pair_distance: self.paired[l].then(|| MinPairDistance {
                value: self.pair[l],
                t: self.pair_t[l],
                agents: (self.pair_i[l] + 1, self.pair_j[l] + 1),
            }),
            convergence_time: self.streak[l].then_some(self.streak_start[l]),
            tolerance,
            records: self.records[l],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::StateView;
    use crate::engine::metrics::MetricsTracker;
    use crate::engine::simd::LANES;
    use crate::{FormationSpec, Problem, Topology, TopologyPreset};
    use formctl_core::{Gains, TWO_PI};
    use rand::{RngExt, SeedableRng};

    /// The lanes' metrics against [`MetricsTracker`] fed each lane's
    /// states one by one: random states (coincident pairs, exact ties,
    /// NaN and infinite coordinates, agents exactly at `R_i`, errors exactly
    /// at the tolerance), random record masks, every angle-error mode;
    /// every field of every lane's [`Metrics`] bit for bit.
    #[test]
    fn the_lanes_metrics_are_the_trackers() {
        const L: usize = LANES;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for (case, n) in [2usize, 3, 7, 12].into_iter().enumerate() {
            let gains = Gains::new(0.5, 1.0, -1.0, 1.5).unwrap();
            let topology = Topology::preset(TopologyPreset::Ring, n).unwrap();
            let radii: Vec<f64> = (0..n).map(|_| rng.random_range(1.0..3.0)).collect();
            let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TWO_PI)).collect();
            angles.sort_by(f64::total_cmp);
            let spec = FormationSpec::Polar {
                radii: radii.clone(),
                angles,
            };
            let problem = Problem::new(gains, topology, &spec).unwrap();
            let e = problem.topology().edges().len();
            let tol = 0.25;
            let rb: Vec<Block<L>> = radii.iter().map(|&r| [r; L]).collect();
            let db: Vec<Block<L>> = problem
                .formation()
                .spacing()
                .iter()
                .map(|&d| [d; L])
                .collect();
            for mode in [
                AngleError::Continuous,
                AngleError::Wrapped,
                AngleError::Shortest,
            ] {
                let measures = Measures {
                    radii: &rb,
                    spacing: &db,
                    tolerance: &[tol; L],
                    mode,
                };
                let mut lanes = LaneMetrics::<L>::new(n, e);
                let mut trackers: Vec<MetricsTracker> =
                    (0..L).map(|_| MetricsTracker::new(tol)).collect();
                for step in 0..40 {
                    let t = [0.1 * step as f64; L];
                    let p0 = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                    let mut xs = vec![[0.0; L]; n];
                    let mut ys = vec![[0.0; L]; n];
                    let mut ah = vec![[0.0; L]; e];
                    for l in 0..L {
                        for i in 0..n {
                            // Near R_i (sometimes exactly there), around p0.
                            let a = rng.random_range(0.0..TWO_PI);
                            let r = if rng.random_range(0..4) == 0 {
                                radii[i]
                            } else {
                                radii[i] + rng.random_range(-0.3..0.3)
                            };
                            xs[i][l] = p0.0 + r * a.cos();
                            ys[i][l] = p0.1 + r * a.sin();
                        }
                        match rng.random_range(0..8) {
                            // Two agents on one point; a tie of two pairs.
                            0 => (xs[1][l], ys[1][l]) = (xs[0][l], ys[0][l]),
                            1 if n >= 4 => {
                                (xs[1][l], ys[1][l]) = (xs[0][l] + 0.5, ys[0][l]);
                                (xs[3][l], ys[3][l]) = (xs[2][l] + 0.5, ys[2][l]);
                            }
                            2 => xs[n - 1][l] = f64::NAN,
                            3 => ys[0][l] = f64::INFINITY,
                            4 => {
                                for i in 0..n {
                                    xs[i][l] = f64::NAN;
                                }
                            }
                            _ => {}
                        }
                        for k in 0..e {
                            let d = problem.formation().spacing()[k];
                            ah[k][l] = d
                                + rng.random_range(-0.3..0.3)
                                + TWO_PI * rng.random_range(-2..3) as f64;
                        }
                    }
                    let rec: [bool; L] = std::array::from_fn(|_| rng.random_range(0..5) != 0);
                    let view = LaneState {
                        t: &t,
                        p0x: &[p0.0; L],
                        p0y: &[p0.1; L],
                        xs: &xs,
                        ys: &ys,
                        alphahat: &ah,
                    };
                    lanes.update(&rec, &view, &measures);
                    for l in (0..L).filter(|&l| rec[l]) {
                        let lx: Vec<f64> = xs.iter().map(|b| b[l]).collect();
                        let ly: Vec<f64> = ys.iter().map(|b| b[l]).collect();
                        let la: Vec<f64> = ah.iter().map(|b| b[l]).collect();
                        trackers[l].update(&StateView {
                            t: t[l],
                            target: Vec2::new(p0.0, p0.1),
                            xs: &lx,
                            ys: &ly,
                            alphahat: &la,
                            problem: &problem,
                            angle_error: mode,
                            active: None,
                            robot: None,
                        });
                    }
                }
                for (l, tracker) in trackers.into_iter().enumerate() {
                    let want = format!("{:?}", tracker.finish());
                    let got = format!("{:?}", lanes.finish(l, tol));
                    assert_eq!(got, want, "case {case}, {mode:?}, lane {l}");
                }
            }
        }
    }
}
