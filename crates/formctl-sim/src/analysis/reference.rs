//! The clear implementation of the hold map's stability, kept as the
//! reference the fast one ([`super::stability_boundary`]) is tested against.
//!
//! Everything here is the direct reading of the maths: the Jacobian by
//! central differences of the exact map, every eigenvalue by nalgebra's
//! Schur decomposition, and a geometric scan of 400 periods (120 with a
//! delay) before a bisection. Cost: a few hundred eigenvalue problems of
//! size `2N - 1`, each after `2 (2N - 1)` evaluations of the map; 153 s at
//! 200 agents. Use it in tests and to check the fast path, not in `check`.

use super::{HoldMapStability, sampled_equilibrium};
use crate::config::Mode;
use crate::problem::Problem;
use crate::variants::LawVariant;
use nalgebra::DMatrix;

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
pub(super) fn reduced_hold_map(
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
pub(super) fn spectral_radius_gelfand(a: &DMatrix<f64>) -> f64 {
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

/// [`super::hold_map_stability_with`], the reference's way (above: central
/// differences; a delay goes to [`delayed_hold_map_stability`]).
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
pub(super) fn jacobian(
    m: usize,
    z0: &[f64],
    mut map: impl FnMut(&[f64], &mut [f64]),
) -> DMatrix<f64> {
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
pub(super) fn delayed_period_map(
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
pub(super) fn reduced_delayed_map(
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

/// [`super::stability_boundary_with`], the reference's way (the scan above;
/// 120 periods with a delay).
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
