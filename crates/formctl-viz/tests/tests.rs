//! formctl-viz tests, one binary.
mod plot;
