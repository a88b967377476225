//! What a run writes: the resolved scenario, the trajectory and error
//! tables, the metrics, the figures.
//!
//! Every number is written in Rust's shortest round-trip form, so the same
//! scenario and seed give the same bytes (`metrics.json`'s `wall_time_s`
//! excepted, which measures this machine).
//!
//! One module per writer, each re-exported here: `csv` (the trajectory,
//! robot and error tables), `json` (`metrics.json`), `parquet`, `figures`,
//! `animation`, `viewer`, and `viz` (the run as `formctl-viz` takes it).

use formctl_viz::plot;
use std::fs::File;
use std::path::{Path, PathBuf};

mod animation;
mod csv;
mod figures;
mod json;
mod parquet;
mod viewer;
mod viz;

use self::csv::min_pair;
pub use self::csv::{
    ErrorSeries, radial_error, spacing_error, write_errors_csv, write_robot_csv,
    write_trajectory_csv,
};
pub use self::parquet::write_trajectory_parquet;
pub use animation::{animation_settings, write_animation};
pub use figures::{MAX_FIGURE_AGENTS, write_figures};
/// `metrics.json`'s construction, in `formctl-scenario` (the playground
/// builds the same JSON in the browser).
pub use formctl_scenario::metrics::{metrics_json, robot_json, robotarium_json, safety_json};
pub use json::{write_json, write_metrics_json};
pub use viewer::{metrics_for_page, write_viewer};
pub use viz::{run_data, safety_radius};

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
