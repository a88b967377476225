//! Fig. 2(b)/(d): radial errors, spacing errors and pairwise distances,
//! three stacked panels sharing the time axis.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes::{draw_frame, nice_step, time_panel};
use super::common::{
    GREY, LegendEntry, MAX_DRAWN_POINTS, PixelRect, Swatch, colour, dash_pattern, decimate_series,
    draw_legend, drawing, font, padded, sample_pixels, scaled, titled,
};
use super::{ErrorFigure, PlotError};

pub(super) const FIGURE: &str = "errors";

/// Series are listed in a panel's legend only up to this many.
const MAX_LEGEND_SERIES: usize = 10;

/// One curve of a panel, ready to draw.
struct Curve {
    runs: Vec<Vec<(f64, f64)>>,
    colour: RGBColor,
    width: f64,
}

/// One panel, ready to draw.
struct Panel {
    caption: String,
    curves: Vec<Curve>,
    legend: Vec<LegendEntry>,
    /// Finite y extent of the data, if any.
    extent: Option<(f64, f64)>,
}

fn check_lengths(
    fig: &ErrorFigure,
    what: &str,
    series: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    for (label, v) in series {
        if v.len() != fig.t.len() {
            return Err(PlotError::InvalidInput {
                figure: FIGURE,
                message: format!(
                    "{what} series \"{label}\" has {} values but t has {}",
                    v.len(),
                    fig.t.len()
                ),
            });
        }
    }
    Ok(())
}

/// Finite y extent of `v` over the samples whose time is finite.
fn extent(t: &[f64], v: &[f64], acc: &mut Option<(f64, f64)>) {
    for (&ti, &yi) in t.iter().zip(v) {
        if ti.is_finite() && yi.is_finite() {
            *acc = Some(match *acc {
                Some((lo, hi)) => (lo.min(yi), hi.max(yi)),
                None => (yi, yi),
            });
        }
    }
}

/// A panel with one coloured curve per series, listed in the legend if there
/// are at most [`MAX_LEGEND_SERIES`].
fn series_panel(caption: &str, t: &[f64], series: &[(String, Vec<f64>)], s: f64) -> Panel {
    let many = series.len() > MAX_LEGEND_SERIES;
    let width = scaled(if many { 1.0 } else { 2.0 }, s);
    let mut panel = Panel {
        caption: caption.to_string(),
        curves: Vec::new(),
        legend: Vec::new(),
        extent: None,
    };
    for (k, (label, v)) in series.iter().enumerate() {
        extent(t, v, &mut panel.extent);
        panel.curves.push(Curve {
            runs: decimate_series(t, v, MAX_DRAWN_POINTS),
            colour: colour(k),
            width,
        });
        if !many {
            panel.legend.push(LegendEntry::new(
                label.clone(),
                Swatch::Line {
                    colour: colour(k),
                    width,
                    dashed: false,
                },
            ));
        }
    }
    panel
}

/// The pairwise-distance panel: every pair thin, the minimum bold black, its
/// smallest value quoted in the caption.
fn distance_panel(fig: &ErrorFigure, s: f64) -> Panel {
    let mut panel = series_panel("pairwise distance |pᵢ − pⱼ|", fig.t, fig.pairs, s);
    // Every pair thin, so that the minimum stands out.
    let many = fig.pairs.len() > MAX_LEGEND_SERIES;
    let thin = scaled(if many { 1.0 } else { 1.5 }, s);
    for c in panel.curves.iter_mut() {
        c.width = thin;
    }
    for e in panel.legend.iter_mut() {
        if let Swatch::Line { width, .. } = &mut e.swatch {
            *width = thin;
        }
    }
    let computed: Vec<f64>;
    let min: &[f64] = if fig.min_pair.is_empty() && !fig.pairs.is_empty() {
        computed = (0..fig.t.len())
            .map(|k| {
                fig.pairs
                    .iter()
                    .map(|(_, v)| v[k])
                    .filter(|d| d.is_finite())
                    .fold(f64::NAN, f64::min)
            })
            .collect();
        &computed
    } else {
        fig.min_pair
    };
    if min.is_empty() {
        return panel;
    }
    extent(fig.t, min, &mut panel.extent);
    let bold = scaled(3.0, s);
    panel.curves.push(Curve {
        runs: decimate_series(fig.t, min, MAX_DRAWN_POINTS),
        colour: BLACK,
        width: bold,
    });
    panel.legend.push(LegendEntry::new(
        "minimum",
        Swatch::Line {
            colour: BLACK,
            width: bold,
            dashed: false,
        },
    ));
    let smallest = fig
        .t
        .iter()
        .zip(min)
        .filter(|(t, d)| t.is_finite() && d.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1));
    if let Some((t, d)) = smallest {
        panel.caption = format!(
            "{}\u{2003}(minimum {} at t = {} s)",
            panel.caption,
            sig(*d),
            sig(*t)
        );
    }
    panel
}

/// `v` with 3 significant digits, plain notation unless very large or small.
fn sig(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = if a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).max(0) as usize
    };
    format!("{v:.decimals$}")
}

/// Draws the figure on `root` (the whole image).
pub(super) fn draw<DB: DrawingBackend>(
    fig: &ErrorFigure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    if fig.t.is_empty() {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "the time vector t is empty".into(),
        });
    }
    if fig.radial.is_empty()
        && fig.spacing.is_empty()
        && fig.pairs.is_empty()
        && fig.min_pair.is_empty()
    {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no series".into(),
        });
    }
    check_lengths(fig, "radial", fig.radial)?;
    check_lengths(fig, "spacing", fig.spacing)?;
    check_lengths(fig, "pairwise-distance", fig.pairs)?;
    if !fig.min_pair.is_empty() && fig.min_pair.len() != fig.t.len() {
        return Err(PlotError::InvalidInput {
            figure: FIGURE,
            message: format!(
                "min_pair has {} values but t has {}",
                fig.min_pair.len(),
                fig.t.len()
            ),
        });
    }
    let (t0, t1) = fig
        .t
        .iter()
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
    if t0 > t1 {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no finite time".into(),
        });
    }
    let (t0, t1) = if t1 > t0 {
        (t0, t1)
    } else {
        padded(t0, t1, 0.0)
    };

    let (w, h) = root.dim_in_pixel();
    let s = (f64::from(w) / 1000.0).min(f64::from(h) / 1100.0).max(0.4);
    let panels = [
        series_panel("radial error ρᵢ − Rᵢ", fig.t, fig.radial, s),
        series_panel("spacing error α̂ᵢⱼ − dᵢⱼ (rad)", fig.t, fig.spacing, s),
        distance_panel(fig, s),
    ];
    if panels.iter().all(|p| p.extent.is_none()) {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no finite data point".into(),
        });
    }

    let area = PixelRect::of(&titled(root, FIGURE, fig.title, scaled(26.0, s))?);
    let x_axis_h = (62.0 * s) as i32;
    let ph = (area.height() - x_axis_h) / 3;
    let caption_style = font(scaled(19.0, s));
    let (_, caption_h) = root
        .estimate_text_size("Ag", &caption_style)
        .map_err(|e| drawing(FIGURE, e))?;
    let t_step = nice_step(t1 - t0, 10);

    for (k, panel) in panels.iter().enumerate() {
        let last = k + 1 == panels.len();
        let (lo, hi) = panel.extent.unwrap_or((-1.0, 1.0));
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

        if panel.extent.is_some() {
            let zero = [map.map((t0, 0.0)), map.map((t1, 0.0))];
            paint.polyline(&zero, GREY, scaled(1.0, s), Some(dash_pattern(1.5 * s)))?;
        } else {
            paint.text(
                "(no data)",
                ((plot.x0 + plot.x1) / 2, (plot.y0 + plot.y1) / 2),
                &font(scaled(18.0, s)).color(&GREY),
                (HPos::Center, VPos::Center),
            )?;
        }
        let mut occupied = Vec::new();
        for c in &panel.curves {
            for run in &c.runs {
                let px = map.map_all(run);
                paint.polyline(&px, c.colour, c.width, None)?;
                sample_pixels(&px, 6.0, &mut occupied);
            }
        }
        draw_frame(&paint, plot)?;
        draw_legend(&paint, plot, &panel.legend, &occupied, scaled(16.0, s))?;
    }
    Ok(())
}
