//! The fast engines: the same closed loops as the reference engines, on
//! structure-of-arrays state, vectorised across agents and edges.
//!
//! The law is evaluated in two passes of branch-free kernels over blocks of
//! [`LANES`](super::simd::LANES) (see [`super::simd`]; the sampled engine uses wider blocks):
//!
//! 1. **edges**: the spacing error `e_k` of every edge `k` ("agent i
//!    measures agent j") and its term `a_k tanh(e_k)`;
//! 2. **agents**: `f_i = c + mu sum_k a_k tanh(e_k)` over i's edges, then the
//!    command.
//!
//! The continuous engine integrates each agent's position *relative to the
//! target* `r_i = p_i - p_0` and its unwrapped angle `theta_i`. With the
//! feed-forward term the relative motion is exactly the static law,
//! `r_i' = lambda f_i (gamma (R_i^2 - |r_i|^2) r_i + mu r_i^perp)`,
//! `theta_i' = lambda mu f_i`, and `alphahat_ij = theta_j - theta_i + 2 pi
//! n_ij` exactly (the reference engine reads the same angle from local
//! measurements; the tests check the two agree): no `sqrt`, no `atan2`, no
//! target in the right-hand side, one `tanh` per edge. Saturation brings the
//! target's velocity back in (the clip acts on the absolute velocity).
//!
//! The sampled engine keeps absolute positions as the reference one does
//! and computes `alphahat_ij = atan2(r_i x r_j, r_i . r_j)` per edge (the
//! reading agent i makes in its local frame, in global components), tracked
//! from sample to sample, then the held command.
//!
//! Above [`PARALLEL_MIN`] agents both passes run in fixed chunks of
//! agents, on the run's [`team`](super::team) when it is called from
//! outside rayon's pool, else on the pool; every value depends only on the
//! previous state, so the result is the same bits whatever the number of
//! threads.
//!
//! What the fast engines do not cover (noise, delays, asynchronous
//! sampling, agent events, unicycles) runs on the reference engine:
//! [`uncovered`] says why.

pub mod continuous;
pub(crate) mod lanes;
pub mod sampled;

use super::Simulation;
use super::simd::{Block, Lanes, MAX_BLOCK};
use crate::variants::AngleError;
use formctl_core::{LocalFrame, TWO_PI, Vec2, alphahat};
use std::f64::consts::PI;

/// Agents from which the fast engines split their passes across threads
/// (measured: below it the pool's overhead outweighs the gain; see
/// BENCHMARKS.md).
pub const PARALLEL_MIN: usize = 8192;
/// The fixed chunk of agents of the parallel passes.
pub const AGENT_CHUNK: usize = 2048;

/// `body`, a run of `n` agents, leading a [`team`](super::team) from
/// [`PARALLEL_MIN`] agents (where its passes split across threads), else
/// as it is.
pub(crate) fn on_team_from_parallel_min<R>(n: usize, body: impl FnOnce() -> R) -> R {
    if n >= PARALLEL_MIN {
        super::team::scope(body)
    } else {
        body()
    }
}

/// What keeps a simulation off the fast engines (`None` when they cover
/// it).
pub fn uncovered(sim: &Simulation) -> Option<String> {
    let v = sim.variants();
    if v.noise.is_some_and(|n| !n.is_zero()) {
        return Some("measurement noise ([noise])".into());
    }
    if !v.sampling.is_synchronous() && sim.config().mode.period().is_some() {
        return Some("delayed, asynchronous or jittered sampling".into());
    }
    if !v.events.is_empty() {
        return Some("agent events ([[events]])".into());
    }
    if v.robot.unicycle().is_some() {
        return Some("unicycle robots ([robot] model = \"unicycle\")".into());
    }
    if v.safety.is_some() {
        return Some("barrier certificates ([safety] barrier)".into());
    }
    None
}

/// The law in structure-of-arrays form. Edges are in the topology's order
/// (sorted by measuring agent), agent i's being `offsets[i]..offsets[i+1]`.
#[derive(Debug, Clone)]
pub(crate) struct SoaLaw<'a> {
    pub n: usize,
    pub lambda: f64,
    pub gamma: f64,
    pub mu: f64,
    pub c: f64,
    /// `R_i^2`, or the compensated `Rtilde_i^2`; padded to whole blocks of
    /// [`MAX_BLOCK`] (so to whole blocks of every narrower width too) with
    /// copies of the first (the sampled engine loads whole blocks).
    pub r2: Vec<f64>,
    /// Borrowed from the topology.
    pub offsets: &'a [usize],
    pub src: Vec<u32>,
    pub dst: Vec<u32>,
    /// Empty when every weight is 1 (see `unit_weights`).
    pub weight: Vec<f64>,
    /// Borrowed from the formation.
    pub spacing: &'a [f64],
    pub mode: AngleError,
    /// `INFINITY` without a limit.
    pub max_speed: f64,
    /// Every agent measures exactly one agent (edge k is agent k's): `f_i`
    /// needs no per-agent sum, and the two passes fuse into one.
    pub one_edge_each: bool,
    /// Moreover agent k measures agent k + 1 (mod N): the paper's ring,
    /// whose neighbours load contiguously.
    pub ring: bool,
    /// Every `a_ij = 1`.
    pub unit_weights: bool,
}

impl<'a> SoaLaw<'a> {
    pub fn new(sim: &'a Simulation) -> Result<Self, crate::error::SimError> {
        let p = sim.problem();
        let t = p.topology();
        let n = t.agents();
        let g = p.gains();
        let v = sim.variants().law;
        let offsets = t.offsets();
        // One pass over the edges (sorted by measuring agent) for the
        // indices and the three shapes: five passes, and a `%` per edge
        // for the ring, were 1 ms of a run's set-up at 10^5 agents, serial.
        let edges = t.edges();
        let (mut src, mut dst) = (
            Vec::with_capacity(edges.len()),
            Vec::with_capacity(edges.len()),
        );
        let (mut one_edge_each, mut ring, mut unit_weights) = (edges.len() == n, true, true);
        for (k, e) in edges.iter().enumerate() {
            src.push(e.i as u32);
            dst.push(e.j as u32);
            one_edge_each &= e.i == k;
            ring &= e.j == if k + 1 == n { 0 } else { k + 1 };
            unit_weights &= e.weight == 1.0;
        }
        let ring = one_edge_each && ring;
        Ok(SoaLaw {
            n,
            lambda: g.lambda(),
            gamma: g.gamma(),
            mu: g.mu(),
            c: g.c(),
            r2: {
                let mut r2 = v.radii_squared(p, &sim.config().mode)?;
                r2.resize(n.div_ceil(MAX_BLOCK) * MAX_BLOCK, r2[0]);
                r2
            },
            offsets,
            src,
            dst,
            weight: if unit_weights {
                Vec::new()
            } else {
                edges.iter().map(|e| e.weight).collect()
            },
            spacing: p.formation().spacing(),
            mode: v.angle_error,
            max_speed: v.max_speed.unwrap_or(f64::INFINITY),
            one_edge_each,
            ring,
            unit_weights,
        })
    }

    pub fn edges(&self) -> usize {
        self.src.len()
    }

    /// The gains and the speed limit, the same in every lane.
    #[inline(always)]
    pub fn gains(&self) -> lanes::LawGains<f64> {
        lanes::LawGains {
            lambda: self.lambda,
            gamma: self.gamma,
            mu: self.mu,
            max_speed: self.max_speed,
            limited: self.max_speed.is_finite(),
        }
    }

    /// `f_i` for the agents `a0..a0 + B` (lanes past `n` are padding),
    /// from the edge terms `terms[k] = a_k tanh(e_k)` (indexed from edge
    /// `k0`, the first edge of agent `a0`).
    #[inline(always)]
    pub fn spacing_factors<const B: usize>(&self, a0: usize, terms: &[f64], k0: usize) -> Block<B> {
        if self.one_edge_each {
            let width = B.min(self.n - a0);
            return self.one_edge_factors(&load(terms, a0 - k0, width));
        }
        let mut sum = [0.0; B];
        for (l, s) in sum.iter_mut().enumerate() {
            let a = a0 + l;
            if a < self.n {
                let mut acc = 0.0;
                for t in &terms[self.offsets[a] - k0..self.offsets[a + 1] - k0] {
                    acc += t;
                }
                *s = acc;
            }
        }
        self.factors(&sum)
    }

    /// `f_i` of a block of agents that measure one agent each, from their
    /// one edge term `t` ([`lanes::one_edge_factors`]).
    #[inline(always)]
    pub fn one_edge_factors<const B: usize>(&self, t: &Block<B>) -> Block<B> {
        lanes::one_edge_factors(self.c, self.mu, t)
    }

    /// `f = c + mu sum` over a block ([`lanes::factors`]).
    #[inline(always)]
    pub fn factors<const B: usize>(&self, sum: &Block<B>) -> Block<B> {
        lanes::factors(self.c, self.mu, sum)
    }
}

/// `v[start..start + width]` as a block (lanes past `width` repeat the first
/// element, so that every lane computes something finite).
#[inline(always)]
pub(crate) fn load<const B: usize>(v: &[f64], start: usize, width: usize) -> Block<B> {
    if width == B {
        let block: &[f64; B] = v[start..start + B].try_into().expect("a full block");
        return *block;
    }
    let mut b = [v[start]; B];
    // An element loop, not `copy_from_slice`: a partial block is a few
    // elements, and a `memcpy` call costs more than it.
    #[allow(clippy::manual_memcpy)]
    for l in 0..width {
        b[l] = v[start + l];
    }
    b
}

/// `v[index[start + l]]` for the lanes of a block (padded as [`load`]).
#[inline(always)]
pub(crate) fn gather<const B: usize>(
    v: &[f64],
    index: &[u32],
    start: usize,
    width: usize,
) -> Block<B> {
    let mut b = [v[index[start] as usize]; B];
    for l in 0..width {
        b[l] = v[index[start + l] as usize];
    }
    b
}

/// The measured agents' values of a block of agents `a..a + width` that
/// measure one agent each: contiguous from `a + 1` on the ring (but for the
/// block that wraps around), gathered otherwise.
#[inline(always)]
pub(crate) fn neighbours(law: &SoaLaw<'_>, v: &[f64], a: usize, width: usize) -> Lanes {
    if law.ring && a + width < law.n {
        load(v, a + 1, width)
    } else {
        gather(v, &law.dst, a, width)
    }
}

/// Writes the first `width` lanes of `b` to `v[start..]`.
#[inline(always)]
pub(crate) fn store<const B: usize>(v: &mut [f64], start: usize, width: usize, b: &Block<B>) {
    if width == B {
        let block: &mut [f64; B] = (&mut v[start..start + B]).try_into().expect("a full block");
        *block = *b;
        return;
    }
    #[allow(clippy::manual_memcpy)]
    for l in 0..width {
        v[start + l] = b[l];
    }
}

/// `a tanh(e)` over a block, skipping the product when every `a = 1`
/// (`1 * x = x` exactly).
#[inline(always)]
pub(crate) fn edge_terms(law: &SoaLaw<'_>, k: usize, width: usize, e: &Lanes) -> Lanes {
    if law.unit_weights {
        return lanes::tanh_terms(e, None);
    }
    let w: Lanes = load(&law.weight, k, width);
    lanes::tanh_terms(e, Some(&w))
}

/// `x` in `[0, 2pi)` exactly as `formctl_core::wrap_to_two_pi` does for the
/// values `atan2` returns (`[-pi, pi]`), branch-free.
#[inline(always)]
pub(crate) fn wrap_atan2_to_two_pi(x: f64) -> f64 {
    let r = if x >= 0.0 { x } else { x + TWO_PI };
    if r < TWO_PI { r } else { 0.0 }
}

/// `formctl_core::wrap_to_two_pi`, branch-free.
#[inline(always)]
fn wrap_to_two_pi(y: f64) -> f64 {
    let r0 = y - TWO_PI * (y / TWO_PI).floor();
    let r = if (0.0..TWO_PI).contains(&r0) { r0 } else { 0.0 };
    if (0.0..TWO_PI).contains(&y) { y } else { r }
}

/// The reference's tracking of a reading, `prev + wrap_to_pi(raw - prev)`
/// (`prev` the tracked `alphahat`, `raw` the new reading in `[0, 2pi)`),
/// with the wrap found from the previous reading `last` instead of by a
/// division: `prev` is `last` plus whole turns, so `raw - prev` wraps to
/// `d + 2 pi turn`, `d = raw - last` in `(-2pi, 2pi)` and `turn` the one of
/// -1, 0, 1 that puts it in `(-pi, pi]`. Branch-free.
#[inline(always)]
pub(crate) fn track(prev: f64, last: f64, raw: f64) -> f64 {
    let d = raw - last;
    let turn = if d > PI {
        -TWO_PI
    } else if d <= -PI {
        TWO_PI
    } else {
        0.0
    };
    prev + (d + turn)
}

/// `formctl_core::wrap_to_pi`, branch-free: `x` reduced to `(-pi, pi]`.
#[inline(always)]
pub(crate) fn wrap_to_pi(x: f64) -> f64 {
    let w = wrap_to_two_pi(x + PI) - PI;
    let w = if w == -PI { PI } else { w };
    if x > -PI && x <= PI { x } else { w }
}

/// `formctl_core::wrap_shortest`, branch-free: `x` reduced to `[-pi, pi)`.
#[inline(always)]
pub(crate) fn wrap_shortest(x: f64) -> f64 {
    let w = wrap_to_two_pi(x + PI) - PI;
    let w = if w < PI { w } else { -PI };
    if (-PI..PI).contains(&x) { x } else { w }
}

/// [`wrap_to_pi`] of a block. When every lane is already in `(-pi, pi]`
/// (the usual case: a reading moves little between samples) it returns the
/// block as it is, which is what `wrap_to_pi` gives, without the reduction
/// (a division and a `floor` on the sample's critical path).
#[inline(always)]
pub(crate) fn wrap_to_pi_block<const B: usize>(x: &Block<B>) -> Block<B> {
    wrap_block(x, |v| v > -PI && v <= PI, wrap_to_pi)
}

/// [`wrap_shortest`] of a block, passing it through when every lane is in
/// `[-pi, pi)` (as [`wrap_to_pi_block`]).
#[inline(always)]
pub(crate) fn wrap_shortest_block<const B: usize>(x: &Block<B>) -> Block<B> {
    wrap_block(x, |v| (-PI..PI).contains(&v), wrap_shortest)
}

/// `wrap` of every lane, or the block as it is when every lane is `inside`
/// the range where `wrap` is the identity.
#[inline(always)]
fn wrap_block<const B: usize>(
    x: &Block<B>,
    inside: impl Fn(f64) -> bool,
    wrap: impl Fn(f64) -> f64,
) -> Block<B> {
    let mut all = true;
    for &v in x {
        all &= inside(v);
    }
    if all {
        return *x;
    }
    let mut w = [0.0; B];
    for l in 0..B {
        w[l] = wrap(x[l]);
    }
    w
}

/// The spacing errors of a block from the readings in `[0, 2pi)` and the
/// tracked continuous values, per mode (as `AngleError::from_reading`); the
/// mode is chosen once per block, so each loop is branch-free.
#[inline(always)]
pub(crate) fn mode_errors<const B: usize>(
    mode: AngleError,
    raw: &Block<B>,
    cont: &Block<B>,
    d: &Block<B>,
) -> Block<B> {
    let mut e = [0.0; B];
    match mode {
        AngleError::Continuous => {
            for l in 0..B {
                e[l] = cont[l] - d[l];
            }
        }
        AngleError::Wrapped => {
            for l in 0..B {
                e[l] = raw[l] - d[l];
            }
        }
        AngleError::Shortest => {
            for l in 0..B {
                e[l] = raw[l] - d[l];
            }
            e = wrap_shortest_block(&e);
        }
    }
    e
}

/// The raw readings `alphahat_k(0)` in `[0, 2pi)` through the core's local
/// frame (bit for bit the reference engines' first reading), and the
/// unwrapped angles `theta_i(0)`; `None` names an agent on the target.
pub(crate) fn first_readings(
    law: &SoaLaw<'_>,
    xs: &[f64],
    ys: &[f64],
    p0: Vec2,
) -> Result<(Vec<f64>, Vec<f64>), usize> {
    let mut raw = vec![0.0; law.edges()];
    // Agents a0..a1 into their edges' slots (from edge offsets[a0]); the
    // first agent on the target is the error.
    let read = |(a0, a1): (usize, usize), raw: &mut [f64]| -> Result<(), usize> {
        let k0 = law.offsets[a0];
        for i in a0..a1 {
            let me = Vec2::new(xs[i], ys[i]);
            let frame = LocalFrame::of_agent(me, p0).map_err(|_| i)?;
            let target = frame.measure_point(me, p0);
            let edges = law.offsets[i]..law.offsets[i + 1];
            let slots = &mut raw[edges.start - k0..edges.end - k0];
            for (slot, &j) in slots.iter_mut().zip(&law.dst[edges]) {
                let j = j as usize;
                *slot = alphahat(target, frame.measure_point(me, Vec2::new(xs[j], ys[j])));
            }
        }
        Ok(())
    };
    let angle = |i: usize| libm::atan2(ys[i] - p0.y, xs[i] - p0.x);
    if law.n < PARALLEL_MIN {
        read((0, law.n), &mut raw)?;
        return Ok((raw, (0..law.n).map(angle).collect()));
    }
    // A swarm's readings in parallel chunks (each value is computed as
    // above, so the bits do not depend on the split); the first agent in
    // order that fails is reported.
    use rayon::prelude::*;
    let parts = chunks(law);
    let outcomes: Vec<Result<(), usize>> = parts
        .par_iter()
        .zip(split_edges(law, &parts, &mut raw))
        .map(|(&part, slots)| read(part, slots))
        .collect();
    outcomes.into_iter().collect::<Result<(), usize>>()?;
    let theta = (0..law.n)
        .into_par_iter()
        .with_min_len(AGENT_CHUNK)
        .map(angle)
        .collect();
    Ok((raw, theta))
}

/// Disjoint chunks of agents (and their edges) for the parallel passes.
pub(crate) fn chunks(law: &SoaLaw<'_>) -> Vec<(usize, usize)> {
    (0..law.n.div_ceil(AGENT_CHUNK))
        .map(|c| (c * AGENT_CHUNK, ((c + 1) * AGENT_CHUNK).min(law.n)))
        .collect()
}

/// Splits `v` (per edge) into the edge ranges of `chunks`.
pub(crate) fn split_edges<'a>(
    law: &SoaLaw<'_>,
    chunks: &[(usize, usize)],
    v: &'a mut [f64],
) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(chunks.len());
    let mut rest = v;
    let mut at = 0;
    for &(_, a1) in chunks {
        let end = law.offsets[a1];
        let (head, tail) = rest.split_at_mut(end - at);
        out.push(head);
        rest = tail;
        at = end;
    }
    out
}

/// The squared-distance bound of the engines' runaway scans (the sampled
/// hold's, the continuous steps'): below `runaway^2` by more than the
/// rounding of `dx^2 + dy^2` and of `sqrt`, so `sqrt(d2) > runaway` implies
/// `d2 >= limit2` (an overflow to infinity included). A scan flags an agent
/// at `d2 >= limit2` without a `sqrt`; only then is the exact distance
/// taken.
pub(crate) fn runaway_limit2(runaway: f64) -> f64 {
    runaway * runaway * (1.0 - 1e-12)
}

/// Splits `v` (per agent) into the agent ranges of `chunks`, the last one
/// taking whatever follows (the padding of an array padded to whole
/// blocks).
pub(crate) fn split_agents<'a>(chunks: &[(usize, usize)], v: &'a mut [f64]) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(chunks.len());
    let mut rest = v;
    for (c, &(a0, a1)) in chunks.iter().enumerate() {
        // The last chunk takes the rest: the padding of a padded array.
        let len = if c + 1 == chunks.len() {
            rest.len()
        } else {
            a1 - a0
        };
        let (head, tail) = rest.split_at_mut(len);
        out.push(head);
        rest = tail;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use formctl_core::{
        wrap_shortest as core_shortest, wrap_to_pi as core_pi, wrap_to_two_pi as core_two_pi,
    };

    /// The tracking from the last reading against the reference's
    /// `prev + wrap_to_pi(raw - prev)`: the same branch and the same value
    /// to rounding, for tracked angles many turns away from `[0, 2pi)` and
    /// readings on both sides of the cut at 0.
    #[test]
    fn tracking_from_the_last_reading_is_the_reference_tracking() {
        let mut v = 0.377_f64;
        let mut next = || {
            v = (v * 7919.0 + 0.61).fract();
            v
        };
        for _ in 0..200_000 {
            let last = next() * TWO_PI;
            let turns = ((next() - 0.5) * 2000.0).round();
            let prev = last + TWO_PI * turns;
            // A new reading within a little less than half a turn of the
            // last one (what tracking assumes), wrapped into [0, 2pi).
            let raw = core_two_pi(last + (next() - 0.5) * 0.999 * TWO_PI);
            let want = prev + core_pi(raw - prev);
            let got = track(prev, last, raw);
            let scale = prev.abs().max(1.0);
            assert!(
                (got - want).abs() <= 1e-12 * scale,
                "prev {prev}, last {last}, raw {raw}: {got} vs {want}"
            );
        }
        // A step of exactly half a turn either way is the reference's: pi
        // (its wrap maps to (-pi, pi]), never -pi.
        for (prev, last, raw) in [(0.0, 0.0, PI), (PI, PI, 0.0), (PI + TWO_PI, PI, 0.0)] {
            let want = prev + core_pi(raw - prev);
            assert_eq!(
                track(prev, last, raw),
                want,
                "prev {prev}, last {last}, raw {raw}"
            );
        }
    }

    #[test]
    fn branch_free_wraps_match_the_core_ones() {
        let mut xs = vec![
            0.0,
            -0.0,
            PI,
            -PI,
            TWO_PI,
            -TWO_PI,
            1e-17,
            -1e-17,
            3.0 * PI,
            -3.0 * PI,
        ];
        let mut v = 0.123_f64;
        for _ in 0..20_000 {
            v = (v * 7919.0 + 0.37).fract();
            xs.push((v - 0.5) * 200.0);
            xs.push((v - 0.5) * 7.0);
        }
        for &x in &xs {
            assert_eq!(
                wrap_to_two_pi(x).to_bits(),
                core_two_pi(x).to_bits(),
                "wrap_to_two_pi({x})"
            );
            assert_eq!(
                wrap_to_pi(x).to_bits(),
                core_pi(x).to_bits(),
                "wrap_to_pi({x})"
            );
            assert_eq!(
                wrap_shortest(x).to_bits(),
                core_shortest(x).to_bits(),
                "wrap_shortest({x})"
            );
            if (-PI..=PI).contains(&x) {
                assert_eq!(
                    wrap_atan2_to_two_pi(x).to_bits(),
                    core_two_pi(x).to_bits(),
                    "wrap2pi({x})"
                );
            }
        }
    }
}
