//! The paper's Sec. V scenario from the library API: prints what both
//! engines measure. `cargo run --release -p formctl-sim --example paper [seed]`
use formctl_sim::engine::{NoObserver, continuous, dopri5::DormandPrinceInPlace};
use formctl_sim::{Mode, analysis, paper};

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(paper::SEED);
    let problem = paper::problem();
    let initial = paper::initial(seed);
    let w = analysis::winding(&problem, &initial, paper::target().position(0.0), 4);
    println!("seed {seed}: {}", w.explain());
    println!("bounds: {:?}", problem.bounds());
    println!(
        "sampled equilibrium h = {}: {:?}",
        paper::PERIOD,
        analysis::sampled_equilibrium(&problem, paper::PERIOD)
    );
    println!(
        "hold map stability h = {}: {:?}",
        paper::PERIOD,
        analysis::hold_map_stability(&problem, paper::PERIOD)
    );
    println!(
        "stability boundary: {:?}",
        analysis::stability_boundary(&problem)
    );
    let continuous_mode = Mode::Continuous {
        rtol: 1e-9,
        atol: 1e-12,
    };
    for mode in [
        continuous_mode,
        Mode::Sampled {
            period: paper::PERIOD,
        },
    ] {
        let sim = paper::simulation_from(mode, initial.clone());
        let t0 = std::time::Instant::now();
        let report = sim.run(&mut NoObserver).unwrap();
        println!("{} in {:?}: {:?}", report.mode, t0.elapsed(), report);
    }
    // The same continuous run through our allocation-free integrator.
    let sim = paper::simulation_from(continuous_mode, initial);
    let mut dp = DormandPrinceInPlace::new(1e-9, 1e-12);
    let t0 = std::time::Instant::now();
    let report = continuous::run(&sim, &mut dp, &mut NoObserver).unwrap();
    println!(
        "continuous (in-place integrator) in {:?}: {:?}",
        t0.elapsed(),
        report.solver
    );
}
