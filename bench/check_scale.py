#!/usr/bin/env python3
"""`formctl check`'s wall time against the number of agents (issue 30).

    python3 bench/check_scale.py run BINARY LABEL OUT.jsonl [--cap SECONDS] [--sizes 7,20,...] [--commit REV]
    python3 bench/check_scale.py table DATA.jsonl

`run` times `BINARY check --json` on the paper's sampled scenario
(`formctl init --preset paper-sampled`) with the formation replaced by a
polygon of N agents at radius 5 (the issue's case) on the ring, chain and
complete graphs, and by random radii in [4, 6] on the ring (which the
fast path solves densely). One JSON line per run: the binary's label, the
commit, the machine, the load averages before and after, the seconds and
the h* the run reported. Once a graph's run takes longer than --cap, its
larger sizes are recorded as skipped, not run. --commit names the
binary's commit (default: the work tree's HEAD). `table` prints the
Markdown table of BENCHMARKS.md from such lines.
"""
import json
import math
import os
import platform
import random
import subprocess
import sys
import tempfile
import time

from criterion_table import cpu_model, output

SIZES = [7, 20, 50, 100, 200, 500, 1000]
CASES = [
    ("ring", "polygon"),
    ("chain", "polygon"),
    ("complete", "polygon"),
    ("ring", "random-radii"),
]


def machine():
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "system": platform.platform()}


def commit():
    return output("git", "rev-parse", "--short", "HEAD") or "?"


def overrides(graph, formation, n):
    sets = [f"topology.preset={graph}"]
    if formation == "polygon":
        sets += ["formation.preset=polygon", f"formation.count={n}", "formation.radius=5"]
    else:
        rng = random.Random(n)  # seeded by the size: the same formation for every binary
        radii = [round(4.0 + 2.0 * rng.random(), 6) for _ in range(n)]
        angles = [round(6.283185307179586 * k / n, 9) for k in range(n)]
        sets += [f"formation.radii={radii}", f"formation.angles={angles}"]
    return [a for s in sets for a in ("--set", s)]


def run(binary, label, out, cap, sizes, rev):
    base = subprocess.run(
        [binary, "init", "--preset", "paper-sampled"], capture_output=True, text=True, check=True
    ).stdout
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(base)
        path = f.name
    who = {"binary": label, "commit": rev or commit(), "machine": machine()}
    with open(out, "a") as sink:
        for graph, formation in CASES:
            over = False
            for n in sizes:
                row = dict(who, case="check-scale", graph=graph, formation=formation, n=n)
                if over:
                    row["skipped"] = f"a smaller size took longer than the cap of {cap} s"
                else:
                    row["load_before"] = list(os.getloadavg())
                    t0 = time.perf_counter()
                    p = subprocess.run(
                        [binary, "check", path, "--json"] + overrides(graph, formation, n),
                        capture_output=True,
                        text=True,
                    )
                    row["seconds"] = round(time.perf_counter() - t0, 4)
                    row["load_after"] = list(os.getloadavg())
                    row["exit"] = p.returncode
                    try:
                        analysis = json.loads(p.stdout).get("analysis") or {}
                        row["h_star"] = analysis.get("stability_boundary")
                        row["h_star_skipped"] = analysis.get("stability_boundary_skipped")
                    except json.JSONDecodeError:
                        row["h_star"] = None
                        row["stderr"] = p.stderr[-300:]
                    over = row["seconds"] > cap
                print(json.dumps(row), file=sink, flush=True)
                print(
                    f"{label} {graph} {formation} N={n}: "
                    + (f"{row['seconds']} s, h* = {row.get('h_star')}" if "seconds" in row else "skipped"),
                    flush=True,
                )
    os.unlink(path)


def extrapolate(rows, graph, formation, label, n):
    """`~T s (extrapolated)` from the growth N^k between the last two sizes
    measured below `n` (k from their ratio), or `not run`."""
    done = sorted(
        (r["n"], r["seconds"])
        for r in rows
        if (r["graph"], r["formation"], r["binary"]) == (graph, formation, label)
        and "seconds" in r
        and r["n"] < n
    )
    if len(done) < 2:
        return "not run"
    (n1, t1), (n2, t2) = done[-2], done[-1]
    k = math.log(t2 / t1) / math.log(n2 / n1)
    return f"~{t2 * (n / n2) ** k:.0f} s (extrapolated, N^{k:.1f})"


def table(data):
    rows = [json.loads(l) for l in open(data) if l.strip()]
    rows = [r for r in rows if r.get("case") == "check-scale"]
    labels = list(dict.fromkeys(r["binary"] for r in rows))
    sizes = sorted({r["n"] for r in rows})
    print("| graph, formation | binary | " + " | ".join(f"N = {n}" for n in sizes) + " |")
    print("|---|---|" + "---|" * len(sizes))
    for graph, formation in CASES:
        for label in labels:
            cells = []
            for n in sizes:
                match = [
                    r
                    for r in rows
                    if (r["graph"], r["formation"], r["binary"], r["n"]) == (graph, formation, label, n)
                ]
                if not match:
                    cells.append("")
                elif "seconds" not in match[-1]:
                    cells.append(extrapolate(rows, graph, formation, label, n))
                else:
                    r = match[-1]
                    cell = f"{r['seconds']:.2f} s" if r["seconds"] < 100 else f"{r['seconds']:.0f} s"
                    if r.get("h_star") is None:
                        cell += " (no h*)"
                    cells.append(cell)
            if any(cells):
                print(f"| {graph}, {formation} | {label} | " + " | ".join(cells) + " |")
    loads = [r["load_before"][0] for r in rows if "load_before" in r]
    if loads:
        print(f"\nOne-minute load average before each run: {min(loads):.2f} to {max(loads):.2f}.")
    if len(labels) < 2:
        return  # one binary: no h* to compare it with
    # The same h* from every binary that computed it.
    worst = 0.0
    for graph, formation in CASES:
        for n in sizes:
            hs = [
                r["h_star"]
                for r in rows
                if (r["graph"], r["formation"], r["n"]) == (graph, formation, n) and r.get("h_star")
            ]
            if len(hs) > 1:
                worst = max(worst, (max(hs) - min(hs)) / min(hs))
    print(f"Largest relative difference between the binaries' h*: {worst:.1e}.")


def main(argv):
    if len(argv) >= 5 and argv[1] == "run":
        cap, sizes, rev = 120.0, SIZES, None
        rest = argv[5:]
        for flag, value in zip(rest[::2], rest[1::2]):
            if flag == "--cap":
                cap = float(value)
            elif flag == "--sizes":
                sizes = [int(v) for v in value.split(",")]
            elif flag == "--commit":
                rev = value
        run(argv[2], argv[3], argv[4], cap, sizes, rev)
    elif len(argv) == 3 and argv[1] == "table":
        table(argv[2])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
