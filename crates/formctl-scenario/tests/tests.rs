//! formctl-scenario tests, one binary.
mod docs;
mod robotarium;
mod scenario;
mod scenario_fuzz;
