"""The study report's one door to a batch's files: the runs of ``results.csv`` and the kept
histories. Everything else in :mod:`uavform.reporting.study` works on :class:`Run` objects.

:func:`load_runs` reads the table into runs (each metric of :data:`METRICS` reduced to one
number); :func:`kept_record` loads a run's kept record (``uavform.sim.record.Run``);
:func:`run_scenario` gives the run's scenario (from its record, else re-expanded from the
study file).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uavform.config.study import load_study
from uavform.errors import UavformError
from uavform.sim.record import Run as Record, indexed_values, load_run


@dataclass(frozen=True)
class Metric:
    """A metric the study report shows: its column(s) in results.csv and which end is bad."""
    key: str
    label: str
    unit: str
    worse: str  # "low" or "high": which end of the distribution is the bad one
    column: str = ""  # a single results column, or
    per_uav: str = ""  # a per-UAV metric (its field), reduced over the UAVs
    field: str | None = None

    def axis_label(self) -> str:
        """'label [unit]'."""
        return f"{self.label} [{self.unit}]"


METRICS = (
    Metric("min_separation_m", "min UAV-UAV separation", "m", "low", column="min_separation_m"),
    Metric("min_obstacle_distance_m", "min UAV-obstacle distance", "m", "low", column="min_obstacle_distance_m"),
    Metric("formation_error_final_m", "final formation error", "m", "high", column="formation_error_final_m"),
    Metric("tracking_error_final_m", "final tracking error", "m", "high", column="tracking_error_final_m"),
    Metric("formation_settle_time_s", "formation settle time", "s", "high", column="formation_settle_time_s"),
    Metric("min_speed_mps", "min speed, slowest UAV", "m/s", "low", per_uav="min_speed_mps"),
    Metric("saturation_n_g", "n_g saturated, worst UAV", "fraction of ticks", "high",
           per_uav="saturation_fraction", field="n_g"),
    Metric("saturation_phi", "bank saturated, worst UAV", "fraction of ticks", "high",
           per_uav="saturation_fraction", field="phi"),
    Metric("saturation_thrust", "thrust saturated, worst UAV", "fraction of ticks", "high",
           per_uav="saturation_fraction", field="thrust"),
)
AXIS_METRICS = METRICS[:4]  # the ones plotted along every axis
# the per-law table's own columns (not drawn, so the figures of other studies stay as they are)
LAW_METRICS = (
    Metric("min_obstacle_clearance_m", "min obstacle clearance d − r − r_k", "m", "low",
           per_uav="obstacle_distances_m", field="clearance_m"),
    Metric("min_airspeed_mps", "min airspeed, slowest UAV", "m/s", "low", per_uav="min_airspeed_mps"),
    # the escape bounds of each obstacle's closest encounter (metrics.json), least over the obstacles
    Metric("escape_bound_clearance_m", "3-D escape bound, least over the obstacles", "m", "low",
           per_uav="obstacle_distances_m", field="escape_bound_clearance_m"),
    Metric("escape_bound_planar_clearance_m", "planar escape bound, least over the obstacles", "m", "low",
           per_uav="obstacle_distances_m", field="escape_bound_planar_clearance_m"),
)


BY_KEY = {m.key: m for m in METRICS + LAW_METRICS}


@dataclass
class Run:
    """One finished run of a batch: level, seed, parameters, status and metric values."""
    index: int
    run_id: str
    level: str
    seed: int
    params: dict  # param name -> the CSV text of its value
    inputs: dict  # input name -> float
    status: str
    reason: str
    end_time_s: float
    values: dict = field(default_factory=dict)  # metric key -> float (nan when absent)
    final_time_s: float = math.nan  # when the "final" values were taken (before the duration if it ended early)
    faults: dict = field(default_factory=dict)  # "fault[k].<name>" -> CSV text (runs with fault events)
    law: str = ""  # the law the run flew
    law_params: str = ""  # its params, "k = v, ..." (every default filled)
    min_speed_by_uav: dict = field(default_factory=dict)  # UAV id (str) -> its slowest speed [m/s]

    def pair_key(self):
        """Seed and parameters: what a run shares with its partners at the other levels."""
        return self.seed, tuple(sorted(self.params.items()))

    def describe(self) -> str:
        """'seed 1, gust.mean_wind_mps=6.0, law wang_xin_2013': the run in words, with the law
        it flew (and its params) in every table that names a run."""
        parts = [f"{k}={v}" for k, v in self.params.items()]
        law = f"law {self.law}" + (f" ({self.law_params})" if self.law_params else "")
        return ", ".join([f"seed {self.seed}"] + parts + [law])


def as_float(text: str) -> float:
    """A CSV cell as a float, NaN when it is empty or not a number."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _metric_value(metric: Metric, row: dict) -> float:
    if metric.column:
        return as_float(row.get(metric.column, ""))
    vals = np.array([as_float(v) for v in indexed_values(row, metric.per_uav, metric.field).values()])
    vals = vals[np.isfinite(vals)]
    if not len(vals):
        return math.nan
    return float(vals.min() if metric.worse == "low" else vals.max())


def _law_params(row: dict, columns: list[str]) -> str:
    """The law params of a results row as text (a table from before laws were pluggable has
    no law columns: the paper's law)."""
    return ", ".join(f"{c[len('law.params.'):]} = {row[c]}" for c in columns if c.startswith("law.params.") and row.get(c))


def load_runs(folder: Path) -> list[Run]:
    """Every finished run of the batch in ``folder`` (its ``results.csv``), in table order."""
    path = folder / "results.csv"
    if not path.is_file():
        raise UavformError(f"{folder}: no results.csv (run `uavform batch STUDY --out {folder}` first)")
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        columns = list(reader.fieldnames or [])
        rows = list(reader)
    missing = [c for c in ("index", "run_id", "level", "seed", "status") if c not in columns]
    if rows and missing:
        raise UavformError(f"{path}: not a batch results table (no column {missing[0]!r})")
    runs = []
    for row in rows:
        run = Run(index=int(row["index"]), run_id=row["run_id"], level=row["level"], seed=int(row["seed"]),
                  params={c[len("param."):]: row[c] for c in columns if c.startswith("param.")},
                  inputs={c[len("input."):]: as_float(row[c]) for c in columns if c.startswith("input.")},
                  status=row["status"], reason=row.get("status_reason", ""),
                  end_time_s=as_float(row.get("end_time_s", "")), final_time_s=as_float(row.get("final_time_s", "")),
                  law=row.get("law.name") or "wang_xin_2013", law_params=_law_params(row, columns))
        run.values = {m.key: _metric_value(m, row) for m in METRICS + LAW_METRICS}
        run.min_speed_by_uav = {k: as_float(v) for k, v in indexed_values(row, "min_speed_mps").items()}
        run.faults = {c: row[c] for c in row if c.startswith("fault[") and row[c] != ""}
        runs.append(run)
    return runs


def study_scenarios(manifest: dict) -> dict:
    """run id -> the run's scenario dict, re-expanded from the study file (empty if it is gone)."""
    try:
        study = load_study(manifest.get("study_file", ""))
    except (UavformError, OSError):
        return {}
    return {r.run_id: r.scenario for r in study.runs}


def kept_record(folder: Path, run: Run) -> Record | None:
    """The run's record when the batch kept it (``histories/<run id>/``), else None."""
    path = folder / "histories" / run.run_id
    return load_run(path) if (path / "metrics.json").is_file() else None


def run_scenario(record: Record | None, run: Run, manifest: dict, cache: dict) -> dict | None:
    """The run's scenario as a dict: from its kept record, else re-expanded from the study
    file (once per report, kept in ``cache``); None when neither is at hand."""
    if record is not None:
        return record.scenario.to_dict()
    if "study" not in cache:
        cache["study"] = study_scenarios(manifest)
    return cache["study"].get(run.run_id)
