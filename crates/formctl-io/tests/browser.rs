//! `view.html` in a real browser: headless Chromium driven over WebDriver
//! (chromedriver). For the paper's run, the page's positions must be the
//! trajectory file's, its pixels must put each agent where its position
//! says; for `scenarios/robotarium.toml` (unicycles, a barrier), its
//! headings must be the file's, each robot's triangle must point along its
//! heading and each safety circle must have the barrier's radius; and the
//! console must stay free of errors.
//!
//! Without a browser the test says plainly that it was skipped; with
//! `FORMCTL_REQUIRE_BROWSER=1` (as CI sets it) a missing browser fails it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine as _;
use formctl_io::output::DataFormat;
use formctl_io::runner::{RunOptions, run_scenario};
use formctl_io::scenario::{PAPER_CONTINUOUS, paper_scenario, parse_scenario_with_overrides};
use formctl_sim::engine::NoObserver;
use serde_json::{Value, json};

/// Where the browser and its driver are: `FORMCTL_CHROMIUM` and
/// `FORMCTL_CHROMEDRIVER`, else Debian's `chromium` / `chromium-driver`.
pub(crate) fn browser() -> Option<(PathBuf, PathBuf)> {
    let pick = |var: &str, defaults: &[&str]| {
        std::env::var_os(var)
            .map(PathBuf::from)
            .into_iter()
            .chain(defaults.iter().map(PathBuf::from))
            .find(|p| p.is_file())
    };
    Some((
        pick(
            "FORMCTL_CHROMIUM",
            &["/usr/bin/chromium", "/usr/bin/chromium-browser"],
        )?,
        pick("FORMCTL_CHROMEDRIVER", &["/usr/bin/chromedriver"])?,
    ))
}

/// Kills chromedriver when the test ends, however it ends.
pub(crate) struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A WebDriver session over HTTP.
pub(crate) struct Session {
    base: String,
    id: String,
    agent: ureq::Agent,
}

impl Session {
    pub(crate) fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let url = format!("{}/session/{}{path}", self.base, self.id);
        let response = match (method, body) {
            ("GET", _) => self.agent.get(&url).call(),
            ("DELETE", _) => self.agent.delete(&url).call(),
            (_, b) => self.agent.post(&url).send_json(b.unwrap_or(json!({}))),
        };
        let mut response = response.unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        let v: Value = response.body_mut().read_json().unwrap();
        v["value"].clone()
    }

    pub(crate) fn script(&self, source: &str, args: Value) -> Value {
        let v = self.call(
            "POST",
            "/execute/sync",
            Some(json!({"script": source, "args": args})),
        );
        assert!(v.get("error").is_none(), "script failed: {source}\n{v}");
        v
    }

    /// Runs `source` as an asynchronous script: its last argument is the
    /// callback that returns the result.
    pub(crate) fn script_async(&self, source: &str, args: Value) -> Value {
        let v = self.call(
            "POST",
            "/execute/async",
            Some(json!({"script": source, "args": args})),
        );
        assert!(v.get("error").is_none(), "script failed: {source}\n{v}");
        v
    }
}

/// `trajectory.csv` as records `(t, [(x, y)])`, agent 0 (the target) first.
pub(crate) fn read_trajectory(path: &Path) -> Vec<(f64, Vec<(f64, f64)>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: Vec<(f64, Vec<(f64, f64)>)> = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        if v[1] == 0.0 {
            out.push((v[0], Vec::new()));
        }
        out.last_mut().unwrap().1.push((v[2], v[3]));
    }
    out
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Starts chromedriver and a headless Chromium session (1400 x 1000 CSS
/// pixels at a device pixel ratio of 1, the browser log kept), with its
/// profile in `profile`.
pub(crate) fn open_browser(
    chromium: &Path,
    chromedriver: &Path,
    profile: &Path,
) -> (Driver, Session) {
    let port = free_port();
    let driver = Driver(
        Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts"),
    );
    let base = format!("http://127.0.0.1:{port}");
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .timeout_global(Some(Duration::from_secs(60)))
        .http_status_as_error(false)
        .build()
        .into();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let ready = agent
            .get(&format!("{base}/status"))
            .call()
            .ok()
            .and_then(|mut r| r.body_mut().read_json::<Value>().ok())
            .is_some_and(|v| v["value"]["ready"] == json!(true));
        if ready {
            break;
        }
        assert!(Instant::now() < deadline, "chromedriver did not come up");
        std::thread::sleep(Duration::from_millis(50));
    }
    let caps = json!({"capabilities": {"alwaysMatch": {
        "browserName": "chrome",
        "goog:loggingPrefs": {"browser": "ALL"},
        "goog:chromeOptions": {
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                "--force-device-scale-factor=1", "--window-size=1400,1000",
                format!("--user-data-dir={}", profile.display()),
            ],
        },
    }}});
    let mut resp = agent
        .post(&format!("{base}/session"))
        .send_json(caps)
        .unwrap();
    let created: Value = resp.body_mut().read_json().unwrap();
    let id = created["value"]["sessionId"]
        .as_str()
        .unwrap_or_else(|| panic!("no session: {created}"))
        .to_string();
    let s = Session { base, id, agent };
    (driver, s)
}

/// Skips a browser test without a browser (says so), or fails it when
/// `FORMCTL_REQUIRE_BROWSER=1`.
pub(crate) fn browser_or_skip(test: &str) -> Option<(PathBuf, PathBuf)> {
    let found = browser();
    if found.is_none() {
        if std::env::var("FORMCTL_REQUIRE_BROWSER").is_ok_and(|v| v == "1") {
            panic!(
                "FORMCTL_REQUIRE_BROWSER=1 but no browser was found: install Debian's chromium and chromium-driver (or set FORMCTL_CHROMIUM and FORMCTL_CHROMEDRIVER)"
            );
        }
        eprintln!(
            "SKIPPED {test}: no browser found (/usr/bin/chromium and /usr/bin/chromedriver; apt-get install chromium chromium-driver)"
        );
    }
    found
}

/// The SEVERE entries of the browser's console log since the last call.
pub(crate) fn console_errors(s: &Session) -> Vec<Value> {
    let log = s.call("POST", "/se/log", Some(json!({"type": "browser"})));
    assert!(log.is_array(), "no browser log: {log}");
    log.as_array()
        .map(|l| {
            l.iter()
                .filter(|e| e["level"] == json!("SEVERE"))
                .cloned()
                .collect()
        })
        .unwrap_or_default()
}

/// [`open_browser`], showing `page`. The driver ends when the returned
/// guard is dropped.
fn open_page(
    (chromium, chromedriver): &(PathBuf, PathBuf),
    profile: &Path,
    page: &Path,
) -> (Driver, Session) {
    let (driver, s) = open_browser(chromium, chromedriver, profile);
    s.call(
        "POST",
        "/url",
        Some(json!({"url": format!("file://{}", page.display())})),
    );
    (driver, s)
}

/// A screenshot, decoded.
struct Shot {
    width: usize,
    height: usize,
    channels: usize,
    buf: Vec<u8>,
}

impl Shot {
    /// The page as it is now (`keep`: an environment variable naming a
    /// file to save the PNG to, for a person to look at).
    fn take(s: &Session, keep: &str) -> Shot {
        let png_b64 = s.call("GET", "/screenshot", None);
        let png = base64::engine::general_purpose::STANDARD
            .decode(png_b64.as_str().unwrap())
            .unwrap();
        if let Some(path) = std::env::var_os(keep) {
            std::fs::write(path, &png).unwrap();
        }
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        Shot {
            width: info.width as usize,
            height: info.height as usize,
            channels: info.color_type.samples(),
            buf,
        }
    }

    fn pixel(&self, x: f64, y: f64) -> (u8, u8, u8) {
        let (x, y) = (x.round() as usize, y.round() as usize);
        assert!(x < self.width && y < self.height, "({x}, {y}) off screen");
        let k = (y * self.width + x) * self.channels;
        (self.buf[k], self.buf[k + 1], self.buf[k + 2])
    }
}

/// `rgb(r,g,b)` as the page names a colour.
fn rgb(s: &str) -> (u8, u8, u8) {
    let v: Vec<u8> = s
        .trim_start_matches("rgb(")
        .trim_end_matches(')')
        .split(',')
        .map(|c| c.trim().parse().unwrap())
        .collect();
    (v[0], v[1], v[2])
}

fn close(a: (u8, u8, u8), b: (u8, u8, u8)) -> bool {
    a.0.abs_diff(b.0) <= 8 && a.1.abs_diff(b.1) <= 8 && a.2.abs_diff(b.2) <= 8
}

/// How much of `c` the pixel `p` is, blended over white (anti-aliased or
/// translucent strokes): the coverage every channel agrees on, else 0.
fn coverage(p: (u8, u8, u8), c: (u8, u8, u8)) -> f64 {
    let (p, c) = (
        [p.0, p.1, p.2].map(f64::from),
        [c.0, c.1, c.2].map(f64::from),
    );
    let k = (0..3)
        .max_by(|&a, &b| (255.0 - c[a]).total_cmp(&(255.0 - c[b])))
        .unwrap();
    let cov = (255.0 - p[k]) / (255.0 - c[k]);
    let agree = (0..3).all(|i| (p[i] - (255.0 - cov * (255.0 - c[i]))).abs() <= 14.0);
    if agree { cov } else { 0.0 }
}

/// No console errors (chromedriver's browser log).
fn assert_no_console_errors(s: &Session) {
    let severe = console_errors(s);
    assert!(severe.is_empty(), "console errors: {severe:?}");
}

/// `[output]` overrides that cut the animation to two small frames: the
/// GIF is not what the browser tests look at.
fn small_clip() -> Vec<String> {
    [
        "output.fps=2",
        "output.animation_seconds=1",
        "output.animation_size=160",
    ]
    .map(String::from)
    .to_vec()
}

/// Runs `scenario` with its figures and viewer into `dir/run`; it must not
/// diverge.
fn run_for_the_page(scenario: &formctl_io::scenario::Scenario, dir: &Path) {
    let run = run_scenario(
        scenario,
        &RunOptions {
            out: dir.join("run"),
            format: DataFormat::Csv,
            plots: true,
        },
        &mut NoObserver,
    )
    .unwrap();
    assert!(run.report.divergence.is_none());
}

#[test]
fn viewer_in_headless_chromium() {
    let Some(browser) = browser_or_skip("viewer_in_headless_chromium") else {
        return;
    };
    let started = Instant::now();
    let dir = std::env::temp_dir().join(format!("formctl-browser-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // The paper's continuous run.
    let scenario = parse_scenario_with_overrides(PAPER_CONTINUOUS, &small_clip()).unwrap();
    assert_eq!(
        scenario.initial_positions(),
        paper_scenario(false).initial_positions()
    );
    run_for_the_page(&scenario, &dir);
    let page = dir.join("run/view.html");
    let records = read_trajectory(&dir.join("run/trajectory.csv"));
    let (_driver, s) = open_page(&browser, &dir.join("profile"), &page);

    // Positions at several times are the trajectory file's (1e-6).
    let frames = s.script("return window.formctl.frames", json!([]));
    assert_eq!(frames, json!(records.len()), "every record is in the page");
    for t in [0.0, 3.3, 7.9, 20.0, 41.234, 60.0] {
        let got = s.script(
            "const f = window.formctl.seek(arguments[0]); return {frame: f, t: window.formctl.t, p: window.formctl.positions(f), target: window.formctl.target(f)};",
            json!([t]),
        );
        // The last record at or before t, found in the file.
        let r = records.iter().rposition(|(rt, _)| *rt <= t).unwrap();
        assert_eq!(got["frame"], json!(r), "t = {t}");
        // Times and the target's path are float64 in the page; serde_json
        // reads decimals to within an ulp or so, hence 1e-12.
        assert!(
            (got["t"].as_f64().unwrap() - records[r].0).abs() < 1e-12,
            "t = {t}"
        );
        let (tx, ty) = records[r].1[0];
        let (gx, gy) = (
            got["target"][0].as_f64().unwrap(),
            got["target"][1].as_f64().unwrap(),
        );
        assert!(
            (gx - tx).abs() < 1e-12 && (gy - ty).abs() < 1e-12,
            "target at t = {t}: page ({gx}, {gy}), file ({tx}, {ty})"
        );
        let p = got["p"].as_array().unwrap();
        assert_eq!(p.len(), 7);
        for (i, xy) in p.iter().enumerate() {
            let (x, y) = records[r].1[i + 1];
            let (gx, gy) = (xy[0].as_f64().unwrap(), xy[1].as_f64().unwrap());
            assert!(
                (gx - x).abs() <= 1e-6 && (gy - y).abs() <= 1e-6,
                "agent {} at t = {t}: page ({gx}, {gy}), file ({x}, {y})",
                i + 1
            );
        }
    }

    // Pixels: with trails and ghost off, each agent's disc is centred on
    // where its position maps, in its colour; 18 px away (three disc radii)
    // the colour is not there, so a misplaced agent would fail.
    let shot = s.script(
        "document.getElementById('show-trails').click(); document.getElementById('show-ghost').click(); const f = window.formctl.seek(60); const p = window.formctl.positions(f); return {dpr: window.devicePixelRatio, at: p.map(q => window.formctl.toClient(q[0], q[1])), colours: p.map((q, k) => window.formctl.colour(k))};",
        json!([]),
    );
    assert_eq!(shot["dpr"], json!(1));
    let png = Shot::take(&s, "FORMCTL_KEEP_SCREENSHOT");
    let pixel = |x: f64, y: f64| png.pixel(x, y);
    let at: Vec<(f64, f64)> = shot["at"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    for (k, &(x, y)) in at.iter().enumerate() {
        let want = rgb(shot["colours"][k].as_str().unwrap());
        assert!(
            close(pixel(x, y), want),
            "agent {}: pixel {:?} at ({x:.1}, {y:.1}), expected {want:?}",
            k + 1,
            pixel(x, y)
        );
        let away = (x, y + 18.0);
        if at
            .iter()
            .all(|&(u, v)| (u - away.0).hypot(v - away.1) > 12.0)
        {
            assert!(
                !close(pixel(away.0, away.1), want),
                "agent {}: its colour also 18 px below its position",
                k + 1
            );
        }
    }

    // Keyboard: the right arrow steps one record.
    let stepped = s.script(
        "window.formctl.seek(10); document.getElementById('arena').focus(); document.dispatchEvent(new KeyboardEvent('keydown', {key: 'ArrowRight'})); return window.formctl.frame;",
        json!([]),
    );
    let r10 = records.iter().rposition(|(rt, _)| *rt <= 10.0).unwrap();
    assert_eq!(stepped, json!(r10 + 1));

    assert_no_console_errors(&s);
    s.call("DELETE", "", None);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "viewer_in_headless_chromium: {:.1} s (run, browser, checks)",
        started.elapsed().as_secs_f64()
    );
}

/// The robots' `(x, y, theta)` in one record.
pub(crate) type Poses = Vec<(f64, f64, f64)>;

/// A unicycle run's `trajectory.csv` as records `(t, poses)` of the robots
/// (the target's rows, whose robot columns are empty, left out).
pub(crate) fn read_robots(path: &Path) -> Vec<(f64, Poses)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,agent,x,y,axle_x,axle_y,theta"));
    let mut out: Vec<(f64, Poses)> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        if f[1] == "0" {
            out.push((num(0), Vec::new()));
        } else {
            out.last_mut().unwrap().1.push((num(2), num(3), num(6)));
        }
    }
    out
}

/// Where a robot is drawn (CSS px), its heading, colour and safety
/// circle's radius (CSS px).
struct OnScreen {
    at: (f64, f64),
    theta: f64,
    colour: (u8, u8, u8),
    ring: f64,
}

/// `scenarios/robotarium.toml` (seven gternal robots, a centralized
/// barrier): the page's headings are `trajectory.csv`'s theta, its safety
/// distance is `metrics.json`'s, each robot's triangle points along its
/// heading and each safety circle has half that radius, gone when its
/// toggle is off.
#[test]
fn robots_and_safety_radius_in_headless_chromium() {
    let Some(browser) = browser_or_skip("robots_and_safety_radius_in_headless_chromium") else {
        return;
    };
    let started = Instant::now();
    let dir = std::env::temp_dir().join(format!("formctl-browser-robots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = formctl_io::scenario::load_scenario_with_overrides(
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/robotarium.toml"
        )),
        &small_clip(),
    )
    .unwrap();
    run_for_the_page(&scenario, &dir);
    let records = read_robots(&dir.join("run/trajectory.csv"));
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/metrics.json")).unwrap())
            .unwrap();
    let distance = metrics["safety"]["radius"].as_f64().unwrap();
    assert_eq!(distance, 0.135 + 0.05, "D_s + projection");
    let (_driver, s) = open_page(&browser, &dir.join("profile"), &dir.join("run/view.html"));

    let page = s.script(
        "return {frames: window.formctl.frames, d: window.formctl.safetyRadius, glyph: window.formctl.robotGlyph, legend: document.getElementById('legend').textContent};",
        json!([]),
    );
    assert_eq!(
        page["frames"],
        json!(records.len()),
        "every record is in the page"
    );
    assert_eq!(page["d"].as_f64(), Some(distance));
    let legend = page["legend"].as_str().unwrap();
    assert!(
        legend.contains("centred on its controlled point, 0.05 ahead of the wheel axle")
            && legend.contains("D_s + l = 0.135 + 0.05 = 0.185 between controlled points"),
        "{legend}"
    );
    // Headings: the file's theta (the testbed's Euler step keeps it in
    // [-pi, pi]), as float32.
    for t in [0.0, 12.3, 57.9, 133.0, 200.0] {
        let got = s.script(
            "const f = window.formctl.seek(arguments[0]); return {f: f, h: window.formctl.headings(f)};",
            json!([t]),
        );
        let r = records.iter().rposition(|(rt, _)| *rt <= t).unwrap();
        assert_eq!(got["f"], json!(r), "t = {t}");
        let h = got["h"].as_array().unwrap();
        assert_eq!(h.len(), 7);
        for (i, g) in h.iter().enumerate() {
            let (g, th) = (g.as_f64().unwrap(), records[r].1[i].2);
            assert!(
                (g - th).abs() <= 3e-7,
                "robot {} at t = {t}: page {g}, file {th}",
                i + 1
            );
        }
    }

    // Pixels, trails and ghost off, at t = 100 s (robots spread out).
    let t = 100.0;
    let r = records.iter().rposition(|(rt, _)| *rt <= t).unwrap();
    let look = s.script(
        "document.getElementById('show-trails').click(); document.getElementById('show-ghost').click(); window.formctl.seek(arguments[0]); const d = window.formctl.safetyRadius / 2; return {at: arguments[1].map(p => [window.formctl.toClient(p[0], p[1]), window.formctl.toClient(p[0] + d, p[1])]), colours: arguments[1].map((p, k) => window.formctl.colour(k)), length: window.formctl.robotGlyph.length};",
        json!([t, records[r].1.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>()]),
    );
    let length = look["length"].as_f64().unwrap();
    let robots: Vec<OnScreen> = (0..7)
        .map(|i| {
            let a = &look["at"][i];
            let at = (a[0][0].as_f64().unwrap(), a[0][1].as_f64().unwrap());
            OnScreen {
                at,
                theta: records[r].1[i].2,
                colour: rgb(look["colours"][i].as_str().unwrap()),
                ring: a[1][0].as_f64().unwrap() - at.0,
            }
        })
        .collect();
    assert!(
        robots[0].ring > length,
        "the circle ({:.1} px) outside the triangle ({length:.1} px)",
        robots[0].ring
    );
    let shot = Shot::take(&s, "FORMCTL_KEEP_ROBOT_SCREENSHOT");
    // On 36 rays from a robot's point, between 0.6 and 1.4 times the
    // circle's radius: where the robot's colour is strongest, on the rays
    // where it shows (a dash; trails are off).
    let ring_rays = |shot: &Shot, robot: &OnScreen| {
        let (c, colour, ring) = (robot.at, robot.colour, robot.ring);
        (0..36)
            .filter_map(|a| {
                let a = f64::from(a) * 10f64.to_radians();
                let steps = (3.2 * ring) as i32;
                let (best, rr) = (0..=steps)
                    .map(|q| {
                        let rr = 0.6 * ring + f64::from(q) * 0.25;
                        let p = shot.pixel(c.0 + rr * a.cos(), c.1 + rr * a.sin());
                        (coverage(p, colour), rr)
                    })
                    .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b });
                (best >= 0.25).then_some(rr)
            })
            .collect::<Vec<f64>>()
    };
    for (i, robot) in robots.iter().enumerate() {
        let (c, theta, colour) = (robot.at, robot.theta, robot.colour);
        // The triangle (centroid on the point, tip 2/3 of its length
        // ahead, base 1/3 behind, 3/4 of its length wide): filled a third of
        // its length ahead along theta (screen y down), empty as far to
        // either side and half its length behind. A heading 25 degrees off
        // would miss the first.
        let (ux, uy) = (theta.cos(), -theta.sin());
        let probe = |ahead: f64, left: f64| {
            let (x, y) = (
                c.0 + length * (ahead * ux - left * uy),
                c.1 + length * (ahead * uy + left * ux),
            );
            close(shot.pixel(x, y), colour)
        };
        assert!(
            probe(0.3, 0.0),
            "robot {}: not filled ahead (theta = {theta})",
            i + 1
        );
        for (ahead, left, where_) in [
            (-0.55, 0.0, "behind"),
            (0.0, 0.38, "left"),
            (0.0, -0.38, "right"),
        ] {
            assert!(
                !probe(ahead, left),
                "robot {}: filled {where_} (theta = {theta})",
                i + 1
            );
        }
        // Its dashed safety circle, of radius half the distance: seen on
        // a third of the rays at least, its median radius within a pixel.
        let mut rays = ring_rays(&shot, robot);
        assert!(
            rays.len() >= 12,
            "robot {}: its circle on {} of 36 rays",
            i + 1,
            rays.len()
        );
        rays.sort_by(f64::total_cmp);
        let median = rays[rays.len() / 2];
        assert!(
            (median - robot.ring).abs() <= 1.0,
            "robot {}: its circle at {median:.2} px, half the distance is {:.2} px",
            i + 1,
            robot.ring
        );
    }
    // The toggle takes the circles away.
    s.script(
        "document.getElementById('show-safety').click(); window.formctl.seek(arguments[0]);",
        json!([t]),
    );
    let off = Shot::take(&s, "FORMCTL_KEEP_ROBOT_SCREENSHOT_OFF");
    for (i, robot) in robots.iter().enumerate() {
        let rays = ring_rays(&off, robot).len();
        assert!(
            rays <= 2,
            "robot {}: a circle on {rays} rays with the toggle off",
            i + 1
        );
    }
    assert_no_console_errors(&s);
    s.call("DELETE", "", None);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "robots_and_safety_radius_in_headless_chromium: {:.1} s (run, browser, checks)",
        started.elapsed().as_secs_f64()
    );
}
