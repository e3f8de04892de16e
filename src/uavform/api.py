"""The Python interface: fly a scenario, compare the levels, run a study, read results back.
Everything here is exported by the top-level package (``uavform.simulate``, ...); the
modules behind it are the implementation. See docs/api.md."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from uavform.config.scenario import Scenario, load_scenario
from uavform.config.study import Study, load_study
from uavform.errors import UavformError
from uavform.levels import LEVELS
from uavform.sim.record import Comparison, Run, load_run


def _scenario(scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario)
    raise TypeError(f"a Scenario or the path of a scenario file (got {type(scenario).__name__})")


def _level(level: str) -> str:
    if level not in LEVELS:
        raise UavformError(f"unknown fidelity level {level!r} (expected one of {', '.join(LEVELS)})")
    return level


def simulate(scenario, level: str = "point-mass", seed: int | None = None) -> Run:
    """Fly ``scenario`` (a :class:`Scenario` or a scenario file's path) at fidelity ``level``
    (``double-integrator``, ``point-mass`` or ``jsbsim``) with ``seed`` (default: the
    scenario's). Returns the :class:`Run` with its metrics; a run that ends early (collision,
    stall, ...) is a Run whose ``status`` says so, not an exception."""
    from uavform.sim.loop import simulate as fly
    sc = _scenario(scenario)
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise UavformError(f"seed: expected a non-negative integer (got {seed!r})")
    return Run.from_result(fly(sc, _level(level), seed))


def compare(scenario, levels=LEVELS, seed: int | None = None) -> Comparison:
    """Fly ``scenario`` at each of ``levels`` (default all three) with one seed. Returns the
    :class:`Comparison`; ``.save(folder)`` writes what ``uavform compare`` writes."""
    sc = _scenario(scenario)
    if isinstance(levels, str):
        levels = [levels]
    levels = [_level(lv) for lv in dict.fromkeys(levels)]
    seed = sc.seed if seed is None else seed
    return Comparison(sc, seed, {lv: simulate(sc, lv, seed) for lv in levels})


@dataclass
class StudyResults:
    """A batch folder (what ``uavform batch`` and :func:`run_study` write): the results
    table, the last call's summary, and the kept runs."""

    folder: Path

    def __post_init__(self):
        self.folder = Path(self.folder)
        if not (self.folder / "results.csv").is_file():
            raise UavformError(f"{self.folder}: no results.csv (not a finished batch folder)")

    @property
    def summary(self) -> dict:
        """The last batch call's counts and wall time (summary.json), empty if absent."""
        path = self.folder / "summary.json"
        return json.loads(path.read_text()) if path.is_file() else {}

    def to_dataframe(self):
        """results.csv as a ``pandas.DataFrame``: one row per run, columns ``index``,
        ``run_id``, ``level``, ``seed``, ``param.*``, ``input.*``, ``status`` and every
        flattened metric (docs/api.md). Needs ``pip install 'uavform[data]'``."""
        from uavform.sim.record import _require
        return _require("pandas").read_csv(self.folder / "results.csv", keep_default_na=False,
                                           na_values=[""])

    def run_ids(self) -> list[str]:
        """Ids of the runs whose record the batch kept (``keep_history: true``)."""
        folder = self.folder / "histories"
        return sorted(p.name for p in folder.iterdir() if (p / "metrics.json").is_file()) if folder.is_dir() else []

    def load_run(self, run_id: str) -> Run:
        """The kept :class:`Run` of ``run_id`` (a ``run_id`` of the table)."""
        return load_run(self.folder / "histories" / run_id)

    def report(self, worst: int = 5, plotted: int = 8) -> Path:
        """Write the fidelity-gap report (``uavform report``); returns report.md's path."""
        from uavform.reporting.study import write_report
        return write_report(self.folder, worst, plotted)


def run_study(study, out=None, workers: int | None = None, executor: str = "local",
              scheduler: str | None = None, force: bool = False) -> StudyResults:
    """Run ``study`` (a :class:`Study` or a study file's path) as ``uavform batch`` does,
    into ``out`` (default ``runs/<study name>``): resumable, one row per run in results.csv.
    Returns the :class:`StudyResults` of the folder."""
    from uavform.sim.batch import run_batch
    if not isinstance(study, Study):
        study = load_study(study)
    out = Path(out) if out is not None else Path("runs") / study.name
    run_batch(study, out, workers=workers, executor=executor, scheduler=scheduler, force=force)
    return StudyResults(out)
