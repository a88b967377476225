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

// ------------------------------------- an independent sampled loop

/// The sampled loop of a scenario, written here in global coordinates:
/// the law in the paper's [control:global] form,
/// `u_i = -lambda f_i [[gamma l_i, -mu], [mu, gamma l_i]] (p_0 - p_i) + v_0`,
/// `l_i = R_i^2 - |p_i - p_0|^2`, `f_i = c + mu sum_j a_ij tanh(alphahat_ij -
/// d_ij)`, each `alphahat_ij` started from the polar angles in `[0, 2pi)`
/// and moved to the nearest branch at every sample; held for `h`, the
/// target on its own path. Returns the final positions, or `None` when an
/// agent got farther than the scenario's run-away distance or non-finite.
fn hold_loop(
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
fn survey_start(s: &Scenario, seed: u64, hw: f64) -> Vec<Vec2> {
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
fn ring_turns(points: &[Vec2], centre: Vec2) -> f64 {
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

// ------------------------------------------------- the summary's numbers

/// A number as `summary.md` prints it.
#[derive(Debug, Clone, Copy)]
struct Token {
    value: f64,
    /// Half a unit of the last printed digit (0 for an integer: exact).
    half_unit: f64,
    integer: bool,
}

/// The numbers of a line, in order: `-?d+(.d+)?(e-?d+)?` standing alone
/// (not glued to a letter, `_`, `^` or a single `.`, so `R_i^2`, `h_max`
/// and `a_ij` hold none, while `0..200` holds two).
fn numbers(line: &str) -> Vec<Token> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut k = 0;
    while k < b.len() {
        let neg = b[k] == b'-' && k + 1 < b.len() && b[k + 1].is_ascii_digit();
        if !(b[k].is_ascii_digit() || neg) {
            k += 1;
            continue;
        }
        let prev = if k > 0 { b[k - 1] } else { b' ' };
        let glued = prev.is_ascii_alphanumeric()
            || prev == b'_'
            || prev == b'^'
            || (prev == b'.' && !(k >= 2 && b[k - 2] == b'.'));
        let start = k;
        k += usize::from(neg);
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
        let mut decimals = 0i32;
        let mut integer = true;
        if k + 1 < b.len() && b[k] == b'.' && b[k + 1].is_ascii_digit() {
            integer = false;
            k += 1;
            while k < b.len() && b[k].is_ascii_digit() {
                k += 1;
                decimals += 1;
            }
        }
        let mut exponent = 0i32;
        if k + 1 < b.len() && b[k] == b'e' {
            let mut e = k + 1;
            if b[e] == b'-' {
                e += 1;
            }
            if e < b.len() && b[e].is_ascii_digit() {
                while e < b.len() && b[e].is_ascii_digit() {
                    e += 1;
                }
                exponent = line[k + 1..e].parse().unwrap();
                integer = false;
                k = e;
            }
        }
        let next = b.get(k).copied().unwrap_or(b' ');
        if glued || next.is_ascii_alphabetic() || next == b'_' {
            continue;
        }
        let text = &line[start..k];
        out.push(Token {
            value: text.parse().unwrap(),
            half_unit: if integer {
                0.0
            } else {
                0.5 * 10f64.powi(exponent - decimals)
            },
            integer,
        });
    }
    out
}

/// What a printed number must be.
#[derive(Debug, Clone, Copy)]
enum Expect {
    /// This value, to the printed precision.
    Value(f64),
    /// At most this (a round-off-sized residual, whose digits are noise).
    AtMost(f64),
}
use Expect::{AtMost, Value};

#[track_caller]
fn check_line(line: &str, expected: &[Expect]) {
    let got = numbers(line);
    assert_eq!(
        got.len(),
        expected.len(),
        "summary line has numbers {:?}, the check expects {expected:?}:\n{line}",
        got.iter().map(|t| t.value).collect::<Vec<_>>()
    );
    for (k, (t, e)) in got.iter().zip(expected).enumerate() {
        match *e {
            Value(v) => {
                let ok = if t.integer {
                    t.value == v
                } else {
                    (t.value - v).abs() <= t.half_unit * (1.0 + 1e-9) + 1e-13 * v.abs()
                };
                assert!(
                    ok,
                    "number {} of the summary line is {}, recomputed {v}:\n{line}",
                    k + 1,
                    t.value
                );
            }
            AtMost(bound) => assert!(
                t.value <= bound,
                "number {} of the summary line is {}, above {bound}:\n{line}",
                k + 1,
                t.value
            ),
        }
    }
}

fn verdict(line: &str) -> bool {
    if line.contains("**does not hold here**") {
        false
    } else {
        assert!(line.contains("| agrees |"), "no verdict:\n{line}");
        true
    }
}

/// What the summary says of one case, recomputed from its files.
fn case_numbers(dir: &Path, case: &str) -> (Scenario, Trajectory, Errors, Vec<Expect>, bool) {
    let s = load_scenario(&dir.join(case).join("scenario.toml")).unwrap_or_else(|e| panic!("{e}"));
    let tr = Trajectory::read(&dir.join(case).join("trajectory.csv"), s.agents());
    let e = errors_from_positions(&tr, &s);
    let last = tr.len() - 1;
    let (radial, spacing) = (max_abs(&e.radial[last]), max_abs(&e.spacing[last]));
    let tol = s.simulation().tolerance;
    let mut nums = vec![Value(tr.t[last]), Value(radial), Value(spacing), Value(tol)];
    match convergence_time(&tr, &e, tol) {
        Some(t) => nums.push(Value(t)),
        None => nums.push(Value(tr.t[last])),
    }
    (s, tr, e, nums, radial < 0.05 && spacing < 0.05)
}

/// Reads `dir/summary.md` of a `reproduce` run and checks every number in
/// it against what this module recomputes from the run's files.
pub fn check_summary(dir: &Path) {
    let text = std::fs::read_to_string(dir.join("summary.md")).expect("no summary.md");
    let (cont, ctr, _, cont_nums, cont_ok) = case_numbers(dir, "continuous");
    let (samp, str_, _, samp_nums, samp_ok) = case_numbers(dir, "sampled");
    let g = cont.gains();
    let points = cont.formation().points();
    let radii: Vec<f64> = points.iter().map(|q| q.norm()).collect();
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    assert!(
        (r_max - 2.0 * std::f64::consts::PI.sqrt()).abs() < 1e-12,
        "R_max = {r_max}"
    );
    let weights: Vec<f64> = cont.topology().edges().iter().map(|e| e.weight).collect();
    assert!(
        weights.iter().all(|&w| w == weights[0]),
        "the summary says all a_ij are equal"
    );
    // Theorem 2 from its formula: d_max is the largest row sum of weights.
    let mut rows = vec![0.0; cont.agents()];
    for e in cont.topology().edges() {
        rows[e.i] += e.weight;
    }
    let d_max = rows.iter().copied().fold(0.0, f64::max);
    let m = g.c() + g.mu().abs() * d_max;
    let h_radial = 1.0 / (2.0 * g.gamma() * g.lambda() * r_max * r_max * m);
    let h_spacing = 1.0 / (g.lambda() * g.mu() * g.mu() * d_max);
    let h_max = h_radial.min(h_spacing);
    let spec = cont.generated_from().expect("reproduce draws its start");
    let Region::Square { half_width } = spec.region else {
        panic!("the summary says a square");
    };
    let h = samp.simulation().mode.period().unwrap();
    // The hold map's offset, from its closed form at every R_i.
    let b = h * g.lambda() * g.mu() * g.c();
    let kappa = h * g.lambda() * g.gamma() * g.c();
    let lift = (1.0 - (1.0 - b * b).sqrt()) / kappa;
    let offset = radii
        .iter()
        .map(|r| (r * r + lift).sqrt() - r)
        .fold(0.0, f64::max);
    // The boundary: the analysis' number, itself bracketed by simulations in
    // formctl-sim's claims tests.
    let h_star = formctl_sim::analysis::stability_boundary(cont.problem()).unwrap();

    // The survey: winding from the initial angles, survival through the
    // independent hold loop, seeds 0..200, half-widths 3 and 6.
    let seeds = 200u64;
    let p0 = samp.target().position(0.0);
    let target_path = |t: f64| (samp.target().position(t), samp.target().velocity(t));
    let mut right_winding = 0u64;
    let desired_turns = ring_turns(&points, Vec2::ZERO);
    assert!((desired_turns - desired_turns.round()).abs() < 1e-9);
    let mut survived = [0u64; 2];
    for seed in 0..seeds {
        for (k, hw) in [3.0, 6.0].into_iter().enumerate() {
            let start = survey_start(&samp, seed, hw);
            if k == 0 && (ring_turns(&start, p0) - desired_turns).abs() < 0.5 {
                right_winding += 1;
            }
            if hold_loop(&samp, &start, &target_path, h, samp.simulation().duration).is_some() {
                survived[k] += 1;
            }
        }
    }
    // The static-target check of the equilibrium, through the same loop.
    let settled = hold_loop(
        &samp,
        samp.initial_positions(),
        &|_| (p0, Vec2::ZERO),
        h,
        300.0,
    )
    .expect("the static-target run settles");
    let static_error = settled
        .iter()
        .zip(&radii)
        .map(|(q, r)| ((*q - p0).norm() - (r * r + lift).sqrt()).abs())
        .fold(0.0, f64::max);
    assert!(
        static_error < 1e-12,
        "the independent loop settles {static_error} off rho*"
    );

    let (cd, ct, ci, cj) = closest_recorded(&ctr);
    let (sd, st, si, sj) = closest_recorded(&str_);
    // Between two samples the agents move straight: the sampled loop's true
    // closest approach follows from its records (one per sample), and the
    // "no collision" verdict must hold for it too.
    assert!(str_.t.windows(2).all(|w| (w[1] - w[0] - h).abs() < 1e-9));
    let (exact, ..) = closest_between(&str_.t, &str_.agents);
    assert!(
        exact <= sd && exact > 0.1,
        "closest between the samples: {exact}"
    );
    let start_line: Vec<Expect> = cont
        .initial_positions()
        .iter()
        .flat_map(|q| [Value(q.x), Value(q.y)])
        .collect();

    let mut seen = 0;
    for line in text.lines() {
        if numbers(line).is_empty() {
            continue;
        }
        seen += 1;
        let has = |p: &str| line.contains(p);
        if has("Big Dipper (") {
            check_line(
                line,
                &[
                    Value(cont.agents() as f64),
                    Value(2.0),
                    Value(r_max),
                    Value(weights[0]),
                    Value(g.lambda()),
                    Value(g.gamma()),
                    Value(g.mu()),
                    Value(g.c()),
                    Value(half_width),
                    Value(spec.seed as f64),
                ],
            );
        } else if has("Theorem 2 gives h_max") {
            check_line(
                line,
                &[
                    Value(2.0),
                    Value(0.0379),
                    Value(h_radial),
                    Value(h_spacing),
                    Value(h_max),
                ],
            );
            assert_eq!(verdict(line), format!("{h_max:.4}") == "0.0379", "{line}");
        } else if has("The continuous law converges") {
            check_line(line, &cont_nums);
            assert_eq!(verdict(line), cont_ok, "{line}");
        } else if has("The sampled law still works") {
            let mut nums = vec![Value(h)];
            nums.extend(samp_nums.iter().copied());
            check_line(line, &nums);
            assert_eq!(verdict(line), samp_ok, "{line}");
        } else if has("Distances between agents stay positive") {
            check_line(
                line,
                &[
                    Value(cd),
                    Value(ci as f64),
                    Value(cj as f64),
                    Value(ct),
                    Value(sd),
                    Value(si as f64),
                    Value(sj as f64),
                    Value(st),
                ],
            );
            assert_eq!(verdict(line), cd > 0.0 && sd > 0.0, "{line}");
        } else if has("The true sampling bound") {
            check_line(
                line,
                &[Value(2.0), Value(h_star), Value(h_star / h_max), Value(h)],
            );
            assert!(h_star > h, "the summary says the paper's h lies inside");
        } else if has("does not settle at R_i") {
            check_line(
                line,
                &[Value(1.0), Value(1.0), Value(offset), AtMost(1e-12)],
            );
        } else if has("start with the right winding") {
            check_line(
                line,
                &[Value(0.0), Value(seeds as f64), Value(right_winding as f64)],
            );
        } else if has("Random starts in a square of half-width") {
            let k = if has("half-width 3:") { 0 } else { 1 };
            let hw = [3.0, 6.0][k];
            check_line(
                line,
                &[
                    Value(hw),
                    Value(h),
                    Value(survived[k] as f64),
                    Value(seeds as f64),
                ],
            );
            assert_eq!(has("only locally stable"), survived[k] < seeds, "{line}");
        } else if has("Start positions:") {
            check_line(line, &start_line);
        } else if has("the paper's Fig. 2") {
            check_line(line, &[Value(2.0)]);
        } else {
            panic!("summary.md line with numbers that no check covers (add one):\n{line}");
        }
    }
    assert!(seen >= 11, "only {seen} lines with numbers: {text}");
    // The README quotes the same survey.
    let readme = readme();
    assert!(
        readme.contains("only about 4 starts in 10 can reach the Big Dipper"),
        "README's winding sentence changed: update this check"
    );
    assert_eq!(
        format!("{:.1}", right_winding as f64 / seeds as f64),
        "0.4",
        "{right_winding} of {seeds}"
    );
    assert!(
        readme.contains("from starts in a square of half-width 6, the sampled loop at `h = 0.1` diverges for most seeds"),
        "README's survival sentence changed: update this check"
    );
    assert!(
        2 * survived[1] < seeds,
        "{} of {seeds} survive",
        survived[1]
    );
    // So do the paper scenarios' comments: "58% of seeds start with a ring
    // winding from which the Big Dipper cannot be reached".
    for stem in ["paper-continuous", "paper-sampled"] {
        let text = std::fs::read_to_string(shipped(stem))
            .unwrap()
            .replace("\n# ", " ");
        let phrase =
            "% of seeds start with a ring winding from which the Big Dipper cannot be reached";
        let at = text
            .find(phrase)
            .unwrap_or_else(|| panic!("{stem}.toml's winding comment changed: update this check"));
        let percent: f64 = text[..at].rsplit(' ').next().unwrap().parse().unwrap();
        let measured = 100.0 * (seeds - right_winding) as f64 / seeds as f64;
        assert!(
            (percent - measured).abs() <= 0.5,
            "{stem}.toml says {percent}%, measured {measured}%"
        );
    }
}

// ------------------------------------------------- the README's numbers

/// The number that follows `after` in `text`.
#[track_caller]
fn number_after(text: &str, after: &str) -> Token {
    let at = text
        .find(after)
        .unwrap_or_else(|| panic!("README has no {after:?}: its claim changed, update this test"));
    numbers(&text[at + after.len()..])
        .into_iter()
        .next()
        .unwrap_or_else(|| panic!("no number after {after:?}"))
}

/// README.md with each paragraph on one line (its hard line breaks and
/// indents made single spaces), paragraphs apart by a blank line.
fn readme() -> String {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    text.split("\n\n")
        .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n\n")
}

#[track_caller]
fn same(t: Token, v: f64, what: &str) {
    assert!(
        (t.value - v).abs() <= t.half_unit * (1.0 + 1e-9) + 1e-13 * v.abs(),
        "README says {what} = {}, recomputed {v}",
        t.value
    );
}

/// `h* = 0.1447`, `3.8 times h_max = 0.0379` (h* bracketed by simulations
/// in formctl-sim's claims tests; h_max from Theorem 2's formula there).
#[test]
fn readme_boundary_numbers_are_the_measured_ones() {
    let text = readme();
    let s = formctl_io::scenario::paper_scenario(true);
    let h_star = formctl_sim::analysis::stability_boundary(s.problem()).unwrap();
    let h_max = s.problem().bounds().h_max;
    same(number_after(&text, "`h* = "), h_star, "h*");
    same(
        number_after(&text, "for the paper's scenario, "),
        h_star / h_max,
        "h* / h_max",
    );
    same(number_after(&text, "times `h_max = "), h_max, "h_max");
}

/// The paper's scenario keeps its agents apart: the closest approach the
/// README quotes is the true one (observed every millisecond, straight
/// moves between), not only the recorded one.
#[test]
fn readme_closest_approach_of_the_paper_run() {
    let text = readme();
    let file = shipped("paper-continuous");
    let (d, t, i, j) = closest_approach_every(&file, 1e-3, 60.0);
    same(
        number_after(&text, "(closest approach "),
        d,
        "the closest approach",
    );
    // The recorded states (every 0.05 s) miss it by little here (the agents
    // keep to circles of different radii): reproduce's summary prints the
    // recorded minimum to four decimals.
    let coarse = closest_approach_every(&file, 0.05, 60.0);
    assert_eq!((coarse.2, coarse.3), (i, j));
    assert!(
        (coarse.0 - d).abs() < 1e-4,
        "recorded {} vs {d} at t = {t}",
        coarse.0
    );
}

/// `polygon-chain`'s agents all settle on one circle (R = 2) and overtake
/// one another on it while their spacings settle: observed every 20
/// microseconds with straight moves between, pairs pass within 1e-8 of each
/// other (the README names two, with their times), which the default
/// output interval of 0.05 s cannot see: its recorded minimum, the one
/// `metrics.json` reports, is 0.0035 (agents 1 and 6 at t = 26.45 s).
#[test]
fn readme_polygon_chain_agents_pass_through_each_other() {
    let text = readme();
    let at = text
        .find("in `scenarios/polygon-chain.toml` the agents")
        .expect("README's polygon-chain sentence changed: update this test");
    let sentence = &text[at..at + text[at..].find("\n\n").unwrap()];
    let n = numbers(sentence);
    // "... one circle of radius 2 ... within 1e-8 of each other (agents 4
    // and 6 near t = 7.84 s, agents 1 and 5 near t = 9.04 s), although the
    // states recorded every 0.05 s never show two agents closer than
    // 0.0035 (agents 1 and 6 at t = 26.45 s) ..."
    assert_eq!(n.len(), 13, "{sentence}");
    let file = shipped("polygon-chain");
    let bound = n[1].value;
    assert_eq!(n[0].value, 2.0, "the circle's radius");
    let best = closest_by_pair(&file, 2e-5, 10.0);
    for k in [2, 5] {
        let (i, j) = (n[k].value as usize - 1, n[k + 1].value as usize - 1);
        let (d, t) = best[i][j];
        assert!(
            d < bound,
            "agents {} and {}: closest {d:e}, above {bound:e}",
            i + 1,
            j + 1
        );
        same(n[k + 2], t, "the time of the pass");
    }
    // What the recorded states (every 0.05 s, the shipped default) show.
    let s = Scratch::new("polygon_chain_recorded");
    let dir = s.path("out");
    formctl(&[
        "run".as_ref(),
        file.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
    .expect_code(0);
    let m = read_json(&dir.join("metrics.json"));
    let resolved = load_scenario(&dir.join("scenario.toml")).unwrap();
    same(
        n[8],
        resolved.simulation().output_interval,
        "the output interval",
    );
    let mp = &m["min_pair_distance"];
    same(
        n[9],
        f(&mp["value"], "min_pair_distance"),
        "the recorded minimum",
    );
    assert_eq!(
        (n[10].value, n[11].value),
        (f(&mp["agents"][0], "agent"), f(&mp["agents"][1], "agent")),
        "the recorded pair"
    );
    same(
        n[12],
        f(&mp["t"], "min_pair_distance.t"),
        "the recorded minimum's time",
    );
}

/// The README's shares of seeds 0..999 of the paper's continuous scenario
/// from which each angle-error mode reaches the Big Dipper, every run made
/// here (3000 runs through the batch API; a run "reaches" it when it
/// converges to the file's tolerance without diverging, as `runs.csv`
/// counts it); the paper mode's successes are exactly the starts whose
/// winding allows it (the analysis of the initial angles, a second route);
/// no run chatters.
#[test]
fn readme_angle_error_mode_shares_over_seeds_0_to_999() {
    use formctl_sim::batch::{BatchOptions, run_simulations};
    let text = readme();
    let file = shipped("paper-continuous");
    let runs = number_after(&text, "none of the ");
    assert!(runs.integer);
    let seeds = runs.value as u64 / 3;
    assert_eq!(seeds, 1000, "seeds 0..999, three modes");
    let mut share = Vec::new();
    for mode in ["continuous", "wrapped", "shortest"] {
        let scenarios: Vec<Scenario> = (0..seeds)
            .map(|k| {
                load_scenario_with_overrides(
                    &file,
                    &[
                        format!("initial.random.seed={k}"),
                        format!("controller.angle_error=\"{mode}\""),
                    ],
                )
                .unwrap()
            })
            .collect();
        let sims: Vec<_> = scenarios
            .iter()
            .map(|s| formctl_io::runner::simulation(s).unwrap())
            .collect();
        let out = run_simulations(&sims, &BatchOptions::default()).unwrap();
        let mut reached = 0;
        for (k, r) in out.into_iter().enumerate() {
            let r = r.expect("not cancelled").result.expect("runs");
            assert!(r.chattering.is_none(), "{mode} seed {k} chatters");
            let ok = r.divergence.is_none() && r.metrics.convergence_time.is_some();
            if mode == "continuous" {
                let s = &scenarios[k];
                let w = formctl_sim::analysis::winding(
                    s.problem(),
                    s.initial_positions(),
                    s.target().position(0.0),
                    8,
                );
                assert_eq!(ok, w.consistent, "seed {k}: reached {ok}, winding {w:?}");
            }
            reached += usize::from(ok);
        }
        share.push(100.0 * reached as f64 / seeds as f64);
    }
    same(
        number_after(&text, "reaches the Big Dipper from "),
        share[0],
        "the paper mode's share (%)",
    );
    same(
        number_after(&text, "(`wrapped`) from "),
        share[1],
        "the wrapped share (%)",
    );
    same(
        number_after(&text, "(`shortest`) from "),
        share[2],
        "the shortest share (%)",
    );
}

/// The README's numbers on the law's variants, each recomputed: the twisted
/// state of `shortest` from the paper's start, the compensated hold around a
/// static target (settles within the quoted bound of `R_i`; the plain hold's
/// offset from the closed form), both boundaries, the delayed map's
/// boundary, saturation's convergence times, the stopped agent's spacing
/// error.
#[test]
fn readme_variant_numbers_are_the_measured_ones() {
    use formctl_sim::analysis::stability_boundary_with;
    use formctl_sim::engine::NoObserver;
    use formctl_sim::variants::LawVariant;
    let text = readme();
    let run = |stem: &str, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = load_scenario_with_overrides(&shipped(stem), &sets).unwrap();
        let r = formctl_io::runner::simulation(&s)
            .unwrap()
            .run(&mut NoObserver)
            .unwrap();
        (s, r)
    };
    // The twisted state: about 2 pi / 7 left on every edge.
    let (s, r) = run("shortest-twisted", &[]);
    assert!(s.seed() == Some(number_after(&text, "start (seed ").value as u64));
    assert!(r.metrics.convergence_time.is_none());
    same(
        number_after(&text, "off ("),
        r.metrics.spacing_error_max,
        "the twisted error",
    );
    assert!((r.metrics.spacing_error_max - TWO_PI / 7.0).abs() < 0.01);
    // The compensated hold around a static target.
    let (_, plain) = run(
        "paper-sampled",
        &["target.motion=\"static\"", "simulation.duration=120"],
    );
    let (_, comp) = run(
        "compensated-hold",
        &["target.motion=\"static\"", "simulation.duration=120"],
    );
    let bound = number_after(&text, "settles within ").value;
    assert!(
        comp.metrics.radial_error_max < bound,
        "compensated: {:e}",
        comp.metrics.radial_error_max
    );
    same(
        number_after(&text, "instead of up to "),
        plain
            .metrics
            .final_radial_error
            .iter()
            .fold(0.0f64, |a, &b| a.max(b)),
        "the plain hold's offset",
    );
    let p = formctl_io::scenario::paper_scenario(true);
    let compensated = LawVariant {
        compensate_hold: true,
        ..LawVariant::default()
    };
    same(
        number_after(&text, "the compensated map's boundary is `h* = "),
        stability_boundary_with(p.problem(), &compensated, 0.0).unwrap(),
        "the compensated boundary",
    );
    same(
        number_after(&text, "0.1452` instead of "),
        stability_boundary_with(p.problem(), &LawVariant::default(), 0.0).unwrap(),
        "the plain boundary",
    );
    // Half a period of delay.
    let delay = number_after(&text, "`simulation.delay = ").value;
    same(
        number_after(&text, "boundary of the augmented hold map is `h* = "),
        stability_boundary_with(p.problem(), &LawVariant::default(), delay).unwrap(),
        "the delayed boundary",
    );
    // Saturation.
    let limit = number_after(&text, "Clipping every command to ").value;
    let (s, sat) = run("saturated", &[]);
    assert_eq!(s.variants().law.max_speed, Some(limit));
    same(
        number_after(&text, "the Big Dipper at t = "),
        sat.metrics.convergence_time.unwrap(),
        "the saturated convergence time",
    );
    let (_, free) = run("paper-continuous", &[]);
    same(
        number_after(&text, "33.55 s instead of "),
        free.metrics.convergence_time.unwrap(),
        "the unclipped convergence time",
    );
    let low = number_after(&text, "s; at ").value;
    let (_, slow) = run("saturated", &[&format!("controller.max_speed={low}")]);
    assert!(slow.metrics.convergence_time.is_none() && slow.divergence.is_none());
    // The stopped agent.
    let (_, failed) = run("agent-failures", &[]);
    same(
        number_after(&text, "the spacing errors around it reach "),
        failed.metrics.spacing_error_max,
        "the lapped agent's spacing error",
    );
}

/// The README's robot numbers, recomputed: the shipped file's robot keys,
/// its convergence time without the barrier and its worst robot's time at
/// a limit; the paper's gains never converging; the threshold bracketed by
/// two runs on either side of the wheel limit's turning rate, which is
/// recomputed from the file's own limits and formation (a second route to
/// the same number).
#[test]
fn readme_robotarium_numbers_are_the_measured_ones() {
    use formctl_sim::variants::RobotModel;
    let text = readme();
    let run = |sets: &[String]| {
        let mut all = vec!["safety.barrier=none".to_string()];
        all.extend_from_slice(sets);
        robotarium_run(&all)
    };
    let (s, shipped_run) = run(&[]);
    let RobotModel::Unicycle {
        robot,
        testbed: Some(t),
        ..
    } = &s.variants().robot
    else {
        panic!("robotarium.toml is a profile's unicycles")
    };
    let tb = &t.testbed;
    same(
        number_after(&text, ": `max_linear` "),
        tb.max_linear,
        "max_linear",
    );
    same(
        number_after(&text, "m/s, wheel radius "),
        tb.wheel_radius,
        "wheel radius",
    );
    same(number_after(&text, "m, axle "), tb.axle_length, "axle");
    same(
        number_after(&text, "m, `projection` "),
        robot.projection(),
        "projection",
    );
    same(
        number_after(&text, "the robot's own limits "),
        100.0 * t.margin,
        "the margin (%)",
    );
    let g = s.gains();
    let rate = |lambda: f64| lambda * g.mu().abs() * g.c();
    same(
        number_after(&text, "The shipped file turns at "),
        rate(g.lambda()),
        "the shipped turning rate",
    );
    same(
        number_after(&text, "rad/s and converges at t = "),
        shipped_run.metrics.convergence_time.unwrap(),
        "the shipped convergence time",
    );
    same(
        number_after(&text, "without the barrier, its worst robot "),
        shipped_run.robot.as_ref().unwrap().max_at_any(),
        "the worst robot's time at a limit",
    );
    same(
        number_after(&text, "turns at `lambda |mu| c = "),
        rate(0.5),
        "the paper's turning rate",
    );
    let (_, paper) = run(&["controller.lambda=0.5".into()]);
    assert!(paper.metrics.convergence_time.is_none());
    // The threshold, from the robot's own limits and the outermost radius.
    let wheels = robot.wheels().unwrap();
    let r_max = s.problem().formation().r_max();
    let limit_rate = robot
        .max_linear()
        .min(wheels.wheel_radius * wheels.max_wheel_speed.unwrap())
        / (r_max + wheels.axle_length / 2.0);
    same(
        number_after(&text, "(R_max + axle / 2) = "),
        limit_rate,
        "the wheel limit's turning rate",
    );
    let below = number_after(&text, "rad/s: at `lambda |mu| c = ").value;
    let above = number_after(&text, "105.93 s), at ").value;
    assert!(
        below < limit_rate && limit_rate < above,
        "{below} < {limit_rate} < {above}"
    );
    let lambda = |rate: f64| (rate / (g.mu().abs() * g.c()) * 1e9).round() / 1e9;
    let (_, slow) = run(&[format!("controller.lambda={}", lambda(below))]);
    same(
        number_after(&text, "the robots converge (t = "),
        slow.metrics
            .convergence_time
            .expect("converges below the threshold"),
        "convergence just below the threshold",
    );
    let (_, fast) = run(&[format!("controller.lambda={}", lambda(above))]);
    assert!(
        fast.metrics.convergence_time.is_none(),
        "above the threshold"
    );
}

/// The shipped Robotarium file run with `sets`, recording every step (so
/// that every measure of the section is taken at every step); no
/// divergence.
fn robotarium_run(sets: &[String]) -> (Scenario, formctl_sim::RunReport) {
    use formctl_sim::engine::NoObserver;
    let mut sets = sets.to_vec();
    sets.push("simulation.output_interval=0.033".into());
    let s = load_scenario_with_overrides(&shipped("robotarium"), &sets).unwrap();
    let r = formctl_io::runner::simulation(&s)
        .unwrap()
        .run(&mut NoObserver)
        .unwrap();
    assert!(r.divergence.is_none(), "{sets:?}");
    (s, r)
}

/// The numbers of the README table row that starts with `| {first} |`,
/// its first cell left out (the barrier's name has numbers of its own).
fn table_row(first: &str) -> Vec<Token> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("README has no table row {first:?}"));
    let cells: Vec<&str> = line.split('|').collect();
    numbers(&cells[2..].join("|"))
}

/// One row of the Robotarium table against its run: the verdict's counts,
/// the convergence time or the error left, and the closest controlled
/// points over every step with their agents and time.
fn check_robotarium_row(first: &str, r: &formctl_sim::RunReport) {
    let v = r.robot.as_ref().unwrap().testbed.unwrap();
    assert_eq!(v.verdict().name(), "accepted", "{first}");
    let row = table_row(first);
    let (counts, rest) = row.split_at(3);
    for (t, n) in counts.iter().zip([v.too_close, v.outside, v.actuator]) {
        same(*t, n as f64, &format!("{first}: a count"));
    }
    let rest = match r.metrics.convergence_time {
        Some(t) => {
            same(rest[0], t, &format!("{first}: convergence"));
            &rest[1..]
        }
        None => {
            // "not below 1e-3: 1.465e-3 rad left" or "never: 4.832 rad left".
            let left = rest.iter().position(|t| t.value != 1e-3).unwrap();
            same(
                rest[left],
                r.metrics.spacing_error_max,
                &format!("{first}: error left"),
            );
            &rest[left + 1..]
        }
    };
    let p = r.metrics.min_pair_distance.unwrap();
    same(rest[0], p.value, &format!("{first}: closest points"));
    same(rest[1], p.agents.0 as f64, &format!("{first}: first agent"));
    same(
        rest[2],
        p.agents.1 as f64,
        &format!("{first}: second agent"),
    );
    same(rest[3], p.t, &format!("{first}: when"));
    if let Some(f) = r.safety {
        // The barrier's own closest (control steps and records) is the
        // same measure here: every step is recorded.
        assert_eq!(f.min_distance, p.value, "{first}");
    }
}

/// "On the Robotarium", recomputed: the table's five runs, each column at
/// every step (verdict and counts, convergence time or the spacing error
/// left, the closest controlled points with their agents and time), the
/// barrier's cost for both profiles, the walls' part in the Robotarium
/// gain's failure, the study of 20 starts (and `check`'s verdict on the
/// refused ones), and the polygon chain kept apart but not formed.
#[test]
fn readme_on_the_robotarium_numbers_are_the_measured_ones() {
    let text = readme();
    let sets = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let verdict = |r: &formctl_sim::RunReport| {
        let v = r.robot.as_ref().unwrap().testbed.unwrap();
        (v.verdict().name(), v.too_close, v.outside, v.actuator)
    };
    // The table.
    let (_, none) = robotarium_run(&sets(&["safety.barrier=none"]));
    check_robotarium_row("none", &none);
    let (_, shipped_run) = robotarium_run(&[]);
    check_robotarium_row(
        "centralized, `barrier_gain` 300 (shipped; radius 0.185)",
        &shipped_run,
    );
    let f = shipped_run.safety.unwrap();
    same(
        number_after(&text, "(shipped; radius "),
        f.radius,
        "shipped: radius",
    );
    assert_eq!(f.min_distance_t, 0.0, "the closest points are the start's");
    let (_, g100) = robotarium_run(&sets(&["safety.barrier_gain=100"]));
    check_robotarium_row("centralized, `barrier_gain` 100 (the Robotarium's)", &g100);
    let local = |gain: &str| {
        robotarium_run(&sets(&[
            "safety.barrier=local",
            "safety.sensing_radius=0.5",
            &format!("safety.barrier_gain={gain}"),
        ]))
        .1
    };
    check_robotarium_row(
        "local, `sensing_radius` 0.5, `barrier_gain` 1e4",
        &local("10000"),
    );
    check_robotarium_row(
        "local, `sensing_radius` 0.5, `barrier_gain` 300",
        &local("300"),
    );
    // The cost, and the gritsbots'.
    let (_, gb) = robotarium_run(&sets(&["robot.profile=gritsbot"]));
    let (_, gb_none) = robotarium_run(&sets(&["robot.profile=gritsbot", "safety.barrier=none"]));
    let (gbt, gbn) = (
        gb.metrics.convergence_time.unwrap(),
        gb_none.metrics.convergence_time.unwrap(),
    );
    same(
        number_after(&text, "the gritsbots "),
        gbt - gbn,
        "the gritsbots' cost",
    );
    same(
        number_after(&text, "the gritsbots 58.11 s ("),
        gbt,
        "gritsbot: with the barrier",
    );
    same(
        number_after(&text, "no convergence time here** ("),
        shipped_run.metrics.convergence_time.unwrap(),
        "gternal with",
    );
    same(
        number_after(&text, "(130.119 s against "),
        none.metrics.convergence_time.unwrap(),
        "gternal without",
    );
    same(
        number_after(&text, "(188.529 s against "),
        gbn,
        "gritsbot: without",
    );
    // The default radius, from each profile's collision test.
    use formctl_core::testbed::Profile;
    use formctl_io::scenario::testbed::profile_safety_radius;
    let gt = profile_safety_radius(&Profile::Gternal.testbed(), 0.05);
    let gr = profile_safety_radius(&Profile::Gritsbot.testbed(), 0.05);
    same(
        number_after(&text, "whatever the headings ("),
        gt,
        "gternal's default radius",
    );
    same(
        number_after(&text, "m for gternal, "),
        gr,
        "gritsbot's default radius",
    );
    let robotarium_default: f64 = 0.12;
    let kept = robotarium_default + 0.05 - 2.0 * (0.05f64 - 0.025).abs();
    same(
        number_after(&text, "collision points come within "),
        kept,
        "0.12 m's guarantee",
    );
    // The walls: the Robotarium's gain without them, and their margin.
    let (s, walls) = robotarium_run(&sets(&[
        "safety.barrier_gain=100",
        "safety.arena=[-10.0, 10.0, -10.0, 10.0]",
    ]));
    same(
        number_after(&text, "walls it converges at t = "),
        walls.metrics.convergence_time.unwrap(),
        "no walls",
    );
    let margin = 1.0 - f.radius / 2.0 - s.problem().formation().r_max();
    same(
        number_after(&text, "of its circle, "),
        margin,
        "the outer robot's margin to the walls' margin",
    );
    // The study of 20 starts.
    let (mut accepted, mut converged, mut refused_at_start, mut within) = ([0; 3], [0; 3], 0, 0);
    for seed in 0..20 {
        let seed = format!("initial.random.seed={seed}");
        let cfgs = [
            vec![seed.clone(), "safety.barrier=none".into()],
            vec![seed.clone()],
            sets(&[
                "safety.barrier=local",
                "safety.sensing_radius=0.5",
                "safety.barrier_gain=10000",
            ])
            .into_iter()
            .chain([seed.clone()])
            .collect(),
        ];
        for (k, c) in cfgs.iter().enumerate() {
            let (sc, r) = robotarium_run(c);
            accepted[k] += usize::from(verdict(&r).0 == "accepted");
            converged[k] += usize::from(r.metrics.convergence_time.is_some());
            if k == 1 && verdict(&r).0 == "refused" {
                let fit = formctl_sim::testbed::fit(&sc.simulation_spec().unwrap()).unwrap();
                refused_at_start += usize::from(!fit.starts_too_close.is_empty());
                within += usize::from(
                    fit.starts_too_close.is_empty() && !fit.starts_within_barrier.is_empty(),
                );
            }
        }
    }
    assert_eq!(
        refused_at_start + within,
        20 - accepted[1],
        "every refusal with a barrier is the start's"
    );
    for (phrase, count, what) in [
        (
            "the experiment is accepted for ",
            accepted[0],
            "accepted, none",
        ),
        (
            "accepted for 1 without a barrier, ",
            accepted[1],
            "accepted, centralized",
        ),
        (
            "the centralized certificate and ",
            accepted[2],
            "accepted, local",
        ),
        (
            "(`barrier_gain` 1e4); ",
            refused_at_start,
            "refused at the start",
        ),
        (
            "`check` says before any run, and the other ",
            within,
            "within the radius at the start",
        ),
        ("reach the formation (", converged[0], "converged, none"),
        (
            "reach the formation (6, ",
            converged[1],
            "converged, centralized",
        ),
        (
            "reach the formation (6, 6 and ",
            converged[2],
            "converged, local",
        ),
    ] {
        same(number_after(&text, phrase), count as f64, what);
    }
    // Kept apart, not formed.
    let pc = load_scenario_with_overrides(
        &shipped("polygon-chain"),
        &sets(&[
            "safety.barrier=centralized",
            "safety.safety_radius=0.5",
            "simulation.output_interval=0.01",
        ]),
    )
    .unwrap();
    let mut rec = formctl_sim::Recording::default();
    let r = formctl_io::runner::simulation(&pc)
        .unwrap()
        .run(&mut rec)
        .unwrap();
    let closest = r.metrics.min_pair_distance.unwrap().value;
    same(
        number_after(&text, "(the closest recorded "),
        closest,
        "polygon-chain: closest",
    );
    assert!(r.safety.unwrap().min_distance >= 0.5 && closest >= 0.5);
    same(
        number_after(&text, "cannot, and "),
        r.metrics.spacing_error_max,
        "polygon-chain: error left",
    );
}
