//! formctl-viz tests, one binary.
mod animation;
mod plot;
mod run;
mod sweep;
mod viewer;
