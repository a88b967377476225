//! The numbers of `summary.md` and README.md as printed, and what each must
//! be.

use super::*;

// ------------------------------------------------- the summary's numbers

/// A number as `summary.md` prints it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Token {
    pub(super) value: f64,
    /// Half a unit of the last printed digit (0 for an integer: exact).
    pub(super) half_unit: f64,
    pub(super) integer: bool,
}

/// The numbers of a line, in order: `-?d+(.d+)?(e-?d+)?` standing alone
/// (not glued to a letter, `_`, `^` or a single `.`, so `R_i^2`, `h_max`
/// and `a_ij` hold none, while `0..200` holds two).
pub(super) fn numbers(line: &str) -> Vec<Token> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut k = 0;
    while k < b.len() {
        let neg = b[k] == b'-' && k + 1 < b.len() && b[k + 1].is_ascii_digit();
        if !(b[k].is_ascii_digit() || neg) {
            k += 1;
            continue;
        }
        let prev = if k > 0 { b[k - 1] } else { b' ' };
        let glued = prev.is_ascii_alphanumeric()
            || prev == b'_'
            || prev == b'^'
            || (prev == b'.' && !(k >= 2 && b[k - 2] == b'.'));
        let start = k;
        k += usize::from(neg);
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
        let mut decimals = 0i32;
        let mut integer = true;
        if k + 1 < b.len() && b[k] == b'.' && b[k + 1].is_ascii_digit() {
            integer = false;
            k += 1;
            while k < b.len() && b[k].is_ascii_digit() {
                k += 1;
                decimals += 1;
            }
        }
        let mut exponent = 0i32;
        if k + 1 < b.len() && b[k] == b'e' {
            let mut e = k + 1;
            if b[e] == b'-' {
                e += 1;
            }
            if e < b.len() && b[e].is_ascii_digit() {
                while e < b.len() && b[e].is_ascii_digit() {
                    e += 1;
                }
                exponent = line[k + 1..e].parse().unwrap();
                integer = false;
                k = e;
            }
        }
        let next = b.get(k).copied().unwrap_or(b' ');
        if glued || next.is_ascii_alphabetic() || next == b'_' {
            continue;
        }
        let text = &line[start..k];
        out.push(Token {
            value: text.parse().unwrap(),
            half_unit: if integer {
                0.0
            } else {
                0.5 * 10f64.powi(exponent - decimals)
            },
            integer,
        });
    }
    out
}

/// What a printed number must be.
#[derive(Debug, Clone, Copy)]
pub(super) enum Expect {
    /// This value, to the printed precision.
    Value(f64),
    /// At most this (a round-off-sized residual, whose digits are noise).
    AtMost(f64),
}
pub(super) use Expect::{AtMost, Value};

#[track_caller]
pub(super) fn check_line(line: &str, expected: &[Expect]) {
    let got = numbers(line);
    assert_eq!(
        got.len(),
        expected.len(),
        "summary line has numbers {:?}, the check expects {expected:?}:\n{line}",
        got.iter().map(|t| t.value).collect::<Vec<_>>()
    );
    for (k, (t, e)) in got.iter().zip(expected).enumerate() {
        match *e {
            Value(v) => {
                let ok = if t.integer {
                    t.value == v
                } else {
                    (t.value - v).abs() <= t.half_unit * (1.0 + 1e-9) + 1e-13 * v.abs()
                };
                assert!(
                    ok,
                    "number {} of the summary line is {}, recomputed {v}:\n{line}",
                    k + 1,
                    t.value
                );
            }
            AtMost(bound) => assert!(
                t.value <= bound,
                "number {} of the summary line is {}, above {bound}:\n{line}",
                k + 1,
                t.value
            ),
        }
    }
}

pub(super) fn verdict(line: &str) -> bool {
    if line.contains("**does not hold here**") {
        false
    } else {
        assert!(line.contains("| agrees |"), "no verdict:\n{line}");
        true
    }
}

// ------------------------------------------------- the README's numbers

/// The number that follows `after` in `text`.
#[track_caller]
pub(super) fn number_after(text: &str, after: &str) -> Token {
    let at = text
        .find(after)
        .unwrap_or_else(|| panic!("README has no {after:?}: its claim changed, update this test"));
    numbers(&text[at + after.len()..])
        .into_iter()
        .next()
        .unwrap_or_else(|| panic!("no number after {after:?}"))
}

/// README.md with each paragraph on one line (its hard line breaks and
/// indents made single spaces), paragraphs apart by a blank line.
pub(super) fn readme() -> String {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    text.split("\n\n")
        .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n\n")
}

#[track_caller]
pub(super) fn same(t: Token, v: f64, what: &str) {
    assert!(
        (t.value - v).abs() <= t.half_unit * (1.0 + 1e-9) + 1e-13 * v.abs(),
        "README says {what} = {}, recomputed {v}",
        t.value
    );
}
