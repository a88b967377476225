//! Preset shapes: the paper's Big Dipper and regular polygons.

use crate::error::{SimError, require_positive};
use formctl_core::{TWO_PI, Vec2};

/// One star of the Big Dipper: name and J2000 position (right ascension in
/// hours, declination in degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Star {
    /// Common name (Bayer designation in the doc table).
    pub name: &'static str,
    /// Right ascension, hours.
    pub ra_hours: f64,
    /// Declination, degrees.
    pub dec_degrees: f64,
}

const fn ra(h: f64, m: f64, s: f64) -> f64 {
    h + m / 60.0 + s / 3600.0
}

const fn dec(d: f64, m: f64, s: f64) -> f64 {
    d + m / 60.0 + s / 3600.0
}

/// The seven stars of the Big Dipper (Ursa Major's asterism) in the order of
/// the paper's agents 1..7, bowl to handle: J2000 coordinates from the Yale
/// Bright Star / Hipparcos catalogues, rounded to 0.01 s and 0.1 arcsec.
///
/// | agent | star | Bayer | RA (h m s) | Dec (deg ' ") |
/// |---|---|---|---|---|
/// | 1 | Dubhe  | alpha UMa | 11 03 43.67 | +61 45 03.7 |
/// | 2 | Merak  | beta UMa  | 11 01 50.47 | +56 22 56.7 |
/// | 3 | Phecda | gamma UMa | 11 53 49.85 | +53 41 41.1 |
/// | 4 | Megrez | delta UMa | 12 15 25.56 | +57 01 57.4 |
/// | 5 | Alioth | epsilon UMa | 12 54 01.75 | +55 57 35.4 |
/// | 6 | Mizar  | zeta UMa  | 13 23 55.54 | +54 55 31.3 |
/// | 7 | Alkaid | eta UMa   | 13 47 32.44 | +49 18 47.8 |
pub const BIG_DIPPER_STARS: [Star; 7] = [
    Star {
        name: "Dubhe",
        ra_hours: ra(11.0, 3.0, 43.67),
        dec_degrees: dec(61.0, 45.0, 3.7),
    },
    Star {
        name: "Merak",
        ra_hours: ra(11.0, 1.0, 50.47),
        dec_degrees: dec(56.0, 22.0, 56.7),
    },
    Star {
        name: "Phecda",
        ra_hours: ra(11.0, 53.0, 49.85),
        dec_degrees: dec(53.0, 41.0, 41.1),
    },
    Star {
        name: "Megrez",
        ra_hours: ra(12.0, 15.0, 25.56),
        dec_degrees: dec(57.0, 1.0, 57.4),
    },
    Star {
        name: "Alioth",
        ra_hours: ra(12.0, 54.0, 1.75),
        dec_degrees: dec(55.0, 57.0, 35.4),
    },
    Star {
        name: "Mizar",
        ra_hours: ra(13.0, 23.0, 55.54),
        dec_degrees: dec(54.0, 55.0, 31.3),
    },
    Star {
        name: "Alkaid",
        ra_hours: ra(13.0, 47.0, 32.44),
        dec_degrees: dec(49.0, 18.0, 47.8),
    },
];

/// The largest desired radius of the [`big_dipper`] preset, `2 sqrt(pi)`.
///
/// The paper quotes `h_max ~ 0.0379` for its shape with its gains on a ring;
/// Theorem 2 gives exactly that number when `R = max_i R_i = 2 sqrt(pi)`
/// (`1 / (2 gamma lambda R^2 M) = 1 / (4 pi * 2.1) = 0.03789`). The paper
/// does not state its scale, so the preset takes the one its number implies.
pub fn big_dipper_r_max() -> f64 {
    2.0 * std::f64::consts::PI.sqrt()
}

/// The Big Dipper as desired positions relative to the target, agents 1..7
/// in the order of [`BIG_DIPPER_STARS`].
///
/// 1. Gnomonic (tangent-plane) projection of the stars' J2000 positions onto
///    the plane tangent to the sky at the mean right ascension and mean
///    declination of the seven stars. The x-axis points to *decreasing*
///    right ascension (west) so the figure appears as it does on the sky
///    with north up; y points north.
/// 2. Centred on the target: the target sits at the centre of the projected
///    bounding box. (The centroid of the seven stars would put Alioth and
///    Mizar within 0.02 degrees of the same ray from the target, a
///    degenerate spacing `d_56 ~ 2 pi - 0.0004`; the box centre keeps every
///    spacing well defined and Megrez, the nearest star, at `R_4 ~ 0.62`.)
/// 3. Scaled so that the farthest star (Alkaid) is at [`big_dipper_r_max`].
pub fn big_dipper() -> Vec<Vec2> {
    let deg = std::f64::consts::PI / 180.0;
    let ras: Vec<f64> = BIG_DIPPER_STARS
        .iter()
        .map(|s| s.ra_hours * 15.0 * deg)
        .collect();
    let decs: Vec<f64> = BIG_DIPPER_STARS
        .iter()
        .map(|s| s.dec_degrees * deg)
        .collect();
    let a0 = ras.iter().sum::<f64>() / 7.0;
    let d0 = decs.iter().sum::<f64>() / 7.0;
    let projected: Vec<Vec2> = ras
        .iter()
        .zip(&decs)
        .map(|(&a, &d)| {
            let cos_c =
                libm::sin(d0) * libm::sin(d) + libm::cos(d0) * libm::cos(d) * libm::cos(a - a0);
            let xi = libm::cos(d) * libm::sin(a - a0) / cos_c;
            let eta = (libm::cos(d0) * libm::sin(d)
                - libm::sin(d0) * libm::cos(d) * libm::cos(a - a0))
                / cos_c;
            Vec2::new(-xi, eta)
        })
        .collect();
    let (min_x, max_x, min_y, max_y) = projected.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.x), b.max(p.x), c.min(p.y), d.max(p.y)),
    );
    let centre = Vec2::new(0.5 * (min_x + max_x), 0.5 * (min_y + max_y));
    let centred: Vec<Vec2> = projected.iter().map(|&p| p - centre).collect();
    let far = centred.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let scale = big_dipper_r_max() / far;
    centred.into_iter().map(|p| scale * p).collect()
}

/// A regular polygon: `count >= 2` vertices at distance `radius > 0` from the
/// target, vertex k (agent k + 1) at angle `2 pi k / count`, counter-clockwise.
pub fn polygon(count: usize, radius: f64) -> Result<Vec<Vec2>, SimError> {
    if count < 2 {
        return Err(SimError::TooFewAgents { count });
    }
    require_positive("formation.radius", radius)?;
    Ok((0..count)
        .map(|k| {
            let a = TWO_PI * k as f64 / count as f64;
            Vec2::new(radius * libm::cos(a), radius * libm::sin(a))
        })
        .collect())
}

/// The shape presets with a one-line description.
pub const SHAPES: [(&str, &str); 2] = [
    (
        "big-dipper",
        "the seven stars of Ursa Major around the target (the paper's Sec. V); R_max = 2 sqrt(pi)",
    ),
    (
        "polygon",
        "a regular polygon: `count` agents at `radius`, agent 1 on the x-axis",
    ),
];
