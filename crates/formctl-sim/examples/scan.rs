//! Scans seeds of the paper's scenario: winding consistency and whether the
//! sampled (h = 0.1) run survives. `cargo run --release -p formctl-sim --example scan HALF_WIDTH SEEDS`
use formctl_core::{Gains, Vec2};
use formctl_sim::engine::NoObserver;
use formctl_sim::{
    FormationSpec, InitialSpec, Mode, Problem, Region, Simulation, SimulationConfig, Target,
    TargetMotion, Topology, TopologyPreset, analysis, initial_positions, presets,
};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let hw: f64 = a[1].parse().unwrap();
    let seeds: u64 = a[2].parse().unwrap();
    let p = Problem::new(
        Gains::paper(),
        Topology::preset(TopologyPreset::Ring, 7).unwrap(),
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
    let (mut wind_ok, mut both_ok) = (0, 0);
    for seed in 0..seeds {
        let init = initial_positions(
            &InitialSpec::Random {
                region: Region::Square { half_width: hw },
                seed,
                stream: 0,
            },
            7,
            Vec2::ZERO,
        )
        .unwrap();
        let w = analysis::winding(&p, &init, Vec2::ZERO, 1).consistent;
        let mut res = vec![];
        for mode in [
            Mode::Continuous {
                rtol: 1e-9,
                atol: 1e-12,
            },
            Mode::Sampled { period: 0.1 },
        ] {
            let sim = Simulation::new(
                p.clone(),
                target.clone(),
                init.clone(),
                SimulationConfig::new(mode, 60.0, 0.1).unwrap(),
            )
            .unwrap();
            let r = sim.run(&mut NoObserver).unwrap();
            res.push((
                r.divergence.is_none(),
                r.metrics.spacing_error_max,
                r.metrics.radial_error_max,
                r.metrics.convergence_time,
            ));
        }
        if w {
            wind_ok += 1;
        }
        if w && res[0].0 && res[1].0 {
            both_ok += 1;
        }
        if seed < 12 {
            println!(
                "seed {seed}: winding {w} cont {:?} samp {:?}",
                res[0], res[1]
            );
        }
    }
    println!(
        "half_width {hw}: winding consistent {wind_ok}/{seeds}, consistent and both survive {both_ok}/{seeds}"
    );
}
