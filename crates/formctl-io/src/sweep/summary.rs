//! `summary.md`: per grid point, what was measured beside what the
//! theorems predict.

use super::plan::Plan;
use super::spec::display;
use super::stats::{Z95, quantile, sorted_finite, wilson};
use super::table::RunRow;
use crate::runner::time_decimals;
use std::fmt::Write as _;

/// The measured statistics of one grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointStats {
    /// The grid point.
    pub point: u64,
    /// Runs of the point that finished.
    pub runs: u64,
    /// Runs that converged.
    pub converged: u64,
    /// The 95% Wilson interval of the converged share.
    pub converged_ci: Option<(f64, f64)>,
    /// Runs that diverged.
    pub diverged: u64,
    /// Runs whose initial winding cannot reach the formation.
    pub winding_unreachable: u64,
    /// Runs that converged among those whose winding can reach it.
    pub converged_reachable: u64,
    /// Quantiles 5, 50, 95% of the convergence time, over the runs that
    /// converged.
    pub convergence_time: [Option<f64>; 3],
    /// Quantiles 5, 50, 95% of the closest approach, over every run that
    /// has one.
    pub closest_approach: [Option<f64>; 3],
}

impl PointStats {
    /// The converged share (`None` without runs).
    pub fn success(&self) -> Option<f64> {
        (self.runs > 0).then(|| self.converged as f64 / self.runs as f64)
    }
}

/// The quantile levels of the summary.
pub const LEVELS: [f64; 3] = [0.05, 0.5, 0.95];

/// What a grid point's rows come to, row by row (see [`Tally`]).
#[derive(Debug, Clone, Default)]
struct PointTally {
    runs: u64,
    converged: u64,
    diverged: u64,
    winding_unreachable: u64,
    converged_reachable: u64,
    /// Rows per engine: ensemble, fast, reference.
    engines: [u64; 3],
    /// Convergence times and closest approaches, in row order.
    times: Vec<f64>,
    closest: Vec<f64>,
}

/// The engines a row can name, in [`Tally`]'s order.
pub const ENGINES: [&str; 3] = ["ensemble", "fast", "reference"];

/// What the summary, the figures and the page need of a sweep's rows,
/// gathered row by row: per grid point the counts and the samples of the
/// quantiles, the rows per engine, and the first [`MAX_PAGE_RUNS`] rows
/// (the page lists them). A sweep streams its rows to `runs.csv` and keeps
/// this (about 16 bytes a run), so a million runs need no table in memory.
///
/// [`MAX_PAGE_RUNS`]: super::page::MAX_PAGE_RUNS
#[derive(Debug, Clone)]
pub struct Tally {
    seeds_per_point: u64,
    points: Vec<PointTally>,
    /// Rows taken.
    pub rows: u64,
    /// Rows that converged.
    pub converged: u64,
    /// Rows that diverged.
    pub diverged: u64,
    /// The first [`MAX_PAGE_RUNS`](super::page::MAX_PAGE_RUNS) rows, in
    /// the order they were taken (run order).
    pub first: Vec<RunRow>,
}

impl Tally {
    /// Nothing taken yet, for the grid points of `plan`.
    pub fn new(plan: &Plan) -> Tally {
        Tally {
            seeds_per_point: plan.definition.seeds_per_point(),
            points: vec![PointTally::default(); plan.points.len()],
            rows: 0,
            converged: 0,
            diverged: 0,
            first: Vec::new(),
        }
    }

    /// The tally of `rows`.
    pub fn from_rows(plan: &Plan, rows: &[RunRow]) -> Tally {
        let mut t = Tally::new(plan);
        for r in rows {
            t.add(r);
        }
        t
    }

    /// Takes one row.
    pub fn add(&mut self, r: &RunRow) {
        self.rows += 1;
        self.converged += u64::from(r.converged);
        self.diverged += u64::from(r.diverged.is_some());
        if self.first.len() < super::page::MAX_PAGE_RUNS {
            self.first.push(r.clone());
        }
        let Some(p) = self.points.get_mut((r.run / self.seeds_per_point) as usize) else {
            return;
        };
        p.runs += 1;
        p.converged += u64::from(r.converged);
        p.diverged += u64::from(r.diverged.is_some());
        p.winding_unreachable += u64::from(!r.winding_ok);
        p.converged_reachable += u64::from(r.winding_ok && r.converged);
        if let Some(e) = ENGINES.iter().position(|&e| e == r.engine) {
            p.engines[e] += 1;
        }
        p.times.extend(r.convergence_time);
        p.closest.extend(r.min_pair_distance);
    }

    /// Rows per engine ([`ENGINES`]' order), over every grid point.
    pub fn engines(&self) -> [u64; 3] {
        let mut all = [0; 3];
        for p in &self.points {
            for (a, e) in all.iter_mut().zip(p.engines) {
                *a += e;
            }
        }
        all
    }

    /// Rows not on the ensemble engine, per reason (in order of the first
    /// grid point that gives it): the point's, as
    /// `formctl_sim::engine::ensemble::uncovered` says it, or, for a point
    /// it covers, that the ensemble was turned off.
    pub fn fallbacks(&self, plan: &Plan) -> Vec<(String, u64)> {
        let mut out: Vec<(String, u64)> = Vec::new();
        for (p, t) in plan.points.iter().zip(&self.points) {
            let n = t.engines[1] + t.engines[2];
            if n == 0 {
                continue;
            }
            let why = formctl_sim::engine::ensemble::uncovered(&p.simulation)
                .unwrap_or_else(|| "the ensemble engine was turned off (--no-ensemble)".into());
            match out.iter_mut().find(|(w, _)| *w == why) {
                Some((_, k)) => *k += n,
                None => out.push((why, n)),
            }
        }
        out
    }

    /// Every convergence time and closest approach taken, in row order
    /// within each grid point, points in order.
    pub fn samples(&self) -> (Vec<f64>, Vec<f64>) {
        let times = self
            .points
            .iter()
            .flat_map(|p| p.times.iter().copied())
            .collect();
        let closest = self
            .points
            .iter()
            .flat_map(|p| p.closest.iter().copied())
            .collect();
        (times, closest)
    }

    /// The statistics of every grid point.
    pub fn point_stats(&self) -> Vec<PointStats> {
        self.points
            .iter()
            .enumerate()
            .map(|(p, g)| {
                let times = sorted_finite(g.times.iter().copied());
                let closest = sorted_finite(g.closest.iter().copied());
                PointStats {
                    point: p as u64,
                    runs: g.runs,
                    converged: g.converged,
                    converged_ci: wilson(g.converged, g.runs, Z95),
                    diverged: g.diverged,
                    winding_unreachable: g.winding_unreachable,
                    converged_reachable: g.converged_reachable,
                    convergence_time: LEVELS.map(|q| quantile(&times, q)),
                    closest_approach: LEVELS.map(|q| quantile(&closest, q)),
                }
            })
            .collect()
    }
}

/// The statistics of every grid point from the finished rows.
pub fn point_stats(plan: &Plan, rows: &[RunRow]) -> Vec<PointStats> {
    Tally::from_rows(plan, rows).point_stats()
}

/// What the sweep's runs ran on, in one line: the runs per engine, and
/// why those not on the ensemble were not.
pub fn engines_line(plan: &Plan, tally: &Tally) -> String {
    let [ensemble, fast, reference] = tally.engines();
    let mut parts = vec![format!(
        "{ensemble} run(s) on the ensemble engine (one run per SIMD lane; the fast engine's numbers, bit for bit)"
    )];
    if fast > 0 {
        parts.push(format!("{fast} on the fast engine"));
    }
    if reference > 0 {
        parts.push(format!("{reference} on the reference engine"));
    }
    let mut line = parts.join(", ");
    let why: Vec<String> = tally
        .fallbacks(plan)
        .into_iter()
        .map(|(w, n)| format!("{n} because of {w}"))
        .collect();
    if !why.is_empty() {
        line.push_str(&format!("; not on the ensemble: {}", why.join("; ")));
    }
    line
}

/// `k` of `n` in percent, one decimal (`–` for `n = 0`).
pub fn pct(k: u64, n: u64) -> String {
    if n == 0 {
        "–".into()
    } else {
        format!("{:.1}%", 100.0 * k as f64 / n as f64)
    }
}

/// A share in percent for an interval bound: one decimal, or three below
/// 0.1% (so that 0 of 10 000 reads 0.0–0.038%, not 0.0–0.0%).
pub fn bound(x: f64) -> String {
    let v = 100.0 * x;
    if v > 0.0 && v < 0.1 {
        format!("{v:.3}%")
    } else {
        format!("{v:.1}%")
    }
}

fn triple(q: &[Option<f64>; 3], f: impl Fn(f64) -> String) -> String {
    q.iter()
        .map(|v| v.map(&f).unwrap_or_else(|| "–".into()))
        .collect::<Vec<_>>()
        .join(" / ")
}

/// Orders points from best to worst: converged share (higher first), then
/// median convergence time (lower first, none last), then diverged share
/// (lower first), then index.
fn rank_key(s: &PointStats) -> (f64, f64, f64, u64) {
    (
        -s.success().unwrap_or(-1.0),
        s.convergence_time[1].unwrap_or(f64::INFINITY),
        if s.runs == 0 {
            f64::INFINITY
        } else {
            s.diverged as f64 / s.runs as f64
        },
        s.point,
    )
}

fn cmp_key(a: &(f64, f64, f64, u64), b: &(f64, f64, f64, u64)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0)
        .then(a.1.total_cmp(&b.1))
        .then(a.2.total_cmp(&b.2))
        .then(a.3.cmp(&b.3))
}

/// The varied keys' values at grid point `p`, as written.
fn point_values(plan: &Plan, p: usize) -> Vec<String> {
    plan.points[p]
        .indices
        .iter()
        .zip(&plan.definition.vary)
        .map(|(&i, v)| display(&v.values[i]))
        .collect()
}

/// `point`, then the varied keys: the first columns of the per-point tables.
fn point_columns(plan: &Plan) -> Vec<String> {
    let mut c = vec!["point".to_string()];
    c.extend(plan.definition.vary.iter().map(|v| v.key.clone()));
    c
}

/// The per-point table of what was measured (as `summary.md` and
/// `view.html` show it): the column names and, per grid point, its cells.
pub fn measured_table(plan: &Plan, stats: &[PointStats]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut columns = point_columns(plan);
    columns.extend(
        [
            "runs",
            "converged",
            "95% interval",
            "diverged",
            "winding unreachable",
            "converged, of the reachable",
            "convergence time (s) 5% / 50% / 95%",
            "closest approach 5% / 50% / 95%",
        ]
        .map(String::from),
    );
    let rows = stats
        .iter()
        .enumerate()
        .map(|(p, st)| {
            let dec = time_decimals(plan.points[p].scenario.simulation());
            let ci = st
                .converged_ci
                .map(|(a, b)| format!("{}–{}", bound(a).trim_end_matches('%'), bound(b)))
                .unwrap_or_else(|| "–".into());
            let mut cells = vec![p.to_string()];
            cells.extend(point_values(plan, p));
            cells.extend([
                st.runs.to_string(),
                pct(st.converged, st.runs),
                ci,
                pct(st.diverged, st.runs),
                pct(st.winding_unreachable, st.runs),
                pct(st.converged_reachable, st.runs - st.winding_unreachable),
                triple(&st.convergence_time, |t| format!("{t:.dec$}")),
                triple(&st.closest_approach, |d| format!("{d:.4}")),
            ]);
            cells
        })
        .collect();
    (columns, rows)
}

/// The per-point table of what the theorems predict beside what was
/// measured; `markdown` marks a failed condition `**no**`.
pub fn predicted_table(
    plan: &Plan,
    stats: &[PointStats],
    markdown: bool,
) -> (Vec<String>, Vec<Vec<String>>) {
    let mut columns = point_columns(plan);
    columns.extend(
        [
            "c > c_min (Theorem 1)",
            "h < h_max (Theorem 2)",
            "h < h* (true boundary)",
            "settled offset rho* - R",
            "converged",
            "diverged",
        ]
        .map(String::from),
    );
    let yes_no = |v: bool| match (v, markdown) {
        (true, _) => "yes",
        (false, true) => "**no**",
        (false, false) => "no",
    };
    let rows = stats
        .iter()
        .enumerate()
        .map(|(p, st)| {
            let pr = &plan.points[p].prediction;
            let t1 = format!(
                "{} (c = {}, c_min = {})",
                yes_no(pr.theorem1),
                pr.c,
                pr.c_min
            );
            let t2 = match pr.theorem2 {
                Some(w) => format!("{} (h_max = {:.6})", yes_no(w), pr.h_max),
                None => "– (continuous)".into(),
            };
            let hs = match (pr.within_h_star, pr.h_star) {
                (Some(w), Some(h)) => format!("{} (h* = {h:.6})", yes_no(w)),
                (None, Some(h)) if pr.period.is_none() => format!("– (continuous; h* = {h:.6})"),
                _ => "– (not computed)".into(),
            };
            let off = pr
                .settled_offset
                .map(|o| format!("{o:.3e}"))
                .unwrap_or_else(|| "–".into());
            let mut cells = vec![p.to_string()];
            cells.extend(point_values(plan, p));
            cells.extend([
                t1,
                t2,
                hs,
                off,
                pct(st.converged, st.runs),
                pct(st.diverged, st.runs),
            ]);
            cells
        })
        .collect();
    (columns, rows)
}

/// A Markdown table; columns `1..=keys` (the varied keys) are set as code.
fn markdown_table(s: &mut String, keys: usize, columns: &[String], rows: &[Vec<String>]) {
    let head: Vec<String> = columns
        .iter()
        .enumerate()
        .map(|(c, name)| {
            if (1..=keys).contains(&c) {
                format!("`{name}`")
            } else {
                name.clone()
            }
        })
        .collect();
    let _ = writeln!(s, "| {} |", head.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(columns.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
}

/// What the sweep is, in one line: the mode(s), the varied keys, the
/// seeds, the counts.
pub fn description(plan: &Plan) -> String {
    let def = &plan.definition;
    let first = &plan.points[0].scenario;
    let modes: Vec<&str> = {
        let mut m: Vec<&str> = plan
            .points
            .iter()
            .map(|p| p.scenario.simulation().mode.name())
            .collect();
        m.dedup();
        m
    };
    let varied = if def.vary.is_empty() {
        "nothing varied".to_string()
    } else {
        def.vary
            .iter()
            .map(|v| {
                format!(
                    "`{}` ({} values, {})",
                    v.key,
                    v.values.len(),
                    v.spacing.as_str()
                )
            })
            .collect::<Vec<_>>()
            .join(" × ")
    };
    let seeds = match def.seeds {
        Some(sd) => format!(
            "seeds {}..{} (initial.random.seed = each seed, the stream as in the base) at every grid point",
            sd.start, sd.end
        ),
        None => match first.seed() {
            Some(k) => format!("the base's seed {k} at every grid point"),
            None => "the base's explicit initial positions".to_string(),
        },
    };
    format!(
        "{} mode; {varied}; {seeds}: {} grid point(s), {} run(s).",
        modes.join("/"),
        plan.points.len(),
        plan.runs()
    )
}

/// `summary.md` of the finished rows. `complete` says whether every run
/// finished; `figures` lists the PNG files drawn, to be shown.
pub fn summary_markdown(
    plan: &Plan,
    rows: &[RunRow],
    complete: bool,
    figures: &[String],
) -> String {
    summary_of_tally(plan, &Tally::from_rows(plan, rows), complete, figures)
}

/// [`summary_markdown`] of a [`Tally`].
pub fn summary_of_tally(plan: &Plan, tally: &Tally, complete: bool, figures: &[String]) -> String {
    let def = &plan.definition;
    let stats = tally.point_stats();
    let name = def.name().unwrap_or("sweep");
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep `{name}`\n");
    if !complete {
        let _ = writeln!(
            s,
            "**INCOMPLETE: {} of {} runs finished** (the sweep was interrupted); every number below is over the finished runs only.\n",
            tally.rows,
            plan.runs()
        );
    }
    let _ = writeln!(s, "{}\n", description(plan));
    let tolerances: Vec<f64> = {
        let mut t: Vec<f64> = plan
            .points
            .iter()
            .map(|p| p.scenario.simulation().tolerance)
            .collect();
        t.dedup();
        t
    };
    let tol = if tolerances.len() == 1 {
        format!("simulation.tolerance = {}", tolerances[0])
    } else {
        "simulation.tolerance of the point".to_string()
    };
    let _ = writeln!(
        s,
        "*Converged*: the largest radial error max_i |rho_i - R_i| and the largest spacing error max |alphahat_ij - d_ij| both below the tolerance ({tol}) from some recorded time to the end, without divergence. Shares come with 95% Wilson score intervals. Quantiles (5%, 50%, 95%) interpolate linearly between order statistics; the convergence time's are over the runs that converged, the closest approach's (the smallest distance between two agents over the recorded states) over every run. *Winding unreachable*: some cycle of the graph starts with a winding of alphahat from which the formation cannot be reached (with alphahat continuous in time it cannot converge); *converged, of the reachable*: the converged share among the other runs.\n"
    );
    let _ = writeln!(s, "## Measured\n");
    let (columns, cells) = measured_table(plan, &stats);
    markdown_table(&mut s, def.vary.len(), &columns, &cells);
    if stats.len() > 1 {
        let mut order: Vec<usize> = (0..stats.len()).filter(|&p| stats[p].runs > 0).collect();
        order.sort_by(|&a, &b| cmp_key(&rank_key(&stats[a]), &rank_key(&stats[b])));
        if let (Some(&best), Some(&worst)) = (order.first(), order.last()) {
            let line = |p: usize| {
                let st = &stats[p];
                let dec = time_decimals(plan.points[p].scenario.simulation());
                let at: Vec<String> = plan.points[p]
                    .indices
                    .iter()
                    .zip(&def.vary)
                    .map(|(&i, v)| format!("{} = {}", v.key, display(&v.values[i])))
                    .collect();
                format!(
                    "point {p} ({}): {} converged, median convergence time {}, {} diverged",
                    at.join(", "),
                    pct(st.converged, st.runs),
                    st.convergence_time[1]
                        .map(|t| format!("{t:.dec$} s"))
                        .unwrap_or_else(|| "–".into()),
                    pct(st.diverged, st.runs)
                )
            };
            let _ = writeln!(
                s,
                "\nBest (highest converged share, then shortest median convergence time, then fewest divergences): {}.\n\nWorst: {}.",
                line(best),
                line(worst)
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## What the theorems predict, beside what was measured\n"
    );
    let _ = writeln!(
        s,
        "Theorem 1 guarantees convergence of the continuous law when c > c_min = |mu| max_i sum_j a_ij. Theorem 2 guarantees it for the sampled law when also h < h_max = min(1/(2 gamma lambda R^2 M), 1/(lambda mu^2 d_max)), a sufficient bound. h* is the true local stability boundary of the exact hold map's relative equilibrium (formctl's analysis); the sampled loop settles at rho*_i > R_i, with the largest offset rho*_i - R_i given (a radial error it keeps, to be compared with the tolerance). Neither theorem speaks to the winding: a start whose winding cannot reach the formation never converges.\n"
    );
    let (columns, cells) = predicted_table(plan, &stats, true);
    markdown_table(&mut s, def.vary.len(), &columns, &cells);
    let stuck: Vec<usize> = (0..plan.points.len())
        .filter(|&p| {
            let pt = &plan.points[p];
            pt.prediction
                .settled_offset
                .is_some_and(|o| o >= pt.scenario.simulation().tolerance)
        })
        .collect();
    if !stuck.is_empty() {
        let _ = writeln!(
            s,
            "\nAt {} of {} grid point(s) the sampled loop's settled offset rho* - R (computed for a static target) is at least the tolerance: a run there that settles counts as *not* converged to R_i. To count settling at rho*, raise the tolerance (`--set simulation.tolerance=0.05`).",
            stuck.len(),
            plan.points.len()
        );
    }
    let _ = writeln!(s, "\n## Engines\n");
    let _ = writeln!(s, "{}.", engines_line(plan, tally));
    if !plan.warnings.is_empty() {
        let _ = writeln!(s, "\n## Warnings\n");
        for w in &plan.warnings {
            let _ = writeln!(
                s,
                "- `{}`: {} run(s). The first: {}",
                w.kind, w.runs, w.first
            );
        }
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{}]({f})", f.trim_end_matches(".png"));
        }
    }
    let _ = writeln!(
        s,
        "\nThe runs table (`runs.csv` or `runs.parquet`) has one row per run, in run order; `sweep.toml` reruns the sweep (`formctl sweep sweep.toml`)."
    );
    s
}
