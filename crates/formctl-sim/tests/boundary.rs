//! The fast stability boundary (closed-form Jacobian, structured spectra,
//! adaptive scan) against the reference implementation it replaced, and
//! beyond the reference's reach against the reference's own spectral
//! radius on either side of the `h*` found.

use formctl_core::{Gains, TWO_PI};
use formctl_sim::analysis::{self, reference};
use formctl_sim::variants::LawVariant;
use formctl_sim::{FormationSpec, Problem, Topology, TopologyPreset, paper, presets};
use rand::{RngExt, SeedableRng};

/// A random admissible formation: radii in `[1, 3]`, absolute angles
/// uniform (so every graph's spacings are consistent), seeded.
fn random_problem(preset: TopologyPreset, n: usize, seed: u64, gains: Gains) -> Problem {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let radii = (0..n).map(|_| 1.0 + 2.0 * rng.random::<f64>()).collect();
    let angles = (0..n).map(|_| TWO_PI * rng.random::<f64>()).collect();
    let topology = Topology::preset(preset, n).unwrap();
    Problem::new(gains, topology, &FormationSpec::Polar { radii, angles }).unwrap()
}

/// The polygon of `n` agents at radius 5 (`formation.preset = "polygon"`).
fn polygon(preset: TopologyPreset, n: usize, gains: Gains) -> Problem {
    let topology = Topology::preset(preset, n).unwrap();
    let points = presets::polygon(n, 5.0).unwrap();
    Problem::new(gains, topology, &FormationSpec::Points(points)).unwrap()
}

fn close(fast: Option<f64>, slow: Option<f64>, what: &str) {
    match (fast, slow) {
        (Some(a), Some(b)) => assert!(
            (a - b).abs() <= 1e-6 * b,
            "{what}: fast {a} vs reference {b} ({:.2e} relative)",
            (a - b) / b
        ),
        _ => assert_eq!(fast, slow, "{what}"),
    }
}

fn both(p: &Problem, variant: &LawVariant, delay: f64, what: &str) {
    close(
        analysis::stability_boundary_with(p, variant, delay),
        reference::stability_boundary_with(p, variant, delay),
        what,
    );
}

fn both_shapes(preset: TopologyPreset, n: usize, seed: u64, g: Gains) {
    let what = format!("{preset:?}, {n} agents, seed {seed}");
    let plain = LawVariant::default();
    both(&random_problem(preset, n, seed, g), &plain, 0.0, &what);
    both(
        &polygon(preset, n, g),
        &plain,
        0.0,
        &format!("polygon {what}"),
    );
}

/// Random formations on every graph, and the polygons (the structured
/// path), at 20 agents, with three sets of gains.
#[test]
fn the_boundary_is_the_references_at_20_agents_on_every_graph() {
    let gains = [
        Gains::paper(),
        Gains::new(0.8, 2.0, 0.3, 0.7).unwrap(),
        Gains::new(0.5, 1.0, -0.2, 1.1).unwrap(),
    ];
    for (k, preset) in [
        TopologyPreset::Ring,
        TopologyPreset::Chain,
        TopologyPreset::Star,
        TopologyPreset::Complete,
    ]
    .into_iter()
    .enumerate()
    {
        both_shapes(preset, 20, 1 + k as u64, gains[k % gains.len()]);
    }
}

/// Larger ones, sparingly: the reference takes seconds at 40 agents and
/// about half a minute at 60 (it grows as `N^3`).
#[test]
fn the_boundary_is_the_references_at_40_agents() {
    both_shapes(TopologyPreset::Ring, 40, 11, Gains::paper());
    both_shapes(
        TopologyPreset::Complete,
        40,
        12,
        Gains::new(0.8, 2.0, 0.3, 0.7).unwrap(),
    );
}

#[test]
fn the_boundary_is_the_references_at_60_agents() {
    let p = random_problem(TopologyPreset::Star, 60, 13, Gains::paper());
    both(&p, &LawVariant::default(), 0.0, "star, 60 agents");
}

/// The compensated hold and a delay: the same machinery, the same `h*`.
#[test]
fn the_variant_boundaries_are_the_references() {
    let compensated = LawVariant {
        compensate_hold: true,
        ..LawVariant::default()
    };
    let p = paper::problem();
    let h_star = analysis::stability_boundary(&p).unwrap();
    both(&p, &compensated, 0.0, "paper, compensated");
    for delay in [0.1 * h_star, 0.25 * h_star, 0.6 * h_star] {
        both(
            &p,
            &LawVariant::default(),
            delay,
            &format!("paper, delay {delay}"),
        );
        both(
            &p,
            &compensated,
            delay,
            &format!("paper, compensated, delay {delay}"),
        );
    }
    let q = random_problem(TopologyPreset::Ring, 20, 5, Gains::paper());
    both(&q, &compensated, 0.0, "ring 20, compensated");
    both(&q, &LawVariant::default(), 0.03, "ring 20, delay 0.03");
    let r = polygon(TopologyPreset::Chain, 12, Gains::paper());
    both(
        &r,
        &compensated,
        0.02,
        "chain polygon 12, compensated, delay 0.02",
    );
}

/// Single periods: the fast spectral radius is the reference's (whose
/// Jacobian is by central differences, accurate to about 1e-9).
#[test]
fn single_periods_have_the_references_spectral_radius() {
    let p = random_problem(TopologyPreset::Complete, 9, 3, Gains::paper());
    let q = polygon(TopologyPreset::Ring, 9, Gains::paper());
    for problem in [&p, &q, &paper::problem()] {
        for h in [0.001, 0.05, 0.12, 0.15, 0.3, 1.0] {
            let fast = analysis::hold_map_stability(problem, h);
            let slow = reference::hold_map_stability(problem, h);
            match (fast, slow) {
                (Some(a), Some(b)) => {
                    assert!(
                        (a.spectral_radius - b.spectral_radius).abs() < 1e-7,
                        "{h}: {a:?} {b:?}"
                    );
                    assert_eq!(a.stable, b.stable, "h = {h}");
                }
                (a, b) => assert_eq!(a, b, "h = {h}"),
            }
            let delayed = |f: fn(&Problem, f64, &LawVariant, f64) -> _| {
                f(problem, h, &LawVariant::default(), 0.3 * h)
            };
            let (a, b): (Option<analysis::HoldMapStability>, _) = (
                delayed(analysis::delayed_hold_map_stability),
                delayed(reference::delayed_hold_map_stability),
            );
            match (a, b) {
                (Some(a), Some(b)) => {
                    assert!(
                        (a.spectral_radius - b.spectral_radius).abs() < 1e-6,
                        "delayed {h}: {a:?} {b:?}"
                    )
                }
                (a, b) => assert_eq!(a.is_some(), b.is_some(), "delayed h = {h}"),
            }
        }
    }
}

/// Beyond the reference's few minutes: at 200 agents the reference's own
/// spectral radius (central differences, Schur) is below 1 just under the
/// fast `h*` and above 1 just over it.
#[test]
fn at_200_agents_the_references_spectral_radius_crosses_1_at_h_star() {
    for p in [
        random_problem(TopologyPreset::Chain, 200, 7, Gains::paper()),
        polygon(TopologyPreset::Ring, 200, Gains::paper()),
    ] {
        let h = analysis::stability_boundary(&p).unwrap();
        let below = reference::hold_map_stability(&p, h * (1.0 - 1e-6)).unwrap();
        let above = reference::hold_map_stability(&p, h * (1.0 + 1e-6)).unwrap();
        assert!(
            below.stable && !above.stable,
            "h* = {h}: {below:?} {above:?}"
        );
    }
}
