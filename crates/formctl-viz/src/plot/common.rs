//! Pieces shared by the figures: palette, fonts, ranges, decimation,
//! markers, legends and text.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::shapes::{Painter, Px};

/// Agent colours (Tableau 10), as `(r, g, b)`; agent k+1 (index k) uses
/// entry `k % 10`, the same in every figure.
pub const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// At most this many points of one series or polyline are drawn; longer
/// data are decimated (the data themselves are not changed).
pub const MAX_DRAWN_POINTS: usize = 4000;

/// Colour of series / agent `k` (0-based).
pub(crate) fn colour(k: usize) -> RGBColor {
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Grey used for frames and auxiliary lines.
pub(crate) const GREY: RGBColor = RGBColor(110, 110, 110);

pub(crate) fn drawing(figure: &'static str, e: impl std::fmt::Display) -> PlotError {
    PlotError::Drawing {
        figure,
        message: e.to_string(),
    }
}

/// Font sizes are given as the pixel height of DejaVu Sans' ascent plus
/// descent (2384 of its 2048 units per em); plotters writes `font-size =
/// size / 1.24` into the SVG, so sizes are scaled by this factor to keep
/// that meaning.
const FONT_SCALE: f64 = 1.24 * 2048.0 / 2384.0;

/// The sans-serif (embedded DejaVu Sans) text style of the given size, black.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size * FONT_SCALE).into_font()).color(&BLACK)
}

/// A rectangle in absolute pixel coordinates, `x0 < x1`, `y0 < y1`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelRect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl PixelRect {
    pub(crate) fn of<DB: DrawingBackend, CT: CoordTranslate>(area: &DrawingArea<DB, CT>) -> Self {
        let (x, y) = area.get_pixel_range();
        Self {
            x0: x.start,
            y0: y.start,
            x1: x.end,
            y1: y.end,
        }
    }
    pub(crate) fn width(&self) -> i32 {
        self.x1 - self.x0
    }
    pub(crate) fn height(&self) -> i32 {
        self.y1 - self.y0
    }
    /// This rectangle shrunk by the given margins.
    pub(crate) fn inner(&self, left: i32, top: i32, right: i32, bottom: i32) -> Self {
        Self {
            x0: self.x0 + left,
            y0: self.y0 + top,
            x1: (self.x1 - right).max(self.x0 + left + 10),
            y1: (self.y1 - bottom).max(self.y0 + top + 10),
        }
    }
    fn contains(&self, (x, y): (i32, i32)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Running bounds of finite data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds {
    pub xmin: f64,
    pub xmax: f64,
    pub ymin: f64,
    pub ymax: f64,
}

impl Default for Bounds {
    fn default() -> Self {
        Self {
            xmin: f64::INFINITY,
            xmax: f64::NEG_INFINITY,
            ymin: f64::INFINITY,
            ymax: f64::NEG_INFINITY,
        }
    }
}

impl Bounds {
    pub(crate) fn include(&mut self, (x, y): (f64, f64)) {
        if x.is_finite() && y.is_finite() {
            self.xmin = self.xmin.min(x);
            self.xmax = self.xmax.max(x);
            self.ymin = self.ymin.min(y);
            self.ymax = self.ymax.max(y);
        }
    }
    pub(crate) fn is_empty(&self) -> bool {
        self.xmin > self.xmax || self.ymin > self.ymax
    }
}

/// `lo..hi` widened by `frac` of its span on both sides; a degenerate or
/// overflowing span becomes a unit-ish interval around its centre.
pub(crate) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if !span.is_finite() {
        let c = if lo.is_finite() { lo } else { 0.0 };
        return (c - 1.0, c + 1.0);
    }
    if span <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
        let half = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - half, hi + half);
    }
    (lo - frac * span, hi + frac * span)
}

/// A data window containing `b` (plus `frac` margin) whose x and y scales are
/// equal on a plotting area of `w` x `h` pixels: the shorter side is widened
/// around its centre.
pub(crate) fn equal_aspect(b: &Bounds, frac: f64, w: i32, h: i32) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = padded(b.xmin, b.xmax, frac);
    let (y0, y1) = padded(b.ymin, b.ymax, frac);
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let scale = ((x1 - x0) / w).max((y1 - y0) / h);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * scale * w, 0.5 * scale * h);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

/// Splits `points` into runs of finite points (a run ends at any non-finite
/// coordinate) and keeps every `stride`-th point of each run, with its
/// endpoints, so that at most about `max` points are drawn in total.
pub(crate) fn decimate_path(points: &[(f64, f64)], max: usize) -> Vec<Vec<(f64, f64)>> {
    let stride = points.len().div_ceil(max.max(2)).max(1);
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut last_kept = None;
    let mut flush = |run: &mut Vec<(f64, f64)>, last: Option<(f64, f64)>| {
        if let Some(p) = last
            && run.last() != Some(&p)
        {
            run.push(p);
        }
        if !run.is_empty() {
            runs.push(std::mem::take(run));
        }
    };
    let mut since = 0usize;
    for &(x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            flush(&mut run, last_kept.take());
            since = 0;
            continue;
        }
        if run.is_empty() || since >= stride {
            run.push((x, y));
            since = 0;
        }
        since += 1;
        last_kept = Some((x, y));
    }
    flush(&mut run, last_kept);
    runs
}

/// Splits the time series `(t[k], y[k])` into runs of finite points and, if
/// longer than `max` points in total, keeps the minimum and the maximum of
/// each bucket of `2 * len / max` samples (in time order), so that narrow
/// peaks stay visible.
pub(crate) fn decimate_series(t: &[f64], y: &[f64], max: usize) -> Vec<Vec<(f64, f64)>> {
    let n = t.len().min(y.len());
    let bucket = (2 * n).div_ceil(max.max(2)).max(1);
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut k = 0;
    while k < n {
        let end = (k + bucket).min(n);
        let mut lo: Option<(usize, f64)> = None;
        let mut hi: Option<(usize, f64)> = None;
        let push_extremes = |run: &mut Vec<(f64, f64)>,
                             lo: Option<(usize, f64)>,
                             hi: Option<(usize, f64)>| match (lo, hi) {
            (Some(a), Some(b)) if a.0 != b.0 => {
                let (first, second) = if a.0 < b.0 { (a, b) } else { (b, a) };
                run.push((t[first.0], first.1));
                run.push((t[second.0], second.1));
            }
            (Some(a), _) | (None, Some(a)) => run.push((t[a.0], a.1)),
            (None, None) => {}
        };
        for i in k..end {
            let (ti, yi) = (t[i], y[i]);
            if !(ti.is_finite() && yi.is_finite()) {
                push_extremes(&mut run, lo.take(), hi.take());
                if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
                continue;
            }
            if bucket == 1 {
                run.push((ti, yi));
                continue;
            }
            if lo.is_none_or(|(_, v)| yi < v) {
                lo = Some((i, yi));
            }
            if hi.is_none_or(|(_, v)| yi > v) {
                hi = Some((i, yi));
            }
        }
        push_extremes(&mut run, lo, hi);
        k = end;
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// Adds the pixel positions of the polyline `run` to `out`, with extra
/// samples at most `step` pixels apart along long segments (used to find
/// where the legend hides the least data).
pub(crate) fn sample_pixels(run: &[Px], step: f64, out: &mut Vec<(i32, i32)>) {
    let step = step.max(1.0);
    for (k, &p) in run.iter().enumerate() {
        if let Some(&q) = run.get(k + 1) {
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let n = (dx.abs().max(dy.abs()) / step).ceil().max(1.0) as usize;
            for s in 0..n {
                let u = s as f64 / n as f64;
                out.push(((p.0 + u * dx) as i32, (p.1 + u * dy) as i32));
            }
        } else {
            out.push((p.0 as i32, p.1 as i32));
        }
    }
}

/// Maps data coordinates linearly onto a plotting rectangle (y up).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mapper {
    x: (f64, f64, f64, f64),
    y: (f64, f64, f64, f64),
}

impl Mapper {
    /// Maps the data window `x` by `y` onto `plot`.
    pub(crate) fn new(plot: PixelRect, x: (f64, f64), y: (f64, f64)) -> Self {
        Self {
            x: (x.0, x.1, f64::from(plot.x0), f64::from(plot.x1)),
            y: (y.0, y.1, f64::from(plot.y1), f64::from(plot.y0)),
        }
    }

    fn axis((d0, d1, p0, p1): (f64, f64, f64, f64), v: f64) -> f64 {
        if d1 == d0 {
            0.5 * (p0 + p1)
        } else {
            p0 + (v - d0) / (d1 - d0) * (p1 - p0)
        }
    }

    /// Pixel x of the data abscissa `x`.
    pub(crate) fn x(&self, x: f64) -> f64 {
        Self::axis(self.x, x)
    }

    /// Pixel y of the data ordinate `y`.
    pub(crate) fn y(&self, y: f64) -> f64 {
        Self::axis(self.y, y)
    }

    /// Pixel position of the data point `p`.
    pub(crate) fn map(&self, p: (f64, f64)) -> Px {
        (self.x(p.0), self.y(p.1))
    }

    /// Pixel positions of a data polyline.
    pub(crate) fn map_all(&self, run: &[(f64, f64)]) -> Vec<Px> {
        run.iter().map(|&p| self.map(p)).collect()
    }
}

/// Point markers, drawn in pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    /// Filled circle with a thin black edge.
    Disc,
    /// Filled square with a thin black edge.
    Square,
    /// Hollow circle.
    Ring,
}

/// Draws `marker` of half-size `r` pixels centred at `at`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    p: &Painter<'_, DB>,
    at: Px,
    marker: Marker,
    colour: RGBColor,
    r: f64,
) -> Result<(), PlotError> {
    match marker {
        Marker::Disc => p.disc(at, r, colour, Some((BLACK, p.hair()))),
        Marker::Square => p.square(at, r, colour, Some(BLACK)),
        Marker::Ring => p.ring(at, r, colour, (0.22 * r).max(1.6 * p.hair())),
    }
}

/// What a legend entry shows left of its label.
#[derive(Debug, Clone)]
pub(crate) enum Swatch {
    /// A line segment.
    Line {
        /// Line colour.
        colour: RGBColor,
        /// Stroke width (px).
        width: f64,
        /// Dashed instead of solid.
        dashed: bool,
    },
    /// A point marker.
    Marker(Marker, RGBColor),
    /// Short segments in the first palette colours ("colours cycle").
    Palette,
    /// An arrow pointing right.
    Arrow(RGBColor),
    /// A dashed circle (the safety radius).
    DashedRing(RGBColor),
    /// A robot's triangle pointing right.
    Robot(RGBColor),
}

/// One legend row.
#[derive(Debug, Clone)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub swatch: Swatch,
}

impl LegendEntry {
    pub(crate) fn new(label: impl Into<String>, swatch: Swatch) -> Self {
        Self {
            label: label.into(),
            swatch,
        }
    }
}

/// Dash pattern (on, off) in pixels for dashed lines of width `w`.
pub(crate) fn dash_pattern(w: f64) -> (f64, f64) {
    (4.5 * w.max(1.0) + 2.0, 2.5 * w.max(1.0) + 1.5)
}

fn draw_swatch<DB: DrawingBackend>(
    p: &Painter<'_, DB>,
    swatch: &Swatch,
    (x0, x1, y): (f64, f64, f64),
    marker_r: f64,
) -> Result<(), PlotError> {
    match *swatch {
        Swatch::Line {
            colour,
            width,
            dashed,
        } => p.polyline(
            &[(x0, y), (x1, y)],
            colour,
            width,
            dashed.then(|| dash_pattern(width)),
        ),
        Swatch::Marker(m, c) => draw_marker(p, (0.5 * (x0 + x1), y), m, c, marker_r),
        Swatch::Palette => {
            let w = (x1 - x0) / 4.0;
            for k in 0..4 {
                let a = (x0 + k as f64 * w, y);
                let b = (x0 + (k + 1) as f64 * w, y);
                p.polyline(&[a, b], colour(k), 0.55 * marker_r, None)?;
            }
            Ok(())
        }
        Swatch::Arrow(c) => {
            let h = (0.9 * marker_r).max(3.0);
            let base = p.arrowhead((x1, y), (1.0, 0.0), 2.2 * h, h, c)?;
            p.polyline(&[(x0, y), base], c, 0.4 * h, None)
        }
        Swatch::DashedRing(c) => {
            let r = (0.5 * (x1 - x0)).min(1.4 * marker_r);
            p.dashed_circle((0.5 * (x0 + x1), y), r, c, p.hair())
        }
        Swatch::Robot(c) => p.robot((0.5 * (x0 + x1), y), 0.0, 1.2 * marker_r, c, None),
    }
}

/// Advance width in pixels of `text` in `style`, from the embedded font's
/// own metrics at the em size the SVG states (`font-size`), so that layout
/// here and rendering by resvg (or a viewer with DejaVu Sans) agree.
/// Combining marks have no advance in DejaVu Sans.
pub(crate) fn text_width<DB: DrawingBackend>(
    _root: &DrawingArea<DB, Shift>,
    _figure: &'static str,
    text: &str,
    style: &TextStyle,
) -> Result<i32, PlotError> {
    Ok(crate::raster::text_advance(text, svg_em(style.font.get_size())).round() as i32)
}

/// The em size plotters writes into the SVG for a font of `size`
/// (`font-size = size / 1.24`).
pub(crate) fn svg_em(size: f64) -> f64 {
    size / 1.24
}

/// Draws `text` anchored at `at` (`h`: which end of the text, `v`: which
/// height of it) as an SVG `<text>` element.
pub(crate) fn draw_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &'static str,
    text: &str,
    at: (i32, i32),
    style: &TextStyle,
    (h, v): (HPos, VPos),
) -> Result<(), PlotError> {
    let style = style.pos(Pos::new(h, v));
    root.draw(&Text::new(text.to_string(), at, style))
        .map_err(|e| drawing(figure, e))
}

/// Where a legend may go inside the plotting area, in order of preference.
const CORNERS: [(bool, bool); 4] = [(true, true), (false, true), (true, false), (false, false)];

/// Draws a framed legend inside `plot`, in whichever corner covers the
/// fewest of the `occupied` pixels (ties: upper right, upper left, lower
/// right, lower left). Entries are laid out in up to four columns so that
/// the legend stays under about half the plot height.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    p: &Painter<'_, DB>,
    plot: PixelRect,
    entries: &[LegendEntry],
    occupied: &[(i32, i32)],
    font_size: f64,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (root, figure) = (p.root(), p.figure());
    let style = font(font_size);
    let (_, text_h) = root
        .estimate_text_size("Ag", &style)
        .map_err(|e| drawing(figure, e))?;
    let em = font_size;
    let row_h = text_h as i32 + (0.45 * em) as i32;
    let pad = (0.55 * em) as i32;
    let swatch_w = (2.0 * em) as i32;
    let gap = (0.5 * em) as i32;
    let col_gap = em as i32;
    let mut label_w = 0;
    for e in entries {
        label_w = label_w.max(text_width(root, figure, &e.label, &style)?);
    }
    let col_w = swatch_w + gap + label_w + col_gap;
    let n = entries.len() as i32;
    let mut cols = 1;
    while cols < 4
        && (n + cols - 1) / cols * row_h + 2 * pad > plot.height() / 2
        && (cols + 1) * col_w + 2 * pad <= plot.width() * 7 / 10
    {
        cols += 1;
    }
    let rows = (n + cols - 1) / cols;
    let (w, h) = (cols * col_w - col_gap + 2 * pad, rows * row_h + 2 * pad);
    let inset = (0.6 * em) as i32;
    let place = |(right, top): (bool, bool)| {
        let x0 = if right {
            plot.x1 - inset - w
        } else {
            plot.x0 + inset
        };
        let y0 = if top {
            plot.y0 + inset
        } else {
            plot.y1 - inset - h
        };
        PixelRect {
            x0,
            y0,
            x1: x0 + w,
            y1: y0 + h,
        }
    };
    let grown = |r: PixelRect| PixelRect {
        x0: r.x0 - 4,
        y0: r.y0 - 4,
        x1: r.x1 + 4,
        y1: r.y1 + 4,
    };
    let best = CORNERS
        .iter()
        .map(|&c| place(c))
        .min_by_key(|r| occupied.iter().filter(|&&q| grown(*r).contains(q)).count())
        .unwrap_or_else(|| place(CORNERS[0]));
    p.rect(best, WHITE.mix(0.9))?;
    p.frame(best, RGBColor(170, 170, 170))?;
    let marker_r = 0.32 * em;
    for (k, e) in entries.iter().enumerate() {
        let (col, row) = (k as i32 / rows, k as i32 % rows);
        let x = best.x0 + pad + col * col_w;
        let y = best.y0 + pad + row * row_h + row_h / 2;
        let (xf, yf) = (f64::from(x), f64::from(y));
        draw_swatch(p, &e.swatch, (xf, xf + f64::from(swatch_w), yf), marker_r)?;
        p.text(
            &e.label,
            (x + swatch_w + gap, y),
            &style,
            (HPos::Left, VPos::Center),
        )?;
    }
    Ok(())
}

/// Fills `root` white, draws `title` centred at the top (if not empty) and
/// returns the area below it.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &'static str,
    title: &str,
    size: f64,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    root.fill(&WHITE).map_err(|e| drawing(figure, e))?;
    let style = font(size);
    let (_, text_h) = root
        .estimate_text_size("Ag", &style)
        .map_err(|e| drawing(figure, e))?;
    let pad = (size * 0.45).round() as i32;
    if title.trim().is_empty() {
        return Ok(root.clone().margin(pad, 0, 0, 0));
    }
    let (w, _) = root.dim_in_pixel();
    draw_text(
        root,
        figure,
        title,
        ((w / 2) as i32, pad),
        &style,
        (HPos::Center, VPos::Top),
    )?;
    Ok(root.split_vertically(text_h as i32 + 2 * pad).1)
}

/// `size * scale`, for fonts and line widths that grow with the image.
pub(crate) fn scaled(size: f64, scale: f64) -> f64 {
    (size * scale).max(1.0)
}
