//! `metrics.json`, streamed, and any JSON value pretty-printed.

use super::{OutputError, io_err};
use crate::scenario::Scenario;
use formctl_scenario::metrics::metrics_skeleton;
use formctl_sim::RunReport;
use serde::Serialize;
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde_json::Value;
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// The keys of `metrics.json`'s `final` object that hold one entry per
/// agent or per edge: [`write_metrics_json`] writes them from the metrics
/// as it goes instead of building them as JSON values first.
const PER_AGENT_FINAL: [&str; 3] = ["radius", "radial_error", "spacing_error"];

/// `metrics.json` ([`metrics_json`]) written to `path` as it is made: the
/// same bytes as [`write_json`] of [`metrics_json`], but the per-agent and
/// per-edge arrays of `final` go straight from the metrics to the file, so
/// at 10^6 agents no tree of millions of JSON values is held (it took over
/// 600 bytes per agent).
///
/// [`metrics_json`]: formctl_scenario::metrics::metrics_json
pub fn write_metrics_json(
    path: &Path,
    scenario: &Scenario,
    report: &RunReport,
    wall_time_s: f64,
) -> Result<(), OutputError> {
    // Everything but the big arrays, from the one definition of the keys.
    let small = metrics_skeleton(scenario, report, wall_time_s);
    let top = small.as_object().expect("metrics.json is an object");
    let empty = serde_json::Map::new();
    let fin = top
        .get("final")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let mut final_obj = Some(final_object(fin, scenario, report));
    let doc = Object(
        top.iter()
            .map(|(k, v)| {
                let e = if k == "final" {
                    Entry::Object(final_obj.take().expect("one final key"))
                } else {
                    Entry::Value(v)
                };
                (k.as_str(), e)
            })
            .collect(),
    );
    let err = io_err(path);
    let file = File::create(path).map_err(err)?;
    let mut w = std::io::BufWriter::new(file);
    serde_json::to_writer_pretty(&mut w, &doc).map_err(|e| OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    w.write_all(b"\n").map_err(io_err(path))?;
    w.flush().map_err(io_err(path))
}

/// `final`: the skeleton's small entries `fin`, and the per-agent and
/// per-edge arrays from the report's metrics, in the order of their keys.
fn final_object<'a>(
    fin: &'a serde_json::Map<String, Value>,
    scenario: &'a Scenario,
    report: &'a RunReport,
) -> Object<'a> {
    let m = &report.metrics;
    let edges = scenario.problem().topology().edges();
    let mut entries: Vec<(&str, Entry<'_>)> = fin
        .iter()
        .filter(|(k, _)| !PER_AGENT_FINAL.contains(&k.as_str()))
        .map(|(k, v)| (k.as_str(), Entry::Value(v)))
        .collect();
    entries.push(("radius", Entry::Numbers(Numbers(&m.final_radius))));
    entries.push((
        "radial_error",
        Entry::Numbers(Numbers(&m.final_radial_error)),
    ));
    entries.push((
        "spacing_error",
        Entry::Spacing(Spacing(edges, &m.final_spacing_error)),
    ));
    entries.sort_by(|a, b| a.0.cmp(b.0));
    Object(entries)
}

/// A number as [`formctl_scenario::metrics::num`] writes it: `null` when
/// it is not finite.
struct Number(f64);

impl Serialize for Number {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_finite() {
            s.serialize_f64(self.0)
        } else {
            s.serialize_none()
        }
    }
}

/// One number per agent.
struct Numbers<'a>(&'a [f64]);

impl Serialize for Numbers<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for &v in self.0 {
            seq.serialize_element(&Number(v))?;
        }
        seq.end()
    }
}

/// One `{i, j, value}` per edge (1-based agents).
struct Spacing<'a>(&'a [formctl_sim::Edge], &'a [f64]);

/// One edge's entry of [`Spacing`].
struct SpacingItem(usize, usize, f64);

impl Serialize for SpacingItem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // The keys in the order a serde_json map keeps them.
        let mut map = s.serialize_map(Some(3))?;
        map.serialize_entry("i", &self.0)?;
        map.serialize_entry("j", &self.1)?;
        map.serialize_entry("value", &Number(self.2))?;
        map.end()
    }
}

impl Serialize for Spacing<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let n = self.0.len().min(self.1.len());
        let mut seq = s.serialize_seq(Some(n))?;
        for (e, &v) in self.0.iter().zip(self.1) {
            seq.serialize_element(&SpacingItem(e.i + 1, e.j + 1, v))?;
        }
        seq.end()
    }
}

/// An entry of an [`Object`]: a value of the skeleton, an array streamed,
/// or an object of such entries (the document's `final`).
enum Entry<'a> {
    Value(&'a Value),
    Numbers(Numbers<'a>),
    Spacing(Spacing<'a>),
    Object(Object<'a>),
}

impl Serialize for Entry<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Entry::Value(v) => v.serialize(s),
            Entry::Numbers(n) => n.serialize(s),
            Entry::Spacing(e) => e.serialize(s),
            Entry::Object(o) => o.serialize(s),
        }
    }
}

/// An object whose entries are written in the order given (sorted by key,
/// as serde_json's map, a `BTreeMap`, writes them).
struct Object<'a>(Vec<(&'a str, Entry<'a>)>);

impl Serialize for Object<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// Writes a JSON value, pretty-printed, with a final newline.
pub fn write_json(path: &Path, value: &Value) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".into());
    text.push('\n');
    std::fs::write(path, text).map_err(io_err(path))
}
