//! The scenario parser on arbitrary documents built from the real keys:
//! every table and key of `KNOWN_KEYS`, present or not, with arbitrary
//! values and structures (numbers at the edges of `f64` and `i64`, NaN,
//! infinities, strings among the real preset names, arrays, nested
//! arrays, tables), either from nothing or on top of a shipped scenario.
//! The parser must return `Ok` or errors that each name a key (a known
//! one, or one the document holds; or `syntax`) with a reason, never
//! panic; and what it accepts must
//! resolve to a file that it accepts again, identically.

use formctl_scenario::scenario::{KNOWN_KEYS, SHIPPED, parse_scenario};
use proptest::prelude::*;
use toml::{Table, Value};

/// Strings a scenario uses, and a few it must refuse.
const WORDS: &[&str] = &[
    "ring",
    "chain",
    "star",
    "complete",
    "big-dipper",
    "polygon",
    "static",
    "linear",
    "sine",
    "circle",
    "waypoints",
    "square",
    "disk",
    "continuous",
    "sampled",
    "",
    "x",
    "RING",
];

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        prop_oneof![
            Just(0i64),
            Just(1),
            Just(2),
            Just(3),
            Just(7),
            Just(-1),
            Just(i64::MAX),
            Just(i64::MIN),
            Just(100_000),
            Just(1_000_001),
            any::<i64>(),
        ]
        .prop_map(Value::Integer),
        prop_oneof![
            Just(0.0f64),
            Just(-0.0),
            Just(0.1),
            Just(0.5),
            Just(1.1),
            Just(-1.0),
            Just(6.5),
            Just(1e-308),
            Just(5e-324),
            Just(1e308),
            Just(-1e308),
            Just(f64::MAX),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -1e3..1e3f64,
        ]
        .prop_map(Value::Float),
        any::<bool>().prop_map(Value::Boolean),
        proptest::sample::select(WORDS).prop_map(|w| Value::String(w.to_string())),
    ]
}

/// A value: a leaf, an array (of leaves or of pairs), or a small table of
/// real keys.
fn value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(3, 40, 8, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            proptest::collection::vec((leaf(), leaf()), 0..8).prop_map(|v| {
                Value::Array(
                    v.into_iter()
                        .map(|(a, b)| Value::Array(vec![a, b]))
                        .collect(),
                )
            }),
            proptest::collection::vec((proptest::sample::select(all_keys()), inner), 0..5)
                .prop_map(|kv| Value::Table(
                    kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
                )),
        ]
    })
}

/// Every key name of every table.
fn all_keys() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = KNOWN_KEYS
        .iter()
        .flat_map(|(_, k)| k.iter().copied())
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Edits of a document: `(table path, key, value or removal)`.
type Edit = (usize, usize, Option<Value>);

/// Up to `most` edits, each a removal, a plain value or any structure.
fn edits(most: usize) -> impl Strategy<Value = Vec<Edit>> {
    let change = prop_oneof![leaf(), value()];
    proptest::collection::vec(
        (
            0..KNOWN_KEYS.len(),
            0..16usize,
            proptest::option::weighted(0.85, change),
        ),
        1..most,
    )
}

/// Applies the edits to `doc`: table `KNOWN_KEYS[t]`, key number `k` of it
/// (modulo its length), set or removed. Intermediate tables are created
/// (or replace whatever value was there).
fn apply(doc: &mut Table, edits: &[Edit]) {
    for (t, k, v) in edits {
        let (path, keys) = KNOWN_KEYS[*t];
        let key = keys[*k % keys.len()];
        let mut table = &mut *doc;
        for part in path.split('.').filter(|p| !p.is_empty()) {
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            if !entry.is_table() {
                *entry = Value::Table(Table::new());
            }
            table = entry.as_table_mut().unwrap();
        }
        match v {
            Some(v) => {
                table.insert(key.to_string(), v.clone());
            }
            None => {
                table.remove(key);
            }
        }
    }
}

/// Whether `field` names a key of a scenario file: each dotted part, with
/// array positions `[k]` dropped, is a key of the table it is in (or the
/// part follows a key that holds no table of known keys, like the
/// positions inside `formation.points`).
fn names_a_key(field: &str) -> bool {
    if ["syntax", "file"].contains(&field) {
        return true;
    }
    let plain: String = {
        let mut out = String::new();
        let mut depth = 0;
        for c in field.chars() {
            match c {
                '[' => depth += 1,
                ']' => depth -= 1,
                _ if depth == 0 => out.push(c),
                _ => {}
            }
        }
        out
    };
    let mut table = String::new();
    for part in plain.split('.') {
        let Some((_, keys)) = KNOWN_KEYS.iter().find(|(t, _)| *t == table) else {
            return true;
        };
        if !keys.contains(&part) {
            return false;
        }
        table = if table.is_empty() {
            part.to_string()
        } else {
            format!("{table}.{part}")
        };
    }
    true
}

/// Whether `field` is a path into `doc` (dotted keys, `[k]` positions):
/// an error may name a key the user wrote even when it is not a known one
/// (`unknown field`).
fn in_document(doc: &Table, field: &str) -> bool {
    let mut here = Value::Table(doc.clone());
    for part in field.split('.') {
        let (key, rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        here = match here.as_table().and_then(|t| t.get(key)) {
            Some(v) => v.clone(),
            None => return false,
        };
        for index in rest.split(['[', ']']).filter(|s| !s.is_empty()) {
            let Ok(k) = index.parse::<usize>() else {
                return false;
            };
            here = match here.as_array().and_then(|a| a.get(k)) {
                Some(v) => v.clone(),
                None => return false,
            };
        }
    }
    true
}

fn check(doc: &Table) -> Result<(), TestCaseError> {
    let text = toml::to_string(doc).map_err(|e| TestCaseError::reject(e.to_string()))?;
    match parse_scenario(&text) {
        Ok(s) => {
            let resolved = s.to_resolved_toml();
            let again = parse_scenario(&resolved);
            prop_assert!(
                again.is_ok(),
                "accepted, but its resolved file is refused:\n{text}\n---\n{resolved}\n---\n{}",
                again.unwrap_err()
            );
            prop_assert_eq!(
                again.unwrap().to_resolved_toml(),
                resolved,
                "resolving twice differs:\n{}",
                text
            );
        }
        Err(errors) => {
            prop_assert!(!errors.is_empty());
            for e in errors.iter() {
                prop_assert!(
                    names_a_key(&e.field) || in_document(doc, &e.field),
                    "error on {:?}, not a key: {}\n{}",
                    e.field,
                    e.message,
                    text
                );
                prop_assert!(
                    !e.message.trim().is_empty(),
                    "no reason for {:?}\n{}",
                    e.field,
                    text
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Documents built from nothing but the real keys.
    #[test]
    fn parser_answers_every_document_of_real_keys(e in edits(24)) {
        let mut doc = Table::new();
        apply(&mut doc, &e);
        check(&doc)?;
    }

    /// A shipped scenario with some keys replaced, added or removed: deep
    /// into validation, where a value is checked against the others.
    #[test]
    fn parser_answers_every_edit_of_a_shipped_scenario(file in 0..SHIPPED.len(), e in edits(4)) {
        let mut doc: Table = SHIPPED[file].1.parse().unwrap();
        apply(&mut doc, &e);
        check(&doc)?;
    }
}

#[test]
fn the_key_check_itself_tells_keys_from_others() {
    for ok in [
        "controller.mu",
        "formation.points[2]",
        "formation.points[2][1]",
        "initial.random.seed",
        "simulation",
        "syntax",
    ] {
        assert!(names_a_key(ok), "{ok}");
    }
    for bad in ["controller.muu", "nothing", "initial.random.colour", ""] {
        assert!(!names_a_key(bad), "{bad}");
    }
}
