//! The checks every section shares: the error list [`Errs`] with its
//! number, point and seed readers, how a message shows a number, and the
//! agent numbers of the file (`1..=N`) as 0-based indices.

use formctl_core::Vec2;

use crate::scenario::ScenarioError;

/// The collected errors.
#[derive(Default)]
pub(in crate::scenario) struct Errs(pub(in crate::scenario) Vec<ScenarioError>);

impl Errs {
    pub(in crate::scenario) fn push(
        &mut self,
        field: impl Into<String>,
        message: impl Into<String>,
    ) {
        self.0.push(ScenarioError::new(field, message));
    }

    /// `v` if finite.
    pub(in crate::scenario) fn finite(&mut self, field: &str, v: f64) -> Option<f64> {
        if v.is_finite() {
            Some(v)
        } else {
            self.push(field, format!("must be a finite number, got {}", show(v)));
            None
        }
    }

    /// `v` if finite and `> 0`.
    pub(in crate::scenario) fn positive(&mut self, field: &str, v: f64) -> Option<f64> {
        let v = self.finite(field, v)?;
        if v > 0.0 {
            Some(v)
        } else {
            self.push(field, format!("must be > 0, got {}", show(v)));
            None
        }
    }

    /// An optional positive value with a default.
    pub(in crate::scenario) fn positive_or(
        &mut self,
        field: &str,
        v: Option<f64>,
        default: f64,
    ) -> Option<f64> {
        match v {
            None => Some(default),
            Some(v) => self.positive(field, v),
        }
    }

    /// A required value.
    pub(in crate::scenario) fn required<T: Copy>(
        &mut self,
        field: &str,
        v: Option<T>,
        what: &str,
    ) -> Option<T> {
        if v.is_none() {
            self.push(field, format!("missing: {what}"));
        }
        v
    }

    /// A point `[x, y]` of finite numbers.
    pub(in crate::scenario) fn point(&mut self, field: &str, v: &[f64]) -> Option<Vec2> {
        if v.len() != 2 {
            self.push(
                field,
                format!("must be a point [x, y], got {} numbers", v.len()),
            );
            return None;
        }
        for (axis, &c) in ["x", "y"].iter().zip(v) {
            if !c.is_finite() {
                self.push(
                    field,
                    format!("coordinate {axis} must be a finite number, got {}", show(c)),
                );
                return None;
            }
        }
        Some(Vec2::new(v[0], v[1]))
    }

    /// A list of points, every entry checked.
    pub(in crate::scenario) fn points(
        &mut self,
        field: &str,
        list: &[Vec<f64>],
    ) -> Option<Vec<Vec2>> {
        let mut out = Vec::with_capacity(list.len());
        let mut ok = true;
        for (k, p) in list.iter().enumerate() {
            match self.point(&format!("{field}[{k}]"), p) {
                Some(q) => out.push(q),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// A non-negative whole number (seeds, streams).
    pub(in crate::scenario) fn unsigned(&mut self, field: &str, v: i64) -> Option<u64> {
        match u64::try_from(v) {
            Ok(u) => Some(u),
            Err(_) => {
                self.push(field, format!("must be a whole number >= 0, got {v}"));
                None
            }
        }
    }

    /// A key that must not be there.
    pub(in crate::scenario) fn forbid<T>(&mut self, field: &str, v: &Option<T>, why: &str) {
        if v.is_some() {
            self.push(field, why.to_string());
        }
    }
}

/// A number as a message shows it.
pub(in crate::scenario) fn show(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// An agent number `1..=N` from the file, as a 0-based index. With `n`
/// unknown (the formation is broken) only the lower bound is checked.
pub(super) fn agent_number(x: f64, n: Option<usize>) -> Result<usize, String> {
    if !x.is_finite() || x.fract() != 0.0 {
        return Err(format!(
            "agent numbers are whole numbers 1..=N, got {}",
            show(x)
        ));
    }
    // A whole number, shown without its `.0`.
    let shown = if x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        show(x)
    };
    let range = match n {
        Some(n) => format!("1..={n}"),
        None => "1..=N".into(),
    };
    if x < 1.0 {
        return Err(format!(
            "agent {shown} does not exist: agents are numbered {range} (0 is the target, which is not in the graph)"
        ));
    }
    if let Some(n) = n
        && x > n as f64
    {
        return Err(format!(
            "agent {shown} does not exist: the formation has {n} agents, numbered {range}"
        ));
    }
    Ok(x as usize - 1)
}
