//! Times the paper's runs on one thread, one run at a time and on the
//! ensemble engine, for a profiler or a quick A/B:
//! `cargo run --release -p formctl-sim --example ensemble -- sampled 4000`
//! (`continuous` for the continuous law). Prints the best of five batches
//! per engine, in µs per run and agent-steps per second.
use formctl_sim::engine::ensemble;
use formctl_sim::engine::{EngineKind, NoObserver};
use formctl_sim::{Mode, Simulation, paper};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = match args.next().as_deref() {
        Some("continuous") => Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        },
        _ => Mode::Sampled { period: 0.1 },
    };
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let only = args.next();
    let sims: Vec<Simulation> = (0..runs as u64)
        .map(|seed| paper::simulation_from(mode, paper::initial(seed)))
        .collect();
    let refs: Vec<&Simulation> = sims.iter().collect();
    let size = ensemble::batch_size(&sims[0]);
    let mut steps = 0u64;
    let mut time = |name: &str, f: &mut dyn FnMut() -> u64| {
        if only.as_deref().is_some_and(|o| o != name) {
            return;
        }
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            steps = f();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "{name:>9}: {:8.2} µs/run, {:.3e} agent-steps/s ({} steps per run)",
            best / runs as f64 * 1e6,
            steps as f64 * 7.0 / best,
            steps / runs as u64
        );
    };
    time("single", &mut || {
        sims.iter()
            .map(|s| {
                s.run_on(EngineKind::Fast, &mut NoObserver)
                    .unwrap()
                    .solver
                    .steps
            })
            .sum()
    });
    time("ensemble", &mut || {
        refs.chunks(size)
            .flat_map(|c| ensemble::run(c, None).unwrap())
            .map(|r| r.unwrap().solver.steps)
            .sum()
    });
}
