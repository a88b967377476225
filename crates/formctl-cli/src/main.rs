//! The `formctl` binary: a thin layer over `formctl-io` and `formctl-sim`.
//!
//! Exit codes: 0 success (warnings allowed), 1 bad input or a failed write
//! (nothing was run), 2 usage errors (clap), 3 the simulation diverged (its
//! outputs up to the divergence are written), 4 `hil`: a firmware failed. `sweep` adds 130: stopped by
//! Ctrl-C, what finished written and marked incomplete (see `sweep.rs`).

use clap::{Parser, Subcommand, ValueEnum};
use formctl_io::check::{check_scenario_with, check_text};
use formctl_io::output::{DataFormat, OutputError, prepare_directory};
use formctl_io::reproduce::reproduce;
use formctl_io::reproduce::studies::Studies;
use formctl_io::runner::{RunError, RunOptions, run_scenario, summary};
use formctl_io::scenario::{SHIPPED, parse_scenario_with_overrides};
use formctl_sim::{Observer, StateView, TopologyPreset, presets};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod hil;
mod ros2;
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

#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    Continuous,
    Sampled,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Csv,
    Parquet,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario and check it against the paper's conditions.
    Check {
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
    },
    /// Run a scenario and write its data and figures.
    Run {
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
    },
    /// Reproduce the paper's Section V (continuous and sampled, h = 0.1) and run the studies it leaves out.
    Reproduce {
        /// Output directory.
        #[arg(long, default_value = "reproduce")]
        out: PathBuf,
        /// Do not draw the figures.
        #[arg(long)]
        no_plots: bool,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Skip the studies (sweeps of h, the starting square, c and the closest approach).
        #[arg(long)]
        no_studies: bool,
        /// Run the studies with at most N seeds per grid point: a quick look, wide intervals.
        #[arg(long, value_name = "N", conflicts_with = "no_studies")]
        study_seeds: Option<u64>,
    },
    /// Sweep a scenario over parameters and seeds, in parallel, sharded if asked (`sweep merge DIR` joins shards).
    Sweep(sweep::SweepCmd),
    /// Run a scenario's sampled loop with every agent's command from a firmware (QEMU or serial boards).
    Hil(hil::HilCmd),
    /// Render animation.gif again from a run directory (no simulation).
    Animate {
        /// The run directory (written by `formctl run`: scenario.toml, trajectory.csv).
        dir: PathBuf,
        /// Where to write the GIF [default: DIR/animation.gif].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
    },
    /// ROS 2 over DDS, no ROS installation: `ros2 node FILE` drives robots in formation.
    #[command(subcommand)]
    Ros2(ros2::Ros2Cmd),
    /// Write a scenario for another platform (`export robotarium FILE`).
    #[command(subcommand)]
    Export(ExportCmd),
    /// Write the playground: one offline page where the simulator runs live in the browser.
    Playground {
        /// Where to write the page.
        #[arg(long, default_value = "playground.html")]
        out: PathBuf,
    },
    /// Print a commented starter scenario.
    Init {
        /// Which shipped scenario to start from (see `formctl presets`).
        #[arg(long, default_value = "paper-continuous")]
        preset: String,
    },
    /// List the shapes, graphs, target motions and starter scenarios.
    Presets,
}

#[derive(Subcommand)]
enum ExportCmd {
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

/// A progress bar on a terminal, nothing otherwise.
struct Progress {
    bar: Option<ProgressBar>,
    duration: f64,
}

impl Progress {
    fn new(label: &str, duration: f64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template("{prefix:>12} [{bar:40}] {msg} ({elapsed})")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_prefix(label.to_string());
            b
        });
        Progress { bar, duration }
    }
}

/// A bar clears itself when its run is over (its observer is dropped).
impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn observe(&mut self, s: &StateView<'_>) -> ControlFlow<()> {
        if let Some(b) = &self.bar {
            b.set_position((1000.0 * s.t / self.duration).clamp(0.0, 1000.0) as u64);
            b.set_message(format!("t = {:.2} s", s.t));
        }
        ControlFlow::Continue(())
    }
}

fn read_file(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("file: cannot read scenario file `{}`: {e}", path.display()))
}

fn fail(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("formctl: {message}");
    ExitCode::from(1)
}

fn run_failed(e: RunError) -> ExitCode {
    match e {
        RunError::Output(OutputError::Io { path, message }) => fail(format!(
            "output: cannot write `{}`: {message}",
            path.display()
        )),
        other => fail(other),
    }
}

/// The page `scripts/build-playground` wrote, when this build embedded it.
#[cfg(formctl_playground)]
const PLAYGROUND: Option<&str> = Some(include_str!(concat!(env!("OUT_DIR"), "/playground.html")));
#[cfg(not(formctl_playground))]
const PLAYGROUND: Option<&str> = None;

/// `formctl playground --out FILE`.
fn playground(out: &Path) -> ExitCode {
    let Some(page) = PLAYGROUND else {
        return fail(
            "this formctl was built without the playground page: run `scripts/build-playground` (it writes target/playground/playground.html), then build formctl again (`cargo build --release -p formctl-cli`), or open that page directly",
        );
    };
    match std::fs::write(out, page) {
        Ok(()) => {
            println!(
                "wrote {} ({} bytes): open it in a browser, offline",
                out.display(),
                page.len()
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(format!("--out: cannot write `{}`: {e}", out.display())),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check {
            file,
            json,
            strict,
            sets,
        } => {
            let text = match read_file(&file) {
                Ok(t) => t,
                Err(e) => {
                    if json {
                        println!(
                            "{}",
                            serde_json::json!({"ok": false, "errors": [{"field": "file", "message": e}], "warnings": [], "admissible": null, "spanning_tree": null, "bounds": null, "analysis": null})
                        );
                        return ExitCode::from(1);
                    }
                    return fail(e);
                }
            };
            let report = check_text(&text, &sets, strict);
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&report.to_json()).unwrap_or_default()
                );
            } else {
                print!("{}", report.to_text());
                if report.ok() {
                    ros2::print_plan(&text, &sets);
                }
            }
            if report.ok() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Command::Run {
            file,
            out,
            mode,
            mut sets,
            format,
            no_plots,
            quiet,
            strict,
            mcap,
        } => {
            let text = match read_file(&file) {
                Ok(t) => t,
                Err(e) => return fail(e),
            };
            if let Some(m) = mode {
                sets.push(format!(
                    "simulation.mode={}",
                    match m {
                        ModeArg::Continuous => "continuous",
                        ModeArg::Sampled => "sampled",
                    }
                ));
            }
            let scenario = match valid_scenario(&file, &text, &sets) {
                Ok(s) => s,
                Err(code) => return code,
            };
            let report = check_scenario_with(&scenario, strict, false);
            if !report.ok() {
                for e in &report.errors {
                    eprintln!("formctl: {}: {}", e.field, e.message);
                }
                return ExitCode::from(1);
            }
            if let Some((field, message)) = formctl_io::runner::recording_too_large(&scenario) {
                eprintln!("formctl: {field}: {message}");
                return ExitCode::from(1);
            }
            if !quiet {
                for w in &report.warnings {
                    eprintln!("warning: {w}");
                }
            }
            // The analysis holds per-agent vectors (the settled radii, the
            // winding's forest): not kept through the run.
            drop(report);
            let data_format = match format {
                FormatArg::Csv => DataFormat::Csv,
                FormatArg::Parquet => {
                    if !cfg!(feature = "parquet") {
                        return fail(
                            "--format parquet: this formctl was built without Parquet support; rebuild with `--features parquet`",
                        );
                    }
                    DataFormat::Parquet
                }
            };
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(scenario.name()));
            if let Err(e) = prepare_directory(&out) {
                return fail(format!("--out: {e}"));
            }
            let mut progress = Progress::new(
                scenario.simulation().mode.name(),
                scenario.simulation().duration,
                quiet,
            );
            let result = run_scenario(
                &scenario,
                &RunOptions {
                    out: out.clone(),
                    format: data_format,
                    plots: !no_plots,
                },
                &mut progress,
            );
            drop(progress);
            match result {
                Ok(outcome) => {
                    if mcap && let Err(code) = ros2::write_mcap(&out, &scenario, &outcome) {
                        return code;
                    }
                    if !quiet {
                        print!("{}", summary(&scenario, &outcome));
                    }
                    if outcome.report.divergence.is_some() {
                        ExitCode::from(3)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
                Err(e) => run_failed(e),
            }
        }
        Command::Reproduce {
            out,
            no_plots,
            quiet,
            no_studies,
            study_seeds,
        } => {
            if let Err(e) = prepare_directory(&out) {
                return fail(format!("--out: {e}"));
            }
            let which = match (no_studies, study_seeds) {
                (true, _) => Studies::Skip,
                (false, Some(n)) => Studies::Seeds(n),
                (false, None) => Studies::Full,
            };
            let result = reproduce(
                &out,
                DataFormat::Csv,
                !no_plots,
                &mut |label| Box::new(Progress::new(label, formctl_sim::paper::DURATION, quiet)),
                which,
            );
            match result {
                Ok(rep) => {
                    if !quiet {
                        print!(
                            "{}",
                            summary(
                                &formctl_io::scenario::paper_scenario(false),
                                &rep.continuous
                            )
                        );
                        print!(
                            "{}",
                            summary(&formctl_io::scenario::paper_scenario(true), &rep.sampled)
                        );
                        println!("summary: {}", rep.summary_path.display());
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => run_failed(e),
            }
        }
        Command::Sweep(cmd) => sweep::sweep(cmd),
        Command::Hil(cmd) => hil::hil(cmd),
        Command::Ros2(cmd) => ros2::ros2(cmd),
        Command::Animate { dir, out, quiet } => {
            match formctl_io::animate::animate_run_directory(&dir, out.as_deref()) {
                Ok(a) => {
                    if !quiet {
                        println!(
                            "wrote {}: {} frames of {}x{}, {:.2} s, {} bytes ({:.2} s)",
                            a.path.display(),
                            a.stats.frames,
                            a.stats.width,
                            a.stats.height,
                            a.stats.duration_s,
                            a.stats.bytes,
                            a.seconds
                        );
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => fail(e),
            }
        }
        Command::Export(ExportCmd::Robotarium { file, out, sets }) => {
            export_robotarium(&file, &out, &sets)
        }
        Command::Playground { out } => playground(&out),
        Command::Init { preset } => {
            let wanted = format!("{preset}.toml");
            match SHIPPED
                .iter()
                .find(|(name, _)| *name == wanted || *name == preset)
            {
                Some((_, text)) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                None => {
                    let names: Vec<&str> = SHIPPED
                        .iter()
                        .map(|(n, _)| n.trim_end_matches(".toml"))
                        .collect();
                    fail(format!(
                        "--preset: unknown starter `{preset}`; known: {}",
                        names.join(", ")
                    ))
                }
            }
        }
        Command::Presets => {
            println!("shapes ([formation] preset):");
            for (name, about) in presets::SHAPES {
                println!("  {name:<12} {about}");
            }
            println!("graphs ([topology] preset):");
            for (_, name, about) in TopologyPreset::ALL {
                println!("  {name:<12} {about}");
            }
            println!("target motions ([target] motion):");
            for (name, about) in [
                ("static", "start"),
                ("linear", "start, velocity"),
                (
                    "sine",
                    "start, speed, amplitude, omega: p0(t) = start + (speed t, amplitude sin(omega t))",
                ),
                ("circle", "center, radius, omega, phase"),
                ("waypoints", "points, speed: a polyline at constant speed"),
            ] {
                println!("  {name:<12} {about}");
            }
            println!("starter scenarios (formctl init --preset NAME):");
            for (name, _) in SHIPPED {
                println!("  {}", name.trim_end_matches(".toml"));
            }
            ExitCode::SUCCESS
        }
    }
}

/// The scenario of `text` with `sets` applied, or every error printed
/// (naming `file`) and exit code 1.
fn valid_scenario(
    file: &Path,
    text: &str,
    sets: &[String],
) -> Result<formctl_io::scenario::Scenario, ExitCode> {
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
    let script = match formctl_io::export::robotarium_script(&scenario, &file.display().to_string())
    {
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
