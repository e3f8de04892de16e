"""The run record: one run's scenario, history and metrics, in memory (:class:`Run`) and on
disk (a run folder); one scenario flown at several levels (:class:`Comparison`); and the one
flattened naming of the metrics that every table uses (:func:`flatten_metrics`).

A run folder::

    DIR/scenario.yaml   the scenario as flown: every default filled in, ``base:`` resolved and
                        a ``formation:`` section expanded into its UAVs, graph and offsets
    DIR/history.npz     the time history at the guidance rate (schema below)
    DIR/metrics.json    the metrics, status and readings (uavform.sim.metrics.compute_metrics)
    DIR/plots/*.png     the paper's figures for this run (not written with plots=False)

``uavform run`` writes one, ``uavform compare`` one per level, ``uavform batch`` one per run
under ``histories/`` when the study keeps histories. :func:`load_run` reads any of them back as
the :class:`Run` that ``uavform.simulate`` returns.

history.npz schema. K guidance ticks, n UAVs in the scenario's order, m = n + n_obstacles
objects (the UAVs, then the obstacles). Angles are radians in the file, the simulation's own
unit; :meth:`Run.to_xarray` gives them in degrees, the unit of the scenario, the metrics and
the figures. ``axis`` is (x north, y east, h up); ``control`` is (n_g, phi, thrust).

    t               (K,)        s      time of the tick; a plant fault's tick holds the fault time
    p               (K, n, 3)   m      position in the local frame
    v               (K, n, 3)   m/s    inertial velocity
    V               (K, n)      m/s    inertial speed |v|
    gamma           (K, n)      rad    flight-path angle of v, positive climbing
    chi             (K, n)      rad    course angle of v, clockwise from north
    accel_cmd       (K, n, 3)   m/s^2  the law's acceleration command (U of (43) by default)
    accel_avoid     (K, n, 3)   m/s^2  its collision/obstacle avoidance part (NaN if the law gives none)
    n_g_raw         (K, n)      1      load factor of the inverse map (6), before saturation
    phi_raw         (K, n)      rad    bank angle of (6), before saturation
    thrust_raw      (K, n)      N      thrust of (6), before saturation
    n_g             (K, n)      1      commanded load factor, saturated
    phi             (K, n)      rad    commanded bank angle, saturated
    thrust          (K, n)      N      commanded thrust, saturated
    saturated       (K, n, 3)   bool   whether n_g, phi, thrust were clipped
    wind_along      (K, n)      m/s    wind along the velocity, as the inverse map used it
    distance        (K, n, m)   m      3-D centre distance UAV -> object, the true one (0 on the
                                       self-pairs); the simulation's, not the law's
    in_detection    (K, n, m)   bool   object within the UAV's sensor range (from its surface):
                                       what the law was allowed to see
    law_active      (K, n, m)   bool   objects the law reacted to (laws that report it only)
    nav_error_m     (K, n)      m      |navigated - true position| (sensing enabled only)
    airspeed_mps    (K, n)      m/s    airspeed (point mass, 6-DOF)
    wind_along_mps  (K, n)      m/s    wind along the velocity the point mass flew
    n_g_achieved    (K, n)      1      achieved load factor (6-DOF)
    phi_achieved    (K, n)      rad    achieved bank about the air-relative velocity (6-DOF)
    thrust_achieved (K, n)      N      achieved thrust (6-DOF)
    alpha, beta     (K, n)      rad    angle of attack, sideslip (6-DOF)
    theta           (K, n)      rad    Euler pitch angle (6-DOF)
    euler_phi       (K, n)      rad    Euler roll angle (6-DOF)
    swarm_safety, swarm_order, swarm_union, swarm_connectivity, swarm_obstacle_safety,
    swarm_velocity_correlation, swarm_collision_ratio, swarm_disconnected_fraction
                    (K,)        1      the swarm literature's per-tick metrics (SwarmLab, Vasarhelyi
                                       et al. 2018), from the arrays above (docs/metrics.md)
    swarm_obstacle_clearance_m, swarm_min_distance_m
                    (K,)        m      closest UAV-obstacle clearance, closest UAV pair
    swarm_speed_mean_mps, swarm_speed_std_mps
                    (K,)        m/s    mean and standard deviation of the UAVs' speeds
    swarm_effort_rate (K,)      m^2/s^4  sum over UAVs of |accel_cmd|^2
    swarm_propulsive_power_w (K,) W    sum over UAVs of thrust x airspeed (point mass, 6-DOF)
    uav_ids         (n,)        -      UAV ids, in the order of the uav axis
    object_labels   (m,)        -      "UAV <id>" then "obstacle <k>", in the order of the object axis
    level           ()          -      the fidelity level flown
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from uavform.errors import InputError, UavformError
from uavform.sim import atomic
from uavform.sim.swarm_metrics import ARRAYS as SWARM_ARRAYS, history_arrays as swarm_history_arrays

AXES = ("x", "y", "h")
CONTROLS = ("n_g", "phi", "thrust")
METADATA_KEYS = ("uav_ids", "object_labels", "level")
RUN_FILES = ("scenario.yaml", "history.npz", "metrics.json")
# the statuses of a run that did not fly to an outcome of its own: it raised (``error``), its
# input was refused (``invalid_input``), its law failed (``law_error``)
FAILED_STATUSES = ("error", "invalid_input", "law_error")


@dataclass(frozen=True)
class Variable:
    """One history array: its dimensions after ``time``, unit in the file, description."""

    dims: tuple[str, ...]
    units: str
    long_name: str

    @property
    def is_angle(self) -> bool:
        """Radians in the file, degrees in a Dataset."""
        return self.units == "rad"


_PER_UAV = ("uav",)
_VECTOR = ("uav", "axis")
# every array the loop or a plant logs; to_xarray refuses a name missing here, so a new
# channel cannot reach a Dataset without its unit
HISTORY_SCHEMA: dict[str, Variable] = {
    "p": Variable(_VECTOR, "m", "position (x north, y east, h up)"),
    "v": Variable(_VECTOR, "m/s", "inertial velocity"),
    "V": Variable(_PER_UAV, "m/s", "inertial speed"),
    "gamma": Variable(_PER_UAV, "rad", "flight-path angle, positive climbing"),
    "chi": Variable(_PER_UAV, "rad", "course angle, clockwise from north"),
    "accel_cmd": Variable(_VECTOR, "m/s^2", "acceleration command of the law (U of (43) by default)"),
    "accel_avoid": Variable(_VECTOR, "m/s^2", "avoidance part of the acceleration command (NaN if the law gives none)"),
    "n_g_raw": Variable(_PER_UAV, "1", "load factor of the inverse map (6) before saturation"),
    "phi_raw": Variable(_PER_UAV, "rad", "bank angle of the inverse map (6) before saturation"),
    "thrust_raw": Variable(_PER_UAV, "N", "thrust of the inverse map (6) before saturation"),
    "n_g": Variable(_PER_UAV, "1", "commanded load factor (saturated)"),
    "phi": Variable(_PER_UAV, "rad", "commanded bank angle (saturated)"),
    "thrust": Variable(_PER_UAV, "N", "commanded thrust (saturated)"),
    "saturated": Variable(("uav", "control"), "1", "control clipped by its limit (n_g, phi, thrust)"),
    "wind_along": Variable(_PER_UAV, "m/s", "wind along the velocity, as the inverse map used it"),
    "distance": Variable(("uav", "object"), "m", "3-D centre distance from the UAV to the object (true positions)"),
    "in_detection": Variable(("uav", "object"), "1", "object within the UAV's sensor range, from its surface"),
    "law_active": Variable(("uav", "object"), "1", "object the law reacted to (laws that report it)"),
    "nav_error_m": Variable(_PER_UAV, "m", "navigation error |navigated - true position|"),
    "airspeed_mps": Variable(_PER_UAV, "m/s", "airspeed"),
    "wind_along_mps": Variable(_PER_UAV, "m/s", "wind along the velocity, as the point mass flew it"),
    "n_g_achieved": Variable(_PER_UAV, "1", "achieved load factor"),
    "phi_achieved": Variable(_PER_UAV, "rad", "achieved bank angle about the air-relative velocity"),
    "thrust_achieved": Variable(_PER_UAV, "N", "achieved thrust"),
    "alpha": Variable(_PER_UAV, "rad", "angle of attack"),
    "beta": Variable(_PER_UAV, "rad", "sideslip angle"),
    "theta": Variable(_PER_UAV, "rad", "Euler pitch angle"),
    "euler_phi": Variable(_PER_UAV, "rad", "Euler roll angle"),
}
# the swarm literature's per-tick metrics, one value per tick (sim/swarm_metrics.py, docs/metrics.md)
HISTORY_SCHEMA.update({name: Variable((), unit, long_name) for name, (unit, long_name) in SWARM_ARRAYS.items()})


# --- the one flattened naming of the metrics ----------------------------------------------

def flatten_metrics(metrics: dict, omit=()) -> dict:
    """One run's metrics as flat ``name -> scalar`` (the names of comparison.csv and
    results.csv alike), leaving out the top-level keys in ``omit``:

    * a scalar keeps its key: ``min_separation_m``, ``status``
    * a section's fields: ``readings.tangent_side``, ``timing.duration_s``
    * per-UAV values (keyed by UAV id): ``min_speed_mps[2]``, ``saturation_fraction[2].n_g``
    * a vector by axis: ``final_velocity_mps[1].x``, ``.y``, ``.h``
    * per obstacle (1-based): ``obstacle_distances_m[1].clearance_m``
    * ``detection_events.count``, ``detection_events.first_time_s``
    * ``collisions.count``, ``collisions.first_entry_time_s``, ``collisions.max_penetration_m``
      (every episode stays in metrics.json: a list of episodes is no table cell)
    * ``min_separation_pair`` as ``"2-3"``
    * fault events (sim/faults.py): ``faults.events.count``, and per event k its resilience
      ``fault[k].recovered``, ``fault[k].time_to_recover_s``, ... (a UAV's end as text)

    ``provenance`` (what decided the run: :mod:`uavform.sim.provenance`) stays in metrics.json.
    """
    out = {}

    def walk(prefix, value):
        if isinstance(value, dict):
            for key, sub in value.items():
                walk(f"{prefix}[{key}]" if str(key).isdigit() else f"{prefix}.{key}", sub)
        elif isinstance(value, list) and len(value) == len(AXES) and all(isinstance(x, float) for x in value):
            for axis, x in zip(AXES, value):
                out[f"{prefix}.{axis}"] = x
        else:
            out[prefix] = value

    for key, value in metrics.items():
        if key in omit or key == "provenance":  # what decided the run, not a result: metrics.json only
            continue
        if key == "detection_events":
            out["detection_events.count"] = len(value)
            out["detection_events.first_time_s"] = value[0]["time_s"] if value else None
        elif key == "collisions":
            out["collisions.count"] = len(value)
            out["collisions.first_entry_time_s"] = min((c["entry_time_s"] for c in value), default=None)
            out["collisions.max_penetration_m"] = max((c["penetration_m"] for c in value), default=None)
        elif key == "obstacle_distances_m":
            for o in value:
                for name, x in o.items():
                    if name != "obstacle":
                        out[f"{key}[{o['obstacle']}].{name}"] = x
        elif key == "min_separation_pair":
            out[key] = None if value is None else "-".join(str(x) for x in value)
        elif key == "faults":  # the events as applied stay in metrics.json
            out["faults.events.count"] = len(value["events"])
            out["faults.failed_uav_ends.count"] = len(value["failed_uav_ends"])
        elif key == "resilience":  # one column group per fault event
            for entry in value:
                for name, x in entry.items():
                    if name in ("failed_uav_end", "healthy_uav_end"):
                        x = None if x is None else f"UAV {x['uav']} {x['status']} at {x['time_s']:.2f} s"
                    elif name == "survivors":
                        x = " ".join(str(u) for u in x)
                    out[f"fault[{entry['event']}].{name}"] = x
        else:
            walk(key, value)
    return out


_INDEXED = re.compile(r"^(?P<metric>[^\[\]]+)\[(?P<key>[^\]]+)\](?:\.(?P<field>.+))?$")


def indexed_values(row: dict, metric: str, field_name: str | None = None) -> dict[str, object]:
    """The per-UAV (or per-obstacle) values of ``metric`` in a flat row: id -> value of the
    columns ``metric[id]`` (``field_name`` None) or ``metric[id].field_name``."""
    out = {}
    for name, value in row.items():
        m = _INDEXED.match(name)
        if m and m["metric"] == metric and m["field"] == field_name:
            out[m["key"]] = value
    return out


def csv_table(columns: list[str], rows: list[dict]) -> str:
    """A CSV text of ``rows`` (dicts) in ``columns``, each cell by :func:`csv_cell` (a missing
    key empty), as the csv writer writes it: results.csv and the benchmark scorecard write
    through here. A line whose cells need no quoting (no comma, quote or line break in any:
    the line has one comma fewer than cells) is its cells joined, the others are the writer's
    (~1/3 of the time on a batch's table, whose cells are numbers and names)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    lines = []
    n = len(columns)
    for cells in itertools.chain([columns], ([v if type(v) is str else _cell_text(v) for v in map(row.get, columns)]
                                            for row in rows)):
        line = ",".join(cells)
        if n > 1 and line.count(",") == n - 1 and '"' not in line and "\n" not in line and "\r" not in line:
            lines.append(line + "\n")
        else:  # a cell the writer quotes (or a table of one column: an empty cell is quoted)
            writer.writerow(cells)
            lines.append(buf.getvalue())
            buf.seek(0)
            buf.truncate()
    return "".join(lines)


def _cell_text(value) -> str:
    """:func:`csv_cell`, with the common types first (a 10,000-run table has over a million
    cells): floats by repr (the csv writer's own text for them), None empty."""
    if value is None:
        return ""
    if type(value) is float:
        return repr(value)
    if type(value) is int:
        return str(value)
    return csv_cell(value)


def csv_cell(value) -> str:
    """A table cell: floats as ``repr`` (they read back as the same double), booleans as
    true/false, lists (a study axis's vector) as JSON, None as empty."""
    if value is None:
        return ""
    if isinstance(value, (list, tuple)):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


# --- one run ---------------------------------------------------------------------------------

@dataclass
class Run:
    """One run: the scenario flown, the fidelity level, the seed, the time history (arrays
    named as in the npz schema of :mod:`uavform.sim.record`) and the metrics. ``uavform.simulate``
    returns one; :func:`load_run` reads one back from a run folder."""

    scenario: object  # uavform.config.scenario.Scenario
    level: str
    seed: int
    history: dict[str, np.ndarray]
    metrics: dict
    # a law_error run's LawError (its cause: the law's own exception); not written to disk
    error: BaseException | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_result(cls, result) -> "Run":
        """The record of a :class:`uavform.sim.loop.RunResult`, with its metrics computed, the
        swarm metrics' per-tick arrays (``swarm_*``) added to its history, and its provenance
        (``metrics["provenance"]``, :mod:`uavform.sim.provenance`)."""
        from dataclasses import replace  # noqa: PLC0415 (start-up time, as the two below)
        from uavform.sim.metrics import compute_metrics  # noqa: PLC0415 (start-up time: the metrics' numerics)
        from uavform.sim.provenance import provenance  # noqa: PLC0415 (start-up time)
        events = result.info.get("faults", {}).get("events")
        history = {**result.history, **swarm_history_arrays(result.scenario, result.history, result.level, events)}
        metrics = compute_metrics(replace(result, history=history))
        metrics["provenance"] = provenance(result.scenario, result.level, result.seed)
        return cls(result.scenario, result.level, result.seed, history, metrics, getattr(result, "error", None))

    @property
    def status(self) -> str:
        """``ok``, or what ended the run early (``collision``, ``stall``, ...)."""
        return self.metrics.get("status", "ok")

    @property
    def status_reason(self) -> str:
        """One line saying why the run ended early; empty when it ran to its duration."""
        return self.metrics.get("status_reason", "")

    @property
    def end_time_s(self) -> float:
        """Time at which the run ended, s."""
        return float(self.metrics.get("end_time_s", self.history["t"][-1] if len(self.history["t"]) else 0.0))

    @property
    def uav_ids(self) -> list[int]:
        """UAV ids in the order of the history's UAV axis."""
        return [u.id for u in self.scenario.uavs]

    @property
    def object_labels(self) -> list[str]:
        """Labels of the history's object axis: the UAVs, then the obstacles."""
        return ([f"UAV {i}" for i in self.uav_ids]
                + [f"obstacle {k + 1}" for k in range(len(self.scenario.obstacles))])

    def __repr__(self) -> str:
        ticks = len(self.history.get("t", ()))
        reason = f" ({self.status_reason})" if self.status_reason else ""
        return (f"Run({self.scenario.name!r}, level={self.level!r}, seed={self.seed}, "
                f"{ticks} ticks to {self.end_time_s:g} s, status={self.status!r}{reason})")

    # --- on disk -------------------------------------------------------------------------
    def npz_arrays(self) -> dict[str, np.ndarray]:
        """The arrays of history.npz: the history plus the metadata of the schema."""
        arrays = dict(self.history)
        arrays["uav_ids"] = np.array(self.uav_ids)
        arrays["object_labels"] = np.array(self.object_labels)
        arrays["level"] = np.array(self.level)
        return arrays

    def files(self) -> dict[str, bytes]:
        """The run folder's files (without figures) as bytes: what a batch worker hands back."""
        buf = io.BytesIO()
        np.savez_compressed(buf, **self.npz_arrays())
        return {"scenario.yaml": yaml.safe_dump(self.scenario.to_dict(), sort_keys=False).encode(),
                "history.npz": buf.getvalue(),
                "metrics.json": (json.dumps(self.metrics, indent=2, allow_nan=True) + "\n").encode()}

    def write_into(self, folder, plots: bool = False, files: dict[str, bytes] | None = None,
                   before_metrics=None) -> None:
        """Write the run's data into an existing folder (e.g. a staging folder), from ``files``
        when they are encoded already; metrics.json last, so a folder with it is complete.
        ``before_metrics``: called just before metrics.json is written (the figures of the
        run's writer, :class:`uavform.api.Run`: the record draws none, ``plots`` must be False)."""
        if plots:
            raise UavformError("a run record writes no figures: uavform.api.Run (what uavform.simulate "
                               "returns) draws them")
        folder = Path(folder)
        files = files or self.files()
        atomic.write_bytes(folder / "scenario.yaml", files["scenario.yaml"])
        atomic.write_bytes(folder / "history.npz", files["history.npz"])
        if before_metrics is not None:
            before_metrics()
        atomic.write_bytes(folder / "metrics.json", files["metrics.json"])

    def save(self, folder, plots: bool = False, force: bool = False) -> Path:
        """Write the run folder ``folder`` atomically (built aside, renamed into place); an
        existing folder is refused unless ``force``. Returns the folder."""
        files = self.files()  # encoded before the staging folder exists: it lives only while writing
        with atomic.staged_folder(folder, force) as staging:
            self.write_into(staging, plots, files)
        return Path(folder)

    # --- labelled arrays -----------------------------------------------------------------
    def to_xarray(self):
        """The history as an ``xarray.Dataset``: dimensions ``time``, ``uav``, ``axis``,
        ``object``, ``control``; coordinates the times (s), the UAV ids, the axis names
        (x, y, h), the object labels and the control names; a ``units`` and a ``long_name``
        attribute on every variable. Angles are in degrees (``units: deg``); ``distance`` has
        NaN on the self-pairs (a UAV is no object to itself). The run's scenario name, level,
        seed and status are the Dataset's attributes. Needs ``pip install 'uavform[data]'``."""
        xr = _require("xarray")
        h = self.history
        coords = {
            "time": ("time", np.asarray(h["t"], dtype=float), {"units": "s", "long_name": "time since the start"}),
            "uav": ("uav", np.array(self.uav_ids), {"units": "1", "long_name": "UAV id"}),
            "axis": ("axis", np.array(AXES), {"units": "1", "long_name": "x north, y east, h up"}),
            "object": ("object", np.array(self.object_labels), {"units": "1", "long_name": "the UAVs, then the obstacles"}),
            "control": ("control", np.array(CONTROLS), {"units": "1", "long_name": "load factor, bank, thrust"}),
        }
        data_vars = {}
        for name, values in h.items():
            if name in ("t", *METADATA_KEYS):
                continue
            var = HISTORY_SCHEMA.get(name)
            if var is None:
                raise UavformError(f"history array {name!r} has no entry in uavform.sim.record.HISTORY_SCHEMA "
                                   f"(its dimensions and unit)")
            values = np.asarray(values)
            attrs = {"units": var.units, "long_name": var.long_name}
            if var.is_angle:
                values = np.degrees(values)
                attrs["units"] = "deg"
            if name == "distance":
                values = values.copy()
                n = len(self.uav_ids)
                values[:, np.arange(n), np.arange(n)] = np.nan
                attrs["comment"] = "NaN on the self-pairs"
            data_vars[name] = (("time", *var.dims), values, attrs)
        attrs = {"scenario": self.scenario.name, "level": self.level, "seed": int(self.seed),
                 "status": self.status, "status_reason": self.status_reason,
                 "end_time_s": self.end_time_s, "angles": "degrees (radians in history.npz)"}
        return xr.Dataset(data_vars, coords=coords, attrs=attrs)

    def to_dataframe(self):
        """The history as a ``pandas.DataFrame``, one row per (time, uav): per-UAV channels
        as columns, vectors as ``p.x``, ``p.y``, ``p.h``, the clipping flags as
        ``saturated.n_g`` ..., distances as ``distance.UAV 2``, ``distance.obstacle 1``.
        Units as in :meth:`to_xarray` (angles in degrees), listed in ``df.attrs["units"]``."""
        pd = _require("pandas")
        ds = self.to_xarray()
        n_t, n = ds.sizes["time"], ds.sizes["uav"]
        columns, units = {}, {}
        for name, var in ds.data_vars.items():
            values = var.values
            if var.dims == ("time", "uav"):
                columns[name] = values.reshape(n_t * n)
                units[name] = var.attrs["units"]
                continue
            if var.dims == ("time",):  # a swarm-wide value: the same on every UAV's row
                columns[name] = np.repeat(values, n)
                units[name] = var.attrs["units"]
                continue
            inner = var.dims[2]
            for k, label in enumerate(ds[inner].values):
                col = f"{name}.{label}"
                columns[col] = values[:, :, k].reshape(n_t * n)
                units[col] = var.attrs["units"]
        index = pd.MultiIndex.from_product([ds["time"].values, ds["uav"].values], names=["time", "uav"])
        df = pd.DataFrame(columns, index=index)
        df.attrs["units"] = units
        df.attrs.update({k: v for k, v in ds.attrs.items()})
        return df


def _require(module: str):
    import importlib  # noqa: PLC0415 (only for the optional data extra)
    try:
        return importlib.import_module(module)
    except ImportError:
        raise UavformError(f"labelled histories need {module}: pip install 'uavform[data]'") from None


def load_run(folder) -> Run:
    """Read a run folder (``uavform run``'s, a level of ``uavform compare``, or a batch's
    ``histories/<run id>/``) back into a :class:`Run`; an incomplete or foreign folder is an
    InputError naming it."""
    from uavform.config.scenario import load_scenario  # noqa: PLC0415 (start-up time: pydantic)
    folder = Path(folder)
    missing = [name for name in RUN_FILES if not (folder / name).is_file()]
    if missing:
        raise InputError(folder, "<folder>", f"a run folder with {', '.join(RUN_FILES)} (no {missing[0]})")
    scenario = load_scenario(folder / "scenario.yaml")
    try:
        metrics = json.loads((folder / "metrics.json").read_text())
        with np.load(folder / "history.npz") as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(folder, "<folder>", f"a readable run folder ({exc.__class__.__name__}: {str(exc)[:80]})") from None
    if not isinstance(metrics, dict) or "t" not in arrays:
        raise InputError(folder, "<folder>", "a run folder whose metrics.json is a mapping and history.npz has 't'")
    level = str(arrays["level"]) if "level" in arrays else str(metrics.get("model", ""))
    ids = [int(i) for i in arrays["uav_ids"]] if "uav_ids" in arrays else None
    if ids is not None and ids != [u.id for u in scenario.uavs]:
        raise InputError(folder, "<folder>", f"history.npz of the scenario's UAVs {[u.id for u in scenario.uavs]} "
                                             f"(got {ids})")
    history = {k: v for k, v in arrays.items() if k not in METADATA_KEYS}
    return Run(scenario, level, int(metrics.get("seed", scenario.seed)), history, metrics)


def decimated_history(history: dict[str, np.ndarray], every: int, sparse: dict | None = None) -> dict[str, np.ndarray]:
    """Every ``every``-th tick of a run's history (the ticks 0, K, 2K, ...: ``t`` says which),
    in the schema's order; ``sparse``: arrays logged at those ticks only, added as they are
    (an ensemble's, :class:`uavform.sim.ensemble.EnsembleRunResult`)."""
    ticks = len(history["t"])
    out = {key: value[::every] if isinstance(value, np.ndarray) and value.ndim and len(value) == ticks else value
           for key, value in history.items()}
    out.update(sparse or {})
    order = {key: k for k, key in enumerate(("t", *HISTORY_SCHEMA))}
    return dict(sorted(out.items(), key=lambda item: order.get(item[0], len(order))))


def write_files(folder, files: dict[str, bytes]) -> None:
    """Write a run folder from :meth:`Run.files` atomically (replacing a previous one)."""
    with atomic.staged_folder(folder, force=True) as staging:
        for name in RUN_FILES:  # metrics.json last
            atomic.write_bytes(staging / name, files[name])


# --- one scenario at several levels ----------------------------------------------------------

@dataclass
class Comparison:
    """One scenario flown at several fidelity levels with one seed: ``runs`` maps each level
    to its :class:`Run`, in the order flown. ``save`` writes what ``uavform compare``
    writes."""

    scenario: object
    seed: int
    runs: dict[str, Run] = field(default_factory=dict)

    def __getitem__(self, level: str) -> Run:
        return self.runs[level]

    def __iter__(self):
        return iter(self.runs.values())

    def __repr__(self) -> str:
        runs = ", ".join(f"{lv}: {r.status}" for lv, r in self.runs.items())
        return f"Comparison({self.scenario.name!r}, seed={self.seed}, {runs})"

    def metrics_table(self) -> dict[str, dict[str, object]]:
        """Flattened metric name -> {level: value}: the rows of comparison.csv."""
        flat = {lv: flatten_metrics(r.metrics) for lv, r in self.runs.items()}
        names = dict.fromkeys(k for f in flat.values() for k in f)
        return {k: {lv: flat[lv].get(k) for lv in self.runs} for k in names}

    def to_dataframe(self):
        """The metrics side by side as a ``pandas.DataFrame``: one row per flattened metric
        (the names of comparison.csv), one column per level."""
        pd = _require("pandas")
        table = self.metrics_table()
        return pd.DataFrame.from_dict(table, orient="index", columns=list(self.runs))
