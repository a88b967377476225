//! The controller's gains, validated once at construction.

use crate::CoreError;
use crate::real::Float;

/// The direction in which the settled formation turns around the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// `lambda mu c > 0`: counter-clockwise (the paper's `mu > 0` with `c > 0`).
    Counterclockwise,
    /// `lambda mu c < 0`: clockwise (the paper's `mu < 0` with `c > 0`).
    Clockwise,
}

impl Direction {
    /// `"clockwise"` or `"counterclockwise"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Counterclockwise => "counterclockwise",
            Direction::Clockwise => "clockwise",
        }
    }
}

/// The gains of the law \[control:local\] with \[eq:u_f\].
///
/// ```text
/// u_i^i = lambda |p_0^i| f_i [ gamma (R_i^2 - |p_0^i|^2) ; mu ] + v_0^i
/// f_i   = c + mu sum_j a_ij tanh(alphahat_ij - d_ij)
/// ```
///
/// In polar form the closed loop is `rho' = lambda gamma rho (R^2 - rho^2) f`,
/// `alpha' = lambda mu f` \[system:rho\], \[system:alpha\]: so `lambda` scales
/// both motions, `gamma` the radial one alone, `mu` the angular one (and the
/// coupling through `f`), and `c` the angular speed at the formation.
///
/// Constructed only through [`Gains::new`], which refuses what the paper
/// excludes: `lambda > 0`, `gamma > 0`, `mu != 0`, all finite. Theorem 1 also
/// needs `c > |mu| max_i sum_j a_ij`, which depends on the graph; that check
/// lives with the graph (`formctl-sim`'s bounds), not here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    lambda: Float,
    gamma: Float,
    mu: Float,
    c: Float,
}

impl Gains {
    /// Validates and builds the gains.
    ///
    /// * `lambda` (1/(length^2 s) with `gamma` dimensionless; in general the
    ///   product `lambda gamma` has units 1/(length^2 s) and `lambda mu` 1/s):
    ///   overall speed of the law, `> 0`. The paper's simulation uses 0.5.
    /// * `gamma`: weight of the radial part against the angular part, `> 0`.
    ///   The paper uses 1.
    /// * `mu`: angular gain, `!= 0`; its sign is the direction of rotation
    ///   (`mu > 0` counter-clockwise, `mu < 0` clockwise) and `lambda mu^2`
    ///   is the strength of the spacing consensus. The paper uses -1.
    /// * `c`: the constant part of `f_i`; at the formation the pattern turns
    ///   at `lambda mu c` rad/s. Any finite value is accepted here; Theorem 1
    ///   wants `c > |mu| max_i sum_j a_ij` so that `0 < f_i <= M`. The paper
    ///   uses 1.1 on a ring (where the bound is 1).
    pub fn new(lambda: Float, gamma: Float, mu: Float, c: Float) -> Result<Self, CoreError> {
        let check = |field: &'static str, value: Float| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(CoreError::InvalidGain {
                    field,
                    value,
                    reason: "must be a finite number",
                })
            }
        };
        check("lambda", lambda)?;
        check("gamma", gamma)?;
        check("mu", mu)?;
        check("c", c)?;
        if lambda <= 0.0 {
            return Err(CoreError::InvalidGain {
                field: "lambda",
                value: lambda,
                reason: "must be > 0",
            });
        }
        if gamma <= 0.0 {
            return Err(CoreError::InvalidGain {
                field: "gamma",
                value: gamma,
                reason: "must be > 0",
            });
        }
        if mu == 0.0 {
            return Err(CoreError::InvalidGain {
                field: "mu",
                value: mu,
                reason: "must be non-zero (its sign sets the direction of rotation)",
            });
        }
        Ok(Gains {
            lambda,
            gamma,
            mu,
            c,
        })
    }

    /// The paper's simulation gains (Sec. V): `lambda = 0.5, gamma = 1,
    /// mu = -1, c = 1.1`.
    pub fn paper() -> Self {
        Gains {
            lambda: 0.5,
            gamma: 1.0,
            mu: -1.0,
            c: 1.1,
        }
    }

    /// `lambda`, the overall speed (> 0).
    pub fn lambda(&self) -> Float {
        self.lambda
    }

    /// `gamma`, the radial weight (> 0).
    pub fn gamma(&self) -> Float {
        self.gamma
    }

    /// `mu`, the angular gain (non-zero; sign = direction).
    pub fn mu(&self) -> Float {
        self.mu
    }

    /// `c`, the constant part of `f_i`.
    pub fn c(&self) -> Float {
        self.c
    }

    /// The angular velocity of the settled pattern, `lambda mu c` (rad/s).
    pub fn rotation_rate(&self) -> Float {
        self.lambda * self.mu * self.c
    }

    /// The direction the settled pattern turns, from the sign of
    /// `lambda mu c` (`None` when `c = 0`: the pattern does not turn).
    pub fn direction(&self) -> Option<Direction> {
        let w = self.rotation_rate();
        if w > 0.0 {
            Some(Direction::Counterclockwise)
        } else if w < 0.0 {
            Some(Direction::Clockwise)
        } else {
            None
        }
    }
}
