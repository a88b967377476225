//! # formctl-scenario
//!
//! Scenario files, the one parser of every front end (the command line,
//! Python, the browser playground): raw serde types, one validation step
//! into a [`scenario::Scenario`] that collects every error, `--set`
//! overrides, the resolved file written back, the [`check`] report and
//! the JSON of a run's `metrics.json` ([`metrics`]). It writes no data
//! files and draws nothing, so it builds for
//! `wasm32-unknown-unknown`; `formctl-io` re-exports [`scenario`] and
//! [`check`] under the same paths.
#![warn(missing_docs)]

pub mod check;
pub mod metrics;
pub mod output;
pub mod recording;
pub mod scenario;
