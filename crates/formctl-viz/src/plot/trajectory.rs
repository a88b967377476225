//! Fig. 2(a)/(c): trajectories in the plane, equal axes.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{Axes, draw_axes, draw_frame, nice_step};
use super::common::{
    Bounds, LegendEntry, MAX_DRAWN_POINTS, Mapper, Marker, PixelRect, Swatch, colour, dash_pattern,
    decimate_path, draw_legend, draw_marker, equal_aspect, sample_pixels, scaled, titled,
};
use super::shapes::Painter;
use super::{PlotError, RobotOverlay, TrajectoryFigure};

pub(super) const FIGURE: &str = "trajectories";

/// Agents listed one by one in the legend up to this many; beyond, one
/// "N agents" entry (true also when the caller passes every k-th agent of a swarm).
const MAX_LEGEND_AGENTS: usize = 12;

/// Draws the figure on `root` (the whole image).
pub(super) fn draw<DB: DrawingBackend>(
    fig: &TrajectoryFigure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    draw_with(fig, None, root)
}

/// An agent's last finite point, by agent index.
type Finals = Vec<(usize, (f64, f64))>;

/// A path cut into runs of finite points (see [`decimate_path`]).
type Runs = Vec<Vec<(f64, f64)>>;

/// [`draw`], with the unicycles' axles and headings when given: the paths,
/// then the robots, the safety circles, the markers on top, the frame and
/// the legend, in that order (later ones are drawn over earlier ones).
pub(super) fn draw_with<DB: DrawingBackend>(
    fig: &TrajectoryFigure,
    robots: Option<&RobotOverlay>,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    let (bounds, finals) = plot_bounds(fig, robots)?;
    let agent_runs: Vec<Runs> = fig
        .agents
        .iter()
        .map(|a| decimate_path(a, MAX_DRAWN_POINTS))
        .collect();
    let target_runs = decimate_path(fig.target, MAX_DRAWN_POINTS);

    let (w, h) = root.dim_in_pixel();
    let s = (f64::from(w.min(h)) / 900.0).max(0.4);
    let area = titled(root, FIGURE, fig.title, scaled(26.0, s))?;

    // Equal axes: one scale and one tick step for x and y.
    let plot = PixelRect::of(&area).inner(
        (100.0 * s) as i32,
        (8.0 * s) as i32,
        (30.0 * s) as i32,
        (72.0 * s) as i32,
    );
    let (xr, yr) = equal_aspect(&bounds, 0.06, plot.width(), plot.height());
    let map = Mapper::new(plot, xr, yr);
    let step = nice_step((xr.1 - xr.0).max(yr.1 - yr.0), 10);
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
            label_size: scaled(18.0, s),
            name_size: scaled(22.0, s),
            scale: s,
        },
    )?;
    let mut occupied = Vec::new();
    let line_w = (2.0 * s).max(1.5);
    draw_paths(
        &paint,
        &map,
        &agent_runs,
        &target_runs,
        line_w,
        &mut occupied,
    )?;
    if let Some(r) = robots {
        draw_robots(&paint, &map, r, s)?;
    }
    if let Some(safety) = &fig.safety {
        draw_safety_circles(&paint, &map, safety, &finals, s)?;
    }
    let has_start = draw_markers(
        &paint,
        &map,
        fig,
        &agent_runs,
        &target_runs,
        s,
        &mut occupied,
    )?;

    // Frame, then the legend.
    draw_frame(&paint, plot)?;
    let entries = legend_entries(fig, robots.is_some(), has_start, line_w, s);
    draw_legend(&paint, plot, &entries, &occupied, scaled(17.0, s))
}

/// The plane's extent: every finite agent, target, desired and axle point,
/// and the safety circles around the agents' final points (returned too).
/// An error when there is no finite agent or target position.
fn plot_bounds(
    fig: &TrajectoryFigure,
    robots: Option<&RobotOverlay>,
) -> Result<(Bounds, Finals), PlotError> {
    if fig.agents.iter().all(Vec::is_empty) && fig.target.is_empty() {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no agent or target positions".into(),
        });
    }
    let mut bounds = Bounds::default();
    fig.agents.iter().flatten().for_each(|&p| bounds.include(p));
    fig.target.iter().for_each(|&p| bounds.include(p));
    if bounds.is_empty() {
        return Err(PlotError::EmptyData {
            figure: FIGURE,
            what: "no finite agent or target position".into(),
        });
    }
    fig.desired_final.iter().for_each(|&p| bounds.include(p));
    if let Some(r) = robots {
        r.axles.iter().flatten().for_each(|&p| bounds.include(p));
    }
    // The safety circles around the final points fit in the plot.
    let finals: Finals = fig
        .agents
        .iter()
        .enumerate()
        .filter_map(|(k, a)| {
            let last = a.iter().rev().find(|p| p.0.is_finite() && p.1.is_finite());
            last.map(|&p| (k, p))
        })
        .collect();
    if let Some(safety) = &fig.safety {
        let r = safety.circle_radius();
        for &(_, (x, y)) in &finals {
            bounds.include((x - r, y - r));
            bounds.include((x + r, y + r));
        }
    }
    Ok((bounds, finals))
}

/// The agents' paths in their colours, then the target's dashed in black;
/// their pixels are added to `occupied` (the legend avoids them).
fn draw_paths<DB: DrawingBackend>(
    paint: &Painter<DB>,
    map: &Mapper,
    agent_runs: &[Runs],
    target_runs: &Runs,
    line_w: f64,
    occupied: &mut Vec<(i32, i32)>,
) -> Result<(), PlotError> {
    for (k, runs) in agent_runs.iter().enumerate() {
        for run in runs {
            let px = map.map_all(run);
            paint.polyline(&px, colour(k), line_w, None)?;
            sample_pixels(&px, 6.0, occupied);
        }
    }
    for run in target_runs {
        let px = map.map_all(run);
        paint.polyline(&px, BLACK, line_w, Some(dash_pattern(line_w)))?;
        sample_pixels(&px, 6.0, occupied);
    }
    Ok(())
}

/// The unicycles: each axle's path as a thin dashed line in the robot's
/// colour, and its headings as triangles.
fn draw_robots<DB: DrawingBackend>(
    paint: &Painter<DB>,
    map: &Mapper,
    r: &RobotOverlay,
    s: f64,
) -> Result<(), PlotError> {
    let thin = (1.0 * s).max(0.8);
    for (k, path) in r.axles.iter().enumerate() {
        for run in decimate_path(path, MAX_DRAWN_POINTS) {
            let px = map.map_all(&run);
            paint.polyline(&px, colour(k), thin, Some(dash_pattern(thin)))?;
        }
    }
    // Headings: an isosceles triangle pointing along theta, its base
    // on the axle, 14 px long (scaled), in the robot's colour.
    let (len, half) = (14.0 * s, 5.0 * s);
    for (k, marks) in r.headings.iter().enumerate() {
        for &(x, y, th) in marks {
            if !(x.is_finite() && y.is_finite() && th.is_finite()) {
                continue;
            }
            let (px, py) = map.map((x, y));
            // Screen y points down.
            let (sn, cs) = th.sin_cos();
            let (dx, dy) = (cs, -sn);
            let tip = (px + len * dx, py + len * dy);
            let left = (px - half * dy, py + half * dx);
            let right = (px + half * dy, py - half * dx);
            paint.convex(&[tip, left, right], colour(k))?;
        }
    }
    Ok(())
}

/// Safety circles: dashed, of radius half the distance kept, around each
/// agent's final point, in the agent's colour.
fn draw_safety_circles<DB: DrawingBackend>(
    paint: &Painter<DB>,
    map: &Mapper,
    safety: &crate::SafetyRadius,
    finals: &Finals,
    s: f64,
) -> Result<(), PlotError> {
    let thin = (1.2 * s).max(1.0);
    for &(k, (x, y)) in finals {
        let at = map.map((x, y));
        let r = map.x(x + safety.circle_radius()) - at.0;
        paint.dashed_circle(at, r, colour(k), thin)?;
    }
    Ok(())
}

/// Markers on top of all lines: desired positions (added to `occupied`),
/// then each path's end and start. Whether any start was drawn.
fn draw_markers<DB: DrawingBackend>(
    paint: &Painter<DB>,
    map: &Mapper,
    fig: &TrajectoryFigure,
    agent_runs: &[Runs],
    target_runs: &Runs,
    s: f64,
    occupied: &mut Vec<(i32, i32)>,
) -> Result<bool, PlotError> {
    let (r_start, r_end, r_desired) = (5.5 * s, 4.5 * s, 10.0 * s);
    for (k, p) in fig.desired_final.iter().enumerate() {
        if p.0.is_finite() && p.1.is_finite() {
            let at = map.map(*p);
            draw_marker(paint, at, Marker::Ring, colour(k), r_desired)?;
            occupied.push((at.0 as i32, at.1 as i32));
        }
    }
    let ends = |runs: &[Vec<(f64, f64)>]| {
        let first = runs.first().and_then(|r| r.first()).copied();
        let last = runs.last().and_then(|r| r.last()).copied();
        (first, last)
    };
    let mut has_start = false;
    let paths = agent_runs
        .iter()
        .enumerate()
        .map(|(k, runs)| (runs, colour(k)))
        .chain(std::iter::once((target_runs, BLACK)));
    for (runs, c) in paths {
        let (first, last) = ends(runs);
        if let Some(p) = last {
            draw_marker(paint, map.map(p), Marker::Square, c, r_end)?;
        }
        if let Some(p) = first {
            draw_marker(paint, map.map(p), Marker::Disc, c, r_start)?;
            has_start = true;
        }
    }
    Ok(has_start)
}

/// The legend: the agents (one by one up to [`MAX_LEGEND_AGENTS`]), the
/// target, the start and final markers, the desired positions, the robots'
/// axles and headings, the safety circles; each only when drawn.
fn legend_entries(
    fig: &TrajectoryFigure,
    robots: bool,
    has_start: bool,
    line_w: f64,
    s: f64,
) -> Vec<LegendEntry> {
    let n = fig.agents.len();
    let mut entries = Vec::new();
    if n <= MAX_LEGEND_AGENTS {
        for k in 0..n {
            entries.push(LegendEntry::new(
                format!("agent {}", k + 1),
                Swatch::Line {
                    colour: colour(k),
                    width: line_w,
                    dashed: false,
                },
            ));
        }
    } else {
        entries.push(LegendEntry::new(format!("{n} agents"), Swatch::Palette));
    }
    if !fig.target.is_empty() {
        entries.push(LegendEntry::new(
            "target",
            Swatch::Line {
                colour: BLACK,
                width: line_w,
                dashed: true,
            },
        ));
    }
    if has_start {
        entries.push(LegendEntry::new(
            "start",
            Swatch::Marker(Marker::Disc, BLACK),
        ));
        entries.push(LegendEntry::new(
            "final",
            Swatch::Marker(Marker::Square, BLACK),
        ));
    }
    if !fig.desired_final.is_empty() {
        entries.push(LegendEntry::new(
            "desired",
            Swatch::Marker(Marker::Ring, BLACK),
        ));
    }
    if robots {
        entries.push(LegendEntry::new(
            "axle (dashed), heading ▲",
            Swatch::Line {
                colour: BLACK,
                width: (1.0 * s).max(0.8),
                dashed: true,
            },
        ));
    }
    if let Some(safety) = &fig.safety {
        entries.push(LegendEntry::new(safety.label(), Swatch::DashedRing(BLACK)));
    }
    entries
}
