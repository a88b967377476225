//! The continuous law's ensemble: a batch of runs of one shape through
//! `L` lanes, each lane with its own adaptive Dormand-Prince 5(4).
//!
//! The state is the fast continuous engine's, `[rx, ry, theta]` per agent
//! (relative to the target, the unwrapped angle), one run per lane: block
//! `c` of `y` holds component `c` of every lane's run. A step is taken by
//! every lane at once, each with its own size `h`; then each lane accepts
//! or rejects by its own error norm, reports the records that fall in its
//! step from its own dense output, and goes on. A lane whose run has
//! ended takes the batch's next run.
//!
//! Every operation is the single-run integrator's, in its order
//! (`dopri5`: the stage combinations, the error estimate `h sum e_j k_j`
//! scaled by `atol + rtol max(|y|, |y_new|)`, its norm summed in the eight
//! interleaved partial sums of the padded state, component `i` into sum
//! `i % 8`, which for the padded layout is agent `i % 8` of each
//! component; Hairer's step control; the dense output), so every lane
//! takes the single run's steps and gives its bits.

// The lane loops index several blocks at once; index loops read like the
// formulas.
#![allow(clippy::needless_range_loop)]
use super::metrics::{LaneMetrics, LaneState, Measures};
use super::{Graph, blend, cancelled, mask, per_block, unit_weights};
use crate::engine::continuous::integrator_gave_up;
use crate::engine::dopri5::*;
use crate::engine::fast::lanes::{LawGains, factors, one_edge_factors, relative_rates, tanh_terms};
use crate::engine::fast::{SoaLaw, first_readings, runaway_limit2};
use crate::engine::integrator::{StepLimits, min_step_error, step_budget_error};
use crate::engine::simd::Block;
use crate::engine::{Divergence, RunReport, Simulation, SolverStats, output_times};
use crate::error::SimError;
use crate::variants::AngleError;
use formctl_core::TWO_PI;
use std::sync::atomic::AtomicBool;

/// Steps between two looks at the cancel flag.
const CANCEL_EVERY: u64 = 64;

/// A batch of continuous runs that fit together (see [`super::fits`]),
/// taken through `L` lanes.
pub(super) struct Batch<'a, const L: usize> {
    sims: &'a [&'a Simulation],
    cancel: Option<&'a AtomicBool>,
}

impl<'a, const L: usize> Batch<'a, L> {
    pub fn new(sims: &'a [&'a Simulation], cancel: Option<&'a AtomicBool>) -> Self {
        Batch { sims, cancel }
    }
}

/// The graph, the record times (and the target there), and each lane's
/// run's parameters as blocks (rewritten when a lane takes a new run).
struct Shape<const L: usize> {
    graph: Graph,
    outputs: Vec<f64>,
    /// The target at each record time.
    p0: Vec<(f64, f64)>,
    duration: f64,
    lambda: Block<L>,
    gamma: Block<L>,
    mu: Block<L>,
    c: Block<L>,
    rtol: Block<L>,
    atol: Block<L>,
    limit2: Block<L>,
    tolerance: Block<L>,
    r2: Vec<Block<L>>,
    radii: Vec<Block<L>>,
    spacing: Vec<Block<L>>,
    /// `2 pi n_k` (so that `alphahat_k(0)` is the reading) and
    /// `2 pi n_k - d_k`, what the rates add to `theta_j - theta_i`.
    offset: Vec<Block<L>>,
    shift: Vec<Block<L>>,
    weight: Option<Vec<Block<L>>>,
}

/// One lane's integration: the single-run integrator's scalars.
#[derive(Debug, Clone)]
struct Lane {
    /// The batch's run in the lane (`None`: no more runs).
    run: Option<usize>,
    t: f64,
    h: f64,
    fac_old_pow: f64,
    last_rejected: bool,
    /// Steps tried (the budget's count).
    tried: u64,
    accepted: u64,
    rejected: u64,
    evaluations: u64,
    /// The next record time's index.
    next: usize,
    last_t: f64,
    runaway: f64,
    limits: StepLimits,
    divergence: Option<Divergence>,
    /// This step: whether it is the last, its end, whether it was
    /// accepted, the size after it, and whether the run stops at its end.
    last: bool,
    t_new: f64,
    accept: bool,
    h_new: f64,
    stop: bool,
}

impl Lane {
    fn empty() -> Self {
        Lane {
            run: None,
            t: 0.0,
            h: 0.0,
            fac_old_pow: 0.0,
            last_rejected: false,
            tried: 0,
            accepted: 0,
            rejected: 0,
            evaluations: 0,
            next: 0,
            last_t: 0.0,
            runaway: 0.0,
            limits: StepLimits::default(),
            divergence: None,
            last: false,
            t_new: 0.0,
            accept: false,
            h_new: 0.0,
            stop: false,
        }
    }
}

/// The lanes' vectors: the state, the seven stages, the stage and new
/// states, a scratch state, the edge terms, and a record's positions and
/// `alphahat`.
struct State<const L: usize> {
    y: Vec<Block<L>>,
    k: [Vec<Block<L>>; 7],
    y_stage: Vec<Block<L>>,
    y_new: Vec<Block<L>>,
    scratch: Vec<Block<L>>,
    terms: Vec<Block<L>>,
    xs: Vec<Block<L>>,
    ys: Vec<Block<L>>,
    alphahat: Vec<Block<L>>,
}

/// Edge `k`'s term `a_k tanh(theta_j - theta_i + shift_k)` (`i` measures
/// `j`) from the angles `th`, the shifts and the weights (`None`: all 1).
#[inline(always)]
fn edge_term<const L: usize>(
    (th, shift, weight): (&[Block<L>], &[Block<L>], Option<&[Block<L>]>),
    i: usize,
    j: usize,
    k: usize,
) -> Block<L> {
    let (tj, ti, sh): (Block<L>, Block<L>, Block<L>) = (th[j], th[i], shift[k]);
    let mut e = [0.0; L];
    for l in 0..L {
        e[l] = (tj[l] - ti[l]) + sh[l];
    }
    tanh_terms(&e, weight.map(|w| &w[k]))
}

/// `out = base + h sum_j coef_j v_j` per lane (the sum left to right, as
/// the integrator's `combine`). The slices are arguments (so LLVM knows
/// `out` apart from the others), each block loaded whole and the result
/// stored whole.
#[inline(always)]
fn combine<const L: usize, const K: usize>(
    out: &mut [Block<L>],
    base: &[Block<L>],
    h: &Block<L>,
    coef: [f64; K],
    v: [&[Block<L>]; K],
) {
    for c in 0..out.len() {
        per_block();
        let first: Block<L> = v[0][c];
        let mut acc = [0.0; L];
        for l in 0..L {
            acc[l] = coef[0] * first[l];
        }
        for j in 1..K {
            let vj: Block<L> = v[j][c];
            for l in 0..L {
                acc[l] += coef[j] * vj[l];
            }
        }
        let b: Block<L> = base[c];
        let mut r = [0.0; L];
        for l in 0..L {
            r[l] = b[l] + h[l] * acc[l];
        }
        out[c] = r;
    }
}

/// Stage `s` (1 to 6) of a step into `out`: `y + h sum_j a_sj k_j` over
/// the stages before it (Dormand and Prince's tableau, as the
/// integrator's `stages`); stage 6 is the 5th-order solution.
#[inline(always)]
fn stage<const L: usize>(
    s: usize,
    out: &mut [Block<L>],
    y: &[Block<L>],
    h: &Block<L>,
    k: &[Vec<Block<L>>],
) {
    match s {
        1 => combine(out, y, h, [A21], [&k[0]]),
        2 => combine(out, y, h, [A31, A32], [&k[0], &k[1]]),
        3 => combine(out, y, h, [A41, A42, A43], [&k[0], &k[1], &k[2]]),
        4 => combine(
            out,
            y,
            h,
            [A51, A52, A53, A54],
            [&k[0], &k[1], &k[2], &k[3]],
        ),
        5 => combine(
            out,
            y,
            h,
            [A61, A62, A63, A64, A65],
            [&k[0], &k[1], &k[2], &k[3], &k[4]],
        ),
        _ => combine(
            out,
            y,
            h,
            [A71, A73, A74, A75, A76],
            [&k[0], &k[2], &k[3], &k[4], &k[5]],
        ),
    }
}

/// `((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))` of the eight
/// partial sums, then `sqrt((0 + sum) / count)`: the integrator's norm.
#[inline(always)]
fn norm_of<const L: usize>(acc: &[Block<L>; NORM_LANES], count: f64) -> Block<L> {
    let mut out = [0.0; L];
    for l in 0..L {
        let lanes: [f64; NORM_LANES] = std::array::from_fn(|m| acc[m][l]);
        let sum = 0.0 + lane_sum(&lanes);
        out[l] = (sum / count).sqrt();
    }
    out
}

impl<const L: usize> Shape<L> {
    /// The rates `y' = f(y)` of every lane (the fast continuous engine's
    /// `Rates`, without a speed limit: the relative motion does not depend
    /// on time).
    #[inline(always)]
    fn rhs(&self, y: &[Block<L>], out: &mut [Block<L>], terms: &mut [Block<L>]) {
        let n = self.graph.n;
        let (rx, rest) = y.split_at(n);
        let (ry, th) = rest.split_at(n);
        let (out_x, rest) = out.split_at_mut(n);
        let (out_y, out_t) = rest.split_at_mut(n);
        // Everything the loops read in locals (slices, gains): a loop
        // iteration's fence (`per_block`) reloads what lives in memory.
        let (lambda, gamma, mu, c) = (self.lambda, self.gamma, self.mu, self.c);
        let g = LawGains {
            lambda: &lambda,
            gamma: &gamma,
            mu: &mu,
            max_speed: &mu,
            limited: false,
        };
        let (shift, r2, src, dst) = (
            &self.shift[..],
            &self.r2[..],
            &self.graph.src[..],
            &self.graph.dst[..],
        );
        let weight = self.weight.as_deref();
        let edge = (th, shift, weight);
        if self.graph.one_edge_each {
            for a in 0..n {
                per_block();
                let f = one_edge_factors(&c, &mu, &edge_term(edge, a, dst[a], a));
                (out_x[a], out_y[a], out_t[a]) = relative_rates(&g, &r2[a], &rx[a], &ry[a], &f);
            }
            return;
        }
        for k in 0..src.len() {
            per_block();
            terms[k] = edge_term(edge, src[k], dst[k], k);
        }
        let offsets = &self.graph.offsets[..];
        for a in 0..n {
            per_block();
            let mut sum = [0.0; L];
            for t in &terms[offsets[a]..offsets[a + 1]] {
                for l in 0..L {
                    sum[l] += t[l];
                }
            }
            let f = factors(&c, &mu, &sum);
            (out_x[a], out_y[a], out_t[a]) = relative_rates(&g, &r2[a], &rx[a], &ry[a], &f);
        }
    }

    /// `sqrt(sum (v / (atol + rtol max(|a|, |b|)))^2 / 3N)` per lane, in
    /// the integrator's order (see the module notes).
    #[inline(always)]
    fn norm(&self, v: &[Block<L>], a: &[Block<L>], b: &[Block<L>]) -> Block<L> {
        let mut acc = [[0.0; L]; NORM_LANES];
        for c in 0..v.len() {
            per_block();
            let m = (c % self.graph.n) % NORM_LANES;
            for l in 0..L {
                let sk = self.atol[l] + self.rtol[l] * a[c][l].abs().max(b[c][l].abs());
                let q = v[c][l] / sk;
                acc[m][l] += q * q;
            }
        }
        norm_of(&acc, (3 * self.graph.n) as f64)
    }

    /// Whether each lane's state `y` may have an agent run away, non-finite
    /// or on the target (a scan on squared distances, as the single-run
    /// engine's).
    #[inline(always)]
    fn scan(&self, y: &[Block<L>]) -> [bool; L] {
        let n = self.graph.n;
        // Counted in `f64`, the conditions or-ed bitwise: the loop then
        // stays in the level's vectors.
        let mut bad = [0.0f64; L];
        for a in 0..n {
            per_block();
            let (xb, yb, tb): (Block<L>, Block<L>, Block<L>) = (y[a], y[n + a], y[2 * n + a]);
            for l in 0..L {
                let (x, yy, th) = (xb[l], yb[l], tb[l]);
                let d2 = x * x + yy * yy;
                let flag = (d2 >= self.limit2[l]) | d2.is_nan() | !th.is_finite() | (d2 == 0.0);
                bad[l] += if flag { 1.0 } else { 0.0 };
            }
        }
        bad.map(|b| b > 0.0)
    }

    /// Lane `l`'s verdict on its state `y` at `t` (the single-run engine's
    /// `bad_agent` after its scan).
    fn verdict(&self, y: &[Block<L>], l: usize, t: f64, runaway: f64) -> Option<Divergence> {
        let n = self.graph.n;
        (0..n).find_map(|i| {
            let (x, yy, th) = (y[i][l], y[n + i][l], y[2 * n + i][l]);
            let d = (x * x + yy * yy).sqrt();
            if !th.is_finite() {
                return Some(Divergence::non_finite(t, i));
            }
            Divergence::of_distance(t, i, d, runaway)
                .or_else(|| (d == 0.0).then(|| Divergence::reached_target(t, i)))
        })
    }
}

/// Every lane's run and its results, with the batch's queue of runs.
struct Lanes<'a, const L: usize> {
    sims: &'a [&'a Simulation],
    shape: Shape<L>,
    state: State<L>,
    lanes: Vec<Lane>,
    metrics: LaneMetrics<L>,
    queue: std::ops::Range<usize>,
    results: Vec<Option<Result<RunReport, SimError>>>,
}

impl<'a, const L: usize> Batch<'a, L> {
    /// Runs every run of the batch (`None` when cancelled).
    #[inline(always)]
    pub fn run_all(self) -> Option<Vec<Result<RunReport, SimError>>> {
        let sims = self.sims;
        if sims.is_empty() {
            return Some(Vec::new());
        }
        let shape = shape::<L>(sims);
        let (n, e) = (shape.graph.n, shape.graph.src.len());
        let v = || vec![[0.0; L]; 3 * n];
        let mut all = Lanes {
            sims,
            shape,
            state: State {
                y: v(),
                k: [v(), v(), v(), v(), v(), v(), v()],
                y_stage: v(),
                y_new: v(),
                scratch: v(),
                terms: vec![[0.0; L]; e],
                xs: vec![[0.0; L]; n],
                ys: vec![[0.0; L]; n],
                alphahat: vec![[0.0; L]; e],
            },
            lanes: (0..L).map(|_| Lane::empty()).collect(),
            metrics: LaneMetrics::new(n, e),
            queue: 0..sims.len(),
            results: vec![None; sims.len()],
        };
        let mut round = 0u64;
        loop {
            all.refill();
            if all.lanes.iter().all(|l| l.run.is_none()) {
                break;
            }
            if round.is_multiple_of(CANCEL_EVERY) && cancelled(self.cancel) {
                return None;
            }
            round += 1;
            all.step();
            for l in 0..L {
                let lane = &all.lanes[l];
                if lane.run.is_some() && (lane.stop || lane.t >= all.shape.duration) {
                    all.finish(l);
                }
            }
        }
        Some(
            all.results
                .into_iter()
                .map(|r| r.expect("every run ran"))
                .collect(),
        )
    }
}

/// The batch's graph, record times and the target there (every run of a
/// batch shares them), the lanes' blocks still to be filled.
fn shape<const L: usize>(sims: &[&Simulation]) -> Shape<L> {
    let first = sims[0];
    let t = first.problem().topology();
    let n = t.agents();
    let edges = t.edges();
    let cfg = first.config();
    let outputs = output_times(cfg.duration, cfg.output_interval);
    let p0 = outputs
        .iter()
        .map(|&t| {
            let p = first.target().position(t);
            (p.x, p.y)
        })
        .collect();
    let unit = unit_weights(sims);
    let zeros = |m: usize| vec![[0.0; L]; m];
    Shape {
        graph: Graph::of(first),
        outputs,
        p0,
        duration: cfg.duration,
        lambda: [0.0; L],
        gamma: [0.0; L],
        mu: [0.0; L],
        c: [0.0; L],
        rtol: [1.0; L],
        atol: [1.0; L],
        limit2: [f64::INFINITY; L],
        tolerance: [0.0; L],
        r2: zeros(n),
        radii: zeros(n),
        spacing: zeros(edges.len()),
        offset: zeros(edges.len()),
        shift: zeros(edges.len()),
        weight: (!unit).then(|| zeros(edges.len())),
    }
}

/// `new` where `on`, `old` elsewhere, block by block.
#[inline(always)]
fn select_into<const L: usize>(on: &[bool; L], new: &[Block<L>], old: &mut [Block<L>]) {
    let m = mask(on);
    for (o, v) in old.iter_mut().zip(new) {
        per_block();
        *o = blend(&m, v, o);
    }
}

impl<const L: usize> Lanes<'_, L> {
    /// Gives every empty lane the next run of the queue and starts it (the
    /// record at t = 0, the first rates, the first step size); a run that
    /// cannot start, or stops at t = 0, is finished at once and its lane
    /// takes the next.
    #[inline(always)]
    fn refill(&mut self) {
        loop {
            let mut fresh = [false; L];
            for l in 0..L {
                while self.lanes[l].run.is_none() {
                    let Some(r) = self.queue.next() else { break };
                    match self.load(l, r) {
                        Ok(()) => fresh[l] = true,
                        Err(e) => self.results[r] = Some(Err(e)),
                    }
                }
            }
            if !fresh.iter().any(|&f| f) {
                return;
            }
            let t0 = [0.0; L];
            let index = [0usize; L];
            let stopped = self.report(&fresh, &t0, &index, Staged::Current);
            let mut again = false;
            for l in 0..L {
                if stopped[l] {
                    fresh[l] = false;
                    self.finish(l);
                    again |= !self.queue.is_empty();
                }
            }
            self.start(&fresh);
            if !again {
                return;
            }
        }
    }

    /// Lane `l` takes run `r`: its parameters into the lane's blocks, its
    /// start (relative positions, unwrapped angles, the branch offsets of
    /// the fast continuous engine's `Start`) into the state.
    fn load(&mut self, l: usize, r: usize) -> Result<(), SimError> {
        let sim = self.sims[r];
        let law = SoaLaw::new(sim)?;
        let p0 = sim.target().position(0.0);
        let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
        let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
        let (raw, theta) =
            first_readings(&law, &xs, &ys, p0).map_err(|i| SimError::AgentOnTarget {
                agent: i + 1,
                distance: 0.0,
            })?;
        let sh = &mut self.shape;
        let n = sh.graph.n;
        for (k, (&i, &j)) in law.src.iter().zip(&law.dst).enumerate() {
            let diff = theta[j as usize] - theta[i as usize];
            let offset = TWO_PI * ((raw[k] - diff) / TWO_PI).round();
            // The continuous angle error's branch is 0: `d_k + 2 pi 0`.
            let bias = law.spacing[k] + TWO_PI * AngleError::Continuous.branch(0.0, 0.0);
            sh.offset[k][l] = offset;
            sh.shift[k][l] = offset - bias;
            sh.spacing[k][l] = law.spacing[k];
            if let Some(w) = &mut sh.weight {
                w[k][l] = sim.problem().topology().edges()[k].weight;
            }
        }
        for i in 0..n {
            self.state.y[i][l] = xs[i] - p0.x;
            self.state.y[n + i][l] = ys[i] - p0.y;
            self.state.y[2 * n + i][l] = theta[i];
            sh.r2[i][l] = law.r2[i];
            sh.radii[i][l] = sim.problem().formation().radii()[i];
        }
        let cfg = sim.config();
        let (rtol, atol) = match cfg.mode {
            crate::Mode::Continuous { rtol, atol } => (rtol, atol),
            crate::Mode::Sampled { .. } => unreachable!("a continuous batch"),
        };
        let runaway = sim.runaway_distance();
        (sh.lambda[l], sh.gamma[l], sh.mu[l], sh.c[l]) = (law.lambda, law.gamma, law.mu, law.c);
        (sh.rtol[l], sh.atol[l]) = (rtol, atol);
        sh.limit2[l] = runaway_limit2(runaway);
        sh.tolerance[l] = cfg.tolerance;
        self.metrics.reset(l);
        self.lanes[l] = Lane {
            run: Some(r),
            runaway,
            limits: cfg.step_limits(),
            next: sh.outputs.partition_point(|&t| t <= 0.0),
            ..Lane::empty()
        };
        Ok(())
    }

    /// Lane `l`'s run is over: its report into the results, the lane
    /// empty.
    fn finish(&mut self, l: usize) {
        let lane = std::mem::replace(&mut self.lanes[l], Lane::empty());
        let Some(r) = lane.run else { return };
        let sim = self.sims[r];
        let t_end = lane
            .divergence
            .as_ref()
            .map_or(sim.config().duration, |d| d.t);
        self.results[r] = Some(Ok(RunReport {
            robot: None,
            safety: None,
            mode: "continuous",
            engine: "ensemble",
            t_end,
            metrics: self.metrics.finish(l, sim.config().tolerance),
            solver: SolverStats {
                steps: lane.accepted,
                rejected: lane.rejected,
                rhs_evaluations: lane.evaluations,
                switches: 0,
            },
            divergence: lane.divergence,
            stopped_by_observer: false,
            chattering: None,
            events: Vec::new(),
        }));
    }

    /// The first rates and Hairer's first step size (`HINIT`) of the lanes
    /// `fresh`, as the integrator computes them.
    #[inline(always)]
    fn start(&mut self, fresh: &[bool; L]) {
        if !fresh.iter().any(|&f| f) {
            return;
        }
        let (sh, st) = (&self.shape, &mut self.state);
        sh.rhs(&st.y, &mut st.scratch, &mut st.terms);
        select_into(fresh, &st.scratch, &mut st.k[0]);
        let span = sh.duration;
        let dnf = sh.norm(&st.k[0], &st.y, &st.y);
        let dny = sh.norm(&st.y, &st.y, &st.y);
        let mut h = [0.0; L];
        for l in 0..L {
            let h0 = if dnf[l] <= 1e-10 || dny[l] <= 1e-10 {
                1e-6
            } else {
                0.01 * dny[l] / dnf[l]
            };
            h[l] = h0.min(span);
        }
        for c in 0..st.y.len() {
            per_block();
            for l in 0..L {
                st.y_stage[c][l] = st.y[c][l] + h[l] * st.k[0][c][l];
            }
        }
        sh.rhs(&st.y_stage, &mut st.k[1], &mut st.terms);
        for c in 0..st.y.len() {
            per_block();
            for l in 0..L {
                st.scratch[c][l] = st.k[1][c][l] - st.k[0][c][l];
            }
        }
        let dn2 = sh.norm(&st.scratch, &st.y, &st.y);
        for l in 0..L {
            if !fresh[l] {
                continue;
            }
            let der = (dn2[l] / h[l]).max(dnf[l]);
            let h1 = if der <= 1e-15 {
                (h[l] * 1e-3).max(1e-6)
            } else {
                libm::pow(0.01 / der, 0.2)
            };
            let lane = &mut self.lanes[l];
            lane.h = (100.0 * h[l]).min(h1).min(span);
            lane.evaluations += 2;
            lane.fac_old_pow = libm::pow(1e-4, 0.04);
        }
    }
}

/// Which state a record reads: the current one (`y`, at t = 0), or the
/// step's end or dense output (`scratch`).
#[derive(Clone, Copy, PartialEq)]
enum Staged {
    Current,
    Output,
}

impl<const L: usize> Lanes<'_, L> {
    /// The record at `t` of the lanes `mask` (`index`: the record time's
    /// index, for the target): each lane's state checked as the
    /// single-run engine's reporter checks it, then measured; returns the
    /// lanes whose run stopped (its divergence set).
    #[inline(always)]
    fn report(
        &mut self,
        mask: &[bool; L],
        t: &Block<L>,
        index: &[usize; L],
        from: Staged,
    ) -> [bool; L] {
        let (sh, st) = (&self.shape, &mut self.state);
        let y = match from {
            Staged::Current => &st.y,
            Staged::Output => &st.scratch,
        };
        let flagged = sh.scan(y);
        let mut stopped = [false; L];
        let mut rec = *mask;
        for l in 0..L {
            if mask[l] && flagged[l] {
                let lane = &mut self.lanes[l];
                if let Some(d) = sh.verdict(y, l, t[l], lane.runaway) {
                    lane.divergence = Some(d);
                    stopped[l] = true;
                    rec[l] = false;
                }
            }
        }
        if !rec.iter().any(|&r| r) {
            return stopped;
        }
        let n = sh.graph.n;
        let p0x: Block<L> = std::array::from_fn(|l| sh.p0[index[l]].0);
        let p0y: Block<L> = std::array::from_fn(|l| sh.p0[index[l]].1);
        for a in 0..n {
            per_block();
            for l in 0..L {
                st.xs[a][l] = p0x[l] + y[a][l];
                st.ys[a][l] = p0y[l] + y[n + a][l];
            }
        }
        for k in 0..sh.graph.src.len() {
            per_block();
            let (i, j) = (2 * n + sh.graph.src[k], 2 * n + sh.graph.dst[k]);
            for l in 0..L {
                st.alphahat[k][l] = y[j][l] - y[i][l] + sh.offset[k][l];
            }
        }
        let view = LaneState {
            t,
            p0x: &p0x,
            p0y: &p0y,
            xs: &st.xs,
            ys: &st.ys,
            alphahat: &st.alphahat,
        };
        let measures = Measures {
            radii: &sh.radii,
            spacing: &sh.spacing,
            tolerance: &sh.tolerance,
            mode: AngleError::Continuous,
        };
        self.metrics.update(&rec, &view, &measures);
        for l in 0..L {
            if rec[l] {
                self.lanes[l].last_t = t[l];
            }
        }
        stopped
    }
}

impl<const L: usize> Lanes<'_, L> {
    /// One step of every running lane: its size checked against the
    /// budget and the smallest step, the stages, the error norm, the step
    /// accepted or rejected, the state checked at the step's end, the
    /// records in the step, and the step taken.
    #[inline(always)]
    fn step(&mut self) {
        let h = self.before_step();
        if !h.1.iter().any(|&r| r) {
            return;
        }
        let (h, running) = h;
        self.stages(&h);
        let err = self.error_norm(&h);
        let t1 = self.shape.duration;
        for l in 0..L {
            if running[l] {
                self.lanes[l].control(err[l], t1);
            }
        }
        let accepted: [bool; L] = std::array::from_fn(|l| running[l] && self.lanes[l].accept);
        let flagged = self.shape.scan(&self.state.y_new);
        for l in 0..L {
            if accepted[l] && flagged[l] {
                let lane = &mut self.lanes[l];
                if let Some(d) = self
                    .shape
                    .verdict(&self.state.y_new, l, lane.t_new, lane.runaway)
                {
                    lane.divergence = Some(d);
                    lane.stop = true;
                }
            }
        }
        self.records(&accepted, &h);
        self.take_steps(&running, &accepted);
        for l in 0..L {
            if accepted[l] {
                self.lanes[l].take();
            }
        }
    }

    /// The accepted steps taken into the state: `y_new` becomes `y` and
    /// `f(y_new)` the next step's first stage. When every running lane
    /// accepted (nearly always), by swapping the buffers (what the others
    /// hold is then never read); else lane by lane.
    #[inline(always)]
    fn take_steps(&mut self, running: &[bool; L], accepted: &[bool; L]) {
        let st = &mut self.state;
        if (0..L).all(|l| !running[l] || accepted[l]) {
            std::mem::swap(&mut st.y, &mut st.y_new);
            st.k.swap(0, 6);
            return;
        }
        for l in 0..L {
            if accepted[l] && !self.lanes[l].stop {
                for (y, new) in st.y.iter_mut().zip(&st.y_new) {
                    y[l] = new[l];
                }
                let (k0, rest) = st.k.split_at_mut(1);
                for (k, new) in k0[0].iter_mut().zip(&rest[5]) {
                    k[l] = new[l];
                }
            }
        }
    }

    /// Each running lane's step size for this step (0 for the others) and
    /// which lanes run; a lane out of budget or below the smallest step
    /// ends there, as the integrator gives up.
    fn before_step(&mut self) -> (Block<L>, [bool; L]) {
        let t1 = self.shape.duration;
        let mut h = [0.0; L];
        let mut running = [false; L];
        for l in 0..L {
            let lane = &mut self.lanes[l];
            if lane.run.is_none() || lane.stop {
                continue;
            }
            lane.tried += 1;
            let stats = crate::engine::integrator::IntegrationStats {
                accepted: lane.accepted,
                rejected: lane.rejected,
                evaluations: lane.evaluations,
            };
            let gave_up = if lane.tried > lane.limits.max_steps {
                Some(step_budget_error(lane.t, &lane.limits, Some(stats)))
            } else {
                lane.last = lane.t + 1.01 * lane.h >= t1;
                if lane.last {
                    lane.h = t1 - lane.t;
                    None
                } else if lane.h < lane.limits.min_step || !lane.h.is_finite() {
                    Some(min_step_error(lane.t, lane.h, &lane.limits, Some(stats)))
                } else {
                    None
                }
            };
            match gave_up {
                Some(SimError::Integrator { t, reason, .. }) => {
                    lane.divergence = Some(integrator_gave_up(t, &reason, lane.last_t));
                    lane.stop = true;
                }
                Some(_) => unreachable!("the integrator's errors"),
                None => {
                    h[l] = lane.h;
                    running[l] = true;
                }
            }
        }
        (h, running)
    }

    /// The six stages of a step of size `h` per lane from `y` (`k[0]` is
    /// `f(y)`): the 5th-order solution into `y_new`, `f(y_new)` into
    /// `k[6]` (the integrator's `stages`).
    #[inline(always)]
    fn stages(&mut self, h: &Block<L>) {
        let (sh, st) = (&self.shape, &mut self.state);
        let State {
            y,
            k,
            y_stage,
            y_new,
            terms: terms_buf,
            ..
        } = st;
        // One loop over the stages (the right-hand side inlined once).
        for s in 1..=6 {
            let (done, next) = k.split_at_mut(s);
            let out = if s < 6 { &mut *y_stage } else { &mut *y_new };
            stage(s, out, y, h, done);
            sh.rhs(out, &mut next[0], terms_buf);
        }
    }

    /// Each lane's error norm of the step just staged: `h sum_j e_j k_j`
    /// scaled by `atol + rtol max(|y|, |y_new|)` (the integrator's fused
    /// step end, in its order).
    #[inline(always)]
    fn error_norm(&self, h: &Block<L>) -> Block<L> {
        let (sh, st) = (&self.shape, &self.state);
        // Slices and parameters in locals (see `Shape::rhs`).
        let [k0, _, k2, k3, k4, k5, k6] = &st.k;
        let (k0, k2, k3, k4, k5, k6) = (&k0[..], &k2[..], &k3[..], &k4[..], &k5[..], &k6[..]);
        let (ys, yns) = (&st.y[..], &st.y_new[..]);
        let (atol, rtol, n) = (sh.atol, sh.rtol, sh.graph.n);
        let mut acc = [[0.0; L]; NORM_LANES];
        for c in 0..ys.len() {
            per_block();
            let m = (c % n) % NORM_LANES;
            let (y, yn): (Block<L>, Block<L>) = (ys[c], yns[c]);
            let (k0, k2, k3, k4, k5, k6) = (k0[c], k2[c], k3[c], k4[c], k5[c], k6[c]);
            let mut sum = acc[m];
            for l in 0..L {
                let mut e = E1 * k0[l];
                e += E3 * k2[l];
                e += E4 * k3[l];
                e += E5 * k4[l];
                e += E6 * k5[l];
                e += E7 * k6[l];
                let sk = atol[l] + rtol[l] * y[l].abs().max(yn[l].abs());
                let q = h[l] * e / sk;
                sum[l] += q * q;
            }
            acc[m] = sum;
        }
        norm_of(&acc, (3 * sh.graph.n) as f64)
    }

    /// The records that fall in the accepted steps (`accepted`, sizes
    /// `h`), in time order per lane: the step's end itself, or its dense
    /// output; a lane whose record finds its run stopped records no more.
    #[inline(always)]
    fn records(&mut self, accepted: &[bool; L], h: &Block<L>) {
        let mut open = *accepted;
        loop {
            let mut due = [false; L];
            let mut to = [0.0; L];
            let mut index = [0usize; L];
            for l in 0..L {
                let lane = &self.lanes[l];
                let outputs = &self.shape.outputs;
                if open[l] && lane.next < outputs.len() && outputs[lane.next] <= lane.t_new {
                    due[l] = true;
                    to[l] = outputs[lane.next];
                    index[l] = lane.next;
                }
            }
            if !due.iter().any(|&d| d) {
                return;
            }
            self.output_state(&due, &to, h);
            let stopped = self.report(&due, &to, &index, Staged::Output);
            for l in 0..L {
                if due[l] {
                    self.lanes[l].next += 1;
                }
                if stopped[l] {
                    self.lanes[l].stop = true;
                    open[l] = false;
                }
            }
        }
    }

    /// The state at `to` of the lanes `due` into `scratch`: the step's end
    /// where `to` is it, else the step's dense output (Shampine's, as the
    /// integrator's `CONTD5` coefficients and their evaluation).
    #[inline(always)]
    fn output_state(&mut self, due: &[bool; L], to: &Block<L>, h: &Block<L>) {
        let mut theta = [0.0; L];
        let mut at_end = [false; L];
        for l in 0..L {
            let lane = &self.lanes[l];
            at_end[l] = to[l] == lane.t_new;
            theta[l] = if due[l] {
                ((to[l] - lane.t) / h[l]).clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
        let st = &mut self.state;
        let [k0, _, k2, k3, k4, k5, k6] = &st.k;
        dense(
            &mut st.scratch,
            &st.y,
            &st.y_new,
            [k0, k2, k3, k4, k5, k6],
            h,
            &theta,
        );
        // The step's end itself where the record is there (rare but for
        // the last record: a branch per lane, kept out of the loop above).
        for l in 0..L {
            if due[l] && at_end[l] {
                for (out, end) in st.scratch.iter_mut().zip(&st.y_new) {
                    out[l] = end[l];
                }
            }
        }
    }
}

/// The dense output at `theta` (per lane) of the step from `y` to `y_new`
/// of size `h` with the stages `k = [k0, k2, k3, k4, k5, k6]` into `out`:
/// Shampine's, as the integrator's `CONTD5` coefficients and their
/// evaluation. The slices are arguments (so LLVM knows `out` apart), each
/// block loaded whole and the result stored whole.
#[inline(always)]
fn dense<const L: usize>(
    out: &mut [Block<L>],
    y: &[Block<L>],
    y_new: &[Block<L>],
    k: [&[Block<L>]; 6],
    h: &Block<L>,
    theta: &Block<L>,
) {
    let [k0, k2, k3, k4, k5, k6] = k;
    for c in 0..out.len() {
        per_block();
        let (y, yn): (Block<L>, Block<L>) = (y[c], y_new[c]);
        let (k0, k2, k3, k4, k5, k6) = (k0[c], k2[c], k3[c], k4[c], k5[c], k6[c]);
        let mut r = [0.0; L];
        for l in 0..L {
            let ydiff = yn[l] - y[l];
            let bspl = h[l] * k0[l] - ydiff;
            let c3 = ydiff - h[l] * k6[l] - bspl;
            let mut d = D1 * k0[l];
            d += D3 * k2[l];
            d += D4 * k3[l];
            d += D5 * k4[l];
            d += D6 * k5[l];
            d += D7 * k6[l];
            let c4 = h[l] * d;
            let (s, s1) = (theta[l], 1.0 - theta[l]);
            r[l] = y[l] + s * (ydiff + s1 * (bspl + s * (c3 + s1 * c4)));
        }
        out[c] = r;
    }
}

impl Lane {
    /// The integrator's verdict on the step just staged with error norm
    /// `err` (Hairer's control with Lund's stabilisation, beta = 0.04): a
    /// rejected step shrinks `h`; an accepted one sets its end `t_new` and
    /// the next size `h_new`.
    fn control(&mut self, err: f64, t1: f64) {
        self.evaluations += 6;
        self.accept = false;
        if !err.is_finite() {
            self.rejected += 1;
            self.last_rejected = true;
            self.h *= 0.2;
            return;
        }
        let fac11 = libm::pow(err, 0.17);
        let fac = (fac11 / self.fac_old_pow / 0.9).clamp(0.1, 5.0);
        self.h_new = self.h / fac;
        if err > 1.0 {
            self.rejected += 1;
            self.last_rejected = true;
            self.h /= (fac11 / 0.9).min(5.0);
            return;
        }
        self.fac_old_pow = libm::pow(err.max(1e-4), 0.04);
        self.accepted += 1;
        self.accept = true;
        self.t_new = if self.last { t1 } else { self.t + self.h };
    }

    /// The accepted step taken: its end the new time, the next size.
    fn take(&mut self) {
        self.t = self.t_new;
        if self.stop {
            return;
        }
        self.h = if self.last_rejected {
            self.h_new.min(self.h)
        } else {
            self.h_new
        };
        self.last_rejected = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fast::continuous::bad_agent;
    use crate::engine::fast::sampled::tests::problem;
    use rand::{RngExt, SeedableRng};

    /// The lanes' check of a state against the single-run engine's
    /// (`bad_agent`): the same verdict per lane (the first bad agent, the
    /// same reason) for states with agents beyond the runaway distance, a
    /// hair within it, on the target, non-finite positions or angles, and
    /// none; the scan flags every lane the verdict finds bad.
    #[test]
    fn the_lanes_check_is_the_single_runs() {
        const L: usize = 8;
        let sims: Vec<Simulation> = (0..L as u64).map(|s| problem(6, false, 0.5, s)).collect();
        let refs: Vec<&Simulation> = sims.iter().collect();
        let mut sh = shape::<L>(&refs);
        let n = sh.graph.n;
        let runaway = 10.0;
        sh.limit2 = [runaway_limit2(runaway); L];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let mut bad = 0;
        for _ in 0..400 {
            let mut y = vec![[0.0; L]; 3 * n];
            for c in y.iter_mut() {
                for v in c.iter_mut() {
                    *v = rng.random_range(-5.0..5.0);
                }
            }
            for l in 0..L {
                let i = rng.random_range(0..n);
                match rng.random_range(0..7) {
                    0 => y[i][l] = 20.0,
                    1 => (y[i][l], y[n + i][l]) = (runaway, 0.0),
                    2 => (y[i][l], y[n + i][l]) = (0.0, 0.0),
                    3 => y[n + i][l] = f64::NAN,
                    4 => y[2 * n + i][l] = f64::INFINITY,
                    5 => y[i][l] = runaway * (1.0 - 1e-15),
                    _ => {}
                }
            }
            let flagged = sh.scan(&y);
            for l in 0..L {
                // The lane's state in the single-run layout, unpadded.
                let flat: Vec<f64> = y.iter().map(|b| b[l]).collect();
                let want = bad_agent(0.5, &flat, n, n, runaway, None);
                let got = sh.verdict(&y, l, 0.5, runaway);
                assert_eq!(got, want, "lane {l}");
                assert!(want.is_none() || flagged[l], "lane {l} not flagged");
                bad += usize::from(want.is_some());
            }
        }
        assert!(bad > 1000, "{bad} bad states");
    }
}
