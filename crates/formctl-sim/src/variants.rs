//! Beyond the paper's law: how the spacing error is formed, a sampled law
//! without the radius bias, actuator saturation — and (in later fields)
//! what real robots add.
//!
//! A [`Variants`] travels with a simulation; its default is the paper's law
//! exactly, and every engine gives bit-identical results for a default
//! `Variants` and for a simulation built without one.

use crate::config::Mode;
use crate::error::SimError;
use crate::problem::Problem;
pub use formctl_core::AngleError;
use formctl_core::law;

/// The law's variants, as the scenario's `[controller]` keys give them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LawVariant {
    /// `controller.angle_error`: how `e_ij` is formed from `alphahat_ij`.
    pub angle_error: AngleError,
    /// `controller.compensate_hold`: in sampled mode, every agent uses
    /// `Rtilde_i^2 = R_i^2 - (1 - sqrt(1 - b^2)) / (h lambda gamma c)` in
    /// place of `R_i^2`, so that the hold map settles at `R_i` itself.
    /// Ignored (with a warning from the scenario layer) in continuous mode.
    pub compensate_hold: bool,
    /// `controller.max_speed`: the norm of every agent's commanded velocity
    /// (feed-forward included) is clipped to this (length/s); `None` for no
    /// limit.
    pub max_speed: Option<f64>,
}

impl LawVariant {
    /// Whether this is the paper's law.
    pub fn is_paper(&self) -> bool {
        *self == LawVariant::default()
    }

    /// Checks the variant against the problem and the mode: a finite
    /// positive `max_speed`; for `compensate_hold` in sampled mode,
    /// `|h lambda mu c| < 1`, `c > 0` and every `Rtilde_i^2 > 0`.
    pub fn validate(&self, problem: &Problem, mode: &Mode) -> Result<(), SimError> {
        if let Some(v) = self.max_speed
            && !(v.is_finite() && v > 0.0)
        {
            return Err(SimError::InvalidValue {
                field: "controller.max_speed".into(),
                value: v,
                reason: "the speed limit must be a finite number > 0".into(),
            });
        }
        if self.compensate_hold
            && let Mode::Sampled { period } = mode
        {
            self.compensated_radii_squared(problem, *period)?;
        }
        Ok(())
    }

    /// The squared radii the radial term uses in sampled mode with period
    /// `period`: `R_i^2`, or `Rtilde_i^2` with compensation.
    pub fn radii_squared(&self, problem: &Problem, mode: &Mode) -> Result<Vec<f64>, SimError> {
        match mode {
            Mode::Sampled { period } if self.compensate_hold => {
                self.compensated_radii_squared(problem, *period)
            }
            _ => Ok(problem.formation().radii().iter().map(|r| r * r).collect()),
        }
    }

    fn compensated_radii_squared(
        &self,
        problem: &Problem,
        period: f64,
    ) -> Result<Vec<f64>, SimError> {
        let g = problem.gains();
        let b = period * g.lambda() * g.mu() * g.c();
        if law::hold_lift(g, period).is_none() {
            return Err(SimError::InvalidValue {
                field: "controller.compensate_hold".into(),
                value: b,
                reason: format!(
                    "the compensated hold needs c > 0 and |b| = |h lambda mu c| < 1 (simulation.period, controller.lambda, controller.mu, controller.c); here b = {b}"
                ),
            });
        }
        problem
            .formation()
            .radii()
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                law::compensated_radius_squared(g, r, period).map_err(|_| SimError::InvalidValue {
                    field: "controller.compensate_hold".into(),
                    value: r,
                    reason: format!(
                        "agent {}'s compensated radius Rtilde^2 = R^2 - (1 - sqrt(1 - b^2)) / (h lambda gamma c) is not positive (R = {r}, lift {}): the radius is too small for simulation.period",
                        i + 1,
                        law::hold_lift(g, period).unwrap_or(f64::NAN)
                    ),
                })
            })
            .collect()
    }
}

/// Gaussian measurement noise (`[noise]`): what an agent's sensors add.
///
/// Each measured vector (`p_0^i`, every `p_j^i`) is turned by an angle of
/// standard deviation `bearing` and scaled by `1 + n` with `n` of standard
/// deviation `range`; each component of `v_0^i` gets an offset of standard
/// deviation `target_velocity`. Draws come from ChaCha8 seeded with `seed`,
/// one stream per agent (stream `i` for agent `i + 1`), in a fixed order:
/// the target's `(bearing, range)`, every measured neighbour's in edge order,
/// then the velocity's `(x, y)`. Sampled mode draws at every sample of the
/// agent; continuous mode every `interval` seconds, held in between (the
/// integrator stops at every draw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Bearing noise (rad, standard deviation, `>= 0`).
    pub bearing: f64,
    /// Relative range noise (standard deviation of `n` in `1 + n`, `>= 0`).
    pub range: f64,
    /// Target-velocity noise (length/s, standard deviation per component,
    /// `>= 0`).
    pub target_velocity: f64,
    /// The seed (recorded in every output).
    pub seed: u64,
    /// Continuous mode: the time between draws (s, `> 0`).
    pub interval: f64,
}

impl Noise {
    /// Whether every standard deviation is zero (then the noise changes
    /// nothing and is not drawn).
    pub fn is_zero(&self) -> bool {
        self.bearing == 0.0 && self.range == 0.0 && self.target_velocity == 0.0
    }
}

/// When each agent samples, in sampled mode (`simulation.phases`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Phases {
    /// Every agent samples at `k h` (the paper).
    #[default]
    Aligned,
    /// Agent i samples at `phi_i + k h`, `phi_i` uniform in `[0, h)` drawn
    /// with `simulation.sampling_seed` (stream `N + 1`).
    Random,
    /// Given offsets `phi_i` in `[0, h)`, one per agent.
    Given(Vec<f64>),
}

/// The sampled loop's timing stresses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sampling {
    /// `simulation.delay` (s, `0 <= delay <= period`): the command computed
    /// from the sample at `t` is applied from `t + delay`; until then the
    /// previous command is held (computation and actuation delay).
    pub delay: f64,
    /// `simulation.phases`.
    pub phases: Phases,
    /// `simulation.jitter`: a fraction `< 1` of `h`; each sample instant
    /// moves by a uniform draw in `[-jitter h / 2, jitter h / 2]`.
    pub jitter: f64,
    /// `simulation.sampling_seed`: the seed of random phases and jitter
    /// (ChaCha8; agent i's jitter on stream i, the phases on stream N).
    pub seed: u64,
}

impl Sampling {
    /// Whether every agent samples at `k h` with no delay (the paper's
    /// synchronous zero-order hold).
    pub fn is_synchronous(&self) -> bool {
        self.delay == 0.0
            && self.jitter == 0.0
            && match &self.phases {
                Phases::Aligned => true,
                Phases::Random => false,
                Phases::Given(_) => false,
            }
    }
}

/// What happens to an agent in an `[[events]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// The agent stops moving and stays measurable.
    Stop,
    /// The agent disappears: the edges to and from it are dropped.
    Remove,
}

impl EventKind {
    /// `"stop"` or `"remove"`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Stop => "stop",
            EventKind::Remove => "remove",
        }
    }
}

/// One `[[events]]` entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentEvent {
    /// When (s, within the run).
    pub t: f64,
    /// The agent (0-based).
    pub agent: usize,
    /// What happens.
    pub kind: EventKind,
}

/// How unicycles start turned (`initial.headings`,
/// `initial.random.headings`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Headings {
    /// Every robot faces the target's start: `theta_i = atan2(p_0 - a_i)`,
    /// `a_i` its axle (the default).
    #[default]
    FacingTarget,
    /// Given headings (rad), one per robot.
    Given(Vec<f64>),
    /// Uniform in `[-pi, pi)`, drawn from the initial positions' seed on
    /// stream [`HEADING_STREAM`]` + stream` (see
    /// [`crate::initial::initial_headings`]).
    Random {
        /// The positions' seed (`initial.random.seed`).
        seed: u64,
        /// The positions' stream (0 for a single run, the run's index in a
        /// batch).
        stream: u64,
    },
}

/// The most agents a barrier certificate is posed for (it has a row for
/// every pair).
pub const MAX_BARRIER_AGENTS: usize = 256;

/// The ChaCha8 stream offset of random headings: the positions of run `s`
/// use stream `s`, its headings stream `HEADING_STREAM + s`, so the two
/// never share draws and adding headings changes no position.
pub const HEADING_STREAM: u64 = 1 << 62;

/// What the agents are (`[robot]`): the paper's single integrators, or
/// differential-drive unicycles whose controlled point, `projection` ahead
/// of the axle, is the law's agent.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum RobotModel {
    /// `p_i' = u_i` (the paper; the default).
    #[default]
    SingleIntegrator,
    /// Unicycles `(x, y, theta)`: the initial positions are the axles, the
    /// controlled points `l (cos theta, sin theta)` ahead of them; the law's
    /// command for the point is mapped to `(v, omega)` and limited (see
    /// `formctl_core::robot`). Reference engines only.
    Unicycle {
        /// Projection and limits (what the robot's own controller enforces).
        robot: formctl_core::Unicycle,
        /// Initial headings.
        headings: Headings,
        /// How a sampled run moves a robot over one hold.
        stepping: Stepping,
        /// A testbed's robots (`robot.profile`): what its simulator does to
        /// each command and how it judges the run (`None`: no testbed).
        testbed: Option<TestbedRobots>,
    },
}

/// A testbed's robots as a scenario sets them (`robot.profile`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestbedRobots {
    /// The testbed: its simulator's rules, with the scenario's robot keys
    /// (limits, wheels) in place of the profile's where given.
    pub testbed: formctl_core::Testbed,
    /// The fraction the robot's own limits stay below the testbed's
    /// (`robot.limit_margin`): the robot enforces `(1 - margin)` of each.
    pub margin: f64,
}

impl TestbedRobots {
    /// The default `robot.limit_margin`: 0.1% below each limit. Rounding in
    /// the simulator's formulas moves a command by ~1e-16 relative; 1e-3
    /// clears that by twelve orders of magnitude and costs 0.1% of speed.
    pub const DEFAULT_MARGIN: f64 = 1e-3;
}

/// How a sampled unicycle run moves a robot over one hold
/// (`simulation.stepping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Stepping {
    /// The exact circular arc of the held `(v, omega)` (the default).
    #[default]
    Exact,
    /// The Robotarium simulator's step: one Euler step of the held
    /// `(v, omega)` and the heading wrapped by `atan2(sin, cos)`
    /// ([`formctl_core::testbed::euler`]). Runs take whole periods only.
    Euler,
}

impl Stepping {
    /// `"exact"` or `"euler"`.
    pub fn name(self) -> &'static str {
        match self {
            Stepping::Exact => "exact",
            Stepping::Euler => "euler",
        }
    }
}

/// How the barrier certificate's quadratic programs are posed
/// (`safety.barrier`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Barrier {
    /// One program over every agent's velocity, every pair and wall row
    /// (the Robotarium's form).
    Centralized,
    /// One program per agent over its own velocity: half of each pair's row
    /// for every agent it senses within `sensing_radius` (from that
    /// agent's position in its own local frame), and its wall rows.
    Local {
        /// How far an agent senses others (length, `> safety_radius`).
        sensing_radius: f64,
    },
}

impl Barrier {
    /// `"centralized"` or `"local"`.
    pub fn name(&self) -> &'static str {
        match self {
            Barrier::Centralized => "centralized",
            Barrier::Local { .. } => "local",
        }
    }
}

/// `[safety]`: barrier certificates that keep the agents apart
/// (`formctl_core::barrier`). The law's command is clipped to
/// `magnitude_limit`, then replaced by the closest command that satisfies
/// every row. For unicycles the rows are the controlled points', with the
/// radius `safety_radius + projection` (the Robotarium's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// How the programs are posed.
    pub barrier: Barrier,
    /// `D_s` (length, `> 0`): the distance the certificate keeps between
    /// agents (unicycles: plus the projection).
    pub safety_radius: f64,
    /// `gamma_b` (1 / (length^4 s), `> 0`): how fast agents may close in.
    pub gain: f64,
    /// The law's command is first clipped to this speed (length/s;
    /// `INFINITY` for none).
    pub magnitude_limit: f64,
    /// Walls (`None`: none).
    pub arena: Option<formctl_core::barrier::Arena>,
    /// The most interior-point iterations one program may take (Clarabel
    /// here, cvxopt in the exported script). A solve that hits it is
    /// polished, checked, or relaxed ([`crate::engine::safety`]).
    pub max_iterations: u32,
}

impl Safety {
    /// The Robotarium's `gamma_b`
    /// (`create_single_integrator_barrier_certificate`'s `barrier_gain`).
    pub const ROBOTARIUM_GAIN: f64 = 100.0;
    /// The Robotarium's `magnitude_limit` (m/s).
    pub const ROBOTARIUM_MAGNITUDE_LIMIT: f64 = 0.2;
    /// The default iteration limit: cvxopt's own default (`maxiters`);
    /// Clarabel takes 10 to 30 iterations on these programs.
    pub const DEFAULT_MAX_ITERATIONS: u32 = 100;

    /// The radius the rows use for points `projection` ahead of their
    /// axles (0 for single integrators): `safety_radius + projection`.
    pub fn point_radius(&self, projection: f64) -> f64 {
        self.safety_radius + projection
    }
}

impl RobotModel {
    /// `"single-integrator"` or `"unicycle"`.
    pub fn name(&self) -> &'static str {
        match self {
            RobotModel::SingleIntegrator => "single-integrator",
            RobotModel::Unicycle { .. } => "unicycle",
        }
    }

    /// The unicycle model, if any.
    pub fn unicycle(&self) -> Option<&formctl_core::Unicycle> {
        match self {
            RobotModel::SingleIntegrator => None,
            RobotModel::Unicycle { robot, .. } => Some(robot),
        }
    }
}

/// Everything a simulation may add to the paper's setting.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Variants {
    /// The law's variants.
    pub law: LawVariant,
    /// Measurement noise (`None`: exact measurements).
    pub noise: Option<Noise>,
    /// Sampled mode's timing.
    pub sampling: Sampling,
    /// Agents that stop or disappear, in time order.
    pub events: Vec<AgentEvent>,
    /// What the agents are (`[robot]`).
    pub robot: RobotModel,
    /// Barrier certificates (`None`: `safety.barrier = "none"`, the paper).
    pub safety: Option<Safety>,
}

impl Variants {
    /// Whether this is the paper's setting exactly.
    pub fn is_paper(&self) -> bool {
        self.law.is_paper()
            && self.has_no_stress()
            && self.robot == RobotModel::SingleIntegrator
            && self.safety.is_none()
    }

    /// Whether nothing beyond the law's variant is asked for: no noise (or
    /// zero noise), synchronous sampling, no events.
    pub fn has_no_stress(&self) -> bool {
        self.noise.is_none_or(|n| n.is_zero())
            && self.sampling.is_synchronous()
            && self.events.is_empty()
    }

    /// Checks everything against the problem and the mode; errors name the
    /// scenario key.
    pub fn validate(&self, problem: &Problem, mode: &Mode, duration: f64) -> Result<(), SimError> {
        self.law.validate(problem, mode)?;
        if let Some(n) = &self.noise {
            validate_noise(n)?;
        }
        validate_sampling(&self.sampling, problem, mode.period())?;
        self.validate_events(problem, duration)?;
        if let Some(safety) = &self.safety {
            self.validate_safety(safety, problem)?;
        }
        if let RobotModel::Unicycle { headings, .. } = &self.robot {
            self.validate_unicycles(headings, problem, mode)?;
        }
        Ok(())
    }

    /// `[[events]]`: each of an agent of the problem, within the run, in
    /// time order.
    fn validate_events(&self, problem: &Problem, duration: f64) -> Result<(), SimError> {
        for (k, e) in self.events.iter().enumerate() {
            if e.agent >= problem.agents() {
                return Err(invalid(
                    &format!("events[{k}].agent"),
                    (e.agent + 1) as f64,
                    &format!("there are agents 1..={}", problem.agents()),
                ));
            }
            if !(e.t.is_finite() && e.t > 0.0 && e.t < duration) {
                return Err(invalid(
                    &format!("events[{k}].t"),
                    e.t,
                    &format!(
                        "an event must happen within the run, 0 < t < simulation.duration = {duration}"
                    ),
                ));
            }
        }
        if self.events.windows(2).any(|w| w[1].t < w[0].t) {
            return Err(unsupported("events", "events must be listed in time order"));
        }
        Ok(())
    }

    /// The unicycles' given headings, one finite angle per agent, and the
    /// stresses and modes their engines do not cover.
    fn validate_unicycles(
        &self,
        headings: &Headings,
        problem: &Problem,
        mode: &Mode,
    ) -> Result<(), SimError> {
        if let Headings::Given(h) = headings {
            if h.len() != problem.agents() {
                return Err(SimError::LengthMismatch {
                    field: "initial.headings".into(),
                    expected: problem.agents(),
                    found: h.len(),
                });
            }
            for (k, &th) in h.iter().enumerate() {
                if !th.is_finite() {
                    return Err(invalid(
                        &format!("initial.headings[{k}]"),
                        th,
                        "must be finite",
                    ));
                }
            }
        }
        let refused = if !self.has_no_stress() {
            Some("measurement noise, timing stresses (delay, phases, jitter) or [[events]]")
        } else if matches!(mode, Mode::Continuous { .. })
            && self.law.angle_error != AngleError::Continuous
        {
            Some("controller.angle_error other than \"continuous\" in continuous mode")
        } else {
            None
        };
        match refused {
            Some(what) => Err(unsupported(
                "robot.model",
                &format!("the unicycle engines do not (yet) combine with {what}"),
            )),
            None => Ok(()),
        }
    }

    /// The barrier's radius on the points it acts on: `safety_radius`, plus
    /// the projection for unicycles.
    pub fn barrier_radius(&self) -> Option<f64> {
        let projection = self.robot.unicycle().map_or(0.0, |r| r.projection());
        self.safety.map(|s| s.point_radius(projection))
    }

    /// `[safety]`: the barrier's numbers, its arena with room for its
    /// radius, the agents it can take, and a formation it leaves room for.
    fn validate_safety(&self, safety: &Safety, problem: &Problem) -> Result<(), SimError> {
        let bad = |field: &str, value: f64, reason: String| Err(invalid(field, value, &reason));
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(safety.safety_radius) {
            return bad(
                "safety.safety_radius",
                safety.safety_radius,
                "the distance kept between agents must be a finite number > 0".into(),
            );
        }
        if !positive(safety.gain) {
            return bad(
                "safety.barrier_gain",
                safety.gain,
                "the barrier gain must be a finite number > 0".into(),
            );
        }
        if safety.magnitude_limit.is_nan() || safety.magnitude_limit <= 0.0 {
            return bad(
                "safety.magnitude_limit",
                safety.magnitude_limit,
                "a speed limit must be > 0".into(),
            );
        }
        if safety.max_iterations == 0 {
            return bad(
                "safety.max_iterations",
                0.0,
                "the program solver needs at least one iteration".into(),
            );
        }
        let radius = self.barrier_radius().unwrap_or(safety.safety_radius);
        if let Barrier::Local { sensing_radius } = safety.barrier
            && !(sensing_radius.is_finite() && sensing_radius > radius)
        {
            return bad(
                "safety.sensing_radius",
                sensing_radius,
                format!(
                    "an agent must sense others farther than the barrier's radius {radius} (a finite number)"
                ),
            );
        }
        if let Some(a) = &safety.arena {
            let ok = [a.x_min, a.x_max, a.y_min, a.y_max]
                .iter()
                .all(|v| v.is_finite())
                && a.x_min + radius < a.x_max
                && a.y_min + radius < a.y_max;
            if !ok {
                return Err(unsupported(
                    "safety.arena",
                    &format!(
                        "[x_min, x_max, y_min, y_max] must be finite with room for the barrier's radius {radius} inside: x_min + {radius} < x_max and y_min + {radius} < y_max"
                    ),
                ));
            }
        }
        if problem.agents() > MAX_BARRIER_AGENTS {
            return bad(
                "safety.barrier",
                problem.agents() as f64,
                format!(
                    "barrier certificates are posed over every pair: at most {MAX_BARRIER_AGENTS} agents"
                ),
            );
        }
        if !self.has_no_stress() {
            return Err(unsupported(
                "safety.barrier",
                "the barrier certificates do not (yet) combine with measurement noise, timing stresses (delay, phases, jitter) or [[events]]",
            ));
        }
        if let Some((d, i, j)) = problem.formation().closest_pair()
            && d <= radius
        {
            return bad(
                "safety.safety_radius",
                safety.safety_radius,
                format!(
                    "larger than the formation allows: the barrier keeps points {radius} apart, but agents {} and {} are {d:.6} apart in the formation",
                    i + 1,
                    j + 1
                ),
            );
        }
        Ok(())
    }

    /// The sampling offsets `phi_i` of every agent (s).
    pub fn phases(&self, agents: usize, period: f64) -> Vec<f64> {
        match &self.sampling.phases {
            Phases::Aligned => vec![0.0; agents],
            Phases::Given(p) => p.clone(),
            Phases::Random => {
                use rand::{RngExt, SeedableRng};
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.sampling.seed);
                rng.set_stream(agents as u64);
                (0..agents)
                    .map(|_| {
                        let u: f64 = rng.random();
                        (u * period).min(period * (1.0 - f64::EPSILON))
                    })
                    .collect()
            }
        }
    }
}

/// A setting refused for what it is, naming its scenario key (no number
/// is wrong).
fn unsupported(field: &str, reason: &str) -> SimError {
    SimError::Unsupported {
        field: field.into(),
        reason: reason.into(),
    }
}

/// A value refused, naming its scenario key.
fn invalid(field: &str, value: f64, reason: &str) -> SimError {
    SimError::InvalidValue {
        field: field.into(),
        value,
        reason: reason.into(),
    }
}

/// `[noise]`: finite deviations `>= 0` (the range's below 0.5), a finite
/// interval `> 0`.
fn validate_noise(n: &Noise) -> Result<(), SimError> {
    for (field, v) in [
        ("noise.bearing", n.bearing),
        ("noise.range", n.range),
        ("noise.target_velocity", n.target_velocity),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                field,
                v,
                "a standard deviation must be a finite number >= 0",
            ));
        }
    }
    if !(n.interval.is_finite() && n.interval > 0.0) {
        return Err(invalid(
            "noise.interval",
            n.interval,
            "must be a finite number > 0",
        ));
    }
    if n.range >= 0.5 {
        return Err(invalid(
            "noise.range",
            n.range,
            "must be below 0.5: a factor 1 + n that can reach 0 or below would turn a measured distance inside out",
        ));
    }
    Ok(())
}

/// The sampling's delay (at most the period `h`), phases (one per agent
/// in `[0, h)`) and jitter (a fraction in `[0, 1)`).
fn validate_sampling(s: &Sampling, problem: &Problem, period: Option<f64>) -> Result<(), SimError> {
    if !(s.delay.is_finite() && s.delay >= 0.0) {
        return Err(invalid(
            "simulation.delay",
            s.delay,
            "must be a finite number >= 0",
        ));
    }
    if let Some(h) = period {
        if s.delay > h {
            return Err(invalid(
                "simulation.delay",
                s.delay,
                &format!("must not exceed the period simulation.period = {h}"),
            ));
        }
        if let Phases::Given(p) = &s.phases {
            if p.len() != problem.agents() {
                return Err(SimError::LengthMismatch {
                    field: "simulation.phases".into(),
                    expected: problem.agents(),
                    found: p.len(),
                });
            }
            for (k, &phi) in p.iter().enumerate() {
                if !(phi.is_finite() && (0.0..h).contains(&phi)) {
                    return Err(invalid(
                        &format!("simulation.phases[{k}]"),
                        phi,
                        &format!("a phase must lie in [0, h) = [0, {h})"),
                    ));
                }
            }
        }
    }
    if !(s.jitter.is_finite() && (0.0..1.0).contains(&s.jitter)) {
        return Err(invalid(
            "simulation.jitter",
            s.jitter,
            "must be a fraction of the period in [0, 1)",
        ));
    }
    Ok(())
}
