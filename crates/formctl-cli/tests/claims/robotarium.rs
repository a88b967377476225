//! The README's "On the Robotarium": the table's runs, the barrier's cost,
//! the walls and the study of 20 starts.

use super::*;

/// The shipped Robotarium file run with `sets`, recording every step (so
/// that every measure of the section is taken at every step); no
/// divergence.
pub(super) fn robotarium_run(sets: &[String]) -> (Scenario, formctl_sim::RunReport) {
    use formctl_sim::engine::NoObserver;
    let mut sets = sets.to_vec();
    sets.push("simulation.output_interval=0.033".into());
    let s = load_scenario_with_overrides(&shipped("robotarium"), &sets).unwrap();
    let r = formctl_io::runner::simulation(&s)
        .unwrap()
        .run(&mut NoObserver)
        .unwrap();
    assert!(r.divergence.is_none(), "{sets:?}");
    (s, r)
}

/// The numbers of the README table row that starts with `| {first} |`,
/// its first cell left out (the barrier's name has numbers of its own).
fn table_row(first: &str) -> Vec<Token> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("README has no table row {first:?}"));
    let cells: Vec<&str> = line.split('|').collect();
    numbers(&cells[2..].join("|"))
}

/// One row of the Robotarium table against its run: the verdict's counts,
/// the convergence time or the error left, and the closest controlled
/// points over every step with their agents and time.
fn check_robotarium_row(first: &str, r: &formctl_sim::RunReport) {
    let v = r.robot.as_ref().unwrap().testbed.unwrap();
    assert_eq!(v.verdict().name(), "accepted", "{first}");
    let row = table_row(first);
    let (counts, rest) = row.split_at(3);
    for (t, n) in counts.iter().zip([v.too_close, v.outside, v.actuator]) {
        same(*t, n as f64, &format!("{first}: a count"));
    }
    let rest = match r.metrics.convergence_time {
        Some(t) => {
            same(rest[0], t, &format!("{first}: convergence"));
            &rest[1..]
        }
        None => {
            // "not below 1e-3: 1.465e-3 rad left" or "never: 4.832 rad left".
            let left = rest.iter().position(|t| t.value != 1e-3).unwrap();
            same(
                rest[left],
                r.metrics.spacing_error_max,
                &format!("{first}: error left"),
            );
            &rest[left + 1..]
        }
    };
    let p = r.metrics.min_pair_distance.unwrap();
    same(rest[0], p.value, &format!("{first}: closest points"));
    same(rest[1], p.agents.0 as f64, &format!("{first}: first agent"));
    same(
        rest[2],
        p.agents.1 as f64,
        &format!("{first}: second agent"),
    );
    same(rest[3], p.t, &format!("{first}: when"));
    if let Some(f) = r.safety {
        // The barrier's own closest (control steps and records) is the
        // same measure here: every step is recorded.
        assert_eq!(f.min_distance, p.value, "{first}");
    }
}

/// "On the Robotarium", recomputed: the table's five runs, each column at
/// every step (verdict and counts, convergence time or the spacing error
/// left, the closest controlled points with their agents and time), the
/// barrier's cost for both profiles, the walls' part in the Robotarium
/// gain's failure, the study of 20 starts (and `check`'s verdict on the
/// refused ones), and the polygon chain kept apart but not formed.
#[test]
fn readme_on_the_robotarium_numbers_are_the_measured_ones() {
    let text = readme();
    let sets = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let verdict = |r: &formctl_sim::RunReport| {
        let v = r.robot.as_ref().unwrap().testbed.unwrap();
        (v.verdict().name(), v.too_close, v.outside, v.actuator)
    };
    // The table.
    let (_, none) = robotarium_run(&sets(&["safety.barrier=none"]));
    check_robotarium_row("none", &none);
    let (_, shipped_run) = robotarium_run(&[]);
    check_robotarium_row(
        "centralized, `barrier_gain` 300 (shipped; radius 0.185)",
        &shipped_run,
    );
    let f = shipped_run.safety.unwrap();
    same(
        number_after(&text, "(shipped; radius "),
        f.radius,
        "shipped: radius",
    );
    assert_eq!(f.min_distance_t, 0.0, "the closest points are the start's");
    let (_, g100) = robotarium_run(&sets(&["safety.barrier_gain=100"]));
    check_robotarium_row("centralized, `barrier_gain` 100 (the Robotarium's)", &g100);
    let local = |gain: &str| {
        robotarium_run(&sets(&[
            "safety.barrier=local",
            "safety.sensing_radius=0.5",
            &format!("safety.barrier_gain={gain}"),
        ]))
        .1
    };
    check_robotarium_row(
        "local, `sensing_radius` 0.5, `barrier_gain` 1e4",
        &local("10000"),
    );
    check_robotarium_row(
        "local, `sensing_radius` 0.5, `barrier_gain` 300",
        &local("300"),
    );
    // The cost, and the gritsbots'.
    let (_, gb) = robotarium_run(&sets(&["robot.profile=gritsbot"]));
    let (_, gb_none) = robotarium_run(&sets(&["robot.profile=gritsbot", "safety.barrier=none"]));
    let (gbt, gbn) = (
        gb.metrics.convergence_time.unwrap(),
        gb_none.metrics.convergence_time.unwrap(),
    );
    same(
        number_after(&text, "the gritsbots "),
        gbt - gbn,
        "the gritsbots' cost",
    );
    same(
        number_after(&text, "the gritsbots 58.11 s ("),
        gbt,
        "gritsbot: with the barrier",
    );
    same(
        number_after(&text, "no convergence time here** ("),
        shipped_run.metrics.convergence_time.unwrap(),
        "gternal with",
    );
    same(
        number_after(&text, "(130.119 s against "),
        none.metrics.convergence_time.unwrap(),
        "gternal without",
    );
    same(
        number_after(&text, "(188.529 s against "),
        gbn,
        "gritsbot: without",
    );
    // The default radius, from each profile's collision test.
    use formctl_core::testbed::Profile;
    use formctl_io::scenario::testbed::profile_safety_radius;
    let gt = profile_safety_radius(&Profile::Gternal.testbed(), 0.05);
    let gr = profile_safety_radius(&Profile::Gritsbot.testbed(), 0.05);
    same(
        number_after(&text, "whatever the headings ("),
        gt,
        "gternal's default radius",
    );
    same(
        number_after(&text, "m for gternal, "),
        gr,
        "gritsbot's default radius",
    );
    let robotarium_default: f64 = 0.12;
    let kept = robotarium_default + 0.05 - 2.0 * (0.05f64 - 0.025).abs();
    same(
        number_after(&text, "collision points come within "),
        kept,
        "0.12 m's guarantee",
    );
    // The walls: the Robotarium's gain without them, and their margin.
    let (s, walls) = robotarium_run(&sets(&[
        "safety.barrier_gain=100",
        "safety.arena=[-10.0, 10.0, -10.0, 10.0]",
    ]));
    same(
        number_after(&text, "walls it converges at t = "),
        walls.metrics.convergence_time.unwrap(),
        "no walls",
    );
    let margin = 1.0 - f.radius / 2.0 - s.problem().formation().r_max();
    same(
        number_after(&text, "of its circle, "),
        margin,
        "the outer robot's margin to the walls' margin",
    );
    // The study of 20 starts.
    let (mut accepted, mut converged, mut refused_at_start, mut within) = ([0; 3], [0; 3], 0, 0);
    for seed in 0..20 {
        let seed = format!("initial.random.seed={seed}");
        let cfgs = [
            vec![seed.clone(), "safety.barrier=none".into()],
            vec![seed.clone()],
            sets(&[
                "safety.barrier=local",
                "safety.sensing_radius=0.5",
                "safety.barrier_gain=10000",
            ])
            .into_iter()
            .chain([seed.clone()])
            .collect(),
        ];
        for (k, c) in cfgs.iter().enumerate() {
            let (sc, r) = robotarium_run(c);
            accepted[k] += usize::from(verdict(&r).0 == "accepted");
            converged[k] += usize::from(r.metrics.convergence_time.is_some());
            if k == 1 && verdict(&r).0 == "refused" {
                let fit = formctl_sim::testbed::fit(&sc.simulation_spec().unwrap()).unwrap();
                refused_at_start += usize::from(!fit.starts_too_close.is_empty());
                within += usize::from(
                    fit.starts_too_close.is_empty() && !fit.starts_within_barrier.is_empty(),
                );
            }
        }
    }
    assert_eq!(
        refused_at_start + within,
        20 - accepted[1],
        "every refusal with a barrier is the start's"
    );
    for (phrase, count, what) in [
        (
            "the experiment is accepted for ",
            accepted[0],
            "accepted, none",
        ),
        (
            "accepted for 1 without a barrier, ",
            accepted[1],
            "accepted, centralized",
        ),
        (
            "the centralized certificate and ",
            accepted[2],
            "accepted, local",
        ),
        (
            "(`barrier_gain` 1e4); ",
            refused_at_start,
            "refused at the start",
        ),
        (
            "`check` says before any run, and the other ",
            within,
            "within the radius at the start",
        ),
        ("reach the formation (", converged[0], "converged, none"),
        (
            "reach the formation (6, ",
            converged[1],
            "converged, centralized",
        ),
        (
            "reach the formation (6, 6 and ",
            converged[2],
            "converged, local",
        ),
    ] {
        same(number_after(&text, phrase), count as f64, what);
    }
    // Kept apart, not formed.
    let pc = load_scenario_with_overrides(
        &shipped("polygon-chain"),
        &sets(&[
            "safety.barrier=centralized",
            "safety.safety_radius=0.5",
            "simulation.output_interval=0.01",
        ]),
    )
    .unwrap();
    let mut rec = formctl_sim::Recording::default();
    let r = formctl_io::runner::simulation(&pc)
        .unwrap()
        .run(&mut rec)
        .unwrap();
    let closest = r.metrics.min_pair_distance.unwrap().value;
    same(
        number_after(&text, "(the closest recorded "),
        closest,
        "polygon-chain: closest",
    );
    assert!(r.safety.unwrap().min_distance >= 0.5 && closest >= 0.5);
    same(
        number_after(&text, "cannot, and "),
        r.metrics.spacing_error_max,
        "polygon-chain: error left",
    );
}
