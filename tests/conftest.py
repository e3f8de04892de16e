"""Shared helpers: the paper's scenario files as raw dicts and a writer for mutated copies."""

from __future__ import annotations

import copy
from pathlib import Path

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
