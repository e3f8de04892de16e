"""Shared helpers: the paper's scenario files as raw dicts and a writer for mutated copies."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PAPER_FILES = {"paper_a": SCENARIOS / "paper_a.yaml", "paper_b": SCENARIOS / "paper_b.yaml"}
_RAW = {name: yaml.safe_load(path.read_text()) for name, path in PAPER_FILES.items()}


def paper_dict(name: str = "paper_a") -> dict:
    """A fresh, mutable copy of a paper scenario as plain YAML data."""
    return copy.deepcopy(_RAW[name])


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def paper_a():
    from uavform.config.scenario import load_scenario
    return load_scenario(PAPER_FILES["paper_a"])


@pytest.fixture(scope="session")
def reference_run():
    """``reference_run(name, level)``: the default law's run of paper scenario ``name`` at
    ``level`` with the scenario's seed, flown once per session and shared by every test that
    needs that flight (its history arrays are read-only: no test may change another's)."""
    from reference_digests import fly_run
    runs = {}

    def get(name: str, level: str):
        if (name, level) not in runs:
            run = fly_run(name, level)
            for array in run.history.values():
                array.setflags(write=False)
            runs[name, level] = run
        return runs[name, level]

    return get


@pytest.fixture(scope="session", autouse=True)
def _numpy_ensembles():
    """Every test flies the numpy ensemble, whether or not the compiled extra is installed (the
    suite is the same on either install); tests/test_compiled.py turns the compiled kernel on
    where it tests it. Session-wide, so that module fixtures see it too; a batch's worker
    processes and the commands a test starts inherit it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("UAVFORM_COMPILED", "0")
        yield


def run_departure(a, b, tol: float, absolute=("p", "v", "distance"), end_time_tol: float = 0.0,
                  collision_tol: float = 0.0) -> str | None:
    """Where run result ``a`` departs from ``b`` (None: nowhere). Status, reason, faulted UAV
    and tick count exactly; the end time to ``end_time_tol``; the history's keys, shapes, flags
    and NaNs exactly; the keys ``absolute`` (lengths and speeds) to ``tol`` and the rest
    (accelerations of 1e9 m/s^2 at a collision region's edge, thrusts, angles) to ``tol`` of
    their size; the collision records' numbers to ``collision_tol``, the rest exactly."""
    if (a.status, a.status_reason, a.fault_uav, len(a.history["t"])) != (
            b.status, b.status_reason, b.fault_uav, len(b.history["t"])):
        return f"status {a.status} ({a.status_reason}, {len(a.history['t'])} ticks) vs {b.status} " \
               f"({b.status_reason}, {len(b.history['t'])} ticks)"
    if abs(a.end_time_s - b.end_time_s) > end_time_tol:
        return f"end time {a.end_time_s} vs {b.end_time_s}"
    if set(a.history) != set(b.history):
        return f"history keys {sorted(set(a.history) ^ set(b.history))}"
    for key, x in b.history.items():
        y = a.history[key]
        if x.shape != y.shape:
            return f"{key} shape {y.shape} vs {x.shape}"
        if x.dtype == bool:
            if (x != y).any():
                return f"{key} differs first at t = {a.history['t'][np.flatnonzero((x != y).reshape(len(x), -1).any(1))[0]]}"
        elif (np.isnan(x) != np.isnan(y)).any():
            return f"{key} is NaN in one only"
        else:
            scale = 1.0 if key in absolute else np.maximum(1.0, np.abs(np.nan_to_num(x)))
            excess = np.nanmax(np.abs(x - y) / scale, initial=0.0)
            if excess > tol:
                return f"{key} departs by {excess:.3g} (of {tol:g})"
    ca, cb = ([c.as_dict(range(99), range(99)) for c in r.collisions] for r in (a, b))
    if len(ca) != len(cb) or any(x.keys() != y.keys() or any(
            x[k] != y[k] if not isinstance(y[k], float) or collision_tol == 0.0 else abs(x[k] - y[k]) > collision_tol
            for k in y) for x, y in zip(ca, cb)):
        return f"collisions differ: {ca} vs {cb}"
    return None
