#!/usr/bin/env python3
"""The firmware's cost on its chip (BENCHMARKS.md, "Firmware in the loop").

Runs `formctl hil --qemu` (one QEMU mps2-an386 per agent, `-icount shift=0`)
on paper-sampled with 1, 2 and 6 neighbours per agent, each with the plain
sampled law, the compensated hold and the unicycle mapping, for 10 s
(101 control steps per agent), and reads from each run's hil.json the
instructions per control step (SysTick ticks x 40, exact to one tick) and
the peak stack (stack painting); then the ELF's flash (.text + .rodata +
.vector_table + .data's load image) and RAM (.data + .bss + .uninit) from
llvm-size. Writes bench/firmware-results.json and prints the table.

Usage: bench/firmware.py [FORMCTL] [ELF]
       bench/firmware.py --table     # the table from bench/firmware-results.json alone
  FORMCTL  default target/release/formctl (cargo build --release -p formctl-cli)
  ELF      default target/firmware/formctl-firmware.elf (scripts/build-firmware)
"""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FORMCTL = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target/release/formctl"
ELF = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "target/firmware/formctl-firmware.elf"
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


def hil(sets):
    with tempfile.TemporaryDirectory() as out:
        args = [str(FORMCTL), "hil", str(ROOT / "scenarios/paper-sampled.toml"),
                "--qemu", str(ELF), "--out", out, "--no-plots", "--quiet"]
        for s in BASE + sets:
            args += ["--set", s]
        done = subprocess.run(args, capture_output=True, text=True)
        if done.returncode not in (0, 3):
            sys.exit(f"formctl hil failed ({done.returncode}): {done.stderr}")
        return json.loads((Path(out) / "hil.json").read_text())


def sizes():
    out = subprocess.run(["llvm-size", "-A", str(ELF)], capture_output=True, text=True,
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


def main():
    rows = []
    for n, nsets in NEIGHBOURS.items():
        for name, vsets in VARIANTS.items():
            doc = hil(nsets + vsets)
            agents = doc["agents"]
            ins = [a["instructions_per_step"] for a in agents]
            mean = sum(x["mean"] * x["count"] for x in ins) / sum(x["count"] for x in ins)
            rows.append({
                "neighbours": n,
                "variant": name,
                "agents": len(agents),
                "steps": sum(x["count"] for x in ins),
                "instructions_mean": mean,
                "instructions_min": min(x["min"] for x in ins),
                "instructions_max": max(x["max"] for x in ins),
                "estimate_us_at_168mhz": mean / CLOCK_MHZ,
                "stack_peak_bytes": max(a["firmware"]["stack_peak_bytes"] for a in agents),
            })
            print(f"measured: {n} neighbour(s), {name}: {mean:.0f} instructions", file=sys.stderr)
    result = {
        "method": "formctl hil --qemu: qemu-system-arm -M mps2-an386 -icount shift=0; "
                  "SysTick on the 25 MHz processor clock, 1 tick = 40 instructions",
        "qemu": subprocess.run(["qemu-system-arm", "--version"], capture_output=True,
                               text=True).stdout.splitlines()[0],
        "elf": sizes(),
        "rows": rows,
    }
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    table(result)


def table(result):
    """BENCHMARKS.md's table and sizes from a results document."""
    rows = result["rows"]
    print("| neighbours | variant | instructions per step (mean; min-max) | estimate at 168 MHz | peak stack |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['neighbours']} | {r['variant']} | {r['instructions_mean']:.0f} "
              f"({r['instructions_min']:.0f}-{r['instructions_max']:.0f}) | "
              f"{r['estimate_us_at_168mhz']:.0f} µs | {r['stack_peak_bytes']} B |")
    e = result["elf"]
    print(f"\nflash (.text + .rodata): {e['text_rodata_bytes']} B; "
          f"all flash (vector table and .data's image too): {e['flash_bytes']} B; "
          f"RAM (.data + .bss + .uninit): {e['ram_bytes']} B")


if __name__ == "__main__":
    if sys.argv[1:] == ["--table"]:
        table(json.loads(RESULTS.read_text()))
    else:
        main()
