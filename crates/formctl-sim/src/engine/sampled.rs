//! The sampled-data closed loop \[control:local_sd\] under the true
//! zero-order hold.
//!
//! Every agent samples at `t_k = k h`, computes its command from that
//! instant's local measurements, and holds its global velocity until
//! `t_{k+1}`: the hold map is `p_i(t_{k+1}) = p_i(t_k) + (t_{k+1} - t_k)
//! u_i(t_k)`, exact, while the target follows its own trajectory in between.
//! (The paper's polar equations \[control:rho_sd\], \[control:alpha_sd\] drop
//! the second-order terms of this map; they are *not* what is simulated.)
//! `alphahat_ij` is tracked from sample to sample as an agent would: each
//! raw local reading takes the branch nearest the previous sample's value.
//! The last interval is shortened when the duration is not a whole number
//! of periods.

use super::closed_loop::{ClosedLoop, OnTarget};
use super::metrics::MetricsTracker;
use super::{Divergence, Observer, RunReport, Simulation, SolverStats, StateView};
use crate::error::SimError;
use formctl_core::{ContinuousAngle, Vec2};

/// Runs the sampled closed loop with period `h`, reporting to `observer`
/// at `t = 0`, every `record_every` samples and the end.
pub fn run(sim: &Simulation, h: f64, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
    let variant = sim.variants().law;
    let law = ClosedLoop::new(
        sim.problem(),
        &variant,
        variant.radii_squared(sim.problem(), &sim.config().mode)?,
    );
    let mode = law.angle_error;
    let n = law.agents();
    let cfg = sim.config();
    let record_every = cfg.record_every();
    let duration = cfg.duration;
    let full = (duration / h * (1.0 + 1e-12)).floor() as u64;
    let partial = duration - full as f64 * h > 1e-9 * h;
    let last_k = if partial { full + 1 } else { full };
    // t_k = k h, except that the last instant is the duration itself.
    let time_of = |k: u64| if k >= last_k { duration } else { k as f64 * h };

    let mut xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
    let mut ux = vec![0.0; n];
    let mut uy = vec![0.0; n];
    let mut alphahat = vec![0.0; law.edges()];
    law.raw_alphahat(&xs, &ys, sim.target().position(0.0), &mut alphahat)
        .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
            agent: agent + 1,
            distance: 0.0,
        })?;
    let runaway = sim.runaway_distance();
    let mut metrics = MetricsTracker::new(cfg.tolerance);
    let mut stats = SolverStats::default();
    let mut divergence = None;
    let mut observer_stopped = false;
    let mut t_end = 0.0;

    for k in 0..=last_k {
        let t = time_of(k);
        t_end = t;
        let p0 = sim.target().position(t);
        let v0 = sim.target().velocity(t);
        // Sample: every agent measures and computes its command.
        let mut failed = None;
        for i in 0..n {
            let error = |e: usize, raw: f64| {
                alphahat[e] = ContinuousAngle::track_near(raw, alphahat[e]);
                mode.from_reading(raw, alphahat[e], law.spacing[e])
            };
            match law.command(i, &xs, &ys, p0, v0, error) {
                Ok(u) => {
                    ux[i] = u.x;
                    uy[i] = u.y;
                }
                Err(OnTarget { agent }) => {
                    failed = Some(agent);
                    break;
                }
            }
        }
        if let Some(agent) = failed {
            divergence = Some(Divergence {
                t,
                agent: Some(agent + 1),
                reason: "landed on the target (its local frame is undefined)".into(),
            });
            break;
        }
        stats.rhs_evaluations += 1;
        if k % record_every == 0 || k == last_k {
            let view = StateView {
                t,
                target: p0,
                xs: &xs,
                ys: &ys,
                alphahat: &alphahat,
                problem: sim.problem(),
                angle_error: mode,
                active: None,
                robot: None,
            };
            metrics.update(&view);
            if observer.observe(&view).is_break() {
                observer_stopped = true;
                break;
            }
        }
        if k == last_k {
            break;
        }
        // Hold: constant global velocity over [t_k, t_{k+1}].
        let dt = time_of(k + 1) - t;
        let p_next = sim.target().position(t + dt);
        for i in 0..n {
            xs[i] += dt * ux[i];
            ys[i] += dt * uy[i];
        }
        stats.steps += 1;
        divergence = (0..n).find_map(|i| {
            let d = (Vec2::new(xs[i], ys[i]) - p_next).norm();
            Divergence::of_distance(t + dt, i, d, runaway)
        });
        if let Some(d) = &divergence {
            t_end = d.t;
            break;
        }
    }
    Ok(RunReport {
        robot: None,
        mode: "sampled",
        engine: "reference",
        chattering: None,
        events: Vec::new(),
        t_end,
        metrics: metrics.finish(),
        solver: stats,
        divergence,
        stopped_by_observer: observer_stopped,
    })
}
