//! `formctl export robotarium`: the script written, its numbers the
//! scenario's own, and nothing written for what the testbed cannot run.
//! (The script itself runs in the Robotarium's simulator in the Python
//! suite, `crates/formctl-py/tests/test_robotarium.py`.)

use crate::common::*;

#[test]
fn the_shipped_file_exports_with_its_own_numbers() {
    let s = Scratch::new("export-shipped");
    let out = s.path("main.py");
    formctl(&[
        "export".as_ref(),
        "robotarium".as_ref(),
        shipped("robotarium").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
    .expect_code(0);
    let script = std::fs::read_to_string(&out).unwrap();
    // The numbers of the resolved scenario, as shortest round trips.
    let resolved = formctl_io::scenario::load_scenario(&shipped("robotarium")).unwrap();
    let g = resolved.gains();
    assert!(script.contains(&format!(
        "LAMBDA, GAMMA, MU, C = {:?}, {:?}, {:?}, {:?}",
        g.lambda(),
        g.gamma(),
        g.mu(),
        g.c()
    )));
    assert!(script.contains("ITERATIONS = 6060 "), "floor(200 / 0.033)");
    assert!(
        script.contains("MAX_LINEAR = 0.1998"),
        "the robot's limit, 0.1% below 0.2"
    );
    assert!(script.contains("\"kind\": \"centralized\""));
    assert!(script.contains("\"gain\": 300.0"));
    assert!(!script.contains("@@"), "every placeholder filled");
    let p = resolved.initial_positions();
    assert!(script.contains(&format!("{:?}", p[0].x)));
}

#[test]
fn what_the_testbed_cannot_run_is_refused_and_nothing_is_written() {
    let s = Scratch::new("export-refused");
    let cases: [(&str, &[&str], &str); 4] = [
        ("paper-sampled", &[], "robot.profile"),
        ("robotarium", &["robot.max_linear=0.3"], "robot.max_linear"),
        (
            "robotarium",
            &["simulation.period=0.05"],
            "simulation.period",
        ),
        (
            "robotarium",
            &[
                "formation.preset=polygon",
                "formation.count=60",
                "formation.radius=0.8",
                "safety.barrier=none",
            ],
            "the testbed has at most 50",
        ),
    ];
    for (k, (file, sets, key)) in cases.iter().enumerate() {
        let out = s.path(&format!("main{k}.py"));
        let mut args: Vec<std::ffi::OsString> = vec![
            "export".into(),
            "robotarium".into(),
            shipped(file).into_os_string(),
            "--out".into(),
            out.clone().into_os_string(),
        ];
        for set in *sets {
            args.push("--set".into());
            args.push((*set).into());
        }
        let done = formctl(&args);
        done.expect_code(1);
        assert!(
            done.stderr.contains(key),
            "{file} {sets:?}: {}",
            done.stderr
        );
        assert!(!out.exists(), "{file} {sets:?}: nothing is written");
    }
}
