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

The parts: :mod:`.runs` (the one door to the batch's files), :mod:`.analysis` (pairing, gaps,
axes, worst runs), :mod:`.figures` (drawn in parallel) and :mod:`.text` (the Markdown).
"""

from __future__ import annotations

import json
from pathlib import Path

from uavform.reporting.figure_jobs import FigurePool
from uavform.reporting.study.analysis import axis_values, gap_pairs, levels_of, study_axes
from uavform.reporting.study.runs import load_runs
from uavform.reporting.study.text import (airframes_line, axes_section, distribution_section, ensemble_lines,
                                          faults_section, gap_section, law_section, laws_line, min_speed_limits,
                                          refine_section, shown, status_section, worst_section)
from uavform.sim import atomic

__all__ = ["write_report"]


def write_report(folder, worst: int = 5, plotted: int = 8, plots: bool = True) -> Path:
    """Write DIR/report.md and DIR/report/; returns the report's path. ``plots=False``
    draws no figure (the report says where each would be)."""
    folder = Path(folder)
    runs = load_runs(folder)
    manifest_path = folder / "study.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    name = manifest.get("name", folder.name)
    expected = len(manifest.get("runs", [])) or len(runs)
    levels = levels_of(runs)
    gaps = gap_pairs(runs)
    axes = study_axes(runs)
    final = folder / "report"
    md = [f"# Fidelity-gap report: {name}\n"]
    with atomic.staged_folder(final, force=True) as staging, FigurePool() as pool:
        def local(p: Path | None) -> Path | None:  # a staged file's final path, for the links
            return None if p is None else final / p.relative_to(staging)

        def figure(draw, *args) -> Path | None:  # queued, drawn in parallel while the text is written;
            if not plots:  # a study figure's arguments end with (path, study name)
                return None
            pool.submit(draw, *args)
            return args[-2]

        md.append(f"Batch folder `{shown(folder)}`; study file `{shown(manifest.get('study_file', '?'))}`. "
                  f"{len(runs)} of {expected} runs in `results.csv`"
                  + (f" (**{expected - len(runs)} missing: the batch did not finish**; rerun the same "
                     f"`uavform batch` command to resume)" if len(runs) < expected else "") + ".\n")
        summary = folder / "summary.json"
        if summary.is_file():
            s = json.loads(summary.read_text())
            md.append(f"Last `uavform batch` call: {s['done']} runs flown, {s['skipped']} already done, "
                      f"wall {s['wall_time_s']:.1f} s.\n")
            md += ensemble_lines(s)
        md.append(laws_line(runs))
        md.append(f"Levels: {', '.join(levels) or 'none'}. Axes: "
                  + (", ".join(f"`{a.name}` ({len(axis_values(a, runs))} values)" if a.discrete
                               else f"`{a.kind}.{a.name}` (continuous)" for a in axes) or "none")
                  + f"; seeds: {', '.join(str(s) for s in sorted({r.seed for r in runs}))}.\n")
        md += airframes_line(manifest)
        if not runs:
            md.append("No finished runs: nothing to report.\n")
        else:
            md += status_section(runs, levels, min_speed_limits(runs, manifest))
            md += faults_section(runs, levels)
            md += distribution_section(runs, levels, figure, staging, local, folder, name)
            md += gap_section(gaps, figure, staging, local, folder, name)
            md += law_section(runs, levels, gaps)
            md += axes_section(axes, runs, levels, gaps, figure, staging, local, folder, name)
            md += worst_section(runs, gaps, worst, plotted, manifest, pool if plots else None, staging, local, folder)
            refined = folder / "refine.json"
            md += refine_section(json.loads(refined.read_text()) if refined.is_file() else None)
        pool.results()  # every figure written before the folder is renamed into place
    report = folder / "report.md"
    atomic.write_text(report, "\n".join(md))
    return report


