//! Criterion benchmarks of the two closed-loop engines.
//!
//! * `paper/continuous`, `paper/sampled`: the paper's Sec. V scenario (Big
//!   Dipper, ring of 7, paper gains, sinusoidal target, 60 s, output every
//!   0.05 s), continuous at rtol 1e-9 / atol 1e-12 and sampled at h = 0.1.
//! * `baseline-continuous/N`, `baseline-sampled/N`: the problem of
//!   `numpy_baseline.py` (ring, static target at the origin, radii U[1,3],
//!   sorted angles U[0, 2pi), starts U[-3,3]^2; our own seeded ChaCha8, so
//!   the draws differ from NumPy's but the distribution is the same),
//!   continuous at rtol 1e-6 / atol 1e-9 (the baseline's RK45 tolerances) and
//!   sampled at h = 0.1. Throughput is in agent evaluations (continuous:
//!   `rhs_evaluations * N`, sampled: `steps * N`), the baseline's
//!   `agent_evals_per_s`.
//!
//! Before each benchmark, one run is made and its work counts, divergence
//! and final radial error are printed (`probe ...` lines on stderr).
//!
//! `cargo bench -p formctl-sim --bench engines` (see BENCHMARKS.md).
use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use formctl_core::{Gains, TWO_PI, Vec2};
use formctl_sim::engine::NoObserver;
use formctl_sim::{
    FormationSpec, Mode, Problem, RunReport, Simulation, SimulationConfig, Target, Topology,
    TopologyPreset,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Baseline-matched cases: (N, T) per engine. The NumPy baseline is run
/// with exactly these N, T and h by `bench/run-baseline.sh`: change both
/// together.
const CONTINUOUS_CASES: [(usize, f64); 3] = [(7, 60.0), (100, 60.0), (1000, 60.0)];
const SAMPLED_CASES: [(usize, f64); 4] = [(7, 60.0), (100, 60.0), (1000, 60.0), (10000, 60.0)];
/// The baseline's sampling period.
const BASELINE_PERIOD: f64 = 0.1;
/// Seed of the baseline-matched problems.
const BASELINE_SEED: u64 = 1;

fn paper_simulation(mode: Mode) -> Simulation {
    // The shipped scenario (`scenarios/paper-*.toml`: half-width 3, seed 7).
    formctl_sim::paper::simulation(mode)
}

/// The problem of `numpy_baseline.py` with N agents, run for `duration`
/// (recording only the start and the end, as the baseline keeps nothing).
fn baseline_simulation(n: usize, duration: f64, mode: Mode) -> Simulation {
    let mut rng = ChaCha8Rng::seed_from_u64(BASELINE_SEED);
    let radii: Vec<f64> = (0..n).map(|_| rng.random_range(1.0..3.0)).collect();
    let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TWO_PI)).collect();
    angles.sort_by(f64::total_cmp);
    let initial: Vec<Vec2> = (0..n)
        .map(|_| {
            let x = rng.random_range(-3.0..3.0);
            let y = rng.random_range(-3.0..3.0);
            Vec2::new(x, y)
        })
        .collect();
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
fn probe(name: &str, sim: &Simulation) -> (RunReport, u64) {
    let t0 = Instant::now();
    let report = sim.run(&mut NoObserver).unwrap();
    let wall = t0.elapsed();
    let n = sim.problem().agents();
    let evals = agent_evals(&report, n);
    let div = match &report.divergence {
        Some(d) => format!("DIVERGED at t={} agent={:?}: {}", d.t, d.agent, d.reason),
        None => "none".to_string(),
    };
    eprintln!(
        "probe {name}: N={n} T={} t_end={} steps={} rejected={} rhs_evaluations={} agent_evals={evals} \
         max_radial_err={:.2e} max_spacing_err={:.2e} divergence={div} single_run={:.3?} \
         agent_evals_per_s={:.3e}",
        sim.config().duration,
        report.t_end,
        report.solver.steps,
        report.solver.rejected,
        report.solver.rhs_evaluations,
        report.metrics.radial_error_max,
        report.metrics.spacing_error_max,
        wall,
        evals as f64 / wall.as_secs_f64(),
    );
    (report, evals)
}

fn paper(c: &mut Criterion) {
    let continuous = paper_simulation(Mode::Continuous {
        rtol: 1e-9,
        atol: 1e-12,
    });
    let sampled = paper_simulation(Mode::Sampled { period: 0.1 });
    let (rc, ec) = probe("paper/continuous", &continuous);
    let (rs, es) = probe("paper/sampled", &sampled);
    assert!(
        rc.divergence.is_none(),
        "paper/continuous diverged: {:?}",
        rc.divergence
    );
    assert!(
        rs.divergence.is_none(),
        "paper/sampled diverged: {:?}",
        rs.divergence
    );

    let mut g = c.benchmark_group("paper");
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(ec));
    g.bench_function("continuous", |b| {
        b.iter(|| black_box(&continuous).run(&mut NoObserver).unwrap())
    });
    // The same run through our allocation-free Dormand-Prince 5(4) (the
    // CLI uses the differential-equations one above).
    g.bench_function("continuous-inplace", |b| {
        b.iter(|| {
            let mut integrator =
                formctl_sim::engine::dopri5::DormandPrinceInPlace::new(1e-9, 1e-12);
            formctl_sim::engine::continuous::run(
                black_box(&continuous),
                &mut integrator,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    g.throughput(Throughput::Elements(es));
    g.bench_function("sampled", |b| {
        b.iter(|| black_box(&sampled).run(&mut NoObserver).unwrap())
    });
    g.finish();
}

fn baseline_group(c: &mut Criterion, name: &str, cases: &[(usize, f64)], mode: Mode) {
    let mut g = c.benchmark_group(name);
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for &(n, duration) in cases {
        let sim = baseline_simulation(n, duration, mode);
        let (_, evals) = probe(&format!("{name}/{n}"), &sim);
        if n >= 1000 {
            // Runs of 10 ms and more: one iteration per sample, 10 samples.
            g.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        g.throughput(Throughput::Elements(evals));
        g.bench_with_input(BenchmarkId::from_parameter(n), &sim, |b, sim| {
            b.iter(|| black_box(sim).run(&mut NoObserver).unwrap())
        });
    }
    g.finish();
}

fn baseline(c: &mut Criterion) {
    baseline_group(
        c,
        "baseline-continuous",
        &CONTINUOUS_CASES,
        Mode::Continuous {
            rtol: 1e-6,
            atol: 1e-9,
        },
    );
    baseline_group(
        c,
        "baseline-sampled",
        &SAMPLED_CASES,
        Mode::Sampled {
            period: BASELINE_PERIOD,
        },
    );
}

criterion_group!(benches, paper, baseline);
criterion_main!(benches);
