//! Batches of runs: the same reports whatever the thread count, in run
//! order, and a cancelled batch leaves the runs it skipped empty.

use formctl_sim::batch::{BatchOptions, run_batch};
use formctl_sim::paper;
use formctl_sim::{Mode, RunReport};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn reports(threads: usize) -> Vec<RunReport> {
    let opts = BatchOptions {
        threads: Some(threads),
        ..Default::default()
    };
    run_batch(12, &opts, |k| {
        Ok(paper::simulation_from(
            Mode::Sampled { period: 0.1 },
            paper::initial(k as u64),
        ))
    })
    .unwrap()
    .into_iter()
    .enumerate()
    .map(|(k, run)| {
        let run = run.expect("not cancelled");
        assert_eq!(run.index, k);
        run.result.unwrap()
    })
    .collect()
}

#[test]
fn batch_reports_do_not_depend_on_the_thread_count() {
    let one = reports(1);
    // Each run equals the same simulation run on its own (the batch runs
    // them on the ensemble engine, one per SIMD lane, alone it is the fast
    // engine: the same report but for the engine's name).
    for (k, r) in one.iter().enumerate() {
        let mut alone =
            paper::simulation_from(Mode::Sampled { period: 0.1 }, paper::initial(k as u64))
                .run(&mut formctl_sim::engine::NoObserver)
                .unwrap();
        assert_eq!((r.engine, alone.engine), ("ensemble", "fast"));
        alone.engine = r.engine;
        assert_eq!(*r, alone, "run {k}");
    }
    // Different seeds give different runs (the check above is not vacuous).
    assert_ne!(one[0].metrics, one[1].metrics);
    for t in [2, 4] {
        assert_eq!(reports(t), one, "{t} threads");
    }
}

#[test]
fn a_cancelled_batch_skips_what_had_not_finished() {
    let cancel = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let on_finished = |_: usize| {
        if done.fetch_add(1, Ordering::SeqCst) + 1 >= 3 {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let opts = BatchOptions {
        threads: Some(1),
        cancel: Some(&cancel),
        on_finished: Some(&on_finished),
        // One run at a time (an ensemble batch finishes its runs together).
        ensemble: false,
    };
    let runs = run_batch(10, &opts, |k| {
        Ok(paper::simulation_from(
            Mode::Sampled { period: 0.1 },
            paper::initial(k as u64),
        ))
    })
    .unwrap();
    let finished = runs.iter().filter(|r| r.is_some()).count();
    assert_eq!(finished, 3, "one thread stops after the third run");
    assert!(runs[..3].iter().all(Option::is_some));
    assert!(runs[3..].iter().all(Option::is_none));
}

#[test]
fn a_batch_of_zero_threads_is_refused() {
    let opts = BatchOptions {
        threads: Some(0),
        ..Default::default()
    };
    let err = run_batch(1, &opts, |_| {
        Ok(paper::simulation(Mode::Sampled { period: 0.1 }))
    })
    .unwrap_err();
    assert!(err.to_string().contains("threads"), "{err}");
}
