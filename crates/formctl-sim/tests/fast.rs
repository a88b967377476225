//! The fast engines against the reference engines (the clear path the fast
//! one is tested against): evaluation by evaluation to 1e-12 relative, one
//! hold at a time to 1e-12, whole runs within the integrator's tolerance;
//! and the same bits whatever the SIMD level or the thread count.

use formctl_core::Gains;
use formctl_core::{TWO_PI, Vec2};
use formctl_sim::engine::simd::{SimdLevel, set_override};
use formctl_sim::engine::{EngineKind, Recording};
use formctl_sim::variants::{AngleError, LawVariant, Variants};
use formctl_sim::{
    Edge, FormationSpec, Mode, Problem, Simulation, SimulationConfig, Target, TargetMotion,
    Topology, TopologyPreset,
};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random problem: N agents, a graph with a spanning tree (a preset, or a
/// ring with extra random edges and weights), random gains, radii and
/// angles, a random target and random initial positions.
#[derive(Debug, Clone)]
struct Case {
    seed: u64,
    n: usize,
    graph: u8,
    target: u8,
    mode: AngleError,
    max_speed: Option<f64>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        any::<u64>(),
        prop_oneof![2usize..12, 12usize..200, Just(1000usize)],
        0u8..5,
        0u8..4,
        prop_oneof![
            Just(AngleError::Continuous),
            Just(AngleError::Wrapped),
            Just(AngleError::Shortest)
        ],
        prop_oneof![3 => Just(None), 1 => (0.05..3.0f64).prop_map(Some)],
    )
        .prop_map(|(seed, n, graph, target, mode, max_speed)| Case {
            seed,
            n,
            graph,
            target,
            mode,
            max_speed,
        })
}

fn topology(rng: &mut ChaCha8Rng, n: usize, graph: u8) -> Topology {
    match graph {
        0 => Topology::preset(TopologyPreset::Ring, n).unwrap(),
        1 => Topology::preset(TopologyPreset::Chain, n).unwrap(),
        2 => Topology::preset(TopologyPreset::Star, n).unwrap(),
        3 if n <= 40 => Topology::preset(TopologyPreset::Complete, n).unwrap(),
        _ => {
            // A ring (a spanning tree) plus random extra edges and weights.
            let mut edges: Vec<Edge> = (0..n)
                .map(|i| Edge {
                    i,
                    j: (i + 1) % n,
                    weight: rng.random_range(0.2..2.0),
                })
                .collect();
            for _ in 0..n {
                let i = rng.random_range(0..n);
                let j = rng.random_range(0..n);
                if i != j && !edges.iter().any(|e| e.i == i && e.j == j) {
                    edges.push(Edge {
                        i,
                        j,
                        weight: rng.random_range(0.2..2.0),
                    });
                }
            }
            Topology::new(n, edges).unwrap()
        }
    }
}

fn target(rng: &mut ChaCha8Rng, kind: u8) -> Target {
    let start = Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
    let motion = match kind {
        0 => TargetMotion::Static { start },
        1 => TargetMotion::Linear {
            start,
            velocity: Vec2::new(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)),
        },
        2 => TargetMotion::Sine {
            start,
            speed: rng.random_range(-0.4..0.4),
            amplitude: rng.random_range(0.0..1.5),
            omega: rng.random_range(0.0..0.6),
        },
        _ => TargetMotion::Circle {
            center: start,
            radius: rng.random_range(0.1..2.0),
            omega: rng.random_range(-0.5..0.5),
            phase: rng.random_range(0.0..TWO_PI),
        },
    };
    Target::new(motion).unwrap()
}

fn simulation(c: &Case, mode: Mode, duration: f64, output: f64) -> Simulation {
    let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
    let topology = topology(&mut rng, c.n, c.graph);
    let d_max = topology.d_max();
    let lambda = rng.random_range(0.1..1.0);
    let gamma = rng.random_range(0.1..1.5);
    let mu: f64 = rng.random_range(0.3..1.5) * if rng.random::<bool>() { 1.0 } else { -1.0 };
    let c_gain = mu.abs() * d_max * rng.random_range(1.05..2.0);
    let gains = Gains::new(lambda, gamma, mu, c_gain).unwrap();
    let radii: Vec<f64> = (0..c.n).map(|_| rng.random_range(0.5..3.0)).collect();
    let angles: Vec<f64> = (0..c.n).map(|_| rng.random_range(0.0..TWO_PI)).collect();
    let problem = Problem::new(gains, topology, &FormationSpec::Polar { radii, angles }).unwrap();
    let target = target(&mut rng, c.target);
    let p0 = target.position(0.0);
    let initial: Vec<Vec2> = (0..c.n)
        .map(|_| p0 + Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)))
        .collect();
    let cfg = SimulationConfig::new(mode, duration, output).unwrap();
    Simulation::new(problem, target, initial, cfg)
        .unwrap()
        .with_variants(Variants {
            law: LawVariant {
                angle_error: c.mode,
                compensate_hold: false,
                max_speed: c.max_speed,
            },
            ..Variants::default()
        })
        .unwrap()
}

/// `|a - b| <= tol max(|a|, |b|, floor)` for every component.
fn close(a: &[f64], b: &[f64], tol: f64, floor: f64) -> Result<(), String> {
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let scale = x.abs().max(y.abs()).max(floor);
        let gap = (x - y).abs();
        if gap.is_nan() || gap > tol * scale {
            return Err(format!(
                "component {k}: {x} vs {y} (gap {:e}, scale {scale})",
                (x - y).abs()
            ));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The continuous law, evaluated once by each engine at the same state
    /// and time: absolute velocities and angular rates agree to 1e-12
    /// relative (the scale of a component is at least the largest speed).
    #[test]
    fn fast_rates_equal_the_reference_rates(c in case(), t in 0.0..30.0f64) {
        let sim = simulation(&c, Mode::Continuous { rtol: 1e-9, atol: 1e-12 }, 40.0, 1.0);
        let fast = formctl_sim::engine::fast::continuous::rates_at(&sim, t).unwrap();
        let reference = formctl_sim::engine::continuous::rates_at(&sim, t).unwrap();
        let n = c.n;
        let speed = fast[..2 * n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let spin = fast[2 * n..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        close(&fast[..2 * n], &reference[..2 * n], 1e-12, speed).map_err(TestCaseError::fail)?;
        close(&fast[2 * n..], &reference[2 * n..], 1e-12, spin).map_err(TestCaseError::fail)?;
    }

    /// The sampled law, a few holds by each engine from the same start:
    /// positions and continuous alphahat agree to 1e-12 relative.
    #[test]
    fn fast_holds_equal_the_reference_holds(c in case(), h in 0.01..0.2f64) {
        let sim = simulation(&c, Mode::Sampled { period: h }, 5.0 * h, h);
        let run = |engine| {
            let mut rec = Recording::default();
            let r = sim.run_on(engine, &mut rec).unwrap();
            (r, rec)
        };
        let (rf, fast) = run(EngineKind::Fast);
        let (rr, reference) = run(EngineKind::Reference);
        prop_assert_eq!(rf.engine, "fast");
        prop_assert_eq!(rr.engine, "reference");
        prop_assert_eq!(rf.divergence.is_some(), rr.divergence.is_some());
        prop_assert_eq!(fast.len(), reference.len());
        let flat = |r: &Recording| r.positions.iter().flat_map(|p| [p.x, p.y]).collect::<Vec<_>>();
        let scale = flat(&reference).iter().fold(1.0f64, |m, v| m.max(v.abs()));
        close(&flat(&fast), &flat(&reference), 1e-12, scale).map_err(TestCaseError::fail)?;
        close(&fast.alphahat, &reference.alphahat, 1e-12, TWO_PI).map_err(TestCaseError::fail)?;
        prop_assert_eq!(rf.solver, rr.solver);
    }
}

/// Whole runs, both laws, moving targets, several graphs: the fast and the
/// reference engine agree within what the tolerance allows (continuous: at
/// rtol 1e-10 to 1e-6 of the scale; sampled: rounding only, 1e-9 after
/// 300 holds).
#[test]
fn whole_runs_agree_within_the_tolerance() {
    for (k, (n, graph, target)) in [(7, 0, 2), (12, 4, 3), (5, 2, 1), (30, 1, 0), (9, 3, 2)]
        .into_iter()
        .enumerate()
    {
        let c = Case {
            seed: 100 + k as u64,
            n,
            graph,
            target,
            mode: AngleError::Continuous,
            max_speed: None,
        };
        for mode in [
            Mode::Continuous {
                rtol: 1e-10,
                atol: 1e-13,
            },
            Mode::Sampled { period: 0.05 },
        ] {
            let sim = simulation(&c, mode, 15.0, 0.5);
            let mut fast = Recording::default();
            let mut reference = Recording::default();
            let rf = sim.run_on(EngineKind::Fast, &mut fast).unwrap();
            let rr = sim.run_on(EngineKind::Reference, &mut reference).unwrap();
            // Where a run diverges (too long a period for the complete
            // graph's gain), both engines say so at the same time and agent.
            assert_eq!(
                rf.divergence.as_ref().map(|d| (d.t, d.agent)),
                rr.divergence.as_ref().map(|d| (d.t, d.agent)),
                "case {k} {}",
                mode.name()
            );
            assert_eq!(fast.t, reference.t);
            let tol = if mode.period().is_some() { 1e-9 } else { 1e-6 };
            for r in 0..fast.len() {
                for i in 0..n {
                    let gap = (fast.position(r, i) - reference.position(r, i)).norm();
                    assert!(
                        gap <= tol * 3.0,
                        "case {k} {}: t = {}: agent {} differs by {gap:e}",
                        mode.name(),
                        fast.t[r],
                        i + 1
                    );
                }
            }
            let gap = fast
                .alphahat
                .iter()
                .zip(&reference.alphahat)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(gap <= tol * 10.0, "case {k}: alphahat differs by {gap:e}");
        }
    }
}

/// The SIMD level never changes a result: every level this CPU supports
/// gives the same bits, on the paper's runs and on a random problem with
/// every angle-error mode.
#[test]
fn every_simd_level_gives_the_same_bits() {
    let levels = SimdLevel::supported();
    eprintln!("SIMD levels on this CPU: {levels:?}");
    let mut sims = vec![
        formctl_sim::paper::simulation(Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        }),
        formctl_sim::paper::simulation(Mode::Sampled { period: 0.1 }),
    ];
    // Large enough for the integrator's loops to run at the chosen level too.
    let big = Case {
        seed: 9,
        n: formctl_sim::engine::dopri5::SIMD_MIN.div_ceil(3) + 11,
        graph: 4,
        target: 1,
        mode: AngleError::Continuous,
        max_speed: None,
    };
    sims.push(simulation(
        &big,
        Mode::Continuous {
            rtol: 1e-8,
            atol: 1e-11,
        },
        5.0,
        0.5,
    ));
    for mode in [AngleError::Wrapped, AngleError::Shortest] {
        let c = Case {
            seed: 7,
            n: 37,
            graph: 4,
            target: 2,
            mode,
            max_speed: Some(1.0),
        };
        sims.push(simulation(&c, Mode::Sampled { period: 0.05 }, 10.0, 0.5));
        sims.push(simulation(
            &c,
            Mode::Continuous {
                rtol: 1e-8,
                atol: 1e-11,
            },
            10.0,
            0.5,
        ));
    }
    for (k, sim) in sims.iter().enumerate() {
        let mut results = Vec::new();
        for &level in &levels {
            set_override(Some(level));
            let mut rec = Recording::default();
            let r = sim.run_on(EngineKind::Fast, &mut rec);
            results.push((level, r.unwrap(), rec));
        }
        set_override(None);
        for (level, r, rec) in &results[1..] {
            assert_eq!(
                *r, results[0].1,
                "case {k}: {level:?} vs {:?}",
                results[0].0
            );
            assert_eq!(*rec, results[0].2, "case {k}: {level:?}");
        }
    }
}

/// Above the parallel thresholds the fast engines and the integrator's loops
/// (stages, the fused error norm and dense output) split their work across
/// threads: pools of 1, 2 and 4 threads give the same bits.
#[test]
fn thread_counts_give_the_same_bits() {
    let n = formctl_sim::engine::fast::PARALLEL_MIN
        .max(formctl_sim::engine::dopri5::PARALLEL_MIN.div_ceil(3))
        + 1000;
    let c = Case {
        seed: 3,
        n,
        graph: 0,
        target: 2,
        mode: AngleError::Continuous,
        max_speed: None,
    };
    for (mode, duration) in [
        (Mode::Sampled { period: 0.1 }, 1.0),
        (
            Mode::Continuous {
                rtol: 1e-6,
                atol: 1e-9,
            },
            0.3,
        ),
    ] {
        let sim = simulation(&c, mode, duration, duration);
        let mut results = Vec::new();
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut rec = Recording::default();
            let r = pool
                .install(|| sim.run_on(EngineKind::Fast, &mut rec))
                .unwrap();
            assert_eq!(r.engine, "fast");
            results.push((r, rec));
        }
        for (k, (r, rec)) in results.iter().enumerate().skip(1) {
            assert_eq!(
                *r,
                results[0].0,
                "{} with {} threads",
                mode.name(),
                [1, 2, 4][k]
            );
            assert_eq!(*rec, results[0].1, "{}", mode.name());
        }
    }
}

/// A swarm's run from outside rayon's pool leads a team of threads
/// (`engine::team`): teams of 2 and 3 threads, and the team of rayon's own
/// thread count, give the bits of one thread, for both laws, with the
/// records' metrics (above `metrics::STRIPS_FROM` agents, so the closest
/// pair's sort and strips run on the team too).
#[test]
fn teams_give_the_same_bits_as_one_thread() {
    use formctl_sim::engine::team;
    let n = formctl_sim::engine::metrics::STRIPS_FROM + 1000;
    let c = Case {
        seed: 5,
        n,
        graph: 0,
        target: 2,
        mode: AngleError::Continuous,
        max_speed: None,
    };
    for (mode, duration) in [
        (Mode::Sampled { period: 0.1 }, 0.3),
        (
            Mode::Continuous {
                rtol: 1e-6,
                atol: 1e-9,
            },
            0.05,
        ),
    ] {
        let sim = simulation(&c, mode, duration, duration);
        let run = |threads: Option<usize>| {
            let mut rec = Recording::default();
            let r = match threads {
                Some(1) => rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap()
                    .install(|| sim.run_on(EngineKind::Fast, &mut rec)),
                Some(t) => team::scope_with(t, || {
                    assert!(team::leading());
                    sim.run_on(EngineKind::Fast, &mut rec)
                }),
                None => sim.run_on(EngineKind::Fast, &mut rec),
            }
            .unwrap();
            assert_eq!(r.engine, "fast");
            assert!(!team::leading());
            (r, rec)
        };
        let one = run(Some(1));
        assert!(one.1.len() >= 2, "{}: records", mode.name());
        for threads in [Some(2), Some(3), None] {
            assert_eq!(
                run(threads),
                one,
                "{} on a team of {threads:?}",
                mode.name()
            );
        }
    }
}

/// Above the parallel threshold, on graphs whose agents measure several
/// agents or none (a ring with random extra weighted edges, a chain), the
/// chunks' edge ranges end inside a block of lanes: the fast sampled engine
/// still holds what the reference engine holds (1e-12, every record) and
/// gives the same bits with 1 and 2 threads.
#[test]
fn parallel_chunks_of_general_graphs_match_the_reference() {
    let n = formctl_sim::engine::fast::PARALLEL_MIN + 1003;
    for graph in [4, 1] {
        let c = Case {
            seed: 11 + graph as u64,
            n,
            graph,
            target: 1,
            mode: AngleError::Continuous,
            max_speed: None,
        };
        let sim = simulation(&c, Mode::Sampled { period: 0.01 }, 0.1, 0.02);
        let run = |engine, threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut rec = Recording::default();
            let r = pool.install(|| sim.run_on(engine, &mut rec)).unwrap();
            (r, rec)
        };
        let (rf, fast) = run(EngineKind::Fast, 1);
        let (rf2, fast2) = run(EngineKind::Fast, 2);
        let (rr, reference) = run(EngineKind::Reference, 1);
        assert_eq!(rf.engine, "fast");
        assert_eq!(
            (&rf, &fast),
            (&rf2, &fast2),
            "graph {graph}: 1 vs 2 threads"
        );
        assert_eq!(
            (&rf.divergence, &rr.divergence),
            (&None, &None),
            "graph {graph}"
        );
        assert_eq!(fast.len(), reference.len());
        let flat = |r: &Recording| {
            r.positions
                .iter()
                .flat_map(|p| [p.x, p.y])
                .collect::<Vec<_>>()
        };
        let scale = flat(&reference).iter().fold(1.0f64, |m, v| m.max(v.abs()));
        close(&flat(&fast), &flat(&reference), 1e-12, scale).unwrap();
        close(&fast.alphahat, &reference.alphahat, 1e-12, TWO_PI).unwrap();
        // The metrics from states equal to rounding: the same closest pair
        // at the same record.
        let pair = |r: &formctl_sim::RunReport| {
            r.metrics
                .min_pair_distance
                .map(|m| (m.agents, m.t, (m.value * 1e9).round()))
        };
        assert_eq!(pair(&rf), pair(&rr), "graph {graph}: closest pair");
        assert_eq!(rf.metrics.records, rr.metrics.records);
    }
}

/// `alphahat` from the auxiliary angles (what the fast continuous engine
/// records) equals the reading from local measurements (what the
/// reference engine records), all along a run.
#[test]
fn alphahat_from_the_angles_equals_the_measured_one() {
    let sim = formctl_sim::paper::simulation(Mode::Continuous {
        rtol: 1e-10,
        atol: 1e-13,
    });
    let mut fast = Recording::default();
    sim.run_on(EngineKind::Fast, &mut fast).unwrap();
    // The reading an agent would make, from the fast engine's own positions.
    for r in (0..fast.len()).step_by(37) {
        let p0 = fast.target[r];
        for (k, e) in sim.problem().topology().edges().iter().enumerate() {
            let pi = fast.position(r, e.i);
            let pj = fast.position(r, e.j);
            let frame = formctl_core::LocalFrame::of_agent(pi, p0).unwrap();
            let raw =
                formctl_core::alphahat(frame.measure_point(pi, p0), frame.measure_point(pi, pj));
            let a = fast.alphahat(r, k);
            let turns = ((a - raw) / TWO_PI).round();
            assert!(
                (a - raw - TWO_PI * turns).abs() < 1e-9,
                "t = {}: edge {k}: {a} vs reading {raw}",
                fast.t[r]
            );
        }
    }
}
