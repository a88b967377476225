//! The search for the first period at which the hold map loses stability,
//! on as few periods as the spectra allow.
//!
//! At a period `h` the reduced hold map's Jacobian is `J = I + h K`. Two
//! continuous measures of the distance from instability, both in units
//! that stay `O(1)` as `h -> 0` (unlike `1 - rho(h)`, which is `O(h)`),
//! steer the steps:
//!
//! * the gap `g(h) = (1 - rho(h)) / h`, positive exactly when `h` is
//!   stable; extrapolated linearly through the last two periods, it
//!   predicts a crossing where an eigenvalue of `K` moves out through the
//!   unit circle as `K` changes;
//! * the frozen prediction `B(h) = min_k -2 Re(lambda_k) / |lambda_k|^2`
//!   (0 if some `Re >= 0`) over the eigenvalues `lambda_k` of `K`: with
//!   `K` held fixed, `|1 + h lambda| < 1` exactly when `h < -2 Re(lambda) /
//!   |lambda|^2`, so `B` is where this `K`'s eigenvalues would leave, and
//!   the margin `phi(h) = B(h) - h` is positive exactly when `h` is stable.
//!
//! Each step goes a little past the nearer predicted crossing, at most
//! [`MAX_STEP_RATIO`] times `h` (twice `h` while both predictions are
//! more than [`FAR`] times farther). It is accepted only when neither measure
//! fell by more than half over it (the gap to below half its value, `B`
//! by more than half the margin); otherwise it is halved. The first
//! bracket is refined by false position on `phi` (Illinois' variant). The
//! guard against stepping over a narrow unstable window is thus the step
//! ratio together with those two tests: a window that is narrower than a
//! step and leaves no trace on either measure at the step's ends can still
//! be missed (the reference's geometric grid misses those narrower than
//! its 2.3% steps).

/// What one period's spectrum tells the scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spectrum {
    /// The spectral radius of the reduced Jacobian `J`.
    pub rho: f64,
    /// `B(h)`: the period at which the eigenvalues of this `K` would reach
    /// the unit circle; `None` when only `rho` is known (the eigenvalue
    /// solver failed and Gelfand's formula gave `rho`).
    pub boundary: Option<f64>,
}

impl Spectrum {
    /// From the eigenvalues `lambda` of `K = (J - I) / h`.
    pub fn of_generator(eigenvalues: impl IntoIterator<Item = (f64, f64)>, period: f64) -> Self {
        let (mut rho, mut boundary) = (0.0f64, f64::INFINITY);
        for (re, im) in eigenvalues {
            rho = rho.max((1.0 + period * re).hypot(period * im));
            let modulus2 = re * re + im * im;
            boundary = boundary.min(if re < 0.0 { -2.0 * re / modulus2 } else { 0.0 });
        }
        Spectrum {
            rho,
            boundary: Some(boundary),
        }
    }

    /// Whether the period is locally stable.
    pub fn stable(&self) -> bool {
        self.rho < 1.0
    }
}

/// The relative width at which the crossing is located.
pub const CROSSING_TOLERANCE: f64 = 1e-9;

/// The most one step of the scan multiplies the period by.
pub const MAX_STEP_RATIO: f64 = 1.25;

/// Where both measures predict the crossing more than this many times
/// farther than `h`, a step may double `h`: far below the scale `B` on
/// which `K(h)` changes, its eigenvalues barely move.
pub const FAR: f64 = 16.0;

/// One evaluated period.
#[derive(Debug, Clone, Copy)]
struct Point {
    h: f64,
    spectrum: Option<Spectrum>,
}

impl Point {
    fn stable(&self) -> bool {
        self.spectrum.is_some_and(|s| s.stable())
    }

    /// `phi(h) = B(h) - h`, when the spectrum gives `B`.
    fn margin(&self) -> Option<f64> {
        self.spectrum?.boundary.map(|b| b - self.h)
    }

    /// `g(h) = (1 - rho(h)) / h` (`None` without an equilibrium).
    fn gap(&self) -> Option<f64> {
        self.spectrum.map(|s| (1.0 - s.rho) / self.h)
    }
}

/// The largest `h` in `[lo, top]` such that every period in `[lo, h]` is
/// stable, to a relative [`CROSSING_TOLERANCE`] (the stable end of the
/// last bracket is returned). `eval(h)` is `None` when the map has no
/// equilibrium at `h` (counted as unstable). `fallback_ratio` is the step
/// ratio taken where neither measure predicts a crossing. `None` when
/// `lo` itself is not stable.
pub fn first_crossing(
    lo: f64,
    top: f64,
    fallback_ratio: f64,
    eval: impl FnMut(f64) -> Option<Spectrum>,
) -> Result<Option<f64>, Exhausted> {
    let mut eval = eval;
    let mut spent = 0usize;
    let mut out_of_budget = false;
    let mut at = |h: f64| {
        spent += 1;
        out_of_budget |= spent > MAX_EVALUATIONS;
        Point {
            h,
            // Past the budget every period counts as unstable, which ends
            // the scan at once; the caller is told.
            spectrum: if out_of_budget { None } else { eval(h) },
        }
    };
    let found = scan_from(lo, top, fallback_ratio, &mut at);
    if out_of_budget {
        Err(Exhausted)
    } else {
        Ok(found)
    }
}

/// The scan spent [`MAX_EVALUATIONS`] periods without locating the
/// crossing (an extreme problem whose margins stay at rounding level): the
/// caller falls back to the reference grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exhausted;

/// The most periods one scan evaluates: the reference grid's 400 and its
/// bisection, with room to spare (a typical scan takes about 18).
pub const MAX_EVALUATIONS: usize = 1000;

fn scan_from(
    lo: f64,
    top: f64,
    fallback_ratio: f64,
    at: &mut impl FnMut(f64) -> Point,
) -> Option<f64> {
    let mut a = at(lo);
    if !a.stable() {
        return None;
    }
    let mut before: Option<Point> = None;
    loop {
        if a.h >= top {
            return Some(a.h);
        }
        let mut next = propose(before.as_ref(), &a, top, fallback_ratio);
        let b = loop {
            let b = at(next);
            if trusted(&a, &b) {
                break b;
            }
            next = 0.5 * (a.h + next);
        };
        if !b.stable() {
            return Some(refine(a, b, at));
        }
        before = Some(a);
        a = b;
    }
}

/// The next period from a stable one: a little past the nearer predicted
/// crossing (at least `1e-4 h` on, where rounding leaves a stable period
/// with no margin), at most [`MAX_STEP_RATIO`] `h` (twice `h` where both
/// predictions are [`FAR`]), at most `top`.
fn propose(before: Option<&Point>, a: &Point, top: f64, fallback_ratio: f64) -> f64 {
    let mut crossing = f64::INFINITY;
    if let Some(phi) = a.margin() {
        crossing = crossing.min(a.h + phi);
    } else {
        crossing = crossing.min(a.h * fallback_ratio);
    }
    if let (Some(p), Some(ga)) = (before, a.gap())
        && let Some(gp) = p.gap()
        && ga < gp
    {
        crossing = crossing.min(a.h + ga * (a.h - p.h) / (gp - ga));
    }
    let ratio = if crossing > FAR * a.h {
        2.0
    } else {
        MAX_STEP_RATIO
    };
    (a.h + (1.1 * (crossing - a.h)).max(1e-4 * a.h))
        .min(ratio * a.h)
        .min(top)
}

/// Whether the step from stable `a` to `b` may be taken without looking
/// in between: `b` is unstable (then the bracket is refined), the step is
/// already at the tolerance, or `b` is stable with neither measure fallen
/// by more than half.
fn trusted(a: &Point, b: &Point) -> bool {
    if !b.stable() || b.h - a.h <= 2.0 * CROSSING_TOLERANCE * a.h {
        return true;
    }
    let gap_held = match (a.gap(), b.gap()) {
        (Some(ga), Some(gb)) => gb >= 0.5 * ga,
        _ => true,
    };
    let boundary_held = match (a.margin(), b.margin()) {
        (Some(pa), Some(pb)) => pb + b.h >= pa + a.h - 0.5 * pa,
        _ => true,
    };
    gap_held && boundary_held
}

/// Narrows the bracket `[a, b]` (`a` stable, `b` not) by false position on
/// the margin `phi` (Illinois' variant: an end kept twice has its value
/// halved), bisecting where a margin is missing or of the wrong sign, each
/// new period at least half the tolerance inside the bracket; returns its
/// stable end once the bracket is narrower than [`CROSSING_TOLERANCE`].
fn refine(mut a: Point, mut b: Point, at: &mut impl FnMut(f64) -> Point) -> f64 {
    let (mut fa, mut fb) = (a.margin(), b.margin());
    let mut kept = 0i8;
    while b.h - a.h > CROSSING_TOLERANCE * a.h {
        let inset = 0.5 * CROSSING_TOLERANCE * a.h;
        let h = match (fa, fb) {
            (Some(pa), Some(pb)) if pa > 0.0 && pb <= 0.0 => a.h + (b.h - a.h) * pa / (pa - pb),
            _ => 0.5 * (a.h + b.h),
        }
        .clamp(a.h + inset, b.h - inset);
        let p = at(h);
        if p.stable() {
            a = p;
            fa = p.margin();
            if kept == 1 {
                fb = fb.map(|f| 0.5 * f);
            }
            kept = 1;
        } else {
            b = p;
            fb = p.margin();
            if kept == -1 {
                fa = fa.map(|f| 0.5 * f);
            }
            kept = -1;
        }
    }
    a.h
}

#[cfg(test)]
mod tests {
    use super::{Exhausted, MAX_EVALUATIONS, Spectrum, first_crossing};

    /// A spectrum with one eigenvalue `lambda(h)` of `K`.
    fn one(h: f64, re: f64, im: f64) -> Option<Spectrum> {
        Some(Spectrum::of_generator([(re, im)], h))
    }

    #[test]
    fn a_constant_generator_crosses_at_its_euler_bound() {
        // K = -1 + 2i: |1 + h lambda| = 1 at h = 2 / 5.
        let mut calls = 0;
        let h = first_crossing(1e-4, 10.0, 1.02, |h| {
            calls += 1;
            one(h, -1.0, 2.0)
        })
        .unwrap()
        .unwrap();
        assert!((h - 0.4).abs() < 1e-9 * 0.4, "{h}");
        assert!(calls <= 30, "{calls} evaluations");
    }

    /// `lambda = -1 + 1.1 exp(-((h - 0.3) / w)^2)`: stable (`B` near 2)
    /// but for a window around 0.3 where `Re lambda > 0`, `2 w sqrt(ln
    /// 1.1)` wide; the first crossing is its near edge.
    fn window(w: f64) -> (impl Fn(f64) -> Option<Spectrum>, f64) {
        let eigen = move |h: f64| one(h, -1.0 + 1.1 * (-((h - 0.3) / w).powi(2)).exp(), 0.0);
        (eigen, 0.3 - w * 1.1f64.ln().sqrt())
    }

    #[test]
    fn the_guard_finds_a_narrow_unstable_window() {
        // 9% of h wide, where B predicts a crossing near 2: steps that
        // doubled h toward that prediction would go from 0.2048 to 0.4096,
        // over the window, and find the crossing near 2.
        let (eigen, edge) = window(0.05);
        let h = first_crossing(1e-4, 1.9, 1.02, &eigen).unwrap().unwrap();
        assert!((h - edge).abs() < 1e-8, "{h} against {edge}");
    }

    #[test]
    fn a_window_of_no_equilibrium_counts_as_unstable() {
        let h = first_crossing(1e-3, 1.0, 1.02, |h| {
            if h > 0.25 { None } else { one(h, -0.1, 0.0) }
        })
        .unwrap()
        .unwrap();
        assert!((h - 0.25).abs() < 1e-9, "{h}");
    }

    #[test]
    fn stable_to_the_top_returns_the_top_and_unstable_at_once_none() {
        assert_eq!(
            first_crossing(1e-3, 0.5, 1.02, |h| one(h, -0.1, 0.0)),
            Ok(Some(0.5))
        );
        assert_eq!(
            first_crossing(1e-3, 0.5, 1.02, |h| one(h, 0.1, 0.0)),
            Ok(None)
        );
    }

    #[test]
    fn without_boundaries_the_fallback_ratio_and_bisection_find_it() {
        // rho only (as from Gelfand's formula): rho = 1 - 0.1 h + h^2.
        let h = first_crossing(1e-3, 1.0, 1.05, |h| {
            Some(Spectrum {
                rho: 1.0 - 0.1 * h + h * h,
                boundary: None,
            })
        })
        .unwrap()
        .unwrap();
        assert!((h - 0.1).abs() < 1e-9 * 0.1, "{h}");
    }

    #[test]
    fn margins_that_never_grow_exhaust_the_budget_and_say_so() {
        // The boundary always predicted a hair ahead: the scan would creep
        // by 1e-4 h a step for ~10^5 steps.
        let mut calls = 0;
        let crept = first_crossing(1e-4, 1.0, 1.02, |h| {
            calls += 1;
            Some(Spectrum {
                rho: 0.5,
                boundary: Some(h * (1.0 + 1e-9)),
            })
        });
        assert_eq!(crept, Err(Exhausted));
        assert!(calls <= MAX_EVALUATIONS, "{calls}");
    }
}
