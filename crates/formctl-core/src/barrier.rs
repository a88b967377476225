//! Safety barrier certificates: the constraints that keep agents apart.
//!
//! After Wang, Ames and Egerstedt, *Safety barrier certificates for
//! collisions-free multirobot systems* (IEEE T-RO 2017), in the form the
//! Robotarium's own safety layer uses (`rps/utilities/barrier_certificates.py`,
//! `create_single_integrator_barrier_certificate_with_boundary`). For agents
//! `i`, `j` at points `p_i`, `p_j` moving as single integrators `p' = u`,
//!
//! ```text
//! h_ij = |p_i - p_j|^2 - D_s^2                       (>= 0: at least D_s apart)
//! dh_ij/dt = 2 (p_i - p_j) . (u_i - u_j) >= -gamma_b h_ij^3
//! ```
//!
//! is one linear constraint on the pair's velocities, written here as
//! `-2 e . u_i + 2 e . u_j <= gamma_b h^3` with `e = p_i - p_j`
//! ([`pair`]). A velocity that satisfies it keeps `h_ij` from reaching 0 in
//! continuous time: `h' >= -gamma_b h^3` cannot drive a positive `h` to
//! zero in finite time. The cubic lets agents close in fast while far apart
//! and only brakes near the radius; outside the safe set (`h < 0`) the bound
//! turns negative and pushes the pair apart.
//!
//! Walls of an arena `[x_min, x_max] x [y_min, y_max]` give, for each agent
//! and wall, `n . u <= 0.4 gamma_b (w - D_s/2)^3` with `n` the wall's outward
//! normal and `w` the agent's distance to it ([`walls`]): the same cubic with
//! the Robotarium's factor 0.4, keeping the agent `D_s / 2` inside.
//!
//! The filtered command is the one closest to the law's, `min sum_i |u_i -
//! uhat_i|^2` subject to every row: a quadratic program that the simulator
//! solves (this crate only builds the rows; it allocates nothing and knows no
//! solver). [`half_pair`] is the row one agent builds alone from its own
//! measurement of a neighbour, taking half of the pair's bound: when both
//! agents satisfy their halves, the pair's constraint holds.
//!
//! For a unicycle the rows act on its controlled point, whose velocity `u`
//! its `(v, omega)` produce exactly (`v = h . u`, `omega = h_perp . u / l`
//! at heading `h`). Its own limits are then linear in `u` too
//! ([`actuator_rows`]): adding them makes the certificate's command one the
//! robot can drive, so that no limit undoes it afterwards.

use crate::real::{self, Float};
use crate::{Unicycle, Vec2};

/// One linear constraint on one agent's velocity: `normal . u <= bound`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    /// The row's coefficients on `u` (any frame; the bound is frame-free).
    pub normal: Vec2,
    /// The right-hand side.
    pub bound: Float,
}

impl Constraint {
    /// `normal . u - bound`: positive where `u` violates the row.
    #[inline]
    pub fn violation(&self, u: Vec2) -> Float {
        self.normal.dot(u) - self.bound
    }
}

/// One pair's constraint on both velocities:
/// `on_i . u_i + on_j . u_j <= bound`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairConstraint {
    /// Coefficients on `u_i`: `-2 (p_i - p_j)`.
    pub on_i: Vec2,
    /// Coefficients on `u_j`: `2 (p_i - p_j)`.
    pub on_j: Vec2,
    /// `gamma_b h_ij^3`.
    pub bound: Float,
    /// `h_ij = |p_i - p_j|^2 - D_s^2` (negative: closer than `D_s`).
    pub h: Float,
}

impl PairConstraint {
    /// `on_i . u_i + on_j . u_j - bound`: positive where violated.
    #[inline]
    pub fn violation(&self, u_i: Vec2, u_j: Vec2) -> Float {
        self.on_i.dot(u_i) + self.on_j.dot(u_j) - self.bound
    }
}

/// `h = |e|^2 - D_s^2` as the Robotarium computes it
/// (`(e_x e_x + e_y e_y) - D_s^2`).
#[inline]
pub fn barrier_value(e: Vec2, safety_radius: Float) -> Float {
    (e.x * e.x + e.y * e.y) - safety_radius * safety_radius
}

/// The pair constraint of agents at `p_i`, `p_j`: with `e = p_i - p_j` and
/// `h = |e|^2 - D_s^2`, `-2 e . u_i + 2 e . u_j <= gamma_b h^3`.
/// `safety_radius` `D_s` (length), `gain` `gamma_b` (1 / (length^4 s)).
#[inline]
pub fn pair(p_i: Vec2, p_j: Vec2, safety_radius: Float, gain: Float) -> PairConstraint {
    let e = p_i - p_j;
    let h = barrier_value(e, safety_radius);
    PairConstraint {
        on_i: -2.0 * e,
        on_j: 2.0 * e,
        bound: gain * (h * h * h),
        h,
    }
}

/// Agent i's half of the pair constraint, from its own measurement
/// `r = p_j - p_i` of the neighbour (in any frame, the agent's own local one
/// included: the row is rotation invariant): `2 r . u_i <= gamma_b h^3 / 2`.
/// If both agents satisfy their halves, the pair's constraint holds, since
/// its two sides are the sum of the halves.
#[inline]
pub fn half_pair(r: Vec2, safety_radius: Float, gain: Float) -> Constraint {
    let h = barrier_value(r, safety_radius);
    Constraint {
        normal: 2.0 * r,
        bound: 0.5 * gain * (h * h * h),
    }
}

/// A rectangular arena `[x_min, x_max] x [y_min, y_max]` (length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arena {
    /// Left wall.
    pub x_min: Float,
    /// Right wall.
    pub x_max: Float,
    /// Bottom wall.
    pub y_min: Float,
    /// Top wall.
    pub y_max: Float,
}

impl Arena {
    /// The Robotarium's arena: x in `[-1.6, 1.6]`, y in `[-1, 1]` (m).
    pub const ROBOTARIUM: Arena = Arena {
        x_min: -1.6,
        x_max: 1.6,
        y_min: -1.0,
        y_max: 1.0,
    };

    /// Whether `p` lies outside (strictly beyond a wall), as the
    /// Robotarium's simulator tests a robot's pose:
    /// `x < x_min or x > x_max or y < y_min or y > y_max`.
    #[inline]
    pub fn is_outside(&self, p: Vec2) -> bool {
        p.x < self.x_min || p.x > self.x_max || p.y < self.y_min || p.y > self.y_max
    }

    /// The distance from `p` to the nearest wall (negative outside).
    #[inline]
    pub fn clearance(&self, p: Vec2) -> Float {
        (p.x - self.x_min)
            .min(self.x_max - p.x)
            .min(p.y - self.y_min)
            .min(self.y_max - p.y)
    }
}

/// The Robotarium's factor on the barrier gain for walls.
pub const WALL_GAIN_FACTOR: Float = 0.4;

/// The four wall rows of an agent at `p` (global frame: the normals are the
/// arena's axes), in the Robotarium's order (top, bottom, right, left):
/// `n . u <= 0.4 gamma_b (w - D_s / 2)^3`, `w` the distance to the wall,
/// `n` its outward normal.
#[inline]
pub fn walls(p: Vec2, arena: &Arena, safety_radius: Float, gain: Float) -> [Constraint; 4] {
    let g = WALL_GAIN_FACTOR * gain;
    let half = safety_radius / 2.0;
    let cube = |w: Float| {
        let m = w - half;
        g * (m * m * m)
    };
    [
        Constraint {
            normal: Vec2::new(0.0, 1.0),
            bound: cube(arena.y_max - p.y),
        },
        Constraint {
            normal: Vec2::new(0.0, -1.0),
            bound: cube(p.y - arena.y_min),
        },
        Constraint {
            normal: Vec2::new(1.0, 0.0),
            bound: cube(arena.x_max - p.x),
        },
        Constraint {
            normal: Vec2::new(-1.0, 0.0),
            bound: cube(p.x - arena.x_min),
        },
    ]
}

/// `u` scaled down to length `limit` when longer (the Robotarium's
/// "threshold control inputs before QP"); unchanged otherwise or when the
/// limit is infinite.
#[inline]
pub fn clip_magnitude(u: Vec2, limit: Float) -> Vec2 {
    let norm = u.norm();
    if norm > limit { (limit / norm) * u } else { u }
}

/// The most rows [`actuator_rows`] gives: two for `|v|`, two for
/// `|omega|`, four for the wheels.
pub const ACTUATOR_ROWS: usize = 8;

/// A unicycle's own limits at heading `theta` as rows on its controlled
/// point's velocity `u` (global frame), each bound shrunk by a relative
/// `1e-9` so that a command on a row stays inside the limiter
/// ([`Unicycle::limit`] then leaves it alone): with `hd = (cos, sin)` the
/// heading and `n = (-sin, cos) / l`,
/// `+-hd . u <= max_linear`, `+-n . u <= max_angular`, and for each wheel
/// `+-(hd +- (b / 2) n) . u <= r max_wheel_speed`. Infinite limits give no
/// row, nor limits the wheel rows already imply. Writes the rows into `out`
/// and returns how many.
pub fn actuator_rows(
    theta: Float,
    robot: &Unicycle,
    out: &mut [Constraint; ACTUATOR_ROWS],
) -> usize {
    let (s, c) = real::sincos(theta);
    let hd = Vec2::new(c, s);
    let n = (1.0 / robot.projection()) * Vec2::new(-s, c);
    let keep = 1.0 - 1e-9;
    let mut k = 0;
    let mut push = |normal: Vec2, limit: Float| {
        if limit.is_finite() {
            for sign in [1.0, -1.0] {
                out[k] = Constraint {
                    normal: sign * normal,
                    bound: keep * limit,
                };
                k += 1;
            }
        }
    };
    // With wheel limits, `|v| <= r w_max` and `|omega| <= 2 r w_max / b`
    // already follow from the two wheels' rows (v and omega are their half
    // sum and difference): a limit at least that loose adds a row that is
    // active only where two wheel rows are (a degenerate vertex), so it is
    // left out.
    let wheel = robot.wheels().and_then(|w| {
        w.max_wheel_speed
            .map(|m| (w.wheel_radius * m, w.axle_length))
    });
    let (v_implied, omega_implied) = match wheel {
        Some((rm, b)) => (rm, 2.0 * rm / b),
        None => (Float::INFINITY, Float::INFINITY),
    };
    if robot.max_linear() < v_implied {
        push(hd, robot.max_linear());
    }
    if robot.max_angular() < omega_implied {
        push(n, robot.max_angular());
    }
    if let Some((rm, b)) = wheel {
        let half = 0.5 * b;
        push(hd + half * n, rm);
        push(hd - half * n, rm);
    }
    k
}
