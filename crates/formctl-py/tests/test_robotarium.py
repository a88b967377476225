"""`formctl export robotarium` against the Robotarium's own simulator.

The exported script runs in `robotarium_python_simulator` (0.0.0, from
PyPI: the `gritsbot` profile) exactly as a submission would, headless, and
records every step's poses. `formctl run` of the same scenario, recording
every step, must give the same poses to 1e-9 at every step and the same
counts the simulator prints, for runs that collide and runs that do not,
with and without a barrier certificate; and the shipped scenario must be
accepted ("No errors in your simulation!").

Each script runs in its own process: the PyPI simulator keeps its error
counts in a mutable default argument, shared by every Robotarium object of
a process.
"""

from __future__ import annotations

import ast
import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Dict, Tuple

import numpy as np
import pytest

from conftest import SCENARIOS, run_cli

# Not skipped when missing: scripts/test-all installs both, and a missing
# simulator must fail the suite rather than pass it silently.
import cvxopt  # noqa: F401
import rps.robotarium  # noqa: F401

ROBOTARIUM = SCENARIOS / "robotarium.toml"
GRITSBOT = ["robot.profile=gritsbot"]


def export(cli: Path, tmp: Path, sets, name="main.py") -> Path:
    out = tmp / name
    args = ["export", "robotarium", str(ROBOTARIUM), "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    run_cli(cli, args)
    return out


def run_script(script: Path, record: Path) -> str:
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run(
        [sys.executable, str(script), "--headless", "--record", str(record)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        cwd=script.parent,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def simulator_counts(stdout: str) -> Dict[str, int]:
    """What the simulator printed, as formctl's `robotarium` keys."""
    counts = {"outside": 0, "too_close": 0, "actuator": 0}
    for key, pattern in [
        ("outside", r"Simulation had (\d+) iteration\(s\) robots were outside"),
        ("too_close", r"Simulation had (\d+) iteration\(s\) where robots collided"),
        ("actuator", r"Simulation had (\d+) iteration\(s\) where the actuator limits"),
    ]:
        m = re.search(pattern, stdout)
        if m:
            counts[key] = int(m.group(1))
    return counts


def recorded_poses(path: Path) -> Dict[Tuple[int, int], Tuple[float, float, float, float]]:
    poses = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            poses[(int(row["step"]), int(row["robot"]))] = (
                float(row["t"]),
                float(row["x"]),
                float(row["y"]),
                float(row["theta"]),
            )
    return poses


def formctl_poses(run_dir: Path) -> Dict[float, Dict[int, Tuple[float, float, float]]]:
    by_t: Dict[float, Dict[int, Tuple[float, float, float]]] = {}
    with open(run_dir / "trajectory.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row["agent"] == "0":
                continue
            by_t.setdefault(float(row["t"]), {})[int(row["agent"])] = (
                float(row["axle_x"]),
                float(row["axle_y"]),
                float(row["theta"]),
            )
    return by_t


def run_formctl(cli: Path, tmp: Path, sets) -> dict:
    out = tmp / "run"
    args = ["run", str(ROBOTARIUM), "--no-plots", "--quiet", "--out", str(out),
            "--set", "simulation.output_interval=0.033"]
    for s in sets:
        args += ["--set", s]
    run_cli(cli, args, expect=(0, 3))
    return {"dir": out, "metrics": json.loads((out / "metrics.json").read_text())}


CASES = {
    # The shipped start without a barrier: no collision.
    "no-barrier-clean": ["robot.profile=gritsbot", "safety.barrier=none", "simulation.duration=60"],
    # Seed 0 without a barrier: robots collide (counted every step).
    "no-barrier-colliding": ["robot.profile=gritsbot", "safety.barrier=none",
                             "initial.random.seed=0", "simulation.duration=40"],
    # The shipped barrier (centralized), from the colliding start.
    "centralized-barrier": ["robot.profile=gritsbot", "initial.random.seed=0", "simulation.duration=40"],
    # The local barrier (each robot from its own measurements).
    "local-barrier": ["robot.profile=gritsbot", "safety.barrier=local", "safety.sensing_radius=0.5",
                      "safety.barrier_gain=10000", "simulation.duration=40"],
}


def worst_pose_difference(ran: dict, sim) -> float:
    """The largest difference between formctl's poses (every step) and the
    simulator's recorded ones, over every step and robot; the step counts
    must match."""
    ours = formctl_poses(ran["dir"])
    times = sorted(ours)
    iterations = ran["metrics"]["robotarium"]["iterations"]
    assert len(times) == iterations + 1
    assert max(k for k, _ in sim) == iterations
    worst = 0.0
    for k, t in enumerate(times):
        for robot, (x, y, th) in ours[t].items():
            st, sx, sy, sth = sim[(k, robot)]
            assert abs(st - t) < 1e-12
            worst = max(worst, abs(x - sx), abs(y - sy), abs(np.remainder(th - sth + np.pi, 2 * np.pi) - np.pi))
    return worst


@pytest.mark.parametrize("case", sorted(CASES))
def test_formctl_predicts_the_simulator_step_by_step(cli, tmp_path, case):
    sets = CASES[case]
    script = export(cli, tmp_path, sets)
    stdout = run_script(script, tmp_path / "poses.csv")
    sim = recorded_poses(tmp_path / "poses.csv")
    ran = run_formctl(cli, tmp_path, sets)
    m = ran["metrics"]
    verdict = m["robotarium"]
    assert verdict["profile"] == "gritsbot"
    worst = worst_pose_difference(ran, sim)
    assert worst < 1e-9, f"{case}: poses differ by {worst:.3e}"
    counts = simulator_counts(stdout)
    for key in ("outside", "too_close", "actuator"):
        assert verdict[key] == counts[key], f"{case}: {key} {verdict[key]} vs the simulator's {counts[key]}\n{stdout}"
    accepted = "No errors in your simulation!" in stdout
    assert accepted == (verdict["verdict"] == "accepted"), stdout
    if case == "no-barrier-colliding":
        assert verdict["too_close"] > 0 and verdict["verdict"] == "refused"
    if case.endswith("barrier") and case != "no-barrier-clean":
        assert m["safety"] is not None and m["safety"]["infeasible_steps"] == 0
        assert script_outcomes(stdout) == formctl_outcomes(m), stdout


def script_outcomes(stdout: str) -> Dict[str, int]:
    """The exported script's closing line on its barrier's programs."""
    line = [ln for ln in stdout.splitlines() if ln.startswith("formctl: barrier ")]
    assert len(line) == 1, stdout
    return {k: int(v) for k, v in (kv.split("=") for kv in line[0].split()[2:])}


def formctl_outcomes(metrics: dict) -> Dict[str, int]:
    """metrics.json's `safety` counts in the script's terms (both count the
    control steps whose commands are held)."""
    s = metrics["safety"]
    active = round(s["active_fraction"] * s["steps"])
    return {
        "steps": s["steps"],
        "active": active,
        "infeasible": s["infeasible_steps"],
        "polished": s["polished_steps"],
        "failed": s["failed_steps"],
        "actuator": s["relaxed_steps"]["actuator"],
        "walls": s["relaxed_steps"]["walls"],
        "pairs": s["relaxed_steps"]["pairs"],
        "stopped": s["stopped_steps"],
    }


# The three hard programs (issue 27): the script and formctl must take the
# same decision at every step (poses to 1e-9, so the same commands) and
# count the same outcomes.
HARD = {
    # Robots 1 and 2 start 0.08 m apart with a gain that asks them to part
    # faster than their wheels allow: infeasible, the actuator rows dropped.
    "infeasible": ["robot.profile=gritsbot", "safety.barrier_gain=10000", "simulation.duration=3",
                   "initial.positions=[[0.3, 0.0], [0.38, 0.0], [-0.4, 0.3], [-0.4, -0.3], [0.0, 0.55], [0.0, -0.55], [0.55, 0.5]]"],
    # A corridor 0.32 m wide for the barrier: robots 1 and 2 side by side
    # in it, each beyond its wall's margin and too close to the other.
    "walls": ["robot.profile=gritsbot", "safety.arena=[-0.16, 0.16, -1.0, 1.0]", "simulation.duration=2",
              "initial.positions=[[-0.06, 0.6], [0.06, 0.6], [0.0, 0.2], [0.0, -0.2], [0.0, -0.6], [0.0, 0.9], [0.0, -0.9]]"],
    # The shipped barrier with its solver cut to 3 iterations.
    "stopped-short": ["robot.profile=gritsbot", "safety.max_iterations=3", "initial.random.seed=0",
                      "simulation.duration=10"],
}


@pytest.mark.parametrize("case", sorted(HARD))
def test_hard_programs_take_the_same_path_in_the_script(cli, tmp_path, case):
    sets = HARD[case]
    script = export(cli, tmp_path, sets)
    stdout = run_script(script, tmp_path / "poses.csv")
    ran = run_formctl(cli, tmp_path, sets)
    worst = worst_pose_difference(ran, recorded_poses(tmp_path / "poses.csv"))
    assert worst < 1e-9, f"{case}: poses differ by {worst:.3e}"
    ours = formctl_outcomes(ran["metrics"])
    assert script_outcomes(stdout) == ours, stdout
    key = {"infeasible": "actuator", "walls": "walls", "stopped-short": "polished"}[case]
    assert ours[key] > 0, ours
    if case != "stopped-short":
        assert ours["infeasible"] > 0, ours


def test_the_shipped_scenario_is_accepted_by_the_simulator(cli, tmp_path):
    """scenarios/robotarium.toml, its whole run, as the PyPI simulator runs
    it (the gritsbot variant): no errors; formctl says the same, and for the
    gternal profile the file ships with."""
    script = export(cli, tmp_path, GRITSBOT)
    stdout = run_script(script, tmp_path / "poses.csv")
    assert "No errors in your simulation! Acceptance of your experiment is likely!" in stdout, stdout
    for profile in ("gritsbot", "gternal"):
        out = tmp_path / f"run-{profile}"
        run_cli(cli, ["run", str(ROBOTARIUM), "--no-plots", "--quiet", "--out", str(out),
                      "--set", f"robot.profile={profile}"])
        m = json.loads((out / "metrics.json").read_text())
        r = m["robotarium"]
        assert (r["verdict"], r["too_close"], r["outside"], r["actuator"]) == ("accepted", 0, 0, 0), r
        assert m["safety"]["min_distance"] >= m["safety"]["radius"] * (1 - 1e-9), m["safety"]


def test_the_script_imports_only_what_the_testbed_runs(cli, tmp_path):
    script = export(cli, tmp_path, [])
    tree = ast.parse(script.read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            imported.add(node.module)
    assert imported == {"sys", "numpy", "cvxopt", "rps.robotarium"}, imported


@pytest.mark.parametrize(
    "sets, key",
    [
        (["robot.profile=gritsbot", "robot.model=single-integrator"], "robot.model"),
        (["robot.profile=gritsbot", "simulation.mode=continuous"], "simulation.mode"),
        (["robot.profile=gritsbot", "simulation.period=0.05"], "simulation.period"),
        (["robot.profile=gritsbot", "robot.max_linear=0.3"], "robot.max_linear"),
        (["robot.profile=gritsbot", "robot.axle_length=0.2"], "robot.axle_length"),
        (["robot.profile=gritsbot", "safety.barrier=none", "initial.random.half_width=3"], "initial"),
    ],
)
def test_what_the_testbed_cannot_run_is_refused_and_nothing_written(cli, tmp_path, sets, key):
    out = tmp_path / "main.py"
    args = ["export", "robotarium", str(ROBOTARIUM), "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    done = run_cli(cli, args, expect=(1,))
    assert key in done.stderr, done.stderr
    assert not out.exists()


def test_a_single_integrator_scenario_is_refused(cli, tmp_path):
    out = tmp_path / "main.py"
    done = run_cli(cli, ["export", "robotarium", str(SCENARIOS / "paper-sampled.toml"), "--out", str(out)],
                   expect=(1,))
    assert "robot.profile" in done.stderr and not out.exists()


def test_the_script_speaks_to_rps_version_2(cli, tmp_path):
    """rps version 2 (the current simulator, not on PyPI) takes
    `skip_initialization` and reports with `debug()`. A stand-in with that
    interface (the PyPI simulator's dynamics) checks that the script uses
    both when they exist: this is the interface only, not rps 2 itself."""
    script = export(cli, tmp_path, ["simulation.duration=1"])
    stub = tmp_path / "stub" / "rps"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text("")
    (stub / "robotarium.py").write_text(
        "import numpy as np\n"
        "class Robotarium:\n"
        "    def __init__(self, number_of_robots=-1, show_figure=True, sim_in_real_time=True,\n"
        "                 initial_conditions=np.array([]), skip_initialization=False):\n"
        "        assert skip_initialization is True, 'the script must skip the initialisation'\n"
        "        self.poses = np.array(initial_conditions, dtype=float)\n"
        "        self.steps = 0\n"
        "    def get_poses(self):\n"
        "        return self.poses.copy()\n"
        "    def set_velocities(self, ids, v):\n"
        "        self.v = np.array(v)\n"
        "    def step(self):\n"
        "        p = self.poses\n"
        "        p[0] += 0.033 * np.cos(p[2]) * self.v[0]\n"
        "        p[1] += 0.033 * np.sin(p[2]) * self.v[0]\n"
        "        p[2] = np.arctan2(np.sin(p[2] + 0.033 * self.v[1]), np.cos(p[2] + 0.033 * self.v[1]))\n"
        "        self.steps += 1\n"
        "    def debug(self):\n"
        "        print('debug() called after', self.steps, 'steps')\n"
        "    def call_at_scripts_end(self):\n"
        "        raise AssertionError('rps 2 reports with debug()')\n"
    )
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(stub.parent))
    out = subprocess.run([sys.executable, str(script), "--headless"], capture_output=True, text=True,
                         timeout=120, env=env, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "debug() called after 30 steps" in out.stdout, out.stdout


def test_without_a_margin_the_simulator_counts_the_readmes_actuator_steps(cli, tmp_path):
    """README: at limit_margin = 0 the PyPI simulator counts actuator steps
    on the gritsbot variant without a barrier (commands on the wheel limit,
    crossing it by rounding); its number, recomputed. The count depends on
    the last bits of NumPy's sin and cos, which differ between its SIMD
    paths: the README gives the range over the machines it was run on, and
    each machine's count, and a count outside that range fails here."""
    from conftest import REPO

    readme = " ".join((REPO / "README.md").read_text().split())
    m = re.search(r"at 0 the PyPI simulator counted (\d+) to (\d+) actuator steps on the gritsbot "
                  r"variant without a barrier, from the same script\. It counted (\d+) on an AVX2 "
                  r"machine, (\d+) on an AVX-512 one and (\d+) on an AMD EPYC with AVX-512\. "
                  r".*? and formctl counted (\d+):", readme)
    assert m, "the README's sentence on limit_margin = 0"
    lo, hi = int(m.group(1)), int(m.group(2))
    seen = [int(m.group(k)) for k in (3, 4, 5)]
    assert (min(seen), max(seen)) == (lo, hi), "the README's range is its machines' counts"
    sets = ["robot.profile=gritsbot", "safety.barrier=none", "robot.limit_margin=0"]
    script = export(cli, tmp_path, sets)
    stdout = run_script(script, tmp_path / "poses.csv")
    assert lo <= simulator_counts(stdout)["actuator"] <= hi, stdout
    # formctl's own count: libm and scalar code, the same on every machine.
    assert run_formctl(cli, tmp_path, sets)["metrics"]["robotarium"]["actuator"] == int(m.group(6))
