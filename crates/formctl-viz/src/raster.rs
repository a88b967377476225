//! SVG to pixels: every PNG figure and every animation frame is an SVG
//! document rasterised here by resvg (usvg parses, tiny-skia paints,
//! anti-aliased), with text in the embedded DejaVu Sans, registered in a
//! private font database as the `sans-serif` family. No system font is
//! looked up, so the same SVG gives the same pixels on every machine.

use std::sync::{Arc, OnceLock};

use ab_glyph::{Font, FontRef, ScaleFont};
use resvg::tiny_skia;
use resvg::usvg;

/// The embedded DejaVu Sans font (see `assets/DejaVu-LICENSE.txt`).
pub(crate) static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font family every SVG written by this crate names first; the
/// generic `sans-serif` follows for viewers without it.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// A rasterisation failure (the SVG did not parse, or the size is unusable).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot rasterise the SVG: {0}")]
pub struct RasterError(pub String);

fn font_db() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(DEJAVU_SANS.to_vec());
        db.set_sans_serif_family(FONT_FAMILY);
        Arc::new(db)
    })
    .clone()
}

pub(crate) fn options() -> usvg::Options<'static> {
    usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        fontdb: font_db(),
        ..usvg::Options::default()
    }
}

/// The embedded font for measuring text, or `None` if it does not parse
/// (it does; the figure tests render text).
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(DEJAVU_SANS).ok())
        .as_ref()
}

/// Advance width, in pixels, of `text` set in DejaVu Sans at an em size of
/// `em` pixels (the SVG `font-size`), kerning included.
pub fn text_advance(text: &str, em: f64) -> f64 {
    let Some(font) = font() else {
        return 0.55 * em * text.chars().count() as f64;
    };
    // ab_glyph scales by the height ascent - descent; an em is
    // units_per_em of its units.
    let units_per_em = font.units_per_em().unwrap_or(2048.0);
    let scaled = font.as_scaled(em as f32 * font.height_unscaled() / units_per_em);
    let mut width = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            width += scaled.kern(p, id);
        }
        width += scaled.h_advance(id);
        prev = Some(id);
    }
    f64::from(width)
}

/// Rasterises `svg` to `width` x `height` pixels on a white background
/// (the document is scaled to fill the image); returns RGB bytes, rows top
/// to bottom.
pub fn svg_to_rgb(svg: &str, width: u32, height: u32) -> Result<Vec<u8>, RasterError> {
    let pixmap = svg_to_pixmap(svg, width, height)?;
    // Opaque white underneath, so every pixel is opaque and its
    // premultiplied colour is its colour.
    Ok(pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect())
}

fn svg_to_pixmap(svg: &str, width: u32, height: u32) -> Result<tiny_skia::Pixmap, RasterError> {
    let tree = usvg::Tree::from_str(svg, &options()).map_err(|e| RasterError(e.to_string()))?;
    let mut pixmap = tiny_skia::Pixmap::new(width, height)
        .ok_or_else(|| RasterError(format!("image size {width}x{height} is not usable")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let size = tree.size();
    let transform = tiny_skia::Transform::from_scale(
        width as f32 / size.width(),
        height as f32 / size.height(),
    );
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    Ok(pixmap)
}

/// Encodes RGB bytes (`width * height * 3`, rows top to bottom) as a PNG
/// file's bytes, through the `png` crate with fixed settings, so the same
/// pixels always give the same bytes.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, RasterError> {
    if rgb.len() != width as usize * height as usize * 3 {
        return Err(RasterError(format!(
            "{} bytes do not make a {width}x{height} RGB image",
            rgb.len()
        )));
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Balanced);
        encoder.set_filter(png::Filter::Adaptive);
        let mut writer = encoder
            .write_header()
            .map_err(|e| RasterError(e.to_string()))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| RasterError(e.to_string()))?;
        writer.finish().map_err(|e| RasterError(e.to_string()))?;
    }
    Ok(out)
}
