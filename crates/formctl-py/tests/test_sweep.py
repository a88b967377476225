"""formctl.sweep: run k is grid point k // S with the (k % S)-th seed, its row
is what formctl.run measures for that scenario, whatever the thread count,
and the table is the sweep command's runs.csv."""

from __future__ import annotations

import csv
import math
import subprocess

import numpy as np
import pandas as pd
import pytest

import formctl
from conftest import SCENARIOS

PERIODS = [0.05, 0.1, 3.0]  # 3.0 diverges
SEEDS = range(4, 8)
EXPECTED_COLUMNS = ["run", "simulation.period", *formctl.SWEEP_COLUMNS]


@pytest.fixture(scope="module")
def paper():
    return formctl.Scenario.load(SCENARIOS / "paper-sampled.toml")


@pytest.fixture(scope="module")
def table(paper):
    return formctl.sweep(paper, vary={"simulation.period": PERIODS}, seeds=SEEDS, as_pandas=False)


def nan_or(v):
    return math.nan if v is None else v


def same(a, b) -> bool:
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b


def test_columns_and_order(table):
    assert list(table) == EXPECTED_COLUMNS
    n = len(PERIODS) * len(SEEDS)
    assert all(len(col) == n for col in table.values())
    np.testing.assert_array_equal(table["run"], np.arange(n))
    assert table["simulation.period"].tolist() == [p for p in PERIODS for _ in SEEDS]
    assert table["seed"].tolist() == [s for _ in PERIODS for s in SEEDS]
    assert table["converged"].dtype == bool and table["winding_ok"].dtype == bool
    assert table["steps"].dtype == np.int64 and table["convergence_time"].dtype == np.float64
    assert table["diverged"].dtype == object


def test_each_row_is_a_run(table, paper):
    diverged = 0
    for k in range(len(table["run"])):
        sc = paper.with_values({"simulation.period": table["simulation.period"][k],
                                "initial.random.seed": int(table["seed"][k])})
        m = formctl.run(sc).metrics
        d = m["diverged"]
        row = {c: table[c][k] for c in table}
        if d is False:
            assert row["diverged"] is None and math.isnan(row["diverged_t"])
            assert same(row["convergence_time"], nan_or(m["convergence_time"]))
            assert row["converged"] == (m["convergence_time"] is not None)
        else:
            diverged += 1
            reason = d["reason"] if d["agent"] is None else f"agent {d['agent']}: {d['reason']}"
            assert row["diverged"] == reason and row["diverged_t"] == d["t"]
            assert not row["converged"] and math.isnan(row["convergence_time"])
        assert row["final_radial_error_max"] == m["final"]["radial_error_max"]
        assert row["final_spacing_error_max"] == m["final"]["spacing_error_max"]
        assert row["min_pair_distance"] == m["min_pair_distance"]["value"]
        assert row["min_pair_t"] == m["min_pair_distance"]["t"]
        assert row["steps"] == m["solver"]["steps"]
        assert row["wall_time_s"] > 0
        # The winding check, as `check` reports it for that start.
        unreachable = any(w.startswith("initial:") for w in formctl.check(sc)["warnings"])
        assert row["winding_ok"] == (not unreachable)
    assert diverged == len(SEEDS), "every run at h = 3 diverges"
    assert 0 < table["winding_ok"].sum() < len(table["run"])


def test_threads_do_not_change_a_byte(paper, table):
    for threads in (1, 2):
        t = formctl.sweep(paper, vary={"simulation.period": PERIODS}, seeds=SEEDS, threads=threads,
                          as_pandas=False)
        for c in EXPECTED_COLUMNS:
            if c != "wall_time_s":
                a, b = t[c], table[c]
                if a.dtype == object:
                    assert a.tolist() == b.tolist(), c
                else:
                    np.testing.assert_array_equal(a, b, err_msg=c)


def test_pandas_and_grids(paper, table):
    df = formctl.sweep(paper, vary={"simulation.period": PERIODS}, seeds=SEEDS)
    assert isinstance(df, pd.DataFrame) and list(df.columns) == EXPECTED_COLUMNS
    np.testing.assert_array_equal(df["final_radial_error_max"].to_numpy(), table["final_radial_error_max"])
    # Two keys: the last varies fastest; no seeds: the scenario's own seed.
    g = formctl.sweep(paper, vary={"controller.c": [1.2, 1.5], "simulation.period": [0.05, 0.1, 0.15]},
                      as_pandas=False)
    assert g["controller.c"].tolist() == [1.2] * 3 + [1.5] * 3
    assert g["simulation.period"].tolist() == [0.05, 0.1, 0.15] * 2
    assert g["seed"].tolist() == [paper.seed] * 6
    one = formctl.run(paper.with_values({"controller.c": 1.5, "simulation.period": 0.1})).metrics
    assert g["final_radial_error_max"][4] == one["final"]["radial_error_max"]
    # Continuous mode through `mode`, as run's.
    c = formctl.sweep(paper, seeds=[4], mode="continuous", as_pandas=False)
    assert c["steps"][0] == formctl.run(paper.with_values({"initial.random.seed": 4}), mode="continuous").metrics["solver"]["steps"]


def test_bad_sweeps_name_the_key(paper):
    def key_of(**kw):
        with pytest.raises(formctl.ScenarioError) as ex:
            formctl.sweep(paper, **kw)
        return [k for k, _ in ex.value.errors], str(ex.value)

    assert key_of(vary={"controller.cc": [1, 2]})[0] == ["controller.cc"]
    keys, msg = key_of(vary={"controller.gamma": [1.0, -1.0]})
    # The point is named as `formctl sweep` names it (runs.csv's value).
    assert keys == ["controller.gamma"] and "(at controller.gamma = -1)" in msg
    assert key_of(vary={"controller.c": []})[0] == ["controller.c"]
    assert key_of(vary={"simulation.mode": "sampled"})[0] == ["simulation.mode"]
    assert key_of(seeds=[1, -2])[0] == ["seeds"]
    assert key_of(seeds=range(0))[0] == ["seeds"]
    assert key_of(seeds=range(3), threads=0)[0] == ["threads"]
    # The seeds are --seeds A..B: consecutive, increasing.
    keys, msg = key_of(seeds=[3, 5])
    assert keys == ["seeds"] and "5 follows 3" in msg
    assert key_of(seeds=range(0, 10, 2))[0] == ["seeds"]
    # Values are checked as --vary checks a list.
    keys, msg = key_of(vary={"controller.c": [1.5, 1.5]})
    assert keys == ["controller.c"] and "listed twice" in msg
    assert key_of(vary={"controller.c": [1.5, float("nan")]})[0] == ["controller.c"]
    keys, msg = key_of(vary={"initial.random.seed": [1, 2]})
    assert keys == ["initial.random.seed"] and "--seeds" in msg
    star = formctl.Scenario.load(SCENARIOS / "star.toml")
    with pytest.raises(formctl.ScenarioError) as ex:
        formctl.sweep(star, seeds=range(2))
    assert [k for k, _ in ex.value.errors] == ["seeds"]


GRIDS = {
    # One numeric key, a diverging point, four seeds.
    "period": ({"simulation.period": PERIODS}, SEEDS,
               ["--vary", "simulation.period=" + ",".join(map(str, PERIODS)),
                "--seeds", f"{SEEDS.start}..{SEEDS.stop}"]),
    # A number column of an int and a float, and a word column.
    "gain-graph": ({"controller.c": [1.2, 2], "topology.preset": ["ring", "complete"]}, range(0, 2),
                   ["--vary", "controller.c=1.2,2", "--vary", "topology.preset=ring,complete",
                    "--seeds", "0..2"]),
}


@pytest.mark.parametrize("grid", sorted(GRIDS))
def test_table_is_runs_csv(cli, tmp_path, paper, grid):
    """formctl.sweep's table is the runs.csv `formctl sweep --no-plots` writes:
    the same columns in the same order, every value (wall_time_s excepted),
    and the types a CSV reader gives them."""
    vary, seeds, args = GRIDS[grid]
    subprocess.run([str(cli), "sweep", str(SCENARIOS / "paper-sampled.toml"), *args,
                    "--out", str(tmp_path), "--no-plots", "--quiet"], check=True, capture_output=True)
    with open(tmp_path / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = formctl.sweep(paper, vary=vary, seeds=seeds, as_pandas=False)
    columns = ["run", *vary, *formctl.SWEEP_COLUMNS]
    assert list(rows[0]) == columns and list(t) == columns
    assert len(rows) == len(t["run"]) == math.prod(len(v) for v in vary.values()) * len(seeds)
    parse = {
        "converged": lambda s: {"true": True, "false": False}[s],
        "winding_ok": lambda s: {"true": True, "false": False}[s],
        "diverged": lambda s: s or None,
        "topology.preset": str, "engine": str,
        "run": int, "seed": int, "steps": int,
    }
    for k, row in enumerate(rows):
        for c in columns:
            if c == "wall_time_s":
                continue
            want = parse.get(c, lambda s: float(s) if s else math.nan)(row[c])
            got = t[c][k].item() if hasattr(t[c][k], "item") else t[c][k]
            assert same(got, want) and type(got) is type(want), (k, c, got, want)
    # The DataFrame has the dtypes pandas reads runs.csv with.
    df = formctl.sweep(paper, vary=vary, seeds=seeds)
    csv_df = pd.read_csv(tmp_path / "runs.csv")
    for c in columns:
        if c != "diverged":  # None in the table, NaN for pandas' empty cells
            assert df[c].dtype == csv_df[c].dtype, (c, df[c].dtype, csv_df[c].dtype)
            if c != "wall_time_s":
                pd.testing.assert_series_equal(df[c], csv_df[c], check_names=True)


def test_the_ensemble_changes_no_number(paper):
    """The runs the ensemble engine takes (several at once, one per SIMD
    lane, the default) give the numbers of every run alone
    (ensemble=False): every column but engine and wall_time_s."""
    vary = {"simulation.period": [0.08, 0.16]}
    together = formctl.sweep(paper.with_values({"simulation.duration": 10}), vary=vary,
                             seeds=range(0, 9), as_pandas=False)
    alone = formctl.sweep(paper.with_values({"simulation.duration": 10}), vary=vary,
                          seeds=range(0, 9), as_pandas=False, ensemble=False)
    assert set(together["engine"]) == {"ensemble"} and set(alone["engine"]) == {"fast"}
    for c in together:
        if c in ("engine", "wall_time_s"):
            continue
        for a, b in zip(together[c], alone[c]):
            assert same(a, b), (c, a, b)
