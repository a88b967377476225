//! `formctl sweep` and `formctl sweep merge`: argument handling, the
//! progress bar, Ctrl-C and exit codes around `formctl_io::sweep`.
//!
//! Exit codes: 0 every run finished (diverged runs are data, not
//! failures), 1 bad input, an unwritable output, a failed merge or a run
//! the engine refused, 2 usage, 130 interrupted by Ctrl-C (what finished is
//! written and marked incomplete).

use crate::run::{FormatArg, ModeArg};
use crate::{fail, read_file};
use clap::{Args, Subcommand};
use formctl_io::output::DataFormat;
use formctl_io::sweep::{
    Plan, Shard, SweepArgs, SweepDefinition, SweepError, SweepOptions, SweepOutcome, merge,
    parse_shard, run_sweep,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Exit code of a sweep stopped by Ctrl-C.
const INTERRUPTED: u8 = 130;

/// Set by Ctrl-C: the batch skips the runs not started and stops those
/// under way. A second Ctrl-C exits at once.
static CANCEL: AtomicBool = AtomicBool::new(false);

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepCmd {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// The base scenario (TOML), or a sweep.toml written by an earlier sweep.
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// Vary a scenario key: a list 0.05,0.1,0.2, a range a:b:n (n values, both ends included) or a:b:n:log. Several make the cartesian product.
    #[arg(long = "vary", value_name = "KEY=SPEC")]
    vary: Vec<String>,
    /// Repeat every grid point once per seed A..B-1 of initial.random.seed.
    #[arg(long, value_name = "A..B")]
    seeds: Option<String>,
    /// Override the base's simulation mode.
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Override a key of the base before validation, e.g. --set simulation.duration=30.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Output directory [default: sweeps/NAME, NAME the scenario's name].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only the runs with run % N == K; writes runs.K-of-N.csv (merge with `formctl sweep merge DIR`).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Format of the runs table.
    #[arg(long, value_enum, default_value = "csv")]
    format: FormatArg,
    /// Do not draw the figures.
    #[arg(long)]
    no_plots: bool,
    /// Run every run alone instead of several per SIMD lane on the ensemble engine (the same numbers; for comparison).
    #[arg(long)]
    no_ensemble: bool,
    /// No progress bar and no summary.
    #[arg(long)]
    quiet: bool,
    /// Refuse to run when any run raises a warning.
    #[arg(long)]
    strict: bool,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Merge the shards in DIR into runs.csv, summary.md and the figures, as the unsharded sweep writes them.
    Merge {
        /// The directory the shards wrote into.
        dir: PathBuf,
        /// Do not draw the figures.
        #[arg(long)]
        no_plots: bool,
        /// No summary.
        #[arg(long)]
        quiet: bool,
    },
}

fn sweep_failed(e: SweepError) -> ExitCode {
    match e {
        SweepError::Invalid(errors) => {
            for e in errors.iter() {
                eprintln!("formctl: {}: {}", e.field, e.message);
            }
            ExitCode::from(1)
        }
        SweepError::Output(formctl_io::output::OutputError::Io { path, message }) => fail(format!(
            "output: cannot write `{}`: {message}",
            path.display()
        )),
        SweepError::Merge(m) => fail(format!("merge: {m}")),
        other => fail(other),
    }
}

fn share(k: usize, n: usize) -> String {
    formctl_io::sweep::summary::pct(k as u64, n as u64)
}

/// `formctl sweep ...`: validate the plan, run it (a progress bar on a
/// terminal, Ctrl-C stopping it cleanly), say what was written.
pub fn sweep(cmd: SweepCmd) -> ExitCode {
    if let Some(SweepAction::Merge {
        dir,
        no_plots,
        quiet,
    }) = &cmd.action
    {
        return merge_shards(dir, *no_plots, *quiet);
    }
    match sweep_steps(&cmd) {
        Ok(code) | Err(code) => code,
    }
}

/// The steps of [`sweep`]: the plan, the run, the outcome; `Err` is a
/// step's early exit.
fn sweep_steps(cmd: &SweepCmd) -> Result<ExitCode, ExitCode> {
    let (plan, shard, format) = sweep_plan(cmd)?;
    let name = plan.definition.name().unwrap_or("sweep").to_string();
    let out = cmd
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sweeps").join(&name));
    let opts = SweepOptions {
        out: out.clone(),
        format,
        plots: !cmd.no_plots,
        shard,
        threads: cmd.threads,
        ensemble: !cmd.no_ensemble,
        keep_rows: false,
    };
    let outcome = run_with_progress(&plan, &opts, &name, cmd.quiet).map_err(sweep_failed)?;
    Ok(report_outcome(&plan, &outcome, &name, &opts, cmd.quiet))
}

/// The sweep's plan from its file and flags (`--shard`, `--threads` and
/// `--format` checked first), its warnings on stderr unless `--quiet`.
fn sweep_plan(cmd: &SweepCmd) -> Result<(Plan, Option<Shard>, DataFormat), ExitCode> {
    let Some(file) = &cmd.file else {
        return Err(fail("sweep: give a scenario file (or `sweep merge DIR`)"));
    };
    let text = read_file(file).map_err(fail)?;
    let shard = cmd
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()
        .map_err(fail)?;
    if cmd.threads == Some(0) {
        return Err(fail("--threads: must be at least 1"));
    }
    let format = cmd.format.data_format()?;
    let args = SweepArgs {
        sets: cmd.sets.clone(),
        mode: cmd.mode.map(|m| m.name().to_string()),
        vary: cmd.vary.clone(),
        seeds: cmd.seeds.clone(),
    };
    let plan = SweepDefinition::parse(&text, &args)
        .and_then(|d| Plan::new(d, cmd.strict))
        .map_err(|errors| {
            eprintln!("formctl: `{}`: the sweep is invalid:", file.display());
            sweep_failed(SweepError::Invalid(errors))
        })?;
    if !cmd.quiet {
        for w in &plan.warnings {
            eprintln!("warning: {} run(s): {}", w.runs, w.first);
        }
    }
    Ok((plan, shard, format))
}

/// Runs the plan: a bar of the shard's runs on a terminal (unless
/// `quiet`), Ctrl-C stopping it cleanly.
fn run_with_progress(
    plan: &Plan,
    opts: &SweepOptions,
    name: &str,
    quiet: bool,
) -> Result<SweepOutcome, SweepError> {
    let planned = formctl_io::sweep::shard_runs(plan.runs(), opts.shard).len();
    let bar = progress_bar(name, planned, quiet);
    stop_on_ctrl_c();
    let tick = |_: usize| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let result = run_sweep(plan, opts, Some(&CANCEL), Some(&tick));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    result
}

/// The failed runs on stderr, the tally (unless `quiet`; always when
/// interrupted), and the exit code: 0 complete, 130 interrupted, 1
/// otherwise.
fn report_outcome(
    plan: &Plan,
    outcome: &SweepOutcome,
    name: &str,
    opts: &SweepOptions,
    quiet: bool,
) -> ExitCode {
    for f in &outcome.failures {
        eprintln!("formctl: {f}");
    }
    let interrupted = CANCEL.load(Ordering::SeqCst) && !outcome.complete;
    if !quiet || interrupted {
        let shard = opts
            .shard
            .map(|s| format!(" shard {}/{}", s.index, s.count))
            .unwrap_or_default();
        print_outcome(
            plan,
            outcome,
            &format!("{name}{shard}"),
            interrupted,
            &opts.out,
        );
    }
    if outcome.complete {
        ExitCode::SUCCESS
    } else if interrupted {
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::from(1)
    }
}

/// `formctl sweep merge DIR`: join the shards, say what was written.
fn merge_shards(dir: &Path, no_plots: bool, quiet: bool) -> ExitCode {
    match merge(dir, !no_plots) {
        Ok(m) => {
            if !quiet {
                let conv = m.rows.iter().filter(|r| r.converged).count();
                let tally = formctl_io::sweep::Tally::from_rows(&m.plan, &m.rows);
                println!(
                    "engines: {}",
                    formctl_io::sweep::summary::engines_line(&m.plan, &tally)
                );
                println!(
                    "merged {} shards: {} runs, {} converged; wrote {} files to {}",
                    m.shards,
                    m.rows.len(),
                    share(conv, m.rows.len()),
                    m.files.len(),
                    dir.display()
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => sweep_failed(e),
    }
}

/// A bar of `planned` runs on a terminal (unless `quiet`), nothing
/// otherwise.
fn progress_bar(name: &str, planned: usize, quiet: bool) -> Option<ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(planned as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{prefix:>12} [{bar:40}] {pos}/{len} runs, {per_sec}, {eta} left",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_prefix(name.to_string());
        b
    })
}

/// The first Ctrl-C sets [`CANCEL`]; a second exits at once.
fn stop_on_ctrl_c() {
    if let Err(e) = ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(INTERRUPTED));
        }
    }) {
        eprintln!("warning: Ctrl-C will not stop the sweep cleanly: {e}");
    }
}

/// The engines used and the tally: runs done of those planned, the shares
/// converged and diverged, the wall time and the output directory.
fn print_outcome(plan: &Plan, outcome: &SweepOutcome, label: &str, interrupted: bool, out: &Path) {
    let t = &outcome.tally;
    let (n, conv, div) = (t.rows as usize, t.converged as usize, t.diverged as usize);
    println!(
        "engines: {}",
        formctl_io::sweep::summary::engines_line(plan, t)
    );
    println!(
        "sweep {label}: {n} of {} runs{}, {} converged, {} diverged; {:.2} s wall ({:.1} runs/s); wrote {}",
        outcome.planned,
        if outcome.complete {
            String::new()
        } else if interrupted {
            " (INTERRUPTED: marked incomplete)".into()
        } else {
            " (INCOMPLETE)".into()
        },
        share(conv, n),
        share(div, n),
        outcome.wall_time_s,
        n as f64 / outcome.wall_time_s.max(1e-9),
        out.display()
    );
}
