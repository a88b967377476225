//! The figures of a sweep, from its plan and rows, drawn by
//! `formctl_viz::sweep` (once as SVG, rasterised to PNG):
//!
//! * one varied key: `success` — the converged share (95% Wilson band) and
//!   the diverged share against the key, and the convergence time (median,
//!   5–95% band) below; the theorems' bounds marked (`h_max` and the true
//!   `h*` for `simulation.period`, `c_min` for `controller.c`); a
//!   logarithmic axis for a `log` range, or positive values spanning a
//!   factor of 20 or more;
//! * two varied keys: `heatmaps` — the converged share and the median
//!   convergence time over the grid;
//! * seeds only: `histograms` — of the convergence time and of the closest
//!   approach, with 1, 5 and 10% of `R_min` marked.

use super::plan::Plan;
use super::spec::{Spacing, as_number, display};
use super::summary::{PointStats, Tally};
use super::table::RunRow;
use crate::output::OutputError;
use formctl_viz::plot::{Figure, ImageFormat};
use formctl_viz::sweep::{
    HeatmapFigure, HistogramFigure, Mark, SeriesFigure, render_heatmaps, render_histograms,
    render_series,
};
use std::path::{Path, PathBuf};

fn nice(v: f64) -> String {
    formctl_viz::sweep::nice(v)
}

/// Bounds to mark against a varied key: Theorem 2's `h_max` and the true
/// `h*` against `simulation.period`, Theorem 1's `c_min` against
/// `controller.c` (when they are the same at every grid point).
fn marks(plan: &Plan, key: &str) -> Vec<Mark> {
    let same = |f: &dyn Fn(&super::plan::Prediction) -> Option<f64>| -> Option<f64> {
        let first = f(&plan.points.first()?.prediction)?;
        plan.points
            .iter()
            .all(|p| f(&p.prediction) == Some(first))
            .then_some(first)
    };
    let mut out = Vec::new();
    match key {
        "simulation.period" => {
            if let Some(h) = same(&|p| Some(p.h_max)) {
                out.push(Mark {
                    label: format!("Theorem 2's h_max = {h:.4}"),
                    x: h,
                });
            }
            if let Some(h) = same(&|p| p.h_star) {
                out.push(Mark {
                    label: format!("true boundary h* = {h:.4}"),
                    x: h,
                });
            }
        }
        "controller.c" => {
            if let Some(c) = same(&|p| Some(p.c_min)) {
                out.push(Mark {
                    label: format!("Theorem 1's c_min = {}", nice(c)),
                    x: c,
                });
            }
        }
        _ => {}
    }
    out
}

fn write_both(dir: &Path, fig: &Figure) -> Result<Vec<PathBuf>, OutputError> {
    let mut out = Vec::new();
    for format in ImageFormat::ALL {
        let path = dir.join(format!("{}.{}", fig.name, format.extension()));
        fig.write(&path, format)?;
        out.push(path);
    }
    Ok(out)
}

/// Draws the figures of a sweep into `dir` (see the module's doc); returns
/// the paths written, PNG first. Three or more varied keys: none.
pub fn write_figures(
    plan: &Plan,
    rows: &[RunRow],
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    figures_of_tally(plan, &Tally::from_rows(plan, rows), dir)
}

/// [`write_figures`] from a [`Tally`] of the rows.
pub fn figures_of_tally(
    plan: &Plan,
    tally: &Tally,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let def = &plan.definition;
    let name = def.name().unwrap_or("sweep");
    let stats = tally.point_stats();
    match def.vary.as_slice() {
        [] => {
            let (times, closest) = tally.samples();
            let closest: Vec<f64> = closest.into_iter().filter(|d| d.is_finite()).collect();
            let r_min = plan.points[0].r_min();
            let marks: Vec<Mark> = [0.01, 0.05, 0.1]
                .iter()
                .map(|f| Mark {
                    label: format!("{:.0}% of R_min = {}", 100.0 * f, nice(f * r_min)),
                    x: f * r_min,
                })
                .collect();
            let title = format!("{name}: {} runs", tally.rows);
            let fig = render_histograms(&HistogramFigure {
                title: &title,
                convergence_time: &times,
                closest_approach: &closest,
                closest_marks: &marks,
            })?;
            write_both(dir, &fig)
        }
        [v] => {
            let labels: Vec<String> = v.values.iter().map(display).collect();
            let numbers: Option<Vec<f64>> = v.values.iter().map(as_number).collect();
            let success: Vec<Option<(f64, f64, f64)>> = stats
                .iter()
                .map(|s: &PointStats| {
                    s.success()
                        .zip(s.converged_ci)
                        .map(|(p, (lo, hi))| (p, lo, hi))
                })
                .collect();
            let diverged: Vec<Option<f64>> = stats
                .iter()
                .map(|s| (s.runs > 0).then(|| s.diverged as f64 / s.runs as f64))
                .collect();
            let time: Vec<[Option<f64>; 3]> = stats.iter().map(|s| s.convergence_time).collect();
            let marks = marks(plan, &v.key);
            let title = format!(
                "{name}: {} against {} ({} runs per point)",
                "success",
                v.key,
                def.seeds_per_point()
            );
            let fig = render_series(&SeriesFigure {
                title: &title,
                key: &v.key,
                labels: &labels,
                x: numbers.as_deref(),
                log_x: v.spacing == Spacing::Log
                    || numbers.as_ref().is_some_and(|x| {
                        let lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
                        let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                        lo > 0.0 && hi / lo >= 20.0
                    }),
                success: &success,
                diverged: &diverged,
                time: &time,
                marks: &marks,
            })?;
            write_both(dir, &fig)
        }
        [a, b] => {
            let (na, nb) = (a.values.len(), b.values.len());
            let grid = |f: &dyn Fn(&PointStats) -> Option<f64>| -> Vec<Vec<Option<f64>>> {
                (0..na)
                    .map(|i| (0..nb).map(|j| f(&stats[i * nb + j])).collect())
                    .collect()
            };
            let success = grid(&|s| s.success());
            let median = grid(&|s| s.convergence_time[1]);
            let y_labels: Vec<String> = a.values.iter().map(display).collect();
            let x_labels: Vec<String> = b.values.iter().map(display).collect();
            let title = format!(
                "{name}: {} × {} ({} runs per cell)",
                a.key,
                b.key,
                def.seeds_per_point()
            );
            let fig = render_heatmaps(&HeatmapFigure {
                title: &title,
                y_key: &a.key,
                y_labels: &y_labels,
                x_key: &b.key,
                x_labels: &x_labels,
                success: &success,
                median_time: &median,
            })?;
            write_both(dir, &fig)
        }
        _ => Ok(Vec::new()),
    }
}
