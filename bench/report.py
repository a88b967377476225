"""Tables for BENCHMARKS.md from one sitting's criterion table and the baseline's.

    python3 bench/report.py bench/data/NAME-criterion.jsonl [bench/baseline-results.jsonl]

formctl: criterion's median (95% CI) of one full run, from the sitting's
reduced table (bench/criterion_reduce.py wrote it from target/criterion);
agent evaluations per run from the throughput recorded with it. Baseline:
median over its runs of its own timer (bench/run-baseline.sh), on the same
instance (the JSON line says `instance_matches`). Ratio = baseline median /
formctl median (> 1: formctl is faster). Nothing here is typed in by hand:
every number is read from those files.
"""
import json
import os
import statistics
import sys

from criterion_table import load_span, read_sitting

if len(sys.argv) < 2:
    sys.exit("usage: report.py bench/data/NAME-criterion.jsonl [bench/baseline-results.jsonl]")
machine, crit = read_sitting(sys.argv[1])
base_path = sys.argv[2] if len(sys.argv) > 2 else "bench/baseline-results.jsonl"
print(f"sitting: {machine['cpu']}, {machine['cores']} cores, commit {machine['commit']}"
      f"{' (uncommitted changes)' if machine.get('dirty') else ''}, {machine['date']}, "
      f"{load_span(machine)}")
print()


def fmt_t(s):
    if s >= 1:
        return f"{s:.3f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} µs"


def load(group, bench):
    r = crit.get(f"{group}/{bench}")
    if r is None:
        return None
    return (r["median_s"], r["lo_s"], r["hi_s"]), r["elements"]


def values(group):
    """The numeric parameters criterion ran in a group (e.g. the N of baseline-sampled/N)."""
    pre = group + "/"
    return sorted(int(k[len(pre):]) for k in crit if k.startswith(pre) and k[len(pre):].isdigit())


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
        for n in values(group):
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

levels = sorted({k.split("/")[1] for k in crit if k.startswith("roofline/")})
if levels:
    print("| roofline kernel | agents | median | agent-updates/s |")
    print("|---|---|---|---|")
    for level in levels:
        for n in values(f"roofline/{level}"):
            r = load(f"roofline/{level}", str(n))
            if r:
                (m, _, _), ev = r
                print(f"| {level} | {n} | {fmt_t(m)} | {ev / m:.3g} |")
