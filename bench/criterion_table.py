"""What the bench scripts share: one sitting's reduced criterion table
(bench/criterion_reduce.py), and the machine and commit a sitting records."""
import json
import platform
import subprocess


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


def output(*cmd):
    """A command's output, stripped, or None when it cannot run or fails."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def cpu_model():
    """The CPU's model name from /proc/cpuinfo (else platform's guess)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"
