//! `formctl hil FILE (--qemu [ELF] | --serial PORT... [--baud B])`: the
//! scenario's sampled loop with every agent's command from a firmware
//! (formctl-hil), written as `formctl run` writes its run, plus `hil.json`.
//!
//! Exit codes: those of `run` (0, 1, 3), and 4 when a firmware failed (no
//! answer in time, a closed link, another protocol version, a refusal):
//! the message names the agent, the step and the time; what was recorded
//! up to then is written.

use crate::progress::Progress;
use crate::{fail, read_file, valid_scenario};
use clap::{ArgGroup, Args};
use formctl_hil::{Hil, Link, qemu};
use formctl_io::check::check_scenario_with;
use formctl_io::output::DataFormat;
use formctl_io::runner::{RunOptions, RunOutcome, summary, write_run};
use formctl_io::scenario::Scenario;
use formctl_sim::engine::Both;
use formctl_sim::engine::source::uncovered;
use formctl_sim::{Recording, RunReport, Simulation};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Where `scripts/build-firmware` writes the firmware.
const DEFAULT_ELF: &str = "target/firmware/formctl-firmware.elf";

#[derive(Args)]
#[command(group(ArgGroup::new("transport").required(true).args(["qemu", "serial"])))]
pub struct HilCmd {
    /// The scenario file (TOML).
    file: PathBuf,
    /// Run one QEMU mps2-an386 per agent with this firmware [default: target/firmware/formctl-firmware.elf].
    #[arg(long, value_name = "ELF", num_args = 0..=1, default_missing_value = DEFAULT_ELF)]
    qemu: Option<PathBuf>,
    /// One serial port per robot, in agent order (real boards running the firmware protocol).
    #[arg(long, value_name = "PORT", num_args = 1..)]
    serial: Vec<String>,
    /// The serial ports' baud rate.
    #[arg(long, default_value_t = 115_200, requires = "serial",
          value_parser = clap::value_parser!(u32).range(1..))]
    baud: u32,
    /// Output directory [default: runs/NAME-hil].
    #[arg(long)]
    out: Option<PathBuf>,
    /// How long to wait for each answer (ms, at least 1).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
    timeout_ms: u64,
    /// Override a key before validation, e.g. --set safety.barrier=none.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Do not draw the figures.
    #[arg(long)]
    no_plots: bool,
    /// No progress bar and no summary.
    #[arg(long)]
    quiet: bool,
    /// Test aid: send agent AGENT (1-based) a corrupted copy of its request at step STEP first.
    #[arg(long, value_name = "AGENT:STEP", hide = true)]
    inject_corruption: Option<String>,
}

/// The links of the chosen transport, what keeps them alive, and the
/// transport's description for hil.json.
type Transport = (Option<qemu::Qemu>, Vec<Box<dyn Link>>, serde_json::Value);

fn transport(cmd: &HilCmd, agents: usize) -> Result<Transport, String> {
    if let Some(elf) = &cmd.qemu {
        let (guard, links) = qemu::Qemu::start(elf, agents)?;
        let about = json!({
            "kind": "qemu",
            "elf": elf.display().to_string(),
            "machine": qemu::MACHINE,
            "icount_shift": qemu::ICOUNT_SHIFT,
            "clock_hz": qemu::CLOCK_HZ,
            "instructions_per_tick": qemu::INSTRUCTIONS_PER_TICK,
            "instruction_count": "SysTick ticks on the processor clock under -icount shift=0 (1 instruction = 1 ns, a 25 MHz tick = 40 instructions), so counts are exact to one tick",
        });
        return Ok((Some(guard), links, about));
    }
    if cmd.serial.len() != agents {
        return Err(format!(
            "--serial: {} port(s) given for {agents} agents (one per robot, in agent order)",
            cmd.serial.len()
        ));
    }
    let mut links: Vec<Box<dyn Link>> = Vec::new();
    for port in &cmd.serial {
        let p = serialport::new(port, cmd.baud)
            .timeout(Duration::from_millis(cmd.timeout_ms))
            .open()
            .map_err(|e| format!("--serial: cannot open `{port}`: {e}"))?;
        links.push(Box::new(formctl_hil::link::serial(p)));
    }
    let about = json!({"kind": "serial", "ports": cmd.serial, "baud": cmd.baud,
        "instruction_count": "SysTick ticks on the board's processor clock: core cycles, not instructions"});
    Ok((None, links, about))
}

fn parse_injection(spec: &str) -> Option<(usize, u64)> {
    let (a, s) = spec.split_once(':')?;
    let agent: usize = a.parse().ok()?;
    Some((agent.checked_sub(1)?, s.parse().ok()?))
}

/// `formctl hil`: the scenario, its firmware-carried simulation, the
/// links, the run, its files, the summary.
pub fn hil(cmd: HilCmd) -> ExitCode {
    match hil_steps(&cmd) {
        Ok(code) | Err(code) => code,
    }
}

/// The steps of [`hil`]; `Err` is a step's early exit.
fn hil_steps(cmd: &HilCmd) -> Result<ExitCode, ExitCode> {
    let scenario = hil_scenario(cmd)?;
    let sim = firmware_simulation(&scenario)?;
    let (guard, about, mut hil) = connect(cmd, sim.problem().agents())?;
    let out = cmd
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-hil", scenario.name())));
    let run = run_firmwares(cmd, &scenario, &sim, &mut hil);
    drop(guard);
    let (report, recording, wall_time_s) = run?;
    let opts = RunOptions {
        out: out.clone(),
        format: DataFormat::Csv,
        plots: !cmd.no_plots,
    };
    let mut files = write_run(&scenario, &report, &recording, wall_time_s, &opts)
        .map_err(|e| fail(format!("output: {e}")))?;
    let path = out.join("hil.json");
    write_hil_json(&path, cmd, about, &report, &hil).map_err(fail)?;
    files.push(path);
    if let Some(f) = hil.failure() {
        return Err(ExitCode::from(report_failure(f)));
    }
    if !cmd.quiet {
        let outcome = RunOutcome {
            report,
            recording,
            wall_time_s,
            files,
        };
        print!("{}", summary(&scenario, &outcome));
        println!(
            "  hil: {} firmwares answered every step (hil.json)",
            hil.counts().len()
        );
        return Ok(exit_of(&outcome.report));
    }
    Ok(exit_of(&report))
}

/// The scenario on the reference engine, checked: its errors (exit 1) or
/// its warnings on stderr (unless `--quiet`).
fn hil_scenario(cmd: &HilCmd) -> Result<Scenario, ExitCode> {
    let text = read_file(&cmd.file).map_err(fail)?;
    // The reference engine is the one a source plugs into; the resolved
    // scenario says so, so `formctl run` of it gives the same trajectory.
    let mut sets = cmd.sets.clone();
    sets.push("simulation.engine=reference".into());
    let scenario = valid_scenario(&cmd.file, &text, &sets)?;
    let check = check_scenario_with(&scenario, false, false);
    if !check.ok() {
        for e in &check.errors {
            eprintln!("formctl: {}: {}", e.field, e.message);
        }
        return Err(ExitCode::from(1));
    }
    if !cmd.quiet {
        check
            .warnings
            .iter()
            .for_each(|w| eprintln!("warning: {w}"));
    }
    Ok(scenario)
}

/// The scenario's simulation, refused when it has what the firmware loop
/// does not carry.
fn firmware_simulation(scenario: &Scenario) -> Result<Simulation, ExitCode> {
    let sim = formctl_io::runner::simulation(scenario).map_err(fail)?;
    if let Some(what) = uncovered(&sim) {
        return Err(fail(format!(
            "hil: the firmware loop does not carry {what}. Carried: the sampled mode, single integrators and unicycles (with a testbed's profile), every [controller] variant; noise, delays, events and the barrier are the host's to simulate and are not carried"
        )));
    }
    Ok(sim)
}

/// The firmwares' links (with what keeps them alive and their
/// description for hil.json), and the `--inject-corruption` test aid.
fn connect(
    cmd: &HilCmd,
    agents: usize,
) -> Result<(Option<qemu::Qemu>, serde_json::Value, Hil), ExitCode> {
    let (guard, links, about) = transport(cmd, agents).map_err(|e| fail(format!("hil: {e}")))?;
    let mut hil = Hil::new(links, Duration::from_millis(cmd.timeout_ms));
    if let Some(spec) = &cmd.inject_corruption {
        match parse_injection(spec) {
            Some((a, s)) => hil.inject_corruption(a, s),
            None => {
                return Err(fail(
                    "--inject-corruption: expected AGENT:STEP, AGENT from 1",
                ));
            }
        }
    }
    Ok((guard, about, hil))
}

/// The firmwares configured, then the scenario run with their commands:
/// the report, the recording and the wall time (s).
fn run_firmwares(
    cmd: &HilCmd,
    scenario: &Scenario,
    sim: &Simulation,
    hil: &mut Hil,
) -> Result<(RunReport, Recording, f64), ExitCode> {
    hil.configure(sim)
        .map_err(|f| ExitCode::from(report_failure(&f)))?;
    if !cmd.quiet {
        warn_narrow_firmwares(hil);
    }
    let mut recording = Recording::default();
    let mut progress = Progress::new("hil", scenario.simulation().duration, cmd.quiet);
    let started = Instant::now();
    let result = sim.run_with_source(hil, &mut Both(&mut recording, &mut progress));
    let wall_time_s = started.elapsed().as_secs_f64();
    drop(progress);
    let report = result.map_err(fail)?;
    if hil.failure().is_none() {
        hil.collect_stats();
    }
    Ok((report, recording, wall_time_s))
}

/// A warning naming the agents whose firmware computes in less than
/// `f64` (an `f32` build): their commands are not the engine's.
fn warn_narrow_firmwares(hil: &Hil) {
    let narrow: Vec<String> = hil
        .counts()
        .iter()
        .filter(|c| c.float_bits.is_some_and(|b| b != 64))
        .map(|c| c.agent.to_string())
        .collect();
    if !narrow.is_empty() {
        eprintln!(
            "warning: hil: the firmware of agent(s) {} computes in f32 (float_bits in hil.json): the trajectory is not formctl run's",
            narrow.join(", ")
        );
    }
}

/// hil.json: the protocol, the transport, the failure if any and each
/// agent's counts.
fn write_hil_json(
    path: &std::path::Path,
    cmd: &HilCmd,
    about: serde_json::Value,
    report: &RunReport,
    hil: &Hil,
) -> Result<(), String> {
    let ipt = about
        .get("instructions_per_tick")
        .and_then(serde_json::Value::as_f64);
    let doc = json!({
        "protocol_version": formctl_wire::VERSION,
        "transport": about,
        "timeout_ms": cmd.timeout_ms,
        "retries": formctl_hil::RETRIES,
        "engine": report.engine,
        "samples": report.solver.rhs_evaluations,
        "failure": hil.failure().map(|f| json!({"agent": f.agent, "step": f.step, "t": f.t, "reason": f.reason})),
        "agents": hil.counts().iter().map(|c| c.to_json(ipt)).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n";
    std::fs::write(path, text)
        .map_err(|e| format!("output: cannot write `{}`: {e}", path.display()))
}

fn exit_of(report: &RunReport) -> ExitCode {
    if report.divergence.is_some() {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    }
}

fn report_failure(f: &formctl_hil::Failure) -> u8 {
    eprintln!("formctl: hil: {f}");
    4
}
