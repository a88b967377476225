//! formctl-sim tests, one binary.
#![allow(clippy::needless_range_loop)]
mod batch;
mod engines;
mod fast;
mod math;
mod model;
