"""The GIL is released while formctl works, and memory is given back."""

from __future__ import annotations

import gc
import os
import threading
import time

import formctl


def _long_run() -> formctl.Scenario:
    """The paper's continuous run over 3000 s at tight tolerances: some
    600 000 adaptive steps, about half a second of work in a release build."""
    return formctl.Scenario.preset("paper-continuous").with_values({
        "simulation.duration": 3000.0, "simulation.output_interval": 1.0,
        "simulation.rtol": 1e-12, "simulation.atol": 1e-12,
    })


def _counter_during(work) -> tuple:
    """Runs work() in this thread while another thread counts; returns how
    far it counted during the work and how long the work took."""
    count = 0
    stop = False

    def counter():
        nonlocal count
        while not stop:
            count += 1

    th = threading.Thread(target=counter)
    th.start()
    while count == 0:
        time.sleep(0.001)
    # Python hands the GIL over every switch interval (5 ms): a native call
    # that keeps it blocks the counter for its whole length.
    before = count
    t0 = time.perf_counter()
    work()
    elapsed = time.perf_counter() - t0
    during = count - before
    stop = True
    th.join()
    return during, elapsed


def test_run_releases_the_gil():
    sc = _long_run()
    # The counter's own pace, with the main thread asleep (GIL free).
    pace, slept = _counter_during(lambda: time.sleep(0.2))
    rate = pace / slept
    during, elapsed = _counter_during(lambda: formctl.run(sc))
    assert elapsed > 0.1, f"the run took only {elapsed:.3f} s: not long enough to tell"
    # Holding the GIL for the run would let the counter advance only in the
    # few switch intervals before the call: far below a tenth of its pace.
    assert during > 0.1 * rate * elapsed, (during, rate, elapsed)


def test_sweep_releases_the_gil():
    sc = formctl.Scenario.preset("paper-sampled")
    pace, slept = _counter_during(lambda: time.sleep(0.2))
    rate = pace / slept
    # The sweep's length depends on the machine (400 seeds took 0.046 s on
    # CI's): double the seeds until it lasts long enough to tell.
    seeds = 400
    while True:
        during, elapsed = _counter_during(
            lambda: formctl.sweep(sc, seeds=range(seeds), threads=1, as_pandas=False))
        if elapsed > 0.2 or seeds >= 400 * 64:
            break
        seeds *= 2
    assert elapsed > 0.1, f"{seeds} seeds took only {elapsed:.3f} s: not long enough to tell"
    assert during > 0.1 * rate * elapsed, (during, rate, elapsed, seeds)


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_a_thousand_runs_do_not_grow_rss():
    sc = formctl.Scenario.preset("paper-sampled")
    # Each result holds about 190 kB of arrays (601 records of 7 agents and
    # 7 edges) and its recording: a leak of the results would add some
    # 300 MB.
    def one():
        res = formctl.run(sc)
        arrays = (res.t, res.positions, res.target, res.alphahat, res.radial_error,
                  res.spacing_error, res.min_pair_distance, res.edges)
        assert sum(a.nbytes for a in arrays) > 150_000
        assert res.metrics["diverged"] is False
        return res

    for _ in range(50):
        one()
    gc.collect()
    start = _rss_bytes()
    for _ in range(1000):
        one()
    gc.collect()
    grown = _rss_bytes() - start
    assert grown < 20 * 2**20, f"RSS grew by {grown / 2**20:.1f} MiB over 1000 runs"
