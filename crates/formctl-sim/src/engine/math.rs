//! Branch-free `tanh` and `atan2` for the fast engines.
//!
//! The law spends its time in `tanh` (one per edge) and, in the sampled
//! engine, `atan2` (one per edge, the measured `alphahat`). The `libm`
//! versions are branchy scalar routines that cannot be vectorised; these
//! compute every case and select, so a loop of them over a block of lanes
//! vectorises (see [`super::simd`]). Scalar tails call the very same
//! functions, so a result never depends on the vector width.
//!
//! Error bounds, measured by the test suite against correctly rounded
//! values from a double-double reference (at least 10^7 arguments each, over
//! the whole domain, plus the special values):
//!
//! * [`tanh`]: at most [`TANH_MAX_ULP`] ulp; exact `+-0`, `+-1` beyond
//!   `|x| >= 19.1`, odd, NaN in NaN out.
//! * [`atan2`]: at most [`ATAN2_MAX_ULP`] ulp; the IEEE special values
//!   (signed zeros, `+-pi` on the negative x-axis, infinities, NaN).
//!
//! Method. `tanh(x) = e / (e + 2)` with `e = expm1(2|x|)`, the sign put
//! back; `expm1` by Cody-Waite reduction `2|x| = k ln 2 + r`, `|r| <= ln2/2`,
//! a degree-13 Taylor polynomial in `r` (truncation below 0.05 ulp), and
//! `2^k` built from the exponent bits (evaluated by Estrin's scheme, for a
//! short dependency chain). `atan2(y, x)` from `t = min/max` of
//! `|x|, |y|` in `[0, 1]`, reduced as fdlibm's `atan` does (`t < 7/16`:
//! as is; `< 11/16`: about `atan(1/2)`; else about `atan(1)`) with a single
//! division, fdlibm's degree-22 odd polynomial, then the octant put back
//! with `pi/2` and `pi` split in high and low parts.

/// The largest error of [`tanh`] the tests allow (ulp of the correctly
/// rounded result).
pub const TANH_MAX_ULP: f64 = 3.0;
/// The largest error of [`atan2`] the tests allow (ulp).
pub const ATAN2_MAX_ULP: f64 = 2.0;

const LN2_HI: f64 = f64::from_bits(0x3fe62e42fee00000); // 6.93147180369123816490e-1
const LN2_LO: f64 = f64::from_bits(0x3dea39ef35793c76); // 1.90821492927058770002e-10
const INV_LN2: f64 = core::f64::consts::LOG2_E;
/// `1.5 * 2^52`: adding it rounds to an integer held in the low mantissa bits.
const ROUND_MAGIC: f64 = f64::from_bits(0x4338000000000000); // 6755399441055744.0

/// `1/k!` for `k = 2..=13`.
const INV_FACT: [f64; 12] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// `tanh(x)`, branch-free (see the module notes for the error bound).
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    // tanh(a) rounds to 1 from a = 19.06 on; clamping keeps 2^k finite.
    let y = if a < 20.0 { a + a } else { 40.0 };
    let shifted = y * INV_LN2 + ROUND_MAGIC;
    let kf = shifted - ROUND_MAGIC;
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    // expm1(r) = r + r^2 q(r), q(r) = 1/2! + r/3! + ... + r^11/13!, by
    // Estrin's scheme: the same terms as Horner's rule in a dependency
    // chain of depth 4 instead of 11 (the law's tanh is latency-bound for
    // small formations).
    let f = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a0 = f[0] + f[1] * r;
    let a1 = f[2] + f[3] * r;
    let a2 = f[4] + f[5] * r;
    let a3 = f[6] + f[7] * r;
    let a4 = f[8] + f[9] * r;
    let a5 = f[10] + f[11] * r;
    let b0 = a0 + a1 * r2;
    let b1 = a2 + a3 * r2;
    let b2 = a4 + a5 * r2;
    let q = (b0 + b1 * r4) + b2 * r8;
    let p = r + r2 * q;
    // 2^k from the integer k in the low bits of `shifted` (0 <= k <= 58).
    let k = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    let scale = f64::from_bits((k + 1023) << 52);
    // expm1(y) = 2^k (expm1(r) + 1) - 1, with no cancellation for k >= 0.
    let e = scale * p + (scale - 1.0);
    let t = e / (e + 2.0);
    let signed = f64::from_bits(t.to_bits() | (x.to_bits() & SIGN));
    if x.is_nan() { x } else { signed }
}

const SIGN: u64 = 1 << 63;
/// `2^-24`: an exact scaling.
const TWO_M24: f64 = f64::from_bits(0x3e70000000000000);
const ATAN_HALF_HI: f64 = f64::from_bits(0x3fddac670561bb4f); // 4.63647609000806093515e-1
const ATAN_HALF_LO: f64 = f64::from_bits(0x3c7a2b7f222f65e2); // 2.26987774529616870924e-17
const ATAN_ONE_HI: f64 = f64::from_bits(0x3fe921fb54442d18); // 7.85398163397448278999e-1
const ATAN_ONE_LO: f64 = f64::from_bits(0x3c81a62633145c07); // 3.06161699786838301793e-17
const PIO2_HI: f64 = f64::from_bits(0x3ff921fb54442d18); // 1.57079632679489655800e0
const PIO2_LO: f64 = f64::from_bits(0x3c91a62633145c07); // 6.12323399573676603587e-17
const PI_HI: f64 = f64::from_bits(0x400921fb54442d18); // 3.141592653589793116e0
const PI_LO: f64 = f64::from_bits(0x3ca1a62633145c07); // 1.2246467991473532072e-16
/// fdlibm's `atan` polynomial: `atan(u) = u - u (s1 + s2)`.
const AT: [f64; 11] = [
    f64::from_bits(0x3fd555555555550d), // 3.33333333333329318027e-1
    f64::from_bits(0xbfc999999998ebc4), // -1.99999999998764832476e-1
    f64::from_bits(0x3fc24924920083ff), // 1.42857142725034663711e-1
    f64::from_bits(0xbfbc71c6fe231671), // -1.11111104054623557880e-1
    f64::from_bits(0x3fb745cdc54c206e), // 9.09088713343650656196e-2
    f64::from_bits(0xbfb3b0f2af749a6d), // -7.69187620504482999495e-2
    f64::from_bits(0x3fb10d66a0d03d51), // 6.66107313738753120669e-2
    f64::from_bits(0xbfadde2d52defd9a), // -5.83357013379057348645e-2
    f64::from_bits(0x3fa97b4b24760deb), // 4.97687799461593236017e-2
    f64::from_bits(0xbfa2b4442c6a6c2f), // -3.65315727442169155270e-2
    f64::from_bits(0x3f90ad3ae322da11), // 1.62858201153657823623e-2
];

/// `atan2(y, x)` in `[-pi, pi]`, branch-free (see the module notes).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay > ax;
    let mut n = if swap { ax } else { ay };
    let mut d = if swap { ay } else { ax };
    // Keep 16 n and 2 d + n finite: an exact scaling of both.
    let huge = d > f64::MAX / 32.0;
    n = if huge { n * TWO_M24 } else { n };
    d = if huge { d * TWO_M24 } else { d };
    // t = n / d in [0, 1], reduced without a first division.
    let mid = 16.0 * n >= 7.0 * d;
    let high = 16.0 * n >= 11.0 * d;
    let num = if high {
        n - d
    } else if mid {
        (n + n) - d
    } else {
        n
    };
    let den = if high {
        n + d
    } else if mid {
        (d + d) + n
    } else {
        d
    };
    let u = num / den;
    let z = u * u;
    let w = z * z;
    // fdlibm's two halves, each by Estrin's scheme in w = u^4.
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 = z * (((AT[0] + AT[2] * w) + (AT[4] + AT[6] * w) * w2) + ((AT[8] + AT[10] * w) * w4));
    let s2 = w * (((AT[1] + AT[3] * w) + (AT[5] + AT[7] * w) * w2) + AT[9] * w4);
    let (hi, lo) = if high {
        (ATAN_ONE_HI, ATAN_ONE_LO)
    } else {
        (ATAN_HALF_HI, ATAN_HALF_LO)
    };
    let reduced = hi - ((u * (s1 + s2) - lo) - u);
    let plain = u - u * (s1 + s2);
    let mut a = if mid { reduced } else { plain };
    // Both zero (0/0) gives 0 before the octant; both infinite is pi/4.
    a = if d == 0.0 { 0.0 } else { a };
    a = if ax == f64::INFINITY && ay == f64::INFINITY {
        ATAN_ONE_HI
    } else {
        a
    };
    // Put the octant back: swap gives pi/2 - a, a negative x (or -0) pi - ...
    let xneg = x.to_bits() & SIGN != 0;
    let (base_hi, base_lo, minus) = match (swap, xneg) {
        (false, false) => (0.0, 0.0, false),
        (true, false) => (PIO2_HI, PIO2_LO, true),
        (false, true) => (PI_HI, PI_LO, true),
        (true, true) => (PIO2_HI, PIO2_LO, false),
    };
    let signed_a = if minus { -a } else { a };
    let r = (base_hi + signed_a) + base_lo;
    let out = f64::from_bits(r.to_bits() | (y.to_bits() & SIGN));
    if x.is_nan() || y.is_nan() { x + y } else { out }
}
