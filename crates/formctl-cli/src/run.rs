//! `formctl run FILE`: validate, check, simulate, write the data and the
//! figures (and the ROS 2 recording when asked).

use crate::progress::Progress;
use crate::{fail, read_file, ros2, run_failed, valid_scenario};
use clap::{Args, ValueEnum};
use formctl_io::check::{CheckReport, check_scenario_with};
use formctl_io::output::{DataFormat, prepare_directory};
use formctl_io::runner::{RunOptions, recording_too_large, run_scenario, summary};
use formctl_io::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, ValueEnum)]
pub enum ModeArg {
    Continuous,
    Sampled,
}

impl ModeArg {
    /// The value of `simulation.mode`.
    pub fn name(self) -> &'static str {
        match self {
            ModeArg::Continuous => "continuous",
            ModeArg::Sampled => "sampled",
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum FormatArg {
    Csv,
    Parquet,
}

impl FormatArg {
    /// The data format; Parquet refused (exit 1) when this build has none.
    pub fn data_format(self) -> Result<DataFormat, ExitCode> {
        match self {
            FormatArg::Csv => Ok(DataFormat::Csv),
            FormatArg::Parquet if !cfg!(feature = "parquet") => Err(fail(
                "--format parquet: this formctl was built without Parquet support; rebuild with `--features parquet`",
            )),
            FormatArg::Parquet => Ok(DataFormat::Parquet),
        }
    }
}

#[derive(Args)]
pub struct RunCmd {
    /// The scenario file (TOML).
    file: PathBuf,
    /// Output directory [default: runs/NAME, NAME the scenario's name].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the file's simulation mode.
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Override a key before validation, e.g. --set controller.mu=-2.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Trajectory format.
    #[arg(long, value_enum, default_value = "csv")]
    format: FormatArg,
    /// Do not draw the figures.
    #[arg(long)]
    no_plots: bool,
    /// No progress bar and no summary.
    #[arg(long)]
    quiet: bool,
    /// Refuse to run when a warning is raised.
    #[arg(long)]
    strict: bool,
    /// Also write run.mcap: the run as a ROS 2 recording (poses, target, /tf, markers, errors).
    #[arg(long)]
    mcap: bool,
}

/// Exit code 0 on success, 1 for bad input or a failed write (nothing
/// run), 3 when the simulation diverged (its outputs up to then written).
pub fn run(mut cmd: RunCmd) -> ExitCode {
    let text = match read_file(&cmd.file) {
        Ok(t) => t,
        Err(e) => return fail(e),
    };
    if let Some(m) = cmd.mode {
        cmd.sets.push(format!("simulation.mode={}", m.name()));
    }
    let scenario = match valid_scenario(&cmd.file, &text, &cmd.sets) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Err(code) = refuse_or_warn(&scenario, cmd.strict, cmd.quiet) {
        return code;
    }
    let format = match cmd.format.data_format() {
        Ok(f) => f,
        Err(code) => return code,
    };
    let out = cmd
        .out
        .unwrap_or_else(|| PathBuf::from("runs").join(scenario.name()));
    if let Err(e) = prepare_directory(&out) {
        return fail(format!("--out: {e}"));
    }
    let mut progress = Progress::new(
        scenario.simulation().mode.name(),
        scenario.simulation().duration,
        cmd.quiet,
    );
    let options = RunOptions {
        out: out.clone(),
        format,
        plots: !cmd.no_plots,
    };
    let result = run_scenario(&scenario, &options, &mut progress);
    drop(progress);
    let outcome = match result {
        Ok(outcome) => outcome,
        Err(e) => return run_failed(e),
    };
    if cmd.mcap
        && let Err(code) = ros2::write_mcap(&out, &scenario, &outcome)
    {
        return code;
    }
    if !cmd.quiet {
        print!("{}", summary(&scenario, &outcome));
    }
    if outcome.report.divergence.is_some() {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    }
}

/// `check`'s errors (exit 1), a recording too large to write (exit 1), or
/// its warnings printed (unless `quiet`).
fn refuse_or_warn(scenario: &Scenario, strict: bool, quiet: bool) -> Result<(), ExitCode> {
    let report: CheckReport = check_scenario_with(scenario, strict, false);
    if !report.ok() {
        for e in &report.errors {
            eprintln!("formctl: {}: {}", e.field, e.message);
        }
        return Err(ExitCode::from(1));
    }
    if let Some((field, message)) = recording_too_large(scenario) {
        eprintln!("formctl: {field}: {message}");
        return Err(ExitCode::from(1));
    }
    if !quiet {
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
    }
    // The report is dropped here: its analysis holds per-agent vectors (the
    // settled radii, the winding's forest), not kept through the run.
    Ok(())
}
