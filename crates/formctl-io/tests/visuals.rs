//! What a run shows: the `[output]` keys (checked by key, written back,
//! known to `--set`), `animation.gif` and `view.html` next to the figures,
//! and `animate` reading a run directory back.

use formctl_io::animate::{AnimateError, animate_run_directory, read_trajectory_csv};
use formctl_io::output::DataFormat;
use formctl_io::runner::{RunOptions, run_scenario};
use formctl_io::scenario::{PAPER_CONTINUOUS, parse_scenario, parse_scenario_with_overrides};
use formctl_sim::engine::NoObserver;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir =
        std::env::temp_dir().join(format!("formctl-io-visuals-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The paper's continuous case, short, with a small animation.
fn short(extra: &[&str]) -> formctl_io::scenario::Scenario {
    let mut sets = vec![
        "simulation.duration=3".to_string(),
        "output.fps=10".to_string(),
        "output.animation_seconds=1".to_string(),
        "output.animation_size=200".to_string(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    parse_scenario_with_overrides(PAPER_CONTINUOUS, &sets).unwrap()
}

/// The scenario file's `[output]` (formctl-scenario) and the animation it
/// is handed to (formctl-viz) keep their own copies of the defaults and
/// ranges, since neither crate depends on the other: they must agree.
#[test]
fn the_output_table_and_the_animation_agree_on_defaults_and_ranges() {
    use formctl_scenario::output as file;
    use formctl_viz::animation as gif;
    assert_eq!(
        (file::DEFAULT_FPS, file::DEFAULT_SECONDS, file::DEFAULT_SIZE),
        (gif::DEFAULT_FPS, gif::DEFAULT_SECONDS, gif::DEFAULT_SIZE)
    );
    assert_eq!(file::FPS_RANGE, gif::FPS_RANGE);
    assert_eq!(file::SECONDS_RANGE, gif::SECONDS_RANGE);
    assert_eq!(file::SIZE_RANGE, gif::SIZE_RANGE);
}

#[test]
fn output_keys_have_defaults_ranges_and_are_written_back() {
    let s = parse_scenario(PAPER_CONTINUOUS).unwrap();
    let d = formctl_viz::animation::AnimationSettings::default();
    assert_eq!(
        formctl_io::output::animation_settings(s.output()),
        d,
        "no [output]: the defaults"
    );
    let s = short(&[]);
    assert_eq!(
        (s.output().fps, s.output().seconds, s.output().size),
        (10, 1.0, 200)
    );
    let resolved = s.to_resolved_toml();
    assert!(
        resolved.contains("\n[output]\nfps = 10\nanimation_seconds = 1.0\nanimation_size = 200\n"),
        "{resolved}"
    );
    let again = parse_scenario(&resolved).unwrap();
    assert_eq!(again.output(), s.output());
    assert_eq!(
        again.to_resolved_toml(),
        resolved,
        "resolving twice changes nothing"
    );

    for (set, field, fragment) in [
        ("output.fps=0", "output.fps", "1..=50"),
        ("output.fps=2.5", "output.fps", ""),
        (
            "output.animation_seconds=-1",
            "output.animation_seconds",
            "0.5..=300",
        ),
        (
            "output.animation_seconds=nan",
            "output.animation_seconds",
            "nan",
        ),
        (
            "output.animation_size=100000",
            "output.animation_size",
            "160..=2000",
        ),
        ("output.colour=1", "output.colour", ""),
    ] {
        let e = parse_scenario_with_overrides(PAPER_CONTINUOUS, &[set.to_string()]).unwrap_err();
        let hit = e
            .iter()
            .find(|x| x.field == field || x.message.contains(field));
        assert!(hit.is_some(), "{set}: no error on {field}: {e}");
        assert!(hit.unwrap().to_string().contains(fragment), "{set}: {e}");
    }
    // Every bad key at once.
    let text = format!("{PAPER_CONTINUOUS}\n[output]\nfps = 0\nanimation_size = 1\n");
    let e = parse_scenario(&text).unwrap_err();
    assert!(
        e.find("output.fps").is_some() && e.find("output.animation_size").is_some(),
        "{e}"
    );
}

#[test]
fn a_run_writes_the_animation_and_the_viewer_and_animate_reproduces_the_gif() {
    let dir = scratch("run");
    let s = short(&[]);
    let out = run_scenario(
        &s,
        &RunOptions {
            out: dir.join("run"),
            format: DataFormat::Csv,
            plots: true,
        },
        &mut NoObserver,
    )
    .unwrap();
    let run = dir.join("run");
    for f in [
        "animation.gif",
        "view.html",
        "trajectories.png",
        "errors.svg",
    ] {
        assert!(out.files.contains(&run.join(f)), "{f} not listed");
    }
    let gif = std::fs::read(run.join("animation.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    let html = std::fs::read_to_string(run.join("view.html")).unwrap();
    assert!(html.contains("window.formctl") && html.contains("paper-continuous"));
    assert!(
        !html.contains("wall_time_s"),
        "the page must not depend on this machine's speed"
    );
    // animate reads the directory back and writes the same bytes.
    let again = animate_run_directory(&run, Some(&dir.join("again.gif"))).unwrap();
    assert_eq!(again.stats.frames, 10);
    assert_eq!(again.stats.width, 200);
    assert!(
        std::fs::read(dir.join("again.gif")).unwrap() == gif,
        "animate differs from run"
    );

    // --no-plots: none of them.
    let bare = dir.join("bare");
    run_scenario(
        &s,
        &RunOptions {
            out: bare.clone(),
            format: DataFormat::Csv,
            plots: false,
        },
        &mut NoObserver,
    )
    .unwrap();
    for f in ["animation.gif", "view.html", "trajectories.png"] {
        assert!(!bare.join(f).exists(), "--no-plots wrote {f}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn animate_names_what_is_wrong_with_a_directory() {
    let dir = scratch("bad");
    let missing = dir.join("nothing-here");
    let e = animate_run_directory(&missing, None).unwrap_err();
    assert!(
        matches!(e, AnimateError::NotARunDirectory { .. })
            && e.to_string().contains("no such directory"),
        "{e}"
    );
    let e = animate_run_directory(&dir, None).unwrap_err();
    assert!(e.to_string().contains("no scenario.toml"), "{e}");
    std::fs::write(
        dir.join("scenario.toml"),
        "name = \"x\"\n[controller]\nlambda = -1\n",
    )
    .unwrap();
    let e = animate_run_directory(&dir, None).unwrap_err();
    assert!(
        matches!(e, AnimateError::Scenario { .. }) && e.to_string().contains("controller.lambda"),
        "{e}"
    );
    std::fs::write(dir.join("scenario.toml"), short(&[]).to_resolved_toml()).unwrap();
    let e = animate_run_directory(&dir, None).unwrap_err();
    assert!(e.to_string().contains("no trajectory.csv"), "{e}");
    for (csv, fragment) in [
        ("x,y\n", "line 1: the header must be `t,agent,x,y`"),
        ("t,agent,x,y\n0,0,0,0\n0,1,1\n", "line 3: expected 4 fields"),
        (
            "t,agent,x,y\n0,0,0,0\n0,1,a,0\n",
            "line 3: x `a` is not a number",
        ),
        (
            "t,agent,x,y\n0,0,0,0\n0,2,1,1\n",
            "line 3: expected agent 1",
        ),
        (
            "t,agent,x,y\n0,0,0,0\n0.5,1,1,1\n",
            "line 3: agent 1 at t = 0.5",
        ),
        ("t,agent,x,y\n", "no record"),
        (
            "t,agent,x,y\n0,0,0,0\n0,1,1,1\n",
            "the last record stops before agent 7",
        ),
    ] {
        std::fs::write(dir.join("trajectory.csv"), csv).unwrap();
        let e = animate_run_directory(&dir, None).unwrap_err();
        assert!(matches!(e, AnimateError::Trajectory { .. }), "{e}");
        assert!(e.to_string().contains(fragment), "{csv:?}: {e}");
    }
    assert!(
        !dir.join("animation.gif").exists(),
        "nothing written on error"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_trajectory_file_reads_back_as_the_recording() {
    let dir = scratch("read");
    let s = short(&[]);
    let sim = formctl_io::runner::simulation(&s).unwrap();
    let mut rec = formctl_sim::Recording::default();
    sim.run(&mut rec).unwrap();
    let path = dir.join("trajectory.csv");
    formctl_io::output::write_trajectory_csv(&path, &rec).unwrap();
    let read = read_trajectory_csv(&path, 7).unwrap();
    let back = &read.recording;
    assert_eq!(back.t, rec.t);
    assert_eq!(back.target, rec.target);
    assert_eq!(back.positions, rec.positions);
    assert!(
        read.headings.is_empty(),
        "single integrators have no heading"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `scenarios/robotarium.toml` (unicycles, a centralized barrier) cut to a
/// few seconds with a small animation, plus `extra`.
fn robotarium(extra: &[&str]) -> formctl_io::scenario::Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/robotarium.toml"
    );
    let mut sets = vec![
        "simulation.duration=6".to_string(),
        "output.fps=4".to_string(),
        "output.animation_seconds=2".to_string(),
        "output.animation_size=240".to_string(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    formctl_io::scenario::load_scenario_with_overrides(std::path::Path::new(path), &sets).unwrap()
}

/// A unicycle run's headings and its barrier reach the animation, and
/// `animate` reads them back (the `theta` column of CSV or Parquet, the
/// radius from `scenario.toml`): the same bytes as `run` wrote. Without
/// them the GIF would differ (dots, no circles).
#[test]
fn animate_redraws_a_unicycle_run_with_its_headings_and_safety_radius() {
    let s = robotarium(&[]);
    let v = s.variants();
    assert!(v.robot.unicycle().is_some() && v.safety.is_some());
    let radius = formctl_io::output::safety_radius(&s).unwrap();
    assert_eq!(Some(radius.distance), v.barrier_radius());
    assert_eq!(radius.projection, Some(0.05));
    assert_eq!(radius.safety_radius, 0.135);
    let dir = scratch("robots");
    let mut gifs = Vec::new();
    let formats = [DataFormat::Csv, DataFormat::Parquet];
    // Parquet only where it is built (the default).
    let formats = &formats[..if cfg!(feature = "parquet") { 2 } else { 1 }];
    for &format in formats {
        let out = dir.join(format!("{format:?}"));
        let run = run_scenario(
            &s,
            &RunOptions {
                out: out.clone(),
                format,
                plots: true,
            },
            &mut NoObserver,
        )
        .unwrap();
        let rec = &run.recording;
        let theta = &rec.robot.as_ref().expect("unicycles").theta;
        let read = match format {
            DataFormat::Csv => read_trajectory_csv(&out.join("trajectory.csv"), 7),
            DataFormat::Parquet => {
                formctl_io::animate::read_trajectory_parquet(&out.join("trajectory.parquet"), 7)
            }
        }
        .unwrap();
        assert_eq!(&read.headings, theta, "{format:?}: theta read back");
        assert_eq!(read.recording.positions, rec.positions);
        let gif = std::fs::read(out.join("animation.gif")).unwrap();
        let again = animate_run_directory(&out, Some(&dir.join("again.gif"))).unwrap();
        assert!(
            std::fs::read(dir.join("again.gif")).unwrap() == gif,
            "{format:?}: animate differs from run ({} frames)",
            again.stats.frames
        );
        gifs.push(gif);
    }
    assert!(
        gifs.iter().all(|g| *g == gifs[0]),
        "CSV and Parquet runs draw the same clip"
    );
    // The same run without its barrier: no safety circle, another clip.
    let bare = robotarium(&["safety.barrier=\"none\""]);
    assert!(formctl_io::output::safety_radius(&bare).is_none());
    let out = dir.join("bare");
    run_scenario(
        &bare,
        &RunOptions {
            out: out.clone(),
            format: DataFormat::Csv,
            plots: true,
        },
        &mut NoObserver,
    )
    .unwrap();
    assert!(std::fs::read(out.join("animation.gif")).unwrap() != gifs[0]);
    let page = std::fs::read_to_string(out.join("view.html")).unwrap();
    assert!(page.contains("\"headings\":") && !page.contains("\"safety\":{"));
    let page = std::fs::read_to_string(dir.join("Csv/view.html")).unwrap();
    assert!(
        page.contains("\"safety\":{\"distance\":0.185"),
        "the page's radius"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
