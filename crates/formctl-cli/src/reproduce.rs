//! `formctl reproduce`: the paper's Section V and the studies it leaves
//! out, with a progress bar per run.

use crate::progress::Progress;
use crate::{fail, run_failed};
use clap::Args;
use formctl_io::output::{DataFormat, prepare_directory};
use formctl_io::reproduce::reproduce as reproduce_paper;
use formctl_io::reproduce::studies::Studies;
use formctl_io::runner::summary;
use formctl_io::scenario::paper_scenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct ReproduceCmd {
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
}

/// Exit code 0 on success, 1 when a file cannot be written.
pub fn reproduce(cmd: ReproduceCmd) -> ExitCode {
    if let Err(e) = prepare_directory(&cmd.out) {
        return fail(format!("--out: {e}"));
    }
    let which = match (cmd.no_studies, cmd.study_seeds) {
        (true, _) => Studies::Skip,
        (false, Some(n)) => Studies::Seeds(n),
        (false, None) => Studies::Full,
    };
    let quiet = cmd.quiet;
    let result = reproduce_paper(
        &cmd.out,
        DataFormat::Csv,
        !cmd.no_plots,
        &mut |label| Box::new(Progress::new(label, formctl_sim::paper::DURATION, quiet)),
        which,
    );
    match result {
        Ok(rep) => {
            if !quiet {
                print!("{}", summary(&paper_scenario(false), &rep.continuous));
                print!("{}", summary(&paper_scenario(true), &rep.sampled));
                println!("summary: {}", rep.summary_path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => run_failed(e),
    }
}
