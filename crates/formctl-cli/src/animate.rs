//! `formctl animate DIR`: render a run directory's animation again, with
//! no simulation.

use crate::fail;
use clap::Args;
use formctl_io::animate::animate_run_directory;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct AnimateCmd {
    /// The run directory (written by `formctl run`: scenario.toml, trajectory.csv).
    dir: PathBuf,
    /// Where to write the GIF [default: DIR/animation.gif].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print nothing on success.
    #[arg(long)]
    quiet: bool,
}

/// Exit code 0 when the GIF is written, 1 otherwise.
pub fn animate(cmd: AnimateCmd) -> ExitCode {
    match animate_run_directory(&cmd.dir, cmd.out.as_deref()) {
        Ok(a) => {
            if !cmd.quiet {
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
