//! # formctl-web
//!
//! The playground's face on formctl: the scenario files, the `check` report
//! and the engines of the library crates, compiled for
//! `wasm32-unknown-unknown` and called from the page
//! (`scripts/build-playground` inlines the module into
//! `target/playground/playground.html`). No logic of its own:
//!
//! * the page's state is a scenario *document* (a TOML table), edited only
//!   through `formctl_scenario`'s `--set` machinery ([`Playground::set`]),
//!   so every edit is validated with the same code and messages as
//!   `formctl check --set`, and a refused edit leaves the state as it was;
//! * the analysis is `formctl check`'s report, as `--json` prints it
//!   ([`Playground::analysis`]);
//! * a run is `formctl_sim::Simulation::run` of the validated scenario from
//!   `t = 0` (the engine `formctl run` takes), observed at the scenario's
//!   own record times, so the positions are `trajectory.csv`'s, bit for bit;
//! * "Download TOML" is the resolved file `formctl run` writes
//!   ([`Playground::toml`]);
//! * the run's report is `metrics.json` as `formctl run` writes it, from
//!   the one construction of its keys (`formctl_scenario::metrics`), the
//!   barrier's counts (`safety`) and the testbed's verdict (`robotarium`)
//!   included ([`Playground::report`]).
//!
//! Every method is plain Rust (strings, `Vec<f64>`), so the host tests call
//! the same code the page does.
#![warn(missing_docs)]

use std::ops::ControlFlow;

use formctl_scenario::check::check_scenario_opts;
use formctl_scenario::metrics::metrics_json;
use formctl_scenario::scenario::{
    MOTIONS, PAPER_SAMPLED, SHIPPED, Scenario, ScenarioError, apply_override, scenario_from_table,
};
use formctl_sim::presets::SHAPES;
use formctl_sim::{RunReport, StateView, TargetMotion, TopologyPreset};
use serde_json::{Value, json};
use toml::Table;
use wasm_bindgen::prelude::wasm_bindgen;

/// The most values (records x (agents + edges)) a run on the page records:
/// the page keeps positions and errors of every record in memory twice
/// (the module's and the script's copies, 8 bytes each), so 4e6 values are
/// about 100 MB. Above it an edit is refused, naming
/// `simulation.output_interval`, as `formctl run` refuses above its own
/// limit.
pub const PAGE_MAX_VALUES: u64 = 4_000_000;

/// Up to this many agents the page computes the true stability
/// boundaries (`h*`) with every edit, as `formctl check` does: measured in
/// Chromium here, the paper's seven agents take 15-35 ms for the whole
/// check, and the boundary's cost grows as `N^3` (a few hundred eigenvalue
/// problems of size `2N`; 100 agents take 27 s natively). Above it
/// [`Playground::analysis_live`] leaves them out, and the page computes
/// them apart, in a worker, with [`Playground::analysis`].
pub const LIVE_BOUNDARY_AGENTS: usize = 12;

/// A run as the page draws it, record by record.
#[derive(Debug, Default, Clone)]
struct Run {
    t: Vec<f64>,
    /// `x, y` of the target per record.
    target: Vec<f64>,
    /// `x, y` of every agent per record (record-major).
    positions: Vec<f64>,
    /// `rho_i - R_i` per record and agent (NaN for an agent that left).
    radial: Vec<f64>,
    /// The spacing error of every edge per record, as the law forms it.
    spacing: Vec<f64>,
    /// Unicycles: every robot's heading `theta` per record (rad, as
    /// `trajectory.csv` writes it); empty for single integrators.
    headings: Vec<f64>,
    /// `metrics`, `engine`, `diverged`, ... of the run (JSON).
    summary: Value,
    /// The engine's report of a run that finished (`metrics.json`'s source).
    report: Option<RunReport>,
}

impl Run {
    fn observe(&mut self, s: &StateView<'_>) {
        self.t.push(s.t);
        self.target.extend([s.target.x, s.target.y]);
        for (i, (&x, &y)) in s.xs.iter().zip(s.ys).enumerate() {
            self.positions.extend([x, y]);
            let e = if s.is_active(i) {
                s.radial_error(i)
            } else {
                f64::NAN
            };
            self.radial.push(e);
        }
        if let Some(rb) = &s.robot {
            self.headings.extend_from_slice(rb.theta);
        }
        let edges = s.problem.topology().edges();
        for (k, e) in edges.iter().enumerate() {
            let live = s.is_active(e.i) && s.is_active(e.j);
            self.spacing
                .push(if live { s.spacing_error(k) } else { f64::NAN });
        }
    }
}

/// One scenario on the page: its document, the validated scenario and its
/// last run.
#[wasm_bindgen]
#[derive(Debug, Clone)]
pub struct Playground {
    doc: Table,
    scenario: Scenario,
    run: Option<Run>,
}

impl Default for Playground {
    fn default() -> Self {
        Self::new()
    }
}

/// `{"ok": false, "errors": [{"field", "message"}]}`, as `check --json`
/// lists errors.
fn refused(errors: &[ScenarioError]) -> String {
    let list: Vec<Value> = errors
        .iter()
        .map(|e| json!({"field": e.field, "message": e.message}))
        .collect();
    json!({"ok": false, "errors": list}).to_string()
}

/// Whether a run of `s` fits the page ([`PAGE_MAX_VALUES`]).
fn page_limit(s: &Scenario) -> Result<(), ScenarioError> {
    let per_record = (s.agents() + s.topology().edges().len()) as u64;
    let records = formctl_scenario::recording::records(s);
    let values = records.saturating_mul(per_record);
    if values <= PAGE_MAX_VALUES {
        return Ok(());
    }
    Err(ScenarioError::new(
        "simulation.output_interval",
        format!(
            "{records} records of {} agents and {} edges would be {values} values, above the {PAGE_MAX_VALUES} the playground keeps; record less often or shorten simulation.duration (`formctl run` keeps up to {})",
            s.agents(),
            s.topology().edges().len(),
            formctl_scenario::recording::MAX_RECORDED_VALUES
        ),
    ))
}

/// Parses and validates `doc` as the page would run it.
fn validated(doc: &Table) -> Result<Scenario, Vec<ScenarioError>> {
    let s = scenario_from_table(doc).map_err(|e| e.0)?;
    page_limit(&s).map_err(|e| vec![e])?;
    Ok(s)
}

/// What the page's menus offer, as JSON: the shape presets, the graph
/// presets, the target motions with their required and optional keys, and
/// the shipped scenarios (`formctl presets`).
#[wasm_bindgen]
pub fn presets() -> String {
    json!({
        "shapes": SHAPES.iter().map(|(n, about)| json!({"name": n, "about": about})).collect::<Vec<_>>(),
        "graphs": TopologyPreset::ALL.iter().map(|(_, n, about)| json!({"name": n, "about": about})).collect::<Vec<_>>(),
        "motions": MOTIONS.iter().map(|(n, req, opt)| json!({"name": n, "required": req, "optional": opt})).collect::<Vec<_>>(),
        "shipped": SHIPPED.iter().map(|(n, _)| n.trim_end_matches(".toml")).collect::<Vec<_>>(),
    })
    .to_string()
}

/// The text of the shipped scenario `name` (`scenarios/NAME.toml`), or an
/// empty string.
#[wasm_bindgen]
pub fn shipped(name: &str) -> String {
    SHIPPED
        .iter()
        .find(|(n, _)| n.trim_end_matches(".toml") == name)
        .map(|(_, text)| text.to_string())
        .unwrap_or_default()
}

#[wasm_bindgen]
impl Playground {
    /// The paper's sampled scenario (`scenarios/paper-sampled.toml`), not
    /// yet run.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Playground {
        let doc: Table = PAPER_SAMPLED
            .parse()
            .expect("the shipped paper scenario is TOML");
        let scenario = validated(&doc).expect("the shipped paper scenario is valid");
        Playground {
            doc,
            scenario,
            run: None,
        }
    }

    /// Replaces the scenario by the TOML `text`: `{"ok": true}`, or the
    /// errors as `formctl check` lists them (with line and column for
    /// syntax errors), the current scenario kept.
    pub fn load(&mut self, text: &str) -> String {
        let scenario = match formctl_scenario::scenario::parse_scenario(text) {
            Ok(s) => s,
            Err(e) => return refused(&e.0),
        };
        if let Err(e) = page_limit(&scenario) {
            return refused(&[e]);
        }
        let doc: Table = match text.parse() {
            Ok(d) => d,
            Err(e) => return refused(&[ScenarioError::new("syntax", e.to_string())]),
        };
        self.doc = doc;
        self.scenario = scenario;
        self.run = None;
        json!({"ok": true}).to_string()
    }

    /// Applies `--set` overrides, one `key.path=value` per line, all or
    /// nothing: `{"ok": true}`, or every error (the override's own, then
    /// validation's, each naming its key), the state unchanged.
    pub fn set(&mut self, sets: &str) -> String {
        let mut doc = self.doc.clone();
        let errors: Vec<ScenarioError> = sets
            .lines()
            .filter(|l| !l.trim().is_empty())
            .filter_map(|l| apply_override(&mut doc, l).err())
            .collect();
        if !errors.is_empty() {
            return refused(&errors);
        }
        match validated(&doc) {
            Ok(s) => {
                self.doc = doc;
                self.scenario = s;
                self.run = None;
                json!({"ok": true}).to_string()
            }
            Err(e) => refused(&e),
        }
    }

    /// The document as edited (presets and random draws as the file states
    /// them): what the page keeps in its URL.
    pub fn document(&self) -> String {
        toml::to_string(&self.doc).unwrap_or_default()
    }

    /// The resolved scenario, as `formctl run` writes `scenario.toml`:
    /// `formctl run` of this file gives this page's numbers.
    pub fn toml(&self) -> String {
        self.scenario.to_resolved_toml()
    }

    /// `formctl check --json` of the scenario, without the three trial runs
    /// of the angle-error modes (`modes` is null).
    pub fn analysis(&self) -> String {
        check_scenario_opts(&self.scenario, false, false, true)
            .to_json()
            .to_string()
    }

    /// [`Playground::analysis`] up to [`LIVE_BOUNDARY_AGENTS`] agents; above,
    /// the same without the true stability boundaries (`stability_boundary`
    /// and `variant_boundary` null, their warning not raised), which is
    /// quick at any size.
    pub fn analysis_live(&self) -> String {
        let boundaries = self.scenario.agents() <= LIVE_BOUNDARY_AGENTS;
        check_scenario_opts(&self.scenario, false, false, boundaries)
            .to_json()
            .to_string()
    }

    /// `formctl check`'s report as text (the same trials left out).
    pub fn analysis_text(&self) -> String {
        check_scenario_opts(&self.scenario, false, false, true).to_text()
    }

    /// The values the page's controls show, as JSON: the gains, the mode
    /// and its period, the law's variants, the duration and tolerance, the
    /// target's motion, and the document's own tables (`doc`, for presets
    /// and the keys as written).
    pub fn values(&self) -> String {
        let s = &self.scenario;
        let g = s.gains();
        let cfg = s.simulation();
        let law = &s.variants().law;
        let motion = match s.target().motion() {
            TargetMotion::Static { .. } => "static",
            TargetMotion::Linear { .. } => "linear",
            TargetMotion::Sine { .. } => "sine",
            TargetMotion::Circle { .. } => "circle",
            TargetMotion::Waypoints { .. } => "waypoints",
        };
        json!({
            "name": s.name(),
            "agents": s.agents(),
            "edges": s.topology().edges().len(),
            "lambda": g.lambda(), "gamma": g.gamma(), "mu": g.mu(), "c": g.c(),
            "mode": cfg.mode.name(),
            "period": s.period(),
            "duration": cfg.duration,
            "output_interval": cfg.output_interval,
            "tolerance": cfg.tolerance,
            "angle_error": law.angle_error.name(),
            "compensate_hold": law.compensate_hold,
            "motion": motion,
            "events": s.variants().events.len(),
            "live_boundaries": s.agents() <= LIVE_BOUNDARY_AGENTS,
            "doc": serde_json::to_value(&self.doc).unwrap_or(Value::Null),
        })
        .to_string()
    }

    /// Runs the scenario from `t = 0` to its duration: `{"engine",
    /// "records", "t_end", "diverged", "convergence_time", "events"}`
    /// (its `metrics.json`: [`Playground::report`]).
    pub fn run(&mut self) -> String {
        let mut run = Run::default();
        let result = self.scenario.simulation_spec().and_then(|sim| {
            sim.run(&mut |s: &StateView<'_>| {
                run.observe(s);
                ControlFlow::Continue(())
            })
        });
        run.summary = match &result {
            Ok(rep) => json!({
                "ok": true,
                "engine": rep.engine,
                "records": run.t.len(),
                "t_end": rep.t_end,
                "diverged": rep.divergence.as_ref().map(|d| json!({"t": d.t, "agent": d.agent, "reason": d.reason})),
                "convergence_time": rep.metrics.convergence_time,
                "spacing_error_max": rep.metrics.spacing_error_max,
                "radial_error_max": rep.metrics.radial_error_max,
                "events": rep.events.iter().map(|e| json!({"t": e.t, "agent": e.agent + 1, "spanning_tree": e.spanning_tree})).collect::<Vec<_>>(),
            }),
            Err(e) => json!({"ok": false, "error": e.to_string()}),
        };
        run.report = result.ok();
        let out = run.summary.to_string();
        self.run = Some(run);
        out
    }

    /// The record times of the last run (s).
    pub fn times(&self) -> Vec<f64> {
        self.run.as_ref().map(|r| r.t.clone()).unwrap_or_default()
    }

    /// The target's `x, y` per record.
    pub fn targets(&self) -> Vec<f64> {
        self.run
            .as_ref()
            .map(|r| r.target.clone())
            .unwrap_or_default()
    }

    /// `metrics.json` of the last run, as `formctl run` writes it (the same
    /// function builds it), with `wall_time_s` as given: the page passes
    /// the time it measured around [`Playground::run`] (the module has no
    /// clock). `null` before a run or after one that failed.
    pub fn report(&self, wall_time_s: f64) -> String {
        match self.run.as_ref().and_then(|r| r.report.as_ref()) {
            Some(rep) => metrics_json(&self.scenario, rep, wall_time_s).to_string(),
            None => "null".into(),
        }
    }

    /// Unicycles' headings `theta` per record and robot (record-major,
    /// rad, as `trajectory.csv` writes them); empty for single
    /// integrators.
    pub fn headings(&self) -> Vec<f64> {
        self.run
            .as_ref()
            .map(|r| r.headings.clone())
            .unwrap_or_default()
    }

    /// Every agent's `x, y` per record (record-major).
    pub fn positions(&self) -> Vec<f64> {
        self.run
            .as_ref()
            .map(|r| r.positions.clone())
            .unwrap_or_default()
    }

    /// `rho_i - R_i` per record and agent.
    pub fn radial_errors(&self) -> Vec<f64> {
        self.run
            .as_ref()
            .map(|r| r.radial.clone())
            .unwrap_or_default()
    }

    /// The spacing error of every edge per record.
    pub fn spacing_errors(&self) -> Vec<f64> {
        self.run
            .as_ref()
            .map(|r| r.spacing.clone())
            .unwrap_or_default()
    }

    /// The initial positions, `x, y` per agent.
    pub fn starts(&self) -> Vec<f64> {
        self.scenario
            .initial_positions()
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect()
    }

    /// The desired formation's points `x, y` around the target.
    pub fn formation(&self) -> Vec<f64> {
        self.scenario
            .formation()
            .points()
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect()
    }

    /// The edges as `i, j` pairs (0-based; agent i measures agent j).
    pub fn edges(&self) -> Vec<u32> {
        self.scenario
            .topology()
            .edges()
            .iter()
            .flat_map(|e| [e.i as u32, e.j as u32])
            .collect()
    }

    /// The edges' weights `a_ij`, in the order of [`Playground::edges`].
    pub fn weights(&self) -> Vec<f64> {
        self.scenario
            .topology()
            .edges()
            .iter()
            .map(|e| e.weight)
            .collect()
    }

    /// The target's `x, y` at time `t` (its closed form).
    pub fn target_at(&self, t: f64) -> Vec<f64> {
        let p = self.scenario.target().position(t);
        vec![p.x, p.y]
    }
}
