//! formctl-sim tests, one binary.
mod model;
