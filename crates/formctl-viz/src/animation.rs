//! `animation.gif`: the run as a short clip.
//!
//! Each frame shows the agents (discs in their colours) with fading trails,
//! the target (black square) and its whole path (dashed), the desired
//! formation as a ghost around the target (hollow rings, laid over the
//! agents with the best-fitting rotation, see [`RunData::ghost_rotation`]),
//! and a time stamp. Unicycles ([`RunData::robots`]) are triangles
//! pointing along their headings, centred on their controlled points (the
//! agents' positions, which the trails and every metric are of); a barrier
//! certificate ([`RunData::safety`]) adds a dashed circle of radius half
//! the safety distance around every agent, so that two circles touch when
//! their pair is exactly at it. A legend then says both. Frames are SVG documents rasterised by resvg, as the
//! figures are: the static part (grid, ticks, the target's path) once,
//! then every frame's moving part over it.
//!
//! Encoding is reproducible: a fixed palette (32 greys and 22 tints of each
//! of the ten agent colours over white) with nearest-colour mapping and no
//! dithering, and each frame stored as the rectangle that changed since
//! the previous one (unchanged pixels transparent). The same run and
//! settings give the same bytes.
//!
//! Frame `k` of `F` shows the last record at or before
//! `t_0 + k (t_end - t_0) / (F - 1)`; `F = min(fps * seconds, records)`.
//! GIF stores delays in hundredths of a second, so the delay is
//! `round(100 / fps)` centiseconds.

use std::path::Path;

use formctl_core::Vec2;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use rayon::prelude::*;
use resvg::tiny_skia;
use resvg::usvg;

use crate::plot::axes::{Axes, draw_axes, draw_frame, nice_step};
use crate::plot::common::{
    Bounds, LegendEntry, Mapper, PALETTE, PixelRect, Swatch, colour, dash_pattern, draw_legend,
    equal_aspect, font, scaled,
};
use crate::plot::shapes::Painter;
use crate::plot::{PlotError, SvgDraw, render_svg_with, write_atomically};
use crate::raster;
use crate::run::{RunData, RunDataError};

/// Default frames per second.
pub const DEFAULT_FPS: u32 = 20;
/// Default clip length (s).
pub const DEFAULT_SECONDS: f64 = 15.0;
/// Default size: the longer side of the frame, in pixels.
pub const DEFAULT_SIZE: u32 = 640;
/// Allowed frame rates.
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=50;
/// Allowed clip lengths (s).
pub const SECONDS_RANGE: std::ops::RangeInclusive<f64> = 0.5..=300.0;
/// Allowed sizes (px).
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 160..=2000;
/// The shorter side of a frame is at least this many pixels.
pub const MIN_SIDE: u32 = 120;
/// At most this many agents are drawn (every k-th beyond); the frame says so.
pub const MAX_ANIMATED_AGENTS: usize = 1000;
/// Trails are drawn only when at most this many agents are shown.
pub const MAX_TRAILED_AGENTS: usize = 200;
/// The trail covers this fraction of the run's duration.
pub const TRAIL_FRACTION: f64 = 0.12;

/// How the clip is made (`[output]` in a scenario file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimationSettings {
    /// Frames per second (`output.fps`).
    pub fps: u32,
    /// Length of the clip in seconds (`output.animation_seconds`); shorter
    /// when the run has fewer records than frames.
    pub seconds: f64,
    /// The longer side of the frame in pixels (`output.animation_size`);
    /// the other follows the arena's aspect, at least half as long.
    pub size: u32,
}

impl Default for AnimationSettings {
    fn default() -> Self {
        Self {
            fps: DEFAULT_FPS,
            seconds: DEFAULT_SECONDS,
            size: DEFAULT_SIZE,
        }
    }
}

impl AnimationSettings {
    /// Checks every setting against its range; errors name the setting.
    pub fn validate(&self) -> Result<(), AnimationError> {
        let bad = |setting: &'static str, message: String| {
            Err(AnimationError::Settings { setting, message })
        };
        if !FPS_RANGE.contains(&self.fps) {
            return bad(
                "fps",
                format!("must be a whole number in 1..=50, got {}", self.fps),
            );
        }
        if !(self.seconds.is_finite() && SECONDS_RANGE.contains(&self.seconds)) {
            return bad(
                "animation_seconds",
                format!("must be in 0.5..=300 s, got {}", self.seconds),
            );
        }
        if !SIZE_RANGE.contains(&self.size) {
            return bad(
                "animation_size",
                format!("must be a whole number in 160..=2000 px, got {}", self.size),
            );
        }
        Ok(())
    }

    /// The delay between frames in hundredths of a second.
    pub fn delay_cs(&self) -> u16 {
        (100.0 / f64::from(self.fps.max(1))).round().max(1.0) as u16
    }
}

/// What was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnimationStats {
    /// Frames in the clip.
    pub frames: usize,
    /// Frame width (px).
    pub width: u32,
    /// Frame height (px).
    pub height: u32,
    /// Length of the clip (s): frames times the stored delay.
    pub duration_s: f64,
    /// Size of the GIF (bytes).
    pub bytes: usize,
    /// Agents drawn (every `stride`-th of the run's agents).
    pub agents_shown: usize,
}

/// Why the animation could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnimationError {
    /// A setting is out of range (`setting` is the `[output]` key).
    #[error("output.{setting}: {message}")]
    Settings {
        /// The key, without the `output.` prefix.
        setting: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The run data are inconsistent.
    #[error(transparent)]
    Data(#[from] RunDataError),
    /// Drawing a frame failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Encoding failed.
    #[error("encoding the GIF failed: {0}")]
    Encode(String),
    /// The file could not be written.
    #[error("cannot write `{}`: {message}", .path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What the system said.
        message: String,
    },
}

const FIGURE: &str = "animation";

/// The arena and what is drawn in it, shared by every frame.
struct Layout {
    width: u32,
    height: u32,
    x: (f64, f64),
    y: (f64, f64),
    shown: Vec<usize>,
    trails: bool,
    trail_s: f64,
    frames: Vec<usize>,
}

fn finite(p: Vec2) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

fn layout(run: &RunData, settings: &AnimationSettings) -> Result<Layout, AnimationError> {
    let mut b = Bounds::default();
    for &p in run.positions.iter().chain(run.target) {
        b.include((p.x, p.y));
    }
    if b.is_empty() {
        return Err(RunDataError("no finite position".into()).into());
    }
    // The safety circles fit in the arena.
    if let Some(safety) = &run.safety {
        let r = safety.circle_radius();
        let (lo, hi) = ((b.xmin - r, b.ymin - r), (b.xmax + r, b.ymax + r));
        b.include(lo);
        b.include(hi);
    }
    // The ghost lies around the target, at most max |q_i| from it.
    let reach = run
        .formation
        .iter()
        .map(|q| q.norm())
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    for &p in run.target.iter().filter(|p| finite(**p)) {
        b.include((p.x - reach, p.y - reach));
        b.include((p.x + reach, p.y + reach));
    }
    let (w, h) = (b.xmax - b.xmin, b.ymax - b.ymin);
    let aspect = if w > 0.0 && h > 0.0 && (w / h).is_finite() {
        (w / h).clamp(0.5, 2.0)
    } else {
        1.0
    };
    let size = f64::from(settings.size);
    // Room for the header line and the axes around the arena.
    let (width, height) = if aspect >= 1.0 {
        (size, (size / aspect + 0.08 * size).min(size))
    } else {
        ((size * aspect + 0.08 * size).min(size), size)
    };
    // The shorter side is at least MIN_SIDE pixels, so that the smallest
    // size still has room for its header and tick labels.
    let (width, height) = (
        (width.round() as u32).max(MIN_SIDE),
        (height.round() as u32).max(MIN_SIDE),
    );
    let stride = run.agents.div_ceil(MAX_ANIMATED_AGENTS).max(1);
    let shown: Vec<usize> = (0..run.agents).step_by(stride).collect();
    let frames_wanted = (f64::from(settings.fps) * settings.seconds)
        .round()
        .max(1.0) as usize;
    let n = run.len();
    let count = frames_wanted.min(n).max(1);
    let (t0, t1) = (run.t[0], run.t[n - 1]);
    let frames = (0..count)
        .map(|k| {
            if count == 1 {
                n - 1
            } else {
                run.record_at(t0 + (t1 - t0) * k as f64 / (count - 1) as f64)
            }
        })
        .collect();
    Ok(Layout {
        width,
        height,
        x: (b.xmin, b.xmax),
        y: (b.ymin, b.ymax),
        trails: shown.len() <= MAX_TRAILED_AGENTS,
        shown,
        trail_s: TRAIL_FRACTION * (t1 - t0),
        frames,
    })
}

/// The plotting rectangle and data mapping of a frame (oversampled pixels).
fn arena<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lay: &Layout,
) -> (PixelRect, Mapper, f64, (f64, f64), (f64, f64)) {
    let (w, h) = root.dim_in_pixel();
    // Sizes below are pixels of a 640-pixel-wide frame.
    let s = f64::from(w.max(h)) / 640.0;
    let plot = PixelRect {
        x0: (46.0 * s) as i32,
        y0: (30.0 * s) as i32,
        x1: w as i32 - (12.0 * s) as i32,
        y1: h as i32 - (26.0 * s) as i32,
    };
    let b = Bounds {
        xmin: lay.x.0,
        xmax: lay.x.1,
        ymin: lay.y.0,
        ymax: lay.y.1,
    };
    let (xr, yr) = equal_aspect(&b, 0.04, plot.width(), plot.height());
    (plot, Mapper::new(plot, xr, yr), s, xr, yr)
}

/// The static part: white, grid, ticks, the target's whole path, the frame.
fn draw_background<DB: DrawingBackend>(
    run: &RunData,
    lay: &Layout,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    root.fill(&WHITE)
        .map_err(|e| crate::plot::common::drawing(FIGURE, e))?;
    let (plot, map, s, xr, yr) = arena(root, lay);
    let paint = Painter::new(root, FIGURE, s);
    let step = nice_step((xr.1 - xr.0).max(yr.1 - yr.0), 8);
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
            x_name: None,
            y_name: None,
            label_size: scaled(13.0, s),
            name_size: scaled(14.0, s),
            scale: s,
        },
    )?;
    let path: Vec<(f64, f64)> = run
        .target
        .iter()
        .filter(|p| finite(**p))
        .map(|p| map.map((p.x, p.y)))
        .collect();
    let w = scaled(1.5, s);
    paint.polyline(&path, RGBColor(150, 150, 150), w, Some(dash_pattern(w)))?;
    draw_frame(&paint, plot)?;
    draw_robot_legend(run, lay, &paint, plot, &map, s)?;
    paint.text(
        run.title,
        (plot.x0, (15.0 * s) as i32),
        &font(scaled(15.0, s)),
        (HPos::Left, VPos::Center),
    )
}

/// The legend of what unicycles and a barrier add (nothing otherwise), in
/// the corner of the arena the agents visit least.
fn draw_robot_legend<DB: DrawingBackend>(
    run: &RunData,
    lay: &Layout,
    paint: &Painter<'_, DB>,
    plot: PixelRect,
    map: &Mapper,
    s: f64,
) -> Result<(), PlotError> {
    let mut entries = Vec::new();
    if run.robots.is_some() {
        entries.push(LegendEntry::new(
            "robot's heading, at its controlled point",
            Swatch::Robot(BLACK),
        ));
    }
    if let Some(safety) = &run.safety {
        entries.push(LegendEntry::new(safety.label(), Swatch::DashedRing(BLACK)));
    }
    if entries.is_empty() {
        return Ok(());
    }
    // Where the shown agents go, at up to 4000 records.
    let every = run.len().div_ceil(4000).max(1);
    let occupied: Vec<(i32, i32)> = (0..run.len())
        .step_by(every)
        .flat_map(|r| lay.shown.iter().map(move |&i| run.position(r, i)))
        .filter(|p| finite(*p))
        .map(|p| {
            let (x, y) = map.map((p.x, p.y));
            (x as i32, y as i32)
        })
        .collect();
    draw_legend(paint, plot, &entries, &occupied, scaled(12.0, s))
}

/// The moving part of the frame showing record `r`, on a transparent surface.
fn draw_frame_overlay<DB: DrawingBackend>(
    run: &RunData,
    lay: &Layout,
    r: usize,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    let (plot, map, s, _, _) = arena(root, lay);
    let paint = Painter::new(root, FIGURE, s);
    let many = lay.shown.len() > 50;
    let disc_r = if many { 2.5 * s } else { 5.5 * s };
    // Ghost: the desired formation around the target.
    let p0 = run.target[r];
    if finite(p0) && !run.formation.is_empty() {
        let theta = run.ghost_rotation(r, lay.shown.iter().copied());
        let (sn, cs) = theta.sin_cos();
        for &i in &lay.shown {
            let q = run.formation[i];
            let g = (p0.x + cs * q.x - sn * q.y, p0.y + sn * q.x + cs * q.y);
            if g.0.is_finite() && g.1.is_finite() {
                paint.ring(
                    map.map(g),
                    disc_r * 1.5,
                    colour(i).mix(0.55),
                    scaled(1.5, s),
                )?;
            }
        }
    }
    // Trails: eight pieces, fading into the past.
    if lay.trails {
        let t_now = run.t[r];
        let start = run.record_at(t_now - lay.trail_s);
        const PIECES: usize = 8;
        for &i in &lay.shown {
            let span = r - start;
            if span == 0 {
                continue;
            }
            for k in 0..PIECES {
                let a = start + span * k / PIECES;
                let b = (start + span * (k + 1) / PIECES).min(r);
                if b <= a {
                    continue;
                }
                let pts: Vec<(f64, f64)> = (a..=b)
                    .map(|q| run.position(q, i))
                    .filter(|p| finite(*p))
                    .map(|p| map.map((p.x, p.y)))
                    .collect();
                let alpha = 0.12 + 0.78 * (k + 1) as f64 / PIECES as f64;
                paint.polyline(&pts, colour(i).mix(alpha), scaled(2.0, s), None)?;
            }
        }
    }
    // Safety circles, under the agents.
    if let Some(safety) = &run.safety {
        let w = scaled(1.2, s);
        for &i in &lay.shown {
            let p = run.position(r, i);
            if finite(p) {
                let at = map.map((p.x, p.y));
                let radius = map.x(p.x + safety.circle_radius()) - at.0;
                paint.dashed_circle(at, radius, colour(i).mix(0.8), w)?;
            }
        }
    }
    // The target and the agents (robots: oriented triangles).
    if finite(p0) {
        paint.square(map.map((p0.x, p0.y)), 5.0 * s, BLACK, None)?;
    }
    for &i in &lay.shown {
        let p = run.position(r, i);
        if finite(p) {
            let edge = (!many).then_some((BLACK, s.max(1.0)));
            let at = map.map((p.x, p.y));
            match run.heading(r, i).filter(|th| th.is_finite()) {
                Some(th) => paint.robot(at, th, disc_r, colour(i), edge)?,
                None => paint.disc(at, disc_r, colour(i), edge)?,
            }
        }
    }
    // Time stamp (and what is left out), top right.
    let mut stamp = format!("t = {:.2} s", run.t[r]);
    if lay.shown.len() < run.agents {
        stamp = format!("{} of {} agents · {stamp}", lay.shown.len(), run.agents);
    }
    paint.text(
        &stamp,
        (plot.x1, (15.0 * s) as i32),
        &font(scaled(15.0, s)),
        (HPos::Right, VPos::Center),
    )
}

/// The fixed palette: 32 greys, then 22 tints of each agent colour over
/// white (index 255, the last, is the transparent "unchanged" index).
fn palette() -> Vec<[u8; 3]> {
    let mut p = Vec::with_capacity(256);
    for k in 0..32u32 {
        let v = (k * 255 / 31) as u8;
        p.push([v, v, v]);
    }
    for &(r, g, b) in &PALETTE {
        for k in 1..=22u32 {
            let a = f64::from(k) / 22.0;
            let tint = |c: u8| (255.0 - a * (255.0 - f64::from(c))).round() as u8;
            p.push([tint(r), tint(g), tint(b)]);
        }
    }
    while p.len() < 256 {
        p.push([0, 0, 0]);
    }
    p
}

const TRANSPARENT: u8 = 255;

/// Bits per channel of the colour lookup table.
const LUT_BITS: u32 = 6;

/// Nearest palette entry (squared RGB distance; ties to the lower index)
/// for every colour at [`LUT_BITS`] bits per channel, taken at the middle
/// of its cell.
fn lookup(palette: &[[u8; 3]]) -> Vec<u8> {
    let levels = 1u32 << LUT_BITS;
    let shift = 8 - LUT_BITS;
    (0..levels * levels * levels)
        .into_par_iter()
        .map(|k| {
            let c = [
                (k >> (2 * LUT_BITS)) & (levels - 1),
                (k >> LUT_BITS) & (levels - 1),
                k & (levels - 1),
            ]
            .map(|v| ((v << shift) | (1 << (shift - 1))) as i32);
            let mut best = (i32::MAX, 0u8);
            for (idx, p) in palette.iter().enumerate().take(TRANSPARENT as usize) {
                let d: i32 = (0..3).map(|j| (c[j] - i32::from(p[j])).pow(2)).sum();
                if d < best.0 {
                    best = (d, idx as u8);
                }
            }
            best.1
        })
        .collect()
}

/// Index of white in [`palette`] (the last grey).
const WHITE_INDEX: u8 = 31;

fn svg_doc(lay: &Layout, draw: &SvgDraw<'_>) -> Result<String, PlotError> {
    render_svg_with(FIGURE, (lay.width, lay.height), draw)
}

fn rasterise(svg: &str, onto: &mut tiny_skia::Pixmap) -> Result<(), PlotError> {
    let tree = usvg::Tree::from_str(svg, &raster::options()).map_err(|e| PlotError::Raster {
        figure: FIGURE,
        message: e.to_string(),
    })?;
    let size = tree.size();
    let transform = tiny_skia::Transform::from_scale(
        onto.width() as f32 / size.width(),
        onto.height() as f32 / size.height(),
    );
    resvg::render(&tree, transform, &mut onto.as_mut());
    Ok(())
}

/// Renders the clip; returns the GIF's bytes and what was made.
pub fn render_gif(
    run: &RunData,
    settings: &AnimationSettings,
) -> Result<(Vec<u8>, AnimationStats), AnimationError> {
    settings.validate()?;
    run.validate()?;
    let lay = layout(run, settings)?;
    let (w, h) = (lay.width, lay.height);
    let mut background = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| AnimationError::Encode(format!("unusable frame size {w}x{h}")))?;
    background.fill(tiny_skia::Color::WHITE);
    rasterise(
        &svg_doc(&lay, &|root| draw_background(run, &lay, root))?,
        &mut background,
    )?;
    let palette = palette();
    let lut = lookup(&palette);
    let shift = 8 - LUT_BITS;
    let index_of = |px: &[u8]| {
        if px[..3] == [255, 255, 255] {
            return WHITE_INDEX;
        }
        let c = |v: u8| usize::from(v >> shift);
        lut[(c(px[0]) << (2 * LUT_BITS)) | (c(px[1]) << LUT_BITS) | c(px[2])]
    };
    let flat: Vec<u8> = palette.iter().flatten().copied().collect();
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w as u16, h as u16, &flat)
            .map_err(|e| AnimationError::Encode(e.to_string()))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| AnimationError::Encode(e.to_string()))?;
        let delay = settings.delay_cs();
        let mut previous: Option<Vec<u8>> = None;
        // Frames are drawn in parallel, a batch at a time, and encoded in order.
        for batch in lay.frames.chunks(32) {
            let drawn: Vec<Result<Vec<u8>, PlotError>> = batch
                .par_iter()
                .map(|&r| {
                    let mut pix = background.clone();
                    rasterise(
                        &svg_doc(&lay, &|root| draw_frame_overlay(run, &lay, r, root))?,
                        &mut pix,
                    )?;
                    Ok(pix.data().chunks_exact(4).map(index_of).collect())
                })
                .collect();
            for indexed in drawn {
                let indexed = indexed?;
                let frame = changed_part(previous.as_deref(), &indexed, w, h, delay);
                enc.write_frame(&frame)
                    .map_err(|e| AnimationError::Encode(e.to_string()))?;
                previous = Some(indexed);
            }
        }
    }
    let stats = AnimationStats {
        frames: lay.frames.len(),
        width: w,
        height: h,
        duration_s: lay.frames.len() as f64 * f64::from(settings.delay_cs()) / 100.0,
        bytes: out.len(),
        agents_shown: lay.shown.len(),
    };
    Ok((out, stats))
}

/// The rectangle of `now` that differs from `before`, unchanged pixels
/// transparent (the whole frame when there is no previous one).
fn changed_part(
    before: Option<&[u8]>,
    now: &[u8],
    w: u32,
    h: u32,
    delay: u16,
) -> gif::Frame<'static> {
    let (w, h) = (w as usize, h as usize);
    let mut frame = gif::Frame {
        delay,
        dispose: gif::DisposalMethod::Keep,
        ..gif::Frame::default()
    };
    let Some(before) = before else {
        frame.width = w as u16;
        frame.height = h as u16;
        frame.buffer = now.to_vec().into();
        return frame;
    };
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w;
        for x in 0..w {
            if before[row + x] != now[row + x] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        // Nothing changed: one transparent pixel keeps the timing.
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let k = y * w + x;
            buf.push(if before[k] == now[k] {
                TRANSPARENT
            } else {
                now[k]
            });
        }
    }
    frame.left = x0 as u16;
    frame.top = y0 as u16;
    frame.width = (x1 - x0 + 1) as u16;
    frame.height = (y1 - y0 + 1) as u16;
    frame.transparent = Some(TRANSPARENT);
    frame.buffer = buf.into();
    frame
}

/// Renders the clip and writes it to `path` (through a temporary file).
pub fn write_gif(
    run: &RunData,
    settings: &AnimationSettings,
    path: &Path,
) -> Result<AnimationStats, AnimationError> {
    let (bytes, stats) = render_gif(run, settings)?;
    write_atomically(path, &bytes).map_err(|e| match e {
        PlotError::Io { path, message } => AnimationError::Io { path, message },
        other => AnimationError::Plot(other),
    })?;
    Ok(stats)
}
