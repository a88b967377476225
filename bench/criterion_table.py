"""Reads one sitting's reduced criterion table (bench/criterion_reduce.py)."""
import json


def read_sitting(path):
    """Returns (machine, {criterion id: row}) of a sitting's JSONL file."""
    machine, rows = None, {}
    with open(path) as f:
        for line in f:
            if not line.strip():
                continue
            r = json.loads(line)
            if r["case"] == "machine":
                machine = r
            elif r["case"] == "criterion":
                rows[r["id"]] = r
    if machine is None:
        raise SystemExit(f"{path}: no machine line (not written by bench/criterion_reduce.py?)")
    return machine, rows


def load_span(machine):
    """`load B -> A`: the one-minute load averages before and after the
    sitting's criterion run, to two decimals (`?` where not recorded)."""
    def f(x):
        return "?" if x is None else f"{x:.2f}"
    return f"load {f(machine.get('load_before'))} -> {f(machine.get('load_after'))}"
