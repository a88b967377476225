//! The fast engines' `tanh` and `atan2` against correctly rounded values.
//!
//! The reference is computed in double-double arithmetic (about 106 bits,
//! error-free transformations with fused multiply-add), independently of
//! the functions under test: `atan` by four argument halvings
//! `atan t = 2 atan(t / (1 + sqrt(1 + t^2)))` and its Taylor series,
//! `tanh` from `exp` by reduction `z = k ln 2 + r`, `r / 2^10` in a Taylor
//! series and ten squarings. A normalised double-double's high part is the
//! correctly rounded value, so the error in ulp is
//! `|(ours - hi) - lo| / ulp(hi)`.

use formctl_sim::engine::math::{ATAN2_MAX_ULP, TANH_MAX_ULP, atan2, tanh};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

#[derive(Clone, Copy, Debug)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd(s, b - (s - a))
}

impl Dd {
    fn from(x: f64) -> Dd {
        Dd(x, 0.0)
    }
    fn add(self, o: Dd) -> Dd {
        let s = two_sum(self.0, o.0);
        let t = two_sum(self.1, o.1);
        let v = quick_two_sum(s.0, s.1 + t.0);
        quick_two_sum(v.0, v.1 + t.1)
    }
    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
    fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let e = self.0.mul_add(o.0, -p);
        quick_two_sum(p, e + (self.0 * o.1 + self.1 * o.0))
    }
    fn mul_f(self, b: f64) -> Dd {
        self.mul(Dd::from(b))
    }
    fn div(self, o: Dd) -> Dd {
        let q1 = self.0 / o.0;
        let r = self.sub(o.mul_f(q1));
        let q2 = r.0 / o.0;
        let r = r.sub(o.mul_f(q2));
        let q3 = r.0 / o.0;
        quick_two_sum(q1, q2).add(Dd::from(q3))
    }
    fn sqrt(self) -> Dd {
        if self.0 == 0.0 {
            return Dd(0.0, 0.0);
        }
        let s = self.0.sqrt();
        let r = self.sub(Dd::from(s).mul_f(s));
        quick_two_sum(s, r.0 / (2.0 * s))
    }
}

const DD_PI: Dd = Dd(std::f64::consts::PI, 1.224_646_799_147_353_2e-16);
const DD_PIO2: Dd = Dd(std::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17);
const DD_LN2: Dd = Dd(std::f64::consts::LN_2, 2.319_046_813_846_299_6e-17);

/// `atan(t)` for `t >= 0` in double-double.
fn dd_atan(t: Dd) -> Dd {
    if t.0 > 1.0 {
        return DD_PIO2.sub(dd_atan(Dd::from(1.0).div(t)));
    }
    if t.0 < 1e-100 {
        // atan t = t - t^3/3 + ...: t itself to far below an ulp (and the
        // halvings below would lose the bits of a subnormal t).
        return t;
    }
    // Four halvings: |t| <= tan(pi/64) < 0.05.
    let mut u = t;
    for _ in 0..4 {
        let s = Dd::from(1.0).add(u.mul(u)).sqrt();
        u = u.div(Dd::from(1.0).add(s));
    }
    let u2 = u.mul(u);
    let mut term = u;
    let mut sum = u;
    let mut k = 1.0;
    loop {
        term = term.mul(u2).neg();
        let add = term.div(Dd::from(2.0 * k + 1.0));
        sum = sum.add(add);
        k += 1.0;
        if add.0.abs() < 1e-34 * sum.0.abs().max(1e-300) || k > 40.0 {
            break;
        }
    }
    sum.mul_f(16.0)
}

fn dd_atan2(y: f64, x: f64) -> Dd {
    let (ax, ay) = (x.abs(), y.abs());
    // The ratio of the smaller to the larger, so that it never overflows.
    let a = if ax == 0.0 && ay == 0.0 {
        Dd::from(0.0)
    } else if ay > ax {
        DD_PIO2.sub(dd_atan(Dd::from(ax).div(Dd::from(ay))))
    } else {
        dd_atan(Dd::from(ay).div(Dd::from(ax)))
    };
    let a = if x.is_sign_negative() {
        DD_PI.sub(a)
    } else {
        a
    };
    if y.is_sign_negative() { a.neg() } else { a }
}

/// `exp(z) - 1` for `z >= 1e-9` in double-double.
fn dd_expm1(z: f64) -> Dd {
    let k = (z / DD_LN2.0).round();
    let r = Dd::from(z).sub(DD_LN2.mul_f(k));
    let r = r.mul_f(1.0 / 1024.0);
    let mut term = r;
    let mut sum = r;
    for n in 2..14 {
        term = term.mul(r).div(Dd::from(n as f64));
        sum = sum.add(term);
    }
    // exp(r) - 1 squared up: (1 + s)^2 - 1 = s (2 + s).
    for _ in 0..10 {
        sum = sum.mul(Dd::from(2.0).add(sum));
    }
    // exp(z) - 1 = 2^k (sum + 1) - 1.
    let scale = 2f64.powi(k as i32);
    Dd(sum.0 * scale, sum.1 * scale)
        .add(Dd::from(scale))
        .sub(Dd::from(1.0))
}

fn dd_tanh(x: f64) -> Dd {
    let a = x.abs();
    let t = if a < 1e-9 {
        // x - x^3/3: the next term is below 1e-36 relative.
        let x = Dd::from(a);
        x.sub(x.mul(x).mul(x).div(Dd::from(3.0)))
    } else if a > 40.0 {
        Dd::from(1.0)
    } else {
        let e = dd_expm1(2.0 * a);
        e.div(e.add(Dd::from(2.0)))
    };
    if x.is_sign_negative() { t.neg() } else { t }
}

fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if a < f64::MIN_POSITIVE {
        return f64::from_bits(1);
    }
    let next = f64::from_bits(a.to_bits() + 1);
    next - a
}

/// Error of `got` against the exact value `exact` in ulp of the rounded one.
fn ulp_error(got: f64, exact: Dd) -> f64 {
    if got == exact.0 {
        return 0.0;
    }
    let diff = Dd::from(got).sub(exact);
    diff.0.abs() / ulp(exact.0)
}

/// A double of random sign and a magnitude log-uniform over `10^lo..10^hi`.
fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let e: f64 = rng.random_range(lo..hi);
    let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
    s * 10f64.powf(e)
}

const COUNT: usize = 10_000_000;
const CHUNK: usize = 100_000;

/// The largest ulp error over `COUNT` arguments drawn by `draw`, in
/// parallel chunks with their own seeded streams.
fn max_error<A: Send>(
    draw: impl Fn(&mut ChaCha8Rng) -> A + Sync,
    check: impl Fn(&A) -> (f64, String) + Sync,
) -> (f64, String) {
    (0..COUNT / CHUNK)
        .into_par_iter()
        .map(|c| {
            let mut rng = ChaCha8Rng::seed_from_u64(20261215);
            rng.set_stream(c as u64);
            let mut worst = (0.0f64, String::new());
            for _ in 0..CHUNK {
                let a = draw(&mut rng);
                let (e, what) = check(&a);
                if e.is_nan() || e > worst.0 {
                    worst = (e, what);
                }
            }
            worst
        })
        .reduce(
            || (0.0, String::new()),
            |a, b| if b.0.is_nan() || b.0 > a.0 { b } else { a },
        )
}

#[test]
fn tanh_is_within_its_bound_over_ten_million_arguments() {
    let (worst, at) = max_error(
        |rng| match rng.random_range(0..4u32) {
            // Where the values live: the law's spacing errors.
            0 => rng.random_range(-8.0..8.0f64),
            1 => rng.random_range(-0.6..0.6f64),
            // Near the clamp and beyond.
            2 => rng.random_range(-25.0..25.0f64),
            // Tiny to huge.
            _ => log_uniform(rng, -310.0, 3.0),
        },
        |&x| {
            let got = tanh(x);
            (ulp_error(got, dd_tanh(x)), format!("tanh({x:e}) = {got:e}"))
        },
    );
    eprintln!("tanh: max error {worst:.3} ulp at {at}");
    assert!(worst <= TANH_MAX_ULP, "{worst} ulp at {at}");
}

#[test]
fn atan2_is_within_its_bound_over_ten_million_arguments() {
    let (worst, at) = max_error(
        |rng| match rng.random_range(0..4u32) {
            // Points on the plane as the engines see them.
            0 => (
                rng.random_range(-5.0..5.0f64),
                rng.random_range(-5.0..5.0f64),
            ),
            // Both magnitudes over the whole range.
            1 => (
                log_uniform(rng, -300.0, 300.0),
                log_uniform(rng, -300.0, 300.0),
            ),
            // Near the reduction boundaries t = 7/16, 11/16 and 1.
            2 => {
                let x = rng.random_range(0.1..10.0f64);
                let t = [7.0 / 16.0, 11.0 / 16.0, 1.0][rng.random_range(0..3usize)];
                let t = t * (1.0 + rng.random_range(-1e-6..1e-6));
                let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
                (s * t * x, x * if rng.random::<bool>() { 1.0 } else { -1.0 })
            }
            // Near the axes, including the branch cut (y tiny, x < 0).
            _ => (
                log_uniform(rng, -300.0, -5.0),
                rng.random_range(-5.0..5.0f64),
            ),
        },
        |&(y, x)| {
            let got = atan2(y, x);
            (
                ulp_error(got, dd_atan2(y, x)),
                format!("atan2({y:e}, {x:e}) = {got:e}"),
            )
        },
    );
    eprintln!("atan2: max error {worst:.3} ulp at {at}");
    assert!(worst <= ATAN2_MAX_ULP, "{worst} ulp at {at}");
}

#[test]
fn special_values_are_the_ieee_ones() {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    // tanh: signed zeros, saturation, NaN.
    assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(tanh(19.1), 1.0);
    assert_eq!(tanh(-1e300), -1.0);
    assert_eq!(tanh(f64::INFINITY), 1.0);
    assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
    assert!(tanh(f64::NAN).is_nan());
    assert_eq!(tanh(5e-324), 5e-324);
    assert_eq!(tanh(1e-300), 1e-300);
    // atan2: the axes and the branch cut at y = +-0, x < 0.
    assert_eq!(atan2(0.0, 1.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(atan2(-0.0, 1.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(atan2(0.0, -1.0), PI);
    assert_eq!(atan2(-0.0, -1.0), -PI);
    assert_eq!(atan2(0.0, 0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(atan2(0.0, -0.0), PI);
    assert_eq!(atan2(-0.0, -0.0), -PI);
    assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
    assert_eq!(atan2(-1.0, -0.0), -FRAC_PI_2);
    assert_eq!(atan2(1.0, 1.0), FRAC_PI_4);
    assert_eq!(atan2(-3.0, -3.0), -3.0 * FRAC_PI_4);
    assert_eq!(atan2(f64::INFINITY, f64::INFINITY), FRAC_PI_4);
    assert_eq!(atan2(f64::INFINITY, f64::NEG_INFINITY), 3.0 * FRAC_PI_4);
    assert_eq!(atan2(1.0, f64::INFINITY), 0.0);
    assert_eq!(atan2(1.0, f64::NEG_INFINITY), PI);
    assert_eq!(atan2(f64::NEG_INFINITY, 1.0), -FRAC_PI_2);
    assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    // Huge and tiny: no overflow in the reduction, subnormals kept.
    assert_eq!(atan2(1.7e308, 1.7e308), FRAC_PI_4);
    assert!((atan2(1e308, 1.7e308) - (1e308f64 / 1.7e308).atan()).abs() < 1e-16);
    assert_eq!(atan2(5e-324, 1.0), 5e-324);
    assert_eq!(atan2(5e-324, 5e-324), FRAC_PI_4);
    // The last-resort check that the references agree with std.
    for &(y, x) in &[(0.3, 0.7), (-2.0, 0.1), (1e-5, -3.0)] {
        assert!((dd_atan2(y, x).0 - f64::atan2(y, x)).abs() <= 2.0 * ulp(f64::atan2(y, x)));
    }
    for &x in &[1e-5, 0.3, -2.5, 12.0] {
        assert!((dd_tanh(x).0 - x.tanh()).abs() <= 2.0 * ulp(x.tanh()));
    }
}
