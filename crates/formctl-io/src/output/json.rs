//! `metrics.json`, streamed, and any JSON value pretty-printed.

use super::{OutputError, io_err};
use crate::scenario::Scenario;
use formctl_scenario::metrics::metrics_skeleton;
use formctl_sim::RunReport;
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
pub fn write_metrics_json(
    path: &Path,
    scenario: &Scenario,
    report: &RunReport,
    wall_time_s: f64,
) -> Result<(), OutputError> {
    use serde::Serialize;
    use serde::ser::{SerializeMap, SerializeSeq};
    let m = &report.metrics;
    let edges = scenario.problem().topology().edges();

    /// A number as [`formctl_scenario::metrics::num`] writes it.
    fn number<S: serde::Serializer>(s: S, v: f64) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(v)
        } else {
            s.serialize_none()
        }
    }
    struct Numbers<'a>(&'a [f64]);
    impl Serialize for Numbers<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            struct N(f64);
            impl Serialize for N {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    number(s, self.0)
                }
            }
            let mut seq = s.serialize_seq(Some(self.0.len()))?;
            for &v in self.0 {
                seq.serialize_element(&N(v))?;
            }
            seq.end()
        }
    }
    struct Spacing<'a>(&'a [formctl_sim::Edge], &'a [f64]);
    impl Serialize for Spacing<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            struct Item(usize, usize, f64);
            impl Serialize for Item {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    // The keys in the order a serde_json map keeps them.
                    struct V(f64);
                    impl Serialize for V {
                        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                            number(s, self.0)
                        }
                    }
                    let mut map = s.serialize_map(Some(3))?;
                    map.serialize_entry("i", &self.0)?;
                    map.serialize_entry("j", &self.1)?;
                    map.serialize_entry("value", &V(self.2))?;
                    map.end()
                }
            }
            let n = self.0.len().min(self.1.len());
            let mut seq = s.serialize_seq(Some(n))?;
            for (e, &v) in self.0.iter().zip(self.1) {
                seq.serialize_element(&Item(e.i + 1, e.j + 1, v))?;
            }
            seq.end()
        }
    }
    enum Entry<'a> {
        Value(&'a Value),
        Numbers(Numbers<'a>),
        Spacing(Spacing<'a>),
    }
    impl Serialize for Entry<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            match self {
                Entry::Value(v) => v.serialize(s),
                Entry::Numbers(n) => n.serialize(s),
                Entry::Spacing(e) => e.serialize(s),
            }
        }
    }
    /// An object whose entries are written in the order of their keys, as
    /// serde_json's map (a `BTreeMap`) writes them.
    struct Object<'a>(Vec<(&'a str, Entry<'a>)>);
    impl Serialize for Object<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut map = s.serialize_map(Some(self.0.len()))?;
            for (k, v) in &self.0 {
                map.serialize_entry(k, v)?;
            }
            map.end()
        }
    }
    struct Doc<'a>(Vec<(&'a str, DocEntry<'a>)>);
    enum DocEntry<'a> {
        Value(&'a Value),
        Final(Object<'a>),
    }
    impl Serialize for Doc<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut map = s.serialize_map(Some(self.0.len()))?;
            for (k, v) in &self.0 {
                match v {
                    DocEntry::Value(v) => map.serialize_entry(k, v)?,
                    DocEntry::Final(o) => map.serialize_entry(k, o)?,
                }
            }
            map.end()
        }
    }

    // Everything but the big arrays, from the one definition of the keys.
    let small = metrics_skeleton(scenario, report, wall_time_s);
    let top = small.as_object().expect("metrics.json is an object");
    let empty = serde_json::Map::new();
    let fin = top
        .get("final")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let mut final_entries: Vec<(&str, Entry<'_>)> = fin
        .iter()
        .filter(|(k, _)| !PER_AGENT_FINAL.contains(&k.as_str()))
        .map(|(k, v)| (k.as_str(), Entry::Value(v)))
        .collect();
    final_entries.push(("radius", Entry::Numbers(Numbers(&m.final_radius))));
    final_entries.push((
        "radial_error",
        Entry::Numbers(Numbers(&m.final_radial_error)),
    ));
    final_entries.push((
        "spacing_error",
        Entry::Spacing(Spacing(edges, &m.final_spacing_error)),
    ));
    final_entries.sort_by(|a, b| a.0.cmp(b.0));
    let mut final_obj = Some(Object(final_entries));
    let doc = Doc(top
        .iter()
        .map(|(k, v)| {
            let e = if k == "final" {
                DocEntry::Final(final_obj.take().expect("one final key"))
            } else {
                DocEntry::Value(v)
            };
            (k.as_str(), e)
        })
        .collect());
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

/// Writes a JSON value, pretty-printed, with a final newline.
pub fn write_json(path: &Path, value: &Value) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".into());
    text.push('\n');
    std::fs::write(path, text).map_err(io_err(path))
}
