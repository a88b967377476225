//! `animation.gif`.

use super::{OutputError, run_data};
use crate::scenario::Scenario;
use formctl_scenario::output::OutputSettings;
use formctl_sim::Recording;
use formctl_viz::animation::AnimationSettings;
use std::path::{Path, PathBuf};

/// The scenario's `[output]` table as `formctl-viz`'s animation settings
/// (the same three numbers).
pub fn animation_settings(o: &OutputSettings) -> AnimationSettings {
    AnimationSettings {
        fps: o.fps,
        seconds: o.seconds,
        size: o.size,
    }
}

/// Writes `animation.gif` into `dir` with the scenario's `[output]`
/// settings; returns its path and what was made.
pub fn write_animation(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
) -> Result<(PathBuf, formctl_viz::animation::AnimationStats), OutputError> {
    let path = dir.join("animation.gif");
    let points = scenario.problem().formation().points();
    let stats = formctl_viz::animation::write_gif(
        &run_data(scenario, rec, None, &points, title),
        &animation_settings(scenario.output()),
        &path,
    )?;
    Ok((path, stats))
}
