//! The statistics of `summary.md`: Wilson score intervals and quantiles.

/// `z` of a two-sided 95% normal interval, `Phi^{-1}(0.975)`.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of a proportion, `k` successes of `n`, at
/// normal quantile `z`:
/// `(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`, `p = k/n`.
/// It stays inside `[0, 1]` and is not degenerate at `k = 0` or `k = n`
/// (unlike the Wald interval). `None` for `n = 0`.
pub fn wilson(k: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let center = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(((center - half).max(0.0), (center + half).min(1.0)))
}

/// The `q`-quantile (`0 <= q <= 1`) of `sorted` (ascending, no NaN) by
/// linear interpolation between order statistics: position `q (n - 1)`
/// (Hyndman and Fan's type 7, numpy's and R's default). `None` when empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let pos = q * (n - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let frac = pos - lo as f64;
    Some(if frac == 0.0 {
        sorted[lo]
    } else {
        sorted[lo] + (sorted[hi] - sorted[lo]) * frac
    })
}

/// The finite values of `values`, sorted ascending.
pub fn sorted_finite(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}
