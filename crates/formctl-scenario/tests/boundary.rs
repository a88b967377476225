//! `check`'s true stability boundaries on every shipped scenario are the
//! reference implementation's (`formctl_sim::analysis::reference`) to
//! 1e-6 relative: the paper's hold map's, and the scenario's own law's
//! (compensated hold, delay) where it has one.

use formctl_scenario::check::check_scenario;
use formctl_scenario::scenario::load_scenario;
use formctl_sim::analysis::reference;
use std::path::Path;

fn close(fast: Option<f64>, slow: Option<f64>, what: &str) {
    match (fast, slow) {
        (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-6 * b, "{what}: {a} vs reference {b}"),
        _ => assert_eq!(fast, slow, "{what}"),
    }
}

#[test]
fn every_shipped_scenarios_boundary_is_the_references() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    let mut variants = 0;
    for path in &names {
        let what = path.file_name().unwrap().to_string_lossy().into_owned();
        let s = load_scenario(path).unwrap_or_else(|e| panic!("{what}: {e}"));
        let report = check_scenario(&s, false);
        let p = s.problem();
        close(
            report.stability_boundary,
            reference::stability_boundary(p),
            &what,
        );
        let v = s.variants();
        if s.period().is_some() && (v.law.compensate_hold || v.sampling.delay > 0.0) {
            variants += 1;
            let slow = reference::stability_boundary_with(p, &v.law, v.sampling.delay);
            close(
                report.variant_boundary.map(|(_, h)| h),
                slow,
                &format!("{what}, its own law"),
            );
        }
    }
    assert!(variants >= 2, "the compensated and the delayed scenarios");
}

/// At swarm sizes `check` computes what it can afford and says plainly why
/// it skips the rest and about how long it would take.
#[test]
fn check_computes_h_star_at_1000_agents_with_equal_radii_and_explains_a_skip() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-sampled.toml"),
    )
    .unwrap();
    let polygon = |n: usize| {
        vec![
            "formation.preset=polygon".to_string(),
            format!("formation.count={n}"),
            "formation.radius=5".to_string(),
        ]
    };
    let report = formctl_scenario::check::check_text(&text, &polygon(1000), false);
    let h = report
        .stability_boundary
        .expect("1000 equal radii are affordable");
    assert!(report.boundary_skipped.is_none());
    // The same h* as at 7 agents' size class: the ring's radial flip.
    assert!(h > 0.0 && h < 1.0 / (0.5 * 1.1), "{h}");
    let report = formctl_scenario::check::check_text(&text, &polygon(3000), false);
    assert!(report.stability_boundary.is_none());
    let why = report.boundary_skipped.unwrap();
    assert!(
        why.contains("3000 agents") && why.contains("size 3000"),
        "{why}"
    );
    // Unequal radii: dense problems of size 2N - 1 at every period.
    let n = 400;
    let radii: Vec<String> = (0..n)
        .map(|k| format!("{}", 4.0 + (k % 7) as f64 * 0.25))
        .collect();
    let angles: Vec<String> = (0..n).map(|k| format!("{}", k as f64 * 0.0157)).collect();
    let sets = vec![
        format!("formation.radii=[{}]", radii.join(",")),
        format!("formation.angles=[{}]", angles.join(",")),
    ];
    let report = formctl_scenario::check::check_text(&text, &sets, false);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(report.stability_boundary.is_none());
    let why = report.boundary_skipped.clone().unwrap();
    assert!(
        why.contains("size 799") && why.contains("not all equal") && why.contains(" s on"),
        "{why}"
    );
    assert!(report.to_text().contains(&why));
}
