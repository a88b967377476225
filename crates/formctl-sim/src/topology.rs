//! Who measures whom: the weighted directed graph `G(A)`.
//!
//! The paper's edge `(j, i)` means *agent i measures agent j*; information
//! flows from j to i. Here an [`Edge`] is written from the measuring agent's
//! side, `Edge { i, j, weight }` = "agent i measures agent j with weight
//! `a_ij`", and the petgraph graph stores it as the arc `j -> i`, the
//! direction information flows. Agents are indexed `0..N` in the library
//! (agent number `k + 1` in files, messages and the paper).

use crate::error::SimError;
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::VecDeque;

/// "Agent `i` measures agent `j`", with weight `a_ij > 0`. Indices are
/// 0-based.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// The measuring agent.
    pub i: usize,
    /// The measured agent (a member of `N_i`).
    pub j: usize,
    /// `a_ij > 0`.
    pub weight: f64,
}

/// The preset graphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TopologyPreset {
    /// The paper's directed loop: agent k measures agent k+1, agent N
    /// measures agent 1. Every agent is a root.
    Ring,
    /// The ring without its closing edge: agent k measures agent k+1 for
    /// k < N. Information flows from agent N down the chain; agent N is the
    /// only root.
    Chain,
    /// Every agent measures agent 1, the only root.
    Star,
    /// Every agent measures every other. Every agent is a root.
    Complete,
}

impl TopologyPreset {
    /// Every preset with its name and a one-line description.
    pub const ALL: [(TopologyPreset, &'static str, &'static str); 4] = [
        (
            TopologyPreset::Ring,
            "ring",
            "agent k measures k+1, agent N measures 1 (the paper's directed loop)",
        ),
        (
            TopologyPreset::Chain,
            "chain",
            "agent k measures k+1 for k < N; agent N is the root",
        ),
        (
            TopologyPreset::Star,
            "star",
            "every agent measures agent 1, the root",
        ),
        (
            TopologyPreset::Complete,
            "complete",
            "every agent measures every other",
        ),
    ];

    /// The preset of a name (`ring`, `chain`, `star`, `complete`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .iter()
            .find(|(_, n, _)| *n == name)
            .map(|(p, _, _)| *p)
    }
}

/// The result of the spanning-tree check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpanningTree {
    /// Whether some agent's information reaches every agent along edges.
    pub exists: bool,
    /// Every agent that can be the root of a directed spanning tree
    /// (0-based, ascending); empty when none exists.
    pub roots: Vec<usize>,
    /// When none exists: the agent reaching the most others (the smallest
    /// index among ties), and the agents it cannot reach (ascending).
    /// `None` when a spanning tree exists.
    pub best_root: Option<(usize, Vec<usize>)>,
}

/// A validated measurement graph on `N >= 2` agents.
///
/// Edges are kept sorted by `(i, j)`; that order is the canonical edge order
/// of every per-edge quantity (spacings, spacing errors, output columns).
#[derive(Debug, Clone)]
pub struct Topology {
    agents: usize,
    edges: Vec<Edge>,
    /// `edges[offsets[i]..offsets[i + 1]]` are agent i's measurements.
    offsets: Vec<usize>,
}

impl Topology {
    /// Validates and builds a graph from "i measures j" edges (0-based).
    /// Refuses self-loops, duplicate edges, indices out of range and weights
    /// that are not finite and `> 0`.
    pub fn new(agents: usize, edges: impl IntoIterator<Item = Edge>) -> Result<Self, SimError> {
        if agents < 2 {
            return Err(SimError::TooFewAgents { count: agents });
        }
        let edges = edges.into_iter();
        let mut list: Vec<Edge> = Vec::with_capacity(edges.size_hint().0);
        for e in edges {
            for agent in [e.i, e.j] {
                if agent >= agents {
                    return Err(SimError::AgentOutOfRange {
                        i: e.i + 1,
                        j: e.j + 1,
                        agent: agent + 1,
                        count: agents,
                    });
                }
            }
            if e.i == e.j {
                return Err(SimError::SelfLoop { agent: e.i + 1 });
            }
            if !(e.weight.is_finite() && e.weight > 0.0) {
                return Err(SimError::InvalidValue {
                    field: format!("weight of agent {} measuring agent {}", e.i + 1, e.j + 1),
                    value: e.weight,
                    reason: "a_ij must be a finite number > 0".into(),
                });
            }
            list.push(e);
        }
        list.shrink_to_fit();
        list.sort_by_key(|e| (e.i, e.j));
        for w in list.windows(2) {
            if (w[0].i, w[0].j) == (w[1].i, w[1].j) {
                return Err(SimError::DuplicateEdge {
                    i: w[0].i + 1,
                    j: w[0].j + 1,
                });
            }
        }
        let mut offsets = vec![0usize; agents + 1];
        for e in &list {
            offsets[e.i + 1] += 1;
        }
        for k in 0..agents {
            offsets[k + 1] += offsets[k];
        }
        Ok(Topology {
            agents,
            edges: list,
            offsets,
        })
    }

    /// A preset graph on `agents` agents with every weight `a_ij = 1`.
    pub fn preset(preset: TopologyPreset, agents: usize) -> Result<Self, SimError> {
        let n = agents;
        let e = |i: usize, j: usize| Edge { i, j, weight: 1.0 };
        let edges: Vec<Edge> = match preset {
            TopologyPreset::Ring => (0..n).map(|i| e(i, (i + 1) % n)).collect(),
            TopologyPreset::Chain => (0..n.saturating_sub(1)).map(|i| e(i, i + 1)).collect(),
            TopologyPreset::Star => (1..n).map(|i| e(i, 0)).collect(),
            TopologyPreset::Complete => (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| e(i, j)))
                .collect(),
        };
        Topology::new(agents, edges)
    }

    /// `N`, the number of agents.
    pub fn agents(&self) -> usize {
        self.agents
    }

    /// Every edge, sorted by `(i, j)`.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Agent i's measurements `N_i` (a slice of [`Topology::edges`]).
    pub fn measured_by(&self, i: usize) -> &[Edge] {
        &self.edges[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The range of [`Topology::edges`] that holds agent i's measurements.
    pub fn edge_range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i]..self.offsets[i + 1]
    }

    /// The index of the edge "i measures j", if present.
    pub fn edge_index(&self, i: usize, j: usize) -> Option<usize> {
        let range = self.edge_range(i);
        self.edges[range.clone()]
            .binary_search_by_key(&j, |e| e.j)
            .ok()
            .map(|k| range.start + k)
    }

    /// The graph as petgraph holds it: node k is agent k, arc `j -> i` for
    /// "i measures j", weighted by `a_ij`. Built on demand (the topology
    /// itself keeps only its sorted edges, so a swarm's graph costs 24 bytes
    /// an edge, not twice that).
    pub fn graph(&self) -> DiGraph<(), f64, u32> {
        let mut graph = DiGraph::with_capacity(self.agents, self.edges.len());
        for _ in 0..self.agents {
            graph.add_node(());
        }
        for e in &self.edges {
            graph.add_edge(NodeIndex::new(e.j), NodeIndex::new(e.i), e.weight);
        }
        graph
    }

    /// `edges[offsets[i]..offsets[i + 1]]` are agent i's measurements
    /// (`N + 1` entries).
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// `sum_{j in N_i} a_ij` for every agent (the in-degree of the paper's
    /// degree matrix `D`).
    pub fn weight_sums(&self) -> Vec<f64> {
        (0..self.agents)
            .map(|i| self.measured_by(i).iter().map(|e| e.weight).sum())
            .collect()
    }

    /// `d_max = max_i sum_{j in N_i} a_ij` (Theorem 2).
    pub fn d_max(&self) -> f64 {
        self.weight_sums().into_iter().fold(0.0, f64::max)
    }

    /// The agents reached from `root` by following information flow (j -> i).
    pub fn reachable_from(&self, root: usize) -> Vec<bool> {
        self.reachable_in(&self.graph(), root)
    }

    fn reachable_in(&self, graph: &DiGraph<(), f64, u32>, root: usize) -> Vec<bool> {
        let mut seen = vec![false; self.agents];
        let mut queue = VecDeque::from([root]);
        seen[root] = true;
        while let Some(k) = queue.pop_front() {
            for n in graph.neighbors(NodeIndex::new(k)) {
                if !seen[n.index()] {
                    seen[n.index()] = true;
                    queue.push_back(n.index());
                }
            }
        }
        seen
    }

    /// Whether the graph contains a directed spanning tree, and its possible
    /// roots.
    ///
    /// Computed on the strongly connected components: a spanning tree exists
    /// iff exactly one component receives no arc from another (the "source"
    /// component), and then its members are exactly the roots. `O(N + E)`.
    pub fn spanning_tree(&self) -> SpanningTree {
        // Kosaraju with an explicit stack: petgraph's `tarjan_scc` recurses as deep
        // as the longest path, which overflows the stack on a ring of 10^5.
        let graph = self.graph();
        let sccs = petgraph::algo::kosaraju_scc(&graph);
        let mut component = vec![0usize; self.agents];
        for (c, members) in sccs.iter().enumerate() {
            for m in members {
                component[m.index()] = c;
            }
        }
        let mut has_input = vec![false; sccs.len()];
        for e in &self.edges {
            if component[e.j] != component[e.i] {
                has_input[component[e.i]] = true;
            }
        }
        let sources: Vec<usize> = (0..sccs.len()).filter(|&c| !has_input[c]).collect();
        if let [only] = sources.as_slice() {
            let mut roots: Vec<usize> = sccs[*only].iter().map(|n| n.index()).collect();
            roots.sort_unstable();
            return SpanningTree {
                exists: true,
                roots,
                best_root: None,
            };
        }
        // No spanning tree: report the source component that reaches the most.
        let mut best: Option<(usize, Vec<usize>)> = None;
        for &c in &sources {
            let root = sccs[c].iter().map(|n| n.index()).min().unwrap_or(0);
            let seen = self.reachable_in(&graph, root);
            let unreachable: Vec<usize> = (0..self.agents).filter(|&k| !seen[k]).collect();
            let better = match &best {
                None => true,
                Some((r, u)) => {
                    unreachable.len() < u.len() || (unreachable.len() == u.len() && root < *r)
                }
            };
            if better {
                best = Some((root, unreachable));
            }
        }
        SpanningTree {
            exists: false,
            roots: Vec::new(),
            best_root: best,
        }
    }

    /// [`Topology::spanning_tree`] as a `Result`: the error names the best
    /// root and the agents it cannot reach.
    pub fn require_spanning_tree(&self) -> Result<Vec<usize>, SimError> {
        let st = self.spanning_tree();
        match st.best_root {
            None => Ok(st.roots),
            Some((root, unreachable)) => Err(SimError::NoSpanningTree {
                best_root: root + 1,
                unreachable: unreachable.iter().map(|k| k + 1).collect(),
            }),
        }
    }
}
