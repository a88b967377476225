"""Both examples of examples/python run (non-interactive matplotlib) and draw
their figure."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import REPO


@pytest.mark.parametrize("name", ["quickstart", "monte_carlo"])
def test_example_runs(tmp_path, name):
    png = tmp_path / f"{name}.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(REPO / "examples/python" / f"{name}.py"), str(png)],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 20_000
    if name == "monte_carlo":
        assert out.stdout.startswith("900 runs")
        # Beyond the true stability boundary h* = 0.1447 nothing converges;
        # below it every start with the formation's winding does.
        rows = {float(line.split()[0]): line.split() for line in out.stdout.splitlines()[3:]}
        assert float(rows[0.18][1]) == 0.0 and float(rows[0.1][-1]) == 1.0


def test_quickstart_is_short():
    lines = (REPO / "examples/python/quickstart.py").read_text().splitlines()
    assert len(lines) < 20
