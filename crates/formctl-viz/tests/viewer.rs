//! view.html: self-contained, reproducible, its data the run's (decoded
//! here independently of any browser), decimated with a stated limit,
//! text escaped; the sweep page links runs or shows their command.

use std::f64::consts::PI;

use base64::Engine as _;
use formctl_core::Vec2;
use formctl_viz::viewer::{
    MAX_VIEW_AGENTS, MAX_VIEW_SAMPLES, SweepPage, SweepRow, SweepTable, ViewerData, ViewerError,
    sweep_html, viewer_html,
};
use formctl_viz::{Robots, RunData, SafetyRadius};
use serde_json::{Value, json};

struct Run {
    t: Vec<f64>,
    target: Vec<Vec2>,
    positions: Vec<Vec2>,
    formation: Vec<Vec2>,
    radii: Vec<f64>,
    edges: Vec<(usize, usize)>,
    alphahat: Vec<f64>,
    spacing: Vec<f64>,
    min_pair: Vec<f64>,
    agents: usize,
}

/// `n` agents on circles around a target moving along x, a ring graph.
fn run(n: usize, records: usize) -> Run {
    let t: Vec<f64> = (0..records).map(|k| 0.05 * k as f64).collect();
    let target: Vec<Vec2> = t
        .iter()
        .map(|&t| Vec2::new(0.2 * t + 3.0, (0.2 * t).sin()))
        .collect();
    let mut positions = Vec::with_capacity(n * records);
    for (r, &tk) in t.iter().enumerate() {
        for i in 0..n {
            let a = 0.5 * tk + i as f64;
            let rho = 1.0 + i as f64 * 0.01 + 1.0 / (1.0 + tk);
            positions.push(target[r] + Vec2::new(rho * a.cos(), rho * a.sin()));
        }
    }
    let edges: Vec<(usize, usize)> = (0..n).map(|i| (i, (i + 1) % n)).collect();
    let alphahat = (0..records * n).map(|k| 1.0 + 1e-3 * k as f64).collect();
    Run {
        formation: (0..n)
            .map(|i| Vec2::new((i as f64).cos(), (i as f64).sin()))
            .collect(),
        radii: vec![1.0; n],
        spacing: vec![1.0; n],
        min_pair: vec![0.5; records],
        t,
        target,
        positions,
        edges,
        alphahat,
        agents: n,
    }
}

impl Run {
    fn data<'a>(&'a self, title: &'a str, toml: &'a str, metrics: &'a Value) -> ViewerData<'a> {
        ViewerData {
            run: RunData {
                title,
                t: &self.t,
                target: &self.target,
                positions: &self.positions,
                agents: self.agents,
                formation: &self.formation,
                robots: None,
                safety: None,
            },
            radii: &self.radii,
            edges: &self.edges,
            alphahat: &self.alphahat,
            spacing: &self.spacing,
            min_pair: &self.min_pair,
            scenario_toml: toml,
            scenario_toml_bytes: toml.len(),
            metrics: Some(metrics),
        }
    }
}

/// The page's data element, parsed.
fn payload(html: &str) -> Value {
    let start = html
        .find("<script id=\"formctl-data\" type=\"application/json\">")
        .unwrap();
    let rest = &html[start..];
    let body = &rest[rest.find('>').unwrap() + 1..rest.find("</script>").unwrap()];
    serde_json::from_str(&body.replace("<\\/", "</")).unwrap()
}

fn bytes(v: &Value) -> Vec<u8> {
    base64::engine::general_purpose::STANDARD
        .decode(v.as_str().unwrap())
        .unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    bytes(v)
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn f32s(v: &Value) -> Vec<f64> {
    bytes(v)
        .chunks_exact(4)
        .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
        .collect()
}

#[test]
fn the_page_is_self_contained_reproducible_and_holds_the_run() {
    let r = run(7, 300);
    let metrics = json!({"agents": 7, "final": {"t": 14.95}});
    let html = viewer_html(&r.data("paper (continuous)", "name = \"paper\"\n", &metrics)).unwrap();
    let again = viewer_html(&r.data("paper (continuous)", "name = \"paper\"\n", &metrics)).unwrap();
    assert!(html == again, "two renders differ");
    // Offline: no external script, style, image or link.
    for bad in ["http://", "https://", " src=", "<link", "@import"] {
        assert!(!html.contains(bad), "the page refers outside itself: {bad}");
    }
    assert!(html.contains("window.formctl"), "no test hook");
    assert!(
        html.contains("name = &quot;paper&quot;"),
        "resolved scenario missing"
    );
    assert!(html.contains("14.95"), "metrics missing");
    assert!(!html.contains("Decimated"), "a small run is not decimated");
    // The data decode to the run: times and target exactly, positions to
    // within float32 of the offsets from the target.
    let d = payload(&html);
    assert_eq!(d["agentNumbers"], json!([1, 2, 3, 4, 5, 6, 7]));
    assert_eq!(f64s(&d["t"]), r.t);
    let target = f64s(&d["target"]);
    let rel = f32s(&d["rel"]);
    for k in 0..r.t.len() {
        assert_eq!(
            (target[2 * k], target[2 * k + 1]),
            (r.target[k].x, r.target[k].y)
        );
        for i in 0..7 {
            let p = r.positions[k * 7 + i];
            let (x, y) = (
                target[2 * k] + rel[2 * (k * 7 + i)],
                target[2 * k + 1] + rel[2 * (k * 7 + i) + 1],
            );
            assert!(
                (x - p.x).abs() < 1e-6 && (y - p.y).abs() < 1e-6,
                "record {k}, agent {}",
                i + 1
            );
        }
    }
    // Spacing errors: alphahat - d, record-major, every edge.
    let sp = f32s(&d["spacing"]);
    assert_eq!(sp.len(), 300 * 7);
    assert!((sp[5 * 7 + 3] - (r.alphahat[5 * 7 + 3] - 1.0)).abs() < 1e-6);
    assert_eq!(
        d["edges"][6],
        json!([6, 0, 7, 1]),
        "edge 7 -> 1 (slots and numbers)"
    );
    // Nothing left out, nothing said.
    assert_eq!((&d["note"], &d["decimated"]), (&json!(""), &json!(false)));
}

#[test]
fn large_runs_are_decimated_and_the_page_says_so() {
    let n = 5000;
    let records = 600;
    let r = run(n, records);
    let m = json!({});
    // A swarm's resolved scenario lists every position: the panel is cut.
    let toml: String = (0..n)
        .map(|i| format!("    [{i}.123456789, 1.987654321],\n"))
        .collect();
    let html = viewer_html(&r.data("swarm", &toml, &m)).unwrap();
    assert!(html.contains("the whole text is scenario.toml, next to this page"));
    assert!(
        !html.contains("[4999.123456789"),
        "the scenario was not cut"
    );
    let d = payload(&html);
    let kept = d["agentNumbers"].as_array().unwrap();
    assert_eq!(kept.len(), MAX_VIEW_AGENTS);
    assert_eq!(kept[1], json!(6), "every 5th agent");
    let t = f64s(&d["t"]);
    // 1000 kept agents x records within the sample budget, and the last record kept.
    assert!(t.len() * MAX_VIEW_AGENTS <= MAX_VIEW_SAMPLES + MAX_VIEW_AGENTS);
    assert_eq!(*t.last().unwrap(), *r.t.last().unwrap());
    assert!(t.len() < records);
    assert_eq!(d["decimated"], json!(true));
    let note = d["note"].as_str().unwrap();
    assert!(
        note.contains("1000 of 5000 agents shown (every 5th)"),
        "{note}"
    );
    let kept_edges = d["edges"].as_array().unwrap().len();
    assert!(kept_edges < 5000, "{kept_edges}");
    assert!(
        note.contains(&format!("spacing errors of {kept_edges} of 5000 edges")),
        "{note}"
    );
    assert!(
        note.contains(&format!("{} of {records} records", t.len())),
        "{note}"
    );
    assert!(
        html.contains("Decimated for the page"),
        "the page does not say it"
    );
    assert!(html.len() < 8_000_000, "page of {} bytes", html.len());
}

#[test]
fn text_is_escaped_and_cannot_close_the_script() {
    let r = run(3, 10);
    let m = json!({"note": "</script><script>alert(1)</script>"});
    let html = viewer_html(&r.data("<b>bold</b> & co", "name = \"</script>\"", &m)).unwrap();
    assert!(html.contains("<h1>&lt;b&gt;bold&lt;/b&gt; &amp; co</h1>"));
    assert!(html.contains("<title>formctl · &lt;b&gt;bold"));
    assert!(
        !html.contains("<b>bold</b> &amp;"),
        "markup in the page's text"
    );
    // One data script and one code script, whatever the text holds.
    assert_eq!(
        html.matches("</script>").count(),
        2,
        "a string closed a script element"
    );
    assert_eq!(payload(&html)["title"], json!("<b>bold</b> & co"));
}

#[test]
fn inconsistent_data_are_refused() {
    let mut r = run(3, 10);
    let m = json!({});
    r.radii.pop();
    assert!(matches!(
        viewer_html(&r.data("x", "", &m)),
        Err(ViewerError::Data(_))
    ));
    let mut r = run(3, 10);
    r.alphahat.pop();
    assert!(viewer_html(&r.data("x", "", &m)).is_err());
    let mut r = run(3, 10);
    r.edges[0] = (0, 3);
    assert!(viewer_html(&r.data("x", "", &m)).is_err());
}

/// The text of every `<td>` of the table `id` of a page, unescaped, row by
/// row (markup inside a cell, such as `<code>`, dropped).
fn table_cells(html: &str, id: &str) -> Vec<Vec<String>> {
    let start = html
        .find(&format!("<table id=\"{id}\""))
        .unwrap_or_else(|| panic!("no table {id}"));
    let table = &html[start..start + html[start..].find("</table>").unwrap()];
    let body = table.split("<tbody>").nth(1).unwrap();
    body.split("<tr>")
        .skip(1)
        .map(|row| {
            row.split("<td>")
                .skip(1)
                .map(|cell| {
                    let cell = cell.split("</td>").next().unwrap();
                    let mut text = String::new();
                    let mut in_tag = false;
                    for c in cell.chars() {
                        match c {
                            '<' => in_tag = true,
                            '>' => in_tag = false,
                            c if !in_tag => text.push(c),
                            _ => {}
                        }
                    }
                    text.replace("&lt;", "<")
                        .replace("&gt;", ">")
                        .replace("&quot;", "\"")
                        .replace("&amp;", "&")
                })
                .collect()
        })
        .collect()
}

#[test]
fn sweep_page_links_kept_runs_and_shows_the_command_of_the_others() {
    let command =
        "formctl run base.toml --set 'topology.preset=\"ring\"' --set controller.mu=-2 --out run-1";
    let page = SweepPage {
        title: "gain sweep <mu>".into(),
        notes: vec!["sampled & <b>bold</b>".into()],
        figures: vec!["success.png".into()],
        tables: vec![
            SweepTable {
                title: "Per point".into(),
                columns: vec!["point".into(), "converged".into()],
                rows: vec![SweepRow {
                    cells: vec!["0".into(), "50.0%".into()],
                    link: None,
                    command: None,
                }],
            },
            SweepTable {
                title: "Runs".into(),
                columns: vec!["run".into(), "mu".into(), "converged".into()],
                rows: vec![
                    SweepRow {
                        cells: vec!["0".into(), "-1".into(), "true".into()],
                        link: Some("runs/0000/view.html".into()),
                        command: None,
                    },
                    SweepRow {
                        cells: vec!["1".into(), "-2".into(), "false".into()],
                        link: None,
                        command: Some(command.into()),
                    },
                ],
            },
        ],
    };
    let html = sweep_html(&page);
    assert!(html.contains("<a href=\"runs/0000/view.html\">open viewer</a>"));
    assert_eq!(
        html.matches("<a href=").count(),
        1,
        "only the kept run is linked"
    );
    assert!(html.contains("gain sweep &lt;mu&gt;"));
    assert!(html.contains("<p>sampled &amp; &lt;b&gt;bold&lt;/b&gt;</p>"));
    assert!(!html.contains("<b>"), "text is escaped");
    assert!(html.contains("<img src=\"success.png\""));
    for c in [
        "<th data-col=\"0\">run</th>",
        "<th data-col=\"1\">mu</th>",
        "<th data-col=\"2\">converged</th>",
    ] {
        assert!(html.contains(c), "{c}");
    }
    // The cells decode to what was given; the per-point table has no
    // reproduce column (none of its rows has a link or a command).
    assert_eq!(table_cells(&html, "table-0"), [["0", "50.0%"]]);
    assert_eq!(
        table_cells(&html, "table-1"),
        [
            vec!["0", "-1", "true", "open viewer"],
            vec!["1", "-2", "false", command],
        ]
    );
    assert_eq!(html.matches("<th>reproduce</th>").count(), 1);
    assert_eq!(
        html.matches("<tr>").count(),
        5,
        "two headers and three rows"
    );
    assert!(!html.contains("http"), "offline");
}

/// Headings that wind up past `pi` (a continuous run's unwrapped theta):
/// robot i at record r turns at `0.3 + 0.1 i` rad per record.
fn winding(n: usize, records: usize) -> Vec<f64> {
    (0..records * n)
        .map(|k| {
            let (r, i) = ((k / n) as f64, (k % n) as f64);
            -1.0 + (0.3 + 0.1 * i) * r
        })
        .collect()
}

fn robots_page(r: &Run, headings: &[f64], safety: Option<SafetyRadius>) -> String {
    let m = json!({});
    let mut data = r.data("robots", "", &m);
    data.run.robots = Some(Robots {
        headings,
        projection: 0.05,
    });
    data.run.safety = safety;
    viewer_html(&data).unwrap()
}

#[test]
fn robots_headings_and_the_safety_distance_are_in_the_page() {
    let r = run(7, 300);
    let headings = winding(7, 300);
    let safety = SafetyRadius {
        distance: 0.185,
        safety_radius: 0.135,
        projection: Some(0.05),
    };
    let html = robots_page(&r, &headings, Some(safety));
    let d = payload(&html);
    // float32 of the heading wrapped to [-pi, pi]: the same direction to
    // float32's precision, whatever the turns.
    let got = f32s(&d["headings"]);
    assert_eq!(got.len(), headings.len());
    for (k, (&g, &th)) in got.iter().zip(&headings).enumerate() {
        assert!(
            (-PI..=PI).contains(&g),
            "record {}, robot {}: {g}",
            k / 7,
            k % 7 + 1
        );
        let off = (th - g).sin().abs() + ((th - g).cos() - 1.0).abs();
        assert!(
            off < 4e-7,
            "record {}, robot {}: {g} for {th}",
            k / 7,
            k % 7 + 1
        );
    }
    assert_eq!(d["projection"], json!(0.05));
    assert_eq!(d["safety"]["distance"], json!(0.185));
    assert_eq!(d["safety"]["safetyRadius"], json!(0.135));
    assert!(d["robotGlyph"]["length"].as_f64().unwrap() > 0.0);
    // The toggle and the legend, saying what the shapes are.
    assert!(html.contains("<input id=\"show-safety\" type=\"checkbox\" checked> safety radius"));
    assert!(html.contains("centred on its controlled point, 0.05 ahead of the wheel axle"));
    assert!(html.contains(
        "safety radius D_s + l = 0.135 + 0.05 = 0.185 between controlled points: a circle of radius 0.0925 around each point"
    ));
    // Robots without a barrier: no toggle, no safety.
    let html = robots_page(&r, &headings, None);
    let d = payload(&html);
    assert!(d.get("safety").is_none() && !html.contains("id=\"show-safety\""));
    assert!(html.contains("id=\"legend\""));
    // Neither: the page is as it was, no legend, no new key.
    let m = json!({});
    let html = viewer_html(&r.data("plain", "", &m)).unwrap();
    let d = payload(&html);
    for key in ["headings", "projection", "robotGlyph", "safety"] {
        assert!(
            d.get(key).is_none(),
            "{key} in a page without robots or barrier"
        );
    }
    assert!(!html.contains("id=\"legend\"") && !html.contains("id=\"show-safety\""));
    // A page's headings must match its records and robots.
    let mut data = r.data("bad", "", &m);
    data.run.robots = Some(Robots {
        headings: &headings[1..],
        projection: 0.05,
    });
    assert!(matches!(viewer_html(&data), Err(ViewerError::Data(_))));
}

#[test]
fn a_decimated_page_keeps_the_headings_of_its_kept_robots_and_records() {
    let (n, records) = (5000, 600);
    let r = run(n, records);
    let headings = winding(n, records);
    let html = robots_page(&r, &headings, None);
    let d = payload(&html);
    let agents: Vec<usize> = d["agentNumbers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_u64().unwrap() as usize - 1)
        .collect();
    // The kept records: their times are the run's.
    let kept: Vec<usize> = f64s(&d["t"])
        .iter()
        .map(|t| r.t.iter().position(|x| x == t).unwrap())
        .collect();
    assert!(kept.len() < records && agents.len() == MAX_VIEW_AGENTS);
    let got = f32s(&d["headings"]);
    assert_eq!(got.len(), kept.len() * agents.len());
    for (q, &rec) in kept.iter().enumerate() {
        for (k, &i) in agents.iter().enumerate() {
            let (g, th) = (got[q * agents.len() + k], headings[rec * n + i]);
            assert!(
                (th - g).sin().abs() < 4e-7 && (th - g).cos() > 0.0,
                "record {rec}, robot {}: {g} for {th}",
                i + 1
            );
        }
    }
}

/// The drawing module (draw.js, shared with the playground, which has no
/// payload from Rust) holds the palette and the robots' triangle that the
/// viewer's payload carries from `plot::PALETTE` and `shapes::ROBOT_*`.
#[test]
fn the_drawing_module_has_the_figures_palette_and_robot_glyph() {
    let r = run(3, 10);
    let headings = winding(3, 10);
    let html = robots_page(&r, &headings, None);
    let d = payload(&html);
    let js = formctl_viz::viewer::DRAW_SCRIPT;
    assert!(html.contains(js), "the viewer inlines the drawing module");
    let glyph = format!(
        "const ROBOT_GLYPH = {{ length: {}, width: {} }};",
        d["robotGlyph"]["length"].as_f64().unwrap(),
        d["robotGlyph"]["width"].as_f64().unwrap()
    );
    assert!(js.contains(&glyph), "draw.js lacks `{glyph}`");
    let start = js.find("const PALETTE = [").unwrap();
    let end = start + js[start..].find("];").unwrap();
    let colours: Vec<Value> = js[start..end]
        .split('"')
        .filter(|s| s.starts_with("rgb("))
        .map(|s| json!(s))
        .collect();
    assert_eq!(Value::Array(colours), d["palette"]);
}
