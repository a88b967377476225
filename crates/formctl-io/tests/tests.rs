//! formctl-io tests, one binary.
mod output;
mod plot;
mod scenario;
mod sweep;
