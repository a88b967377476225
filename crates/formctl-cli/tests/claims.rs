//! Every number `formctl reproduce` writes into `summary.md`, and the
//! README's numbers, recomputed by another route than the one that
//! produced them:
//!
//! * errors, convergence times and closest approaches from the run's own
//!   `trajectory.csv` (radii from the positions, spacings from the agents'
//!   polar angles unwrapped over the records, never from `errors.csv` or
//!   the engine's `alphahat`);
//! * Theorem 2's bound and the hold map's offset from their formulas;
//! * the count of seeds with the right winding from the ring sum of the
//!   initial angles;
//! * the survival counts from a zero-order-hold simulation written here in
//!   global coordinates (the paper's [control:global] form of the law, its
//!   own angle tracking), not the engine;
//! * the closest approaches at a far finer output interval, with the motion
//!   between two states taken as straight (exact between the samples of the
//!   sampled loop): is the recorded minimum the minimum?
//!
//! Every line of `summary.md` that holds a number must be recognised here:
//! a new section must come with its check.

use crate::common::*;
use formctl_core::{TWO_PI, Vec2, wrap_to_two_pi};
use formctl_io::scenario::{Scenario, load_scenario, load_scenario_with_overrides};
use formctl_sim::engine::StateView;
use formctl_sim::{InitialSpec, Region, initial_positions};
use std::ops::ControlFlow;
use std::path::Path;

mod numbers;
mod readme;
mod robotarium;
mod sampled_loop;
mod summary;

use numbers::*;
use robotarium::robotarium_run;
use sampled_loop::*;
pub use summary::check_summary;

// ------------------------------------------------------------ reading

/// A trajectory file: per record its time, the target and the agents.
pub struct Trajectory {
    pub t: Vec<f64>,
    pub target: Vec<Vec2>,
    pub agents: Vec<Vec<Vec2>>,
}

impl Trajectory {
    #[track_caller]
    pub fn read(path: &Path, n: usize) -> Trajectory {
        let csv = Csv::read(path);
        assert_eq!(csv.header, ["t", "agent", "x", "y"]);
        assert_eq!(csv.rows.len() % (n + 1), 0);
        let records = csv.rows.len() / (n + 1);
        let mut tr = Trajectory {
            t: Vec::with_capacity(records),
            target: Vec::with_capacity(records),
            agents: Vec::with_capacity(records),
        };
        for r in 0..records {
            let row =
                |a: usize| Vec2::new(csv.num(r * (n + 1) + a, 2), csv.num(r * (n + 1) + a, 3));
            tr.t.push(csv.num(r * (n + 1), 0));
            tr.target.push(row(0));
            tr.agents.push((1..=n).map(row).collect());
        }
        tr
    }

    fn len(&self) -> usize {
        self.t.len()
    }
}

/// Radial errors `rho_i - R_i` and spacing errors `alphahat_ij - d_ij` of
/// every record, from the positions alone: each agent's polar angle around
/// the target is unwrapped from record to record, and `alphahat_ij(t)` is
/// its value at `t = 0` in `[0, 2pi)` moved by the change of
/// `theta_j - theta_i` since.
pub struct Errors {
    pub radial: Vec<Vec<f64>>,
    pub spacing: Vec<Vec<f64>>,
}

pub fn errors_from_positions(tr: &Trajectory, s: &Scenario) -> Errors {
    let n = s.agents();
    let points = s.formation().points();
    let radii: Vec<f64> = points.iter().map(|q| q.norm()).collect();
    let desired: Vec<f64> = points.iter().map(|q| q.y.atan2(q.x)).collect();
    let edges: Vec<(usize, usize)> = s.topology().edges().iter().map(|e| (e.i, e.j)).collect();
    let raw = |r: usize, i: usize| {
        let d = tr.agents[r][i] - tr.target[r];
        d.y.atan2(d.x)
    };
    let mut theta: Vec<f64> = (0..n).map(|i| raw(0, i)).collect();
    let theta0 = theta.clone();
    let start: Vec<f64> = edges
        .iter()
        .map(|&(i, j)| wrap_to_two_pi(theta0[j] - theta0[i]))
        .collect();
    let d: Vec<f64> = edges
        .iter()
        .map(|&(i, j)| wrap_to_two_pi(desired[j] - desired[i]))
        .collect();
    let mut out = Errors {
        radial: Vec::new(),
        spacing: Vec::new(),
    };
    for r in 0..tr.len() {
        if r > 0 {
            for (i, th) in theta.iter_mut().enumerate() {
                let step = (raw(r, i) - *th + std::f64::consts::PI).rem_euclid(TWO_PI)
                    - std::f64::consts::PI;
                *th += step;
            }
        }
        out.radial.push(
            (0..n)
                .map(|i| (tr.agents[r][i] - tr.target[r]).norm() - radii[i])
                .collect(),
        );
        out.spacing.push(
            edges
                .iter()
                .enumerate()
                .map(|(k, &(i, j))| {
                    start[k] + (theta[j] - theta0[j]) - (theta[i] - theta0[i]) - d[k]
                })
                .collect(),
        );
    }
    out
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The first record time after which both error maxima stay below `tol`.
fn convergence_time(tr: &Trajectory, e: &Errors, tol: f64) -> Option<f64> {
    let mut at = None;
    for r in (0..tr.len()).rev() {
        if max_abs(&e.radial[r]) < tol && max_abs(&e.spacing[r]) < tol {
            at = Some(tr.t[r]);
        } else {
            break;
        }
    }
    at
}

/// The closest pair over the records: `(distance, t, i, j)`, 1-based.
fn closest_recorded(tr: &Trajectory) -> (f64, f64, usize, usize) {
    let mut best = (f64::INFINITY, 0.0, 0, 0);
    for r in 0..tr.len() {
        let p = &tr.agents[r];
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let d = (p[i] - p[j]).norm();
                if d < best.0 {
                    best = (d, tr.t[r], i + 1, j + 1);
                }
            }
        }
    }
    best
}

/// The smallest distance between `a0 -> a1` and `b0 -> b1` moving straight
/// and uniformly over the same interval: `min_s |r0 + s (r1 - r0)|`,
/// `s in [0, 1]`.
fn segment_min(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> (f64, f64) {
    let r0 = a0 - b0;
    let dr = (a1 - b1) - r0;
    let dd = dr.norm_squared();
    let s = if dd > 0.0 {
        (-r0.dot(dr) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((r0 + s * dr).norm(), s)
}

/// The closest approach over continuous time of states `p(t_r)` joined by
/// straight uniform moves: `(distance, t, i, j)`, 1-based.
fn closest_between(t: &[f64], p: &[Vec<Vec2>]) -> (f64, f64, usize, usize) {
    let mut best = (f64::INFINITY, 0.0, 0, 0);
    for r in 1..t.len() {
        for i in 0..p[r].len() {
            for j in i + 1..p[r].len() {
                let (d, s) = segment_min(p[r - 1][i], p[r][i], p[r - 1][j], p[r][j]);
                if d < best.0 {
                    best = (d, t[r - 1] + s * (t[r] - t[r - 1]), i + 1, j + 1);
                }
            }
        }
    }
    best
}

/// The closest approach of every pair of a continuous-mode scenario
/// observed every `dt` up to `duration` (through the library, without
/// writing the states), straight moves between observations:
/// `best[i][j] = (distance, t)` for `i < j`, 0-based.
pub fn closest_by_pair(file: &Path, dt: f64, duration: f64) -> Vec<Vec<(f64, f64)>> {
    let s = load_scenario_with_overrides(
        file,
        &[
            format!("simulation.output_interval={dt}"),
            format!("simulation.duration={duration}"),
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(s.simulation().mode.period().is_none(), "continuous only");
    let sim = formctl_io::runner::simulation(&s).unwrap();
    let n = s.agents();
    let mut best = vec![vec![(f64::INFINITY, 0.0); n]; n];
    let mut last: Option<(f64, Vec<Vec2>)> = None;
    let mut watch = |v: &StateView<'_>| {
        let now: Vec<Vec2> = (0..n).map(|i| v.position(i)).collect();
        if let Some((t0, before)) = &last {
            for i in 0..n {
                for j in i + 1..n {
                    let (d, f) = segment_min(before[i], now[i], before[j], now[j]);
                    if d < best[i][j].0 {
                        best[i][j] = (d, t0 + f * (v.t - t0));
                    }
                }
            }
        }
        last = Some((v.t, now));
        ControlFlow::Continue(())
    };
    let report = sim.run(&mut watch).unwrap();
    assert!(report.divergence.is_none());
    best
}

/// The closest pair of [`closest_by_pair`]: `(distance, t, i, j)`, 1-based.
pub fn closest_approach_every(file: &Path, dt: f64, duration: f64) -> (f64, f64, usize, usize) {
    let best = closest_by_pair(file, dt, duration);
    let mut out = (f64::INFINITY, 0.0, 0, 0);
    for (i, row) in best.iter().enumerate() {
        for (j, &(d, t)) in row.iter().enumerate().skip(i + 1) {
            if d < out.0 {
                out = (d, t, i + 1, j + 1);
            }
        }
    }
    out
}
