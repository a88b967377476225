//! The `formctl` binary: a thin layer over `formctl-io` and `formctl-sim`.
//! `main` parses the command line and dispatches; each command lives in its
//! own module.
//!
//! Exit codes: 0 success (warnings allowed), 1 bad input or a failed write
//! (nothing was run), 2 usage errors (clap), 3 the simulation diverged (its
//! outputs up to the divergence are written), 4 `hil`: a firmware failed. `sweep` adds 130: stopped by
//! Ctrl-C, what finished written and marked incomplete (see `sweep.rs`).

use clap::{Parser, Subcommand};
use formctl_io::output::OutputError;
use formctl_io::runner::RunError;
use formctl_io::scenario::{Scenario, parse_scenario_with_overrides};
use std::path::Path;
use std::process::ExitCode;

mod animate;
mod check;
mod export;
mod hil;
mod playground;
mod presets;
mod progress;
mod reproduce;
mod ros2;
mod run;
mod sweep;

#[derive(Parser)]
#[command(
    name = "formctl",
    version,
    about = "Distributed formation control with local measurements (Wang et al.): check, simulate, reproduce."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario and check it against the paper's conditions.
    Check(check::CheckCmd),
    /// Run a scenario and write its data and figures.
    Run(run::RunCmd),
    /// Reproduce the paper's Section V (continuous and sampled, h = 0.1) and run the studies it leaves out.
    Reproduce(reproduce::ReproduceCmd),
    /// Sweep a scenario over parameters and seeds, in parallel, sharded if asked (`sweep merge DIR` joins shards).
    Sweep(sweep::SweepCmd),
    /// Run a scenario's sampled loop with every agent's command from a firmware (QEMU or serial boards).
    Hil(hil::HilCmd),
    /// Render animation.gif again from a run directory (no simulation).
    Animate(animate::AnimateCmd),
    /// ROS 2 over DDS, no ROS installation: `ros2 node FILE` drives robots in formation.
    #[command(subcommand)]
    Ros2(ros2::Ros2Cmd),
    /// Write a scenario for another platform (`export robotarium FILE`).
    #[command(subcommand)]
    Export(export::ExportCmd),
    /// Write the playground: one offline page where the simulator runs live in the browser.
    Playground(playground::PlaygroundCmd),
    /// Print a commented starter scenario.
    Init(presets::InitCmd),
    /// List the shapes, graphs, target motions and starter scenarios.
    Presets,
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Check(cmd) => check::check(cmd),
        Command::Run(cmd) => run::run(cmd),
        Command::Reproduce(cmd) => reproduce::reproduce(cmd),
        Command::Sweep(cmd) => sweep::sweep(cmd),
        Command::Hil(cmd) => hil::hil(cmd),
        Command::Animate(cmd) => animate::animate(cmd),
        Command::Ros2(cmd) => ros2::ros2(cmd),
        Command::Export(cmd) => export::export(cmd),
        Command::Playground(cmd) => playground::playground(cmd),
        Command::Init(cmd) => presets::init(cmd),
        Command::Presets => presets::presets(),
    }
}

/// The scenario file's text, or an error on the key `file`.
fn read_file(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("file: cannot read scenario file `{}`: {e}", path.display()))
}

/// `message` on stderr, exit code 1.
fn fail(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("formctl: {message}");
    ExitCode::from(1)
}

/// A run's error on stderr (a failed write names its path), exit code 1.
fn run_failed(e: RunError) -> ExitCode {
    match e {
        RunError::Output(OutputError::Io { path, message }) => fail(format!(
            "output: cannot write `{}`: {message}",
            path.display()
        )),
        other => fail(other),
    }
}

/// The scenario of `text` with `sets` applied, or every error printed
/// (naming `file`) and exit code 1.
fn valid_scenario(file: &Path, text: &str, sets: &[String]) -> Result<Scenario, ExitCode> {
    parse_scenario_with_overrides(text, sets).map_err(|errors| {
        eprint!(
            "formctl: `{}` is not a valid scenario:\n{errors}",
            file.display()
        );
        if !errors.to_string().ends_with('\n') {
            eprintln!();
        }
        ExitCode::from(1)
    })
}
