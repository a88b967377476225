//! `--set key.path=value`: edits of the raw TOML document before
//! validation.

use toml::{Table, Value};

use super::located::parse_table;
use super::validate::motion_keys;
use super::{ScenarioError, ScenarioErrors};

const RANDOM_KEYS: &[&str] = &["region", "half_width", "radius", "seed", "stream"];
const INITIAL_RANDOM_KEYS: &[&str] = &[
    "region",
    "half_width",
    "radius",
    "seed",
    "stream",
    "headings",
];

/// Every table of a scenario file (`""` is the top level) with the keys it
/// may hold. `--set` refuses any other key.
pub const KNOWN_KEYS: [(&str, &[&str]); 14] = [
    (
        "",
        &[
            "name",
            "controller",
            "formation",
            "topology",
            "target",
            "initial",
            "simulation",
            "output",
            "noise",
            "events",
            "robot",
            "safety",
            "ros2",
        ],
    ),
    (
        "controller",
        &[
            "lambda",
            "gamma",
            "mu",
            "c",
            "angle_error",
            "compensate_hold",
            "max_speed",
        ],
    ),
    (
        "formation",
        &[
            "preset", "count", "radius", "scale", "rotation", "points", "radii", "angles",
            "spacing",
        ],
    ),
    ("topology", &["preset", "measures"]),
    (
        "target",
        &[
            "motion",
            "start",
            "velocity",
            "speed",
            "amplitude",
            "omega",
            "center",
            "radius",
            "phase",
            "points",
        ],
    ),
    (
        "initial",
        &["random", "positions", "seed", "generated_from", "headings"],
    ),
    ("initial.random", INITIAL_RANDOM_KEYS),
    ("initial.generated_from", RANDOM_KEYS),
    (
        "simulation",
        &[
            "mode",
            "duration",
            "period",
            "output_interval",
            "rtol",
            "atol",
            "tolerance",
            "runaway_factor",
            "method",
            "max_steps",
            "engine",
            "delay",
            "phases",
            "jitter",
            "sampling_seed",
            "stepping",
        ],
    ),
    ("output", &["fps", "animation_seconds", "animation_size"]),
    (
        "noise",
        &["bearing", "range", "target_velocity", "seed", "interval"],
    ),
    (
        "robot",
        &[
            "model",
            "projection",
            "max_linear",
            "max_angular",
            "wheel_radius",
            "axle_length",
            "max_wheel_speed",
            "profile",
            "limit_margin",
        ],
    ),
    (
        "safety",
        &[
            "barrier",
            "safety_radius",
            "barrier_gain",
            "magnitude_limit",
            "arena",
            "sensing_radius",
            "max_iterations",
        ],
    ),
    (
        "ros2",
        &[
            "robots",
            "pose_topic",
            "pose_type",
            "cmd_topic",
            "stamped",
            "target",
            "target_topic",
            "domain_id",
            "stale_after",
        ],
    ),
];

fn keys_of(table: &str) -> Option<&'static [&'static str]> {
    KNOWN_KEYS
        .iter()
        .find(|(t, _)| *t == table)
        .map(|(_, k)| *k)
}

/// Parses the file into a TOML table and applies every `key.path=value` in
/// order (see [`apply_override`]). All malformed or unknown overrides are
/// reported together; the result is validated by
/// [`scenario_from_table`](super::scenario_from_table).
pub fn apply_overrides(text: &str, sets: &[String]) -> Result<Table, ScenarioErrors> {
    let mut table = parse_table(text)?;
    let errors: Vec<ScenarioError> = sets
        .iter()
        .filter_map(|s| apply_override(&mut table, s).err())
        .collect();
    if errors.is_empty() {
        Ok(table)
    } else {
        Err(ScenarioErrors(errors))
    }
}

/// One segment of a key path: a name and the array indices after it
/// (`radii[2]`, `positions[0][1]`).
struct Segment {
    name: String,
    indices: Vec<usize>,
}

fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(k) => (&part[..k], &part[k..]),
            None => (part, ""),
        };
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!(
                "`{path}` is not a key path like `simulation.duration` or `formation.radii[2]`"
            ));
        }
        let mut indices = Vec::new();
        while !rest.is_empty() {
            let close = rest.find(']').filter(|_| rest.starts_with('['));
            let Some(close) = close else {
                return Err(format!(
                    "`{path}`: malformed index (write `key[k]`, k from 0)"
                ));
            };
            let k: usize = rest[1..close].trim().parse().map_err(|_| {
                format!(
                    "`{path}`: the index `{}` is not a whole number >= 0",
                    &rest[1..close]
                )
            })?;
            indices.push(k);
            rest = &rest[close + 1..];
        }
        out.push(Segment {
            name: name.to_string(),
            indices,
        });
    }
    Ok(out)
}

/// The value of an override: TOML if it parses as a TOML value (`30`,
/// `-2.5`, `"sampled"`, `[1, 2]`, `{ region = "disk", radius = 3, seed = 1 }`),
/// otherwise the text itself as a string (`sampled`).
fn parse_value(text: &str) -> Value {
    match text.parse::<Value>() {
        Ok(v) => v,
        Err(_) => Value::String(text.to_string()),
    }
}

/// Applies one `key.path=value` to a raw scenario document.
///
/// The key must be one of [`KNOWN_KEYS`]; `[k]` (0-based) selects an entry
/// of an existing array. Missing tables are created. Setting one of the
/// mutually exclusive alternatives of a table removes the others, so that
/// an override can switch a file from one to another:
///
/// * `formation.preset` removes `points`, `radii`, `angles`, `spacing` (and,
///   for `big-dipper`, `count` and `radius`); `formation.points` removes
///   every other formation key; `formation.radii` removes the preset keys
///   and `points`; `formation.angles` also `spacing`, `formation.spacing`
///   also `angles`.
/// * `topology.preset` and `topology.measures` remove each other.
/// * `initial.random` (or a key inside it) removes `positions`, `seed` and
///   `generated_from`; `initial.positions` removes `random`, `seed` and
///   `generated_from` (the recorded origin no longer holds).
/// * `target.motion` removes the keys the new motion does not use.
pub fn apply_override(doc: &mut Table, set: &str) -> Result<(), ScenarioError> {
    let Some((path, value)) = set.split_once('=') else {
        return Err(ScenarioError::new(
            "--set",
            format!("`{set}` is not of the form key.path=value"),
        ));
    };
    let path = path.trim();
    let value = value.trim();
    if path.is_empty() {
        return Err(ScenarioError::new(
            "--set",
            format!("`{set}` has no key before `=`: the form is key.path=value"),
        ));
    }
    if value.is_empty() {
        return Err(ScenarioError::new(path, "no value after `=`"));
    }
    let segments = parse_path(path).map_err(|m| ScenarioError::new(path, m))?;
    check_known_keys(path, &segments)?;
    let value = parse_value(value);
    remove_alternatives(doc, &segments, &value);
    set_at(doc, path, &segments, value)
}

/// Every name of `segments` must be a known key of its table, and an index
/// may only follow the last.
fn check_known_keys(path: &str, segments: &[Segment]) -> Result<(), ScenarioError> {
    let mut table_path = String::new();
    for (k, seg) in segments.iter().enumerate() {
        let Some(keys) = keys_of(&table_path) else {
            return Err(ScenarioError::new(
                path,
                format!("`{table_path}` is a value, not a table: nothing can be set inside it"),
            ));
        };
        if !keys.contains(&seg.name.as_str()) {
            let place = if table_path.is_empty() {
                "at the top level".to_string()
            } else {
                format!("in [{table_path}]")
            };
            return Err(ScenarioError::new(
                path,
                format!(
                    "unknown key `{}` {place}: known keys are {}",
                    seg.name,
                    keys.join(", ")
                ),
            ));
        }
        if !table_path.is_empty() {
            table_path.push('.');
        }
        table_path.push_str(&seg.name);
        if !seg.indices.is_empty() && k + 1 < segments.len() {
            return Err(ScenarioError::new(
                path,
                "an index may only follow the last key",
            ));
        }
    }
    Ok(())
}

/// Sets `value` at `segments` (of `path`), creating the tables on the way;
/// an index selects an entry of an array already in the file.
fn set_at(
    doc: &mut Table,
    path: &str,
    segments: &[Segment],
    value: Value,
) -> Result<(), ScenarioError> {
    let mut table = doc;
    let (last, parents) = segments
        .split_last()
        .expect("a path has at least one segment");
    let mut walked = String::new();
    for seg in parents {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(&seg.name);
        let entry = table
            .entry(seg.name.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        table = match entry {
            Value::Table(t) => t,
            _ => {
                return Err(ScenarioError::new(
                    path,
                    format!("`{walked}` is not a table in this file"),
                ));
            }
        };
    }
    if last.indices.is_empty() {
        table.insert(last.name.clone(), value);
        return Ok(());
    }
    let Some(mut slot) = table.get_mut(&last.name) else {
        return Err(ScenarioError::new(
            path,
            format!(
                "`{}` is not in the file: an index selects an entry of an existing array",
                last.name
            ),
        ));
    };
    let mut walked = last.name.clone();
    for &k in &last.indices {
        let Value::Array(items) = slot else {
            return Err(ScenarioError::new(
                path,
                format!("`{walked}` is not an array"),
            ));
        };
        let len = items.len();
        let Some(item) = items.get_mut(k) else {
            return Err(ScenarioError::new(
                path,
                format!("index {k} is out of range: `{walked}` has {len} entries (indices from 0)"),
            ));
        };
        walked.push_str(&format!("[{k}]"));
        slot = item;
    }
    *slot = value;
    Ok(())
}

fn remove(doc: &mut Table, table: &str, keys: &[&str]) {
    if let Some(Value::Table(t)) = doc.get_mut(table) {
        for k in keys {
            t.remove(*k);
        }
    }
}

fn remove_alternatives(doc: &mut Table, segments: &[Segment], value: &Value) {
    let [table, key, ..] = segments else {
        return;
    };
    const PRESET: &[&str] = &["preset", "count", "radius", "scale", "rotation"];
    match (table.name.as_str(), key.name.as_str()) {
        ("formation", "preset") => {
            remove(doc, "formation", &["points", "radii", "angles", "spacing"]);
            if value.as_str() == Some("big-dipper") {
                remove(doc, "formation", &["count", "radius"]);
            }
        }
        ("formation", "points") => {
            remove(doc, "formation", PRESET);
            remove(doc, "formation", &["radii", "angles", "spacing"]);
        }
        ("formation", "radii") => {
            remove(doc, "formation", PRESET);
            remove(doc, "formation", &["points"]);
        }
        ("formation", "angles") => {
            remove(doc, "formation", PRESET);
            remove(doc, "formation", &["points", "spacing"]);
        }
        ("formation", "spacing") => {
            remove(doc, "formation", PRESET);
            remove(doc, "formation", &["points", "angles"]);
        }
        ("topology", "preset") => remove(doc, "topology", &["measures"]),
        ("topology", "measures") => remove(doc, "topology", &["preset"]),
        ("initial", "random") => remove(doc, "initial", &["positions", "seed", "generated_from"]),
        ("initial", "positions") => remove(doc, "initial", &["random", "seed", "generated_from"]),
        ("target", "motion") if segments.len() == 2 => {
            if let Some(keep) = value.as_str().and_then(motion_keys)
                && let Some(Value::Table(t)) = doc.get_mut("target")
            {
                t.retain(|k, _| keep.contains(&k));
            }
        }
        _ => {}
    }
}
