"""Bad input raises ScenarioError naming the key; a divergence is a result,
not an exception."""

from __future__ import annotations

import pytest

import formctl
from conftest import SCENARIOS, read_json, run_cli, without_wall_time


def fields(excinfo) -> list:
    e = excinfo.value
    assert isinstance(e, ValueError)
    assert isinstance(e.errors, list) and e.errors
    for pair in e.errors:
        assert isinstance(pair, tuple) and len(pair) == 2
        assert all(isinstance(s, str) and s for s in pair)
    # The message is one `key: message` line per error.
    assert str(e).splitlines() == [f"{k}: {m}" for k, m in e.errors]
    return [k for k, _ in e.errors]


@pytest.fixture
def paper():
    return formctl.Scenario.preset("paper-sampled")


def test_unknown_key(paper):
    with pytest.raises(formctl.ScenarioError) as ex:
        paper.with_values({"controller.cc": 1.0})
    assert fields(ex) == ["controller.cc"]
    assert "unknown key `cc` in [controller]" in ex.value.errors[0][1]


def test_every_bad_value_is_reported_at_once(paper):
    with pytest.raises(formctl.ScenarioError) as ex:
        paper.with_values({"controller.mu": 0.0, "simulation.period": -1.0, "controller.gamma": -2})
    assert sorted(fields(ex)) == ["controller.gamma", "controller.mu", "simulation.period"]
    # A value of the wrong type is refused before the meaning is checked.
    with pytest.raises(formctl.ScenarioError) as ex:
        paper.with_values({"controller.lambda": "fast"})
    assert fields(ex) == ["controller.lambda"]


def test_values_that_toml_cannot_hold(paper):
    with pytest.raises(formctl.ScenarioError) as ex:
        paper.with_values({"controller.c": None})
    assert fields(ex) == ["controller.c"]
    with pytest.raises(formctl.ScenarioError) as ex:
        paper.with_values({"initial.random.seed": 2**70})
    assert fields(ex) == ["initial.random.seed"]
    assert "64 bits" in ex.value.errors[0][1]


def test_bad_files(tmp_path):
    with pytest.raises(formctl.ScenarioError) as ex:
        formctl.Scenario.load(tmp_path / "missing.toml")
    assert fields(ex) == ["file"]
    with pytest.raises(formctl.ScenarioError) as ex:
        formctl.Scenario.from_toml("name = \n")
    assert fields(ex) == ["syntax"]
    with pytest.raises(formctl.ScenarioError) as ex:
        formctl.Scenario.from_toml((SCENARIOS / "star.toml").read_text() + "\n[bogus]\nx = 1\n")
    assert "bogus" in str(ex.value)
    with pytest.raises(ValueError, match="paper-sampled"):
        formctl.Scenario.preset("no-such-preset")


def test_bad_mode_and_format(paper):
    with pytest.raises(formctl.ScenarioError) as ex:
        formctl.run(paper, mode="sideways")
    assert fields(ex) == ["simulation.mode"]
    res = formctl.run(paper)
    with pytest.raises(ValueError, match="format"):
        res.save("/nonexistent-dir-not-written", format="xlsx")


def test_unwritable_output(tmp_path, paper):
    res = formctl.run(paper)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError, match="cannot write"):
        res.save(blocker / "sub")


def test_divergence_is_a_result_as_in_the_command(cli, tmp_path):
    path = SCENARIOS / "paper-sampled.toml"
    run_cli(cli, ["run", str(path), "--out", str(tmp_path), "--no-plots", "--quiet",
                  "--set", "simulation.period=3"], expect=(3,))
    assert not hasattr(formctl, "Diverged")
    res = formctl.run(formctl.Scenario.load(path).with_values({"simulation.period": 3}))
    d = res.metrics["diverged"]
    assert isinstance(d, dict) and set(d) == {"t", "agent", "reason"} and d["reason"]
    assert res.t[-1] <= d["t"] <= res.metrics["duration"]
    assert without_wall_time(res.metrics) == without_wall_time(read_json(tmp_path / "metrics.json"))
    assert formctl.run(formctl.Scenario.load(path)).metrics["diverged"] is False
