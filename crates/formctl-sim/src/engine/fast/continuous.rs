//! The fast continuous-time engine.
//!
//! State `y = [rx_1..rx_N, ry_1..ry_N, theta_1..theta_N]`: each agent's
//! position relative to the target and its unwrapped angle around it,
//! each component padded with zeros to whole blocks of [`LANES`] for an
//! integrator that keeps the padding out of its error norm
//! ([`Integrator::honours_norm_dimension`]; the padding's rates are zero,
//! so it stays zero): every block is then loaded and stored whole, which
//! the seven agents of the paper left to element loops (the baseline's
//! N = 7, pinned: 105 -> 91 µs, 88 -> 76 ns per evaluation; the paper's
//! run 2.0 -> 1.76 ms). The
//! feed-forward term makes the relative motion the static law exactly, so
//!
//! ```text
//! r_i'     = lambda f_i (gamma (R_i^2 - |r_i|^2) r_i + mu r_i^perp)
//! theta_i' = lambda mu f_i
//! f_i      = c + mu sum_k a_k tanh(theta_j - theta_i + 2 pi n_k - d_k - 2 pi m_k)
//! ```
//!
//! (`n_k` fixed at `t = 0` so that `alphahat_k(0)` is the local reading in
//! `[0, 2pi)`; `m_k` the held branch of the angle-error mode, see
//! [`crate::engine::switching`]). With a speed limit the absolute velocity
//! `u_i = r_i' + v_0` is clipped and `theta_i' = (r_i x (u_i - v_0)) /
//! |r_i|^2`. Positions are `p_0(t) + r_i` at the recorded instants.

use super::lanes::relative_rates;
use super::{
    PARALLEL_MIN, SoaLaw, chunks, edge_terms, first_readings, gather, load, neighbours,
    on_team_from_parallel_min, runaway_limit2, split_agents, split_edges, store,
};
use crate::engine::continuous::{Diverges, integrate_piecewise};
use crate::engine::integrator::{Dense, Integrator, OdeSystem, StepSink, StepVerdict};
use crate::engine::metrics::MetricsTracker;
use crate::engine::simd::{Kernel, LANES, Lanes, SimdLevel};
use crate::engine::switching::{EdgeAngles, Switching};
use crate::engine::team;

/// Formations up to which the law's evaluations (and the integrator's
/// combinations) run on AVX2 rather than AVX-512 ([`SimdLevel::for_len`]):
/// one block of [`LANES`]. Measured, interleaved runs pinned to one core,
/// AVX-512 -> AVX2: the baseline's N = 7 125-135 -> 107-113 µs, the
/// paper's run 2.37-2.39 -> 2.04-2.18 ms; from N = 12 to 32 within the
/// noise, N = 64 faster on AVX-512 (543-574 against 582-621 µs).
const LATENCY_BOUND_MAX: usize = LANES;
use crate::engine::{
    Divergence, Observer, RunReport, Simulation, SolverStats, StateView, output_times,
};
use crate::error::SimError;
use crate::target::Target;
use formctl_core::{TWO_PI, Vec2};
use std::cell::RefCell;
use std::ops::ControlFlow;

/// The rates of the agents `a0..a1`; `PADDED`: the state's components
/// are padded to whole blocks (see the module notes), so blocks are loaded
/// and stored whole, the padding lanes' rates zero. (A parameter, not a
/// field: the unpadded kernel is then compiled as if the padded one did
/// not exist, which a run-time flag in the loads cost 20% at N = 16.)
struct Rates<'a, const PADDED: bool> {
    law: &'a SoaLaw<'a>,
    rx: &'a [f64],
    ry: &'a [f64],
    theta: &'a [f64],
    /// `2 pi n_k - d_k - 2 pi m_k` per edge.
    shift: &'a [f64],
    /// The target's velocity (only read with a speed limit).
    v0: (f64, f64),
    a0: usize,
    a1: usize,
    terms: &'a mut [f64],
    drx: &'a mut [f64],
    dry: &'a mut [f64],
    dth: &'a mut [f64],
}

impl<const PADDED: bool> Rates<'_, PADDED> {
    /// The rates of one block of agents `a..a + width` from their `f_i`.
    #[inline(always)]
    fn agents(&mut self, a: usize, width: usize, f: &Lanes) {
        let law = self.law;
        let whole = self.whole(width);
        let rx: Lanes = load(self.rx, a, whole);
        let ry: Lanes = load(self.ry, a, whole);
        let r2: Lanes = load(&law.r2, a, whole);
        let (mut vx, mut vy, mut vt) = relative_rates(&law.gains(), &r2, &rx, &ry, f);
        if law.max_speed.is_finite() {
            let vmax2 = law.max_speed * law.max_speed;
            for l in 0..LANES {
                let ux = vx[l] + self.v0.0;
                let uy = vy[l] + self.v0.1;
                let n2 = ux * ux + uy * uy;
                if n2 > vmax2 {
                    let scale = law.max_speed / n2.sqrt();
                    vx[l] = scale * ux - self.v0.0;
                    vy[l] = scale * uy - self.v0.1;
                    let rho2 = rx[l] * rx[l] + ry[l] * ry[l];
                    vt[l] = (rx[l] * vy[l] - ry[l] * vx[l]) / rho2;
                }
            }
        }
        if whole > width {
            // The padding stays where it is.
            for l in 0..LANES {
                let pad = l >= width;
                vx[l] = if pad { 0.0 } else { vx[l] };
                vy[l] = if pad { 0.0 } else { vy[l] };
                vt[l] = if pad { 0.0 } else { vt[l] };
            }
        }
        let at = a - self.a0;
        store(self.drx, at, whole, &vx);
        store(self.dry, at, whole, &vy);
        store(self.dth, at, whole, &vt);
    }

    /// How many lanes of a block of `width` agents to load and store:
    /// all of them when the arrays are padded.
    #[inline(always)]
    fn whole(&self, width: usize) -> usize {
        if PADDED { LANES } else { width }
    }
}

impl<const PADDED: bool> Kernel for Rates<'_, PADDED> {
    type Output = ();

    #[inline(always)]
    fn run(mut self) {
        let law = self.law;
        if law.one_edge_each {
            // One pass: agent i's only edge is edge i.
            let mut a = self.a0;
            while a < self.a1 {
                let width = LANES.min(self.a1 - a);
                let whole = self.whole(width);
                let ti: Lanes = load(self.theta, a, whole);
                let tj = neighbours(law, self.theta, a, width);
                let sh: Lanes = load(self.shift, a, whole);
                let mut e = [0.0; LANES];
                for l in 0..LANES {
                    e[l] = (tj[l] - ti[l]) + sh[l];
                }
                let t = edge_terms(law, a, width, &e);
                let f = law.one_edge_factors(&t);
                self.agents(a, width, &f);
                a += width;
            }
            return;
        }
        let k0 = law.offsets[self.a0];
        let k1 = law.offsets[self.a1];
        let mut k = k0;
        while k < k1 {
            let width = LANES.min(k1 - k);
            let ti: Lanes = gather(self.theta, &law.src, k, width);
            let tj: Lanes = gather(self.theta, &law.dst, k, width);
            let sh: Lanes = load(self.shift, k, width);
            let mut e = [0.0; LANES];
            for l in 0..LANES {
                e[l] = (tj[l] - ti[l]) + sh[l];
            }
            let t = edge_terms(law, k, width, &e);
            store(self.terms, k - k0, width, &t);
            k += width;
        }
        let mut a = self.a0;
        while a < self.a1 {
            let width = LANES.min(self.a1 - a);
            let f = law.spacing_factors(a, self.terms, k0);
            self.agents(a, width, &f);
            a += width;
        }
    }
}

struct FastSystem<'a> {
    law: &'a SoaLaw<'a>,
    /// The length of each of the state's three components: `N`, or `N`
    /// padded to whole blocks (see the module notes).
    stride: usize,
    target: &'a Target,
    level: SimdLevel,
    parts: Vec<(usize, usize)>,
    offset: &'a [f64],
    switching: &'a Switching,
    shift: RefCell<Vec<f64>>,
    /// The `switching.version` `shift` was computed for (`u64::MAX`: not yet).
    shift_version: std::cell::Cell<u64>,
    terms: RefCell<Vec<f64>>,
}

impl OdeSystem for FastSystem<'_> {
    fn dimension(&self) -> usize {
        3 * self.stride
    }

    fn norm_dimension(&self) -> usize {
        3 * self.law.n
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let v0 = if self.law.max_speed.is_finite() {
            let v = self.target.velocity(t);
            (v.x, v.y)
        } else {
            (0.0, 0.0)
        };
        let mut shift = self.shift.borrow_mut();
        if self.shift_version.get() != self.switching.version.get() {
            let bias = self.switching.bias.borrow();
            for ((s, o), b) in shift.iter_mut().zip(self.offset).zip(bias.iter()) {
                *s = o - b;
            }
            self.shift_version.set(self.switching.version.get());
        }
        let shift = &*shift;
        let mut terms = self.terms.borrow_mut();
        if self.stride != self.law.n {
            self.rates::<true>(y, dy, shift, v0, &mut terms);
        } else {
            self.rates::<false>(y, dy, shift, v0, &mut terms);
        }
    }
}

impl FastSystem<'_> {
    /// [`OdeSystem::rhs`]'s [`Rates`] (`PADDED`: the state's components are
    /// padded, see the module notes), on this thread or in the parts.
    fn rates<const PADDED: bool>(
        &self,
        y: &[f64],
        dy: &mut [f64],
        shift: &[f64],
        v0: (f64, f64),
        terms: &mut [f64],
    ) {
        let stride = self.stride;
        let (rx, rest) = y.split_at(stride);
        let (ry, theta) = rest.split_at(stride);
        let (drx, rest) = dy.split_at_mut(stride);
        let (dry, dth) = rest.split_at_mut(stride);
        let law = self.law;
        if self.parts.len() == 1 {
            self.level.run(Rates::<PADDED> {
                law,
                rx,
                ry,
                theta,
                shift,
                v0,
                a0: 0,
                a1: law.n,
                terms,
                drx,
                dry,
                dth,
            });
            return;
        }
        let term_parts: Vec<&mut [f64]> = if law.one_edge_each {
            self.parts.iter().map(|_| <&mut [f64]>::default()).collect()
        } else {
            split_edges(law, &self.parts, terms)
        };
        let tasks: Vec<Rates<'_, PADDED>> = self
            .parts
            .iter()
            .zip(term_parts)
            .zip(split_agents(&self.parts, drx))
            .zip(
                split_agents(&self.parts, dry)
                    .into_iter()
                    .zip(split_agents(&self.parts, dth)),
            )
            .map(|(((&(a0, a1), terms), drx), (dry, dth))| Rates {
                law,
                rx,
                ry,
                theta,
                shift,
                v0,
                a0,
                a1,
                terms,
                drx,
                dry,
                dth,
            })
            .collect();
        let level = self.level;
        team::map(tasks, |r| level.run(r));
    }
}

struct Reporter<'a> {
    sim: &'a Simulation,
    law: &'a SoaLaw<'a>,
    system: &'a FastSystem<'a>,
    angles: &'a EdgeAngles,
    xs: Vec<f64>,
    ys: Vec<f64>,
    alphahat: Vec<f64>,
    metrics: MetricsTracker,
    observer: &'a mut dyn Observer,
    runaway: f64,
    divergence: Option<Divergence>,
    observer_stopped: bool,
    last_t: f64,
}

impl Reporter<'_> {
    fn check(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        let parts = if self.law.n >= PARALLEL_MIN {
            Some(chunks(self.law))
        } else {
            None
        };
        match bad_agent(t, y, self.law.n, self.system.stride, self.runaway, parts) {
            Some(d) => {
                self.divergence = Some(d);
                ControlFlow::Break(())
            }
            None => ControlFlow::Continue(()),
        }
    }

    fn report(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if self.check(t, y).is_break() {
            return ControlFlow::Break(());
        }
        let (n, s) = (self.law.n, self.system.stride);
        let p0 = self.sim.target().position(t);
        for i in 0..n {
            self.xs[i] = p0.x + y[i];
            self.ys[i] = p0.y + y[s + i];
        }
        for (k, a) in self.alphahat.iter_mut().enumerate() {
            *a = self.angles.alphahat(y, k);
        }
        let view = StateView {
            t,
            target: p0,
            xs: &self.xs,
            ys: &self.ys,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: self.law.mode,
            active: None,
            robot: None,
        };
        self.metrics.update(&view);
        self.last_t = t;
        if self.observer.observe(&view).is_break() {
            self.observer_stopped = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// The first of the `n` agents of state `y` at `t` (components `stride`
/// long) that became non-finite, ran beyond `runaway` from the target or
/// reached it, as every engine reports it ([`Divergence::non_finite`],
/// [`Divergence::of_distance`], [`Divergence::reached_target`]); `None`
/// when every agent is fine. A branch-free scan on the
/// squared distance first (it vectorises; in the agent ranges `parts` on
/// the team for a swarm), against [`runaway_limit2`], which is also true for
/// NaN; the exact distance, and so the verdict, only once one may be bad.
pub(crate) fn bad_agent(
    t: f64,
    y: &[f64],
    n: usize,
    stride: usize,
    runaway: f64,
    parts: Option<Vec<(usize, usize)>>,
) -> Option<Divergence> {
    let s = stride;
    let limit2 = runaway_limit2(runaway);
    let any_bad = |(a0, a1): (usize, usize)| {
        let mut bad = false;
        for i in a0..a1 {
            let (x, yy, th) = (y[i], y[s + i], y[2 * s + i]);
            let d2 = x * x + yy * yy;
            bad |= d2 >= limit2 || d2.is_nan() || !th.is_finite() || d2 == 0.0;
        }
        bad
    };
    let bad = match parts {
        Some(parts) => team::map(parts, any_bad).into_iter().any(|b| b),
        None => any_bad((0, n)),
    };
    if !bad {
        return None;
    }
    (0..n).find_map(|i| {
        let (x, yy, th) = (y[i], y[s + i], y[2 * s + i]);
        let d = (x * x + yy * yy).sqrt();
        if !th.is_finite() {
            return Some(Divergence::non_finite(t, i));
        }
        // Fine when none: within the bound's rounding margin.
        Divergence::of_distance(t, i, d, runaway)
            .or_else(|| (d == 0.0).then(|| Divergence::reached_target(t, i)))
    })
}

impl StepSink for Reporter<'_> {
    fn output(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.report(t, y)
    }

    fn step(&mut self, t0: f64, t1: f64, y1: &[f64], dense: &mut dyn Dense) -> StepVerdict {
        if self.check(t1, y1).is_break() {
            return StepVerdict::Stop;
        }
        match self
            .system
            .switching
            .after_step(t0, t1, y1, dense, self.angles, self.system)
        {
            Some(t) => StepVerdict::Truncate(t),
            None => StepVerdict::Continue,
        }
    }
}

impl Diverges for Reporter<'_> {
    fn last_t(&self) -> f64 {
        self.last_t
    }
    fn diverge(&mut self, d: Divergence) {
        self.divergence = Some(d);
    }
}

/// The fast engine's rates at the simulation's initial positions taken as
/// the state at time `t` (branch offsets fixed there): `[u_x (N), u_y (N),
/// theta' (N)]` with `u = r' + v_0` the absolute velocity. For the tests
/// that compare the engines evaluation by evaluation.
pub fn rates_at(sim: &Simulation, t: f64) -> Result<Vec<f64>, SimError> {
    rates_in(sim, t, true)
}

/// [`rates_at`] with the state padded to whole blocks or not.
fn rates_in(sim: &Simulation, t: f64, pad: bool) -> Result<Vec<f64>, SimError> {
    let (padded, stride, v0) = system_rates(sim, t, pad)?;
    let n = sim.problem().agents();
    let mut dy = Vec::with_capacity(3 * n);
    dy.extend(padded[..n].iter().map(|u| u + v0.x));
    dy.extend(padded[stride..stride + n].iter().map(|u| u + v0.y));
    dy.extend_from_slice(&padded[2 * stride..2 * stride + n]);
    Ok(dy)
}

/// The fast system's right-hand side at the initial positions (see
/// [`rates_at`]) in its own layout, with the layout's stride and the
/// target's velocity.
fn system_rates(sim: &Simulation, t: f64, pad: bool) -> Result<(Vec<f64>, usize, Vec2), SimError> {
    let law = SoaLaw::new(sim)?;
    let v0 = sim.target().velocity(t);
    let Start {
        y,
        offset,
        angles,
        stride,
        ..
    } = Start::new(sim, &law, t, pad)?;
    let switching = Switching::new(law.mode, law.spacing, &angles, &y, sim.config().duration);
    let system = FastSystem::new(&law, sim.target(), stride, &offset, &switching);
    let mut dy = vec![0.0; 3 * stride];
    system.rhs(t, &y, &mut dy);
    Ok((dy, stride, v0))
}

/// What a run starts from: the agents' initial positions `(xs, ys)`, the
/// state `[rx, ry, theta]` around the target at the start, each component
/// padded with zeros to `stride`, the edges' branch offsets `n_k` (fixed
/// so that `alphahat_k` is the local reading in `[0, 2pi)`) and the edges'
/// angles in that state.
struct Start {
    xs: Vec<f64>,
    ys: Vec<f64>,
    y: Vec<f64>,
    offset: Vec<f64>,
    angles: EdgeAngles,
    stride: usize,
}

impl Start {
    /// The start of `sim` with the target where it is at `t`, padded with
    /// `pad` (see [`stride`]).
    fn new(sim: &Simulation, law: &SoaLaw<'_>, t: f64, pad: bool) -> Result<Self, SimError> {
        let p0 = sim.target().position(t);
        let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
        let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
        let (raw, theta) =
            first_readings(law, &xs, &ys, p0).map_err(|i| SimError::AgentOnTarget {
                agent: i + 1,
                distance: 0.0,
            })?;
        let offset: Vec<f64> = (0..law.edges())
            .map(|k| {
                let diff = theta[law.dst[k] as usize] - theta[law.src[k] as usize];
                TWO_PI * ((raw[k] - diff) / TWO_PI).round()
            })
            .collect();
        let stride = stride(law.n, pad);
        let mut y = vec![0.0; 3 * stride];
        let (rx, rest) = y.split_at_mut(stride);
        let (ry, th) = rest.split_at_mut(stride);
        for (r, x) in rx.iter_mut().zip(&xs) {
            *r = x - p0.x;
        }
        for (r, v) in ry.iter_mut().zip(&ys) {
            *r = v - p0.y;
        }
        th[..theta.len()].copy_from_slice(&theta);
        let angles = EdgeAngles {
            theta: 2 * stride,
            src: law.src.iter().map(|&i| i as usize).collect(),
            dst: law.dst.iter().map(|&j| j as usize).collect(),
            offset: offset.clone(),
        };
        Ok(Start {
            xs,
            ys,
            y,
            offset,
            angles,
            stride,
        })
    }
}

impl<'a> FastSystem<'a> {
    /// The system of `law` around `target`, its state's components
    /// `stride` long, with the branch offsets `offset` and the angle
    /// error's branches held by `switching`.
    fn new(
        law: &'a SoaLaw<'a>,
        target: &'a Target,
        stride: usize,
        offset: &'a [f64],
        switching: &'a Switching,
    ) -> Self {
        let n = law.n;
        FastSystem {
            law,
            stride,
            target,
            level: SimdLevel::for_len(n, LATENCY_BOUND_MAX),
            parts: if n >= PARALLEL_MIN {
                chunks(law)
            } else {
                vec![(0, n)]
            },
            offset,
            switching,
            shift: RefCell::new(vec![0.0; law.edges().next_multiple_of(LANES)]),
            shift_version: std::cell::Cell::new(u64::MAX),
            terms: RefCell::new(if law.one_edge_each {
                Vec::new()
            } else {
                vec![0.0; law.edges()]
            }),
        }
    }
}

/// Runs the continuous closed loop on the fast engine with `integrator`
/// (a swarm's passes on a [`team`]).
pub fn run(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let pad = integrator.honours_norm_dimension();
    on_team_from_parallel_min(sim.problem().agents(), || {
        run_on_this_thread(sim, integrator, observer, pad)
    })
}

/// The length of each state component of `n` agents: `n` padded to whole
/// blocks of [`LANES`] with `pad`.
fn stride(n: usize, pad: bool) -> usize {
    if pad { n.next_multiple_of(LANES) } else { n }
}

/// [`run`], its passes on the current team or rayon's pool.
fn run_on_this_thread(
    sim: &Simulation,
    integrator: &mut dyn Integrator,
    observer: &mut dyn Observer,
    pad: bool,
) -> Result<RunReport, SimError> {
    let law = SoaLaw::new(sim)?;
    let cfg = sim.config();
    let Start {
        xs,
        ys,
        mut y,
        offset,
        angles,
        stride,
    } = Start::new(sim, &law, 0.0, pad)?;
    let switching = Switching::new(law.mode, law.spacing, &angles, &y, cfg.duration);
    let system = FastSystem::new(&law, sim.target(), stride, &offset, &switching);
    let mut reporter = Reporter {
        sim,
        law: &law,
        system: &system,
        angles: &angles,
        xs,
        ys,
        alphahat: vec![0.0; law.edges()],
        metrics: MetricsTracker::new(cfg.tolerance),
        observer,
        runaway: sim.runaway_distance(),
        divergence: None,
        observer_stopped: false,
        last_t: 0.0,
    };
    let outputs = output_times(cfg.duration, cfg.output_interval);
    let mut stats = SolverStats::default();
    let stopped = reporter.report(0.0, &y).is_break();
    let t = integrate_piecewise(
        sim,
        integrator,
        &system,
        &mut y,
        &outputs,
        &mut reporter,
        &mut stats,
        stopped,
        &[],
        &mut |_, _| {},
    )?;
    let t_end = match &reporter.divergence {
        Some(d) => d.t,
        None if reporter.observer_stopped => t,
        None => cfg.duration,
    };
    Ok(RunReport {
        robot: None,
        safety: None,
        mode: "continuous",
        engine: "fast",
        t_end,
        metrics: reporter.metrics.finish(),
        divergence: reporter.divergence,
        stopped_by_observer: reporter.observer_stopped,
        chattering: switching.chattering(),
        events: Vec::new(),
        solver: SolverStats {
            switches: switching.switches(),
            ..stats
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::NoObserver;
    use crate::engine::dopri5::DormandPrinceInPlace;
    use crate::engine::fast::sampled::tests::problem;
    use crate::variants::{LawVariant, Variants};
    use crate::{Mode, SimulationConfig};

    /// [`problem`] in continuous mode over 6 s, recording every 0.5 s,
    /// with a speed limit (`limit`) or not.
    fn continuous(n: usize, general: bool, seed: u64, limit: bool) -> Simulation {
        let mode = Mode::Continuous {
            rtol: 1e-8,
            atol: 1e-11,
        };
        let sim = problem(n, general, 0.5, seed)
            .with_config(SimulationConfig::new(mode, 6.0, 0.5).unwrap())
            .unwrap();
        if !limit {
            return sim;
        }
        sim.with_variants(Variants {
            law: LawVariant {
                max_speed: Some(0.8),
                ..LawVariant::default()
            },
            ..Variants::default()
        })
        .unwrap()
    }

    /// The sizes that leave a partial block (and some that do not), on the
    /// ring and on a general graph, with and without a speed limit (whose
    /// clip divides by `|r|^2`: zero in the padding lanes).
    fn cases() -> Vec<(usize, bool, bool)> {
        let mut v = Vec::new();
        for n in [2, 3, 5, 7, 8, 9, 12, 15, 16, 23, 40] {
            for limit in [false, true] {
                v.push((n, false, limit));
                if n >= 5 {
                    v.push((n, true, limit));
                }
            }
        }
        v
    }

    /// The padded state gives every rate bit for bit as the unpadded one,
    /// and the padding's rates are exactly zero.
    #[test]
    fn padding_the_state_changes_no_rate() {
        for (k, (n, general, limit)) in cases().into_iter().enumerate() {
            let sim = continuous(n, general, 40 + k as u64, limit);
            for t in [0.0, 1.3] {
                let padded = rates_in(&sim, t, true).unwrap();
                let plain = rates_in(&sim, t, false).unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&padded), bits(&plain), "n {n}, general {general}");
                let (raw, stride, _) = system_rates(&sim, t, true).unwrap();
                assert_eq!(stride, n.next_multiple_of(LANES));
                for c in 0..3 {
                    let pad = &raw[c * stride + n..(c + 1) * stride];
                    assert!(pad.iter().all(|v| v.to_bits() == 0), "n {n}: {pad:?}");
                }
            }
        }
    }

    /// Whole runs with the padding and without: the padding components
    /// stay zero and out of the error norm, so the integrator takes the
    /// same steps and ends where the unpadded run does, to rounding (the
    /// norm's partial sums take the components in other lanes). Radii of
    /// 1 to 3 and spacing errors in (-2pi, 2pi): rounding is some 1e-15,
    /// while a padding that leaked into the rates or the norm would move
    /// the steps, and the state by the tolerance's order (1e-8). (Without
    /// the speed limit: its clip's kinks make a step's acceptance turn on
    /// the last bit of its error, and two runs part there by about 1e-6
    /// whatever the layout.)
    #[test]
    fn a_padded_run_takes_the_unpadded_runs_steps() {
        let smooth = cases().into_iter().filter(|c| !c.2);
        for (k, (n, general, limit)) in smooth.enumerate() {
            let sim = continuous(n, general, 90 + k as u64, limit);
            let run = |pad: bool| {
                let mode = sim.config().mode;
                let Mode::Continuous { rtol, atol } = mode else {
                    unreachable!()
                };
                let mut integrator = DormandPrinceInPlace::new(rtol, atol);
                run_on_this_thread(&sim, &mut integrator, &mut NoObserver, pad).unwrap()
            };
            let (padded, plain) = (run(true), run(false));
            let case = format!("n {n}, general {general}");
            // The engine's own entry pads for Dormand-Prince: its run is
            // the padded one, bit for bit.
            let mode = sim.config().mode;
            let Mode::Continuous { rtol, atol } = mode else {
                unreachable!()
            };
            let mut integrator = DormandPrinceInPlace::new(rtol, atol);
            let entry = super::run(&sim, &mut integrator, &mut NoObserver).unwrap();
            assert_eq!(entry, padded, "{case}");
            assert!(padded.divergence.is_none() && plain.divergence.is_none());
            assert_eq!(padded.solver, plain.solver, "{case}");
            let (a, b) = (&padded.metrics, &plain.metrics);
            let pairs = a.final_radius.iter().zip(&b.final_radius);
            let errors = a.final_spacing_error.iter().zip(&b.final_spacing_error);
            for (x, y) in pairs.chain(errors) {
                assert!((x - y).abs() <= 1e-12, "{case}: {x} vs {y}");
            }
            assert_eq!(a.records, b.records);
        }
    }

    /// The runaway scan: an agent within the squared bound's rounding
    /// margin (below the distance) is fine, one a hair beyond it ran away,
    /// and the verdicts name the first bad agent and the reason, with and
    /// without padding.
    #[test]
    fn the_scan_flags_exactly_the_agents_beyond_the_distance() {
        let runaway = 1e3;
        for (n, stride) in [(3, 3), (3, 8)] {
            // The agent (0-based) and the reason, at t = 1.5.
            let verdict = |y: &[f64]| {
                bad_agent(1.5, y, n, stride, runaway, None).map(|d| {
                    assert_eq!(d.t, 1.5);
                    (d.agent.unwrap() - 1, d.reason)
                })
            };
            let at = |dist: &[f64], theta1: f64| {
                let mut y = vec![0.0; 3 * stride];
                for (i, d) in dist.iter().enumerate() {
                    // Along the diagonal, so both components round.
                    y[i] = d * std::f64::consts::FRAC_1_SQRT_2;
                    y[stride + i] = d * std::f64::consts::FRAC_1_SQRT_2;
                    y[2 * stride + i] = 0.25 * i as f64;
                }
                y[2 * stride + 1] = theta1;
                verdict(&y)
            };
            let inside = runaway * (1.0 - 1e-13);
            // Within the margin: flagged by the scan, cleared by the distance.
            let limit2 = runaway_limit2(runaway);
            let x = inside * std::f64::consts::FRAC_1_SQRT_2;
            assert!(x * x + x * x >= limit2);
            assert_eq!(at(&[1.0, inside, 2.0], 0.0), None);
            let (i, why) = at(&[1.0, 2.0, runaway * (1.0 + 1e-9)], 0.0).unwrap();
            assert_eq!(i, 2);
            assert!(why.starts_with("ran away: distance 1.000000e3"), "{why}");
            let (i, why) = at(&[1.0, 1.0, 0.0], 0.0).unwrap();
            assert_eq!((i, why.starts_with("reached the target")), (2, true));
            let (i, why) = at(&[1.0, 1.0, 1.0], f64::NAN).unwrap();
            assert_eq!((i, why.as_str()), (1, "the state became non-finite"));
            let (i, _) = at(&[f64::INFINITY, 1.0, 2e3], 0.0).unwrap();
            assert_eq!(i, 0);
            // Every agent bad the same way: the scan's flags come from each
            // agent's own test, not from a fine one beside it.
            let (i, why) = at(&[2e3, 3e3, 4e3], 0.0).unwrap();
            assert_eq!((i, why.starts_with("ran away")), (0, true));
            let (i, why) = at(&[0.0, 0.0, 0.0], 0.0).unwrap();
            assert_eq!((i, why.starts_with("reached the target")), (0, true));
            let mut y = vec![0.0; 3 * stride];
            for i in 0..n {
                y[i] = 1.0;
                y[2 * stride + i] = f64::NAN;
            }
            let (i, why) = verdict(&y).unwrap();
            assert_eq!((i, why.as_str()), (0, "the state became non-finite"));
            // Exactly at the distance (1000^2 and its root are exact): not
            // beyond it.
            let mut y = vec![0.0; 3 * stride];
            y[..n].fill(1.0);
            y[1] = runaway;
            assert_eq!(verdict(&y), None);
        }
    }
}
