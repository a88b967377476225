//! Lines, markers and text in pixel coordinates, written as SVG elements
//! through plotters. The picture is rasterised afterwards, anti-aliased, by
//! resvg (see [`crate::raster`]): nothing here paints pixels.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::PlotError;
use super::common::{PixelRect, draw_text, drawing};

/// A point in pixel coordinates (x right, y down).
pub(crate) type Px = (f64, f64);

fn round((x, y): Px) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

fn dist(a: Px, b: Px) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// A stroke width as plotters takes it (whole pixels of the oversampled
/// drawing, at least 1).
fn stroke(width: f64) -> u32 {
    width.round().max(1.0) as u32
}

/// Draws lines, markers and text in absolute pixel coordinates on the whole image.
pub(crate) struct Painter<'r, DB: DrawingBackend> {
    root: &'r DrawingArea<DB, Shift>,
    figure: &'static str,
    /// Width of a hairline (frames, grid, marker edges), in pixels.
    hair: f64,
}

impl<'r, DB: DrawingBackend> Painter<'r, DB> {
    /// A painter on `root` (the whole image); `scale` is the figure's size
    /// factor (hairlines are `scale` pixels wide, at least 1).
    pub(crate) fn new(root: &'r DrawingArea<DB, Shift>, figure: &'static str, scale: f64) -> Self {
        Self {
            root,
            figure,
            hair: scale.max(1.0),
        }
    }

    /// Width of a hairline, in pixels.
    pub(crate) fn hair(&self) -> f64 {
        self.hair
    }

    /// The outline of `r`, a hairline of colour `c`.
    pub(crate) fn frame(&self, r: PixelRect, c: RGBColor) -> Result<(), PlotError> {
        let (x0, y0, x1, y1) = (
            f64::from(r.x0),
            f64::from(r.y0),
            f64::from(r.x1),
            f64::from(r.y1),
        );
        self.polyline(
            &[(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
            c,
            self.hair,
            None,
        )
    }

    /// The whole image.
    pub(crate) fn root(&self) -> &'r DrawingArea<DB, Shift> {
        self.root
    }

    /// The figure's name, for errors.
    pub(crate) fn figure(&self) -> &'static str {
        self.figure
    }

    fn err(&self) -> impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> PlotError + '_ {
        move |e| drawing(self.figure, e)
    }

    /// `text` anchored at `at`; see [`draw_text`].
    pub(crate) fn text(
        &self,
        text: &str,
        at: (i32, i32),
        style: &TextStyle,
        anchor: (HPos, VPos),
    ) -> Result<(), PlotError> {
        draw_text(self.root, self.figure, text, at, style, anchor)
    }

    /// A polyline of stroke `width`, solid or dashed (`dash = (on, off)` lengths in px).
    pub(crate) fn polyline(
        &self,
        pts: &[Px],
        colour: impl Color,
        width: f64,
        dash: Option<(f64, f64)>,
    ) -> Result<(), PlotError> {
        let pts = simplify(pts, 0.75);
        if pts.is_empty() {
            return Ok(());
        }
        let pieces = match dash {
            Some((on, off)) => dashes(&pts, on.max(1.0), off.max(1.0)),
            None => vec![pts],
        };
        let style = colour.stroke_width(stroke(width));
        for piece in pieces {
            let p: Vec<(i32, i32)> = piece.into_iter().map(round).collect();
            self.root
                .draw(&PathElement::new(p, style))
                .map_err(self.err())?;
        }
        Ok(())
    }

    /// A filled disc of radius `r`, with an optional edge `(colour, width)`.
    pub(crate) fn disc(
        &self,
        c: Px,
        r: f64,
        fill: impl Color,
        edge: Option<(RGBColor, f64)>,
    ) -> Result<(), PlotError> {
        let ri = r.round() as i32;
        self.root
            .draw(&Circle::new(round(c), ri, fill.filled()))
            .map_err(self.err())?;
        if let Some((ec, w)) = edge {
            self.ring(c, r - 0.5 * w, ec, w)?;
        }
        Ok(())
    }

    /// A circle of radius `r` (centre of the stroke) and stroke `width`.
    pub(crate) fn ring(
        &self,
        c: Px,
        r: f64,
        colour: impl Color,
        width: f64,
    ) -> Result<(), PlotError> {
        let style = colour.stroke_width(stroke(width));
        self.root
            .draw(&Circle::new(round(c), r.round() as i32, style))
            .map_err(self.err())
    }

    /// A dashed circle of radius `r` (centre of the stroke), as a polygon
    /// of segments about 2 px long, dashed as [`super::common::dash_pattern`] says.
    pub(crate) fn dashed_circle(
        &self,
        c: Px,
        r: f64,
        colour: impl Color,
        width: f64,
    ) -> Result<(), PlotError> {
        if !(r.is_finite() && r > 0.0) {
            return Ok(());
        }
        let n = ((std::f64::consts::TAU * r / 2.0).ceil() as usize).clamp(24, 2048);
        let pts: Vec<Px> = (0..=n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                (c.0 + r * a.cos(), c.1 + r * a.sin())
            })
            .collect();
        self.polyline(
            &pts,
            colour,
            width,
            Some(super::common::dash_pattern(width)),
        )
    }

    /// A robot: an isosceles triangle pointing along `heading` (rad,
    /// counter-clockwise from +x in the world, so screen y is flipped),
    /// [`ROBOT_LENGTH`] `size` long and [`ROBOT_WIDTH`] `size` wide, its
    /// centroid at `c`; with an optional hairline edge.
    pub(crate) fn robot(
        &self,
        c: Px,
        heading: f64,
        size: f64,
        fill: RGBColor,
        edge: Option<(RGBColor, f64)>,
    ) -> Result<(), PlotError> {
        let pts = robot_triangle(c, heading, size);
        self.convex(&pts, fill)?;
        if let Some((ec, w)) = edge {
            self.polyline(&[pts[0], pts[1], pts[2], pts[0]], ec, w, None)?;
        }
        Ok(())
    }

    /// An axis-aligned filled square of half-size `h`, with an optional
    /// hairline edge.
    pub(crate) fn square(
        &self,
        c: Px,
        h: f64,
        fill: impl Color,
        edge: Option<RGBColor>,
    ) -> Result<(), PlotError> {
        let (x, y) = round(c);
        let h = h.round() as i32;
        let r = PixelRect {
            x0: x - h,
            y0: y - h,
            x1: x + h,
            y1: y + h,
        };
        self.root
            .draw(&Rectangle::new([(r.x0, r.y0), (r.x1, r.y1)], fill.filled()))
            .map_err(self.err())?;
        match edge {
            Some(ec) => self.frame(r, ec),
            None => Ok(()),
        }
    }

    /// A filled axis-aligned rectangle.
    pub(crate) fn rect(&self, r: PixelRect, fill: impl Color) -> Result<(), PlotError> {
        self.root
            .draw(&Rectangle::new([(r.x0, r.y0), (r.x1, r.y1)], fill.filled()))
            .map_err(self.err())
    }

    /// A filled convex polygon.
    pub(crate) fn convex(&self, pts: &[Px], colour: impl Color) -> Result<(), PlotError> {
        let p: Vec<(i32, i32)> = pts.iter().copied().map(round).collect();
        self.root
            .draw(&Polygon::new(p, colour.filled()))
            .map_err(self.err())
    }

    /// A filled arrowhead with its tip at `tip` pointing along the unit
    /// vector `dir`, `len` long and `2 * half` wide; returns the middle of
    /// its base (where the shaft should end).
    pub(crate) fn arrowhead(
        &self,
        tip: Px,
        dir: Px,
        len: f64,
        half: f64,
        colour: impl Color,
    ) -> Result<Px, PlotError> {
        let base = (tip.0 - dir.0 * len, tip.1 - dir.1 * len);
        let n = (-dir.1, dir.0);
        let pts = [
            tip,
            (base.0 + n.0 * half, base.1 + n.1 * half),
            (base.0 - n.0 * half, base.1 - n.1 * half),
        ];
        self.convex(&pts, colour)?;
        Ok(base)
    }
}

/// A robot triangle's length along its heading, in units of its size
/// (the old dot's radius): the triangle of the same area as the dot.
pub const ROBOT_LENGTH: f64 = 2.9;
/// A robot triangle's base width, in units of its size.
pub const ROBOT_WIDTH: f64 = 2.2;

/// The vertices (tip, then the base's left and right corners) of a robot
/// triangle of `size` pointing along `heading` with its centroid at `c`:
/// the tip `2/3` of the length ahead of `c`, the base `1/3` behind.
pub(crate) fn robot_triangle(c: Px, heading: f64, size: f64) -> [Px; 3] {
    let (len, half) = (ROBOT_LENGTH * size, 0.5 * ROBOT_WIDTH * size);
    let (sn, cs) = heading.sin_cos();
    // Screen y points down.
    let (dx, dy) = (cs, -sn);
    let (nx, ny) = (-dy, dx);
    let base = (c.0 - len / 3.0 * dx, c.1 - len / 3.0 * dy);
    [
        (c.0 + 2.0 * len / 3.0 * dx, c.1 + 2.0 * len / 3.0 * dy),
        (base.0 + half * nx, base.1 + half * ny),
        (base.0 - half * nx, base.1 - half * ny),
    ]
}

/// Drops points closer than `tol` pixels to the previously kept one (the
/// last point is always kept).
fn simplify(pts: &[Px], tol: f64) -> Vec<Px> {
    let mut out: Vec<Px> = Vec::with_capacity(pts.len().min(8192));
    for (k, &p) in pts.iter().enumerate() {
        match out.last() {
            Some(&q) if dist(p, q) < tol && k + 1 != pts.len() => {}
            Some(&q) if dist(p, q) < tol => {
                // Last point: replace a near-duplicate rather than stacking it.
                if out.len() > 1 {
                    out.pop();
                }
                out.push(p);
            }
            _ => out.push(p),
        }
    }
    out
}

/// Cuts a polyline into dashes `on` px long separated by `off` px gaps,
/// the pattern continuing across vertices.
fn dashes(pts: &[Px], on: f64, off: f64) -> Vec<Vec<Px>> {
    let mut out = Vec::new();
    let mut cur: Vec<Px> = vec![pts[0]];
    let mut drawing_on = true;
    let mut left = on;
    for w in pts.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut seg = dist(a, b);
        while seg > 0.0 {
            if seg < left {
                left -= seg;
                if drawing_on {
                    cur.push(b);
                }
                seg = 0.0;
            } else {
                let u = left / seg;
                let m = (a.0 + u * (b.0 - a.0), a.1 + u * (b.1 - a.1));
                if drawing_on {
                    cur.push(m);
                    out.push(std::mem::take(&mut cur));
                } else {
                    cur = vec![m];
                }
                drawing_on = !drawing_on;
                seg -= left;
                left = if drawing_on { on } else { off };
                a = m;
            }
        }
    }
    if drawing_on && cur.len() > 1 {
        out.push(cur);
    }
    out
}
