//! The law as the engines evaluate it: each agent's command from its own
//! local measurements, rotated back to the global frame.

use crate::problem::Problem;
use crate::variants::{AngleError, LawVariant};
use formctl_core::{ContinuousAngle, Gains, LocalFrame, LocalMeasurement, Vec2, alphahat, law};

/// The problem flattened for the reference engines: agent i's edges are
/// `offsets[i]..offsets[i + 1]`, each with its measured agent, weight and
/// desired spacing; the law's variant alongside.
#[derive(Debug, Clone)]
pub(crate) struct ClosedLoop {
    pub gains: Gains,
    /// The squared radius of the radial term (`R_i^2`, or the compensated
    /// `Rtilde_i^2`).
    pub radii_sq: Vec<f64>,
    pub angle_error: AngleError,
    /// `controller.max_speed`, `INFINITY` without a limit.
    pub max_speed: f64,
    pub offsets: Vec<usize>,
    pub measured: Vec<usize>,
    pub weight: Vec<f64>,
    pub spacing: Vec<f64>,
}

/// A sensor's perturbation of one measured vector: turned by an angle
/// (given by its cosine and sine) and scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Perturbation {
    pub cos: f64,
    pub sin: f64,
    pub scale: f64,
}

impl Perturbation {
    /// The perturbed vector.
    #[inline]
    pub fn apply(&self, v: Vec2) -> Vec2 {
        self.scale
            * Vec2::new(
                self.cos * v.x - self.sin * v.y,
                self.sin * v.x + self.cos * v.y,
            )
    }
}

/// One agent's current noise draws: its target measurement, each of its
/// edges' (edge `first_edge + m` at index `m`), and the offset of `v_0^i`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Draws<'a> {
    pub target: Perturbation,
    pub first_edge: usize,
    pub edges: &'a [Perturbation],
    pub velocity: Vec2,
}

/// Agent `agent` sits on the target: its local frame is undefined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OnTarget {
    pub agent: usize,
}

impl ClosedLoop {
    /// The loop of a simulation: its problem, its law variant, and the
    /// radii the variant holds at the simulation's mode (the compensated
    /// hold's depend on the period).
    pub fn of(sim: &super::Simulation) -> Result<Self, crate::error::SimError> {
        let variant = sim.variants().law;
        Ok(ClosedLoop::new(
            sim.problem(),
            &variant,
            variant.radii_squared(sim.problem(), &sim.config().mode)?,
        ))
    }

    /// The loop of `problem` with the variant's options; `radii_sq` from
    /// [`LawVariant::radii_squared`].
    pub fn new(problem: &Problem, variant: &LawVariant, radii_sq: Vec<f64>) -> Self {
        let t = problem.topology();
        let n = t.agents();
        ClosedLoop {
            gains: *problem.gains(),
            radii_sq,
            angle_error: variant.angle_error,
            max_speed: variant.max_speed.unwrap_or(f64::INFINITY),
            offsets: (0..=n)
                .map(|i| {
                    if i < n {
                        t.edge_range(i).start
                    } else {
                        t.edges().len()
                    }
                })
                .collect(),
            measured: t.edges().iter().map(|e| e.j).collect(),
            weight: t.edges().iter().map(|e| e.weight).collect(),
            spacing: problem.formation().spacing().to_vec(),
        }
    }

    pub fn agents(&self) -> usize {
        self.radii_sq.len()
    }

    pub fn edges(&self) -> usize {
        self.measured.len()
    }

    /// Agent i's global velocity command at positions `(xs, ys)`, target at
    /// `p0` moving with `v0`.
    ///
    /// Everything the law sees is local: the engine builds agent i's frame,
    /// expresses `p_0`, `v_0` and each neighbour in it, computes the raw
    /// `alphahat_ij` in `[0, 2pi)` from those local vectors, and lets
    /// `error` turn it into the spacing error `e_ij` the law uses (edge
    /// index, raw reading -> error; the engine tracks the continuous angle
    /// there and applies the angle-error mode). The command `u_i^i`, with
    /// the variant's radius and saturation, is rotated back to the global
    /// frame as the agent's actuators would.
    #[inline]
    pub fn command<F>(
        &self,
        i: usize,
        xs: &[f64],
        ys: &[f64],
        p0: Vec2,
        v0: Vec2,
        mut error: F,
    ) -> Result<Vec2, OnTarget>
    where
        F: FnMut(usize, f64) -> f64,
    {
        self.command_with(
            i,
            |j| Vec2::new(xs[j], ys[j]),
            p0,
            v0,
            None,
            None,
            |k, raw, _| error(k, raw),
        )
    }

    /// [`ClosedLoop::command`] in general: positions through `pos`, the
    /// agent's sensors perturbed by `noise` (its current draws), edges to
    /// agents that have left skipped (`edge_active[k] = false`). `error`
    /// receives the edge, the reading the agent makes (noisy) and the exact
    /// one (the same number without noise).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn command_with<P, F>(
        &self,
        i: usize,
        pos: P,
        p0: Vec2,
        v0: Vec2,
        noise: Option<&Draws<'_>>,
        edge_active: Option<&[bool]>,
        mut error: F,
    ) -> Result<Vec2, OnTarget>
    where
        P: Fn(usize) -> Vec2,
        F: FnMut(usize, f64, f64) -> f64,
    {
        let me = pos(i);
        let frame = LocalFrame::of_agent(me, p0).map_err(|_| OnTarget { agent: i })?;
        let exact_target = frame.measure_point(me, p0);
        let measurement = match noise {
            None => LocalMeasurement {
                target: exact_target,
                target_velocity: frame.to_local(v0),
            },
            Some(d) => LocalMeasurement {
                target: d.target.apply(exact_target),
                target_velocity: frame.to_local(v0) + d.velocity,
            },
        };
        let range = self.offsets[i]..self.offsets[i + 1];
        let f = law::spacing_factor(
            &self.gains,
            range
                .filter(|&k| edge_active.is_none_or(|a| a[k]))
                .map(|k| {
                    let j = self.measured[k];
                    let local = frame.measure_point(me, pos(j));
                    let raw = match noise {
                        None => alphahat(measurement.target, local),
                        Some(d) => {
                            alphahat(measurement.target, d.edges[k - d.first_edge].apply(local))
                        }
                    };
                    let exact = match noise {
                        None => raw,
                        Some(_) => alphahat(exact_target, local),
                    };
                    (self.weight[k], error(k, raw, exact))
                }),
        );
        let u_local = law::command_sq(&self.gains, self.radii_sq[i], &measurement, f);
        Ok(frame.to_global(law::saturate(u_local, self.max_speed)))
    }

    /// Agent i's exact local measurements (no noise), as
    /// [`ClosedLoop::command`] forms them: its frame, `p_0^i` and `v_0^i`,
    /// and each neighbour's `p_j^i` into `neighbours` (edge order); each
    /// edge's raw `alphahat_ij` is tracked into `tracked` (the branch
    /// nearest its previous value), as the engines record it.
    pub fn measure<P>(
        &self,
        i: usize,
        pos: P,
        p0: Vec2,
        v0: Vec2,
        neighbours: &mut Vec<Vec2>,
        tracked: &mut [f64],
    ) -> Result<(LocalFrame, LocalMeasurement), OnTarget>
    where
        P: Fn(usize) -> Vec2,
    {
        let me = pos(i);
        let frame = LocalFrame::of_agent(me, p0).map_err(|_| OnTarget { agent: i })?;
        let measurement = LocalMeasurement {
            target: frame.measure_point(me, p0),
            target_velocity: frame.to_local(v0),
        };
        neighbours.clear();
        let range = self.offsets[i]..self.offsets[i + 1];
        for (slot, &j) in tracked[range.clone()].iter_mut().zip(&self.measured[range]) {
            let local = frame.measure_point(me, pos(j));
            *slot = ContinuousAngle::track_near(alphahat(measurement.target, local), *slot);
            neighbours.push(local);
        }
        Ok((frame, measurement))
    }

    /// The raw `alphahat_ij` in `[0, 2pi)` of every edge, from local
    /// measurements at positions `(xs, ys)` with the target at `p0`.
    pub fn raw_alphahat(
        &self,
        xs: &[f64],
        ys: &[f64],
        p0: Vec2,
        out: &mut [f64],
    ) -> Result<(), OnTarget> {
        for i in 0..self.agents() {
            let me = Vec2::new(xs[i], ys[i]);
            let frame = LocalFrame::of_agent(me, p0).map_err(|_| OnTarget { agent: i })?;
            let target = frame.measure_point(me, p0);
            let range = self.offsets[i]..self.offsets[i + 1];
            for (slot, &j) in out[range.clone()].iter_mut().zip(&self.measured[range]) {
                *slot = alphahat(target, frame.measure_point(me, Vec2::new(xs[j], ys[j])));
            }
        }
        Ok(())
    }

    /// Continuous `alphahat` from raw readings and references: the branch of
    /// each raw reading nearest its reference.
    pub fn track_all(raw: &[f64], reference: impl Fn(usize) -> f64, out: &mut [f64]) {
        for (k, (o, &r)) in out.iter_mut().zip(raw).enumerate() {
            *o = ContinuousAngle::track_near(r, reference(k));
        }
    }
}
