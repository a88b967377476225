//! `view.html`: one self-contained page to explore a run, offline.
//!
//! The page holds its script, its style and its data inline (no network,
//! no CDN): times and the target's path as float64, agent positions as
//! float32 offsets from the target (so the error is at most half a unit in
//! the last place of a float32 offset, below 1e-6 for offsets under 16),
//! spacing errors and the closest pair as float32, all base64. It shows the
//! arena on a canvas (agents, fading trails, the target and its path, the
//! desired formation as a ghost, the graph's edges on demand), playback
//! controls (play, pause, speed, a time slider, step; space and the arrow
//! keys), the error panels of `errors.png` with a cursor at the current
//! time, a tooltip with an agent's number, radius, radial and spacing
//! errors, and the resolved scenario and the metrics in a side panel.
//!
//! Large runs are decimated, and the page says what was dropped: at most
//! [`MAX_VIEW_AGENTS`] agents are kept (every k-th), and records are kept
//! every m-th so that kept agents (or kept edges) times kept records stay
//! within [`MAX_VIEW_SAMPLES`].
//!
//! The page exposes `window.formctl` for tests and scripts: `t` and `frame`
//! (the current time and record), `frames`, `times`, `agentNumbers`,
//! `positions(frame)` (`[[x, y], ...]` of the kept agents), `target(frame)`,
//! `seek(t)` (shows the last record at or before `t`, returns its index),
//! `toClient(x, y)` (a world point in CSS pixels of the viewport) and
//! `decimated`.
//!
//! Unicycles ([`RunData::robots`]) are drawn as triangles pointing along
//! their headings, centred on their controlled points (the positions, which
//! every metric is of); their headings travel as float32 (wrapped to
//! `[-pi, pi]`, so the error is below 2e-7 rad), decimated as the positions,
//! and `window.formctl.headings(frame)` returns them (`null` without
//! robots), `robotGlyph` the triangle's length and width in CSS pixels. A
//! barrier certificate ([`RunData::safety`]) adds a dashed circle of radius
//! half the safety distance around every agent, with a toggle;
//! `window.formctl.safetyRadius` is that distance (`null` without a
//! barrier). A legend below the controls then says what both are.
//!
//! The drawing (arena, robots, safety circles, error panels) is
//! [`DRAW_SCRIPT`], `viewer/draw.js`, inlined before the viewer's own
//! script; the playground (`scripts/build-playground`) inlines the same
//! file.
//!
//! [`sweep_html`] writes the page of a sweep directory: notes, figures and
//! sortable tables (the summary per grid point, the runs), each run's row
//! opening that run's viewer or, when the run's directory is not there,
//! showing the command that regenerates it.

use base64::Engine as _;
use serde_json::{Value, json};

use crate::plot::PALETTE;
use crate::plot::shapes::{ROBOT_LENGTH, ROBOT_WIDTH};
use crate::run::{RunData, RunDataError, short_number, wrap_angle};

/// At most this many agents are kept in a page (every k-th beyond).
pub const MAX_VIEW_AGENTS: usize = 1000;
/// Kept agents (or kept edges) times kept records stay within this.
pub const MAX_VIEW_SAMPLES: usize = 400_000;
/// The scenario and the metrics are shown up to this many bytes each (a
/// swarm's resolved scenario lists every position); the page says where
/// the whole text is.
pub const MAX_PANEL_TEXT: usize = 100_000;

/// The trail covers this fraction of the run's duration (as in the GIF).
pub const TRAIL_FRACTION: f64 = crate::animation::TRAIL_FRACTION;

/// The drawing module (`formctlDraw`), shared with the playground
/// (`scripts/build-playground` inlines the same file).
pub const DRAW_SCRIPT: &str = include_str!("viewer/draw.js");
const SCRIPT: &str = include_str!("viewer/view.js");
const STYLE: &str = include_str!("viewer/view.css");

/// What the viewer shows of a run.
#[derive(Debug, Clone, Copy)]
pub struct ViewerData<'a> {
    /// The recorded run.
    pub run: RunData<'a>,
    /// `R_i`, one per agent.
    pub radii: &'a [f64],
    /// The graph's edges `(i, j)`, 0-based: agent i measures agent j.
    pub edges: &'a [(usize, usize)],
    /// Continuous `alphahat`, `alphahat[r * edges.len() + k]`; may be empty.
    pub alphahat: &'a [f64],
    /// The desired `d_ij`, one per edge (empty when `alphahat` is).
    pub spacing: &'a [f64],
    /// The closest pairwise distance at each record; may be empty.
    pub min_pair: &'a [f64],
    /// The resolved scenario (TOML), shown as is; it may be only the
    /// file's first [`MAX_PANEL_TEXT`] bytes or more (a swarm's file is
    /// over 100 MB, and is not held whole to draw a page).
    pub scenario_toml: &'a str,
    /// The length of the whole resolved scenario in bytes (at least
    /// `scenario_toml.len()`), which the panel names when it cuts.
    pub scenario_toml_bytes: usize,
    /// The run's metrics, shown as JSON.
    pub metrics: Option<&'a Value>,
}

fn b64_f64(v: impl Iterator<Item = f64>) -> String {
    let bytes: Vec<u8> = v.flat_map(f64::to_le_bytes).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn b64_f32(v: impl Iterator<Item = f64>) -> String {
    let bytes: Vec<u8> = v.flat_map(|x| (x as f32).to_le_bytes()).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Text for HTML element content.
fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// `text` cut to [`MAX_PANEL_TEXT`] bytes (at a character boundary), saying
/// so and naming the file that holds it all.
fn panel_text(text: &str, total_bytes: usize, file: &str) -> String {
    let total_bytes = total_bytes.max(text.len());
    if total_bytes <= MAX_PANEL_TEXT {
        return text.to_string();
    }
    let mut end = MAX_PANEL_TEXT.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!(
        "{}\n… (cut at {MAX_PANEL_TEXT} of {} bytes: the whole text is {file}, next to this page)",
        &text[..end],
        total_bytes
    )
}

/// JSON safe inside `<script>`: no `</` can close the element.
fn script_json(v: &Value) -> String {
    v.to_string().replace("</", "<\\/")
}

/// What the page keeps of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Decimation {
    /// Kept agents (0-based), every `agent_stride`-th.
    pub agents: Vec<usize>,
    /// Every how many agents one is kept.
    pub agent_stride: usize,
    /// Kept edges (indices into the edge list): those whose measuring agent is kept.
    pub edges: Vec<usize>,
    /// Kept records, every `record_stride`-th (and the last).
    pub records: Vec<usize>,
    /// Every how many records one is kept.
    pub record_stride: usize,
}

impl Decimation {
    /// What the page keeps of a run of `agents` agents, `edges` edges (by
    /// their measuring agent) and `records` records.
    pub fn new(agents: usize, edge_owner: &[usize], records: usize) -> Self {
        let agent_stride = agents.div_ceil(MAX_VIEW_AGENTS).max(1);
        let kept: Vec<usize> = (0..agents).step_by(agent_stride).collect();
        let edges: Vec<usize> = edge_owner
            .iter()
            .enumerate()
            .filter(|(_, i)| **i % agent_stride == 0)
            .map(|(k, _)| k)
            .take(MAX_VIEW_AGENTS * 4)
            .collect();
        let width = kept.len().max(edges.len()).max(1);
        let record_stride = (records * width).div_ceil(MAX_VIEW_SAMPLES).max(1);
        let mut recs: Vec<usize> = (0..records).step_by(record_stride).collect();
        if records > 0 && recs.last() != Some(&(records - 1)) {
            recs.push(records - 1);
        }
        Self {
            agents: kept,
            agent_stride,
            edges,
            records: recs,
            record_stride,
        }
    }

    /// Whether anything was dropped.
    pub fn is_decimated(&self) -> bool {
        self.agent_stride > 1 || self.record_stride > 1
    }
}

/// Why the viewer could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ViewerError {
    /// The run data are inconsistent.
    #[error(transparent)]
    Data(#[from] RunDataError),
}

/// The viewer page of a run, as one HTML document.
pub fn viewer_html(data: &ViewerData) -> Result<String, ViewerError> {
    check_viewer_data(data)?;
    let run = &data.run;
    let owners: Vec<usize> = data.edges.iter().map(|&(i, _)| i).collect();
    let dec = Decimation::new(run.agents, &owners, run.len());
    let note = decimation_note(&dec, run.agents, data.edges.len(), run.len());
    let payload = viewer_payload(data, &dec, &note);
    Ok(page_html(data, &payload, &note))
}

/// The run's data, refused when its parts do not fit one another.
fn check_viewer_data(data: &ViewerData) -> Result<(), ViewerError> {
    let run = &data.run;
    run.validate()?;
    let n = run.agents;
    let e = data.edges.len();
    if data.radii.len() != n {
        return Err(RunDataError(format!("{} radii for {n} agents", data.radii.len())).into());
    }
    if data.edges.iter().any(|&(i, j)| i >= n || j >= n) {
        return Err(RunDataError("an edge names an agent beyond N".into()).into());
    }
    let with_spacing = !data.alphahat.is_empty();
    if with_spacing && (data.alphahat.len() != run.len() * e || data.spacing.len() != e) {
        return Err(RunDataError(format!(
            "{} alphahat values and {} spacings for {} records of {e} edges",
            data.alphahat.len(),
            data.spacing.len(),
            run.len()
        ))
        .into());
    }
    if !data.min_pair.is_empty() && data.min_pair.len() != run.len() {
        return Err(RunDataError(format!(
            "{} closest-pair values for {} records",
            data.min_pair.len(),
            run.len()
        ))
        .into());
    }
    Ok(())
}

/// What the page says it left out: agents, records and edges kept by `dec`
/// of `n` agents, `e` edges and `records` records.
fn decimation_note(dec: &Decimation, n: usize, e: usize, records: usize) -> Vec<String> {
    let recs = &dec.records;
    let mut note = Vec::new();
    if dec.agent_stride > 1 {
        note.push(format!(
            "{} of {} agents shown (every {})",
            dec.agents.len(),
            n,
            ordinal(dec.agent_stride)
        ));
    }
    if dec.record_stride > 1 {
        note.push(format!(
            "{} of {} records kept (every {} and the last)",
            recs.len(),
            records,
            ordinal(dec.record_stride)
        ));
    }
    if dec.edges.len() < e {
        note.push(format!(
            "spacing errors of {} of {} edges",
            dec.edges.len(),
            e
        ));
    }
    note
}

/// `k` as an English ordinal: 2nd, 3rd, 11th, 21st.
fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

/// The page's data: the kept records of the kept agents and edges, and the
/// robots' headings and the barrier's radius when the run has them.
fn viewer_payload(data: &ViewerData, dec: &Decimation, note: &[String]) -> Value {
    let run = &data.run;
    let n = run.agents;
    let e = data.edges.len();
    let with_spacing = !data.alphahat.is_empty();
    let recs = &dec.records;
    let slot: Vec<Option<usize>> = {
        let mut s = vec![None; n];
        for (k, &i) in dec.agents.iter().enumerate() {
            s[i] = Some(k);
        }
        s
    };
    let rel = recs.iter().flat_map(|&r| {
        let p0 = run.target[r];
        dec.agents.iter().flat_map(move |&i| {
            let d = run.position(r, i) - p0;
            [d.x, d.y]
        })
    });
    let edges_json: Vec<Value> = dec
        .edges
        .iter()
        .map(|&k| {
            let (i, j) = data.edges[k];
            json!([slot[i], slot[j], i + 1, j + 1])
        })
        .collect();
    let spacing = with_spacing.then(|| {
        b64_f32(recs.iter().flat_map(|&r| {
            dec.edges
                .iter()
                .map(move |&k| data.alphahat[r * e + k] - data.spacing[k])
        }))
    });
    let mut payload = json!({
        "title": run.title,
        "agents": n,
        "agentNumbers": dec.agents.iter().map(|i| i + 1).collect::<Vec<_>>(),
        "records": run.len(),
        "t": b64_f64(recs.iter().map(|&r| run.t[r])),
        "target": b64_f64(recs.iter().flat_map(|&r| [run.target[r].x, run.target[r].y])),
        "rel": b64_f32(rel),
        "radii": dec.agents.iter().map(|&i| data.radii[i]).collect::<Vec<_>>(),
        "formation": dec.agents.iter().filter_map(|&i| run.formation.get(i).map(|q| [q.x, q.y])).collect::<Vec<_>>(),
        "edges": edges_json,
        "spacing": spacing,
        "minPair": (!data.min_pair.is_empty()).then(|| b64_f64(recs.iter().map(|&r| data.min_pair[r]))),
        "palette": PALETTE.iter().map(|&(r, g, b)| format!("rgb({r},{g},{b})")).collect::<Vec<_>>(),
        "trailFraction": TRAIL_FRACTION,
        "note": note.join("; "),
        "decimated": dec.is_decimated(),
    });
    // Unicycles and barriers only: a page without either keeps its bytes.
    if let Some(rb) = &run.robots {
        let headings = recs.iter().flat_map(|&r| {
            dec.agents
                .iter()
                .map(move |&i| wrap_angle(rb.headings[r * n + i]))
        });
        payload["headings"] = json!(b64_f32(headings));
        payload["projection"] = json!(rb.projection);
        payload["robotGlyph"] = json!({"length": ROBOT_LENGTH, "width": ROBOT_WIDTH});
    }
    if let Some(safety) = &run.safety {
        payload["safety"] = json!({
            "distance": safety.distance,
            "safetyRadius": safety.safety_radius,
            "projection": safety.projection,
        });
    }
    payload
}

/// The HTML document around `payload`.
fn page_html(data: &ViewerData, payload: &Value, note: &[String]) -> String {
    let run = &data.run;
    let legend = legend_html(run);
    let safety_toggle = if run.safety.is_some() {
        "\n<label><input id=\"show-safety\" type=\"checkbox\" checked> safety radius</label>"
    } else {
        ""
    };
    let metrics = data
        .metrics
        .map(|m| serde_json::to_string_pretty(m).unwrap_or_default())
        .unwrap_or_else(|| "(no metrics)".into());
    let title = escape_html(run.title);
    let note_html = if note.is_empty() {
        String::new()
    } else {
        format!(
            "<p class=\"note\" id=\"note\">Decimated for the page: {}.</p>",
            escape_html(&note.join("; "))
        )
    };
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>formctl · {title}</title>
<style>
{STYLE}</style>
</head>
<body>
<header><h1>{title}</h1>{note_html}</header>
<main>
<section class="arena">
<div class="stage"><canvas id="arena" tabindex="0" aria-label="the arena"></canvas><div id="tip" hidden></div></div>
<div class="controls">
<button id="step-back" title="previous record (←)">◀ step</button>
<button id="play" title="play / pause (space)">play</button>
<button id="step-fwd" title="next record (→)">step ▶</button>
<input id="slider" type="range" min="0" value="0" step="1" aria-label="time">
<span id="clock">t = 0 s</span>
<label>speed <select id="speed"><option>0.25</option><option>0.5</option><option>1</option><option>2</option><option selected>4</option><option>8</option><option>16</option></select>×</label>
<label><input id="show-trails" type="checkbox" checked> trails</label>
<label><input id="show-ghost" type="checkbox" checked> formation</label>
<label><input id="show-edges" type="checkbox"> edges</label>{safety_toggle}
</div>{legend}
<p class="help">Space plays and pauses, ← → step one record (with Shift ten), Home and End jump to the ends. Hover an agent for its errors. The ghost is the desired formation, turned to fit the agents best.</p>
</section>
<section class="plots"><canvas id="plots" aria-label="radial errors, spacing errors and pairwise distances against time"></canvas></section>
<aside>
<details open><summary>Metrics</summary><pre id="metrics">{metrics}</pre></details>
<details><summary>Scenario (resolved)</summary><pre id="scenario">{scenario}</pre></details>
</aside>
</main>
<script id="formctl-data" type="application/json">{data}</script>
<script>
{DRAW_SCRIPT}{SCRIPT}</script>
</body>
</html>
"#,
        metrics = escape_html(&panel_text(&metrics, metrics.len(), "metrics.json")),
        scenario = escape_html(&panel_text(
            data.scenario_toml,
            data.scenario_toml_bytes,
            "scenario.toml"
        )),
        data = script_json(payload),
    )
}

/// The legend of what unicycles and a barrier add to the arena (empty for
/// a run with neither).
fn legend_html(run: &RunData) -> String {
    let mut items = Vec::new();
    if let Some(rb) = &run.robots {
        items.push(format!(
            "<span class=\"key\">▲</span> robot: pointing along its heading θ, centred on its controlled point, {} ahead of the wheel axle (the point the law steers; every metric and the tooltip are of it)",
            escape_html(&short_number(rb.projection))
        ));
    }
    if let Some(safety) = &run.safety {
        items.push(format!(
            "<span class=\"key ring\"></span> {}",
            escape_html(&safety.description())
        ));
    }
    if items.is_empty() {
        return String::new();
    }
    format!(
        "\n<ul class=\"legend\" id=\"legend\">{}</ul>",
        items
            .iter()
            .map(|i| format!("<li>{i}</li>"))
            .collect::<String>()
    )
}

/// One row of a table of a sweep's page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepRow {
    /// The cells, one per column, as text.
    pub cells: Vec<String>,
    /// The run's `view.html`, relative to the sweep's page, when the run's
    /// directory exists.
    pub link: Option<String>,
    /// The `formctl run` command that regenerates the run (shown when
    /// there is no link).
    pub command: Option<String>,
}

/// One table of a sweep's page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepTable {
    /// Its heading; the table's `id` is `table-K`, K its place on the page.
    pub title: String,
    /// Column names.
    pub columns: Vec<String>,
    /// The rows, in order.
    pub rows: Vec<SweepRow>,
}

/// The page of a sweep directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepPage {
    /// The sweep's title.
    pub title: String,
    /// Paragraphs of plain text below the title.
    pub notes: Vec<String>,
    /// Images to show (paths relative to the page, e.g. `success.png`).
    pub figures: Vec<String>,
    /// The tables, in order.
    pub tables: Vec<SweepTable>,
}

fn sweep_table_html(k: usize, table: &SweepTable) -> String {
    // The last column says how to see the run, when any row has a way.
    let reproduce = table
        .rows
        .iter()
        .any(|r| r.link.is_some() || r.command.is_some());
    let mut head = String::new();
    for (c, name) in table.columns.iter().enumerate() {
        head.push_str(&format!("<th data-col=\"{c}\">{}</th>", escape_html(name)));
    }
    if reproduce {
        head.push_str("<th>reproduce</th>");
    }
    let mut body = String::new();
    for row in &table.rows {
        body.push_str("<tr>");
        for c in 0..table.columns.len() {
            let cell = row.cells.get(c).map(String::as_str).unwrap_or("");
            body.push_str(&format!("<td>{}</td>", escape_html(cell)));
        }
        if reproduce {
            match (&row.link, &row.command) {
                (Some(link), _) => body.push_str(&format!(
                    "<td><a href=\"{}\">open viewer</a></td>",
                    escape_html(link)
                )),
                (None, Some(cmd)) => {
                    body.push_str(&format!("<td><code>{}</code></td>", escape_html(cmd)))
                }
                (None, None) => body.push_str("<td></td>"),
            }
        }
        body.push_str("</tr>\n");
    }
    format!(
        "<h2>{}</h2>\n<table id=\"table-{k}\" class=\"sortable\">\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}</tbody>\n</table>\n",
        escape_html(&table.title)
    )
}

/// The `view.html` of a sweep directory: the title, the notes, the figures
/// and the tables (click a heading to sort a table by it). In a table whose
/// rows have a link or a command, the last column opens the run's viewer or
/// shows the command that regenerates the run. Offline: no script, style or
/// image from elsewhere; every text is escaped.
pub fn sweep_html(page: &SweepPage) -> String {
    let title = escape_html(&page.title);
    let mut content = String::new();
    for n in &page.notes {
        content.push_str(&format!("<p>{}</p>\n", escape_html(n)));
    }
    for f in &page.figures {
        let src = escape_html(f);
        content.push_str(&format!(
            "<figure><img src=\"{src}\" alt=\"{src}\"></figure>\n"
        ));
    }
    for (k, t) in page.tables.iter().enumerate() {
        content.push_str(&sweep_table_html(k, t));
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>formctl · {title}</title>
<style>
body {{ font: 14px/1.4 "DejaVu Sans", system-ui, sans-serif; margin: 1.5em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border-bottom: 1px solid #ddd; padding: 0.3em 0.8em; text-align: right; white-space: nowrap; }}
th {{ cursor: pointer; background: #f4f4f4; position: sticky; top: 0; }}
td:last-child {{ text-align: left; }}
code {{ background: #f4f4f4; padding: 0 0.3em; }}
figure {{ display: inline-block; margin: 0 1em 1em 0; }}
figure img {{ max-width: 100%; }}
</style>
</head>
<body>
<h1>{title}</h1>
{content}<script>
"use strict";
(function () {{
  for (const table of document.querySelectorAll("table.sortable")) {{
    const body = table.tBodies[0];
    let last = -1, dir = 1;
    for (const th of table.tHead.rows[0].cells) {{
      if (th.dataset.col === undefined) continue;
      th.addEventListener("click", () => {{
        const col = Number(th.dataset.col);
        dir = col === last ? -dir : 1;
        last = col;
        const rows = Array.from(body.rows);
        const key = (r) => r.cells[col].textContent;
        rows.sort((a, b) => {{
          const x = parseFloat(key(a)), y = parseFloat(key(b));
          const c = Number.isNaN(x) || Number.isNaN(y) ? key(a).localeCompare(key(b)) : x - y;
          return dir * c;
        }});
        for (const r of rows) body.appendChild(r);
      }});
    }}
  }}
}})();
</script>
</body>
</html>
"#
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn ordinals_read_as_english() {
        let got: Vec<String> = [1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101, 111, 112]
            .into_iter()
            .map(super::ordinal)
            .collect();
        let want = [
            "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "101st",
            "111th", "112th",
        ];
        assert_eq!(got, want);
    }
}
