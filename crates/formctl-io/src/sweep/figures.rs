//! The figures of a sweep, drawn once as SVG with plotters and rasterised
//! to PNG ([`raster`]):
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
//!
//! The figure functions take plain data ([`SeriesFigure`],
//! [`HeatmapFigure`], [`HistogramFigure`]) and return SVG text, so they do
//! not depend on the sweep's types.

pub mod raster;

use super::plan::Plan;
use super::spec::{Spacing, as_number, display};
use super::summary::{PointStats, point_stats};
use super::table::RunRow;
use crate::output::OutputError;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREY: RGBColor = RGBColor(110, 110, 110);

/// Sizes (width, height) in pixels.
pub const SERIES_SIZE: (u32, u32) = (900, 820);
/// Size of the heatmaps figure.
pub const HEATMAP_SIZE: (u32, u32) = (1200, 600);
/// Size of the histograms figure.
pub const HISTOGRAM_SIZE: (u32, u32) = (900, 820);

fn ensure_font() -> Result<(), String> {
    static OK: OnceLock<bool> = OnceLock::new();
    if *OK.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, raster::DEJAVU_SANS).is_ok()
    }) {
        Ok(())
    } else {
        Err("the embedded font does not load".into())
    }
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size).into_font()).color(&BLACK)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A vertical line drawn across a panel, labelled in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// The legend's text.
    pub label: String,
    /// Where (in the key's units).
    pub x: f64,
}

/// One varied key: shares and convergence time against the key.
#[derive(Debug, Clone)]
pub struct SeriesFigure<'a> {
    /// The title.
    pub title: &'a str,
    /// The key (the x axis label).
    pub key: &'a str,
    /// The values as text (x tick labels when the key is not numeric).
    pub labels: &'a [String],
    /// The values as numbers, when every value is one (else the points are
    /// placed at 0, 1, 2, ... and labelled).
    pub x: Option<&'a [f64]>,
    /// A logarithmic x axis.
    pub log_x: bool,
    /// Per point: converged share and its 95% interval `(share, lo, hi)`
    /// (`None` without runs).
    pub success: &'a [Option<(f64, f64, f64)>],
    /// Per point: the diverged share.
    pub diverged: &'a [Option<f64>],
    /// Per point: convergence time quantiles 5, 50, 95%.
    pub time: &'a [[Option<f64>; 3]],
    /// Bounds to mark.
    pub marks: &'a [Mark],
}

/// Two varied keys: heatmaps over the grid.
#[derive(Debug, Clone)]
pub struct HeatmapFigure<'a> {
    /// The title.
    pub title: &'a str,
    /// The first key (rows, drawn bottom to top) and its value labels.
    pub y_key: &'a str,
    /// Labels of the first key's values.
    pub y_labels: &'a [String],
    /// The second key (columns) and its value labels.
    pub x_key: &'a str,
    /// Labels of the second key's values.
    pub x_labels: &'a [String],
    /// Converged share per cell, `[row][column]`.
    pub success: &'a [Vec<Option<f64>>],
    /// Median convergence time per cell (s).
    pub median_time: &'a [Vec<Option<f64>>],
}

/// Seeds only: distributions.
#[derive(Debug, Clone)]
pub struct HistogramFigure<'a> {
    /// The title.
    pub title: &'a str,
    /// Convergence times of the runs that converged (s).
    pub convergence_time: &'a [f64],
    /// Closest approach of every run.
    pub closest_approach: &'a [f64],
    /// Marks on the closest-approach axis.
    pub closest_marks: &'a [Mark],
}

fn nice(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.2e}")
    }
}

/// Contiguous runs of `Some` in `y`, as point lists.
fn segments(x: &[f64], y: impl Iterator<Item = Option<(f64, f64)>>) -> Vec<Vec<(f64, f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64, f64)>> = Vec::new();
    let mut cur = Vec::new();
    for (xi, v) in x.iter().zip(y) {
        match v {
            Some((lo, hi)) => cur.push((*xi, lo, hi)),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn band<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    seg: &[(f64, f64, f64)],
    colour: RGBColor,
) -> Result<(), String> {
    if seg.len() < 2 {
        if let Some(&(x, lo, hi)) = seg.first() {
            chart
                .draw_series(LineSeries::new(
                    [(x, lo), (x, hi)],
                    colour.mix(0.5).stroke_width(6),
                ))
                .map_err(err)?;
        }
        return Ok(());
    }
    let mut poly: Vec<(f64, f64)> = seg.iter().map(|&(x, lo, _)| (x, lo)).collect();
    poly.extend(seg.iter().rev().map(|&(x, _, hi)| (x, hi)));
    chart
        .draw_series(std::iter::once(Polygon::new(
            poly,
            colour.mix(0.2).filled(),
        )))
        .map_err(err)?;
    Ok(())
}

fn series_panels<DB, XR>(
    top: &DrawingArea<DB, Shift>,
    bottom: &DrawingArea<DB, Shift>,
    fig: &SeriesFigure<'_>,
    xs: &[f64],
    x_range: impl Fn() -> XR,
    x_fmt: &dyn Fn(&f64) -> String,
) -> Result<(), String>
where
    DB: DrawingBackend,
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    // Shares.
    let mut chart = ChartBuilder::on(top)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .caption("share of runs (95% Wilson interval shaded)", font(20))
        .build_cartesian_2d(x_range(), 0.0..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(fig.key)
        .y_desc("share")
        .x_labels(8)
        .x_label_formatter(x_fmt)
        .y_label_formatter(&|v| format!("{:.0}%", 100.0 * v))
        .label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    for seg in segments(
        xs,
        fig.success.iter().map(|s| s.map(|(_, lo, hi)| (lo, hi))),
    ) {
        band(&mut chart, &seg, BLUE)?;
    }
    let conv: Vec<(f64, f64)> = xs
        .iter()
        .zip(fig.success)
        .filter_map(|(x, s)| s.map(|(p, _, _)| (*x, p)))
        .collect();
    chart
        .draw_series(LineSeries::new(conv.clone(), BLUE.stroke_width(3)))
        .map_err(err)?
        .label("converged")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BLUE.stroke_width(3)));
    chart
        .draw_series(conv.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))
        .map_err(err)?;
    let div: Vec<(f64, f64)> = xs
        .iter()
        .zip(fig.diverged)
        .filter_map(|(x, d)| d.map(|d| (*x, d)))
        .collect();
    chart
        .draw_series(DashedLineSeries::new(
            div.clone(),
            8,
            5,
            RED.stroke_width(2),
        ))
        .map_err(err)?
        .label("diverged")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], RED.stroke_width(2)));
    chart
        .draw_series(div.iter().map(|&p| TriangleMarker::new(p, 5, RED.filled())))
        .map_err(err)?;
    let mark_colours = [GREEN, ORANGE, GREY];
    for (k, m) in fig.marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, 1.0)],
                4,
                4,
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(m.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;

    // Convergence time.
    let hi = fig
        .time
        .iter()
        .filter_map(|q| q[2].or(q[1]))
        .fold(0.0f64, f64::max);
    let y_max = if hi > 0.0 { hi * 1.08 } else { 1.0 };
    let mut chart = ChartBuilder::on(bottom)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .caption(
            "convergence time of the runs that converged: median, 5–95% shaded",
            font(20),
        )
        .build_cartesian_2d(x_range(), 0.0..y_max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(fig.key)
        .y_desc("convergence time (s)")
        .x_labels(8)
        .x_label_formatter(x_fmt)
        .label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    for seg in segments(xs, fig.time.iter().map(|q| q[0].zip(q[2]))) {
        band(&mut chart, &seg, ORANGE)?;
    }
    let med: Vec<(f64, f64)> = xs
        .iter()
        .zip(fig.time)
        .filter_map(|(x, q)| q[1].map(|m| (*x, m)))
        .collect();
    chart
        .draw_series(LineSeries::new(med.clone(), ORANGE.stroke_width(3)))
        .map_err(err)?;
    chart
        .draw_series(med.iter().map(|&p| Circle::new(p, 4, ORANGE.filled())))
        .map_err(err)?;
    for (k, m) in fig.marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, y_max)],
                4,
                4,
                c.stroke_width(2),
            ))
            .map_err(err)?;
    }
    if med.is_empty() {
        bottom
            .draw(&Text::new(
                "no run converged at any point",
                (
                    bottom.dim_in_pixel().0 as i32 / 2 - 120,
                    bottom.dim_in_pixel().1 as i32 / 2,
                ),
                font(18).color(&GREY),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// An SVG document of `size` with a title, drawn by `draw` below it.
fn svg_document(
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<String, String> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, font(24)).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The legend of a panel's labelled series.
fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .label_font(font(15))
        .position(position)
        .draw()
        .map_err(err)
}

/// The one-key figure as SVG.
pub fn series_svg(fig: &SeriesFigure<'_>) -> Result<String, String> {
    let (_, h) = SERIES_SIZE;
    svg_document(SERIES_SIZE, fig.title, |root| {
        let (top, bottom) = root.split_vertically((h - 40) / 2);
        let n = fig.labels.len();
        match fig.x {
            Some(x) if fig.log_x && x.iter().all(|v| *v > 0.0) => {
                let lo = x.iter().cloned().fold(f64::INFINITY, f64::min) / 1.15;
                let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max) * 1.15;
                series_panels(&top, &bottom, fig, x, || (lo..hi).log_scale(), &|v| {
                    nice(*v)
                })
            }
            Some(x) => {
                let lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let pad = if hi > lo { 0.04 * (hi - lo) } else { 1.0 };
                series_panels(&top, &bottom, fig, x, || (lo - pad)..(hi + pad), &|v| {
                    nice(*v)
                })
            }
            None => {
                let xs: Vec<f64> = (0..n).map(|k| k as f64).collect();
                let labels = fig.labels;
                let fmt = move |v: &f64| {
                    let k = v.round();
                    if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() {
                        labels[k as usize].clone()
                    } else {
                        String::new()
                    }
                };
                series_panels(&top, &bottom, fig, &xs, || -0.5..(n as f64 - 0.5), &fmt)
            }
        }
    })
}

/// A colour of the viridis map for `t` in `[0, 1]` (five stops, linear
/// between them).
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let k = (t.floor() as usize).min(3);
    let f = t - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn heatmap_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &HeatmapFigure<'_>,
    caption: &str,
    cells: &[Vec<Option<f64>>],
    scale: (f64, f64),
    text: &dyn Fn(f64) -> String,
) -> Result<(), String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (nx, ny) = (fig.x_labels.len(), fig.y_labels.len());
    // Cell (i, j) is the unit square centred on (i, j); the value labels
    // are drawn by hand at the centres (plotters chooses its own ticks).
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .caption(caption, font(19))
        .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .x_desc(fig.x_key)
        .y_desc(fig.y_key)
        .axis_desc_style(font(16))
        .draw()
        .map_err(err)?;
    let (lo, hi) = scale;
    let span = if hi > lo { hi - lo } else { 1.0 };
    for (j, row) in cells.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            let colour = match v {
                Some(v) => viridis((v - lo) / span),
                None => RGBColor(225, 225, 225),
            };
            let (x, y) = (i as f64, j as f64);
            chart
                .draw_series([
                    Rectangle::new([(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)], colour.filled()),
                    Rectangle::new(
                        [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                        WHITE.stroke_width(1),
                    ),
                ])
                .map_err(err)?;
            if nx <= 16 && ny <= 16 {
                let label = v.map(text).unwrap_or_else(|| "–".into());
                let light = v.is_some_and(|v| (v - lo) / span < 0.55);
                let style = font(13)
                    .color(if light { &WHITE } else { &BLACK })
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart
                    .draw_series(std::iter::once(Text::new(label, (x, y), style)))
                    .map_err(err)?;
            }
        }
    }
    // Tick labels: every value when they fit, else every k-th.
    let every = |n: usize, room: usize| n.div_ceil(room.max(1)).max(1);
    let (kx, ky) = (every(nx, 12), every(ny, 20));
    // backend_coord is in the whole image's pixels, area.draw in the
    // panel's.
    let (bx, by) = area.get_base_pixel();
    let below = font(14).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, l) in fig.x_labels.iter().enumerate().step_by(kx) {
        let (px, py) = chart.backend_coord(&(i as f64, -0.5));
        area.draw(&Text::new(l.clone(), (px - bx, py - by + 6), below.clone()))
            .map_err(err)?;
    }
    let left = font(14).pos(Pos::new(HPos::Right, VPos::Center));
    for (j, l) in fig.y_labels.iter().enumerate().step_by(ky) {
        let (px, py) = chart.backend_coord(&(-0.5, j as f64));
        area.draw(&Text::new(l.clone(), (px - bx - 6, py - by), left.clone()))
            .map_err(err)?;
    }
    Ok(())
}

/// The two-key figure as SVG.
pub fn heatmap_svg(fig: &HeatmapFigure<'_>) -> Result<String, String> {
    let (w, _) = HEATMAP_SIZE;
    svg_document(HEATMAP_SIZE, fig.title, |root| {
        let (left, right) = root.split_horizontally(w / 2);
        heatmap_panel(
            &left,
            fig,
            "converged share (viridis: 0% dark, 100% yellow)",
            fig.success,
            (0.0, 1.0),
            &|v| format!("{:.0}%", 100.0 * v),
        )?;
        let times: Vec<f64> = fig
            .median_time
            .iter()
            .flatten()
            .flatten()
            .cloned()
            .collect();
        let lo = times.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = times.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let scale = if times.is_empty() {
            (0.0, 1.0)
        } else {
            (lo, hi)
        };
        heatmap_panel(
            &right,
            fig,
            &format!(
                "median convergence time (s){}",
                if times.is_empty() {
                    ": no run converged".to_string()
                } else {
                    format!(", {} (dark) to {} (yellow)", nice(lo), nice(hi))
                }
            ),
            fig.median_time,
            scale,
            &|v| nice(v),
        )
    })
}

fn histogram_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    desc: &str,
    values: &[f64],
    marks: &[Mark],
    colour: RGBColor,
) -> Result<(), String> {
    let n = values.len();
    let (mut lo, mut hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    for m in marks {
        lo = lo.min(m.x);
        hi = hi.max(m.x);
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 50);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    for &v in values {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().cloned().max().unwrap_or(0).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .caption(caption, font(19))
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(desc)
        .y_desc("runs")
        .x_label_formatter(&|v| nice(*v))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x0 = lo + k as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width, c as f64)],
                colour.mix(0.75).filled(),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x0 = lo + k as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], WHITE.stroke_width(1))
        }))
        .map_err(err)?;
    let mark_colours = [RED, ORANGE, GREEN, GREY];
    for (k, m) in marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, top)],
                4,
                4,
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(m.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2)));
    }
    if !marks.is_empty() {
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// The seeds-only figure as SVG.
pub fn histogram_svg(fig: &HistogramFigure<'_>) -> Result<String, String> {
    let (_, h) = HISTOGRAM_SIZE;
    svg_document(HISTOGRAM_SIZE, fig.title, |root| {
        let (top, bottom) = root.split_vertically((h - 40) / 2);
        histogram_panel(
            &top,
            &format!(
                "convergence time, {} run(s) that converged",
                fig.convergence_time.len()
            ),
            "convergence time (s)",
            fig.convergence_time,
            &[],
            BLUE,
        )?;
        histogram_panel(
            &bottom,
            &format!(
                "closest approach between two agents, {} run(s)",
                fig.closest_approach.len()
            ),
            "smallest distance between two agents over the recorded states",
            fig.closest_approach,
            fig.closest_marks,
            ORANGE,
        )
    })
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

fn write_both(dir: &Path, stem: &str, svg: &str) -> Result<Vec<PathBuf>, OutputError> {
    let io = |p: &Path, m: String| OutputError::Io {
        path: p.to_path_buf(),
        message: m,
    };
    let png_path = dir.join(format!("{stem}.png"));
    let png = raster::svg_to_png(svg)
        .map_err(|m| io(&png_path, format!("cannot rasterise the figure: {m}")))?;
    std::fs::write(&png_path, png).map_err(|e| io(&png_path, e.to_string()))?;
    let svg_path = dir.join(format!("{stem}.svg"));
    std::fs::write(&svg_path, svg).map_err(|e| io(&svg_path, e.to_string()))?;
    Ok(vec![png_path, svg_path])
}

/// Draws the figures of a sweep into `dir` (see the module's doc); returns
/// the paths written, PNG first. Three or more varied keys: none.
pub fn write_figures(
    plan: &Plan,
    rows: &[RunRow],
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let def = &plan.definition;
    let name = def.name().unwrap_or("sweep");
    let stats = point_stats(plan, rows);
    let fail = |stem: &str, m: String| OutputError::Io {
        path: dir.join(format!("{stem}.svg")),
        message: format!("cannot draw the figure: {m}"),
    };
    match def.vary.as_slice() {
        [] => {
            let times: Vec<f64> = rows.iter().filter_map(|r| r.convergence_time).collect();
            let closest: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.min_pair_distance)
                .filter(|d| d.is_finite())
                .collect();
            let r_min = plan.points[0].r_min();
            let marks: Vec<Mark> = [0.01, 0.05, 0.1]
                .iter()
                .map(|f| Mark {
                    label: format!("{:.0}% of R_min = {}", 100.0 * f, nice(f * r_min)),
                    x: f * r_min,
                })
                .collect();
            let title = format!("{name}: {} runs", rows.len());
            let svg = histogram_svg(&HistogramFigure {
                title: &title,
                convergence_time: &times,
                closest_approach: &closest,
                closest_marks: &marks,
            })
            .map_err(|m| fail("histograms", m))?;
            write_both(dir, "histograms", &svg)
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
            let svg = series_svg(&SeriesFigure {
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
            })
            .map_err(|m| fail("success", m))?;
            write_both(dir, "success", &svg)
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
            let svg = heatmap_svg(&HeatmapFigure {
                title: &title,
                y_key: &a.key,
                y_labels: &y_labels,
                x_key: &b.key,
                x_labels: &x_labels,
                success: &success,
                median_time: &median,
            })
            .map_err(|m| fail("heatmaps", m))?;
            write_both(dir, "heatmaps", &svg)
        }
        _ => Ok(Vec::new()),
    }
}
