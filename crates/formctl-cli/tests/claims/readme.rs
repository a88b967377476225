//! The README's numbers: the boundary, the closest approaches, the
//! angle-error modes' shares, the law's variants and the robots.

use super::*;

/// `h* = 0.1447`, `3.8 times h_max = 0.0379` (h* bracketed by simulations
/// in formctl-sim's claims tests; h_max from Theorem 2's formula there).
#[test]
fn readme_boundary_numbers_are_the_measured_ones() {
    let text = readme();
    let s = formctl_io::scenario::paper_scenario(true);
    let h_star = formctl_sim::analysis::stability_boundary(s.problem()).unwrap();
    let h_max = s.problem().bounds().h_max;
    same(number_after(&text, "`h* = "), h_star, "h*");
    same(
        number_after(&text, "for the paper's scenario, "),
        h_star / h_max,
        "h* / h_max",
    );
    same(number_after(&text, "times `h_max = "), h_max, "h_max");
}

/// The paper's scenario keeps its agents apart: the closest approach the
/// README quotes is the true one (observed every millisecond, straight
/// moves between), not only the recorded one.
#[test]
fn readme_closest_approach_of_the_paper_run() {
    let text = readme();
    let file = shipped("paper-continuous");
    let (d, t, i, j) = closest_approach_every(&file, 1e-3, 60.0);
    same(
        number_after(&text, "(closest approach "),
        d,
        "the closest approach",
    );
    // The recorded states (every 0.05 s) miss it by little here (the agents
    // keep to circles of different radii): reproduce's summary prints the
    // recorded minimum to four decimals.
    let coarse = closest_approach_every(&file, 0.05, 60.0);
    assert_eq!((coarse.2, coarse.3), (i, j));
    assert!(
        (coarse.0 - d).abs() < 1e-4,
        "recorded {} vs {d} at t = {t}",
        coarse.0
    );
}

/// `polygon-chain`'s agents all settle on one circle (R = 2) and overtake
/// one another on it while their spacings settle: observed every 20
/// microseconds with straight moves between, pairs pass within 1e-8 of each
/// other (the README names two, with their times), which the default
/// output interval of 0.05 s cannot see: its recorded minimum, the one
/// `metrics.json` reports, is 0.0035 (agents 1 and 6 at t = 26.45 s).
#[test]
fn readme_polygon_chain_agents_pass_through_each_other() {
    let text = readme();
    let at = text
        .find("in `scenarios/polygon-chain.toml` the agents")
        .expect("README's polygon-chain sentence changed: update this test");
    let sentence = &text[at..at + text[at..].find("\n\n").unwrap()];
    let n = numbers(sentence);
    // "... one circle of radius 2 ... within 1e-8 of each other (agents 4
    // and 6 near t = 7.84 s, agents 1 and 5 near t = 9.04 s), although the
    // states recorded every 0.05 s never show two agents closer than
    // 0.0035 (agents 1 and 6 at t = 26.45 s) ..."
    assert_eq!(n.len(), 13, "{sentence}");
    let file = shipped("polygon-chain");
    let bound = n[1].value;
    assert_eq!(n[0].value, 2.0, "the circle's radius");
    let best = closest_by_pair(&file, 2e-5, 10.0);
    for k in [2, 5] {
        let (i, j) = (n[k].value as usize - 1, n[k + 1].value as usize - 1);
        let (d, t) = best[i][j];
        assert!(
            d < bound,
            "agents {} and {}: closest {d:e}, above {bound:e}",
            i + 1,
            j + 1
        );
        same(n[k + 2], t, "the time of the pass");
    }
    // What the recorded states (every 0.05 s, the shipped default) show.
    let s = Scratch::new("polygon_chain_recorded");
    let dir = s.path("out");
    formctl(&[
        "run".as_ref(),
        file.as_os_str(),
        "--no-plots".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
    .expect_code(0);
    let m = read_json(&dir.join("metrics.json"));
    let resolved = load_scenario(&dir.join("scenario.toml")).unwrap();
    same(
        n[8],
        resolved.simulation().output_interval,
        "the output interval",
    );
    let mp = &m["min_pair_distance"];
    same(
        n[9],
        f(&mp["value"], "min_pair_distance"),
        "the recorded minimum",
    );
    assert_eq!(
        (n[10].value, n[11].value),
        (f(&mp["agents"][0], "agent"), f(&mp["agents"][1], "agent")),
        "the recorded pair"
    );
    same(
        n[12],
        f(&mp["t"], "min_pair_distance.t"),
        "the recorded minimum's time",
    );
}

/// The README's shares of seeds 0..999 of the paper's continuous scenario
/// from which each angle-error mode reaches the Big Dipper, every run made
/// here (3000 runs through the batch API; a run "reaches" it when it
/// converges to the file's tolerance without diverging, as `runs.csv`
/// counts it); the paper mode's successes are exactly the starts whose
/// winding allows it (the analysis of the initial angles, a second route);
/// no run chatters.
#[test]
fn readme_angle_error_mode_shares_over_seeds_0_to_999() {
    use formctl_sim::batch::{BatchOptions, run_simulations};
    let text = readme();
    let file = shipped("paper-continuous");
    let runs = number_after(&text, "none of the ");
    assert!(runs.integer);
    let seeds = runs.value as u64 / 3;
    assert_eq!(seeds, 1000, "seeds 0..999, three modes");
    let mut share = Vec::new();
    for mode in ["continuous", "wrapped", "shortest"] {
        let scenarios: Vec<Scenario> = (0..seeds)
            .map(|k| {
                load_scenario_with_overrides(
                    &file,
                    &[
                        format!("initial.random.seed={k}"),
                        format!("controller.angle_error=\"{mode}\""),
                    ],
                )
                .unwrap()
            })
            .collect();
        let sims: Vec<_> = scenarios
            .iter()
            .map(|s| formctl_io::runner::simulation(s).unwrap())
            .collect();
        let out = run_simulations(&sims, &BatchOptions::default()).unwrap();
        let mut reached = 0;
        for (k, r) in out.into_iter().enumerate() {
            let r = r.expect("not cancelled").result.expect("runs");
            assert!(r.chattering.is_none(), "{mode} seed {k} chatters");
            let ok = r.divergence.is_none() && r.metrics.convergence_time.is_some();
            if mode == "continuous" {
                let s = &scenarios[k];
                let w = formctl_sim::analysis::winding(
                    s.problem(),
                    s.initial_positions(),
                    s.target().position(0.0),
                    8,
                );
                assert_eq!(ok, w.consistent, "seed {k}: reached {ok}, winding {w:?}");
            }
            reached += usize::from(ok);
        }
        share.push(100.0 * reached as f64 / seeds as f64);
    }
    same(
        number_after(&text, "reaches the Big Dipper from "),
        share[0],
        "the paper mode's share (%)",
    );
    same(
        number_after(&text, "(`wrapped`) from "),
        share[1],
        "the wrapped share (%)",
    );
    same(
        number_after(&text, "(`shortest`) from "),
        share[2],
        "the shortest share (%)",
    );
}

/// The README's numbers on the law's variants, each recomputed: the twisted
/// state of `shortest` from the paper's start, the compensated hold around a
/// static target (settles within the quoted bound of `R_i`; the plain hold's
/// offset from the closed form), both boundaries, the delayed map's
/// boundary, saturation's convergence times, the stopped agent's spacing
/// error.
#[test]
fn readme_variant_numbers_are_the_measured_ones() {
    use formctl_sim::analysis::stability_boundary_with;
    use formctl_sim::engine::NoObserver;
    use formctl_sim::variants::LawVariant;
    let text = readme();
    let run = |stem: &str, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = load_scenario_with_overrides(&shipped(stem), &sets).unwrap();
        let r = formctl_io::runner::simulation(&s)
            .unwrap()
            .run(&mut NoObserver)
            .unwrap();
        (s, r)
    };
    // The twisted state: about 2 pi / 7 left on every edge.
    let (s, r) = run("shortest-twisted", &[]);
    assert!(s.seed() == Some(number_after(&text, "start (seed ").value as u64));
    assert!(r.metrics.convergence_time.is_none());
    same(
        number_after(&text, "off ("),
        r.metrics.spacing_error_max,
        "the twisted error",
    );
    assert!((r.metrics.spacing_error_max - TWO_PI / 7.0).abs() < 0.01);
    // The compensated hold around a static target.
    let (_, plain) = run(
        "paper-sampled",
        &["target.motion=\"static\"", "simulation.duration=120"],
    );
    let (_, comp) = run(
        "compensated-hold",
        &["target.motion=\"static\"", "simulation.duration=120"],
    );
    let bound = number_after(&text, "settles within ").value;
    assert!(
        comp.metrics.radial_error_max < bound,
        "compensated: {:e}",
        comp.metrics.radial_error_max
    );
    same(
        number_after(&text, "instead of up to "),
        plain
            .metrics
            .final_radial_error
            .iter()
            .fold(0.0f64, |a, &b| a.max(b)),
        "the plain hold's offset",
    );
    let p = formctl_io::scenario::paper_scenario(true);
    let compensated = LawVariant {
        compensate_hold: true,
        ..LawVariant::default()
    };
    same(
        number_after(&text, "the compensated map's boundary is `h* = "),
        stability_boundary_with(p.problem(), &compensated, 0.0).unwrap(),
        "the compensated boundary",
    );
    same(
        number_after(&text, "0.1452` instead of "),
        stability_boundary_with(p.problem(), &LawVariant::default(), 0.0).unwrap(),
        "the plain boundary",
    );
    // Half a period of delay.
    let delay = number_after(&text, "`simulation.delay = ").value;
    same(
        number_after(&text, "boundary of the augmented hold map is `h* = "),
        stability_boundary_with(p.problem(), &LawVariant::default(), delay).unwrap(),
        "the delayed boundary",
    );
    // Saturation.
    let limit = number_after(&text, "Clipping every command to ").value;
    let (s, sat) = run("saturated", &[]);
    assert_eq!(s.variants().law.max_speed, Some(limit));
    same(
        number_after(&text, "the Big Dipper at t = "),
        sat.metrics.convergence_time.unwrap(),
        "the saturated convergence time",
    );
    let (_, free) = run("paper-continuous", &[]);
    same(
        number_after(&text, "33.55 s instead of "),
        free.metrics.convergence_time.unwrap(),
        "the unclipped convergence time",
    );
    let low = number_after(&text, "s; at ").value;
    let (_, slow) = run("saturated", &[&format!("controller.max_speed={low}")]);
    assert!(slow.metrics.convergence_time.is_none() && slow.divergence.is_none());
    // The stopped agent.
    let (_, failed) = run("agent-failures", &[]);
    same(
        number_after(&text, "the spacing errors around it reach "),
        failed.metrics.spacing_error_max,
        "the lapped agent's spacing error",
    );
}

/// The README's robot numbers, recomputed: the shipped file's robot keys,
/// its convergence time without the barrier and its worst robot's time at
/// a limit; the paper's gains never converging; the threshold bracketed by
/// two runs on either side of the wheel limit's turning rate, which is
/// recomputed from the file's own limits and formation (a second route to
/// the same number).
#[test]
fn readme_robotarium_numbers_are_the_measured_ones() {
    use formctl_sim::variants::RobotModel;
    let text = readme();
    let run = |sets: &[String]| {
        let mut all = vec!["safety.barrier=none".to_string()];
        all.extend_from_slice(sets);
        robotarium_run(&all)
    };
    let (s, shipped_run) = run(&[]);
    let RobotModel::Unicycle {
        robot,
        testbed: Some(t),
        ..
    } = &s.variants().robot
    else {
        panic!("robotarium.toml is a profile's unicycles")
    };
    let tb = &t.testbed;
    same(
        number_after(&text, ": `max_linear` "),
        tb.max_linear,
        "max_linear",
    );
    same(
        number_after(&text, "m/s, wheel radius "),
        tb.wheel_radius,
        "wheel radius",
    );
    same(number_after(&text, "m, axle "), tb.axle_length, "axle");
    same(
        number_after(&text, "m, `projection` "),
        robot.projection(),
        "projection",
    );
    same(
        number_after(&text, "the robot's own limits "),
        100.0 * t.margin,
        "the margin (%)",
    );
    let g = s.gains();
    let rate = |lambda: f64| lambda * g.mu().abs() * g.c();
    same(
        number_after(&text, "The shipped file turns at "),
        rate(g.lambda()),
        "the shipped turning rate",
    );
    same(
        number_after(&text, "rad/s and converges at t = "),
        shipped_run.metrics.convergence_time.unwrap(),
        "the shipped convergence time",
    );
    same(
        number_after(&text, "without the barrier, its worst robot "),
        shipped_run.robot.as_ref().unwrap().max_at_any(),
        "the worst robot's time at a limit",
    );
    same(
        number_after(&text, "turns at `lambda |mu| c = "),
        rate(0.5),
        "the paper's turning rate",
    );
    let (_, paper) = run(&["controller.lambda=0.5".into()]);
    assert!(paper.metrics.convergence_time.is_none());
    // The threshold, from the robot's own limits and the outermost radius.
    let wheels = robot.wheels().unwrap();
    let r_max = s.problem().formation().r_max();
    let limit_rate = robot
        .max_linear()
        .min(wheels.wheel_radius * wheels.max_wheel_speed.unwrap())
        / (r_max + wheels.axle_length / 2.0);
    same(
        number_after(&text, "(R_max + axle / 2) = "),
        limit_rate,
        "the wheel limit's turning rate",
    );
    let below = number_after(&text, "rad/s: at `lambda |mu| c = ").value;
    let above = number_after(&text, "105.93 s), at ").value;
    assert!(
        below < limit_rate && limit_rate < above,
        "{below} < {limit_rate} < {above}"
    );
    let lambda = |rate: f64| (rate / (g.mu().abs() * g.c()) * 1e9).round() / 1e9;
    let (_, slow) = run(&[format!("controller.lambda={}", lambda(below))]);
    same(
        number_after(&text, "the robots converge (t = "),
        slow.metrics
            .convergence_time
            .expect("converges below the threshold"),
        "convergence just below the threshold",
    );
    let (_, fast) = run(&[format!("controller.lambda={}", lambda(above))]);
    assert!(
        fast.metrics.convergence_time.is_none(),
        "above the threshold"
    );
}

/// "On paper-sampled the two runs differ by at most 1.1e-14 in a
/// position": `formctl run` (the fast engine, picked by `auto`) against
/// the reference engine, which the firmware matches byte for byte.
#[test]
fn readme_fast_and_reference_engines_differ_by_the_quoted_amount() {
    let text = readme();
    let s = Scratch::new("claims-fast-reference");
    let file = shipped("paper-sampled").display().to_string();
    let dirs = [s.path("fast"), s.path("reference")];
    for (dir, engine) in dirs.iter().zip(["fast", "reference"]) {
        let set = format!("simulation.engine={engine}");
        let out = dir.display().to_string();
        formctl(&[
            "run",
            &file,
            "--set",
            &set,
            "--no-plots",
            "--quiet",
            "--out",
            &out,
        ])
        .expect_code(0);
    }
    let [a, b] = dirs.map(|d| d.join("trajectory.csv"));
    let d = largest_position_difference(&a, &b);
    assert!(
        d > 0.0,
        "the engines' bits differ (or the README's caveat is moot)"
    );
    same(
        number_after(&text, "On paper-sampled the two runs differ by at most "),
        d,
        "fast against reference",
    );
}
