//! Batches of independent runs: many simulations of one problem shape
//! (different seeds, initial states, gains, periods, targets), in parallel,
//! with results that do not depend on the thread count or on the order in
//! which runs finish.
//!
//! Run `k` is built by the caller's `make(k)` and run on its own; nothing is
//! shared between runs, and the results are returned in run order. So the
//! same `make` gives the same reports bit for bit whatever the thread count
//! (each run is itself deterministic, and the engines' own parallelism is
//! too; see `engine`). Only `wall_time_s` measures the machine.

use crate::engine::{Observer, RunReport, Simulation, StateView};
use crate::error::SimError;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How a batch runs.
#[derive(Default, Clone, Copy)]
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
}

impl std::fmt::Debug for BatchOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchOptions")
            .field("threads", &self.threads)
            .field("cancel", &self.cancel.map(|c| c.load(Ordering::Relaxed)))
            .field("on_finished", &self.on_finished.is_some())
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
    /// Wall-clock time of this run alone (s): building and running it.
    pub wall_time_s: f64,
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

fn one<F>(k: usize, opts: &BatchOptions<'_>, run: &F) -> Option<BatchRun>
where
    F: Fn(usize, &mut dyn Observer) -> Result<RunReport, SimError> + Sync,
{
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    if cancelled() {
        return None;
    }
    let started = Instant::now();
    let result = run(k, &mut CancelWatch(opts.cancel));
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
    })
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
    run_each(count, opts, |k, obs| make(k)?.run(obs))
}

/// [`run_batch`] over ready-made simulations.
pub fn run_simulations(
    sims: &[Simulation],
    opts: &BatchOptions<'_>,
) -> Result<Vec<Option<BatchRun>>, SimError> {
    run_each(sims.len(), opts, |k, obs| sims[k].run(obs))
}

fn run_each<F>(
    count: usize,
    opts: &BatchOptions<'_>,
    run: F,
) -> Result<Vec<Option<BatchRun>>, SimError>
where
    F: Fn(usize, &mut dyn Observer) -> Result<RunReport, SimError> + Sync,
{
    let work = || {
        (0..count)
            .into_par_iter()
            .map(|k| one(k, opts, &run))
            .collect::<Vec<_>>()
    };
    match opts.threads {
        None => Ok(work()),
        Some(t) => {
            if t == 0 {
                return Err(SimError::InvalidValue {
                    field: "threads".into(),
                    value: 0.0,
                    reason: "a batch needs at least one thread".into(),
                });
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| SimError::InvalidValue {
                    field: "threads".into(),
                    value: t as f64,
                    reason: format!("cannot start a pool of {t} threads: {e}"),
                })?;
            Ok(pool.install(work))
        }
    }
}
