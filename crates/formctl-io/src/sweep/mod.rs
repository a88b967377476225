//! `formctl sweep`: parameter sweeps and Monte Carlo studies over a base
//! scenario, run in parallel, sharded across machines, merged back.
//!
//! A sweep is a base scenario document, the varied keys with their values
//! (`--vary KEY=SPEC`, the grid their cartesian product) and optionally a
//! range of seeds (`--seeds A..B`). Run `k` is grid point `k / S` with seed
//! `A + k % S` (`S` seeds per point), and its scenario is the base document
//! with each varied key set as `--set` would set it, then
//! `initial.random.seed` set to the seed (the stream stays as the base has
//! it), validated exactly like `formctl run`. So the row of run `k` is what
//! `formctl run BASE --set ...` with the same overrides measures, bit for
//! bit, whatever the shard, the thread count or the order runs finish in
//! ([`formctl_sim::batch`] returns them in run order).
//!
//! What a sweep writes into its directory:
//!
//! * `sweep.toml`: the definition ([`SweepDefinition::to_toml`]); running
//!   it again gives the same bytes;
//! * `runs.csv` (or `runs.parquet`): one row per run ([`table`]);
//! * `summary.md`: per grid point, measured shares and quantiles beside the
//!   theorems' predictions ([`summary`]);
//! * `base.toml`: the base scenario alone, which `formctl run` reads
//!   ([`SweepDefinition::base_toml`]);
//! * figures, as PNG and SVG ([`figures`]), and `view.html`, the page with
//!   the summary's tables and every run's regenerating command ([`page`]).
//!
//! A shard (`--shard K/N`) runs the runs with `k % N == K` and writes
//! `sweep.K-of-N.toml` and `runs.K-of-N.csv`; [`merge`] checks that all N
//! shards of one sweep are there, complete and in agreement, and writes
//! what the unsharded sweep writes, byte for byte (`wall_time_s` excepted).

pub mod definition;
pub mod figures;
pub mod page;
pub mod plan;
pub mod spec;
pub mod stats;
pub mod summary;
pub mod table;

pub use definition::{SweepArgs, SweepDefinition, SweepStatus};
pub use plan::{Plan, Point, Prediction, WarningCount};
pub use spec::{Seeds, Shard, Spacing, Vary, parse_seeds, parse_shard, parse_vary};
pub use summary::Tally;
pub use table::RunRow;

use crate::output::{DataFormat, OutputError, prepare_directory};
use crate::scenario::ScenarioErrors;
use formctl_sim::SimError;
use formctl_sim::batch::{BatchOptions, BatchRun, run_batch_streaming};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// A sweep that could not be carried out.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The sweep or one of its grid points is invalid (nothing was run).
    #[error("{0}")]
    Invalid(ScenarioErrors),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The batch could not start (a thread pool of the requested size).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// `merge` found shards missing, incomplete or in disagreement.
    #[error("{0}")]
    Merge(String),
}

impl From<ScenarioErrors> for SweepError {
    fn from(e: ScenarioErrors) -> Self {
        SweepError::Invalid(e)
    }
}

/// How a sweep runs and what it writes.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The output directory (created if missing).
    pub out: PathBuf,
    /// `runs.csv` or `runs.parquet`.
    pub format: DataFormat,
    /// Whether to draw the figures (unsharded sweeps and merges only).
    pub plots: bool,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Whether the runs the ensemble engine takes run on it, one per SIMD
    /// lane (`--no-ensemble` turns it off: every run alone, the same
    /// numbers; only the rows' `engine` and `wall_time_s` differ).
    pub ensemble: bool,
    /// Whether [`SweepOutcome::rows`] keeps every row (the rows are
    /// streamed to the runs table either way; a study that reads them back
    /// in memory asks for them).
    pub keep_rows: bool,
}

/// A finished (or interrupted) sweep.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The rows of the runs that finished, in run order, when
    /// [`SweepOptions::keep_rows`] asked for them (else empty).
    pub rows: Vec<RunRow>,
    /// What the summary needs of every row (counts, the quantiles'
    /// samples, the engines).
    pub tally: Tally,
    /// Runs this invocation was to run (all, or the shard's).
    pub planned: u64,
    /// Whether every planned run finished.
    pub complete: bool,
    /// Runs the engine refused (`run k: reason`); they make the sweep
    /// incomplete.
    pub failures: Vec<String>,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Wall-clock time of the batch (s).
    pub wall_time_s: f64,
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    std::fs::write(path, text).map_err(|e| io_error(path, e))
}

/// The data file's name: `runs.csv`, `runs.K-of-N.parquet`, ...
pub fn runs_file(shard: Option<Shard>, format: DataFormat) -> String {
    let ext = match format {
        DataFormat::Csv => "csv",
        DataFormat::Parquet => "parquet",
    };
    match shard {
        None => format!("runs.{ext}"),
        Some(s) => format!("runs.{}.{ext}", s.tag()),
    }
}

/// The definition file's name: `sweep.toml` or `sweep.K-of-N.toml`.
pub fn sweep_file(shard: Option<Shard>) -> String {
    match shard {
        None => "sweep.toml".into(),
        Some(s) => format!("sweep.{}.toml", s.tag()),
    }
}

/// The runs of a shard (all runs without one), in run order.
pub fn shard_runs(total: u64, shard: Option<Shard>) -> Vec<u64> {
    match shard {
        None => (0..total).collect(),
        Some(s) => (s.index..total).step_by(s.count as usize).collect(),
    }
}

/// Row values of run `k`'s varied keys, as written.
fn run_values(plan: &Plan, k: u64) -> Vec<String> {
    let def = &plan.definition;
    let (p, _) = def.run_point(k);
    plan.points[p as usize]
        .indices
        .iter()
        .zip(&def.vary)
        .map(|(&i, v)| spec::display(&v.values[i]))
        .collect()
}

fn keys(plan: &Plan) -> Vec<String> {
    plan.definition.vary.iter().map(|v| v.key.clone()).collect()
}

/// Runs the plan (or its shard) in parallel and writes everything.
///
/// The definition file is written first, marked incomplete, then the
/// batch runs; its rows go to `runs.csv` wave by wave as they finish, in
/// run order (a Parquet table is written at the end, from the rows kept
/// in memory), and into a [`Tally`] for the summary. When `cancel` is set
/// the batch stops cleanly and what finished is written, marked
/// incomplete (`complete = false` in the definition file, a banner in
/// `summary.md`). `on_finished` is called after each run (a progress bar).
pub fn run_sweep(
    plan: &Plan,
    opts: &SweepOptions,
    cancel: Option<&AtomicBool>,
    on_finished: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<SweepOutcome, SweepError> {
    prepare_directory(&opts.out)?;
    let def = &plan.definition;
    let runs = shard_runs(plan.runs(), opts.shard);
    let def_path = opts.out.join(sweep_file(opts.shard));
    write_text(
        &def_path,
        &def.to_toml(&SweepStatus {
            shard: opts.shard,
            complete: false,
            runs_done: 0,
        }),
    )?;
    let data = opts.out.join(runs_file(opts.shard, opts.format));
    let mut csv = match opts.format {
        DataFormat::Csv => Some(table::RowWriter::create(&data, &keys(plan))?),
        DataFormat::Parquet => None,
    };
    let keep = opts.keep_rows || opts.format == DataFormat::Parquet;
    let format_fields = csv.is_some();
    let mut rows = Vec::new();
    let mut tally = Tally::new(plan);
    let mut failures = Vec::new();
    let mut written: Result<(), OutputError> = Ok(());
    let started = Instant::now();
    let batch = BatchOptions {
        threads: opts.threads,
        cancel,
        on_finished,
        ensemble: opts.ensemble,
    };
    run_batch_streaming(
        runs.len(),
        &batch,
        |j| plan.simulation(runs[j]),
        |b| finished_row(plan, runs[b.index], &b, format_fields),
        |wave| {
            for done in wave.into_iter().flatten() {
                match done {
                    Ok((row, fields)) => {
                        if let (Some(w), Some(fields)) = (&mut csv, &fields) {
                            written = w.write(fields);
                        }
                        tally.add(&row);
                        if keep {
                            rows.push(row);
                        }
                    }
                    Err(f) => failures.push(f),
                }
                if written.is_err() {
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        },
    )?;
    let wall_time_s = started.elapsed().as_secs_f64();
    written?;
    let complete = tally.rows == runs.len() as u64;
    let mut files = vec![def_path.clone()];
    match csv {
        Some(w) => w.finish()?,
        None => write_rows(&data, opts.format, plan, &rows)?,
    }
    files.push(data);
    if opts.shard.is_none() {
        files.extend(write_report(plan, &tally, complete, &opts.out, opts.plots)?);
    }
    write_text(
        &def_path,
        &def.to_toml(&SweepStatus {
            shard: opts.shard,
            complete,
            runs_done: tally.rows,
        }),
    )?;
    if !opts.keep_rows {
        rows = Vec::new();
    }
    Ok(SweepOutcome {
        planned: runs.len() as u64,
        rows,
        tally,
        complete,
        failures,
        files,
        wall_time_s,
    })
}

/// Run `k`'s row from its finished batch run (with its `runs.csv`
/// fields, formatted here, on the thread that ran it, when `fields`), or
/// why the engine refused it.
fn finished_row(
    plan: &Plan,
    k: u64,
    b: &BatchRun,
    fields: bool,
) -> Result<(RunRow, Option<Vec<String>>), String> {
    let (p, seed) = plan.definition.run_point(k);
    match &b.result {
        Ok(report) => {
            let row = RunRow::new(
                k,
                run_values(plan, k),
                seed.or_else(|| plan.points[p as usize].scenario.seed()),
                plan.winding_ok[k as usize],
                report,
                b.wall_time_s,
            );
            let f = fields.then(|| row.fields());
            Ok((row, f))
        }
        Err(e) => Err(format!("run {k}: {e}")),
    }
}

/// The rows of some runs of a plan, computed in memory.
#[derive(Debug, Clone)]
pub struct RunRows {
    /// The rows of the runs that finished, in run order.
    pub rows: Vec<RunRow>,
    /// Runs the engine refused (`run k: reason`).
    pub failures: Vec<String>,
    /// Wall-clock time of the batch (s).
    pub wall_time_s: f64,
}

/// Runs the runs `runs` of the plan (indices `k`, in order) in parallel
/// through [`formctl_sim::batch`] and returns their rows in that order,
/// without writing anything: the rows [`run_sweep`] writes to `runs.csv`
/// (the Python module's `formctl.sweep` returns them as columns). Runs
/// skipped by `opts.cancel` have no row; runs the engine refuses are listed
/// in `failures`.
pub fn run_rows(plan: &Plan, runs: &[u64], opts: &BatchOptions<'_>) -> Result<RunRows, SweepError> {
    let started = Instant::now();
    let mut rows = Vec::with_capacity(runs.len());
    let mut failures = Vec::new();
    run_batch_streaming(
        runs.len(),
        opts,
        |j| plan.simulation(runs[j]),
        |b| finished_row(plan, runs[b.index], &b, false),
        |wave| {
            for done in wave.into_iter().flatten() {
                match done {
                    Ok((row, _)) => rows.push(row),
                    Err(f) => failures.push(f),
                }
            }
            ControlFlow::Continue(())
        },
    )?;
    Ok(RunRows {
        rows,
        failures,
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

fn write_rows(
    path: &Path,
    format: DataFormat,
    plan: &Plan,
    rows: &[RunRow],
) -> Result<(), OutputError> {
    let keys = keys(plan);
    match format {
        DataFormat::Csv => table::write_csv(path, &keys, rows),
        DataFormat::Parquet => {
            let numeric: Vec<bool> = plan
                .definition
                .vary
                .iter()
                .map(|v| v.values.iter().all(|x| spec::as_number(x).is_some()))
                .collect();
            table::write_parquet(path, &keys, &numeric, rows)
        }
    }
}

/// `base.toml`, `summary.md` and, with `plots`, the figures and
/// `view.html`, from the tally of the rows.
fn write_report(
    plan: &Plan,
    tally: &Tally,
    complete: bool,
    out: &Path,
    plots: bool,
) -> Result<Vec<PathBuf>, OutputError> {
    let p = out.join(page::BASE_FILE);
    write_text(&p, &plan.definition.base_toml())?;
    let mut files = vec![p];
    let mut shown = Vec::new();
    if plots {
        for f in figures::figures_of_tally(plan, tally, out)? {
            if f.extension().is_some_and(|e| e == "png")
                && let Some(name) = f.file_name()
            {
                shown.push(name.to_string_lossy().into_owned());
            }
            files.push(f);
        }
    }
    let p = out.join("summary.md");
    write_text(
        &p,
        &summary::summary_of_tally(plan, tally, complete, &shown),
    )?;
    files.push(p);
    if plots {
        let p = out.join("view.html");
        let html =
            formctl_viz::viewer::sweep_html(&page::page_of_tally(plan, tally, complete, &shown));
        write_text(&p, &html)?;
        files.push(p);
    }
    Ok(files)
}

/// A finished merge.
#[derive(Debug, Clone)]
pub struct MergeOutcome {
    /// The merged plan.
    pub plan: Plan,
    /// Every row, in run order.
    pub rows: Vec<RunRow>,
    /// How many shards.
    pub shards: u64,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Reads the shards `sweep.K-of-N.toml` + `runs.K-of-N.{csv,parquet}` in
/// `dir`, checks that all N are there, complete, of one sweep (the same
/// definition) and hold exactly their runs, and writes `sweep.toml`, the
/// merged `runs` table (in the shards' format), `summary.md` and the
/// figures: the bytes the unsharded sweep writes (`wall_time_s` excepted).
pub fn merge(dir: &Path, plots: bool) -> Result<MergeOutcome, SweepError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| SweepError::Merge(format!("cannot read `{}`: {e}", dir.display())))?;
    let mut shards: Vec<Shard> = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(tag) = name
            .strip_prefix("sweep.")
            .and_then(|n| n.strip_suffix(".toml"))
            && let Some((k, n)) = tag.split_once("-of-")
            && let Ok(s) = spec::parse_shard(&format!("{k}/{n}"))
        {
            shards.push(s);
        }
    }
    if shards.is_empty() {
        return Err(SweepError::Merge(format!(
            "`{}` holds no shard files sweep.K-of-N.toml (written by formctl sweep --shard K/N)",
            dir.display()
        )));
    }
    let mut counts: Vec<u64> = shards.iter().map(|s| s.count).collect();
    counts.sort_unstable();
    counts.dedup();
    if counts.len() > 1 {
        return Err(SweepError::Merge(format!(
            "`{}` holds shards of different splits ({}): remove the files of the old one",
            dir.display(),
            counts
                .iter()
                .map(|n| format!("of {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let n = counts[0];
    let missing: Vec<String> = (0..n)
        .filter(|k| !shards.iter().any(|s| s.index == *k))
        .map(|k| k.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(SweepError::Merge(format!(
            "shard(s) {} of {n} are missing in `{}` (no sweep.K-of-{n}.toml): run them with --shard K/{n}",
            missing.join(", "),
            dir.display()
        )));
    }
    let mut definition: Option<(SweepDefinition, String)> = None;
    let mut per_shard: Vec<(Shard, DataFormat)> = Vec::new();
    for k in 0..n {
        let shard = Shard { index: k, count: n };
        let path = dir.join(sweep_file(Some(shard)));
        let text = std::fs::read_to_string(&path)
            .map_err(|e| SweepError::Merge(format!("cannot read `{}`: {e}", path.display())))?;
        let status = definition::read_status(&text).ok_or_else(|| {
            SweepError::Merge(format!("`{}` is not a shard's sweep file", path.display()))
        })?;
        if status.shard != Some(shard) {
            return Err(SweepError::Merge(format!(
                "`{}` says it is shard {:?}, not {}/{n}",
                path.display(),
                status.shard.map(|s| format!("{}/{}", s.index, s.count)),
                k
            )));
        }
        if !status.complete {
            return Err(SweepError::Merge(format!(
                "shard {k}/{n} is incomplete ({} runs finished; `{}` says complete = false): run it again",
                status.runs_done,
                path.display()
            )));
        }
        let def = SweepDefinition::parse(&text, &SweepArgs::default()).map_err(|e| {
            SweepError::Merge(format!("`{}` is not a valid sweep: {e}", path.display()))
        })?;
        let canonical = def.to_toml(&SweepStatus {
            shard: None,
            complete: true,
            runs_done: 0,
        });
        match &definition {
            None => definition = Some((def, canonical)),
            Some((_, first)) if *first != canonical => {
                return Err(SweepError::Merge(format!(
                    "shard {k}/{n} is of another sweep: `{}` and `{}` differ beyond their shard and status lines",
                    dir.join(sweep_file(Some(Shard { index: 0, count: n })))
                        .display(),
                    path.display()
                )));
            }
            Some(_) => {}
        }
        let formats: Vec<DataFormat> = [DataFormat::Csv, DataFormat::Parquet]
            .into_iter()
            .filter(|f| dir.join(runs_file(Some(shard), *f)).is_file())
            .collect();
        match formats.as_slice() {
            [f] => per_shard.push((shard, *f)),
            [] => {
                return Err(SweepError::Merge(format!(
                    "shard {k}/{n} has no runs file ({} or {})",
                    runs_file(Some(shard), DataFormat::Csv),
                    runs_file(Some(shard), DataFormat::Parquet)
                )));
            }
            _ => {
                return Err(SweepError::Merge(format!(
                    "shard {k}/{n} has both {} and {}: remove the stale one",
                    runs_file(Some(shard), DataFormat::Csv),
                    runs_file(Some(shard), DataFormat::Parquet)
                )));
            }
        }
    }
    let Some((def, _)) = definition else {
        return Err(SweepError::Merge("no shards".into()));
    };
    let format = per_shard[0].1;
    if per_shard.iter().any(|(_, f)| *f != format) {
        return Err(SweepError::Merge(
            "the shards were written in different formats (some csv, some parquet)".into(),
        ));
    }
    let plan = Plan::new(def, false)
        .map_err(|e| SweepError::Merge(format!("the shards' sweep does not validate here: {e}")))?;
    let keys = keys(&plan);
    let total = plan.runs();
    let mut slots: Vec<Option<RunRow>> = vec![None; total as usize];
    for (shard, format) in &per_shard {
        let path = dir.join(runs_file(Some(*shard), *format));
        let rows = match format {
            DataFormat::Csv => table::read_csv(&path, &keys),
            DataFormat::Parquet => table::read_parquet(&path, &keys),
        }
        .map_err(SweepError::Merge)?;
        let want = shard_runs(total, Some(*shard));
        if rows.len() != want.len() {
            return Err(SweepError::Merge(format!(
                "`{}` has {} rows; shard {}/{} of {total} runs has {}",
                path.display(),
                rows.len(),
                shard.index,
                shard.count,
                want.len()
            )));
        }
        for (row, &k) in rows.into_iter().zip(&want) {
            if row.run != k {
                return Err(SweepError::Merge(format!(
                    "`{}`: found run {} where run {k} belongs",
                    path.display(),
                    row.run
                )));
            }
            if *format == DataFormat::Csv && row.values != run_values(&plan, k) {
                return Err(SweepError::Merge(format!(
                    "`{}`: run {k} has the values {:?}, the sweep gives {:?}",
                    path.display(),
                    row.values,
                    run_values(&plan, k)
                )));
            }
            let mut row = row;
            row.values = run_values(&plan, k);
            slots[k as usize] = Some(row);
        }
    }
    let rows: Vec<RunRow> = slots.into_iter().flatten().collect();
    let mut files = Vec::new();
    let p = dir.join(runs_file(None, format));
    write_rows(&p, format, &plan, &rows)?;
    files.push(p);
    files.extend(write_report(
        &plan,
        &Tally::from_rows(&plan, &rows),
        true,
        dir,
        plots,
    )?);
    let p = dir.join(sweep_file(None));
    write_text(
        &p,
        &plan.definition.to_toml(&SweepStatus {
            shard: None,
            complete: true,
            runs_done: rows.len() as u64,
        }),
    )?;
    files.insert(0, p);
    Ok(MergeOutcome {
        plan,
        rows,
        shards: n,
        files,
    })
}
