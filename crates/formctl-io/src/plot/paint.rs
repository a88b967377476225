//! Lines and markers in pixel coordinates, anti-aliased on raster back ends.
//!
//! plotters' bitmap back end draws lines, circles and polygons without
//! anti-aliasing, which gives visibly stair-stepped curves. On raster back
//! ends ([`Surface::Raster`]) the [`Painter`] rasterises shapes itself:
//! the coverage of every pixel is computed from its distance to the shape,
//! accumulated per shape (maximum, so joints are not drawn twice) and
//! blended once. On SVG the corresponding plotters elements are written and
//! the viewer anti-aliases them.

use std::collections::HashMap;

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::style::text_anchor::{HPos, VPos};

use super::common::{PixelRect, draw_text, drawing};
use super::{PlotError, Surface};

/// A point in pixel coordinates (x right, y down).
pub(crate) type Px = (f64, f64);

fn round((x, y): Px) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

fn dist(a: Px, b: Px) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// Distance from `p` to the segment `a`–`b`.
fn seg_dist(p: Px, a: Px, b: Px) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, (a.0 + u * dx, a.1 + u * dy))
}

/// Pixel coverage of one shape, accumulated by maximum.
#[derive(Default)]
struct Coverage {
    cells: HashMap<(i32, i32), f32>,
}

impl Coverage {
    /// Visits the pixels of the box `lo..=hi` (clipped) with `f(centre) -> coverage`.
    fn fill(&mut self, lo: Px, hi: Px, clip: PixelRect, f: impl Fn(Px) -> f64) {
        let x0 = (lo.0.floor() as i32).max(clip.x0);
        let y0 = (lo.1.floor() as i32).max(clip.y0);
        let x1 = (hi.0.ceil() as i32).min(clip.x1);
        let y1 = (hi.1.ceil() as i32).min(clip.y1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = f((f64::from(x), f64::from(y))).clamp(0.0, 1.0) as f32;
                if c > 0.0 {
                    let e = self.cells.entry((x, y)).or_insert(0.0);
                    *e = e.max(c);
                }
            }
        }
    }

    fn segment(&mut self, a: Px, b: Px, half: f64, clip: PixelRect) {
        let m = half + 1.0;
        let lo = (a.0.min(b.0) - m, a.1.min(b.1) - m);
        let hi = (a.0.max(b.0) + m, a.1.max(b.1) + m);
        self.fill(lo, hi, clip, |p| half + 0.5 - seg_dist(p, a, b));
    }

    fn disc(&mut self, c: Px, r: f64, clip: PixelRect) {
        let m = r + 1.0;
        self.fill((c.0 - m, c.1 - m), (c.0 + m, c.1 + m), clip, |p| {
            r + 0.5 - dist(p, c)
        });
    }

    fn ring(&mut self, c: Px, r: f64, half: f64, clip: PixelRect) {
        let m = r + half + 1.0;
        self.fill((c.0 - m, c.1 - m), (c.0 + m, c.1 + m), clip, |p| {
            half + 0.5 - (dist(p, c) - r).abs()
        });
    }

    /// A convex polygon (any orientation).
    fn convex(&mut self, pts: &[Px], clip: PixelRect) {
        if pts.len() < 3 {
            return;
        }
        let area2: f64 = (0..pts.len())
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        let sign = if area2 >= 0.0 { 1.0 } else { -1.0 };
        let lo = pts.iter().fold((f64::INFINITY, f64::INFINITY), |m, p| {
            (m.0.min(p.0), m.1.min(p.1))
        });
        let hi = pts
            .iter()
            .fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |m, p| {
                (m.0.max(p.0), m.1.max(p.1))
            });
        self.fill(
            (lo.0 - 1.0, lo.1 - 1.0),
            (hi.0 + 1.0, hi.1 + 1.0),
            clip,
            |p| {
                // Signed distance to the polygon (positive outside) ~ max over edges.
                let mut d = f64::NEG_INFINITY;
                for k in 0..pts.len() {
                    let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                    let len = dist(a, b).max(1e-12);
                    // Outward normal: (dy, -dx) when the shoelace sum is positive.
                    let (nx, ny) = (sign * (b.1 - a.1) / len, -sign * (b.0 - a.0) / len);
                    d = d.max((p.0 - a.0) * nx + (p.1 - a.1) * ny);
                }
                0.5 - d
            },
        );
    }

    fn blend<DB: DrawingBackend>(
        self,
        root: &DrawingArea<DB, Shift>,
        figure: &'static str,
        colour: RGBColor,
    ) -> Result<(), PlotError> {
        for ((x, y), c) in self.cells {
            let res = if c >= 0.999 {
                root.draw_pixel((x, y), &colour)
            } else {
                root.draw_pixel((x, y), &colour.mix(f64::from(c)))
            };
            res.map_err(|e| drawing(figure, e))?;
        }
        Ok(())
    }
}

/// Draws lines and markers in absolute pixel coordinates on the whole image.
pub(crate) struct Painter<'r, DB: DrawingBackend> {
    root: &'r DrawingArea<DB, Shift>,
    figure: &'static str,
    mode: Surface,
    clip: PixelRect,
    /// Width of a hairline (frames, grid, marker edges), in pixels.
    hair: f64,
}

impl<'r, DB: DrawingBackend> Painter<'r, DB> {
    /// A painter on `root` (the whole image), clipped to the image;
    /// `scale` is the figure's size factor (hairlines are `scale` pixels
    /// wide, at least 1).
    pub(crate) fn new(
        root: &'r DrawingArea<DB, Shift>,
        figure: &'static str,
        mode: Surface,
        scale: f64,
    ) -> Self {
        Self {
            root,
            figure,
            mode,
            clip: PixelRect::of(root),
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

    /// The same painter, clipped to `clip` (raster only; SVG shapes are
    /// drawn unclipped, they are meant to lie inside anyway).
    pub(crate) fn clipped(&self, clip: PixelRect) -> Self {
        Self {
            root: self.root,
            figure: self.figure,
            mode: self.mode,
            clip,
            hair: self.hair,
        }
    }

    /// The whole image.
    pub(crate) fn root(&self) -> &'r DrawingArea<DB, Shift> {
        self.root
    }

    /// The figure's name, for errors.
    pub(crate) fn figure(&self) -> &'static str {
        self.figure
    }

    /// Text anchored at `at`; see [`draw_text`].
    pub(crate) fn text(
        &self,
        text: &str,
        at: (i32, i32),
        style: &TextStyle,
        anchor: (HPos, VPos),
    ) -> Result<(), PlotError> {
        draw_text(self.root, self.figure, text, at, style, anchor, self.mode)
    }

    fn err(&self) -> impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> PlotError + '_ {
        move |e| drawing(self.figure, e)
    }

    /// A polyline of stroke `width`, solid or dashed (`dash = (on, off)` lengths in px).
    pub(crate) fn polyline(
        &self,
        pts: &[Px],
        colour: RGBColor,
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
        match self.mode {
            Surface::Raster => {
                let mut cov = Coverage::default();
                let half = 0.5 * width;
                for piece in &pieces {
                    if piece.len() == 1 {
                        cov.disc(piece[0], half, self.clip);
                    }
                    for w in piece.windows(2) {
                        cov.segment(w[0], w[1], half, self.clip);
                    }
                }
                cov.blend(self.root, self.figure, colour)
            }
            Surface::Vector => {
                let style = colour.stroke_width(width.round().max(1.0) as u32);
                for piece in pieces {
                    let p: Vec<(i32, i32)> = piece.into_iter().map(round).collect();
                    self.root
                        .draw(&PathElement::new(p, style))
                        .map_err(self.err())?;
                }
                Ok(())
            }
        }
    }

    /// A filled disc of radius `r`, with an optional edge `(colour, width)`.
    pub(crate) fn disc(
        &self,
        c: Px,
        r: f64,
        fill: RGBColor,
        edge: Option<(RGBColor, f64)>,
    ) -> Result<(), PlotError> {
        match self.mode {
            Surface::Raster => {
                let mut cov = Coverage::default();
                cov.disc(c, r, self.clip);
                cov.blend(self.root, self.figure, fill)?;
                if let Some((ec, w)) = edge {
                    self.ring(c, r - 0.5 * w, ec, w)?;
                }
                Ok(())
            }
            Surface::Vector => {
                let ri = r.round() as i32;
                self.root
                    .draw(&Circle::new(round(c), ri, fill.filled()))
                    .map_err(self.err())?;
                if let Some((ec, w)) = edge {
                    let style = ec.stroke_width(w.round().max(1.0) as u32);
                    self.root
                        .draw(&Circle::new(round(c), ri, style))
                        .map_err(self.err())?;
                }
                Ok(())
            }
        }
    }

    /// A circle of radius `r` (centre of the stroke) and stroke `width`.
    pub(crate) fn ring(
        &self,
        c: Px,
        r: f64,
        colour: RGBColor,
        width: f64,
    ) -> Result<(), PlotError> {
        match self.mode {
            Surface::Raster => {
                let mut cov = Coverage::default();
                cov.ring(c, r, 0.5 * width, self.clip);
                cov.blend(self.root, self.figure, colour)
            }
            Surface::Vector => {
                let style = colour.stroke_width(width.round().max(1.0) as u32);
                self.root
                    .draw(&Circle::new(round(c), r.round() as i32, style))
                    .map_err(self.err())
            }
        }
    }

    /// An axis-aligned filled square of half-size `h`, with an optional
    /// hairline edge.
    pub(crate) fn square(
        &self,
        c: Px,
        h: f64,
        fill: RGBColor,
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

    /// A filled convex polygon.
    pub(crate) fn convex(&self, pts: &[Px], colour: RGBColor) -> Result<(), PlotError> {
        match self.mode {
            Surface::Raster => {
                let mut cov = Coverage::default();
                cov.convex(pts, self.clip);
                cov.blend(self.root, self.figure, colour)
            }
            Surface::Vector => {
                let p: Vec<(i32, i32)> = pts.iter().copied().map(round).collect();
                self.root
                    .draw(&Polygon::new(p, colour.filled()))
                    .map_err(self.err())
            }
        }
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
        colour: RGBColor,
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
