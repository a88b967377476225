//! Figures in the style of the paper's Fig. 2, written as PNG or SVG.
//!
//! Three figures, each described by a plain-data struct (no simulator types):
//!
//! * [`TrajectoryFigure`]: trajectories in the plane (Fig. 2(a)/(c)), drawn
//!   with equal axes;
//! * [`ErrorFigure`]: radial errors, spacing errors and pairwise distances
//!   against time, three stacked panels sharing the time axis
//!   (Fig. 2(b)/(d));
//! * [`TopologyFigure`]: the measurement graph, an arrow per edge in the
//!   direction information flows (from the measured agent to the measuring
//!   one).
//!
//! [`draw_trajectories`], [`draw_errors`] and [`draw_topology`] write a file
//! at the default size ([`TRAJECTORY_SIZE`], [`ERROR_SIZE`],
//! [`TOPOLOGY_SIZE`]); the `render_*_rgb` and `render_*_svg` functions draw
//! into memory at any size instead.
//!
//! Every figure is drawn once, as SVG, through plotters' SVG back end; the
//! PNG is that SVG rasterised by resvg ([`crate::raster`]), so the two are
//! the same picture. Text is set in DejaVu Sans, embedded in the crate:
//! laid out with its metrics, named in the SVG as `font-family="DejaVu
//! Sans, sans-serif"`, and rendered from the embedded file in the PNG, so
//! no system font is involved. [`Figure`] holds a drawn figure and writes
//! either format; the `render_*` functions draw one at any size.
//!
//! Data are taken as given: non-finite values (NaN, ±inf) are skipped (a
//! polyline is broken at them), and long series are decimated for drawing to
//! at most [`MAX_DRAWN_POINTS`] points each (time series keep each bucket's
//! minimum and maximum, so peaks survive).

pub(crate) mod axes;
pub(crate) mod common;
mod errors;
pub(crate) mod shapes;
mod topology;
mod trajectory;
mod wheels;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::raster;

pub use common::{MAX_DRAWN_POINTS, PALETTE};

/// Pixel size (width, height) of the trajectory figure written by [`draw_trajectories`].
pub const TRAJECTORY_SIZE: (u32, u32) = (900, 900);
/// Pixel size (width, height) of the error figure written by [`draw_errors`].
pub const ERROR_SIZE: (u32, u32) = (1000, 1100);
/// Pixel size (width, height) of the topology figure written by [`draw_topology`].
pub const TOPOLOGY_SIZE: (u32, u32) = (700, 700);

/// Output formats written for each figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// Portable Network Graphics, a raster image (RGB, 8 bits per channel).
    Png,
    /// Scalable Vector Graphics; text stays text.
    Svg,
}

impl ImageFormat {
    /// Both formats, PNG first.
    pub const ALL: [ImageFormat; 2] = [ImageFormat::Png, ImageFormat::Svg];

    /// The usual file extension, without the dot: `"png"` or `"svg"`.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Svg => "svg",
        }
    }
}

/// Fig. 2(a)/(c) of the paper: trajectories in the plane.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryFigure<'a> {
    /// Title drawn above the plot (may be empty).
    pub title: &'a str,
    /// One polyline per agent (agent k+1 is index k), global frame, in time order.
    pub agents: &'a [Vec<(f64, f64)>],
    /// The target's path (agent 0).
    pub target: &'a [(f64, f64)],
    /// Desired formation positions placed around the target's final position
    /// (absolute coordinates), one per agent (index k is agent k+1); drawn as
    /// hollow markers so the reader sees where agents should be. May be empty.
    pub desired_final: &'a [(f64, f64)],
    /// A barrier certificate's safety distance: a dashed circle of radius
    /// half of it around each agent's final point (two circles touch when
    /// the pair is exactly at the distance); `None` without a barrier.
    pub safety: Option<crate::SafetyRadius>,
}

/// What a trajectory figure adds for unicycles: the axles' paths (drawn
/// thin and dashed beside the controlled points') and the headings, as
/// small oriented triangles at regular times.
#[derive(Debug, Clone, Copy)]
pub struct RobotOverlay<'a> {
    /// One axle polyline per robot, in time order.
    pub axles: &'a [Vec<(f64, f64)>],
    /// Per robot: `(x, y, theta)` of the axle at the instants to mark.
    pub headings: &'a [Vec<(f64, f64, f64)>],
}

/// One panel of the wheel-speed figure.
#[derive(Debug, Clone)]
pub struct WheelPanel {
    /// The caption above the panel.
    pub caption: String,
    /// `(label, values)`, one value per entry of `t`.
    pub series: Vec<(String, Vec<f64>)>,
    /// Values drawn as dashed horizontal lines (the limits; infinite ones
    /// are skipped).
    pub limits: Vec<f64>,
}

/// Unicycles' actuators over time (`wheel_speeds.{png,svg}`).
#[derive(Debug, Clone, Copy)]
pub struct WheelSpeedFigure<'a> {
    /// Title drawn above the panels.
    pub title: &'a str,
    /// Times (s).
    pub t: &'a [f64],
    /// The panels, top to bottom.
    pub panels: &'a [WheelPanel],
}

/// The wheel-speed figure's size in pixels.
pub const WHEEL_SPEED_SIZE: (u32, u32) = (1000, 800);

/// Draws the wheel-speed figure at `width` x `height` pixels.
pub fn render_wheel_speeds(
    fig: &WheelSpeedFigure,
    width: u32,
    height: u32,
) -> Result<Figure, PlotError> {
    figure(wheels::FIGURE, (width, height), &|root| {
        wheels::draw(fig, root)
    })
}

/// Draws the trajectory figure with the unicycles' axles and headings.
pub fn render_robot_trajectories(
    fig: &TrajectoryFigure,
    robots: &RobotOverlay,
    width: u32,
    height: u32,
) -> Result<Figure, PlotError> {
    figure(trajectory::FIGURE, (width, height), &|root| {
        trajectory::draw_with(fig, Some(robots), root)
    })
}

/// Fig. 2(b)/(d): three stacked panels against time.
///
/// Every series (and `min_pair` when non-empty) must have one value per
/// entry of `t`.
#[derive(Debug, Clone, Copy)]
pub struct ErrorFigure<'a> {
    /// Title drawn above the panels (may be empty).
    pub title: &'a str,
    /// Sample times (s), shared by every series.
    pub t: &'a [f64],
    /// Radial errors `rho_i - R_i`, one series per agent (label e.g. "agent 3").
    pub radial: &'a [(String, Vec<f64>)],
    /// Spacing errors `alphahat_ij - d_ij` (radians), one per edge (label e.g. "1→2").
    pub spacing: &'a [(String, Vec<f64>)],
    /// Pairwise distances `|p_i - p_j|`, one per pair (label e.g. "1–2"); may
    /// be empty for large swarms, then the panel shows `min_pair` only.
    pub pairs: &'a [(String, Vec<f64>)],
    /// The minimum pairwise distance at each time. When empty and `pairs` is
    /// not, it is computed from `pairs`; it is drawn as a bold black line and
    /// its smallest value is quoted in the panel's caption.
    pub min_pair: &'a [f64],
}

/// The measurement graph.
///
/// Agents are drawn at `positions` (e.g. the desired formation, target at
/// the origin), an arrow for each edge drawn FROM the measured agent j TO the
/// measuring agent i (information flow, the paper's edge (j, i)), with weight
/// labels when the weights are not all 1, and the target (agent 0) as a
/// distinct marker at `target`.
#[derive(Debug, Clone, Copy)]
pub struct TopologyFigure<'a> {
    /// Title drawn above the plot (may be empty).
    pub title: &'a str,
    /// Position of agent k+1 at index k.
    pub positions: &'a [(f64, f64)],
    /// Position of the target (agent 0).
    pub target: (f64, f64),
    /// `(i, j, a_ij)` with 0-based indices into `positions`: agent i measures agent j.
    pub edges: &'a [(usize, usize, f64)],
}

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The output file could not be written.
    #[error("cannot write figure {}: {message}", .path.display())]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        message: String,
    },
    /// The plotting library reported an error while drawing.
    #[error("drawing the {figure} figure failed: {message}")]
    Drawing {
        /// Which figure ("trajectories", "errors" or "topology").
        figure: &'static str,
        /// The underlying error.
        message: String,
    },
    /// There is nothing to draw.
    #[error("the {figure} figure has nothing to draw: {what}")]
    EmptyData {
        /// Which figure ("trajectories", "errors" or "topology").
        figure: &'static str,
        /// What is missing.
        what: String,
    },
    /// The data are inconsistent (mismatched lengths, indices out of range, zero size).
    #[error("invalid data for the {figure} figure: {message}")]
    InvalidInput {
        /// Which figure ("trajectories", "errors" or "topology").
        figure: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The embedded font could not be registered with plotters.
    #[error("the embedded DejaVu Sans font could not be registered with plotters")]
    Font,
    /// The SVG could not be rasterised.
    #[error("rasterising the {figure} figure failed: {message}")]
    Raster {
        /// Which figure.
        figure: &'static str,
        /// The underlying error.
        message: String,
    },
}

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" family, once
/// per process (plotters measures text with it).
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, raster::DEJAVU_SANS).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Draws a figure on an SVG back end whose lifetime is chosen by the caller.
pub(crate) type SvgDraw<'f> =
    dyn for<'b> Fn(&DrawingArea<SVGBackend<'b>, Shift>) -> Result<(), PlotError> + 'f;

fn check_size(figure: &'static str, width: u32, height: u32) -> Result<(), PlotError> {
    if width < 100 || height < 100 || width > 20_000 || height > 20_000 {
        return Err(PlotError::InvalidInput {
            figure,
            message: format!("image size {width}x{height} outside 100..=20000 pixels"),
        });
    }
    Ok(())
}

/// SVG coordinates are integers in plotters; figures are drawn this many
/// times larger and scaled back by the `viewBox`, so positions have a
/// quarter-pixel resolution.
pub(crate) const SVG_OVERSAMPLING: u32 = 4;

/// The font family as the SVG names it: the embedded font first, then the
/// generic family for viewers without it.
const SVG_FONT_FAMILY: &str = "font-family=\"DejaVu Sans, sans-serif\"";

/// Draws with `draw` on an SVG surface of `width` x `height` pixels
/// (oversampled, see [`SVG_OVERSAMPLING`]) and returns the document.
pub(crate) fn render_svg_with(
    figure: &'static str,
    (width, height): (u32, u32),
    draw: &SvgDraw<'_>,
) -> Result<String, PlotError> {
    check_size(figure, width, height)?;
    ensure_font()?;
    let (w, h) = (width * SVG_OVERSAMPLING, height * SVG_OVERSAMPLING);
    let mut out = String::new();
    {
        let backend = SVGBackend::with_string(&mut out, (w, h));
        let root = backend.into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| common::drawing(figure, e))?;
    }
    let drawn = format!("<svg width=\"{w}\" height=\"{h}\"");
    if !out.starts_with(&drawn) {
        return Err(common::drawing(figure, "unexpected SVG header"));
    }
    let body = out[drawn.len()..].replace("font-family=\"sans-serif\"", SVG_FONT_FAMILY);
    Ok(format!("<svg width=\"{width}\" height=\"{height}\"{body}"))
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `bytes` to `path` through a temporary file next to it and a
/// rename, so `path` never holds a partial file.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let file_name = path
        .file_name()
        .ok_or_else(|| io_error(path, "the path has no file name"))?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir
        && !dir.is_dir()
    {
        return Err(io_error(path, "the parent directory does not exist"));
    }
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let tmp_name = format!(
        ".{}.{}-{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let tmp = match dir {
        Some(dir) => dir.join(tmp_name),
        None => PathBuf::from(tmp_name),
    };
    let result = std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| io_error(path, e));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A drawn figure: its SVG document and its pixel size. The PNG is this
/// document rasterised, so both formats show the same picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Which figure ("trajectories", "errors" or "topology").
    pub name: &'static str,
    /// The SVG document.
    pub svg: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Figure {
    /// The figure rasterised: RGB bytes (`width * height * 3`, rows top to bottom).
    pub fn to_rgb(&self) -> Result<Vec<u8>, PlotError> {
        raster::svg_to_rgb(&self.svg, self.width, self.height).map_err(|e| PlotError::Raster {
            figure: self.name,
            message: e.0,
        })
    }

    /// The figure as a PNG file's bytes (RGB, 8 bits per channel).
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        raster::encode_png(self.width, self.height, &self.to_rgb()?).map_err(|e| {
            PlotError::Raster {
                figure: self.name,
                message: e.0,
            }
        })
    }

    /// Writes the figure to exactly `path` (whatever its extension) in `format`.
    pub fn write(&self, path: &Path, format: ImageFormat) -> Result<(), PlotError> {
        match format {
            ImageFormat::Png => write_atomically(path, &self.to_png()?),
            ImageFormat::Svg => write_atomically(path, self.svg.as_bytes()),
        }
    }
}

fn figure(
    name: &'static str,
    (width, height): (u32, u32),
    draw: &SvgDraw<'_>,
) -> Result<Figure, PlotError> {
    Ok(Figure {
        name,
        svg: render_svg_with(name, (width, height), draw)?,
        width,
        height,
    })
}

/// Draws the trajectory figure (Fig. 2(a)/(c)) at `width` x `height` pixels.
pub fn render_trajectories(
    fig: &TrajectoryFigure,
    width: u32,
    height: u32,
) -> Result<Figure, PlotError> {
    figure(trajectory::FIGURE, (width, height), &|root| {
        trajectory::draw(fig, root)
    })
}

/// Draws the error figure (Fig. 2(b)/(d)) at `width` x `height` pixels.
pub fn render_errors(fig: &ErrorFigure, width: u32, height: u32) -> Result<Figure, PlotError> {
    figure(errors::FIGURE, (width, height), &|root| {
        errors::draw(fig, root)
    })
}

/// Draws the measurement-graph figure at `width` x `height` pixels.
pub fn render_topology(fig: &TopologyFigure, width: u32, height: u32) -> Result<Figure, PlotError> {
    figure(topology::FIGURE, (width, height), &|root| {
        topology::draw(fig, root)
    })
}

/// Draws the trajectory figure into an RGB buffer (`width * height * 3`
/// bytes, rows top to bottom), as it is written to a PNG file.
pub fn render_trajectories_rgb(
    fig: &TrajectoryFigure,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, PlotError> {
    render_trajectories(fig, width, height)?.to_rgb()
}

/// Draws the trajectory figure as an SVG document.
pub fn render_trajectories_svg(
    fig: &TrajectoryFigure,
    width: u32,
    height: u32,
) -> Result<String, PlotError> {
    Ok(render_trajectories(fig, width, height)?.svg)
}

/// Writes the trajectory figure (Fig. 2(a)/(c)) to `path` at [`TRAJECTORY_SIZE`].
///
/// The file is written at exactly `path`, whatever its extension.
pub fn draw_trajectories(
    fig: &TrajectoryFigure,
    path: &Path,
    format: ImageFormat,
) -> Result<(), PlotError> {
    let (w, h) = TRAJECTORY_SIZE;
    render_trajectories(fig, w, h)?.write(path, format)
}

/// Draws the error figure into an RGB buffer (`width * height * 3` bytes,
/// rows top to bottom), as it is written to a PNG file.
pub fn render_errors_rgb(fig: &ErrorFigure, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    render_errors(fig, width, height)?.to_rgb()
}

/// Draws the error figure as an SVG document.
pub fn render_errors_svg(fig: &ErrorFigure, width: u32, height: u32) -> Result<String, PlotError> {
    Ok(render_errors(fig, width, height)?.svg)
}

/// Writes the error figure (Fig. 2(b)/(d)) to `path` at [`ERROR_SIZE`].
///
/// The file is written at exactly `path`, whatever its extension.
pub fn draw_errors(fig: &ErrorFigure, path: &Path, format: ImageFormat) -> Result<(), PlotError> {
    let (w, h) = ERROR_SIZE;
    render_errors(fig, w, h)?.write(path, format)
}

/// Draws the topology figure into an RGB buffer (`width * height * 3`
/// bytes, rows top to bottom), as it is written to a PNG file.
pub fn render_topology_rgb(
    fig: &TopologyFigure,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, PlotError> {
    render_topology(fig, width, height)?.to_rgb()
}

/// Draws the topology figure as an SVG document.
pub fn render_topology_svg(
    fig: &TopologyFigure,
    width: u32,
    height: u32,
) -> Result<String, PlotError> {
    Ok(render_topology(fig, width, height)?.svg)
}

/// Writes the measurement-graph figure to `path` at [`TOPOLOGY_SIZE`].
///
/// The file is written at exactly `path`, whatever its extension.
pub fn draw_topology(
    fig: &TopologyFigure,
    path: &Path,
    format: ImageFormat,
) -> Result<(), PlotError> {
    let (w, h) = TOPOLOGY_SIZE;
    render_topology(fig, w, h)?.write(path, format)
}
