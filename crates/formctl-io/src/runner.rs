//! `formctl run`: one scenario through its engine, every output written.

use crate::output::{self, DataFormat, OutputError};
use crate::scenario::Scenario;
use formctl_sim::engine::Both;
use formctl_sim::{Mode, Observer, Recording, RunReport, SimError, Simulation, SimulationConfig};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A run that could not be carried out.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The library refused the simulation.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

pub use formctl_scenario::recording::{MAX_RECORDED_VALUES, recording_too_large, records};

/// What to write.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The output directory (created if missing).
    pub out: PathBuf,
    /// The trajectory's format.
    pub format: DataFormat,
    /// Whether to draw the figures.
    pub plots: bool,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The engine's report.
    pub report: RunReport,
    /// Every recorded state.
    pub recording: Recording,
    /// Wall-clock time of the simulation alone (s).
    pub wall_time_s: f64,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// The simulation a scenario describes.
pub fn simulation(s: &Scenario) -> Result<Simulation, SimError> {
    s.simulation_spec()
}

/// Runs the scenario, reporting every recorded state to `observer` as well,
/// and writes into `opts.out`: `scenario.toml` (resolved), the trajectory,
/// `errors.csv`, `metrics.json` and (unless disabled) the figures.
pub fn run_scenario(
    s: &Scenario,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunOutcome, RunError> {
    output::prepare_directory(&opts.out)?;
    let sim = simulation(s)?;
    let mut files = vec![write_resolved_scenario(s, &opts.out)?];
    let mut recording = Recording::default();
    let started = Instant::now();
    let report = sim.run(&mut Both(&mut recording, observer))?;
    let wall_time_s = started.elapsed().as_secs_f64();
    files.extend(write_outputs(s, &report, &recording, wall_time_s, opts)?);
    Ok(RunOutcome {
        report,
        recording,
        wall_time_s,
        files,
    })
}

/// Writes every output of a run that has already finished into
/// `opts.out` (created if missing): exactly what [`run_scenario`] writes,
/// `scenario.toml` first. `wall_time_s` goes into `metrics.json`.
pub fn write_run(
    s: &Scenario,
    report: &RunReport,
    recording: &Recording,
    wall_time_s: f64,
    opts: &RunOptions,
) -> Result<Vec<PathBuf>, OutputError> {
    output::prepare_directory(&opts.out)?;
    let mut files = vec![write_resolved_scenario(s, &opts.out)?];
    files.extend(write_outputs(s, report, recording, wall_time_s, opts)?);
    Ok(files)
}

fn write_resolved_scenario(s: &Scenario, dir: &Path) -> Result<PathBuf, OutputError> {
    let path = dir.join("scenario.toml");
    let err = |e: std::io::Error| OutputError::Io {
        path: path.clone(),
        message: e.to_string(),
    };
    let file = std::fs::File::create(&path).map_err(err)?;
    s.write_resolved_toml(&mut std::io::BufWriter::new(file))
        .map_err(err)?;
    Ok(path)
}

fn write_outputs(
    s: &Scenario,
    report: &RunReport,
    rec: &Recording,
    wall: f64,
    opts: &RunOptions,
) -> Result<Vec<PathBuf>, OutputError> {
    let dir: &Path = &opts.out;
    let mut files = Vec::new();
    let path = match opts.format {
        DataFormat::Csv => {
            let p = dir.join("trajectory.csv");
            output::write_trajectory_csv(&p, rec)?;
            p
        }
        DataFormat::Parquet => {
            let p = dir.join("trajectory.parquet");
            output::write_trajectory_parquet(&p, rec)?;
            p
        }
    };
    files.push(path);
    let p = dir.join("errors.csv");
    output::write_errors_csv(&p, rec, s)?;
    files.push(p);
    let p = dir.join("robot.csv");
    if output::write_robot_csv(&p, rec)? {
        files.push(p);
    }
    let p = dir.join("metrics.json");
    output::write_metrics_json(&p, s, report, wall)?;
    files.push(p);
    if opts.plots && !rec.is_empty() {
        let metrics = output::metrics_for_page(s, report, wall);
        let title = format!("{} ({})", s.name(), report.mode);
        files.extend(output::write_figures(dir, s, rec, &title)?);
        files.push(output::write_animation(dir, s, rec, &title)?.0);
        files.push(output::write_viewer(dir, s, rec, &title, &metrics)?);
    }
    Ok(files)
}

/// How many decimals resolve a run's recorded times: those of its output
/// interval (in sampled mode, the whole number of periods between
/// records), at most 9. Recorded times are `k dt` in floating point, so a
/// time printed with these decimals is the recorded instant without
/// round-off noise (`39.3`, not `39.300000000000004`).
pub fn time_decimals(cfg: &SimulationConfig) -> usize {
    let dt = match cfg.mode {
        Mode::Sampled { period } => period * cfg.record_every() as f64,
        Mode::Continuous { .. } => cfg.output_interval,
    };
    let mut scale = 1.0;
    for d in 0..=9 {
        let x = dt * scale;
        if (x - x.round()).abs() <= 1e-9 * x.max(1.0) {
            return d;
        }
        scale *= 10.0;
    }
    9
}

/// The summary's line on the barrier certificate.
fn safety_line(f: &formctl_sim::engine::safety::SafetyReport, dec: usize) -> String {
    let closest = if f.min_distance.is_finite() {
        format!(
            "closest points {:.4} (agents {} and {}, t = {:.dec$} s) against the radius {}",
            f.min_distance,
            f.min_distance_agents.0 + 1,
            f.min_distance_agents.1 + 1,
            f.min_distance_t,
            crate::check::short(f.radius)
        )
    } else {
        "one agent, no pair".to_string()
    };
    let hard = match f.hard_programs() {
        None => "every program solved".to_string(),
        Some(what) => format!("WARNING: {what}"),
    };
    format!(
        "  barrier ({}): changed the commands at {:.1}% of {} {}s; {closest}; {hard}",
        f.barrier,
        100.0 * f.active_fraction(),
        f.steps,
        f.unit
    )
}

/// The summary's line on a testbed's verdict.
fn robotarium_line(
    v: &formctl_sim::engine::unicycle::TestbedVerdict,
    duration: f64,
    dec: usize,
) -> String {
    use formctl_sim::engine::unicycle::Verdict;
    let said = match v.verdict() {
        Verdict::Accepted => {
            "\"No errors in your simulation! Acceptance of your experiment is likely!\"".to_string()
        }
        Verdict::Warning => "actuator errors only: a warning, the experiment may run".to_string(),
        Verdict::Refused if v.robots > formctl_core::Testbed::MAX_ROBOTS => format!(
            "{} robots, the testbed has {}",
            v.robots,
            formctl_core::Testbed::MAX_ROBOTS
        ),
        Verdict::Refused => {
            "robots too close or outside the arena: the experiment would be refused".to_string()
        }
    };
    let end = v.iterations as f64 * v.testbed.time_step;
    let steps = if (end - duration).abs() > 1e-9 * duration {
        format!(
            " ({} whole steps of {} s, to t = {end:.dec$})",
            v.iterations, v.testbed.time_step
        )
    } else {
        String::new()
    };
    format!(
        "  Robotarium ({}): {} over {} iterations{steps}: {} too close, {} outside, {} actuator; {said}",
        v.profile().name(),
        v.verdict().name(),
        v.iterations,
        v.too_close,
        v.outside,
        v.actuator
    )
}

/// The one-screen summary of a run.
pub fn summary(s: &Scenario, o: &RunOutcome) -> String {
    let m = &o.report.metrics;
    let b = s.problem().bounds();
    let mut out = String::new();
    let mut line = |t: String| {
        out.push_str(&t);
        out.push('\n');
    };
    line(format!(
        "{}: {} run, {} agents, {} edges, {} s{}",
        s.name(),
        o.report.mode,
        s.agents(),
        s.topology().edges().len(),
        s.simulation().duration,
        s.seed().map(|k| format!(", seed {k}")).unwrap_or_default()
    ));
    line(format!(
        "  c = {} vs c_min = {} ({}); h_max (Theorem 2) = {:.6}{}",
        b.c,
        b.c_min,
        if b.c_satisfied {
            "Theorem 1 holds"
        } else {
            "Theorem 1 does NOT hold"
        },
        b.h_max,
        s.simulation()
            .mode
            .period()
            .map(|h| format!("; period h = {h}"))
            .unwrap_or_default()
    ));
    if let Some(d) = &o.report.divergence {
        line(format!(
            "  DIVERGED at t = {:.6}{}: {}",
            d.t,
            d.agent.map(|a| format!(" (agent {a})")).unwrap_or_default(),
            d.reason
        ));
    }
    let dec = time_decimals(s.simulation());
    line(format!(
        "  at t = {:.dec$}: max |rho_i - R_i| = {:.3e}, max |alphahat_ij - d_ij| = {:.3e} rad",
        m.final_t, m.radial_error_max, m.spacing_error_max
    ));
    match m.convergence_time {
        Some(t) => line(format!(
            "  converged (both errors < {}) from t = {t:.dec$}",
            m.tolerance
        )),
        None => line(format!(
            "  not converged to tolerance {} by the end",
            m.tolerance
        )),
    }
    if let Some(p) = &m.min_pair_distance {
        line(format!(
            "  closest approach: agents {} and {} at {} (t = {:.dec$} s)",
            p.agents.0,
            p.agents.1,
            if p.value >= 1e-3 || p.value == 0.0 {
                format!("{:.4}", p.value)
            } else {
                format!("{:.3e}", p.value)
            },
            p.t
        ));
    }
    if let Some(f) = &o.report.safety {
        line(safety_line(f, dec));
    }
    if let Some(v) = o.report.robot.as_ref().and_then(|r| r.testbed.as_ref()) {
        line(robotarium_line(v, s.simulation().duration, dec));
    }
    line(format!(
        "  solver: {} steps, {} rejected, {} evaluations; {:.3} s wall",
        o.report.solver.steps,
        o.report.solver.rejected,
        o.report.solver.rhs_evaluations,
        o.wall_time_s
    ));
    if let Some(dir) = o.files.first().and_then(|f| f.parent()) {
        line(format!(
            "  wrote {} files to {}",
            o.files.len(),
            dir.display()
        ));
        let n = s.agents();
        let plotted = o.files.iter().any(|f| f.ends_with("trajectories.png"));
        if plotted && n > output::MAX_FIGURE_AGENTS {
            line(format!(
                "  {n} agents: the figures, the animation and view.html draw every {}th agent; topology.png/svg not drawn (a graph of {n} nodes is not readable)",
                n.div_ceil(output::MAX_FIGURE_AGENTS)
            ));
        }
    }
    out
}
