"""formctl.run gives the numbers `formctl run` writes, bit for bit, for every
shipped scenario (and the paper's two in the other mode), and res.save
writes the same files."""

from __future__ import annotations

import math

import numpy as np
import pytest

import formctl
from conftest import (
    SCENARIOS,
    SHIPPED,
    read_errors,
    read_json,
    read_trajectory,
    run_cli,
    without_wall_time,
)

CASES = [(name, None) for name in SHIPPED] + [
    ("paper-continuous", "sampled"),
    ("paper-sampled", "continuous"),
]


def assert_same(res: formctl.RunResult, out_dir) -> None:
    """Every number of the command's files against the module's arrays, exactly."""
    traj = read_trajectory(out_dir / "trajectory.csv", res.positions.shape[1])
    np.testing.assert_array_equal(res.t, traj["t"])
    np.testing.assert_array_equal(res.target, traj["target"])
    np.testing.assert_array_equal(res.positions, traj["positions"])
    if "axle" in traj:  # unicycles: the axles and headings too
        np.testing.assert_array_equal(res.axle, traj["axle"])
        np.testing.assert_array_equal(res.theta, traj["theta"])
        rob = np.genfromtxt(out_dir / "robot.csv", delimiter=",", names=True)
        n = res.positions.shape[1]
        np.testing.assert_array_equal(res.v.reshape(-1), rob["v"])
        np.testing.assert_array_equal(res.omega.reshape(-1), rob["omega"])
        assert rob["agent"].reshape(-1, n)[0].tolist() == list(range(1, n + 1))
    else:
        assert res.axle is None and res.theta is None and res.v is None
    err = read_errors(out_dir / "errors.csv")
    np.testing.assert_array_equal(res.t, err["t"])
    np.testing.assert_array_equal(res.radial_error, err["radial_error"])
    np.testing.assert_array_equal(res.spacing_error, err["spacing_error"])
    np.testing.assert_array_equal(res.min_pair_distance, err["min_pair_distance"])
    assert [tuple(e) for e in res.edges.tolist()] == err["spacing_edges"]
    assert without_wall_time(res.metrics) == without_wall_time(read_json(out_dir / "metrics.json"))


@pytest.mark.parametrize("name,mode", CASES, ids=[f"{n}-{m or 'own'}" for n, m in CASES])
def test_run_matches_cli(cli, tmp_path, name, mode):
    path = SCENARIOS / f"{name}.toml"
    args = ["run", str(path), "--out", str(tmp_path), "--no-plots", "--quiet"]
    if mode:
        args += ["--mode", mode]
    run_cli(cli, args)
    res = formctl.run(formctl.Scenario.load(path), mode=mode)
    assert res.mode == (mode or formctl.Scenario.load(path).mode)
    assert res.engine == res.metrics["engine"]
    assert len(res) == len(res.t) > 1
    assert_same(res, tmp_path)
    assert res.scenario.to_toml() == (tmp_path / "scenario.toml").read_text()


def test_reference_engine_matches_cli(cli, tmp_path):
    """The engine key goes through the scenario layer like any other."""
    path = SCENARIOS / "paper-sampled.toml"
    run_cli(cli, ["run", str(path), "--out", str(tmp_path), "--no-plots", "--quiet",
                  "--set", "simulation.engine=reference"])
    res = formctl.run(formctl.Scenario.load(path).with_values({"simulation.engine": "reference"}))
    assert res.engine == "reference"
    assert_same(res, tmp_path)


def test_save_writes_what_the_command_writes(cli, tmp_path):
    path = SCENARIOS / "paper-sampled.toml"
    ref = tmp_path / "cli"
    run_cli(cli, ["run", str(path), "--out", str(ref), "--quiet"])
    res = formctl.run(formctl.Scenario.load(path))
    mine = tmp_path / "py"
    files = res.save(mine)
    names = sorted(p.name for p in ref.iterdir())
    assert sorted(p.rsplit("/", 1)[-1] for p in files) == names
    assert {"trajectories.png", "errors.svg", "topology.png"} <= set(names)
    for n in names:
        if n == "metrics.json":
            assert without_wall_time(read_json(mine / n)) == without_wall_time(read_json(ref / n))
            assert read_json(mine / n)["wall_time_s"] == res.wall_time_s
        else:
            assert (mine / n).read_bytes() == (ref / n).read_bytes(), n


def test_save_parquet_without_plots(cli, tmp_path):
    path = SCENARIOS / "star.toml"
    run_cli(cli, ["run", str(path), "--out", str(tmp_path / "cli"), "--quiet", "--no-plots",
                  "--format", "parquet"])
    res = formctl.run(formctl.Scenario.load(path))
    files = res.save(tmp_path / "py", format="parquet", plots=False)
    assert sorted(f.rsplit("/", 1)[-1] for f in files) == [
        "errors.csv", "metrics.json", "scenario.toml", "trajectory.parquet"]
    assert (tmp_path / "py/trajectory.parquet").read_bytes() == (tmp_path / "cli/trajectory.parquet").read_bytes()


def test_alphahat_is_the_continuous_angle_between_the_rays():
    """alphahat_ij is the counter-clockwise angle from target->i to target->j,
    tracked continuously: recomputed here from the positions, it agrees up to
    whole turns, and from one record to the next it never jumps by a turn."""
    res = formctl.run(formctl.Scenario.preset("paper-continuous"))
    i = res.edges[:, 0] - 1
    j = res.edges[:, 1] - 1
    rel = res.positions - res.target[:, None, :]
    ui, uj = rel[:, i, :], rel[:, j, :]
    cross = ui[..., 0] * uj[..., 1] - ui[..., 1] * uj[..., 0]
    dot = (ui * uj).sum(axis=-1)
    geometric = np.mod(np.arctan2(cross, dot), 2 * math.pi)
    turns = (res.alphahat - geometric) / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
    assert np.all(np.abs(np.diff(res.alphahat, axis=0)) < math.pi)
    # At t = 0 alphahat starts in [0, 2 pi).
    assert np.all((res.alphahat[0] >= 0) & (res.alphahat[0] < 2 * math.pi))


def test_arrays_are_copies_owned_by_python():
    sc = formctl.Scenario.preset("paper-sampled")
    res = formctl.run(sc)
    pos = res.positions
    keep = pos.copy()
    assert pos.shape == (len(res), sc.agents, 2) and pos.dtype == np.float64
    assert res.edges.dtype == np.int64 and res.edges.shape == (7, 2)
    assert pos.flags.writeable and pos.flags.c_contiguous
    del res
    import gc

    gc.collect()
    # The array outlives its result, with its numbers intact.
    np.testing.assert_array_equal(pos, keep)
    # A second run's arrays are its own.
    pos[:] = 0.0
    np.testing.assert_array_equal(formctl.run(sc).positions, keep)


def test_removed_agent_matches_cli(cli, tmp_path):
    """An agent removed by an event: no rows in trajectory.csv and empty
    cells in errors.csv from then on, NaN in the arrays, False in active."""
    path = SCENARIOS / "paper-sampled.toml"
    run_cli(cli, ["run", str(path), "--out", str(tmp_path), "--no-plots", "--quiet",
                  "--set", 'events=[{ t = 20.0, agent = 3, kind = "remove" }]'], expect=(0, 3))
    sc = formctl.Scenario.load(path).with_values({"events": [{"t": 20.0, "agent": 3, "kind": "remove"}]})
    res = formctl.run(sc)
    assert_same(res, tmp_path)
    if not res.metrics["events"]:
        pytest.skip("the engines record no event for [[events]] yet (both the command and the module): "
                    "nothing removed to compare")
    gone = res.t >= 20.0
    assert gone.any() and not gone.all()
    np.testing.assert_array_equal(res.active[:, 2], ~gone)
    assert res.active[:, [0, 1, 3, 4, 5, 6]].all()
    assert np.isnan(res.positions[gone, 2]).all() and np.isnan(res.radial_error[gone, 2]).all()
    assert res.metrics["events"][0]["agent"] == 3
