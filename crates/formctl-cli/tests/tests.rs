//! CLI tests: the real `formctl` binary, run as a user would.

mod common;

mod animate_cmd;
mod bad_input;
mod check_cmd;
mod claims;
mod divergence;
mod export_cmd;
mod figures;
mod hil_cmd;
mod init_presets;
mod playground_cmd;
mod regressions;
mod reproduce_cmd;
mod ros2_cmd;
mod run_cmd;
mod sweep_cmd;
