"""Runs the unmodified batched baseline (`batched_baseline.py`: every run
of a Monte Carlo study at once, in NumPy, JAX with jit + vmap, or diffrax)
once and prints its own output line plus one JSON line with the numbers at
full precision.

    python3 batched_runner.py PATH/batched_baseline.py numpy|jax|diffrax RUNS [T] [h]

The baseline is executed with runpy exactly as `python3 batched_baseline.py
...` would run it: its own timer (`dt`, a perf_counter interval around the
batch only; for JAX and diffrax the second call, after the first has
compiled) is read back from its globals, so that it is not rounded to the
1 ms of its print. The first call's compile-and-run time goes to stderr
(the baseline prints it) and is not part of `seconds`.
"""
import json
import os
import runpy
import sys

path, args = sys.argv[1], sys.argv[2:]
sys.argv = [path] + args
g = runpy.run_path(path, run_name="__main__")
import numpy as np  # noqa: E402  (already imported by the baseline)

versions = {"numpy": np.__version__}
for mod in ("jax", "diffrax"):
    if mod in sys.modules:
        versions[mod] = sys.modules[mod].__version__
out = {
    "backend": g["backend"],
    "runs": g["B"],
    "T": g["T"],
    "h": g["h"],
    "seconds": g["dt"],
    "runs_per_s": g["B"] / g["dt"],
    "converged": float(g["conv"].mean()),
    "median_minpair": float(np.median(g["minpair"])),
    "versions": versions,
    "XLA_FLAGS": os.environ.get("XLA_FLAGS"),
}
print("JSON " + json.dumps(out), flush=True)
