//! Runs one of the benchmark cases in a loop, for a profiler:
//! `cargo run --release -p formctl-sim --example profile -- paper-sampled 2000`
//! then `perf record` the binary (see BENCHMARKS.md, "Where the time goes").
use formctl_sim::Mode;
use formctl_sim::engine::{EngineKind, NoObserver};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let case = args.next().unwrap_or_else(|| "paper-sampled".into());
    let reps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let engine = match args.next().as_deref() {
        Some("reference") => EngineKind::Reference,
        _ => EngineKind::Fast,
    };
    let sim = match case.as_str() {
        "paper-sampled" => formctl_sim::paper::simulation(Mode::Sampled { period: 0.1 }),
        "paper-continuous" => formctl_sim::paper::simulation(Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        }),
        other => panic!("unknown case {other}: paper-sampled or paper-continuous"),
    };
    let t0 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(sim.run_on(engine, &mut NoObserver).unwrap());
    }
    let per = t0.elapsed() / reps as u32;
    println!("{case} on {}: {per:?} per run", engine.name());
}
