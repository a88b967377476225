//! A complete, validated formation problem: gains, graph and formation.

use crate::bounds::TheoremBounds;
use crate::error::SimError;
use crate::formation::{Formation, FormationSpec};
use crate::topology::Topology;
use formctl_core::Gains;

/// Gains, a graph with a directed spanning tree and an admissible formation
/// on it: everything the law needs, checked once.
#[derive(Debug, Clone)]
pub struct Problem {
    gains: Gains,
    topology: Topology,
    formation: Formation,
}

impl Problem {
    /// Validates the formation against the graph and requires a spanning
    /// tree (the paper's standing assumption).
    pub fn new(
        gains: Gains,
        topology: Topology,
        formation: &FormationSpec,
    ) -> Result<Self, SimError> {
        let formation = Formation::resolve(formation, &topology)?;
        topology.require_spanning_tree()?;
        Ok(Problem {
            gains,
            topology,
            formation,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The graph.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The formation.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// `N`.
    pub fn agents(&self) -> usize {
        self.topology.agents()
    }

    /// The theorems' bounds for this problem.
    pub fn bounds(&self) -> TheoremBounds {
        TheoremBounds::compute(&self.gains, &self.topology, &self.formation)
    }
}
