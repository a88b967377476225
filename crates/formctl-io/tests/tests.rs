//! formctl-io tests, one binary.
mod docs;
mod output;
mod plot;
mod scenario;
mod sweep;
