//! formctl-io tests, one binary.
mod browser;
mod output;
mod sweep;
mod visuals;
