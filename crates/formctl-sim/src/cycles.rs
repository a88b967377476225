//! Cycles of the measurement graph, through a spanning forest of its
//! undirected version.
//!
//! Two checks ask the same question of per-edge values `v_e` (edge "i
//! measures j" carrying a value that should be a difference `phi_j - phi_i`
//! of per-agent potentials): *do the values add up around every cycle?*
//! Admissibility (Definition 1) asks it of the spacings `d_ij` modulo `2 pi`;
//! the winding check asks it of the whole turns of `alphahat_ij(0)` against
//! those of `d_ij`. Both are answered in `O(N + E)`: potentials are
//! propagated along a BFS spanning forest, and each edge left out of the
//! forest closes one fundamental cycle whose sum is that edge's residual
//! `v_e - (phi_j - phi_i)`. Every cycle of the graph is a signed sum of
//! fundamental cycles, so all residuals zero means every cycle adds up.

use crate::topology::Topology;
use std::collections::VecDeque;

/// A BFS spanning forest of the undirected measurement graph.
#[derive(Debug, Clone)]
pub struct Forest {
    /// For each agent but a root: `(parent, edge index, sign)`, the sign `+1`
    /// when the edge reads "parent measures child" (its value is then
    /// `phi_child - phi_parent`) and `-1` when it reads "child measures parent".
    parent: Vec<Option<(usize, usize, f64)>>,
    depth: Vec<usize>,
    order: Vec<usize>,
    in_tree: Vec<bool>,
}

/// One fundamental cycle: the agents in order and the signed edges between
/// consecutive agents (closing back to the first).
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Agents in order (0-based); the cycle closes from the last to the first.
    pub agents: Vec<usize>,
    /// `(edge index, sign)`: `+1` where the cycle runs from the measuring
    /// agent to the measured one, `-1` against.
    pub edges: Vec<(usize, f64)>,
}

impl Forest {
    /// The BFS forest, each component rooted at its smallest agent.
    pub fn new(topology: &Topology) -> Self {
        let n = topology.agents();
        // The undirected adjacency in compressed-row form (one flat array
        // and offsets, 48 bytes per edge): a `Vec` per agent would cost an
        // allocation each and a third more memory at 10^6 agents.
        let edges = topology.edges();
        let mut offset = vec![0usize; n + 1];
        for e in edges {
            offset[e.i + 1] += 1;
            offset[e.j + 1] += 1;
        }
        for u in 0..n {
            offset[u + 1] += offset[u];
        }
        let mut fill = offset.clone();
        let mut flat = vec![(0usize, 0usize, 0.0f64); 2 * edges.len()];
        for (k, e) in edges.iter().enumerate() {
            flat[fill[e.i]] = (e.j, k, 1.0);
            fill[e.i] += 1;
            flat[fill[e.j]] = (e.i, k, -1.0);
            fill[e.j] += 1;
        }
        drop(fill);
        let adj = |u: usize| &flat[offset[u]..offset[u + 1]];
        let mut parent = vec![None; n];
        let mut depth = vec![0usize; n];
        let mut seen = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut in_tree = vec![false; topology.edges().len()];
        for start in 0..n {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            let mut queue = VecDeque::from([start]);
            while let Some(u) = queue.pop_front() {
                order.push(u);
                for &(v, k, sign) in adj(u) {
                    if !seen[v] {
                        seen[v] = true;
                        parent[v] = Some((u, k, sign));
                        depth[v] = depth[u] + 1;
                        in_tree[k] = true;
                        queue.push_back(v);
                    }
                }
            }
        }
        Forest {
            parent,
            depth,
            order,
            in_tree,
        }
    }

    /// Potentials `phi` with `phi_j - phi_i = v_e` on every forest edge, each
    /// component's root at 0.
    pub fn potentials(&self, values: &[f64]) -> Vec<f64> {
        let mut phi = vec![0.0; self.parent.len()];
        for &u in &self.order {
            if let Some((p, k, sign)) = self.parent[u] {
                phi[u] = phi[p] + sign * values[k];
            }
        }
        phi
    }

    /// Whether edge `k` belongs to the forest (and so closes no cycle).
    pub fn is_tree_edge(&self, k: usize) -> bool {
        self.in_tree[k]
    }

    /// The fundamental cycle closed by non-forest edge `k` ("i measures j"):
    /// it runs `i -> j` along the edge, then back from `j` to `i` through the
    /// forest. The sum of its signed values equals the edge's residual.
    pub fn cycle(&self, topology: &Topology, k: usize) -> Cycle {
        let e = topology.edges()[k];
        // Path j -> ... -> lca and i -> ... -> lca.
        let (mut a, mut b) = (e.j, e.i);
        let mut from_j: Vec<(usize, usize, f64)> = Vec::new(); // (node reached, edge, sign of traversal)
        let mut from_i: Vec<(usize, usize, f64)> = Vec::new();
        while self.depth[a] > self.depth[b] {
            let (p, kk, s) = self.parent[a].expect("non-root has a parent");
            // Traversing child a -> parent p: against "parent measures child" when s = +1.
            from_j.push((p, kk, -s));
            a = p;
        }
        while self.depth[b] > self.depth[a] {
            let (p, kk, s) = self.parent[b].expect("non-root has a parent");
            from_i.push((p, kk, s));
            b = p;
        }
        while a != b {
            let (pa, ka, sa) = self.parent[a].expect("non-root has a parent");
            from_j.push((pa, ka, -sa));
            a = pa;
            let (pb, kb, sb) = self.parent[b].expect("non-root has a parent");
            from_i.push((pb, kb, sb));
            b = pb;
        }
        // Cycle: i, j, (j's path up to lca), then down i's path to i.
        let mut agents = vec![e.i, e.j];
        let mut edges = vec![(k, 1.0)];
        for &(node, kk, s) in &from_j {
            agents.push(node);
            edges.push((kk, s));
        }
        if from_i.is_empty() {
            // i itself is the lowest common ancestor: j's path ended on i,
            // which already opens the list.
            agents.pop();
        }
        // Down from lca to i: reverse of i's upward path. Going parent -> child
        // along an edge recorded while walking child -> parent with sign s
        // ("parent measures child" when s = +1) runs with the edge: +s.
        let mut down: Vec<(usize, usize, f64)> = Vec::new();
        let mut child = e.i;
        for &(node, kk, s) in &from_i {
            down.push((child, kk, s));
            child = node;
        }
        for &(node, kk, s) in down.iter().rev() {
            if node != e.i {
                agents.push(node);
            }
            edges.push((kk, s));
        }
        // Start the listing at the cycle's smallest agent, for the reader;
        // edge k still runs from agents[k] to agents[k + 1].
        if let Some(r) = agents
            .iter()
            .enumerate()
            .min_by_key(|(_, a)| **a)
            .map(|(r, _)| r)
        {
            agents.rotate_left(r);
            edges.rotate_left(r);
        }
        Cycle { agents, edges }
    }
}
