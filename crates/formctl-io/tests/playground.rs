//! The playground (`scripts/build-playground`:
//! `target/playground/playground.html`) in headless Chromium, driven
//! through `window.formctl` and synthetic pointer events.
//!
//! What `formctl run` and `formctl check` give is computed here by the
//! library functions those commands call (`runner::run_scenario`, which
//! writes `trajectory.csv`, and `check::check_text`), natively; the page
//! computes the same in wasm. Positions are compared bit for bit.
//!
//! Without the page the test says it was skipped; with
//! `FORMCTL_REQUIRE_PLAYGROUND=1` (as `scripts/test-all` sets it, after
//! building the page) a missing page fails it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use base64::Engine as _;
use formctl_io::check::{check_scenario_with, check_text};
use formctl_io::output::DataFormat;
use formctl_io::runner::{RunOptions, run_scenario};
use formctl_io::scenario::{PAPER_CONTINUOUS, PAPER_SAMPLED, parse_scenario};
use formctl_sim::engine::NoObserver;
use serde_json::{Value, json};

use crate::browser::{
    Session, browser_or_skip, console_errors, open_browser, read_robots, read_trajectory,
};

fn page() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/playground/playground.html");
    if p.is_file() {
        return Some(p.canonicalize().unwrap());
    }
    if std::env::var("FORMCTL_REQUIRE_PLAYGROUND").is_ok_and(|v| v == "1") {
        panic!(
            "FORMCTL_REQUIRE_PLAYGROUND=1 but {} is missing: run scripts/build-playground",
            p.display()
        );
    }
    eprintln!(
        "SKIPPED playground_in_headless_chromium: no {} (scripts/build-playground makes it)",
        p.display()
    );
    None
}

/// Waits until the page has instantiated its module and drawn.
fn wait_ready(s: &Session) {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let state = s.script("return document.body.dataset.ready || null", json!([]));
        if state == json!("1") {
            return;
        }
        assert_ne!(
            state,
            json!("error"),
            "the page failed to start: {:?}",
            console_errors(s)
        );
        assert!(Instant::now() < deadline, "the page did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `f64` bits as the page gives them (hex of the IEEE 754 pattern).
const HEX: &str = "const dv = new DataView(new ArrayBuffer(8)); const hex = (x) => { dv.setFloat64(0, x); return dv.getBigUint64(0).toString(16); };";

/// JSON with every number as an `f64` (the browser sends `1.0` as `1`).
fn numeric(v: &Value) -> Value {
    match v {
        Value::Number(n) => json!(n.as_f64().unwrap()),
        Value::Array(a) => Value::Array(a.iter().map(numeric).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), numeric(v))).collect()),
        other => other.clone(),
    }
}

fn bits(v: &Value) -> u64 {
    u64::from_str_radix(v.as_str().unwrap(), 16).unwrap()
}

/// The page's record at or before `t`: its time and positions, as bits.
fn page_state(s: &Session, t: f64) -> (u64, Vec<(u64, u64)>) {
    let got = s.script(
        &format!("{HEX} const r = window.formctl.run_to(arguments[0]); return {{t: hex(r.t), p: window.formctl.positions().map(q => [hex(q[0]), hex(q[1])])}};"),
        json!([t]),
    );
    let p = got["p"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| (bits(&q[0]), bits(&q[1])))
        .collect();
    (bits(&got["t"]), p)
}

fn load(s: &Session, text: &str) -> Value {
    s.script("return window.formctl.load(arguments[0]);", json!([text]))
}

fn set(s: &Session, key: &str, value: &str) -> Value {
    s.script(
        "return window.formctl.set(arguments[0], arguments[1]);",
        json!([key, value]),
    )
}

/// A sampled ring of 10^4 agents (the issue's swarm), recorded every half
/// second so that the page keeps it.
const RING_10K: &str = r#"name = "ring-10k"
[controller]
lambda = 0.5
gamma = 1.0
mu = -1.0
c = 1.1
[formation]
preset = "polygon"
count = 10000
radius = 5.0
[topology]
preset = "ring"
[target]
motion = "static"
[initial]
random = { region = "disk", radius = 8.0, seed = 1 }
[simulation]
mode = "sampled"
period = 0.1
duration = 60.0
output_interval = 0.5
"#;

/// 100 agents on a ring (the issue's bound for the analysis), sampled.
fn ring_100() -> String {
    RING_10K
        .replace("ring-10k", "ring-100")
        .replace("count = 10000", "count = 100")
        .replace("output_interval = 0.5", "output_interval = 0.1")
}

/// `formctl run` of `scenario` into `out`, its data as CSV, no figures.
fn run_csv(
    scenario: &formctl_io::scenario::Scenario,
    out: &Path,
) -> formctl_io::runner::RunOutcome {
    run_scenario(
        scenario,
        &RunOptions {
            out: out.to_path_buf(),
            format: DataFormat::Csv,
            plots: false,
        },
        &mut NoObserver,
    )
    .unwrap()
}

#[test]
fn playground_in_headless_chromium() {
    let Some(page) = page() else { return };
    let Some((chromium, chromedriver)) = browser_or_skip("playground_in_headless_chromium") else {
        return;
    };
    let started = Instant::now();
    let dir = std::env::temp_dir().join(format!("formctl-playground-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (_driver, s) = open_browser(&chromium, &chromedriver, &dir.join("profile"));
    let url = format!("file://{}", page.display());
    s.call("POST", "/url", Some(json!({ "url": url })));
    wait_ready(&s);

    // 1. Without edits, the paper's two runs are `formctl run`'s, bit for
    //    bit, at every record time asked for (t = 60 the last).
    for (name, text) in [
        ("paper-sampled", PAPER_SAMPLED),
        ("paper-continuous", PAPER_CONTINUOUS),
    ] {
        assert_eq!(load(&s, text)["ok"], json!(true), "{name}");
        let scenario = parse_scenario(text).unwrap();
        let out = dir.join(name);
        let run = run_csv(&scenario, &out);
        let records = read_trajectory(&out.join("trajectory.csv"));
        let summary = s.script("return window.formctl.summary();", json!([]));
        assert_eq!(
            summary["engine"],
            json!(run.report.engine),
            "{name}: the engine"
        );
        assert_eq!(
            summary["records"],
            json!(records.len()),
            "{name}: the records"
        );
        for t in [0.0, 13.7, 42.05, 60.0] {
            let r = records.iter().rposition(|(rt, _)| *rt <= t).unwrap();
            let (pt, p) = page_state(&s, t);
            assert_eq!(pt, records[r].0.to_bits(), "{name}: the record at t = {t}");
            let want: Vec<(u64, u64)> = records[r].1[1..]
                .iter()
                .map(|&(x, y)| (x.to_bits(), y.to_bits()))
                .collect();
            assert_eq!(p, want, "{name}: positions at t = {t}, bit for bit");
        }
        eprintln!(
            "playground: {name} bit for bit with formctl run at t = 0, 13.7, 42.05, 60 ({} engine)",
            run.report.engine
        );
    }

    // 1b. `scenarios/robotarium.toml` (unicycles, a barrier, the gternal
    //     profile): positions and headings are `formctl run`'s bit for bit
    //     to t = 60, the page's report is its `metrics.json` (but the
    //     wall time), and the page shows the verdict and counts it holds.
    let robotarium = formctl_io::scenario::SHIPPED
        .iter()
        .find(|(n, _)| *n == "robotarium.toml")
        .unwrap()
        .1;
    assert_eq!(load(&s, robotarium)["ok"], json!(true));
    let out = dir.join("robotarium");
    run_csv(&parse_scenario(robotarium).unwrap(), &out);
    let records = read_robots(&out.join("trajectory.csv"));
    for t in [0.0, 13.7, 42.05, 60.0] {
        let r = records.iter().rposition(|(rt, _)| *rt <= t).unwrap();
        let got = s.script(
            &format!("{HEX} const f = window.formctl, r = f.run_to(arguments[0]); return {{t: hex(r.t), p: f.positions().map(q => [hex(q[0]), hex(q[1])]), h: f.headings().map(hex)}};"),
            json!([t]),
        );
        assert_eq!(
            bits(&got["t"]),
            records[r].0.to_bits(),
            "robotarium: t = {t}"
        );
        let hex = |x: f64| json!(format!("{:x}", x.to_bits()));
        let want_p: Vec<Value> = records[r]
            .1
            .iter()
            .map(|p| json!([hex(p.0), hex(p.1)]))
            .collect();
        let want_h: Vec<Value> = records[r].1.iter().map(|p| hex(p.2)).collect();
        assert_eq!(
            got["p"],
            json!(want_p),
            "robotarium: positions at t = {t}, bit for bit"
        );
        assert_eq!(
            got["h"],
            json!(want_h),
            "robotarium: headings at t = {t}, bit for bit"
        );
    }
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let shown = s.script(
        "return {report: window.formctl.report(), verdict: document.getElementById('verdict').textContent, table: document.getElementById('safety').textContent, hidden: document.getElementById('robots').hidden, toggle: document.getElementById('safety-toggle').hidden};",
        json!([]),
    );
    let mut report = shown["report"].clone();
    assert!(
        report["wall_time_s"].as_f64().unwrap() > 0.0,
        "the page's wall time"
    );
    let mut want = metrics.clone();
    for m in [&mut report, &mut want] {
        m.as_object_mut().unwrap().remove("wall_time_s");
    }
    assert_eq!(
        numeric(&report),
        numeric(&want),
        "the page's report is metrics.json"
    );
    let (sf, rb) = (&metrics["safety"], &metrics["robotarium"]);
    assert!(sf.is_object() && rb.is_object(), "{metrics}");
    assert_eq!(shown["verdict"], rb["verdict"]);
    assert_eq!(rb["verdict"], json!("accepted"));
    let table = shown["table"].as_str().unwrap();
    for count in [
        format!(
            "{} too close, {} outside, {} actuator errors in {} iterations of {} robots",
            rb["too_close"], rb["outside"], rb["actuator"], rb["iterations"], rb["robots"]
        ),
        format!("% of {} steps", sf["steps"]),
        format!("infeasible steps{}", sf["infeasible_steps"]),
    ] {
        assert!(table.contains(&count), "the page shows `{count}`: {table}");
    }
    assert_eq!(
        (shown["hidden"].clone(), shown["toggle"].clone()),
        (json!(false), json!(false))
    );
    eprintln!(
        "playground: robotarium bit for bit with formctl run at t = 0, 13.7, 42.05, 60 (positions and headings); its report is metrics.json ({} {})",
        rb["profile"], rb["verdict"]
    );
    if let Some(keep) = std::env::var_os("FORMCTL_PLAYGROUND_ROBOT_SCREENSHOT") {
        s.script(
            "window.formctl.run_to(100); window.scrollTo(0, 0);",
            json!([]),
        );
        let png = s.call("GET", "/screenshot", None);
        let png = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().unwrap())
            .unwrap();
        std::fs::write(keep, png).unwrap();
    }
    // The paper's file has neither a barrier nor a testbed: nothing shown.
    assert_eq!(load(&s, PAPER_SAMPLED)["ok"], json!(true));
    let none = s.script(
        "return {h: window.formctl.headings(), safety: window.formctl.report().safety, hidden: document.getElementById('robots').hidden};",
        json!([]),
    );
    assert_eq!(none, json!({"h": null, "safety": null, "hidden": true}));

    // 2. c below c_min: Theorem 1's verdict turns to "not satisfied", as
    //    `check` says of the page's TOML.
    assert_eq!(load(&s, PAPER_SAMPLED)["ok"], json!(true));
    let a = s.script("return window.formctl.analysis();", json!([]));
    assert_eq!(a["bounds"]["c_satisfied"], json!(true));
    let c_min = a["bounds"]["c_min"].as_f64().unwrap();
    assert_eq!(
        set(&s, "controller.c", &format!("{:?}", 0.9 * c_min))["ok"],
        json!(true)
    );
    let a = s.script("return window.formctl.analysis();", json!([]));
    assert_eq!(a["bounds"]["c_satisfied"], json!(false));
    let shown = s.script(
        "return document.getElementById('analysis').textContent;",
        json!([]),
    );
    assert!(shown.as_str().unwrap().contains("not satisfied"), "{shown}");
    let toml = s.script("return window.formctl.toml();", json!([]));
    let native = check_text(toml.as_str().unwrap(), &[], false).to_json();
    assert_eq!(
        numeric(&native["bounds"]),
        numeric(&a["bounds"]),
        "the page's bounds are check's"
    );
    assert_eq!(
        native["warnings"], a["warnings"],
        "the page's warnings are check's"
    );
    assert_eq!(set(&s, "controller.c", "1.1")["ok"], json!(true));

    // 3. Agent 1 dragged by pointer events to points around the target's
    //    start: its start moves there, and the winding verdict is the one
    //    `check` gives for the downloaded TOML, every time; it flips.
    let mut verdicts = Vec::new();
    for k in 0..12 {
        let a = std::f64::consts::TAU * k as f64 / 12.0;
        let to = (2.5 * a.cos(), 2.5 * a.sin());
        let moved = s.script(
            &(HEX.to_string() + " const [k, x, y] = arguments; const f = window.formctl; f.run_to(0); \
             const c = document.getElementById('arena'); \
             const from = f.toClient(...f.starts()[k]), to = f.toClient(x, y); \
             const ev = (type, p) => c.dispatchEvent(new PointerEvent(type, {clientX: p[0], clientY: p[1], bubbles: true, pointerId: 1, isPrimary: true, pointerType: 'mouse', buttons: type === 'pointerup' ? 0 : 1})); \
             ev('pointerdown', from); for (let i = 1; i <= 4; i++) ev('pointermove', [from[0] + (to[0] - from[0]) * i / 4, from[1] + (to[1] - from[1]) * i / 4]); ev('pointerup', to); \
             const a = f.toClient(0, 0), b = f.toClient(1, 0); \
             return {start: f.starts()[k], bits: f.starts()[k].map(hex), px: Math.hypot(b[0] - a[0], b[1] - a[1]), toml: f.toml(), analysis: f.analysis(), errors: f.errors()};"),
            json!([0, to.0, to.1]),
        );
        assert_eq!(moved["errors"], json!([]), "drag {k}");
        let start = (
            moved["start"][0].as_f64().unwrap(),
            moved["start"][1].as_f64().unwrap(),
        );
        // Where it was dropped, to the pixel (pointer events may round
        // client coordinates).
        let pixel = 1.0 / moved["px"].as_f64().unwrap();
        assert!(
            (start.0 - to.0).hypot(start.1 - to.1) < pixel,
            "drag {k}: agent 1 starts at {start:?}, dropped at {to:?} (a pixel is {pixel})"
        );
        let toml = moved["toml"].as_str().unwrap();
        let file = parse_scenario(toml).unwrap();
        // The downloaded file holds the page's start, bit for bit.
        let p0 = file.initial_positions()[0];
        assert_eq!(
            (p0.x.to_bits(), p0.y.to_bits()),
            (bits(&moved["bits"][0]), bits(&moved["bits"][1]))
        );
        let native = check_text(toml, &[], false).to_json();
        let page_verdict = &moved["analysis"]["analysis"]["winding_consistent"];
        assert_eq!(
            page_verdict, &native["analysis"]["winding_consistent"],
            "drag {k}"
        );
        verdicts.push(page_verdict.as_bool().unwrap());
    }
    assert!(
        verdicts.contains(&true) && verdicts.contains(&false),
        "dragging agent 1 around the target never flipped the winding verdict: {verdicts:?}"
    );

    // 3b. The other tools of the arena and the menus, through the DOM: an
    //     edge added and removed by clicking two agents, an agent stopped
    //     by a click (an `[[events]]` entry at the current time), a ghost
    //     ring dragged (`formation.points`), a preset chosen.
    assert_eq!(load(&s, PAPER_SAMPLED)["ok"], json!(true));
    const CLICK: &str = "const f = window.formctl, c = document.getElementById('arena'); \
        const ev = (type, p) => c.dispatchEvent(new PointerEvent(type, {clientX: p[0], clientY: p[1], bubbles: true, pointerId: 1, isPrimary: true, pointerType: 'mouse', buttons: type === 'pointerup' ? 0 : 1})); \
        const click = (k) => { const p = f.toClient(...f.positions()[k]); ev('pointerdown', p); ev('pointerup', p); }; \
        const tool = (name) => document.querySelector('input[name=tool][value=' + name + ']').click();";
    let edges = s.script(
        &(CLICK.to_string() + " tool('edge'); f.run_to(30); click(0); click(2); const added = f.toml(); click(0); click(2); return {added: added, removed: f.toml(), errors: f.errors()};"),
        json!([]),
    );
    assert_eq!(edges["errors"], json!([]));
    let added = parse_scenario(edges["added"].as_str().unwrap()).unwrap();
    assert!(
        added
            .topology()
            .edges()
            .iter()
            .any(|e| (e.i, e.j) == (0, 2)),
        "agent 1 measures agent 3"
    );
    assert_eq!(added.topology().edges().len(), 8);
    let removed = parse_scenario(edges["removed"].as_str().unwrap()).unwrap();
    assert_eq!(
        removed.topology().edges(),
        parse_scenario(PAPER_SAMPLED).unwrap().topology().edges()
    );
    let stopped = s.script(
        &(HEX.to_string() + CLICK + " tool('stop'); f.run_to(10); click(1); const at10 = f.positions()[1].map(hex); f.run_to(30); return {doc: f.document(), summary: f.summary(), at10: at10, at30: f.positions()[1].map(hex), t: f.t};"),
        json!([]),
    );
    assert_eq!(
        numeric(&stopped["summary"]["events"]),
        numeric(&json!([{"t": 10.0, "agent": 2, "spanning_tree": true}])),
        "{stopped}"
    );
    assert!(
        stopped["doc"].as_str().unwrap().contains("agent = 2\n"),
        "{stopped}"
    );
    assert_eq!(
        stopped["at10"], stopped["at30"],
        "agent 2 stands still after its stop"
    );
    assert_eq!(
        stopped["t"].as_f64(),
        Some(30.0),
        "the page stays at its time through the edit"
    );
    let dragged = s.script(
        &(CLICK.to_string() + " tool('formation'); f.run_to(0); const q = f.formation()[0], o = f.target(); \
            const from = f.toClient(o[0] + q[0], o[1] + q[1]), to = f.toClient(o[0] + q[0] + 0.5, o[1] + q[1] + 0.3); \
            ev('pointerdown', from); ev('pointermove', to); ev('pointerup', to); tool('start'); \
            const a = f.toClient(0, 0), b = f.toClient(1, 0); \
            return {q: q, moved: f.formation()[0], doc: f.document(), px: Math.hypot(b[0] - a[0], b[1] - a[1]), errors: f.errors()};"),
        json!([]),
    );
    assert_eq!(dragged["errors"], json!([]), "{dragged}");
    assert!(
        dragged["doc"].as_str().unwrap().contains("points = "),
        "{dragged}"
    );
    let (q, m) = (&dragged["q"], &dragged["moved"]);
    let dx = m[0].as_f64().unwrap() - q[0].as_f64().unwrap() - 0.5;
    let dy = m[1].as_f64().unwrap() - q[1].as_f64().unwrap() - 0.3;
    assert!(
        dx.hypot(dy) < 1.0 / dragged["px"].as_f64().unwrap(),
        "the ghost ring moved with the pointer: {dragged}"
    );
    let shape = s.script(
        "const sel = document.querySelector('[data-key=\"formation.preset\"] select'); sel.value = 'polygon'; sel.dispatchEvent(new Event('change')); return {doc: window.formctl.document(), errors: window.formctl.errors()};",
        json!([]),
    );
    assert_eq!(shape["errors"], json!([]), "{shape}");
    assert!(
        shape["doc"]
            .as_str()
            .unwrap()
            .contains("preset = \"polygon\""),
        "{shape}"
    );

    // 4. The URL fragment holds the scenario: a fresh page opened on the
    //    link shows the same document, the same resolved file and the
    //    same run.
    assert_eq!(set(&s, "controller.gamma", "1.25")["ok"], json!(true));
    let before = s.script(
        &format!("{HEX} const f = window.formctl; f.run_to(60); return {{link: f.link(), doc: f.document(), toml: f.toml(), p: f.positions().map(q => [hex(q[0]), hex(q[1])])}};"),
        json!([]),
    );
    // "Download TOML" after the edits (a gain, a dragged start): the file
    // runs to the page's numbers.
    let downloaded = parse_scenario(before["toml"].as_str().unwrap()).unwrap();
    let out = dir.join("downloaded");
    run_csv(&downloaded, &out);
    let last = read_trajectory(&out.join("trajectory.csv")).pop().unwrap();
    let want: Vec<Value> = last.1[1..]
        .iter()
        .map(|&(x, y)| json!([format!("{:x}", x.to_bits()), format!("{:x}", y.to_bits())]))
        .collect();
    assert_eq!(
        before["p"],
        json!(want),
        "the downloaded file runs to the page's positions"
    );
    let link = before["link"].as_str().unwrap().to_string();
    assert!(
        link.starts_with(&url) && link.contains("#scenario="),
        "{link}"
    );
    s.call("POST", "/url", Some(json!({"url": "about:blank"})));
    s.call("POST", "/url", Some(json!({ "url": link })));
    wait_ready(&s);
    let after = s.script(
        &format!("{HEX} const f = window.formctl; f.run_to(60); return {{link: f.link(), doc: f.document(), toml: f.toml(), p: f.positions().map(q => [hex(q[0]), hex(q[1])])}};"),
        json!([]),
    );
    assert_eq!(
        after, before,
        "the link reproduces the scenario and its run"
    );

    // 5. Bad input: refused next to its field, nothing half-applied, the
    //    page still answering.
    let toml_before = s.script("return window.formctl.toml();", json!([]));
    let r = set(&s, "controller.lambda", "-1.0");
    assert_eq!(r["ok"], json!(false));
    assert_eq!(r["errors"][0]["field"], json!("controller.lambda"), "{r}");
    let slot = s.script(
        "return document.querySelector('.knob[data-key=\"controller.lambda\"] .err').textContent;",
        json!([]),
    );
    assert!(
        slot.as_str().unwrap().starts_with("controller.lambda: "),
        "{slot}"
    );
    let r = s.script(
        "return window.formctl.set_all(['formation.radii=[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]', 'formation.spacing=[[1, 2, 1.0], [2, 3, 1.0], [3, 4, 1.0], [4, 5, 1.0], [5, 6, 1.0], [6, 7, 1.0], [7, 1, 1.0]]']);",
        json!([]),
    );
    assert_eq!(r["ok"], json!(false));
    assert!(
        r["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("not admissible"),
        "{r}"
    );
    let slot = s.script("return document.querySelector('fieldset[data-table=\"formation\"] .table-err').textContent;", json!([]));
    assert!(slot.as_str().unwrap().contains("not admissible"), "{slot}");
    let r = load(&s, "name = \"broken\"\n[controller\nlambda = 0.5\n");
    assert_eq!(r["ok"], json!(false));
    let native = check_text("name = \"broken\"\n[controller\nlambda = 0.5\n", &[], false).to_json();
    assert_eq!(
        r["errors"], native["errors"],
        "malformed TOML: the errors `check` lists"
    );
    let r = load(&s, "name = \"x\"\n[controller]\nlambda = -1.0\n");
    let native = check_text("name = \"x\"\n[controller]\nlambda = -1.0\n", &[], false).to_json();
    assert_eq!(
        r["errors"], native["errors"],
        "invalid values: the errors `check` lists"
    );
    assert_eq!(
        s.script("return window.formctl.toml();", json!([])),
        toml_before,
        "nothing half-applied"
    );
    // A file dropped on the page: a bad one lists check's errors and
    // changes nothing, a good one loads.
    const DROP: &str = "const dt = new DataTransfer(); dt.items.add(new File([arguments[0]], 'dropped.toml')); \
        document.dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));";
    let bad = "name = \"x\"\n[controller]\nlambda = -1.0\n";
    let listed = s.script_async(
        &(DROP.to_string() + " const done = arguments[arguments.length - 1]; setTimeout(() => done(Array.from(document.querySelectorAll('#load-errors li')).map(e => e.textContent)), 300);"),
        json!([bad]),
    );
    let native: Vec<String> = check_text(bad, &[], false)
        .errors
        .iter()
        .map(|e| format!("{}: {}", e.field, e.message))
        .collect();
    assert_eq!(listed, json!(native), "a dropped file's errors are check's");
    assert_eq!(
        s.script("return window.formctl.toml();", json!([])),
        toml_before
    );
    let name = s.script_async(
        &(DROP.to_string() + " const done = arguments[arguments.length - 1]; setTimeout(() => done(document.getElementById('name').textContent), 300);"),
        json!([PAPER_CONTINUOUS]),
    );
    assert_eq!(name, json!("paper-continuous"), "a dropped good file loads");
    assert_eq!(
        set(&s, "controller.c", "1.2")["ok"],
        json!(true),
        "the page still takes edits"
    );

    // 6. Frames per second while playing (measured and reported; asserted
    //    only loosely: the machine is shared).
    let mut report = Vec::new();
    for (name, text, speed, bare) in [
        ("paper-sampled", PAPER_SAMPLED as &str, 16, false),
        (
            "paper-sampled, agents only (no trails, ghost, edges)",
            PAPER_SAMPLED,
            16,
            true,
        ),
        ("paper-continuous", PAPER_CONTINUOUS, 16, false),
        ("ring of 100 agents, sampled", &ring_100(), 16, false),
        ("ring of 10^4 agents, sampled", RING_10K, 4, false),
    ] {
        let t0 = Instant::now();
        assert_eq!(load(&s, text)["ok"], json!(true), "{name}");
        s.script(
            "for (const id of ['show-trails', 'show-ghost', 'show-edges']) document.getElementById(id).checked = !arguments[0];",
            json!([bare]),
        );
        let load_s = t0.elapsed().as_secs_f64();
        let timings = s.script("return window.formctl.timings();", json!([]));
        let fps = s.script_async(
            "const done = arguments[arguments.length - 1]; window.formctl.measureFps(3000, arguments[0]).then(done);",
            json!([speed]),
        );
        let f = fps["fps"].as_f64().unwrap();
        let line = format!(
            "{name} at {speed}x: {f:.1} frames/s over 3 s (drawing {:.1} ms a frame, worst frame {:.1} ms); load {load_s:.2} s, run {:.1} ms, check {:.1} ms",
            fps["draw_ms"].as_f64().unwrap(),
            fps["worst_ms"].as_f64().unwrap(),
            timings["run_ms"].as_f64().unwrap(),
            timings["check_ms"].as_f64().unwrap()
        );
        eprintln!("playground: {line}");
        assert!(f > 5.0, "{line}");
        report.push(line);
    }
    // Above LIVE_BOUNDARY_AGENTS the page checks every edit without the
    // true boundary and computes it in a worker: what it then shows is
    // `check`'s whole report.
    let ring_20 = ring_100().replace("count = 100", "count = 20");
    assert_eq!(load(&s, &ring_20)["ok"], json!(true));
    let t0 = Instant::now();
    let shown = s.script_async(
        "const done = arguments[arguments.length - 1]; window.formctl.shown_analysis().then(done);",
        json!([]),
    );
    let timings = s.script("return window.formctl.timings();", json!([]));
    // `check` without the mode trials, as the page documents it.
    let native = check_scenario_with(&parse_scenario(&ring_20).unwrap(), false, false).to_json();
    assert!(
        shown["analysis"]["stability_boundary"].is_number(),
        "{shown}"
    );
    for key in ["bounds", "warnings", "analysis"] {
        assert_eq!(
            numeric(&shown[key]),
            numeric(&native[key]),
            "ring of 20: {key}"
        );
    }
    let line = format!(
        "ring of 20 agents: check without h* {:.1} ms on every edit, h* in the worker {:.0} ms (shown {:.2} s after the load)",
        timings["check_ms"].as_f64().unwrap(),
        timings["boundaries_ms"].as_f64().unwrap(),
        t0.elapsed().as_secs_f64()
    );
    eprintln!("playground: {line}");
    report.push(line);
    if let Some(path) = std::env::var_os("FORMCTL_PLAYGROUND_REPORT") {
        std::fs::write(path, report.join("\n") + "\n").unwrap();
    }

    // The README's picture: the paper's sampled case at t = 24 s.
    if let Some(keep) = std::env::var_os("FORMCTL_PLAYGROUND_SCREENSHOT") {
        assert_eq!(load(&s, PAPER_SAMPLED)["ok"], json!(true));
        s.script(
            "window.formctl.run_to(24); window.scrollTo(0, 0);",
            json!([]),
        );
        let png = s.call("GET", "/screenshot", None);
        let png = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().unwrap())
            .unwrap();
        std::fs::write(keep, png).unwrap();
    }

    // 7. No console errors.
    let severe = console_errors(&s);
    assert!(severe.is_empty(), "console errors: {severe:?}");

    s.call("DELETE", "", None);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "playground_in_headless_chromium: {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
