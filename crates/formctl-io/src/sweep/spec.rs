//! The command line of a sweep: `--vary KEY=SPEC`, `--seeds A..B`,
//! `--shard K/N`, each parsed and refused with the key named.

use crate::scenario::{ScenarioError, apply_override};
use toml::{Table, Value};

/// The largest number of values one `--vary` may give, and of runs in one
/// sweep (a guard against a typo that would exhaust memory).
pub const MAX_RUNS: u64 = 10_000_000;

/// How the values of a varied key were given (kept in `sweep.toml`; the
/// figures use a logarithmic axis for `log`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// A list `v1,v2,...`.
    List,
    /// `a:b:n`, n values from a to b, both ends included.
    Linear,
    /// `a:b:n:log`, n values from a to b, evenly spaced in `log10`.
    Log,
}

impl Spacing {
    /// `"list"`, `"linear"` or `"log"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Spacing::List => "list",
            Spacing::Linear => "linear",
            Spacing::Log => "log",
        }
    }

    /// The inverse of [`Spacing::as_str`].
    pub fn parse(s: &str) -> Option<Spacing> {
        match s {
            "list" => Some(Spacing::List),
            "linear" => Some(Spacing::Linear),
            "log" => Some(Spacing::Log),
            _ => None,
        }
    }
}

/// One varied key and its values, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The scenario key as `--set` knows it (`simulation.period`,
    /// `formation.radii[2]`).
    pub key: String,
    /// The values, as TOML values (numbers, strings, booleans).
    pub values: Vec<Value>,
    /// How they were given.
    pub spacing: Spacing,
}

impl Vary {
    /// A list of values for `key` given as TOML values (a `[[sweep.vary]]`
    /// table, or the Python module's `vary`), checked against the base
    /// document `doc` as `--vary KEY=v1,v2,...` is: the key must be one a
    /// sweep may vary ([`check_key`]), the list non-empty, each value a
    /// number (finite), a string or a boolean, and no value listed twice.
    pub fn list(doc: &Table, key: &str, values: Vec<Value>) -> Result<Vary, ScenarioError> {
        check_key(doc, key)?;
        if values.is_empty() {
            return Err(ScenarioError::new(key, "has no values"));
        }
        for (k, v) in values.iter().enumerate() {
            match v {
                Value::Array(_) | Value::Table(_) | Value::Datetime(_) => {
                    return Err(ScenarioError::new(
                        key,
                        format!("value {v} is not a number or a word"),
                    ));
                }
                Value::Float(x) if !x.is_finite() => {
                    return Err(ScenarioError::new(
                        key,
                        format!("value {} is not finite", toml_text(v)),
                    ));
                }
                _ => {}
            }
            if values[..k].iter().any(|w| same(w, v)) {
                return Err(ScenarioError::new(
                    key,
                    format!("value {} is listed twice", toml_text(v)),
                ));
            }
        }
        Ok(Vary {
            key: key.to_string(),
            values,
            spacing: Spacing::List,
        })
    }

    /// The value of entry `k` as `--set` takes it (`key=value`).
    pub fn assignment(&self, k: usize) -> String {
        format!("{}={}", self.key, toml_text(&self.values[k]))
    }
}

/// `--seeds A..B`: seeds `A, A + 1, ..., B - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seeds {
    /// The first seed.
    pub start: u64,
    /// One past the last.
    pub end: u64,
}

impl Seeds {
    /// How many seeds.
    pub fn count(&self) -> u64 {
        self.end - self.start
    }
}

/// `--shard K/N`: the runs with `run % N == K`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, `0 <= K < N`.
    pub index: u64,
    /// N, `>= 1`.
    pub count: u64,
}

impl Shard {
    /// `K-of-N`, as in the shard's file names.
    pub fn tag(&self) -> String {
        format!("{}-of-{}", self.index, self.count)
    }
}

/// A value as TOML text: floats in Rust's shortest round-trip form (always
/// with a `.` or an exponent, so they read back as floats), strings quoted.
pub fn toml_text(v: &Value) -> String {
    match v {
        Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

/// A value as a column of `runs.csv` and in `summary.md`: numbers in
/// Rust's shortest round-trip form (`0.1`, `2`), strings as they are.
pub fn display(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Float(x) => x.to_string(),
        other => other.to_string(),
    }
}

/// The value as a number, when it is one.
pub fn as_number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Keys `--set` knows that a sweep cannot vary, and why.
const NOT_VARIED: &[(&str, &str)] = &[
    (
        "name",
        "the name labels the sweep and all its runs; it is not a parameter",
    ),
    (
        "initial.random.seed",
        "seeds are varied with --seeds A..B (B excluded), which keeps the stream",
    ),
    (
        "initial.seed",
        "informational (it records where explicit positions came from): varying it changes no run",
    ),
    (
        "initial.generated_from",
        "informational (it records where explicit positions came from): varying it changes no run",
    ),
    (
        "output",
        "it sets the animation of `formctl run`; a sweep writes none, so varying it changes nothing",
    ),
];

/// Keys whose value is a list (a point, a list of points or of numbers):
/// a `--vary` list cannot express them; vary one entry instead
/// (`formation.radii[2]`, `target.start[0]`).
const LIST_VALUED: &[&str] = &[
    "formation.points",
    "formation.radii",
    "formation.angles",
    "formation.spacing",
    "topology.measures",
    "target.start",
    "target.velocity",
    "target.center",
    "target.points",
    "initial.positions",
];

/// Whether `key` may be varied: it must be a key `--set` accepts (checked by
/// applying a probe value to a copy of `doc`), not a table, and not one of
/// the keys a sweep sets itself or that change nothing.
pub fn check_key(doc: &Table, key: &str) -> Result<(), ScenarioError> {
    if key.is_empty() {
        return Err(ScenarioError::new(
            "--vary",
            "no key before `=`: the form is --vary KEY=SPEC, e.g. --vary simulation.period=0.05,0.1",
        ));
    }
    let bare = key.split('[').next().unwrap_or(key);
    for (k, why) in NOT_VARIED {
        if bare == *k || bare.starts_with(&format!("{k}.")) {
            return Err(ScenarioError::new(key, format!("cannot be varied: {why}")));
        }
    }
    if LIST_VALUED.contains(&key) {
        return Err(ScenarioError::new(
            key,
            format!(
                "cannot be varied as a whole: its value is a list; vary one entry, e.g. `{key}[0]`"
            ),
        ));
    }
    if crate::scenario::KNOWN_KEYS.iter().any(|(t, _)| *t == key) {
        return Err(ScenarioError::new(
            key,
            "cannot be varied: it is a table; vary one of its keys",
        ));
    }
    // The probe: `--set` refuses unknown keys and malformed paths with the
    // key named.
    let mut probe = doc.clone();
    apply_override(&mut probe, &format!("{key}=0"))?;
    Ok(())
}

fn parse_number(key: &str, text: &str, what: &str) -> Result<f64, ScenarioError> {
    let v: f64 = text.trim().parse().map_err(|_| {
        ScenarioError::new(key, format!("{what} `{}` is not a number", text.trim()))
    })?;
    if !v.is_finite() {
        return Err(ScenarioError::new(
            key,
            format!("{what} `{}` is not finite", text.trim()),
        ));
    }
    Ok(v)
}

/// A range value rounded to 15 significant digits, so that decimal ranges
/// give the numbers a reader expects (`0.05:0.2:4` gives 0.15, not
/// 0.15000000000000002; `1:1000:4:log` gives 10 and 100). The change is at
/// most half a unit in the 15th digit; the values are recorded in
/// `sweep.toml` as they are used.
fn tidy(v: f64) -> f64 {
    format!("{v:.14e}").parse().unwrap_or(v)
}

/// A number of a range as a TOML value: an integer when both ends were
/// written as integers and the value is whole, a float otherwise.
fn range_value(v: f64, integers: bool) -> Value {
    if integers && v.fract() == 0.0 && v.abs() < 9.0e15 {
        Value::Integer(v as i64)
    } else {
        Value::Float(v)
    }
}

/// Parses `--vary KEY=SPEC` against the base document `doc`.
///
/// `SPEC` is a list `v1,v2,...` (each value as `--set` reads it: a TOML
/// value, or else a bare string such as `ring`), a linear range `a:b:n`
/// (n >= 2 values from a to b, both included, `a < b`), or a logarithmic
/// range `a:b:n:log` (the same, evenly spaced in `log10`; a and b nonzero
/// and of one sign). Inner range values are rounded to 15 significant
/// digits; they are integers when a and b are written as integers and the
/// value is whole. Every refusal names the key.
pub fn parse_vary(doc: &Table, arg: &str) -> Result<Vary, ScenarioError> {
    let Some((key, spec)) = arg.split_once('=') else {
        return Err(ScenarioError::new(
            "--vary",
            format!(
                "`{arg}` is not of the form KEY=SPEC (a list 0.05,0.1,0.2, a range a:b:n, or a:b:n:log)"
            ),
        ));
    };
    let key = key.trim();
    let spec = spec.trim();
    check_key(doc, key)?;
    if spec.is_empty() {
        return Err(ScenarioError::new(
            key,
            "no values after `=`: give a list 0.05,0.1,0.2, a range a:b:n, or a:b:n:log",
        ));
    }
    let parts: Vec<&str> = spec.split(':').collect();
    let (values, spacing) = if parts.len() == 1 {
        (parse_list(key, spec)?, Spacing::List)
    } else {
        parse_range(key, spec, &parts)?
    };
    Ok(Vary {
        key: key.to_string(),
        values,
        spacing,
    })
}

fn parse_list(key: &str, spec: &str) -> Result<Vec<Value>, ScenarioError> {
    let mut values: Vec<Value> = Vec::new();
    for (k, item) in spec.split(',').enumerate() {
        let item = item.trim();
        if item.is_empty() {
            return Err(ScenarioError::new(
                key,
                format!("value {} of the list `{spec}` is empty", k + 1),
            ));
        }
        let v = match item.parse::<Value>() {
            Ok(v) => v,
            Err(_) => Value::String(item.to_string()),
        };
        match &v {
            Value::Float(x) if !x.is_finite() => {
                return Err(ScenarioError::new(
                    key,
                    format!("value `{item}` of the list is not finite"),
                ));
            }
            Value::Array(_) | Value::Table(_) | Value::Datetime(_) => {
                return Err(ScenarioError::new(
                    key,
                    format!("value `{item}` of the list is not a number or a word"),
                ));
            }
            _ => {}
        }
        if values.iter().any(|w| same(w, &v)) {
            return Err(ScenarioError::new(
                key,
                format!("value `{item}` is listed twice in `{spec}`"),
            ));
        }
        values.push(v);
    }
    Ok(values)
}

/// Equal as values (`1` and `1.0` count as the same).
fn same(a: &Value, b: &Value) -> bool {
    match (as_number(a), as_number(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

fn parse_range(
    key: &str,
    spec: &str,
    parts: &[&str],
) -> Result<(Vec<Value>, Spacing), ScenarioError> {
    let log = match parts {
        [_, _, _] => false,
        [_, _, _, "log"] => true,
        [_, _, _, other] => {
            return Err(ScenarioError::new(
                key,
                format!("`{spec}`: the fourth part of a range may only be `log`, not `{other}`"),
            ));
        }
        _ => {
            return Err(ScenarioError::new(
                key,
                format!("`{spec}` is not a range a:b:n or a:b:n:log"),
            ));
        }
    };
    let a = parse_number(key, parts[0], "the start of the range")?;
    let b = parse_number(key, parts[1], "the end of the range")?;
    let n_text = parts[2].trim();
    let n: u64 = n_text.parse().map_err(|_| {
        ScenarioError::new(
            key,
            format!("`{spec}`: the count `{n_text}` is not a whole number >= 2"),
        )
    })?;
    if n < 2 {
        return Err(ScenarioError::new(
            key,
            format!(
                "`{spec}`: a range needs n >= 2 values (both ends are included), got {n}; for one value use --set"
            ),
        ));
    }
    if n > MAX_RUNS {
        return Err(ScenarioError::new(
            key,
            format!("`{spec}`: {n} values is more than a sweep may run ({MAX_RUNS})"),
        ));
    }
    if a == b {
        return Err(ScenarioError::new(
            key,
            format!("`{spec}`: the range is empty (start = end)"),
        ));
    }
    if a > b {
        return Err(ScenarioError::new(
            key,
            format!(
                "`{spec}`: the range is reversed (start > end); write it from the smaller value"
            ),
        ));
    }
    let integers = [parts[0], parts[1]]
        .iter()
        .all(|p| p.trim().parse::<i64>().is_ok());
    let last = (n - 1) as f64;
    let values: Vec<f64> = if log {
        if a <= 0.0 && b >= 0.0 {
            return Err(ScenarioError::new(
                key,
                format!("`{spec}`: a logarithmic range cannot reach or cross 0"),
            ));
        }
        let sign = if a > 0.0 { 1.0 } else { -1.0 };
        let (la, lb) = (libm::log10(a.abs()), libm::log10(b.abs()));
        (0..n)
            .map(|k| match k {
                0 => a,
                k if k == n - 1 => b,
                k => tidy(sign * libm::pow(10.0, la + (lb - la) * k as f64 / last)),
            })
            .collect()
    } else {
        (0..n)
            .map(|k| match k {
                0 => a,
                k if k == n - 1 => b,
                k => tidy(a + (b - a) * k as f64 / last),
            })
            .collect()
    };
    Ok((
        values
            .into_iter()
            .map(|v| range_value(v, integers))
            .collect(),
        if log { Spacing::Log } else { Spacing::Linear },
    ))
}

/// Parses `--seeds A..B` (B excluded, `A < B`, both whole numbers; seeds
/// are TOML integers, so `B - 1 <= 2^63 - 1`).
pub fn parse_seeds(arg: &str) -> Result<Seeds, ScenarioError> {
    let err = |m: String| ScenarioError::new("--seeds", m);
    let Some((a, b)) = arg.split_once("..") else {
        return Err(err(format!(
            "`{arg}` is not a range A..B (B excluded), e.g. 0..100"
        )));
    };
    let whole = |t: &str, what: &str| -> Result<u64, ScenarioError> {
        t.trim().parse::<u64>().map_err(|_| {
            err(format!(
                "`{arg}`: the {what} `{}` is not a whole number >= 0",
                t.trim()
            ))
        })
    };
    let start = whole(a, "first seed")?;
    let end = whole(b, "end")?;
    if start >= end {
        return Err(err(format!(
            "`{arg}` is {}: A..B runs the seeds A to B - 1, so B must exceed A",
            if start == end { "empty" } else { "reversed" }
        )));
    }
    if end - 1 > i64::MAX as u64 {
        return Err(err(format!(
            "`{arg}`: seeds go into initial.random.seed, a TOML integer: at most {}",
            i64::MAX
        )));
    }
    if end - start > MAX_RUNS {
        return Err(err(format!(
            "`{arg}`: {} seeds is more than a sweep may run ({MAX_RUNS})",
            end - start
        )));
    }
    Ok(Seeds { start, end })
}

/// Parses `--shard K/N` (`0 <= K < N`).
pub fn parse_shard(arg: &str) -> Result<Shard, ScenarioError> {
    let err = |m: String| ScenarioError::new("--shard", m);
    let Some((k, n)) = arg.split_once('/') else {
        return Err(err(format!(
            "`{arg}` is not of the form K/N (shard K of N, 0 <= K < N), e.g. 0/4"
        )));
    };
    let whole = |t: &str, what: &str| -> Result<u64, ScenarioError> {
        t.trim().parse::<u64>().map_err(|_| {
            err(format!(
                "`{arg}`: {what} `{}` is not a whole number",
                t.trim()
            ))
        })
    };
    let index = whole(k, "K")?;
    let count = whole(n, "N")?;
    if count == 0 {
        return Err(err(format!("`{arg}`: N must be at least 1")));
    }
    if index >= count {
        return Err(err(format!(
            "`{arg}`: K must be below N (shards are numbered 0 to N - 1)"
        )));
    }
    Ok(Shard { index, count })
}
