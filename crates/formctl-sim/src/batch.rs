//! Batches of independent runs: many simulations of one problem shape
//! (different seeds, initial states, gains, periods, targets), in parallel,
//! with results that do not depend on the thread count or on the order in
//! which runs finish.
//!
//! Run `k` is built by the caller's `make(k)`; nothing is shared between
//! runs, and the results are returned in run order. So the same `make`
//! gives the same reports bit for bit whatever the thread count (each run
//! is itself deterministic, and the engines' own parallelism is too; see
//! `engine`). Only `wall_time_s` measures the machine.
//!
//! The runs go in waves of [`WAVE`]: a wave's simulations are built, the
//! consecutive ones the ensemble engine takes and that fit together are
//! grouped into its batches (one run per SIMD lane, see
//! [`crate::engine::ensemble`]), the others run one by one, and the
//! threads take whole batches. A lane's run gives the single run's bits,
//! so neither the grouping (which depends on which runs a wave holds, a
//! shard's for instance) nor the thread count changes a report; only its
//! `engine` says `"ensemble"`.

use crate::engine::{Observer, RunReport, Simulation, StateView, ensemble};
use crate::error::SimError;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Runs per wave: built, grouped and run together, then handed on in run
/// order (so a streaming caller holds one wave's results at a time).
pub const WAVE: usize = 4096;

/// How a batch runs.
#[derive(Clone, Copy)]
pub struct BatchOptions<'a> {
    /// Worker threads: `None` uses rayon's current pool (all cores unless
    /// the caller installed another), `Some(t)` a pool of exactly `t`
    /// threads for this batch.
    pub threads: Option<usize>,
    /// When set, runs not yet started are skipped and runs under way stop
    /// at their next recorded state (both come back as `None`): a clean
    /// Ctrl-C.
    pub cancel: Option<&'a AtomicBool>,
    /// Called once after each run finishes (from the worker thread), e.g. to
    /// advance a progress bar.
    pub on_finished: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Whether the runs the ensemble engine takes run on it, one per SIMD
    /// lane (default `true`); `false` runs every run on its own.
    pub ensemble: bool,
}

impl Default for BatchOptions<'_> {
    fn default() -> Self {
        BatchOptions {
            threads: None,
            cancel: None,
            on_finished: None,
            ensemble: true,
        }
    }
}

impl std::fmt::Debug for BatchOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchOptions")
            .field("threads", &self.threads)
            .field("cancel", &self.cancel.map(|c| c.load(Ordering::Relaxed)))
            .field("on_finished", &self.on_finished.is_some())
            .field("ensemble", &self.ensemble)
            .finish()
    }
}

/// One finished run of a batch.
#[derive(Debug, Clone)]
pub struct BatchRun {
    /// Its index `k` in the batch.
    pub index: usize,
    /// The engine's report, or why the run could not be built or run.
    pub result: Result<RunReport, SimError>,
    /// Wall-clock time of this run (s): running it alone, or its share of
    /// its ensemble batch (the batch's time over its runs).
    pub wall_time_s: f64,
    /// Why it did not run on the ensemble engine (`None` when it did, or
    /// when it could not be built).
    pub fallback: Option<String>,
}

/// Stops a run when the batch is cancelled.
struct CancelWatch<'a>(Option<&'a AtomicBool>);

impl Observer for CancelWatch<'_> {
    fn observe(&mut self, _: &StateView<'_>) -> ControlFlow<()> {
        match self.0 {
            Some(flag) if flag.load(Ordering::Relaxed) => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }
}

/// Run `k` on its own (see [`run_batch`]).
fn one(
    k: usize,
    sim: &Simulation,
    opts: &BatchOptions<'_>,
    fallback: Option<String>,
) -> Option<BatchRun> {
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    if cancelled() {
        return None;
    }
    let started = Instant::now();
    let result = sim.run(&mut CancelWatch(opts.cancel));
    let wall_time_s = started.elapsed().as_secs_f64();
    if let Ok(r) = &result
        && r.stopped_by_observer
        && cancelled()
    {
        return None;
    }
    if let Some(f) = opts.on_finished {
        f(k);
    }
    Some(BatchRun {
        index: k,
        result,
        wall_time_s,
        fallback,
    })
}

/// A batch of runs of one ensemble batch (`sims[i]` is run `first + i`),
/// or `None` for every run when it was cancelled.
fn together(first: usize, sims: &[&Simulation], opts: &BatchOptions<'_>) -> Vec<Option<BatchRun>> {
    let none = || sims.iter().map(|_| None).collect();
    if opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
        return none();
    }
    let started = Instant::now();
    let Some(results) = ensemble::run(sims, opts.cancel) else {
        return none();
    };
    let wall_time_s = started.elapsed().as_secs_f64() / sims.len() as f64;
    results
        .into_iter()
        .enumerate()
        .map(|(i, result)| {
            if let Some(f) = opts.on_finished {
                f(first + i);
            }
            Some(BatchRun {
                index: first + i,
                result,
                wall_time_s,
                fallback: None,
            })
        })
        .collect()
}

/// What a wave runs: one run alone, or consecutive runs as one ensemble
/// batch (indices into the wave).
enum Job {
    Alone(usize),
    Together(std::ops::Range<usize>),
}

/// The jobs of a wave of built simulations (`why[i]`: why run `i` does not
/// go to the ensemble, `None` when it does): consecutive runs the ensemble
/// takes and that fit together, up to its batch size, form one job.
fn jobs(sims: &[Result<Simulation, SimError>], why: &[Option<String>]) -> Vec<Job> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < sims.len() {
        let Ok(first) = &sims[i] else {
            out.push(Job::Alone(i));
            i += 1;
            continue;
        };
        if why[i].is_some() {
            out.push(Job::Alone(i));
            i += 1;
            continue;
        }
        let size = ensemble::batch_size(first);
        let mut end = i + 1;
        while end < sims.len()
            && end - i < size
            && why[end].is_none()
            && sims[end].as_ref().is_ok_and(|s| ensemble::fits(first, s))
        {
            end += 1;
        }
        out.push(Job::Together(i..end));
        i = end;
    }
    out
}

/// Why run `sim` does not go to the ensemble engine (`None` when it does).
fn fallback(sim: &Simulation, opts: &BatchOptions<'_>) -> Option<String> {
    if opts.ensemble {
        ensemble::uncovered(sim)
    } else {
        Some("the ensemble engine was turned off".into())
    }
}

/// The runs `range` of a batch: built by `make` in parallel, grouped into
/// jobs, the jobs run in parallel, each run's `finish` applied where it
/// ran; the results in run order.
fn wave<T, F, G>(
    range: std::ops::Range<usize>,
    opts: &BatchOptions<'_>,
    make: &F,
    finish: &G,
) -> Vec<Option<T>>
where
    F: Fn(usize) -> Result<Simulation, SimError> + Sync,
    G: Fn(BatchRun) -> T + Sync,
    T: Send,
{
    let start = range.start;
    let sims: Vec<Result<Simulation, SimError>> = range.into_par_iter().map(make).collect();
    let why: Vec<Option<String>> = sims
        .par_iter()
        .map(|s| s.as_ref().ok().and_then(|s| fallback(s, opts)))
        .collect();
    let jobs = jobs(&sims, &why);
    let done: Vec<Vec<Option<T>>> = jobs
        .into_par_iter()
        .with_max_len(1)
        .map(|job| match job {
            Job::Alone(i) => {
                let k = start + i;
                let run = match &sims[i] {
                    Ok(sim) => one(k, sim, opts, why[i].clone()),
                    Err(e) => Some(BatchRun {
                        index: k,
                        result: Err(e.clone()),
                        wall_time_s: 0.0,
                        fallback: None,
                    }),
                };
                vec![run.map(finish)]
            }
            Job::Together(r) => {
                let batch: Vec<&Simulation> = sims[r.clone()]
                    .iter()
                    .filter_map(|s| s.as_ref().ok())
                    .collect();
                together(start + r.start, &batch, opts)
                    .into_iter()
                    .map(|run| run.map(finish))
                    .collect()
            }
        })
        .collect();
    done.into_iter().flatten().collect()
}

/// Runs `count` simulations, run `k` built by `make(k)`, in parallel.
///
/// Returns one entry per run, in run order: `Some` for a run that finished
/// (its report, or the error that prevented it), `None` for a run skipped
/// or stopped by [`BatchOptions::cancel`]. Errors only when a thread pool of
/// the requested size cannot be built (`threads = Some(0)` among them).
pub fn run_batch<F>(
    count: usize,
    opts: &BatchOptions<'_>,
    make: F,
) -> Result<Vec<Option<BatchRun>>, SimError>
where
    F: Fn(usize) -> Result<Simulation, SimError> + Sync,
{
    let mut all = Vec::with_capacity(count);
    run_batch_streaming(
        count,
        opts,
        make,
        |run| run,
        |part| {
            all.extend(part);
            ControlFlow::Continue(())
        },
    )?;
    Ok(all)
}

/// [`run_batch`] over ready-made simulations.
pub fn run_simulations(
    sims: &[Simulation],
    opts: &BatchOptions<'_>,
) -> Result<Vec<Option<BatchRun>>, SimError> {
    run_batch(sims.len(), opts, |k| Ok(sims[k].clone()))
}

/// [`run_batch`] wave by wave ([`WAVE`] runs): `finish` turns each run's
/// [`BatchRun`] into what the caller keeps, on the thread that ran it (a
/// row to write, say), and `sink` receives each wave's results in run
/// order, on the calling thread, before the next wave starts (`None` for
/// runs skipped by a cancel); it may stop the batch. So a caller that
/// writes as it goes holds one wave at a time.
pub fn run_batch_streaming<T, F, G, S>(
    count: usize,
    opts: &BatchOptions<'_>,
    make: F,
    finish: G,
    mut sink: S,
) -> Result<(), SimError>
where
    F: Fn(usize) -> Result<Simulation, SimError> + Sync,
    G: Fn(BatchRun) -> T + Sync,
    T: Send,
    S: FnMut(Vec<Option<T>>) -> ControlFlow<()>,
{
    let pool = match opts.threads {
        None => None,
        Some(0) => {
            return Err(SimError::InvalidValue {
                field: "threads".into(),
                value: 0.0,
                reason: "a batch needs at least one thread".into(),
            });
        }
        Some(t) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| SimError::InvalidValue {
                    field: "threads".into(),
                    value: t as f64,
                    reason: format!("cannot start a pool of {t} threads: {e}"),
                })?,
        ),
    };
    let mut start = 0;
    while start < count {
        let range = start..(start + WAVE).min(count);
        start = range.end;
        let part = match &pool {
            Some(pool) => pool.install(|| wave(range, opts, &make, &finish)),
            None => wave(range, opts, &make, &finish),
        };
        if sink(part).is_break() {
            break;
        }
    }
    Ok(())
}
