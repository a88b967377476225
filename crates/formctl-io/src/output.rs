//! What a run writes: the resolved scenario, the trajectory and error
//! tables, the metrics, the figures.
//!
//! Every number is written in Rust's shortest round-trip form, so the same
//! scenario and seed give the same bytes (`metrics.json`'s `wall_time_s`
//! excepted, which measures this machine).

use crate::plot::{self, ErrorFigure, ImageFormat, TopologyFigure, TrajectoryFigure};
use crate::scenario::Scenario;
use formctl_sim::engine::metrics::closest_pair;
use formctl_sim::{Recording, RunReport};
use serde_json::{Value, json};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A failure to write an output.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file or directory could not be written.
    #[error("cannot write `{path}`: {message}")]
    Io {
        /// The path.
        path: PathBuf,
        /// What the system said.
        message: String,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// The format was not compiled in.
    #[error("{0}")]
    Unsupported(String),
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
    move |e| OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The trajectory table's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataFormat {
    /// `trajectory.csv`.
    Csv,
    /// `trajectory.parquet` (feature `parquet`).
    Parquet,
}

/// Creates `dir` (and parents) and checks that a file can be written in it,
/// before anything runs.
pub fn prepare_directory(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let probe = dir.join(".formctl-write-test");
    File::create(&probe).map_err(io_err(dir))?;
    std::fs::remove_file(&probe).map_err(io_err(&probe))?;
    Ok(())
}

/// `t,agent,x,y`, one row per agent per record, agent 0 the target.
pub fn write_trajectory_csv(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    writeln!(w, "t,agent,x,y").map_err(&e)?;
    for r in 0..rec.len() {
        let t = rec.t[r];
        let p0 = rec.target[r];
        writeln!(w, "{t},0,{},{}", p0.x, p0.y).map_err(&e)?;
        for i in 0..rec.agents {
            let p = rec.position(r, i);
            writeln!(w, "{t},{},{},{}", i + 1, p.x, p.y).map_err(&e)?;
        }
    }
    w.flush().map_err(&e)
}

/// The minimum pairwise distance of record r (`None` above the pairwise
/// limit).
fn min_pair(rec: &Recording, r: usize) -> Option<f64> {
    closest_pair(rec.agents, |i| rec.position(r, i)).map(|(d, _, _)| d)
}

/// The error series of a recording, as `errors.csv` writes them (and the
/// Python module returns them), record-major:
/// `radial[r * N + i] = |p_i - p_0| - R_i`,
/// `spacing[r * E + k] = alphahat_k - d_k`, and the smallest pairwise
/// distance of each record (`None` above the pairwise limit).
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorSeries {
    /// `rho_i - R_i`, `radial[r * N + i]`.
    pub radial: Vec<f64>,
    /// `alphahat_ij - d_ij` per edge, `spacing[r * E + k]`.
    pub spacing: Vec<f64>,
    /// The minimum pairwise distance of each record.
    pub min_pair_distance: Vec<Option<f64>>,
}

impl ErrorSeries {
    /// The series of `rec` against the scenario's formation.
    pub fn of(rec: &Recording, scenario: &Scenario) -> ErrorSeries {
        let formation = scenario.problem().formation();
        let radii = formation.radii();
        let spacing = formation.spacing();
        let mut out = ErrorSeries {
            radial: Vec::with_capacity(rec.len() * radii.len()),
            spacing: Vec::with_capacity(rec.len() * spacing.len()),
            min_pair_distance: Vec::with_capacity(rec.len()),
        };
        for r in 0..rec.len() {
            let p0 = rec.target[r];
            for (i, radius) in radii.iter().enumerate() {
                out.radial.push((rec.position(r, i) - p0).norm() - radius);
            }
            for (k, d) in spacing.iter().enumerate() {
                out.spacing.push(rec.alphahat(r, k) - d);
            }
            out.min_pair_distance.push(min_pair(rec, r));
        }
        out
    }
}

/// `t`, `radial_error_<i>` per agent, `spacing_error_<i>_<j>` per edge,
/// `min_pair_distance` (empty above the pairwise limit).
pub fn write_errors_csv(
    path: &Path,
    rec: &Recording,
    scenario: &Scenario,
) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    let edges = scenario.problem().topology().edges();
    let mut header = String::from("t");
    for i in 0..rec.agents {
        header.push_str(&format!(",radial_error_{}", i + 1));
    }
    for ed in edges {
        header.push_str(&format!(",spacing_error_{}_{}", ed.i + 1, ed.j + 1));
    }
    header.push_str(",min_pair_distance");
    writeln!(w, "{header}").map_err(&e)?;
    let series = ErrorSeries::of(rec, scenario);
    let n = scenario.problem().formation().radii().len();
    let m = edges.len();
    let mut line = String::new();
    for r in 0..rec.len() {
        line.clear();
        line.push_str(&rec.t[r].to_string());
        for v in &series.radial[r * n..(r + 1) * n] {
            line.push(',');
            line.push_str(&v.to_string());
        }
        for v in &series.spacing[r * m..(r + 1) * m] {
            line.push(',');
            line.push_str(&v.to_string());
        }
        line.push(',');
        if let Some(d) = series.min_pair_distance[r] {
            line.push_str(&d.to_string());
        }
        writeln!(w, "{line}").map_err(&e)?;
    }
    w.flush().map_err(&e)
}

/// A finite number, or JSON `null`.
fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// `metrics.json`, with exactly the documented keys.
pub fn metrics_json(scenario: &Scenario, report: &RunReport, wall_time_s: f64) -> Value {
    let m = &report.metrics;
    let edges = scenario.problem().topology().edges();
    let spacing: Vec<Value> = edges
        .iter()
        .zip(&m.final_spacing_error)
        .map(|(e, v)| json!({"i": e.i + 1, "j": e.j + 1, "value": num(*v)}))
        .collect();
    let min_pair = match &m.min_pair_distance {
        Some(p) => {
            json!({"value": num(p.value), "t": num(p.t), "agents": [p.agents.0, p.agents.1]})
        }
        None => Value::Null,
    };
    let diverged = match &report.divergence {
        None => json!(false),
        Some(d) => json!({"t": num(d.t), "agent": d.agent, "reason": d.reason}),
    };
    let chattering = match &report.chattering {
        None => Value::Null,
        Some(c) => {
            let e = &edges[c.edge];
            json!({"t": num(c.t), "edge": [e.i + 1, e.j + 1]})
        }
    };
    let sim = scenario.simulation();
    json!({
        "formctl_version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario.name(),
        "mode": report.mode,
        "engine": report.engine,
        "method": if report.mode == "continuous" { json!(sim.method.name()) } else { Value::Null },
        "angle_error": scenario.variants().law.angle_error.name(),
        "agents": scenario.agents(),
        "edges": edges.len(),
        "duration": num(scenario.simulation().duration),
        "seed": scenario.seed(),
        "final": {
            "t": num(m.final_t),
            "radius": m.final_radius.iter().map(|v| num(*v)).collect::<Vec<_>>(),
            "radial_error": m.final_radial_error.iter().map(|v| num(*v)).collect::<Vec<_>>(),
            "spacing_error": spacing,
            "radial_error_max": num(m.radial_error_max),
            "spacing_error_max": num(m.spacing_error_max),
        },
        "min_pair_distance": min_pair,
        "convergence_time": m.convergence_time.map(num),
        "tolerance": num(m.tolerance),
        "diverged": diverged,
        "chattering": chattering,
        "solver": {
            "steps": report.solver.steps,
            "rejected": report.solver.rejected,
            "rhs_evaluations": report.solver.rhs_evaluations,
            "switches": report.solver.switches,
        },
        "wall_time_s": num(wall_time_s),
    })
}

/// Writes a JSON value, pretty-printed, with a final newline.
pub fn write_json(path: &Path, value: &Value) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".into());
    text.push('\n');
    std::fs::write(path, text).map_err(io_err(path))
}

/// The trajectory as Parquet: columns `t` (double), `agent` (int32), `x`,
/// `y` (double), one row per agent per record, agent 0 the target.
#[cfg(feature = "parquet")]
pub fn write_trajectory_parquet(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    use parquet::data_type::{DoubleType, Int32Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::parser::parse_message_type;
    use std::sync::Arc;
    let schema = Arc::new(
        parse_message_type("message trajectory { REQUIRED DOUBLE t; REQUIRED INT32 agent; REQUIRED DOUBLE x; REQUIRED DOUBLE y; }")
            .map_err(|e| OutputError::Unsupported(e.to_string()))?,
    );
    let perr = |e: parquet::errors::ParquetError| OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(path).map_err(io_err(path))?;
    let mut writer =
        SerializedFileWriter::new(file, schema, Arc::new(WriterProperties::builder().build()))
            .map_err(perr)?;
    let rows = rec.len() * (rec.agents + 1);
    let mut t = Vec::with_capacity(rows);
    let mut agent = Vec::with_capacity(rows);
    let mut x = Vec::with_capacity(rows);
    let mut y = Vec::with_capacity(rows);
    for r in 0..rec.len() {
        t.push(rec.t[r]);
        agent.push(0i32);
        x.push(rec.target[r].x);
        y.push(rec.target[r].y);
        for i in 0..rec.agents {
            let p = rec.position(r, i);
            t.push(rec.t[r]);
            agent.push(i as i32 + 1);
            x.push(p.x);
            y.push(p.y);
        }
    }
    let mut group = writer.next_row_group().map_err(perr)?;
    let mut col = 0;
    while let Some(mut c) = group.next_column().map_err(perr)? {
        match col {
            1 => c
                .typed::<Int32Type>()
                .write_batch(&agent, None, None)
                .map_err(perr)?,
            k => c
                .typed::<DoubleType>()
                .write_batch(
                    match k {
                        0 => &t,
                        2 => &x,
                        _ => &y,
                    },
                    None,
                    None,
                )
                .map_err(perr)?,
        };
        c.close().map_err(perr)?;
        col += 1;
    }
    group.close().map_err(perr)?;
    writer.close().map_err(perr)?;
    Ok(())
}

/// Without the `parquet` feature: a clear error.
#[cfg(not(feature = "parquet"))]
pub fn write_trajectory_parquet(_path: &Path, _rec: &Recording) -> Result<(), OutputError> {
    Err(OutputError::Unsupported(
        "this formctl was built without Parquet support: rebuild with `--features parquet` (cargo install --path crates/formctl-cli --features parquet)".into(),
    ))
}

/// Draws the three figures (`trajectories`, `errors`, `topology`) as PNG
/// and SVG into `dir`; returns the paths written.
pub fn write_figures(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    let n = rec.agents;
    let problem = scenario.problem();
    let agents: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            (0..rec.len())
                .map(|r| {
                    let p = rec.position(r, i);
                    (p.x, p.y)
                })
                .collect()
        })
        .collect();
    let target: Vec<(f64, f64)> = rec.target.iter().map(|p| (p.x, p.y)).collect();
    let last_target = rec.target.last().copied().unwrap_or_default();
    // The pattern turns: place the desired shape around the target's final
    // position, rotated as the agents settled (agent 1's angle), so the
    // reader compares shapes.
    let points = problem.formation().points();
    let turn = match (points.first(), rec.len().checked_sub(1)) {
        (Some(first), Some(r)) => {
            let p = rec.position(r, 0) - last_target;
            p.y.atan2(p.x) - first.y.atan2(first.x)
        }
        _ => 0.0,
    };
    let (s, c) = turn.sin_cos();
    let desired: Vec<(f64, f64)> = points
        .iter()
        .map(|q| {
            (
                last_target.x + c * q.x - s * q.y,
                last_target.y + s * q.x + c * q.y,
            )
        })
        .collect();
    let radial: Vec<(String, Vec<f64>)> = (0..n)
        .map(|i| {
            let r_i = problem.formation().radii()[i];
            (
                format!("agent {}", i + 1),
                (0..rec.len())
                    .map(|r| (rec.position(r, i) - rec.target[r]).norm() - r_i)
                    .collect(),
            )
        })
        .collect();
    let spacing: Vec<(String, Vec<f64>)> = problem
        .topology()
        .edges()
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let d = problem.formation().spacing()[k];
            (
                format!("{}→{}", e.i + 1, e.j + 1),
                (0..rec.len()).map(|r| rec.alphahat(r, k) - d).collect(),
            )
        })
        .collect();
    let mut pairs: Vec<(String, Vec<f64>)> = Vec::new();
    let mut min_pair_series: Vec<f64> = Vec::new();
    if n <= 64 {
        for i in 0..n {
            for j in (i + 1)..n {
                pairs.push((
                    format!("{}–{}", i + 1, j + 1),
                    (0..rec.len())
                        .map(|r| (rec.position(r, i) - rec.position(r, j)).norm())
                        .collect(),
                ));
            }
        }
    } else {
        min_pair_series = (0..rec.len())
            .map(|r| min_pair(rec, r).unwrap_or(f64::NAN))
            .collect();
    }
    let edges: Vec<(usize, usize, f64)> = problem
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    let layout: Vec<(f64, f64)> = points.iter().map(|q| (q.x, q.y)).collect();
    let mut written = Vec::new();
    for format in [ImageFormat::Png, ImageFormat::Svg] {
        let ext = format.extension();
        let p = dir.join(format!("trajectories.{ext}"));
        plot::draw_trajectories(
            &TrajectoryFigure {
                title,
                agents: &agents,
                target: &target,
                desired_final: &desired,
            },
            &p,
            format,
        )?;
        written.push(p);
        let p = dir.join(format!("errors.{ext}"));
        plot::draw_errors(
            &ErrorFigure {
                title,
                t: &rec.t,
                radial: &radial,
                spacing: &spacing,
                pairs: &pairs,
                min_pair: &min_pair_series,
            },
            &p,
            format,
        )?;
        written.push(p);
        let p = dir.join(format!("topology.{ext}"));
        plot::draw_topology(
            &TopologyFigure {
                title: &format!("{} — who measures whom", scenario.name()),
                positions: &layout,
                target: (0.0, 0.0),
                edges: &edges,
            },
            &p,
            format,
        )?;
        written.push(p);
    }
    Ok(written)
}
