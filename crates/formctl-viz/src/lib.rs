//! # formctl-viz
//!
//! Seeing a formctl run: the paper's Fig. 2 as PNG and SVG ([`plot`]), an
//! animated GIF of the run ([`animation`]), a self-contained interactive
//! page ([`viewer`]), and the figures of a sweep ([`sweep`]). Everything is
//! described by plain-data structs (slices of numbers and labels), so this
//! crate reads no files of its own and knows nothing of scenarios; `formctl-io` builds the data from a run and
//! writes what this crate returns.
//!
//! One drawing path: figures and animation frames are SVG documents,
//! rasterised by resvg with the embedded DejaVu Sans ([`raster`]).
#![warn(missing_docs)]

pub mod animation;
pub mod plot;
pub mod raster;
pub mod run;
pub mod sweep;
pub mod viewer;

pub use run::{Robots, RunData, RunDataError, SafetyRadius};
