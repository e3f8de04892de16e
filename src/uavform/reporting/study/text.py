"""The study report's Markdown: run statuses, key metrics per level, paired gaps, the gaps
along each axis and the worst runs, each section beside its figures.

A section asks for a figure through ``figure(draw, *args, path)``, which queues the drawing and
returns the path at once (the figures are drawn in parallel while the text is written). A
statistic without a value says why (:class:`uavform.textformat.Missing`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import yaml

from uavform.config.scenario import load_scenario
from uavform.reporting.flags import FLAG_CRITERIA, declared_min_speed, min_speed_limit, ok_flags
from uavform.textformat import Missing, md_table, significant, table_number
from uavform.reporting.study import figures as study_figures
from uavform.reporting.study.analysis import axis_values, finite, gap, no_value, pair_name, stats, worst_lists
from uavform.reporting.study.runs import BY_KEY, METRICS, Run, as_float, kept_record, run_scenario
from uavform.sim import atomic
from uavform.sim.record import FAILED_STATUSES


def _md_table(header: list[str], rows: list[list]) -> str:
    return md_table(header, rows, cell=table_number)


def stat_cells(values, key: str) -> list:
    """``stats(values)`` with the reason in place of every missing number."""
    row = stats(values)
    return row if row[0] else [0] + [no_value(key)] * 6


def rel(path: Path, folder: Path) -> str:
    """``path`` relative to ``folder``, with forward slashes (a Markdown link)."""
    return path.relative_to(folder).as_posix()


def image(path: Path | None, folder: Path, alt: str) -> str:
    """A Markdown image of ``path``, linked relative to ``folder`` (``None``: not drawn)."""
    if path is None:
        return f"Figure ({alt}) not drawn (`--no-plots`).\n"
    return f"![{alt}]({rel(path, folder)})\n"


def shown(path) -> str:
    """A path as the report shows it: relative to the working directory when inside it, so a
    kept report names the repository's files rather than one machine's."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def safe_name(name: str) -> str:
    """``name`` with every character a file name may not hold replaced by '_'."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def _base_scenario(manifest: dict):
    """The study's base scenario (None: the study file moved or gone)."""
    try:
        study_file = Path(manifest.get("study_file", ""))
        return load_scenario((study_file.parent / yaml.safe_load(study_file.read_text())["base"]).resolve())
    except Exception:  # noqa: BLE001 (a study file moved or gone: the tracking criterion only)
        return None


def min_speed_limits(runs, manifest: dict) -> dict:
    """run id -> its 6-DOF airframe's declared minimum speed [m/s] (None when unknown): the
    study's base scenario's airframe, or the run's own ``airframe.jsbsim`` parameter; in a
    mixed formation a dict, UAV id -> its own airframe's (``flags.min_speed_limit``)."""
    base = _base_scenario(manifest)
    out = {}
    for r in runs:
        name = r.params.get("airframe.jsbsim")
        if base is not None and base.mixed:   # the UAVs without an airframe of their own fly the run's
            sc = base if not name else base.model_copy(update={"airframe": base.airframe.model_copy(
                update={"jsbsim": str(name)})})
            out[r.run_id] = min_speed_limit(sc)
            continue
        name = name or (base.airframe.jsbsim if base is not None else None)
        out[r.run_id] = None if name is None else declared_min_speed(str(name))
    return out


def airframes_line(manifest: dict) -> list[str]:
    """Which UAV flies which airframe, with its own limits, when the study's base scenario is a
    mixed formation (nothing otherwise)."""
    base = _base_scenario(manifest)
    if base is None or not base.mixed:
        return []
    parts = []
    for k, u in enumerate(base.uavs):
        lim = base.uav_limits(k)
        parts.append(f"UAV {u.id} `{base.uav_airframe(k).jsbsim}` (T max {lim.thrust_max_n:g} N, "
                     f"bank max {lim.bank_max_deg:g} deg)")
    return ["Mixed formation (the base scenario's; a run's `airframe.*` parameter replaces the scenario-level "
            "airframe, that of the UAVs without one of their own): " + "; ".join(parts)
            + ". The minimum-speed flag holds each UAV to its own airframe's.\n"]


def status_section(runs, levels, min_speeds: dict | None = None) -> list[str]:
    """Runs per level and status (the ``ok`` runs flagged by ``uavform.reporting.flags``,
    ``min_speeds`` from :func:`min_speed_limits`), and the faulted runs' reasons."""
    min_speeds = min_speeds or {}
    # a mixed formation's limits are per UAV: each UAV's slowest speed against its own
    flags = {r.run_id: ok_flags({"status": r.status, "min_speed_mps": r.min_speed_by_uav
                                 if isinstance(min_speeds.get(r.run_id), dict) else r.values.get("min_speed_mps"),
                                 "tracking_error_final_m": r.values.get("tracking_error_final_m")},
                                min_speeds.get(r.run_id)) for r in runs}
    statuses = sorted({r.status for r in runs}, key=lambda s: (s != "ok", s))
    flagged = [r for r in runs if flags[r.run_id]]
    columns = [[s] + (["ok ⚑"] if s == "ok" and flagged else []) for s in statuses]
    rows = [[lv] + [str(sum(1 for r in runs if r.level == lv and (r.status == s if c == s else flags[r.run_id])))
                    for s, cols in zip(statuses, columns) for c in cols]
            + [str(sum(1 for r in runs if r.level == lv))] for lv in levels]
    out = ["## Run status per level\n", _md_table(["level"] + [c for cols in columns for c in cols] + ["runs"], rows)]
    if flagged:
        out.append(f"ok ⚑: runs that {FLAG_CRITERIA}.\n")
        out.append(_md_table(["level", "run", "law", "flags"],
                             [[r.level, r.describe(), f"`{r.law}`", "; ".join(flags[r.run_id])] for r in flagged]))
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
    failed = [r for r in runs if r.status in FAILED_STATUSES]
    if failed:  # which runs did not fly to an outcome, and why (summary.json lists them too)
        out.append(f"Runs that failed ({len(failed)}; the first {min(len(failed), FAILED_SHOWN)}):\n")
        out.append(_md_table(["run id", "level", "run", "status", "reason"],
                             [[f"`{r.run_id}`", r.level, r.describe(), r.status, f"`{r.reason}`"]
                              for r in failed[:FAILED_SHOWN]]))
    return out


FAILED_SHOWN = 20  # failed runs listed in the report, in table order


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
    value = as_float(text)
    return text if math.isnan(value) else table_number(value)


def faults_section(runs, levels) -> list[str]:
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


def laws_line(runs) -> str:
    """The laws a study's runs flew, with their params and how many runs each."""
    laws = sorted({(r.law, r.law_params) for r in runs})
    return "Laws: " + ("; ".join(f"`{law}` ({sum((r.law, r.law_params) == (law, prm) for r in runs)} runs"
                                  + (f"; params {prm}" if prm else "; no params") + ")" for law, prm in laws)
                        or "none") + ".\n"


LAW_GAP_METRICS = ("min_obstacle_clearance_m", "min_separation_m", "formation_error_final_m", "min_airspeed_mps")


def law_section(runs, levels, gaps) -> list[str]:
    """Per law: its runs' statuses per level and the fidelity gap between levels."""
    laws = sorted({r.law for r in runs})
    if len(laws) < 2:
        return []
    out = ["## Per law: status and the fidelity gap between levels\n",
           "The paired gaps above, split by the law the runs flew (pairs are always the same law).\n"]
    rows = []
    # the escape bounds where the batch recorded them (metrics.json of this version on)
    bounds = ("escape_bound_planar_clearance_m", "escape_bound_clearance_m")
    with_bounds = any(np.isfinite(r.values.get(k, math.nan)) for r in runs for k in bounds)
    for law in laws:
        for lv in levels:
            mine = [r for r in runs if r.law == law and r.level == lv]
            keys = ("min_obstacle_clearance_m", "min_airspeed_mps") + (bounds if with_bounds else ())
            worst = [finite(r.values[k] for r in mine) for k in keys]
            settle = finite(r.values["formation_settle_time_s"] for r in mine)
            rows.append([law, lv, f"{sum(r.status == 'ok' for r in mine)}/{len(mine)}",
                         *(w.min() if len(w) else math.nan for w in worst),
                         f"{len(settle)}/{len(mine)}", np.median(settle) if len(settle) else math.nan])
    bound_heads = ["least planar escape bound [m] (worst run)", "least 3-D escape bound [m] (worst run)"]
    if with_bounds:
        out.append("The escape bounds are those of each obstacle's closest encounter, from its UAV's first sight "
                   "(`uavform.laws.escape_bound_3d`, every manoeuvre, the ground the only vertical limit; "
                   "`uavform.laws.escape_bound`, level turns only): a clearance above the 3-D bound no law could "
                   "keep. None on the double integrator, which has no limits.\n")
    out.append(_md_table(["law", "level", "ok / runs", "min obstacle clearance [m] (worst run)",
                          "min airspeed [m/s] (worst run)"] + (bound_heads if with_bounds else [])
                         + ["settled / runs", "median settle time [s]"], rows))
    header = ["law", "gap", "pairs", "status differs"] + [f"median Δ {BY_KEY[k].label} [{BY_KEY[k].unit}]"
                                                           for k in LAW_GAP_METRICS]
    rows = []
    for law in laws:
        for pn, pairs in gaps.items():
            mine = [p for p in pairs if p[0].law == law]
            if not mine:
                continue
            row = [law, pair_name(pn), str(len(mine)), str(sum(a.status != b.status for a, b in mine))]
            for k in LAW_GAP_METRICS:
                d = finite(gap(p, k) for p in mine)
                row.append(np.median(d) if len(d) else math.nan)
            rows.append(row)
    out.append(_md_table(header, rows))
    return out


def distribution_section(runs, levels, figure, staging, local, folder, name) -> list[str]:
    """The key metrics per level: a statistics table and the box figure."""
    out = ["## Key metrics per level\n",
           "Over every run of the level (n: runs with a value; a formation that never settled has "
           "no settle time). Faulted runs count with their values up to the fault: their final "
           "formation and tracking errors are taken at their end"
           + (f" ({sum(r.status != 'ok' for r in runs)} of {len(runs)} runs ended early; the worst-run tables "
              "give each value's time)" if any(r.status != "ok" for r in runs) else "") + ".\n"]
    rows = []
    for m in METRICS:
        for lv in levels:
            rows.append([m.axis_label(), lv] + stat_cells((r.values[m.key] for r in runs if r.level == lv), m.key))
    out.append(_md_table(["metric", "level", "n", "min", "5%", "median", "mean", "95%", "max"], rows))
    path = figure(study_figures.distributions, runs, levels, staging / "distributions.png", name)
    out.append(image(local(path), folder, "key metrics per level"))
    return out


def gap_section(gaps, figure, staging, local, folder, name) -> list[str]:
    """The paired gaps per level pair: a table each and the box figure."""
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
        out.append(f"**{pair_name(pn)}**: {len(pairs)} pairs; both ok in {both_ok}; "
                   f"different status in {differ}.{caveat}\n")
        rows = []
        for m in METRICS:
            d = finite(gap(p, m.key) for p in pairs)
            if len(d):
                rows.append([m.axis_label(), len(d), d.mean(), np.median(d), d.min(), d.max(), np.abs(d).mean()])
            else:
                rows.append([m.axis_label(), 0] + [no_value(m.key)] * 5)
        out.append(_md_table(["Δ metric", "n", "mean", "median", "min", "max", "mean |Δ|"], rows))
    out.append(image(local(figure(study_figures.gaps_figure, gaps, staging / "gaps.png", name)), folder,
                     "paired gaps"))
    return out


def axes_section(axes, runs, levels, gaps, figure, staging, local, folder, name) -> list[str]:
    """Per study axis: faulted runs and median gaps per value, and the figure against the axis."""
    out = ["## The gap along each axis\n"]
    if not axes:
        return out + ["The study varies no parameter besides the seed.\n"]
    for axis in axes:
        out.append(f"### {axis.kind}.{axis.name}\n")
        if axis.discrete:
            header = ["value"] + [f"not ok, {lv}" for lv in levels]
            for pn in gaps:
                header += [f"median Δ {BY_KEY[k].label} [m], {pair_name(pn)}"
                           for k in ("min_separation_m", "min_obstacle_distance_m")]
            rows = []
            for v in axis_values(axis, runs):
                row = [significant(v) if not isinstance(v, str) else v]
                for lv in levels:
                    sel = [r for r in runs if r.level == lv and axis.value(r) == v]
                    row.append(f"{sum(r.status != 'ok' for r in sel)}/{len(sel)}")
                for pn, pairs in gaps.items():
                    for k in ("min_separation_m", "min_obstacle_distance_m"):
                        d = finite(gap(p, k) for p in pairs if axis.value(p[0]) == v)
                        row.append(np.median(d) if len(d) else no_value(k))
                rows.append(row)
            out.append(_md_table(header, rows))
        path = figure(study_figures.along_axis, axis, runs, levels, gaps,
                      staging / f"axis_{safe_name(axis.name)}.png", name)
        out.append(image(local(path), folder, f"metrics and gaps against {axis.name}"))
    return out


def worst_section(runs, gaps, n, plotted, manifest, pool, staging, local, folder) -> list[str]:
    """The worst runs per criterion, with the first few runs' figures and scenario files."""
    out = ["## Worst runs\n"]
    lists = [(title, items) for title, items in worst_lists(runs, gaps, n) if items]
    # figures cost seconds per run: the first `plotted` distinct runs, taking every list's worst first
    chosen = {}
    for rank in range(n):
        for _, items in lists:
            if rank < len(items) and len(chosen) < plotted:
                chosen.setdefault(items[rank][0].run_id, items[rank][0])
    cache: dict = {}  # the study re-expanded, only when a history lacks its scenario
    links: dict[str, str] = {}
    any_history = False
    for run in chosen.values():
        record = kept_record(folder, run)
        any_history |= record is not None
        figures = (study_figures.run_figures(record, run, staging / "runs" / run.run_id, pool)
                   if record is not None and pool is not None else [])
        scenario = run_scenario(record, run, manifest, cache)
        parts = [f"[{study_figures.RUN_FIGURES[f.name]}]({rel(local(f), folder)})" for f in figures]
        if scenario is not None:
            sc_file = rel(local(_write_scenario(staging, run, scenario)), folder)
            parts.append(f"re-fly: `uavform run {sc_file} --model {run.level} --seed {run.seed}`")
        links[run.run_id] = ", ".join(parts)
    for title, items in lists:
        out.append(f"**{title}**\n")
        rows = [[str(rank + 1), _at(value, run) if "final" in title and run.status != "ok" else value,
                 run.level, run.describe(), run.status, _end(run),
                 f"`{run.run_id}`", links.get(run.run_id, "")] for rank, (run, value) in enumerate(items)]
        out.append(_md_table(["#", "value", "level", "run", "status", "end [s]", "run id", "figures"], rows))
    kept = ("Figures not drawn (`--no-plots`). " if any_history and pool is None else
            "The figures are `uavform.reporting.figures.plot_run`'s, from the batch's run folders "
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
    return (f"{table_number(value)} at t = {run.final_time_s:.2f} s" if math.isfinite(run.final_time_s)
            else table_number(value))


def _end(run: Run):
    return run.end_time_s if math.isfinite(run.end_time_s) else Missing("not in results.csv")


def _write_scenario(staging: Path, run: Run, scenario: dict) -> Path:
    path = staging / "scenarios" / f"{run.run_id}.yaml"
    path.parent.mkdir(exist_ok=True)
    atomic.write_text(path, f"# run {run.run_id}: {run.level}, {run.describe()}\n"
                      + yaml.safe_dump(scenario, sort_keys=False))
    return path



def ensemble_lines(summary: dict) -> list[str]:
    """How the last batch flew its runs: in ensembles, and which run by run and why."""
    flown = summary.get("ensemble")
    if not flown:
        return []
    lines = [f"{flown['in_ensembles']} runs were flown in ensembles (`uavform.sim.ensemble`)."]
    if flown.get("compiled"):
        lines.append(f"{flown['compiled']} of them by the compiled kernel (`uavform.sim.compiled`).")
    for why, count in flown.get("run_by_run", {}).items():
        lines.append(f"{count} run{'s' if count != 1 else ''} flown {why}.")
    return [" ".join(lines) + "\n"]


def refine_section(record: dict | None) -> list[str]:
    """The worst runs flown again at the refine level, each beside its idealized twin
    (``refine.json``, :func:`uavform.sim.batch.refine_batch`)."""
    if not record:
        return []
    metric, level = record["metric"], record["level"]
    md = [f"## The worst {record['worst']} by `{metric}`, flown again at {level}\n",
          f"The runs with the {record['worst_is']} `{metric}` ({len(record['pairs'])} of them), each flown again "
          f"at {level} with the same scenario and seed (`refine/` holds that batch). The metric, the "
          f"obstacle distance and the final formation error at both levels:\n"]
    rows = []
    for p in record["pairs"]:
        x, y = as_float(p.get(metric)), as_float(p.get(f"refined.{metric}"))
        params = ", ".join(f"{k}={v}" for k, v in p["params"].items()) or "-"
        rows.append([f"`{p['run_id']}`", params, p["seed"], f"{p['level']}: {p.get('status')}",
                     x, f"{level}: {p.get('refined.status')}", y,
                     (y - x) if math.isfinite(x) and math.isfinite(y) else Missing("not measured at both levels"),
                     as_float(p.get("min_obstacle_distance_m")), as_float(p.get("refined.min_obstacle_distance_m")),
                     as_float(p.get("formation_error_final_m")), as_float(p.get("refined.formation_error_final_m"))])
    md.append(_md_table(["run", "params", "seed", "idealized", metric, "refined", f"{metric} ({level})",
                         "refined - idealized", "obstacle distance m", f"({level})", "formation error final m",
                         f"({level})"], rows))
    return md
