//! What a run writes: the resolved scenario, the trajectory and error
//! tables, the metrics, the figures.
//!
//! Every number is written in Rust's shortest round-trip form, so the same
//! scenario and seed give the same bytes (`metrics.json`'s `wall_time_s`
//! excepted, which measures this machine).

use crate::scenario::Scenario;
use formctl_scenario::metrics::metrics_skeleton;
/// `metrics.json`'s construction, in `formctl-scenario` (the playground
/// builds the same JSON in the browser).
pub use formctl_scenario::metrics::{metrics_json, robot_json, robotarium_json, safety_json};
use formctl_scenario::output::OutputSettings;
use formctl_sim::{Edge, Recording, RunReport};
use formctl_viz::animation::AnimationSettings;
use formctl_viz::plot::{self, ErrorFigure, ImageFormat, TopologyFigure, TrajectoryFigure};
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
    /// The animation could not be made.
    #[error(transparent)]
    Animation(#[from] formctl_viz::animation::AnimationError),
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
/// before anything runs. The probe file is named after this process and
/// call, so that processes (the shards of a sweep) or threads sharing the
/// directory do not remove each other's.
pub fn prepare_directory(dir: &Path) -> Result<(), OutputError> {
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let probe = dir.join(format!(".formctl-write-test-{}-{call}", std::process::id()));
    File::create(&probe).map_err(io_err(dir))?;
    std::fs::remove_file(&probe).map_err(io_err(&probe))?;
    Ok(())
}

/// `t,agent,x,y`, one row per agent per record, agent 0 the target. For
/// unicycles `x, y` are the controlled points (the law's agents) and three
/// columns follow, `axle_x,axle_y,theta` (empty on the target's rows).
pub fn write_trajectory_csv(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    let robot = rec.robot.as_ref();
    if robot.is_some() {
        writeln!(w, "t,agent,x,y,axle_x,axle_y,theta").map_err(&e)?;
    } else {
        writeln!(w, "t,agent,x,y").map_err(&e)?;
    }
    let target_tail = if robot.is_some() { ",,," } else { "" };
    for r in 0..rec.len() {
        let t = rec.t[r];
        let p0 = rec.target[r];
        writeln!(w, "{t},0,{},{}{target_tail}", p0.x, p0.y).map_err(&e)?;
        for i in 0..rec.agents {
            // An agent that left the run has no rows from then on.
            if !rec.is_active(r, i) {
                continue;
            }
            let p = rec.position(r, i);
            match robot {
                None => writeln!(w, "{t},{},{},{}", i + 1, p.x, p.y).map_err(&e)?,
                Some(rb) => {
                    let k = r * rec.agents + i;
                    let a = rb.axle[k];
                    writeln!(
                        w,
                        "{t},{},{},{},{},{},{}",
                        i + 1,
                        p.x,
                        p.y,
                        a.x,
                        a.y,
                        rb.theta[k]
                    )
                    .map_err(&e)?
                }
            }
        }
    }
    w.flush().map_err(&e)
}

/// Unicycles' `robot.csv`: `t,agent,v,omega,wheel_right,wheel_left,
/// at_linear,at_angular,at_wheel`, one row per robot per record: the
/// command after the limits (length/s, rad/s), the wheel speeds (rad/s,
/// empty without wheels) and which limits were active (0 or 1). Nothing is
/// written for single integrators.
pub fn write_robot_csv(path: &Path, rec: &Recording) -> Result<bool, OutputError> {
    let Some(rb) = rec.robot.as_ref() else {
        return Ok(false);
    };
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    writeln!(
        w,
        "t,agent,v,omega,wheel_right,wheel_left,at_linear,at_angular,at_wheel"
    )
    .map_err(&e)?;
    for r in 0..rec.len() {
        for i in 0..rec.agents {
            let k = r * rec.agents + i;
            let (wr, wl) = match rb.wheel_speeds(k) {
                Some((a, b)) => (a.to_string(), b.to_string()),
                None => (String::new(), String::new()),
            };
            let f = formctl_core::LimitFlags(rb.limits[k]);
            let bit = |b| u8::from(f.has(b));
            writeln!(
                w,
                "{},{},{},{},{wr},{wl},{},{},{}",
                rec.t[r],
                i + 1,
                rb.v[k],
                rb.omega[k],
                bit(formctl_core::LimitFlags::LINEAR),
                bit(formctl_core::LimitFlags::ANGULAR),
                bit(formctl_core::LimitFlags::WHEEL)
            )
            .map_err(&e)?;
        }
    }
    w.flush().map_err(&e)?;
    Ok(true)
}

/// The minimum pairwise distance of record r (`None` above the pairwise
/// limit).
fn min_pair(rec: &Recording, r: usize) -> Option<f64> {
    formctl_sim::engine::metrics::closest_active_pair(
        rec.agents,
        |i| rec.position(r, i),
        |i| rec.is_active(r, i),
    )
    .map(|(d, _, _)| d)
}

/// Agent i's radial error `|p_i - p_0| - R_i` in record r, as `errors.csv`
/// writes it; `None` once the agent has left the run.
pub fn radial_error(rec: &Recording, r: usize, i: usize, radius: f64) -> Option<f64> {
    rec.is_active(r, i)
        .then(|| (rec.position(r, i) - rec.target[r]).norm() - radius)
}

/// Edge k's spacing error in record r as the law forms it (the angle-error
/// mode's error of `alphahat_ij` against `d_ij`), as `errors.csv` writes it;
/// `None` once either end has left the run.
pub fn spacing_error(rec: &Recording, r: usize, k: usize, edge: &Edge, d: f64) -> Option<f64> {
    (rec.is_active(r, edge.i) && rec.is_active(r, edge.j))
        .then(|| rec.angle_error.error(rec.alphahat(r, k), d))
}

/// The error series of a recording, record-major, with the numbers
/// `errors.csv` writes ([`radial_error`], [`spacing_error`], the closest
/// pair) and NaN where it leaves a cell empty: `radial[r * N + i]`,
/// `spacing[r * E + k]`, `min_pair_distance[r]`. (The Python module's
/// arrays.)
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorSeries {
    /// `rho_i - R_i`, `radial[r * N + i]`.
    pub radial: Vec<f64>,
    /// The spacing error of edge k, `spacing[r * E + k]`.
    pub spacing: Vec<f64>,
    /// The minimum pairwise distance of each record.
    pub min_pair_distance: Vec<f64>,
}

impl ErrorSeries {
    /// The series of `rec` against the scenario's formation.
    pub fn of(rec: &Recording, scenario: &Scenario) -> ErrorSeries {
        let problem = scenario.problem();
        let radii = problem.formation().radii();
        let spacing = problem.formation().spacing();
        let edges = problem.topology().edges();
        let mut out = ErrorSeries {
            radial: Vec::with_capacity(rec.len() * radii.len()),
            spacing: Vec::with_capacity(rec.len() * spacing.len()),
            min_pair_distance: Vec::with_capacity(rec.len()),
        };
        for r in 0..rec.len() {
            for (i, radius) in radii.iter().enumerate() {
                out.radial
                    .push(radial_error(rec, r, i, *radius).unwrap_or(f64::NAN));
            }
            for (k, d) in spacing.iter().enumerate() {
                out.spacing
                    .push(spacing_error(rec, r, k, &edges[k], *d).unwrap_or(f64::NAN));
            }
            out.min_pair_distance
                .push(min_pair(rec, r).unwrap_or(f64::NAN));
        }
        out
    }
}

/// `t`, `radial_error_<i>` per agent, `spacing_error_<i>_<j>` per edge,
/// `min_pair_distance` (empty when fewer than two agents are left).
pub fn write_errors_csv(
    path: &Path,
    rec: &Recording,
    scenario: &Scenario,
) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    let problem = scenario.problem();
    let radii = problem.formation().radii();
    let spacing = problem.formation().spacing();
    let edges = problem.topology().edges();
    // The header is streamed too: for a million agents it is ~50 MB, which
    // a `String` built first would hold (and double while growing).
    w.write_all(b"t").map_err(&e)?;
    for i in 0..rec.agents {
        write!(w, ",radial_error_{}", i + 1).map_err(&e)?;
    }
    for ed in edges {
        write!(w, ",spacing_error_{}_{}", ed.i + 1, ed.j + 1).map_err(&e)?;
    }
    w.write_all(b",min_pair_distance\n").map_err(&e)?;
    // Streamed cell by cell (a swarm's row is millions of cells). The
    // spacing error is the one the law forms (the angle-error mode's); an
    // agent that left, and its edges, have empty cells from then on.
    let cell = |w: &mut BufWriter<File>, v: Option<f64>| match v {
        Some(v) => write!(w, ",{v}"),
        None => w.write_all(b","),
    };
    for r in 0..rec.len() {
        write!(w, "{}", rec.t[r]).map_err(&e)?;
        for (i, radius) in radii.iter().enumerate() {
            cell(&mut w, radial_error(rec, r, i, *radius)).map_err(&e)?;
        }
        for (k, d) in spacing.iter().enumerate() {
            cell(&mut w, spacing_error(rec, r, k, &edges[k], *d)).map_err(&e)?;
        }
        w.write_all(b",").map_err(&e)?;
        if let Some(m) = min_pair(rec, r) {
            write!(w, "{m}").map_err(&e)?;
        }
        w.write_all(b"\n").map_err(&e)?;
    }
    w.flush().map_err(&e)
}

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

/// The trajectory as Parquet: columns `t` (double), `agent` (int32), `x`,
/// `y` (double), one row per agent per record, agent 0 the target.
#[cfg(feature = "parquet")]
pub fn write_trajectory_parquet(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    use parquet::data_type::{DoubleType, Int32Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::parser::parse_message_type;
    use std::sync::Arc;
    let robot = rec.robot.as_ref();
    let message = if robot.is_some() {
        "message trajectory { REQUIRED DOUBLE t; REQUIRED INT32 agent; REQUIRED DOUBLE x; REQUIRED DOUBLE y; OPTIONAL DOUBLE axle_x; OPTIONAL DOUBLE axle_y; OPTIONAL DOUBLE theta; }"
    } else {
        "message trajectory { REQUIRED DOUBLE t; REQUIRED INT32 agent; REQUIRED DOUBLE x; REQUIRED DOUBLE y; }"
    };
    let schema =
        Arc::new(parse_message_type(message).map_err(|e| OutputError::Unsupported(e.to_string()))?);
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
    // Unicycles: the axle and heading columns, null on the target's rows.
    let (mut ax, mut ay, mut th, mut def) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in 0..rec.len() {
        t.push(rec.t[r]);
        agent.push(0i32);
        x.push(rec.target[r].x);
        y.push(rec.target[r].y);
        def.push(0i16);
        for i in 0..rec.agents {
            let p = rec.position(r, i);
            t.push(rec.t[r]);
            agent.push(i as i32 + 1);
            x.push(p.x);
            y.push(p.y);
            if let Some(rb) = robot {
                let k = r * rec.agents + i;
                ax.push(rb.axle[k].x);
                ay.push(rb.axle[k].y);
                th.push(rb.theta[k]);
                def.push(1i16);
            }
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
            k @ 4..=6 => c
                .typed::<DoubleType>()
                .write_batch(
                    match k {
                        4 => &ax,
                        5 => &ay,
                        _ => &th,
                    },
                    Some(&def),
                    None,
                )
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

/// The figures draw at most this many agents (every k-th beyond, as the
/// animation does: [`formctl_viz::animation::MAX_ANIMATED_AGENTS`]), and
/// the graph figure is drawn only up to this many agents (a graph of more
/// nodes is not readable).
pub const MAX_FIGURE_AGENTS: usize = formctl_viz::animation::MAX_ANIMATED_AGENTS;

/// Draws the three figures (`trajectories`, `errors`, `topology`) as PNG
/// and SVG into `dir`; returns the paths written. Above
/// [`MAX_FIGURE_AGENTS`] agents every k-th agent is drawn (the titles say
/// so) and `topology` is not drawn.
pub fn write_figures(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    let n = rec.agents;
    let problem = scenario.problem();
    // A swarm is drawn by every k-th agent (and the edges those agents
    // measure), as the animation and the viewer draw it; the titles say so.
    let stride = n.div_ceil(MAX_FIGURE_AGENTS).max(1);
    let shown: Vec<usize> = (0..n).step_by(stride).collect();
    let note;
    let title = if stride > 1 {
        note = format!("{title}; every {stride}th of {n} agents drawn");
        note.as_str()
    } else {
        title
    };
    let agents: Vec<Vec<(f64, f64)>> = shown
        .iter()
        .map(|&i| {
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
        .step_by(stride)
        .map(|q| {
            (
                last_target.x + c * q.x - s * q.y,
                last_target.y + s * q.x + c * q.y,
            )
        })
        .collect();
    let radial: Vec<(String, Vec<f64>)> = shown
        .iter()
        .map(|&i| {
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
        .filter(|(_, e)| e.i % stride == 0)
        .take(4 * MAX_FIGURE_AGENTS)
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
    let small = n <= MAX_FIGURE_AGENTS;
    let edges: Vec<(usize, usize, f64)> = problem
        .topology()
        .edges()
        .iter()
        .filter(|_| small)
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    let layout: Vec<(f64, f64)> = points
        .iter()
        .filter(|_| small)
        .map(|q| (q.x, q.y))
        .collect();
    let (tw, th) = plot::TRAJECTORY_SIZE;
    let (ew, eh) = plot::ERROR_SIZE;
    let (gw, gh) = plot::TOPOLOGY_SIZE;
    let traj = TrajectoryFigure {
        title,
        agents: &agents,
        target: &target,
        desired_final: &desired,
        safety: safety_radius(scenario),
    };
    let trajectories = match rec.robot.as_ref() {
        None => plot::render_trajectories(&traj, tw, th)?,
        Some(rb) => {
            let axles: Vec<Vec<(f64, f64)>> = shown
                .iter()
                .map(|&i| {
                    (0..rec.len())
                        .map(|r| {
                            let a = rb.axle[r * n + i];
                            (a.x, a.y)
                        })
                        .collect()
                })
                .collect();
            // Headings at 16 regular instants (and the last).
            let every = (rec.len() / 16).max(1);
            let headings: Vec<Vec<(f64, f64, f64)>> = shown
                .iter()
                .map(|&i| {
                    (0..rec.len())
                        .filter(|r| r % every == 0 || r + 1 == rec.len())
                        .map(|r| {
                            let k = r * n + i;
                            (rb.axle[k].x, rb.axle[k].y, rb.theta[k])
                        })
                        .collect()
                })
                .collect();
            plot::render_robot_trajectories(
                &traj,
                &plot::RobotOverlay {
                    axles: &axles,
                    headings: &headings,
                },
                tw,
                th,
            )?
        }
    };
    let mut figures = vec![
        trajectories,
        plot::render_errors(
            &ErrorFigure {
                title,
                t: &rec.t,
                radial: &radial,
                spacing: &spacing,
                pairs: &pairs,
                min_pair: &min_pair_series,
            },
            ew,
            eh,
        )?,
    ];
    if n <= MAX_FIGURE_AGENTS {
        figures.push(plot::render_topology(
            &TopologyFigure {
                title: &format!("{} — who measures whom", scenario.name()),
                positions: &layout,
                target: (0.0, 0.0),
                edges: &edges,
            },
            gw,
            gh,
        )?);
    }
    if let Some(rb) = rec.robot.as_ref() {
        let panels = wheel_panels(rec, rb);
        let (ww, wh) = plot::WHEEL_SPEED_SIZE;
        figures.push(plot::render_wheel_speeds(
            &plot::WheelSpeedFigure {
                title,
                t: &rec.t,
                panels: &panels,
            },
            ww,
            wh,
        )?);
    }
    // Each figure is drawn once; the PNG is its SVG rasterised.
    let mut written = Vec::new();
    for format in [ImageFormat::Png, ImageFormat::Svg] {
        for fig in &figures {
            let p = dir.join(format!("{}.{}", fig.name, format.extension()));
            fig.write(&p, format)?;
            written.push(p);
        }
    }
    Ok(written)
}

/// The panels of `wheel_speeds.{png,svg}`: with wheels, the right and
/// the left wheel speeds of every robot (rad/s) against `+-max_wheel_speed`;
/// without, `v` against `+-max_linear` and `omega` against `+-max_angular`.
fn wheel_panels(
    rec: &Recording,
    rb: &formctl_sim::engine::RobotRecording,
) -> Vec<plot::WheelPanel> {
    let n = rec.agents;
    let series = |f: &dyn Fn(usize) -> f64| -> Vec<(String, Vec<f64>)> {
        (0..n)
            .map(|i| {
                (
                    format!("robot {}", i + 1),
                    (0..rec.len()).map(|r| f(r * n + i)).collect(),
                )
            })
            .collect()
    };
    let pm = |v: f64| vec![v, -v];
    match rb.model.wheels() {
        Some(w) => {
            let lim = pm(w.max_wheel_speed.unwrap_or(f64::INFINITY));
            let wheel = |k: usize, right: bool| {
                rb.wheel_speeds(k)
                    .map(|(a, b)| if right { a } else { b })
                    .unwrap_or(f64::NAN)
            };
            vec![
                plot::WheelPanel {
                    caption: "right wheel speed (rad/s)".into(),
                    series: series(&|k| wheel(k, true)),
                    limits: lim.clone(),
                },
                plot::WheelPanel {
                    caption: "left wheel speed (rad/s)".into(),
                    series: series(&|k| wheel(k, false)),
                    limits: lim,
                },
            ]
        }
        None => vec![
            plot::WheelPanel {
                caption: "linear speed v".into(),
                series: series(&|k| rb.v[k]),
                limits: pm(rb.model.max_linear()),
            },
            plot::WheelPanel {
                caption: "angular speed ω (rad/s)".into(),
                series: series(&|k| rb.omega[k]),
                limits: pm(rb.model.max_angular()),
            },
        ],
    }
}

/// The run as `formctl-viz` takes it: the desired shape as offsets from
/// the target, unicycles' headings (from `headings`, `theta` of every
/// record and robot, when the recording has no robot part: a run directory
/// read back) and the barrier's safety distance.
pub fn run_data<'a>(
    scenario: &Scenario,
    rec: &'a Recording,
    headings: Option<&'a [f64]>,
    formation: &'a [formctl_core::Vec2],
    title: &'a str,
) -> formctl_viz::RunData<'a> {
    let robots = scenario.variants().robot.unicycle().and_then(|robot| {
        let headings = rec
            .robot
            .as_ref()
            .map(|rb| rb.theta.as_slice())
            .or(headings)?;
        Some(formctl_viz::Robots {
            headings,
            projection: robot.projection(),
        })
    });
    formctl_viz::RunData {
        title,
        t: &rec.t,
        target: &rec.target,
        positions: &rec.positions,
        agents: rec.agents,
        formation,
        robots,
        safety: safety_radius(scenario),
    }
}

/// The barrier certificate's safety distance as the figures, the animation
/// and the viewer draw it: [`formctl_sim::variants::Variants::barrier_radius`]
/// (`D_s`, plus the projection for unicycles); `None` without a barrier.
pub fn safety_radius(scenario: &Scenario) -> Option<formctl_viz::SafetyRadius> {
    let v = scenario.variants();
    let safety = v.safety.as_ref()?;
    Some(formctl_viz::SafetyRadius {
        distance: v.barrier_radius()?,
        safety_radius: safety.safety_radius,
        projection: v.robot.unicycle().map(|r| r.projection()),
    })
}

/// The scenario's `[output]` table as `formctl-viz`'s animation settings
/// (the same three numbers).
pub fn animation_settings(o: &OutputSettings) -> AnimationSettings {
    AnimationSettings {
        fps: o.fps,
        seconds: o.seconds,
        size: o.size,
    }
}

/// Writes `animation.gif` into `dir` with the scenario's `[output]`
/// settings; returns its path and what was made.
pub fn write_animation(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
) -> Result<(PathBuf, formctl_viz::animation::AnimationStats), OutputError> {
    let path = dir.join("animation.gif");
    let points = scenario.problem().formation().points();
    let stats = formctl_viz::animation::write_gif(
        &run_data(scenario, rec, None, &points, title),
        &animation_settings(scenario.output()),
        &path,
    )?;
    Ok((path, stats))
}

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
