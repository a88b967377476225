//! formctl-viz tests, one binary.
mod animation;
mod plot;
mod viewer;
