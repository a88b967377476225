//! Every number of `summary.md` against what this module recomputes from
//! the run's files.

use super::*;

/// What the summary says of one case, recomputed from its files.
fn case_numbers(dir: &Path, case: &str) -> (Scenario, Trajectory, Errors, Vec<Expect>, bool) {
    let s = load_scenario(&dir.join(case).join("scenario.toml")).unwrap_or_else(|e| panic!("{e}"));
    let tr = Trajectory::read(&dir.join(case).join("trajectory.csv"), s.agents());
    let e = errors_from_positions(&tr, &s);
    let last = tr.len() - 1;
    let (radial, spacing) = (max_abs(&e.radial[last]), max_abs(&e.spacing[last]));
    let tol = s.simulation().tolerance;
    let mut nums = vec![Value(tr.t[last]), Value(radial), Value(spacing), Value(tol)];
    match convergence_time(&tr, &e, tol) {
        Some(t) => nums.push(Value(t)),
        None => nums.push(Value(tr.t[last])),
    }
    (s, tr, e, nums, radial < 0.05 && spacing < 0.05)
}

/// Reads `dir/summary.md` of a `reproduce` run and checks every number in
/// it against what this module recomputes from the run's files.
pub fn check_summary(dir: &Path) {
    let text = std::fs::read_to_string(dir.join("summary.md")).expect("no summary.md");
    let (cont, ctr, _, cont_nums, cont_ok) = case_numbers(dir, "continuous");
    let (samp, str_, _, samp_nums, samp_ok) = case_numbers(dir, "sampled");
    let g = cont.gains();
    let points = cont.formation().points();
    let radii: Vec<f64> = points.iter().map(|q| q.norm()).collect();
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    assert!(
        (r_max - 2.0 * std::f64::consts::PI.sqrt()).abs() < 1e-12,
        "R_max = {r_max}"
    );
    let weights: Vec<f64> = cont.topology().edges().iter().map(|e| e.weight).collect();
    assert!(
        weights.iter().all(|&w| w == weights[0]),
        "the summary says all a_ij are equal"
    );
    // Theorem 2 from its formula: d_max is the largest row sum of weights.
    let mut rows = vec![0.0; cont.agents()];
    for e in cont.topology().edges() {
        rows[e.i] += e.weight;
    }
    let d_max = rows.iter().copied().fold(0.0, f64::max);
    let m = g.c() + g.mu().abs() * d_max;
    let h_radial = 1.0 / (2.0 * g.gamma() * g.lambda() * r_max * r_max * m);
    let h_spacing = 1.0 / (g.lambda() * g.mu() * g.mu() * d_max);
    let h_max = h_radial.min(h_spacing);
    let spec = cont.generated_from().expect("reproduce draws its start");
    let Region::Square { half_width } = spec.region else {
        panic!("the summary says a square");
    };
    let h = samp.simulation().mode.period().unwrap();
    // The hold map's offset, from its closed form at every R_i.
    let b = h * g.lambda() * g.mu() * g.c();
    let kappa = h * g.lambda() * g.gamma() * g.c();
    let lift = (1.0 - (1.0 - b * b).sqrt()) / kappa;
    let offset = radii
        .iter()
        .map(|r| (r * r + lift).sqrt() - r)
        .fold(0.0, f64::max);
    // The boundary: the analysis' number, itself bracketed by simulations in
    // formctl-sim's claims tests.
    let h_star = formctl_sim::analysis::stability_boundary(cont.problem()).unwrap();

    // The survey: winding from the initial angles, survival through the
    // independent hold loop, seeds 0..200, half-widths 3 and 6.
    let seeds = 200u64;
    let p0 = samp.target().position(0.0);
    let target_path = |t: f64| (samp.target().position(t), samp.target().velocity(t));
    let mut right_winding = 0u64;
    let desired_turns = ring_turns(&points, Vec2::ZERO);
    assert!((desired_turns - desired_turns.round()).abs() < 1e-9);
    let mut survived = [0u64; 2];
    for seed in 0..seeds {
        for (k, hw) in [3.0, 6.0].into_iter().enumerate() {
            let start = survey_start(&samp, seed, hw);
            if k == 0 && (ring_turns(&start, p0) - desired_turns).abs() < 0.5 {
                right_winding += 1;
            }
            if hold_loop(&samp, &start, &target_path, h, samp.simulation().duration).is_some() {
                survived[k] += 1;
            }
        }
    }
    // The static-target check of the equilibrium, through the same loop.
    let settled = hold_loop(
        &samp,
        samp.initial_positions(),
        &|_| (p0, Vec2::ZERO),
        h,
        300.0,
    )
    .expect("the static-target run settles");
    let static_error = settled
        .iter()
        .zip(&radii)
        .map(|(q, r)| ((*q - p0).norm() - (r * r + lift).sqrt()).abs())
        .fold(0.0, f64::max);
    assert!(
        static_error < 1e-12,
        "the independent loop settles {static_error} off rho*"
    );

    let (cd, ct, ci, cj) = closest_recorded(&ctr);
    let (sd, st, si, sj) = closest_recorded(&str_);
    // Between two samples the agents move straight: the sampled loop's true
    // closest approach follows from its records (one per sample), and the
    // "no collision" verdict must hold for it too.
    assert!(str_.t.windows(2).all(|w| (w[1] - w[0] - h).abs() < 1e-9));
    let (exact, ..) = closest_between(&str_.t, &str_.agents);
    assert!(
        exact <= sd && exact > 0.1,
        "closest between the samples: {exact}"
    );
    let start_line: Vec<Expect> = cont
        .initial_positions()
        .iter()
        .flat_map(|q| [Value(q.x), Value(q.y)])
        .collect();

    let mut seen = 0;
    for line in text.lines() {
        if numbers(line).is_empty() {
            continue;
        }
        seen += 1;
        let has = |p: &str| line.contains(p);
        if has("Big Dipper (") {
            check_line(
                line,
                &[
                    Value(cont.agents() as f64),
                    Value(2.0),
                    Value(r_max),
                    Value(weights[0]),
                    Value(g.lambda()),
                    Value(g.gamma()),
                    Value(g.mu()),
                    Value(g.c()),
                    Value(half_width),
                    Value(spec.seed as f64),
                ],
            );
        } else if has("Theorem 2 gives h_max") {
            check_line(
                line,
                &[
                    Value(2.0),
                    Value(0.0379),
                    Value(h_radial),
                    Value(h_spacing),
                    Value(h_max),
                ],
            );
            assert_eq!(verdict(line), format!("{h_max:.4}") == "0.0379", "{line}");
        } else if has("The continuous law converges") {
            check_line(line, &cont_nums);
            assert_eq!(verdict(line), cont_ok, "{line}");
        } else if has("The sampled law still works") {
            let mut nums = vec![Value(h)];
            nums.extend(samp_nums.iter().copied());
            check_line(line, &nums);
            assert_eq!(verdict(line), samp_ok, "{line}");
        } else if has("Distances between agents stay positive") {
            check_line(
                line,
                &[
                    Value(cd),
                    Value(ci as f64),
                    Value(cj as f64),
                    Value(ct),
                    Value(sd),
                    Value(si as f64),
                    Value(sj as f64),
                    Value(st),
                ],
            );
            assert_eq!(verdict(line), cd > 0.0 && sd > 0.0, "{line}");
        } else if has("The true sampling bound") {
            check_line(
                line,
                &[Value(2.0), Value(h_star), Value(h_star / h_max), Value(h)],
            );
            assert!(h_star > h, "the summary says the paper's h lies inside");
        } else if has("does not settle at R_i") {
            check_line(
                line,
                &[Value(1.0), Value(1.0), Value(offset), AtMost(1e-12)],
            );
        } else if has("start with the right winding") {
            check_line(
                line,
                &[Value(0.0), Value(seeds as f64), Value(right_winding as f64)],
            );
        } else if has("Random starts in a square of half-width") {
            let k = if has("half-width 3:") { 0 } else { 1 };
            let hw = [3.0, 6.0][k];
            check_line(
                line,
                &[
                    Value(hw),
                    Value(h),
                    Value(survived[k] as f64),
                    Value(seeds as f64),
                ],
            );
            assert_eq!(has("only locally stable"), survived[k] < seeds, "{line}");
        } else if has("Start positions:") {
            check_line(line, &start_line);
        } else if has("the paper's Fig. 2") {
            check_line(line, &[Value(2.0)]);
        } else {
            panic!("summary.md line with numbers that no check covers (add one):\n{line}");
        }
    }
    assert!(seen >= 11, "only {seen} lines with numbers: {text}");
    // The README quotes the same survey.
    let readme = readme();
    assert!(
        readme.contains("only about 4 starts in 10 can reach the Big Dipper"),
        "README's winding sentence changed: update this check"
    );
    assert_eq!(
        format!("{:.1}", right_winding as f64 / seeds as f64),
        "0.4",
        "{right_winding} of {seeds}"
    );
    assert!(
        readme.contains("from starts in a square of half-width 6, the sampled loop at `h = 0.1` diverges for most seeds"),
        "README's survival sentence changed: update this check"
    );
    assert!(
        2 * survived[1] < seeds,
        "{} of {seeds} survive",
        survived[1]
    );
    // So do the paper scenarios' comments: "58% of seeds start with a ring
    // winding from which the Big Dipper cannot be reached".
    for stem in ["paper-continuous", "paper-sampled"] {
        let text = std::fs::read_to_string(shipped(stem))
            .unwrap()
            .replace("\n# ", " ");
        let phrase =
            "% of seeds start with a ring winding from which the Big Dipper cannot be reached";
        let at = text
            .find(phrase)
            .unwrap_or_else(|| panic!("{stem}.toml's winding comment changed: update this check"));
        let percent: f64 = text[..at].rsplit(' ').next().unwrap().parse().unwrap();
        let measured = 100.0 * (seeds - right_winding) as f64 / seeds as f64;
        assert!(
            (percent - measured).abs() <= 0.5,
            "{stem}.toml says {percent}%, measured {measured}%"
        );
    }
}
