//! Figures: file formats, pixels actually drawn, text through the embedded
//! font, bad input reported as errors (never panics), large data.

use std::f64::consts::TAU;
use std::path::PathBuf;

use formctl_viz::plot::{
    ERROR_SIZE, ErrorFigure, ImageFormat, MAX_DRAWN_POINTS, PALETTE, PlotError, TOPOLOGY_SIZE,
    TRAJECTORY_SIZE, TopologyFigure, TrajectoryFigure, draw_errors, draw_topology,
    draw_trajectories, render_errors, render_errors_rgb, render_errors_svg, render_topology,
    render_topology_rgb, render_topology_svg, render_trajectories, render_trajectories_rgb,
    render_trajectories_svg,
};

/// A fresh, unique scratch directory under the system temp dir.
fn scratch(name: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "formctl-plot-test-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Synthetic run after the paper's Sec. V: `n` agents spiralling onto circles
/// of different radii around a target moving along x = 0.2 t, y = sin(0.2 t),
/// sampled every `dt` for 60 s.
struct Synthetic {
    t: Vec<f64>,
    agents: Vec<Vec<(f64, f64)>>,
    target: Vec<(f64, f64)>,
    desired: Vec<(f64, f64)>,
    radial: Vec<(String, Vec<f64>)>,
    spacing: Vec<(String, Vec<f64>)>,
    pairs: Vec<(String, Vec<f64>)>,
    min_pair: Vec<f64>,
}

fn synthetic(n: usize, dt: f64) -> Synthetic {
    let steps = (60.0 / dt).round() as usize;
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let target: Vec<(f64, f64)> = t.iter().map(|&t| (0.2 * t, (0.2 * t).sin())).collect();
    let radius = |i: usize| 1.0 + 0.35 * i as f64;
    let mut agents = Vec::new();
    let mut radial = Vec::new();
    let mut spacing = Vec::new();
    for i in 0..n {
        let r_i = radius(i);
        let r0 = 4.0 + 0.9 * ((i * 7) % 5) as f64;
        let th0 = 1.3 * i as f64;
        let mut path = Vec::with_capacity(t.len());
        let mut err = Vec::with_capacity(t.len());
        let mut sp = Vec::with_capacity(t.len());
        for (k, &tk) in t.iter().enumerate() {
            let decay = (-tk / 8.0).exp();
            let rho = r_i + (r0 - r_i) * decay;
            let th = th0 + 0.5 * tk;
            let (cx, cy) = target[k];
            path.push((cx + rho * th.cos(), cy + rho * th.sin()));
            err.push(rho - r_i);
            sp.push((0.8 - 0.15 * i as f64) * (-tk / 6.0).exp() * (0.7 * tk).cos());
        }
        agents.push(path);
        radial.push((format!("agent {}", i + 1), err));
        spacing.push((format!("{}→{}", i + 1, (i + 1) % n + 1), sp));
    }
    let (fx, fy) = *target.last().unwrap();
    let th_end = |i: usize| 1.3 * i as f64 + 0.5 * 60.0;
    let desired = (0..n)
        .map(|i| {
            (
                fx + radius(i) * th_end(i).cos(),
                fy + radius(i) * th_end(i).sin(),
            )
        })
        .collect();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let d: Vec<f64> = (0..t.len())
                .map(|k| {
                    let (a, b) = (agents[i][k], agents[j][k]);
                    (a.0 - b.0).hypot(a.1 - b.1)
                })
                .collect();
            pairs.push((format!("{}–{}", i + 1, j + 1), d));
        }
    }
    let min_pair = (0..t.len())
        .map(|k| {
            pairs
                .iter()
                .map(|(_, d)| d[k])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    Synthetic {
        t,
        agents,
        target,
        desired,
        radial,
        spacing,
        pairs,
        min_pair,
    }
}

impl Synthetic {
    fn trajectories(&self) -> TrajectoryFigure<'_> {
        TrajectoryFigure {
            title: "Trajectories (continuous case)",
            agents: &self.agents,
            target: &self.target,
            desired_final: &self.desired,
            safety: None,
        }
    }
    fn errors(&self) -> ErrorFigure<'_> {
        ErrorFigure {
            title: "Errors (continuous case)",
            t: &self.t,
            radial: &self.radial,
            spacing: &self.spacing,
            pairs: &self.pairs,
            min_pair: &self.min_pair,
        }
    }
}

/// The paper's Big-Dipper-like shape and a directed ring with unit weights.
/// Edges `(i, j, a_ij)`: agent i measures agent j.
type Edges = Vec<(usize, usize, f64)>;

fn dipper() -> (Vec<(f64, f64)>, Edges) {
    let pos = vec![
        (-3.0, 1.0),
        (-2.0, 1.3),
        (-1.0, 1.1),
        (0.0, 0.6),
        (0.3, -0.6),
        (1.7, -0.8),
        (2.0, 0.5),
    ];
    let n = pos.len();
    let edges = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
    (pos, edges)
}

/// The contents of the SVG's `<text>` elements, trimmed (still XML-escaped).
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|chunk| {
            let start = chunk.find('>')? + 1;
            let end = chunk.find("</text>")?;
            Some(chunk[start..end].trim().to_string())
        })
        .collect()
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// A PNG decoded to 8-bit RGB: `(width, height, pixels)`.
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().expect("not a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a frame size")];
    let info = reader
        .next_frame(&mut buf)
        .expect("the PNG does not decode");
    buf.truncate(info.buffer_size());
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf,
        png::ColorType::Rgba => buf
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    assert_eq!(rgb.len(), (info.width * info.height * 3) as usize);
    (info.width, info.height, rgb)
}

fn pixels_of(rgb: &[u8], c: (u8, u8, u8)) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| (p[0], p[1], p[2]) == c)
        .count()
}

/// Pixels that are `c` blended over white with at least half coverage
/// (anti-aliased lines rarely hit the exact colour).
fn tinted_pixels(rgb: &[u8], c: (u8, u8, u8)) -> Vec<bool> {
    let target = [c.0, c.1, c.2].map(f64::from);
    // Coverage is estimated from the channel that differs most from white.
    let k = (0..3)
        .max_by(|&a, &b| (255.0 - target[a]).total_cmp(&(255.0 - target[b])))
        .unwrap();
    rgb.chunks_exact(3)
        .map(|p| {
            let cov = (255.0 - f64::from(p[k])) / (255.0 - target[k]);
            cov >= 0.5
                && (0..3).all(|i| {
                    let expect = 255.0 - cov * (255.0 - target[i]);
                    (f64::from(p[i]) - expect).abs() <= 6.0
                })
        })
        .collect()
}

fn distinct_colours(rgb: &[u8]) -> usize {
    let mut v: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// Bounding box (x0, y0, x1, y1) of the pixels tinted with colour `c`.
fn bbox_of(rgb: &[u8], width: u32, c: (u8, u8, u8)) -> Option<(u32, u32, u32, u32)> {
    let mut bb: Option<(u32, u32, u32, u32)> = None;
    for (k, hit) in tinted_pixels(rgb, c).into_iter().enumerate() {
        if hit {
            let (x, y) = (k as u32 % width, k as u32 / width);
            bb = Some(match bb {
                None => (x, y, x, y),
                Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
            });
        }
    }
    bb
}

#[test]
fn png_files_decode_with_the_requested_size() {
    let dir = scratch("png");
    let data = synthetic(7, 0.1);
    let (pos, edges) = dipper();
    let topo = TopologyFigure {
        title: "Measurement graph",
        positions: &pos,
        target: (0.0, 0.0),
        edges: &edges,
    };
    let traj_path = dir.join("traj.png");
    let err_path = dir.join("errors.png");
    // Written at exactly the given path, whatever the extension.
    let topo_path = dir.join("topology.image");
    draw_trajectories(&data.trajectories(), &traj_path, ImageFormat::Png).unwrap();
    draw_errors(&data.errors(), &err_path, ImageFormat::Png).unwrap();
    draw_topology(&topo, &topo_path, ImageFormat::Png).unwrap();
    for (path, size) in [
        (&traj_path, TRAJECTORY_SIZE),
        (&err_path, ERROR_SIZE),
        (&topo_path, TOPOLOGY_SIZE),
    ] {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(png_size(&bytes), size, "{}", path.display());
        // Decoded in full: the pixels are there, and not a blank canvas.
        let (w, h, rgb) = decode_png(&bytes);
        assert_eq!((w, h), size, "{}", path.display());
        assert!(
            distinct_colours(&rgb) > 20,
            "{} looks blank",
            path.display()
        );
    }
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rgb_buffer_has_the_requested_size() {
    let data = synthetic(3, 0.5);
    let rgb = render_trajectories_rgb(&data.trajectories(), 640, 480).unwrap();
    assert_eq!(rgb.len(), 640 * 480 * 3);
    let rgb = render_errors_rgb(&data.errors(), 500, 700).unwrap();
    assert_eq!(rgb.len(), 500 * 700 * 3);
}

#[test]
fn trajectory_image_shows_every_agent_colour_and_the_target() {
    let data = synthetic(7, 0.1);
    let (w, h) = (600, 600);
    let rgb = render_trajectories_rgb(&data.trajectories(), w, h).unwrap();
    assert!(distinct_colours(&rgb) > 50, "image looks blank");
    for (k, &c) in PALETTE.iter().take(7).enumerate() {
        let n = pixels_of(&rgb, c);
        assert!(
            n > 100,
            "agent {} colour {c:?}: only {n} exact pixels",
            k + 1
        );
        let n = tinted_pixels(&rgb, c).into_iter().filter(|&h| h).count();
        assert!(n > 400, "agent {} colour {c:?}: only {n} pixels", k + 1);
    }
    // Colours beyond the agents are not used (apart from anti-aliasing, which
    // rarely hits a palette colour exactly; the palette's grey is skipped,
    // since anti-aliased black text on white passes through every grey).
    for &c in PALETTE[7..].iter().filter(|c| !(c.0 == c.1 && c.1 == c.2)) {
        assert!(pixels_of(&rgb, c) < 20, "unused colour {c:?} drawn");
    }
    // The target's dashed path and markers are dark, like the frame and the
    // text: compare with the same figure without a target (anti-aliased,
    // so count the pixels tinted towards black).
    let no_target = TrajectoryFigure {
        target: &[],
        ..data.trajectories()
    };
    let without = render_trajectories_rgb(&no_target, w, h).unwrap();
    let dark = |img: &[u8]| {
        tinted_pixels(img, (0, 0, 0))
            .into_iter()
            .filter(|&h| h)
            .count()
    };
    let (with_dark, without_dark) = (dark(&rgb), dark(&without));
    assert!(
        with_dark > without_dark + 100,
        "target path missing: {with_dark} dark pixels with it, {without_dark} without"
    );
}

#[test]
fn palette_has_ten_distinct_colours() {
    let mut v = PALETTE.to_vec();
    v.sort_unstable();
    v.dedup();
    assert!(v.len() >= 10);
}

#[test]
fn trajectory_axes_have_equal_scale() {
    // A unit circle (agent 1) next to a long horizontal target path: with
    // equal axes the circle is drawn round, however wide the data are.
    let circle: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let a = TAU * k as f64 / 400.0;
            (a.cos(), a.sin())
        })
        .collect();
    let target: Vec<(f64, f64)> = (0..=100).map(|k| (-10.0 + 0.2 * k as f64, 0.0)).collect();
    let agents = vec![circle];
    let fig = TrajectoryFigure {
        title: "",
        agents: &agents,
        target: &target,
        desired_final: &[],
        safety: None,
    };
    for (w, h) in [(800, 500), (500, 800)] {
        let rgb = render_trajectories_rgb(&fig, w, h).unwrap();
        // Legend swatches share the colour; they sit in a corner far from the
        // circle, so look only at the middle of the image.
        let mut mid = vec![255u8; rgb.len()];
        for y in h / 4..3 * h / 4 {
            for x in w / 4..3 * w / 4 {
                let k = 3 * (y * w + x) as usize;
                mid[k..k + 3].copy_from_slice(&rgb[k..k + 3]);
            }
        }
        let (x0, y0, x1, y1) = bbox_of(&mid, w, PALETTE[0]).expect("circle drawn");
        let (bw, bh) = (f64::from(x1 - x0), f64::from(y1 - y0));
        assert!(bw > 10.0, "circle too small: {bw}");
        assert!(
            (bw / bh - 1.0).abs() < 0.08,
            "{w}x{h}: circle drawn {bw} x {bh} px"
        );
    }
}

#[test]
fn svg_output_has_text_with_the_title() {
    let data = synthetic(4, 0.2);
    let svg = render_trajectories_svg(&data.trajectories(), 900, 900).unwrap();
    assert!(svg.contains("<svg"));
    let texts = svg_texts(&svg);
    let has = |texts: &[String], t: &str| texts.iter().any(|x| x == t);
    assert!(has(&texts, "Trajectories (continuous case)"), "{texts:?}");
    for t in [
        "agent 1", "agent 4", "target", "start", "final", "desired", "x", "y",
    ] {
        assert!(has(&texts, t), "text {t:?} missing: {texts:?}");
    }

    let svg = render_errors_svg(&data.errors(), 1000, 1100).unwrap();
    assert!(svg.contains("Errors (continuous case)"));
    for caption in [
        "radial error ρᵢ − Rᵢ",
        "spacing error α̂ᵢⱼ − dᵢⱼ (rad)",
        "t (s)",
    ] {
        assert!(svg.contains(caption), "missing {caption:?}");
    }
    assert!(svg.contains("1→2"), "spacing legend missing");

    let (pos, edges) = dipper();
    let topo = TopologyFigure {
        title: "Ring & weights <test>",
        positions: &pos,
        target: (0.0, 0.0),
        edges: &edges,
    };
    let svg = render_topology_svg(&topo, 700, 700).unwrap();
    assert!(
        svg.contains("Ring &amp; weights &lt;test&gt;"),
        "title escaped"
    );

    // draw_* with Svg writes the same kind of document.
    let dir = scratch("svg");
    let path = dir.join("errors.svg");
    draw_errors(&data.errors(), &path, ImageFormat::Svg).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<svg") && text.contains("Errors (continuous case)"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn topology_weights_are_labelled_only_when_not_all_one() {
    let (pos, edges) = dipper();
    let fig = |edges: &[(usize, usize, f64)]| {
        render_topology_svg(
            &TopologyFigure {
                title: "g",
                positions: &pos,
                target: (0.0, 0.0),
                edges,
            },
            700,
            700,
        )
        .unwrap()
    };
    // Node numbers and tick labels are texts too: compare with the
    // unit-weight figure.
    let count = |svg: &str, t: &str| svg_texts(svg).iter().filter(|x| *x == t).count();
    let unit = fig(&edges);
    let mut weighted = edges.clone();
    weighted[2].2 = 0.37;
    weighted.push((0, 3, 2.25));
    let svg = fig(&weighted);
    assert_eq!(
        count(&svg, "0.37") - count(&unit, "0.37"),
        1,
        "weight 0.37 not labelled"
    );
    assert_eq!(
        count(&svg, "2.25") - count(&unit, "2.25"),
        1,
        "weight 2.25 not labelled"
    );
    assert_eq!(
        count(&svg, "1") - count(&unit, "1"),
        6,
        "unit weights are labelled too once weights differ"
    );
}

#[test]
fn topology_image_shows_nodes_and_arrows() {
    let (pos, mut edges) = dipper();
    edges.push((1, 0, 1.0)); // a two-way pair, drawn as two curved arrows
    let fig = TopologyFigure {
        title: "Measurement graph",
        positions: &pos,
        target: (0.0, 0.0),
        edges: &edges,
    };
    let rgb = render_topology_rgb(&fig, 700, 700).unwrap();
    for &c in &PALETTE[..7] {
        assert!(pixels_of(&rgb, c) > 100, "node colour {c:?} missing");
    }
    assert!(pixels_of(&rgb, (70, 70, 70)) > 500, "arrows missing");
    // The target marker is black, like the frame and the text: move the
    // target (inside the agents' box, so the axes stay) and the black
    // pixels that appear and disappear are its marker's.
    let moved = TopologyFigure {
        target: (-1.5, 0.2),
        ..fig
    };
    let other = render_topology_rgb(&moved, 700, 700).unwrap();
    let black = |rgb: &[u8]| -> Vec<bool> { rgb.chunks_exact(3).map(|p| p == [0, 0, 0]).collect() };
    let (a, b) = (black(&rgb), black(&other));
    let gone = a.iter().zip(&b).filter(|(x, y)| **x && !**y).count();
    let came = a.iter().zip(&b).filter(|(x, y)| !**x && **y).count();
    assert!(
        gone > 100 && came > 100,
        "target marker missing: {gone} black pixels left, {came} came"
    );
}

#[test]
fn empty_input_is_an_error() {
    let none: Vec<Vec<(f64, f64)>> = Vec::new();
    let fig = TrajectoryFigure {
        title: "x",
        agents: &none,
        target: &[],
        desired_final: &[],
        safety: None,
    };
    let e = render_trajectories_rgb(&fig, 300, 300).unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::EmptyData {
                figure: "trajectories",
                ..
            }
        ),
        "{e}"
    );
    let empty_agents = vec![Vec::new(), Vec::new()];
    let fig = TrajectoryFigure {
        agents: &empty_agents,
        ..fig
    };
    assert!(matches!(
        render_trajectories_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));

    let series = vec![("agent 1".to_string(), vec![1.0, 2.0])];
    let fig = ErrorFigure {
        title: "x",
        t: &[],
        radial: &[],
        spacing: &[],
        pairs: &[],
        min_pair: &[],
    };
    assert!(matches!(
        render_errors_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));
    let fig = ErrorFigure {
        t: &[0.0, 1.0],
        ..fig
    };
    assert!(matches!(
        render_errors_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));
    let fig = ErrorFigure {
        radial: &series,
        ..fig
    };
    render_errors_rgb(&fig, 300, 300).unwrap();

    let fig = TopologyFigure {
        title: "x",
        positions: &[],
        target: (0.0, 0.0),
        edges: &[],
    };
    assert!(matches!(
        render_topology_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));

    // Nothing is written for a figure that cannot be drawn.
    let dir = scratch("empty");
    let path = dir.join("none.png");
    assert!(draw_topology(&fig, &path, ImageFormat::Png).is_err());
    assert!(!path.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inconsistent_input_is_an_error() {
    let series = vec![("agent 1".to_string(), vec![1.0, 2.0, 3.0])];
    let fig = ErrorFigure {
        title: "x",
        t: &[0.0, 1.0],
        radial: &[],
        spacing: &series,
        pairs: &[],
        min_pair: &[],
    };
    let e = render_errors_rgb(&fig, 300, 300).unwrap_err();
    assert!(matches!(e, PlotError::InvalidInput { .. }), "{e}");
    assert!(e.to_string().contains("agent 1"), "{e}");
    let ok = vec![("agent 1".to_string(), vec![1.0, 2.0])];
    let fig = ErrorFigure {
        spacing: &ok,
        min_pair: &[1.0],
        ..fig
    };
    assert!(matches!(
        render_errors_rgb(&fig, 300, 300),
        Err(PlotError::InvalidInput { .. })
    ));

    let pos = [(0.0, 0.0), (1.0, 0.0)];
    for edges in [vec![(0, 2, 1.0)], vec![(1, 1, 1.0)], vec![(0, 1, f64::NAN)]] {
        let fig = TopologyFigure {
            title: "x",
            positions: &pos,
            target: (0.0, 1.0),
            edges: &edges,
        };
        let e = render_topology_rgb(&fig, 300, 300).unwrap_err();
        assert!(
            matches!(e, PlotError::InvalidInput { .. }),
            "{edges:?}: {e}"
        );
    }

    let data = synthetic(2, 1.0);
    assert!(matches!(
        render_trajectories_rgb(&data.trajectories(), 0, 500),
        Err(PlotError::InvalidInput { .. })
    ));
}

#[test]
fn unwritable_path_is_an_io_error() {
    let data = synthetic(2, 1.0);
    let path = std::env::temp_dir()
        .join(format!("formctl-no-such-dir-{}", std::process::id()))
        .join("fig.png");
    for format in ImageFormat::ALL {
        let e = draw_trajectories(&data.trajectories(), &path, format).unwrap_err();
        assert!(
            matches!(&e, PlotError::Io { path: p, .. } if p == &path),
            "{e}"
        );
    }
}

#[test]
fn non_finite_data_do_not_panic() {
    let mut data = synthetic(5, 0.25);
    for (k, a) in data.agents.iter_mut().enumerate() {
        a[10 + k] = (f64::NAN, 1.0);
        a[20] = (f64::INFINITY, f64::NEG_INFINITY);
    }
    data.agents[2] = vec![(f64::NAN, f64::NAN); 3];
    data.target[0] = (f64::NAN, 0.0);
    data.desired[1] = (f64::INFINITY, 0.0);
    for (_, v) in data
        .radial
        .iter_mut()
        .chain(&mut data.spacing)
        .chain(&mut data.pairs)
    {
        v[3] = f64::NAN;
        v[7] = f64::INFINITY;
    }
    data.t[5] = f64::NAN;
    data.min_pair[9] = f64::NEG_INFINITY;
    let rgb = render_trajectories_rgb(&data.trajectories(), 500, 500).unwrap();
    let drawn = tinted_pixels(&rgb, PALETTE[0])
        .into_iter()
        .filter(|&h| h)
        .count();
    assert!(drawn > 50, "agent 1 drawn on {drawn} pixels");
    render_errors_rgb(&data.errors(), 500, 600).unwrap();
    render_errors_svg(&data.errors(), 500, 600).unwrap();

    // Entirely non-finite data: an error, not a panic.
    let agents = vec![vec![(f64::NAN, 0.0); 4]];
    let fig = TrajectoryFigure {
        title: "nan",
        agents: &agents,
        target: &[(f64::INFINITY, 1.0)],
        desired_final: &[(0.0, 0.0)],
        safety: None,
    };
    assert!(matches!(
        render_trajectories_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));
    let nan = vec![("a".to_string(), vec![f64::NAN; 3])];
    let fig = ErrorFigure {
        title: "nan",
        t: &[0.0, 1.0, 2.0],
        radial: &nan,
        spacing: &nan,
        pairs: &nan,
        min_pair: &[],
    };
    assert!(matches!(
        render_errors_rgb(&fig, 300, 300),
        Err(PlotError::EmptyData { .. })
    ));
    let fig = TopologyFigure {
        title: "nan",
        positions: &[(f64::NAN, 0.0), (1.0, 1.0)],
        target: (f64::NAN, 0.0),
        edges: &[(0, 1, 1.0), (1, 0, 1.0)],
    };
    render_topology_rgb(&fig, 300, 300).unwrap();

    // Extreme but finite values and a single sample.
    let agents = vec![vec![(1e300, -1e300), (-1e300, 1e300)], vec![(2.0, 2.0)]];
    let fig = TrajectoryFigure {
        title: "huge",
        agents: &agents,
        target: &[(0.0, 0.0)],
        desired_final: &[],
        safety: None,
    };
    render_trajectories_rgb(&fig, 300, 300).unwrap();
    let one = vec![("a".to_string(), vec![3.0])];
    let fig = ErrorFigure {
        title: "one sample",
        t: &[1.0],
        radial: &one,
        spacing: &[],
        pairs: &[],
        min_pair: &[],
    };
    render_errors_rgb(&fig, 300, 300).unwrap();
}

#[test]
fn large_data_and_many_series() {
    // 60 series of 10^5 samples, 60 agents of 10^5 points.
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let series: Vec<(String, Vec<f64>)> = (0..60)
        .map(|i| {
            let v = t
                .iter()
                .map(|&t| (-t / (1.0 + i as f64)).exp() * (t * 3.0).sin())
                .collect();
            (format!("agent {}", i + 1), v)
        })
        .collect();
    let fig = ErrorFigure {
        title: "60 agents",
        t: &t,
        radial: &series,
        spacing: &series,
        pairs: &[],
        min_pair: &t,
    };
    let rgb = render_errors_rgb(&fig, 1000, 1100).unwrap();
    assert!(distinct_colours(&rgb) > 50);
    let svg = render_errors_svg(&fig, 1000, 1100).unwrap();
    // Decimated: no polyline has more than MAX_DRAWN_POINTS (+2 for the
    // ends of a bucket) points, and all of them together are a small
    // fraction of the 2 * 60 * 10^5 given; no legend is drawn for 60 series.
    let lines = polyline_points(&svg);
    assert!(
        lines.len() >= 120,
        "{} polylines for 120 series",
        lines.len()
    );
    let longest = lines.iter().copied().max().unwrap();
    assert!(
        longest <= MAX_DRAWN_POINTS + 2,
        "a polyline of {longest} points"
    );
    let total: usize = lines.iter().sum();
    assert!(total < 2 * 60 * 100_000 / 20, "{total} points drawn in all");
    assert!(
        !svg_texts(&svg).iter().any(|t| t == "agent 17"),
        "legend drawn for 60 series"
    );
    let agents: Vec<Vec<(f64, f64)>> = (0..60)
        .map(|i| {
            t.iter()
                .map(|&t| ((t + i as f64).cos() * t, (t + i as f64).sin() * t))
                .collect()
        })
        .collect();
    let traj = TrajectoryFigure {
        title: "a crowd",
        agents: &agents,
        target: &[],
        desired_final: &[],
        safety: None,
    };
    let svg = render_trajectories_svg(&traj, 900, 900).unwrap();
    assert!(svg.contains("60 agents"), "compact legend for many agents");
    let longest = polyline_points(&svg).into_iter().max().unwrap();
    assert!(
        longest <= MAX_DRAWN_POINTS + 2,
        "a path of {longest} points"
    );
}

/// The number of points of every `<polyline>` of an SVG.
fn polyline_points(svg: &str) -> Vec<usize> {
    svg.split("<polyline")
        .skip(1)
        .map(|el| {
            let at = el.find("points=\"").expect("a polyline without points") + 8;
            let end = at + el[at..].find('"').unwrap();
            el[at..end].split_whitespace().count()
        })
        .collect()
}

#[test]
fn sample_figures_for_inspection() {
    // Writes the synthetic run's figures to <tmp>/formctl-plots/ for a human
    // to look at (PNG and SVG), and checks that each decodes at its size
    // and carries its title.
    let dir = std::env::temp_dir().join("formctl-plots");
    std::fs::create_dir_all(&dir).unwrap();
    let data = synthetic(7, 0.01);
    let (pos, edges) = dipper();
    let mut weighted = edges.clone();
    weighted.push((3, 0, 0.5));
    weighted.push((0, 3, 2.0));
    let topo = |edges| TopologyFigure {
        title: "Measurement graph (directed ring)",
        positions: &pos,
        target: (0.0, 0.0),
        edges,
    };
    for format in ImageFormat::ALL {
        let ext = format.extension();
        draw_trajectories(
            &data.trajectories(),
            &dir.join(format!("trajectories.{ext}")),
            format,
        )
        .unwrap();
        draw_errors(&data.errors(), &dir.join(format!("errors.{ext}")), format).unwrap();
        draw_topology(&topo(&edges), &dir.join(format!("topology.{ext}")), format).unwrap();
        draw_topology(
            &topo(&weighted),
            &dir.join(format!("topology-weighted.{ext}")),
            format,
        )
        .unwrap();
    }
    // A larger swarm: compact legends, pairs not recorded (minimum only).
    let big = synthetic(20, 0.05);
    let errors = ErrorFigure {
        title: "20 agents, minimum distance only",
        pairs: &[],
        ..big.errors()
    };
    draw_errors(&errors, &dir.join("errors-20.png"), ImageFormat::Png).unwrap();
    let traj = TrajectoryFigure {
        title: "20 agents",
        ..big.trajectories()
    };
    draw_trajectories(&traj, &dir.join("trajectories-20.png"), ImageFormat::Png).unwrap();
    // What was written decodes at the figure's size and draws its title.
    for (name, size, title) in [
        (
            "trajectories",
            TRAJECTORY_SIZE,
            "Trajectories (continuous case)",
        ),
        ("errors", ERROR_SIZE, "Errors (continuous case)"),
        (
            "topology",
            TOPOLOGY_SIZE,
            "Measurement graph (directed ring)",
        ),
        (
            "topology-weighted",
            TOPOLOGY_SIZE,
            "Measurement graph (directed ring)",
        ),
        ("errors-20", ERROR_SIZE, ""),
        ("trajectories-20", TRAJECTORY_SIZE, ""),
    ] {
        let (w, h, rgb) = decode_png(&std::fs::read(dir.join(format!("{name}.png"))).unwrap());
        assert_eq!((w, h), size, "{name}.png");
        assert!(distinct_colours(&rgb) > 20, "{name}.png looks blank");
        if !title.is_empty() {
            let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
            assert!(
                svg_texts(&svg).iter().any(|t| t == title),
                "{name}.svg has no title"
            );
        }
    }
}

#[test]
fn figures_are_byte_reproducible_png_and_svg() {
    let data = synthetic(7, 0.05);
    let (pos, edges) = dipper();
    let topo = TopologyFigure {
        title: "Measurement graph",
        positions: &pos,
        target: (0.0, 0.0),
        edges: &edges,
    };
    let a = [
        render_trajectories(&data.trajectories(), 900, 900).unwrap(),
        render_errors(&data.errors(), 1000, 1100).unwrap(),
        render_topology(&topo, 700, 700).unwrap(),
    ];
    let b = [
        render_trajectories(&data.trajectories(), 900, 900).unwrap(),
        render_errors(&data.errors(), 1000, 1100).unwrap(),
        render_topology(&topo, 700, 700).unwrap(),
    ];
    for (x, y) in a.iter().zip(&b) {
        assert!(x.svg == y.svg, "{}: SVG differs between renders", x.name);
        assert!(
            x.to_png().unwrap() == y.to_png().unwrap(),
            "{}: PNG differs between renders",
            x.name
        );
    }
    // The PNG file is the SVG rasterised: decoded, it has the SVG's pixels.
    let dir = scratch("same-picture");
    let path = dir.join("t.png");
    a[0].write(&path, ImageFormat::Png).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (900, 900));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert!(buf == formctl_viz::raster::svg_to_rgb(&a[0].svg, 900, 900).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn svg_names_the_embedded_font_and_the_png_text_has_its_metrics() {
    let title = "Trajectories: seven agents, WAVY target";
    let data = synthetic(3, 0.5);
    let fig = TrajectoryFigure {
        title,
        ..data.trajectories()
    };
    let f = render_trajectories(&fig, 900, 900).unwrap();
    assert!(f.svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
    assert!(!f.svg.contains("font-family=\"sans-serif\""));
    // The title is centred at the top: its ink spans about its advance
    // width in DejaVu Sans at the em size written into the SVG.
    let size: f64 = {
        let at = f.svg.find(title).unwrap();
        let tag = &f.svg[f.svg[..at].rfind("<text").unwrap()..at];
        let fs = &tag[tag.find("font-size=\"").unwrap() + 11..];
        fs[..fs.find('"').unwrap()].parse().unwrap()
    };
    let em = size / 4.0; // the SVG is drawn four times larger
    let advance = formctl_viz::raster::text_advance(title, em);
    let rgb = f.to_rgb().unwrap();
    let (mut x0, mut x1) = (900, 0);
    for y in 0..45 {
        for x in 0..900 {
            let k = 3 * (y * 900 + x);
            if rgb[k] < 128 && rgb[k + 1] < 128 && rgb[k + 2] < 128 {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
        }
    }
    assert!(x1 > x0, "no title drawn");
    let ink = (x1 - x0 + 1) as f64;
    assert!(
        (ink - advance).abs() < 0.03 * advance,
        "title ink {ink} px, advance {advance:.1} px"
    );
    let centre = 0.5 * (x0 + x1) as f64;
    assert!((centre - 450.0).abs() < 4.0, "title centred at {centre}");
}

/// `(attributes, points)` of every `<polyline>` of an SVG, points in the
/// SVG's own (oversampled) coordinates.
fn polylines(svg: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    svg.split("<polyline")
        .skip(1)
        .map(|el| {
            let el = &el[..el.find("/>").unwrap()];
            let at = el.find("points=\"").unwrap() + 8;
            let end = at + el[at..].find('"').unwrap();
            let pts = el[at..end]
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (el[..at].to_string(), pts)
        })
        .collect()
}

/// Centres of the `<rect>`s filled with `fill` (`#RRGGBB`), in the SVG's
/// coordinates.
fn rect_centres(svg: &str, fill: &str) -> Vec<(f64, f64)> {
    svg.split("<rect")
        .skip(1)
        .filter(|el| el[..el.find("/>").unwrap()].contains(&format!("fill=\"{fill}\"")))
        .map(|el| {
            let attr = |name: &str| -> f64 {
                let at = el.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
                el[at..at + el[at..].find('"').unwrap()].parse().unwrap()
            };
            (
                attr("x") + attr("width") / 2.0,
                attr("y") + attr("height") / 2.0,
            )
        })
        .collect()
}

#[test]
fn safety_circles_are_around_the_final_points_at_half_the_distance() {
    // Two agents that come down to (0, 0) and (6, 0); a barrier keeping 2.
    let agents = vec![vec![(-1.0, 3.0), (0.0, 0.0)], vec![(7.0, 3.0), (6.0, 0.0)]];
    let safety = formctl_viz::SafetyRadius {
        distance: 2.0,
        safety_radius: 2.0,
        projection: None,
    };
    let fig = TrajectoryFigure {
        title: "safety",
        agents: &agents,
        target: &[],
        desired_final: &[],
        safety: Some(safety),
    };
    let plain = TrajectoryFigure {
        safety: None,
        ..fig
    };
    let (w, h) = (900, 900);
    let svg = render_trajectories_svg(&fig, w, h).unwrap();
    let hex = |k: usize| {
        let (r, g, b) = PALETTE[k];
        format!("#{r:02X}{g:02X}{b:02X}")
    };
    // The final markers (squares in the agents' colours), 6 units apart,
    // give the scale; the SVG is drawn 4x oversampled.
    let ends: Vec<(f64, f64)> = (0..2)
        .map(|k| {
            let c = rect_centres(&svg, &hex(k));
            assert_eq!(c.len(), 1, "agent {}: {c:?}", k + 1);
            c[0]
        })
        .collect();
    assert!((ends[0].1 - ends[1].1).abs() < 1.0, "{ends:?}");
    let per_unit = (ends[1].0 - ends[0].0) / 6.0;
    // Every dash of an agent's circle (thin polylines of its colour, the
    // path being thicker) lies at radius 1, half the distance, of its final
    // point, and the dashes go round it.
    for (k, &c) in ends.iter().enumerate() {
        let dashes: Vec<Vec<(f64, f64)>> = polylines(&svg)
            .into_iter()
            .filter(|(a, _)| a.contains(&format!("stroke=\"{}\" stroke-width=\"5\"", hex(k))))
            .map(|(_, p)| p)
            .collect();
        assert!(
            dashes.len() >= 8,
            "agent {}: {} dashes",
            k + 1,
            dashes.len()
        );
        let mut turned = [false; 8];
        for p in dashes.iter().flatten() {
            let r = (p.0 - c.0).hypot(p.1 - c.1);
            assert!(
                (r / per_unit - 1.0).abs() < 0.01,
                "agent {}: a dash at radius {}",
                k + 1,
                r / per_unit
            );
            let a = (p.1 - c.1).atan2(p.0 - c.0).rem_euclid(TAU);
            turned[((a / TAU * 8.0) as usize).min(7)] = true;
        }
        assert!(turned.iter().all(|&t| t), "agent {}: {turned:?}", k + 1);
    }
    // The PNG is that SVG: the circle's pixels are there at that radius
    // (most of 36 rays meet a pixel of the agent's colour within 2 px of
    // it), and not without the barrier (only the path crosses).
    let rays = |rgb: &[u8], k: usize, c: (f64, f64)| {
        let tint = tinted_pixels(rgb, PALETTE[k]);
        let r = per_unit / 4.0;
        (0..36)
            .filter(|&a| {
                let a = f64::from(a) * 10f64.to_radians();
                (-8..=8).any(|d| {
                    let rr = r + f64::from(d) * 0.25;
                    let (x, y) = (c.0 / 4.0 + rr * a.cos(), c.1 / 4.0 + rr * a.sin());
                    tint[(y.round() as u32 * w + x.round() as u32) as usize]
                })
            })
            .count()
    };
    let with = render_trajectories_rgb(&fig, w, h).unwrap();
    let without = render_trajectories_rgb(&plain, w, h).unwrap();
    let plain_svg = render_trajectories_svg(&plain, w, h).unwrap();
    for (k, &end) in ends.iter().enumerate() {
        let (on, off) = (
            rays(&with, k, end),
            rays(&without, k, rect_centres(&plain_svg, &hex(k))[0]),
        );
        assert!(
            on >= 18 && off <= 2,
            "agent {}: {on} rays, {off} without the barrier",
            k + 1
        );
    }
    assert!(
        svg_texts(&svg)
            .iter()
            .any(|t| t == "safety radius D_s = 2 (○ radius D_s/2)"),
        "{:?}",
        svg_texts(&svg)
    );
    assert!(
        !svg_texts(&plain_svg)
            .iter()
            .any(|t| t.contains("safety radius"))
    );
}
