//! formctl-io tests, one binary.
mod plot;
mod scenario;
