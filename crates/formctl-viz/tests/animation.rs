//! animation.gif: the frames asked for, reproducible bytes, agents drawn
//! where they are, settings refused by key, large runs bounded.

use formctl_core::Vec2;
use formctl_viz::animation::{AnimationError, AnimationSettings, MAX_ANIMATED_AGENTS, render_gif};
use formctl_viz::plot::PALETTE;
use formctl_viz::{Robots, RunData, SafetyRadius};

/// Agent 1 runs along y = 0 from x = -4 to x = 4; agent 2 sits at (0, 3);
/// the target stays at the origin. `records` records over 10 s.
struct Moving {
    t: Vec<f64>,
    target: Vec<Vec2>,
    positions: Vec<Vec2>,
    formation: Vec<Vec2>,
}

fn moving(records: usize) -> Moving {
    let t: Vec<f64> = (0..records)
        .map(|k| 10.0 * k as f64 / (records - 1) as f64)
        .collect();
    let mut positions = Vec::new();
    for &tk in &t {
        positions.push(Vec2::new(-4.0 + 0.8 * tk, 0.0));
        positions.push(Vec2::new(0.0, 3.0));
    }
    Moving {
        target: vec![Vec2::new(0.0, 0.0); records],
        t,
        positions,
        formation: vec![Vec2::new(2.0, 0.0), Vec2::new(0.0, 3.0)],
    }
}

impl Moving {
    fn run(&self) -> RunData<'_> {
        RunData {
            title: "moving",
            t: &self.t,
            target: &self.target,
            positions: &self.positions,
            agents: 2,
            formation: &self.formation,
            robots: None,
            safety: None,
        }
    }
}

/// Every frame of a GIF composited (frames are changed rectangles over
/// the previous picture), as RGBA, with each frame's delay.
fn frames(gif_bytes: &[u8]) -> (u32, u32, Vec<(u16, Vec<u8>)>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(gif_bytes).unwrap();
    let (w, h) = (u32::from(d.width()), u32::from(d.height()));
    let mut canvas = vec![0u8; (w * h * 4) as usize];
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        for y in 0..u32::from(f.height) {
            for x in 0..u32::from(f.width) {
                let s = ((y * u32::from(f.width) + x) * 4) as usize;
                if f.buffer[s + 3] == 0 {
                    continue; // transparent: unchanged
                }
                let (cx, cy) = (x + u32::from(f.left), y + u32::from(f.top));
                let c = ((cy * w + cx) * 4) as usize;
                canvas[c..c + 4].copy_from_slice(&f.buffer[s..s + 4]);
            }
        }
        out.push((f.delay, canvas.clone()));
    }
    (w, h, out)
}

/// Centroid (x, y) of the pixels exactly of colour `c`.
fn centroid(rgba: &[u8], w: u32, c: (u8, u8, u8)) -> Option<(f64, f64)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (k, p) in rgba.chunks_exact(4).enumerate() {
        if (p[0], p[1], p[2]) == c {
            sx += (k as u32 % w) as f64;
            sy += (k as u32 / w) as f64;
            n += 1.0;
        }
    }
    (n > 0.0).then(|| (sx / n, sy / n))
}

#[test]
fn the_clip_has_the_frames_and_delays_asked_for_and_is_reproducible() {
    let m = moving(201);
    let settings = AnimationSettings {
        fps: 10,
        seconds: 3.0,
        size: 240,
    };
    let (a, stats) = render_gif(&m.run(), &settings).unwrap();
    let (b, _) = render_gif(&m.run(), &settings).unwrap();
    assert!(a == b, "two renders gave different bytes");
    assert_eq!(stats.frames, 30);
    assert_eq!(stats.duration_s, 3.0);
    assert_eq!(stats.bytes, a.len());
    assert_eq!(stats.width, 240, "the longer side is the size");
    let (w, h, fr) = frames(&a);
    assert_eq!((w, h), (stats.width, stats.height));
    assert_eq!(fr.len(), 30);
    assert!(fr.iter().all(|(d, _)| *d == 10), "delay 10 cs at 10 fps");

    // Fewer records than frames: one frame per record.
    let short = moving(7);
    let (_, s) = render_gif(&short.run(), &AnimationSettings::default()).unwrap();
    assert_eq!(s.frames, 7);
    assert!((s.duration_s - 0.35).abs() < 1e-12, "7 frames of 5 cs");
}

#[test]
fn agents_are_drawn_where_they_are() {
    let m = moving(101);
    let settings = AnimationSettings {
        fps: 5,
        seconds: 2.0,
        size: 400,
    };
    let (bytes, _) = render_gif(&m.run(), &settings).unwrap();
    let (w, h, fr) = frames(&bytes);
    let blue = PALETTE[0];
    let orange = PALETTE[1];
    let first = centroid(&fr[0].1, w, blue).expect("agent 1 drawn in frame 1");
    let last = centroid(&fr.last().unwrap().1, w, blue).expect("agent 1 drawn at the end");
    let o_first = centroid(&fr[0].1, w, orange).expect("agent 2 drawn");
    let o_last = centroid(&fr.last().unwrap().1, w, orange).unwrap();
    // Agent 1 goes from x = -4 to x = 4 at y = 0: left to right, same row.
    assert!(
        first.0 < 0.4 * w as f64 && last.0 > 0.6 * w as f64,
        "{first:?} -> {last:?}"
    );
    assert!((first.1 - last.1).abs() < 3.0, "{first:?} -> {last:?}");
    // Agent 2 stays put, above agent 1 (y up in the world, down in pixels).
    assert!((o_first.0 - o_last.0).abs() < 1.0 && (o_first.1 - o_last.1).abs() < 1.0);
    assert!(
        o_first.1 < first.1 - 0.1 * h as f64,
        "{o_first:?} vs {first:?}"
    );
    // Equal axes: 8 world units along x span 8/3 of agent 2's height above
    // agent 1 (3 units).
    let dx = last.0 - first.0;
    let dy = first.1 - o_first.1;
    assert!((dx / dy - 8.0 / 3.0).abs() < 0.1, "dx {dx}, dy {dy}");
    // The trail: agent 1's lighter tints lie behind it (to its left) at the end.
    let end = &fr.last().unwrap().1;
    let tinted_left = end
        .chunks_exact(4)
        .enumerate()
        .filter(|(k, p)| {
            let x = (*k as u32 % w) as f64;
            p[2] > p[0] && p[2] > 200 && p[0] < 240 && x < last.0 - 20.0
        })
        .count();
    assert!(
        tinted_left > 50,
        "no trail behind agent 1: {tinted_left} pixels"
    );
}

#[test]
fn settings_out_of_range_are_refused_by_key() {
    let m = moving(11);
    let d = AnimationSettings::default();
    for (s, key) in [
        (AnimationSettings { fps: 0, ..d }, "output.fps"),
        (AnimationSettings { fps: 51, ..d }, "output.fps"),
        (
            AnimationSettings { seconds: 0.1, ..d },
            "output.animation_seconds",
        ),
        (
            AnimationSettings {
                seconds: f64::NAN,
                ..d
            },
            "output.animation_seconds",
        ),
        (
            AnimationSettings { size: 100, ..d },
            "output.animation_size",
        ),
    ] {
        let e = render_gif(&m.run(), &s).unwrap_err();
        assert!(matches!(e, AnimationError::Settings { .. }), "{e}");
        assert!(e.to_string().starts_with(key), "{e}");
    }
}

#[test]
fn the_smallest_size_works_for_a_wide_arena() {
    // Agent 1 runs 20 units along x: the arena is far wider than tall.
    let mut m = moving(11);
    for (k, p) in m.positions.iter_mut().enumerate() {
        if k % 2 == 0 {
            p.x *= 2.5;
        }
    }
    let s = AnimationSettings {
        size: 160,
        ..AnimationSettings::default()
    };
    let (bytes, stats) = render_gif(&m.run(), &s).unwrap();
    assert_eq!(stats.width, 160);
    assert_eq!(stats.height, formctl_viz::animation::MIN_SIDE);
    let (w, h, _) = frames(&bytes);
    assert_eq!((w, h), (160, 120));
}

#[test]
fn inconsistent_or_empty_runs_are_errors_not_panics() {
    let m = moving(11);
    let mut run = m.run();
    run.agents = 3;
    assert!(matches!(
        render_gif(&run, &AnimationSettings::default()),
        Err(AnimationError::Data(_))
    ));
    let nan = vec![Vec2::new(f64::NAN, 0.0); 22];
    let run = RunData {
        positions: &nan,
        target: &nan[..11],
        ..m.run()
    };
    assert!(matches!(
        render_gif(&run, &AnimationSettings::default()),
        Err(AnimationError::Data(_))
    ));
    // Some non-finite states (a diverged run's last record) are skipped.
    let mut broken = moving(11);
    broken.positions[20] = Vec2::new(f64::INFINITY, 0.0);
    render_gif(
        &broken.run(),
        &AnimationSettings {
            size: 200,
            ..AnimationSettings::default()
        },
    )
    .unwrap();
}

#[test]
fn large_runs_draw_a_bounded_number_of_agents() {
    let n = 5000;
    let records = 6;
    let t: Vec<f64> = (0..records).map(|k| k as f64).collect();
    let positions: Vec<Vec2> = (0..records * n)
        .map(|k| {
            let (r, i) = (k / n, k % n);
            let a = i as f64 * 0.001 + 0.1 * r as f64;
            Vec2::new(a.cos() * (1.0 + i as f64 * 1e-3), a.sin())
        })
        .collect();
    let run = RunData {
        title: "swarm",
        t: &t,
        target: &vec![Vec2::new(0.0, 0.0); records],
        positions: &positions,
        agents: n,
        formation: &[],
        robots: None,
        safety: None,
    };
    let started = std::time::Instant::now();
    let (_, stats) = render_gif(
        &run,
        &AnimationSettings {
            size: 200,
            ..AnimationSettings::default()
        },
    )
    .unwrap();
    assert_eq!(stats.agents_shown, MAX_ANIMATED_AGENTS);
    assert_eq!(stats.frames, records);
    assert!(
        started.elapsed().as_secs() < 30,
        "took {:?}",
        started.elapsed()
    );
}

/// Three robots standing still (so no trail hides a pixel) at (0.3, 0.2),
/// (4.3, 0.2) and (0.3, 4.2) (off the grid lines), headings `theta`, the
/// target at (2, 2); with or without a barrier keeping them `distance` apart.
struct Standing {
    t: Vec<f64>,
    target: Vec<Vec2>,
    positions: Vec<Vec2>,
    headings: Vec<f64>,
}

const STANDING: [(f64, f64); 3] = [(0.3, 0.2), (4.3, 0.2), (0.3, 4.2)];

fn standing(theta: [f64; 3]) -> Standing {
    let records = 5;
    Standing {
        t: (0..records).map(|k| k as f64).collect(),
        target: vec![Vec2::new(2.0, 2.0); records],
        positions: (0..records)
            .flat_map(|_| STANDING.map(|(x, y)| Vec2::new(x, y)))
            .collect(),
        headings: (0..records).flat_map(|_| theta).collect(),
    }
}

impl Standing {
    fn run(&self, robots: bool, distance: Option<f64>) -> RunData<'_> {
        RunData {
            title: "standing",
            t: &self.t,
            target: &self.target,
            positions: &self.positions,
            agents: 3,
            formation: &[],
            robots: robots.then_some(Robots {
                headings: &self.headings,
                projection: 0.05,
            }),
            safety: distance.map(|d| SafetyRadius {
                distance: d,
                safety_radius: d - 0.05,
                projection: Some(0.05),
            }),
        }
    }
}

/// Whether an RGBA pixel is `c` blended over white with coverage at least
/// `min` (each channel consistent with the same coverage).
fn tint_of(p: &[u8], c: (u8, u8, u8), min: f64) -> bool {
    let target = [c.0, c.1, c.2].map(f64::from);
    let k = (0..3)
        .max_by(|&a, &b| (255.0 - target[a]).total_cmp(&(255.0 - target[b])))
        .unwrap();
    let cov = (255.0 - f64::from(p[k])) / (255.0 - target[k]);
    cov >= min
        && (0..3).all(|i| (f64::from(p[i]) - (255.0 - cov * (255.0 - target[i]))).abs() <= 12.0)
}

#[test]
fn robots_point_along_their_headings_and_safety_circles_are_half_the_distance() {
    let theta = [0.3, 2.0, -2.5];
    let s = standing(theta);
    let settings = AnimationSettings {
        fps: 2,
        seconds: 1.0,
        size: 640,
    };
    let (bytes, _) = render_gif(&s.run(true, Some(1.5)), &settings).unwrap();
    let (w, h, fr) = frames(&bytes);
    let img = &fr.last().unwrap().1;
    if let Some(path) = std::env::var_os("FORMCTL_KEEP_FRAME") {
        std::fs::write(path, &bytes).unwrap();
    }
    let within = |x: f64, y: f64| -> Option<&[u8]> {
        let (x, y) = (x.round() as i64, y.round() as i64);
        let k = ((y * i64::from(w) + x) * 4) as usize;
        (x >= 0 && y >= 0 && x < i64::from(w) && y < i64::from(h)).then(|| &img[k..k + 4])
    };
    let at = |x: f64, y: f64| within(x, y).expect("a pixel in the frame");
    let colour = |k: usize| {
        let (r, g, b) = PALETTE[k];
        (r, g, b)
    };
    let exact = |p: &[u8], k: usize| (p[0], p[1], p[2]) == colour(k);
    // The fill of a triangle has its centroid on the point: robots 1 and 2,
    // four units apart along x, give the pixels per unit.
    let c0 = centroid(img, w, colour(0)).expect("robot 1 drawn");
    let c1 = centroid(img, w, colour(1)).expect("robot 2 drawn");
    assert!((c0.1 - c1.1).abs() < 1.0, "{c0:?} {c1:?}");
    let scale = (c1.0 - c0.0) / 4.0;
    assert!(scale > 20.0, "{scale} px per unit");
    for (k, &(x, y)) in STANDING.iter().enumerate() {
        let c = (c0.0 + scale * (x - 0.3), c0.1 - scale * (y - 0.2));
        // The farthest pixel of the robot's colour is its tip, which
        // points along theta (screen y down).
        let (mut tip, mut far) = ((0.0, 0.0), 0.0);
        for (q, p) in img.chunks_exact(4).enumerate() {
            let (px, py) = ((q as u32 % w) as f64, (q as u32 / w) as f64);
            let d = (px - c.0).hypot(py - c.1);
            if exact(p, k) && d < 30.0 && d > far {
                (tip, far) = ((px - c.0, py - c.1), d);
            }
        }
        let (dx, dy) = (theta[k].cos(), -theta[k].sin());
        let off = (tip.0 * dy - tip.1 * dx).atan2(tip.0 * dx + tip.1 * dy);
        assert!(
            off.abs() < 12f64.to_radians() && far > 6.0,
            "robot {}: tip at {tip:?} ({far:.1} px), {:.1} degrees off its heading",
            k + 1,
            off.to_degrees()
        );
        // Inside ahead of the point, nothing behind it at the same distance.
        assert!(
            exact(at(c.0 + 0.4 * far * dx, c.1 + 0.4 * far * dy), k),
            "robot {}",
            k + 1
        );
        let behind = at(c.0 - 1.1 * far * dx, c.1 - 1.1 * far * dy);
        assert!(
            behind[..3] == [255, 255, 255],
            "robot {}: {behind:?} behind",
            k + 1
        );
        // The safety circle: tinted pixels on rays from the point, beyond
        // the triangle, all at half the distance (0.75 units).
        let mut radii = Vec::new();
        for a in 0..72 {
            let a = f64::from(a) * 5f64.to_radians();
            let hit = (0..(3.0 * scale) as usize)
                .map(|r| r as f64)
                .filter(|&r| r > far + 3.0)
                .find(|&r| {
                    within(c.0 + r * a.cos(), c.1 + r * a.sin())
                        .is_some_and(|p| tint_of(p, colour(k), 0.3))
                });
            radii.extend(hit);
        }
        assert!(
            radii.len() > 72 / 3,
            "robot {}: the circle on {} rays",
            k + 1,
            radii.len()
        );
        for r in &radii {
            assert!(
                (r - 0.75 * scale).abs() <= 2.0,
                "robot {}: circle pixel at {r:.1} px, expected {:.1}",
                k + 1,
                0.75 * scale
            );
        }
    }
    // Without a barrier no circle, without robots dots: no pixel of robot
    // 1's colour beyond its dot's radius.
    let (bytes, _) = render_gif(&s.run(false, None), &settings).unwrap();
    let (_, _, fr) = frames(&bytes);
    let plain = &fr.last().unwrap().1;
    let c0 = centroid(plain, w, colour(0)).expect("agent 1 drawn");
    let spread = plain
        .chunks_exact(4)
        .enumerate()
        .filter(|(_, p)| tint_of(p, colour(0), 0.3))
        .map(|(q, _)| ((q as u32 % w) as f64 - c0.0).hypot((q as u32 / w) as f64 - c0.1))
        .fold(0.0, f64::max);
    assert!(spread < 8.0, "a dot reaches {spread:.1} px");
}
