//! CLI tests: the real `formctl` binary, run as a user would.

mod common;

mod bad_input;
mod check_cmd;
mod divergence;
mod init_presets;
mod reproduce_cmd;
mod run_cmd;
mod sweep_cmd;
