//! The sampled law's ensemble: up to `L` runs of one shape, one per lane,
//! sample after sample in lockstep.
//!
//! The loop is the single-run fast engine's (`fast::sampled`, the path of
//! a small run: readings tracked from the last ones), with a lane's
//! bookkeeping in the same order: on the target at the sample (stop, no
//! record), the evaluation counted, the record, the hold taken, the
//! runaway test on the new positions. A lane whose run has stopped keeps
//! computing (its positions are no longer moved, its flags are ignored)
//! until every lane has stopped.

// The lane loops index several blocks at once; index loops read like the
// formulas.
#![allow(clippy::needless_range_loop)]
use super::metrics::{LaneMetrics, LaneState, Measures};
use super::{Graph, cancelled, per_block, unit_weights};
use crate::engine::fast::lanes::{
    LawGains, command_lanes, edge_lanes, factors, hold_lanes, keep_unless_live, one_edge_factors,
    readings_lanes,
};
use crate::engine::fast::runaway_limit2;
use crate::engine::fast::sampled::{Clock, TRACK_BY_LAST_MAX};
use crate::engine::simd::{Block, MAX_BLOCK};
use crate::engine::{Divergence, RunReport, Simulation, SolverStats};
use crate::error::SimError;
use crate::variants::AngleError;
use formctl_core::Vec2;
use std::sync::atomic::AtomicBool;

// Every run the ensemble takes tracks its readings from the last ones, as
// a small single run does (the single-run engine's choice, whatever its
// block width).
const _: () = assert!(
    (super::MAX_AGENTS * (super::MAX_AGENTS - 1)).div_ceil(MAX_BLOCK) * MAX_BLOCK
        <= TRACK_BY_LAST_MAX
);

/// Samples between two looks at the cancel flag.
const CANCEL_EVERY: u64 = 64;

/// A batch of at most `L` sampled runs that fit together (see
/// [`super::fits`]).
pub(super) struct Batch<'a, const L: usize> {
    sims: &'a [&'a Simulation],
    cancel: Option<&'a AtomicBool>,
}

impl<'a, const L: usize> Batch<'a, L> {
    pub fn new(sims: &'a [&'a Simulation], cancel: Option<&'a AtomicBool>) -> Self {
        assert!(!sims.is_empty() && sims.len() <= L, "1 to L runs");
        Batch { sims, cancel }
    }
}

/// What every lane shares, and each lane's parameters as blocks.
struct Shape<const L: usize> {
    graph: Graph,
    mode: AngleError,
    lambda: Block<L>,
    gamma: Block<L>,
    mu: Block<L>,
    c: Block<L>,
    max_speed: Block<L>,
    limited: bool,
    /// `R_i^2` (or the compensated `Rtilde_i^2`) and `R_i`, per agent.
    r2: Vec<Block<L>>,
    radii: Vec<Block<L>>,
    /// `d_k` and (unless every weight of every lane is 1) `a_k`, per edge.
    spacing: Vec<Block<L>>,
    weight: Option<Vec<Block<L>>>,
    limit2: Block<L>,
    tolerance: Block<L>,
}

impl<const L: usize> Shape<L> {
    #[inline(always)]
    fn gains(&self) -> LawGains<&Block<L>> {
        LawGains {
            lambda: &self.lambda,
            gamma: &self.gamma,
            mu: &self.mu,
            max_speed: &self.max_speed,
            limited: self.limited,
        }
    }
}

/// A lane's run: its clock and what it has done so far.
struct Lane<'a> {
    sim: &'a Simulation,
    clock: Clock,
    record_every: u64,
    /// Samples until the next record (0: this one), counted down rather
    /// than a division per lane and sample.
    until_record: u64,
    runaway: f64,
    /// Still running.
    live: bool,
    t_end: f64,
    stats: SolverStats,
    divergence: Option<Divergence>,
    /// The target at the end of the last hold (`Clock::sample`).
    cached: Option<(u64, Vec2)>,
    /// Set instead of a report when the run could not start.
    refused: Option<SimError>,
    /// Whether the lane before has the same target and clock (its samples
    /// are then this lane's too).
    as_before: bool,
    /// Whether the lane holds one of the batch's runs (not a copy of the
    /// last one, filling the lanes).
    real: bool,
}

/// The lanes' state: positions at the sample and after the hold, and per
/// edge the tracked `alphahat`, the last reading and the edge term.
struct State<const L: usize> {
    xs: Vec<Block<L>>,
    ys: Vec<Block<L>>,
    xs_next: Vec<Block<L>>,
    ys_next: Vec<Block<L>>,
    ahat: Vec<Block<L>>,
    last: Vec<Block<L>>,
    terms: Vec<Block<L>>,
}

/// One sample of every lane: its time, the target there and its
/// velocity, the hold that follows (its length and the target at its
/// end), and which lanes take a hold.
struct Sample<const L: usize> {
    t: Block<L>,
    p0x: Block<L>,
    p0y: Block<L>,
    v0x: Block<L>,
    v0y: Block<L>,
    dt: Block<L>,
    pnx: Block<L>,
    pny: Block<L>,
    hold: [bool; L],
}

/// `f(sim)` of every lane as a block (lanes past the batch repeat its last
/// run).
fn block<const L: usize>(sims: &[&Simulation], f: impl Fn(&Simulation) -> f64) -> Block<L> {
    std::array::from_fn(|l| f(sims[l.min(sims.len() - 1)]))
}

/// `f(sim, i)` for `i < count`, a block over the lanes per index.
fn blocks<const L: usize>(
    sims: &[&Simulation],
    count: usize,
    f: impl Fn(&Simulation, usize) -> f64,
) -> Vec<Block<L>> {
    (0..count).map(|i| block(sims, |s| f(s, i))).collect()
}

impl<'a, const L: usize> Batch<'a, L> {
    /// Runs every lane to its end (`None` when cancelled).
    #[inline(always)]
    pub fn run_all(self) -> Option<Vec<Result<RunReport, SimError>>> {
        let (shape, lanes) = setup::<L>(self.sims);
        let state = State::start(&shape, self.sims);
        run_lanes(&shape, lanes, state, self.cancel)
    }
}

impl<const L: usize> State<L> {
    /// The lanes' initial positions, the rest zero.
    fn start(shape: &Shape<L>, sims: &[&Simulation]) -> Self {
        let (n, e) = (shape.graph.n, shape.graph.src.len());
        State {
            xs: blocks(sims, n, |s, i| s.initial()[i].x),
            ys: blocks(sims, n, |s, i| s.initial()[i].y),
            xs_next: vec![[0.0; L]; n],
            ys_next: vec![[0.0; L]; n],
            ahat: vec![[0.0; L]; e],
            last: vec![[0.0; L]; e],
            terms: if shape.graph.one_edge_each {
                Vec::new()
            } else {
                vec![[0.0; L]; e]
            },
        }
    }
}

/// Every lane from `state` to its end (`None` when cancelled): the
/// single-run loop, lane by lane in lockstep.
#[inline(always)]
fn run_lanes<const L: usize>(
    shape: &Shape<L>,
    mut lanes: Vec<Lane<'_>>,
    mut state: State<L>,
    cancel: Option<&AtomicBool>,
) -> Option<Vec<Result<RunReport, SimError>>> {
    let runs = lanes.iter().filter(|l| l.real).count();
    let mut metrics = LaneMetrics::<L>::new(shape.graph.n, shape.graph.src.len());
    let mut k = 0u64;
    while lanes.iter().any(|l| l.live) {
        if k.is_multiple_of(CANCEL_EVERY) && cancelled(cancel) {
            return None;
        }
        let sample = sample_lanes(&mut lanes, k);
        let (on_target, far) = state.step(shape, k == 0, &sample);
        let mut rec = [false; L];
        for (l, lane) in lanes.iter_mut().enumerate() {
            rec[l] = lane.live && lane.after_step(k, on_target[l], &state, &sample, l);
        }
        if rec.iter().any(|&r| r) {
            let view = LaneState {
                t: &sample.t,
                p0x: &sample.p0x,
                p0y: &sample.p0y,
                xs: &state.xs,
                ys: &state.ys,
                alphahat: &state.ahat,
            };
            let measures = Measures {
                radii: &shape.radii,
                spacing: &shape.spacing,
                tolerance: &shape.tolerance,
                mode: shape.mode,
            };
            metrics.update(&rec, &view, &measures);
        }
        std::mem::swap(&mut state.xs, &mut state.xs_next);
        std::mem::swap(&mut state.ys, &mut state.ys_next);
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.live {
                lane.after_hold(k, far[l], &state, &sample, l);
            }
        }
        k += 1;
    }
    Some(
        lanes
            .into_iter()
            .take(runs)
            .enumerate()
            .map(|(l, lane)| lane.report(&metrics, l))
            .collect(),
    )
}

/// The shape and each lane's run, as the single-run engine sets them up
/// (a run whose `R_i^2` cannot be formed is refused, as there).
fn setup<'a, const L: usize>(sims: &[&'a Simulation]) -> (Shape<L>, Vec<Lane<'a>>) {
    let first = sims[0];
    let p = first.problem();
    let t = p.topology();
    let n = t.agents();
    let edges = t.edges();
    let r2s: Vec<Result<Vec<f64>, SimError>> = sims
        .iter()
        .map(|s| {
            s.variants()
                .law
                .radii_squared(s.problem(), &s.config().mode)
        })
        .collect();
    let r2_of = |l: usize, i: usize| r2s[l].as_ref().map_or(1.0, |r| r[i]);
    let unit = unit_weights(sims);
    let law = |s: &Simulation| s.variants().law;
    let shape = Shape {
        graph: Graph::of(first),
        mode: law(first).angle_error,
        lambda: block(sims, |s| s.problem().gains().lambda()),
        gamma: block(sims, |s| s.problem().gains().gamma()),
        mu: block(sims, |s| s.problem().gains().mu()),
        c: block(sims, |s| s.problem().gains().c()),
        max_speed: block(sims, |s| law(s).max_speed.unwrap_or(f64::INFINITY)),
        limited: sims.iter().any(|s| law(s).max_speed.is_some()),
        r2: (0..n)
            .map(|i| std::array::from_fn(|l| r2_of(l.min(sims.len() - 1), i)))
            .collect(),
        radii: blocks(sims, n, |s, i| s.problem().formation().radii()[i]),
        spacing: blocks(sims, edges.len(), |s, k| {
            s.problem().formation().spacing()[k]
        }),
        weight: (!unit).then(|| {
            blocks(sims, edges.len(), |s, k| {
                s.problem().topology().edges()[k].weight
            })
        }),
        limit2: block(sims, |s| runaway_limit2(s.runaway_distance())),
        tolerance: block(sims, |s| s.config().tolerance),
    };
    let lanes = (0..L)
        .map(|l| {
            let m = l.min(sims.len() - 1);
            let sim = sims[m];
            let cfg = sim.config();
            let h = cfg.mode.period().unwrap_or(f64::NAN);
            let refused = r2s[m].as_ref().err().cloned();
            Lane {
                sim,
                clock: Clock::new(h, cfg.duration),
                record_every: cfg.record_every(),
                until_record: 0,
                runaway: sim.runaway_distance(),
                live: l < sims.len() && refused.is_none(),
                t_end: 0.0,
                stats: SolverStats::default(),
                divergence: None,
                cached: None,
                refused,
                as_before: false,
                real: l < sims.len(),
            }
        })
        .collect::<Vec<_>>();
    let mut lanes = lanes;
    for l in 1..L {
        let (a, b) = (&lanes[l - 1], &lanes[l]);
        lanes[l].as_before = a.clock == b.clock && a.sim.target() == b.sim.target();
    }
    (shape, lanes)
}

/// Sample `k` of every lane (a lane past its last sample, or stopped,
/// repeats its last one: it takes no hold). The target is evaluated once
/// for the lanes that share a run's target and clock (the previous lane's
/// sample is copied).
fn sample_lanes<const L: usize>(lanes: &mut [Lane<'_>], k: u64) -> Sample<L> {
    if lanes[1..].iter().all(|l| l.as_before) {
        return sample_shared(lanes, k);
    }
    let mut s = Sample {
        t: [0.0; L],
        p0x: [0.0; L],
        p0y: [0.0; L],
        v0x: [0.0; L],
        v0y: [0.0; L],
        dt: [0.0; L],
        pnx: [0.0; L],
        pny: [0.0; L],
        hold: [false; L],
    };
    let mut prev_hold: Option<(f64, Vec2)> = None;
    for l in 0..L {
        let lane = &lanes[l];
        let kl = k.min(lane.clock.last_k);
        let (t, p0, v0, hold) = if lane.as_before {
            let m = l - 1;
            let (p0, v0) = (Vec2::new(s.p0x[m], s.p0y[m]), Vec2::new(s.v0x[m], s.v0y[m]));
            (s.t[m], p0, v0, prev_hold)
        } else {
            lane.clock.sample(lane.sim, kl, lane.cached)
        };
        (s.t[l], s.p0x[l], s.p0y[l], s.v0x[l], s.v0y[l]) = (t, p0.x, p0.y, v0.x, v0.y);
        if let Some((dt, p_next)) = hold {
            (s.dt[l], s.pnx[l], s.pny[l]) = (dt, p_next.x, p_next.y);
        }
        s.hold[l] = lane.live && k < lane.clock.last_k && hold.is_some();
        lanes[l].cached = hold.map(|(dt, p)| ((t + dt).to_bits(), p));
        prev_hold = hold;
    }
    s
}

/// [`sample_lanes`] when every lane has the first one's target and
/// clock (a grid point's seeds): the target evaluated once.
fn sample_shared<const L: usize>(lanes: &mut [Lane<'_>], k: u64) -> Sample<L> {
    let lane = &lanes[0];
    let (t, p0, v0, hold) = lane
        .clock
        .sample(lane.sim, k.min(lane.clock.last_k), lane.cached);
    let (dt, p_next) = hold.unwrap_or((0.0, Vec2::ZERO));
    let takes = hold.is_some() && k < lane.clock.last_k;
    let hold_mask = std::array::from_fn(|l| takes && lanes[l].live);
    lanes[0].cached = hold.map(|(dt, p)| ((t + dt).to_bits(), p));
    Sample {
        t: [t; L],
        p0x: [p0.x; L],
        p0y: [p0.y; L],
        v0x: [v0.x; L],
        v0y: [v0.y; L],
        dt: [dt; L],
        pnx: [p_next.x; L],
        pny: [p_next.y; L],
        hold: hold_mask,
    }
}

impl<const L: usize> State<L> {
    /// Sample `sample` of every lane: the edges' readings and terms, the
    /// held commands and the hold into the next positions (for the lanes
    /// that take one). Returns per lane whether an agent is on the target
    /// and whether one may have run away.
    #[inline(always)]
    fn step(&mut self, shape: &Shape<L>, first: bool, s: &Sample<L>) -> ([bool; L], [bool; L]) {
        let mut on_target = [false; L];
        let mut far = [false; L];
        let p0 = (&s.p0x, &s.p0y);
        if shape.graph.one_edge_each {
            for a in 0..shape.graph.n {
                per_block();
                let j = shape.graph.dst[a];
                let (rx, ry, cross, dot) =
                    readings_lanes(p0, &self.xs[a], &self.ys[a], &self.xs[j], &self.ys[j]);
                let t = self.edge(shape, a, first, &cross, &dot);
                let f = one_edge_factors(&shape.c, &shape.mu, &t);
                self.agent(shape, a, s, &rx, &ry, &f, &mut on_target, &mut far);
            }
            return (on_target, far);
        }
        for k in 0..shape.graph.src.len() {
            per_block();
            let (i, j) = (shape.graph.src[k], shape.graph.dst[k]);
            let (_, _, cross, dot) =
                readings_lanes(p0, &self.xs[i], &self.ys[i], &self.xs[j], &self.ys[j]);
            self.terms[k] = self.edge(shape, k, first, &cross, &dot);
        }
        for a in 0..shape.graph.n {
            per_block();
            let mut sum = [0.0; L];
            for t in &self.terms[shape.graph.offsets[a]..shape.graph.offsets[a + 1]] {
                for l in 0..L {
                    sum[l] += t[l];
                }
            }
            let f = factors(&shape.c, &shape.mu, &sum);
            let (mut rx, mut ry) = ([0.0; L], [0.0; L]);
            for l in 0..L {
                rx[l] = self.xs[a][l] - s.p0x[l];
                ry[l] = self.ys[a][l] - s.p0y[l];
            }
            self.agent(shape, a, s, &rx, &ry, &f, &mut on_target, &mut far);
        }
        (on_target, far)
    }

    /// Edge `k`'s tracked `alphahat` and last reading from its readings
    /// `(cross, dot)`; returns its term `a_k tanh(e_k)`.
    #[inline(always)]
    fn edge(
        &mut self,
        shape: &Shape<L>,
        k: usize,
        first: bool,
        cross: &Block<L>,
        dot: &Block<L>,
    ) -> Block<L> {
        let (prev, last) = (self.ahat[k], self.last[k]);
        let (raw, cont, t) = edge_lanes(
            shape.mode,
            cross,
            dot,
            (!first).then_some(&prev),
            (!first).then_some(&last),
            &shape.spacing[k],
            shape.weight.as_ref().map(|w| &w[k]),
        );
        self.ahat[k] = cont;
        self.last[k] = raw;
        t
    }

    /// Agent `a`'s held command from its `f_a` and the hold of the lanes
    /// that take one; its flags into `on_target` and `far`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn agent(
        &mut self,
        shape: &Shape<L>,
        a: usize,
        s: &Sample<L>,
        rx: &Block<L>,
        ry: &Block<L>,
        f: &Block<L>,
        on_target: &mut [bool; L],
        far: &mut [bool; L],
    ) {
        let (ux, uy, zero) =
            command_lanes(&shape.gains(), &shape.r2[a], rx, ry, f, (&s.v0x, &s.v0y));
        let (x, y) = (&self.xs[a], &self.ys[a]);
        let (nx, ny, away) = hold_lanes(&s.dt, (&s.pnx, &s.pny), &shape.limit2, x, y, &ux, &uy);
        self.xs_next[a] = keep_unless_live(&nx, x, &s.hold);
        self.ys_next[a] = keep_unless_live(&ny, y, &s.hold);
        for l in 0..L {
            on_target[l] |= zero[l];
            far[l] |= away[l];
        }
    }
}

impl Lane<'_> {
    /// The lane's bookkeeping after sample `k`'s pass, before the hold is
    /// taken (the single-run loop's order): stopped when an agent is on
    /// the target, else the evaluation counted; returns whether the sample
    /// is recorded.
    #[inline(always)]
    fn after_step<const L: usize>(
        &mut self,
        k: u64,
        on_target: bool,
        state: &State<L>,
        s: &Sample<L>,
        l: usize,
    ) -> bool {
        self.t_end = s.t[l];
        if on_target {
            let agent = (0..state.xs.len())
                .find(|&i| {
                    let (dx, dy) = (state.xs[i][l] - s.p0x[l], state.ys[i][l] - s.p0y[l]);
                    dx * dx + dy * dy == 0.0
                })
                .unwrap_or(0);
            self.divergence = Some(Divergence {
                t: s.t[l],
                agent: Some(agent + 1),
                reason: "landed on the target (its local frame is undefined)".into(),
            });
            self.live = false;
            return false;
        }
        self.stats.rhs_evaluations += 1;
        // `k % record_every == 0`, counted down.
        let every = self.until_record == 0;
        self.until_record = if every {
            self.record_every - 1
        } else {
            self.until_record - 1
        };
        every || k == self.clock.last_k
    }

    /// After the hold (the state holds the new positions): the run ends at
    /// its last sample, or when an agent ran away.
    #[inline(always)]
    fn after_hold<const L: usize>(
        &mut self,
        k: u64,
        far: bool,
        state: &State<L>,
        s: &Sample<L>,
        l: usize,
    ) {
        if k >= self.clock.last_k {
            self.live = false;
            return;
        }
        self.stats.steps += 1;
        if far {
            let (t, p_next) = (s.t[l] + s.dt[l], Vec2::new(s.pnx[l], s.pny[l]));
            self.divergence = (0..state.xs.len()).find_map(|i| {
                let d = (Vec2::new(state.xs[i][l], state.ys[i][l]) - p_next).norm();
                Divergence::of_distance(t, i, d, self.runaway)
            });
        }
        if let Some(d) = &self.divergence {
            self.t_end = d.t;
            self.live = false;
        }
    }

    fn report<const L: usize>(
        self,
        metrics: &LaneMetrics<L>,
        l: usize,
    ) -> Result<RunReport, SimError> {
        if let Some(e) = self.refused {
            return Err(e);
        }
        Ok(RunReport {
            robot: None,
            safety: None,
            mode: "sampled",
            engine: "ensemble",
            t_end: self.t_end,
            metrics: metrics.finish(l, self.sim.config().tolerance),
            solver: self.stats,
            divergence: self.divergence,
            stopped_by_observer: false,
            chattering: None,
            events: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fast::sampled::tests::problem;
    use crate::engine::{EngineKind, NoObserver};

    /// A lane with an agent on the target at its sample stops there, as
    /// the single-run loop stops: "landed on the target", that agent, that
    /// time, the sample neither counted nor recorded; the lanes beside it
    /// run on to the single runs' bits.
    #[test]
    fn a_lane_on_the_target_stops_alone() {
        let sims: Vec<Simulation> = (0..3).map(|s| problem(5, false, 0.3, 20 + s)).collect();
        let refs: Vec<&Simulation> = sims.iter().collect();
        let (shape, lanes) = setup::<8>(&refs);
        let mut state = State::start(&shape, &refs);
        // Lane 1's agent 3 put on the target's start (no simulation can
        // start so: this is the state a run could reach).
        let p0 = sims[1].target().position(0.0);
        (state.xs[2][1], state.ys[2][1]) = (p0.x, p0.y);
        let reports = run_lanes(&shape, lanes, state, None).unwrap();
        let stopped = reports[1].as_ref().unwrap();
        let d = stopped.divergence.as_ref().expect("stopped");
        assert_eq!((d.t, d.agent), (0.0, Some(3)));
        assert_eq!(
            d.reason,
            "landed on the target (its local frame is undefined)"
        );
        assert_eq!((stopped.t_end, stopped.metrics.records), (0.0, 0));
        assert_eq!(stopped.solver, SolverStats::default());
        for l in [0, 2] {
            let mut alone = sims[l].run_on(EngineKind::Fast, &mut NoObserver).unwrap();
            alone.engine = "ensemble";
            assert_eq!(
                format!("{:?}", reports[l].as_ref().unwrap()),
                format!("{alone:?}"),
                "lane {l}"
            );
        }
    }
}
