//! An allocation-free Dormand-Prince 5(4) of our own, behind the same
//! [`Integrator`] trait as the `differential-equations` one.
//!
//! The method, its error estimate, its dense output and its step-size
//! control are those of Hairer, Norsett and Wanner's `DOPRI5` (Solving
//! Ordinary Differential Equations I, Sec. II.4 and II.5). All buffers are
//! allocated once per call of [`Integrator::integrate`]; a step allocates
//! nothing. It exists for two reasons: an independent second implementation
//! to check the first against (the engine tests run both), and an inner loop
//! that is allocation-free, as a robot-scale or swarm-scale run wants.

// The stage loops index several arrays at once; index loops read like the
// method's formulas.
#![allow(clippy::needless_range_loop)]

use super::integrator::{
    Dense, IntegrationEnd, IntegrationStats, Integrator, OdeSystem, StepLimits, StepSink,
    StepVerdict, min_step_error, step_budget_error,
};
use super::simd::{Kernel, LANES, SimdLevel};
use crate::engine::team;
use crate::error::SimError;

// Butcher tableau of Dormand and Prince (1980).
pub(crate) const C2: f64 = 1.0 / 5.0;
pub(crate) const C3: f64 = 3.0 / 10.0;
pub(crate) const C4: f64 = 4.0 / 5.0;
pub(crate) const C5: f64 = 8.0 / 9.0;
pub(crate) const A21: f64 = 1.0 / 5.0;
pub(crate) const A31: f64 = 3.0 / 40.0;
pub(crate) const A32: f64 = 9.0 / 40.0;
pub(crate) const A41: f64 = 44.0 / 45.0;
pub(crate) const A42: f64 = -56.0 / 15.0;
pub(crate) const A43: f64 = 32.0 / 9.0;
pub(crate) const A51: f64 = 19372.0 / 6561.0;
pub(crate) const A52: f64 = -25360.0 / 2187.0;
pub(crate) const A53: f64 = 64448.0 / 6561.0;
pub(crate) const A54: f64 = -212.0 / 729.0;
pub(crate) const A61: f64 = 9017.0 / 3168.0;
pub(crate) const A62: f64 = -355.0 / 33.0;
pub(crate) const A63: f64 = 46732.0 / 5247.0;
pub(crate) const A64: f64 = 49.0 / 176.0;
pub(crate) const A65: f64 = -5103.0 / 18656.0;
// The 5th-order weights (also the last stage: first same as last).
pub(crate) const A71: f64 = 35.0 / 384.0;
pub(crate) const A73: f64 = 500.0 / 1113.0;
pub(crate) const A74: f64 = 125.0 / 192.0;
pub(crate) const A75: f64 = -2187.0 / 6784.0;
pub(crate) const A76: f64 = 11.0 / 84.0;
// Differences between the 5th- and 4th-order weights: the error estimate.
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;
// Dense output of order 4 (Shampine's, as in DOPRI5's CONTD5).
pub(crate) const D1: f64 = -12715105075.0 / 11282082432.0;
pub(crate) const D3: f64 = 87487479700.0 / 32700410799.0;
pub(crate) const D4: f64 = -10690763975.0 / 1880347072.0;
pub(crate) const D5: f64 = 701980252875.0 / 199316789632.0;
pub(crate) const D6: f64 = -1453857185.0 / 822651844.0;
pub(crate) const D7: f64 = 69997945.0 / 29380423.0;

/// State sizes from which the stage loops run in parallel.
pub const PARALLEL_MIN: usize = 1 << 15;
/// State sizes from which the loops are called compiled for the CPU's
/// [`SimdLevel`]; below, a call per loop costs more than the wider vectors
/// save (the paper's 21 components ran 15% slower through it), so the loops
/// are inlined into the step and the whole integration is compiled for the
/// level instead ([`Integration`]; measured against the same loops at the
/// baseline level, pinned: the baseline's N = 12 104 -> 96 µs, N = 32 137
/// -> 112-118 µs, N = 64 546 -> 436-458 µs, N = 128 562 -> 464 µs, N = 7
/// and the paper's run unchanged).
pub const SIMD_MIN: usize = 512;
/// The fixed chunk of the parallel loops and of the error norm's partial
/// sums (components).
pub const CHUNK: usize = 1 << 12;

/// Dormand-Prince 5(4) with dense output, allocation-free stepping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrinceInPlace {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Step budget and smallest step.
    pub limits: StepLimits,
}

impl DormandPrinceInPlace {
    /// With the given tolerances and default limits.
    pub fn new(rtol: f64, atol: f64) -> Self {
        DormandPrinceInPlace {
            rtol,
            atol,
            limits: StepLimits::default(),
        }
    }

    /// `sqrt(sum_i (v_i / (atol + rtol max(|a_i|, |b_i|)))^2 / count)`
    /// (`count` the state's [`OdeSystem::norm_dimension`]), summed in
    /// chunks of [`CHUNK`] combined in order, each chunk in
    /// [`NORM_LANES`] interleaved partial sums (as [`finish_chunk`]).
    fn norm(&self, v: &[f64], a: &[f64], b: &[f64], count: usize) -> f64 {
        let partial = |c: usize| {
            let r = c * CHUNK..((c + 1) * CHUNK).min(v.len());
            let mut lanes = [0.0; NORM_LANES];
            for (i, ((&vi, &ai), &bi)) in v[r.clone()]
                .iter()
                .zip(&a[r.clone()])
                .zip(&b[r])
                .enumerate()
            {
                let sk = self.atol + self.rtol * ai.abs().max(bi.abs());
                let q = vi / sk;
                lanes[i % NORM_LANES] += q * q;
            }
            lane_sum(&lanes)
        };
        let chunks = v.len().div_ceil(CHUNK);
        let sum = if v.len() >= PARALLEL_MIN {
            let parts: Vec<f64> = team::map((0..chunks).collect(), partial);
            parts.iter().fold(0.0, |acc, p| acc + p)
        } else {
            (0..chunks).map(partial).fold(0.0, |acc, p| acc + p)
        };
        (sum / count.max(1) as f64).sqrt()
    }
}

/// `out = base + scale * sum_j coef_j v_j`, elementwise (the sum taken left
/// to right, as the method's formulas are written), in parallel chunks for
/// large states. Every slice is cut to `out`'s length first, so the loop
/// has no bounds checks and vectorises.
#[inline(always)]
fn combine<const K: usize>(
    level: SimdLevel,
    out: &mut [f64],
    base: Option<&[f64]>,
    scale: f64,
    coef: [f64; K],
    v: [&[f64]; K],
) {
    if out.len() >= PARALLEL_MIN {
        team::map(
            out.chunks_mut(CHUNK).enumerate().collect(),
            |(c, chunk): (usize, &mut [f64])| {
                let r = c * CHUNK..c * CHUNK + chunk.len();
                let v: [&[f64]; K] = std::array::from_fn(|j| &v[j][r.clone()]);
                level.run(CombineKernel {
                    out: chunk,
                    base: base.map(|b| &b[r.clone()]),
                    scale,
                    coef,
                    v,
                });
            },
        );
    } else if out.len() >= SIMD_MIN {
        level.run(CombineKernel {
            out,
            base,
            scale,
            coef,
            v,
        });
    } else {
        combine_serial(out, base, scale, &coef, &v);
    }
}

/// The loop of [`combine`] on one piece of the state.
#[inline(always)]
fn combine_serial<const K: usize>(
    out: &mut [f64],
    base: Option<&[f64]>,
    scale: f64,
    coef: &[f64; K],
    v: &[&[f64]; K],
) {
    let n = out.len();
    let v: [&[f64]; K] = std::array::from_fn(|j| &v[j][..n]);
    match base {
        Some(base) => {
            let base = &base[..n];
            for i in 0..n {
                let mut acc = coef[0] * v[0][i];
                for j in 1..K {
                    acc += coef[j] * v[j][i];
                }
                out[i] = base[i] + scale * acc;
            }
        }
        None => {
            for i in 0..n {
                let mut acc = coef[0] * v[0][i];
                for j in 1..K {
                    acc += coef[j] * v[j][i];
                }
                out[i] = scale * acc;
            }
        }
    }
}

/// [`combine`]'s loop on one chunk, as a [`Kernel`] so that it is compiled
/// for the chosen [`SimdLevel`]. The level changes no result: the loop
/// uses only exactly rounded operations, never contracted into fused
/// multiply-adds (see [`crate::engine::simd`]).
struct CombineKernel<'a, const K: usize> {
    out: &'a mut [f64],
    base: Option<&'a [f64]>,
    scale: f64,
    coef: [f64; K],
    v: [&'a [f64]; K],
}

impl<const K: usize> Kernel for CombineKernel<'_, K> {
    type Output = ();
    #[inline(always)]
    fn run(self) {
        combine_serial(self.out, self.base, self.scale, &self.coef, &self.v)
    }
}

/// [`finish_chunk`] as a [`Kernel`] (see [`CombineKernel`]).
struct FinishKernel<'a> {
    rtol: f64,
    atol: f64,
    h: f64,
    y: &'a [f64],
    y_new: &'a [f64],
    k: [&'a [f64]; 6],
    cont: [&'a mut [f64]; 5],
    q2: &'a mut [f64],
}

impl Kernel for FinishKernel<'_> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        finish_chunk(
            self.rtol, self.atol, self.h, self.y, self.y_new, self.k, self.cont, self.q2,
        )
    }
}

/// State dimensions up to which the combinations run on AVX2 rather than
/// AVX-512 ([`SimdLevel::for_len`]): the fast continuous engine's state of
/// one block of agents (three components each), whose step is a chain of
/// latencies (see `fast::continuous`).
const LATENCY_BOUND_DIM: usize = 3 * LANES;

/// The stage and dense-output storage of one integration.
struct Work {
    k: [Vec<f64>; 7],
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    err: Vec<f64>,
    /// `rcont1..rcont5` of the last accepted step.
    cont: [Vec<f64>; 5],
    dense: Vec<f64>,
    /// The error norm's partial sums, one per [`CHUNK`].
    partial: Vec<f64>,
    /// The instruction set the loops are compiled for.
    level: SimdLevel,
}

impl Work {
    fn new(n: usize, level: SimdLevel) -> Self {
        let v = || vec![0.0; n];
        Work {
            k: [v(), v(), v(), v(), v(), v(), v()],
            y_stage: v(),
            y_new: v(),
            err: v(),
            cont: [v(), v(), v(), v(), v()],
            dense: v(),
            partial: vec![0.0; n.div_ceil(CHUNK)],
            level,
        }
    }
}

/// The dense output of the last accepted step `[t, t + h]`.
struct StepDense<'a> {
    cont: &'a [Vec<f64>; 5],
    t: f64,
    h: f64,
}

impl StepDense<'_> {
    fn write(&self, theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        let n = out.len();
        let [c1, c2, c3, c4, c5] = self.cont;
        let (c1, c2, c3, c4, c5) = (&c1[..n], &c2[..n], &c3[..n], &c4[..n], &c5[..n]);
        for i in 0..n {
            out[i] = c1[i] + theta * (c2[i] + t1 * (c3[i] + theta * (c4[i] + t1 * c5[i])));
        }
    }
}

impl Dense for StepDense<'_> {
    fn at(&mut self, t: f64, out: &mut [f64]) {
        self.write(((t - self.t) / self.h).clamp(0.0, 1.0), out);
    }

    fn component(&mut self, t: f64, i: usize, _scratch: &mut [f64]) -> f64 {
        let theta = ((t - self.t) / self.h).clamp(0.0, 1.0);
        let t1 = 1.0 - theta;
        let [c1, c2, c3, c4, c5] = self.cont;
        c1[i] + theta * (c2[i] + t1 * (c3[i] + theta * (c4[i] + t1 * c5[i])))
    }
}

impl Integrator for DormandPrinceInPlace {
    fn integrate(
        &mut self,
        system: &dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError> {
        assert_eq!(
            y0.len(),
            system.dimension(),
            "a state of the system's length"
        );
        let level = SimdLevel::for_len(y0.len(), LATENCY_BOUND_DIM);
        let run = Integration {
            method: self,
            level,
            system,
            t0,
            y0,
            t1,
            outputs,
            sink,
        };
        if y0.len() < SIMD_MIN {
            // A small state's loops are inlined into the step (a call per
            // loop costs more than it saves): the whole integration is
            // compiled for the level instead, so that they are its vectors.
            level.run(run)
        } else {
            run.run()
        }
    }

    fn honours_norm_dimension(&self) -> bool {
        true
    }
}

/// One integration by [`DormandPrinceInPlace`], as a [`Kernel`] (see
/// [`SIMD_MIN`]).
struct Integration<'a> {
    method: &'a DormandPrinceInPlace,
    level: SimdLevel,
    system: &'a dyn OdeSystem,
    t0: f64,
    y0: &'a [f64],
    t1: f64,
    outputs: &'a [f64],
    sink: &'a mut dyn StepSink,
}

impl Kernel for Integration<'_> {
    type Output = Result<IntegrationEnd, SimError>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        let s = self;
        let start = (s.t0, s.y0);
        s.method
            .integrate_at(s.level, s.system, start, s.t1, s.outputs, s.sink)
    }
}

impl DormandPrinceInPlace {
    /// [`Integrator::integrate`] from `(t0, y0)`, its loops at `level`.
    #[inline(always)]
    fn integrate_at(
        &self,
        level: SimdLevel,
        system: &dyn OdeSystem,
        (t0, y0): (f64, &[f64]),
        t1: f64,
        outputs: &[f64],
        sink: &mut dyn StepSink,
    ) -> Result<IntegrationEnd, SimError> {
        let n = y0.len();
        let norm_count = system.norm_dimension();
        let mut w = Work::new(n, level);
        let mut y = y0.to_vec();
        let mut stats = IntegrationStats::default();
        let mut next = outputs.partition_point(|&t| t <= t0);
        let mut t = t0;
        system.rhs(t, &y, &mut w.k[0]);
        stats.evaluations += 1;
        let mut h = self.initial_step(system, t0, &y, t1, &mut w, &mut stats);
        // Lund's `fac_old^0.04`, computed when `fac_old` is set rather
        // than after the step's error: the same number, but its `pow` no
        // longer waits on the step's chain (the next step's stages
        // overlap it; a small formation's step is one chain of latencies).
        let mut fac_old_pow: f64 = libm::pow(1e-4, 0.04);
        let mut last_rejected = false;
        let mut steps = 0u64;
        while t < t1 {
            steps += 1;
            if steps > self.limits.max_steps {
                return Err(step_budget_error(t, &self.limits, Some(stats)));
            }
            let last = t + 1.01 * h >= t1;
            if last {
                h = t1 - t;
            } else if h < self.limits.min_step || !h.is_finite() {
                return Err(min_step_error(t, h, &self.limits, Some(stats)));
            }
            self.stages(system, t, h, &y, &mut w);
            stats.evaluations += 6;
            // One pass: the error norm, and the dense output this step has
            // if it is accepted (a rejected step's is overwritten by the
            // next: no one reads it).
            let err = self.finish(h, &y, &mut w, norm_count);
            if !err.is_finite() {
                stats.rejected += 1;
                last_rejected = true;
                h *= 0.2;
                continue;
            }
            // Hairer's step control with Lund's stabilisation (beta = 0.04).
            let fac11 = libm::pow(err, 0.17);
            let fac = (fac11 / fac_old_pow / 0.9).clamp(0.1, 5.0);
            let h_new = h / fac;
            if err > 1.0 {
                stats.rejected += 1;
                last_rejected = true;
                h /= (fac11 / 0.9).min(5.0);
                continue;
            }
            fac_old_pow = libm::pow(err.max(1e-4), 0.04);
            stats.accepted += 1;
            let t_new = if last { t1 } else { t + h };
            let mut dense = StepDense {
                cont: &w.cont,
                t,
                h,
            };
            let verdict = sink.step(t, t_new, &w.y_new, &mut dense);
            let (t_end, truncated) = match verdict {
                StepVerdict::Truncate(ts) if ts < t_new => (ts.max(t), true),
                _ => (t_new, false),
            };
            // The step's outputs, up to where it ends.
            while next < outputs.len() && outputs[next] <= t_end {
                let to = outputs[next];
                next += 1;
                let flow = if to == t_new && !truncated {
                    sink.output(to, &w.y_new)
                } else {
                    dense.at(to, &mut w.dense);
                    sink.output(to, &w.dense)
                };
                if flow.is_break() {
                    let yo = if to == t_new && !truncated {
                        w.y_new.clone()
                    } else {
                        w.dense.clone()
                    };
                    return Ok(IntegrationEnd {
                        t: to,
                        y: yo,
                        stopped: true,
                        stats,
                    });
                }
            }
            if truncated {
                // Restart at the switch: the state there, the right-hand
                // side of the other side of it (no first-same-as-last).
                dense.at(t_end, &mut w.dense);
                std::mem::swap(&mut y, &mut w.dense);
                t = t_end;
                system.rhs(t, &y, &mut w.k[0]);
                stats.evaluations += 1;
                h = h_new.min(h);
                last_rejected = false;
                continue;
            }
            std::mem::swap(&mut y, &mut w.y_new);
            w.k.swap(0, 6);
            t = t_new;
            if verdict == StepVerdict::Stop {
                return Ok(IntegrationEnd {
                    t,
                    y,
                    stopped: true,
                    stats,
                });
            }
            h = if last_rejected { h_new.min(h) } else { h_new };
            last_rejected = false;
        }
        Ok(IntegrationEnd {
            t,
            y,
            stopped: false,
            stats,
        })
    }
}

/// The end of a step on the components of one chunk: writes the dense
/// output's `rcont1..rcont5` (Hairer's CONTD5 coefficients) and returns the
/// chunk's `sum (err_i / sk_i)^2`, with
///
/// ```text
/// err_i = h sum_j e_j k_j,i          (the 5th- minus the 4th-order solution)
/// sk_i  = atol + rtol max(|y_i|, |y_new,i|)
/// ```
///
/// the same arithmetic, in the same order, as [`combine`] followed by
/// [`DormandPrinceInPlace::norm`]. CHUNK is a multiple of the lanes, so a
/// component falls in the same lane whatever the chunking.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn finish_chunk(
    rtol: f64,
    atol: f64,
    h: f64,
    y: &[f64],
    y_new: &[f64],
    k: [&[f64]; 6],
    cont: [&mut [f64]; 5],
    q2: &mut [f64],
) -> f64 {
    let n = y.len();
    let y_new = &y_new[..n];
    let [k0, k2, k3, k4, k5, k6] = k.map(|v| &v[..n]);
    let [c0, c1, c2, c3, c4] = cont;
    let (c0, c1, c2, c3, c4) = (
        &mut c0[..n],
        &mut c1[..n],
        &mut c2[..n],
        &mut c3[..n],
        &mut c4[..n],
    );
    // The squared scaled errors go to `q2` first and are summed after, in
    // `NORM_LANES` interleaved partial sums (component `i` into lane
    // `i % NORM_LANES`) added in lane order: both loops vectorise, which
    // one running sum in order would forbid.
    let q2 = &mut q2[..n];
    for i in 0..n {
        let mut e = E1 * k0[i];
        e += E3 * k2[i];
        e += E4 * k3[i];
        e += E5 * k4[i];
        e += E6 * k5[i];
        e += E7 * k6[i];
        let sk = atol + rtol * y[i].abs().max(y_new[i].abs());
        let q = h * e / sk;
        q2[i] = q * q;
        let ydiff = y_new[i] - y[i];
        let bspl = h * k0[i] - ydiff;
        c0[i] = y[i];
        c1[i] = ydiff;
        c2[i] = bspl;
        c3[i] = ydiff - h * k6[i] - bspl;
        let mut d = D1 * k0[i];
        d += D3 * k2[i];
        d += D4 * k3[i];
        d += D5 * k4[i];
        d += D6 * k5[i];
        d += D7 * k6[i];
        c4[i] = h * d;
    }
    lanes_of(q2)
}

/// `q` summed in [`NORM_LANES`] interleaved partial sums, combined by
/// [`lane_sum`].
#[inline(always)]
fn lanes_of(q: &[f64]) -> f64 {
    let mut lanes = [0.0; NORM_LANES];
    let mut blocks = q.chunks_exact(NORM_LANES);
    for b in &mut blocks {
        for l in 0..NORM_LANES {
            lanes[l] += b[l];
        }
    }
    for (l, v) in blocks.remainder().iter().enumerate() {
        lanes[l] += v;
    }
    lane_sum(&lanes)
}

/// The lanes of the error norm's interleaved partial sums.
pub(crate) const NORM_LANES: usize = 8;

/// `((l_0 + l_1) + (l_2 + l_3)) + ((l_4 + l_5) + (l_6 + l_7))`.
#[inline(always)]
pub(crate) fn lane_sum(l: &[f64; NORM_LANES]) -> f64 {
    ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
}

impl DormandPrinceInPlace {
    /// The error norm of the step just staged (`w.y_new`, `w.k`), as
    /// [`Self::norm`] of the combined error estimate, and its dense output
    /// in `w.cont`: one pass over the state instead of four, in parallel
    /// chunks of [`CHUNK`] for large states (partial sums combined in
    /// order, so the bits do not depend on the thread count).
    #[inline(always)]
    fn finish(&self, h: f64, y: &[f64], w: &mut Work, count: usize) -> f64 {
        let Work {
            k,
            y_new,
            cont,
            partial,
            err,
            level,
            ..
        } = w;
        let level = *level;
        let (rtol, atol) = (self.rtol, self.atol);
        let ks = [&k[0][..], &k[2], &k[3], &k[4], &k[5], &k[6]];
        let n = y.len();
        let [c0, c1, c2, c3, c4] = cont;
        if n >= PARALLEL_MIN {
            let pieces: Vec<_> = partial
                .iter_mut()
                .zip(c0.chunks_mut(CHUNK))
                .zip(c1.chunks_mut(CHUNK))
                .zip(c2.chunks_mut(CHUNK))
                .zip(c3.chunks_mut(CHUNK))
                .zip(c4.chunks_mut(CHUNK))
                .zip(err.chunks_mut(CHUNK))
                .map(|((((((p, o0), o1), o2), o3), o4), q2)| (p, o0, o1, o2, o3, o4, q2))
                .enumerate()
                .collect();
            team::map(pieces, |(c, (p, o0, o1, o2, o3, o4, q2))| {
                let r = c * CHUNK..c * CHUNK + o0.len();
                *p = level.run(FinishKernel {
                    rtol,
                    atol,
                    h,
                    y: &y[r.clone()],
                    y_new: &y_new[r.clone()],
                    k: ks.map(|v| &v[r.clone()]),
                    cont: [o0, o1, o2, o3, o4],
                    q2,
                });
            });
        } else {
            for (c, p) in partial.iter_mut().enumerate() {
                let r = c * CHUNK..((c + 1) * CHUNK).min(n);
                let kernel = FinishKernel {
                    rtol,
                    atol,
                    h,
                    y: &y[r.clone()],
                    y_new: &y_new[r.clone()],
                    k: ks.map(|v| &v[r.clone()]),
                    cont: [
                        &mut c0[r.clone()],
                        &mut c1[r.clone()],
                        &mut c2[r.clone()],
                        &mut c3[r.clone()],
                        &mut c4[r.clone()],
                    ],
                    q2: &mut err[r.clone()],
                };
                *p = if n >= SIMD_MIN {
                    level.run(kernel)
                } else {
                    kernel.run()
                };
            }
        }
        let sum = partial.iter().fold(0.0, |acc, p| acc + p);
        (sum / count.max(1) as f64).sqrt()
    }

    /// The six new stages of a step from `(t, y)` with size `h` (`k[0]` is
    /// `f(t, y)` already); leaves the 5th-order solution in `w.y_new` and
    /// `f(t + h, y_new)` in `k[6]`.
    #[inline(always)]
    fn stages(&self, system: &dyn OdeSystem, t: f64, h: f64, y: &[f64], w: &mut Work) {
        let Work {
            k,
            y_stage,
            y_new,
            level,
            ..
        } = w;
        let level = *level;
        combine(level, y_stage, Some(y), h, [A21], [&k[0]]);
        system.rhs(t + C2 * h, y_stage, &mut k[1]);
        combine(level, y_stage, Some(y), h, [A31, A32], [&k[0], &k[1]]);
        system.rhs(t + C3 * h, y_stage, &mut k[2]);
        combine(
            level,
            y_stage,
            Some(y),
            h,
            [A41, A42, A43],
            [&k[0], &k[1], &k[2]],
        );
        system.rhs(t + C4 * h, y_stage, &mut k[3]);
        combine(
            level,
            y_stage,
            Some(y),
            h,
            [A51, A52, A53, A54],
            [&k[0], &k[1], &k[2], &k[3]],
        );
        system.rhs(t + C5 * h, y_stage, &mut k[4]);
        combine(
            level,
            y_stage,
            Some(y),
            h,
            [A61, A62, A63, A64, A65],
            [&k[0], &k[1], &k[2], &k[3], &k[4]],
        );
        system.rhs(t + h, y_stage, &mut k[5]);
        combine(
            level,
            y_new,
            Some(y),
            h,
            [A71, A73, A74, A75, A76],
            [&k[0], &k[2], &k[3], &k[4], &k[5]],
        );
        system.rhs(t + h, y_new, &mut k[6]);
    }

    /// Hairer's HINIT: a first step from the sizes of `y`, `f` and an
    /// estimate of the second derivative. Uses `k[1]` and `y_stage` as
    /// scratch.
    fn initial_step(
        &self,
        system: &dyn OdeSystem,
        t0: f64,
        y: &[f64],
        t1: f64,
        w: &mut Work,
        stats: &mut IntegrationStats,
    ) -> f64 {
        let span = t1 - t0;
        let count = system.norm_dimension();
        let dnf = self.norm(&w.k[0], y, y, count);
        let dny = self.norm(y, y, y, count);
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * dny / dnf
        };
        h = h.min(span);
        for i in 0..y.len() {
            w.y_stage[i] = y[i] + h * w.k[0][i];
        }
        let (k0, rest) = w.k.split_at_mut(1);
        system.rhs(t0 + h, &w.y_stage, &mut rest[0]);
        stats.evaluations += 1;
        for i in 0..y.len() {
            w.err[i] = rest[0][i] - k0[0][i];
        }
        let der2 = self.norm(&w.err, y, y, count) / h;
        let der = der2.max(dnf);
        let h1 = if der <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            libm::pow(0.01 / der, 0.2)
        };
        (100.0 * h).min(h1).min(span)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The fused end of a step ([`DormandPrinceInPlace::finish`]) against
    /// the clear path it replaced: the error estimate by [`combine`], its
    /// norm by [`DormandPrinceInPlace::norm`], the dense coefficients by
    /// their formulas. Same bits, serial and parallel, at every SIMD level.
    #[test]
    fn the_fused_step_end_equals_the_clear_path() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let method = DormandPrinceInPlace::new(1e-7, 1e-10);
        for n in [1, 7, 21, SIMD_MIN + 13, 3 * CHUNK + 5, PARALLEL_MIN + 77] {
            let mut w = Work::new(n, SimdLevel::current());
            let mut v = || -> Vec<f64> { (0..n).map(|_| rng.random_range(-3.0..3.0)).collect() };
            let y = v();
            w.y_new = v();
            for j in 0..7 {
                w.k[j] = v();
            }
            let h = 0.037;
            let mut err = vec![0.0; n];
            combine(
                SimdLevel::Portable,
                &mut err,
                None,
                h,
                [E1, E3, E4, E5, E6, E7],
                [&w.k[0], &w.k[2], &w.k[3], &w.k[4], &w.k[5], &w.k[6]],
            );
            let want_norm = method.norm(&err, &y, &w.y_new, n);
            let mut c4 = vec![0.0; n];
            combine(
                SimdLevel::Portable,
                &mut c4,
                None,
                h,
                [D1, D3, D4, D5, D6, D7],
                [&w.k[0], &w.k[2], &w.k[3], &w.k[4], &w.k[5], &w.k[6]],
            );
            for level in SimdLevel::supported() {
                w.level = level;
                let norm = method.finish(h, &y, &mut w, n);
                assert_eq!(norm.to_bits(), want_norm.to_bits(), "n = {n}, {level:?}");
                for i in 0..n {
                    let ydiff = w.y_new[i] - y[i];
                    let bspl = h * w.k[0][i] - ydiff;
                    let want = [y[i], ydiff, bspl, ydiff - h * w.k[6][i] - bspl, c4[i]];
                    for (c, want) in want.iter().enumerate() {
                        assert_eq!(w.cont[c][i].to_bits(), want.to_bits(), "n = {n}, c{c}");
                    }
                }
            }
        }
    }

    /// The interleaved lanes of the norm: a sum of squares of small
    /// integers is exact in any order, so it must equal the closed form
    /// `n (n + 1) (2n + 1) / 6`, whatever the chunking and the tail.
    #[test]
    fn the_norm_sums_every_component_once() {
        let method = DormandPrinceInPlace::new(0.0, 1.0);
        for n in [1usize, 8, 9, CHUNK - 1, CHUNK + 3, PARALLEL_MIN + 5] {
            let v: Vec<f64> = (1..=n).map(|i| i as f64).collect();
            let zeros = vec![0.0; n];
            let norm = method.norm(&v, &zeros, &zeros, v.len());
            let sum = (n * (n + 1) * (2 * n + 1) / 6) as f64;
            assert_eq!(norm, (sum / n as f64).sqrt(), "n = {n}");
        }
    }

    /// `y' = f(t)` for the tests of the limits: `decay` is `-y`, `blow_up`
    /// is `y^2` from `y(0) = 1` (`y = 1 / (1 - t)`, infinite at `t = 1`).
    struct Scalar {
        blow_up: bool,
    }

    impl OdeSystem for Scalar {
        fn dimension(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = if self.blow_up { y[0] * y[0] } else { -y[0] };
        }
    }

    struct Quiet;

    impl StepSink for Quiet {
        fn output(&mut self, _t: f64, _y: &[f64]) -> std::ops::ControlFlow<()> {
            std::ops::ControlFlow::Continue(())
        }
        fn step(&mut self, _: f64, _: f64, _: &[f64], _: &mut dyn Dense) -> StepVerdict {
            StepVerdict::Continue
        }
    }

    /// The budget counts every attempt: with 50 steps the integration stops
    /// after exactly 50 (accepted plus rejected), having evaluated 6 per
    /// attempt plus 2, and says so in its error.
    #[test]
    fn the_step_budget_stops_after_exactly_that_many_steps() {
        let mut method = DormandPrinceInPlace::new(1e-10, 1e-12);
        method.limits = StepLimits {
            max_steps: 50,
            min_step: 1e-12,
        };
        // `y' = -y` from `y(0) = 1` up to `t1`.
        let decay = |method: &mut DormandPrinceInPlace, t1: f64| {
            method.integrate(&Scalar { blow_up: false }, 0.0, &[1.0], t1, &[], &mut Quiet)
        };
        let err = decay(&mut method, 1e6).unwrap_err();
        let SimError::Integrator { t, reason, work } = err else {
            panic!("{err:?}");
        };
        let work = work.expect("the work done");
        assert_eq!(work.accepted + work.rejected, 50, "{work:?}");
        assert_eq!(work.evaluations, 6 * 50 + 2, "{work:?}");
        assert!(t > 0.0 && t < 1e6, "{t}");
        assert!(reason.contains("step budget of 50"), "{reason}");
        // One more step of budget than needed: it finishes.
        let needed = decay(&mut DormandPrinceInPlace::new(1e-10, 1e-12), 1.0).unwrap();
        let steps = needed.stats.accepted + needed.stats.rejected;
        method.limits.max_steps = steps;
        let end = decay(&mut method, 1.0).unwrap();
        assert_eq!(end.t, 1.0);
        assert!((end.y[0] - (-1.0f64).exp()).abs() < 1e-9, "{}", end.y[0]);
    }

    /// Towards a blow-up the step shrinks to the smallest allowed, and the
    /// integration stops there, at the singularity, with its work.
    #[test]
    fn the_smallest_step_stops_a_blow_up_at_it() {
        let mut method = DormandPrinceInPlace::new(1e-8, 1e-10);
        method.limits = StepLimits::for_run(1_000_000, 2.0);
        let err = method
            .integrate(&Scalar { blow_up: true }, 0.0, &[1.0], 2.0, &[], &mut Quiet)
            .unwrap_err();
        let SimError::Integrator { t, reason, work } = err else {
            panic!("{err:?}");
        };
        assert!(reason.contains("the step size fell to"), "{reason}");
        // At the singularity, to the tolerance of the integrated solution.
        assert!((t - 1.0).abs() < 1e-6, "{t}");
        let work = work.expect("the work done");
        assert!(work.accepted > 10 && work.accepted < 100_000, "{work:?}");
    }
}
