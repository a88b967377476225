//! `view.html` of the paper's run in a real browser: headless Chromium
//! driven over WebDriver (chromedriver). The page's positions must be the
//! trajectory file's, its pixels must put each agent where its position
//! says, and the console must stay free of errors.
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

#[test]
fn viewer_in_headless_chromium() {
    let Some((chromium, chromedriver)) = browser_or_skip("viewer_in_headless_chromium") else {
        return;
    };
    let started = Instant::now();
    let dir = std::env::temp_dir().join(format!("formctl-browser-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // The paper's continuous run, its animation cut to two small frames
    // (the GIF is not what this test looks at).
    let scenario = parse_scenario_with_overrides(
        PAPER_CONTINUOUS,
        &[
            "output.fps=2".to_string(),
            "output.animation_seconds=1".to_string(),
            "output.animation_size=160".to_string(),
        ],
    )
    .unwrap();
    assert_eq!(
        scenario.initial_positions(),
        paper_scenario(false).initial_positions()
    );
    let run = run_scenario(
        &scenario,
        &RunOptions {
            out: dir.join("run"),
            format: DataFormat::Csv,
            plots: true,
        },
        &mut NoObserver,
    )
    .unwrap();
    assert!(run.report.divergence.is_none());
    let page = dir.join("run/view.html");
    let records = read_trajectory(&dir.join("run/trajectory.csv"));

    let (_driver, s) = open_browser(&chromium, &chromedriver, &dir.join("profile"));
    s.call(
        "POST",
        "/url",
        Some(json!({"url": format!("file://{}", page.display())})),
    );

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
    let png_b64 = s.call("GET", "/screenshot", None);
    let png = base64::engine::general_purpose::STANDARD
        .decode(png_b64.as_str().unwrap())
        .unwrap();
    if let Some(keep) = std::env::var_os("FORMCTL_KEEP_SCREENSHOT") {
        std::fs::write(keep, &png).unwrap();
    }
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixel = |x: f64, y: f64| {
        let (x, y) = (x.round() as usize, y.round() as usize);
        assert!(
            x < info.width as usize && y < info.height as usize,
            "({x}, {y}) off screen"
        );
        let k = (y * info.width as usize + x) * channels;
        (buf[k], buf[k + 1], buf[k + 2])
    };
    let rgb = |s: &str| -> (u8, u8, u8) {
        let v: Vec<u8> = s
            .trim_start_matches("rgb(")
            .trim_end_matches(')')
            .split(',')
            .map(|c| c.trim().parse().unwrap())
            .collect();
        (v[0], v[1], v[2])
    };
    let close = |a: (u8, u8, u8), b: (u8, u8, u8)| {
        a.0.abs_diff(b.0) <= 8 && a.1.abs_diff(b.1) <= 8 && a.2.abs_diff(b.2) <= 8
    };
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

    // No console errors (chromedriver's browser log).
    let severe = console_errors(&s);
    assert!(severe.is_empty(), "console errors: {severe:?}");

    s.call("DELETE", "", None);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "viewer_in_headless_chromium: {:.1} s (run, browser, checks)",
        started.elapsed().as_secs_f64()
    );
}
