//! formctl-scenario tests, one binary.
mod boundary;
mod docs;
mod robotarium;
mod ros2;
mod scenario;
mod scenario_fuzz;
