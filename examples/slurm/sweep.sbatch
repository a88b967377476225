#!/usr/bin/env bash
# One shard of a formctl sweep per task of a Slurm job array.
#
#   sbatch examples/slurm/sweep.sbatch BASE.toml OUT_DIR [formctl sweep arguments...]
#
# Task K of the array runs `formctl sweep ... --shard K/N` with N the array's
# size, writing OUT_DIR/runs.K-of-N.csv; OUT_DIR must be on a filesystem
# every node sees (the usual shared home or scratch). Merge afterwards with
# `formctl sweep merge OUT_DIR`, as a job that depends on the array:
# examples/slurm/submit.sh submits both, the merge with
# --dependency=afterok:ARRAY so that it runs only when every shard succeeded.
#
# The array must be 0..N-1 (sbatch --array=0-7 overrides the line below);
# a throttle such as --array=0-99%10 is fine. FORMCTL names the binary
# (default: formctl on PATH); each task uses its CPUs as threads.
#SBATCH --job-name=formctl-sweep
#SBATCH --array=0-99
#SBATCH --cpus-per-task=1
#SBATCH --output=formctl-sweep-%A_%a.out
set -euo pipefail
if [ "$#" -lt 2 ]; then
    echo "usage: sbatch sweep.sbatch BASE.toml OUT_DIR [formctl sweep arguments...]" >&2
    exit 2
fi
: "${SLURM_ARRAY_TASK_ID:?run this as a Slurm job array (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?run this as a Slurm job array (sbatch --array=0-N)}"
if [ "${SLURM_ARRAY_TASK_MIN:-0}" -ne 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-0}" -ne $((SLURM_ARRAY_TASK_COUNT - 1)) ]; then
    echo "sweep.sbatch: the array must be 0-$((SLURM_ARRAY_TASK_COUNT - 1)) (contiguous, from 0), got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}" >&2
    exit 2
fi
base=$1
out=$2
shift 2
exec "${FORMCTL:-formctl}" sweep "$base" --out "$out" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet "$@"
