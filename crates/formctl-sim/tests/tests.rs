//! formctl-sim tests, one binary.
#![allow(clippy::needless_range_loop)]
mod batch;
mod boundary;
mod claims;
mod engines;
mod ensemble;
mod fast;
mod math;
mod model;
mod references;
mod safety;
mod safety_hard;
mod safety_screen;
mod unicycle;
mod variants;
mod winding;
