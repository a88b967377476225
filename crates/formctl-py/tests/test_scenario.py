"""Scenario: loading, with_values as --set, the resolved file, check()."""

from __future__ import annotations

import json

import numpy as np
import pytest

import formctl
from conftest import SCENARIOS, SHIPPED, read_json, read_trajectory, run_cli, set_args

# Python values beside the text `--set` is given for the same override.
OVERRIDES = [
    ({"simulation.period": 0.05, "controller.c": 1.5}, {"simulation.period": "0.05", "controller.c": "1.5"}),
    ({"initial.random.seed": 11, "formation.scale": 1.25}, {"initial.random.seed": "11", "formation.scale": "1.25"}),
    ({"simulation.mode": "continuous", "simulation.rtol": 1e-10},
     {"simulation.mode": "continuous", "simulation.rtol": "1e-10"}),
    ({"controller.compensate_hold": True, "controller.max_speed": 4},
     {"controller.compensate_hold": "true", "controller.max_speed": "4"}),
    ({"initial.random": {"region": "disk", "radius": 2.5, "seed": 3}},
     {"initial.random": '{ region = "disk", radius = 2.5, seed = 3 }'}),
    ({"target.motion": "circle", "target.center": [0.5, -1.0], "target.radius": 2.0, "target.omega": 0.3},
     {"target.motion": "circle", "target.center": "[0.5, -1.0]", "target.radius": "2.0", "target.omega": "0.3"}),
]


@pytest.mark.parametrize("values,sets", OVERRIDES, ids=[",".join(v) for v, _ in OVERRIDES])
def test_with_values_is_set(cli, tmp_path, values, sets):
    path = SCENARIOS / "paper-sampled.toml"
    run_cli(cli, ["run", str(path), "--out", str(tmp_path), "--no-plots", "--quiet", *set_args(sets)],
            expect=(0, 3))
    sc = formctl.Scenario.load(path).with_values(values)
    assert sc.to_toml() == (tmp_path / "scenario.toml").read_text()
    res = formctl.run(sc)
    np.testing.assert_array_equal(res.positions, read_trajectory(tmp_path / "trajectory.csv", sc.agents)["positions"])
    m = dict(res.metrics)
    m.pop("wall_time_s")
    ref = read_json(tmp_path / "metrics.json")
    ref.pop("wall_time_s")
    assert m == ref


def test_with_values_leaves_the_original_and_applies_in_order():
    sc = formctl.Scenario.preset("paper-sampled")
    before = sc.to_toml()
    sc2 = sc.with_values({"controller.c": 2.0})
    assert sc.to_toml() == before
    assert "c = 2.0" in sc2.to_toml() and "c = 2.0" not in before
    # Later keys win, as repeated --set do; values chain.
    sc3 = sc.with_values({"controller.c": 2.0}).with_values({"controller.c": 1.25})
    assert sc3.to_toml() == sc.with_values({"controller.c": 1.25}).to_toml()
    # NumPy scalars and arrays are numbers and lists.
    a = sc.with_values({"controller.c": np.float64(1.25), "initial.random.seed": np.int64(9)})
    b = sc.with_values({"controller.c": 1.25, "initial.random.seed": 9})
    assert a.to_toml() == b.to_toml()
    assert (sc.with_values({"target.start": np.array([1.0, 2.0])}).to_toml()
            == sc.with_values({"target.start": [1.0, 2.0]}).to_toml())


@pytest.mark.parametrize("name", SHIPPED)
def test_load_preset_from_toml_agree(name):
    a = formctl.Scenario.load(SCENARIOS / f"{name}.toml")
    b = formctl.Scenario.preset(name)
    c = formctl.Scenario.from_toml((SCENARIOS / f"{name}.toml").read_text())
    assert a.to_toml() == b.to_toml() == c.to_toml()
    # The resolved file is a fixed point.
    assert formctl.Scenario.from_toml(a.to_toml()).to_toml() == a.to_toml()
    assert a.name == name or a.name  # a name is always there
    assert a.agents == int(a.edges.max())
    assert a.mode in ("continuous", "sampled")
    assert name in formctl.presets()


@pytest.mark.parametrize("name", SHIPPED)
def test_check_is_check_json(cli, name):
    path = SCENARIOS / f"{name}.toml"
    out = run_cli(cli, ["check", str(path), "--json"])
    assert formctl.check(formctl.Scenario.load(path)) == json.loads(out.stdout)
    assert formctl.check(path) == json.loads(out.stdout)


def test_check_strict_is_check_json_strict(cli):
    # The paper's sampled case has warnings (h > h_max, and a winding the
    # formation cannot be reached from): --strict makes them errors.
    path = SCENARIOS / "paper-sampled.toml"
    strict = run_cli(cli, ["check", str(path), "--json", "--strict"], expect=(1,))
    report = formctl.check(path, strict=True)
    assert report == json.loads(strict.stdout)
    assert report["ok"] is False and len(report["errors"]) == len(report["warnings"]) > 0


def test_check_of_an_invalid_file_is_check_json(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    text = (SCENARIOS / "paper-sampled.toml").read_text().replace("mu = -1.0", "mu = 0.0")
    assert text != (SCENARIOS / "paper-sampled.toml").read_text()
    bad.write_text(text)
    out = run_cli(cli, ["check", str(bad), "--json"], expect=(1,))
    report = formctl.check(str(bad))
    assert report == json.loads(out.stdout)
    assert report["ok"] is False
    assert [e["field"] for e in report["errors"]] == ["controller.mu"]


def test_known_keys_are_settable():
    keys = formctl.known_keys()
    assert "simulation.period" in keys and "controller.c" in keys and "initial.random.seed" in keys
    assert "controller" not in keys  # tables are listed through their keys
    sc = formctl.Scenario.preset("paper-sampled")
    # Every key is known to with_values: none is refused as unknown.
    for key in keys:
        try:
            sc.with_values({key: 1})
        except formctl.ScenarioError as e:
            for field, message in e.errors:
                assert "unknown key" not in message, (key, message)
