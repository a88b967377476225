//! The numbers README.md and `formctl reproduce` announce for the paper's
//! scenario, each recomputed by a route that does not go through the code
//! that produced it:
//!
//! * Theorem 2's `h_max = 0.0379`: the bound's formula written out from the
//!   Big Dipper's points, not from `TheoremBounds`.
//! * The true boundary `h* = 0.1447`, "3.8 times `h_max`": bisection on
//!   *simulations* of the sampled loop that settle or do not (no
//!   eigenvalue, no linearisation).
//! * The sampled loop's offset `2.185e-2`: the hold map's closed form, and
//!   a long static-target simulation settling on it.
//!
//! The CLI's `claims` tests compare these with the `summary.md` of a real
//! `reproduce` run.

use formctl_core::{Gains, TWO_PI, Vec2, wrap_to_two_pi};
use formctl_sim::engine::StateView;
use formctl_sim::{Mode, Problem, Simulation, SimulationConfig, Target, analysis, paper, presets};
use std::ops::ControlFlow;

/// The Big Dipper's desired radii, from its points.
fn dipper_radii() -> Vec<f64> {
    presets::big_dipper().iter().map(|q| q.norm()).collect()
}

/// Theorem 2 written out for the paper's ring (every agent measures one
/// neighbour with weight 1, so `d_max = 1` and `M = c + |mu|`):
/// `min(1 / (2 gamma lambda R^2 M), 1 / (lambda mu^2 d_max))`.
fn theorem_2_h_max(g: &Gains) -> f64 {
    let r = dipper_radii().into_iter().fold(0.0, f64::max);
    let m = g.c() + g.mu().abs();
    (1.0 / (2.0 * g.gamma() * g.lambda() * r * r * m)).min(1.0 / (g.lambda() * g.mu() * g.mu()))
}

/// `rho*^2 = R^2 + (1 - sqrt(1 - b^2)) / kappa`, `b = h lambda mu c`,
/// `kappa = h lambda gamma c`.
fn rho_star(g: &Gains, h: f64, r: f64) -> f64 {
    let b = h * g.lambda() * g.mu() * g.c();
    let kappa = h * g.lambda() * g.gamma() * g.c();
    (r * r + (1.0 - (1.0 - b * b).sqrt()) / kappa).sqrt()
}

#[test]
fn theorem_2_gives_the_papers_h_max() {
    let g = Gains::paper();
    let h_max = theorem_2_h_max(&g);
    assert_eq!(format!("{h_max:.4}"), "0.0379", "h_max = {h_max}");
    let b = paper::problem().bounds();
    assert!((b.h_max - h_max).abs() < 1e-15, "{} vs {h_max}", b.h_max);
}

/// The deviation of a state from the relative equilibrium at `radii`
/// (every spacing at its `d_ij`): the largest of `|rho_i - rho*_i|` and
/// `|alphahat_ij - d_ij|`. Rotation-invariant, as the equilibrium turns.
fn deviation(s: &StateView<'_>, radii: &[f64]) -> f64 {
    let radial = (0..radii.len())
        .map(|i| (s.radius(i) - radii[i]).abs())
        .fold(0.0, f64::max);
    let spacing = (0..s.alphahat.len())
        .map(|k| s.spacing_error(k).abs())
        .fold(0.0, f64::max);
    radial.max(spacing)
}

/// Whether the sampled loop at period `h`, static target, started `1e-6`
/// off the relative equilibrium (radii from the closed form, angles the
/// formation's), comes back towards it: the largest deviation over the last
/// quarter of `samples` holds is below that over the quarter before.
fn settles(problem: &Problem, h: f64, samples: u64) -> bool {
    let g = *problem.gains();
    let radii: Vec<f64> = problem
        .formation()
        .radii()
        .iter()
        .map(|&r| rho_star(&g, h, r))
        .collect();
    let angles = problem.formation().angles();
    let start: Vec<Vec2> = (0..problem.agents())
        .map(|i| {
            // A different small push for every agent, radially and around.
            let k = i as f64 + 1.0;
            let r = radii[i] * (1.0 + 1e-6 * (0.7 * k).sin());
            let a = angles[i] + 1e-6 * (1.3 * k).cos();
            Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    let cfg = SimulationConfig::new(Mode::Sampled { period: h }, samples as f64 * h, h).unwrap();
    let sim = Simulation::new(problem.clone(), Target::fixed(Vec2::ZERO), start, cfg).unwrap();
    let (mut third, mut fourth, mut k) = (0.0f64, 0.0f64, 0u64);
    let mut watch = |s: &StateView<'_>| {
        let d = deviation(s, &radii);
        if 4 * k >= 3 * samples {
            fourth = fourth.max(d);
        } else if 2 * k >= samples {
            third = third.max(d);
        }
        k += 1;
        ControlFlow::Continue(())
    };
    let report = sim.run(&mut watch).unwrap();
    // Settled to round-off (the deviation started at 1e-6), or still
    // shrinking.
    report.divergence.is_none() && (fourth < 1e-12 || fourth < third)
}

/// Bisection on simulations: `h*` lies between a period whose loop settles
/// and one whose loop does not, `2e-5` apart, and that bracket rounds to the
/// README's `0.1447`; it contains the eigenvalue analysis' boundary; and
/// `h* / h_max` rounds to 3.8.
#[test]
fn the_true_boundary_is_0_1447_by_simulation() {
    let p = paper::problem();
    let samples = 8000;
    let (mut lo, mut hi) = (0.1, 0.2);
    assert!(settles(&p, lo, samples), "the paper's h = 0.1 must settle");
    assert!(!settles(&p, hi, samples), "h = 0.2 must not settle");
    while hi - lo > 2e-5 {
        let mid = 0.5 * (lo + hi);
        if settles(&p, mid, samples) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert_eq!(format!("{lo:.4}"), "0.1447", "bracket [{lo}, {hi}]");
    assert_eq!(format!("{hi:.4}"), "0.1447", "bracket [{lo}, {hi}]");
    let h_star = analysis::stability_boundary(&p).unwrap();
    assert!(
        lo - 1e-5 <= h_star && h_star <= hi + 1e-5,
        "eigenvalues put h* at {h_star}, simulations in [{lo}, {hi}]"
    );
    let h_max = theorem_2_h_max(p.gains());
    assert_eq!(format!("{:.1}", lo / h_max), "3.8");
    assert_eq!(format!("{:.1}", hi / h_max), "3.8");
}

/// The sampled loop's largest offset `rho*_i - R_i` at `h = 0.1` is
/// `2.185e-2`, at the agent nearest the target (`sqrt(R^2 + L) - R`
/// decreases with `R`), and a long static-target run settles on it.
#[test]
fn the_sampled_offset_is_2_185e_2() {
    let g = Gains::paper();
    let h = paper::PERIOD;
    let radii = dipper_radii();
    let offsets: Vec<f64> = radii.iter().map(|&r| rho_star(&g, h, r) - r).collect();
    let (k, largest) = offsets
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (k, &o)| if o > b.1 { (k, o) } else { b });
    assert_eq!(format!("{largest:.3e}"), "2.185e-2");
    let nearest = (0..7)
        .min_by(|&a, &b| radii[a].total_cmp(&radii[b]))
        .unwrap();
    assert_eq!(k, nearest, "the largest offset is the nearest agent's");
    // The analysis says the same.
    let eq = analysis::sampled_equilibrium(&paper::problem(), h).unwrap();
    for (a, b) in eq.radial_offset.iter().zip(&offsets) {
        assert!((a - b).abs() < 1e-14, "{a} vs {b}");
    }
    // And the simulated loop, static target, from the shipped start,
    // settles there (as reproduce's summary reports).
    let cfg = SimulationConfig::new(Mode::Sampled { period: h }, 300.0, 300.0).unwrap();
    let sim = Simulation::new(
        paper::problem(),
        Target::fixed(Vec2::ZERO),
        paper::initial(paper::SEED),
        cfg,
    )
    .unwrap();
    let mut last = Vec::new();
    let mut grab = |s: &StateView<'_>| {
        last = (0..7).map(|i| s.radius(i)).collect();
        ControlFlow::Continue(())
    };
    sim.run(&mut grab).unwrap();
    for i in 0..7 {
        let off = last[i] - radii[i];
        assert!(
            (off - offsets[i]).abs() < 1e-12,
            "agent {}: settled offset {off}, closed form {}",
            i + 1,
            offsets[i]
        );
    }
}

/// The shipped start (seed 7) is one of those with the right winding: its
/// ring sum of `alphahat(0)` is as many turns as the Big Dipper's `d_ij`
/// (four: the figure is not convex around the target).
#[test]
fn the_shipped_start_can_reach_the_big_dipper() {
    let p = paper::problem();
    let angle = |q: Vec2| q.y.atan2(q.x);
    let turns = |a: &[f64]| {
        (0..7)
            .map(|i| wrap_to_two_pi(a[(i + 1) % 7] - a[i]))
            .sum::<f64>()
            / TWO_PI
    };
    let start: Vec<f64> = paper::initial(paper::SEED).into_iter().map(angle).collect();
    let desired: Vec<f64> = presets::big_dipper().into_iter().map(angle).collect();
    let (s, d) = (turns(&start), turns(&desired));
    assert!((d - 4.0).abs() < 1e-9, "{d}");
    assert!((s - d).abs() < 1e-9, "start {s} turns, Big Dipper {d}");
    assert!(analysis::winding(&p, &paper::initial(paper::SEED), Vec2::ZERO, 1).consistent);
}

/// The hold map has its relative equilibrium exactly where `|b| = |h lambda
/// mu c| < 1` (and `h > 0`): just inside, the closed form; at and beyond
/// the edge, and for a period that is not positive, none (not a NaN
/// radius).
#[test]
fn the_sampled_equilibrium_exists_only_for_b_below_one() {
    use formctl_sim::analysis::sampled_equilibrium;
    let p = formctl_sim::paper::problem();
    let g = p.gains();
    let h_edge = 1.0 / (g.lambda() * g.mu().abs() * g.c());
    let inside = sampled_equilibrium(&p, h_edge * 0.999).expect("|b| = 0.999");
    let radii = dipper_radii();
    for (r, &big_r) in inside.radii.iter().zip(&radii) {
        assert!(
            (r - rho_star(g, h_edge * 0.999, big_r)).abs() < 1e-12,
            "{r} vs the closed form"
        );
    }
    // Each hold turns by atan2(b, sqrt(1 - b^2)) (the relative equilibrium's
    // rotation), i.e. that over h per second.
    for h in [0.1, h_edge * 0.5, h_edge * 0.999] {
        let e = sampled_equilibrium(&p, h).unwrap();
        let b = h * g.lambda() * g.mu() * g.c();
        let turn = b.atan2((1.0 - b * b).sqrt());
        assert!((e.angle_per_sample - turn).abs() < 1e-12, "h = {h}");
        assert!((e.rotation_rate - turn / h).abs() < 1e-12, "h = {h}");
    }
    for h in [h_edge, h_edge * 1.5, 0.0, -0.1] {
        assert!(sampled_equilibrium(&p, h).is_none(), "h = {h}");
    }
}
