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
//! of periods. With `[safety]`, the sampled commands pass the barrier
//! certificate ([`super::safety`]) before they are held.

use super::closed_loop::{ClosedLoop, OnTarget};
use super::run::{Halt, Sampler, Schedule, first_bad_agent, run_sampled};
use super::safety::SafetyFilter;
use super::source::{CommandSource, SourcedCommand, ask_all, failed};
use super::{Divergence, Observer, RunReport, Simulation, StateView};
use crate::error::SimError;
use crate::variants::AngleError;
use formctl_core::{ContinuousAngle, Vec2};

/// The single-integrator loop between two samples.
pub(crate) struct Integrators<'a> {
    sim: &'a Simulation,
    pub(crate) law: ClosedLoop,
    mode: AngleError,
    pub(crate) xs: Vec<f64>,
    pub(crate) ys: Vec<f64>,
    pub(crate) u: Vec<Vec2>,
    points: Vec<Vec2>,
    pub(crate) alphahat: Vec<f64>,
    filter: Option<SafetyFilter>,
    runaway: f64,
    /// Where the commands come from (`None`: the law, here).
    source: Option<&'a mut dyn CommandSource>,
    step: u64,
}

impl Integrators<'_> {
    /// Every agent's command from the source ([`super::source`]).
    fn sample_from_source(&mut self, t: f64, p0: Vec2, v0: Vec2) -> Result<(), Halt> {
        let Some(source) = self.source.as_deref_mut() else {
            return Ok(());
        };
        let (xs, ys) = (&self.xs, &self.ys);
        let pos = |j: usize| Vec2::new(xs[j], ys[j]);
        let answers = ask_all(
            source,
            &self.law,
            pos,
            (p0, v0),
            t,
            self.step,
            None,
            &mut self.alphahat,
        )?;
        for (i, (frame, command)) in answers.into_iter().enumerate() {
            self.u[i] = match command {
                SourcedCommand::Local(u) => frame.to_global(u),
                SourcedCommand::Unicycle(_) => {
                    let why = "a unicycle's command for a single integrator".to_string();
                    return Err(Halt::Source(failed(t, i, why)));
                }
            };
        }
        Ok(())
    }
}

impl Sampler for Integrators<'_> {
    fn sample(&mut self, t: f64, p0: Vec2, v0: Vec2, held: bool) -> Result<(), Halt> {
        let sourced = self.source.is_some();
        self.sample_from_source(t, p0, v0)?;
        self.step += 1;
        let law = &self.law;
        for i in (0..law.agents()).filter(|_| !sourced) {
            let alphahat = &mut self.alphahat;
            let mode = self.mode;
            let error = |e: usize, raw: f64| {
                alphahat[e] = ContinuousAngle::track_near(raw, alphahat[e]);
                mode.from_reading(raw, alphahat[e], law.spacing[e])
            };
            self.u[i] = law.command(i, &self.xs, &self.ys, p0, v0, error)?;
        }
        if let Some(filter) = &mut self.filter {
            for (p, (&x, &y)) in self.points.iter_mut().zip(self.xs.iter().zip(&self.ys)) {
                *p = Vec2::new(x, y);
            }
            let outcome = filter.apply(&self.points, &[], p0, &mut self.u)?;
            if held {
                filter.count(t, &self.points, outcome);
            } else {
                filter.observe(t, &self.points);
            }
        }
        Ok(())
    }

    fn view(&self, t: f64, p0: Vec2) -> StateView<'_> {
        StateView {
            t,
            target: p0,
            xs: &self.xs,
            ys: &self.ys,
            alphahat: &self.alphahat,
            problem: self.sim.problem(),
            angle_error: self.mode,
            active: None,
            robot: None,
        }
    }

    fn hold(&mut self, t: f64, dt: f64, p_next: Vec2) -> Option<Divergence> {
        // Constant global velocity over [t_k, t_{k+1}].
        for (i, u) in self.u.iter().enumerate() {
            self.xs[i] += dt * u.x;
            self.ys[i] += dt * u.y;
        }
        let (xs, ys) = (&self.xs, &self.ys);
        first_bad_agent(
            t + dt,
            xs.len(),
            p_next,
            self.runaway,
            |i| Vec2::new(xs[i], ys[i]),
            |_| true,
        )
    }
}

/// Runs the sampled closed loop with period `h`, reporting to `observer`
/// at `t = 0`, every `record_every` samples and the end.
pub fn run(sim: &Simulation, h: f64, observer: &mut dyn Observer) -> Result<RunReport, SimError> {
    run_from(sim, h, None, observer)
}

/// [`run`] with the commands from `source` when given.
pub(crate) fn run_from<'a>(
    sim: &'a Simulation,
    h: f64,
    source: Option<&'a mut dyn CommandSource>,
    observer: &mut dyn Observer,
) -> Result<RunReport, SimError> {
    let mut loop_ = Integrators::new(sim)?;
    loop_.source = source;
    let schedule = Schedule::new(sim.config().duration, h, false);
    let report = run_sampled(sim, schedule, &mut loop_, observer)?;
    Ok(RunReport {
        safety: loop_.filter.map(|f| f.report()),
        ..report
    })
}

impl<'a> Integrators<'a> {
    /// The loop at the simulation's start.
    pub(crate) fn new(sim: &'a Simulation) -> Result<Self, SimError> {
        let law = ClosedLoop::of(sim)?;
        let n = law.agents();
        let xs: Vec<f64> = sim.initial().iter().map(|p| p.x).collect();
        let ys: Vec<f64> = sim.initial().iter().map(|p| p.y).collect();
        let mut alphahat = vec![0.0; law.edges()];
        law.raw_alphahat(&xs, &ys, sim.target().position(0.0), &mut alphahat)
            .map_err(|OnTarget { agent }| SimError::AgentOnTarget {
                agent: agent + 1,
                distance: 0.0,
            })?;
        Ok(Integrators {
            sim,
            mode: law.angle_error,
            law,
            xs,
            ys,
            u: vec![Vec2::ZERO; n],
            points: vec![Vec2::ZERO; n],
            alphahat,
            filter: sim.variants().safety.map(|s| SafetyFilter::new(&s)),
            runaway: sim.runaway_distance(),
            source: None,
            step: 0,
        })
    }
}
