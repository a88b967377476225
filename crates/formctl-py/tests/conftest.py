"""Shared fixtures: the repository, the `formctl` command to compare with,
and readers for the files `formctl run` writes.

The command is $FORMCTL_BIN, else target/debug/formctl, else
target/release/formctl (scripts/test-all builds the first with
`cargo test --workspace`). The tests compare the module's numbers with the
command's files exactly, so they need it: without one they fail, they do
not skip.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = REPO / "scenarios"
SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.toml"))


def _find_cli() -> Optional[Path]:
    env = os.environ.get("FORMCTL_BIN")
    if env:
        return Path(env)
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "formctl"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def cli() -> Path:
    p = _find_cli()
    if p is None or not p.is_file():
        pytest.fail(
            "no formctl command to compare with: build it (cargo build -p formctl-cli) "
            "or set FORMCTL_BIN"
        )
    return p


def run_cli(cli: Path, args: Sequence[str], expect: Sequence[int] = (0,)) -> subprocess.CompletedProcess:
    out = subprocess.run([str(cli), *args], capture_output=True, text=True, timeout=300)
    assert out.returncode in expect, (
        f"formctl {' '.join(args)} exited {out.returncode}\n{out.stdout}\n{out.stderr}"
    )
    return out


def read_trajectory(path: Path, agents: int) -> Dict[str, np.ndarray]:
    """trajectory.csv as arrays: t (R,), target (R, 2), positions (R, N, 2),
    NaN where an agent that left the run has no row."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    robot = rows[0] == ["t", "agent", "x", "y", "axle_x", "axle_y", "theta"]
    assert robot or rows[0] == ["t", "agent", "x", "y"]
    t: List[float] = []
    target: List[tuple] = []
    positions: List[np.ndarray] = []
    axle: List[np.ndarray] = []
    theta: List[np.ndarray] = []
    for row in rows[1:]:
        tt, agent, x, y = row[:4]
        a = int(agent)
        if a == 0:  # a record starts with the target
            t.append(float(tt))
            target.append((float(x), float(y)))
            positions.append(np.full((agents, 2), np.nan))
            axle.append(np.full((agents, 2), np.nan))
            theta.append(np.full(agents, np.nan))
        else:
            assert float(tt) == t[-1]
            positions[-1][a - 1] = (float(x), float(y))
            if robot:
                axle[-1][a - 1] = (float(row[4]), float(row[5]))
                theta[-1][a - 1] = float(row[6])
    if robot:
        return {"t": np.array(t), "target": np.array(target), "positions": np.array(positions),
                "axle": np.array(axle), "theta": np.array(theta)}
    return {"t": np.array(t), "target": np.array(target), "positions": np.array(positions)}


def read_errors(path: Path) -> Dict[str, object]:
    """errors.csv as arrays (an empty min_pair_distance as NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    col = lambda pred: [k for k, h in enumerate(header) if pred(h)]  # noqa: E731
    radial = col(lambda h: h.startswith("radial_error_"))
    spacing = col(lambda h: h.startswith("spacing_error_"))
    value = lambda s: float(s) if s != "" else float("nan")  # noqa: E731
    return {
        "header": header,
        "t": np.array([float(r[0]) for r in body]),
        "radial_error": np.array([[value(r[k]) for k in radial] for r in body]).reshape(len(body), len(radial)),
        "spacing_error": np.array([[value(r[k]) for k in spacing] for r in body]).reshape(len(body), len(spacing)),
        "spacing_edges": [tuple(int(x) for x in header[k].split("_")[2:]) for k in spacing],
        "min_pair_distance": np.array([value(r[-1]) for r in body]),
    }


def read_json(path: Path):
    with open(path) as f:
        return json.load(f)


def without_wall_time(metrics: dict) -> dict:
    m = dict(metrics)
    wall = m.pop("wall_time_s")
    assert wall is None or (isinstance(wall, float) and wall >= 0.0)
    return m


def set_args(values: Dict[str, str]) -> List[str]:
    out: List[str] = []
    for k, v in values.items():
        out += ["--set", f"{k}={v}"]
    return out
