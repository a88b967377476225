//! Barrier certificates: the filter against its definition and against two
//! independent solvers of the same program, and the guarantee it gives
//! continuous-time single integrators.

use formctl_core::barrier::{self, Arena};
use formctl_core::{Gains, LocalFrame, Vec2};
use formctl_sim::engine::safety::{SafetyFilter, centralized_rows, local_rows};
use formctl_sim::variants::{Barrier, Safety, Variants};
use formctl_sim::{
    FormationSpec, InitialSpec, Mode, Problem, Recording, Region, SimError, Simulation,
    SimulationConfig, Target, TargetMotion, Topology, TopologyPreset, initial_positions, paper,
};
use proptest::prelude::*;

pub(crate) fn spec(barrier: Barrier, radius: f64, arena: Option<Arena>) -> Safety {
    Safety {
        barrier,
        safety_radius: radius,
        gain: 100.0,
        magnitude_limit: 0.5,
        arena,
        max_iterations: Safety::DEFAULT_MAX_ITERATIONS,
    }
}

const ARENA: Arena = Arena {
    x_min: -2.0,
    x_max: 2.0,
    y_min: -1.5,
    y_max: 1.5,
};

fn points_and_commands() -> impl Strategy<Value = (Vec<Vec2>, Vec<Vec2>)> {
    (2usize..7).prop_flat_map(|n| {
        (
            prop::collection::vec((-1.7f64..1.7, -1.2f64..1.2), n),
            prop::collection::vec((-0.4f64..0.4, -0.4f64..0.4), n),
        )
            .prop_map(|(p, u)| {
                (
                    p.into_iter().map(|(x, y)| Vec2::new(x, y)).collect(),
                    u.into_iter().map(|(x, y)| Vec2::new(x, y)).collect(),
                )
            })
    })
}

/// Hildreth's method: coordinate ascent on the dual of
/// `min 1/2 |u - uhat|^2 s.t. A u <= b`, `u = uhat - A^T lambda`,
/// `lambda >= 0`. An independent second solver (no interior point, no
/// factorisation), run to a fixed point.
pub(crate) fn hildreth(uhat: &[f64], rows: &[(Vec<f64>, f64)]) -> Vec<f64> {
    let mut lambda = vec![0.0; rows.len()];
    let mut u = uhat.to_vec();
    for _ in 0..200_000 {
        let mut change: f64 = 0.0;
        for (k, (a, b)) in rows.iter().enumerate() {
            let aa: f64 = a.iter().map(|x| x * x).sum();
            let au: f64 = a.iter().zip(&u).map(|(x, y)| x * y).sum();
            let step = ((au - b) / aa).max(-lambda[k]);
            if step != 0.0 {
                lambda[k] += step;
                for (ui, ai) in u.iter_mut().zip(a) {
                    *ui -= step * ai;
                }
                change = change.max(step.abs());
            }
        }
        if change < 1e-15 {
            break;
        }
    }
    u
}

/// The centralized rows as dense `(coefficients, bound)`, `2N` columns.
fn dense(spec: &Safety, points: &[Vec2]) -> Vec<(Vec<f64>, f64)> {
    let n = points.len();
    centralized_rows(spec, spec.safety_radius, points)
        .into_iter()
        .map(|r| {
            let mut a = vec![0.0; 2 * n];
            for (agent, c) in r.entries {
                a[2 * agent] = c.x;
                a[2 * agent + 1] = c.y;
            }
            (a, r.bound)
        })
        .collect()
}

/// The exact solution of a two-variable program: the clipped command if
/// feasible, else the best of the projections onto each row's line and
/// onto each pair of lines' intersection that satisfies every row.
fn exact_2d(uhat: Vec2, rows: &[barrier::Constraint]) -> Option<Vec2> {
    let feasible = |u: Vec2| {
        rows.iter()
            .all(|r| r.violation(u) <= 1e-9 * (1.0 + r.bound.abs()))
    };
    if feasible(uhat) {
        return Some(uhat);
    }
    let mut best: Option<Vec2> = None;
    let mut consider = |u: Vec2| {
        if feasible(u) && best.is_none_or(|b| (u - uhat).norm() < (b - uhat).norm()) {
            best = Some(u);
        }
    };
    for r in rows {
        let nn = r.normal.norm_squared();
        consider(uhat - ((r.normal.dot(uhat) - r.bound) / nn) * r.normal);
    }
    for (a, ra) in rows.iter().enumerate() {
        for rb in &rows[a + 1..] {
            let det = ra.normal.cross(rb.normal);
            if det.abs() > 1e-12 {
                let x = (ra.bound * rb.normal.y - rb.bound * ra.normal.y) / det;
                let y = (ra.normal.x * rb.bound - rb.normal.x * ra.bound) / det;
                consider(Vec2::new(x, y));
            }
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// When the clipped law command satisfies every row, the filter returns
    /// it bit for bit and says it did nothing; otherwise it changed it.
    #[test]
    fn the_law_passes_unchanged_exactly_when_no_row_is_violated(
        (points, u) in points_and_commands(),
        local in any::<bool>(),
    ) {
        let barrier = if local { Barrier::Local { sensing_radius: 1.0 } } else { Barrier::Centralized };
        let spec = spec(barrier, 0.2, Some(ARENA));
        let clipped: Vec<Vec2> = u.iter().map(|&c| barrier::clip_magnitude(c, spec.magnitude_limit)).collect();
        let target = Vec2::new(0.05, -0.02);
        let violated = if local {
            (0..points.len()).any(|i| {
                let frame = LocalFrame::of_agent(points[i], target).unwrap();
                local_rows(&spec, 0.2, 1.0, &points, i, &frame)
                    .iter()
                    .any(|(r, _)| r.violation(frame.to_local(clipped[i])) > 0.0)
            })
        } else {
            centralized_rows(&spec, 0.2, &points).iter().any(|r| r.violation(&clipped) > 0.0)
        };
        let mut filter = SafetyFilter::new(&spec);
        let mut out = u.clone();
        let outcome = filter.apply(&points, &[], target, &mut out).unwrap();
        prop_assert_eq!(outcome.active, violated);
        if !violated {
            for (a, b) in out.iter().zip(&clipped) {
                prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
                prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
            }
        } else {
            prop_assert!(out.iter().zip(&clipped).any(|(a, b)| (*a - *b).norm() > 0.0));
        }
    }

    /// The centralized solution satisfies every row and agrees with
    /// Hildreth's dual coordinate ascent to 1e-6.
    #[test]
    fn the_centralized_program_agrees_with_a_second_solver((points, u) in points_and_commands()) {
        let spec = spec(Barrier::Centralized, 0.2, Some(ARENA));
        let mut filter = SafetyFilter::new(&spec);
        let mut out = u.clone();
        let outcome = filter.apply(&points, &[], Vec2::ZERO, &mut out).unwrap();
        prop_assume!(outcome.relaxed.is_none() && !outcome.stopped);
        for r in centralized_rows(&spec, 0.2, &points) {
            prop_assert!(r.violation(&out) <= 1e-7 * (1.0 + r.bound.abs()), "row violated by {}", r.violation(&out));
        }
        let clipped: Vec<f64> = u
            .iter()
            .flat_map(|&c| { let c = barrier::clip_magnitude(c, spec.magnitude_limit); [c.x, c.y] })
            .collect();
        let second = hildreth(&clipped, &dense(&spec, &points));
        for (k, v) in out.iter().enumerate() {
            prop_assert!((v.x - second[2 * k]).abs() < 1e-6 && (v.y - second[2 * k + 1]).abs() < 1e-6,
                "agent {k}: {v:?} vs ({}, {})", second[2 * k], second[2 * k + 1]);
        }
    }

    /// Every agent's local solution satisfies its rows and is the exact
    /// solution of its two-variable program (enumerated active sets), to
    /// 1e-6.
    #[test]
    fn each_local_program_agrees_with_its_exact_solution((points, u) in points_and_commands()) {
        let sensing = 0.9;
        let spec = spec(Barrier::Local { sensing_radius: sensing }, 0.2, Some(ARENA));
        let target = Vec2::new(-0.03, 0.07);
        let mut filter = SafetyFilter::new(&spec);
        let mut out = u.clone();
        let outcome = filter.apply(&points, &[], target, &mut out).unwrap();
        prop_assume!(outcome.relaxed.is_none() && !outcome.stopped);
        for i in 0..points.len() {
            let frame = LocalFrame::of_agent(points[i], target).unwrap();
            let rows: Vec<_> = local_rows(&spec, 0.2, sensing, &points, i, &frame)
                .into_iter()
                .map(|(r, _)| r)
                .collect();
            let own = frame.to_local(out[i]);
            for r in &rows {
                prop_assert!(r.violation(own) <= 1e-7 * (1.0 + r.bound.abs()));
            }
            let clipped = frame.to_local(barrier::clip_magnitude(u[i], spec.magnitude_limit));
            if let Some(exact) = exact_2d(clipped, &rows) {
                prop_assert!((own - exact).norm() < 1e-6, "agent {i}: {own:?} vs {exact:?}");
            }
        }
    }
}

/// The hexagon of `scenarios/polygon-chain.toml` (six agents settling on one
/// circle of radius 2, overtaking one another on it: they pass within 1e-8
/// without a barrier), continuous mode.
pub(crate) fn polygon_chain(duration: f64, output_interval: f64) -> Simulation {
    let topology = Topology::preset(TopologyPreset::Chain, 6).unwrap();
    let gains = Gains::new(0.5, 1.0, 1.0, 1.1).unwrap();
    let formation = FormationSpec::Points(formctl_sim::presets::polygon(6, 2.0).unwrap());
    let problem = Problem::new(gains, topology, &formation).unwrap();
    let spec = InitialSpec::Random {
        region: Region::Disk { radius: 5.0 },
        seed: 11,
        stream: 0,
    };
    let initial = initial_positions(&spec, 6, Vec2::ZERO).unwrap();
    let target = Target::new(TargetMotion::Static { start: Vec2::ZERO }).unwrap();
    let mode = Mode::Continuous {
        rtol: 1e-9,
        atol: 1e-12,
    };
    let config = SimulationConfig::new(mode, duration, output_interval).unwrap();
    Simulation::new(problem, target, initial, config).unwrap()
}

pub(crate) fn with_safety(sim: Simulation, safety: Safety) -> Result<Simulation, SimError> {
    sim.with_variants(Variants {
        safety: Some(safety),
        ..Variants::default()
    })
}

fn closest_recorded(rec: &Recording) -> f64 {
    let mut best = f64::INFINITY;
    for r in 0..rec.len() {
        for i in 0..rec.agents {
            for j in i + 1..rec.agents {
                best = best.min((rec.position(r, i) - rec.position(r, j)).norm());
            }
        }
    }
    best
}

/// In continuous time the certificate keeps every pair at least `D_s`
/// apart: checked at every accepted step and at outputs every 10 ms, on the
/// scenario whose agents otherwise pass within 1e-8, both forms.
#[test]
fn continuous_single_integrators_never_come_closer_than_the_radius() {
    let radius = 0.6;
    let bare = polygon_chain(30.0, 0.01);
    let mut rec = Recording::default();
    bare.run(&mut rec).unwrap();
    assert!(
        closest_recorded(&rec) < 0.1,
        "without a barrier they pass close"
    );
    for barrier in [
        Barrier::Centralized,
        Barrier::Local {
            sensing_radius: 2.0,
        },
    ] {
        let safety = Safety {
            magnitude_limit: f64::INFINITY,
            ..spec(barrier, radius, None)
        };
        let sim = with_safety(polygon_chain(30.0, 0.01), safety).unwrap();
        let mut rec = Recording::default();
        let report = sim.run(&mut rec).unwrap();
        assert_eq!(report.engine, "reference");
        assert!(report.divergence.is_none(), "{:?}", report.divergence);
        let s = report.safety.expect("a barrier run reports its filter");
        assert!(s.steps > 100 && s.active_steps > 0, "{s:?}");
        assert_eq!(s.infeasible_steps, 0);
        let recorded = closest_recorded(&rec);
        assert!(
            s.min_distance >= radius * (1.0 - 1e-6) && recorded >= radius * (1.0 - 1e-6),
            "{}: closest {} at steps, {recorded} at outputs, radius {radius}",
            barrier.name(),
            s.min_distance
        );
        assert!(s.min_distance <= recorded);
    }
}

/// The barrier's refusals name their keys.
#[test]
fn bad_barrier_settings_are_refused_with_the_key() {
    let sim = || paper::simulation(Mode::Sampled { period: 0.1 });
    let base = spec(Barrier::Centralized, 0.2, None);
    let cases: Vec<(Safety, &str)> = vec![
        (
            Safety {
                safety_radius: 0.0,
                ..base
            },
            "safety.safety_radius",
        ),
        (
            Safety {
                safety_radius: -1.0,
                ..base
            },
            "safety.safety_radius",
        ),
        (
            Safety {
                safety_radius: 1.2,
                ..base
            },
            "safety.safety_radius",
        ),
        (
            Safety {
                gain: f64::NAN,
                ..base
            },
            "safety.barrier_gain",
        ),
        (
            Safety {
                magnitude_limit: 0.0,
                ..base
            },
            "safety.magnitude_limit",
        ),
        (
            Safety {
                barrier: Barrier::Local {
                    sensing_radius: 0.1,
                },
                ..base
            },
            "safety.sensing_radius",
        ),
        (
            Safety {
                arena: Some(Arena {
                    x_min: 1.0,
                    x_max: -1.0,
                    y_min: -1.0,
                    y_max: 1.0,
                }),
                ..base
            },
            "safety.arena",
        ),
    ];
    for (safety, key) in cases {
        match with_safety(sim(), safety) {
            Err(SimError::InvalidValue { field, .. } | SimError::Unsupported { field, .. }) => {
                assert_eq!(field, key, "{safety:?}")
            }
            other => panic!("{safety:?}: {other:?}"),
        }
    }
    // The Big Dipper's closest pair is 1.13 apart: a radius of 1 fits.
    let closest = paper::problem().formation().closest_pair().unwrap().0;
    assert!((1.0..1.2).contains(&closest), "{closest}");
}
