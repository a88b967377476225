//! The target's motion: position and velocity in closed form at every `t`.

use crate::error::{SimError, require_finite, require_positive};
use formctl_core::Vec2;

/// How the target moves. Every variant gives `p_0(t)` and `v_0(t) = p_0'(t)`
/// exactly; `t` is in seconds from the start of the run.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetMotion {
    /// `p_0(t) = start`.
    Static {
        /// Position.
        start: Vec2,
    },
    /// `p_0(t) = start + velocity t`.
    Linear {
        /// Position at `t = 0`.
        start: Vec2,
        /// Constant velocity (length/s).
        velocity: Vec2,
    },
    /// The paper's sinusoid: `p_0(t) = start + (speed t, amplitude sin(omega t))`.
    Sine {
        /// Position at `t = 0`.
        start: Vec2,
        /// Speed along x (length/s).
        speed: f64,
        /// Amplitude of the y oscillation (length).
        amplitude: f64,
        /// Angular frequency of the oscillation (rad/s).
        omega: f64,
    },
    /// `p_0(t) = center + radius (cos(phase + omega t), sin(phase + omega t))`.
    Circle {
        /// Centre of the circle.
        center: Vec2,
        /// Radius (length, > 0).
        radius: f64,
        /// Angular velocity (rad/s; negative turns clockwise).
        omega: f64,
        /// Angle of the starting point on the circle (rad).
        phase: f64,
    },
    /// A polyline followed at constant speed from its first point; the target
    /// stops at the last point. Covers the paper's remark that an agent
    /// moving on a known path may play the target.
    Waypoints {
        /// The vertices, at least two, consecutive ones distinct.
        points: Vec<Vec2>,
        /// Speed along the path (length/s, > 0).
        speed: f64,
    },
}

/// A validated target motion with its precomputed path data.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    motion: TargetMotion,
    /// For waypoints: the arrival time at each vertex.
    times: Vec<f64>,
}

impl Target {
    /// Validates a motion: finite numbers, positive radius and speed, at
    /// least two distinct consecutive waypoints.
    pub fn new(motion: TargetMotion) -> Result<Self, SimError> {
        let fin = |f: &str, v: Vec2| -> Result<(), SimError> {
            require_finite(&format!("{f}[0]"), v.x)?;
            require_finite(&format!("{f}[1]"), v.y)?;
            Ok(())
        };
        let mut times = Vec::new();
        match &motion {
            TargetMotion::Static { start } => fin("target.start", *start)?,
            TargetMotion::Linear { start, velocity } => {
                fin("target.start", *start)?;
                fin("target.velocity", *velocity)?;
            }
            TargetMotion::Sine {
                start,
                speed,
                amplitude,
                omega,
            } => {
                fin("target.start", *start)?;
                require_finite("target.speed", *speed)?;
                require_finite("target.amplitude", *amplitude)?;
                require_finite("target.omega", *omega)?;
            }
            TargetMotion::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                fin("target.center", *center)?;
                require_positive("target.radius", *radius)?;
                require_finite("target.omega", *omega)?;
                require_finite("target.phase", *phase)?;
            }
            TargetMotion::Waypoints { points, speed } => {
                require_positive("target.speed", *speed)?;
                if points.len() < 2 {
                    return Err(SimError::Waypoints {
                        reason: format!("need at least 2 points, got {}", points.len()),
                    });
                }
                for (k, p) in points.iter().enumerate() {
                    fin(&format!("target.points[{k}]"), *p)?;
                }
                times.push(0.0);
                for k in 1..points.len() {
                    let len = (points[k] - points[k - 1]).norm();
                    if len == 0.0 {
                        return Err(SimError::Waypoints {
                            reason: format!("points {} and {} coincide", k - 1, k),
                        });
                    }
                    times.push(times[k - 1] + len / speed);
                }
            }
        }
        Ok(Target { motion, times })
    }

    /// A target that does not move, at `start`.
    pub fn fixed(start: Vec2) -> Self {
        Target {
            motion: TargetMotion::Static { start },
            times: Vec::new(),
        }
    }

    /// The motion.
    pub fn motion(&self) -> &TargetMotion {
        &self.motion
    }

    /// How fast the target's velocity turns (rad/s): `|omega|` of a circle
    /// or of a sine of non-zero amplitude; `None` for a motion whose
    /// velocity is piecewise constant (static, linear, waypoints), which an
    /// integrator follows exactly between the breakpoints.
    pub fn turn_rate(&self) -> Option<f64> {
        match &self.motion {
            TargetMotion::Sine {
                amplitude, omega, ..
            } if *amplitude != 0.0 && *omega != 0.0 => Some(omega.abs()),
            TargetMotion::Circle { omega, .. } if *omega != 0.0 => Some(omega.abs()),
            _ => None,
        }
    }

    /// Whether the target never moves.
    pub fn is_static(&self) -> bool {
        match &self.motion {
            TargetMotion::Static { .. } => true,
            TargetMotion::Linear { velocity, .. } => *velocity == Vec2::ZERO,
            TargetMotion::Sine {
                speed,
                amplitude,
                omega,
                ..
            } => *speed == 0.0 && (*amplitude == 0.0 || *omega == 0.0),
            TargetMotion::Circle { omega, .. } => *omega == 0.0,
            TargetMotion::Waypoints { .. } => false,
        }
    }

    /// `p_0(t)`.
    pub fn position(&self, t: f64) -> Vec2 {
        match &self.motion {
            TargetMotion::Static { start } => *start,
            TargetMotion::Linear { start, velocity } => *start + t * *velocity,
            TargetMotion::Sine {
                start,
                speed,
                amplitude,
                omega,
            } => *start + Vec2::new(speed * t, amplitude * libm::sin(omega * t)),
            TargetMotion::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                let a = phase + omega * t;
                *center + Vec2::new(radius * libm::cos(a), radius * libm::sin(a))
            }
            TargetMotion::Waypoints { points, .. } => {
                let k = self.segment(t);
                if k + 1 >= points.len() {
                    return points[points.len() - 1];
                }
                let (t0, t1) = (self.times[k], self.times[k + 1]);
                let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                points[k] + s * (points[k + 1] - points[k])
            }
        }
    }

    /// `v_0(t)`. For waypoints, the velocity of the segment being travelled
    /// (right-continuous at the vertices), zero after the last point.
    pub fn velocity(&self, t: f64) -> Vec2 {
        match &self.motion {
            TargetMotion::Static { .. } => Vec2::ZERO,
            TargetMotion::Linear { velocity, .. } => *velocity,
            TargetMotion::Sine {
                speed,
                amplitude,
                omega,
                ..
            } => Vec2::new(*speed, amplitude * omega * libm::cos(omega * t)),
            TargetMotion::Circle {
                radius,
                omega,
                phase,
                ..
            } => {
                let a = phase + omega * t;
                Vec2::new(
                    -radius * omega * libm::sin(a),
                    radius * omega * libm::cos(a),
                )
            }
            TargetMotion::Waypoints { points, speed } => {
                let k = self.segment(t);
                if k + 1 >= points.len() {
                    return Vec2::ZERO;
                }
                let d = points[k + 1] - points[k];
                (speed / d.norm()) * d
            }
        }
    }

    /// The instants in `(0, horizon)` where `v_0` jumps (waypoint vertices):
    /// the continuous engine integrates up to each of them exactly.
    pub fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        self.times
            .iter()
            .copied()
            .filter(|&t| t > 0.0 && t < horizon)
            .collect()
    }

    fn segment(&self, t: f64) -> usize {
        // Index k of the segment [times[k], times[k+1]) holding t.
        self.times.iter().rposition(|&tk| tk <= t).unwrap_or(0)
    }
}
