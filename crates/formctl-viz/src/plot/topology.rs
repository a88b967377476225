//! The measurement graph: agents at their (desired) positions, an arrow per
//! edge from the measured agent to the measuring one.

use std::collections::HashSet;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes::{Axes, draw_axes, draw_frame, nice_step};
use super::common::{
    Bounds, LegendEntry, Mapper, Marker, PixelRect, Swatch, colour, draw_legend, drawing,
    equal_aspect, font, sample_pixels, scaled, text_width, titled,
};
use super::shapes::{Painter, Px};
use super::{PlotError, TopologyFigure};

pub(super) const FIGURE: &str = "topology";

/// Arrow colour.
const EDGE: RGBColor = RGBColor(70, 70, 70);

/// A weight as a short label: "0.5", "2", "1.25", "1.23e-4".
fn weight_label(w: f64) -> String {
    if w != 0.0 && !(1e-3..1e4).contains(&w.abs()) {
        return format!("{w:.2e}");
    }
    let s = format!("{w:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Point of the quadratic Bézier curve `a`, `c`, `b` at parameter `u`.
fn bezier(a: Px, c: Px, b: Px, u: f64) -> Px {
    let v = 1.0 - u;
    (
        v * v * a.0 + 2.0 * v * u * c.0 + u * u * b.0,
        v * v * a.1 + 2.0 * v * u * c.1 + u * u * b.1,
    )
}

fn dist(a: Px, b: Px) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// Draws the figure on `root` (the whole image): the axes, an arrow per
/// edge (bent around the nodes in its way), the weights when not all 1, the
/// nodes over the arrows, the frame and the legend.
pub(super) fn draw<DB: DrawingBackend>(
    fig: &TopologyFigure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    check_input(fig)?;
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut bounds = Bounds::default();
    fig.positions.iter().for_each(|&p| bounds.include(p));
    bounds.include(fig.target);
    if bounds.is_empty() {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no finite position".into(),
        });
    }

    let (w, h) = root.dim_in_pixel();
    let s = (f64::from(w.min(h)) / 700.0).max(0.4);
    let area = titled(root, FIGURE, fig.title, scaled(24.0, s))?;
    let plot = PixelRect::of(&area).inner(
        (70.0 * s) as i32,
        (6.0 * s) as i32,
        (24.0 * s) as i32,
        (60.0 * s) as i32,
    );
    let (xr, yr) = equal_aspect(&bounds, 0.14, plot.width(), plot.height());
    let map = Mapper::new(plot, xr, yr);
    let step = nice_step((xr.1 - xr.0).max(yr.1 - yr.0), 8);
    let paint = Painter::new(root, FIGURE, s);
    draw_axes(
        &paint,
        plot,
        &map,
        &Axes {
            x: xr,
            y: yr,
            x_step: step,
            y_step: step,
            x_labels: true,
            x_name: Some("x"),
            y_name: Some("y"),
            label_size: scaled(15.0, s),
            name_size: scaled(18.0, s),
            scale: s,
        },
    )?;
    let nodes = Nodes {
        centres: fig
            .positions
            .iter()
            .map(|p| finite(p).then(|| map.map(*p)))
            .collect(),
        target: finite(&fig.target).then(|| map.map(fig.target)),
        radius: 15.0 * s,
    };
    let show_weights = fig.edges.iter().any(|e| (e.2 - 1.0).abs() > 1e-12);
    let pairs: HashSet<(usize, usize)> = fig.edges.iter().map(|&(i, j, _)| (i, j)).collect();
    let mut occupied = Vec::new();
    let mut labels = Vec::new();
    for &(i, j, a) in fig.edges {
        let (Some(from), Some(to)) = (nodes.centres[j], nodes.centres[i]) else {
            continue;
        };
        if dist(from, to) < 2.0 * nodes.radius + 4.0 {
            continue;
        }
        let ctrl = nodes.control_point((i, j), (from, to), pairs.contains(&(j, i)), s);
        if draw_arrow(&paint, from, ctrl, to, nodes.radius, s, &mut occupied)? && show_weights {
            labels.push((bezier(from, ctrl, to, 0.5), weight_label(a)));
        }
    }
    draw_weight_labels(root, &paint, labels, s)?;
    draw_nodes(&paint, &nodes, s, &mut occupied)?;
    draw_frame(&paint, plot)?;
    let entries = [
        LegendEntry::new("agent i", Swatch::Marker(Marker::Ring, colour(0))),
        LegendEntry::new("target (0)", Swatch::Marker(Marker::Square, BLACK)),
        LegendEntry::new("j → i: i measures j", Swatch::Arrow(EDGE)),
    ];
    draw_legend(&paint, plot, &entries, &occupied, scaled(14.0, s))
}

/// An error for no positions, or an edge to an agent beyond them, a
/// self-loop or a non-finite weight.
fn check_input(fig: &TopologyFigure) -> Result<(), PlotError> {
    let n = fig.positions.len();
    if n == 0 {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no agent positions".into(),
        });
    }
    for &(i, j, a) in fig.edges {
        let message = if i >= n || j >= n {
            format!("edge ({i}, {j}) refers to an agent beyond the {n} positions")
        } else if i == j {
            format!("edge ({i}, {j}) is a self-loop")
        } else if !a.is_finite() {
            format!("edge ({i}, {j}) has a non-finite weight {a}")
        } else {
            continue;
        };
        return Err(PlotError::InvalidInput {
            figure: FIGURE,
            message,
        });
    }
    Ok(())
}

/// The nodes in pixels: the agents' centres (`None` where not finite), the
/// target's, and their radius.
struct Nodes {
    centres: Vec<Option<Px>>,
    target: Option<Px>,
    radius: f64,
}

impl Nodes {
    /// The control point of edge `(i, j)`'s curve, drawn from `j`'s centre
    /// `from` to `i`'s `to`.
    ///
    /// `bend`: offset of the curve's middle from the straight line, along
    /// `normal`. The two edges of a two-way pair bend to opposite sides
    /// (their directions, hence normals, are opposite); an edge passing
    /// close to another node bends, more and more, until it clears it.
    fn control_point(
        &self,
        (i, j): (usize, usize),
        (from, to): (Px, Px),
        two_way: bool,
        s: f64,
    ) -> Px {
        let node_r = self.radius;
        let len = dist(from, to);
        let dir = ((to.0 - from.0) / len, (to.1 - from.1) / len);
        let normal = (-dir.1, dir.0);
        let mid = ((from.0 + to.0) / 2.0, (from.1 + to.1) / 2.0);
        let ctrl_for = |bend: f64| (mid.0 + normal.0 * 2.0 * bend, mid.1 + normal.1 * 2.0 * bend);
        let obstacles: Vec<Px> = self
            .centres
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != i && k != j)
            .filter_map(|(_, c)| *c)
            .chain(self.target)
            .collect();
        // Smallest distance from the curve (away from its own end nodes) to
        // any other node.
        let clearance = |bend: f64| {
            let c = ctrl_for(bend);
            (1..32)
                .map(|k| bezier(from, c, to, f64::from(k) / 32.0))
                .filter(|&p| dist(p, from) > node_r && dist(p, to) > node_r)
                .flat_map(|p| obstacles.iter().map(move |&o| dist(p, o)))
                .fold(f64::INFINITY, f64::min)
        };
        let base = (0.12 * len).min(40.0 * s);
        let candidates: Vec<f64> = if two_way {
            vec![base, 2.0 * base, 3.0 * base, 0.35 * len]
        } else {
            vec![0.0, 0.15 * len, -0.15 * len, 0.3 * len, -0.3 * len]
        };
        let wanted = 1.7 * node_r;
        let bend = candidates
            .iter()
            .copied()
            .find(|&b| clearance(b) >= wanted)
            .unwrap_or_else(|| {
                candidates
                    .iter()
                    .copied()
                    .max_by(|&a, &b| clearance(a).total_cmp(&clearance(b)))
                    .unwrap_or(0.0)
            });
        ctrl_for(bend)
    }
}

/// The arrow from `from` to `to` along the curve through `ctrl`, stopping
/// short of both nodes, its shaft's pixels added to `occupied`. `false`
/// when the nodes are too close for one.
fn draw_arrow<DB: DrawingBackend>(
    paint: &Painter<DB>,
    from: Px,
    ctrl: Px,
    to: Px,
    node_r: f64,
    s: f64,
    occupied: &mut Vec<(i32, i32)>,
) -> Result<bool, PlotError> {
    let gap = node_r + 3.0 * s;
    let samples: Vec<Px> = (0..=64)
        .map(|k| bezier(from, ctrl, to, f64::from(k) / 64.0))
        .filter(|&p| dist(p, from) >= gap && dist(p, to) >= gap)
        .collect();
    let (Some(&tip), Some(&prev)) = (samples.last(), samples.iter().rev().nth(2)) else {
        return Ok(false);
    };
    let d = dist(tip, prev).max(1e-9);
    let head_dir = ((tip.0 - prev.0) / d, (tip.1 - prev.1) / d);
    let head_len = 13.0 * s;
    let base = paint.arrowhead(tip, head_dir, head_len, 5.5 * s, EDGE)?;
    let mut shaft: Vec<Px> = samples
        .iter()
        .copied()
        .take_while(|&p| dist(p, tip) > head_len)
        .collect();
    shaft.push(base);
    paint.polyline(&shaft, EDGE, scaled(2.0, s), None)?;
    sample_pixels(&shaft, 6.0, occupied);
    Ok(true)
}

/// Weight labels on their edges, boxed so they stay readable where edges cross.
fn draw_weight_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    paint: &Painter<DB>,
    labels: Vec<(Px, String)>,
    s: f64,
) -> Result<(), PlotError> {
    let label_style = font(scaled(14.0, s));
    let (_, label_h) = root
        .estimate_text_size("0", &label_style)
        .map_err(|e| drawing(FIGURE, e))?;
    for ((x, y), text) in labels {
        let tw = text_width(root, FIGURE, &text, &label_style)?;
        let th = label_h as i32;
        let (lx, ly) = (x.round() as i32, y.round() as i32);
        let corners = [
            (lx - tw / 2 - 4, ly - th / 2 - 3),
            (lx + tw / 2 + 4, ly + th / 2 + 3),
        ];
        root.draw(&Rectangle::new(corners, WHITE.filled()))
            .map_err(|e| drawing(FIGURE, e))?;
        let [(x0, y0), (x1, y1)] = corners;
        paint.frame(PixelRect { x0, y0, x1, y1 }, RGBColor(160, 160, 160))?;
        paint.text(
            &text,
            (lx, ly),
            &label_style.color(&EDGE),
            (HPos::Center, VPos::Center),
        )?;
    }
    Ok(())
}

/// Nodes over the arrows: agents as numbered circles, the target as a
/// numbered black square; their centres added to `occupied`.
fn draw_nodes<DB: DrawingBackend>(
    paint: &Painter<DB>,
    nodes: &Nodes,
    s: f64,
    occupied: &mut Vec<(i32, i32)>,
) -> Result<(), PlotError> {
    let node_r = nodes.radius;
    let node_font = font(scaled(15.0, s));
    let ring_w = scaled(3.0, s);
    for (k, c) in nodes.centres.iter().enumerate() {
        let Some(at) = *c else { continue };
        paint.disc(at, node_r, WHITE, None)?;
        paint.ring(at, node_r - 0.5 * ring_w, colour(k), ring_w)?;
        let at_i = (at.0.round() as i32, at.1.round() as i32);
        paint.text(
            &(k + 1).to_string(),
            at_i,
            &node_font,
            (HPos::Center, VPos::Center),
        )?;
        occupied.push(at_i);
    }
    if let Some(at) = nodes.target {
        paint.square(at, 0.85 * node_r, BLACK, None)?;
        let at_i = (at.0.round() as i32, at.1.round() as i32);
        paint.text(
            "0",
            at_i,
            &node_font.color(&WHITE),
            (HPos::Center, VPos::Center),
        )?;
        occupied.push(at_i);
    }
    Ok(())
}
