//! A team of threads for the fast engines' per-step passes over a swarm.
//!
//! A large run forks and joins about ten times per step (the sampled step's
//! chunks; the continuous right-hand side and the integrator's loops), each
//! a few hundred microseconds of work. Called from outside rayon's pool,
//! every one of them went to the pool's sleeping workers and waited for
//! them to wake: timed chunk by chunk at `N = 10^5` on two cores, the
//! second thread started a step up to 60 µs late (the whole step being
//! 270 µs of work per thread), and the two threads ran 1.6x one, not 2x.
//!
//! [`scope`] runs a body with a *team*: the calling thread (the lead, which
//! keeps the observer and everything serial) and `threads - 1` helper
//! threads for the body's duration. [`for_each`] and [`map`] hand the jobs
//! of one pass to the team; the helpers wait for the next pass spinning
//! for [`SPIN`], so that a pass that follows within it (the next step's)
//! starts on every thread at once, then park. Jobs are claimed one at a
//! time from a shared counter, and each writes only its own outputs, so
//! the results do not depend on which thread ran which job: the same bits
//! as on rayon's pool, or on one thread (the tests check it).
//!
//! Outside a team (a run inside a rayon pool, as a batch's runs are, or a
//! team of one thread) the same calls run on rayon's pool as before.

use rayon::prelude::*;
use std::any::Any;
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a helper spins for the next pass before it parks: longer than
/// the serial work between two passes of a step (a few microseconds),
/// shorter than a record's metrics (milliseconds at the sizes a team
/// serves), during which a spinning helper would only take a core from
/// the pool's workers.
pub const SPIN: Duration = Duration::from_micros(100);

/// One pass's jobs.
type Job = dyn Fn(usize) + Sync;

/// What the lead and its helpers share.
struct Shared {
    /// Bumped by the lead to publish a pass (and to stop).
    epoch: AtomicU64,
    stop: AtomicBool,
    /// The published pass: its jobs and how many. Only written while no
    /// helper is inside a pass.
    job: Mutex<Option<(&'static Job, usize)>>,
    /// The next unclaimed job of the pass.
    next: AtomicUsize,
    /// Helpers not yet done with the pass.
    pending: AtomicUsize,
    /// Whether helper `h` is parked (or about to park).
    sleeping: Vec<AtomicBool>,
    /// A helper's job's panic, resumed on the lead.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

/// The lead's handle on its helpers.
struct Team {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
    /// A pass is running (a job that starts a pass of its own on the lead
    /// runs it on the lead alone).
    busy: std::cell::Cell<bool>,
}

thread_local! {
    /// The team the current thread leads, if any.
    static CURRENT: RefCell<Option<Rc<Team>>> = const { RefCell::new(None) };
}

/// Claims and runs jobs until none is left.
fn claim(next: &AtomicUsize, jobs: usize, job: &Job) {
    loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= jobs {
            return;
        }
        job(i);
    }
}

/// Waits for an epoch other than `seen` (or the stop): spins for [`SPIN`],
/// then parks. The lead bumps the epoch before it reads `sleeping`, a
/// helper sets `sleeping` before it reads the epoch (all sequentially
/// consistent), so either the helper sees the new epoch or the lead sees it
/// asleep and unparks it: no pass is missed.
fn wait(shared: &Shared, h: usize, seen: u64) {
    let start = Instant::now();
    let mut spins = 0u32;
    while shared.epoch.load(Ordering::Acquire) == seen {
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(64) && start.elapsed() > SPIN {
            shared.sleeping[h].store(true, Ordering::SeqCst);
            while shared.epoch.load(Ordering::SeqCst) == seen {
                std::thread::park();
            }
            shared.sleeping[h].store(false, Ordering::SeqCst);
            return;
        }
        std::hint::spin_loop();
    }
}

/// A helper thread's life: every pass until the stop.
fn helper(shared: Arc<Shared>, h: usize) {
    let mut seen = 0u64;
    loop {
        wait(&shared, h, seen);
        seen = shared.epoch.load(Ordering::Acquire);
        if shared.stop.load(Ordering::Acquire) {
            return;
        }
        let pass = *shared.job.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((job, jobs)) = pass
            && let Err(p) = catch_unwind(AssertUnwindSafe(|| claim(&shared.next, jobs, job)))
        {
            *shared.panic.lock().unwrap_or_else(|e| e.into_inner()) = Some(p);
        }
        shared.pending.fetch_sub(1, Ordering::AcqRel);
    }
}

impl Team {
    fn new(threads: usize) -> Team {
        let n = threads.saturating_sub(1);
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            job: Mutex::new(None),
            next: AtomicUsize::new(0),
            pending: AtomicUsize::new(0),
            sleeping: (0..n).map(|_| AtomicBool::new(false)).collect(),
            panic: Mutex::new(None),
        });
        let helpers = (0..n)
            .map(|h| {
                let shared = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("formctl-team-{}", h + 1))
                    .spawn(move || helper(shared, h))
                    .expect("a helper thread starts")
            })
            .collect();
        Team {
            shared,
            helpers,
            busy: std::cell::Cell::new(false),
        }
    }

    /// Publishes a new epoch and wakes the helpers that sleep.
    fn publish(&self) {
        let s = &*self.shared;
        s.epoch.fetch_add(1, Ordering::SeqCst);
        for (h, t) in self.helpers.iter().enumerate() {
            if s.sleeping[h].load(Ordering::SeqCst) {
                t.thread().unpark();
            }
        }
    }

    /// Runs `job(i)` for every `i < jobs` on the lead and the helpers;
    /// returns when every job is done and no helper holds `job` any more.
    fn for_each<'a>(&self, jobs: usize, job: &'a (dyn Fn(usize) + Sync + 'a)) {
        if self.busy.replace(true) {
            (0..jobs).for_each(job);
            return;
        }
        let s = &*self.shared;
        // SAFETY: the reference is published for this pass only. Every
        // helper reads it after the epoch below and is done with it when it
        // decrements `pending`; this function does not return, nor unwind
        // (a job's panic is caught, here and in the helpers), before
        // `pending` is zero, and it takes the reference back out of `job`
        // before it returns. So no thread uses the reference once its
        // lifetime has ended.
        let job: &'static Job =
            unsafe { std::mem::transmute::<&'a (dyn Fn(usize) + Sync + 'a), &'static Job>(job) };
        *s.job.lock().unwrap_or_else(|e| e.into_inner()) = Some((job, jobs));
        s.next.store(0, Ordering::Relaxed);
        s.pending.store(self.helpers.len(), Ordering::Relaxed);
        self.publish();
        let mine = catch_unwind(AssertUnwindSafe(|| claim(&s.next, jobs, job)));
        while s.pending.load(Ordering::Acquire) != 0 {
            std::hint::spin_loop();
        }
        *s.job.lock().unwrap_or_else(|e| e.into_inner()) = None;
        self.busy.set(false);
        if let Err(p) = mine {
            resume_unwind(p);
        }
        if let Some(p) = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take() {
            resume_unwind(p);
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.publish();
        for t in self.helpers.drain(..) {
            // A helper cannot panic outside a job (those are caught).
            let _ = t.join();
        }
    }
}

/// Runs `body` leading a team of rayon's thread count, when that is more
/// than one and the caller is neither on rayon's pool nor leading a team
/// already; else runs `body` as it is (the passes then go to rayon).
pub fn scope<R>(body: impl FnOnce() -> R) -> R {
    let threads = rayon::current_num_threads();
    if rayon::current_thread_index().is_some() {
        return body();
    }
    scope_with(threads, body)
}

/// [`scope`] with a team of `threads` threads (the tests use it for teams
/// larger than the machine); one thread, or a team already led: `body` as
/// it is.
pub fn scope_with<R>(threads: usize, body: impl FnOnce() -> R) -> R {
    if threads <= 1 || leading() {
        return body();
    }
    /// Takes the team down however `body` ends.
    struct Uninstall;
    impl Drop for Uninstall {
        fn drop(&mut self) {
            CURRENT.with(|c| c.borrow_mut().take());
        }
    }
    CURRENT.with(|c| *c.borrow_mut() = Some(Rc::new(Team::new(threads))));
    let _uninstall = Uninstall;
    body()
}

/// Runs `job(i)` for every `i < jobs`: on the team the current thread
/// leads, else on rayon's pool.
pub fn for_each<'a>(jobs: usize, job: &'a (dyn Fn(usize) + Sync + 'a)) {
    match CURRENT.with(|c| c.borrow().clone()) {
        Some(team) => team.for_each(jobs, job),
        None => (0..jobs).into_par_iter().for_each(job),
    }
}

/// `items` mapped by `f`, in their order: on the team the current thread
/// leads, else on rayon's pool.
pub fn map<T: Send, R: Send>(items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    if !leading() {
        return items.into_par_iter().map(&f).collect();
    }
    let slots: Vec<Mutex<(Option<T>, Option<R>)>> = items
        .into_iter()
        .map(|t| Mutex::new((Some(t), None)))
        .collect();
    for_each(slots.len(), &|i| {
        let mut slot = slots[i].lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = slot.0.take() {
            slot.1 = Some(f(t));
        }
    });
    slots
        .into_iter()
        .map(|m| {
            let (_, r) = m.into_inner().unwrap_or_else(|e| e.into_inner());
            r.expect("every job ran")
        })
        .collect()
}

/// Whether the current thread leads a team.
pub fn leading() -> bool {
    CURRENT.with(|c| c.borrow().is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_job_runs_once_in_every_pass() {
        for threads in [2, 3, 5] {
            let counts: Vec<AtomicUsize> = (0..97).map(|_| AtomicUsize::new(0)).collect();
            scope_with(threads, || {
                assert!(leading());
                for pass in 0..200 {
                    // Passes of every size, some fewer jobs than threads.
                    let jobs = pass % counts.len();
                    for_each(jobs, &|i| {
                        counts[i].fetch_add(1, Ordering::Relaxed);
                    });
                    if pass % 50 == 0 {
                        // Long enough for the helpers to park.
                        std::thread::sleep(SPIN * 3);
                    }
                }
            });
            assert!(!leading());
            for (i, c) in counts.iter().enumerate() {
                let want = (0..200).filter(|p| i < p % 97).count();
                assert_eq!(
                    c.load(Ordering::Relaxed),
                    want,
                    "job {i}, {threads} threads"
                );
            }
        }
    }

    #[test]
    fn map_keeps_the_order_and_a_jobs_panic_reaches_the_lead() {
        scope_with(3, || {
            let out = map((0..1000u64).collect(), |x| x * x);
            assert_eq!(out, (0..1000u64).map(|x| x * x).collect::<Vec<_>>());
            let caught = catch_unwind(AssertUnwindSafe(|| {
                for_each(64, &|i| assert!(i != 40, "job 40 fails"));
            }));
            assert!(caught.is_err());
            // The team still works after the panic.
            assert_eq!(map(vec![1, 2, 3], |x| x + 1), vec![2, 3, 4]);
        });
    }
}
