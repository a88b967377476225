//! The figures of a sweep (`formctl sweep`, `formctl-io`'s `sweep` module),
//! from plain data:
//!
//! * [`SeriesFigure`], one varied key (`success`): the converged share (95%
//!   Wilson band) and the diverged share against the key, the convergence
//!   time (median, 5–95% band) below, bounds marked ([`Mark`]), a
//!   logarithmic axis when asked;
//! * [`HeatmapFigure`], two varied keys (`heatmaps`): the converged share
//!   and the median convergence time over the grid;
//! * [`HistogramFigure`], seeds only (`histograms`): the convergence time and
//!   the closest approach, with marks.
//!
//! Drawn once as SVG through plotters (oversampled like the run figures)
//! and rasterised by [`crate::raster`], so the PNG shows the SVG's picture.

use crate::plot::common::drawing;
use crate::plot::{Figure, PlotError, SVG_OVERSAMPLING, SvgDraw, render_svg_with};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

/// The figure name in errors.
const FIGURE: &str = "sweep";

/// `n` pixels of the final image on the oversampled drawing surface.
fn px(n: u32) -> u32 {
    n * SVG_OVERSAMPLING
}

fn pxi(n: i32) -> i32 {
    n * SVG_OVERSAMPLING as i32
}

/// The embedded sans-serif at `size` pixels of the final image, black.
fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", f64::from(px(size))).into_font()).color(&BLACK)
}

/// A figure of `size` pixels with a title, drawn by `draw` below it.
fn document(
    name: &'static str,
    size: (u32, u32),
    title: &str,
    draw: &SvgDraw<'_>,
) -> Result<Figure, PlotError> {
    let svg = render_svg_with(name, size, &|root| {
        root.fill(&WHITE).map_err(|e| drawing(FIGURE, e))?;
        let area = root
            .titled(title, font(24))
            .map_err(|e| drawing(FIGURE, e))?;
        draw(&area)
    })?;
    Ok(Figure {
        name,
        svg,
        width: size.0,
        height: size.1,
    })
}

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

/// A number for an axis or a label: up to four decimals without trailing
/// zeros between 1e-3 and 1e5, else two-digit scientific notation.
pub fn nice(v: f64) -> String {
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
) -> Result<(), PlotError> {
    if seg.len() < 2 {
        if let Some(&(x, lo, hi)) = seg.first() {
            chart
                .draw_series(LineSeries::new(
                    [(x, lo), (x, hi)],
                    colour.mix(0.5).stroke_width(px(6)),
                ))
                .map_err(|e| drawing(FIGURE, e))?;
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
        .map_err(|e| drawing(FIGURE, e))?;
    Ok(())
}

fn series_panels<DB, XR>(
    top: &DrawingArea<DB, Shift>,
    bottom: &DrawingArea<DB, Shift>,
    fig: &SeriesFigure<'_>,
    xs: &[f64],
    x_range: impl Fn() -> XR,
    x_fmt: &dyn Fn(&f64) -> String,
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    // Shares.
    let mut chart = ChartBuilder::on(top)
        .margin(px(12))
        .x_label_area_size(px(45))
        .y_label_area_size(px(70))
        .caption("share of runs (95% Wilson interval shaded)", font(20))
        .build_cartesian_2d(x_range(), 0.0..1.0)
        .map_err(|e| drawing(FIGURE, e))?;
    style_mesh(&mut chart.configure_mesh())
        .x_desc(fig.key)
        .y_desc("share")
        .x_labels(8)
        .x_label_formatter(x_fmt)
        .y_label_formatter(&|v| format!("{:.0}%", 100.0 * v))
        .draw()
        .map_err(|e| drawing(FIGURE, e))?;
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
        .draw_series(LineSeries::new(conv.clone(), BLUE.stroke_width(px(3))))
        .map_err(|e| drawing(FIGURE, e))?
        .label("converged")
        .legend(|(x, y)| PathElement::new([(x, y), (x + pxi(24), y)], BLUE.stroke_width(px(3))));
    chart
        .draw_series(conv.iter().map(|&p| Circle::new(p, px(4), BLUE.filled())))
        .map_err(|e| drawing(FIGURE, e))?;
    let div: Vec<(f64, f64)> = xs
        .iter()
        .zip(fig.diverged)
        .filter_map(|(x, d)| d.map(|d| (*x, d)))
        .collect();
    chart
        .draw_series(DashedLineSeries::new(
            div.clone(),
            px(8),
            px(5),
            RED.stroke_width(px(2)),
        ))
        .map_err(|e| drawing(FIGURE, e))?
        .label("diverged")
        .legend(|(x, y)| PathElement::new([(x, y), (x + pxi(24), y)], RED.stroke_width(px(2))));
    chart
        .draw_series(
            div.iter()
                .map(|&p| TriangleMarker::new(p, px(5), RED.filled())),
        )
        .map_err(|e| drawing(FIGURE, e))?;
    let mark_colours = [GREEN, ORANGE, GREY];
    for (k, m) in fig.marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, 1.0)],
                px(4),
                px(4),
                c.stroke_width(px(2)),
            ))
            .map_err(|e| drawing(FIGURE, e))?
            .label(m.label.clone())
            .legend(move |(x, y)| {
                PathElement::new([(x, y), (x + pxi(24), y)], c.stroke_width(px(2)))
            });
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
        .margin(px(12))
        .x_label_area_size(px(45))
        .y_label_area_size(px(70))
        .caption(
            "convergence time of the runs that converged: median, 5–95% shaded",
            font(20),
        )
        .build_cartesian_2d(x_range(), 0.0..y_max)
        .map_err(|e| drawing(FIGURE, e))?;
    style_mesh(&mut chart.configure_mesh())
        .x_desc(fig.key)
        .y_desc("convergence time (s)")
        .x_labels(8)
        .x_label_formatter(x_fmt)
        .draw()
        .map_err(|e| drawing(FIGURE, e))?;
    for seg in segments(xs, fig.time.iter().map(|q| q[0].zip(q[2]))) {
        band(&mut chart, &seg, ORANGE)?;
    }
    let med: Vec<(f64, f64)> = xs
        .iter()
        .zip(fig.time)
        .filter_map(|(x, q)| q[1].map(|m| (*x, m)))
        .collect();
    chart
        .draw_series(LineSeries::new(med.clone(), ORANGE.stroke_width(px(3))))
        .map_err(|e| drawing(FIGURE, e))?;
    chart
        .draw_series(med.iter().map(|&p| Circle::new(p, px(4), ORANGE.filled())))
        .map_err(|e| drawing(FIGURE, e))?;
    for (k, m) in fig.marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, y_max)],
                px(4),
                px(4),
                c.stroke_width(px(2)),
            ))
            .map_err(|e| drawing(FIGURE, e))?;
    }
    if med.is_empty() {
        bottom
            .draw(&Text::new(
                "no run converged at any point",
                (
                    bottom.dim_in_pixel().0 as i32 / 2 - pxi(120),
                    bottom.dim_in_pixel().1 as i32 / 2,
                ),
                font(18).color(&GREY),
            ))
            .map_err(|e| drawing(FIGURE, e))?;
    }
    Ok(())
}

/// The axes and grid every chart panel shares.
fn style_mesh<'m, 'a, 'b, X, Y, DB>(
    mesh: &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged,
    Y: Ranged,
    DB: DrawingBackend,
{
    mesh.label_style(font(15))
        .axis_desc_style(font(17))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225).stroke_width(px(1)))
        .axis_style(RGBColor(80, 80, 80).stroke_width(px(1)))
        .set_all_tick_mark_size(px(4))
}

/// The legend of a panel's labelled series.
fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(GREY.stroke_width(px(1)))
        .label_font(font(15))
        .legend_area_size(px(32))
        .margin(px(10))
        .position(position)
        .draw()
        .map_err(|e| drawing(FIGURE, e))
}

/// The one-key figure (`success`).
pub fn render_series(fig: &SeriesFigure<'_>) -> Result<Figure, PlotError> {
    let n = fig.labels.len();
    let invalid = |message: String| PlotError::InvalidInput {
        figure: "success",
        message,
    };
    if n == 0 {
        return Err(invalid("no values of the key".into()));
    }
    for (what, len) in [
        ("success", fig.success.len()),
        ("diverged", fig.diverged.len()),
        ("time", fig.time.len()),
        ("x", fig.x.map_or(n, <[f64]>::len)),
    ] {
        if len != n {
            return Err(invalid(format!("{what} has {len} entries for {n} values")));
        }
    }
    if fig.x.is_some_and(|x| x.iter().any(|v| !v.is_finite())) {
        return Err(invalid("a value of the key is not finite".into()));
    }
    document("success", SERIES_SIZE, fig.title, &|root| {
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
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
) -> Result<(), PlotError> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (nx, ny) = (fig.x_labels.len(), fig.y_labels.len());
    // Cell (i, j) is the unit square centred on (i, j); the value labels
    // are drawn by hand at the centres (plotters chooses its own ticks).
    let mut chart = ChartBuilder::on(area)
        .margin(px(12))
        .x_label_area_size(px(55))
        .y_label_area_size(px(90))
        .caption(caption, font(19))
        .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
        .map_err(|e| drawing(FIGURE, e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(RGBColor(80, 80, 80).stroke_width(px(1)))
        .x_labels(0)
        .y_labels(0)
        .x_desc(fig.x_key)
        .y_desc(fig.y_key)
        .axis_desc_style(font(16))
        .draw()
        .map_err(|e| drawing(FIGURE, e))?;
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
                        WHITE.stroke_width(px(1)),
                    ),
                ])
                .map_err(|e| drawing(FIGURE, e))?;
            if nx <= 16 && ny <= 16 {
                let label = v.map(text).unwrap_or_else(|| "–".into());
                let light = v.is_some_and(|v| (v - lo) / span < 0.55);
                let style = font(13)
                    .color(if light { &WHITE } else { &BLACK })
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart
                    .draw_series(std::iter::once(Text::new(label, (x, y), style)))
                    .map_err(|e| drawing(FIGURE, e))?;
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
        area.draw(&Text::new(
            l.clone(),
            (px - bx, py - by + pxi(6)),
            below.clone(),
        ))
        .map_err(|e| drawing(FIGURE, e))?;
    }
    let left = font(14).pos(Pos::new(HPos::Right, VPos::Center));
    for (j, l) in fig.y_labels.iter().enumerate().step_by(ky) {
        let (px, py) = chart.backend_coord(&(-0.5, j as f64));
        area.draw(&Text::new(
            l.clone(),
            (px - bx - pxi(6), py - by),
            left.clone(),
        ))
        .map_err(|e| drawing(FIGURE, e))?;
    }
    Ok(())
}

/// The two-key figure (`heatmaps`).
pub fn render_heatmaps(fig: &HeatmapFigure<'_>) -> Result<Figure, PlotError> {
    let (nx, ny) = (fig.x_labels.len(), fig.y_labels.len());
    for (what, cells) in [("success", fig.success), ("median_time", fig.median_time)] {
        if nx == 0 || ny == 0 || cells.len() != ny || cells.iter().any(|r| r.len() != nx) {
            return Err(PlotError::InvalidInput {
                figure: "heatmaps",
                message: format!("{what} is not {ny} rows of {nx} cells (rows: the first key)"),
            });
        }
    }
    document("heatmaps", HEATMAP_SIZE, fig.title, &|root| {
        let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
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
) -> Result<(), PlotError> {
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
        .margin(px(12))
        .x_label_area_size(px(45))
        .y_label_area_size(px(70))
        .caption(caption, font(19))
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|e| drawing(FIGURE, e))?;
    style_mesh(&mut chart.configure_mesh())
        .x_desc(desc)
        .y_desc("runs")
        .x_label_formatter(&|v| nice(*v))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(|e| drawing(FIGURE, e))?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x0 = lo + k as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width, c as f64)],
                colour.mix(0.75).filled(),
            )
        }))
        .map_err(|e| drawing(FIGURE, e))?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let x0 = lo + k as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width, c as f64)],
                WHITE.stroke_width(px(1)),
            )
        }))
        .map_err(|e| drawing(FIGURE, e))?;
    let mark_colours = [RED, ORANGE, GREEN, GREY];
    for (k, m) in marks.iter().enumerate() {
        let c = mark_colours[k % mark_colours.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, 0.0), (m.x, top)],
                px(4),
                px(4),
                c.stroke_width(px(2)),
            ))
            .map_err(|e| drawing(FIGURE, e))?
            .label(m.label.clone())
            .legend(move |(x, y)| {
                PathElement::new([(x, y), (x + pxi(24), y)], c.stroke_width(px(2)))
            });
    }
    if !marks.is_empty() {
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// The seeds-only figure (`histograms`).
pub fn render_histograms(fig: &HistogramFigure<'_>) -> Result<Figure, PlotError> {
    document("histograms", HISTOGRAM_SIZE, fig.title, &|root| {
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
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
