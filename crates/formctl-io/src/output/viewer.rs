//! `view.html`: the run's interactive viewer.

use super::{OutputError, io_err, min_pair, run_data};
use crate::scenario::Scenario;
use formctl_scenario::metrics::{metrics_json, metrics_skeleton};
use formctl_sim::{Recording, RunReport};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The first `keep` bytes written to it (cut back to a character
/// boundary) and how many were written in all.
struct Prefix {
    text: String,
    bytes: Vec<u8>,
    keep: usize,
    total: usize,
}

impl Prefix {
    fn new(keep: usize) -> Self {
        Prefix {
            text: String::new(),
            bytes: Vec::new(),
            keep,
            total: 0,
        }
    }
}

impl std::io::Write for Prefix {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let room = self.keep.saturating_sub(self.bytes.len());
        self.bytes.extend_from_slice(&buf[..room.min(buf.len())]);
        self.total += buf.len();
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let valid = match std::str::from_utf8(&self.bytes) {
            Ok(t) => t.len(),
            Err(e) => e.valid_up_to(),
        };
        self.text = String::from_utf8_lossy(&self.bytes[..valid]).into_owned();
        Ok(())
    }
}

/// The metrics as `view.html` shows them: [`metrics_json`], but above
/// [`formctl_viz::viewer::MAX_VIEW_AGENTS`] agents the per-agent and
/// per-edge arrays of `final` are replaced by a sentence naming their
/// length and the file that has them (a swarm's would be a tree of
/// millions of values, cut by the panel anyway).
pub fn metrics_for_page(scenario: &Scenario, report: &RunReport, wall_time_s: f64) -> Value {
    if scenario.agents() <= formctl_viz::viewer::MAX_VIEW_AGENTS {
        return metrics_json(scenario, report, wall_time_s);
    }
    let m = &report.metrics;
    let mut v = metrics_skeleton(scenario, report, wall_time_s);
    let fin = &mut v["final"];
    for (key, len) in [
        ("radius", m.final_radius.len()),
        ("radial_error", m.final_radial_error.len()),
        ("spacing_error", m.final_spacing_error.len()),
    ] {
        fin[key] = json!(format!("({len} values: see metrics.json)"));
    }
    v
}

/// Writes `view.html` into `dir`: the run's interactive viewer, with the
/// resolved scenario and `metrics` (whose `wall_time_s` is left out, so the
/// page is byte-reproducible).
pub fn write_viewer(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
    metrics: &Value,
) -> Result<PathBuf, OutputError> {
    let path = dir.join("view.html");
    let problem = scenario.problem();
    let points = problem.formation().points();
    let edges: Vec<(usize, usize)> = problem
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j))
        .collect();
    let min_pair: Vec<f64> = (0..rec.len()).map_while(|r| min_pair(rec, r)).collect();
    let min_pair = if min_pair.len() == rec.len() {
        min_pair
    } else {
        Vec::new()
    };
    let mut metrics = metrics.clone();
    if let Some(m) = metrics.as_object_mut() {
        m.remove("wall_time_s");
    }
    // The page shows the resolved file's beginning only: a swarm's is not
    // made whole in memory for it.
    let mut scenario_text = Prefix::new(formctl_viz::viewer::MAX_PANEL_TEXT + 4);
    let _ = scenario.write_resolved_toml(&mut scenario_text);
    let alphahat_ok = rec.alphahat.len() == rec.len() * edges.len();
    let html = formctl_viz::viewer::viewer_html(&formctl_viz::viewer::ViewerData {
        run: run_data(scenario, rec, None, &points, title),
        radii: problem.formation().radii(),
        edges: &edges,
        alphahat: if alphahat_ok { &rec.alphahat } else { &[] },
        spacing: if alphahat_ok {
            problem.formation().spacing()
        } else {
            &[]
        },
        min_pair: &min_pair,
        scenario_toml: &scenario_text.text,
        scenario_toml_bytes: scenario_text.total,
        metrics: Some(&metrics),
    })
    .map_err(|e| OutputError::Unsupported(e.to_string()))?;
    std::fs::write(&path, html).map_err(io_err(&path))?;
    Ok(path)
}
