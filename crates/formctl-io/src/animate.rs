//! `formctl animate DIR`: `animation.gif` again from a run directory,
//! without running the simulation: the resolved `scenario.toml` gives the
//! formation, the `[output]` settings and the barrier's safety distance,
//! `trajectory.csv` (or `trajectory.parquet`) the motion and, for
//! unicycles, the headings.

use std::path::{Path, PathBuf};
use std::time::Instant;

use formctl_core::Vec2;
use formctl_sim::Recording;
use formctl_viz::animation::AnimationStats;

use crate::output::{self, OutputError};
use crate::scenario::{ScenarioErrors, load_scenario};

/// Why a run directory could not be animated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnimateError {
    /// The directory is missing or holds no run.
    #[error("`{}` is not a run directory: {message}", .dir.display())]
    NotARunDirectory {
        /// The directory.
        dir: PathBuf,
        /// What is missing.
        message: String,
    },
    /// `scenario.toml` is not a valid scenario.
    #[error("`{}` is not a valid scenario:\n{errors}", .path.display())]
    Scenario {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        errors: ScenarioErrors,
    },
    /// The trajectory file is malformed.
    #[error("`{}`{}: {message}", .path.display(), .line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Trajectory {
        /// The file.
        path: PathBuf,
        /// The 1-based line, for CSV.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The animation could not be made or written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// A trajectory file read back.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Times, the target and the agents' positions (unicycles: their
    /// controlled points); no robot part.
    pub recording: Recording,
    /// Unicycles: `theta` of every record and robot (record-major, as the
    /// positions), from the `theta` column; empty when the file has none.
    pub headings: Vec<f64>,
}

/// What `animate` made.
#[derive(Debug, Clone)]
pub struct Animated {
    /// The GIF written.
    pub path: PathBuf,
    /// Frames, size, duration, bytes.
    pub stats: AnimationStats,
    /// Wall-clock time to read, render and write (s).
    pub seconds: f64,
}

/// Renders `animation.gif` of the run in `dir` to `out` (default
/// `dir/animation.gif`).
pub fn animate_run_directory(dir: &Path, out: Option<&Path>) -> Result<Animated, AnimateError> {
    let started = Instant::now();
    let not_run = |message: String| AnimateError::NotARunDirectory {
        dir: dir.to_path_buf(),
        message,
    };
    if !dir.is_dir() {
        return Err(not_run("no such directory".into()));
    }
    let scenario_path = dir.join("scenario.toml");
    if !scenario_path.is_file() {
        return Err(not_run(
            "no scenario.toml (formctl run writes one into every run directory)".into(),
        ));
    }
    let scenario = load_scenario(&scenario_path).map_err(|errors| AnimateError::Scenario {
        path: scenario_path.clone(),
        errors,
    })?;
    let csv = dir.join("trajectory.csv");
    let parquet = dir.join("trajectory.parquet");
    let read = if csv.is_file() {
        read_trajectory_csv(&csv, scenario.agents())?
    } else if parquet.is_file() {
        read_trajectory_parquet(&parquet, scenario.agents())?
    } else {
        return Err(not_run("no trajectory.csv or trajectory.parquet".into()));
    };
    let path = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| dir.join("animation.gif"));
    let title = format!(
        "{} ({})",
        scenario.name(),
        scenario.simulation().mode.name()
    );
    let points = scenario.problem().formation().points();
    let headings = (!read.headings.is_empty()).then_some(read.headings.as_slice());
    let stats = formctl_viz::animation::write_gif(
        &output::run_data(&scenario, &read.recording, headings, &points, &title),
        &output::animation_settings(scenario.output()),
        &path,
    )
    .map_err(OutputError::from)?;
    Ok(Animated {
        path,
        stats,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Adds one `(t, agent, x, y)` row (with a robot's `theta`, `None` on the
/// target's rows and in files without the column) to the trajectory being
/// rebuilt, checking that records come whole: agent 0 (the target) first,
/// then 1..N in order, all at the same time, times not decreasing; and
/// that a file with headings has one on every robot's row.
fn push_row(
    read: &mut Trajectory,
    agents: usize,
    (t, agent, x, y): (f64, i64, f64, f64),
    theta: Option<f64>,
) -> Result<(), String> {
    let rec = &mut read.recording;
    let expected = if rec.t.is_empty() {
        0
    } else {
        let done = rec.positions.len() - (rec.t.len() - 1) * agents;
        if done == agents { 0 } else { done + 1 }
    };
    if agent != expected as i64 {
        return Err(format!(
            "expected agent {expected} (each record lists the target 0, then agents 1..{agents}), found {agent}"
        ));
    }
    let p = Vec2::new(x, y);
    if agent == 0 {
        if let Some(&last) = rec.t.last()
            && t.partial_cmp(&last).is_none_or(|o| o.is_lt())
        {
            return Err(format!("time {t} comes after {last}"));
        }
        rec.t.push(t);
        rec.target.push(p);
    } else {
        if rec.t.last() != Some(&t) {
            return Err(format!(
                "agent {agent} at t = {t}, but its record is at t = {}",
                rec.t.last().copied().unwrap_or(f64::NAN)
            ));
        }
        rec.positions.push(p);
        if let Some(theta) = theta {
            if read.headings.len() + 1 != rec.positions.len() {
                return Err(format!(
                    "agent {agent} has a heading, earlier robots had none"
                ));
            }
            read.headings.push(theta);
        } else if !read.headings.is_empty() {
            return Err(format!("agent {agent} has no heading (theta)"));
        }
    }
    Ok(())
}

fn finish(read: Trajectory, agents: usize) -> Result<Trajectory, String> {
    let rec = &read.recording;
    if rec.t.is_empty() {
        return Err("no record".into());
    }
    if rec.positions.len() != rec.t.len() * agents {
        return Err(format!("the last record stops before agent {agents}"));
    }
    Ok(read)
}

/// Reads `trajectory.csv` (`t,agent,x,y`, or for unicycles
/// `t,agent,x,y,axle_x,axle_y,theta`) of a run of `agents` agents.
pub fn read_trajectory_csv(path: &Path, agents: usize) -> Result<Trajectory, AnimateError> {
    let bad = |line: Option<usize>, message: String| AnimateError::Trajectory {
        path: path.to_path_buf(),
        line,
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(None, e.to_string()))?;
    let mut lines = text.lines();
    // Unicycle runs add `axle_x,axle_y,theta`; the animation shows the
    // controlled points, `x, y`, and the headings.
    let fields = match lines.next().map(str::trim) {
        Some("t,agent,x,y") => 4,
        Some("t,agent,x,y,axle_x,axle_y,theta") => 7,
        _ => {
            return Err(bad(
                Some(1),
                "the header must be `t,agent,x,y` (or, for unicycles, `t,agent,x,y,axle_x,axle_y,theta`)".into(),
            ));
        }
    };
    let mut read = Trajectory {
        recording: Recording {
            agents,
            ..Recording::default()
        },
        headings: Vec::new(),
    };
    for (k, line) in lines.enumerate() {
        let n = k + 2;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != fields {
            return Err(bad(
                Some(n),
                format!("expected {fields} fields, found {}", f.len()),
            ));
        }
        let num = |s: &str, what: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| bad(Some(n), format!("{what} `{s}` is not a number")))
        };
        let agent = f[1]
            .trim()
            .parse::<i64>()
            .map_err(|_| bad(Some(n), format!("agent `{}` is not a whole number", f[1])))?;
        let row = (num(f[0], "t")?, agent, num(f[2], "x")?, num(f[3], "y")?);
        // The target's rows leave the robot's columns empty.
        let theta = match f.get(6).map(|s| s.trim()) {
            Some(s) if agent != 0 => Some(num(s, "theta")?),
            _ => None,
        };
        push_row(&mut read, agents, row, theta).map_err(|m| bad(Some(n), m))?;
    }
    finish(read, agents).map_err(|m| bad(None, m))
}

/// Reads `trajectory.parquet` (columns `t`, `agent`, `x`, `y`, and for
/// unicycles `axle_x`, `axle_y`, `theta`, null on the target's rows).
#[cfg(feature = "parquet")]
pub fn read_trajectory_parquet(path: &Path, agents: usize) -> Result<Trajectory, AnimateError> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let bad = |message: String| AnimateError::Trajectory {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let reader = SerializedFileReader::new(file).map_err(|e| bad(e.to_string()))?;
    let mut read = Trajectory {
        recording: Recording {
            agents,
            ..Recording::default()
        },
        headings: Vec::new(),
    };
    for (k, row) in reader
        .get_row_iter(None)
        .map_err(|e| bad(e.to_string()))?
        .enumerate()
    {
        let row = row.map_err(|e| bad(e.to_string()))?;
        let cols: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        let (row, theta) = match cols.as_slice() {
            [
                Field::Double(t),
                Field::Int(a),
                Field::Double(x),
                Field::Double(y),
                robot @ ..,
            ] => {
                let theta = match robot {
                    [] | [Field::Null, Field::Null, Field::Null] => None,
                    [_, _, Field::Double(theta)] => Some(*theta),
                    _ => {
                        return Err(bad(format!(
                            "row {k}: expected columns t, agent, x, y (and axle_x, axle_y, theta)"
                        )));
                    }
                };
                ((*t, i64::from(*a), *x, *y), theta)
            }
            _ => {
                return Err(bad(format!(
                    "row {k}: expected columns t, agent, x, y (and axle_x, axle_y, theta)"
                )));
            }
        };
        push_row(&mut read, agents, row, theta).map_err(|m| bad(format!("row {k}: {m}")))?;
    }
    finish(read, agents).map_err(bad)
}

/// Without the `parquet` feature: a clear error.
#[cfg(not(feature = "parquet"))]
pub fn read_trajectory_parquet(path: &Path, _agents: usize) -> Result<Trajectory, AnimateError> {
    Err(AnimateError::Trajectory {
        path: path.to_path_buf(),
        line: None,
        message: "this formctl was built without Parquet support".into(),
    })
}
