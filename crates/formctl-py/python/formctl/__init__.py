"""formctl: distributed formation control with local measurements, from Python.

The exact engines of the formctl toolkit (after Wang, Li, Xia, Sun and Xie,
*Formation control for multiple agents with local measurements:
continuous-time and sampled-data-based cases*), with results as NumPy
arrays::

    import formctl
    sc = formctl.Scenario.preset("paper-sampled")      # or Scenario.load(path)
    sc2 = sc.with_values({"simulation.period": 0.05})  # the --set keys
    report = formctl.check(sc)                          # `formctl check --json`
    res = formctl.run(sc, mode="continuous")            # releases the GIL
    res.positions, res.radial_error, res.metrics        # arrays and metrics.json
    res.save("runs/x")                                  # what `formctl run` writes
    table = formctl.sweep(sc, vary={"simulation.period": [0.05, 0.1]}, seeds=range(20))

Scenario keys are documented in docs/scenario.md of the repository. Invalid
input raises ScenarioError (a ValueError) whose ``.errors`` lists every
``(key, message)``; a run that diverges does not raise: see
``res.metrics["diverged"]``.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from ._formctl import (
    RunResult,
    Scenario,
    ScenarioError,
    SimulationError,
    __version__,
    _sweep,
    check,
    known_keys,
    presets,
    run,
)

__all__ = [
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "check",
    "known_keys",
    "presets",
    "run",
    "sweep",
]

#: The columns of a sweep's table after ``run`` and the varied keys, as the
#: sweep command's ``runs.csv`` has them.
SWEEP_COLUMNS = (
    "seed",
    "converged",
    "convergence_time",
    "final_radial_error_max",
    "final_spacing_error_max",
    "min_pair_distance",
    "min_pair_t",
    "diverged",
    "diverged_t",
    "winding_ok",
    "steps",
    "engine",
    "wall_time_s",
)


def sweep(
    scenario: Scenario,
    vary: Optional[Mapping[str, Iterable[Any]]] = None,
    seeds: Optional[Iterable[int]] = None,
    threads: Optional[int] = None,
    mode: Optional[str] = None,
    as_pandas: Optional[bool] = None,
    ensemble: bool = True,
) -> Union["pandas.DataFrame", Dict[str, np.ndarray]]:  # noqa: F821
    """Runs a parameter sweep or a Monte Carlo study; one row per run.

    ``vary`` maps scenario keys (any key ``with_values`` accepts) to lists of
    values; several keys make the cartesian product, the last key varying
    fastest. ``seeds`` (``range(A, B)``, or a list of the consecutive whole
    numbers A, A + 1, ..., B - 1) repeats every grid point once per value of
    ``initial.random.seed`` (an error when the scenario has explicit initial
    positions). This is ``formctl sweep BASE --vary ... --seeds A..B``, run
    by the same code: run ``k`` is grid point ``k // S`` with seed
    ``A + k % S``, and its row is exactly what ``formctl.run`` (or
    ``formctl run --set ...``) measures for that scenario, whatever
    ``threads`` is (``None``: all cores). ``mode`` overrides
    ``simulation.mode``. Every grid point and every seed's start is
    validated before any run starts; an invalid one raises ScenarioError
    naming the key, the values and the reason.

    The columns are those of the sweep command's ``runs.csv``, with the
    types a CSV reader gives them: ``run``, one column per varied key (named
    by the key; int64 when every value is an integer, float64 when every
    value is a number, else the values as strings), ``seed``, ``converged``,
    ``convergence_time``, ``final_radial_error_max``,
    ``final_spacing_error_max``, ``min_pair_distance``, ``min_pair_t``,
    ``diverged``, ``diverged_t``, ``winding_ok``, ``steps``, ``engine``,
    ``wall_time_s``. Times that do not apply are NaN, ``diverged`` is None
    or the reason. ``engine`` says which engine ran the row: ``ensemble``
    (several runs at once, one per SIMD lane, the default for the runs it
    takes), ``fast`` or ``reference``; the ensemble gives the fast engine's
    numbers bit for bit, and ``ensemble=False`` runs every run alone.

    Returns a pandas DataFrame when pandas is installed (or
    ``as_pandas=True``), else a dict of NumPy arrays (``as_pandas=False``
    forces the dict). The GIL is released while the runs execute.
    """
    columns = _sweep(
        scenario, vary=vary, seeds=seeds, threads=threads, mode=mode, ensemble=ensemble
    )
    if as_pandas is None or as_pandas:
        try:
            import pandas
        except ImportError:
            if as_pandas:
                raise
        else:
            return pandas.DataFrame(columns)
    out: Dict[str, np.ndarray] = {}
    for name, col in columns.items():
        if isinstance(col, np.ndarray):
            out[name] = col
        else:
            out[name] = _column(col)
    return out


def _column(values: Sequence[Any]) -> np.ndarray:
    """A list as a 1-D array: typed when its entries are numbers or bools of
    one kind, else of objects (strings, None, lists)."""
    if not any(v is None or isinstance(v, str) for v in values):
        arr = np.asarray(values)
        if arr.ndim == 1 and arr.dtype != object:
            return arr
    arr = np.empty(len(values), dtype=object)
    for k, v in enumerate(values):
        arr[k] = v
    return arr

