//! The paper's Sec. V scenario from the library API: prints what both
//! engines measure. `cargo run --release -p formctl-sim --example paper [seed]`
use formctl_core::{Gains, Vec2};
use formctl_sim::analysis;
use formctl_sim::engine::NoObserver;
use formctl_sim::{
    FormationSpec, InitialSpec, Mode, Problem, Region, Simulation, SimulationConfig, Target,
    TargetMotion, Topology, TopologyPreset, initial_positions, presets,
};

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(7);
    let topology = Topology::preset(TopologyPreset::Ring, 7).unwrap();
    let problem = Problem::new(
        Gains::paper(),
        topology,
        &FormationSpec::Points(presets::big_dipper()),
    )
    .unwrap();
    let target = Target::new(TargetMotion::Sine {
        start: Vec2::ZERO,
        speed: 0.2,
        amplitude: 1.0,
        omega: 0.2,
    })
    .unwrap();
    let init = InitialSpec::Random {
        region: Region::Square { half_width: 3.0 },
        seed,
        stream: 0,
    };
    let initial = initial_positions(&init, 7, Vec2::ZERO).unwrap();
    let w = analysis::winding(&problem, &initial, Vec2::ZERO, 4);
    println!("seed {seed}: {}", w.explain());
    println!("bounds: {:?}", problem.bounds());
    println!(
        "sampled equilibrium h=0.1: {:?}",
        analysis::sampled_equilibrium(&problem, 0.1)
    );
    println!(
        "hold map stability h=0.1: {:?}",
        analysis::hold_map_stability(&problem, 0.1)
    );
    println!(
        "stability boundary: {:?}",
        analysis::stability_boundary(&problem)
    );
    for mode in [
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        },
        Mode::Sampled { period: 0.1 },
    ] {
        let cfg = SimulationConfig::new(mode, 60.0, 0.05).unwrap();
        let sim = Simulation::new(problem.clone(), target.clone(), initial.clone(), cfg).unwrap();
        let t0 = std::time::Instant::now();
        let report = sim.run(&mut NoObserver).unwrap();
        println!("{} in {:?}: {:?}", report.mode, t0.elapsed(), report);
    }
    // The same continuous run through our allocation-free integrator.
    let cfg = SimulationConfig::new(
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        },
        60.0,
        0.05,
    )
    .unwrap();
    let sim = Simulation::new(problem, target, initial, cfg).unwrap();
    let mut dp = formctl_sim::engine::dopri5::DormandPrinceInPlace::new(1e-9, 1e-12);
    let t0 = std::time::Instant::now();
    let report = formctl_sim::engine::continuous::run(&sim, &mut dp, &mut NoObserver).unwrap();
    println!(
        "continuous (in-place integrator) in {:?}: {:?}",
        t0.elapsed(),
        report.solver
    );
}
