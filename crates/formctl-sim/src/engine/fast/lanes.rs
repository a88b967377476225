//! The lane arithmetic every fast kernel shares: the single-run engines,
//! whose lanes are agents or edges of one run, and the ensemble engine
//! ([`crate::engine::ensemble`]), whose lanes are runs.
//!
//! Each function computes a block of lanes with the same operations in the
//! same order whatever the lanes hold; a parameter is a [`PerLane`]: one
//! value for every lane (a single run's gain, `f64`) or one per lane (an
//! ensemble's runs, `&Block`). So a run gives the same bits alone or in an
//! ensemble's lane: this module is the one copy of the law's arithmetic
//! that the two share (the tests compare them bit for bit).

use super::{mode_errors, track, wrap_atan2_to_two_pi, wrap_to_pi_block};
use crate::engine::math;
use crate::engine::simd::Block;
use crate::variants::AngleError;

/// A parameter of the lane functions: the same value in every lane (`f64`,
/// a single run's), or one value per lane (`&Block`, one run per lane).
pub(crate) trait PerLane: Copy {
    /// The value in lane `l`.
    fn lane(self, l: usize) -> f64;
}

impl PerLane for f64 {
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
}

impl<const B: usize> PerLane for &Block<B> {
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self[l]
    }
}

/// The law's gains and speed limit, per lane (see [`PerLane`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LawGains<P> {
    pub lambda: P,
    pub gamma: P,
    pub mu: P,
    /// `INFINITY` in a lane without a limit.
    pub max_speed: P,
    /// Whether some lane has a limit (the clip's `sqrt` and division sit
    /// on the step's critical path, so it is left out when none has).
    pub limited: bool,
}

/// `f = c + mu sum` over a block.
#[inline(always)]
pub(crate) fn factors<const B: usize, P: PerLane>(c: P, mu: P, sum: &Block<B>) -> Block<B> {
    let mut f = [0.0; B];
    for l in 0..B {
        f[l] = c.lane(l) + mu.lane(l) * sum[l];
    }
    f
}

/// `f_i` of a block of agents that measure one agent each, from their one
/// edge term `t` (the sum `0 + t`, as the reference sums from zero: a `-0`
/// term gives `+0`).
#[inline(always)]
pub(crate) fn one_edge_factors<const B: usize, P: PerLane>(c: P, mu: P, t: &Block<B>) -> Block<B> {
    let mut sum = [0.0; B];
    for l in 0..B {
        sum[l] = 0.0 + t[l];
    }
    factors(c, mu, &sum)
}

/// The edge lanes of a sample: from the local readings `(cross, dot)` the
/// reading `raw = atan2(cross, dot)` in `[0, 2pi)`, the tracked continuous
/// `alphahat` `cont` (`raw` itself at the first sample, `prev` `None`;
/// from the last reading `last` when the run keeps it, else by the
/// reference's wrap of `raw - prev`), and the term `a tanh(e)` of the
/// mode's error against `d` (`w` the weights, `None` for unit ones).
/// Returns `(raw, cont, term)`.
#[inline(always)]
pub(crate) fn edge_lanes<const B: usize>(
    mode: AngleError,
    cross: &Block<B>,
    dot: &Block<B>,
    prev: Option<&Block<B>>,
    last: Option<&Block<B>>,
    d: &Block<B>,
    w: Option<&Block<B>>,
) -> (Block<B>, Block<B>, Block<B>) {
    let mut raw: Block<B> = [0.0; B];
    for l in 0..B {
        raw[l] = wrap_atan2_to_two_pi(math::atan2(cross[l], dot[l]));
    }
    let mut cont: Block<B> = raw;
    match (prev, last) {
        (None, _) => {}
        (Some(prev), None) => {
            // The reference's `prev + wrap_to_pi(raw - prev)`, the wrap
            // skipped when the whole block is in range.
            let mut step = [0.0; B];
            for l in 0..B {
                step[l] = raw[l] - prev[l];
            }
            let step = wrap_to_pi_block(&step);
            for l in 0..B {
                cont[l] = prev[l] + step[l];
            }
        }
        (Some(prev), Some(last)) => {
            for l in 0..B {
                cont[l] = track(prev[l], last[l], raw[l]);
            }
        }
    }
    let err = mode_errors(mode, &raw, &cont, d);
    (raw, cont, tanh_terms(&err, w))
}

/// `a tanh(e)` over a block (`w` the weights `a`, `None` when every one is
/// 1: `1 * x = x` exactly).
#[inline(always)]
pub(crate) fn tanh_terms<const B: usize>(e: &Block<B>, w: Option<&Block<B>>) -> Block<B> {
    let mut t = [0.0; B];
    for l in 0..B {
        t[l] = math::tanh(e[l]);
    }
    if let Some(w) = w {
        for l in 0..B {
            t[l] *= w[l];
        }
    }
    t
}

/// The local readings of a block of edges from the measuring agents'
/// positions `(xi, yi)` and the measured ones' `(xj, yj)`, the target at
/// `p0`: `r_i = p_i - p_0`, and `(r_i x r_j, r_i . r_j)`, whose `atan2` is
/// `alphahat`. Returns `(rx_i, ry_i, cross, dot)`.
#[inline(always)]
pub(crate) fn readings_lanes<const B: usize, P: PerLane>(
    p0: (P, P),
    xi: &Block<B>,
    yi: &Block<B>,
    xj: &Block<B>,
    yj: &Block<B>,
) -> (Block<B>, Block<B>, Block<B>, Block<B>) {
    let (mut rx, mut ry, mut cross, mut dot) = ([0.0; B], [0.0; B], [0.0; B], [0.0; B]);
    for l in 0..B {
        let (px, py) = (p0.0.lane(l), p0.1.lane(l));
        rx[l] = xi[l] - px;
        ry[l] = yi[l] - py;
        let (rxj, ryj) = (xj[l] - px, yj[l] - py);
        cross[l] = rx[l] * ryj - ry[l] * rxj;
        dot[l] = rx[l] * rxj + ry[l] * ryj;
    }
    (rx, ry, cross, dot)
}

/// The held commands of a block of agents at `r = (rx, ry)` from the
/// target, with `r2` their `R_i^2` and `f` their `f_i`:
/// `u = lambda f (gamma (R^2 - |r|^2) r + mu r^perp) + v_0`, clipped to
/// the speed limit where there is one; and which lanes are on the target
/// (`|r| = 0`).
#[inline(always)]
pub(crate) fn command_lanes<const B: usize, P: PerLane>(
    g: &LawGains<P>,
    r2: &Block<B>,
    rx: &Block<B>,
    ry: &Block<B>,
    f: &Block<B>,
    v0: (P, P),
) -> (Block<B>, Block<B>, [bool; B]) {
    let (mut ux, mut uy) = ([0.0; B], [0.0; B]);
    let mut zero = [false; B];
    for l in 0..B {
        let rho2 = rx[l] * rx[l] + ry[l] * ry[l];
        let s = g.lambda.lane(l) * f[l];
        let radial = g.gamma.lane(l) * (r2[l] - rho2);
        let mu = g.mu.lane(l);
        ux[l] = s * (radial * rx[l] - mu * ry[l]) + v0.0.lane(l);
        uy[l] = s * (radial * ry[l] + mu * rx[l]) + v0.1.lane(l);
        zero[l] = rho2 == 0.0;
    }
    if g.limited {
        for l in 0..B {
            let vmax = g.max_speed.lane(l);
            let vmax2 = vmax * vmax;
            let (vx, vy) = (ux[l], uy[l]);
            let n2 = vx * vx + vy * vy;
            // Never true without a limit (`vmax2` infinite).
            let clip = n2 > vmax2;
            let scale = if clip { vmax / n2.sqrt() } else { 1.0 };
            ux[l] = if clip { scale * vx } else { vx };
            uy[l] = if clip { scale * vy } else { vy };
        }
    }
    (ux, uy, zero)
}

/// The hold of a block: `p + dt u`, and which lanes may have run away: the
/// squared distance to the target's next position `p_next` not below
/// `limit2` (also true for NaN and infinity; the caller applies the exact
/// test to a flagged lane). No `sqrt` on the step's critical path.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn hold_lanes<const B: usize, P: PerLane>(
    dt: P,
    p_next: (P, P),
    limit2: P,
    x: &Block<B>,
    y: &Block<B>,
    ux: &Block<B>,
    uy: &Block<B>,
) -> (Block<B>, Block<B>, [bool; B]) {
    let (mut nx, mut ny) = ([0.0; B], [0.0; B]);
    let mut far = [false; B];
    for l in 0..B {
        let h = dt.lane(l);
        nx[l] = x[l] + h * ux[l];
        ny[l] = y[l] + h * uy[l];
        let (dx, dy) = (nx[l] - p_next.0.lane(l), ny[l] - p_next.1.lane(l));
        let d2 = dx * dx + dy * dy;
        far[l] = d2 >= limit2.lane(l) || d2.is_nan();
    }
    (nx, ny, far)
}

/// `next` in the `live` lanes, `now` in the others (which keep their
/// state).
#[inline(always)]
pub(crate) fn keep_unless_live<const B: usize>(
    next: &Block<B>,
    now: &Block<B>,
    live: &[bool; B],
) -> Block<B> {
    let mut out = [0.0; B];
    for l in 0..B {
        out[l] = if live[l] { next[l] } else { now[l] };
    }
    out
}

/// Whether a flag is set in one of the `live` lanes.
#[inline(always)]
pub(crate) fn any_live<const B: usize>(flags: &[bool; B], live: &[bool; B]) -> bool {
    let mut any = false;
    for l in 0..B {
        any |= flags[l] & live[l];
    }
    any
}

/// The continuous law's rates relative to the target of a block of agents
/// at `r = (rx, ry)`, with `r2` their `R_i^2` and `f` their `f_i`:
/// `r' = lambda f (gamma (R^2 - |r|^2) r + mu r^perp)` and
/// `theta' = lambda mu f` (no speed limit). Returns `(rx', ry', theta')`.
#[inline(always)]
pub(crate) fn relative_rates<const B: usize, P: PerLane>(
    g: &LawGains<P>,
    r2: &Block<B>,
    rx: &Block<B>,
    ry: &Block<B>,
    f: &Block<B>,
) -> (Block<B>, Block<B>, Block<B>) {
    let (mut vx, mut vy, mut vt) = ([0.0; B], [0.0; B], [0.0; B]);
    for l in 0..B {
        let (lambda, mu) = (g.lambda.lane(l), g.mu.lane(l));
        let rho2 = rx[l] * rx[l] + ry[l] * ry[l];
        let s = lambda * f[l];
        let radial = g.gamma.lane(l) * (r2[l] - rho2);
        vx[l] = s * (radial * rx[l] - mu * ry[l]);
        vy[l] = s * (radial * ry[l] + mu * rx[l]);
        vt[l] = (lambda * mu) * f[l];
    }
    (vx, vy, vt)
}
