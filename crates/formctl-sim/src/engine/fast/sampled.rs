//! The fast sampled-data engine: the true zero-order hold, vectorised.
//!
//! The same loop as [`crate::engine::sampled`] (sample instants `k h`, the
//! last interval shortened, the target on its exact trajectory, the same
//! divergence checks in the same order), with the law evaluated in the two
//! passes of [`super`]: per edge the reading
//! `alphahat_k = atan2(r_i x r_j, r_i . r_j)` in `[0, 2pi)`, tracked to the
//! branch nearest its previous value, the mode's error and `a_k tanh(e_k)`;
//! per agent `f_i` and the held command
//! `u_i = lambda f_i (gamma (R_i^2 - |r_i|^2) r_i + mu r_i^perp) + v_0`,
//! saturated if asked.

use super::lanes::{
    any_live, command_lanes, edge_lanes, hold_lanes, keep_unless_live, readings_lanes,
};
use super::{
    AGENT_CHUNK, PARALLEL_MIN, SoaLaw, chunks, gather, load, on_team_from_parallel_min,
    runaway_limit2, store,
};
use crate::engine::metrics::MetricsTracker;
use crate::engine::simd::{Block, Kernel, LANES, Lanes, MAX_BLOCK, SimdLevel};
use crate::engine::team;
use crate::engine::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView};
use crate::error::SimError;
use formctl_core::Vec2;

/// The per-edge and per-agent arrays of the sampled engine, padded to
/// whole blocks of `B` lanes so that every load and store of a block is one
/// full vector (a seven-agent step is a single block, and assembling a
/// partial block lane by lane, then storing it back, cost more than the
/// law). Padding lanes hold agent 0's (or edge 0's) values: they compute
/// something finite that is never stored into a real slot, and their flags
/// are masked.
struct Padded<const B: usize> {
    /// Agents rounded up to a block.
    n_pad: usize,
    /// `d_k`, `e_pad` long.
    spacing: Vec<f64>,
    /// `a_k`, `e_pad` long (empty with unit weights).
    weight: Vec<f64>,
    /// Measuring and measured agent of each edge, `e_pad` long (padding
    /// edges are agent 0's); `dst` is empty on the ring, whose neighbours
    /// are contiguous but in the block that wraps around ([`Padded::ring_tail`]).
    src: Vec<u32>,
    dst: Vec<u32>,
    /// The measured agents of the ring's last block.
    ring_tail: [u32; B],
}

/// `v` padded to `len` with copies of its first element (zeros for an
/// empty `v`: an agent without edges), in one pass.
fn pad<T: Copy + Default>(v: impl IntoIterator<Item = T>, len: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(len);
    out.extend(v);
    out.resize(len, out.first().copied().unwrap_or_default());
    out
}

impl<const B: usize> Padded<B> {
    fn new(law: &SoaLaw<'_>) -> Self {
        let n_pad = law.n.div_ceil(B) * B;
        let e_pad = law.edges().div_ceil(B) * B;
        let last = n_pad - B;
        let mut ring_tail = [0u32; B];
        for (l, slot) in ring_tail.iter_mut().enumerate() {
            if last + l < law.n {
                *slot = ((last + l + 1) % law.n) as u32;
            }
        }
        Padded {
            n_pad,
            spacing: pad(law.spacing.iter().copied(), e_pad),
            weight: if law.unit_weights {
                Vec::new()
            } else {
                pad(law.weight.iter().copied(), e_pad)
            },
            src: if law.one_edge_each {
                Vec::new()
            } else {
                pad(law.src.iter().copied(), e_pad)
            },
            dst: if law.ring {
                Vec::new()
            } else {
                pad(law.dst.iter().copied(), e_pad)
            },
            ring_tail,
        }
    }
}

/// The hold that follows a sample: `p_{k+1} = p_k + dt u_k`, written to
/// the other position buffer, and the runaway test on the squared distance
/// to `p_next` against `limit2`, a bound a little below the squared runaway
/// distance, so that it never misses an agent the exact test
/// `|p - p_next| > runaway` (or a non-finite one) would catch; the caller
/// then applies the exact test to every agent. No `sqrt` on the step's
/// critical path.
struct HoldTo<'a> {
    dt: f64,
    p_next: Vec2,
    limit2: f64,
    /// The chunk's agents' next positions, from `a0`.
    xs: &'a mut [f64],
    ys: &'a mut [f64],
}

/// One step of the agents `a0..a1`: the edge pass over their edges, their
/// held commands and, but for the last sample, the hold. Every value it
/// reads is of the sample instant (the new positions go to the other
/// buffer), so chunks run in any order, and the record of the sample can be
/// taken after it.
struct Step<'a, const B: usize> {
    law: &'a SoaLaw<'a>,
    pad: &'a Padded<B>,
    /// Positions at the sample (padded).
    xs: &'a [f64],
    ys: &'a [f64],
    p0: Vec2,
    v0: Vec2,
    a0: usize,
    a1: usize,
    first: bool,
    /// The chunk's edges, from `offsets[a0]`: the tracked `alphahat`, and
    /// the last reading in `[0, 2pi)` when the tracking uses it (empty
    /// otherwise, see [`TRACK_BY_LAST_MAX`]).
    ahat: &'a mut [f64],
    raw_prev: &'a mut [f64],
    terms: &'a mut [f64],
    hold: Option<HoldTo<'a>>,
}

/// What a step of a chunk found: an agent on the target at the sample, one
/// that may have run away (or become non-finite) after the hold.
#[derive(Debug, Clone, Copy, Default)]
struct Flags {
    on_target: bool,
    bad: bool,
}

impl Flags {
    fn or(self, o: Flags) -> Flags {
        Flags {
            on_target: self.on_target | o.on_target,
            bad: self.bad | o.bad,
        }
    }
}

impl<const B: usize> Step<'_, B> {
    /// The continuous `alphahat`, the error and `a tanh(e)` of the block of
    /// edges from `k` from their local readings `(cross, dot)`; stores
    /// `alphahat`. `width` is `B` but for the last block of a chunk
    /// that is followed by another (whose edges it must not touch).
    #[inline(always)]
    fn edges(&mut self, k: usize, width: usize, cross: &Block<B>, dot: &Block<B>) -> Block<B> {
        let k0 = self.law.offsets[self.a0];
        let prev: Option<Block<B>> = (!self.first).then(|| load(self.ahat, k - k0, width));
        let last: Option<Block<B>> =
            (!self.first && !self.raw_prev.is_empty()).then(|| load(self.raw_prev, k - k0, width));
        let d: Block<B> = load(&self.pad.spacing, k, width);
        let w: Option<Block<B>> =
            (!self.law.unit_weights).then(|| load(&self.pad.weight, k, width));
        let (raw, cont, t) = edge_lanes(
            self.law.mode,
            cross,
            dot,
            prev.as_ref(),
            last.as_ref(),
            &d,
            w.as_ref(),
        );
        store(self.ahat, k - k0, width, &cont);
        if !self.raw_prev.is_empty() {
            store(self.raw_prev, k - k0, width, &raw);
        }
        t
    }

    /// The held commands of the block of agents from `a` (`width` of them
    /// real) from their `f_i`, and the hold.
    #[inline(always)]
    fn agents(
        &mut self,
        a: usize,
        width: usize,
        rx: &Block<B>,
        ry: &Block<B>,
        f: &Block<B>,
    ) -> Flags {
        // Two copies: a full block without a lane mask (per-lane `l < width`
        // tests keep LLVM from vectorising the whole block), the last block
        // with it.
        if width == B {
            self.agents_masked::<false>(a, width, rx, ry, f)
        } else {
            self.agents_masked::<true>(a, width, rx, ry, f)
        }
    }

    #[inline(always)]
    fn agents_masked<const MASK: bool>(
        &mut self,
        a: usize,
        width: usize,
        rx: &Block<B>,
        ry: &Block<B>,
        f: &Block<B>,
    ) -> Flags {
        let mut live = [true; B];
        if MASK {
            for (l, v) in live.iter_mut().enumerate() {
                *v = l < width;
            }
        }
        let law = self.law;
        let r2: Block<B> = load(&law.r2, a, B);
        let v0 = (self.v0.x, self.v0.y);
        let (ux, uy, zero) = command_lanes(&law.gains(), &r2, rx, ry, f, v0);
        let mut flags = Flags {
            on_target: any_live(&zero, &live),
            bad: false,
        };
        if let Some(h) = &mut self.hold {
            let (x, y): (Block<B>, Block<B>) = (load(self.xs, a, B), load(self.ys, a, B));
            let p_next = (h.p_next.x, h.p_next.y);
            let (nx, ny, far) = hold_lanes(h.dt, p_next, h.limit2, &x, &y, &ux, &uy);
            flags.bad = any_live(&far, &live);
            // Padding lanes keep their (finite) position.
            let (nx, ny) = if MASK {
                (
                    keep_unless_live(&nx, &x, &live),
                    keep_unless_live(&ny, &y, &live),
                )
            } else {
                (nx, ny)
            };
            let at = a - self.a0;
            store(h.xs, at, B, &nx);
            store(h.ys, at, B, &ny);
        }
        flags
    }
}

impl<const B: usize> Kernel for Step<'_, B> {
    type Output = Flags;

    #[inline(always)]
    fn run(mut self) -> Flags {
        let law = self.law;
        let mut flags = Flags::default();
        if law.one_edge_each {
            // One pass: agent i's only edge is edge i.
            let mut a = self.a0;
            while a < self.a1 {
                let width = B.min(self.a1 - a);
                let (xi, yi): (Block<B>, Block<B>) = (load(self.xs, a, B), load(self.ys, a, B));
                let (xj, yj): (Block<B>, Block<B>) = if law.ring && a + B < law.n {
                    (load(self.xs, a + 1, B), load(self.ys, a + 1, B))
                } else {
                    let index = if law.ring {
                        &self.pad.ring_tail[..]
                    } else {
                        &self.pad.dst[a..a + B]
                    };
                    (gather(self.xs, index, 0, B), gather(self.ys, index, 0, B))
                };
                let (rx, ry, cross, dot) =
                    readings_lanes((self.p0.x, self.p0.y), &xi, &yi, &xj, &yj);
                let t = self.edges(a, B, &cross, &dot);
                let f = law.one_edge_factors(&t);
                flags = flags.or(self.agents(a, width, &rx, &ry, &f));
                a += B;
            }
            return flags;
        }
        // Edges, a block at a time, then agents.
        let k0 = law.offsets[self.a0];
        let k1 = law.offsets[self.a1];
        let mut k = k0;
        // The chunk's edge slices reach past `k1` only for the last chunk
        // (into the padding): a chunk followed by another ends with a
        // partial block.
        let room = k0 + self.ahat.len();
        while k < k1 {
            let width = if k + B <= room { B } else { k1 - k };
            let (xi, yi): (Block<B>, Block<B>) = (
                gather(self.xs, &self.pad.src, k, width),
                gather(self.ys, &self.pad.src, k, width),
            );
            let (xj, yj): (Block<B>, Block<B>) = (
                gather(self.xs, &self.pad.dst, k, width),
                gather(self.ys, &self.pad.dst, k, width),
            );
            let (_, _, cross, dot) = readings_lanes((self.p0.x, self.p0.y), &xi, &yi, &xj, &yj);
            let t = self.edges(k, width, &cross, &dot);
            store(self.terms, k - k0, width, &t);
            k += width;
        }
        let mut a = self.a0;
        while a < self.a1 {
            let width = B.min(self.a1 - a);
            let f = law.spacing_factors(a, self.terms, k0);
            let (xi, yi): (Block<B>, Block<B>) = (load(self.xs, a, B), load(self.ys, a, B));
            let (mut rx, mut ry) = ([0.0; B], [0.0; B]);
            for l in 0..B {
                rx[l] = xi[l] - self.p0.x;
                ry[l] = yi[l] - self.p0.y;
            }
            flags = flags.or(self.agents(a, width, &rx, &ry, &f));
            a += B;
        }
        flags
    }
}

/// The sample instants: `t_k = k h`, the last one (`last_k`) the end of
/// the run (so the last interval may be shorter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Clock {
    pub h: f64,
    pub duration: f64,
    /// The last sample's index.
    pub last_k: u64,
}

impl Clock {
    /// The samples of a run of `duration` with period `h`.
    pub fn new(h: f64, duration: f64) -> Self {
        let full = (duration / h * (1.0 + 1e-12)).floor() as u64;
        let partial = duration - full as f64 * h > 1e-9 * h;
        let last_k = if partial { full + 1 } else { full };
        Clock {
            h,
            duration,
            last_k,
        }
    }

    /// The time of sample `k`.
    pub fn time(self, k: u64) -> f64 {
        if k >= self.last_k {
            self.duration
        } else {
            k as f64 * self.h
        }
    }

    /// The target at sample `k`: where it is (`cached`, the end of the
    /// last hold, when that is the same instant: a moving target costs a
    /// `sin` or two per evaluation), its velocity, and the hold that
    /// follows (`(dt, where it is at the end)`, none after the last).
    #[inline(always)]
    pub fn sample(
        self,
        sim: &Simulation,
        k: u64,
        cached: Option<(u64, Vec2)>,
    ) -> (f64, Vec2, Vec2, Option<(f64, Vec2)>) {
        let t = self.time(k);
        let p0 = match cached {
            Some((bits, p)) if bits == t.to_bits() => p,
            _ => sim.target().position(t),
        };
        let v0 = sim.target().velocity(t);
        let hold = (k < self.last_k).then(|| {
            let dt = self.time(k + 1) - t;
            (dt, sim.target().position(t + dt))
        });
        (t, p0, v0, hold)
    }
}

/// Where [`SmallRing`] stopped: sample `k` evaluated (its readings and
/// commands, and the hold that follows into the other buffers) but not yet
/// taken, exactly what the general loop has at that point of a sample.
struct Pending {
    k: u64,
    t: f64,
    p0: Vec2,
    hold: Option<(f64, Vec2)>,
    flags: Flags,
}

/// A ring of at most [`LANES`] agents (the paper's seven, the baseline's
/// small runs), sample after sample with its state in registers.
///
/// The general kernel is called once per sample, and for a formation of
/// one block that call, its loads and stores through memory (positions,
/// readings, the neighbours gathered back) were a large part of a step
/// that is a single chain of latencies. This one runs the samples `k_from`
/// up to `k_to` in one call, the positions, the tracked readings and the
/// last readings held in registers, the ring's neighbours a lane rotation;
/// it stops early at a sample whose flags are set (an agent on the target,
/// one that may have run away). The lanes compute exactly what the general
/// kernel's do ([`edge_lanes`], [`command_lanes`], [`hold_lanes`]), so the
/// bits are the same (tested).
struct SmallRing<'a> {
    law: &'a SoaLaw<'a>,
    sim: &'a Simulation,
    clock: Clock,
    limit2: f64,
    /// The desired spacings, `R_i^2`, and the weights (`None` for unit
    /// ones) of the block.
    d: Lanes,
    r2: Lanes,
    w: Option<Lanes>,
    /// The block's state at `k_from`, [`LANES`] long; on return the
    /// pending sample's (positions at the sample, its readings), with
    /// the held positions in `xs_next`, `ys_next`.
    xs: &'a mut [f64],
    ys: &'a mut [f64],
    ahat: &'a mut [f64],
    raw_prev: &'a mut [f64],
    xs_next: &'a mut [f64],
    ys_next: &'a mut [f64],
    k_from: u64,
    k_to: u64,
    /// The target at the end of the last hold (see [`Clock::sample`]).
    cached: Option<(u64, Vec2)>,
}

impl Kernel for SmallRing<'_> {
    type Output = Pending;

    #[inline(always)]
    fn run(self) -> Pending {
        let law = self.law;
        let n = law.n;
        let block = |v: &[f64]| -> Lanes { load(v, 0, LANES) };
        let (mut xs, mut ys) = (block(self.xs), block(self.ys));
        let (mut ahat, mut last) = (block(self.ahat), block(self.raw_prev));
        let mut live = [true; LANES];
        for (l, v) in live.iter_mut().enumerate() {
            *v = l < n;
        }
        let mut cached = self.cached;
        let mut k = self.k_from;
        loop {
            let (t, p0, v0, hold) = self.clock.sample(self.sim, k, cached);
            // Agent l measures agent l + 1, the last agent 0 (as the
            // general kernel's `ring_tail`, padding lanes too).
            let rotate = |v: &Lanes| -> Lanes {
                let mut r = [v[0]; LANES];
                for l in 0..LANES - 1 {
                    r[l] = if l + 1 < n { v[l + 1] } else { v[0] };
                }
                r
            };
            let (xj, yj) = (rotate(&xs), rotate(&ys));
            let (rx, ry, cross, dot) = readings_lanes((p0.x, p0.y), &xs, &ys, &xj, &yj);
            let first = k == 0;
            let (raw, cont, term) = edge_lanes(
                law.mode,
                &cross,
                &dot,
                (!first).then_some(&ahat),
                (!first).then_some(&last),
                &self.d,
                self.w.as_ref(),
            );
            let f = law.one_edge_factors(&term);
            let (ux, uy, zero) = command_lanes(&law.gains(), &self.r2, &rx, &ry, &f, (v0.x, v0.y));
            let on_target = any_live(&zero, &live);
            // The masked hold: with every lane live (eight agents) it is
            // the unmasked one's arithmetic.
            let (nx, ny, bad) = match hold {
                Some((dt, p_next)) => {
                    let (nx, ny, far) =
                        hold_lanes(dt, (p_next.x, p_next.y), self.limit2, &xs, &ys, &ux, &uy);
                    let nx = keep_unless_live(&nx, &xs, &live);
                    let ny = keep_unless_live(&ny, &ys, &live);
                    (nx, ny, any_live(&far, &live))
                }
                None => (xs, ys, false),
            };
            let flags = Flags { on_target, bad };
            ahat = cont;
            last = raw;
            if k >= self.k_to || hold.is_none() || flags.on_target || flags.bad {
                store(self.xs, 0, LANES, &xs);
                store(self.ys, 0, LANES, &ys);
                store(self.ahat, 0, LANES, &ahat);
                store(self.raw_prev, 0, LANES, &last);
                store(self.xs_next, 0, LANES, &nx);
                store(self.ys_next, 0, LANES, &ny);
                return Pending {
                    k,
                    t,
                    p0,
                    hold,
                    flags,
                };
            }
            // Taken: the held positions become the next sample's.
            (xs, ys) = (nx, ny);
            cached = hold.map(|(dt, p_next)| ((t + dt).to_bits(), p_next));
            k += 1;
        }
    }
}

/// Edges (padded) up to which a run on one thread tracks its readings from
/// the last ones ([`super::track`]) instead of by the reference's wrap: a
/// small formation's step is a chain of latencies and the wrap's division
/// sat on it whenever an `alphahat` had left `[0, 2pi)` (every step of a
/// random start; 11% of the seven-agent run), while for a swarm the block
/// is nearly always in range, the wrap is skipped, and the extra array
/// would only add memory traffic (3.5% at 10^5 agents).
pub(crate) const TRACK_BY_LAST_MAX: usize = 4096;

/// `v` cut at the chunks' starts (`start(c)` of each chunk after the
/// first), the last part taking the rest (the padding).
fn split_at_starts<'a>(
    v: &'a mut [f64],
    parts: &[(usize, usize)],
    start: impl Fn(usize) -> usize,
) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(parts.len());
    let mut rest = v;
    let mut at = 0;
    for &(_, a1) in &parts[..parts.len() - 1] {
        let end = start(a1);
        let (head, tail) = rest.split_at_mut(end - at);
        out.push(head);
        rest = tail;
        at = end;
    }
    out.push(rest);
    out
}

/// Runs the sampled closed loop with period `h` on the fast engine.
pub fn run(sim: &Simulation, h: f64, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
    let n = sim.problem().agents();
    let width = block_width(n, level_for(n));
    on_team_from_parallel_min(n, || run_in_blocks(width, sim, h, observer))
}

/// The SIMD level of a sampled run of `n` agents: AVX2 rather than
/// AVX-512 for a formation of one block of [`LANES`], as in the continuous
/// engine ([`SimdLevel::for_len`]; here within the noise, N = 7 68-74 µs
/// either way; at 16 agents AVX-512's wider blocks win).
fn level_for(n: usize) -> SimdLevel {
    SimdLevel::for_len(n, LANES)
}

/// [`run_blocks`] at the width `width`, one of [`LANES`], [`SWARM_BLOCK`]
/// and [`MAX_BLOCK`] (what [`block_width`] returns; any other is taken as
/// [`LANES`]).
fn run_in_blocks(
    width: usize,
    sim: &Simulation,
    h: f64,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    match width {
        MAX_BLOCK => run_blocks::<MAX_BLOCK>(sim, h, observer, true),
        SWARM_BLOCK => run_blocks::<SWARM_BLOCK>(sim, h, observer, true),
        _ => run_blocks::<LANES>(sim, h, observer, true),
    }
}

// A chunk of the parallel passes is whole blocks of every width (the hold
// stores whole blocks into the chunk's own slice).
const _: () = assert!(AGENT_CHUNK.is_multiple_of(MAX_BLOCK));

/// 16 lanes: the block of a run of 16 agents or more below AVX-512, and of
/// 16 to 31 agents at AVX-512.
const SWARM_BLOCK: usize = 2 * LANES;

/// The block width of a run of `n` agents at `level`: the widest of the
/// level's widths that the agents fill at least once (AVX-512: 32 lanes,
/// four vectors, [`MAX_BLOCK`]; AVX2 and the portable level's SSE2: 16,
/// four and eight vectors), else 16, else [`LANES`].
///
/// A step is, per block, a long chain of latencies (`atan2`, the
/// tracking, `tanh` and its division, the command, the hold) that one
/// vector at a time left unhidden; with several independent vectors in
/// every loop the CPU overlaps them. Padding a formation to a width it
/// does not fill adds work to the same chain. Measured on one thread
/// (pinned, best of ten batches; blocks of 8 -> the width chosen): N = 16
/// 118 -> 85 µs, N = 24 158 -> 151 µs, N = 32 200 -> 131 µs, N = 128
/// 693 -> 461 µs, N = 10^5 107 -> 76 ms (AVX-512; 16 lanes 89 ms, 64
/// lanes 84 ms); at N = 10^5, AVX2 143 -> 116 ms (32 lanes 115), portable
/// 194 -> 188 ms (32 lanes 233: spilled registers); N = 16 in 32 lanes
/// was 155 µs and N = 7 in 16 lanes 10% slower than in 8. The width
/// changes no result: a lane is one agent's or one edge's arithmetic
/// whatever block it is in (the tests compare every width, bit for bit).
pub fn block_width(n: usize, level: SimdLevel) -> usize {
    let widest = match level {
        SimdLevel::Avx512 => MAX_BLOCK,
        _ => SWARM_BLOCK,
    };
    if n >= widest {
        widest
    } else if n >= SWARM_BLOCK {
        SWARM_BLOCK
    } else {
        LANES
    }
}

/// [`run`] in blocks of `B` lanes (see [`block_width`]); `registers`:
/// a ring of one block of [`LANES`] runs in [`SmallRing`] between records
/// (the tests compare it with the general kernel).
// Kept whole on purpose: the loop mirrors the reference engine's sampled
// loop (`engine::run::run_sampled`) step for step (sample, on-target
// check, record, hold, runaway check), which the tests compare bit for
// bit, and it swaps its buffers in place on the hot path. Cut it only
// with the criterion bench (benches/) run before and after.
fn run_blocks<const B: usize>(
    sim: &Simulation,
    h: f64,
    observer: &mut dyn Observer,
    registers: bool,
) -> Result<RunReport, SimError> {
    let law = SoaLaw::new(sim)?;
    let level = level_for(law.n);
    let n = law.n;
    let cfg = sim.config();
    let record_every = cfg.record_every();
    let duration = cfg.duration;
    let clock = Clock::new(h, duration);
    let last_k = clock.last_k;

    let padded = Padded::<B>::new(&law);
    let n_pad = padded.n_pad;
    let e_pad = law.edges().div_ceil(B) * B;
    // Two position buffers: a step reads the sample's and writes the next.
    let mut xs = pad(sim.initial().iter().map(|p| p.x), n_pad);
    let mut ys = pad(sim.initial().iter().map(|p| p.y), n_pad);
    // Every slot of the other buffer (whole blocks, padding included) is
    // written by the hold before a step reads it; zeroed, so its pages are
    // first touched by the first step's chunks, in parallel for a swarm.
    let mut xs_next = vec![0.0; n_pad];
    let mut ys_next = vec![0.0; n_pad];
    let mut ahat = vec![0.0; e_pad];
    let parts = if n >= PARALLEL_MIN {
        chunks(&law)
    } else {
        vec![(0, n)]
    };
    let mut raw_prev = if parts.len() == 1 && e_pad <= TRACK_BY_LAST_MAX {
        vec![0.0; e_pad]
    } else {
        Vec::new()
    };
    let mut terms = if law.one_edge_each {
        Vec::new()
    } else {
        vec![0.0; e_pad]
    };
    let runaway = sim.runaway_distance();
    let limit2 = runaway_limit2(runaway);
    let mut metrics = MetricsTracker::new(cfg.tolerance);
    let mut stats = SolverStats::default();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;
    // The target's position at the end of the last hold, the next sample's
    // when the two instants are the same number (a moving target costs a
    // `sin` or two per evaluation).
    let mut p_cached: Option<(u64, Vec2)> = None;

    // A ring of one block runs in registers from record to record
    // ([`SmallRing`]); not when every sample is recorded, where it has no
    // run of samples to keep in registers and its call per sample cost
    // more than the general kernel's (the paper's run: 147 -> 156 µs).
    let small_ring = registers
        && B == LANES
        && law.ring
        && n <= LANES
        && !raw_prev.is_empty()
        && record_every > 1;
    let mut k = 0;
    while k <= last_k {
        let pending = small_ring.then(|| {
            // The next sample to record.
            let k_to = k.next_multiple_of(record_every).min(last_k);
            let ring = SmallRing {
                law: &law,
                sim,
                clock,
                limit2,
                d: load(&padded.spacing, 0, LANES),
                r2: load(&law.r2, 0, LANES),
                w: (!law.unit_weights).then(|| load(&padded.weight, 0, LANES)),
                xs: &mut xs,
                ys: &mut ys,
                ahat: &mut ahat,
                raw_prev: &mut raw_prev,
                xs_next: &mut xs_next,
                ys_next: &mut ys_next,
                k_from: k,
                k_to,
                cached: p_cached,
            };
            level.run(ring)
        });
        if let Some(p) = &pending {
            // The samples it took before the pending one.
            stats.rhs_evaluations += p.k - k;
            stats.steps += p.k - k;
            k = p.k;
        }
        let (t, p0, v0, hold) = match &pending {
            // (The velocity is the general kernel's input only.)
            Some(p) => (p.t, p.p0, Vec2::ZERO, p.hold),
            None => clock.sample(sim, k, p_cached),
        };
        t_end = t;
        let flags = if let Some(p) = &pending {
            p.flags
        } else if parts.len() == 1 {
            level.run(Step {
                law: &law,
                pad: &padded,
                xs: &xs,
                ys: &ys,
                p0,
                v0,
                a0: 0,
                a1: n,
                first: k == 0,
                ahat: &mut ahat,
                raw_prev: &mut raw_prev,
                terms: &mut terms,
                hold: hold.map(|(dt, p_next)| HoldTo {
                    dt,
                    p_next,
                    limit2,
                    xs: &mut xs_next,
                    ys: &mut ys_next,
                }),
            })
        } else {
            let edge_start = |a: usize| law.offsets[a];
            let ahat_parts = split_at_starts(&mut ahat, &parts, edge_start);
            // Parallel runs track without the last readings.
            debug_assert!(raw_prev.is_empty());
            let raw_parts = parts.iter().map(|_| <&mut [f64]>::default());
            let term_parts: Vec<&mut [f64]> = if terms.is_empty() {
                parts.iter().map(|_| <&mut [f64]>::default()).collect()
            } else {
                split_at_starts(&mut terms, &parts, edge_start)
            };
            let xn_parts = split_at_starts(&mut xs_next, &parts, |a| a);
            let yn_parts = split_at_starts(&mut ys_next, &parts, |a| a);
            let (xs, ys, law, padded) = (&xs, &ys, &law, &padded);
            let steps = parts
                .iter()
                .zip(ahat_parts.into_iter().zip(raw_parts))
                .zip(term_parts)
                .zip(xn_parts.into_iter().zip(yn_parts))
                .map(
                    move |(((&(a0, a1), (ahat, raw_prev)), terms), (xn, yn))| Step {
                        law,
                        pad: padded,
                        xs,
                        ys,
                        p0,
                        v0,
                        a0,
                        a1,
                        first: k == 0,
                        ahat,
                        raw_prev,
                        terms,
                        hold: hold.map(|(dt, p_next)| HoldTo {
                            dt,
                            p_next,
                            limit2,
                            xs: xn,
                            ys: yn,
                        }),
                    },
                )
                .collect::<Vec<_>>();
            team::map(steps, |s| level.run(s))
                .into_iter()
                .fold(Flags::default(), Flags::or)
        };
        if flags.on_target {
            let agent = (0..n)
                .find(|&i| {
                    let (dx, dy) = (xs[i] - p0.x, ys[i] - p0.y);
                    dx * dx + dy * dy == 0.0
                })
                .unwrap_or(0);
            divergence = Some(Divergence {
                t,
                agent: Some(agent + 1),
                reason: "landed on the target (its local frame is undefined)".into(),
            });
            break;
        }
        stats.rhs_evaluations += 1;
        if k % record_every == 0 || k == last_k {
            let view = StateView {
                t,
                target: p0,
                xs: &xs[..n],
                ys: &ys[..n],
                alphahat: &ahat[..law.edges()],
                problem: sim.problem(),
                angle_error: law.mode,
                active: None,
                robot: None,
            };
            metrics.update(&view);
            if observer.observe(&view).is_break() {
                observer_stopped = true;
                break;
            }
        }
        let Some((dt, p_next)) = hold else {
            break;
        };
        stats.steps += 1;
        std::mem::swap(&mut xs, &mut xs_next);
        std::mem::swap(&mut ys, &mut ys_next);
        p_cached = Some(((t + dt).to_bits(), p_next));
        if flags.bad {
            // The first agent in order, with the reference engine's reason.
            divergence = (0..n).find_map(|i| {
                let d = (Vec2::new(xs[i], ys[i]) - p_next).norm();
                Divergence::of_distance(t + dt, i, d, runaway)
            });
        }
        if let Some(d) = &divergence {
            t_end = d.t;
            break;
        }
        k += 1;
    }
    Ok(RunReport {
        robot: None,
        safety: None,
        mode: "sampled",
        engine: "fast",
        t_end,
        metrics: metrics.finish(),
        solver: stats,
        divergence,
        stopped_by_observer: observer_stopped,
        chattering: None,
        events: Vec::new(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::target::{Target, TargetMotion};
    use crate::topology::{Edge, Topology, TopologyPreset};
    use crate::{FormationSpec, Mode, Problem, SimulationConfig};
    use formctl_core::Gains;
    use rand::{RngExt, SeedableRng};
    use std::ops::ControlFlow;

    /// Every recorded state's bits.
    #[derive(Default, PartialEq, Debug)]
    struct Bits(Vec<u64>);

    impl Observer for Bits {
        fn observe(&mut self, s: &StateView<'_>) -> ControlFlow<()> {
            self.0.push(s.t.to_bits());
            let all = s.xs.iter().chain(s.ys).chain(s.alphahat);
            self.0.extend(all.map(|v| v.to_bits()));
            ControlFlow::Continue(())
        }
    }

    /// A random sampled problem of `n` agents on a ring (`general`: with
    /// extra weighted edges, so that agents measure several), a moving
    /// target, a start around it; records every `every` s of 6 s.
    pub(crate) fn problem(n: usize, general: bool, every: f64, seed: u64) -> Simulation {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let topology = if general {
            let mut edges: Vec<Edge> = (0..n)
                .map(|i| Edge {
                    i,
                    j: (i + 1) % n,
                    weight: 1.0,
                })
                .collect();
            for i in (0..n).step_by(3) {
                let j = (i + 2 + rng.random_range(0..n - 3)) % n;
                edges.push(Edge {
                    i,
                    j,
                    weight: rng.random_range(0.2..2.0),
                });
            }
            Topology::new(n, edges).unwrap()
        } else {
            Topology::preset(TopologyPreset::Ring, n).unwrap()
        };
        let radii = (0..n).map(|_| rng.random_range(1.0..3.0)).collect();
        let mut angles: Vec<f64> = (0..n)
            .map(|_| rng.random_range(0.0..formctl_core::TWO_PI))
            .collect();
        angles.sort_by(f64::total_cmp);
        // c above |mu| times the largest sum of an agent's weights (at
        // most 3): every f_i stays positive; lambda small enough for the
        // hold of 0.1 s (lambda f at most 0.65, the paper 1.05).
        let gains = Gains::new(0.1, 1.0, -1.0, 3.5).unwrap();
        let problem =
            Problem::new(gains, topology, &FormationSpec::Polar { radii, angles }).unwrap();
        let target = Target::new(TargetMotion::Circle {
            center: Vec2::new(0.5, -0.2),
            radius: 0.4,
            omega: 0.3,
            phase: 0.1,
        })
        .unwrap();
        let start = (0..n)
            .map(|_| Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)))
            .collect::<Vec<_>>();
        let cfg = SimulationConfig::new(Mode::Sampled { period: 0.1 }, 6.0, every).unwrap();
        Simulation::new(problem, target, start, cfg).unwrap()
    }

    /// Blocks of 8, 16 and 32 lanes give the same bits, on the ring (in
    /// one pass) and on a general graph (edges, then agents), small runs
    /// (tracking from the last reading) and swarms split across threads,
    /// recording every state or only the first and last.
    #[test]
    fn every_block_width_gives_the_same_bits() {
        for (n, general) in [
            (9, false),
            (70, false),
            (300, true),
            (PARALLEL_MIN + 77, false),
            (PARALLEL_MIN + 77, true),
        ] {
            for every in [0.1, 6.0] {
                let sim = problem(n, general, every, n as u64);
                let run = |width: usize| {
                    let mut bits = Bits::default();
                    let report = run_in_blocks(width, &sim, 0.1, &mut bits).unwrap();
                    (report, bits)
                };
                let (report, bits) = run(LANES);
                assert!(report.divergence.is_none(), "n {n}: {report:?}");
                assert_eq!(report.solver.steps, 60);
                for width in [SWARM_BLOCK, MAX_BLOCK] {
                    let (r, b) = run(width);
                    assert_eq!(r, report, "n {n}, general {general}, width {width}");
                    assert!(b == bits, "n {n}, general {general}, width {width}");
                }
            }
        }
    }

    /// A ring of one block in registers ([`SmallRing`]) gives the general
    /// kernel's bits: 2 to 8 agents, a moving and a fixed target, the
    /// three angle-error modes, a speed limit, records every few samples
    /// or only the first and last, a last interval cut short, and runs that
    /// run away (stopped at the same sample, with the same report).
    #[test]
    fn the_ring_in_registers_gives_the_general_kernels_bits() {
        use crate::variants::{LawVariant, Variants};
        use formctl_core::AngleError;
        let mut diverged = 0;
        for n in 2..=LANES {
            for case in 0..6 {
                let mut sim = problem(n, false, 0.3, 100 + n as u64);
                let mut law = LawVariant::default();
                match case {
                    1 => law.angle_error = AngleError::Wrapped,
                    2 => law.angle_error = AngleError::Shortest,
                    3 => law.max_speed = Some(0.5),
                    _ => {}
                }
                let variants = Variants {
                    law,
                    ..Variants::default()
                };
                sim = sim.with_variants(variants).unwrap();
                if case == 4 {
                    // A fixed target, records at 0 and T = 5.95 s (the
                    // last interval 0.05 s).
                    let cfg =
                        SimulationConfig::new(Mode::Sampled { period: 0.1 }, 5.95, 5.95).unwrap();
                    sim = Simulation::new(
                        sim.problem().clone(),
                        Target::fixed(Vec2::new(0.3, 0.1)),
                        sim.initial().to_vec(),
                        cfg,
                    )
                    .unwrap();
                }
                if case == 5 {
                    // Gains that make the hold unstable: the run runs away.
                    let p = sim.problem();
                    let gains = Gains::new(6.0, 1.0, -1.0, 3.5).unwrap();
                    let problem = Problem::new(
                        gains,
                        p.topology().clone(),
                        &FormationSpec::Polar {
                            radii: p.formation().radii().to_vec(),
                            angles: p.formation().angles().to_vec(),
                        },
                    )
                    .unwrap();
                    sim = Simulation::new(
                        problem,
                        sim.target().clone(),
                        sim.initial().to_vec(),
                        *sim.config(),
                    )
                    .unwrap();
                }
                let run = |registers: bool| {
                    let mut bits = Bits::default();
                    let report = run_blocks::<LANES>(&sim, 0.1, &mut bits, registers).unwrap();
                    (report, bits)
                };
                let (general, general_bits) = run(false);
                let (ring, ring_bits) = run(true);
                assert_eq!(ring, general, "n {n}, case {case}");
                assert!(ring_bits == general_bits, "n {n}, case {case}");
                assert!(ring_bits.0.len() > 2 * n, "n {n}, case {case}: records");
                diverged += usize::from(general.divergence.is_some());
            }
        }
        // The runaway case ran away for every size (so the early stop is
        // compared too).
        assert_eq!(diverged, LANES - 1);
    }

    /// [`SmallRing`] stops at the first flagged sample, pending, with the
    /// general kernel's flags for the same state: an agent put exactly on
    /// the target, an agent past the runaway bound, and none (then it runs
    /// to `k_to`, taking the samples before it).
    #[test]
    fn the_ring_in_registers_stops_where_the_flags_are() {
        let sim = problem(5, false, 6.0, 3);
        let law = SoaLaw::new(&sim).unwrap();
        let padded = Padded::<LANES>::new(&law);
        let clock = Clock {
            h: 0.1,
            duration: 6.0,
            last_k: 60,
        };
        for case in 0..3 {
            let mut xs = pad(sim.initial().iter().map(|p| p.x), LANES);
            let mut ys = pad(sim.initial().iter().map(|p| p.y), LANES);
            let (t, p0, v0, hold) = clock.sample(&sim, 7, None);
            let limit2 = if case == 1 { 1e-6 } else { runaway_limit2(1e6) };
            if case == 0 {
                (xs[2], ys[2]) = (p0.x, p0.y);
            }
            let mut ahat = vec![1.0; LANES];
            let mut raw_prev = vec![1.0; LANES];
            let (mut xn, mut yn) = (vec![0.0; LANES], vec![0.0; LANES]);
            let general = Step::<LANES> {
                law: &law,
                pad: &padded,
                xs: &xs,
                ys: &ys,
                p0,
                v0,
                a0: 0,
                a1: 5,
                first: false,
                ahat: &mut ahat.clone(),
                raw_prev: &mut raw_prev.clone(),
                terms: &mut [],
                hold: hold.map(|(dt, p_next)| HoldTo {
                    dt,
                    p_next,
                    limit2,
                    xs: &mut xn,
                    ys: &mut yn,
                }),
            }
            .run();
            let (xs0, ys0) = (xs.clone(), ys.clone());
            let pending = SmallRing {
                law: &law,
                sim: &sim,
                clock,
                limit2,
                d: load(&padded.spacing, 0, LANES),
                r2: load(&law.r2, 0, LANES),
                w: None,
                xs: &mut xs,
                ys: &mut ys,
                ahat: &mut ahat,
                raw_prev: &mut raw_prev,
                xs_next: &mut [0.0; LANES],
                ys_next: &mut [0.0; LANES],
                k_from: 7,
                k_to: 12,
                cached: None,
            }
            .run();
            assert_eq!(
                (general.on_target, general.bad),
                (case == 0, case == 1),
                "case {case}"
            );
            assert_eq!(
                (pending.flags.on_target, pending.flags.bad),
                (general.on_target, general.bad),
                "case {case}"
            );
            if case < 2 {
                // Stopped at the first sample, its state as it was.
                assert_eq!((pending.k, pending.t), (7, t), "case {case}");
                assert!(xs == xs0 && ys == ys0, "case {case}");
            } else {
                assert_eq!(pending.k, 12, "case {case}");
                assert!(xs != xs0, "case {case}");
            }
        }
    }

    /// The width: the widest of the level's that the agents fill.
    #[test]
    fn the_block_is_the_widest_the_agents_fill() {
        use SimdLevel::*;
        for (n, level, want) in [
            (1, Avx512, LANES),
            (15, Avx512, LANES),
            (16, Avx512, SWARM_BLOCK),
            (31, Avx512, SWARM_BLOCK),
            (32, Avx512, MAX_BLOCK),
            (10_000, Avx512, MAX_BLOCK),
            (15, Avx2, LANES),
            (16, Avx2, SWARM_BLOCK),
            (10_000, Avx2, SWARM_BLOCK),
            (10_000, Portable, SWARM_BLOCK),
        ] {
            assert_eq!(block_width(n, level), want, "n {n}, {level:?}");
        }
    }
}
