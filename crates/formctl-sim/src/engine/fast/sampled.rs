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

use super::{
    PARALLEL_MIN, SoaLaw, chunks, edge_terms, gather, load, mode_errors, neighbours, split_agents,
    split_edges, store, wrap_atan2_to_two_pi, wrap_to_pi,
};
use crate::engine::math;
use crate::engine::metrics::MetricsTracker;
use crate::engine::simd::{Kernel, LANES, Lanes, SimdLevel};
use crate::engine::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView};
use crate::error::SimError;
use formctl_core::Vec2;
use rayon::prelude::*;

/// One sample of the agents `a0..a1`: the edge pass over their edges, then
/// their commands. Returns whether one of them sits on the target.
struct Sample<'a> {
    law: &'a SoaLaw<'a>,
    xs: &'a [f64],
    ys: &'a [f64],
    p0: Vec2,
    v0: Vec2,
    a0: usize,
    a1: usize,
    first: bool,
    /// The chunk's edges, from `offsets[a0]`.
    ahat: &'a mut [f64],
    terms: &'a mut [f64],
    /// The chunk's agents, from `a0`.
    ux: &'a mut [f64],
    uy: &'a mut [f64],
}

impl Sample<'_> {
    /// The continuous `alphahat`, the error and `a tanh(e)` of a block of
    /// edges from their local readings `(cross, dot)`; stores `alphahat`.
    #[inline(always)]
    fn edges(&mut self, k: usize, width: usize, cross: &Lanes, dot: &Lanes) -> Lanes {
        let law = self.law;
        let k0 = law.offsets[self.a0];
        let mut raw: Lanes = [0.0; LANES];
        for l in 0..LANES {
            raw[l] = wrap_atan2_to_two_pi(math::atan2(cross[l], dot[l]));
        }
        let mut cont: Lanes = raw;
        if !self.first {
            let prev = load(self.ahat, k - k0, width);
            for l in 0..LANES {
                cont[l] = prev[l] + wrap_to_pi(raw[l] - prev[l]);
            }
        }
        store(self.ahat, k - k0, width, &cont);
        let d = load(law.spacing, k, width);
        let err = mode_errors(law.mode, &raw, &cont, &d);
        edge_terms(law, k, width, &err)
    }

    /// The held commands of a block of agents from their `f_i`; returns
    /// whether one of them sits on the target.
    #[inline(always)]
    fn agents(&mut self, a: usize, width: usize, rx: &Lanes, ry: &Lanes, f: &Lanes) -> bool {
        let law = self.law;
        let r2 = load(&law.r2, a, width);
        let vmax2 = law.max_speed * law.max_speed;
        let (mut ux, mut uy) = ([0.0; LANES], [0.0; LANES]);
        let mut zero = false;
        for l in 0..LANES {
            let rho2 = rx[l] * rx[l] + ry[l] * ry[l];
            let s = law.lambda * f[l];
            let radial = law.gamma * (r2[l] - rho2);
            let vx = s * (radial * rx[l] - law.mu * ry[l]) + self.v0.x;
            let vy = s * (radial * ry[l] + law.mu * rx[l]) + self.v0.y;
            let n2 = vx * vx + vy * vy;
            let clip = n2 > vmax2;
            let scale = if clip { law.max_speed / n2.sqrt() } else { 1.0 };
            ux[l] = if clip { scale * vx } else { vx };
            uy[l] = if clip { scale * vy } else { vy };
            zero |= rho2 == 0.0 && l < width;
        }
        let at = a - self.a0;
        store(self.ux, at, width, &ux);
        store(self.uy, at, width, &uy);
        zero
    }
}

impl Kernel for Sample<'_> {
    type Output = bool;

    #[inline(always)]
    fn run(mut self) -> bool {
        let law = self.law;
        let (p0x, p0y) = (self.p0.x, self.p0.y);
        let mut on_target = false;
        if law.one_edge_each {
            // One pass: agent i's only edge is edge i.
            let mut a = self.a0;
            while a < self.a1 {
                let width = LANES.min(self.a1 - a);
                let (xi, yi) = (load(self.xs, a, width), load(self.ys, a, width));
                let (xj, yj) = (
                    neighbours(law, self.xs, a, width),
                    neighbours(law, self.ys, a, width),
                );
                let (mut rx, mut ry, mut cross, mut dot) =
                    ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
                for l in 0..LANES {
                    rx[l] = xi[l] - p0x;
                    ry[l] = yi[l] - p0y;
                    let (rxj, ryj) = (xj[l] - p0x, yj[l] - p0y);
                    cross[l] = rx[l] * ryj - ry[l] * rxj;
                    dot[l] = rx[l] * rxj + ry[l] * ryj;
                }
                let t = self.edges(a, width, &cross, &dot);
                let mut sum = [0.0; LANES];
                for l in 0..LANES {
                    sum[l] = 0.0 + t[l];
                }
                let f = law.factors(&sum);
                on_target |= self.agents(a, width, &rx, &ry, &f);
                a += width;
            }
            return on_target;
        }
        // Edges, a block at a time, then agents.
        let k0 = law.offsets[self.a0];
        let k1 = law.offsets[self.a1];
        let mut k = k0;
        while k < k1 {
            let width = LANES.min(k1 - k);
            let (xi, yi) = (
                gather(self.xs, &law.src, k, width),
                gather(self.ys, &law.src, k, width),
            );
            let (xj, yj) = (
                gather(self.xs, &law.dst, k, width),
                gather(self.ys, &law.dst, k, width),
            );
            let (mut cross, mut dot) = ([0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let (rxi, ryi) = (xi[l] - p0x, yi[l] - p0y);
                let (rxj, ryj) = (xj[l] - p0x, yj[l] - p0y);
                cross[l] = rxi * ryj - ryi * rxj;
                dot[l] = rxi * rxj + ryi * ryj;
            }
            let t = self.edges(k, width, &cross, &dot);
            store(self.terms, k - k0, width, &t);
            k += width;
        }
        let mut a = self.a0;
        while a < self.a1 {
            let width = LANES.min(self.a1 - a);
            let f = law.spacing_factors(a, self.terms, k0);
            let (xi, yi) = (load(self.xs, a, width), load(self.ys, a, width));
            let (mut rx, mut ry) = ([0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                rx[l] = xi[l] - p0x;
                ry[l] = yi[l] - p0y;
            }
            on_target |= self.agents(a, width, &rx, &ry, &f);
            a += width;
        }
        on_target
    }
}

/// One hold of the agents of a chunk: `p += dt u`; returns whether one of
/// them is non-finite or farther than `runaway` from `p_next`.
struct Hold<'a> {
    xs: &'a mut [f64],
    ys: &'a mut [f64],
    ux: &'a [f64],
    uy: &'a [f64],
    dt: f64,
    p_next: Vec2,
    runaway: f64,
}

impl Kernel for Hold<'_> {
    type Output = bool;

    #[inline(always)]
    fn run(self) -> bool {
        let mut bad = false;
        for (((x, y), ux), uy) in self
            .xs
            .iter_mut()
            .zip(self.ys.iter_mut())
            .zip(self.ux)
            .zip(self.uy)
        {
            *x += self.dt * ux;
            *y += self.dt * uy;
            let (dx, dy) = (*x - self.p_next.x, *y - self.p_next.y);
            let d = (dx * dx + dy * dy).sqrt();
            bad |= d.is_nan() || d > self.runaway;
        }
        bad
    }
}

/// Runs the sampled closed loop with period `h` on the fast engine.
pub fn run(sim: &Simulation, h: f64, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
    let law = SoaLaw::new(sim)?;
    let level = SimdLevel::current();
    let n = law.n;
    let cfg = sim.config();
    let record_every = cfg.record_every();
    let duration = cfg.duration;
    let full = (duration / h * (1.0 + 1e-12)).floor() as u64;
    let partial = duration - full as f64 * h > 1e-9 * h;
    let last_k = if partial { full + 1 } else { full };
    let time_of = |k: u64| if k >= last_k { duration } else { k as f64 * h };

    let mut xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let mut ux = vec![0.0; n];
    let mut uy = vec![0.0; n];
    let mut ahat = vec![0.0; law.edges()];
    let mut terms = vec![0.0; law.edges()];
    let parts = if n >= PARALLEL_MIN {
        chunks(&law)
    } else {
        vec![(0, n)]
    };
    let runaway = sim.runaway_distance();
    let mut metrics = MetricsTracker::new(cfg.tolerance);
    let mut stats = SolverStats::default();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;

    for k in 0..=last_k {
        let t = time_of(k);
        t_end = t;
        let p0 = sim.target().position(t);
        let v0 = sim.target().velocity(t);
        // Sample: every agent measures and computes its command.
        let on_target = if parts.len() == 1 {
            level.run(Sample {
                law: &law,
                xs: &xs,
                ys: &ys,
                p0,
                v0,
                a0: 0,
                a1: n,
                first: k == 0,
                ahat: &mut ahat,
                terms: &mut terms,
                ux: &mut ux,
                uy: &mut uy,
            })
        } else {
            let ahat_parts = split_edges(&law, &parts, &mut ahat);
            let term_parts = split_edges(&law, &parts, &mut terms);
            let ux_parts = split_agents(&parts, &mut ux);
            let uy_parts = split_agents(&parts, &mut uy);
            let (xs, ys, law) = (&xs, &ys, &law);
            parts
                .iter()
                .zip(ahat_parts)
                .zip(term_parts)
                .zip(ux_parts.into_iter().zip(uy_parts))
                .map(move |(((&(a0, a1), ahat), terms), (ux, uy))| Sample {
                    law,
                    xs,
                    ys,
                    p0,
                    v0,
                    a0,
                    a1,
                    first: k == 0,
                    ahat,
                    terms,
                    ux,
                    uy,
                })
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|s| level.run(s))
                .reduce(|| false, |a, b| a | b)
        };
        if on_target {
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
                xs: &xs,
                ys: &ys,
                alphahat: &ahat,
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
        if k == last_k {
            break;
        }
        // Hold: constant global velocity over [t_k, t_{k+1}].
        let dt = time_of(k + 1) - t;
        let p_next = sim.target().position(t + dt);
        let bad = if parts.len() == 1 {
            level.run(Hold {
                xs: &mut xs,
                ys: &mut ys,
                ux: &ux,
                uy: &uy,
                dt,
                p_next,
                runaway,
            })
        } else {
            let xp = split_agents(&parts, &mut xs);
            let yp = split_agents(&parts, &mut ys);
            xp.into_iter()
                .zip(yp)
                .zip(parts.iter())
                .map(|((xs, ys), &(a0, a1))| Hold {
                    xs,
                    ys,
                    ux: &ux[a0..a1],
                    uy: &uy[a0..a1],
                    dt,
                    p_next,
                    runaway,
                })
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|s| level.run(s))
                .reduce(|| false, |a, b| a | b)
        };
        stats.steps += 1;
        if bad {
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
    }
    Ok(RunReport {
        robot: None,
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
