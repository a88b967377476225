//! The `formctl` binary.
use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!("formctl: the command line is not built yet; see the README");
    ExitCode::from(2)
}
