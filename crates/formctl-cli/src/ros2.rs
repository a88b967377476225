//! `formctl run --mcap` and `formctl ros2`: the thin CLI side of
//! `formctl-ros2`. Built without the `dds` feature, `formctl ros2` is
//! refused; `--mcap` needs no DDS.

use clap::Subcommand;
use formctl_io::runner::RunOutcome;
use formctl_io::scenario::Scenario;
#[cfg(feature = "dds")]
use formctl_ros2::node::{NodeSummary, RunOptions, run_node};
#[cfg(feature = "dds")]
use formctl_ros2::robots::{RobotsOptions, RobotsSummary, run_robots};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `formctl ros2 ...`.
#[derive(Subcommand)]
#[cfg_attr(not(feature = "dds"), allow(dead_code))]
pub enum Ros2Cmd {
    /// The formation node: each robot's pose in, each robot's command out, at simulation.period.
    Node {
        /// The scenario file (TOML; its [ros2] table names the topics).
        file: PathBuf,
        /// Override a key before validation, e.g. --set ros2.stamped=true.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// The DDS domain [default: ros2.domain_id, else ROS_DOMAIN_ID, else 0].
        #[arg(long, value_name = "ID", value_parser = clap::value_parser!(u16).range(0..=232))]
        domain: Option<u16>,
        /// Run for this robot alone (its namespace), as its onboard computer would.
        #[arg(long, value_name = "NS")]
        robot: Option<String>,
        /// Compute step k once every robot's pose stamped k h is held (a simulator closes the loop).
        #[arg(long)]
        lockstep: bool,
        /// Record every pose received, command sent and the errors (MCAP, ROS 2 encoding).
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// Stop after K steps.
        #[arg(long, value_name = "K", conflicts_with = "duration")]
        steps: Option<u64>,
        /// Stop after S seconds of node time.
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// No status line and no warnings.
        #[arg(long)]
        quiet: bool,
    },
    /// Simulated robots: each pose published every period, each command taken, the scenario's robot model stepping them.
    Robots {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Override a key before validation.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// The DDS domain [default: ros2.domain_id, else ROS_DOMAIN_ID, else 0].
        #[arg(long, value_name = "ID", value_parser = clap::value_parser!(u16).range(0..=232))]
        domain: Option<u16>,
        /// Step only once a command has arrived for every robot.
        #[arg(long)]
        lockstep: bool,
        /// Stop after K steps.
        #[arg(long, value_name = "K")]
        steps: Option<u64>,
        /// No summary.
        #[arg(long)]
        quiet: bool,
    },
}

/// `check`'s last lines for a scenario with a `[ros2]` table: what
/// `formctl ros2 node` will subscribe to and publish.
pub fn print_plan(text: &str, sets: &[String]) {
    let Ok(scenario) = formctl_io::scenario::parse_scenario_with_overrides(text, sets) else {
        return;
    };
    let defaults = formctl_io::scenario::Ros2Settings::defaults(scenario.agents());
    if *scenario.ros2() == defaults {
        return;
    }
    if let Ok(plan) = formctl_ros2::topics::NodePlan::new(&scenario, None) {
        println!("ros2 node (formctl ros2 node FILE):");
        for line in plan.describe(&scenario) {
            println!("  {line}");
        }
    }
}

/// Writes `run.mcap` into the run directory `dir`.
pub fn write_mcap(dir: &Path, scenario: &Scenario, outcome: &RunOutcome) -> Result<(), ExitCode> {
    let path = dir.join("run.mcap");
    match formctl_ros2::write_run_mcap(&path, scenario, &outcome.recording) {
        Ok(_) => Ok(()),
        Err(e) => Err(super::fail(format!("{}: {e}", path.display()))),
    }
}

#[cfg(feature = "dds")]
fn scenario_of(file: &Path, sets: &[String]) -> Result<Scenario, ExitCode> {
    let text = super::read_file(file).map_err(super::fail)?;
    super::valid_scenario(file, &text, sets)
}

/// `label median .. us, p99 .. us over N steps` of `v` (s), unless empty.
#[cfg(feature = "dds")]
fn print_quantiles(label: &str, v: &[f64]) {
    let q = |p| formctl_ros2::node::quantile(v, p);
    if let (Some(m), Some(p99)) = (q(0.5), q(0.99)) {
        eprintln!(
            "{label} median {:.1} us, p99 {:.1} us over {} steps",
            m * 1e6,
            p99 * 1e6,
            v.len()
        );
    }
}

/// A `formctl ros2` command in a build without DDS: refused.
#[cfg(not(feature = "dds"))]
pub fn ros2(cmd: Ros2Cmd) -> ExitCode {
    let what = match cmd {
        Ros2Cmd::Node { .. } => "node",
        Ros2Cmd::Robots { .. } => "robots",
    };
    super::fail(format!(
        "formctl ros2 {what}: this formctl was built without DDS; rebuild with `--features dds` (a default feature)"
    ))
}

/// Runs a `formctl ros2` command.
#[cfg(feature = "dds")]
pub fn ros2(cmd: Ros2Cmd) -> ExitCode {
    match cmd {
        Ros2Cmd::Node {
            file,
            sets,
            domain,
            robot,
            lockstep,
            record,
            steps,
            duration,
            quiet,
        } => {
            let opts = RunOptions {
                domain,
                robot,
                lockstep,
                record,
                steps,
                duration,
                quiet,
            };
            node(&file, &sets, &opts)
        }
        Ros2Cmd::Robots {
            file,
            sets,
            domain,
            lockstep,
            steps,
            quiet,
        } => {
            let opts = RobotsOptions {
                domain,
                lockstep,
                steps,
            };
            robots(&file, &sets, &opts, quiet)
        }
    }
}

/// `formctl ros2 node`: the scenario, a positive `--duration`, the node
/// run, its summary (unless `--quiet`).
#[cfg(feature = "dds")]
fn node(file: &Path, sets: &[String], opts: &RunOptions) -> ExitCode {
    let scenario = match scenario_of(file, sets) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Some(d) = opts.duration
        && !(d.is_finite() && d > 0.0)
    {
        return super::fail(format!(
            "--duration {d}: must be a positive number of seconds"
        ));
    }
    match run_node(&scenario, opts) {
        Ok(s) => {
            if !opts.quiet {
                print_node_summary(&s);
            }
            ExitCode::SUCCESS
        }
        Err(e) => super::fail(e),
    }
}

/// The node's steps, messages, refusals by kind and latency, on stderr.
#[cfg(feature = "dds")]
fn print_node_summary(s: &NodeSummary) {
    let r = s.refused;
    eprintln!(
        "formctl ros2 node: {} steps, {} commands, {} poses; refused: {} non-finite, {} unknown frame, {} off-step, {} undecodable, {} overflow{}",
        s.steps,
        s.commands,
        s.poses,
        r.non_finite,
        r.unknown_frame,
        r.off_step,
        r.undecodable,
        r.overflow,
        if s.signalled {
            "; stopped by a signal, every robot sent a zero command"
        } else {
            ""
        }
    );
    print_quantiles(
        "formctl ros2 node: latency (last pose taken -> last command sent)",
        &s.latency,
    );
}

/// `formctl ros2 robots`: the scenario, the simulated robots' run, its
/// summary (unless `quiet`).
#[cfg(feature = "dds")]
fn robots(file: &Path, sets: &[String], opts: &RobotsOptions, quiet: bool) -> ExitCode {
    let scenario = match scenario_of(file, sets) {
        Ok(s) => s,
        Err(code) => return code,
    };
    match run_robots(&scenario, opts) {
        Ok(s) => {
            if !quiet {
                print_robots_summary(&s);
            }
            ExitCode::SUCCESS
        }
        Err(e) => super::fail(e),
    }
}

/// The robots' steps, commands received and round trip, on stderr.
#[cfg(feature = "dds")]
fn print_robots_summary(s: &RobotsSummary) {
    eprintln!(
        "formctl ros2 robots: {} steps, {} commands received{}",
        s.steps,
        s.commands,
        if s.signalled {
            "; stopped by a signal"
        } else {
            ""
        }
    );
    print_quantiles(
        "formctl ros2 robots: round trip (last pose published -> last command received)",
        &s.round_trip,
    );
}
