//! The core crate's tests, one binary.
mod law;
mod properties;
mod variants;
