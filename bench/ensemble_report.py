"""The tables of BENCHMARKS.md's "Studies" from one sitting
(bench/run-ensemble-sitting.sh): each study's median over its repeats,
formctl against the peers, the load it was measured under, and the
ensemble kernel's agent-steps per second against the roofline.

    python3 bench/ensemble_report.py SITTING.jsonl [target/criterion]
"""
import json
import os
import statistics
import sys

rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
crit = sys.argv[2] if len(sys.argv) > 2 else "target/criterion"
machine = next((r for r in rows if r["case"] == "machine"), {})
print(f"machine: {machine.get('cpu')}, {machine.get('cores')} cores, {machine.get('date')}, "
      f"commit {machine.get('commit')}, load at the start {machine.get('load')}")


def cases(name):
    return [r for r in rows if r["case"] == name]


def seconds(r):
    return r["peer"]["seconds"] if "peer" in r else r["seconds"]


def median(name):
    rs = cases(name)
    if not rs:
        return None, [], []
    s = [seconds(r) for r in rs]
    loads = [r["load_before"] for r in rs] + [r["load_after"] for r in rs]
    return statistics.median(s), s, loads


def fmt_load(loads):
    return f"{min(loads):.2f}-{max(loads):.2f}" if loads else "-"


print()
print("| study | formctl (median of runs) | peer (median) | ratio | load (1-min) |")
print("|---|---|---|---|---|")
for study, ours, peer, target in [
    ("10 000 runs of paper-sampled", "formctl-sampled-10000", "jax-sampled-10000", 10),
    ("the same", "formctl-sampled-10000", "numpy-sampled-10000", 80),
    ("1 000 runs of paper-continuous", "formctl-continuous-1000", "diffrax-continuous-1000", 30),
]:
    m, s, l = median(ours)
    pm, ps, pl = median(peer)
    if m is None or pm is None:
        continue
    print(f"| {study} | {m:.3f} s ({', '.join(f'{x:.3f}' for x in s)}) | {peer.split('-')[0]}: "
          f"{pm:.2f} s ({', '.join(f'{x:.2f}' for x in ps)}) | **{pm / m:.1f}x** (target {target}x) | "
          f"{fmt_load(l + pl)} |")

print()
print("| study | ensemble | every run alone (`--no-ensemble`) | ensemble's gain |")
print("|---|---|---|---|")
for study, name in [("10 000 runs of paper-sampled", "formctl-sampled-10000"),
                    ("1 000 runs of paper-continuous", "formctl-continuous-1000")]:
    m, _, _ = median(name)
    a, _, _ = median(name + "-alone")
    if m and a:
        print(f"| {study} | {m:.3f} s | {a:.3f} s | {a / m:.2f}x |")

for r in cases("formctl-sampled-1000000"):
    print()
    print(f"million runs of paper-sampled: {r['seconds']:.1f} s wall, peak RSS {r['max_rss_kb'] / 1024:.0f} MiB "
          f"({r['runs']} rows), load {r['load_before']:.2f} -> {r['load_after']:.2f}")


def criterion(group, name):
    path = os.path.join(crit, group, name, "new", "estimates.json")
    bpath = os.path.join(crit, group, name, "new", "benchmark.json")
    if not os.path.exists(path):
        return None
    est = json.load(open(path))["median"]["point_estimate"] * 1e-9
    tp = json.load(open(bpath)).get("throughput") or {}
    elems = tp.get("Elements")
    return est, elems


print()
print("| kernel (one thread) | median | agent-steps/s |")
print("|---|---|---|")
for group, name in [("ensemble", n) for n in (
        "sampled", "single-sampled", "sampled-records", "single-sampled-records",
        "continuous", "single-continuous", "continuous-records", "single-continuous-records")] + [
        ("roofline", f"{lvl}/4096") for lvl in ("portable", "avx2", "avx512")]:
    c = criterion(group, name)
    if c is None:
        continue
    est, elems = c
    rate = f"{elems / est:.3e}" if elems else "-"
    print(f"| {group}/{name} | {est * 1e3:.3f} ms | {rate} |")
