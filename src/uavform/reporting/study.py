"""``uavform report DIR``: the fidelity-gap report of a batch (see :mod:`uavform.sim.batch`).

Reads ``DIR/results.csv`` and ``DIR/study.json`` and writes

    DIR/report.md                 the report: statuses, per-level distributions, paired gaps,
                                  the gaps along each study axis, the worst runs
    DIR/report/*.png              its figures
    DIR/report/runs/<id>/*.png    the worst runs' top view, distances and controls (when the
                                  batch kept histories; ``uavform run`` on the scenario gives all)
    DIR/report/scenarios/<id>.yaml  the worst runs' scenarios, to re-fly one with ``uavform run``

Runs are paired across levels by seed and parameters (a sample index is a parameter, so a
Monte Carlo sample is paired with itself); a gap is ``level - baseline`` for the neighbouring
levels jsbsim - point-mass and point-mass - double-integrator. A run that faulted (collision,
stall, ...) keeps its metrics up to the fault, so its "final" values are those at the fault
time; the status tables say which runs those are. The report folder is built aside and
renamed into place, and report.md is written atomically after it.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from uavform.sim import atomic
from uavform.errors import UavformError
from uavform.levels import GAP_PAIRS, LEVEL_COLORS, LEVELS as LEVEL_ORDER
from uavform.reporting.figures import new_figure, save
from uavform.reporting.format import difference, number
from uavform.sim.record import Run as Record, indexed_values, load_run

GAP_COLORS = {pair: LEVEL_COLORS[pair[0]] for pair in GAP_PAIRS}  # a gap in its more faithful level's colour
MAX_DISCRETE_VALUES = 12  # an axis with more distinct values is plotted as a scatter
# per-run figures of the worst runs: file name -> link text
RUN_FIGURES = {"top_view.png": "top view", "distances_uav.png": "UAV distances",
               "distances_obstacles.png": "obstacle distances", "controls.png": "controls"}


@dataclass(frozen=True)
class Metric:
    key: str
    label: str
    unit: str
    worse: str  # "low" or "high": which end of the distribution is the bad one
    column: str = ""  # a single results column, or
    per_uav: str = ""  # a per-UAV metric (its field), reduced over the UAVs
    field: str | None = None

    def axis_label(self) -> str:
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
BY_KEY = {m.key: m for m in METRICS}


@dataclass
class Run:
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

    def pair_key(self):
        return self.seed, tuple(sorted(self.params.items()))

    def describe(self) -> str:
        parts = [f"{k}={v}" for k, v in self.params.items()]
        return ", ".join([f"seed {self.seed}"] + parts)


def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _metric_value(metric: Metric, row: dict) -> float:
    if metric.column:
        return _float(row.get(metric.column, ""))
    vals = np.array([_float(v) for v in indexed_values(row, metric.per_uav, metric.field).values()])
    vals = vals[np.isfinite(vals)]
    if not len(vals):
        return math.nan
    return float(vals.min() if metric.worse == "low" else vals.max())


def load_runs(folder: Path) -> list[Run]:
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
                  inputs={c[len("input."):]: _float(row[c]) for c in columns if c.startswith("input.")},
                  status=row["status"], reason=row.get("status_reason", ""),
                  end_time_s=_float(row.get("end_time_s", "")), final_time_s=_float(row.get("final_time_s", "")))
        run.values = {m.key: _metric_value(m, row) for m in METRICS}
        run.faults = {c: row[c] for c in row if c.startswith("fault[") and row[c] != ""}
        runs.append(run)
    return runs


def _levels(runs: list[Run]) -> list[str]:
    present = {r.level for r in runs}
    return [lv for lv in LEVEL_ORDER if lv in present] + sorted(present - set(LEVEL_ORDER))


def _fmt(x) -> str:
    if isinstance(x, str):
        return x
    if x is None or not math.isfinite(x):
        return "–"
    return number(x, 4)


def _md_table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _finite(values) -> np.ndarray:
    a = np.asarray(list(values), dtype=float)
    return a[np.isfinite(a)]


def _stats(values) -> list:
    a = _finite(values)
    if not len(a):
        return [0] + [math.nan] * 6
    return [len(a), a.min(), np.percentile(a, 5), np.median(a), a.mean(), np.percentile(a, 95), a.max()]


# --- pairing -------------------------------------------------------------------------------

def paired(runs: list[Run], level: str, baseline: str) -> list[tuple[Run, Run]]:
    """(run at ``level``, the same seed and parameters at ``baseline``), in run order."""
    base = {r.pair_key(): r for r in runs if r.level == baseline}
    return [(r, base[r.pair_key()]) for r in runs if r.level == level and r.pair_key() in base]


def gap(pair: tuple[Run, Run], key: str) -> float:
    """The run's metric minus its partner's, 0 where they agree to float noise (both levels
    start at the same speed, read back through different unit conversions)."""
    return difference(pair[0].values[key], pair[1].values[key])


def _gap_pairs(runs: list[Run]) -> dict:
    out = {}
    for level, baseline in GAP_PAIRS:
        pairs = paired(runs, level, baseline)
        if pairs:
            out[(level, baseline)] = pairs
    return out


def _pair_name(pair) -> str:
    return f"{pair[0]} − {pair[1]}"


# --- axes ----------------------------------------------------------------------------------

@dataclass
class Axis:
    name: str  # the column name without its prefix
    kind: str  # "param" or "input"
    discrete: bool
    numeric: bool

    def value(self, run: Run):
        text_or_float = run.params.get(self.name) if self.kind == "param" else run.inputs.get(self.name)
        return _float(text_or_float) if self.numeric else text_or_float

    def label(self) -> str:
        unit = re.search(r"_(m|mps|s|deg|n|kg)$", self.name.split(".")[-1])
        names = {"m": "m", "mps": "m/s", "s": "s", "deg": "deg", "n": "N", "kg": "kg"}
        return f"{self.name} [{names[unit.group(1)]}]" if unit else self.name


def study_axes(runs: list[Run]) -> list[Axis]:
    """The grid parameters that vary, and the sample offset sizes (a sample index is not an axis)."""
    axes = []
    names = list(runs[0].params) if runs else []
    for name in names:
        if name == "sample":
            continue
        values = {r.params[name] for r in runs}
        if len(values) < 2:
            continue
        numeric = all(math.isfinite(_float(v)) for v in values)
        axes.append(Axis(name, "param", discrete=len(values) <= MAX_DISCRETE_VALUES, numeric=numeric))
    for name in (runs[0].inputs if runs else {}):
        axes.append(Axis(name, "input", discrete=False, numeric=True))
    return axes


def _axis_values(axis: Axis, runs: list[Run]) -> list:
    values = {axis.value(r) for r in runs}
    return sorted(values) if axis.numeric else sorted(values, key=str)


# --- figures -------------------------------------------------------------------------------

def _box(ax, groups: list[np.ndarray], labels: list[str], colors: list[str]) -> None:
    keep = [(g, lab, c) for g, lab, c in zip(groups, labels, colors) if len(g)]
    if not keep:
        ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes, color="gray")
        ax.set_xticks([])
        return
    pos = np.arange(len(keep))
    bp = ax.boxplot([g for g, _, _ in keep], positions=pos, widths=0.6, patch_artist=True,
                    flierprops={"markersize": 3})
    for patch, (_, _, c) in zip(bp["boxes"], keep):
        patch.set_facecolor(c)
        patch.set_alpha(0.45)
    for p, (g, _, c) in zip(pos, keep):  # every run shown, the box alone hides small samples
        jitter = np.linspace(-0.15, 0.15, len(g)) if len(g) > 1 else np.zeros(1)
        ax.plot(p + jitter, g, ".", color=c, ms=3, alpha=0.7)
    ax.set_xticks(pos, [lab for _, lab, _ in keep], fontsize=8)


def _plain_y(ax) -> None:
    """Call after plotting: y ticks without an offset or scientific notation, and a set of
    values that is flat (constant up to rounding) gets a range around it instead of matplotlib
    zooming into the rounding noise."""
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    lo, hi = ax.dataLim.intervaly
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return
    scale = max(1.0, abs(lo), abs(hi))
    if hi - lo < 1e-6 * scale:
        mid, half = 0.5 * (lo + hi), max(0.01 * abs(0.5 * (lo + hi)), 0.01)
        ax.set_ylim(mid - half, mid + half)


def _grid_figure(n: int, ncols: int = 3, panel=(4.6, 3.4)):
    nrows = math.ceil(n / ncols)
    fig = new_figure(figsize=(panel[0] * ncols, panel[1] * nrows))
    axs = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    for ax in axs[n:]:
        ax.set_visible(False)
    return fig, axs[:n]


def fig_distributions(runs: list[Run], levels: list[str], path: Path, study: str) -> Path:
    fig, axs = _grid_figure(len(METRICS))
    for ax, m in zip(axs, METRICS):
        groups = [_finite(r.values[m.key] for r in runs if r.level == lv) for lv in levels]
        _box(ax, groups, levels, [LEVEL_COLORS.get(lv, "gray") for lv in levels])
        ax.set_title(m.label, fontsize=10)
        ax.set_ylabel(f"[{m.unit}]")
        ax.grid(True, axis="y", alpha=0.3)
        _plain_y(ax)
    fig.suptitle(f"{study}: key metrics per fidelity level (every run; faulted runs up to their fault)",
                 fontsize=11)
    return save(fig, path)


def fig_gaps(gaps: dict, path: Path, study: str) -> Path:
    fig, axs = _grid_figure(len(METRICS))
    names = list(gaps)
    for ax, m in zip(axs, METRICS):
        groups = [_finite(gap(p, m.key) for p in gaps[pn]) for pn in names]
        _box(ax, groups, [_pair_name(pn) for pn in names], [GAP_COLORS.get(pn, "gray") for pn in names])
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_title(f"Δ {m.label}", fontsize=10)
        ax.set_ylabel(f"Δ [{m.unit}]")
        ax.grid(True, axis="y", alpha=0.3)
        _plain_y(ax)
    fig.suptitle(f"{study}: paired gap per run (same seed and parameters), level − baseline", fontsize=11)
    return save(fig, path)


def _along(ax, axis: Axis, xs: list, items: list[tuple[object, float]], color: str, shift: float,
           label: str) -> None:
    """Plot (axis value, y) items: every point, plus the median per value for a discrete axis."""
    if axis.discrete:
        pos = {v: k for k, v in enumerate(xs)}
        px = np.array([pos[x] + shift for x, _ in items])
        py = np.array([y for _, y in items])
        ax.plot(px, py, ".", color=color, ms=4, alpha=0.5)
        med = [np.median(_finite(y for x, y in items if x == v)) if len(_finite(y for x, y in items if x == v))
               else np.nan for v in xs]
        ax.plot(np.arange(len(xs)) + shift, med, "-o", color=color, ms=5, lw=1.6, label=f"{label} (median)")
        ax.set_xticks(np.arange(len(xs)), [_fmt(v) if not isinstance(v, str) else v for v in xs])
    else:
        ax.plot([x for x, _ in items], [y for _, y in items], ".", color=color, ms=5, alpha=0.7, label=label)


def fig_axis(axis: Axis, runs: list[Run], levels: list[str], gaps: dict, path: Path, study: str) -> Path:
    ncols = len(AXIS_METRICS)
    nrows = 2 if gaps else 1
    fig = new_figure(figsize=(4.4 * ncols, 3.6 * nrows))
    axs = np.array(fig.subplots(nrows, ncols)).reshape(nrows, ncols)
    xs = _axis_values(axis, runs)
    for c, m in enumerate(AXIS_METRICS):
        ax = axs[0, c]
        for k, lv in enumerate(levels):
            shift = (k - (len(levels) - 1) / 2) * 0.08 if axis.discrete else 0.0
            items = [(axis.value(r), r.values[m.key]) for r in runs if r.level == lv]
            _along(ax, axis, xs, items, LEVEL_COLORS.get(lv, "gray"), shift, lv)
        ax.set_title(m.label, fontsize=10)
        ax.set_ylabel(m.axis_label())
        ax.set_xlabel(axis.label())
        ax.grid(True, alpha=0.3)
        _plain_y(ax)
        if c == 0:
            ax.legend(fontsize=7)
        if gaps:
            ax = axs[1, c]
            for k, (pn, pairs) in enumerate(gaps.items()):
                shift = (k - (len(gaps) - 1) / 2) * 0.08 if axis.discrete else 0.0
                items = [(axis.value(p[0]), gap(p, m.key)) for p in pairs]
                _along(ax, axis, xs, items, GAP_COLORS.get(pn, "gray"), shift, _pair_name(pn))
            ax.axhline(0.0, color="black", lw=0.8)
            ax.set_title(f"gap: Δ {m.label}", fontsize=10)
            ax.set_ylabel(f"Δ [{m.unit}]")
            ax.set_xlabel(axis.label())
            ax.grid(True, alpha=0.3)
            _plain_y(ax)
            if c == 0:
                ax.legend(fontsize=7)
    if any(isinstance(x, str) for x in xs) and sum(len(str(x)) for x in xs) > 40:
        for ax in axs.flat:  # long names (cases) would run into each other: slant them
            for tick in ax.get_xticklabels():
                tick.set(rotation=40, ha="right", fontsize=8)
    others = "the other axes and the seeds" if axis.discrete else "everything else"
    fig.suptitle(f"{study}: metrics and paired gaps against {axis.name} (points: runs over {others})",
                 fontsize=11)
    return save(fig, path)


# --- worst runs ----------------------------------------------------------------------------

def worst_lists(runs: list[Run], gaps: dict, n: int) -> list[tuple[str, list[tuple[Run, float]]]]:
    """(title, [(run, value)]) for each criterion, worst first."""
    out = []
    for key in ("min_separation_m", "min_obstacle_distance_m", "formation_error_final_m", "tracking_error_final_m"):
        m = BY_KEY[key]
        items = [(r, r.values[key]) for r in runs if math.isfinite(r.values[key])]
        items.sort(key=lambda it: it[1], reverse=m.worse == "high")
        word = "smallest" if m.worse == "low" else "largest"
        out.append((f"{word} {m.label} [{m.unit}]", items[:n]))
    for pn, pairs in gaps.items():
        for key in ("min_separation_m", "min_obstacle_distance_m"):
            items = [(p[0], gap(p, key)) for p in pairs if math.isfinite(gap(p, key))]
            items.sort(key=lambda it: -abs(it[1]))
            out.append((f"largest |Δ {BY_KEY[key].label}|, {_pair_name(pn)} [m] (the {pn[0]} run)", items[:n]))
    return out


def _study_scenarios(manifest: dict) -> dict:
    """run id -> the run's scenario dict, re-expanded from the study file (empty if it is gone)."""
    from uavform.config.study import load_study
    try:
        study = load_study(manifest.get("study_file", ""))
    except (UavformError, OSError):
        return {}
    return {r.run_id: r.scenario for r in study.runs}


def _kept_record(folder: Path, run: Run) -> Record | None:
    """The run's record when the batch kept it (``histories/<run id>/``)."""
    path = folder / "histories" / run.run_id
    return load_run(path) if (path / "metrics.json").is_file() else None


def run_plots(record: Record, run: Run, staging: Path) -> list[Path]:
    """The key figures of one run from its kept record, into staging/runs/<id>/; only these
    few are kept so a committed report stays small."""
    from uavform.reporting.figures import plot_run
    target = staging / "runs" / run.run_id
    target.mkdir(parents=True, exist_ok=True)
    kept = []
    with tempfile.TemporaryDirectory(dir=staging) as tmp:
        made = {p.name: p for p in plot_run(record.scenario, record.history, record.metrics, tmp)}
        for name in RUN_FIGURES:
            if name in made:
                os.replace(made[name], target / name)
                kept.append(target / name)
    return kept


# --- the report ----------------------------------------------------------------------------

def _rel(path: Path, folder: Path) -> str:
    return path.relative_to(folder).as_posix()


def _image(path: Path, folder: Path, alt: str) -> str:
    return f"![{alt}]({_rel(path, folder)})\n"


def _shown(path) -> str:
    """A path as the report shows it: relative to the working directory when inside it, so a
    kept report names the repository's files rather than one machine's."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def write_report(folder, worst: int = 5, plotted: int = 8) -> Path:
    """Write DIR/report.md and DIR/report/; returns the report's path."""
    folder = Path(folder)
    runs = load_runs(folder)
    manifest_path = folder / "study.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    name = manifest.get("name", folder.name)
    expected = len(manifest.get("runs", [])) or len(runs)
    levels = _levels(runs)
    gaps = _gap_pairs(runs)
    axes = study_axes(runs)
    final = folder / "report"
    md = [f"# Fidelity-gap report: {name}\n"]
    with atomic.staged_folder(final, force=True) as staging:
        def local(p: Path) -> Path:  # a staged file's final path, for the links
            return final / p.relative_to(staging)

        md.append(f"Batch folder `{_shown(folder)}`; study file `{_shown(manifest.get('study_file', '?'))}`. "
                  f"{len(runs)} of {expected} runs in `results.csv`"
                  + (f" (**{expected - len(runs)} missing: the batch did not finish**; rerun the same "
                     f"`uavform batch` command to resume)" if len(runs) < expected else "") + ".\n")
        summary = folder / "summary.json"
        if summary.is_file():
            s = json.loads(summary.read_text())
            md.append(f"Last `uavform batch` call: {s['done']} runs flown, {s['skipped']} already done, "
                      f"wall {s['wall_time_s']:.1f} s.\n")
        md.append(f"Levels: {', '.join(levels) or 'none'}. Axes: "
                  + (", ".join(f"`{a.name}` ({len(_axis_values(a, runs))} values)" if a.discrete
                               else f"`{a.kind}.{a.name}` (continuous)" for a in axes) or "none")
                  + f"; seeds: {', '.join(str(s) for s in sorted({r.seed for r in runs}))}.\n")
        if not runs:
            md.append("No finished runs: nothing to report.\n")
        else:
            md += _status_section(runs, levels)
            md += _distribution_section(runs, levels, staging, local, folder, name)
            md += _gap_section(gaps, staging, local, folder, name)
            md += _faults_section(runs, levels)
            md += _axes_section(axes, runs, levels, gaps, staging, local, folder, name)
            md += _worst_section(runs, gaps, worst, plotted, manifest, staging, local, folder)
    report = folder / "report.md"
    atomic.write_text(report, "\n".join(md))
    return report


def _status_section(runs, levels) -> list[str]:
    statuses = sorted({r.status for r in runs}, key=lambda s: (s != "ok", s))
    rows = [[lv] + [str(sum(1 for r in runs if r.level == lv and r.status == s)) for s in statuses]
            + [str(sum(1 for r in runs if r.level == lv))] for lv in levels]
    out = ["## Run status per level\n", _md_table(["level"] + statuses + ["runs"], rows)]
    reasons = {}
    for r in runs:
        if r.status != "ok":
            # the common part of a reason (numbers vary run to run)
            key = (r.level, r.status, re.sub(r"[-+]?\d+(\.\d+)?", "#", r.reason)[:140])
            reasons[key] = reasons.get(key, 0) + 1
    if reasons:
        out.append("Reasons (numbers replaced by #):\n")
        out.append(_md_table(["level", "status", "reason", "runs"],
                             [[lv, s, f"`{why}`", str(c)] for (lv, s, why), c in sorted(reasons.items())]))
    return out


FAULT_COLUMNS = [("recovered", "recovered"), ("time_to_recover_s", "to recover [s]"),
                 ("formation_error_before_m", "form. err. at fault [m]"),
                 ("formation_error_final_m", "form. err. final [m]"),
                 ("tracking_error_final_m", "track. err. final [m]"),
                 ("closest_survivors_after_m", "closest survivors after [m]"),
                 ("closest_obstacle_clearance_after_m", "obstacle clearance after [m]"),
                 ("failed_uav_end", "failed UAV's end"), ("healthy_uav_end", "healthy UAV's end")]


def _fault_cell(name: str, text: str) -> str:
    if name == "recovered":
        return {"true": "yes", "false": "**no**"}.get(text.lower(), text)
    if text == "":
        return "-"
    value = _float(text)
    return text if math.isnan(value) else _fmt(value)


def _faults_section(runs, levels) -> list[str]:
    """Resilience per fault event (sim/metrics.py ``resilience``): one row per run and event."""
    faulted = [r for r in runs if r.faults]
    if not faulted:
        return []
    out = ["## Faults: resilience per run\n",
           "Per fault event, over the survivors (the UAVs neither lost nor with a failed motor): "
           "settled means formation error < 5 m and velocity spread < 1 m/s to the end of the run; "
           "'to recover' is the time from the fault until it holds for good (not recovered: it does not "
           "hold at the end, or a healthy UAV ended the run). Closest approaches are centre distances "
           "after the fault; obstacle clearance is distance minus r + r_k. 'not representable' rows "
           "flew without the fault (the level has no such part).\n"]
    header = ["run", "level", "fault", "at [s]"] + [label for _, label in FAULT_COLUMNS] + ["status"]
    rows = []
    for r in sorted(faulted, key=lambda r: (r.describe(), levels.index(r.level) if r.level in levels else 0)):
        events = sorted({c[: c.index("]") + 1] for c in r.faults})
        for ev in events:
            f = {c[len(ev) + 1:]: v for c, v in r.faults.items() if c.startswith(ev + ".")}
            kind = f.get("kind", "?") + ("" if f.get("uav", "") == "" else f" UAV {f['uav']}")
            if f.get("representable", "").lower() == "false":
                kind += " (not representable)"
            rows.append([r.describe(), r.level, kind, _fault_cell("at_s", f.get("at_s", ""))]
                        + [_fault_cell(name, f.get(name, "")) for name, _ in FAULT_COLUMNS] + [r.status])
    out.append(_md_table(header, rows))
    return out


def _distribution_section(runs, levels, staging, local, folder, name) -> list[str]:
    out = ["## Key metrics per level\n",
           "Over every run of the level (n: runs with a value; a formation that never settled has "
           "no settle time). Faulted runs count with their values up to the fault: their final "
           "formation and tracking errors are taken at their end"
           + (f" ({sum(r.status != 'ok' for r in runs)} of {len(runs)} runs ended early; the worst-run tables "
              "give each value's time)" if any(r.status != "ok" for r in runs) else "") + ".\n"]
    rows = []
    for m in METRICS:
        for lv in levels:
            rows.append([m.axis_label(), lv] + _stats(r.values[m.key] for r in runs if r.level == lv))
    out.append(_md_table(["metric", "level", "n", "min", "5%", "median", "mean", "95%", "max"], rows))
    out.append(_image(local(fig_distributions(runs, levels, staging / "distributions.png", name)), folder,
                      "key metrics per level"))
    return out


def _gap_section(gaps, staging, local, folder, name) -> list[str]:
    out = ["## Paired gaps between levels\n"]
    if not gaps:
        return out + ["No pair of neighbouring levels (jsbsim/point-mass, point-mass/double-integrator) "
                      "in this batch.\n"]
    out.append("Each run minus the run with the same seed and parameters at the baseline level.\n")
    for pn, pairs in gaps.items():
        differ = sum(1 for a, b in pairs if a.status != b.status)
        both_ok = sum(1 for a, b in pairs if a.status == b.status == "ok")
        caveat = (" Where the statuses differ, one run stopped early, so its final-time metrics "
                  "(formation, tracking errors) are taken at another time than its partner's."
                  if differ else "")
        out.append(f"**{_pair_name(pn)}**: {len(pairs)} pairs; both ok in {both_ok}; "
                   f"different status in {differ}.{caveat}\n")
        rows = []
        for m in METRICS:
            d = _finite(gap(p, m.key) for p in pairs)
            rows.append([m.axis_label()] + _stats(d)[:1] + [d.mean() if len(d) else math.nan,
                        np.median(d) if len(d) else math.nan, d.min() if len(d) else math.nan,
                        d.max() if len(d) else math.nan, np.abs(d).mean() if len(d) else math.nan])
        out.append(_md_table(["Δ metric", "n", "mean", "median", "min", "max", "mean |Δ|"], rows))
    out.append(_image(local(fig_gaps(gaps, staging / "gaps.png", name)), folder, "paired gaps"))
    return out


def _axes_section(axes, runs, levels, gaps, staging, local, folder, name) -> list[str]:
    out = ["## The gap along each axis\n"]
    if not axes:
        return out + ["The study varies no parameter besides the seed.\n"]
    for axis in axes:
        out.append(f"### {axis.kind}.{axis.name}\n")
        if axis.discrete:
            header = ["value"] + [f"not ok, {lv}" for lv in levels]
            for pn in gaps:
                header += [f"median Δ {BY_KEY[k].label} [m], {_pair_name(pn)}"
                           for k in ("min_separation_m", "min_obstacle_distance_m")]
            rows = []
            for v in _axis_values(axis, runs):
                row = [_fmt(v) if not isinstance(v, str) else v]
                for lv in levels:
                    sel = [r for r in runs if r.level == lv and axis.value(r) == v]
                    row.append(f"{sum(r.status != 'ok' for r in sel)}/{len(sel)}")
                for pn, pairs in gaps.items():
                    for k in ("min_separation_m", "min_obstacle_distance_m"):
                        d = _finite(gap(p, k) for p in pairs if axis.value(p[0]) == v)
                        row.append(np.median(d) if len(d) else math.nan)
                rows.append(row)
            out.append(_md_table(header, rows))
        path = fig_axis(axis, runs, levels, gaps, staging / f"axis_{_safe(axis.name)}.png", name)
        out.append(_image(local(path), folder, f"metrics and gaps against {axis.name}"))
    return out


def _worst_section(runs, gaps, n, plotted, manifest, staging, local, folder) -> list[str]:
    out = ["## Worst runs\n"]
    lists = [(title, items) for title, items in worst_lists(runs, gaps, n) if items]
    # figures cost seconds per run: the first `plotted` distinct runs, taking every list's worst first
    chosen = {}
    for rank in range(n):
        for _, items in lists:
            if rank < len(items) and len(chosen) < plotted:
                chosen.setdefault(items[rank][0].run_id, items[rank][0])
    study_scenarios = None  # re-expanded from the study file only when a history lacks its scenario
    links: dict[str, str] = {}
    any_history = False
    for run in chosen.values():
        record = _kept_record(folder, run)
        any_history |= record is not None
        figures = run_plots(record, run, staging) if record is not None else []
        scenario = record.scenario.to_dict() if record is not None else None
        if scenario is None:
            if study_scenarios is None:
                study_scenarios = _study_scenarios(manifest)
            scenario = study_scenarios.get(run.run_id)
        parts = [f"[{RUN_FIGURES[f.name]}]({_rel(local(f), folder)})" for f in figures]
        if scenario is not None:
            sc_file = _rel(local(_write_scenario(staging, run, scenario)), folder)
            parts.append(f"re-fly: `uavform run {sc_file} --model {run.level} --seed {run.seed}`")
        links[run.run_id] = ", ".join(parts)
    for title, items in lists:
        out.append(f"**{title}**\n")
        rows = [[str(rank + 1), _at(value, run) if "final" in title and run.status != "ok" else value,
                 run.level, run.describe(), run.status, run.end_time_s,
                 f"`{run.run_id}`", links.get(run.run_id, "")] for rank, (run, value) in enumerate(items)]
        out.append(_md_table(["#", "value", "level", "run", "status", "end [s]", "run id", "figures"], rows))
    kept = ("The figures are `uavform.reporting.figures.plot_run`'s, from the batch's run folders "
            "`histories/<run id>/`. "
            if any_history else "The batch kept no histories (set `keep_history: true` in the study for "
            "figures here). ")
    out.append(f"{kept}For the first {len(chosen)} distinct runs (every list's worst first) the run's "
               f"scenario is written to `report/scenarios/<run id>.yaml`; the command beside it (run from the "
               f"batch folder) flies the run alone and writes all its figures to "
               f"`runs/<scenario>-<level>-seed<seed>/`.\n")
    return out


def _at(value: float, run: Run) -> str:
    """A final value of a run that ended early, with the time it was taken."""
    return f"{value:.4g} at t = {run.final_time_s:.2f} s" if math.isfinite(run.final_time_s) else f"{value:.4g}"


def _write_scenario(staging: Path, run: Run, scenario: dict) -> Path:
    path = staging / "scenarios" / f"{run.run_id}.yaml"
    path.parent.mkdir(exist_ok=True)
    atomic.write_text(path, f"# run {run.run_id}: {run.level}, {run.describe()}\n"
                      + yaml.safe_dump(scenario, sort_keys=False))
    return path
