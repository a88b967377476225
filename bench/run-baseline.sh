#!/usr/bin/env bash
# Runs the NumPy/SciPy baseline for exactly the cases that
# crates/formctl-sim/benches/engines.rs benchmarks (same N, T, h), REPEATS
# fresh processes each, and prints the median and minimum of the baseline's
# own timing. See BENCHMARKS.md.
#
#   bash bench/run-baseline.sh [OUT.jsonl]
#
# Environment: BASELINE (default /work/shared/baselines/numpy_baseline.py),
# REPEATS (default 5; 3 for the runs that take seconds).
# OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are unset for the baseline's command
# only (they may be set on these machines and slow NumPy down).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
BASELINE=${BASELINE:-/work/shared/baselines/numpy_baseline.py}
REPEATS=${REPEATS:-5}
out=${1:-$here/baseline-results.jsonl}

python3 -c 'import numpy, scipy' 2>/dev/null || pip install numpy scipy

echo "OPENBLAS_CORETYPE in this shell: ${OPENBLAS_CORETYPE-<unset>}; OPENBLAS_L2_SIZE: ${OPENBLAS_L2_SIZE-<unset>} (both unset for the baseline's command)"
: >"$out"
run() { # repeats mode N T [h]
  local reps=$1
  shift
  for _ in $(seq "$reps"); do
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python3 "$here/baseline_runner.py" "$BASELINE" "$@" |
      tee -a "$out" | grep -v '^JSON '
  done
}

# The cases of crates/formctl-sim/benches/engines.rs (baseline-*), issue 13's
# targets. Continuous, RK45 rtol 1e-6 atol 1e-9 (fixed in the baseline).
run "$REPEATS" continuous 7 60
run 3 continuous 1000 60
run 3 continuous 100000 10
# Sampled, h = 0.1.
run "$REPEATS" sampled 7 60 0.1
run "$REPEATS" sampled 1000 60 0.1
run 3 sampled 100000 10 0.1

python3 - "$out" <<'PY'
import json, statistics, sys
rows = [json.loads(l[5:]) for l in open(sys.argv[1]) if l.startswith("JSON ")]
cases = {}
for r in rows:
    cases.setdefault((r["mode"], r["N"], r["T"], r["h"]), []).append(r)
print(f"{'mode':<11} {'N':>6} {'T':>5} {'h':>5} {'runs':>4} {'median s':>10} {'min s':>10} {'work':>10} {'evals/s (median)':>17} {'max_radial_err':>14}")
for (mode, n, t, h), rs in cases.items():
    s = [r["seconds"] for r in rs]
    med = statistics.median(s)
    print(f"{mode:<11} {n:>6} {t:>5g} {h if h is not None else '-':>5} {len(rs):>4} {med:>10.4g} {min(s):>10.4g} "
          f"{rs[0]['work']:>10} {rs[0]['work'] / med:>17.3e} {rs[0]['max_radial_err']:>14.2e}")
PY
