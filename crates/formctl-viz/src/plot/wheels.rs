//! Unicycles' actuators over time: wheel speeds (or `v` and `omega`
//! without wheels), one stacked panel each, the limits as dashed lines.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{draw_frame, nice_step, time_panel};
use super::common::{
    LegendEntry, MAX_DRAWN_POINTS, PixelRect, Swatch, colour, dash_pattern, decimate_series,
    draw_legend, drawing, font, padded, sample_pixels, scaled, titled,
};
use super::{PlotError, WheelSpeedFigure};

pub(super) const FIGURE: &str = "wheel_speeds";

/// Draws the figure on `root` (the whole image).
pub(super) fn draw<DB: DrawingBackend>(
    fig: &WheelSpeedFigure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    if fig.t.is_empty() || fig.panels.is_empty() {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no time or no panel".into(),
        });
    }
    for p in fig.panels {
        for (label, v) in &p.series {
            if v.len() != fig.t.len() {
                return Err(PlotError::InvalidInput {
                    figure: FIGURE,
                    message: format!(
                        "series \"{label}\" has {} values but t has {}",
                        v.len(),
                        fig.t.len()
                    ),
                });
            }
        }
    }
    let t0 = fig.t.iter().copied().fold(f64::INFINITY, f64::min);
    let t1 = fig.t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (t0, t1) = if t1 > t0 {
        (t0, t1)
    } else {
        padded(t0, t1, 0.0)
    };
    let (w, h) = root.dim_in_pixel();
    let s = (f64::from(w) / 1000.0).min(f64::from(h) / 1100.0).max(0.4);
    let area = PixelRect::of(&titled(root, FIGURE, fig.title, scaled(26.0, s))?);
    let count = fig.panels.len() as i32;
    let x_axis_h = (62.0 * s) as i32;
    let ph = (area.height() - x_axis_h) / count;
    let caption_style = font(scaled(19.0, s));
    let (_, caption_h) = root
        .estimate_text_size("Ag", &caption_style)
        .map_err(|e| drawing(FIGURE, e))?;
    let t_step = nice_step(t1 - t0, 10);
    let many = fig.panels.iter().any(|p| p.series.len() > 10);
    let width = scaled(if many { 1.0 } else { 1.8 }, s);
    for (k, panel) in fig.panels.iter().enumerate() {
        let last = k + 1 == fig.panels.len();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (_, v) in &panel.series {
            for &y in v.iter().filter(|y| y.is_finite()) {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        for &l in panel.limits.iter().filter(|l| l.is_finite()) {
            lo = lo.min(l);
            hi = hi.max(l);
        }
        if lo > hi {
            (lo, hi) = (-1.0, 1.0);
        }
        let (y0, y1) = padded(lo.min(0.0), hi.max(0.0), 0.07);
        let (plot, map, paint) = time_panel(
            root,
            FIGURE,
            s,
            area,
            (k, ph, last),
            (&panel.caption, &caption_style, caption_h),
            ((t0, t1), t_step),
            (y0, y1),
        )?;
        let mut occupied = Vec::new();
        let mut legend = Vec::new();
        for (c, (label, v)) in panel.series.iter().enumerate() {
            for run in decimate_series(fig.t, v, MAX_DRAWN_POINTS) {
                let px = map.map_all(&run);
                paint.polyline(&px, colour(c), width, None)?;
                sample_pixels(&px, 6.0, &mut occupied);
            }
            if panel.series.len() <= 10 {
                legend.push(LegendEntry::new(
                    label.clone(),
                    Swatch::Line {
                        colour: colour(c),
                        width,
                        dashed: false,
                    },
                ));
            }
        }
        let limit_w = scaled(2.0, s);
        for &l in panel.limits.iter().filter(|l| l.is_finite()) {
            let line = [map.map((t0, l)), map.map((t1, l))];
            paint.polyline(&line, BLACK, limit_w, Some(dash_pattern(limit_w)))?;
        }
        if panel.limits.iter().any(|l| l.is_finite()) {
            legend.push(LegendEntry::new(
                "limit",
                Swatch::Line {
                    colour: BLACK,
                    width: limit_w,
                    dashed: true,
                },
            ));
        }
        draw_frame(&paint, plot)?;
        draw_legend(&paint, plot, &legend, &occupied, scaled(16.0, s))?;
    }
    Ok(())
}
