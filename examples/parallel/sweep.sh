#!/usr/bin/env bash
# A formctl sweep split into shards run by GNU parallel (Debian: `parallel`),
# on this machine or over ssh hosts, then merged.
#
#   examples/parallel/sweep.sh BASE.toml OUT_DIR SHARDS [formctl sweep arguments...]
#
#   examples/parallel/sweep.sh scenarios/paper-sampled.toml sweeps/h 8 \
#       --vary simulation.period=0.02:0.2:10 --seeds 0..200
#
# Shard K of N runs the runs with run % N == K (`formctl sweep --shard K/N`)
# and writes OUT_DIR/runs.K-of-N.csv and OUT_DIR/sweep.K-of-N.toml;
# `formctl sweep merge OUT_DIR` then checks that all N are there, complete
# and of one sweep, and writes runs.csv, summary.md and the figures: the
# same bytes as the unsharded sweep (runs.csv's wall_time_s excepted).
#
# Environment:
#   FORMCTL        the formctl binary (default: formctl on PATH)
#   JOBS           shards run at once (default: one per core, GNU parallel's 100%)
#   THREADS        threads per shard (default 1: parallel runs the shards side by side)
#   SSHLOGIN       GNU parallel --sshlogin list, e.g. "4/node1,4/node2,:" to
#                  run shards on other hosts over ssh. OUT_DIR and BASE.toml
#                  must then be on a filesystem every host sees at the same
#                  path (NFS), and FORMCTL must exist on every host.
#
# Exit status: 0 when every shard ran and the merge succeeded; otherwise
# that of the first failure (GNU parallel stops the others: --halt).
set -euo pipefail
if [ "$#" -lt 3 ]; then
    sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
base=$1
out=$2
shards=$3
shift 3
formctl=${FORMCTL:-formctl}
case "$shards" in
    '' | *[!0-9]* | 0) echo "sweep.sh: SHARDS must be a whole number >= 1, got '$shards'" >&2; exit 2 ;;
esac
opts=(--halt now,fail=1 --jobs "${JOBS:-100%}" --line-buffer --quote)
if [ -n "${SSHLOGIN:-}" ]; then
    # Run in the same directory remotely; paths are taken as they are here.
    opts+=(--sshlogin "$SSHLOGIN" --workdir .)
fi
seq 0 $((shards - 1)) | parallel "${opts[@]}" \
    "$formctl" sweep "$base" --out "$out" --shard "{}/$shards" \
    --threads "${THREADS:-1}" --quiet "$@"
merge=()
for a in "$@"; do
    [ "$a" = --no-plots ] && merge+=(--no-plots)
done
"$formctl" sweep merge "$out" "${merge[@]}"
