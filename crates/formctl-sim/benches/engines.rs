//! Criterion benchmarks of the engines (see BENCHMARKS.md for how to run
//! them beside the NumPy baseline and what each number means).
//!
//! * `paper/*`: the paper's Sec. V scenario (Big Dipper, ring of 7, paper
//!   gains, sinusoidal target, 60 s, every 0.05 s recorded with its
//!   metrics), continuous at rtol 1e-9 / atol 1e-12 and sampled at h = 0.1,
//!   on the fast engine (`auto`) and on the reference engine.
//! * `baseline-*`: the problem of `numpy_baseline.py` on **its own
//!   instance** (radii, angles and start read from the baseline's draws,
//!   `python3 bench/baseline_instance.py N` writes them to
//!   `target/baseline-instances/N.bin`): ring, static target, continuous at
//!   the baseline's rtol 1e-6 / atol 1e-9, sampled at h = 0.1; recording the
//!   start and the end only, as the baseline keeps nothing. `-1t` cases run
//!   on a pool of one thread.
//! * `montecarlo/*`: the paper's scenario over seeds 0..K through the batch
//!   API on all cores (every run computes its metrics at every record), on
//!   the ensemble engine (the default) and every run alone (`-alone`).
//! * `ensemble/*`: one batch of the ensemble engine on one thread, the
//!   paper's scenario from 8 (sampled) or 32 (continuous) seeds, with its
//!   records (`-records`, every 0.05 s with their metrics) and without
//!   (records at the start and the end only): agent-steps per second, to
//!   set beside `roofline/*` (the kernel's limit) and beside one run
//!   alone (`single-*`, the same runs one by one).
//! * `roofline/*`: the sampled law's arithmetic (one atan2, one tanh, one
//!   sqrt per agent with the update) on arrays in L1 (4096 agents) and out of
//!   cache (2^21 agents), repeated in place: the compute limit the engines
//!   are compared with; in blocks of 8 lanes and in the sampled engine's
//!   swarm blocks (`-wide`).
//!
//! Before each benchmark one run is made and its work counts printed
//! (`probe ...` lines on stderr). Cases can be picked with criterion's
//! filter: `cargo bench -p formctl-sim --bench engines -- paper/`.
use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use formctl_core::{Gains, Vec2};
use formctl_sim::batch::{BatchOptions, run_batch};
use formctl_sim::engine::fast::sampled::block_width;
use formctl_sim::engine::simd::{Kernel, LANES, SimdLevel};
use formctl_sim::engine::{EngineKind, NoObserver, math};
use formctl_sim::{
    FormationSpec, Mode, Problem, RunReport, Simulation, SimulationConfig, Target, Topology,
    TopologyPreset,
};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The baseline's draws for N agents (see `bench/baseline_instance.py`).
fn baseline_instance(n: usize) -> (Vec<f64>, Vec<f64>, Vec<Vec2>) {
    let dir = std::env::var("BASELINE_INSTANCES")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/baseline-instances")
        });
    let path = dir.join(format!("{n}.bin"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with `python3 bench/baseline_instance.py {n}`",
            path.display()
        )
    });
    let f = |k: usize| f64::from_le_bytes(bytes[8 + 8 * k..16 + 8 * k].try_into().unwrap());
    assert_eq!(
        u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize,
        n
    );
    let radii = (0..n).map(f).collect();
    let angles = (n..2 * n).map(f).collect();
    let starts = (0..n)
        .map(|i| Vec2::new(f(2 * n + 2 * i), f(2 * n + 2 * i + 1)))
        .collect();
    (radii, angles, starts)
}

/// The problem of `numpy_baseline.py` with N agents on its own instance.
fn baseline_simulation(n: usize, duration: f64, mode: Mode) -> Simulation {
    let (radii, angles, initial) = baseline_instance(n);
    let topology = Topology::preset(TopologyPreset::Ring, n).unwrap();
    let problem = Problem::new(
        Gains::paper(),
        topology,
        &FormationSpec::Polar { radii, angles },
    )
    .unwrap();
    let cfg = SimulationConfig::new(mode, duration, duration).unwrap();
    Simulation::new(problem, Target::fixed(Vec2::ZERO), initial, cfg).unwrap()
}

/// Agent evaluations of a run: every RHS evaluation (continuous) or every
/// hold (sampled) evaluates the law of all N agents.
fn agent_evals(report: &RunReport, n: usize) -> u64 {
    let per_agent = if report.mode == "sampled" {
        report.solver.steps
    } else {
        report.solver.rhs_evaluations
    };
    per_agent * n as u64
}

/// One run, with its counts printed; returns the agent evaluations.
fn probe(name: &str, sim: &Simulation, engine: EngineKind) -> u64 {
    let t0 = Instant::now();
    let report = sim.run_on(engine, &mut NoObserver).unwrap();
    let wall = t0.elapsed();
    let n = sim.problem().agents();
    let evals = agent_evals(&report, n);
    let div = match &report.divergence {
        Some(d) => format!("DIVERGED at t={} agent={:?}: {}", d.t, d.agent, d.reason),
        None => "none".to_string(),
    };
    eprintln!(
        "probe {name}: engine={} simd={} N={n} T={} steps={} rejected={} rhs_evaluations={} agent_evals={evals} \
         max_radial_err={:.2e} divergence={div} single_run={:.3?} agent_evals_per_s={:.3e}",
        report.engine,
        SimdLevel::current().name(),
        sim.config().duration,
        report.solver.steps,
        report.solver.rejected,
        report.solver.rhs_evaluations,
        report.metrics.radial_error_max,
        wall,
        evals as f64 / wall.as_secs_f64(),
    );
    evals
}

fn paper(c: &mut Criterion) {
    let continuous = formctl_sim::paper::simulation(Mode::Continuous {
        rtol: 1e-9,
        atol: 1e-12,
    });
    let sampled = formctl_sim::paper::simulation(Mode::Sampled { period: 0.1 });
    let mut g = c.benchmark_group("paper");
    g.sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for (label, sim) in [("continuous", &continuous), ("sampled", &sampled)] {
        for engine in [EngineKind::Fast, EngineKind::Reference] {
            let name = format!("{label}-{}", engine.name());
            let evals = probe(&format!("paper/{name}"), sim, engine);
            g.throughput(Throughput::Elements(evals));
            g.bench_function(&name, |b| {
                b.iter(|| black_box(sim).run_on(engine, &mut NoObserver).unwrap())
            });
        }
    }
    g.finish();
}

/// (name, N, T, mode, threads) of the baseline-matched cases.
fn baseline_cases() -> Vec<(&'static str, usize, f64, Mode, Option<usize>)> {
    let cont = Mode::Continuous {
        rtol: 1e-6,
        atol: 1e-9,
    };
    let samp = Mode::Sampled { period: 0.1 };
    vec![
        ("baseline-continuous", 7, 60.0, cont, None),
        ("baseline-continuous", 1000, 60.0, cont, None),
        ("baseline-continuous-1t", 100_000, 10.0, cont, Some(1)),
        ("baseline-continuous", 100_000, 10.0, cont, None),
        ("baseline-sampled", 7, 60.0, samp, None),
        ("baseline-sampled", 1000, 60.0, samp, None),
        ("baseline-sampled-1t", 100_000, 10.0, samp, Some(1)),
        ("baseline-sampled", 100_000, 10.0, samp, None),
    ]
}

fn baseline(c: &mut Criterion) {
    for (name, n, duration, mode, threads) in baseline_cases() {
        let sim = baseline_simulation(n, duration, mode);
        let pool = threads.map(|t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
        });
        let run = |sim: &Simulation| match &pool {
            Some(p) => p.install(|| sim.run(&mut NoObserver).unwrap()),
            None => sim.run(&mut NoObserver).unwrap(),
        };
        let t0 = Instant::now();
        let r = run(&sim);
        let single = t0.elapsed();
        let evals = agent_evals(&r, n);
        eprintln!(
            "probe {name}/{n}: engine={} threads={threads:?} steps={} rhs={} agent_evals={evals} single_run={single:.3?} agent_evals_per_s={:.3e} max_radial_err={:.2e}",
            r.engine,
            r.solver.steps,
            r.solver.rhs_evaluations,
            evals as f64 / single.as_secs_f64(),
            r.metrics.radial_error_max
        );
        let mut g = c.benchmark_group(name);
        if single > Duration::from_millis(20) {
            g.sample_size(10)
                .sampling_mode(SamplingMode::Flat)
                .warm_up_time(Duration::from_millis(500))
                .measurement_time(Duration::from_secs(2));
        } else {
            g.sample_size(30)
                .warm_up_time(Duration::from_secs(1))
                .measurement_time(Duration::from_secs(3));
        }
        g.throughput(Throughput::Elements(evals));
        g.bench_with_input(BenchmarkId::from_parameter(n), &sim, |b, sim| {
            b.iter(|| run(black_box(sim)))
        });
        g.finish();
    }
}

/// `ensemble/*`: a batch of the ensemble against the same runs alone, on
/// one thread; throughput in agent-steps (holds x N, or right-hand-side
/// evaluations x N).
fn ensemble(c: &mut Criterion) {
    use formctl_sim::engine::ensemble;
    let mut g = c.benchmark_group("ensemble");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let cont = Mode::Continuous {
        rtol: 1e-9,
        atol: 1e-12,
    };
    let samp = Mode::Sampled { period: 0.1 };
    for (label, mode, runs) in [("sampled", samp, ensemble::RUNS), ("continuous", cont, 32)] {
        for records in [true, false] {
            let sims: Vec<Simulation> = (0..runs as u64)
                .map(|seed| {
                    let sim = formctl_sim::paper::simulation_from(
                        mode,
                        formctl_sim::paper::initial(seed),
                    );
                    if records {
                        sim
                    } else {
                        let mut cfg = *sim.config();
                        cfg.output_interval = cfg.duration;
                        sim.with_config(cfg).unwrap()
                    }
                })
                .collect();
            let refs: Vec<&Simulation> = sims.iter().collect();
            let reports = ensemble::run(&refs, None).unwrap();
            let evals: u64 = reports
                .iter()
                .map(|r| agent_evals(r.as_ref().unwrap(), 7))
                .sum();
            let suffix = if records { "-records" } else { "" };
            eprintln!(
                "probe ensemble/{label}{suffix}: runs={runs} simd={} agent_steps={evals}",
                SimdLevel::current().name()
            );
            g.throughput(Throughput::Elements(evals));
            g.bench_function(format!("{label}{suffix}"), |b| {
                b.iter(|| ensemble::run(black_box(&refs), None).unwrap())
            });
            g.bench_function(format!("single-{label}{suffix}"), |b| {
                b.iter(|| {
                    for s in &sims {
                        black_box(s.run_on(EngineKind::Fast, &mut NoObserver).unwrap());
                    }
                })
            });
        }
    }
    g.finish();
}

fn montecarlo(c: &mut Criterion) {
    let mut g = c.benchmark_group("montecarlo");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for (name, runs, mode) in [
        ("sampled-10000", 10_000usize, Mode::Sampled { period: 0.1 }),
        (
            "continuous-1000",
            1_000,
            Mode::Continuous {
                rtol: 1e-9,
                atol: 1e-12,
            },
        ),
    ] {
        let batch_with = |ensemble: bool| {
            run_batch(
                runs,
                &BatchOptions {
                    ensemble,
                    ..BatchOptions::default()
                },
                |k| {
                    Ok(formctl_sim::paper::simulation_from(
                        mode,
                        formctl_sim::paper::initial(k as u64),
                    ))
                },
            )
            .unwrap()
        };
        let batch = || batch_with(true);
        let t0 = Instant::now();
        let out = batch();
        let diverged = out
            .iter()
            .filter(|r| {
                r.as_ref()
                    .is_some_and(|r| r.result.as_ref().is_ok_and(|r| r.divergence.is_some()))
            })
            .count();
        eprintln!(
            "probe montecarlo/{name}: runs={runs} threads={} wall={:.3?} diverged={diverged}",
            rayon::current_num_threads(),
            t0.elapsed()
        );
        g.throughput(Throughput::Elements(runs as u64));
        g.bench_function(name, |b| b.iter(batch));
        g.bench_function(format!("{name}-alone"), |b| b.iter(|| batch_with(false)));
    }
    g.finish();
}

/// The sampled law's arithmetic per agent, in place, as a compute limit,
/// in blocks of `B` lanes.
struct Arith<'a, const B: usize> {
    x: &'a mut [f64],
    y: &'a mut [f64],
}

impl<const B: usize> Kernel for Arith<'_, B> {
    type Output = ();
    #[inline(always)]
    fn run(self) {
        for (xs, ys) in self.x.chunks_exact_mut(B).zip(self.y.chunks_exact_mut(B)) {
            // Through local blocks, as the engines' kernels do: LLVM
            // vectorises the lane loops on arrays, not on slice elements.
            let mut bx = [0.0; B];
            let mut by = [0.0; B];
            bx.copy_from_slice(xs);
            by.copy_from_slice(ys);
            let (mut ox, mut oy) = ([0.0; B], [0.0; B]);
            for l in 0..B {
                let (x, y) = (bx[l], by[l]);
                let r2 = x * x + y * y;
                let a = math::atan2(y, x);
                let f = 1.1 - math::tanh(a - 1.0);
                let s = 0.5 * f * (4.0 - r2) * r2.sqrt();
                ox[l] = x + 1e-3 * (s * x - y);
                oy[l] = y + 1e-3 * (s * y + x);
            }
            xs.copy_from_slice(&ox);
            ys.copy_from_slice(&oy);
        }
    }
}

/// `roofline/LEVEL/N` in blocks of `LANES` (one vector at AVX-512), and
/// `roofline/LEVEL-wide/N` in the sampled engine's swarm blocks at that
/// level (`fast::sampled::block_width`: 32 lanes at AVX-512, 16 below).
fn roofline(c: &mut Criterion) {
    let mut g = c.benchmark_group("roofline");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in [4096usize, 1 << 21] {
        let mut x: Vec<f64> = (0..n).map(|k| 1.0 + (k % 97) as f64 * 0.01).collect();
        let mut y: Vec<f64> = (0..n).map(|k| 0.5 - (k % 89) as f64 * 0.01).collect();
        g.throughput(Throughput::Elements(n as u64));
        for level in SimdLevel::supported() {
            g.bench_function(BenchmarkId::new(level.name(), n), |b| {
                b.iter(|| {
                    level.run(Arith::<LANES> {
                        x: &mut x,
                        y: &mut y,
                    })
                })
            });
            let wide = block_width(n, level);
            let id = BenchmarkId::new(format!("{}-wide", level.name()), n);
            g.bench_function(id, |b| {
                b.iter(|| match wide {
                    16 => level.run(Arith::<16> {
                        x: &mut x,
                        y: &mut y,
                    }),
                    32 => level.run(Arith::<32> {
                        x: &mut x,
                        y: &mut y,
                    }),
                    w => panic!("no roofline kernel in blocks of {w}"),
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, paper, baseline, montecarlo, ensemble, roofline);
criterion_main!(benches);
