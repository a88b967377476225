//! The winding check on random graphs with several cycles, against a
//! brute-force computation from the initial positions: every simple cycle
//! of the graph enumerated, its signed sums of `alphahat(0)` and of `d_ij`
//! taken from the agents' and the formation's polar angles, and the
//! verdict, the number of cycles checked and each named mismatch compared
//! with what the analysis reports (which uses potentials on a spanning
//! forest and never enumerates cycles).

use formctl_core::{TWO_PI, Vec2, wrap_to_two_pi};
use formctl_sim::{Edge, FormationSpec, Problem, Topology, analysis};
use proptest::prelude::*;
use std::collections::BTreeMap;

/// A random measurement graph with a spanning tree and extra edges: agent
/// `order[k]` (k >= 1) measures an agent placed before it, so agent
/// `order[0]` reaches everyone; then extra "i measures j" edges, never the
/// reverse of an edge already there (so the undirected graph is simple and
/// a cycle's agents name its edges).
#[derive(Debug, Clone)]
struct Case {
    n: usize,
    edges: Vec<(usize, usize)>,
    target: Vec2,
    /// Polar angles of the agents around the target, and their distances.
    start: Vec<(f64, f64)>,
    /// The formation's polar angles `d_i` and radii.
    desired: Vec<(f64, f64)>,
}

fn case() -> impl Strategy<Value = Case> {
    (3usize..8).prop_flat_map(|n| {
        (
            Just(n),
            Just((0..n).collect::<Vec<_>>()).prop_shuffle(),
            proptest::collection::vec(0.0..1.0f64, n),
            proptest::collection::vec((0..n, 0..n), 0..(2 * n)),
            (-5.0..5.0f64, -5.0..5.0f64),
            proptest::collection::vec((0.0..TWO_PI, 0.3..4.0f64), n),
            proptest::collection::vec((0.0..TWO_PI, 0.5..3.0f64), n),
        )
            .prop_map(|(n, order, parent, extra, (tx, ty), start, desired)| {
                let mut edges: Vec<(usize, usize)> = Vec::new();
                for k in 1..n {
                    let p = order[(parent[k] * k as f64) as usize % k];
                    edges.push((order[k], p));
                }
                for (i, j) in extra {
                    if i != j && !edges.contains(&(i, j)) && !edges.contains(&(j, i)) {
                        edges.push((i, j));
                    }
                }
                Case {
                    n,
                    edges,
                    target: Vec2::new(tx, ty),
                    start,
                    desired,
                }
            })
    })
}

/// Whether every two of `angles` are at least `gap` apart around the circle
/// (so that no `alphahat` or `d_ij` sits at the `0 / 2pi` seam, where a
/// rounding difference between two computations is a whole turn).
fn separated(angles: &[f64], gap: f64) -> bool {
    angles.iter().enumerate().all(|(a, &x)| {
        angles[a + 1..].iter().all(|&y| {
            let d = wrap_to_two_pi(x - y);
            d > gap && d < TWO_PI - gap
        })
    })
}

/// Every simple cycle of length >= 3 of the undirected graph, as agent
/// sequences (each cycle once per starting direction, from its smallest
/// agent).
fn simple_cycles(n: usize, adj: &[Vec<usize>]) -> Vec<Vec<usize>> {
    fn walk(
        adj: &[Vec<usize>],
        start: usize,
        path: &mut Vec<usize>,
        on: &mut [bool],
        out: &mut Vec<Vec<usize>>,
    ) {
        let last = *path.last().unwrap();
        for &v in &adj[last] {
            if v == start && path.len() >= 3 {
                out.push(path.clone());
            } else if v > start && !on[v] {
                on[v] = true;
                path.push(v);
                walk(adj, start, path, on, out);
                path.pop();
                on[v] = false;
            }
        }
    }
    let mut out = Vec::new();
    for s in 0..n {
        let mut on = vec![false; n];
        on[s] = true;
        walk(adj, s, &mut vec![s], &mut on, &mut out);
    }
    out
}

/// The signed sum around `cycle` (closing back to its first agent) of the
/// per-edge values, in turns: `+value(i, j)` where the cycle runs from the
/// measuring agent i to the measured j, `-value(j, i)` against.
fn turns_around(cycle: &[usize], value: &BTreeMap<(usize, usize), f64>) -> f64 {
    let mut sum = 0.0;
    for k in 0..cycle.len() {
        let (a, b) = (cycle[k], cycle[(k + 1) % cycle.len()]);
        sum += match (value.get(&(a, b)), value.get(&(b, a))) {
            (Some(v), None) => *v,
            (None, Some(v)) => -*v,
            other => panic!("agents {a} and {b} are not joined by exactly one edge: {other:?}"),
        };
    }
    sum / TWO_PI
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn winding_verdict_matches_every_cycle_of_the_graph(c in case()) {
        let start_angles: Vec<f64> = c.start.iter().map(|s| s.0).collect();
        let desired_angles: Vec<f64> = c.desired.iter().map(|s| s.0).collect();
        prop_assume!(separated(&start_angles, 1e-6) && separated(&desired_angles, 1e-6));
        let topology = Topology::new(
            c.n,
            c.edges.iter().map(|&(i, j)| Edge { i, j, weight: 1.0 }),
        )
        .unwrap();
        let problem = Problem::new(
            formctl_core::Gains::paper(),
            topology,
            &FormationSpec::Polar {
                radii: c.desired.iter().map(|s| s.1).collect(),
                angles: desired_angles.clone(),
            },
        )
        .unwrap();
        let initial: Vec<Vec2> = c
            .start
            .iter()
            .map(|&(a, r)| c.target + Vec2::new(r * a.cos(), r * a.sin()))
            .collect();

        // alphahat_ij(0) and d_ij from the polar angles alone.
        let mut alpha0 = BTreeMap::new();
        let mut spacing = BTreeMap::new();
        let mut adj = vec![Vec::new(); c.n];
        for &(i, j) in &c.edges {
            alpha0.insert((i, j), wrap_to_two_pi(start_angles[j] - start_angles[i]));
            spacing.insert((i, j), wrap_to_two_pi(desired_angles[j] - desired_angles[i]));
            adj[i].push(j);
            adj[j].push(i);
        }
        let cycles = simple_cycles(c.n, &adj);
        let mut consistent = true;
        for cycle in &cycles {
            let (a, d) = (turns_around(cycle, &alpha0), turns_around(cycle, &spacing));
            // Around any cycle both sums are whole numbers of turns.
            prop_assert!((a - a.round()).abs() < 1e-9 && (d - d.round()).abs() < 1e-9, "{cycle:?}: {a}, {d}");
            if a.round() != d.round() {
                consistent = false;
            }
        }

        let limit = 3;
        let report = analysis::winding(&problem, &initial, c.target, limit);
        prop_assert_eq!(report.consistent, consistent, "{} cycles: {:?}", cycles.len(), cycles);
        // The cyclomatic number of a connected graph: E - N + 1.
        prop_assert_eq!(report.cycles_checked, c.edges.len() + 1 - c.n);
        prop_assert!(report.mismatches.len() <= limit);
        prop_assert_eq!(report.mismatches.is_empty(), consistent);
        for m in &report.mismatches {
            // The named cycle is a cycle of the graph, with the turns stated.
            let agents: Vec<usize> = m.cycle.iter().map(|&a| a - 1).collect();
            prop_assert!(agents.len() >= 3, "{:?}", m.cycle);
            let mut sorted = agents.clone();
            sorted.sort_unstable();
            sorted.dedup();
            prop_assert_eq!(sorted.len(), agents.len(), "{:?} repeats an agent", m.cycle);
            let a = turns_around(&agents, &alpha0).round() as i64;
            let d = turns_around(&agents, &spacing).round() as i64;
            prop_assert_eq!((m.initial_turns, m.desired_turns), (a, d), "{:?}", m.cycle);
            prop_assert!(a != d);
        }
        if !consistent {
            prop_assert!(report.explain().contains("cannot be reached"));
        }
    }
}

/// Two antiparallel edges make a cycle of two agents: `alphahat_ij +
/// alphahat_ji` is one turn, and `d_ij + d_ji` too, so a pair can never be
/// the mismatch, whatever the start.
#[test]
fn a_two_way_pair_always_matches() {
    for k in 0..12 {
        let topology = Topology::new(
            3,
            [(0, 1), (1, 0), (1, 2)].map(|(i, j)| Edge { i, j, weight: 1.0 }),
        )
        .unwrap();
        let problem = Problem::new(
            formctl_core::Gains::paper(),
            topology,
            &FormationSpec::Polar {
                radii: vec![1.0, 1.5, 2.0],
                angles: vec![0.0, 2.0, 4.0],
            },
        )
        .unwrap();
        let a = 0.5 * k as f64;
        let initial = vec![
            Vec2::new(a.cos(), a.sin()),
            Vec2::new((2.0 * a + 1.0).cos(), (2.0 * a + 1.0).sin()),
            Vec2::new(2.0, -1.0),
        ];
        let r = analysis::winding(&problem, &initial, Vec2::ZERO, 4);
        assert!(r.consistent, "start {k}: {}", r.explain());
        assert_eq!(r.cycles_checked, 1);
    }
}
