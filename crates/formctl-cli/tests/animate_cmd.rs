//! `formctl animate DIR`: the run's animation again, from its directory.

use crate::common::*;

#[test]
fn animate_rerenders_the_runs_gif_byte_for_byte() {
    let s = Scratch::new("animate");
    let dir = s.path("run");
    let out = formctl(&[
        "run".as_ref(),
        shipped("star").as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--quiet".as_ref(),
        "--set".as_ref(),
        "simulation.duration=2".as_ref(),
        "--set".as_ref(),
        "output.fps=10".as_ref(),
        "--set".as_ref(),
        "output.animation_seconds=1.5".as_ref(),
        "--set".as_ref(),
        "output.animation_size=200".as_ref(),
    ]);
    assert!(out.code == 0, "{}", &out.stderr);
    let gif = std::fs::read(dir.join("animation.gif")).unwrap();
    let again = s.path("again.gif");
    let out = formctl(&[
        "animate".as_ref(),
        dir.as_os_str(),
        "--out".as_ref(),
        again.as_os_str(),
    ]);
    assert!(out.code == 0, "{}", &out.stderr);
    let said = &out.stdout;
    assert!(
        said.contains("15 frames") && said.contains("1.50 s"),
        "{said}"
    );
    assert!(
        std::fs::read(&again).unwrap() == gif,
        "animate wrote other bytes than run"
    );
    // Without --out: DIR/animation.gif, the same bytes again.
    std::fs::remove_file(dir.join("animation.gif")).unwrap();
    let out = formctl(&["animate".as_ref(), dir.as_os_str(), "--quiet".as_ref()]);
    assert!(out.code == 0 && out.stdout.is_empty());
    assert!(std::fs::read(dir.join("animation.gif")).unwrap() == gif);
}

#[test]
fn animate_refuses_what_is_not_a_run_directory() {
    let s = Scratch::new("animate_bad");
    let check = |dir: &std::path::Path, fragment: &str| {
        let out = formctl(&["animate".as_ref(), dir.as_os_str()]);
        assert_eq!(out.code, 1, "{}", dir.display());
        let err = &out.stderr;
        assert!(err.contains(fragment), "{fragment:?} not in {err}");
        assert!(!err.contains("panicked"), "{err}");
    };
    check(&s.path("missing"), "no such directory");
    check(&s.dir, "no scenario.toml");
    s.write("scenario.toml", BASE);
    check(&s.dir, "no trajectory.csv");
    s.write("trajectory.csv", "t,agent,x,y\n0,0,0,0\n0,1,zz,0\n");
    check(&s.dir, "line 3: x `zz` is not a number");
    s.write("scenario.toml", &base_with("lambda = 0.5", "lambda = 0"));
    check(&s.dir, "controller.lambda");
}
