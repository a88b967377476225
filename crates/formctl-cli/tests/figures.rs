//! The figures of a real run: the trajectory figure puts each agent's
//! final marker, in that agent's colour, where the agent ended (through one
//! equal-scale, y-up map of the plane, the same for every agent and the
//! target), and the PNG shows that colour there.
//!
//! (Written against today's plotters output: the final markers are the
//! SVG's `<rect>` squares. When the figures move to formctl-viz, keep the
//! check: marker positions against the data's final positions through one
//! fitted map, and the decoded PNG's pixel at each.)

use crate::claims::Trajectory;
use crate::common::*;
use formctl_viz::plot::PALETTE;

/// `<rect>` elements of an SVG: `(x, y, width, height, fill)`.
fn rects(svg: &str) -> Vec<(f64, f64, f64, f64, String)> {
    let attr = |el: &str, name: &str| -> Option<String> {
        let key = format!(" {name}=\"");
        let at = el.find(&key)? + key.len();
        Some(el[at..at + el[at..].find('"')?].to_string())
    };
    svg.split("<rect")
        .skip(1)
        .filter_map(|el| {
            let el = &el[..el.find('>')?];
            let num = |n: &str| attr(el, n)?.parse::<f64>().ok();
            Some((
                num("x")?,
                num("y")?,
                num("width")?,
                num("height")?,
                attr(el, "fill")?,
            ))
        })
        .collect()
}

fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02X}{g:02X}{b:02X}")
}

/// The SVG's `viewBox` width over its `width`: SVG units per PNG pixel.
fn svg_units_per_pixel(svg: &str, png_width: u32) -> f64 {
    let at = svg.find("viewBox=\"").expect("no viewBox") + 9;
    let vb: Vec<f64> = svg[at..at + svg[at..].find('"').unwrap()]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    vb[2] / f64::from(png_width)
}

#[test]
#[allow(clippy::needless_range_loop)]
fn final_markers_sit_at_the_final_positions_in_each_agents_colour() {
    let s = Scratch::new("figures");
    let dir = s.path("out");
    formctl(&[
        "run".as_ref(),
        shipped("paper-continuous").as_os_str(),
        "--set".as_ref(),
        "simulation.duration=20".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
    .expect_code(0);
    let n = 7;
    let tr = Trajectory::read(&dir.join("trajectory.csv"), n);
    let last = tr.t.len() - 1;
    let svg = std::fs::read_to_string(dir.join("trajectories.svg")).unwrap();
    let png_bytes = std::fs::read(dir.join("trajectories.png")).unwrap();
    let mut decoder = png::Decoder::new(std::io::Cursor::new(png_bytes.as_slice()));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().expect("a frame size")];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("PNG colour type {other:?}"),
    };
    let units = svg_units_per_pixel(&svg, info.width);

    // The end markers: the one square of each agent's colour (black for
    // the target), all of one size.
    let all = rects(&svg);
    let mut marks: Vec<Mark> = Vec::new();
    for k in 0..=n {
        let (colour, data) = if k < n {
            (PALETTE[k], tr.agents[last][k])
        } else {
            ((0, 0, 0), tr.target[last])
        };
        let mine: Vec<_> = all
            .iter()
            .filter(|r| r.4 == hex(colour) && r.2 == r.3 && r.2 < 60.0)
            .collect();
        let r = match mine.as_slice() {
            [r] => *r,
            // Black: the target's end marker and the legend's "final"
            // swatch; the marker is the one of the agents' size.
            many if k == n => many
                .iter()
                .find(|r| r.2 == marks_size(&marks))
                .copied()
                .expect("no black end marker of the agents' size"),
            other => panic!("agent {}: {} squares of its colour", k + 1, other.len()),
        };
        marks.push((data, (r.0 + r.2 / 2.0, r.1 + r.3 / 2.0), colour, r.2));
    }

    // One map for all: u = a + s x, v = b - s y (equal axes, y up), by
    // least squares, then every marker within two SVG units of it.
    let m = marks.len() as f64;
    let (mx, my) = (
        marks.iter().map(|p| p.0.x).sum::<f64>() / m,
        marks.iter().map(|p| p.0.y).sum::<f64>() / m,
    );
    let (mu, mv) = (
        marks.iter().map(|p| p.1.0).sum::<f64>() / m,
        marks.iter().map(|p| p.1.1).sum::<f64>() / m,
    );
    let num: f64 = marks
        .iter()
        .map(|p| (p.0.x - mx) * (p.1.0 - mu) - (p.0.y - my) * (p.1.1 - mv))
        .sum();
    let den: f64 = marks
        .iter()
        .map(|p| (p.0.x - mx).powi(2) + (p.0.y - my).powi(2))
        .sum();
    let scale = num / den;
    assert!(scale > 0.0, "the map flips an axis");
    let map = |x: f64, y: f64| (mu + scale * (x - mx), mv - scale * (y - my));
    for (k, (data, centre, colour, _)) in marks.iter().enumerate() {
        let (u, v) = map(data.x, data.y);
        let off = (u - centre.0).hypot(v - centre.1);
        assert!(
            off < 2.0,
            "{}: marker at {centre:?}, the final position maps to ({u}, {v})",
            if k < n {
                format!("agent {}", k + 1)
            } else {
                "target".into()
            }
        );
        // The PNG shows the colour at that place.
        if k < n {
            let (px, py) = ((u / units).round() as usize, (v / units).round() as usize);
            let at = (py * info.width as usize + px) * channels;
            let got = (buf[at], buf[at + 1], buf[at + 2]);
            assert_eq!(got, *colour, "agent {}: PNG pixel ({px}, {py})", k + 1);
        }
    }
    // The map spans the data: the agents' spread is hundreds of pixels.
    assert!(scale / units > 50.0, "{} pixels per unit", scale / units);
}

/// A final marker: the data point, the SVG centre, the colour, the size.
type Mark = (formctl_core::Vec2, (f64, f64), (u8, u8, u8), f64);

/// The agents' marker size (the first marker found).
fn marks_size(marks: &[Mark]) -> f64 {
    marks.first().map(|m| m.3).expect("agents first")
}
