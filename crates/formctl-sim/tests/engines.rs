//! Reference problems with exact answers, run through the engines.

use approx::assert_abs_diff_eq;
use formctl_core::{Gains, TWO_PI, Vec2, wrap_to_two_pi};
use formctl_sim::analysis;
use formctl_sim::engine::{NoObserver, Recording, output_times};
use formctl_sim::{
    Edge, FormationSpec, Mode, Problem, Simulation, SimulationConfig, Target, TargetMotion,
    Topology, TopologyPreset, presets,
};

fn continuous(rtol: f64, atol: f64) -> Mode {
    Mode::Continuous { rtol, atol }
}

fn polygon_problem(n: usize, preset: TopologyPreset, gains: Gains) -> Problem {
    let t = Topology::preset(preset, n).unwrap();
    Problem::new(
        gains,
        t,
        &FormationSpec::Points(presets::polygon(n, 2.0).unwrap()),
    )
    .unwrap()
}

fn run(
    problem: &Problem,
    target: Target,
    initial: Vec<Vec2>,
    mode: Mode,
    duration: f64,
    dt: f64,
) -> (Recording, formctl_sim::RunReport) {
    let cfg = SimulationConfig::new(mode, duration, dt).unwrap();
    let sim = Simulation::new(problem.clone(), target, initial, cfg).unwrap();
    let mut rec = Recording::default();
    let report = sim.run(&mut rec).unwrap();
    (rec, report)
}

/// Agent 2 of a 2-chain measures nobody, so `f = c` and its radius obeys the
/// logistic law in `s = rho^2`: `s' = 2 lambda gamma c s (R^2 - s)`, i.e.
/// `s(t) = R^2 s0 / (s0 + (R^2 - s0) exp(-2 lambda gamma c R^2 t))`, while
/// `alpha(t) = alpha0 + lambda mu c t`.
/// The lone-agent reference problem: agent 1 measures agent 2, agent 2
/// measures nobody; radii 1.5 and 2.
fn lone_agent_problem() -> (Gains, Problem, Vec<f64>) {
    let g = Gains::new(0.7, 1.3, 0.9, 1.2).unwrap();
    let t = Topology::new(
        2,
        [Edge {
            i: 0,
            j: 1,
            weight: 1.0,
        }],
    )
    .unwrap();
    let radii = vec![1.5, 2.0];
    let p = Problem::new(
        g,
        t,
        &FormationSpec::Polar {
            radii: radii.clone(),
            angles: vec![0.0, 1.0],
        },
    )
    .unwrap();
    (g, p, radii)
}

#[test]
fn lone_agent_follows_the_closed_form() {
    let (g, p, radii) = lone_agent_problem();
    for start in [Vec2::new(0.3, -0.2), Vec2::new(3.5, 1.0)] {
        let (rec, report) = run(
            &p,
            Target::fixed(Vec2::ZERO),
            vec![Vec2::new(-1.0, 0.5), start],
            continuous(1e-11, 1e-13),
            8.0,
            0.25,
        );
        assert!(report.divergence.is_none());
        let s0 = start.norm_squared();
        let a0 = start.y.atan2(start.x);
        let r2 = radii[1] * radii[1];
        let k = 2.0 * g.lambda() * g.gamma() * g.c() * r2;
        for (r, &tt) in rec.t.iter().enumerate() {
            let s = r2 * s0 / (s0 + (r2 - s0) * (-k * tt).exp());
            let q = rec.position(r, 1);
            assert_abs_diff_eq!(q.norm(), s.sqrt(), epsilon = 1e-8);
            let alpha = a0 + g.lambda() * g.mu() * g.c() * tt;
            let gap = wrap_to_two_pi(q.y.atan2(q.x) - alpha);
            assert!(gap.min(TWO_PI - gap) < 1e-8, "t = {tt}: angle off by {gap}");
        }
    }
}

/// An independent integration of the paper's polar system \[system:rho\],
/// \[system:alpha\] (classical RK4, fixed step, written here) agrees with the
/// continuous engine, which integrates the global closed loop from local
/// measurements.
#[test]
fn continuous_engine_matches_the_polar_system() {
    let g = Gains::paper();
    let n = 5;
    let topology = Topology::new(
        n,
        [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (2, 0)].map(|(i, j)| Edge {
            i,
            j,
            weight: 1.0 + 0.1 * i as f64,
        }),
    )
    .unwrap();
    let radii = vec![1.0, 1.5, 2.0, 1.2, 0.8];
    let angles = vec![0.3, 1.7, 2.9, 4.0, 5.5];
    let g2 = Gains::new(g.lambda(), g.gamma(), g.mu(), 2.5).unwrap();
    let p = Problem::new(
        g2,
        topology.clone(),
        &FormationSpec::Polar {
            radii: radii.clone(),
            angles: angles.clone(),
        },
    )
    .unwrap();
    let init: Vec<Vec2> = (0..n)
        .map(|i| {
            let a = 0.9 * i as f64 + 0.2;
            let r = 0.5 + 0.4 * i as f64;
            Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    let (rec, _) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        init.clone(),
        continuous(1e-11, 1e-13),
        10.0,
        0.5,
    );

    // Polar state: rho_i, alpha_i (continuous). alphahat_ij = alpha_j - alpha_i + 2 pi n_ij,
    // n_ij fixed so alphahat starts in [0, 2 pi).
    let alpha0: Vec<f64> = init.iter().map(|q| q.y.atan2(q.x)).collect();
    let branch: Vec<f64> = topology
        .edges()
        .iter()
        .map(|e| {
            let d = alpha0[e.j] - alpha0[e.i];
            wrap_to_two_pi(d) - d
        })
        .collect();
    let spacing = p.formation().spacing().to_vec();
    let rhs = |x: &[f64], dx: &mut [f64]| {
        for i in 0..n {
            let mut sum = 0.0;
            for (k, e) in topology.edges().iter().enumerate() {
                if e.i == i {
                    sum += e.weight * (x[n + e.j] - x[n + i] + branch[k] - spacing[k]).tanh();
                }
            }
            let f = g2.c() + g2.mu() * sum;
            dx[i] = g2.lambda() * g2.gamma() * x[i] * (radii[i] * radii[i] - x[i] * x[i]) * f;
            dx[n + i] = g2.lambda() * g2.mu() * f;
        }
    };
    let mut x: Vec<f64> = init
        .iter()
        .map(|q| q.norm())
        .chain(alpha0.iter().copied())
        .collect();
    let h = 1e-3;
    let mut t = 0.0;
    let mut r = 0;
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
        vec![0.0; 2 * n],
    );
    while r < rec.len() {
        if (t - rec.t[r]).abs() < 1e-9 {
            for i in 0..n {
                let q = rec.position(r, i);
                assert_abs_diff_eq!(q.norm(), x[i], epsilon = 1e-7);
                let gap = wrap_to_two_pi(q.y.atan2(q.x) - x[n + i]);
                assert!(gap.min(TWO_PI - gap) < 1e-7, "agent {i} at t = {t}");
            }
            r += 1;
        }
        rhs(&x, &mut k1);
        for q in 0..2 * n {
            tmp[q] = x[q] + 0.5 * h * k1[q];
        }
        rhs(&tmp, &mut k2);
        for q in 0..2 * n {
            tmp[q] = x[q] + 0.5 * h * k2[q];
        }
        rhs(&tmp, &mut k3);
        for q in 0..2 * n {
            tmp[q] = x[q] + h * k3[q];
        }
        rhs(&tmp, &mut k4);
        for q in 0..2 * n {
            x[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
        }
        t = ((t / h).round() + 1.0) * h;
    }
}

/// With the feed-forward `v_0^i`, a moving target leaves the relative motion
/// `p_i - p_0` unchanged: continuous engine with a sinusoidal target, and
/// sampled engine with a linear one (constant `v_0`, so the hold is exact).
#[test]
fn moving_target_with_feed_forward_gives_the_static_relative_motion() {
    let p = polygon_problem(4, TopologyPreset::Ring, Gains::paper());
    let init = [
        Vec2::new(1.0, 0.2),
        Vec2::new(-0.5, 1.4),
        Vec2::new(-2.5, -0.3),
        Vec2::new(0.4, -1.9),
    ];
    let start = Vec2::new(1.0, -2.0);
    let shifted: Vec<Vec2> = init.iter().map(|&q| q + start).collect();
    let cases = [
        (
            Target::new(TargetMotion::Sine {
                start,
                speed: 0.3,
                amplitude: 1.5,
                omega: 0.7,
            })
            .unwrap(),
            continuous(1e-12, 1e-14),
        ),
        (
            Target::new(TargetMotion::Linear {
                start,
                velocity: Vec2::new(0.4, -0.3),
            })
            .unwrap(),
            Mode::Sampled { period: 0.05 },
        ),
    ];
    for (moving, mode) in cases {
        let (a, _) = run(&p, Target::fixed(start), shifted.clone(), mode, 20.0, 0.5);
        let (b, _) = run(&p, moving, shifted.clone(), mode, 20.0, 0.5);
        assert_eq!(a.t, b.t);
        for r in 0..a.len() {
            for i in 0..4 {
                let ra = a.position(r, i) - a.target[r];
                let rb = b.position(r, i) - b.target[r];
                assert!(
                    (ra - rb).norm() < 1e-9,
                    "{:?} t = {}: {:?} vs {:?}",
                    mode,
                    a.t[r],
                    ra,
                    rb
                );
            }
        }
    }
}

/// The zero-order hold converges to the continuous loop at first order:
/// halving `h` halves the error.
#[test]
fn sampled_engine_converges_to_continuous_at_first_order() {
    let p = polygon_problem(3, TopologyPreset::Ring, Gains::paper());
    let init = vec![
        Vec2::new(1.5, 0.5),
        Vec2::new(-1.0, 1.0),
        Vec2::new(0.2, -2.4),
    ];
    let target = Target::new(TargetMotion::Sine {
        start: Vec2::ZERO,
        speed: 0.2,
        amplitude: 1.0,
        omega: 0.2,
    })
    .unwrap();
    let duration = 4.0;
    let (exact, _) = run(
        &p,
        target.clone(),
        init.clone(),
        continuous(1e-12, 1e-14),
        duration,
        duration,
    );
    let last = exact.len() - 1;
    let errors: Vec<f64> = [0.02, 0.01, 0.005, 0.0025]
        .iter()
        .map(|&h| {
            let (s, _) = run(
                &p,
                target.clone(),
                init.clone(),
                Mode::Sampled { period: h },
                duration,
                duration,
            );
            assert_eq!(s.t.last(), exact.t.last());
            (0..3)
                .map(|i| (s.position(s.len() - 1, i) - exact.position(last, i)).norm())
                .fold(0.0, f64::max)
        })
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 1.0).abs() < 0.1,
            "observed order {order} from errors {errors:?}"
        );
    }
}

/// The sampled loop settles on the hold map's relative equilibrium
/// `rho*_i`, not on `R_i`, and turns by `asin(h lambda mu c)` per sample.
#[test]
fn sampled_loop_settles_on_the_hold_maps_equilibrium() {
    let g = Gains::new(0.5, 1.0, -1.0, 1.1).unwrap();
    let t = Topology::preset(TopologyPreset::Ring, 3).unwrap();
    let radii = vec![1.0, 1.6, 2.2];
    let angles = vec![0.0, 2.0, 4.0];
    let p = Problem::new(
        g,
        t,
        &FormationSpec::Polar {
            radii: radii.clone(),
            angles: angles.clone(),
        },
    )
    .unwrap();
    let h = 0.1;
    let eq = analysis::sampled_equilibrium(&p, h).unwrap();
    let init: Vec<Vec2> = (0..3)
        .map(|i| {
            let a = angles[i] + 0.3;
            Vec2::new(1.2 * radii[i] * a.cos(), 1.2 * radii[i] * a.sin())
        })
        .collect();
    let (rec, _) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        init,
        Mode::Sampled { period: h },
        300.0,
        0.1,
    );
    let last = rec.len() - 1;
    for i in 0..3 {
        let rho = rec.position(last, i).norm();
        assert_abs_diff_eq!(rho, eq.radii[i], epsilon = 1e-10);
        // And the offset is real: far above the tolerance of the check.
        assert!(
            rho - radii[i] > 1e-3,
            "agent {i}: offset {}",
            rho - radii[i]
        );
    }
    // Angle per sample at the equilibrium.
    let (a0, a1) = (rec.position(last - 1, 0), rec.position(last, 0));
    let turned = a0.cross(a1).atan2(a0.dot(a1));
    assert_abs_diff_eq!(turned, eq.angle_per_sample, epsilon = 1e-10);
    // Stable there, by the linearisation, with the paper's h.
    assert!(analysis::hold_map_stability(&p, h).unwrap().stable);
}

/// The linearised hold map loses stability at the boundary it reports, and a
/// simulation on either side of it agrees.
#[test]
fn stability_boundary_separates_settling_from_not() {
    let g = Gains::paper();
    let t = Topology::preset(TopologyPreset::Ring, 3).unwrap();
    let p = Problem::new(
        g,
        t,
        &FormationSpec::Points(presets::polygon(3, 2.0).unwrap()),
    )
    .unwrap();
    let h_star = analysis::stability_boundary(&p).unwrap();
    assert!(
        h_star > p.bounds().h_max,
        "Theorem 2's bound is sufficient, so smaller"
    );
    let eq_below = analysis::sampled_equilibrium(&p, 0.95 * h_star).unwrap();
    let start: Vec<Vec2> = eq_below
        .radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = p.formation().angles()[i] + 0.01;
            Vec2::new((r + 0.01) * a.cos(), (r + 0.01) * a.sin())
        })
        .collect();
    let (below, _) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        start.clone(),
        Mode::Sampled {
            period: 0.95 * h_star,
        },
        400.0,
        1.0,
    );
    // The last record is at t = 400, inside a hold (400 is not a whole
    // number of periods); the one before is a sample instant.
    let l = below.len() - 2;
    for i in 0..3 {
        assert_abs_diff_eq!(
            below.position(l, i).norm(),
            eq_below.radii[i],
            epsilon = 1e-6
        );
    }
    let eq_above = analysis::sampled_equilibrium(&p, 1.05 * h_star).unwrap();
    let (above, _) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        start,
        Mode::Sampled {
            period: 1.05 * h_star,
        },
        400.0,
        1.0,
    );
    let l = above.len() - 2;
    let off = (0..3)
        .map(|i| (above.position(l, i).norm() - eq_above.radii[i]).abs())
        .fold(0.0, f64::max);
    assert!(
        off > 1e-3,
        "above the boundary the equilibrium must not attract (off by {off})"
    );
}

/// With `alphahat` continuous, its sum around the ring stays the whole number
/// of turns it started with, in both engines. Checked from the positions,
/// not from the engine's own bookkeeping: each agent's polar angle around
/// the (moving) target is unwrapped over the records, and every recorded
/// `alphahat_ij` must be `theta_j - theta_i` plus the same whole number of
/// turns at every record, starting in `[0, 2pi)`. This start winds twice
/// where the hexagon winds once, so the ring keeps one turn of spacing
/// error, which the consensus shares out evenly: each edge settles at
/// `2 pi / 6`.
#[test]
fn winding_around_the_ring_is_conserved() {
    let p = polygon_problem(6, TopologyPreset::Ring, Gains::paper());
    let init: Vec<Vec2> = (0..6)
        .map(|i| {
            let a = 2.3 * i as f64;
            Vec2::new(
                (1.0 + 0.3 * i as f64) * a.cos(),
                (1.0 + 0.3 * i as f64) * a.sin(),
            )
        })
        .collect();
    let target = Target::new(TargetMotion::Circle {
        center: Vec2::new(-1.0, 0.0),
        radius: 1.0,
        omega: 0.3,
        phase: 0.0,
    })
    .unwrap();
    let edges: Vec<(usize, usize)> = p.topology().edges().iter().map(|e| (e.i, e.j)).collect();
    for mode in [continuous(1e-9, 1e-12), Mode::Sampled { period: 0.05 }] {
        let (rec, report) = run(&p, target.clone(), init.clone(), mode, 80.0, 0.05);
        assert!(report.divergence.is_none(), "{mode:?}");
        let polar = |r: usize, i: usize| {
            let d = rec.position(r, i) - rec.target[r];
            d.y.atan2(d.x)
        };
        let mut theta: Vec<f64> = (0..6).map(|i| polar(0, i)).collect();
        let mut turns0 = Vec::new();
        for r in 0..rec.len() {
            if r > 0 {
                for (i, th) in theta.iter_mut().enumerate() {
                    *th += formctl_core::wrap_to_pi(polar(r, i) - *th);
                }
            }
            for (k, &(i, j)) in edges.iter().enumerate() {
                let a = rec.alphahat(r, k);
                if r == 0 {
                    assert!((0.0..TWO_PI).contains(&a), "{mode:?}: alphahat(0) = {a}");
                }
                let n = (a - (theta[j] - theta[i])) / TWO_PI;
                assert!(
                    (n - n.round()).abs() < 1e-9,
                    "{mode:?} t = {}: edge {k} is off the positions by {n} turns",
                    rec.t[r]
                );
                if r == 0 {
                    turns0.push(n.round());
                } else {
                    assert_eq!(
                        n.round(),
                        turns0[k],
                        "{mode:?} t = {}: edge {k} jumped",
                        rec.t[r]
                    );
                }
            }
        }
        // The ring sum is the initial winding: two turns.
        let wind0: f64 = edges
            .iter()
            .map(|&(i, j)| wrap_to_two_pi(init[j].y.atan2(init[j].x) - init[i].y.atan2(init[i].x)))
            .sum();
        let target0 = target.position(0.0);
        assert!(
            target0.norm() < 1e-12,
            "the winding above is taken around the origin"
        );
        assert!((wind0 - 2.0 * TWO_PI).abs() < 1e-9, "{wind0}");
        for r in 0..rec.len() {
            let s: f64 = (0..6).map(|k| rec.alphahat(r, k)).sum();
            assert_abs_diff_eq!(s, wind0, epsilon = 1e-9);
        }
        // The left-over turn, shared evenly by the consensus (the sampled
        // loop with its circling target only nearly).
        let tol = if matches!(mode, Mode::Sampled { .. }) {
            1e-2
        } else {
            1e-3
        };
        for (k, e) in report.metrics.final_spacing_error.iter().enumerate() {
            assert!(
                (e - TWO_PI / 6.0).abs() < tol,
                "{mode:?}: edge {k} settles at {e}"
            );
        }
    }
}

/// The winding check predicts which starts can reach the formation: a ring
/// of 3 started in the opposite cyclic order winds twice where the formation
/// winds once, and is left with spacing errors.
#[test]
fn a_mismatched_winding_is_detected_and_really_does_not_converge() {
    let p = polygon_problem(3, TopologyPreset::Ring, Gains::paper());
    let good = vec![
        Vec2::new(1.0, 0.0),
        Vec2::new(-0.5, 0.8),
        Vec2::new(-0.5, -0.8),
    ];
    let bad = vec![
        Vec2::new(1.0, 0.0),
        Vec2::new(-0.5, -0.8),
        Vec2::new(-0.5, 0.8),
    ];
    assert!(analysis::winding(&p, &good, Vec2::ZERO, 4).consistent);
    let w = analysis::winding(&p, &bad, Vec2::ZERO, 4);
    assert!(!w.consistent);
    assert_eq!(w.mismatches[0].initial_turns, 2);
    assert_eq!(w.mismatches[0].desired_turns, 1);
    assert!(w.explain().contains("cannot be reached"));
    let (_, ok) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        good,
        continuous(1e-9, 1e-12),
        60.0,
        0.5,
    );
    let (_, stuck) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        bad,
        continuous(1e-9, 1e-12),
        60.0,
        0.5,
    );
    assert!(ok.metrics.convergence_time.is_some());
    assert!(stuck.metrics.convergence_time.is_none());
    // The spacing errors around the cycle add up to one whole turn.
    let total: f64 = stuck.metrics.final_spacing_error.iter().sum();
    assert_abs_diff_eq!(total, TWO_PI, epsilon = 1e-6);
}

/// A waypoint target: the engine integrates up to each vertex, and the
/// relative motion is again the static one.
#[test]
fn waypoint_target_is_followed_exactly() {
    let p = polygon_problem(3, TopologyPreset::Star, Gains::paper());
    let pts = vec![Vec2::ZERO, Vec2::new(3.0, 0.0), Vec2::new(3.0, 4.0)];
    let target = Target::new(TargetMotion::Waypoints {
        points: pts,
        speed: 0.5,
    })
    .unwrap();
    assert_eq!(target.breakpoints(100.0), vec![6.0, 14.0]);
    assert_eq!(target.position(11.0), Vec2::new(3.0, 2.5));
    let init = vec![
        Vec2::new(1.0, 0.5),
        Vec2::new(-1.0, 1.0),
        Vec2::new(0.5, -2.0),
    ];
    let (a, _) = run(
        &p,
        Target::fixed(Vec2::ZERO),
        init.clone(),
        continuous(1e-12, 1e-14),
        20.0,
        1.0,
    );
    let (b, _) = run(&p, target, init, continuous(1e-12, 1e-14), 20.0, 1.0);
    for r in 0..a.len() {
        for i in 0..3 {
            assert!(
                ((a.position(r, i) - a.target[r]) - (b.position(r, i) - b.target[r])).norm() < 1e-9
            );
        }
    }
}

/// A loop that cannot hold (c far below c_min makes f negative) runs away;
/// the run stops and says when and who, with no non-finite output.
#[test]
fn runaway_is_reported_with_time_and_agent() {
    let g = Gains::new(0.5, 1.0, -1.0, -0.5).unwrap();
    let p = polygon_problem(3, TopologyPreset::Ring, g);
    let init = vec![
        Vec2::new(3.0, 0.0),
        Vec2::new(-1.0, 2.0),
        Vec2::new(0.0, -2.5),
    ];
    for mode in [continuous(1e-9, 1e-12), Mode::Sampled { period: 0.1 }] {
        let (rec, report) = run(
            &p,
            Target::fixed(Vec2::ZERO),
            init.clone(),
            mode,
            100.0,
            0.1,
        );
        let d = report.divergence.expect("must diverge");
        assert!(d.t > 0.0 && d.t < 100.0);
        assert!(report.t_end <= d.t + 1e-12);
        // Who and why (the closed-form times and agents of a run-away are
        // in references.rs).
        assert!(
            d.agent.is_some_and(|a| (1..=3).contains(&a)),
            "{mode:?}: {d:?}"
        );
        assert!(d.reason.contains("ran away"), "{mode:?}: {d:?}");
        let last = rec.len() - 1;
        let a = d.agent.unwrap() - 1;
        assert!(
            rec.position(last, a).norm() > 3.0,
            "{mode:?}: agent {} was not on its way out: {:?}",
            a + 1,
            rec.position(last, a)
        );
        assert!(rec.positions.iter().all(|q| q.is_finite()));
        assert!(rec.t.iter().all(|&t| t <= d.t));
    }
}

#[test]
fn output_times_end_exactly_at_the_duration() {
    assert_eq!(output_times(1.0, 0.25), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(
        output_times(1.0, 0.3),
        vec![0.0, 0.3, 0.6, 0.8999999999999999, 1.0]
    );
    let t = output_times(60.0, 0.05);
    assert_eq!(t.len(), 1201);
    assert_eq!(*t.last().unwrap(), 60.0);
}

#[test]
fn bad_run_parameters_are_refused() {
    use formctl_sim::SimError;
    let cases = [
        (
            Mode::Continuous {
                rtol: 0.0,
                atol: 1e-12,
            },
            1.0,
            0.1,
            "simulation.rtol",
        ),
        (
            Mode::Continuous {
                rtol: 1e-9,
                atol: -1.0,
            },
            1.0,
            0.1,
            "simulation.atol",
        ),
        (Mode::Sampled { period: 0.0 }, 1.0, 0.1, "simulation.period"),
        (
            Mode::Sampled { period: f64::NAN },
            1.0,
            0.1,
            "simulation.period",
        ),
        (
            Mode::Sampled { period: 0.1 },
            -1.0,
            0.1,
            "simulation.duration",
        ),
        (
            Mode::Sampled { period: 0.1 },
            1.0,
            0.0,
            "simulation.output_interval",
        ),
    ];
    for (mode, d, dt, field) in cases {
        match SimulationConfig::new(mode, d, dt) {
            Err(SimError::InvalidValue { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let p = polygon_problem(3, TopologyPreset::Ring, Gains::paper());
    let cfg = SimulationConfig::new(Mode::Sampled { period: 0.1 }, 1.0, 0.1).unwrap();
    let on = vec![
        Vec2::new(1.0, 0.0),
        Vec2::new(2.0, 2.0),
        Vec2::new(1.0, 0.0),
    ];
    let start = Vec2::new(2.0, 2.0);
    match Simulation::new(p.clone(), Target::fixed(start), on, cfg) {
        Err(SimError::AgentOnTarget { agent, .. }) => assert_eq!(agent, 2),
        other => panic!("{other:?}"),
    }
    assert!(Simulation::new(p, Target::fixed(Vec2::ZERO), vec![Vec2::new(1.0, 0.0)], cfg).is_err());
    assert!(
        Target::new(TargetMotion::Circle {
            center: Vec2::ZERO,
            radius: 0.0,
            omega: 1.0,
            phase: 0.0
        })
        .is_err()
    );
    assert!(
        Target::new(TargetMotion::Waypoints {
            points: vec![Vec2::ZERO],
            speed: 1.0
        })
        .is_err()
    );
    assert!(
        Target::new(TargetMotion::Waypoints {
            points: vec![Vec2::ZERO, Vec2::ZERO],
            speed: 1.0
        })
        .is_err()
    );
    assert!(
        Target::new(TargetMotion::Sine {
            start: Vec2::ZERO,
            speed: f64::INFINITY,
            amplitude: 1.0,
            omega: 1.0
        })
        .is_err()
    );
}

/// Solver statistics of the paper's scenario on every engine and method: a
/// change to stepping shows as a snapshot diff.
#[test]
fn paper_scenario_solver_statistics() {
    use formctl_sim::Method;
    use formctl_sim::engine::EngineKind;
    let mut stats = Vec::new();
    let mut line = |label: String, r: &formctl_sim::RunReport| {
        stats.push(format!(
            "{label}: steps {} rejected {} rhs {} records {} diverged {}",
            r.solver.steps,
            r.solver.rejected,
            r.solver.rhs_evaluations,
            r.metrics.records,
            r.divergence.is_some()
        ))
    };
    for engine in [EngineKind::Reference, EngineKind::Fast] {
        for (method, name) in Method::ALL {
            let mut sim = formctl_sim::paper::simulation(continuous(1e-9, 1e-12));
            sim = sim
                .with_config(SimulationConfig {
                    method,
                    ..*sim.config()
                })
                .unwrap();
            let r = sim.run_on(engine, &mut NoObserver).unwrap();
            assert_eq!(r.engine, engine.name());
            line(format!("continuous {} {name}", engine.name()), &r);
        }
        let r = formctl_sim::paper::simulation(Mode::Sampled { period: 0.1 })
            .run_on(engine, &mut NoObserver)
            .unwrap();
        line(format!("sampled {}", engine.name()), &r);
    }
    insta::assert_snapshot!(stats.join("\n"));
}

/// The robot's path: every agent runs its own `formctl_core::AgentController`
/// on what it measures in its local frame, under a zero-order hold written
/// here. The sampled engine must produce the same trajectory.
#[test]
fn sampled_engine_matches_agents_running_their_own_controllers() {
    use formctl_core::{
        AgentController, ContinuousAngle, LocalFrame, LocalMeasurement, NeighbourSpec,
    };
    let g = Gains::new(0.6, 1.2, 0.8, 2.5).unwrap();
    let n = 5;
    let topology = Topology::new(
        n,
        [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (1, 3), (2, 0)].map(|(i, j)| Edge {
            i,
            j,
            weight: 0.5 + 0.2 * j as f64,
        }),
    )
    .unwrap();
    let p = Problem::new(
        g,
        topology.clone(),
        &FormationSpec::Points(presets::polygon(n, 1.5).unwrap()),
    )
    .unwrap();
    let target = Target::new(TargetMotion::Circle {
        center: Vec2::new(0.5, 0.5),
        radius: 1.0,
        omega: 0.4,
        phase: 1.0,
    })
    .unwrap();
    let p0 = target.position(0.0);
    let init: Vec<Vec2> = (0..n)
        .map(|i| p0 + Vec2::new(0.3 + 0.5 * i as f64, 1.0 - 0.45 * i as f64))
        .collect();
    let h = 0.05;
    let (rec, _) = run(
        &p,
        target.clone(),
        init.clone(),
        Mode::Sampled { period: h },
        10.0,
        h,
    );

    let specs: Vec<Vec<NeighbourSpec>> = (0..n)
        .map(|i| {
            topology
                .edge_range(i)
                .map(|k| NeighbourSpec {
                    weight: topology.edges()[k].weight,
                    spacing: p.formation().spacing()[k],
                })
                .collect()
        })
        .collect();
    let mut slots: Vec<Vec<ContinuousAngle>> = specs
        .iter()
        .map(|s| vec![ContinuousAngle::start(0.0); s.len()])
        .collect();
    let mut controllers: Vec<AgentController<'_>> = specs
        .iter()
        .zip(slots.iter_mut())
        .enumerate()
        .map(|(i, (s, a))| AgentController::new(g, p.formation().radii()[i], s, a).unwrap())
        .collect();
    let mut pos = init;
    for r in 0..rec.len() {
        let t = r as f64 * h;
        assert_abs_diff_eq!(rec.t[r], t, epsilon = 1e-12);
        for i in 0..n {
            assert!(
                (rec.position(r, i) - pos[i]).norm() < 1e-12,
                "agent {i} at t = {t}"
            );
        }
        let target_now = target.position(t);
        let v0 = target.velocity(t);
        let mut velocities = Vec::with_capacity(n);
        for (i, ctl) in controllers.iter_mut().enumerate() {
            // What agent i's sensors report, in its own frame.
            let frame = LocalFrame::of_agent(pos[i], target_now).unwrap();
            let m = LocalMeasurement {
                target: frame.measure_point(pos[i], target_now),
                target_velocity: frame.to_local(v0),
            };
            let neighbours: Vec<Vec2> = topology
                .measured_by(i)
                .iter()
                .map(|e| frame.measure_point(pos[i], pos[e.j]))
                .collect();
            let u = ctl.command(&m, &neighbours).unwrap();
            // Its actuators hold that velocity (turned back to the world) for h.
            velocities.push(frame.to_global(u.velocity));
            for (q, k) in topology.edge_range(i).enumerate() {
                assert_abs_diff_eq!(
                    ctl.alphahat()[q].value(),
                    rec.alphahat(r, k),
                    epsilon = 1e-12
                );
            }
        }
        for i in 0..n {
            pos[i] += h * velocities[i];
        }
    }
}

/// Both Dormand-Prince implementations behind the `Integrator` trait (the
/// `differential-equations` one and our allocation-free one) on the
/// reference problems: each meets the closed form, and they agree with each
/// other on the paper's scenario.
#[test]
fn both_integrators_meet_the_references() {
    use formctl_sim::engine::continuous;
    use formctl_sim::engine::dopri5::DormandPrinceInPlace;
    use formctl_sim::engine::integrator::{DeMethod, DormandPrince, Integrator};
    type Make = Box<dyn Fn() -> Box<dyn Integrator>>;
    let integrators: [(&str, Make); 2] = [
        (
            "differential-equations",
            Box::new(|| Box::new(DormandPrince::new(DeMethod::Dopri5, 1e-11, 1e-13))),
        ),
        (
            "in-place",
            Box::new(|| Box::new(DormandPrinceInPlace::new(1e-11, 1e-13))),
        ),
    ];
    // The lone agent's closed form.
    let (g, p, _) = lone_agent_problem();
    let start = Vec2::new(0.3, -0.2);
    let cfg = SimulationConfig::new(continuous(1e-11, 1e-13), 8.0, 0.25).unwrap();
    let sim = Simulation::new(
        p,
        Target::fixed(Vec2::ZERO),
        vec![Vec2::new(-1.0, 0.5), start],
        cfg,
    )
    .unwrap();
    let s0 = start.norm_squared();
    let k = 2.0 * g.lambda() * g.gamma() * g.c() * 4.0;
    for (name, make) in &integrators {
        let mut rec = Recording::default();
        let report = continuous::run(&sim, make().as_mut(), &mut rec).unwrap();
        assert!(report.solver.steps > 10, "{name}");
        for (r, &tt) in rec.t.iter().enumerate() {
            let s = 4.0 * s0 / (s0 + (4.0 - s0) * (-k * tt).exp());
            assert_abs_diff_eq!(rec.position(r, 1).norm(), s.sqrt(), epsilon = 1e-8);
        }
    }
    // The paper's scenario: the two implementations agree at every output.
    let sim = formctl_sim::paper::simulation(continuous(1e-11, 1e-13));
    let recs: Vec<Recording> = integrators
        .iter()
        .map(|(_, make)| {
            let mut rec = Recording::default();
            continuous::run(&sim, make().as_mut(), &mut rec).unwrap();
            rec
        })
        .collect();
    assert_eq!(recs[0].t, recs[1].t);
    for r in 0..recs[0].len() {
        for i in 0..7 {
            let gap = (recs[0].position(r, i) - recs[1].position(r, i)).norm();
            assert!(
                gap < 1e-7,
                "t = {}: agent {i} differs by {gap}",
                recs[0].t[r]
            );
        }
        for k in 0..7 {
            assert_abs_diff_eq!(
                recs[0].alphahat(r, k),
                recs[1].alphahat(r, k),
                epsilon = 1e-7
            );
        }
    }
}

/// Where the radial mode limits stability (equal radii, weak angular gain),
/// the boundary has a closed form: the radial multiplier of the hold map,
/// `1 - 2 kappa s* sqrt(1 - b^2)` with `kappa = h lambda gamma c`,
/// `b = h lambda mu c`, `s* = rho*^2`, reaches -1. The analysis must find it,
/// also on a complete graph, whose repeated eigenvalues defeat a plain QR
/// iteration.
#[test]
fn stability_boundary_matches_the_radial_closed_form() {
    for (g, preset, n, radius) in [
        (
            Gains::new(0.5, 1.0, -0.2, 1.1).unwrap(),
            TopologyPreset::Complete,
            6,
            1.5,
        ),
        (Gains::paper(), TopologyPreset::Ring, 3, 2.0),
        (
            Gains::new(0.8, 2.0, 0.3, 0.7).unwrap(),
            TopologyPreset::Star,
            4,
            1.0,
        ),
    ] {
        let t = Topology::preset(preset, n).unwrap();
        let p = Problem::new(
            g,
            t,
            &FormationSpec::Points(presets::polygon(n, radius).unwrap()),
        )
        .unwrap();
        let multiplier = |h: f64| {
            let kappa = h * g.lambda() * g.gamma() * g.c();
            let b = h * g.lambda() * g.mu() * g.c();
            let root = (1.0 - b * b).sqrt();
            let s_star = radius * radius + (1.0 - root) / kappa;
            1.0 - 2.0 * kappa * s_star * root
        };
        // The first crossing of -1, bracketed on a fine geometric grid.
        let (mut lo, mut hi) = (1e-4, 1e-4);
        while multiplier(hi) > -1.0 {
            lo = hi;
            hi *= 1.001;
            assert!(
                hi * g.lambda() * g.mu().abs() * g.c() < 1.0,
                "{preset:?}: no crossing"
            );
        }
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if multiplier(mid) > -1.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let found = analysis::stability_boundary(&p).unwrap();
        assert!(
            (found - lo).abs() < 1e-5 * lo,
            "{preset:?}: boundary {found} vs closed form {lo}"
        );
    }
}
