#!/usr/bin/env bash
# Merges the shards of a formctl sweep (see sweep.sbatch):
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID examples/slurm/merge.sbatch OUT_DIR [--no-plots]
#
# `formctl sweep merge` refuses (exit 1) when a shard is missing, incomplete
# or of another sweep, and otherwise writes runs.csv, summary.md and the
# figures, the same bytes as the unsharded sweep.
#SBATCH --job-name=formctl-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=formctl-merge-%j.out
set -euo pipefail
exec "${FORMCTL:-formctl}" sweep merge "$@"
