#!/usr/bin/env bash
# One sitting of BENCHMARKS.md's measured tables, on this machine, one
# after the other, every raw result kept under bench/data/ and every table
# printed from those files (nothing typed in by hand):
#
#   bash bench/sitting.sh [NAME]      # NAME default: <date>-<commit>
#
# Writes bench/data/NAME-criterion.jsonl (criterion's estimates of
# crates/formctl-sim/benches/engines.rs, reduced by bench/criterion_reduce.py),
# NAME-probes.txt (the work counts the bench prints), NAME-baseline.jsonl
# (the NumPy baseline, bench/run-baseline.sh), NAME-ensemble.jsonl (the
# studies against JAX, NumPy and diffrax, bench/run-ensemble-sitting.sh),
# NAME-check-scale.jsonl (`formctl check` against N, bench/check_scale.py)
# and NAME-tables.md (every table, from those files). About 20 minutes on
# 2 cores; each part waits for a quiet machine (QUIET_LOAD, default 1.0)
# and records the load it ran under. PARTS (default "criterion baseline
# ensemble check") picks parts.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
name=${1:-$(date -u +%Y-%m-%d)-$(git rev-parse --short HEAD)}
parts=${PARTS:-criterion baseline ensemble check}
d=$root/bench/data
mkdir -p "$d"
has() { [[ " $parts " == *" $1 "* ]]; }
load() { cut -d' ' -f1 /proc/loadavg; }

cargo build --release -p formctl-cli >&2
cargo bench -p formctl-sim --bench engines --no-run >&2
PY=$(bash "$root/bench/setup-peers.sh")

if has criterion; then
  for n in 7 1000 100000; do
    [ -f "$root/target/baseline-instances/$n.bin" ] || "$PY" "$root/bench/baseline_instance.py" "$n" >&2
  done
  rm -rf "$root/target/criterion"
  l0=$(load)
  cargo bench -p formctl-sim --bench engines 2>&1 | tee "$root/target/bench-run.log" >&2
  grep '^probe' "$root/target/bench-run.log" >"$d/$name-probes.txt"
  python3 bench/criterion_reduce.py "$root/target/criterion" "$d/$name-criterion.jsonl" "$l0"
fi
has baseline && bash bench/run-baseline.sh "$d/$name-baseline.jsonl" >&2
has ensemble && CRITERION=0 CRITERION_OUT="$d/$name-criterion.jsonl" \
  bash bench/run-ensemble-sitting.sh "$d/$name-ensemble.jsonl" >&2
has check && python3 bench/check_scale.py run target/release/formctl "$name" "$d/$name-check-scale.jsonl" >&2

bash bench/tables.sh "$name" | tee "$d/$name-tables.md"
