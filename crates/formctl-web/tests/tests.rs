//! formctl-web on the host: the functions the page calls, against the
//! library calls they stand for. (The page itself, in wasm, is tested in
//! headless Chromium by formctl-io's `playground` test.)

use formctl_scenario::check::check_text;
use formctl_scenario::scenario::{PAPER_CONTINUOUS, PAPER_SAMPLED, parse_scenario};
use formctl_sim::Recording;
use formctl_web::{PAGE_MAX_VALUES, Playground};
use serde_json::{Value, json};

fn parse(s: &str) -> Value {
    serde_json::from_str(s).unwrap()
}

/// The page's run is the library's run of the same scenario, record for
/// record, bit for bit (the observer only copies).
#[test]
fn a_run_is_the_librarys_run() {
    for text in [PAPER_SAMPLED, PAPER_CONTINUOUS] {
        let mut pg = Playground::new();
        assert_eq!(parse(&pg.load(text))["ok"], json!(true));
        let summary = parse(&pg.run());
        let mut rec = Recording::default();
        let report = parse_scenario(text)
            .unwrap()
            .simulation_spec()
            .unwrap()
            .run(&mut rec)
            .unwrap();
        assert_eq!(summary["engine"], json!(report.engine));
        assert_eq!(summary["records"], json!(rec.len()));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&pg.times()), bits(&rec.t));
        let want: Vec<f64> = rec.positions.iter().flat_map(|p| [p.x, p.y]).collect();
        assert_eq!(bits(&pg.positions()), bits(&want));
        // The errors are each record's radius less R_i, and alphahat less
        // d_ij (the continuous angle error of the paper's law).
        let s = parse_scenario(text).unwrap();
        let (radii, d) = (s.formation().radii(), s.formation().spacing());
        let (rad, spc) = (pg.radial_errors(), pg.spacing_errors());
        for r in [0, rec.len() / 2, rec.len() - 1] {
            for i in 0..rec.agents {
                let want = (rec.position(r, i) - rec.target[r]).norm() - radii[i];
                assert_eq!(rad[r * rec.agents + i].to_bits(), want.to_bits());
            }
            for k in 0..rec.edges {
                assert_eq!(
                    spc[r * rec.edges + k].to_bits(),
                    (rec.alphahat(r, k) - d[k]).to_bits()
                );
            }
        }
    }
}

/// An edit is all or nothing: one bad override among good ones leaves the
/// document, the resolved file and the run as they were, and every error
/// names its key.
#[test]
fn a_refused_edit_changes_nothing() {
    let mut pg = Playground::new();
    pg.run();
    let (doc, toml, p) = (pg.document(), pg.toml(), pg.positions());
    let r = parse(&pg.set("controller.c=2.0\ncontroller.gamma=-1.0\nsimulation.nonsense=1"));
    assert_eq!(r["ok"], json!(false));
    let fields: Vec<&str> = r["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap())
        .collect();
    assert_eq!(
        fields,
        ["simulation.nonsense"],
        "the malformed override first, alone"
    );
    let r = parse(&pg.set("controller.c=2.0\ncontroller.gamma=-1.0"));
    assert_eq!(r["errors"][0]["field"], json!("controller.gamma"), "{r}");
    assert_eq!((pg.document(), pg.toml(), pg.positions()), (doc, toml, p));
    // A good edit is taken, and invalidates the run until the next one.
    assert_eq!(parse(&pg.set("controller.c=2.0"))["ok"], json!(true));
    assert!(pg.positions().is_empty());
    assert!(pg.toml().contains("c = 2.0"));
}

/// `load` lists the errors of a bad file exactly as `formctl check --json`
/// does (syntax with line and column, then every invalid value).
#[test]
fn load_lists_the_errors_check_lists() {
    for text in [
        "name = \"x\"\n[controller\n",
        "name = \"x\"\n[controller]\nlambda = -1.0\nmu = 0.0\n",
        &PAPER_SAMPLED.replace("c = 1.1", "c = \"fast\""),
    ] {
        let mut pg = Playground::new();
        let before = pg.toml();
        let r = parse(&pg.load(text));
        assert_eq!(r["ok"], json!(false));
        assert_eq!(
            r["errors"],
            check_text(text, &[], false).to_json()["errors"],
            "{text}"
        );
        assert_eq!(pg.toml(), before);
    }
}

/// The analysis is `check --json`'s report of the resolved file, without
/// the mode trials.
#[test]
fn the_analysis_is_checks_report() {
    let mut pg = Playground::new();
    assert_eq!(parse(&pg.set("controller.c=0.95"))["ok"], json!(true));
    let page = parse(&pg.analysis());
    let native = check_text(&pg.toml(), &[], false).to_json();
    for key in [
        "ok",
        "errors",
        "warnings",
        "admissible",
        "spanning_tree",
        "bounds",
    ] {
        assert_eq!(page[key], native[key], "{key}");
    }
    assert_eq!(page["bounds"]["c_satisfied"], json!(false));
    assert_eq!(page["analysis"]["modes"], Value::Null);
    assert_eq!(
        page["analysis"]["stability_boundary"],
        native["analysis"]["stability_boundary"]
    );
}

/// A run too large for the page is refused before it is made, naming the
/// key that would fix it.
#[test]
fn a_run_too_large_for_the_page_is_refused() {
    let mut pg = Playground::new();
    let r = parse(&pg.set(
        "formation.preset=\"polygon\"\nformation.count=20000\nformation.radius=5.0\ninitial.random={ region = \"disk\", radius = 8.0, seed = 1 }\nsimulation.output_interval=0.1",
    ));
    assert_eq!(r["ok"], json!(false));
    assert_eq!(r["errors"][0]["field"], json!("simulation.output_interval"));
    let m = r["errors"][0]["message"].as_str().unwrap();
    assert!(m.contains(&PAGE_MAX_VALUES.to_string()), "{m}");
}

/// A click's `[[events]]` entry is the scenario's: the run reports it.
#[test]
fn an_event_set_on_the_page_is_run() {
    let mut pg = Playground::new();
    let r = parse(&pg.set("events=[{ t = 12.5, agent = 3, kind = \"stop\" }]"));
    assert_eq!(r["ok"], json!(true), "{r}");
    let summary = parse(&pg.run());
    assert_eq!(
        summary["events"],
        json!([{"t": 12.5, "agent": 3, "spanning_tree": true}])
    );
    assert_eq!(summary["engine"], json!("reference"));
    // Agent 3 stands still from t = 12.5 on.
    let (t, p, n) = (pg.times(), pg.positions(), 7);
    let after: Vec<usize> = (0..t.len()).filter(|&r| t[r] >= 12.5).collect();
    let at = |r: usize| (p[2 * (r * n + 2)], p[2 * (r * n + 2) + 1]);
    assert!(after.iter().all(|&r| at(r) == at(after[0])));
}

/// `scenarios/robotarium.toml` (unicycles, a barrier, a testbed profile):
/// the page's headings are the library run's, bit for bit, and its report
/// is that run's `metrics.json`, the barrier's counts and the testbed's
/// verdict (read off the engine's report here, not its JSON) included.
#[test]
fn a_robot_run_has_its_headings_and_its_metrics_json() {
    let text = formctl_web::shipped("robotarium");
    let mut pg = Playground::new();
    assert_eq!(parse(&pg.load(&text))["ok"], json!(true));
    assert_eq!(pg.report(0.0), "null", "no report before a run");
    pg.run();
    let scenario = parse_scenario(&text).unwrap();
    let mut rec = Recording::default();
    let report = scenario.simulation_spec().unwrap().run(&mut rec).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let theta = &rec.robot.as_ref().unwrap().theta;
    assert_eq!(theta.len(), rec.len() * rec.agents);
    assert_eq!(bits(&pg.headings()), bits(theta));
    let page = parse(&pg.report(0.25));
    assert_eq!(
        page,
        formctl_scenario::metrics::metrics_json(&scenario, &report, 0.25)
    );
    assert_eq!(page["wall_time_s"], json!(0.25), "the page's wall time");
    let safety = report.safety.as_ref().unwrap();
    assert_eq!(page["safety"]["steps"], json!(safety.steps));
    assert_eq!(
        page["safety"]["infeasible_steps"],
        json!(safety.infeasible_steps)
    );
    let testbed = report.robot.as_ref().unwrap().testbed.as_ref().unwrap();
    assert_eq!(
        page["robotarium"]["verdict"],
        json!(testbed.verdict().name())
    );
    assert_eq!(page["robotarium"]["verdict"], json!("accepted"));
    assert_eq!(page["robotarium"]["too_close"], json!(testbed.too_close));
    assert_eq!(page["robotarium"]["iterations"], json!(testbed.iterations));

    // Single integrators: no headings, no barrier, no testbed.
    assert_eq!(parse(&pg.load(PAPER_SAMPLED))["ok"], json!(true));
    pg.run();
    assert!(pg.headings().is_empty());
    let page = parse(&pg.report(0.0));
    assert_eq!(page["safety"], Value::Null);
    assert_eq!(page["robotarium"], Value::Null);
    assert_eq!(page["agents"], json!(7));
}
