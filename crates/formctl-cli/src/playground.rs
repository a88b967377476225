//! `formctl playground`: write the offline page where the simulator runs
//! in the browser, when this build embedded it.

use crate::fail;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// The page `scripts/build-playground` wrote, when this build embedded it.
#[cfg(formctl_playground)]
const PLAYGROUND: Option<&str> = Some(include_str!(concat!(env!("OUT_DIR"), "/playground.html")));
#[cfg(not(formctl_playground))]
const PLAYGROUND: Option<&str> = None;

#[derive(Args)]
pub struct PlaygroundCmd {
    /// Where to write the page.
    #[arg(long, default_value = "playground.html")]
    out: PathBuf,
}

/// `formctl playground --out FILE`.
pub fn playground(cmd: PlaygroundCmd) -> ExitCode {
    let out = &cmd.out;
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
