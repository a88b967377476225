//! `formctl init` and `formctl presets`: the starter scenarios and the
//! catalogue of shapes, graphs and target motions.

use crate::fail;
use clap::Args;
use formctl_io::scenario::SHIPPED;
use formctl_sim::{TopologyPreset, presets};
use std::process::ExitCode;

#[derive(Args)]
pub struct InitCmd {
    /// Which shipped scenario to start from (see `formctl presets`).
    #[arg(long, default_value = "paper-continuous")]
    preset: String,
}

/// The target motions of `[target] motion` and their keys, as listed (the
/// validator's table is `formctl_io::scenario::MOTIONS`).
const TARGET_MOTIONS: [(&str, &str); 5] = [
    ("static", "start"),
    ("linear", "start, velocity"),
    (
        "sine",
        "start, speed, amplitude, omega: p0(t) = start + (speed t, amplitude sin(omega t))",
    ),
    ("circle", "center, radius, omega, phase"),
    ("waypoints", "points, speed: a polyline at constant speed"),
];

/// `formctl init --preset NAME`: print a shipped scenario.
pub fn init(cmd: InitCmd) -> ExitCode {
    let preset = cmd.preset;
    let wanted = format!("{preset}.toml");
    match SHIPPED
        .iter()
        .find(|(name, _)| *name == wanted || *name == preset)
    {
        Some((_, text)) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        None => {
            let names: Vec<&str> = SHIPPED
                .iter()
                .map(|(n, _)| n.trim_end_matches(".toml"))
                .collect();
            fail(format!(
                "--preset: unknown starter `{preset}`; known: {}",
                names.join(", ")
            ))
        }
    }
}

/// `formctl presets`: everything a scenario can name.
pub fn presets() -> ExitCode {
    println!("shapes ([formation] preset):");
    for (name, about) in presets::SHAPES {
        println!("  {name:<12} {about}");
    }
    println!("graphs ([topology] preset):");
    for (_, name, about) in TopologyPreset::ALL {
        println!("  {name:<12} {about}");
    }
    println!("target motions ([target] motion):");
    for (name, about) in TARGET_MOTIONS {
        println!("  {name:<12} {about}");
    }
    println!("starter scenarios (formctl init --preset NAME):");
    for (name, _) in SHIPPED {
        println!("  {}", name.trim_end_matches(".toml"));
    }
    ExitCode::SUCCESS
}
