"""The `gternal` profile against the testbed's current simulator, rps 2.

rps 2 is not on PyPI. A verbatim copy of its `rps` package sits in
`../shared/third_party/rps2` beside the checkout (commit b23069e of the
Robotarium's repository, MIT licensed); the tests put it first on
PYTHONPATH, so it shadows the PyPI package. Where the folder is absent they
skip and say so, unless FORMCTL_REQUIRE_RPS2=1 (set by CI), which makes its
absence a failure.

For each case the exported script runs headless in rps 2 and records every
step's poses; `formctl run` of the same scenario must give them to 1e-9 at
every step, and the simulator's own error counters (read from the
Robotarium object after the run) must equal formctl's `robotarium` counts.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from test_robotarium import export, recorded_poses, run_formctl, worst_pose_difference

RPS2 = REPO.parent / "shared" / "third_party" / "rps2"

# Runs the exported script as __main__ and prints rps 2's error counters
# after its own debug() report: the counterpart's numbers, not a parse of
# its prose (which leaves the actuator count out when there are hard
# errors).
HARNESS = """
import json, runpy, sys
import rps.robotarium as rr
assert hasattr(rr.Robotarium, "debug"), "not rps 2"
report = rr.Robotarium.debug
def debug(self):
    report(self)
    print("RPS2-ERRORS " + json.dumps({k: int(v) for k, v in self._errors.items()}))
rr.Robotarium.debug = debug
script = sys.argv[1]
sys.argv = sys.argv[1:]
runpy.run_path(script, run_name="__main__")
"""


@pytest.fixture(scope="module")
def rps2() -> Path:
    if (RPS2 / "rps" / "robotarium.py").is_file():
        return RPS2
    message = f"rps 2 is not at {RPS2}: the gternal profile is not checked against the testbed's current simulator"
    if os.environ.get("FORMCTL_REQUIRE_RPS2") == "1":
        pytest.fail(message + " (FORMCTL_REQUIRE_RPS2=1)")
    pytest.skip(message)


def run_in_rps2(rps2: Path, script: Path, record: Path):
    harness = script.parent / "harness.py"
    harness.write_text(HARNESS)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(rps2))
    out = subprocess.run(
        [sys.executable, str(harness), str(script), "--headless", "--record", str(record)],
        capture_output=True, text=True, timeout=900, env=env, cwd=script.parent,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("RPS2-ERRORS ")]
    assert len(line) == 1, out.stdout
    errors = json.loads(line[0].split(" ", 1)[1])
    counts = {
        "too_close": errors.get("robots_too_close", 0),
        "outside": errors.get("robots_outside_boundaries", 0),
        "actuator": errors.get("exceeded_actuator_limits", 0),
    }
    return out.stdout, counts


CASES = {
    # The README's Robotarium table, row by row, whole runs (6060 steps):
    # the shipped centralized barrier, none, the Robotarium's gain, and the
    # local barrier at two gains.
    "shipped": [],
    "shipped-no-barrier": ["safety.barrier=none"],
    "gain-100": ["safety.barrier_gain=100"],
    "local-1e4": ["safety.barrier=local", "safety.sensing_radius=0.5", "safety.barrier_gain=10000"],
    "local-300": ["safety.barrier=local", "safety.sensing_radius=0.5"],
    # Seed 0 starts robots inside the collision test's distance.
    "colliding": ["initial.random.seed=0", "simulation.duration=40"],
    "colliding-no-barrier": ["safety.barrier=none", "initial.random.seed=0", "simulation.duration=40"],
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_gternal_runs_as_rps_2_runs_it(cli, tmp_path, rps2, case):
    sets = CASES[case]
    script = export(cli, tmp_path, sets)
    stdout, counts = run_in_rps2(rps2, script, tmp_path / "poses.csv")
    ran = run_formctl(cli, tmp_path, sets)
    verdict = ran["metrics"]["robotarium"]
    assert verdict["profile"] == "gternal"
    worst = worst_pose_difference(ran, recorded_poses(tmp_path / "poses.csv"))
    assert worst < 1e-9, f"{case}: poses differ by {worst:.3e}"
    for key in ("too_close", "outside", "actuator"):
        assert verdict[key] == counts[key], f"{case}: {key} {verdict[key]} vs rps 2's {counts[key]}\n{stdout}"
    accepted = "No errors or warnings in your simulation!  Your script will run on the Robotarium!" in stdout
    assert accepted == (verdict["verdict"] == "accepted"), stdout
    if case == "shipped":
        assert accepted, stdout
    if case == "colliding-no-barrier":
        assert verdict["verdict"] == "refused" and verdict["too_close"] > 0, verdict
    if case == "colliding":
        # The certificate parts the robots that start too close before the
        # collision test counts them (the same start without it is refused).
        assert verdict["verdict"] == "accepted", verdict
