//! A recorded run as the animation and the viewer take it: plain slices,
//! record-major, in the global frame.

use formctl_core::Vec2;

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
