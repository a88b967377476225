//! The engines' edge cases against hand computations: why and when a run
//! stops (run-away, a non-finite state, an agent landing on the target,
//! each with its time, agent and reason), and the sampled engine's
//! shortened last interval.
//!
//! The reference problem: agent 1 measures agent 2, agent 2 measures
//! nobody, so agent 2's spacing factor is `c` and its radius obeys a law of
//! its own, in closed form for the continuous loop,
//! `s' = 2 lambda gamma c s (R^2 - s)` (`s = rho^2`), and exactly for the
//! hold, `s_{k+1} = s_k [(1 + a_k)^2 + b^2]`, `a_k = h lambda gamma c (R^2 -
//! s_k)`, `b = h lambda mu c`. With `c < 0` and agent 2 outside `R`, it
//! runs away (in finite time, continuously), while agent 1, started on its
//! circle, stays near it.

use formctl_core::{Gains, Vec2, wrap_to_pi, wrap_to_two_pi};
use formctl_sim::engine::{Divergence, Recording};
use formctl_sim::{
    Edge, FormationSpec, Mode, Problem, Simulation, SimulationConfig, Target, TargetMotion,
    Topology,
};

const R1: f64 = 1.0;
const R2: f64 = 1.0;

fn lone_pair(g: Gains) -> Problem {
    let t = Topology::new(
        2,
        [Edge {
            i: 0,
            j: 1,
            weight: 1.0,
        }],
    )
    .unwrap();
    Problem::new(
        g,
        t,
        &FormationSpec::Polar {
            radii: vec![R1, R2],
            angles: vec![0.0, 2.0],
        },
    )
    .unwrap()
}

/// Agent 1 on its circle, agent 2 at distance `rho2` (outside its R = 1).
fn start(rho2: f64) -> Vec<Vec2> {
    vec![Vec2::new(0.0, R1), Vec2::new(rho2, 0.0)]
}

fn run(
    p: &Problem,
    mode: Mode,
    (duration, dt): (f64, f64),
    rho2: f64,
    runaway: Option<f64>,
) -> (Recording, Option<Divergence>, Simulation) {
    let mut cfg = SimulationConfig::new(mode, duration, dt).unwrap();
    if let Some(f) = runaway {
        cfg.runaway_factor = f;
    }
    let sim = Simulation::new(p.clone(), Target::fixed(Vec2::ZERO), start(rho2), cfg).unwrap();
    let mut rec = Recording::default();
    let report = sim.run(&mut rec).unwrap();
    assert!(report.t_end <= duration);
    (rec, report.divergence, sim)
}

/// The gains of the run-away: `c < 0` makes `f_2 = c` negative; `mu`
/// small keeps agent 1's tangential motion small.
fn runaway_gains() -> Gains {
    Gains::new(1.0, 1.0, 0.01, -1.0).unwrap()
}

/// Agent 2's radius under the hold, step by step, until it leaves `[0,
/// limit]` or stops being finite: `(samples, why)`.
fn hold_escape(g: &Gains, h: f64, rho0: f64, limit: f64) -> (u64, &'static str) {
    let (kappa, b) = (
        h * g.lambda() * g.gamma() * g.c(),
        h * g.lambda() * g.mu() * g.c(),
    );
    let mut rho = rho0;
    for k in 1..1000 {
        let a = kappa * (R2 * R2 - rho * rho);
        rho *= (1.0 + a).hypot(b);
        if !rho.is_finite() {
            return (k, "non-finite");
        }
        if rho > limit {
            return (k, "ran away");
        }
    }
    panic!("no escape");
}

/// The run-away distance of these runs: `factor * max(R_max, rho2)`.
fn runaway_distance(factor: f64, rho2: f64) -> f64 {
    factor * rho2.max(R1).max(R2)
}

#[test]
fn continuous_runaway_at_the_closed_forms_time() {
    let g = runaway_gains();
    let p = lone_pair(g);
    let continuous = Mode::Continuous {
        rtol: 1e-10,
        atol: 1e-12,
    };
    let (rec, d, sim) = run(&p, continuous, (10.0, 0.01), 3.0, None);
    let d = d.expect("agent 2 runs away");
    let limit = sim.runaway_distance();
    assert_eq!(limit, runaway_distance(1e3, 3.0));
    // s(t) = R^2 s0 / (s0 - (s0 - R^2) e^{k t}), k = 2 lambda gamma |c| R^2:
    // s reaches D^2 at t_D = ln(s0 (D^2 - R^2) / (D^2 (s0 - R^2))) / k.
    let (s0, r2, d2) = (9.0, R2 * R2, limit * limit);
    let k = 2.0 * g.lambda() * g.gamma() * g.c().abs() * r2;
    let t_d = (s0 * (d2 - r2) / (d2 * (s0 - r2))).ln() / k;
    assert_eq!(d.agent, Some(2), "{d:?}");
    assert!(d.reason.contains("ran away"), "{d:?}");
    // Detected at the first accepted step beyond t_D (the blow-up is
    // steep there, so steps are short).
    assert!(
        d.t >= t_d - 1e-9 && d.t < t_d + 1e-3,
        "t = {} vs closed form {t_d}",
        d.t
    );
    // The reason's distance is beyond the limit it states.
    let nums: Vec<f64> = d
        .reason
        .split(|c: char| c.is_whitespace() || c == ':')
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(nums.len(), 2, "{}", d.reason);
    assert!(
        nums[0] > nums[1] && (nums[1] - limit).abs() < 1e-6 * limit,
        "{}",
        d.reason
    );
    // Recorded states stop before it, all within the limit.
    assert!(rec.t.iter().all(|&t| t <= d.t));
    assert!(
        rec.positions
            .iter()
            .all(|q| q.is_finite() && q.norm() <= limit)
    );
}

#[test]
fn sampled_runaway_at_the_hold_maps_sample() {
    let g = runaway_gains();
    let p = lone_pair(g);
    let h = 0.1;
    let (rec, d, sim) = run(&p, Mode::Sampled { period: h }, (10.0, h), 3.0, None);
    let d = d.expect("agent 2 runs away");
    let (k, why) = hold_escape(&g, h, 3.0, sim.runaway_distance());
    assert_eq!(why, "ran away");
    assert_eq!(d.agent, Some(2), "{d:?}");
    assert!(d.reason.contains("ran away"), "{d:?}");
    assert!(
        (d.t - k as f64 * h).abs() < 1e-12,
        "t = {} vs sample {k}",
        d.t
    );
    // Every sample before it was recorded, the last one at (k - 1) h.
    assert_eq!(rec.len() as u64, k);
    assert!((rec.t[rec.len() - 1] - (k - 1) as f64 * h).abs() < 1e-12);
}

/// With the run-away distance out of reach (factor 1e300), the hold's
/// blow-up overflows: agent 2's state becomes non-finite at the sample the
/// hold map predicts. (From distance 2 the radius passes 3.6e130 at sample
/// 8, where its square is still finite, and the next hold overflows.)
#[test]
fn sampled_non_finite_state_is_reported_at_its_sample() {
    let g = runaway_gains();
    let p = lone_pair(g);
    let h = 0.1;
    let (rec, d, sim) = run(&p, Mode::Sampled { period: h }, (10.0, h), 2.0, Some(1e300));
    let d = d.expect("agent 2 blows up");
    let (k, why) = hold_escape(&g, h, 2.0, sim.runaway_distance());
    assert_eq!(why, "non-finite");
    assert_eq!(d.agent, Some(2), "{d:?}");
    assert!(d.reason.contains("non-finite"), "{d:?}");
    assert!(
        (d.t - k as f64 * h).abs() < 1e-12,
        "t = {} vs sample {k}",
        d.t
    );
    assert!(rec.positions.iter().all(|q| q.is_finite()));
}

/// The continuous loop's finite-time blow-up, with the run-away distance
/// out of reach: the run stops at the blow-up time of the closed form,
/// `t* = ln(s0 / (s0 - R^2)) / k`, with agent 2 named or the integrator's
/// failure reported, and nothing non-finite recorded. (Today the
/// integrator's step size underflows at `t*`; the divergence is dated at
/// the last output instant reached before it, at most one output interval
/// early, and names no agent.)
#[test]
fn continuous_blow_up_is_reported_at_the_closed_forms_time() {
    let g = runaway_gains();
    let p = lone_pair(g);
    let continuous = Mode::Continuous {
        rtol: 1e-10,
        atol: 1e-12,
    };
    let (rec, d, _) = run(&p, continuous, (10.0, 0.01), 3.0, Some(1e300));
    let d = d.expect("agent 2 blows up");
    let (s0, r2) = (9.0, R2 * R2);
    let k = 2.0 * g.lambda() * g.gamma() * g.c().abs() * r2;
    let t_star = (s0 / (s0 - r2)).ln() / k;
    assert!(
        d.t > t_star - 0.01 - 1e-12 && d.t < t_star + 1e-6,
        "t = {} vs blow-up at {t_star}: {d:?}",
        d.t
    );
    assert!(
        (d.agent == Some(2) && d.reason.contains("non-finite"))
            || (d.agent.is_none() && d.reason.contains("integrator")),
        "{d:?}"
    );
    assert!(rec.positions.iter().all(|q| q.is_finite()));
}

/// An agent that lands exactly on the target: with `c = 0` agent 2 (who
/// measures nobody) only copies the target's velocity, `u_2 = v_0`. The
/// target goes from the origin to (1, 0) and back at speed 1; agent 2,
/// at (-2, 0), holds `v_0(0) = (1, 0)` for `h = 2` and arrives at the
/// origin just as the target returns there. (Both frames are axis-aligned,
/// so every rotation is exact.) The next sample cannot be taken.
#[test]
fn sampled_agent_landing_on_the_target_is_reported() {
    let g = Gains::new(0.01, 1.0, 1.0, 0.0).unwrap();
    let p = lone_pair(g);
    let target = Target::new(TargetMotion::Waypoints {
        points: vec![Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::ZERO],
        speed: 1.0,
    })
    .unwrap();
    assert_eq!(target.position(2.0), Vec2::ZERO);
    assert_eq!(target.velocity(0.0), Vec2::new(1.0, 0.0));
    let cfg = SimulationConfig::new(Mode::Sampled { period: 2.0 }, 6.0, 2.0).unwrap();
    let sim = Simulation::new(
        p,
        target,
        vec![Vec2::new(0.0, 1.0), Vec2::new(-2.0, 0.0)],
        cfg,
    )
    .unwrap();
    let mut rec = Recording::default();
    let d = sim
        .run(&mut rec)
        .unwrap()
        .divergence
        .expect("agent 2 lands on the target");
    assert_eq!(d.agent, Some(2), "{d:?}");
    assert!(d.reason.contains("target"), "{d:?}");
    assert_eq!(d.t, 2.0);
    assert_eq!(rec.t, vec![0.0]);
}

/// A duration that is not a whole number of periods: samples at 0, h, 2h,
/// 3h, then a hold of only `duration - 3h` to the end. The hold is written
/// out here in global coordinates ([control:global]) from the recorded
/// sample before it; a full hold of `h` would land elsewhere.
#[test]
fn sampled_last_interval_is_shortened() {
    let g = Gains::new(0.6, 1.1, -0.8, 1.3).unwrap();
    let p = lone_pair(g);
    let (h, duration) = (0.3, 1.0);
    let target = Target::new(TargetMotion::Linear {
        start: Vec2::new(0.5, -0.2),
        velocity: Vec2::new(0.3, 0.1),
    })
    .unwrap();
    let cfg = SimulationConfig::new(Mode::Sampled { period: h }, duration, h).unwrap();
    let init = vec![Vec2::new(1.3, 0.4), Vec2::new(-0.9, 1.7)];
    let sim = Simulation::new(p.clone(), target.clone(), init, cfg).unwrap();
    let mut rec = Recording::default();
    let report = sim.run(&mut rec).unwrap();
    assert!(report.divergence.is_none());
    let times = [0.0, 0.3, 0.6, 0.8999999999999999, 1.0];
    assert_eq!(rec.len(), 5);
    for (a, b) in rec.t.iter().zip(times) {
        assert!((a - b).abs() < 1e-15, "{:?}", rec.t);
    }
    assert_eq!(rec.t[4], duration);
    assert_eq!(report.t_end, duration);

    // The hold from the sample at 3h, by hand.
    let r = 3;
    let t = rec.t[r];
    let p0 = target.position(t);
    let v0 = target.velocity(t);
    let radii = [R1, R2];
    let d12 = wrap_to_two_pi(2.0 - 0.0);
    let angle = |q: Vec2| (q.y - p0.y).atan2(q.x - p0.x);
    let (q1, q2) = (rec.position(r, 0), rec.position(r, 1));
    // alphahat_12 on the branch nearest the recorded value.
    let raw = wrap_to_two_pi(angle(q2) - angle(q1));
    let alpha = rec.alphahat(r, 0) + wrap_to_pi(raw - rec.alphahat(r, 0));
    assert!(
        (alpha - rec.alphahat(r, 0)).abs() < 1.0,
        "tracked at the sample"
    );
    let f = [g.c() + g.mu() * (alpha - d12).tanh(), g.c()];
    let u = |i: usize, q: Vec2| {
        let pi0 = p0 - q;
        let l = radii[i] * radii[i] - pi0.norm_squared();
        let gl = g.gamma() * l;
        Vec2::new(
            -g.lambda() * f[i] * (gl * pi0.x - g.mu() * pi0.y) + v0.x,
            -g.lambda() * f[i] * (g.mu() * pi0.x + gl * pi0.y) + v0.y,
        )
    };
    let dt = duration - t;
    assert!((dt - 0.1).abs() < 1e-12);
    for (i, q) in [q1, q2].into_iter().enumerate() {
        let expected = q + dt * u(i, q);
        let got = rec.position(4, i);
        assert!(
            (got - expected).norm() < 1e-12,
            "agent {}: {got:?} vs {expected:?}",
            i + 1
        );
        let full = q + h * u(i, q);
        assert!((got - full).norm() > 1e-3, "a full hold lands elsewhere");
    }
    // The target is on its own path at the end.
    assert_eq!(rec.target[4], target.position(duration));
}
