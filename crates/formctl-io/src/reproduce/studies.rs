//! The studies the paper is missing, from sweeps `reproduce` runs itself:
//! the sampled law's success against `h`, success against the size of the
//! starting square (both laws), convergence time against `c`, and the
//! distribution of the closest approach over 1 000 seeds. Every number in
//! the section they add to `summary.md` is computed from the runs.

use crate::output::{DataFormat, OutputError};
use crate::runner::RunError;
use crate::scenario::{PAPER_CONTINUOUS, PAPER_SAMPLED};
use crate::sweep::stats::{Z95, quantile, sorted_finite, wilson};
use crate::sweep::summary::{PointStats, bound, pct};
use crate::sweep::{
    Plan, RunRow, SweepArgs, SweepDefinition, SweepError, SweepOptions, run_sweep, spec,
};
use formctl_sim::SimError;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The continuous engine's tolerances in the studies: the shipped files'
/// `rtol = 1e-9` costs three times as much; convergence times are read at
/// the recorded instants (every 0.05 s) either way.
const STUDY_RTOL: &str = "simulation.rtol=1e-6";
const STUDY_ATOL: &str = "simulation.atol=1e-9";
/// The convergence tolerance where the sampled law is compared: its loop
/// settles at `rho*_i > R_i` (up to 0.022 above `R_i` at `h = 0.1`), so the
/// default `1e-3` would count every sampled run as failed.
const LOOSE_TOLERANCE: &str = "simulation.tolerance=0.05";

/// One study: a sweep over a shipped scenario.
#[derive(Debug, Clone, Copy)]
pub struct StudySpec {
    /// Its directory under `studies/`.
    pub dir: &'static str,
    /// Base scenario text.
    pub base: &'static str,
    /// `--set` overrides of the base.
    pub sets: &'static [&'static str],
    /// `--vary` arguments.
    pub vary: &'static [&'static str],
    /// `--seeds`.
    pub seeds: &'static str,
}

/// The studies, in the order of the summary.
pub const STUDIES: [StudySpec; 6] = [
    StudySpec {
        dir: "sampling-period",
        base: PAPER_SAMPLED,
        sets: &[LOOSE_TOLERANCE],
        // Dense around the true boundary h* = 0.1447 of the paper's case.
        vary: &[
            "simulation.period=0.01,0.02,0.03,0.04,0.05,0.07,0.1,0.12,0.13,0.14,0.145,0.15,0.16,0.18,0.2,0.25,0.3",
        ],
        seeds: "0..200",
    },
    StudySpec {
        dir: "start-square-continuous",
        base: PAPER_CONTINUOUS,
        sets: &[LOOSE_TOLERANCE, STUDY_RTOL, STUDY_ATOL],
        vary: &["initial.random.half_width=1:10:10"],
        seeds: "0..60",
    },
    StudySpec {
        dir: "start-square-sampled",
        base: PAPER_SAMPLED,
        sets: &[LOOSE_TOLERANCE],
        vary: &["initial.random.half_width=1:10:10"],
        seeds: "0..60",
    },
    StudySpec {
        dir: "gain-c",
        base: PAPER_CONTINUOUS,
        sets: &[STUDY_RTOL, STUDY_ATOL],
        vary: &["controller.c=1:2:5"],
        seeds: "0..100",
    },
    StudySpec {
        dir: "closest-approach-continuous",
        base: PAPER_CONTINUOUS,
        sets: &[STUDY_RTOL, STUDY_ATOL],
        vary: &[],
        seeds: "0..1000",
    },
    StudySpec {
        dir: "closest-approach-sampled",
        base: PAPER_SAMPLED,
        sets: &[],
        vary: &[],
        seeds: "0..1000",
    },
];

/// A finished study.
#[derive(Debug, Clone)]
pub struct Study {
    /// What was run.
    pub spec: StudySpec,
    /// The sweep.
    pub plan: Plan,
    /// Every run.
    pub rows: Vec<RunRow>,
    /// Per grid point.
    pub stats: Vec<PointStats>,
    /// Wall-clock time of the study (s).
    pub wall_time_s: f64,
}

fn sweep_error(e: SweepError) -> RunError {
    match e {
        SweepError::Output(o) => RunError::Output(o),
        SweepError::Sim(s) => RunError::Sim(s),
        other => RunError::Sim(SimError::Unsupported {
            field: "reproduce".into(),
            reason: format!("a study's sweep failed: {other}"),
        }),
    }
}

/// Which studies `reproduce` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Studies {
    /// Every study at its full size (the command's default).
    Full,
    /// Every study with at most this many seeds per grid point: a quick
    /// look, with wide intervals.
    Seeds(u64),
    /// None: the paper's Section V only.
    Skip,
}

/// Runs every study into `out/studies/NAME/` (a complete sweep directory
/// each: `sweep.toml`, `runs.csv`, `summary.md`, figures).
pub fn run_studies(out: &Path, plots: bool, which: Studies) -> Result<Vec<Study>, RunError> {
    let mut studies = Vec::new();
    if which == Studies::Skip {
        return Ok(studies);
    }
    for spec in STUDIES {
        let started = Instant::now();
        let seeds = match which {
            Studies::Seeds(cap) => {
                let s = crate::sweep::parse_seeds(spec.seeds)
                    .map_err(|e| sweep_error(SweepError::Invalid(e.into())))?;
                format!("{}..{}", s.start, s.start + s.count().min(cap.max(1)))
            }
            _ => spec.seeds.to_string(),
        };
        let args = SweepArgs {
            sets: spec.sets.iter().map(|s| s.to_string()).collect(),
            mode: None,
            vary: spec.vary.iter().map(|s| s.to_string()).collect(),
            seeds: Some(seeds),
        };
        let plan = SweepDefinition::parse(spec.base, &args)
            .and_then(|d| Plan::new(d, false))
            .map_err(|e| sweep_error(SweepError::Invalid(e)))?;
        let outcome = run_sweep(
            &plan,
            &SweepOptions {
                out: out.join("studies").join(spec.dir),
                format: DataFormat::Csv,
                plots,
                shard: None,
                threads: None,
                ensemble: true,
                keep_rows: true,
            },
            None,
            None,
        )
        .map_err(sweep_error)?;
        if !outcome.complete {
            return Err(RunError::Output(OutputError::Unsupported(format!(
                "study {}: {} of {} runs finished: {}",
                spec.dir,
                outcome.tally.rows,
                outcome.planned,
                outcome.failures.join("; ")
            ))));
        }
        let stats = outcome.tally.point_stats();
        studies.push(Study {
            spec,
            plan,
            rows: outcome.rows,
            stats,
            wall_time_s: started.elapsed().as_secs_f64(),
        });
    }
    Ok(studies)
}

fn share_ci(k: u64, n: u64) -> String {
    match wilson(k, n, Z95) {
        Some((lo, hi)) => format!(
            "{} ({}–{})",
            pct(k, n),
            bound(lo).trim_end_matches('%'),
            bound(hi)
        ),
        None => "–".into(),
    }
}

fn opt(v: Option<f64>, dec: usize) -> String {
    v.map(|x| format!("{x:.dec$}"))
        .unwrap_or_else(|| "–".into())
}

/// Point `p`'s value of the study's key, numbers to 4 significant digits.
fn value(study: &Study, p: usize) -> String {
    let v = &study.plan.definition.vary[0];
    let x = &v.values[study.plan.points[p].indices[0]];
    match spec::as_number(x) {
        Some(n) if n != 0.0 => {
            let digits = (3 - n.abs().log10().floor() as i64).clamp(0, 12) as usize;
            let t = format!("{n:.digits$}");
            if t.contains('.') {
                t.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                t
            }
        }
        _ => spec::display(x),
    }
}

fn find<'a>(studies: &'a [Study], dir: &str) -> Option<&'a Study> {
    studies.iter().find(|s| s.spec.dir == dir)
}

fn figure(s: &mut String, study: &Study, stem: &str, plots: bool) {
    if plots {
        let _ = writeln!(
            s,
            "\n![{}](studies/{}/{stem}.png)",
            study.spec.dir, study.spec.dir
        );
    }
}

/// The section of `summary.md`.
pub fn studies_markdown(studies: &[Study], plots: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "\n## The studies the paper is missing, measured\n");
    let _ = writeln!(
        s,
        "From sweeps this reproduction runs itself (each in `studies/NAME/`: `sweep.toml` reruns it with `formctl sweep`, `runs.csv` has every run, `summary.md` every grid point beside the theorems). Intervals are 95% Wilson intervals. Where the sampled law is compared, *converged* means both errors below 0.05 (`simulation.tolerance = 0.05`): its loop settles at rho*_i > R_i, which the default 1e-3 would count as a failure. Continuous studies use `rtol = 1e-6, atol = 1e-9`. A run whose initial winding cannot reach the formation is counted like any other (see *reachable*).\n"
    );
    if let Some(st) = find(studies, "sampling-period") {
        let pr0 = &st.plan.points[0].prediction;
        let _ = writeln!(
            s,
            "### The sampled law against the sampling period h\n\nThe paper's gains and scenario, {} seeds per period. Theorem 2's sufficient bound h_max = {:.6}; the true stability boundary of the hold map h* = {}.\n",
            st.plan.definition.seeds_per_point(),
            pr0.h_max,
            opt(pr0.h_star, 6)
        );
        let _ = writeln!(
            s,
            "| h | h < h_max | h < h* | converged | converged, of the reachable | diverged | median convergence time (s) | settled offset rho* - R |\n|---|---|---|---|---|---|---|---|"
        );
        for (p, ps) in st.stats.iter().enumerate() {
            let pr = &st.plan.points[p].prediction;
            let yn = |b: Option<bool>| match b {
                Some(true) => "yes",
                Some(false) => "no",
                None => "–",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                value(st, p),
                yn(pr.theorem2),
                yn(pr.within_h_star),
                share_ci(ps.converged, ps.runs),
                pct(ps.converged_reachable, ps.runs - ps.winding_unreachable),
                pct(ps.diverged, ps.runs),
                opt(ps.convergence_time[1], 2),
                pr.settled_offset
                    .map(|o| format!("{o:.3e}"))
                    .unwrap_or_else(|| "–".into())
            );
        }
        let calm: Vec<usize> = (0..st.stats.len())
            .filter(|&p| st.stats[p].diverged == 0)
            .collect();
        let first_div = (0..st.stats.len()).find(|&p| st.stats[p].diverged > 0);
        let _ = writeln!(
            s,
            "\nMeasured: {}; {}.",
            match calm.iter().max() {
                Some(&p) => format!(
                    "no run diverged at any period up to h = {}{}",
                    value(st, p),
                    if calm.len() == p + 1 {
                        ""
                    } else {
                        " (not at every smaller one)"
                    }
                ),
                None => "runs diverged at every period".into(),
            },
            match first_div {
                Some(p) => format!(
                    "the first period with divergences is h = {} ({} of the runs)",
                    value(st, p),
                    pct(st.stats[p].diverged, st.stats[p].runs)
                ),
                None => "no period diverged".into(),
            }
        );
        figure(&mut s, st, "success", plots);
    }
    if let (Some(c), Some(d)) = (
        find(studies, "start-square-continuous"),
        find(studies, "start-square-sampled"),
    ) {
        let _ = writeln!(
            s,
            "\n### Both laws against the size of the starting square\n\nAgents start uniformly in a square of half-width w around the target (the paper's files use 3), {} seeds per width; the sampled law at h = 0.1.\n",
            c.plan.definition.seeds_per_point()
        );
        let _ = writeln!(
            s,
            "| w | continuous: converged | continuous: diverged | sampled: converged | sampled: diverged | winding unreachable (continuous / sampled) |\n|---|---|---|---|---|---|"
        );
        for p in 0..c.stats.len().min(d.stats.len()) {
            let (a, b) = (&c.stats[p], &d.stats[p]);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} / {} |",
                value(c, p),
                share_ci(a.converged, a.runs),
                pct(a.diverged, a.runs),
                share_ci(b.converged, b.runs),
                pct(b.diverged, b.runs),
                pct(a.winding_unreachable, a.runs),
                pct(b.winding_unreachable, b.runs)
            );
        }
        figure(&mut s, c, "success", plots);
        figure(&mut s, d, "success", plots);
    }
    if let Some(st) = find(studies, "gain-c") {
        let pr0 = &st.plan.points[0].prediction;
        let _ = writeln!(
            s,
            "\n### Convergence time of the continuous law against c\n\nFrom Theorem 1's c_min = {} up, {} seeds per value; the convergence time is over the runs that converged.\n",
            pr0.c_min,
            st.plan.definition.seeds_per_point()
        );
        let _ = writeln!(
            s,
            "| c | c > c_min | converged | convergence time 5% / 50% / 95% (s) |\n|---|---|---|---|"
        );
        for (p, ps) in st.stats.iter().enumerate() {
            let q = ps.convergence_time;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} / {} / {} |",
                value(st, p),
                if st.plan.points[p].prediction.theorem1 {
                    "yes"
                } else {
                    "no"
                },
                share_ci(ps.converged, ps.runs),
                opt(q[0], 2),
                opt(q[1], 2),
                opt(q[2], 2)
            );
        }
        // Whether every seed has the same convergence time (or none) at
        // every c.
        let per_seed = st.plan.definition.seeds_per_point() as usize;
        let same = st.rows.len() == per_seed * st.stats.len()
            && (0..per_seed).all(|k| {
                let t0 = st.rows[k].convergence_time.map(f64::to_bits);
                st.rows
                    .iter()
                    .skip(k)
                    .step_by(per_seed)
                    .all(|r| r.convergence_time.map(f64::to_bits) == t0)
            });
        if same && st.stats.len() > 1 {
            let _ = writeln!(
                s,
                "\nMeasured: the same runs converge, at the same recorded times, for every c. In the continuous loop the spacings obey (alpha_j - alpha_i)' = lambda mu (f_j - f_i) = lambda mu^2 (sum_k a_jk tanh(..) - sum_k a_ik tanh(..)), in which c cancels: c speeds up the radial part and the rotation (the solver's steps grow with c), not the spacing errors."
            );
        }
        figure(&mut s, st, "success", plots);
    }
    let closest: Vec<&Study> = ["closest-approach-continuous", "closest-approach-sampled"]
        .iter()
        .filter_map(|d| find(studies, d))
        .collect();
    if let Some(first) = closest.first() {
        let r_min = first.plan.points[0].r_min();
        let _ = writeln!(
            s,
            "\n### How close do agents come? The closest approach over {} seeds\n\nThe paper remarks that the agents do not collide. Over seeds 0..{} of its scenario, the smallest distance between two agents over the recorded states (every 0.05 s; agents may pass closer between records), against R_min = min_i R_i = {r_min:.6}.\n",
            first.rows.len(),
            first.rows.len()
        );
        let _ = writeln!(
            s,
            "| law | runs | smallest | 5% / 50% quantile | within 1% of R_min | within 5% | within 10% |\n|---|---|---|---|---|---|---|"
        );
        for st in &closest {
            let d = sorted_finite(st.rows.iter().filter_map(|r| r.min_pair_distance));
            let n = d.len() as u64;
            let within = |f: f64| d.iter().filter(|&&x| x < f * r_min).count() as u64;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} / {} | {} | {} | {} |",
                st.plan.points[0].scenario.simulation().mode.name(),
                n,
                opt(d.first().copied(), 4),
                opt(quantile(&d, 0.05), 4),
                opt(quantile(&d, 0.5), 4),
                share_ci(within(0.01), n),
                share_ci(within(0.05), n),
                share_ci(within(0.1), n)
            );
        }
        for st in &closest {
            figure(&mut s, st, "histograms", plots);
        }
    }
    s
}
