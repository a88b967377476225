//! formctl-io tests, one binary.
mod browser;
mod docs;
mod output;
mod scenario;
mod scenario_fuzz;
mod sweep;
mod visuals;
