//! TOML text into a raw scenario, with parse errors located: line and
//! column from toml's byte span, and the dotted key at that span.

use toml::de::{DeTable, DeValue};

use super::raw::RawScenario;
use super::{Scenario, ScenarioError, ScenarioErrors};

/// Where the text came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Origin {
    /// The user's file: errors give line and column.
    File,
    /// A document rebuilt after `--set` overrides: its line numbers would
    /// mean nothing to the user, so errors give only the key.
    Edited,
}

/// Parses and validates.
pub(super) fn parse(text: &str, origin: Origin) -> Result<Scenario, ScenarioErrors> {
    match toml::from_str::<RawScenario>(text) {
        Ok(raw) => Scenario::from_raw(raw),
        Err(err) => Err(convert(text, &err, origin).into()),
    }
}

/// Parses text into a plain TOML table (for overrides), syntax errors
/// located.
pub(super) fn parse_table(text: &str) -> Result<toml::Table, ScenarioErrors> {
    text.parse::<toml::Table>()
        .map_err(|err| convert(text, &err, Origin::File).into())
}

/// One error from toml's: the key at the error's span (or `syntax` when
/// the text is not TOML at all), the position and toml's message.
pub(super) fn convert(text: &str, err: &toml::de::Error, origin: Origin) -> ScenarioError {
    let message = err.message().trim_end().to_string();
    let syntax = DeTable::parse(text).is_err();
    let span = err.span();
    let field = if syntax {
        Some("syntax".to_string())
    } else {
        span.as_ref().and_then(|s| key_at(text, s.start))
    };
    let field = field.unwrap_or_else(|| "document".to_string());
    let message = match (origin, span) {
        (Origin::File, Some(s)) => {
            let (line, column) = line_column(text, s.start);
            format!("line {line}, column {column}: {message}")
        }
        (Origin::Edited, _) => format!("{message} (in the document after --set overrides)"),
        (Origin::File, None) => message,
    };
    ScenarioError::new(field, message)
}

/// 1-based line and column (in characters) of a byte offset.
pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut line = 1;
    let mut column = 1;
    for (k, ch) in text.char_indices() {
        if k >= offset {
            break;
        }
        if ch == '\n' {
            line += 1;
            column = 1;
        } else {
            column += 1;
        }
    }
    (line, column)
}

/// The deepest key (dotted, with `[k]` for array entries) whose key or
/// value span holds `offset`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut best: Option<(usize, String)> = None;
    walk_table(doc.get_ref(), "", offset, 0, &mut best);
    best.map(|(_, path)| path)
}

fn holds(span: std::ops::Range<usize>, offset: usize) -> bool {
    span.start <= offset && offset < span.end.max(span.start + 1)
}

fn consider(best: &mut Option<(usize, String)>, depth: usize, path: &str) {
    if best.as_ref().is_none_or(|(d, _)| depth > *d) {
        *best = Some((depth, path.to_string()));
    }
}

fn walk_table(
    table: &DeTable<'_>,
    prefix: &str,
    offset: usize,
    depth: usize,
    best: &mut Option<(usize, String)>,
) {
    for (key, value) in table.iter() {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        // A table's own span (its `[header]`, or the braces of an inline
        // table) names it too: an error there, say a table where a number
        // belongs, is on this key; a key inside it is deeper and wins.
        if holds(key.span(), offset) || holds(value.span(), offset) {
            consider(best, depth + 1, &path);
        }
        walk_value(value.get_ref(), &path, offset, depth + 1, best);
    }
}

fn walk_value(
    value: &DeValue<'_>,
    path: &str,
    offset: usize,
    depth: usize,
    best: &mut Option<(usize, String)>,
) {
    match value {
        DeValue::Table(t) => walk_table(t, path, offset, depth, best),
        DeValue::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                let p = format!("{path}[{k}]");
                if holds(item.span(), offset) {
                    consider(best, depth + 1, &p);
                }
                walk_value(item.get_ref(), &p, offset, depth + 1, best);
            }
        }
        _ => {}
    }
}
