"""Runs the unmodified NumPy/SciPy baseline once and prints its own output
line plus one JSON line with the full-precision numbers it computed.

    python3 baseline_runner.py PATH/numpy_baseline.py continuous|sampled N T [h]

The baseline is executed with runpy exactly as `python3 numpy_baseline.py ...`
would run it (same code, same timer: its own perf_counter interval `dt`
around the simulation only, imports and setup excluded); its globals are
then read back so that `dt` is not rounded to the 1 ms of its print and the
continuous run's `nfev` is known.
"""
import json
import os
import runpy
import sys

path, args = sys.argv[1], sys.argv[2:]
sys.argv = [path] + args
g = runpy.run_path(path, run_name="__main__")
import numpy as np  # noqa: E402  (already imported by the baseline)
import scipy  # noqa: E402

rho = np.hypot(g["p"][:, 0], g["p"][:, 1])
out = {
    "mode": g["mode"],
    "N": g["N"],
    "T": g["T"],
    "h": g["h"] if g["mode"] == "sampled" else None,
    "seconds": g["dt"],
    "work": int(g["work"]),
    "nfev": int(g["sol"].nfev) if g["mode"] == "continuous" else None,
    "steps": int(g["steps"]) if g["mode"] == "sampled" else int(g["sol"].t.size - 1),
    "agent_evals_per_s": g["work"] / g["dt"],
    "max_radial_err": float(np.abs(rho - g["R"]).max()),
    "finite": bool(np.isfinite(g["p"]).all()),
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
    "OPENBLAS_L2_SIZE": os.environ.get("OPENBLAS_L2_SIZE"),
}
# The instance the Rust benchmarks load (bench/baseline_instance.py) must be
# this run's own: same radii and angles as the baseline drew.
sys.path.insert(0, os.path.dirname(__file__))
from baseline_instance import draw  # noqa: E402

R, dang, _ = draw(g["N"])
out["instance_matches"] = bool(np.array_equal(R, g["R"]) and np.array_equal(dang, g["dang"]))
print("JSON " + json.dumps(out), flush=True)
