//! An independent sampled loop in global coordinates, the survey's starts
//! and the ring's winding.

use super::*;

// ------------------------------------- an independent sampled loop

/// The sampled loop of a scenario, written here in global coordinates:
/// the law in the paper's [control:global] form,
/// `u_i = -lambda f_i [[gamma l_i, -mu], [mu, gamma l_i]] (p_0 - p_i) + v_0`,
/// `l_i = R_i^2 - |p_i - p_0|^2`, `f_i = c + mu sum_j a_ij tanh(alphahat_ij -
/// d_ij)`, each `alphahat_ij` started from the polar angles in `[0, 2pi)`
/// and moved to the nearest branch at every sample; held for `h`, the
/// target on its own path. Returns the final positions, or `None` when an
/// agent got farther than the scenario's run-away distance or non-finite.
pub(super) fn hold_loop(
    s: &Scenario,
    initial: &[Vec2],
    target: &dyn Fn(f64) -> (Vec2, Vec2),
    h: f64,
    duration: f64,
) -> Option<Vec<Vec2>> {
    let g = s.gains();
    let n = s.agents();
    let points = s.formation().points();
    let radii: Vec<f64> = points.iter().map(|q| q.norm()).collect();
    let desired: Vec<f64> = points.iter().map(|q| q.y.atan2(q.x)).collect();
    let edges: Vec<(usize, usize, f64)> = s
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    let d: Vec<f64> = edges
        .iter()
        .map(|&(i, j, _)| wrap_to_two_pi(desired[j] - desired[i]))
        .collect();
    let (p0, _) = target(0.0);
    let scale = initial
        .iter()
        .map(|q| (*q - p0).norm())
        .chain(radii.iter().copied())
        .fold(0.0, f64::max);
    let runaway = s.simulation().runaway_factor * scale;
    let angle = |q: Vec2, c: Vec2| (q.y - c.y).atan2(q.x - c.x);
    let mut pos = initial.to_vec();
    let mut alpha: Vec<f64> = edges
        .iter()
        .map(|&(i, j, _)| wrap_to_two_pi(angle(pos[j], p0) - angle(pos[i], p0)))
        .collect();
    let steps = (duration / h).round() as u64;
    assert!(
        (steps as f64 * h - duration).abs() < 1e-9,
        "whole periods only"
    );
    for k in 0..steps {
        let t = k as f64 * h;
        let (c, v0) = target(t);
        if k > 0 {
            for (a, &(i, j, _)) in alpha.iter_mut().zip(&edges) {
                let raw = angle(pos[j], c) - angle(pos[i], c);
                let step =
                    (raw - *a + std::f64::consts::PI).rem_euclid(TWO_PI) - std::f64::consts::PI;
                *a += step;
            }
        }
        let mut f = vec![g.c(); n];
        for (k, &(i, _, w)) in edges.iter().enumerate() {
            f[i] += g.mu() * w * (alpha[k] - d[k]).tanh();
        }
        let u: Vec<Vec2> = (0..n)
            .map(|i| {
                let p = c - pos[i];
                let l = radii[i] * radii[i] - (p.x * p.x + p.y * p.y);
                let gl = g.gamma() * l;
                Vec2::new(
                    -g.lambda() * f[i] * (gl * p.x - g.mu() * p.y) + v0.x,
                    -g.lambda() * f[i] * (g.mu() * p.x + gl * p.y) + v0.y,
                )
            })
            .collect();
        let (next, _) = target(t + h);
        for i in 0..n {
            pos[i] = Vec2::new(pos[i].x + h * u[i].x, pos[i].y + h * u[i].y);
            let dist = (pos[i] - next).norm();
            if !dist.is_finite() || dist > runaway {
                return None;
            }
        }
    }
    Some(pos)
}

/// The seeds' initial positions in a square of half-width `hw` (the input
/// of the survey: drawn by the library's seeded generator).
pub(super) fn survey_start(s: &Scenario, seed: u64, hw: f64) -> Vec<Vec2> {
    initial_positions(
        &InitialSpec::Random {
            region: Region::Square { half_width: hw },
            seed,
            stream: 0,
        },
        s.agents(),
        s.target().position(0.0),
    )
    .unwrap()
}

/// Whole turns of the signed sum of `alphahat(0)` around the ring `1 -> 2
/// -> ... -> N -> 1`, from the polar angles.
pub(super) fn ring_turns(points: &[Vec2], centre: Vec2) -> f64 {
    let n = points.len();
    let a: Vec<f64> = points
        .iter()
        .map(|q| (q.y - centre.y).atan2(q.x - centre.x))
        .collect();
    (0..n)
        .map(|i| wrap_to_two_pi(a[(i + 1) % n] - a[i]))
        .sum::<f64>()
        / TWO_PI
}
