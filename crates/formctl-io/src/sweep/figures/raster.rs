//! SVG to PNG for the sweep figures: resvg (usvg parses, tiny-skia paints)
//! with the embedded DejaVu Sans as the only font, then the `png` crate
//! with fixed settings, so the same SVG gives the same bytes everywhere.
//!
//! (formctl-viz has the same rasteriser; when the sweep figures move there
//! this module is replaced by its `svg_to_rgb` and `encode_png`.)

use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

/// The embedded DejaVu Sans font (see `assets/DejaVu-LICENSE.txt`).
pub(crate) static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

fn options() -> usvg::Options<'static> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let db = DB
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(DEJAVU_SANS.to_vec());
            db.set_sans_serif_family("DejaVu Sans");
            Arc::new(db)
        })
        .clone();
    usvg::Options {
        font_family: "DejaVu Sans".to_string(),
        fontdb: db,
        ..usvg::Options::default()
    }
}

/// Rasterises `svg` at its own size on white and encodes it as PNG (RGB,
/// 8 bits).
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    let tree = usvg::Tree::from_str(svg, &options()).map_err(|e| e.to_string())?;
    let size = tree.size().to_int_size();
    let (w, h) = (size.width(), size.height());
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| format!("image size {w}x{h} is not usable"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Balanced);
        encoder.set_filter(png::Filter::Adaptive);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(&rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
