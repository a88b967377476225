//! Runs one of the benchmark cases in a loop, for a profiler:
//! `cargo run --release -p formctl-sim --example profile -- paper-sampled 2000`
//! then `perf record` the binary (see docs/benchmark-history.md, "Where the
//! targets are missed, and what the profile shows").
//! Cases: `paper-sampled`, `paper-continuous`, and the baseline's own
//! instances `baseline-sampled-N`, `baseline-continuous-N` (written by
//! `python3 bench/baseline_instance.py N`). A fourth argument names the
//! continuous method (`simulation.method`), e.g. `dop853`.
use formctl_core::{Gains, Vec2};
use formctl_sim::engine::{EngineKind, NoObserver};
use formctl_sim::{FormationSpec, Mode, Problem, Simulation, SimulationConfig, Target, Topology};
use std::time::Instant;

/// The baseline problem on its own draws (as `benches/engines.rs`).
fn baseline(n: usize, mode: Mode) -> Simulation {
    let path = format!(
        "{}/../../target/baseline-instances/{n}.bin",
        env!("CARGO_MANIFEST_DIR")
    );
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let f = |k: usize| f64::from_le_bytes(bytes[8 + 8 * k..16 + 8 * k].try_into().unwrap());
    let radii = (0..n).map(f).collect();
    let angles = (n..2 * n).map(f).collect();
    let starts: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(f(2 * n + 2 * i), f(2 * n + 2 * i + 1)))
        .collect();
    let topology = Topology::preset(formctl_sim::TopologyPreset::Ring, n).unwrap();
    let problem = Problem::new(
        Gains::paper(),
        topology,
        &FormationSpec::Polar { radii, angles },
    )
    .unwrap();
    let duration = if n >= 10_000 { 10.0 } else { 60.0 };
    let cfg = SimulationConfig::new(mode, duration, duration).unwrap();
    Simulation::new(problem, Target::fixed(Vec2::ZERO), starts, cfg).unwrap()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let case = args.next().unwrap_or_else(|| "paper-sampled".into());
    let reps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let engine = match args.next().as_deref() {
        Some("reference") => EngineKind::Reference,
        _ => EngineKind::Fast,
    };
    let method = args.next();
    let mut sim = match case.as_str() {
        "paper-sampled" => formctl_sim::paper::simulation(Mode::Sampled { period: 0.1 }),
        "paper-continuous" => formctl_sim::paper::simulation(Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        }),
        other => {
            let (kind, n) = other.rsplit_once('-').expect("a known case");
            let n = n.parse().expect("baseline-...-N");
            match kind {
                "baseline-sampled" => baseline(n, Mode::Sampled { period: 0.1 }),
                "baseline-continuous" => baseline(
                    n,
                    Mode::Continuous {
                        rtol: 1e-6,
                        atol: 1e-9,
                    },
                ),
                _ => panic!("unknown case {other}"),
            }
        }
    };
    if let Some(name) = method {
        let mut config = *sim.config();
        config.method = formctl_sim::Method::from_name(&name).expect("a method name");
        sim = sim.with_config(config).expect("a valid configuration");
    }
    // The best of ten batches: the machine is shared, so the minimum is the
    // steadiest figure of what the code costs.
    let batch = reps.div_ceil(10).max(1);
    let mut best = std::time::Duration::MAX;
    for _ in 0..10 {
        let t0 = Instant::now();
        for _ in 0..batch {
            std::hint::black_box(sim.run_on(engine, &mut NoObserver).unwrap());
        }
        best = best.min(t0.elapsed() / batch as u32);
    }
    let report = sim.run_on(engine, &mut NoObserver).unwrap();
    println!(
        "{case} on {}: {best:?} per run (best of 10 batches of {batch}); {:?}",
        engine.name(),
        report.solver
    );
}
