//! The sweep's figures (drawn later).

use super::plan::Plan;
use super::table::RunRow;
use crate::output::OutputError;
use std::path::{Path, PathBuf};

/// Draws the figures of a sweep into `dir`; returns the paths written.
pub fn write_figures(
    _plan: &Plan,
    _rows: &[RunRow],
    _dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}
