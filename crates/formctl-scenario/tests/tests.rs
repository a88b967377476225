//! formctl-scenario tests, one binary.
mod docs;
mod scenario;
mod scenario_fuzz;
