"""Tables for BENCHMARKS.md from criterion's results and the baseline's.

    python3 bench/report.py [target/criterion] [bench/baseline-results.jsonl]

formctl: criterion's median (95% CI) of one full run, from
target/criterion/<group>/<bench>/new/estimates.json; agent evaluations per
run from the throughput recorded with it. Baseline: median over its runs of
its own timer (bench/run-baseline.sh), on the same instance (the JSON line
says `instance_matches`). Ratio = baseline median / formctl median (> 1:
formctl is faster). Nothing here is typed in by hand: every number is read
from those files.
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
    if not os.path.isfile(os.path.join(d, "estimates.json")):
        return None
    est = json.load(open(os.path.join(d, "estimates.json")))
    meta = json.load(open(os.path.join(d, "benchmark.json")))
    ns = lambda k: (est[k]["point_estimate"] * 1e-9, est[k]["confidence_interval"]["lower_bound"] * 1e-9,
                    est[k]["confidence_interval"]["upper_bound"] * 1e-9)
    thr = meta.get("throughput") or {}
    return ns("median"), thr.get("Elements")


base = {}
if os.path.exists(base_path):
    for line in open(base_path):
        if line.startswith("JSON "):
            r = json.loads(line[5:])
            base.setdefault((r["mode"], r["N"]), []).append(r)

print("| paper scenario | formctl median [95% CI] | agent-evals/s |")
print("|---|---|---|")
for bench in ("continuous-fast", "continuous-reference", "sampled-fast", "sampled-reference"):
    r = load("paper", bench)
    if r:
        (m, lo, hi), ev = r
        print(f"| paper/{bench} | {fmt_t(m)} [{fmt_t(lo)}, {fmt_t(hi)}] | {ev / m:.3g} |")
print()

print("| case | N | formctl median [95% CI] | formctl agent-evals/s | NumPy median (runs) | NumPy agent-evals/s | speed-up NumPy / formctl |")
print("|---|---|---|---|---|---|---|")
for mode in ("continuous", "sampled"):
    for suffix in ("", "-1t"):
        group = f"baseline-{mode}{suffix}"
        gdir = os.path.join(crit, group)
        if not os.path.isdir(gdir):
            continue
        for n in sorted(int(x) for x in os.listdir(gdir) if x.isdigit()):
            r = load(group, str(n))
            if not r:
                continue
            (m, lo, hi), ev = r
            rs = base.get((mode, n), [])
            if rs:
                bm = statistics.median(x["seconds"] for x in rs)
                same = all(x.get("instance_matches") for x in rs)
                b = f"{fmt_t(bm)} ({len(rs)}{'' if same else ', INSTANCE DIFFERS'})"
                beps = f"{rs[0]['work'] / bm:.3g}"
                ratio = f"**{bm / m:.1f}x**"
            else:
                b = beps = ratio = "-"
            threads = "1 thread" if suffix else "all cores"
            print(f"| {mode}, {threads} | {n} | {fmt_t(m)} [{fmt_t(lo)}, {fmt_t(hi)}] | {ev / m:.3g} | {b} | {beps} | {ratio} |")
print()

print("| batch | median wall [95% CI] | runs/s |")
print("|---|---|---|")
for bench in ("sampled-10000", "continuous-1000"):
    r = load("montecarlo", bench)
    if r:
        (m, lo, hi), runs = r
        print(f"| montecarlo/{bench} | {fmt_t(m)} [{fmt_t(lo)}, {fmt_t(hi)}] | {runs / m:.3g} |")
print()

gdir = os.path.join(crit, "roofline")
if os.path.isdir(gdir):
    print("| roofline kernel | agents | median | agent-updates/s |")
    print("|---|---|---|---|")
    for level in sorted(os.listdir(gdir)):
        ldir = os.path.join(gdir, level)
        if not os.path.isdir(ldir) or level == "report":
            continue
        for n in sorted(int(x) for x in os.listdir(ldir) if x.isdigit()):
            r = load(os.path.join("roofline", level), str(n))
            if r:
                (m, _, _), ev = r
                print(f"| {level} | {n} | {fmt_t(m)} | {ev / m:.3g} |")
