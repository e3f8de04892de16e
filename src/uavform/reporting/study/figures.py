"""The study report's figures: the key metrics per level, the paired gaps, the metrics and gaps
along each study axis, and the worst runs' own figures.

Levels by colour (box and points); a gap in the colour of its more faithful level, drawn dashed
with square markers so it is never read as that level's own value. Each function draws one
figure and returns its path: a job for :class:`uavform.reporting.figure_jobs.FigurePool`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from uavform.levels import GAP_PAIRS
from uavform.reporting.canvas import Margins, Sheet, panel_title, save_png
from uavform.reporting.format import significant
from uavform.reporting.study.analysis import Axis, axis_values, finite, gap, no_value, pair_name
from uavform.reporting.study.runs import AXIS_METRICS, METRICS, Run
from uavform.reporting.style import level_color

GAP_COLORS = {pair: level_color(pair[0]) for pair in GAP_PAIRS}  # a gap in its more faithful level's colour
GAP_STYLE = {"ls": "--", "marker": "s"}
# per-run figures of the worst runs: file name -> link text
RUN_FIGURES = {"top_view.png": "top view", "distances_uav.png": "UAV distances",
               "distances_obstacles.png": "obstacle distances", "controls.png": "controls"}
GRID_MARGINS = Margins(top=0.75, hspace=0.6, wspace=0.8, bottom=0.45)


def _box(ax, groups: list[np.ndarray], labels: list[str], colors: list[str], empty: str = "no values") -> None:
    keep = [(g, lab, c) for g, lab, c in zip(groups, labels, colors) if len(g)]
    if not keep:
        ax.text(0.5, 0.5, empty, ha="center", va="center", transform=ax.transAxes, color="0.3",
                bbox={"fc": "white", "ec": "none"})
        ax.set_xticks([])
        return
    pos = np.arange(len(keep))
    # medians black: matplotlib's default orange would read as the point-mass level
    bp = ax.boxplot([g for g, _, _ in keep], positions=pos, widths=0.6, patch_artist=True,
                    flierprops={"markersize": 3}, medianprops={"color": "black"})
    for patch, (_, _, c) in zip(bp["boxes"], keep):
        patch.set_facecolor(c)
        patch.set_alpha(0.45)
    for p, (g, _, c) in zip(pos, keep):  # every run shown, the box alone hides small samples
        jitter = np.linspace(-0.15, 0.15, len(g)) if len(g) > 1 else np.zeros(1)
        ax.plot(p + jitter, g, ".", color=c, ms=3, alpha=0.7)
    ax.set_xticks(pos, [lab for _, lab, _ in keep], fontsize=8)


def plain_y(ax) -> None:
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


def _grid(n: int, ncols: int = 3, panel=(3.9, 2.5)) -> tuple[Sheet, list]:
    nrows = math.ceil(n / ncols)
    sheet = Sheet(nrows, ncols, panel, GRID_MARGINS, sharex=False)
    axs = sheet.axes.ravel()
    for ax in axs[n:]:
        ax.set_visible(False)
    return sheet, list(axs[:n])


def _metric_panel(ax, title: str, ylabel: str) -> None:
    """A key metric's box panel: its title, unit label, horizontal grid and plain numbers."""
    panel_title(ax, title, fontsize=10)
    ax.set_ylabel(ylabel)
    ax.grid(True, axis="y", alpha=0.3)
    plain_y(ax)


def distributions(runs: list[Run], levels: list[str], path: Path, study: str) -> Path:
    """A box per level for each key metric."""
    sheet, axs = _grid(len(METRICS))
    for ax, m in zip(axs, METRICS):
        groups = [finite(r.values[m.key] for r in runs if r.level == lv) for lv in levels]
        _box(ax, groups, levels, [level_color(lv) for lv in levels], no_value(m.key).why)
        _metric_panel(ax, m.label, f"[{m.unit}]")
    sheet.title(f"{study}: key metrics per fidelity level\n(box: quartiles, black median, 1.5 IQR whiskers, circles beyond; dots: every run; "
                f"a faulted run counts with its values up to the fault)")
    return save_png(sheet.fig, path)


def gaps_figure(gaps: dict, path: Path, study: str) -> Path:
    """A box per level pair for the paired gap of each key metric."""
    sheet, axs = _grid(len(METRICS))
    names = list(gaps)
    for ax, m in zip(axs, METRICS):
        groups = [finite(gap(p, m.key) for p in gaps[pn]) for pn in names]
        _box(ax, groups, [pair_name(pn) for pn in names], [GAP_COLORS.get(pn, "gray") for pn in names],
             no_value(m.key).why)
        ax.axhline(0.0, color="black", lw=0.8)
        _metric_panel(ax, f"Δ {m.label}", f"Δ [{m.unit}]")
    sheet.title(f"{study}: paired gap per run (same seed and parameters), level − baseline\n"
                f"(box: quartiles, black median, 1.5 IQR whiskers, circles beyond; dots: every pair; black line: no gap)")
    return save_png(sheet.fig, path)


def _along(ax, axis: Axis, xs: list, items: list[tuple[object, float]], color: str, shift: float,
           style: dict | None = None) -> None:
    """Plot (axis value, y) items: every point, plus the median per value for a discrete axis."""
    style = style or {"ls": "-", "marker": "o"}
    if axis.discrete:
        pos = {v: k for k, v in enumerate(xs)}
        px = np.array([pos[x] + shift for x, _ in items])
        py = np.array([y for _, y in items])
        ax.plot(px, py, ".", color=color, ms=4, alpha=0.5)
        med = [np.median(finite(y for x, y in items if x == v)) if len(finite(y for x, y in items if x == v))
               else np.nan for v in xs]
        # names (cases) have no order: their medians are not joined by a line
        ax.plot(np.arange(len(xs)) + shift, med, color=color, ms=5, lw=1.6, **(style if axis.numeric else
                                                                             {**style, "ls": "none"}))
        ax.set_xticks(np.arange(len(xs)), [significant(v) if not isinstance(v, str) else v for v in xs])
    else:
        ax.plot([x for x, _ in items], [y for _, y in items], ls="", color=color, ms=4, alpha=0.7,
                marker="s" if style["marker"] == "s" else "o")


def along_axis(axis: Axis, runs: list[Run], levels: list[str], gaps: dict, path: Path, study: str) -> Path:
    """The key metrics (top row) and their paired gaps (bottom row) against one study axis."""
    ncols = len(AXIS_METRICS)
    nrows = 2 if gaps else 1
    xs = axis_values(axis, runs)
    # long names (cases) would run into each other: slanted, below a taller bottom margin
    slant = any(isinstance(x, str) for x in xs) and sum(len(str(x)) for x in xs) > 40
    longest = max((len(str(x)) for x in xs), default=0)
    drop = 0.05 * longest if slant else 0.0  # inches the slanted labels reach below the axes
    margins = Margins(**{**GRID_MARGINS.__dict__, "bottom": GRID_MARGINS.bottom + drop})
    sheet = Sheet(nrows, ncols, (3.5, 2.6), margins, sharex=True)
    axs = sheet.axes
    for c, m in enumerate(AXIS_METRICS):
        ax = axs[0, c]
        for k, lv in enumerate(levels):
            shift = (k - (len(levels) - 1) / 2) * 0.08 if axis.discrete else 0.0
            items = [(axis.value(r), r.values[m.key]) for r in runs if r.level == lv]
            _along(ax, axis, xs, items, level_color(lv), shift)
        panel_title(ax, m.label, fontsize=10)
        ax.set_ylabel(m.axis_label())
        ax.grid(True, alpha=0.3)
        plain_y(ax)
        if gaps:
            ax = axs[1, c]
            for k, (pn, pairs) in enumerate(gaps.items()):
                shift = (k - (len(gaps) - 1) / 2) * 0.08 if axis.discrete else 0.0
                items = [(axis.value(p[0]), gap(p, m.key)) for p in pairs]
                _along(ax, axis, xs, items, GAP_COLORS.get(pn, "gray"), shift, GAP_STYLE)
            ax.axhline(0.0, color="black", lw=0.8)
            panel_title(ax, f"gap: Δ {m.label}", fontsize=10)
            ax.set_ylabel(f"Δ [{m.unit}]")
            ax.grid(True, alpha=0.3)
            plain_y(ax)
    for ax in axs[-1]:
        ax.set_xlabel(axis.label())
        if slant:
            ax.xaxis.set_label_coords(0.5, -(drop + 0.32) / 2.6)
    if slant:
        for ax in axs.flat:
            for tick in ax.get_xticklabels():
                tick.set(rotation=40, ha="right", fontsize=8)
    median = " (median per value)" if axis.discrete else ""
    handles = [Line2D([], [], color=level_color(lv), marker="o", label=f"{lv}{median}") for lv in levels]
    handles += [Line2D([], [], color=GAP_COLORS.get(pn, "gray"), **GAP_STYLE, label=f"Δ {pair_name(pn)}{median}")
                for pn in gaps]
    handles.append(Line2D([], [], color="0.4", marker=".", ls="", label="one run (pair)"))
    sheet.legend(handles)
    others = "the other axes and the seeds" if axis.discrete else "everything else"
    sheet.title(f"{study}: metrics (top) and paired gaps (bottom) against {axis.name}\n"
                f"(points: runs over {others})")
    return save_png(sheet.fig, path)


def run_figures(record, run: Run, target: Path, pool) -> list[Path]:
    """Queue the key figures of one run from its kept record (``uavform.sim.record.Run``) into
    ``target``: only the few of :data:`RUN_FIGURES`, so a committed report stays small.
    Returns the paths to be written."""
    from uavform.reporting.figures import plot_run
    return plot_run(record.scenario, record.history, record.metrics, target, only=set(RUN_FIGURES), pool=pool)
