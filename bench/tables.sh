#!/usr/bin/env bash
# Every table of one sitting (bench/sitting.sh NAME), from its files under
# bench/data/ alone:   bash bench/tables.sh NAME
set -euo pipefail
cd "$(dirname "$0")/.."
d=bench/data
name=${1:?usage: bench/tables.sh NAME (a sitting under bench/data/)}
if [ -f "$d/$name-criterion.jsonl" ]; then
  echo "## engines against the NumPy baseline"
  python3 bench/report.py "$d/$name-criterion.jsonl" "$d/$name-baseline.jsonl"
fi
if [ -f "$d/$name-ensemble.jsonl" ]; then
  echo "## studies"
  python3 bench/ensemble_report.py "$d/$name-ensemble.jsonl" "$d/$name-criterion.jsonl"
fi
if [ -f "$d/$name-check-scale.jsonl" ]; then
  echo "## check at scale"
  python3 bench/check_scale.py table "$d/$name-check-scale.jsonl"
fi
