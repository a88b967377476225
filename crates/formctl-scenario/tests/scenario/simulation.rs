//! `[simulation]`: its numbers, the mode and its period, the defaults.

use super::*;

// ------------------------------------------------------------ simulation

#[test]
fn non_positive_simulation_numbers() {
    for (key, fragment) in [
        ("duration = 0.0", "simulation.duration"),
        ("duration = 10.0\nperiod = -0.1", "simulation.period"),
        (
            "duration = 10.0\noutput_interval = 0.0",
            "simulation.output_interval",
        ),
        ("duration = 10.0\ntolerance = 0.0", "simulation.tolerance"),
        ("duration = 10.0\nrtol = -1e-9", "simulation.rtol"),
        ("duration = 10.0\natol = 0.0", "simulation.atol"),
        ("duration = 10.0\nruntime = 1.0", "simulation.runtime"),
        (
            "duration = 10.0\nrunaway_factor = 0.0",
            "simulation.runaway_factor",
        ),
    ] {
        let text = with("simulation", &format!("{key}\n"));
        let want = if fragment == "simulation.runtime" {
            "unknown field"
        } else {
            "> 0"
        };
        assert_error(&text, fragment, want);
    }
    assert_error(
        &with("simulation", "mode = \"continuous\"\n"),
        "simulation.duration",
        "missing",
    );
}

#[test]
fn sampled_needs_a_period() {
    assert_error(
        &with("simulation", "mode = \"sampled\"\nduration = 10.0\n"),
        "simulation.period",
        "mode sampled needs",
    );
    // Continuous mode keeps an unused period.
    let s = ok(&with("simulation", "duration = 10.0\nperiod = 0.1\n"));
    assert_eq!(s.period(), Some(0.1));
    assert!(matches!(s.simulation().mode, Mode::Continuous { .. }));
}

#[test]
fn unknown_mode() {
    assert_error(
        &with("simulation", "mode = \"discrete\"\nduration = 10.0\n"),
        "simulation.mode",
        "unknown mode `discrete`",
    );
}

#[test]
fn simulation_defaults() {
    let s = ok(&doc(&[]));
    let sim = s.simulation();
    assert_eq!(
        sim.mode,
        Mode::Continuous {
            rtol: 1e-9,
            atol: 1e-12
        }
    );
    assert_eq!(sim.duration, 10.0);
    assert_eq!(sim.output_interval, 0.05);
    assert_eq!(sim.tolerance, 1e-3);
    assert_eq!(sim.runaway_factor, 1e3);
    assert_eq!(s.period(), None);
}
