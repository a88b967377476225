//! How much a run of a scenario records, and the limit `formctl run`
//! holds it to (`check` warns about it before a run is attempted).

use crate::scenario::Scenario;
use formctl_sim::Mode;

/// The most values a run may record for its files: records x (agents +
/// edges). A run keeps its recording in memory (24 bytes per value with
/// the positions and the `alphahat`) and writes one trajectory row per
/// agent per record and one errors.csv cell per agent and edge per record:
/// at this limit that is about 0.7 GB of memory and a trajectory.csv of
/// about 1 GB. Above it `formctl run` refuses the scenario before running,
/// naming `simulation.output_interval` (a swarm is recorded sparsely; see
/// `examples/swarm/million.toml`).
pub const MAX_RECORDED_VALUES: u64 = 30_000_000;

/// How many states a run of `s` records (t = 0, every output interval,
/// and the end), an upper bound.
pub fn records(s: &Scenario) -> u64 {
    let cfg = s.simulation();
    let dt = match cfg.mode {
        Mode::Sampled { period } => period * cfg.record_every() as f64,
        Mode::Continuous { .. } => cfg.output_interval,
    };
    let n = (cfg.duration / dt).floor();
    if n.is_finite() && n < 1e18 {
        n as u64 + 2
    } else {
        u64::MAX
    }
}

/// `Some((key, reason))` when a run of `s` would record more than
/// [`MAX_RECORDED_VALUES`] values.
pub fn recording_too_large(s: &Scenario) -> Option<(&'static str, String)> {
    let per_record = (s.agents() + s.topology().edges().len()) as u64;
    let values = records(s).saturating_mul(per_record);
    if values <= MAX_RECORDED_VALUES {
        return None;
    }
    let cfg = s.simulation();
    let needed = cfg.duration * per_record as f64 / (MAX_RECORDED_VALUES as f64 / 1.05);
    Some((
        "simulation.output_interval",
        format!(
            "{} records of {} agents and {} edges would be {values} values, above the {MAX_RECORDED_VALUES} a run records for its files (about 24 bytes each in memory, more on disk); record less often: output_interval >= {:.3e} s (the states between records are still simulated exactly)",
            records(s),
            s.agents(),
            s.topology().edges().len(),
            needed
        ),
    ))
}
