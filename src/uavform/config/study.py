"""Study files: a base scenario and the axes to vary, expanded into a list of runs
(the format, with an example of every kind of axis: docs/studies.md).

    name: gust_sweep_b
    base: ../paper_b.yaml            # relative to the study file
    levels: [point-mass, jsbsim]     # the fidelity levels are an axis
    seeds: [1, 2, 3]                 # or {count: 10, start: 100}
    overrides: {timing: {duration_s: 60.0}}   # applied to every run
    grid:                            # explicit grid: the Cartesian product of these
      gust.mean_wind_mps: [0.0, 4.0, 8.0]
      obstacles.0.center_m: [[1546, 0, 84], [1546, 40, 84]]
      formation.n: [4, 8]            # when the scenario (or the overrides) has a formation
    cases:                           # named overrides: one more axis, "case"
      nominal: {}
      motor_2: {faults: {events: [{at_s: 30.0, uav: 2, kind: motor_failure}]}}
    samples:                         # seeded random dispersions of the initial state
      count: 20
      seed: 7
      position_sigma_m: 20.0         # per axis, per UAV
      speed_sigma_mps: 2.0
      uniform_offsets:               # uniform draws added to scenario fields (paths as in grid)
        obstacles.0.center_m: [[-250, 250], [-40, 40], [0, 0]]   # a vector: a range per component
        obstacles.0.radius_m: [-5, 10]
    keep_history: false              # true: every run's record; {every: 10}: every 10th tick of it
    refine: {metric: min_obstacle_distance_m, worst: 20, level: jsbsim}   # the worst re-flown

Runs = levels x seeds x grid points x cases x samples (one "sample" when there is no ``samples``).
A sample's offsets depend only on ``samples.seed`` and its index, so sample k starts the same
at every level, seed and grid point; their sizes go to the table as ``input.*`` columns.
Each run gets a stable id from its parameters, so a resumed batch finds its finished runs.
A grid path names a scenario field with dots; a number indexes a list (``uavs.2.speed_mps``,
from 0), and a list of UAVs or obstacles without an index is every element
(``uavs.speed_mps``); ``airframe.params.mass.ixx_factor`` names a field of the 6-DOF
airframe's parameter file (the run's XML is generated from it, see
``uavform.plants.jsbsim.polar.materialize``). Values are numbers, strings, booleans or lists of them. The fields of
a ``formation:`` section are set before it expands into UAVs, the other axes after. Every
expanded scenario is validated before the batch starts, except dispersed initial states,
which are validated per run: a sample that starts inside a collision region is a failed
run with its reason, not a broken study.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from uavform import streams
from uavform.errors import InputError
from uavform.levels import Level
from uavform.config.scenario import (GENERATED_SECTIONS, expand_formation, load_scenario_data, load_yaml,
                                     merge_scenario, resolve_path, scenario_from_dict, validate_file_model)


class _Strict(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)


class SeedRange(_Strict):
    """``seeds: {count, start}``: the consecutive seeds start, start + 1, ..."""
    count: Annotated[int, Field(ge=1, le=100000)]
    start: Annotated[int, Field(ge=0)] = 0


FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Range = Annotated[list[FiniteFloat], Field(min_length=2, max_length=2)]


class Samples(_Strict):
    """``samples:``: seeded random dispersions of every UAV's initial position and speed, and
    uniform offsets of any numeric scenario field (an obstacle's place or size)."""
    count: Annotated[int, Field(ge=1, le=100000)]
    seed: Annotated[int, Field(ge=0)] = 0
    position_sigma_m: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    speed_sigma_mps: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    # path -> [low, high] (a number) or a [low, high] per component (a vector): the offset
    # drawn uniformly and added to the field's value
    uniform_offsets: dict[Annotated[str, Field(min_length=1)], Range | Annotated[list[Range], Field(min_length=1)]] = {}


WORST_IS = ("lowest", "highest")
# the metrics of which the lowest value is the worst, by the words in their names (the
# others: the highest), when a study's refine does not say
LOW_IS_WORST_WORDS = ("clearance", "distance", "separation", "margin", "min_", "delivery")


class Refine(_Strict):
    """``refine: {metric, worst, level}``: after the batch, the ``worst`` runs by ``metric`` (a
    column of results.csv) are flown again at ``level`` (the 6-DOF by default) and set beside
    their idealized twins (see :func:`uavform.sim.batch.refine_batch`)."""
    metric: Annotated[str, Field(min_length=1)]
    worst: Annotated[int, Field(ge=1, le=10000)]
    level: Level = "jsbsim"
    worst_is: Literal["lowest", "highest"] | None = None  # None: by the metric's name (worst_direction)

    def direction(self) -> str:
        """``lowest`` or ``highest``: which end of the metric is the worst."""
        return self.worst_is or worst_direction(self.metric)


def worst_direction(metric: str) -> str:
    """Which end of ``metric`` is the worst when a study does not say: the lowest for a
    clearance, distance, separation, margin or minimum; the highest otherwise (an error)."""
    return "lowest" if any(word in metric for word in LOW_IS_WORST_WORDS) else "highest"


class KeepHistory(_Strict):
    """``keep_history: {every: K}``: every run's record kept with every K-th tick of its
    history (the ticks 0, K, 2K, ...); its metrics are still those of every tick."""
    every: Annotated[int, Field(ge=1, le=100000)]


class StudyFile(_Strict):
    """The schema of a study file (see docs/studies.md)."""
    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    base: Annotated[str, Field(min_length=1)]
    levels: Annotated[list[Level], Field(min_length=1)]
    seeds: Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)] | SeedRange | None = None
    overrides: dict = {}
    # values are checked by _check_grid_values: a union type here would put the validator's
    # member names in the error's field path
    grid: dict[str, Annotated[list, Field(min_length=1)]] = {}
    # named sets of overrides (merged onto each grid point): one more axis, "case", whose
    # values are names (a list of fault events reads badly as a table cell)
    cases: dict[Annotated[str, Field(min_length=1)], dict] = {}
    samples: Samples | None = None
    keep_history: bool | KeepHistory = False
    refine: Refine | None = None


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: everything a worker needs, picklable (no JSBSim objects)."""

    index: int
    run_id: str
    level: str
    seed: int
    params: dict  # axis name -> value, for the results table
    scenario: dict  # the run's scenario as a plain dict (validated in the worker)
    source: str
    keep_history: bool
    inputs: dict = field(default_factory=dict)  # derived from the params (sample offset sizes)
    history_every: int = 1  # the kept history's ticks: every one, or every K-th (keep_history: {every: K})

    def digest(self) -> str:
        """What the run computes: a folder whose runs have other digests holds another study
        (the id alone does not see edits to the base scenario or the overrides). The same digest
        as its provenance's ``scenario_sha256`` (``uavform.sim.provenance.scenario_digest``):
        a batch forms it once for both."""
        key = json.dumps({"level": self.level, "seed": self.seed, "scenario": self.scenario}, sort_keys=True)
        return hashlib.sha256(key.encode()).hexdigest()[:16]


@dataclass
class Study:
    """An expanded study: its name, its file and its runs (in run order)."""

    name: str
    path: Path
    runs: list[RunSpec]
    refine: Refine | None = None  # the worst runs to fly again at another level, if asked


def _dotted(path: str) -> str:
    """``uavs[2].speed_mps`` -> ``uavs.2.speed_mps``: both spellings name one field."""
    return re.sub(r"\[(\d+)\]", r".\1", path)


def _set_path(data: dict, path: str, value, source, field: str) -> None:
    """Set the scenario field ``path`` (dots; a number indexes a list; a list of UAVs or
    obstacles without an index is every element) to a copy of ``value``."""
    parts = _dotted(path).split(".")
    if parts[:2] == ["airframe", "params"] and len(parts) > 2:
        # a field of the airframe's parameter file: the rest of the path is its key
        section = data.setdefault("airframe", {})
        if not isinstance(section, dict):
            raise InputError(source, field, "a scenario whose 'airframe' is a mapping")
        section["params"] = {**section.get("params", {}), ".".join(parts[2:]): copy.deepcopy(value)}
        return
    node, name = data, None
    for k, part in enumerate(parts):
        last = k == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit():
                if node and all(isinstance(item, dict) for item in node):  # every UAV / obstacle
                    for item in node:
                        _set_path(item, ".".join(parts[k:]), value, source, field)
                    return
                raise InputError(source, field, f"a path to a scenario field (no section '{name}' in '{path}')")
            index = int(part)
            if index >= len(node):
                raise InputError(source, field, f"a path to a scenario field ('{name}' has {len(node)} "
                                                f"elements, no element {index}, in '{path}')")
        elif last or isinstance(node.get(part), (dict, list)):
            index = part
        else:
            raise InputError(source, field, f"a path to a scenario field (no section '{part}' in '{path}')")
        if last:
            node[index] = copy.deepcopy(value)  # an unknown field name is caught when the scenario is validated
            return
        node, name = node[index], part


def _check_grid_values(grid: dict, source) -> None:
    """Grid values are numbers, strings, booleans, or lists of them (a vector, a list of vectors)."""
    def plain(value) -> bool:
        if isinstance(value, list):
            return all(plain(v) for v in value)
        if isinstance(value, float):
            return math.isfinite(value)
        return isinstance(value, (bool, int, str))

    for axis, values in grid.items():
        for k, value in enumerate(values):
            if not plain(value):
                got = repr(value)
                raise InputError(source, f"grid.{axis}", f"values that are finite numbers, strings, booleans or "
                                                         f"lists of them (got {got[:60]} at position {k})")


def _run_id(level: str, seed: int, params: dict) -> str:
    key = json.dumps({"level": level, "seed": seed, "params": params}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def _blamed_axis(axes: list[str], field: str) -> str:
    """The grid axis a scenario error points at ('uavs[2].speed_mps' -> 'uavs.speed_mps' or
    'uavs.2.speed_mps'), or the whole grid when the error is about a combination of fields."""
    dotted = _dotted(field)
    plain = re.sub(r"\.\d+(?=\.|$)", "", dotted)
    hits = [a for a in axes
            if any(f == _dotted(a) or f.startswith(_dotted(a) + ".") for f in (dotted, plain))]
    return hits[0] if len(hits) == 1 else "<point>"


def _point_error(path, axes: list[str], values: dict, exc: InputError) -> InputError:
    return InputError(path, f"grid.{_blamed_axis(axes, exc.field)}",
                      f"{exc.expected} [scenario field '{exc.field}' at grid point {values}]")


def _get_path(data: dict, path: str, source, field: str):
    """The value of the scenario field ``path`` (dots; a number indexes a list)."""
    node = data
    for part in _dotted(path).split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            raise InputError(source, field, f"a path to a numeric scenario field (no '{part}' in '{path}')")
    return node


def _uniform_offsets(data: dict, samples: Samples, k: int, source) -> dict:
    """Add sample ``k``'s uniform offsets to ``data`` in place; returns them for the table
    (``<path>`` for a number, ``<path>.<component>`` for a vector)."""
    rng = streams.generator("study_uniform_offsets", samples.seed, k)
    drawn = {}
    for path, ranges in samples.uniform_offsets.items():
        field = f"samples.uniform_offsets.{path}"
        value = _get_path(data, path, source, field)
        vector = isinstance(ranges[0], list)
        rows = ranges if vector else [ranges]
        values = value if vector else [value]
        if (not isinstance(values, list) or len(values) != len(rows)
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in values)):
            want = f"a vector of {len(rows)} numbers" if vector else "a number"
            raise InputError(source, field, f"a path to {want}, as its ranges give (got {values!r})")
        for lo, hi in rows:
            if lo > hi:
                raise InputError(source, field, f"ranges [low, high] with low <= high (got [{lo}, {hi}])")
        offsets = [float(rng.uniform(lo, hi)) if hi > lo else float(lo) for lo, hi in rows]
        moved = [float(x + d) for x, d in zip(values, offsets)]
        _set_path(data, path, moved if vector else moved[0], source, field)
        drawn.update({f"{path}.{j}": d for j, d in enumerate(offsets)} if vector else {path: offsets[0]})
    return drawn


def _disperse(data: dict, samples: Samples, k: int, source=None) -> tuple[dict, dict]:
    """Sample ``k``: the same offsets at every grid point, seed and level (paired runs).
    Returns the dispersed scenario and the offsets' sizes (RMS over UAVs) for the table,
    with the uniform offsets drawn."""
    rng = streams.generator("study_samples", samples.seed, k)
    out = copy.deepcopy(data)
    dps, dvs = [], []
    for uav in out["uavs"]:
        dp = rng.normal(0.0, samples.position_sigma_m, 3)
        dv = rng.normal(0.0, samples.speed_sigma_mps)
        uav["position_m"] = [float(a + b) for a, b in zip(uav["position_m"], dp)]
        uav["speed_mps"] = float(uav["speed_mps"] + dv)
        dps.append(float(dp @ dp))
        dvs.append(float(dv * dv))
    sizes = {"position_offset_rms_m": float(np.sqrt(np.mean(dps))),
             "speed_offset_rms_mps": float(np.sqrt(np.mean(dvs)))}
    if samples.uniform_offsets:
        sizes.update({f"offset.{name}": value for name, value in _uniform_offsets(out, samples, k, source).items()})
    return out, sizes


def load_study(path) -> Study:
    """Read, validate and expand a study file into its runs; bad input is an InputError
    naming the file (the study's or its base scenario's) and the field."""
    path = Path(path)
    spec = validate_file_model(StudyFile, load_yaml(path), path, "study")
    base_path = resolve_path(path, spec.base, "base")
    raw = load_scenario_data(base_path)
    base = scenario_from_dict(raw, base_path).to_dict()  # validated, every default filled in
    if "formation" in raw:  # kept unexpanded, so that its fields can be study axes
        base = {k: v for k, v in base.items() if k not in GENERATED_SECTIONS} | {"formation": raw["formation"]}
    base = merge_scenario(base, spec.overrides)
    source = f"{path} (base {base_path.name})"
    scenario_from_dict(base, f"{path}: overrides")

    if spec.seeds is None:
        seeds = [int(base["seed"])]
    elif isinstance(spec.seeds, SeedRange):
        seeds = list(range(spec.seeds.start, spec.seeds.start + spec.seeds.count))
    else:
        seeds = list(spec.seeds)
    if len(set(spec.levels)) != len(spec.levels):
        raise InputError(path, "levels", f"distinct levels (got {spec.levels})")
    if "seed" in spec.grid:  # the study's seeds set it per run
        raise InputError(path, "grid.seed", "a scenario field other than seed (vary it with 'seeds')")
    if len(set(seeds)) != len(seeds):
        raise InputError(path, "seeds", f"distinct seeds (got {seeds})")
    _check_grid_values(spec.grid, path)
    axes = list(spec.grid)
    for axis in axes:  # a repeated value would give two runs one id
        values = [json.dumps(v) for v in spec.grid[axis]]
        if len(set(values)) != len(values):
            raise InputError(path, f"grid.{axis}", f"distinct values (got {spec.grid[axis]})")
    points = list(itertools.product(*(spec.grid[a] for a in axes)))
    if (len(spec.levels) * len(seeds) * len(points) * max(1, len(spec.cases))
            * (spec.samples.count if spec.samples else 1) > 1_000_000):
        raise InputError(path, "grid", "at most 1,000,000 runs in one study")

    if "case" in spec.grid:
        raise InputError(path, "grid.case", "a scenario field (the name 'case' is the axis of 'cases')")
    if spec.samples and spec.samples.uniform_offsets:  # a bad path fails before the batch starts
        _uniform_offsets(copy.deepcopy(base), spec.samples, 0, path)
    grid_scenarios = []
    # a formation's fields are set before it expands into UAVs, the other axes after; a case's
    # overrides last
    generator_axes = [a for a in axes if _dotted(a).split(".")[0] == "formation"]
    cases = list(spec.cases.items()) or [(None, {})]
    for point in points:
        for case, case_overrides in cases:
            data = copy.deepcopy(base)
            values = dict(zip(axes, point))
            where = values if case is None else {**values, "case": case}
            for axis in generator_axes:
                _set_path(data, axis, values[axis], path, f"grid.{axis}")
            try:
                data = expand_formation(data, path)
            except InputError as exc:
                raise _point_error(path, axes, where, exc) from None
            for axis in axes:
                if axis not in generator_axes:
                    _set_path(data, axis, values[axis], path, f"grid.{axis}")
            data = merge_scenario(data, case_overrides)
            try:
                scenario_from_dict(data, path)
            except InputError as exc:
                if case is not None and _blamed_axis(axes, exc.field) == "<point>":
                    raise InputError(path, f"cases.{case}", f"{exc.expected} [scenario field '{exc.field}' "
                                     f"at grid point {where}]") from None
                raise _point_error(path, axes, where, exc) from None
            grid_scenarios.append((where, data))

    runs = []
    keep = spec.keep_history
    every = keep.every if isinstance(keep, KeepHistory) else 1
    sample_ids = range(spec.samples.count) if spec.samples else [None]
    for level, seed, (params, data), sample in itertools.product(spec.levels, seeds, grid_scenarios, sample_ids):
        run_params = dict(params)
        scenario, inputs = data, {}
        if sample is not None:
            run_params["sample"] = sample
            scenario, inputs = _disperse(data, spec.samples, sample, path)
        scenario = {**scenario, "seed": seed}
        runs.append(RunSpec(index=len(runs), run_id=_run_id(level, seed, run_params), level=level,
                            seed=seed, params=run_params, scenario=scenario, source=source,
                            keep_history=bool(keep), inputs=inputs, history_every=every))
    return Study(name=spec.name, path=path, runs=runs, refine=spec.refine)
