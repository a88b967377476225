"""The tables of BENCHMARKS.md's "Studies" from one sitting
(bench/run-ensemble-sitting.sh): each study's median over its repeats,
formctl against the peers, the load it was measured under, and the
ensemble kernel's agent-steps per second against the roofline.

    python3 bench/ensemble_report.py SITTING.jsonl [bench/data/NAME-criterion.jsonl]

The kernels' medians come from the sitting's reduced criterion table
(bench/criterion_reduce.py), never from target/criterion; how many runs
each ensemble kernel's batch holds, from the probes the same sitting wrote
beside it (NAME-probes.txt: `probe ensemble/KERNEL: runs=R ...`).
"""
import json
import re
import statistics
import sys
from pathlib import Path

from criterion_table import load_span, read_sitting

rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
crit_machine, crit = read_sitting(sys.argv[2]) if len(sys.argv) > 2 else (None, {})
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


def batch_runs(kernel):
    """The runs in one batch of the ensemble bench's `kernel`, from the
    sitting's probes (NAME-criterion.jsonl -> NAME-probes.txt)."""
    probes = Path(sys.argv[2].replace("-criterion.jsonl", "-probes.txt"))
    if not probes.is_file():
        sys.exit(f"ensemble_report: no {probes}: the batch sizes of the ensemble kernels are read from it")
    m = re.search(rf"^probe ensemble/{re.escape(kernel)}: runs=(\d+)", probes.read_text(), re.M)
    if not m:
        sys.exit(f"ensemble_report: {probes} has no probe of ensemble/{kernel} with runs=")
    return int(m.group(1))


def criterion(group, name):
    r = crit.get(f"{group}/{name}")
    return None if r is None else (r["median_s"], r["elements"])


def retired_targets():
    """The 10x JAX, 80x NumPy and 30x diffrax targets against the law's own
    roofline: the rate per core each target demands, from this sitting's
    peers and the kernels' work counts, beside the fastest roofline kernel
    in cache and the ensemble kernel as measured."""
    roof = [criterion("roofline", f"{lvl}/4096") for lvl in ("portable", "avx2", "avx512")]
    roof = [e / t for t, e in (r for r in roof if r) if e]
    samp = criterion("ensemble", "sampled-records")
    cont = criterion("ensemble", "continuous-records")
    cores = (crit_machine or {}).get("cores") or 1
    if not roof or not samp:
        return
    ceiling = max(roof)
    per_run = samp[1] / batch_runs("sampled-records")  # a batch of seeds of paper-sampled
    kernel = samp[1] / samp[0]
    print()
    print(f"| target | peer (median) | demands (10 000 or 1 000 runs in) | agent-steps/s per core |"
          f" the law's roofline | the ensemble kernel, records |")
    print("|---|---|---|---|---|---|")
    for peer, runs, factor in [("jax-sampled-10000", 10000, 10), ("numpy-sampled-10000", 10000, 80)]:
        pm, _, _ = median(peer)
        if pm is None:
            continue
        t = pm / factor
        need = runs * per_run / (t * cores)
        print(f"| {factor}x {peer.split('-')[0]} | {pm:.2f} s | {t:.3f} s | {need:.3g} |"
              f" {ceiling:.3g} ({need / ceiling:.0%} of it) | {kernel:.3g} |")
    pm, _, _ = median("diffrax-continuous-1000")
    if pm is not None and cont:
        t = pm / 30
        kernel_s = cont[0] / batch_runs("continuous-records") * 1000 / cores  # on every core
        print(f"| 30x diffrax | {pm:.2f} s | {t:.3f} s | - | - | the kernel alone: {kernel_s:.3f} s "
              f"for 1 000 runs on {cores} cores |")


short = cases("formctl-sampled-10000-short")
if short:
    m, s_, l = median("formctl-sampled-10000-short")
    print()
    print(f"the sweep's own work (10 000 runs of paper-sampled at simulation.duration = 0.1): "
          f"{m:.3f} s ({', '.join(f'{x:.3f}' for x in s_)}), load {fmt_load(l)}")

if crit_machine:
    print()
    print(f"kernels: criterion sitting at commit {crit_machine['commit']}"
          f"{' (uncommitted changes)' if crit_machine.get('dirty') else ''}, {crit_machine['date']}, "
          f"{load_span(crit_machine)}")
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
    retired_targets()
