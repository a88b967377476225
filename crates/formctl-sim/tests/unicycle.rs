//! Differential-drive robots: exact arcs, limits on every step, the
//! `l -> 0` limit, the continuous engine against an independent RK4.

use formctl_core::{Gains, LimitFlags, Pose, TWO_PI, Unicycle, Vec2, Wheels};
use formctl_sim::config::EngineChoice;
use formctl_sim::engine::unicycle::arc;
use formctl_sim::engine::{EngineKind, Recording};
use formctl_sim::initial::initial_headings;
use formctl_sim::variants::{HEADING_STREAM, Headings, Noise, RobotModel, Stepping, Variants};
use formctl_sim::{
    FormationSpec, Mode, Problem, SimError, Simulation, SimulationConfig, Target, Topology,
    TopologyPreset, paper,
};
use proptest::prelude::*;

fn unicycle(sim: Simulation, robot: Unicycle, headings: Headings) -> Simulation {
    sim.with_variants(Variants {
        robot: RobotModel::Unicycle {
            robot,
            headings,
            stepping: Stepping::Exact,
            testbed: None,
        },
        ..Variants::default()
    })
    .unwrap()
}

fn limited() -> Unicycle {
    Unicycle::new(0.1, 1.5, 2.5)
        .unwrap()
        .with_wheels(Wheels {
            wheel_radius: 0.05,
            axle_length: 0.3,
            max_wheel_speed: Some(25.0),
        })
        .unwrap()
}

fn record(sim: &Simulation) -> (formctl_sim::RunReport, Recording) {
    let mut rec = Recording::default();
    let r = sim.run(&mut rec).unwrap();
    (r, rec)
}

proptest! {
    /// A held `(v, omega)` drives a full circle in `2 pi / omega`, in one
    /// hold or in several, back to its start.
    #[test]
    fn a_held_command_returns_to_its_start_after_a_full_turn(
        x in -2.0..2.0f64, y in -2.0..2.0f64, theta in -4.0..4.0f64,
        v in -1.0..1.0f64, omega in prop_oneof![-5.0..-0.05f64, 0.05..5.0f64],
        pieces in 1usize..8,
    ) {
        let start = Pose::new(x, y, theta);
        let period = TWO_PI / omega.abs();
        let mut p = start;
        for _ in 0..pieces {
            p = arc(p, v, omega, period / pieces as f64);
        }
        prop_assert!((p.x - x).abs() <= 1e-12 && (p.y - y).abs() <= 1e-12, "{p:?} vs {start:?}");
        prop_assert!((p.theta - theta - omega.signum() * TWO_PI).abs() <= 1e-12);
        // Halfway round, the robot is a diameter 2 |v / omega| away.
        let half = arc(start, v, omega, period / 2.0);
        let d = ((half.x - x).powi(2) + (half.y - y).powi(2)).sqrt();
        prop_assert!((d - 2.0 * (v / omega).abs()).abs() <= 1e-12);
    }

    /// The arc against the textbook form
    /// `x += v/omega (sin(theta + omega dt) - sin theta)`, `y -= v/omega
    /// (cos(theta + omega dt) - cos theta)` where that form is accurate, and
    /// against the straight segment as `omega -> 0`.
    #[test]
    fn the_arc_is_the_closed_form_and_tends_to_the_segment(
        theta in -4.0..4.0f64, v in -1.0..1.0f64, omega in 0.2..5.0f64, dt in 0.01..1.0f64,
    ) {
        let p = arc(Pose::new(0.3, -0.2, theta), v, omega, dt);
        let x = 0.3 + v / omega * ((theta + omega * dt).sin() - theta.sin());
        let y = -0.2 - v / omega * ((theta + omega * dt).cos() - theta.cos());
        prop_assert!((p.x - x).abs() <= 1e-13 && (p.y - y).abs() <= 1e-13);
        for w in [0.0, 1e-12, 1e-9, 1e-6, 1e-5, 1.99e-4 / dt, 2.01e-4 / dt] {
            let q = arc(Pose::new(0.0, 0.0, theta), v, w, dt);
            // The exact chord is v dt sinc(w dt / 2) along theta + w dt / 2.
            let phi = w * dt;
            let len = v * dt * (1.0 - phi * phi / 24.0);
            let (s, c) = (theta + phi / 2.0).sin_cos();
            prop_assert!((q.x - len * c).abs() <= 1e-15 && (q.y - len * s).abs() <= 1e-15,
                "w = {w}: {q:?}");
        }
    }
}

/// Sampled mode: between two samples every robot drives the exact arc of
/// its held, limited `(v, omega)`; no limit is exceeded on any step; the
/// recorded point is `l` ahead of the recorded axle.
#[test]
fn sampled_robots_drive_exact_arcs_within_their_limits() {
    let robot = limited();
    let base = paper::simulation(Mode::Sampled { period: 0.1 });
    let cfg = SimulationConfig::new(Mode::Sampled { period: 0.1 }, 15.0, 0.1).unwrap();
    let sim = unicycle(
        base.with_config(cfg).unwrap(),
        robot,
        Headings::FacingTarget,
    );
    let (report, rec) = record(&sim);
    assert!(report.divergence.is_none());
    let r = rec.robot.as_ref().expect("a robot recording");
    let n = rec.agents;
    let w = robot.wheels().unwrap();
    let mut any_limit = 0;
    for k in 0..rec.len() {
        for i in 0..n {
            let e = k * n + i;
            assert!(r.v[e].abs() <= robot.max_linear() * (1.0 + 1e-15));
            assert!(r.omega[e].abs() <= robot.max_angular() * (1.0 + 1e-15));
            let (wr, wl) = r.wheel_speeds(e).unwrap();
            assert!(wr.abs().max(wl.abs()) <= w.max_wheel_speed.unwrap() * (1.0 + 1e-12));
            any_limit += usize::from(r.limits[e] != 0);
            let p = rec.position(k, i);
            let a = r.axle[e];
            let (s, c) = r.theta[e].sin_cos();
            assert!((p.x - a.x - 0.1 * c).abs() < 1e-14 && (p.y - a.y - 0.1 * s).abs() < 1e-14);
            if k + 1 < rec.len() {
                let (v, om, th) = (r.v[e], r.omega[e], r.theta[e]);
                let dt = rec.t[k + 1] - rec.t[k];
                let (x1, y1) = if (om * dt).abs() > 1e-3 {
                    (
                        a.x + v / om * ((th + om * dt).sin() - th.sin()),
                        a.y - v / om * ((th + om * dt).cos() - th.cos()),
                    )
                } else {
                    // The chord v dt sinc(phi / 2) along the mid heading.
                    let phi = om * dt;
                    let len = v * dt * (1.0 - phi * phi / 24.0);
                    let (s, c) = (th + phi / 2.0).sin_cos();
                    (a.x + len * c, a.y + len * s)
                };
                let tol = 1e-12;
                let b = r.axle[e + n];
                assert!(
                    (b.x - x1).abs() < tol && (b.y - y1).abs() < tol,
                    "k {k} i {i}"
                );
                assert!((r.theta[e + n] - th - om * dt).abs() < 1e-12);
            }
        }
    }
    assert!(any_limit > 0, "the limits should have acted in this run");
    // Time at the limits: exactly the held intervals that had each flag.
    let rr = report.robot.unwrap();
    for i in 0..n {
        let expected: f64 = (0..rec.len() - 1)
            .filter(|&k| r.limits[k * n + i] & LimitFlags::LINEAR != 0)
            .map(|k| rec.t[k + 1] - rec.t[k])
            .sum();
        assert!(
            (rr.at_linear[i] - expected).abs() < 1e-9,
            "{} {}",
            rr.at_linear[i],
            expected
        );
        assert!(rr.at_any[i] >= rr.at_linear[i].max(rr.at_angular[i]).max(rr.at_wheel[i]));
    }
}

/// Continuous mode: the limits hold at every recorded state, and the run
/// reaches the same formation structure (it converges).
#[test]
fn continuous_robots_stay_within_their_limits() {
    let robot = limited();
    let mode = Mode::Continuous {
        rtol: 1e-8,
        atol: 1e-10,
    };
    let base = paper::simulation(mode);
    let cfg = SimulationConfig::new(mode, 20.0, 0.05).unwrap();
    let sim = unicycle(
        base.with_config(cfg).unwrap(),
        robot,
        Headings::FacingTarget,
    );
    let (report, rec) = record(&sim);
    assert!(report.divergence.is_none());
    let r = rec.robot.as_ref().unwrap();
    for e in 0..r.v.len() {
        assert!(r.v[e].abs() <= robot.max_linear() * (1.0 + 1e-15));
        assert!(r.omega[e].abs() <= robot.max_angular() * (1.0 + 1e-15));
        let (wr, wl) = r.wheel_speeds(e).unwrap();
        assert!(wr.abs().max(wl.abs()) <= 25.0 * (1.0 + 1e-12));
    }
    // Time at the limits, measured over the integrator's steps, against
    // the same measured on the recorded states (every 0.05 s).
    let rr = report.robot.unwrap();
    let n = rec.agents;
    for i in 0..n {
        let sampled: f64 = (0..rec.len() - 1)
            .filter(|&k| r.limits[(k + 1) * n + i] != 0)
            .map(|k| rec.t[k + 1] - rec.t[k])
            .sum();
        eprintln!(
            "robot {}: at a limit {:.3} s (steps) / {sampled:.3} s (records)",
            i + 1,
            rr.at_any[i]
        );
        assert!(
            (rr.at_any[i] - sampled).abs() < 0.5,
            "{} vs {sampled}",
            rr.at_any[i]
        );
    }
    assert!(rr.max_at_any() > 0.0);
}

/// As `l -> 0` without limits the controlled points follow the
/// single-integrator trajectories: the point moves with `u` exactly, and
/// starts `l` ahead of the axle where the single integrator starts, so the
/// difference is first order in `l`.
#[test]
fn controlled_points_approach_the_single_integrator_like_l() {
    let mode = Mode::Continuous {
        rtol: 1e-10,
        atol: 1e-12,
    };
    let cfg = SimulationConfig::new(mode, 5.0, 0.05).unwrap();
    let base = paper::simulation(mode).with_config(cfg).unwrap();
    let (_, si) = record(&base);
    let ls = [0.04, 0.02, 0.01, 0.005];
    let mut diffs = Vec::new();
    for &l in &ls {
        let robot = Unicycle::new(l, f64::INFINITY, f64::INFINITY).unwrap();
        let (rep, rec) = record(&unicycle(base.clone(), robot, Headings::FacingTarget));
        assert!(rep.divergence.is_none());
        assert_eq!(rec.len(), si.len());
        let d = (0..rec.positions.len())
            .map(|k| (rec.positions[k] - si.positions[k]).norm())
            .fold(0.0, f64::max);
        diffs.push(d);
    }
    // Least-squares slope of log d against log l.
    let xs: Vec<f64> = ls.iter().map(|l| l.ln()).collect();
    let ys: Vec<f64> = diffs.iter().map(|d| d.ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / 4.0, ys.iter().sum::<f64>() / 4.0);
    let order = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    eprintln!("l -> 0: max |p_uni - p_si| = {diffs:?} at l = {ls:?}; order {order:.4}");
    assert!((order - 1.0).abs() < 0.05, "order {order}, diffs {diffs:?}");
    // At t = 0 the difference is exactly l; it grows by a bounded factor.
    for (d, l) in diffs.iter().zip(ls) {
        assert!(*d >= l * (1.0 - 1e-9) && *d < 10.0 * l, "{d} at l = {l}");
    }
}

/// The continuous unicycle engine against an RK4 of the robots' ODE
/// written out here from the paper's law in global form.
#[test]
fn the_continuous_engine_matches_an_independent_rk4() {
    let n = 3;
    let gains = Gains::paper();
    let shape: Vec<Vec2> = (0..n)
        .map(|k| {
            let a = TWO_PI * k as f64 / n as f64;
            Vec2::new(1.0 * a.cos(), 1.0 * a.sin())
        })
        .collect();
    let problem = Problem::new(
        gains,
        Topology::preset(TopologyPreset::Ring, n).unwrap(),
        &FormationSpec::Points(shape),
    )
    .unwrap();
    let axles = vec![
        Vec2::new(1.6, 0.3),
        Vec2::new(-0.4, 1.1),
        Vec2::new(0.2, -0.9),
    ];
    let headings = vec![0.4, -2.0, 2.5];
    let (l, vmax) = (0.1, 0.7);
    let robot = Unicycle::new(l, vmax, f64::INFINITY).unwrap();
    let mode = Mode::Continuous {
        rtol: 1e-11,
        atol: 1e-13,
    };
    let duration = 3.0;
    let sim = Simulation::new(
        problem.clone(),
        Target::fixed(Vec2::ZERO),
        axles.clone(),
        SimulationConfig::new(mode, duration, 0.5).unwrap(),
    )
    .unwrap();
    let sim = unicycle(sim, robot, Headings::Given(headings.clone()));
    assert_eq!(sim.engine().unwrap(), EngineKind::Reference);
    let (_, rec) = record(&sim);

    // RK4 on s = [x, y, theta, alpha] per robot.
    let edges = problem.topology().edges().to_vec();
    let d = problem.formation().spacing().to_vec();
    let radii = problem.formation().radii().to_vec();
    let point = |s: &[f64], i: usize| {
        Vec2::new(
            s[4 * i] + l * s[4 * i + 2].cos(),
            s[4 * i + 1] + l * s[4 * i + 2].sin(),
        )
    };
    let mut s = vec![0.0; 4 * n];
    for i in 0..n {
        s[4 * i] = axles[i].x;
        s[4 * i + 1] = axles[i].y;
        s[4 * i + 2] = headings[i];
    }
    for i in 0..n {
        let p = point(&s, i);
        s[4 * i + 3] = p.y.atan2(p.x);
    }
    // Branches so that every alphahat starts in [0, 2 pi).
    let branch: Vec<f64> = edges
        .iter()
        .map(|e| {
            let diff = s[4 * e.j + 3] - s[4 * e.i + 3];
            -(TWO_PI * (diff / TWO_PI).floor())
        })
        .collect();
    let f = |s: &[f64]| -> Vec<f64> {
        let mut ds = vec![0.0; 4 * n];
        for i in 0..n {
            let p = point(s, i);
            let rho = p.norm();
            let er = Vec2::new(p.x / rho, p.y / rho);
            let et = Vec2::new(-er.y, er.x);
            let mut fi = gains.c();
            for (k, e) in edges.iter().enumerate() {
                if e.i == i {
                    let a = s[4 * e.j + 3] - s[4 * i + 3] + branch[k];
                    fi += gains.mu() * e.weight * (a - d[k]).tanh();
                }
            }
            let scale = gains.lambda() * rho * fi;
            let u = Vec2::new(
                scale
                    * (gains.gamma() * (radii[i] * radii[i] - rho * rho) * er.x
                        + gains.mu() * et.x),
                scale
                    * (gains.gamma() * (radii[i] * radii[i] - rho * rho) * er.y
                        + gains.mu() * et.y),
            );
            let th = s[4 * i + 2];
            let v = (th.cos() * u.x + th.sin() * u.y).clamp(-vmax, vmax);
            let om = (-th.sin() * u.x + th.cos() * u.y) / l;
            let pdot = Vec2::new(
                v * th.cos() - l * om * th.sin(),
                v * th.sin() + l * om * th.cos(),
            );
            ds[4 * i] = v * th.cos();
            ds[4 * i + 1] = v * th.sin();
            ds[4 * i + 2] = om;
            ds[4 * i + 3] = (p.x * pdot.y - p.y * pdot.x) / (rho * rho);
        }
        ds
    };
    let h = 2e-4;
    let steps_per_record = (0.5 / h) as usize;
    let mut worst: f64 = 0.0;
    for r in 0..rec.len() {
        if r > 0 {
            for _ in 0..steps_per_record {
                let k1 = f(&s);
                let s2: Vec<f64> = s.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
                let k2 = f(&s2);
                let s3: Vec<f64> = s.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
                let k3 = f(&s3);
                let s4: Vec<f64> = s.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
                let k4 = f(&s4);
                for q in 0..s.len() {
                    s[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
                }
            }
        }
        let rr = rec.robot.as_ref().unwrap();
        for i in 0..n {
            let e = r * n + i;
            worst = worst
                .max((rr.axle[e].x - s[4 * i]).abs())
                .max((rr.axle[e].y - s[4 * i + 1]).abs())
                .max((rr.theta[e] - s[4 * i + 2]).abs())
                .max((rec.position(r, i) - point(&s, i)).norm());
        }
    }
    assert!((rec.t[rec.len() - 1] - duration).abs() < 1e-12);
    assert!(worst < 1e-6, "engine vs RK4: {worst:e}");
}

/// Headings: facing the target by default; random ones reproducible, in
/// `[-pi, pi)`, on their own stream (the positions do not change).
#[test]
fn headings_face_the_target_or_are_drawn_reproducibly() {
    let axles = paper::initial(paper::SEED);
    let p0 = Vec2::new(0.5, -0.25);
    let facing = initial_headings(&Headings::FacingTarget, &axles, p0);
    for (a, th) in axles.iter().zip(&facing) {
        let d = p0 - *a;
        assert!((th.cos() * d.y - th.sin() * d.x).abs() < 1e-12 * d.norm());
        assert!(th.cos() * d.x + th.sin() * d.y > 0.0);
    }
    let random = Headings::Random { seed: 7, stream: 0 };
    let a = initial_headings(&random, &axles, p0);
    assert_eq!(a, initial_headings(&random, &axles, p0));
    assert!(
        a.iter()
            .all(|t| (-std::f64::consts::PI..std::f64::consts::PI).contains(t))
    );
    let b = initial_headings(&Headings::Random { seed: 7, stream: 1 }, &axles, p0);
    assert_ne!(a, b);
    // Independent of the positions' own stream: ChaCha8 on HEADING_STREAM.
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    rng.set_stream(HEADING_STREAM);
    let first: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    assert_eq!(first, a[0]);
}

/// The fast engines do not cover unicycles: `auto` routes them to the
/// reference engine, `fast` is refused naming them; what the unicycle
/// engines do not combine with is refused naming `robot.model`; headings of
/// the wrong length name `initial.headings`.
#[test]
fn unicycles_run_on_the_reference_engine_and_bad_combinations_are_refused() {
    let mode = Mode::Sampled { period: 0.1 };
    let sim = unicycle(paper::simulation(mode), limited(), Headings::FacingTarget);
    assert_eq!(sim.engine().unwrap(), EngineKind::Reference);
    let mut cfg = *sim.config();
    cfg.engine = EngineChoice::Fast;
    let err = sim.with_config(cfg).unwrap().engine().unwrap_err();
    assert!(err.to_string().contains("unicycle"), "{err}");
    let robot = RobotModel::Unicycle {
        robot: limited(),
        headings: Headings::Given(vec![0.0; 3]),
        stepping: Stepping::Exact,
        testbed: None,
    };
    let e = paper::simulation(mode)
        .with_variants(Variants {
            robot,
            ..Variants::default()
        })
        .unwrap_err();
    assert!(matches!(&e, SimError::LengthMismatch { field, .. } if field == "initial.headings"));
    let e = paper::simulation(mode)
        .with_variants(Variants {
            robot: RobotModel::Unicycle {
                robot: limited(),
                headings: Headings::FacingTarget,
                stepping: Stepping::Exact,
                testbed: None,
            },
            noise: Some(Noise {
                bearing: 0.01,
                range: 0.0,
                target_velocity: 0.0,
                seed: 1,
                interval: 0.1,
            }),
            ..Variants::default()
        })
        .unwrap_err();
    assert!(
        matches!(&e, SimError::Unsupported { field, .. } if field == "robot.model"),
        "{e}"
    );
}
