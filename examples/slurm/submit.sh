#!/usr/bin/env bash
# Submits a sharded formctl sweep to Slurm: the job array of sweep.sbatch
# and, depending on it (afterok), the merge of merge.sbatch. Prints the two
# job ids ("ARRAY_ID MERGE_ID").
#
#   examples/slurm/submit.sh BASE.toml OUT_DIR [formctl sweep arguments...]
#
#   SHARDS=100 examples/slurm/submit.sh scenarios/paper-sampled.toml "$PWD/sweeps/mc" --seeds 0..100000
#
# Environment: SHARDS (array size, default 100), SBATCH_ARGS (more sbatch
# options for both jobs, e.g. "--partition=short --time=00:30:00"), FORMCTL
# (the binary on the nodes; exported to the jobs). The jobs write their
# logs (formctl-sweep-ARRAY_TASK.out, formctl-merge-ID.out) in the
# directory you submit from.
set -euo pipefail
if [ "$#" -lt 2 ]; then
    sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
base=$1
out=$2
shift 2
shards=${SHARDS:-100}
read -r -a extra <<< "${SBATCH_ARGS:-}"
export FORMCTL=${FORMCTL:-formctl}
merge=()
for a in "$@"; do
    [ "$a" = --no-plots ] && merge+=(--no-plots)
done
array=$(sbatch --parsable --export=ALL "${extra[@]}" --array="0-$((shards - 1))" \
    "$here/sweep.sbatch" "$base" "$out" "$@")
array=${array%%;*}
merge_id=$(sbatch --parsable --export=ALL "${extra[@]}" --dependency="afterok:$array" \
    "$here/merge.sbatch" "$out" "${merge[@]}")
echo "$array ${merge_id%%;*}"
