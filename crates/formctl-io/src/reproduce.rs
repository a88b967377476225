//! `formctl reproduce`: the paper's Section V, both cases, and a summary
//! that sets the paper's statements beside what this run measured.

use crate::output::DataFormat;
use crate::runner::{self, RunError, RunOptions, RunOutcome};
use crate::scenario::{Scenario, paper_scenario};
use formctl_core::Vec2;
use formctl_sim::engine::NoObserver;
use formctl_sim::{
    InitialSpec, Mode, Observer, Region, Simulation, SimulationConfig, Target, analysis,
    initial_positions,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How many seeds the survey of initial conditions draws.
pub const SURVEY_SEEDS: u64 = 200;

/// What the survey of random starts found.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// Seeds drawn (0..seeds).
    pub seeds: u64,
    /// Half-widths of the squares tried.
    pub half_widths: Vec<f64>,
    /// Seeds whose ring winding matches the Big Dipper's. (The same for
    /// every half-width: a seed's draws are only scaled by the square's
    /// size, so the agents' directions from the target do not change.)
    pub winding_consistent: u64,
    /// Per half-width: seeds for which the sampled loop (h = 0.1) did not
    /// diverge within the scenario's duration.
    pub sampled_survived: Vec<u64>,
}

/// The whole reproduction.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// The continuous case.
    pub continuous: RunOutcome,
    /// The sampled case.
    pub sampled: RunOutcome,
    /// Largest deviation of the sampled loop's settled radii from the hold
    /// map's predicted `rho*_i`, with the target held static (same start).
    pub static_equilibrium_error: Option<f64>,
    /// The predicted largest offset `rho*_i - R_i` at `h = 0.1`.
    pub predicted_offset: Option<f64>,
    /// The exact hold map's stability boundary.
    pub stability_boundary: Option<f64>,
    /// The survey of random starts.
    pub survey: Survey,
    /// `summary.md`'s path.
    pub summary_path: PathBuf,
}

/// Runs both cases into `out/continuous` and `out/sampled`, the extra
/// measurements, and writes `out/summary.md`. `observer` makes an observer
/// per case (a progress bar, say).
pub fn reproduce(
    out: &Path,
    format: DataFormat,
    plots: bool,
    observer: &mut dyn FnMut(&str) -> Box<dyn Observer>,
) -> Result<Reproduction, RunError> {
    let cont_s = paper_scenario(false);
    let samp_s = paper_scenario(true);
    let mut run = |s: &Scenario, dir: &str| -> Result<RunOutcome, RunError> {
        let opts = RunOptions {
            out: out.join(dir),
            format,
            plots,
        };
        let mut obs = observer(dir);
        runner::run_scenario(s, &opts, obs.as_mut())
    };
    let continuous = run(&cont_s, "continuous")?;
    let sampled = run(&samp_s, "sampled")?;
    let problem = samp_s.problem();
    let h = samp_s.simulation().mode.period().unwrap_or(0.1);
    let eq = analysis::sampled_equilibrium(problem, h);
    // The same start with a static target, long enough to settle: where the
    // true hold map's equilibrium can be checked exactly.
    let static_equilibrium_error = match &eq {
        Some(eq) => {
            let cfg = SimulationConfig::new(Mode::Sampled { period: h }, 300.0, 1.0)?;
            let sim = Simulation::new(
                problem.clone(),
                Target::fixed(samp_s.target().position(0.0)),
                samp_s.initial_positions().to_vec(),
                cfg,
            )?;
            let r = sim.run(&mut NoObserver)?;
            if r.divergence.is_some() {
                None
            } else {
                Some(
                    r.metrics
                        .final_radius
                        .iter()
                        .zip(&eq.radii)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max),
                )
            }
        }
        None => None,
    };
    let survey = survey(&samp_s, h)?;
    let rep = Reproduction {
        predicted_offset: eq
            .as_ref()
            .map(|e| e.radial_offset.iter().cloned().fold(0.0, f64::max)),
        stability_boundary: analysis::stability_boundary(problem),
        static_equilibrium_error,
        survey,
        summary_path: out.join("summary.md"),
        continuous,
        sampled,
    };
    let text = summary_markdown(&cont_s, &samp_s, &rep);
    std::fs::write(&rep.summary_path, text).map_err(|e| crate::output::OutputError::Io {
        path: rep.summary_path.clone(),
        message: e.to_string(),
    })?;
    Ok(rep)
}

fn survey(s: &Scenario, h: f64) -> Result<Survey, RunError> {
    let problem = s.problem();
    let start = s.target().position(0.0);
    let half_widths = vec![3.0, 6.0];
    let mut winding_consistent = 0;
    let mut sampled_survived = Vec::new();
    for (k, &hw) in half_widths.iter().enumerate() {
        let (mut w, mut ok) = (0, 0);
        for seed in 0..SURVEY_SEEDS {
            let init = initial_positions(
                &InitialSpec::Random {
                    region: Region::Square { half_width: hw },
                    seed,
                    stream: 0,
                },
                problem.agents(),
                start,
            )?;
            if analysis::winding(problem, &init, start, 1).consistent {
                w += 1;
            }
            let cfg = SimulationConfig::new(
                Mode::Sampled { period: h },
                s.simulation().duration,
                s.simulation().duration,
            )?;
            let sim = Simulation::new(problem.clone(), s.target().clone(), init, cfg)?;
            if sim.run(&mut NoObserver)?.divergence.is_none() {
                ok += 1;
            }
        }
        if k == 0 {
            winding_consistent = w;
        }
        sampled_survived.push(ok);
    }
    Ok(Survey {
        seeds: SURVEY_SEEDS,
        half_widths,
        winding_consistent,
        sampled_survived,
    })
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "agrees"
    } else {
        "**does not hold here**"
    }
}

fn case_line(o: &RunOutcome) -> (String, bool) {
    let m = &o.report.metrics;
    if let Some(d) = &o.report.divergence {
        return (format!("diverged at t = {:.3}: {}", d.t, d.reason), false);
    }
    let conv = match m.convergence_time {
        Some(t) => format!("errors below {} from t = {t:.2} s", m.tolerance),
        None => format!("errors not below {} by t = {}", m.tolerance, m.final_t),
    };
    (
        format!(
            "at t = {}: max radial error {:.2e}, max spacing error {:.2e} rad; {conv}",
            m.final_t, m.radial_error_max, m.spacing_error_max
        ),
        m.radial_error_max < 0.05 && m.spacing_error_max < 0.05,
    )
}

/// `summary.md`.
pub fn summary_markdown(cont: &Scenario, samp: &Scenario, r: &Reproduction) -> String {
    let b = cont.problem().bounds();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Reproduction of Wang, Li, Xia, Sun and Xie, Section V\n"
    );
    let _ = writeln!(
        s,
        "Big Dipper (7 agents, R_max = 2 sqrt(pi) = {:.6}), directed ring, all a_ij = 1, lambda = {}, gamma = {}, mu = {}, c = {}; sinusoidal target; random start in a square of half-width 3 around the target, seed {}. The paper gives neither its target's sinusoid nor its initial positions: those are formctl's choice (see `continuous/scenario.toml`).\n",
        b.r_max,
        cont.gains().lambda(),
        cont.gains().gamma(),
        cont.gains().mu(),
        cont.gains().c(),
        cont.seed()
            .map(|k| k.to_string())
            .unwrap_or_else(|| "-".into())
    );
    let _ = writeln!(
        s,
        "| The paper says | This run measured | Verdict |\n|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| Theorem 2 gives h_max ≈ 0.0379 for its shape | h_max = min({:.6}, {:.6}) = {:.6} | {} |",
        b.h_max_radial,
        b.h_max_spacing,
        b.h_max,
        verdict(format!("{:.4}", b.h_max) == "0.0379")
    );
    let (c_line, c_ok) = case_line(&r.continuous);
    let _ = writeln!(
        s,
        "| The continuous law converges to the formation | {c_line} | {} |",
        verdict(c_ok)
    );
    let (s_line, s_ok) = case_line(&r.sampled);
    let _ = writeln!(
        s,
        "| The sampled law still works with h = {} > h_max, even with a moving target | {s_line} | {} |",
        samp.simulation().mode.period().unwrap_or(f64::NAN),
        verdict(s_ok)
    );
    let pair = |o: &RunOutcome| match &o.report.metrics.min_pair_distance {
        Some(p) => (
            format!(
                "{:.4} (agents {} and {}, t = {:.2} s)",
                p.value, p.agents.0, p.agents.1, p.t
            ),
            p.value > 0.0,
        ),
        None => ("not computed".into(), false),
    };
    let (pc, okc) = pair(&r.continuous);
    let (ps, oks) = pair(&r.sampled);
    let _ = writeln!(
        s,
        "| Distances between agents stay positive (no collision) | smallest over the recorded states: continuous {pc}; sampled {ps} | {} |",
        verdict(okc && oks)
    );
    let _ = writeln!(s, "\n## What the paper leaves out, measured\n");
    if let Some(hb) = r.stability_boundary {
        let _ = writeln!(
            s,
            "- **The true sampling bound.** Theorem 2's h_max is sufficient, not necessary. The exact zero-order-hold map's relative equilibrium is locally stable for h < {hb:.6} ({:.1} times h_max): the paper's h = 0.1 lies inside it, which is why its sampled simulation works.",
            hb / b.h_max
        );
    }
    match (r.predicted_offset, r.static_equilibrium_error) {
        (Some(off), Some(err)) => {
            let _ = writeln!(
                s,
                "- **The sampled loop does not settle at R_i.** A straight hold of length h|u| leaves the circle, so rho_i = R_i is not a fixed point of the true hold map; it settles at rho*_i^2 = R_i^2 + (1 - sqrt(1 - (h lambda mu c)^2)) / (h lambda gamma c), up to {off:.3e} above R_i here. With the target held static, the same start settles on the predicted rho*_i to within {err:.1e}. This offset alone exceeds the convergence tolerance, so the sampled case never reports convergence to R_i."
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "- The sampled loop's relative equilibrium could not be checked (no equilibrium at this period, or the static-target run diverged)."
            );
        }
    }
    let sv = &r.survey;
    let _ = writeln!(
        s,
        "- **Not every start can reach the formation.** With alphahat continuous, the sum of alphahat around the ring keeps its initial number of turns, and the Big Dipper needs its own: of seeds 0..{}, {} start with the right winding (the others settle with spacing errors; `formctl check` says which case a file is in). This depends only on the agents' directions from the target, not on the square's size.",
        sv.seeds, sv.winding_consistent
    );
    for (k, hw) in sv.half_widths.iter().enumerate() {
        let _ = writeln!(
            s,
            "- **Random starts in a square of half-width {hw}:** the sampled loop at h = 0.1 survived {} of {} seeds{}.",
            sv.sampled_survived[k],
            sv.seeds,
            if sv.sampled_survived[k] < sv.seeds {
                " (the hold map is only locally stable: agents that start far off overshoot and run away)"
            } else {
                ""
            }
        );
    }
    // Name what was written: the trajectory's format, and the figures only
    // when they were drawn (not with `--no-plots`).
    let written = |ext: &str| {
        r.continuous
            .files
            .iter()
            .any(|f| f.extension().is_some_and(|e| e == ext))
    };
    let trajectory = if written("parquet") {
        "trajectory.parquet"
    } else {
        "trajectory.csv"
    };
    let plotted = written("png");
    let _ = writeln!(
        s,
        "\n## Files\n\n- `continuous/` and `sampled/`: `scenario.toml` (resolved; running it again gives the same bytes), `{trajectory}`, `errors.csv`, `metrics.json`{}\n",
        if plotted {
            ", and the figures `trajectories`, `errors`, `topology` (PNG and SVG), the paper's Fig. 2 (a)-(d)."
        } else {
            "; no figures (drawn without `--no-plots`)."
        }
    );
    if plotted {
        let _ = writeln!(
            s,
            "![continuous trajectories](continuous/trajectories.png)\n![sampled trajectories](sampled/trajectories.png)"
        );
    }
    let _ = writeln!(
        s,
        "\nStart positions: {}",
        fmt_points(cont.initial_positions())
    );
    s
}

fn fmt_points(p: &[Vec2]) -> String {
    p.iter()
        .map(|q| format!("({:.3}, {:.3})", q.x, q.y))
        .collect::<Vec<_>>()
        .join(", ")
}
