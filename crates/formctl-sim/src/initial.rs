//! Initial positions: explicit, or seeded random around the target's start.

use crate::error::{SimError, require_positive};
use crate::variants::{HEADING_STREAM, Headings};
use formctl_core::{TWO_PI, Vec2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Where random initial positions are drawn, centred on the target's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// Uniform in the square `[-half_width, half_width]^2`.
    Square {
        /// Half the side (length, > 0).
        half_width: f64,
    },
    /// Uniform in the disk of this radius (length, > 0).
    Disk {
        /// Radius.
        radius: f64,
    },
}

/// How the agents start.
#[derive(Debug, Clone, PartialEq)]
pub enum InitialSpec {
    /// Given positions, one per agent (global frame).
    Positions(Vec<Vec2>),
    /// Drawn from a region around the target's start with a ChaCha8 stream.
    Random {
        /// The region.
        region: Region,
        /// The seed (recorded in every output).
        seed: u64,
        /// The ChaCha8 stream: 0 for a single run, the run's index in a
        /// Monte Carlo batch, so every run has its own independent stream
        /// whatever the thread count.
        stream: u64,
    },
}

/// The initial positions for `agents` agents around `target_start`.
///
/// Random positions: agent k gets the k-th pair of draws of
/// `ChaCha8Rng::seed_from_u64(seed)` on stream `stream`; a square takes
/// `x, y` uniform in `[-w, w)`, a disk takes `r = radius sqrt(u)`,
/// `theta = 2 pi v` (uniform in area). Every position is refused if it lies on
/// the target (distance 0), where the agent's local frame is undefined.
pub fn initial_positions(
    spec: &InitialSpec,
    agents: usize,
    target_start: Vec2,
) -> Result<Vec<Vec2>, SimError> {
    let positions = match spec {
        InitialSpec::Positions(p) => {
            if p.len() != agents {
                return Err(SimError::LengthMismatch {
                    field: "initial.positions".into(),
                    expected: agents,
                    found: p.len(),
                });
            }
            for (k, q) in p.iter().enumerate() {
                if !q.is_finite() {
                    return Err(SimError::InvalidValue {
                        field: format!("initial.positions[{k}]"),
                        value: if q.x.is_finite() { q.y } else { q.x },
                        reason: "must be finite".into(),
                    });
                }
            }
            p.clone()
        }
        InitialSpec::Random {
            region,
            seed,
            stream,
        } => {
            let mut rng = ChaCha8Rng::seed_from_u64(*seed);
            rng.set_stream(*stream);
            match *region {
                Region::Square { half_width } => {
                    require_positive("initial.random.half_width", half_width)?;
                    // The draw is uniform over the side `2 half_width`,
                    // which must be a number (the fuzzer's 1e308 panicked).
                    if !(2.0 * half_width).is_finite() {
                        return Err(SimError::InvalidValue {
                            field: "initial.random.half_width".into(),
                            value: half_width,
                            reason: format!(
                                "too large: the square's side 2 half_width overflows; at most {:e}",
                                f64::MAX / 2.0
                            ),
                        });
                    }
                    (0..agents)
                        .map(|_| {
                            let x = rng.random_range(-half_width..half_width);
                            let y = rng.random_range(-half_width..half_width);
                            target_start + Vec2::new(x, y)
                        })
                        .collect()
                }
                Region::Disk { radius } => {
                    require_positive("initial.random.radius", radius)?;
                    (0..agents)
                        .map(|_| {
                            let u: f64 = rng.random();
                            let v: f64 = rng.random();
                            let r = radius * u.sqrt();
                            let a = TWO_PI * v;
                            target_start + Vec2::new(r * libm::cos(a), r * libm::sin(a))
                        })
                        .collect()
                }
            }
        }
    };
    for (k, p) in positions.iter().enumerate() {
        let distance = (*p - target_start).norm();
        if distance == 0.0 {
            return Err(SimError::AgentOnTarget {
                agent: k + 1,
                distance,
            });
        }
    }
    Ok(positions)
}

/// The initial headings of unicycles whose axles start at `axles`, the
/// target at `target_start` (rad).
///
/// * [`Headings::FacingTarget`]: `atan2(p_0 - a_i)` (0 for an axle on the
///   target's start, where no direction is preferred);
/// * [`Headings::Given`]: as given (checked by `Variants::validate`);
/// * [`Headings::Random`]: uniform in `[-pi, pi)`, robot k taking the k-th
///   draw of `ChaCha8Rng::seed_from_u64(seed)` on stream
///   `HEADING_STREAM + stream`, independent of the positions' stream.
pub fn initial_headings(headings: &Headings, axles: &[Vec2], target_start: Vec2) -> Vec<f64> {
    match headings {
        Headings::FacingTarget => axles
            .iter()
            .map(|a| {
                let d = target_start - *a;
                if d.x == 0.0 && d.y == 0.0 {
                    0.0
                } else {
                    libm::atan2(d.y, d.x)
                }
            })
            .collect(),
        Headings::Given(h) => h.clone(),
        Headings::Random { seed, stream } => {
            let mut rng = ChaCha8Rng::seed_from_u64(*seed);
            rng.set_stream(HEADING_STREAM.wrapping_add(*stream));
            axles
                .iter()
                .map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
                .collect()
        }
    }
}
