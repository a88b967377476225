#!/usr/bin/env python3
"""The firmware's cost on its chip (BENCHMARKS.md, "Firmware in the loop").

Runs `formctl hil --qemu` (one QEMU mps2-an386 per agent, `-icount shift=0`)
on paper-sampled with 1, 2 and 6 neighbours per agent, each with the plain
sampled law, the compensated hold and the unicycle mapping, for 10 s
(101 control steps per agent), and reads from each run's hil.json the
instructions per control step (SysTick ticks x 40, exact to one tick) and
the peak stack (stack painting); then the ELF's flash (.text + .rodata +
.vector_table + .data's load image) and RAM (.data + .bss + .uninit) from
llvm-size. Each case runs twice: on the firmware (f64, in software on the
M4F) and on its f32 build (the same law in single precision, in the FPU).
Then the paper's run (paper-sampled, 60 s) on both firmwares: how far the
f32 build's trajectory leaves the f64 one's, which is `formctl run`'s on the
reference engine to the bit (checked here too). Writes
bench/firmware-results.json and prints the tables.

Usage: bench/firmware.py [FORMCTL] [ELF] [ELF32]
       bench/firmware.py --table     # the tables from bench/firmware-results.json alone
  FORMCTL  default target/release/formctl (cargo build --release -p formctl-cli)
  ELF      default target/firmware/formctl-firmware.elf (scripts/build-firmware)
  ELF32    default target/firmware/formctl-firmware-f32.elf (scripts/build-firmware --f32)
"""
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FORMCTL = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target/release/formctl"
ELF = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "target/firmware/formctl-firmware.elf"
ELF32 = Path(sys.argv[3]) if len(sys.argv) > 3 else ROOT / "target/firmware/formctl-firmware-f32.elf"
FIRMWARES = {"f64": ELF, "f32": ELF32}
CLOCK_MHZ = 168.0
RESULTS = ROOT / "bench/firmware-results.json"

BASE = ["simulation.engine=reference", "simulation.duration=10"]
# Neighbours per agent: the paper's ring (1); a triangle, every agent
# measuring the other two (2); the Big Dipper on the complete graph (6).
# c above |mu| times the neighbours (Theorem 1), lambda small enough that
# h = 0.1 stays stable.
NEIGHBOURS = {
    1: [],
    2: ["formation.preset=polygon", "formation.count=3", "formation.radius=2.0",
        "topology.preset=complete", "controller.c=2.2"],
    6: ["topology.preset=complete", "controller.c=6.6", "controller.lambda=0.05"],
}
VARIANTS = {
    "sampled law": [],
    "compensated hold": ["controller.compensate_hold=true"],
    "unicycle mapping": ["robot.model=unicycle", "robot.projection=0.05",
                         "robot.max_linear=0.5", "robot.max_angular=4.0"],
}


def formctl(command, out, sets, *extra):
    """`formctl COMMAND paper-sampled --out OUT --set SETS... EXTRA...`; exits on failure."""
    args = [str(FORMCTL), command, str(ROOT / "scenarios/paper-sampled.toml"),
            "--out", str(out), "--no-plots", "--quiet", *extra]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode not in (0, 3):
        sys.exit(f"formctl {command} failed ({done.returncode}): {done.stderr}")


def hil(sets, elf):
    with tempfile.TemporaryDirectory() as out:
        formctl("hil", out, BASE + sets, "--qemu", str(elf))
        return json.loads((Path(out) / "hil.json").read_text())


def sizes(elf):
    out = subprocess.run(["llvm-size", "-A", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    sec = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sec[parts[0]] = int(parts[1])
    get = lambda *names: sum(sec.get(n, 0) for n in names)
    return {
        "sections": sec,
        "flash_bytes": get(".vector_table", ".text", ".rodata", ".data"),
        "text_rodata_bytes": get(".text", ".rodata"),
        "ram_bytes": get(".data", ".bss", ".uninit"),
    }


def cost(sets, float_name):
    """One case on one firmware: instructions per step and peak stack."""
    agents = hil(sets, FIRMWARES[float_name])["agents"]
    bits = {a["float_bits"] for a in agents}
    if bits != {int(float_name[1:])}:
        sys.exit(f"{FIRMWARES[float_name]} says float_bits {bits}, not {float_name}")
    ins = [a["instructions_per_step"] for a in agents]
    mean = sum(x["mean"] * x["count"] for x in ins) / sum(x["count"] for x in ins)
    return {
        "agents": len(agents),
        "steps": sum(x["count"] for x in ins),
        "instructions_mean": mean,
        "instructions_min": min(x["min"] for x in ins),
        "instructions_max": max(x["max"] for x in ins),
        "estimate_us_at_168mhz": mean / CLOCK_MHZ,
        "stack_peak_bytes": max(a["firmware"]["stack_peak_bytes"] for a in agents),
    }


def positions(run):
    with open(Path(run) / "trajectory.csv", newline="") as f:
        return [[float(v) for v in row[2:4]] for row in list(csv.reader(f))[1:]]


def final(run):
    m = json.loads((Path(run) / "metrics.json").read_text())["final"]
    return {
        "radial_error_max": m["radial_error_max"],
        "spacing_error_max": max(abs(e["value"]) for e in m["spacing_error"]),
    }


def deviation():
    """The paper's run on both firmwares and on the reference engine."""
    with tempfile.TemporaryDirectory() as tmp:
        runs = {k: Path(tmp) / k for k in ("reference", "f64", "f32")}
        formctl("run", runs["reference"], ["simulation.engine=reference"])
        for k in ("f64", "f32"):
            formctl("hil", runs[k], [], "--qemu", str(FIRMWARES[k]))
        ref = (runs["reference"] / "trajectory.csv").read_bytes()
        same = ref == (runs["f64"] / "trajectory.csv").read_bytes()
        a, b = positions(runs["f64"]), positions(runs["f32"])
        if len(a) != len(b):
            sys.exit("the f32 run recorded another number of rows")
        diff = max(abs(u - v) for p, q in zip(a, b) for u, v in zip(p, q))
        return {
            "scenario": "paper-sampled (60 s, h = 0.1, 601 control steps per agent)",
            "f64_trajectory_is_the_reference_run_byte_for_byte": same,
            "max_position_difference": diff,
            "final": {"f64": final(runs["f64"]), "f32": final(runs["f32"])},
        }


def main():
    rows = []
    for n, nsets in NEIGHBOURS.items():
        for name, vsets in VARIANTS.items():
            row = {"neighbours": n, "variant": name}
            for fl in FIRMWARES:
                row[fl] = cost(nsets + vsets, fl)
            rows.append(row)
            print(f"measured: {n} neighbour(s), {name}: "
                  f"{row['f64']['instructions_mean']:.0f} (f64), "
                  f"{row['f32']['instructions_mean']:.0f} (f32) instructions", file=sys.stderr)
    result = {
        "method": "formctl hil --qemu: qemu-system-arm -M mps2-an386 -icount shift=0; "
                  "SysTick on the 25 MHz processor clock, 1 tick = 40 instructions",
        "qemu": subprocess.run(["qemu-system-arm", "--version"], capture_output=True,
                               text=True).stdout.splitlines()[0],
        "elf": {fl: sizes(elf) for fl, elf in FIRMWARES.items()},
        "rows": rows,
        "deviation": deviation(),
    }
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    table(result)


def table(result):
    """BENCHMARKS.md's tables and sizes from a results document."""
    print("| neighbours | variant | f64: instructions per step (mean; min-max) | f64: estimate at 168 MHz "
          "| f32: instructions per step (mean; min-max) | f32: estimate at 168 MHz | f64 / f32 "
          "| peak stack (f64; f32) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in result["rows"]:
        d, s = r["f64"], r["f32"]
        cells = [str(r["neighbours"]), r["variant"]]
        for c in (d, s):
            cells += [f"{c['instructions_mean']:.0f} ({c['instructions_min']:.0f}-{c['instructions_max']:.0f})",
                      f"{c['estimate_us_at_168mhz']:.1f} µs"]
        cells += [f"{d['instructions_mean'] / s['instructions_mean']:.1f}",
                  f"{d['stack_peak_bytes']} B; {s['stack_peak_bytes']} B"]
        print("| " + " | ".join(cells) + " |")
    print()
    for fl, e in result["elf"].items():
        print(f"{fl}: flash (.text + .rodata): {e['text_rodata_bytes']} B; "
              f"all flash (vector table and .data's image too): {e['flash_bytes']} B; "
              f"RAM (.data + .bss + .uninit): {e['ram_bytes']} B")
    v = result["deviation"]
    print(f"\nthe paper's run, {v['scenario']}:")
    print(f"- f64 firmware's trajectory.csv is the reference run's byte for byte: "
          f"{v['f64_trajectory_is_the_reference_run_byte_for_byte']}")
    print(f"- largest difference of a position, f32 against f64, over the run: "
          f"{v['max_position_difference']:.3g}")
    for fl, f in v["final"].items():
        print(f"- final errors, {fl}: radial {f['radial_error_max']:.9g}, "
              f"spacing {f['spacing_error_max']:.9g} rad")


if __name__ == "__main__":
    if sys.argv[1:] == ["--table"]:
        table(json.loads(RESULTS.read_text()))
    else:
        main()
