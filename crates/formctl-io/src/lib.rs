//! # formctl-io
//!
//! Everything formctl reads and writes: scenario files (raw serde types,
//! then one validation step into a [`scenario::Scenario`]), data writers
//! (CSV, JSON, Parquet behind a feature), and figures (PNG and SVG through
//! plotters with an embedded DejaVu font).
#![warn(missing_docs)]

pub mod check;
pub mod output;
pub mod plot;
pub mod reproduce;
pub mod runner;
pub mod scenario;
pub mod sweep;
