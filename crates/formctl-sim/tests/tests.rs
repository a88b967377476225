//! formctl-sim tests, one binary.
#![allow(clippy::needless_range_loop)]
mod batch;
mod claims;
mod engines;
mod model;
mod references;
mod winding;
