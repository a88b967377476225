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
//!   number from Theorem 2's sufficient `h_max`.

use crate::config::Mode;
use crate::cycles::Forest;
use crate::problem::Problem;
use crate::variants::LawVariant;
use formctl_core::{TWO_PI, Vec2, alphahat};
use nalgebra::DMatrix;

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

/// The hold map in polar coordinates `(s_i = rho_i^2, alpha_i)`, static
/// target, spacings taken continuous around the formation:
/// `s' = s [(1 + kappa_i (R_i^2 - s))^2 + b_i^2]`,
/// `alpha' = alpha + atan2(b_i, 1 + kappa_i (R_i^2 - s))` with
/// `kappa_i = h lambda gamma f_i`, `b_i = h lambda mu f_i` and
/// `f_i = c + mu sum_j a_ij tanh(alpha_j - alpha_i - (d_j - d_i))`.
/// This is exact: a straight hold of a single integrator, written in polar form.
fn hold_map(problem: &Problem, period: f64, r2: &[f64], state: &[f64], out: &mut [f64]) {
    let g = problem.gains();
    let n = problem.agents();
    let d = problem.formation().angles();
    for i in 0..n {
        let (s, a) = (state[i], state[n + i]);
        let mut sum = 0.0;
        for e in problem.topology().measured_by(i) {
            let err = (state[n + e.j] - a) - (d[e.j] - d[i]);
            sum += e.weight * libm::tanh(err);
        }
        let f = g.c() + g.mu() * sum;
        let one_plus_a = 1.0 + period * g.lambda() * g.gamma() * f * (r2[i] - s);
        let b = period * g.lambda() * g.mu() * f;
        out[i] = s * (one_plus_a * one_plus_a + b * b);
        out[n + i] = a + libm::atan2(b, one_plus_a);
    }
}

/// The hold map with the common rotation factored out: the state is
/// `(s_1..s_N, alpha_2 - alpha_1, .., alpha_N - alpha_1)`. The map commutes
/// with rotations about the target, so this reduced map is exact, and its
/// Jacobian has the full one's eigenvalues except the neutral rotation mode.
fn reduced_hold_map(
    problem: &Problem,
    period: f64,
    r2: &[f64],
    z: &[f64],
    full: &mut [f64],
    out: &mut [f64],
) {
    let n = problem.agents();
    let mut x = vec![0.0; 2 * n];
    x[..n].copy_from_slice(&z[..n]);
    x[n] = 0.0;
    x[n + 1..].copy_from_slice(&z[n..]);
    hold_map(problem, period, r2, &x, full);
    out[..n].copy_from_slice(&full[..n]);
    for i in 1..n {
        out[n + i - 1] = full[n + i] - full[n];
    }
}

/// The spectral radius of `a` by Gelfand's formula, `lim ||A^k||^(1/k)`,
/// with `k = 2^40` reached by normalised repeated squaring: slower than an
/// eigenvalue solver but it cannot fail to converge. Accurate to about
/// `ln(k C) / k`, far below what a stability verdict needs.
fn spectral_radius_gelfand(a: &DMatrix<f64>) -> f64 {
    let mut m = a.clone();
    let mut log_scale = 0.0f64;
    let mut power = 1.0f64;
    for _ in 0..40 {
        let norm = m.norm();
        if norm == 0.0 || !norm.is_finite() {
            return if norm == 0.0 { 0.0 } else { f64::INFINITY };
        }
        m /= norm;
        log_scale += libm::log(norm) / power;
        m = &m * &m;
        power *= 2.0;
    }
    let norm = m.norm();
    if norm == 0.0 {
        return 0.0;
    }
    libm::exp(log_scale + libm::log(norm) / power)
}

/// Linearises the hold map at its relative equilibrium (central
/// differences of the exact map with the rotation factored out, step `1e-6`
/// relative) and returns its spectral radius. `None` when no equilibrium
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
    if delay > 0.0 {
        return delayed_hold_map_stability(problem, period, variant, delay);
    }
    let r2 = variant
        .radii_squared(problem, &Mode::Sampled { period })
        .ok()?;
    let eq = sampled_equilibrium(problem, period)?;
    let n = problem.agents();
    let m = 2 * n - 1;
    let d = problem.formation().angles();
    let mut z0 = vec![0.0; m];
    // The settled radius: rho*^2 = Rtilde^2 + lift (= R^2 with compensation).
    let lift = eq.radii[0] * eq.radii[0] - problem.formation().radii()[0].powi(2);
    for (slot, r) in z0.iter_mut().zip(&r2) {
        *slot = r + lift;
    }
    for i in 1..n {
        z0[n + i - 1] = d[i] - d[0];
    }
    let jac = jacobian(m, &z0, |z, out| {
        let mut full = vec![0.0; 2 * n];
        reduced_hold_map(problem, period, &r2, z, &mut full, out)
    });
    Some(HoldMapStability {
        period,
        spectral_radius: spectral_radius_of(jac, period),
        stable: false,
    })
    .map(|mut s| {
        s.stable = s.spectral_radius < 1.0;
        s
    })
}

/// Central differences of `map` at `z0` (step `1e-6` relative).
fn jacobian(m: usize, z0: &[f64], mut map: impl FnMut(&[f64], &mut [f64])) -> DMatrix<f64> {
    let mut jac = DMatrix::<f64>::zeros(m, m);
    let (mut plus, mut minus) = (vec![0.0; m], vec![0.0; m]);
    let mut z = z0.to_vec();
    for c in 0..m {
        let step = 1e-6 * z0[c].abs().max(1.0);
        z[c] = z0[c] + step;
        map(&z, &mut plus);
        z[c] = z0[c] - step;
        map(&z, &mut minus);
        z[c] = z0[c];
        for r in 0..m {
            jac[(r, c)] = (plus[r] - minus[r]) / (2.0 * step);
        }
    }
    jac
}

/// The spectral radius of a hold map's Jacobian `J`, from the eigenvalues
/// of `K = (J - I) / h`, well scaled however small `h` is (`J` itself is
/// then nearly the identity). The QR iteration is bounded (nalgebra's
/// default has no limit); where it does not converge (highly symmetric
/// formations have repeated eigenvalues), Gelfand's formula on `J` decides.
fn spectral_radius_of(jac: DMatrix<f64>, period: f64) -> f64 {
    let m = jac.nrows();
    let identity = DMatrix::<f64>::identity(m, m);
    let k = (&jac - &identity) / period;
    match nalgebra::linalg::Schur::try_new(k, 1e-13, 10_000) {
        Some(schur) => schur
            .complex_eigenvalues()
            .iter()
            .map(|z| (nalgebra::Complex::new(1.0, 0.0) + *z * period).norm())
            .fold(0.0, f64::max),
        None => spectral_radius_gelfand(&jac),
    }
}

/// One period of the sampled loop with a computation delay, static target
/// at the origin, in Cartesian coordinates: the state is every position
/// `p_i` and every held command `u_i` (global frame). At the sample each
/// agent computes `c_i` from the positions (the law with the spacing errors
/// taken on the branch nearest the formation); the held command applies for
/// `delay`, then `c_i` for `h - delay`: `p' = p + delay u + (h - delay) c`,
/// `u' = c`. Exact for single integrators.
fn delayed_period_map(
    problem: &Problem,
    period: f64,
    delay: f64,
    r2: &[f64],
    z: &[f64],
    out: &mut [f64],
) {
    let g = problem.gains();
    let n = problem.agents();
    let spacing = problem.formation().spacing();
    let edges = problem.topology().edges();
    let theta: Vec<f64> = (0..n)
        .map(|i| libm::atan2(z[2 * i + 1], z[2 * i]))
        .collect();
    let mut sum = vec![0.0; n];
    for (e, d) in edges.iter().zip(spacing) {
        let err = formctl_core::wrap_to_pi(theta[e.j] - theta[e.i] - d);
        sum[e.i] += e.weight * libm::tanh(err);
    }
    for i in 0..n {
        let (x, y) = (z[2 * i], z[2 * i + 1]);
        let rho2 = x * x + y * y;
        let f = g.c() + g.mu() * sum[i];
        let s = g.lambda() * f;
        let radial = g.gamma() * (r2[i] - rho2);
        let cx = s * (radial * x - g.mu() * y);
        let cy = s * (radial * y + g.mu() * x);
        let (ux, uy) = (z[2 * n + 2 * i], z[2 * n + 2 * i + 1]);
        out[2 * i] = x + delay * ux + (period - delay) * cx;
        out[2 * i + 1] = y + delay * uy + (period - delay) * cy;
        out[2 * n + 2 * i] = cx;
        out[2 * n + 2 * i + 1] = cy;
    }
}

/// The delayed map with the common rotation factored out: every vector
/// turned so that agent 1 lies on the positive x-axis, agent 1's `y`
/// (zero) dropped. The map commutes with rotations about the target, so
/// its fixed points are the relative equilibria.
fn reduced_delayed_map(
    problem: &Problem,
    period: f64,
    delay: f64,
    r2: &[f64],
    z: &[f64],
    out: &mut [f64],
) {
    let n = problem.agents();
    let mut full = vec![0.0; 4 * n];
    full[0] = z[0];
    full[1] = 0.0;
    full[2..].copy_from_slice(&z[1..]);
    let mut next = vec![0.0; 4 * n];
    delayed_period_map(problem, period, delay, r2, &full, &mut next);
    let a = libm::atan2(next[1], next[0]);
    let (c, s) = (libm::cos(a), libm::sin(a));
    for k in 0..2 * n {
        let (x, y) = (next[2 * k], next[2 * k + 1]);
        next[2 * k] = c * x + s * y;
        next[2 * k + 1] = -s * x + c * y;
    }
    out[0] = next[0];
    out[1..].copy_from_slice(&next[2..]);
}

/// The relative equilibrium of the delayed loop and its local stability:
/// the fixed point of the reduced delayed map by Newton's method (started
/// at the formation on the undelayed equilibrium radii, holding the
/// formation's own command), then the spectral radius of its Jacobian.
/// `None` when Newton's method does not converge (no equilibrium near the
/// formation) or `delay` is outside `[0, period]`.
pub fn delayed_hold_map_stability(
    problem: &Problem,
    period: f64,
    variant: &LawVariant,
    delay: f64,
) -> Option<HoldMapStability> {
    if !(0.0..=period).contains(&delay) {
        return None;
    }
    let r2 = variant
        .radii_squared(problem, &Mode::Sampled { period })
        .ok()?;
    let eq = sampled_equilibrium(problem, period)?;
    let n = problem.agents();
    let d = problem.formation().angles();
    let lift = eq.radii[0] * eq.radii[0] - problem.formation().radii()[0].powi(2);
    // Start: the formation turned so agent 1 is on the x-axis.
    let mut full = vec![0.0; 4 * n];
    for i in 0..n {
        let rho = (r2[i] + lift).sqrt();
        let a = d[i] - d[0];
        full[2 * i] = rho * libm::cos(a);
        full[2 * i + 1] = rho * libm::sin(a);
    }
    let mut held = vec![0.0; 4 * n];
    let zero_hold = full.clone();
    delayed_period_map(problem, period, 0.0, &r2, &zero_hold, &mut held);
    full[2 * n..].copy_from_slice(&held[2 * n..]);
    let m = 4 * n - 1;
    let mut z = vec![0.0; m];
    z[0] = full[0];
    z[1..].copy_from_slice(&full[2..]);
    let residual = |z: &[f64], out: &mut [f64]| {
        reduced_delayed_map(problem, period, delay, &r2, z, out);
        for (o, zi) in out.iter_mut().zip(z) {
            *o -= zi;
        }
    };
    let mut res = vec![0.0; m];
    for _ in 0..30 {
        residual(&z, &mut res);
        let norm = res.iter().map(|r| r * r).sum::<f64>().sqrt();
        let scale = z.iter().map(|v| v.abs()).fold(1.0, f64::max);
        if norm < 1e-13 * scale {
            break;
        }
        let j = jacobian(m, &z, |z, out| residual(z, out));
        let step = j.lu().solve(&nalgebra::DVector::from_column_slice(&res))?;
        for (zi, s) in z.iter_mut().zip(step.iter()) {
            *zi -= s;
        }
    }
    residual(&z, &mut res);
    let norm = res.iter().map(|r| r * r).sum::<f64>().sqrt();
    let tol = 1e-9 * z.iter().map(|v| v.abs()).fold(1.0, f64::max);
    if norm.is_nan() || norm >= tol {
        return None;
    }
    let jac = jacobian(m, &z, |z, out| {
        reduced_delayed_map(problem, period, delay, &r2, z, out)
    });
    let spectral_radius = spectral_radius_of(jac, period);
    Some(HoldMapStability {
        period,
        spectral_radius,
        stable: spectral_radius < 1.0,
    })
}

/// The largest `h` such that the sampled loop's relative equilibrium is
/// locally stable for every period in `(0, h]`: scans periods geometrically
/// up to where the equilibrium ceases to exist (`|h lambda mu c| = 1`), then
/// bisects the first loss of stability to a relative precision of `1e-6`.
/// `None` when even the smallest period scanned is unstable or no
/// equilibrium exists. Cost: a few hundred eigenvalue problems of size
/// `2N`, i.e. `O(N^3)` each — meant for formations, not swarms.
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
    let stable =
        |h: f64| hold_map_stability_with(problem, h, variant, delay).is_some_and(|s| s.stable);
    let lo0 = (h_exist * 1e-4).max(delay);
    if lo0 >= h_exist || !stable(lo0) {
        return None;
    }
    // The delayed map costs a Newton solve per period: a coarser scan.
    let steps = if delay > 0.0 { 120 } else { 400 };
    let ratio = libm::pow(h_exist / lo0, 1.0 / steps as f64);
    let mut lo = lo0;
    let mut hi = None;
    for k in 1..=steps {
        let h = (lo0 * ratio.powi(k)).min(h_exist * (1.0 - 1e-9));
        if stable(h) {
            lo = h;
        } else {
            hi = Some(h);
            break;
        }
    }
    let Some(mut hi) = hi else {
        // Stable all the way to where the equilibrium ceases to exist.
        return Some(lo);
    };
    while (hi - lo) > 1e-6 * lo {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::spectral_radius_gelfand;
    use nalgebra::DMatrix;

    #[test]
    fn gelfand_spectral_radius_matches_known_spectra() {
        // A rotation-scaling block: eigenvalues a +- ib.
        let m = DMatrix::from_row_slice(2, 2, &[0.6, -0.7, 0.7, 0.6]);
        assert!((spectral_radius_gelfand(&m) - (0.6f64.hypot(0.7))).abs() < 1e-9);
        // A Jordan block: non-normal, still 0.9.
        let j = DMatrix::from_row_slice(2, 2, &[0.9, 5.0, 0.0, 0.9]);
        assert!((spectral_radius_gelfand(&j) - 0.9).abs() < 1e-9);
        // Triangular, negative dominant eigenvalue, repeated entries.
        let t = DMatrix::from_row_slice(3, 3, &[0.5, 2.0, -1.0, 0.0, -0.95, 3.0, 0.0, 0.0, 0.5]);
        assert!((spectral_radius_gelfand(&t) - 0.95).abs() < 1e-9);
        assert_eq!(spectral_radius_gelfand(&DMatrix::zeros(3, 3)), 0.0);
    }
}
