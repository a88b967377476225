//! formctl-sim tests, one binary.
#![allow(clippy::needless_range_loop)]
mod engines;
mod model;
