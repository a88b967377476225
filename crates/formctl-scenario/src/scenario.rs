//! Scenario files: a whole formation problem and its run in one TOML file.
//!
//! Reading is two steps. First serde reads the text into the raw types of
//! [`raw`] (every key optional; unknown keys, TOML syntax and wrong value
//! types are refused there, as a single error with line and column). Then
//! [`Scenario::from_raw`] checks the meaning of every value and reports *all*
//! that is wrong at once, each error naming its key as a dotted path
//! (`controller.mu`, `formation.radii[2]`, `topology.measures[3]`).
//!
//! Conventions (see `docs/scenario.md` for every key):
//!
//! * Angles are in radians, times in seconds, lengths in the user's unit.
//! * Files number agents `1..N` (the target is 0); the library indexes them
//!   `0..N`. Array positions in error fields (`[k]`) are 0-based positions in
//!   the file's array, as TOML tools count them; messages name agents by
//!   their number.
//! * `N` is set by `[formation]` (Big Dipper: 7; polygon: `count`; points or
//!   radii: their length); everything else is checked against it.
//!
//! The CLI's `--set key.path=value` is applied to the raw TOML document
//! before validation ([`apply_overrides`], [`parse_scenario_with_overrides`]).
//! A validated scenario is written back, fully resolved, by
//! [`Scenario::to_resolved_toml`]; the output parses again into the same
//! scenario, and resolving it again gives the same bytes.

mod located;
mod overrides;
pub mod raw;
pub mod ros2;
mod validate;
mod write;

/// The testbed's numbers behind a profile's defaults: the projection
/// distance and the safety radius its collision test needs.
pub mod testbed {
    pub use super::validate::{PROFILE_PROJECTION, profile_safety_radius};
}

use std::fmt;
use std::path::Path;
use std::sync::Arc;

use crate::output::OutputSettings;
use formctl_core::{Gains, Vec2};
use formctl_sim::variants::Variants;
use formctl_sim::{
    Formation, FormationSpec, InitialSpec, Problem, Region, SimError, Simulation, SimulationConfig,
    Target, Topology,
};

pub use overrides::{KNOWN_KEYS, apply_override, apply_overrides};
pub use raw::RawScenario;
pub use ros2::Ros2Settings;
pub use validate::{Inspection, MOTIONS};

/// The paper's Sec. V scenario, continuous-time case (the text of
/// `scenarios/paper-continuous.toml`).
pub const PAPER_CONTINUOUS: &str = include_str!("../../../scenarios/paper-continuous.toml");

/// The paper's Sec. V scenario, sampled-data case with `h = 0.1` (the text
/// of `scenarios/paper-sampled.toml`).
pub const PAPER_SAMPLED: &str = include_str!("../../../scenarios/paper-sampled.toml");

/// Every scenario shipped in `scenarios/`, as `(file name, text)`.
pub const SHIPPED: [(&str, &str); 14] = [
    ("paper-continuous.toml", PAPER_CONTINUOUS),
    ("paper-sampled.toml", PAPER_SAMPLED),
    (
        "polygon-chain.toml",
        include_str!("../../../scenarios/polygon-chain.toml"),
    ),
    ("star.toml", include_str!("../../../scenarios/star.toml")),
    (
        "circling-target.toml",
        include_str!("../../../scenarios/circling-target.toml"),
    ),
    (
        "waypoints.toml",
        include_str!("../../../scenarios/waypoints.toml"),
    ),
    (
        "shortest-twisted.toml",
        include_str!("../../../scenarios/shortest-twisted.toml"),
    ),
    (
        "compensated-hold.toml",
        include_str!("../../../scenarios/compensated-hold.toml"),
    ),
    (
        "noisy-sensors.toml",
        include_str!("../../../scenarios/noisy-sensors.toml"),
    ),
    (
        "delayed-sampling.toml",
        include_str!("../../../scenarios/delayed-sampling.toml"),
    ),
    (
        "asynchronous-sampling.toml",
        include_str!("../../../scenarios/asynchronous-sampling.toml"),
    ),
    (
        "saturated.toml",
        include_str!("../../../scenarios/saturated.toml"),
    ),
    (
        "agent-failures.toml",
        include_str!("../../../scenarios/agent-failures.toml"),
    ),
    (
        "robotarium.toml",
        include_str!("../../../scenarios/robotarium.toml"),
    ),
];

/// The largest number of agents a scenario may have (a guard against a
/// `count` that would exhaust memory, not a limit of the law).
pub const MAX_AGENTS: usize = 1_000_000;

/// The largest `N` for the `complete` topology preset, which has `N (N - 1)`
/// edges.
pub const MAX_COMPLETE_AGENTS: usize = 1_000;

/// One thing wrong with a scenario: the key (a dotted path such as
/// `controller.mu` or `formation.radii[2]`) and the reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ScenarioError {
    /// The key, as a dotted path into the file; array positions `[k]` are
    /// 0-based. Special values: `syntax` (the text is not TOML), `file` (it
    /// could not be read), `--set` (a malformed override).
    pub field: String,
    /// What is wrong and, where it helps, what would be right.
    pub message: String,
}

impl ScenarioError {
    /// An error on a key.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Everything wrong with a scenario, in the order of the file's sections.
/// Never empty when returned as an error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioErrors(pub Vec<ScenarioError>);

impl ScenarioErrors {
    /// The errors.
    pub fn errors(&self) -> &[ScenarioError] {
        &self.0
    }

    /// How many errors.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The first error on `field`, if any.
    pub fn find(&self, field: &str) -> Option<&ScenarioError> {
        self.0.iter().find(|e| e.field == field)
    }

    /// Iterates over the errors.
    pub fn iter(&self) -> std::slice::Iter<'_, ScenarioError> {
        self.0.iter()
    }
}

impl fmt::Display for ScenarioErrors {
    /// One line per error, `field: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioErrors {}

impl From<ScenarioError> for ScenarioErrors {
    fn from(e: ScenarioError) -> Self {
        ScenarioErrors(vec![e])
    }
}

impl<'a> IntoIterator for &'a ScenarioErrors {
    type Item = &'a ScenarioError;
    type IntoIter = std::slice::Iter<'a, ScenarioError>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl IntoIterator for ScenarioErrors {
    type Item = ScenarioError;
    type IntoIter = std::vec::IntoIter<ScenarioError>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

/// A seeded random draw of initial positions: the `initial.random` table (or
/// the informational `initial.generated_from` next to `positions`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomSpec {
    /// The region, centred on the target's start.
    pub region: Region,
    /// The ChaCha8 seed.
    pub seed: u64,
    /// The ChaCha8 stream (0 unless a batch gives each run its own).
    pub stream: u64,
}

impl RandomSpec {
    /// As the library's [`InitialSpec::Random`].
    pub fn to_initial_spec(&self) -> InitialSpec {
        InitialSpec::Random {
            region: self.region,
            seed: self.seed,
            stream: self.stream,
        }
    }
}

/// A validated scenario: a [`Problem`] (gains, graph with a spanning tree,
/// admissible formation), the target, the concrete initial positions and the
/// run configuration.
#[derive(Debug, Clone)]
pub struct Scenario {
    name: String,
    formation_spec: FormationSpec,
    problem: Arc<Problem>,
    target: Target,
    initial_spec: InitialSpec,
    initial_positions: Arc<Vec<Vec2>>,
    variants: Variants,
    simulation: SimulationConfig,
    rtol: f64,
    atol: f64,
    period: Option<f64>,
    seed: Option<u64>,
    generated_from: Option<RandomSpec>,
    notes: Vec<String>,
    output: OutputSettings,
    ros2: Ros2Settings,
}

impl Scenario {
    /// The one validation step: checks every value of a raw file and
    /// collects every error (it does not stop at the first).
    pub fn from_raw(raw: RawScenario) -> Result<Scenario, ScenarioErrors> {
        validate::from_raw(raw)
    }

    /// [`apply_override`] as an associated function: applies one
    /// `key.path=value` to a raw document before validation.
    pub fn apply_override(doc: &mut toml::Table, set: &str) -> Result<(), ScenarioError> {
        overrides::apply_override(doc, set)
    }

    /// `name`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The gains of `[controller]`.
    pub fn gains(&self) -> &Gains {
        self.problem.gains()
    }

    /// The measurement graph of `[topology]` (0-based edges).
    pub fn topology(&self) -> &Topology {
        self.problem.topology()
    }

    /// The formation as stated, with presets resolved to
    /// [`FormationSpec::Points`] (scale and rotation applied).
    pub fn formation_spec(&self) -> &FormationSpec {
        &self.formation_spec
    }

    /// The resolved formation `(d_ij, R)` on the graph.
    pub fn formation(&self) -> &Formation {
        self.problem.formation()
    }

    /// The validated problem: gains, graph and formation.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The law's variants and the stresses of `[controller]` (and, later,
    /// the robot-side tables).
    pub fn variants(&self) -> &Variants {
        &self.variants
    }

    /// The simulation this scenario describes; it shares the problem and
    /// the initial positions with the scenario (no copy).
    pub fn simulation_spec(&self) -> Result<Simulation, SimError> {
        Simulation::new(
            Arc::clone(&self.problem),
            self.target.clone(),
            Arc::clone(&self.initial_positions),
            self.simulation,
        )?
        .with_variants(self.variants.clone())
    }

    /// `N`, the number of agents.
    pub fn agents(&self) -> usize {
        self.problem.agents()
    }

    /// The target's motion.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// How the agents start, as the file states it.
    pub fn initial_spec(&self) -> &InitialSpec {
        &self.initial_spec
    }

    /// The concrete initial positions (global frame, agent k + 1 at index k),
    /// random ones drawn already.
    pub fn initial_positions(&self) -> &[Vec2] {
        &self.initial_positions
    }

    /// The run configuration of `[simulation]`.
    pub fn simulation(&self) -> &SimulationConfig {
        &self.simulation
    }

    /// `simulation.period`, if given (also in continuous mode, where it is
    /// kept for a switch to sampled mode).
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// `simulation.rtol` (also kept in sampled mode).
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// `simulation.atol` (also kept in sampled mode).
    pub fn atol(&self) -> f64 {
        self.atol
    }

    /// The seed of the initial positions: `initial.random.seed`, or the
    /// informational `initial.seed` / `initial.generated_from.seed` next to
    /// explicit positions. Record it in every output.
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// The random draw the initial positions came from: `initial.random`,
    /// or the informational `initial.generated_from`.
    pub fn generated_from(&self) -> Option<RandomSpec> {
        self.generated_from
    }

    /// `[ros2]`: how `formctl ros2` meets a ROS 2 graph (defaults when the
    /// table is absent).
    pub fn ros2(&self) -> &Ros2Settings {
        &self.ros2
    }

    /// `[output]`: how `animation.gif` is made (defaults when the table is absent).
    pub fn output(&self) -> &OutputSettings {
        &self.output
    }

    /// What is allowed but questionable: Theorem 1's `c > c_min` failing,
    /// a sampled-mode period outside Theorem 2's sufficient bound `h_max`,
    /// explicit positions that `generated_from` does not reproduce. Whether
    /// a warning is fatal (`--strict`) is the caller's decision.
    pub fn warnings(&self) -> Vec<String> {
        let bounds = self.problem.bounds();
        let mut out = Vec::new();
        if !bounds.c_satisfied {
            out.push(format!(
                "controller.c: c = {:?} does not exceed c_min = |mu| max_i sum_j a_ij = {:?}: Theorem 1's condition fails, so f_i may vanish or change sign and convergence is not guaranteed",
                bounds.c, bounds.c_min
            ));
        }
        if let Some(h) = self.simulation.mode.period()
            && !bounds.period_within_h_max(h)
        {
            out.push(format!(
                "simulation.period: h = {:?} is not below Theorem 2's bound h_max = {:.6} (radial {:.6}, spacing {:.6}); the bound is sufficient, not necessary (the paper itself runs h = 0.1 > 0.0379): check the true stability boundary of the sampled loop",
                h, bounds.h_max, bounds.h_max_radial, bounds.h_max_spacing
            ));
        }
        out.extend(self.notes.iter().cloned());
        out
    }

    /// The scenario written back as TOML with everything resolved: presets
    /// as points, the graph as explicit `measures`, random initial positions
    /// as `positions` (with `seed` and `generated_from` recorded), every
    /// default written out. Floats are written in Rust's shortest round-trip
    /// form, so [`parse_scenario`] of the output gives the same scenario
    /// bit for bit, and resolving that again gives the same bytes.
    pub fn to_resolved_toml(&self) -> String {
        write::resolved_toml(self)
    }

    /// [`Scenario::to_resolved_toml`] written to `w` as it is made, the
    /// same bytes without holding them (a resolved file of 10^6 agents is
    /// over 100 MB).
    pub fn write_resolved_toml(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        write::write_resolved_toml(self, w)
    }
}

/// Reads a scenario from TOML text.
pub fn parse_scenario(text: &str) -> Result<Scenario, ScenarioErrors> {
    located::parse(text, located::Origin::File)
}

/// Reads a scenario file. A file that cannot be read is an error on field
/// `file` naming the path.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioErrors> {
    parse_scenario(&read(path)?)
}

/// Reads a scenario from TOML text after applying `--set key.path=value`
/// overrides to the raw document (see [`apply_overrides`]). Without
/// overrides this is [`parse_scenario`].
pub fn parse_scenario_with_overrides(
    text: &str,
    sets: &[String],
) -> Result<Scenario, ScenarioErrors> {
    if sets.is_empty() {
        return parse_scenario(text);
    }
    let table = apply_overrides(text, sets)?;
    scenario_from_table(&table)
}

/// [`load_scenario`] with `--set` overrides.
pub fn load_scenario_with_overrides(
    path: &Path,
    sets: &[String],
) -> Result<Scenario, ScenarioErrors> {
    parse_scenario_with_overrides(&read(path)?, sets)
}

/// Validates a raw TOML document (for instance one edited by
/// [`apply_override`]). Errors name keys; they carry no line numbers, since
/// the document has no text of its own.
pub fn scenario_from_table(table: &toml::Table) -> Result<Scenario, ScenarioErrors> {
    let text = toml::to_string(table)
        .map_err(|e| ScenarioError::new("document", format!("cannot be written as TOML: {e}")))?;
    located::parse(&text, located::Origin::Edited)
}

/// The graph and formation facts of a document that may fail validation
/// (see [`Inspection`]); `None` when the text is not a readable scenario
/// document at all (TOML syntax, unknown keys, wrong types).
pub fn inspect_scenario(text: &str, sets: &[String]) -> Option<Inspection> {
    let table = apply_overrides(text, sets).ok()?;
    let raw: raw::RawScenario = table.try_into().ok()?;
    Some(validate::inspect(&raw))
}

/// The paper's Sec. V scenario (Big Dipper on a ring, the paper's gains,
/// sinusoidal target, seeded random start): sampled with `h = 0.1` or
/// continuous.
pub fn paper_scenario(mode_sampled: bool) -> Scenario {
    let text = if mode_sampled {
        PAPER_SAMPLED
    } else {
        PAPER_CONTINUOUS
    };
    match parse_scenario(text) {
        Ok(s) => s,
        // The shipped files are checked by the test suite.
        Err(e) => panic!("the shipped paper scenario is invalid:\n{e}"),
    }
}

fn read(path: &Path) -> Result<String, ScenarioErrors> {
    std::fs::read_to_string(path).map_err(|e| {
        ScenarioError::new(
            "file",
            format!("cannot read scenario file `{}`: {e}", path.display()),
        )
        .into()
    })
}
