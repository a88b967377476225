"""Tables for BENCHMARKS.md from criterion's results and the baseline's.

    python3 bench/report.py [target/criterion] [bench/baseline-results.jsonl]

formctl: criterion's median and mean (95% CI) of one full run, from
target/criterion/<group>/<N>/new/estimates.json; agent evaluations per run
from the throughput recorded with it. Baseline: median over its runs of its
own timer (bench/run-baseline.sh). Ratio = baseline median / formctl median
(> 1: formctl is faster).
"""
import json
import os
import statistics
import sys

crit = sys.argv[1] if len(sys.argv) > 1 else "target/criterion"
base_path = sys.argv[2] if len(sys.argv) > 2 else "bench/baseline-results.jsonl"


def fmt_t(s):
    if s >= 1:
        return f"{s:.3f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} µs"


def load(group, bench):
    d = os.path.join(crit, group, bench, "new")
    est = json.load(open(os.path.join(d, "estimates.json")))
    meta = json.load(open(os.path.join(d, "benchmark.json")))
    ns = lambda k: (est[k]["point_estimate"] * 1e-9, est[k]["confidence_interval"]["lower_bound"] * 1e-9,
                    est[k]["confidence_interval"]["upper_bound"] * 1e-9)
    return ns("median"), ns("mean"), meta["throughput"]["Elements"]


base = {}
if os.path.exists(base_path):
    for line in open(base_path):
        if line.startswith("JSON "):
            r = json.loads(line[5:])
            base.setdefault((r["mode"], r["N"]), []).append(r)

print("| benchmark | formctl median [95% CI] | formctl mean [95% CI] | formctl agent-evals/s |")
print("|---|---|---|---|")
for bench in ("continuous", "sampled"):
    (m, ml, mu), (a, al, au), ev = load("paper", bench)
    print(f"| paper/{bench} | {fmt_t(m)} [{fmt_t(ml)}, {fmt_t(mu)}] | {fmt_t(a)} [{fmt_t(al)}, {fmt_t(au)}] | {ev / m:.3g} |")
print()
for mode in ("continuous", "sampled"):
    group = f"baseline-{mode}"
    if not os.path.isdir(os.path.join(crit, group)):
        continue
    ns = sorted(int(n) for n in os.listdir(os.path.join(crit, group)) if n.isdigit())
    print(f"| {group} N | formctl median [95% CI] | formctl mean [95% CI] | NumPy median (runs) | speed-up NumPy/formctl | formctl agent-evals/s | NumPy agent-evals/s | formctl / NumPy agent-evals per run |")
    print("|---|---|---|---|---|---|---|---|")
    for n in ns:
        (m, ml, mu), (a, al, au), ev = load(group, str(n))
        rs = base.get((mode, n), [])
        if rs:
            bm = statistics.median(r["seconds"] for r in rs)
            bw = rs[0]["work"]
            b = f"{fmt_t(bm)} ({len(rs)})"
            ratio = f"{bm / m:.2f}"
            beps = f"{bw / bm:.3g}"
            work = f"{ev} / {bw}"
        else:
            b = ratio = beps = work = "-"
        print(f"| {n} | {fmt_t(m)} [{fmt_t(ml)}, {fmt_t(mu)}] | {fmt_t(a)} [{fmt_t(al)}, {fmt_t(au)}] | {b} | {ratio} | {ev / m:.3g} | {beps} | {work} |")
    print()
