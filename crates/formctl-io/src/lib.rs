//! # formctl-io
//!
//! Everything formctl reads and writes: scenario files (re-exported from
//! `formctl-scenario`: raw serde types, then one validation step into a
//! [`scenario::Scenario`]), data writers
//! (CSV, JSON, Parquet behind a feature), and the run pipeline, which hands
//! the figures, the animation and the viewer to `formctl-viz`.
#![warn(missing_docs)]

pub mod animate;
pub mod export;
pub mod output;
pub mod reproduce;
pub mod runner;
pub mod sweep;

// Scenario files and `check` live one floor down, in `formctl-scenario`
// (which builds for wasm32); these keep their `formctl_io::` paths.
pub use formctl_scenario::{check, scenario};
