//! The paper's Section V scenario from the library API, for the library's
//! own tests, benchmarks and examples (which cannot read scenario files).
//!
//! It is the same scenario as `scenarios/paper-continuous.toml` and
//! `scenarios/paper-sampled.toml`, the canonical form; a test in
//! `formctl-io` checks that the two agree value for value.

use crate::config::{Mode, SimulationConfig};
use crate::engine::Simulation;
use crate::formation::FormationSpec;
use crate::initial::{InitialSpec, Region, initial_positions};
use crate::presets;
use crate::problem::Problem;
use crate::target::{Target, TargetMotion};
use crate::topology::{Topology, TopologyPreset};
use formctl_core::{Gains, Vec2};

/// Seven agents.
pub const AGENTS: usize = 7;
/// The shipped start: a seeded square around the target's start.
pub const HALF_WIDTH: f64 = 3.0;
/// The shipped seed (one whose ring winding can reach the Big Dipper).
pub const SEED: u64 = 7;
/// Duration (s).
pub const DURATION: f64 = 60.0;
/// Output interval (s).
pub const OUTPUT_INTERVAL: f64 = 0.05;
/// The paper's sampling period (s).
pub const PERIOD: f64 = 0.1;

/// Big Dipper on the directed ring with the paper's gains.
pub fn problem() -> Problem {
    let topology = Topology::preset(TopologyPreset::Ring, AGENTS).expect("a ring of 7 is valid");
    Problem::new(
        Gains::paper(),
        topology,
        &FormationSpec::Points(presets::big_dipper()),
    )
    .expect("the Big Dipper is admissible on the ring")
}

/// `p_0(t) = (0.2 t, sin(0.2 t))`: the paper does not give its sinusoid;
/// these numbers are formctl's choice.
pub fn target() -> Target {
    Target::new(TargetMotion::Sine {
        start: Vec2::ZERO,
        speed: 0.2,
        amplitude: 1.0,
        omega: 0.2,
    })
    .expect("finite numbers")
}

/// The initial positions of `seed` in the shipped square.
pub fn initial(seed: u64) -> Vec<Vec2> {
    let spec = InitialSpec::Random {
        region: Region::Square {
            half_width: HALF_WIDTH,
        },
        seed,
        stream: 0,
    };
    initial_positions(&spec, AGENTS, Vec2::ZERO).expect("a positive half-width")
}

/// The whole scenario in `mode` from the shipped start.
pub fn simulation(mode: Mode) -> Simulation {
    simulation_from(mode, initial(SEED))
}

/// The scenario in `mode` from given initial positions.
pub fn simulation_from(mode: Mode, initial: Vec<Vec2>) -> Simulation {
    let config = SimulationConfig::new(mode, DURATION, OUTPUT_INTERVAL).expect("valid numbers");
    Simulation::new(problem(), target(), initial, config).expect("no agent starts on the target")
}
