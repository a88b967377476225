//! The ensemble engine against the single-run fast engine (its clear
//! path): every lane's report is the single run's, bit for bit, on every
//! SIMD level, whatever the lane's neighbours do (diverge, end early, run
//! with other gains, periods or tolerances); the runs it does not take are
//! named with the reason.

use formctl_core::{Gains, TWO_PI, Vec2};
use formctl_sim::engine::ensemble::{self, MAX_AGENTS, RUNS};
use formctl_sim::engine::simd::{SimdLevel, set_override};
use formctl_sim::engine::{EngineKind, NoObserver};
use formctl_sim::variants::{AngleError, LawVariant, Noise, Variants};
use formctl_sim::{
    Edge, FormationSpec, Method, Mode, Problem, RunReport, Simulation, SimulationConfig, Target,
    TargetMotion, Topology, TopologyPreset,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A graph of `n` agents: a preset, or a ring with extra weighted edges.
fn graph(n: usize, kind: u8, seed: u64) -> Topology {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    match kind {
        0 => Topology::preset(TopologyPreset::Ring, n).unwrap(),
        1 => Topology::preset(TopologyPreset::Star, n).unwrap(),
        2 => Topology::preset(TopologyPreset::Complete, n).unwrap(),
        _ => {
            let mut edges: Vec<Edge> = (0..n)
                .map(|i| Edge {
                    i,
                    j: (i + 1) % n,
                    weight: rng.random_range(0.5..1.5),
                })
                .collect();
            for i in (0..n).step_by(2) {
                let j = (i + 2) % n;
                if j != i && !edges.iter().any(|e| e.i == i && e.j == j) {
                    edges.push(Edge {
                        i,
                        j,
                        weight: rng.random_range(0.5..1.5),
                    });
                }
            }
            Topology::new(n, edges).unwrap()
        }
    }
}

/// One run of a batch's shape (`topology`): its own gains, formation,
/// target, start and `mode`, from `seed`.
fn lane(topology: &Topology, seed: u64, mode: Mode, duration: f64, output: f64) -> Simulation {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = topology.agents();
    let d_max = topology.d_max();
    let mu: f64 = rng.random_range(0.5..1.2) * if rng.random::<bool>() { 1.0 } else { -1.0 };
    let gains = Gains::new(
        rng.random_range(0.1..0.6),
        rng.random_range(0.2..1.2),
        mu,
        mu.abs() * d_max * rng.random_range(1.05..1.6),
    )
    .unwrap();
    let radii: Vec<f64> = (0..n).map(|_| rng.random_range(0.8..3.0)).collect();
    let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TWO_PI)).collect();
    angles.sort_by(f64::total_cmp);
    let problem = Problem::new(
        gains,
        topology.clone(),
        &FormationSpec::Polar { radii, angles },
    )
    .unwrap();
    let target = Target::new(TargetMotion::Sine {
        start: Vec2::new(0.1, -0.2),
        speed: 0.2,
        amplitude: 0.8,
        omega: 0.3,
    })
    .unwrap();
    let initial: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)))
        .collect();
    let cfg = SimulationConfig::new(mode, duration, output).unwrap();
    Simulation::new(problem, target, initial, cfg).unwrap()
}

fn sampled(h: f64) -> Mode {
    Mode::Sampled { period: h }
}

fn continuous(rtol: f64) -> Mode {
    Mode::Continuous {
        rtol,
        atol: rtol * 1e-3,
    }
}

/// A report with its engine's name set aside (the one field in which the
/// two engines differ), as text: every number in shortest round-trip
/// form, so equal text is equal bits (NaN included).
fn bits(r: &RunReport) -> String {
    let mut r = r.clone();
    r.engine = "";
    format!("{r:?}")
}

/// Every run of `sims` on the ensemble against the same run alone on the
/// fast engine, at every SIMD level the CPU has; returns the reports.
fn compare(sims: &[Simulation], what: &str) -> Vec<RunReport> {
    for s in sims {
        assert_eq!(ensemble::uncovered(s), None, "{what}");
    }
    let alone: Vec<RunReport> = sims
        .iter()
        .map(|s| s.run_on(EngineKind::Fast, &mut NoObserver).unwrap())
        .collect();
    let refs: Vec<&Simulation> = sims.iter().collect();
    let mut last = Vec::new();
    for level in SimdLevel::supported() {
        set_override(Some(level));
        let together = ensemble::run(&refs, None).expect("not cancelled");
        set_override(None);
        assert_eq!(together.len(), sims.len());
        for (k, (t, a)) in together.iter().zip(&alone).enumerate() {
            let t = t.as_ref().unwrap();
            assert_eq!(t.engine, "ensemble");
            assert_eq!(bits(t), bits(a), "{what}, run {k}, {level:?}");
        }
        last = together.into_iter().map(Result::unwrap).collect();
    }
    last
}

/// Sampled batches of every graph kind, 2 to 32 agents, full and partial
/// batches, each lane with its own gains, formation and start; half the
/// batches with a speed limit in some lanes, the wrapped and shortest
/// angle errors, the compensated hold, records every sample or every few.
#[test]
fn sampled_lanes_are_the_single_runs_bits() {
    let mut diverged = 0;
    for (case, (n, kind)) in [
        (7, 0),
        (2, 0),
        (9, 3),
        (5, 1),
        (12, 2),
        (MAX_AGENTS, 0),
        (20, 3),
    ]
    .into_iter()
    .enumerate()
    {
        let topology = graph(n, kind, case as u64);
        let runs = if case % 2 == 0 { RUNS } else { 5 };
        let output = if case % 3 == 0 { 0.1 } else { 0.5 };
        let sims: Vec<Simulation> = (0..runs)
            .map(|r| {
                let sim = lane(
                    &topology,
                    100 * case as u64 + r as u64,
                    sampled(0.1),
                    8.0,
                    output,
                );
                let law = LawVariant {
                    angle_error: [
                        AngleError::Continuous,
                        AngleError::Wrapped,
                        AngleError::Shortest,
                    ][case % 3],
                    compensate_hold: case == 4,
                    max_speed: (case % 2 == 1 && r % 2 == 0).then_some(0.8),
                };
                sim.with_variants(Variants {
                    law,
                    ..Variants::default()
                })
                .unwrap()
            })
            .collect();
        let reports = compare(&sims, &format!("case {case}, n {n}, graph {kind}"));
        diverged += reports.iter().filter(|r| r.divergence.is_some()).count();
        assert!(
            reports.iter().any(|r| r.metrics.records > 10),
            "case {case}"
        );
    }
    // The random gains leave most runs stable: the comparison is of whole
    // runs, not of early stops.
    assert!(diverged < 10, "{diverged} runs diverged");
}

/// Lanes that end at other times than their neighbours: one runs away
/// (its gains make the hold unstable), one has a shorter duration, one a
/// longer period (fewer samples, a last interval cut short), one records
/// every sample; the others run on and give the single runs' bits.
#[test]
fn sampled_lanes_that_stop_early_are_masked() {
    let topology = graph(7, 0, 1);
    let mut sims: Vec<Simulation> = (0..RUNS)
        .map(|r| lane(&topology, 40 + r as u64, sampled(0.1), 10.0, 0.5))
        .collect();
    // Run 1: lambda 6 makes the hold unstable; it runs away.
    let p = sims[1].problem();
    let fast_gains = Gains::new(6.0, 1.0, -1.0, 3.5).unwrap();
    let spec = FormationSpec::Polar {
        radii: p.formation().radii().to_vec(),
        angles: p.formation().angles().to_vec(),
    };
    let problem = Problem::new(fast_gains, p.topology().clone(), &spec).unwrap();
    sims[1] = Simulation::new(
        problem,
        sims[1].target().clone(),
        sims[1].initial().to_vec(),
        *sims[1].config(),
    )
    .unwrap();
    let with = |s: &Simulation, mode: Mode, duration: f64, output: f64| {
        s.with_config(SimulationConfig::new(mode, duration, output).unwrap())
            .unwrap()
    };
    sims[2] = with(&sims[2], sampled(0.1), 3.35, 0.5);
    sims[3] = with(&sims[3], sampled(0.15), 10.0, 0.45);
    sims[4] = with(&sims[4], sampled(0.1), 10.0, 0.1);
    let reports = compare(&sims, "early stops");
    let d = reports[1].divergence.as_ref().expect("run 1 runs away");
    assert!(d.reason.starts_with("ran away"), "{d:?}");
    assert!(reports[1].t_end < 10.0);
    assert_eq!(reports[2].t_end, 3.35);
    // 3.35 s in holds of 0.1 s: 33 whole ones and one of 0.05 s.
    assert_eq!(reports[2].solver.steps, 34);
    assert_eq!(reports[3].solver.steps, 67);
    assert_eq!(reports[4].metrics.records, 101);
    for r in [0, 5, 6, 7] {
        assert!(reports[r].divergence.is_none() && reports[r].t_end == 10.0);
    }
}

/// Continuous batches: more runs than lanes (a lane takes the next run
/// when its own ends), each lane with its own gains, formation, start and
/// tolerance, on the ring, a general weighted graph and a star; every
/// run's report is the single run's (the same accepted and rejected
/// steps, the same bits).
#[test]
fn continuous_lanes_are_the_single_runs_bits() {
    let mut rejected = 0;
    for (case, (n, kind, runs)) in [(7, 0, 2 * RUNS + 3), (10, 3, RUNS), (4, 1, 3)]
        .into_iter()
        .enumerate()
    {
        let topology = graph(n, kind, 9 + case as u64);
        let sims: Vec<Simulation> = (0..runs)
            .map(|r| {
                let rtol = [1e-3, 1e-6, 1e-8, 1e-9][r % 4];
                let sim = lane(&topology, 500 + r as u64, continuous(rtol), 6.0, 0.05);
                // Every third run starts far out: a fast first transient,
                // where steps get rejected.
                if r % 3 == 0 {
                    let far: Vec<Vec2> = sim.initial().iter().map(|&p| 4.0 * p).collect();
                    sim.with_initial(far).unwrap()
                } else {
                    sim
                }
            })
            .collect();
        let reports = compare(&sims, &format!("continuous case {case}"));
        assert!(reports.iter().all(|r| r.solver.steps > 5), "case {case}");
        assert!(
            reports.iter().all(|r| r.divergence.is_none()),
            "case {case}"
        );
        rejected += reports.iter().map(|r| r.solver.rejected).sum::<u64>();
    }
    // Some steps are rejected, so rejection is compared too.
    assert!(rejected > 0);
}

/// A continuous lane whose integrator gives up (a step budget of 30)
/// ends there with the single run's report, its lane going on with the
/// next run; a lane with a shorter record interval records more.
#[test]
fn continuous_lanes_that_give_up_are_replaced() {
    let topology = graph(6, 0, 3);
    let mut sims: Vec<Simulation> = (0..RUNS + 2)
        .map(|r| lane(&topology, 70 + r as u64, continuous(1e-9), 5.0, 0.05))
        .collect();
    let mut cfg = *sims[2].config();
    cfg.max_steps = 30;
    sims[2] = sims[2].with_config(cfg).unwrap();
    let reports = compare(&sims, "a step budget");
    let d = reports[2].divergence.as_ref().expect("run 2 gives up");
    assert!(d.reason.contains("step budget"), "{d:?}");
    assert!(
        reports
            .iter()
            .enumerate()
            .all(|(k, r)| k == 2 || r.divergence.is_none())
    );
}

/// What the ensemble does not take, and why; what it takes of mixed
/// shapes is refused as a batch rather than run wrong.
#[test]
fn the_ensemble_names_what_it_does_not_take() {
    let ring = graph(7, 0, 0);
    let base = lane(&ring, 1, sampled(0.1), 5.0, 0.5);
    assert_eq!(ensemble::uncovered(&base), None);
    let noisy = base
        .clone()
        .with_variants(Variants {
            noise: Some(Noise {
                bearing: 0.01,
                range: 0.0,
                target_velocity: 0.0,
                seed: 1,
                interval: 0.1,
            }),
            ..Variants::default()
        })
        .unwrap();
    assert!(ensemble::uncovered(&noisy).unwrap().contains("noise"));
    let big = lane(&graph(MAX_AGENTS + 1, 0, 0), 1, sampled(0.1), 5.0, 0.5);
    assert!(ensemble::uncovered(&big).unwrap().contains("agents"));
    let cont = base.with_mode(continuous(1e-8)).unwrap();
    assert_eq!(ensemble::uncovered(&cont), None);
    let mut de = *cont.config();
    de.method = Method::Dop853;
    assert!(
        ensemble::uncovered(&cont.with_config(de).unwrap())
            .unwrap()
            .contains("simulation.method")
    );
    let wrapped = cont
        .clone()
        .with_variants(Variants {
            law: LawVariant {
                angle_error: AngleError::Wrapped,
                ..LawVariant::default()
            },
            ..Variants::default()
        })
        .unwrap();
    assert!(
        ensemble::uncovered(&wrapped)
            .unwrap()
            .contains("angle_error")
    );
    // Runs of two shapes in one batch: every run refused, none run.
    let star = lane(&graph(7, 1, 0), 1, sampled(0.1), 5.0, 0.5);
    assert!(!ensemble::fits(&base, &star));
    let mixed = ensemble::run(&[&base, &star], None).unwrap();
    assert!(mixed.iter().all(|r| r.is_err()));
}

/// A batch asked to stop before it starts comes back empty-handed.
#[test]
fn a_cancelled_ensemble_returns_nothing() {
    let ring = graph(7, 0, 0);
    let sims: Vec<Simulation> = (0..3)
        .map(|r| lane(&ring, r, sampled(0.1), 5.0, 0.5))
        .collect();
    let refs: Vec<&Simulation> = sims.iter().collect();
    let cancel = std::sync::atomic::AtomicBool::new(true);
    assert!(ensemble::run(&refs, Some(&cancel)).is_none());
    let cont: Vec<Simulation> = sims
        .iter()
        .map(|s| s.with_mode(continuous(1e-8)).unwrap())
        .collect();
    let refs: Vec<&Simulation> = cont.iter().collect();
    assert!(ensemble::run(&refs, Some(&cancel)).is_none());
}
