"""Writes the NumPy baseline's own problem instance for N agents, so that the
Rust benchmarks integrate exactly the system the baseline integrates.

    python3 bench/baseline_instance.py N [OUT_DIR]     (default target/baseline-instances)

The draws are the baseline's, in its order (numpy_baseline.py: default_rng(1),
R = uniform(1, 3, N), dang = sort(uniform(0, 2 pi, N)), p = uniform(-3, 3,
(N, 2))); `bench/baseline_runner.py` checks them against the baseline's own
globals after each run. File: little-endian u64 N, then N f64 radii, N f64
sorted angles, 2N f64 initial positions (x0, y0, x1, y1, ...).
"""
import math, os, struct, sys
import numpy as np


def draw(n):
    rng = np.random.default_rng(1)
    R = rng.uniform(1.0, 3.0, n)
    dang = np.sort(rng.uniform(0, 2 * math.pi, n))
    p = rng.uniform(-3, 3, (n, 2))
    return R, dang, p


def main():
    n = int(sys.argv[1])
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "target", "baseline-instances")
    os.makedirs(out, exist_ok=True)
    R, dang, p = draw(n)
    path = os.path.join(out, f"{n}.bin")
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", n))
        f.write(R.astype("<f8").tobytes())
        f.write(dang.astype("<f8").tobytes())
        f.write(p.astype("<f8").reshape(-1).tobytes())
    print(path)


if __name__ == "__main__":
    main()
