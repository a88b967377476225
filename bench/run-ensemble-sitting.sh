#!/usr/bin/env bash
# One sitting of the study benchmarks (BENCHMARKS.md, "Studies"): every
# number of its tables, formctl and the peers on this machine one after the
# other, each case REPEATS times, interleaved. Writes one JSON line per
# measurement to OUT (default target/ensemble-sitting.jsonl) and prints
# the tables (bench/ensemble_report.py).
#
#   bash bench/run-ensemble-sitting.sh [OUT]
#
# Environment: REPEATS (default 3), MILLION=0 skips the million-run study,
# CRITERION=0 skips the kernel benchmarks (their estimates are reduced to
# CRITERION_OUT, default OUT with -criterion before .jsonl, by
# bench/criterion_reduce.py; CRITERION=0 with CRITERION_OUT set reads an
# existing one, e.g. bench/sitting.sh's), QUIET_LOAD (default 1.0): the
# sitting waits (up to WAIT_S, default 1800 s) until the 1-minute load
# average is below it, since the machine is shared; the load is recorded
# before and after every measurement.
#
# The peers are the batched baseline (bench/batched_baseline.py, a copy of
# ../shared/baselines/batched_baseline.py) in NumPy, JAX (jit + vmap,
# float64) and diffrax (Dormand-Prince 5(4) vmapped, rtol 1e-9, atol
# 1e-12), installed from PyPI into target/peers-venv (bench/setup-peers.sh).
# Each peer's time is its own timer around the batch (JAX and diffrax: the
# second call, after compiling); formctl's is the wall time of the whole
# command (plan, runs, runs.csv and summary.md), as a user waits for it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
out=${1:-$root/target/ensemble-sitting.jsonl}
crit_out=${CRITERION_OUT:-${out%.jsonl}-criterion.jsonl}
REPEATS=${REPEATS:-3}
QUIET_LOAD=${QUIET_LOAD:-1.0}
WAIT_S=${WAIT_S:-1800}
mkdir -p "$(dirname "$out")"
: >"$out"

load() { cut -d' ' -f1 /proc/loadavg; }
wait_quiet() {
  local waited=0
  while awk -v l="$(load)" -v q="$QUIET_LOAD" 'BEGIN { exit !(l >= q) }'; do
    if [ "$waited" -ge "$WAIT_S" ]; then
      echo "load still $(load) after ${WAIT_S} s: measuring anyway (recorded)" >&2
      return
    fi
    sleep 10
    waited=$((waited + 10))
  done
}
note() { # name json-object-body
  echo "{\"case\": \"$1\", $2, \"load_before\": $3, \"load_after\": $(load)}" >>"$out"
}

cargo build --release -p formctl-cli >&2
bin=$root/target/release/formctl
PY=$(bash "$root/bench/setup-peers.sh")
peer=$root/bench/batched_baseline.py
if [ -f /work/shared/baselines/batched_baseline.py ] &&
  ! cmp -s /work/shared/baselines/batched_baseline.py "$peer"; then
  echo "bench/batched_baseline.py differs from ../shared/baselines/batched_baseline.py" >&2
  exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "{\"case\": \"machine\", \"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)\", \"cores\": $(nproc), \"date\": \"$(date -Iseconds)\", \"commit\": \"$(git rev-parse --short HEAD)\", \"load\": $(load)}" >>"$out"

# formctl sweep: wall time of the whole command, and its own batch time.
sweep() { # name scenario seeds extra...
  local name=$1 file=$2 seeds=$3
  shift 3
  wait_quiet
  local l0
  l0=$(load)
  rm -rf "$tmp/sw"
  local t0 t1
  t0=$(date +%s.%N)
  "$bin" sweep "$file" --seeds "$seeds" --no-plots --out "$tmp/sw" --quiet "$@"
  t1=$(date +%s.%N)
  note "$name" "\"seconds\": $(python3 -c "print($t1 - $t0)"), \"runs\": $(($(wc -l <"$tmp/sw/runs.csv") - 1))" "$l0"
}
# A peer: its own JSON line, the load around it.
peer_run() { # name backend runs
  wait_quiet
  local l0 j
  l0=$(load)
  j=$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$PY" "$root/bench/batched_runner.py" "$peer" "$2" "$3" 2>"$tmp/peer.err" | grep '^JSON ' | cut -c6-)
  note "$1" "\"peer\": $j" "$l0"
}

for _ in $(seq "$REPEATS"); do
  sweep formctl-sampled-10000 scenarios/paper-sampled.toml 0..10000
  sweep formctl-sampled-10000-alone scenarios/paper-sampled.toml 0..10000 --no-ensemble
  peer_run jax-sampled-10000 jax 10000
  sweep formctl-continuous-1000 scenarios/paper-continuous.toml 0..1000
  # The sweep's own work: the same 10 000 runs, each 0.1 s long.
  sweep formctl-sampled-10000-short scenarios/paper-sampled.toml 0..10000 --set simulation.duration=0.1
  sweep formctl-continuous-1000-alone scenarios/paper-continuous.toml 0..1000 --no-ensemble
done
# The slow peers, fewer times.
peer_run numpy-sampled-10000 numpy 10000
peer_run diffrax-continuous-1000 diffrax 1000
peer_run diffrax-continuous-1000 diffrax 1000

if [ "${MILLION:-1}" != 0 ]; then
  wait_quiet
  l0=$(load)
  rm -rf "$tmp/sw"
  /usr/bin/time -v "$bin" sweep scenarios/paper-sampled.toml --seeds 0..1000000 --no-plots \
    --out "$tmp/sw" --quiet 2>"$tmp/time.txt"
  secs=$(awk -F': ' '/Elapsed/ { n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s }' "$tmp/time.txt")
  rss=$(awk -F': ' '/Maximum resident/ { print $2 }' "$tmp/time.txt")
  note formctl-sampled-1000000 "\"seconds\": $secs, \"max_rss_kb\": $rss, \"runs\": $(($(wc -l <"$tmp/sw/runs.csv") - 1))" "$l0"
fi

if [ "${CRITERION:-1}" != 0 ]; then
  # The engines bench builds the NumPy baseline's instances before any
  # filter applies: write the missing ones (NumPy's own draws).
  for n in 7 1000 100000; do
    [ -f "$root/target/baseline-instances/$n.bin" ] || "$PY" "$root/bench/baseline_instance.py" "$n" >&2
  done
  wait_quiet
  l0=$(load)
  cargo bench -p formctl-sim --bench engines -- 'ensemble/|roofline/(portable|avx2|avx512)/4096' 2>&1 |
    tee "$tmp/criterion.log" >&2
  python3 "$root/bench/criterion_reduce.py" "$root/target/criterion" "$crit_out" "$l0"
fi

if [ -f "$crit_out" ]; then
  python3 "$root/bench/ensemble_report.py" "$out" "$crit_out"
else
  python3 "$root/bench/ensemble_report.py" "$out"
fi
