//! Axes drawn by hand: "nice" ticks, light grid, frame, tick labels and
//! axis names, all through the [`Painter`] so raster text is laid out
//! correctly.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::PlotError;
use super::common::{Mapper, PixelRect, drawing, font};
use super::shapes::Painter;

/// Grid line colour.
const GRID: RGBColor = RGBColor(226, 226, 226);

/// A "nice" tick step (1, 2 or 5 times a power of ten) giving about
/// `n` intervals over `span`.
pub(crate) fn nice_step(span: f64, n: usize) -> f64 {
    let raw = (span / n.max(1) as f64).abs();
    if !raw.is_finite() || raw <= 0.0 {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// Tick values `k * step` inside `lo..=hi` (at most 200).
pub(crate) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if step.is_nan() || step <= 0.0 || !lo.is_finite() || !hi.is_finite() || hi < lo {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil();
    let eps = step * 1e-6;
    (0..200)
        .map(|k| (first + k as f64) * step)
        .take_while(|&v| v <= hi + eps)
        .map(|v| if v.abs() < eps { 0.0 } else { v })
        .collect()
}

/// Formats tick values of spacing `step` with a common number of decimals
/// and a typographic minus sign.
pub(crate) fn tick_label(v: f64, step: f64, max_abs: f64) -> String {
    let s = if max_abs >= 1e5 || step < 1e-4 {
        format!("{v:.1e}")
    } else {
        let e = step.log10().floor();
        let mantissa = step / 10f64.powf(e);
        let extra = usize::from((mantissa - 2.5).abs() < 1e-6);
        let decimals = (-e).max(0.0) as usize + extra;
        format!("{v:.decimals$}")
    };
    s.replace('-', "−")
}

/// What [`draw_axes`] draws.
pub(crate) struct Axes<'a> {
    /// Data window, x.
    pub x: (f64, f64),
    /// Data window, y.
    pub y: (f64, f64),
    /// Tick spacing on x.
    pub x_step: f64,
    /// Tick spacing on y.
    pub y_step: f64,
    /// Draw the x tick labels (false for stacked panels above the last).
    pub x_labels: bool,
    /// Name of the x axis, centred below the tick labels.
    pub x_name: Option<&'a str>,
    /// Name of the y axis, left of the tick labels (short: drawn horizontally).
    pub y_name: Option<&'a str>,
    /// Tick label font size.
    pub label_size: f64,
    /// Axis name font size.
    pub name_size: f64,
    /// Image scale factor (tick lengths, gaps).
    pub scale: f64,
}

/// Draws the grid (under the data, so call this first), tick marks, tick
/// labels and axis names of the plotting rectangle `plot`.
pub(crate) fn draw_axes<DB: DrawingBackend>(
    p: &Painter<'_, DB>,
    plot: PixelRect,
    map: &Mapper,
    axes: &Axes,
) -> Result<(), PlotError> {
    let (root, figure) = (p.root(), p.figure());
    let s = axes.scale;
    let tick = (6.0 * s).round().max(3.0) as i32;
    let gap = (4.0 * s).round() as i32;
    let label_style = font(axes.label_size);
    let err = |e| drawing(figure, e);
    let line = |a: (i32, i32), b: (i32, i32), c: RGBColor| {
        let f = |(x, y): (i32, i32)| (f64::from(x), f64::from(y));
        p.polyline(&[f(a), f(b)], c, p.hair(), None)
    };
    let xs = ticks(axes.x.0, axes.x.1, axes.x_step);
    let ys = ticks(axes.y.0, axes.y.1, axes.y_step);
    let x_abs = axes.x.0.abs().max(axes.x.1.abs());
    let y_abs = axes.y.0.abs().max(axes.y.1.abs());
    for &v in &xs {
        let x = map.x(v).round() as i32;
        if x > plot.x0 && x < plot.x1 {
            line((x, plot.y0), (x, plot.y1), GRID)?;
        }
        line((x, plot.y1), (x, plot.y1 + tick), BLACK)?;
        if axes.x_labels {
            p.text(
                &tick_label(v, axes.x_step, x_abs),
                (x, plot.y1 + tick + gap),
                &label_style,
                (HPos::Center, VPos::Top),
            )?;
        }
    }
    let mut label_w = 0;
    for &v in &ys {
        let y = map.y(v).round() as i32;
        if y > plot.y0 && y < plot.y1 {
            line((plot.x0, y), (plot.x1, y), GRID)?;
        }
        line((plot.x0 - tick, y), (plot.x0, y), BLACK)?;
        let text = tick_label(v, axes.y_step, y_abs);
        label_w = label_w.max(super::common::text_width(
            root,
            figure,
            &text,
            &label_style,
        )?);
        p.text(
            &text,
            (plot.x0 - tick - gap, y),
            &label_style,
            (HPos::Right, VPos::Center),
        )?;
    }
    let name_style = font(axes.name_size);
    if let Some(name) = axes.x_name {
        let (_, label_h) = root.estimate_text_size("0", &label_style).map_err(err)?;
        p.text(
            name,
            (
                (plot.x0 + plot.x1) / 2,
                plot.y1 + tick + 3 * gap + label_h as i32,
            ),
            &name_style,
            (HPos::Center, VPos::Top),
        )?;
    }
    if let Some(name) = axes.y_name {
        p.text(
            name,
            (plot.x0 - tick - 3 * gap - label_w, (plot.y0 + plot.y1) / 2),
            &name_style,
            (HPos::Right, VPos::Center),
        )?;
    }
    Ok(())
}

/// Draws the frame of `plot` (call after the data).
pub(crate) fn draw_frame<DB: DrawingBackend>(
    p: &Painter<'_, DB>,
    plot: PixelRect,
) -> Result<(), PlotError> {
    p.frame(plot, BLACK)
}

/// Where panel `k` of a figure of panels stacked against time goes, with
/// its axes drawn and its caption written above it: the panel's slot of
/// height `ph` in `area` (the last one with the time axis' labels and
/// name), the plot rectangle inside it, its mapper and a painter. The
/// errors figure and the wheel-speed figure share this frame.
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_panel<'r, DB: DrawingBackend>(
    root: &'r DrawingArea<DB, plotters::coord::Shift>,
    figure: &'static str,
    s: f64,
    area: PixelRect,
    (k, ph, last): (usize, i32, bool),
    caption: (&str, &TextStyle, u32),
    t: ((f64, f64), f64),
    y: (f64, f64),
) -> Result<(PixelRect, Mapper, Painter<'r, DB>), PlotError> {
    let ((t0, t1), t_step) = t;
    let (y0, y1) = y;
    let (text, style, caption_h) = caption;
    let top = area.y0 + k as i32 * ph;
    let plot = PixelRect {
        x0: area.x0 + (100.0 * s) as i32,
        y0: top + caption_h as i32 + (16.0 * s) as i32,
        x1: area.x1 - (28.0 * s) as i32,
        y1: top + ph - (if last { 4.0 } else { 12.0 } * s) as i32,
    };
    let map = Mapper::new(plot, (t0, t1), (y0, y1));
    let paint = Painter::new(root, figure, s);
    draw_axes(
        &paint,
        plot,
        &map,
        &Axes {
            x: (t0, t1),
            y: (y0, y1),
            x_step: t_step,
            y_step: nice_step(y1 - y0, 6),
            x_labels: last,
            x_name: last.then_some("t (s)"),
            y_name: None,
            label_size: super::common::scaled(17.0, s),
            name_size: super::common::scaled(20.0, s),
            scale: s,
        },
    )?;
    // The caption above the plot, aligned with its left edge.
    paint.text(
        text,
        (plot.x0, plot.y0 - (7.0 * s) as i32),
        style,
        (HPos::Left, VPos::Bottom),
    )?;
    Ok((plot, map, paint))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_labels() {
        assert_eq!(nice_step(10.0, 10), 1.0);
        assert_eq!(nice_step(24.0, 10), 5.0);
        assert_eq!(nice_step(0.9, 6), 0.2);
        assert_eq!(nice_step(60.0, 10), 10.0);
        assert_eq!(ticks(-0.45, 0.9, 0.25), vec![-0.25, 0.0, 0.25, 0.5, 0.75]);
        assert_eq!(tick_label(-0.25, 0.25, 1.0), "−0.25");
        assert_eq!(tick_label(5.0, 2.5, 10.0), "5.0");
        assert_eq!(tick_label(20.0, 10.0, 60.0), "20");
        assert_eq!(tick_label(0.4, 0.2, 1.0), "0.4");
    }
}
