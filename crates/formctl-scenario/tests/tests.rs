//! formctl-scenario tests, one binary.
mod boundary;
mod docs;
mod robotarium;
mod scenario;
mod scenario_fuzz;
