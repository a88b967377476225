//! # formctl-io
//!
//! Everything formctl reads and writes: scenario files (raw serde types,
//! then one validation step into a [`scenario::Scenario`]), data writers
//! (CSV, JSON, Parquet behind a feature), and the run pipeline, which hands
//! the figures, the animation and the viewer to `formctl-viz`.
#![warn(missing_docs)]

pub mod animate;
pub mod check;
pub mod output;
pub mod reproduce;
pub mod runner;
pub mod scenario;
