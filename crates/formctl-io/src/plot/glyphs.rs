//! Horizontal glyph metrics of the embedded font, read from its TrueType
//! tables.
//!
//! plotters' `ab_glyph` text drawing puts each glyph's ink at the pen
//! position, dropping the glyph's left side bearing (it ignores the outline's
//! bounding box), so letters with a wide bearing get too little space before
//! them and too much after ("er ror"), and combining marks land beside
//! their base letter. Raster text is therefore drawn glyph by glyph at the
//! pen position plus the bearing; this module supplies the bearings (and ink
//! extents) in font units, and the scale ab_glyph uses.

use std::sync::OnceLock;

/// Ink extent of one glyph, in font units: `x_min..x_max` relative to the pen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ink {
    pub x_min: f64,
    pub x_max: f64,
}

/// The tables needed, located in the font file.
struct Face {
    data: &'static [u8],
    /// ab_glyph's "height": ascender - descender (font units).
    height: f64,
    cmap: Cmap,
    num_glyphs: u16,
    long_loca: bool,
    loca: usize,
    glyf: usize,
}

enum Cmap {
    /// Format 4 subtable at this offset.
    Segments(usize),
    /// Format 12 subtable at this offset.
    Groups(usize),
}

fn u16_at(d: &[u8], o: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*d.get(o)?, *d.get(o + 1)?]))
}

fn i16_at(d: &[u8], o: usize) -> Option<i16> {
    u16_at(d, o).map(|v| v as i16)
}

fn u32_at(d: &[u8], o: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *d.get(o)?,
        *d.get(o + 1)?,
        *d.get(o + 2)?,
        *d.get(o + 3)?,
    ]))
}

impl Face {
    fn parse(data: &'static [u8]) -> Option<Self> {
        let n = usize::from(u16_at(data, 4)?);
        let table = |tag: &[u8; 4]| -> Option<usize> {
            (0..n).find_map(|k| {
                let rec = 12 + 16 * k;
                (data.get(rec..rec + 4)? == tag)
                    .then(|| u32_at(data, rec + 8).map(|o| o as usize))
                    .flatten()
            })
        };
        let head = table(b"head")?;
        let hhea = table(b"hhea")?;
        let maxp = table(b"maxp")?;
        let (mut asc, mut desc) = (i16_at(data, hhea + 4)?, i16_at(data, hhea + 6)?);
        if let Some(os2) = table(b"OS/2") {
            // USE_TYPO_METRICS (fsSelection bit 7), as ttf-parser does.
            if u16_at(data, os2 + 62)? & (1 << 7) != 0 {
                asc = i16_at(data, os2 + 68)?;
                desc = i16_at(data, os2 + 70)?;
            }
        }
        let cmap_off = table(b"cmap")?;
        let subtables = usize::from(u16_at(data, cmap_off + 2)?);
        let mut cmap = None;
        for k in 0..subtables {
            let rec = cmap_off + 4 + 8 * k;
            let (platform, encoding) = (u16_at(data, rec)?, u16_at(data, rec + 2)?);
            let sub = cmap_off + u32_at(data, rec + 4)? as usize;
            match (platform, encoding, u16_at(data, sub)?) {
                (3, 10, 12) | (0, 4, 12) => cmap = Some(Cmap::Groups(sub)),
                (3, 1, 4) | (0, 3, 4) if cmap.is_none() => cmap = Some(Cmap::Segments(sub)),
                _ => {}
            }
        }
        Some(Self {
            data,
            height: f64::from(asc) - f64::from(desc),
            cmap: cmap?,
            num_glyphs: u16_at(data, maxp + 4)?,
            long_loca: i16_at(data, head + 50)? != 0,
            loca: table(b"loca")?,
            glyf: table(b"glyf")?,
        })
    }

    fn glyph_id(&self, c: char) -> Option<u16> {
        let d = self.data;
        let c = u32::from(c);
        match self.cmap {
            Cmap::Groups(sub) => {
                let n = u32_at(d, sub + 12)? as usize;
                (0..n).find_map(|k| {
                    let g = sub + 16 + 12 * k;
                    let (start, end) = (u32_at(d, g)?, u32_at(d, g + 4)?);
                    (start..=end)
                        .contains(&c)
                        .then(|| u32_at(d, g + 8).map(|id| (id + c - start) as u16))
                        .flatten()
                })
            }
            Cmap::Segments(sub) => {
                let c = u16::try_from(c).ok()?;
                let seg_x2 = usize::from(u16_at(d, sub + 6)?);
                let ends = sub + 14;
                let starts = ends + seg_x2 + 2;
                let deltas = starts + seg_x2;
                let ranges = deltas + seg_x2;
                for k in (0..seg_x2).step_by(2) {
                    if u16_at(d, ends + k)? < c {
                        continue;
                    }
                    let start = u16_at(d, starts + k)?;
                    if start > c {
                        return None;
                    }
                    let delta = u16_at(d, deltas + k)?;
                    let range = usize::from(u16_at(d, ranges + k)?);
                    if range == 0 {
                        return Some(c.wrapping_add(delta));
                    }
                    let at = ranges + k + range + 2 * usize::from(c - start);
                    let g = u16_at(d, at)?;
                    return (g != 0).then(|| g.wrapping_add(delta));
                }
                None
            }
        }
    }

    fn ink(&self, id: u16) -> Option<Ink> {
        if id >= self.num_glyphs {
            return None;
        }
        let d = self.data;
        let k = usize::from(id);
        let (start, end) = if self.long_loca {
            (
                u32_at(d, self.loca + 4 * k)? as usize,
                u32_at(d, self.loca + 4 * k + 4)? as usize,
            )
        } else {
            (
                2 * usize::from(u16_at(d, self.loca + 2 * k)?),
                2 * usize::from(u16_at(d, self.loca + 2 * k + 2)?),
            )
        };
        if end <= start {
            return None; // no outline (e.g. a space)
        }
        let g = self.glyf + start;
        Some(Ink {
            x_min: f64::from(i16_at(d, g + 2)?),
            x_max: f64::from(i16_at(d, g + 6)?),
        })
    }
}

fn face() -> Option<&'static Face> {
    static FACE: OnceLock<Option<Face>> = OnceLock::new();
    FACE.get_or_init(|| Face::parse(super::DEJAVU_SANS))
        .as_ref()
}

/// Pixels per font unit at plotters font size `size` (ab_glyph scales the
/// font so that ascender - descender spans `size` pixels).
pub(crate) fn px_per_unit(size: f64) -> Option<f64> {
    let f = face()?;
    (f.height > 0.0).then(|| size / f.height)
}

/// Ink extent of `c`'s glyph in font units, `None` if it has no outline or
/// the font cannot be read.
pub(crate) fn ink(c: char) -> Option<Ink> {
    let f = face()?;
    f.ink(f.glyph_id(c)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_embedded_font() {
        let f = face().expect("font parses");
        assert!(f.height > 1000.0, "height {}", f.height);
        // 'r' and 'l' have outlines starting right of the pen; space has none.
        let r = ink('r').unwrap();
        assert!(r.x_min > 0.0 && r.x_max > r.x_min, "{r:?}");
        assert!(ink(' ').is_none());
        // Greek and subscript letters are covered.
        for c in ['α', 'ρ', 'ᵢ', 'ⱼ', '→', '−'] {
            assert!(ink(c).is_some(), "{c}");
        }
        // The combining circumflex sits left of the pen (zero advance).
        let hat = ink('\u{302}').unwrap();
        assert!(hat.x_max <= 0.0, "{hat:?}");
        assert!(px_per_unit(20.0).unwrap() > 0.0);
    }
}
