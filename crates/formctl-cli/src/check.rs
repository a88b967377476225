//! `formctl check FILE`: validate a scenario and check it against the
//! paper's conditions; the report as text or JSON.

use crate::{read_file, ros2};
use clap::Args;
use formctl_io::check::{CheckReport, check_text};
use formctl_io::scenario::ScenarioError;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct CheckCmd {
    /// The scenario file (TOML).
    file: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Treat warnings (c <= c_min, period >= h_max, unreachable winding) as errors.
    #[arg(long)]
    strict: bool,
    /// Override a key before validation, e.g. --set simulation.duration=30.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// Exit code 0 when the scenario can run (warnings allowed), 1 otherwise.
pub fn check(cmd: CheckCmd) -> ExitCode {
    let text = match read_file(&cmd.file) {
        Ok(t) => t,
        Err(e) => {
            if cmd.json {
                // The report's own JSON, so its keys are those of every
                // other `check --json` (one line, as a file error always was).
                let report = CheckReport::invalid(vec![ScenarioError::new("file", e)]);
                println!("{}", report.to_json());
                return ExitCode::from(1);
            }
            return crate::fail(e);
        }
    };
    let report = check_text(&text, &cmd.sets, cmd.strict);
    if cmd.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report.to_json()).unwrap_or_default()
        );
    } else {
        print!("{}", report.to_text());
        if report.ok() {
            ros2::print_plan(&text, &cmd.sets);
        }
    }
    if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
