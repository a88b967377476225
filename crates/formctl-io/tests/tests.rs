//! formctl-io tests, one binary.
mod browser;
mod output;
mod playground;
mod sweep;
mod visuals;
