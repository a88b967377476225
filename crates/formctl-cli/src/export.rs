//! `formctl export robotarium FILE`: a scenario as a script for another
//! platform.

use crate::{fail, read_file, valid_scenario};
use clap::Subcommand;
use formctl_io::check::check_scenario_with;
use formctl_io::export::robotarium_script;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum ExportCmd {
    /// One Python script the Robotarium accepts as a submission: the law from each robot's local
    /// measurements, the barrier certificate, the robots' limits with a margin (needs robot.profile).
    Robotarium {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Where to write the script.
        #[arg(long, default_value = "main.py")]
        out: PathBuf,
        /// Override a key before validation, e.g. --set safety.barrier=local.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

pub fn export(cmd: ExportCmd) -> ExitCode {
    match cmd {
        ExportCmd::Robotarium { file, out, sets } => export_robotarium(&file, &out, &sets),
    }
}

/// `formctl export robotarium`: validate, refuse what the testbed cannot
/// run (nothing written), write the script.
fn export_robotarium(file: &Path, out: &Path, sets: &[String]) -> ExitCode {
    let text = match read_file(file) {
        Ok(t) => t,
        Err(e) => return fail(e),
    };
    let scenario = match valid_scenario(file, &text, sets) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let script = match robotarium_script(&scenario, &file.display().to_string()) {
        Ok(s) => s,
        Err(refusal) => {
            return fail(format!(
                "the Robotarium cannot run `{}`: {refusal}; nothing written",
                file.display()
            ));
        }
    };
    if let Err(e) = std::fs::write(out, script) {
        return fail(format!("--out: cannot write `{}`: {e}", out.display()));
    }
    let report = check_scenario_with(&scenario, false, false);
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "wrote {}: run it with `python3 {}` (add --headless for no figure, --record FILE for the poses)",
        out.display(),
        out.display()
    );
    ExitCode::SUCCESS
}
