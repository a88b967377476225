//! A recorded run as the animation and the viewer take it: plain slices,
//! record-major, in the global frame; and what a run adds for unicycles
//! ([`Robots`]) and barrier certificates ([`SafetyRadius`]).

use std::f64::consts::{PI, TAU};

use formctl_core::Vec2;

/// Unicycles: each agent's position is its robot's controlled point (the
/// point the law steers and every metric is of), `projection` ahead of
/// its wheel axle along its heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robots<'a> {
    /// Headings `theta` (rad), `headings[r * agents + i]` for record r,
    /// robot i, as the positions.
    pub headings: &'a [f64],
    /// `l`: the controlled point's distance ahead of the axle (length).
    pub projection: f64,
}

/// A barrier certificate's safety distance, drawn as a circle of radius
/// `distance / 2` around every agent's point: two circles touch exactly
/// when their pair is at the distance the certificate keeps, and overlap
/// when it is closer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyRadius {
    /// The distance the certificate keeps between two agents' points
    /// (length): `D_s`, plus the projection for unicycles, whose
    /// certificate acts on the controlled points.
    pub distance: f64,
    /// `D_s` as the scenario gives it (`safety.safety_radius`, length).
    pub safety_radius: f64,
    /// Unicycles: the projection `l` that `distance` adds to `D_s`.
    pub projection: Option<f64>,
}

impl SafetyRadius {
    /// The circles' radius in world units: half the distance kept.
    pub fn circle_radius(&self) -> f64 {
        0.5 * self.distance
    }

    /// A legend's short label: `safety radius D_s = 0.3 (○ radius D_s/2)`, or
    /// for unicycles `safety radius D_s + l = 0.185 (○ radius half)`.
    pub fn label(&self) -> String {
        match self.projection {
            None => format!(
                "safety radius D_s = {} (○ radius D_s/2)",
                short_number(self.distance)
            ),
            Some(_) => format!(
                "safety radius D_s + l = {} (○ radius half)",
                short_number(self.distance)
            ),
        }
    }

    /// The whole statement, for the viewer's legend.
    pub fn description(&self) -> String {
        let what = match self.projection {
            None => format!("safety radius D_s = {}", short_number(self.distance)),
            Some(l) => format!(
                "safety radius D_s + l = {} + {} = {} between controlled points",
                short_number(self.safety_radius),
                short_number(l),
                short_number(self.distance)
            ),
        };
        format!(
            "{what}: a circle of radius {} around each point, so two circles touch when a pair is exactly at the safety distance and overlap when it is closer",
            short_number(self.circle_radius())
        )
    }
}

/// `x` with at most four significant digits, trailing zeros dropped
/// (`0.18500000000000003` is `0.185`), for labels.
pub fn short_number(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `theta` wrapped to `[-pi, pi]` (unchanged when already there).
pub fn wrap_angle(theta: f64) -> f64 {
    if (-PI..=PI).contains(&theta) {
        theta
    } else {
        (theta + PI).rem_euclid(TAU) - PI
    }
}

/// A recorded run: times, the target's path and every agent's positions.
#[derive(Debug, Clone, Copy)]
pub struct RunData<'a> {
    /// Title (the scenario's name and mode, say); may be empty.
    pub title: &'a str,
    /// Record times (s), increasing.
    pub t: &'a [f64],
    /// The target's position at each record.
    pub target: &'a [Vec2],
    /// Agent positions, `positions[r * agents + i]` for record r, agent i
    /// (agent i + 1 in files).
    pub positions: &'a [Vec2],
    /// Number of agents `N`.
    pub agents: usize,
    /// The desired formation as offsets `q_i` from the target (agent i + 1
    /// at index i), drawn as a ghost around the target; may be empty.
    pub formation: &'a [Vec2],
    /// Unicycles' headings, drawn as oriented robots instead of dots;
    /// `None` for single integrators.
    pub robots: Option<Robots<'a>>,
    /// A barrier certificate's safety distance, drawn around every agent;
    /// `None` without a barrier.
    pub safety: Option<SafetyRadius>,
}

/// Why run data cannot be shown.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid run data: {0}")]
pub struct RunDataError(pub String);

impl RunData<'_> {
    /// Number of records.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Agent i's position in record r.
    pub fn position(&self, r: usize, i: usize) -> Vec2 {
        self.positions[r * self.agents + i]
    }

    /// Robot i's heading in record r (`None` for single integrators).
    pub fn heading(&self, r: usize, i: usize) -> Option<f64> {
        self.robots.map(|rb| rb.headings[r * self.agents + i])
    }

    /// Checks that the slices agree with each other.
    pub fn validate(&self) -> Result<(), RunDataError> {
        let n = self.len();
        if n == 0 {
            return Err(RunDataError("no record".into()));
        }
        if self.agents == 0 {
            return Err(RunDataError("no agent".into()));
        }
        if self.target.len() != n {
            return Err(RunDataError(format!(
                "{} target positions for {n} records",
                self.target.len()
            )));
        }
        if self.positions.len() != n * self.agents {
            return Err(RunDataError(format!(
                "{} agent positions for {n} records of {} agents",
                self.positions.len(),
                self.agents
            )));
        }
        if !self.formation.is_empty() && self.formation.len() != self.agents {
            return Err(RunDataError(format!(
                "{} formation offsets for {} agents",
                self.formation.len(),
                self.agents
            )));
        }
        if let Some(rb) = &self.robots {
            if rb.headings.len() != n * self.agents {
                return Err(RunDataError(format!(
                    "{} headings for {n} records of {} robots",
                    rb.headings.len(),
                    self.agents
                )));
            }
            if !(rb.projection.is_finite() && rb.projection > 0.0) {
                return Err(RunDataError(format!(
                    "the projection must be finite and > 0, got {}",
                    rb.projection
                )));
            }
        }
        if let Some(s) = &self.safety
            && !(s.distance.is_finite() && s.distance > 0.0)
        {
            return Err(RunDataError(format!(
                "the safety distance must be finite and > 0, got {}",
                s.distance
            )));
        }
        if self
            .t
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]).is_none_or(|o| o.is_lt()))
        {
            return Err(RunDataError("record times are not increasing".into()));
        }
        Ok(())
    }

    /// The record shown at time `t`: the last record at or before `t`
    /// (the first record before the run starts).
    pub fn record_at(&self, t: f64) -> usize {
        self.t.partition_point(|&x| x <= t).saturating_sub(1)
    }

    /// The rotation `theta` that best lays the desired formation over
    /// record r: with `e_i = p_i - p_0`, it maximises
    /// `sum_i (R(theta) q_i) . e_i`, so
    /// `theta = atan2(sum_i q_i x e_i, sum_i q_i . e_i)` (finite agents only;
    /// 0 when nothing is defined). The formation is only defined up to a
    /// rotation (the pattern turns), so this is where the ghost is drawn.
    pub fn ghost_rotation(&self, r: usize, agents: impl Iterator<Item = usize>) -> f64 {
        let p0 = self.target[r];
        let (mut cross, mut dot) = (0.0, 0.0);
        for i in agents {
            let (Some(q), e) = (self.formation.get(i), self.position(r, i) - p0) else {
                continue;
            };
            if e.x.is_finite() && e.y.is_finite() {
                cross += q.x * e.y - q.y * e.x;
                dot += q.x * e.x + q.y * e.y;
            }
        }
        if cross == 0.0 && dot == 0.0 {
            0.0
        } else {
            cross.atan2(dot)
        }
    }
}
