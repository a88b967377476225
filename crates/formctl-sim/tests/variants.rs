//! The law's variants and the stresses of real robots, each against an
//! independent computation or a property that a wrong engine would break.

use formctl_core::{Gains, TWO_PI, Vec2};
use formctl_sim::engine::{EngineKind, NoObserver, Recording};
use formctl_sim::variants::{
    AgentEvent, AngleError, EventKind, LawVariant, Noise, Phases, Sampling, Variants,
};
use formctl_sim::{
    FormationSpec, Mode, Problem, RunReport, Simulation, SimulationConfig, Target, TargetMotion,
    Topology, TopologyPreset, analysis, paper,
};

fn sampled() -> Mode {
    Mode::Sampled { period: 0.1 }
}

fn run(sim: &Simulation) -> (RunReport, Recording) {
    let mut rec = Recording::default();
    let r = sim.run(&mut rec).unwrap();
    (r, rec)
}

fn with(sim: Simulation, v: Variants) -> Simulation {
    sim.with_variants(v).unwrap()
}

/// Every option at its neutral value gives the same bits as a run without
/// it, on both engines where they apply.
#[test]
fn neutral_values_change_nothing() {
    for mode in [
        sampled(),
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        },
    ] {
        let base = paper::simulation(mode);
        let (r0, rec0) = run(&base);
        let neutral = Variants {
            law: LawVariant {
                max_speed: Some(1e6),
                ..LawVariant::default()
            },
            noise: Some(Noise {
                bearing: 0.0,
                range: 0.0,
                target_velocity: 0.0,
                seed: 99,
                interval: 0.01,
            }),
            sampling: Sampling {
                delay: 0.0,
                phases: Phases::Aligned,
                jitter: 0.0,
                seed: 5,
            },
            events: Vec::new(),
            robot: Default::default(),
            safety: None,
        };
        let (r1, rec1) = run(&with(base.clone(), neutral));
        assert_eq!(rec0, rec1, "{}", mode.name());
        assert_eq!(r0, r1, "{}", mode.name());
    }
}

/// The event-driven sampled path with every phase zero (a list of phases
/// forces it) is the synchronous hold bit for bit: same instants, same
/// arithmetic.
#[test]
fn asynchronous_sampling_with_equal_phases_is_synchronous_sampling() {
    let base = paper::simulation(sampled());
    // The synchronous reference engine (the fast one reads alphahat with
    // its own atan2, a few ulp away).
    let mut rec0 = Recording::default();
    let r0 = base.run_on(EngineKind::Reference, &mut rec0).unwrap();
    let sim = with(
        base.clone(),
        Variants {
            sampling: Sampling {
                phases: Phases::Given(vec![0.0; 7]),
                ..Sampling::default()
            },
            ..Variants::default()
        },
    );
    assert_eq!(sim.engine().unwrap(), EngineKind::Reference);
    let (r1, rec1) = run(&sim);
    assert_eq!(r1.engine, "reference");
    assert_eq!(rec0.t, rec1.t);

    assert_eq!(rec0.positions, rec1.positions);
    assert_eq!(rec0.alphahat, rec1.alphahat);
    assert_eq!(r0.metrics, r1.metrics);
    assert_eq!(r0.divergence, r1.divergence);
    // Equal but non-zero phases are a shifted synchronous loop: every agent
    // at rest until its first sample at phi, then the same motion.
    let phi = 0.05;
    let shifted = with(
        base.clone(),
        Variants {
            sampling: Sampling {
                phases: Phases::Given(vec![phi; 7]),
                ..Sampling::default()
            },
            ..Variants::default()
        },
    );
    let (_, rec2) = run(&shifted);
    assert!(rec2.t.len() == rec0.t.len());
    // At t = phi + k h the shifted run is where the aligned one was at k h
    // with the target frozen for phi seconds... the target moves, so compare
    // with a run whose target is static instead.
    assert_ne!(rec2.positions, rec0.positions);
}

/// A delay of exactly one period is a one-sample-delayed law: the command
/// computed at (k-1) h applies over [k h, (k+1) h). Computed here
/// independently with the core controller.
#[test]
fn a_delay_of_one_period_is_the_one_sample_delayed_law() {
    use formctl_core::{
        AgentController, ContinuousAngle, LocalFrame, LocalMeasurement, NeighbourSpec,
    };
    // A delay of a whole period is a strong destabiliser: h = 0.04 keeps the
    // paper's loop stable with it.
    let h = 0.04;
    let mut sim = paper::simulation(Mode::Sampled { period: h });
    sim = sim
        .with_config(SimulationConfig {
            duration: 8.0,
            output_interval: h,
            ..*sim.config()
        })
        .unwrap();
    let delayed = with(
        sim.clone(),
        Variants {
            sampling: Sampling {
                delay: h,
                ..Sampling::default()
            },
            ..Variants::default()
        },
    );
    let (report, rec) = run(&delayed);
    assert!(report.divergence.is_none());
    // The independent loop.
    let p = sim.problem();
    let n = p.agents();
    let target = sim.target();
    let specs: Vec<Vec<NeighbourSpec>> = (0..n)
        .map(|i| {
            p.topology()
                .measured_by(i)
                .iter()
                .map(|e| NeighbourSpec {
                    weight: e.weight,
                    spacing: p.formation().spacing()[p.topology().edge_index(e.i, e.j).unwrap()],
                })
                .collect()
        })
        .collect();
    let mut storage: Vec<Vec<ContinuousAngle>> = specs
        .iter()
        .map(|s| vec![ContinuousAngle::start(0.0); s.len()])
        .collect();
    let mut ctl: Vec<AgentController<'_>> = specs
        .iter()
        .zip(storage.iter_mut())
        .enumerate()
        .map(|(i, (s, st))| {
            AgentController::new(*p.gains(), p.formation().radii()[i], s, st).unwrap()
        })
        .collect();
    let mut pos: Vec<Vec2> = sim.initial().to_vec();
    let mut applied = vec![Vec2::ZERO; n];
    for k in 0..200usize {
        let t = k as f64 * h;
        let p0 = target.position(t);
        let v0 = target.velocity(t);
        // The recording holds the state at k h.
        for i in 0..n {
            let gap = (rec.position(k, i) - pos[i]).norm();
            assert!(gap < 1e-12, "t = {t}: agent {} off by {gap:e}", i + 1);
        }
        let mut next = vec![Vec2::ZERO; n];
        for i in 0..n {
            let frame = LocalFrame::of_agent(pos[i], p0).unwrap();
            let m = LocalMeasurement {
                target: frame.measure_point(pos[i], p0),
                target_velocity: frame.to_local(v0),
            };
            let nb: Vec<Vec2> = p
                .topology()
                .measured_by(i)
                .iter()
                .map(|e| frame.measure_point(pos[i], pos[e.j]))
                .collect();
            next[i] = frame.to_global(ctl[i].command(&m, &nb).unwrap().velocity);
        }
        // Over [k h, (k+1) h) the command of the previous sample applies.
        let dt = (k + 1) as f64 * h - t;
        for i in 0..n {
            pos[i] += dt * applied[i];
        }
        applied = next;
    }
}

/// Saturation is never exceeded: in sampled mode every hold moves an agent
/// by at most `h max_speed` (feed-forward included).
#[test]
fn saturation_is_never_exceeded_on_any_step() {
    let cap = 0.35;
    for engine in [EngineKind::Fast, EngineKind::Reference] {
        let mut sim = paper::simulation(sampled());
        sim = sim
            .with_config(SimulationConfig {
                output_interval: 0.1,
                ..*sim.config()
            })
            .unwrap();
        let sim = with(
            sim,
            Variants {
                law: LawVariant {
                    max_speed: Some(cap),
                    ..LawVariant::default()
                },
                ..Variants::default()
            },
        );
        let mut rec = Recording::default();
        sim.run_on(engine, &mut rec).unwrap();
        let mut clipped = 0;
        for r in 1..rec.len() {
            let dt = rec.t[r] - rec.t[r - 1];
            for i in 0..7 {
                let speed = (rec.position(r, i) - rec.position(r - 1, i)).norm() / dt;
                assert!(
                    speed <= cap * (1.0 + 1e-12),
                    "{engine:?} t = {}: speed {speed}",
                    rec.t[r]
                );
                if speed > cap * (1.0 - 1e-9) {
                    clipped += 1;
                }
            }
        }
        // The limit binds (the test is not vacuous).
        assert!(clipped > 50, "{engine:?}: only {clipped} clipped holds");
    }
    // Continuous: every rate evaluation respects it.
    let sim = with(
        paper::simulation(Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        }),
        Variants {
            law: LawVariant {
                max_speed: Some(cap),
                ..LawVariant::default()
            },
            ..Variants::default()
        },
    );
    for rates in [
        formctl_sim::engine::fast::continuous::rates_at(&sim, 0.0).unwrap(),
        formctl_sim::engine::continuous::rates_at(&sim, 0.0).unwrap(),
    ] {
        for i in 0..7 {
            let v = Vec2::new(rates[i], rates[7 + i]).norm();
            assert!(v <= cap * (1.0 + 1e-12), "rate {v}");
        }
    }
}

/// The compensated hold settles at R_i itself (to 1e-10), turns by exactly
/// atan2(b, sqrt(1 - b^2)) per sample there, and its stability boundary is
/// computed for the compensated map.
#[test]
fn the_compensated_hold_settles_on_the_desired_radii() {
    let h = 0.1;
    let gains = Gains::paper();
    let topology = Topology::preset(TopologyPreset::Ring, 5).unwrap();
    let radii = vec![1.5, 2.0, 2.5, 1.8, 2.2];
    let angles: Vec<f64> = (0..5).map(|k| k as f64 * TWO_PI / 5.0 + 0.1).collect();
    let problem = Problem::new(
        gains,
        topology,
        &FormationSpec::Polar {
            radii: radii.clone(),
            angles: angles.clone(),
        },
    )
    .unwrap();
    let start: Vec<Vec2> = angles
        .iter()
        .zip(&radii)
        .map(|(a, r)| (r * 1.1) * Vec2::new(a.cos(), a.sin()))
        .collect();
    let cfg = SimulationConfig::new(Mode::Sampled { period: h }, 200.0, 10.0).unwrap();
    let base = Simulation::new(problem.clone(), Target::fixed(Vec2::ZERO), start, cfg).unwrap();
    let comp = with(
        base.clone(),
        Variants {
            law: LawVariant {
                compensate_hold: true,
                ..LawVariant::default()
            },
            ..Variants::default()
        },
    );
    for engine in [EngineKind::Fast, EngineKind::Reference] {
        let mut rec = Recording::default();
        comp.run_on(engine, &mut rec).unwrap();
        let last = rec.len() - 1;
        for i in 0..5 {
            let rho = rec.position(last, i).norm();
            assert!(
                (rho - radii[i]).abs() < 1e-10,
                "{engine:?} agent {}: rho = {rho}",
                i + 1
            );
        }
    }
    // The uncompensated loop settles off R (the bias compensation removes).
    let (r0, _) = run(&base);
    assert!(r0.metrics.radial_error_max > 1e-3);
    // Per sample at the equilibrium: atan2(b, sqrt(1 - b^2)).
    let b = h * gains.lambda() * gains.mu() * gains.c();
    let expected = b.atan2((1.0 - b * b).sqrt());
    let short = comp
        .with_config(SimulationConfig {
            output_interval: h,
            duration: 201.0,
            ..*comp.config()
        })
        .unwrap();
    let (_, rec) = run(&short);
    let k = rec.len() - 2;
    let (p, q) = (rec.position(k, 0), rec.position(k + 1, 0));
    let turned = p.cross(q).atan2(p.dot(q));
    assert!((turned - expected).abs() < 1e-12, "{turned} vs {expected}");
    // Its own stability boundary, from the eigenvalues of the compensated map.
    let plain = analysis::stability_boundary(&problem).unwrap();
    let compensated = analysis::stability_boundary_with(
        &problem,
        &LawVariant {
            compensate_hold: true,
            ..LawVariant::default()
        },
        0.0,
    )
    .unwrap();
    assert!(
        (compensated - plain).abs() > 1e-4,
        "{compensated} vs {plain}"
    );
    assert!(
        analysis::hold_map_stability_with(
            &problem,
            h,
            &LawVariant {
                compensate_hold: true,
                ..LawVariant::default()
            },
            0.0
        )
        .unwrap()
        .stable
    );
}

/// Continuous runs with the wrapped and shortest errors switch branch where
/// the error jumps; the located solution is what a fine sampled run (the
/// same law held over 1e-4 s) converges to, and both engines agree. (On the
/// ring the shortest error never switches in continuous time: with one
/// edge per agent, `e_i' = lambda mu^2 (tanh e_{i+1} - tanh e_i)`, so the
/// largest error never grows and none reaches a half turn; the complete
/// graph, with `c = 7 > c_min = 6`, has switches.)
#[test]
fn branch_switches_are_located_exactly() {
    let complete = || {
        let problem = Problem::new(
            Gains::new(0.5, 1.0, -1.0, 7.0).unwrap(),
            Topology::preset(TopologyPreset::Complete, 7).unwrap(),
            &FormationSpec::Points(formctl_sim::presets::big_dipper()),
        )
        .unwrap();
        move |mode: Mode| {
            Simulation::new(
                problem.clone(),
                paper::target(),
                paper::initial(1),
                SimulationConfig::new(mode, 20.0, 1.0).unwrap(),
            )
            .unwrap()
        }
    };
    let ring = |mode: Mode| {
        let s = paper::simulation_from(mode, paper::initial(1));
        s.with_config(SimulationConfig {
            duration: 20.0,
            output_interval: 1.0,
            ..*s.config()
        })
        .unwrap()
    };
    let make_complete = complete();
    for mode in [AngleError::Wrapped, AngleError::Shortest] {
        let build = |m: Mode| -> Simulation {
            if mode == AngleError::Wrapped {
                ring(m)
            } else {
                make_complete(m)
            }
        };
        let v = Variants {
            law: LawVariant {
                angle_error: mode,
                ..LawVariant::default()
            },
            ..Variants::default()
        };
        let cont = with(
            build(Mode::Continuous {
                rtol: 1e-11,
                atol: 1e-13,
            }),
            v.clone(),
        );
        let (rf, fast) = {
            let mut rec = Recording::default();
            let r = cont.run_on(EngineKind::Fast, &mut rec).unwrap();
            (r, rec)
        };
        let mut reference = Recording::default();
        let rr = cont.run_on(EngineKind::Reference, &mut reference).unwrap();
        assert!(rf.solver.switches > 0, "{mode:?}: no switch located");
        assert_eq!(rf.solver.switches, rr.solver.switches, "{mode:?}");
        assert!(rf.chattering.is_none() && rr.chattering.is_none());
        let fine = with(build(Mode::Sampled { period: 1e-4 }), v);
        let (_, sampled_rec) = run(&fine);
        let last = fast.len() - 1;
        for i in 0..7 {
            let a = fast.position(last, i);
            let b = reference.position(last, i);
            let c = sampled_rec.position(last, i);
            assert!(
                (a - b).norm() < 1e-6,
                "{mode:?} agent {}: engines differ",
                i + 1
            );
            // First order in h: 1e-4 leaves about 1e-4 of the motion.
            assert!(
                (a - c).norm() < 5e-3,
                "{mode:?} agent {}: {:e}",
                i + 1,
                (a - c).norm()
            );
        }
    }
}

/// Bearing noise: the steady-state standard deviation of the spacing
/// errors grows linearly with the noise for small noise (fit at five
/// levels, slope and R^2 reported, R^2 > 0.98).
#[test]
fn spacing_error_grows_linearly_with_bearing_noise() {
    let levels = [0.002, 0.004, 0.006, 0.008, 0.010];
    let mut sds = Vec::new();
    for (k, &sigma) in levels.iter().enumerate() {
        // A static target: without noise the loop settles and the spacing
        // errors stop moving, so their spread is the noise's alone.
        let p = paper::simulation(sampled());
        let sim = Simulation::new(
            p.problem().clone(),
            Target::fixed(Vec2::ZERO),
            p.initial().to_vec(),
            *p.config(),
        )
        .unwrap();
        let sim = sim
            .with_config(SimulationConfig {
                duration: 120.0,
                output_interval: 0.1,
                ..*sim.config()
            })
            .unwrap();
        let sim = with(
            sim,
            Variants {
                noise: Some(Noise {
                    bearing: sigma,
                    range: 0.0,
                    target_velocity: 0.0,
                    seed: 1000 + k as u64,
                    interval: 0.01,
                }),
                ..Variants::default()
            },
        );
        let (r, rec) = run(&sim);
        assert_eq!(r.engine, "reference");
        assert!(r.divergence.is_none());
        // The last 60 s, every edge: deviations of the error about its mean.
        let spacing = sim.problem().formation().spacing();
        let mut all = Vec::new();
        for e in 0..7 {
            let xs: Vec<f64> = (0..rec.len())
                .filter(|&r| rec.t[r] >= 60.0)
                .map(|r| rec.alphahat(r, e) - spacing[e])
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            all.extend(xs.iter().map(|x| x - mean));
        }
        let sd = (all.iter().map(|x| x * x).sum::<f64>() / all.len() as f64).sqrt();
        sds.push(sd);
    }
    let n = levels.len() as f64;
    let (mx, my) = (levels.iter().sum::<f64>() / n, sds.iter().sum::<f64>() / n);
    let sxy: f64 = levels
        .iter()
        .zip(&sds)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum();
    let sxx: f64 = levels.iter().map(|x| (x - mx) * (x - mx)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = levels
        .iter()
        .zip(&sds)
        .map(|(x, y)| (y - (intercept + slope * x)).powi(2))
        .sum();
    let ss_tot: f64 = sds.iter().map(|y| (y - my).powi(2)).sum();
    let r2 = 1.0 - ss_res / ss_tot;
    eprintln!(
        "bearing noise: sd = {sds:?}, slope {slope:.4}, intercept {intercept:.2e}, R^2 {r2:.5}"
    );
    assert!(slope > 0.0 && r2 > 0.98, "slope {slope}, R^2 {r2}");
    // Through the origin within the scatter: no noise, no spread.
    assert!(intercept.abs() < 0.2 * sds[0], "intercept {intercept}");
    // The README quotes this fit: "slope 0.349 rad per rad, R^2 = 0.993".
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .unwrap()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let quoted = |after: &str| -> f64 {
        let at = readme
            .find(after)
            .unwrap_or_else(|| panic!("README has no {after:?}: update this test"));
        readme[at + after.len()..]
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!((quoted("in `sigma` through the origin: slope ") - slope).abs() <= 5e-4);
    assert!((quoted("rad per rad, R^2 = ") - r2).abs() <= 5e-4);
}

/// A stopped agent stays where it stopped and is still measured; a removed
/// agent drops out of the metrics, and the run says whether the rest still
/// has a spanning tree (a ring minus one agent is a chain: yes; a star
/// minus its centre: no).
#[test]
fn agents_that_stop_or_leave() {
    for mode in [
        sampled(),
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12,
        },
    ] {
        let sim = with(
            paper::simulation(mode),
            Variants {
                events: vec![
                    AgentEvent {
                        t: 10.0,
                        agent: 2,
                        kind: EventKind::Stop,
                    },
                    AgentEvent {
                        t: 20.0,
                        agent: 4,
                        kind: EventKind::Remove,
                    },
                ],
                ..Variants::default()
            },
        );
        let (r, rec) = run(&sim);
        assert_eq!(r.engine, "reference");
        assert_eq!(r.events.len(), 2);
        assert!(
            r.events[1].spanning_tree,
            "a ring minus one agent is a chain"
        );
        let stop_at = rec.t.iter().position(|&t| t >= 10.0).unwrap();
        for k in stop_at..rec.len() {
            assert_eq!(
                rec.position(k, 2),
                rec.position(stop_at, 2),
                "{}: agent 3 moved",
                mode.name()
            );
        }
        // Removed at 20 s: the first record that no longer shows agent 5 is
        // the one at 20 s (sampled) or the next (continuous: the record at
        // the knot closes the window before the event).
        let gone = rec.removed_at[4].unwrap();
        assert!((20.0..=20.05 + 1e-9).contains(&gone), "{gone}");
        assert!(r.metrics.final_radius[4].is_nan());
        assert!(r.metrics.final_radius[3].is_finite());
        assert!(r.metrics.min_pair_distance.unwrap().agents.0 != 5);
    }
    // Star minus its centre: no spanning tree remains.
    let topology = Topology::preset(TopologyPreset::Star, 4).unwrap();
    let problem = Problem::new(
        Gains::paper(),
        topology,
        &FormationSpec::Polar {
            radii: vec![1.0; 4],
            angles: vec![0.0, 1.5, 3.0, 4.5],
        },
    )
    .unwrap();
    let cfg = SimulationConfig::new(sampled(), 5.0, 0.5).unwrap();
    let sim = Simulation::new(
        problem,
        Target::new(TargetMotion::Static { start: Vec2::ZERO }).unwrap(),
        vec![
            Vec2::new(1.0, 0.1),
            Vec2::new(0.0, 1.2),
            Vec2::new(-1.1, 0.0),
            Vec2::new(0.1, -0.9),
        ],
        cfg,
    )
    .unwrap();
    let sim = with(
        sim,
        Variants {
            events: vec![AgentEvent {
                t: 1.0,
                agent: 0,
                kind: EventKind::Remove,
            }],
            ..Variants::default()
        },
    );
    let (r, _) = run(&sim);
    assert!(!r.events[0].spanning_tree);
}

/// Refused, naming the key: noise below zero, a delay above the period,
/// jitter of 1, phases of the wrong length, an event for an agent that does
/// not exist or outside the run, compensation where it cannot exist.
#[test]
fn bad_variants_are_refused_with_the_key() {
    let sim = paper::simulation(sampled());
    let bad = |v: Variants, key: &str| {
        let err = sim.clone().with_variants(v).unwrap_err().to_string();
        assert!(err.contains(key), "expected `{key}` in: {err}");
    };
    bad(
        Variants {
            noise: Some(Noise {
                bearing: -0.1,
                range: 0.0,
                target_velocity: 0.0,
                seed: 1,
                interval: 0.01,
            }),
            ..Variants::default()
        },
        "noise.bearing",
    );
    bad(
        Variants {
            sampling: Sampling {
                delay: 0.2,
                ..Sampling::default()
            },
            ..Variants::default()
        },
        "simulation.delay",
    );
    bad(
        Variants {
            sampling: Sampling {
                jitter: 1.0,
                ..Sampling::default()
            },
            ..Variants::default()
        },
        "simulation.jitter",
    );
    bad(
        Variants {
            sampling: Sampling {
                phases: Phases::Given(vec![0.0; 3]),
                ..Sampling::default()
            },
            ..Variants::default()
        },
        "simulation.phases",
    );
    bad(
        Variants {
            events: vec![AgentEvent {
                t: 1.0,
                agent: 9,
                kind: EventKind::Stop,
            }],
            ..Variants::default()
        },
        "events[0].agent",
    );
    bad(
        Variants {
            events: vec![AgentEvent {
                t: 61.0,
                agent: 1,
                kind: EventKind::Stop,
            }],
            ..Variants::default()
        },
        "events[0].t",
    );
    let long = paper::simulation(Mode::Sampled { period: 2.0 });
    let err = long
        .with_variants(Variants {
            law: LawVariant {
                compensate_hold: true,
                ..LawVariant::default()
            },
            ..Variants::default()
        })
        .unwrap_err()
        .to_string();
    assert!(err.contains("controller.compensate_hold"), "{err}");
    // The fast engine refuses what it does not cover when asked for it.
    let noisy = with(
        paper::simulation(sampled()),
        Variants {
            noise: Some(Noise {
                bearing: 0.01,
                range: 0.0,
                target_velocity: 0.0,
                seed: 1,
                interval: 0.01,
            }),
            ..Variants::default()
        },
    );
    let err = noisy
        .run_on(EngineKind::Fast, &mut NoObserver)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("simulation.engine") && err.contains("noise"),
        "{err}"
    );
    // A setting that does not take the run has no number to show.
    assert!(
        err.starts_with("`simulation.engine`: the fast engine does not cover"),
        "{err}"
    );
    assert!(!err.contains("NaN"), "{err}");
}

/// The delayed hold map's analysis (Cartesian, augmented with the held
/// command, equilibrium by Newton's method) at zero delay agrees with the
/// polar analysis of the plain hold map: two independent computations.
#[test]
fn the_delayed_analysis_at_zero_delay_is_the_plain_one() {
    let problem = paper::problem();
    for h in [0.02, 0.08, 0.14, 0.16] {
        let polar = analysis::hold_map_stability(&problem, h).unwrap();
        let cart =
            analysis::delayed_hold_map_stability(&problem, h, &LawVariant::default(), 0.0).unwrap();
        assert!(
            (polar.spectral_radius - cart.spectral_radius).abs() < 1e-6,
            "h = {h}: {} vs {}",
            polar.spectral_radius,
            cart.spectral_radius
        );
        assert_eq!(polar.stable, cart.stable, "h = {h}");
    }
}

/// A computation delay moves the true stability boundary, and the boundary
/// the augmented map gives is where delayed simulations stop settling:
/// stable at 0.9 h*, not at 1.1 h* (delay a quarter of the undelayed h*).
/// (For the paper's loop the delay *raises* the boundary: its instability
/// is a flip of the radial mode, which the command held over from the last
/// sample damps.)
#[test]
fn a_delay_moves_the_stability_boundary_as_simulation_confirms() {
    let problem = paper::problem();
    let plain = analysis::stability_boundary(&problem).unwrap();
    let delay = 0.25 * plain;
    let delayed =
        analysis::stability_boundary_with(&problem, &LawVariant::default(), delay).unwrap();
    eprintln!("h* = {plain:.6}, with delay {delay:.6}: {delayed:.6}");
    assert!(
        (delayed - plain).abs() > 0.01 * plain,
        "{delayed} vs {plain}"
    );
    // Simulations from the formation nudged, static target.
    let settle = |h: f64| {
        let eq = analysis::sampled_equilibrium(&problem, h).unwrap();
        let d = problem.formation().angles();
        let start: Vec<Vec2> = (0..7)
            .map(|i| (eq.radii[i] * 1.01) * Vec2::new((d[i] + 0.01).cos(), (d[i] + 0.01).sin()))
            .collect();
        let cfg = SimulationConfig::new(Mode::Sampled { period: h }, 600.0, 600.0).unwrap();
        let sim = Simulation::new(problem.clone(), Target::fixed(Vec2::ZERO), start, cfg)
            .unwrap()
            .with_variants(Variants {
                sampling: Sampling {
                    delay,
                    ..Sampling::default()
                },
                ..Variants::default()
            })
            .unwrap();
        let r = sim.run(&mut NoObserver).unwrap();
        r.divergence.is_none() && r.metrics.spacing_error_max < 1e-6
    };
    assert!(settle(0.9 * delayed), "unstable below the delayed boundary");
    assert!(!settle(1.1 * delayed), "stable above the delayed boundary");
}
