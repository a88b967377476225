//! formctl-io tests, one binary.
mod output;
mod scenario;
