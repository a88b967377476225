//! formctl-io tests, one binary.
mod browser;
mod output;
mod scenario;
mod scenario_fuzz;
mod visuals;
