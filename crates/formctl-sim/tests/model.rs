//! The problem model: presets, admissibility, the spanning-tree check and
//! the theorems' bounds.

use approx::assert_abs_diff_eq;
use formctl_core::{Direction, Gains, TWO_PI, Vec2, wrap_to_two_pi};
use formctl_sim::{
    Admissibility, Edge, Formation, FormationSpec, Problem, SimError, TheoremBounds, Topology,
    TopologyPreset, admissibility, presets,
};
use proptest::prelude::*;

fn e(i: usize, j: usize) -> Edge {
    Edge { i, j, weight: 1.0 }
}

#[test]
fn presets_have_the_roots_they_should() {
    let n = 6;
    let ring = Topology::preset(TopologyPreset::Ring, n).unwrap();
    assert_eq!(ring.spanning_tree().roots, (0..n).collect::<Vec<_>>());
    let chain = Topology::preset(TopologyPreset::Chain, n).unwrap();
    assert_eq!(
        chain.spanning_tree().roots,
        vec![n - 1],
        "chain: root at its end"
    );
    let star = Topology::preset(TopologyPreset::Star, n).unwrap();
    assert_eq!(star.spanning_tree().roots, vec![0], "star: root 1");
    let complete = Topology::preset(TopologyPreset::Complete, n).unwrap();
    assert_eq!(complete.spanning_tree().roots.len(), n);
    assert_eq!(complete.edges().len(), n * (n - 1));
    assert_eq!(complete.d_max(), (n - 1) as f64);
    assert_eq!(ring.d_max(), 1.0);
    assert_eq!(star.weight_sums()[0], 0.0);
    // The ring's edges read "k measures k+1" and "N measures 1".
    assert_eq!(ring.measured_by(n - 1), &[e(n - 1, 0)]);
}

#[test]
fn every_shape_preset_is_admissible_on_every_graph_preset() {
    let shapes = [presets::big_dipper(), presets::polygon(7, 2.0).unwrap()];
    for shape in shapes {
        for (preset, name, _) in TopologyPreset::ALL {
            let t = Topology::preset(preset, shape.len()).unwrap();
            let f = Formation::resolve(&FormationSpec::Points(shape.clone()), &t).unwrap();
            // The derived spacings, given back explicitly, pass Definition 1
            // and reproduce themselves.
            let spec = FormationSpec::Spacings {
                radii: f.radii().to_vec(),
                spacing: t
                    .edges()
                    .iter()
                    .zip(f.spacing())
                    .map(|(e, &d)| (e.i, e.j, d))
                    .collect(),
            };
            let again = Formation::resolve(&spec, &t).unwrap_or_else(|err| panic!("{name}: {err}"));
            assert_eq!(again.spacing(), f.spacing());
            for (k, ed) in t.edges().iter().enumerate() {
                let d = wrap_to_two_pi(again.angles()[ed.j] - again.angles()[ed.i]);
                let gap = (d - f.spacing()[k]).abs();
                assert!(gap.min(TWO_PI - gap) < 1e-9, "{name}: edge {k}");
            }
        }
    }
}

#[test]
fn big_dipper_is_the_documented_shape() {
    let p = presets::big_dipper();
    assert_eq!(p.len(), 7);
    let radii: Vec<f64> = p.iter().map(|q| q.norm()).collect();
    // Alkaid (agent 7) is the farthest, at 2 sqrt(pi).
    let far = radii.iter().cloned().fold(0.0, f64::max);
    assert_abs_diff_eq!(far, 2.0 * std::f64::consts::PI.sqrt(), epsilon = 1e-12);
    assert_abs_diff_eq!(radii[6], far, epsilon = 1e-12);
    // Bowl (Dubhe, Merak) on the +x side, handle (Alkaid) on the -x side,
    // Dubhe north of Merak: the sky's view with north up, east left.
    assert!(p[0].x > 0.0 && p[1].x > 0.0 && p[6].x < 0.0);
    assert!(p[0].y > p[1].y);
    // Centred on the box: extreme x and y are symmetric about the target.
    let (min_x, max_x) = p
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q.x), b.max(q.x)));
    assert_abs_diff_eq!(min_x + max_x, 0.0, epsilon = 1e-12);
    // No star on the target, and the nearest is Megrez.
    let near = radii.iter().cloned().fold(f64::MAX, f64::min);
    assert_abs_diff_eq!(near, radii[3], epsilon = 0.0);
    assert!(near > 0.5);
}

#[test]
fn theorem_two_gives_the_papers_number() {
    let t = Topology::preset(TopologyPreset::Ring, 7).unwrap();
    let f = Formation::resolve(&FormationSpec::Points(presets::big_dipper()), &t).unwrap();
    let b = TheoremBounds::compute(&Gains::paper(), &t, &f);
    assert_abs_diff_eq!(b.r_max, 2.0 * std::f64::consts::PI.sqrt(), epsilon = 1e-12);
    assert_abs_diff_eq!(b.c_min, 1.0, epsilon = 0.0);
    assert!(b.c_satisfied);
    assert_abs_diff_eq!(b.m, 2.1, epsilon = 1e-15);
    // 1 / (2 * 1 * 0.5 * 4 pi * 2.1) = 0.037894...
    assert_abs_diff_eq!(
        b.h_max,
        1.0 / (4.0 * std::f64::consts::PI * 2.1),
        epsilon = 1e-15
    );
    assert_eq!(format!("{:.4}", b.h_max), "0.0379");
    assert_abs_diff_eq!(b.h_max_spacing, 2.0, epsilon = 1e-15);
    assert!(
        !b.period_within_h_max(0.1),
        "the paper runs h = 0.1 > h_max"
    );
    assert!(b.period_within_h_max(0.03));
    assert_abs_diff_eq!(b.rotation_rate, -0.55, epsilon = 1e-15);
    assert_eq!(b.direction, Some(Direction::Clockwise));
    // c at the bound is not enough.
    let g = Gains::new(0.5, 1.0, -1.0, 1.0).unwrap();
    assert!(!TheoremBounds::compute(&g, &t, &f).c_satisfied);
}

#[test]
fn inadmissible_spacings_are_refused_with_their_cycle() {
    // Ring of 3: spacings 1, 1, 1 add to 3 rad, not a whole number of turns.
    let t = Topology::preset(TopologyPreset::Ring, 3).unwrap();
    let spec = FormationSpec::Spacings {
        radii: vec![1.0; 3],
        spacing: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 1.0)],
    };
    match Formation::resolve(&spec, &t) {
        Err(SimError::Inadmissible { cycle, mismatch }) => {
            let mut sorted = cycle.clone();
            sorted.sort();
            assert_eq!(sorted, vec![1, 2, 3]);
            assert_abs_diff_eq!(mismatch, 3.0, epsilon = 1e-12);
        }
        other => panic!("expected Inadmissible, got {other:?}"),
    }
    // 2 pi / 3 each: admissible (one turn).
    let ok = FormationSpec::Spacings {
        radii: vec![1.0; 3],
        spacing: vec![
            (0, 1, TWO_PI / 3.0),
            (1, 2, TWO_PI / 3.0),
            (2, 0, TWO_PI / 3.0),
        ],
    };
    assert!(Formation::resolve(&ok, &t).is_ok());
}

#[test]
fn inconsistent_triangle_in_a_larger_graph_names_that_cycle() {
    // 1 measures 2, 2 measures 3, 1 measures 3 (undirected triangle), 4 measures 1.
    let t = Topology::new(4, [e(0, 1), e(1, 2), e(0, 2), e(3, 0)]).unwrap();
    let spacing = [0.5, 0.7, 1.3, 2.0]; // d_12 + d_23 = 1.2 != d_13 = 1.3
    let order: Vec<(usize, usize)> = t.edges().iter().map(|e| (e.i, e.j)).collect();
    let values: Vec<f64> = order
        .iter()
        .map(|&(i, j)| match (i, j) {
            (0, 1) => spacing[0],
            (1, 2) => spacing[1],
            (0, 2) => spacing[2],
            _ => spacing[3],
        })
        .collect();
    match admissibility(&t, &values) {
        Admissibility::Inadmissible { cycle, mismatch } => {
            let mut a = cycle.agents.clone();
            a.sort();
            assert_eq!(a, vec![0, 1, 2]);
            assert_abs_diff_eq!(mismatch.abs(), 0.1, epsilon = 1e-12);
            // The signed sum along the reported cycle is the mismatch.
            let sum: f64 = cycle.edges.iter().map(|&(k, s)| s * values[k]).sum();
            assert_abs_diff_eq!(formctl_core::wrap_to_pi(sum), mismatch, epsilon = 1e-12);
        }
        other => panic!("expected inadmissible, got {other:?}"),
    }
}

#[test]
fn bad_graphs_are_refused_by_name() {
    assert!(matches!(
        Topology::new(1, []),
        Err(SimError::TooFewAgents { count: 1 })
    ));
    assert!(matches!(
        Topology::new(3, [e(0, 3)]),
        Err(SimError::AgentOutOfRange {
            agent: 4,
            count: 3,
            ..
        })
    ));
    assert!(matches!(
        Topology::new(3, [e(1, 1)]),
        Err(SimError::SelfLoop { agent: 2 })
    ));
    assert!(matches!(
        Topology::new(3, [e(0, 1), e(0, 1)]),
        Err(SimError::DuplicateEdge { i: 1, j: 2 })
    ));
    let w = Edge {
        i: 0,
        j: 1,
        weight: -1.0,
    };
    assert!(matches!(
        Topology::new(3, [w]),
        Err(SimError::InvalidValue { .. })
    ));
    let nan = Edge {
        i: 0,
        j: 1,
        weight: f64::NAN,
    };
    assert!(matches!(
        Topology::new(3, [nan]),
        Err(SimError::InvalidValue { .. })
    ));
    // Two agents both measuring agent 3, and agent 4 measuring nobody and
    // measured by nobody: no spanning tree; from 3, agent 4 is unreachable.
    let t = Topology::new(4, [e(0, 2), e(1, 2)]).unwrap();
    match t.require_spanning_tree() {
        Err(SimError::NoSpanningTree {
            best_root,
            unreachable,
        }) => {
            assert_eq!(best_root, 3);
            assert_eq!(unreachable, vec![4]);
        }
        other => panic!("{other:?}"),
    }
    let spec = FormationSpec::Points(presets::polygon(4, 1.0).unwrap());
    assert!(matches!(
        Problem::new(Gains::paper(), t, &spec),
        Err(SimError::NoSpanningTree { .. })
    ));
}

#[test]
fn bad_formations_are_refused_by_name() {
    let t = Topology::preset(TopologyPreset::Ring, 3).unwrap();
    let cases: Vec<(FormationSpec, &str)> = vec![
        (
            FormationSpec::Points(vec![Vec2::new(1.0, 0.0); 2]),
            "formation.points",
        ),
        (
            FormationSpec::Points(vec![Vec2::new(1.0, 0.0), Vec2::ZERO, Vec2::new(0.0, 1.0)]),
            "formation.points[1]",
        ),
        (
            FormationSpec::Polar {
                radii: vec![1.0, -1.0, 1.0],
                angles: vec![0.0; 3],
            },
            "formation.radii[1]",
        ),
        (
            FormationSpec::Polar {
                radii: vec![1.0; 3],
                angles: vec![0.0, f64::NAN, 0.0],
            },
            "formation.angles[1]",
        ),
        (
            FormationSpec::Polar {
                radii: vec![1.0; 3],
                angles: vec![0.0; 4],
            },
            "formation.angles",
        ),
        (
            FormationSpec::Spacings {
                radii: vec![1.0; 3],
                spacing: vec![(0, 1, TWO_PI), (1, 2, 0.0), (2, 0, 0.0)],
            },
            "formation.spacing d_12",
        ),
    ];
    for (spec, field) in cases {
        let err = Formation::resolve(&spec, &t).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(field), "{field}: {text}");
    }
    let missing = FormationSpec::Spacings {
        radii: vec![1.0; 3],
        spacing: vec![(0, 1, 1.0), (1, 2, 1.0)],
    };
    assert!(matches!(
        Formation::resolve(&missing, &t),
        Err(SimError::SpacingEdge { i: 3, j: 1, .. })
    ));
    let extra = FormationSpec::Spacings {
        radii: vec![1.0; 3],
        spacing: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 1.0), (0, 2, 1.0)],
    };
    assert!(matches!(
        Formation::resolve(&extra, &t),
        Err(SimError::SpacingEdge { i: 1, j: 3, .. })
    ));
    assert!(presets::polygon(1, 1.0).is_err());
    assert!(presets::polygon(3, 0.0).is_err());
}

fn random_graph() -> impl Strategy<Value = (usize, Vec<(usize, usize)>)> {
    (2usize..9).prop_flat_map(|n| {
        (
            Just(n),
            proptest::collection::vec((0..n, 0..n), 0..(2 * n + 2)),
        )
    })
}

proptest! {
    #[test]
    fn spanning_tree_check_agrees_with_brute_force((n, pairs) in random_graph()) {
        let mut edges: Vec<Edge> = Vec::new();
        for (i, j) in pairs {
            if i != j && !edges.iter().any(|x| x.i == i && x.j == j) {
                edges.push(e(i, j));
            }
        }
        let t = Topology::new(n, edges.clone()).unwrap();
        // Brute force: r is a root iff every agent is reached from r by
        // repeatedly adding agents that measure a reached agent.
        let reach = |r: usize| {
            let mut seen = vec![false; n];
            seen[r] = true;
            loop {
                let mut grew = false;
                for x in &edges {
                    if seen[x.j] && !seen[x.i] { seen[x.i] = true; grew = true; }
                }
                if !grew { break; }
            }
            seen
        };
        let roots: Vec<usize> = (0..n).filter(|&r| reach(r).iter().all(|&s| s)).collect();
        let st = t.spanning_tree();
        prop_assert_eq!(st.exists, !roots.is_empty());
        prop_assert_eq!(&st.roots, &roots);
        if let Some((best, unreachable)) = st.best_root {
            let best_count = (0..n).map(|r| reach(r).iter().filter(|&&s| s).count()).max().unwrap();
            let seen = reach(best);
            prop_assert_eq!(seen.iter().filter(|&&s| s).count(), best_count);
            let expected: Vec<usize> = (0..n).filter(|&k| !seen[k]).collect();
            prop_assert_eq!(unreachable, expected);
        }
    }

    #[test]
    fn admissibility_accepts_exactly_spacings_from_angles(
        (n, pairs) in random_graph(),
        angles in proptest::collection::vec(0.0..TWO_PI, 9),
        kick in 0.01..3.0f64,
    ) {
        let mut edges: Vec<Edge> = Vec::new();
        for (i, j) in pairs {
            if i != j && !edges.iter().any(|x| x.i == i && x.j == j) { edges.push(e(i, j)); }
        }
        let t = Topology::new(n, edges).unwrap();
        let d: Vec<f64> = t.edges().iter().map(|x| wrap_to_two_pi(angles[x.j] - angles[x.i])).collect();
        match admissibility(&t, &d) {
            Admissibility::Admissible(sol) => {
                for (k, x) in t.edges().iter().enumerate() {
                    let back = wrap_to_two_pi(sol[x.j] - sol[x.i]);
                    let gap = (back - d[k]).abs();
                    prop_assert!(gap.min(TWO_PI - gap) < 1e-9);
                }
            }
            other => prop_assert!(false, "{:?}", other),
        }
        // Perturbing one edge that lies on a cycle breaks it, and the reported
        // cycle's signed sum is the mismatch.
        let forest = formctl_sim::cycles::Forest::new(&t);
        if let Some(k) = (0..t.edges().len()).find(|&k| !forest.is_tree_edge(k)) {
            let mut bad = d.clone();
            bad[k] = wrap_to_two_pi(bad[k] + kick);
            match admissibility(&t, &bad) {
                Admissibility::Inadmissible { cycle, mismatch } => {
                    let sum: f64 = cycle.edges.iter().map(|&(q, s)| s * bad[q]).sum();
                    prop_assert!((formctl_core::wrap_to_pi(sum) - mismatch).abs() < 1e-9);
                    // The cycle is closed: consecutive agents share its edges.
                    let m = cycle.agents.len();
                    prop_assert_eq!(cycle.edges.len(), m);
                    for (step, &(q, s)) in cycle.edges.iter().enumerate() {
                        let (a, b) = (cycle.agents[step], cycle.agents[(step + 1) % m]);
                        let x = t.edges()[q];
                        if s > 0.0 { prop_assert_eq!((x.i, x.j), (a, b)); } else { prop_assert_eq!((x.j, x.i), (a, b)); }
                    }
                }
                other => prop_assert!(false, "{:?}", other),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The sweep-line closest pair (used above the pairwise limit) and its
    /// parallel strips (used for swarms) are the pairwise search's answer, distance and pair, on random clouds with
    /// duplicated points (ties), points on one vertical line (every x
    /// equal) and absent agents.
    #[test]
    fn sweep_closest_pair_is_the_pairwise_one(
        pts in proptest::collection::vec((-5i32..5, -5i32..5, 0.0f64..1.0), 2..200),
        scale in prop_oneof![Just(1.0), Just(1e-3), Just(0.37)],
        line in any::<bool>(),
        absent in proptest::collection::vec(any::<bool>(), 200),
    ) {
        use formctl_sim::engine::metrics::{
            closest_active_pair_pairwise, closest_active_pair_strips, closest_active_pair_sweep,
            closest_active_pair_window,
        };
        // Coarse integer coordinates make exact ties common; the jitter
        // (scaled) makes near-ties.
        let pos = |i: usize| {
            let (a, b, j) = pts[i];
            let x = if line { 0.5 } else { a as f64 + j * scale };
            Vec2::new(x, b as f64 * 0.5 + j * scale * 0.25)
        };
        let active = |i: usize| !absent[i] || i < 2;
        let n = pts.len();
        let pairwise = closest_active_pair_pairwise(n, pos, active);
        prop_assert_eq!(closest_active_pair_sweep(n, pos, active), pairwise);
        prop_assert_eq!(closest_active_pair_window(n, pos, active), pairwise);
        // The parallel strips, with strips small enough that the closest
        // pair often crosses a cut (and, on the vertical line, with bands
        // larger than the swarm).
        for strip in [2, 3, 8, 17] {
            prop_assert_eq!(
                closest_active_pair_strips(n, pos, active, strip),
                pairwise,
                "strip {}",
                strip
            );
        }
    }
}

/// From 512 points the sweeps sort by `x` in buckets: on clouds of 600 to
/// 3000 points (many exact ties on a coarse grid), crowded in one bucket
/// but for a few far points, spread so wide that `x_max - x_min`
/// overflows, on one vertical line, and with the closest pair astride a
/// cut between buckets, every search is still the pairwise one.
#[test]
fn bucketed_sweeps_find_the_pairwise_closest_pair() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
    for case in 0..12 {
        let n = rng.random_range(600..3000);
        let grid = rng.random_range(8..60) as f64;
        let mut pts: Vec<Vec2> = (0..n)
            .map(|_| {
                let x = (rng.random::<f64>() * grid).floor() * 0.25;
                let y = (rng.random::<f64>() * grid).floor() * 0.25;
                Vec2::new(x, y)
            })
            .collect();
        match case % 4 {
            // A few points far away: the rest crowd the first bucket.
            1 => {
                pts[0].x = 1e6;
                pts[1].x = -3e5;
            }
            // x_max - x_min overflows.
            2 => {
                pts[0].x = f64::MAX;
                pts[1].x = -f64::MAX;
            }
            // One vertical line.
            3 => pts.iter_mut().for_each(|p| p.x = 0.5),
            _ => {}
        }
        // Jitter half of them, so that near-ties sit beside exact ones.
        for p in pts.iter_mut().step_by(2) {
            p.y += rng.random::<f64>() * 1e-3;
        }
        check(&pts, |i| i % 7 != 3, case);
    }
    // No ties: a cloud, one pair closer than any other planted astride a
    // cut between buckets (the sort puts `m` points in `m / 256` buckets
    // of equal width in x, cut at x_min + k (x_max - x_min) / (m / 256)):
    // the sweep must compare across the cut.
    for case in 0..6 {
        let n = rng.random_range(1500..3000);
        let mut pts: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.random::<f64>() * 10.0, rng.random::<f64>() * 10.0))
            .collect();
        pts[0].x = 0.0;
        pts[1].x = 10.0;
        let buckets = n / 256;
        let cut = 10.0 * rng.random_range(1..buckets) as f64 / buckets as f64;
        let y = rng.random::<f64>() * 10.0;
        pts[2] = Vec2::new(cut - 1e-7, y);
        pts[3] = Vec2::new(cut + 1e-7, y);
        let best = check(&pts, |_| true, 100 + case);
        assert_eq!((best.1, best.2), (2, 3), "case {case}");
    }
}

/// From 16 384 points the parallel sort counts and scatters its buckets in
/// chunks of agents (jobs of a team, or rayon's): on swarms of 40 000 on a
/// coarse grid (exact ties everywhere), with absent agents, points that are
/// not finite and a planted closest pair astride a chunk boundary, the
/// strips on a team of three threads and on rayon's pool find what the
/// serial sweep (its own serial scatter) finds.
#[test]
fn chunked_scatter_finds_the_serial_sweeps_pair() {
    use formctl_sim::engine::metrics::{closest_active_pair_strips, closest_active_pair_sweep};
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(43);
    for case in 0..3 {
        let n = 40_000 + case * 777;
        let grid = [400.0, 3000.0, 1e6][case];
        let mut pts: Vec<Vec2> = (0..n)
            .map(|_| {
                let x = (rng.random::<f64>() * grid).floor() * 0.01;
                let y = (rng.random::<f64>() * grid).floor() * 0.01;
                Vec2::new(x, y)
            })
            .collect();
        pts[5] = Vec2::new(f64::NAN, 0.0);
        pts[9] = Vec2::new(f64::INFINITY, 1.0);
        if case == 2 {
            // No ties on the finest grid: one pair closer than the rest,
            // its agents in different chunks of 8192.
            pts[8191] = Vec2::new(1.234_567, 2.0);
            pts[8192] = Vec2::new(1.234_567 + 1e-9, 2.0);
        }
        let pos = |i: usize| pts[i];
        let active = |i: usize| i % 11 != 4;
        let serial = closest_active_pair_sweep(n, pos, active);
        for strip in [1000, 8192] {
            let on_team = formctl_sim::engine::team::scope_with(3, || {
                closest_active_pair_strips(n, pos, active, strip)
            });
            assert_eq!(on_team, serial, "case {case}, strip {strip}, team");
            let on_pool = closest_active_pair_strips(n, pos, active, strip);
            assert_eq!(on_pool, serial, "case {case}, strip {strip}, rayon");
        }
        if case == 2 {
            assert_eq!(serial.map(|p| (p.1, p.2)), Some((8191, 8192)));
        }
    }
}

/// Every sweep against the pairwise search on `pts`; the pairwise answer.
fn check(
    pts: &[Vec2],
    active: impl Fn(usize) -> bool + Copy + Sync,
    case: usize,
) -> (f64, usize, usize) {
    use formctl_sim::engine::metrics::{
        closest_active_pair_pairwise, closest_active_pair_strips, closest_active_pair_sweep,
        closest_active_pair_window,
    };
    let n = pts.len();
    let pos = |i: usize| pts[i];
    let pairwise = closest_active_pair_pairwise(n, pos, active);
    let sweep = closest_active_pair_sweep(n, pos, active);
    assert_eq!(sweep, pairwise, "case {case}");
    let window = closest_active_pair_window(n, pos, active);
    assert_eq!(window, pairwise, "case {case}");
    for strip in [5, 64, 700] {
        let strips = closest_active_pair_strips(n, pos, active, strip);
        assert_eq!(strips, pairwise, "case {case}, strip {strip}");
        // On a team of three threads (the sort's buckets and the strips as
        // its jobs).
        let on_team = formctl_sim::engine::team::scope_with(3, || {
            closest_active_pair_strips(n, pos, active, strip)
        });
        assert_eq!(on_team, pairwise, "case {case}, strip {strip}, team");
    }
    pairwise.expect("two agents at least")
}

/// Two pairs at exactly the same distance side by side in x: the one
/// with the smaller agents comes second in the sweep, and is found only
/// if the sweep's reach is not below the best distance (it is widened by
/// a relative 1e-9 for this; a reach narrowed by as much skipped it).
#[test]
fn a_tie_at_exactly_the_best_distance_is_not_pruned() {
    use formctl_sim::engine::metrics::{
        closest_active_pair_pairwise, closest_active_pair_strips, closest_active_pair_sweep,
        closest_active_pair_window,
    };
    let pts = [
        Vec2::new(5.0, 0.0),
        Vec2::new(6.0, 0.0),
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(3.0, 7.0),
    ];
    let pos = |i: usize| pts[i];
    let all = |_| true;
    let want = Some((1.0, 0, 1));
    assert_eq!(closest_active_pair_pairwise(5, pos, all), want);
    assert_eq!(closest_active_pair_sweep(5, pos, all), want);
    assert_eq!(closest_active_pair_window(5, pos, all), want);
    assert_eq!(closest_active_pair_strips(5, pos, all, 2), want);
}

/// A random square start is drawn over its side `2 half_width`: the largest
/// half width whose side is a number works (positions finite, inside the
/// square), one whose side overflows is refused naming the key, and the
/// message shows the value in exponent form (the fuzzer's 1e308 panicked).
#[test]
fn a_square_start_too_wide_to_draw_is_refused() {
    use formctl_sim::initial::{InitialSpec, Region, initial_positions};
    let spec = |half_width| InitialSpec::Random {
        region: Region::Square { half_width },
        seed: 3,
        stream: 0,
    };
    let widest = f64::MAX / 2.0;
    let p = initial_positions(&spec(widest), 50, Vec2::ZERO).unwrap();
    assert!(
        p.iter()
            .all(|q| q.is_finite() && q.x.abs() <= widest && q.y.abs() <= widest)
    );
    let err = initial_positions(&spec(1e308), 50, Vec2::ZERO).unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidValue { field, .. } if field == "initial.random.half_width"),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains("= 1e308 is invalid"), "{msg}");
    assert!(msg.contains(&format!("{widest:e}")), "{msg}");
    // Ordinary values keep their plain form, tiny ones the exponent form.
    let plain = initial_positions(&spec(-2.5), 5, Vec2::ZERO).unwrap_err();
    assert!(plain.to_string().contains("= -2.5 is invalid"), "{plain}");
    let tiny = initial_positions(&spec(-1e-9), 5, Vec2::ZERO).unwrap_err();
    assert!(tiny.to_string().contains("= -1e-9 is invalid"), "{tiny}");
    let zero = initial_positions(&spec(0.0), 5, Vec2::ZERO).unwrap_err();
    assert!(zero.to_string().contains("= 0 is invalid"), "{zero}");
}

/// The metrics of one recorded state against their definitions, computed
/// here a second way: radii `|p_i - p_0|` by `hypot` for a target off the
/// origin, radial errors `rho_i - R_i`, the spacing error of each mode
/// (`alphahat - d`; `alphahat` reduced to `[0, 2pi)` by `rem_euclid`,
/// minus `d`; `alphahat - d` reduced to `[-pi, pi)`), an absent agent's
/// radius and errors (and its edges') NaN and passed over by the maxima;
/// on the small path and the chunked one (from `STRIPS_FROM` agents) alike.
#[test]
fn a_records_metrics_match_their_definitions() {
    use formctl_core::AngleError;
    use formctl_sim::engine::StateView;
    use formctl_sim::engine::metrics::{MetricsTracker, STRIPS_FROM};
    use rand::{RngExt, SeedableRng};
    use std::f64::consts::PI;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for n in [7, 40, STRIPS_FROM + 5] {
        let radii: Vec<f64> = (0..n).map(|_| rng.random_range(1.0..3.0)).collect();
        let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TWO_PI)).collect();
        angles.sort_by(f64::total_cmp);
        let problem = Problem::new(
            Gains::paper(),
            Topology::preset(TopologyPreset::Ring, n).unwrap(),
            &FormationSpec::Polar {
                radii: radii.clone(),
                angles,
            },
        )
        .unwrap();
        let d = problem.formation().spacing().to_vec();
        let edges = problem.topology().edges().to_vec();
        let xs: Vec<f64> = (0..n).map(|_| rng.random_range(-9.0..9.0)).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.random_range(-9.0..9.0)).collect();
        let alphahat: Vec<f64> = (0..n).map(|_| rng.random_range(-7.0..13.0)).collect();
        let target = Vec2::new(3.5, -2.25);
        let present: Vec<bool> = (0..n).map(|i| i % 5 != 2).collect();
        for (mode, name) in AngleError::ALL {
            for absent in [false, true] {
                let view = StateView {
                    t: 1.5,
                    target,
                    xs: &xs,
                    ys: &ys,
                    alphahat: &alphahat,
                    problem: &problem,
                    angle_error: mode,
                    active: absent.then_some(&present[..]),
                    robot: None,
                };
                let mut tracker = MetricsTracker::new(1e-3);
                tracker.update(&view);
                let m = tracker.finish();
                let here = |i: usize| !absent || present[i];
                let mut radial_max = 0.0f64;
                for i in 0..n {
                    if !here(i) {
                        assert!(m.final_radius[i].is_nan() && m.final_radial_error[i].is_nan());
                        continue;
                    }
                    let rho = (xs[i] - target.x).hypot(ys[i] - target.y);
                    assert!((m.final_radius[i] - rho).abs() <= 1e-15 * rho, "n {n}: {i}");
                    let err = rho - radii[i];
                    assert!((m.final_radial_error[i] - err).abs() <= 1e-14, "n {n}: {i}");
                    radial_max = radial_max.max(err.abs());
                }
                assert!((m.radial_error_max - radial_max).abs() <= 1e-14, "n {n}");
                let mut spacing_max = 0.0f64;
                for (k, e) in edges.iter().enumerate() {
                    if !(here(e.i) && here(e.j)) {
                        assert!(m.final_spacing_error[k].is_nan(), "n {n}, {name}: {k}");
                        continue;
                    }
                    let want = match mode {
                        AngleError::Continuous => alphahat[k] - d[k],
                        AngleError::Wrapped => alphahat[k].rem_euclid(TWO_PI) - d[k],
                        AngleError::Shortest => (alphahat[k] - d[k] + PI).rem_euclid(TWO_PI) - PI,
                    };
                    let got = m.final_spacing_error[k];
                    assert!(
                        (got - want).abs() <= 1e-12,
                        "n {n}, {name}: {k}: {got} vs {want}"
                    );
                    spacing_max = spacing_max.max(want.abs());
                }
                assert!(
                    (m.spacing_error_max - spacing_max).abs() <= 1e-12,
                    "n {n}, {name}"
                );
                assert_eq!(m.records, 1);
                assert_eq!(m.final_t, 1.5);
            }
        }
    }
}
