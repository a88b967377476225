//! The core crate's tests, one binary.
mod law;
mod properties;
mod robot;
mod testbed;
mod variants;
