//! The hold map's linearisation in closed form and its spectrum, for the
//! scan of [`super::scan`]. The clear version of the same is
//! [`super::reference`]; the tests hold the two to the same `h*`.
//!
//! In polar coordinates `(s_i = rho_i^2, alpha_i)` one hold of agent i is
//! `s' = s Q`, `alpha' = alpha + atan2(b, P)` with `P = 1 + kappa (R_i^2 -
//! s)`, `kappa = h lambda gamma f_i`, `b = h lambda mu f_i`, `Q = P^2 + b^2`
//! and `f_i = c + mu sum_j a_ij tanh(alpha_j - alpha_i - (d_j - d_i))`. Its
//! Jacobian is `J = I + h K`, with `K`'s entries (divided by `h` by hand,
//! so that nothing cancels however small `h` is):
//!
//! ```text
//! (ds'/ds - 1)/h   = lambda gamma f (R^2 - s)(P + 1) + h lambda^2 mu^2 f^2 - 2 s P lambda gamma f
//! ds'/df / h       = 2 s (P lambda gamma (R^2 - s) + b lambda mu)
//! dalpha'/ds / h   = b lambda gamma f / Q
//! dalpha'/df / h   = (P lambda mu - b lambda gamma (R^2 - s)) / Q
//! df_i/dalpha_j    = mu a_ij sech^2(e_ij),  df_i/dalpha_i = -sum_j of those
//! ```
//!
//! `K` has `O(N + E)` nonzero entries. When every radius is the same, the
//! four per-agent factors are the same for every agent and `K` is a
//! polynomial in `L = df/dalpha = -mu Lap` (`Lap` the weighted Laplacian):
//! its eigenvalues are those of the 2 x 2 blocks `[[k_ss, k_sf l], [k_as,
//! k_af l]]`, one per eigenvalue `l` of `L`, which are found once for all
//! periods. Otherwise the reduced `K` (size `2N - 1`) is solved densely.

use super::reference::{jacobian, reduced_delayed_map, spectral_radius_gelfand};
use super::scan::Spectrum;
use super::{HoldMapStability, sampled_equilibrium};
use crate::config::Mode;
use crate::problem::Problem;
use crate::variants::LawVariant;
use nalgebra::{Complex, DMatrix};
use std::cell::OnceCell;

/// The Schur decomposition's tolerance and iteration limit (as the
/// reference's).
const SCHUR_EPS: f64 = 1e-13;
const SCHUR_ITERATIONS: usize = 10_000;

/// One problem under one law variant: what every period's spectrum shares.
pub(super) struct HoldModel<'a> {
    problem: &'a Problem,
    variant: &'a LawVariant,
    /// The eigenvalues of `L = df/dalpha` at the formation, when every
    /// radius is equal (`None` inside: not equal, or the solver failed).
    laplacian: OnceCell<Option<Vec<Complex<f64>>>>,
}

/// The four factors of one agent's rows of `K`.
#[derive(Debug, Clone, Copy)]
struct Rows {
    ss: f64,
    sf: f64,
    a_s: f64,
    af: f64,
}

impl Rows {
    /// At squared radius `s`, `r2 = R_i^2` (or `Rtilde_i^2`), `f = f_i`.
    fn at(problem: &Problem, period: f64, s: f64, r2: f64, f: f64) -> Rows {
        let g = problem.gains();
        let (lg, lm) = (g.lambda() * g.gamma(), g.lambda() * g.mu());
        let p = 1.0 + period * lg * f * (r2 - s);
        let b = period * lm * f;
        let q = p * p + b * b;
        Rows {
            ss: lg * f * (r2 - s) * (p + 1.0) + period * lm * lm * f * f - 2.0 * s * p * lg * f,
            sf: 2.0 * s * (p * lg * (r2 - s) + b * lm),
            a_s: b * lg * f / q,
            af: (p * lm - b * lg * (r2 - s)) / q,
        }
    }
}

impl<'a> HoldModel<'a> {
    pub(super) fn new(problem: &'a Problem, variant: &'a LawVariant) -> Self {
        HoldModel {
            problem,
            variant,
            laplacian: OnceCell::new(),
        }
    }

    /// The stability at `period`, with a computation delay (`None`: no
    /// equilibrium).
    pub(super) fn stability(&self, period: f64, delay: f64) -> Option<HoldMapStability> {
        let s = self.spectrum(period, delay)?;
        Some(HoldMapStability {
            period,
            spectral_radius: s.rho,
            stable: s.stable(),
        })
    }

    /// The spectrum of the reduced map at `period` (`None`: no equilibrium).
    pub(super) fn spectrum(&self, period: f64, delay: f64) -> Option<Spectrum> {
        if delay > 0.0 {
            return self.delayed_spectrum(period, delay);
        }
        let p = self.problem;
        let r2 = self
            .variant
            .radii_squared(p, &Mode::Sampled { period })
            .ok()?;
        let eq = sampled_equilibrium(p, period)?;
        let lift = eq.radii[0] * eq.radii[0] - p.formation().radii()[0].powi(2);
        match self.laplacian() {
            Some(l) => Some(self.structured(l, period, r2[0] + lift, r2[0])),
            None => Some(self.dense(period, &r2, lift)),
        }
    }

    /// The eigenvalues of `L = -mu Lap`, once, when every radius is equal.
    fn laplacian(&self) -> Option<&[Complex<f64>]> {
        self.laplacian
            .get_or_init(|| {
                if !equal_radii(self.problem) {
                    return None;
                }
                laplacian_eigenvalues(self.problem)
            })
            .as_deref()
    }

    /// Every radius equal: the eigenvalues of the 2 x 2 blocks, the
    /// rotation mode (`l = 0`'s eigenvalue 0) left out.
    fn structured(&self, l: &[Complex<f64>], period: f64, s: f64, r2: f64) -> Spectrum {
        let c = self.problem.gains().c();
        let k = Rows::at(self.problem, period, s, r2, c);
        let zero = (0..l.len())
            .min_by(|&x, &y| l[x].norm().total_cmp(&l[y].norm()))
            .unwrap_or(0);
        let mut eig = Vec::with_capacity(2 * l.len());
        for (idx, &ell) in l.iter().enumerate() {
            if idx == zero {
                eig.push((k.ss, 0.0));
                continue;
            }
            let (big, small) = block_eigenvalues(k, ell);
            eig.push((big.re, big.im));
            eig.push((small.re, small.im));
        }
        Spectrum::of_generator(eig, period)
    }

    /// The reduced `K` (state `(s_1..s_N, alpha_2 - alpha_1, ..)`), solved
    /// densely.
    fn dense(&self, period: f64, r2: &[f64], lift: f64) -> Spectrum {
        let k = reduced_generator(self.problem, period, r2, lift);
        generator_spectrum(k, period)
    }

    /// With a computation delay: the relative equilibrium in closed form
    /// ([`delayed_equilibrium`]), then the Jacobian of the reference's
    /// reduced delayed map by central differences.
    pub(super) fn delayed_spectrum(&self, period: f64, delay: f64) -> Option<Spectrum> {
        if !(0.0..=period).contains(&delay) {
            return None;
        }
        let p = self.problem;
        let r2 = self
            .variant
            .radii_squared(p, &Mode::Sampled { period })
            .ok()?;
        let z = delayed_equilibrium(p, period, delay, &r2)?;
        let m = z.len();
        let mut res = vec![0.0; m];
        reduced_delayed_map(p, period, delay, &r2, &z, &mut res);
        let norm = res
            .iter()
            .zip(&z)
            .map(|(r, v)| (r - v).powi(2))
            .sum::<f64>()
            .sqrt();
        if norm.is_nan() || norm >= 1e-9 * z.iter().map(|v| v.abs()).fold(1.0, f64::max) {
            return None;
        }
        let jac = jacobian(m, &z, |z, out| {
            reduced_delayed_map(p, period, delay, &r2, z, out)
        });
        let k = (jac - DMatrix::<f64>::identity(m, m)) / period;
        Some(generator_spectrum(k, period))
    }
}

/// The eigenvalues of `K`, or `rho` by Gelfand's formula on `I + h K` when
/// the Schur decomposition does not converge.
fn generator_spectrum(k: DMatrix<f64>, period: f64) -> Spectrum {
    match nalgebra::linalg::Schur::try_new(k.clone(), SCHUR_EPS, SCHUR_ITERATIONS) {
        Some(schur) => Spectrum::of_generator(
            schur.complex_eigenvalues().iter().map(|z| (z.re, z.im)),
            period,
        ),
        None => {
            let m = k.nrows();
            let jac = DMatrix::<f64>::identity(m, m) + k * period;
            Spectrum {
                rho: spectral_radius_gelfand(&jac),
                boundary: None,
            }
        }
    }
}

/// The two eigenvalues of `[[k_ss, k_sf l], [k_as, k_af l]]`, the larger
/// in modulus first, the smaller as `det / larger` (no cancellation).
fn block_eigenvalues(k: Rows, ell: Complex<f64>) -> (Complex<f64>, Complex<f64>) {
    let half_trace = (Complex::new(k.ss, 0.0) + ell * k.af) * 0.5;
    let det = ell * (k.ss * k.af - k.sf * k.a_s);
    let root = (half_trace * half_trace - det).sqrt();
    let (plus, minus) = (half_trace + root, half_trace - root);
    let big = if plus.norm() >= minus.norm() {
        plus
    } else {
        minus
    };
    let small = if big.norm() > 0.0 {
        det / big
    } else {
        Complex::new(0.0, 0.0)
    };
    (big, small)
}

/// Whether every radius is the first one to `1e-12` relative (a polygon
/// given by its points has radii that differ in the last bits).
pub(super) fn equal_radii(problem: &Problem) -> bool {
    let radii = problem.formation().radii();
    radii
        .iter()
        .all(|r| (r - radii[0]).abs() <= 1e-12 * radii[0])
}

/// The eigenvalues of `L = df/dalpha = -mu Lap` at the formation, `Lap`
/// the weighted Laplacian (`Lap_ii = sum_j a_ij`, `Lap_ij = -a_ij`): by
/// the symmetric solver when the weights are symmetric, by Schur
/// otherwise; `None` when that does not converge.
fn laplacian_eigenvalues(problem: &Problem) -> Option<Vec<Complex<f64>>> {
    let t = problem.topology();
    let n = problem.agents();
    let mu = problem.gains().mu();
    let mut lap = DMatrix::<f64>::zeros(n, n);
    let mut symmetric = true;
    for e in t.edges() {
        lap[(e.i, e.i)] += e.weight;
        lap[(e.i, e.j)] -= e.weight;
        symmetric &= t
            .edge_index(e.j, e.i)
            .is_some_and(|k| t.edges()[k].weight == e.weight);
    }
    let eig: Vec<Complex<f64>> = if symmetric {
        nalgebra::linalg::SymmetricEigen::try_new(lap, SCHUR_EPS, SCHUR_ITERATIONS)?
            .eigenvalues
            .iter()
            .map(|&x| Complex::new(x, 0.0))
            .collect()
    } else {
        nalgebra::linalg::Schur::try_new(lap, SCHUR_EPS, SCHUR_ITERATIONS)?
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect()
    };
    Some(eig.into_iter().map(|l| l * -mu).collect())
}

/// The reduced `K = (J - I) / h` in closed form, at the relative
/// equilibrium (`s_i = r2_i + lift`, `alpha_i = d_i - d_1`); the state is
/// `(s_1..s_N, alpha_2 - alpha_1, .., alpha_N - alpha_1)`, so the `alpha`
/// rows are agent i's minus agent 1's and agent 1's `alpha` column is
/// dropped.
pub(super) fn reduced_generator(
    problem: &Problem,
    period: f64,
    r2: &[f64],
    lift: f64,
) -> DMatrix<f64> {
    let g = problem.gains();
    let n = problem.agents();
    let d = problem.formation().angles();
    let alpha = |j: usize| (j > 0).then(|| n + j - 1);
    // Agent i's rows of the full K, each as (reduced column, value).
    let agent_rows = |i: usize, s_row: &mut Vec<(usize, f64)>, a_row: &mut Vec<(usize, f64)>| {
        let edges = problem.topology().measured_by(i);
        let errs: Vec<f64> = edges
            .iter()
            .map(|e| ((d[e.j] - d[0]) - (d[i] - d[0])) - (d[e.j] - d[i]))
            .collect();
        let sum: f64 = edges
            .iter()
            .zip(&errs)
            .map(|(e, x)| e.weight * libm::tanh(*x))
            .sum();
        let k = Rows::at(problem, period, r2[i] + lift, r2[i], g.c() + g.mu() * sum);
        s_row.clear();
        a_row.clear();
        s_row.push((i, k.ss));
        a_row.push((i, k.a_s));
        for (e, x) in edges.iter().zip(&errs) {
            let t = libm::tanh(*x);
            let w = g.mu() * e.weight * (1.0 - t * t);
            for (col, sign) in [(alpha(e.j), 1.0), (alpha(i), -1.0)] {
                if let Some(c) = col {
                    s_row.push((c, sign * k.sf * w));
                    a_row.push((c, sign * k.af * w));
                }
            }
        }
    };
    let mut k = DMatrix::<f64>::zeros(2 * n - 1, 2 * n - 1);
    let (mut s_row, mut a_row, mut first) = (Vec::new(), Vec::new(), Vec::new());
    agent_rows(0, &mut s_row, &mut first);
    for i in 0..n {
        agent_rows(i, &mut s_row, &mut a_row);
        for &(c, v) in &s_row {
            k[(i, c)] += v;
        }
        if i > 0 {
            for &(c, v) in &a_row {
                k[(n + i - 1, c)] += v;
            }
            for &(c, v) in &first {
                k[(n + i - 1, c)] -= v;
            }
        }
    }
    k
}

/// The relative equilibrium of the delayed loop, reduced as the
/// reference's map is (agent 1 on the positive x-axis, its `y` dropped):
/// at the formation every agent turns by the same `theta` per period with
/// `R_i`-independent `a = gamma (r2_i - rho_i^2)`, and the held command is
/// the last one, turned back: `u = e^{-i theta} lambda c (a + i mu) p`.
/// One period `p' = p + delay u + (h - delay) lambda c (a + i mu) p =
/// e^{i theta} p` gives, in complex numbers,
///
/// ```text
/// e^{i theta} = 1 + lambda c (a + i mu) (delay e^{-i theta} + h - delay)
/// ```
///
/// solved by Newton's method from the undelayed `(a, theta) = (-gamma
/// lift, asin(h lambda mu c))`. `None` when it does not converge or some
/// `rho_i^2` is not positive.
fn delayed_equilibrium(problem: &Problem, period: f64, delay: f64, r2: &[f64]) -> Option<Vec<f64>> {
    let g = problem.gains();
    let eq = sampled_equilibrium(problem, period)?;
    let lift = eq.radii[0] * eq.radii[0] - problem.formation().radii()[0].powi(2);
    let lc = g.lambda() * g.c();
    let i = Complex::new(0.0, 1.0);
    let residual = |a: f64, th: f64| {
        let back = Complex::from_polar(1.0, -th);
        Complex::new(1.0, 0.0) + (Complex::new(a, g.mu()) * lc) * (back * delay + (period - delay))
            - Complex::from_polar(1.0, th)
    };
    let (mut a, mut th) = (
        -g.gamma() * lift,
        libm::asin(period * g.lambda() * g.mu() * g.c()),
    );
    let mut converged = false;
    for _ in 0..50 {
        let f = residual(a, th);
        if f.norm() < 1e-15 {
            converged = true;
            break;
        }
        let back = Complex::from_polar(1.0, -th);
        let da = (back * delay + (period - delay)) * lc;
        let dth =
            Complex::new(a, g.mu()) * lc * (-i * delay * back) - i * Complex::from_polar(1.0, th);
        // Solve [da dth] (x, y) = -f in real arithmetic.
        let det = da.re * dth.im - dth.re * da.im;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        a -= (f.re * dth.im - dth.re * f.im) / det;
        th -= (da.re * f.im - f.re * da.im) / det;
    }
    if !converged && residual(a, th).norm() >= 1e-12 {
        return None;
    }
    let n = problem.agents();
    let d = problem.formation().angles();
    let held = Complex::new(a, g.mu()) * lc * Complex::from_polar(1.0, -th);
    let mut full = vec![0.0; 4 * n];
    for k in 0..n {
        let rho2 = r2[k] - a / g.gamma();
        if rho2.is_nan() || rho2 <= 0.0 {
            return None;
        }
        let p = Complex::from_polar(rho2.sqrt(), d[k] - d[0]);
        let u = held * p;
        full[2 * k] = p.re;
        full[2 * k + 1] = p.im;
        full[2 * n + 2 * k] = u.re;
        full[2 * n + 2 * k + 1] = u.im;
    }
    let mut z = Vec::with_capacity(4 * n - 1);
    z.push(full[0]);
    z.extend_from_slice(&full[2..]);
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::reduced_generator;
    use crate::analysis::reference::{jacobian, reduced_hold_map};
    use crate::formation::FormationSpec;
    use crate::{Problem, Topology, TopologyPreset};
    use formctl_core::Gains;

    #[test]
    fn the_closed_form_generator_matches_central_differences() {
        // Five agents on a ring with a chord, unequal radii and angles.
        let radii = vec![1.0, 1.7, 2.2, 1.3, 2.9];
        let angles = vec![0.0, 1.1, 2.0, 3.5, 5.0];
        let mut edges: Vec<_> = Topology::preset(TopologyPreset::Ring, 5)
            .unwrap()
            .edges()
            .to_vec();
        edges.push(crate::Edge {
            i: 2,
            j: 0,
            weight: 0.7,
        });
        let topology = Topology::new(5, edges).unwrap();
        let spec = FormationSpec::Polar {
            radii: radii.clone(),
            angles: angles.clone(),
        };
        let p = Problem::new(Gains::new(0.5, 1.0, -1.0, 1.1).unwrap(), topology, &spec).unwrap();
        let h = 0.13;
        let eq = crate::analysis::sampled_equilibrium(&p, h).unwrap();
        let lift = eq.radii[0].powi(2) - 1.0;
        let r2: Vec<f64> = radii.iter().map(|r| r * r).collect();
        let mut z0: Vec<f64> = r2.iter().map(|r| r + lift).collect();
        z0.extend(angles[1..].iter().map(|a| a - angles[0]));
        let fd = jacobian(9, &z0, |z, out| {
            let mut full = vec![0.0; 10];
            reduced_hold_map(&p, h, &r2, z, &mut full, out)
        });
        let k = reduced_generator(&p, h, &r2, lift);
        for r in 0..9 {
            for c in 0..9 {
                let want = (fd[(r, c)] - if r == c { 1.0 } else { 0.0 }) / h;
                assert!(
                    (k[(r, c)] - want).abs() < 1e-7,
                    "({r}, {c}): {} vs {want}",
                    k[(r, c)]
                );
            }
        }
    }
}
