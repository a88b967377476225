//! # formctl-sim
//!
//! The formctl library: the model of a formation problem (formation, graph,
//! gains), the paper's conditions and bounds, and the closed-loop engines.
//! It reports through an observer trait and knows nothing of files,
//! terminals or plots.
//!
//! Agents are indexed `0..N` in this API; files, messages and the paper
//! number them `1..N` (the target is 0), and every error names agents by
//! that number.
#![warn(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod bounds;
pub mod config;
pub mod cycles;
pub mod engine;
pub mod error;
pub mod formation;
pub mod initial;
pub mod paper;
pub mod presets;
pub mod problem;
pub mod target;
pub mod testbed;
pub mod topology;
pub mod variants;

pub use bounds::TheoremBounds;
pub use config::{EngineChoice, Method, Mode, SimulationConfig};
pub use engine::{Observer, Recording, RunReport, Simulation, StateView};
pub use error::SimError;
pub use formation::{Admissibility, Formation, FormationSpec, admissibility};
pub use initial::{InitialSpec, Region, initial_positions};
pub use problem::Problem;
pub use target::{Target, TargetMotion};
pub use topology::{Edge, SpanningTree, Topology, TopologyPreset};
