"""Reduces criterion's results to one small committed table per sitting.

    python3 bench/criterion_reduce.py target/criterion OUT.jsonl [LOAD_BEFORE]

criterion keeps its estimates under target/criterion/<id>/new/, which is
not committed and is overwritten by the next run. This writes what
BENCHMARKS.md uses of them to OUT.jsonl, one JSON object a line:

- first a `machine` line: the CPU, the cores, the commit (and whether the
  tree had uncommitted changes), rustc's version, the date, the load
  averages before (LOAD_BEFORE, when given) and now;
- then one `criterion` line per benchmark: its id (`group/function[/value]`,
  criterion's own), the median and its 95% bootstrap interval in seconds,
  the mean, and the throughput's element count when the benchmark set one
  (agent evaluations or runs per iteration).

bench/report.py and bench/ensemble_report.py make BENCHMARKS.md's tables
from such a file, never from target/criterion.
"""
import json
import os
import sys
from datetime import datetime, timezone

from criterion_table import cpu_model, output


def estimates(root):
    """Every benchmark under root with a finished `new` estimate."""
    for dirpath, _, files in os.walk(root):
        if os.path.basename(dirpath) != "new" or "estimates.json" not in files:
            continue
        with open(os.path.join(dirpath, "benchmark.json")) as f:
            meta = json.load(f)
        with open(os.path.join(dirpath, "estimates.json")) as f:
            est = json.load(f)
        med = est["median"]
        yield {
            "case": "criterion",
            "id": meta["full_id"],
            "median_s": med["point_estimate"] * 1e-9,
            "lo_s": med["confidence_interval"]["lower_bound"] * 1e-9,
            "hi_s": med["confidence_interval"]["upper_bound"] * 1e-9,
            "mean_s": est["mean"]["point_estimate"] * 1e-9,
            "elements": (meta.get("throughput") or {}).get("Elements"),
        }


def main():
    if len(sys.argv) < 3:
        sys.exit("usage: criterion_reduce.py target/criterion OUT.jsonl [LOAD_BEFORE]")
    root, out = sys.argv[1], sys.argv[2]
    if not os.path.isdir(root):
        sys.exit(f"criterion_reduce: no directory {root} (run cargo bench first)")
    rows = sorted(estimates(root), key=lambda r: r["id"])
    if not rows:
        sys.exit(f"criterion_reduce: no estimates under {root}")
    # The sitting's own outputs (bench/data/) do not count as changes.
    dirty = output("git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":!bench/data")
    machine = {
        "case": "machine",
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "commit": output("git", "rev-parse", "--short", "HEAD"),
        "dirty": bool(dirty),
        "rustc": output("rustc", "--version"),
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "load_before": float(sys.argv[3]) if len(sys.argv) > 3 else None,
        "load_after": os.getloadavg()[0],
    }
    with open(out, "w") as f:
        for r in [machine] + rows:
            f.write(json.dumps(r) + "\n")
    print(f"criterion_reduce: {len(rows)} estimates -> {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
