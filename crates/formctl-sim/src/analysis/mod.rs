//! What the paper leaves open or gets wrong, computed.
//!
//! * [`winding`]: whether the formation is reachable at all from given
//!   initial positions. With `alphahat_ij` continuous in time, the signed sum
//!   of `alphahat` around any cycle of the graph is constant (a whole number
//!   of turns fixed at `t = 0`); at the formation it must equal the signed
//!   sum of the `d_ij`. When the two differ, Theorem 1's conclusion cannot
//!   hold from that start: the loop settles with spacing errors left on the
//!   cycle.
//! * [`sampled_equilibrium`]: the relative equilibrium of the *true* hold
//!   map. `rho_i = R_i` is not a fixed point of the sampled loop when
//!   `mu != 0`; the settled radius is larger.
//! * [`hold_map_stability`] and [`stability_boundary`]: the local stability
//!   of that equilibrium, from the eigenvalues of the hold map's
//!   linearisation, and the largest period for which it holds — a different
//!   number from Theorem 2's sufficient `h_max`. The fast path ([`hold`]'s
//!   closed-form Jacobian, [`scan`]'s few periods) sits beside the clear
//!   one it is tested against ([`reference`]).

mod hold;
pub mod reference;
pub mod scan;

use crate::cycles::Forest;
use crate::problem::Problem;
use crate::variants::LawVariant;
use formctl_core::{TWO_PI, Vec2, alphahat};

/// One fundamental cycle whose initial winding differs from the formation's.
#[derive(Debug, Clone, PartialEq)]
pub struct WindingMismatch {
    /// The agents of the cycle in order (1-based); it closes back to the
    /// first. Edges are run from measuring to measured agent where the
    /// cycle follows them, against where it does not.
    pub cycle: Vec<usize>,
    /// Signed sum of `alphahat_ij(0)` around the cycle, in turns.
    pub initial_turns: i64,
    /// Signed sum of `d_ij` around the cycle, in turns.
    pub desired_turns: i64,
}

/// The winding check of a problem from initial positions.
#[derive(Debug, Clone, PartialEq)]
pub struct WindingReport {
    /// Whether every cycle's winding matches (always true on a graph
    /// without cycles, such as a chain or a star).
    pub consistent: bool,
    /// The fundamental cycles that do not match (at most `limit` of them).
    pub mismatches: Vec<WindingMismatch>,
    /// How many fundamental cycles were checked.
    pub cycles_checked: usize,
}

impl WindingReport {
    /// A sentence for a user.
    pub fn explain(&self) -> String {
        if self.consistent {
            return format!(
                "every cycle's initial winding matches the formation ({} independent cycle(s) checked)",
                self.cycles_checked
            );
        }
        let m = &self.mismatches[0];
        format!(
            "the formation cannot be reached from these initial positions: around the cycle {} the spacings alphahat start at {} turn(s) in all, the formation needs {}; with alphahat continuous in time that sum never changes, so the loop will settle with spacing errors on this cycle{}",
            crate::error::fmt_cycle(&m.cycle),
            m.initial_turns,
            m.desired_turns,
            if self.mismatches.len() > 1 {
                format!(" ({} mismatched cycles in all)", self.mismatches.len())
            } else {
                String::new()
            }
        )
    }
}

/// Checks every fundamental cycle: the whole turns of `alphahat_ij(0)`
/// (read from the initial positions around the target's start, in
/// `[0, 2pi)`) against those of `d_ij`. `O(N + E)`; at most `limit`
/// mismatches are listed.
pub fn winding(
    problem: &Problem,
    initial: &[Vec2],
    target_start: Vec2,
    limit: usize,
) -> WindingReport {
    let topology = problem.topology();
    let spacing = problem.formation().spacing();
    let angle = |p: Vec2| {
        let r = p - target_start;
        libm::atan2(r.y, r.x)
    };
    // Per edge: alphahat_ij(0) = theta_j - theta_i + 2 pi k_ij and
    // d_ij = d_j - d_i + 2 pi m_ij; the cycle sums are 2 pi sum(k) and
    // 2 pi sum(m), so compare the integers k - m around every cycle.
    let d = problem.formation().angles();
    let mut alpha0 = Vec::with_capacity(topology.edges().len());
    let mut turns = Vec::with_capacity(topology.edges().len());
    for (e, &d_ij) in topology.edges().iter().zip(spacing) {
        let (pi, pj) = (initial[e.i], initial[e.j]);
        let frame = formctl_core::LocalFrame::of_agent(pi, target_start);
        let a = match frame {
            Ok(f) => alphahat(f.measure_point(pi, target_start), f.measure_point(pi, pj)),
            Err(_) => 0.0,
        };
        alpha0.push(a);
        let k = ((a - (angle(pj) - angle(pi))) / TWO_PI).round();
        let m = ((d_ij - (d[e.j] - d[e.i])) / TWO_PI).round();
        turns.push(k - m);
    }
    let forest = Forest::new(topology);
    let phi = forest.potentials(&turns);
    let mut mismatches = Vec::new();
    let mut checked = 0;
    let mut consistent = true;
    for (k, e) in topology.edges().iter().enumerate() {
        if forest.is_tree_edge(k) {
            continue;
        }
        checked += 1;
        let residual = turns[k] - (phi[e.j] - phi[e.i]);
        if residual.round() != 0.0 {
            consistent = false;
            if mismatches.len() < limit {
                let cycle = forest.cycle(topology, k);
                let sum =
                    |v: &[f64]| cycle.edges.iter().map(|&(q, s)| s * v[q]).sum::<f64>() / TWO_PI;
                mismatches.push(WindingMismatch {
                    cycle: cycle.agents.iter().map(|a| a + 1).collect(),
                    initial_turns: sum(&alpha0).round() as i64,
                    desired_turns: sum(spacing).round() as i64,
                });
            }
        }
    }
    WindingReport {
        consistent,
        mismatches,
        cycles_checked: checked,
    }
}

/// How stiff the continuous law is for an explicit integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    /// The fastest linear rate of the closed loop (1/s): the radial rate
    /// `lambda gamma M max_i |R_i^2 - 3 rho_i^2|` at the start and at the
    /// formation (`rho_i = R_i`, `2 lambda gamma M R_i^2`), or the spacing
    /// consensus' `lambda mu^2 d_max` (with `M = c + |mu| d_max`, the bound
    /// of `f_i`).
    pub rate: f64,
    /// The fewest steps an explicit Runge-Kutta method needs over the
    /// duration to stay stable: `rate * duration / 3.3` (3.3 is about where
    /// Dormand-Prince 5(4)'s stability region meets the negative real axis).
    pub steps_estimate: f64,
}

/// The stiffness of the continuous law from `initial` over `duration`.
pub fn stiffness(
    problem: &Problem,
    initial: &[Vec2],
    target_start: Vec2,
    duration: f64,
) -> Stiffness {
    let g = problem.gains();
    let b = problem.bounds();
    let radii = problem.formation().radii();
    let mut radial = 0.0f64;
    for (p, r) in initial.iter().zip(radii) {
        let rho2 = (*p - target_start).norm_squared();
        radial = radial.max((r * r - 3.0 * rho2).abs()).max(2.0 * r * r);
    }
    let rate = (g.lambda() * g.gamma() * b.m * radial).max(g.lambda() * g.mu() * g.mu() * b.d_max);
    Stiffness {
        rate,
        steps_estimate: rate * duration / 3.3,
    }
}

/// The steps a continuous run needs to follow its target, when its
/// integrator sees the target's motion: the reference engine integrates
/// absolute positions, and either engine with a speed limit feeds the
/// target's velocity into the clip. For a target whose velocity turns at
/// `omega` ([`crate::Target::turn_rate`]) Dormand-Prince 5(4) holds its local
/// error `(omega h)^5` to the tolerance with steps of about `rtol^(1/5) /
/// omega`, so about
///
/// ```text
/// steps = 0.11 omega T rtol^(-1/5)
/// ```
///
/// over a duration `T`, the constant measured on
/// `scenarios/agent-failures.toml` (reference engine, rtol 1e-9, T = 60 s:
/// 41 611 steps at `omega = 100`, 410 296 at 1000, against 41 600 and
/// 416 000 by the formula; at `omega` of 1 and 10 the formation's own
/// dynamics set the steps, 2252 and 5423).
pub fn target_steps(omega: f64, duration: f64, rtol: f64) -> f64 {
    0.11 * omega * duration * libm::pow(rtol, -0.2)
}

/// The relative equilibrium of the true zero-order-hold map, static target.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledEquilibrium {
    /// The sampling period `h` (s).
    pub period: f64,
    /// The settled radius of each agent, `rho*_i`.
    pub radii: Vec<f64>,
    /// `rho*_i - R_i`.
    pub radial_offset: Vec<f64>,
    /// The angle the pattern turns per sample, `asin(h lambda mu c)` (rad).
    pub angle_per_sample: f64,
    /// The pattern's mean angular velocity, `asin(h lambda mu c) / h`
    /// (rad/s), against the continuous `lambda mu c`.
    pub rotation_rate: f64,
}

/// The settled state of the sampled loop at the formation (every spacing at
/// `d_ij`, so `f_i = c`), static target.
///
/// One hold moves agent i by `h u_i`, with `u_i = lambda rho f [gamma (R^2 -
/// rho^2) e_r + mu e_t]` in the radial/tangential basis, so
/// `rho_{k+1}^2 = rho_k^2 [(1 + a)^2 + b^2]` with `a = h lambda gamma c (R^2 -
/// rho_k^2)`, `b = h lambda mu c`. The radius is fixed when `(1 + a)^2 + b^2
/// = 1`, i.e. `1 + a = sqrt(1 - b^2)`:
///
/// ```text
/// rho*^2 = R^2 + (1 - sqrt(1 - (h lambda mu c)^2)) / (h lambda gamma c)
/// ```
///
/// larger than `R^2` whenever `mu != 0`; each hold then turns the agent by
/// `atan2(b, 1 + a) = asin(b)`, the same for every agent, so the spacings
/// stay at `d_ij`. `None` when `|h lambda mu c| >= 1` or `c <= 0` (no such
/// equilibrium).
pub fn sampled_equilibrium(problem: &Problem, period: f64) -> Option<SampledEquilibrium> {
    let g = problem.gains();
    let b = period * g.lambda() * g.mu() * g.c();
    if b.abs() >= 1.0 || g.c() <= 0.0 || period <= 0.0 {
        return None;
    }
    let kappa = period * g.lambda() * g.gamma() * g.c();
    // 1 - sqrt(1 - b^2) = b^2 / (1 + sqrt(1 - b^2)), without cancellation.
    let lift = b * b / (1.0 + (1.0 - b * b).sqrt()) / kappa;
    let radii: Vec<f64> = problem
        .formation()
        .radii()
        .iter()
        .map(|r| (r * r + lift).sqrt())
        .collect();
    let radial_offset = radii
        .iter()
        .zip(problem.formation().radii())
        .map(|(a, r)| a - r)
        .collect();
    Some(SampledEquilibrium {
        period,
        radii,
        radial_offset,
        angle_per_sample: libm::asin(b),
        rotation_rate: libm::asin(b) / period,
    })
}

/// The local stability of the sampled loop's relative equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldMapStability {
    /// The sampling period (s).
    pub period: f64,
    /// The largest modulus among the eigenvalues of the hold map's
    /// linearisation, the neutral rotation mode (eigenvalue 1) factored out.
    pub spectral_radius: f64,
    /// Whether it is below 1: the equilibrium is locally exponentially stable.
    pub stable: bool,
}

/// The spectral radius of the hold map's linearisation at its relative
/// equilibrium (the rotation factored out). `None` when no equilibrium
/// exists for this period.
pub fn hold_map_stability(problem: &Problem, period: f64) -> Option<HoldMapStability> {
    hold_map_stability_with(problem, period, &LawVariant::default(), 0.0)
}

/// [`hold_map_stability`] for the law's variant (the compensated hold uses
/// `Rtilde_i^2`, and its equilibrium is `R_i` itself) and a computation
/// delay `delay` (s, `0 <= delay <= period`; above 0 the hold map is
/// augmented with the held command, see [`delayed_hold_map_stability`]).
/// `None` when no equilibrium exists for this period.
pub fn hold_map_stability_with(
    problem: &Problem,
    period: f64,
    variant: &LawVariant,
    delay: f64,
) -> Option<HoldMapStability> {
    hold::HoldModel::new(problem, variant).stability(period, delay)
}

/// The relative equilibrium of the delayed loop (state: every position and
/// every held command) and its local stability. `None` when there is no
/// equilibrium near the formation or `delay` is outside `[0, period]`.
pub fn delayed_hold_map_stability(
    problem: &Problem,
    period: f64,
    variant: &LawVariant,
    delay: f64,
) -> Option<HoldMapStability> {
    let s = hold::HoldModel::new(problem, variant).delayed_spectrum(period, delay)?;
    Some(HoldMapStability {
        period,
        spectral_radius: s.rho,
        stable: s.stable(),
    })
}

/// How much work [`stability_boundary_with`] is, for a caller that must
/// decide whether to wait for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryWork {
    /// Every radius equal and no delay: one eigenvalue problem of size `N`
    /// (the Laplacian's) serves every period.
    pub structured: bool,
    /// The size of the dense eigenvalue problems (once when structured,
    /// per period otherwise).
    pub size: usize,
    /// Floating-point operations, estimated: about [`SCHUR_FLOPS`] `n^3`
    /// per eigenvalue problem of size `n`, [`TYPICAL_PERIODS`] of them when
    /// not structured.
    pub flops: f64,
}

/// The cost of the eigenvalues of a dense real matrix of size `n` by the
/// Francis QR iteration, in `n^3` floating-point operations (Golub and
/// Van Loan's count, about 10).
pub const SCHUR_FLOPS: f64 = 10.0;

/// About how many periods the scan evaluates (measured: 18 on rings of
/// 100 to 400 agents with unequal radii).
pub const TYPICAL_PERIODS: f64 = 20.0;

/// The work of the boundary of `problem` with a computation delay `delay`
/// (the compensated hold costs what the plain one does).
pub fn boundary_work(problem: &Problem, delay: f64) -> BoundaryWork {
    let n = problem.agents();
    let structured = delay == 0.0 && hold::equal_radii(problem);
    let size = match (structured, delay > 0.0) {
        (true, _) => n,
        (false, false) => 2 * n - 1,
        (false, true) => 4 * n - 1,
    };
    let once = SCHUR_FLOPS * (size as f64).powi(3);
    BoundaryWork {
        structured,
        size,
        flops: if structured {
            once
        } else {
            TYPICAL_PERIODS * once
        },
    }
}

/// The largest `h` such that the sampled loop's relative equilibrium is
/// locally stable for every period in `(0, h]`, from `1e-4` of where the
/// equilibrium ceases to exist (`|h lambda mu c| = 1`) up to there, to a
/// relative `1e-9` (see [`scan`]). `None` when even the smallest period is
/// unstable or no equilibrium exists. Cost: a few dozen spectra; with
/// equal radii each is `O(N)` after one eigenvalue problem of size `N`,
/// otherwise one dense eigenvalue problem of size `2N - 1`.
pub fn stability_boundary(problem: &Problem) -> Option<f64> {
    stability_boundary_with(problem, &LawVariant::default(), 0.0)
}

/// [`stability_boundary`] for the law's variant (the compensated hold's own
/// map) and a computation delay (s): periods below the delay are not
/// scanned, and a period whose compensated radius does not exist counts as
/// unstable.
pub fn stability_boundary_with(problem: &Problem, variant: &LawVariant, delay: f64) -> Option<f64> {
    let g = problem.gains();
    if g.c() <= 0.0 {
        return None;
    }
    let h_exist = 1.0 / (g.lambda() * g.mu().abs() * g.c());
    let lo = (h_exist * 1e-4).max(delay);
    if lo >= h_exist {
        return None;
    }
    // Where a spectrum gives only rho, the reference's grid ratio.
    let grid = if delay > 0.0 { 120.0 } else { 400.0 };
    let ratio = libm::pow(h_exist / lo, 1.0 / grid);
    let model = hold::HoldModel::new(problem, variant);
    scan::first_crossing(lo, h_exist * (1.0 - 1e-9), ratio, |h| {
        model.spectrum(h, delay)
    })
    .unwrap_or_else(|scan::Exhausted| reference::stability_boundary_with(problem, variant, delay))
}
