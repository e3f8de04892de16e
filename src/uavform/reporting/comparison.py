"""The comparison of one scenario flown at several fidelity levels.

``write_comparison(scenario, runs, folder)`` writes beside the per-level run folders:

    compare_*.png       the paper's figures overlaid, one colour per level, small multiples per UAV
    deviation.png       |p_a - p_b| per UAV over time between neighbouring levels
    audit_*.png         jsbsim only: commanded vs achieved controls, alpha and beta
    comparison.csv      one row per (flattened) metric, one column per level
    summary.json        every number the report quotes (margins, deviations, audit statistics)
    report.md           scenario, readings, metrics side by side, margins, figures, audit

Levels whose run produced fewer than two ticks (a setup failure) keep their metrics column
but are left out of the figures. The audit parts skip themselves when no jsbsim run is given.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from uavform.levels import LEVEL_COLORS, LEVEL_WIDTHS
from uavform.sim import atomic
from uavform.sim.record import csv_cell, flatten_metrics  # the one naming of every metrics table
from uavform.reporting.figures import (AXIS_LABELS, AXIS_NAMES, MAX_UAVS_FOR_PAIRS, control_channels, control_ylim, draw_obstacles_3d,
                    finish_top_view, limit_handle, limit_lines, log_distance_axis, nearest_uav_distance, new_figure,
                    obstacle_radii, pair_thresholds, reference_label, reference_track, save, style_3d,
                    threshold_lines, top_view_figure, uav_color, uav_handles, uav_labels, uav_pairs, unwrapped_deg)

# (commanded key, achieved key, label, scale to the plotted unit) of the 6-DOF audit
AUDIT_CHANNELS = (("n_g", "n_g_achieved", "n_g [g]", 1.0),
                  ("phi", "phi_achieved", "φ [deg]", math.degrees(1.0)),
                  ("thrust", "thrust_achieved", "T [N]", 1.0))
# neighbouring levels compared by trajectory: (level, baseline)
DEVIATION_PAIRS = (("point-mass", "double-integrator"), ("jsbsim", "point-mass"))


def level_color(level: str) -> str:
    return LEVEL_COLORS.get(level, "black")


def level_width(level: str) -> float:
    return LEVEL_WIDTHS.get(level, 1.2)


def level_handles(levels) -> list:
    return [Line2D([], [], color=level_color(lv), lw=level_width(lv), label=lv) for lv in levels]


def end_lines(ax, metrics_by_level: dict) -> None:
    for level, m in metrics_by_level.items():
        if m.get("status", "ok") != "ok":
            ax.axvline(m["end_time_s"], color=level_color(level), ls=":", lw=1.2)


def end_handles(metrics_by_level: dict) -> list:
    return [Line2D([], [], color=level_color(lv), ls=":", lw=1.2, label=f"{lv} ends: {m['status']}")
            for lv, m in metrics_by_level.items() if m.get("status", "ok") != "ok"]


def comparison_title(fig, what: str, scenario, metrics_by_level: dict) -> None:
    status = ", ".join(f"{lv}: {m['status']}" + ("" if m["status"] == "ok" else f" at {m['end_time_s']:.2f} s")
                       for lv, m in metrics_by_level.items())
    fig.suptitle(f"{what}\n{scenario.name} | {status}", fontsize=11)


# --- numbers ----------------------------------------------------------------------------

def comparison_csv(runs: dict) -> str:
    flat = {lv: flatten_metrics(m) for lv, (_, m) in runs.items()}
    keys = list(dict.fromkeys(k for f in flat.values() for k in f))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["metric", *runs])
    for key in keys:
        writer.writerow([key, *(csv_cell(flat[lv].get(key)) for lv in runs)])
    return buf.getvalue()


def interpolate_positions(t_from: np.ndarray, p_from: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of p_from (K,n,3) onto times t inside [t_from[0], t_from[-1]]."""
    idx = np.clip(np.searchsorted(t_from, t, side="right") - 1, 0, max(len(t_from) - 2, 0))
    nxt = np.minimum(idx + 1, len(t_from) - 1)
    span = t_from[nxt] - t_from[idx]
    w = np.divide(t - t_from[idx], span, out=np.zeros_like(t), where=span > 0)[:, None, None]
    return (1.0 - w) * p_from[idx] + w * p_from[nxt]


def trajectory_deviation(hist: dict, base: dict):
    """t and |p - p_base| (K,n) on ``hist``'s ticks where both runs exist (runs may end early)."""
    t = hist["t"]
    keep = (t >= base["t"][0]) & (t <= base["t"][-1])
    t = t[keep]
    return t, np.linalg.norm(hist["p"][keep] - interpolate_positions(base["t"], base["p"], t), axis=-1)


def deviation_stats(scenario, t, dev) -> dict:
    ids = [str(u.id) for u in scenario.uavs]
    if len(t) == 0:
        return {"t_end_s": None, "per_uav": {i: {"max_m": None, "time_of_max_s": None, "final_m": None} for i in ids}}
    k = np.argmax(dev, axis=0)
    return {"t_end_s": float(t[-1]),
            "per_uav": {i: {"max_m": float(dev[k[j], j]), "time_of_max_s": float(t[k[j]]), "final_m": float(dev[-1, j])}
                        for j, i in enumerate(ids)}}


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def tracking_errors(hist: dict) -> dict[str, np.ndarray]:
    """Commanded (after saturation) minus achieved, per channel present, (K,n) each."""
    out = {}
    for cmd, ach, _, _ in AUDIT_CHANNELS:
        if ach in hist:
            err = hist[cmd] - hist[ach]
            out[cmd] = wrap_angle(err) if cmd == "phi" else err
    return out


def audit_stats(scenario, hist: dict) -> dict:
    """RMS, mean and max |.| of commanded - achieved per channel and UAV; alpha/beta extremes."""
    ids = [str(u.id) for u in scenario.uavs]
    scale = {c: s for c, _, _, s in AUDIT_CHANNELS}
    out = {"tracking": {}, "angles": {}}
    for channel, err in tracking_errors(hist).items():
        e = err * scale[channel]
        rms, mean, peak = np.sqrt(np.nanmean(e**2, axis=0)), np.nanmean(e, axis=0), np.nanmax(np.abs(e), axis=0)
        out["tracking"][channel] = {i: {"rms": float(rms[j]), "mean": float(mean[j]), "max_abs": float(peak[j])}
                                    for j, i in enumerate(ids)}
    for name in ("alpha", "beta"):
        if name in hist:
            a = np.degrees(hist[name])
            rms, peak = np.sqrt(np.nanmean(a**2, axis=0)), np.nanmax(np.abs(a), axis=0)
            out["angles"][name] = {i: {"rms_deg": float(rms[j]), "max_abs_deg": float(peak[j])}
                                   for j, i in enumerate(ids)}
    if "alpha" in hist and "thrust_achieved" in hist:
        # the share of the weight carried by thrust tilted off the velocity (zero in the paper's model)
        constants = scenario.airframe.constants()
        weight = constants.mass_kg * constants.g_mps2
        share = np.nanmax(np.abs(hist["thrust_achieved"] * np.sin(hist["alpha"])), axis=0) / weight
        out["angles"]["thrust_lift_share_max"] = {i: float(share[j]) for j, i in enumerate(ids)}
    return out


def _params_text(af) -> str:
    return "" if not af.params else " with " + ", ".join(f"{k} = {v}" for k, v in sorted(af.params.items()))


def airframe_constants_text(sc) -> str:
    """Which point-mass constants the guidance's inverse map uses, and how far they are from
    the 6-DOF airframe's own (its mass and area, its polar fitted to trims over its envelope)."""
    af = sc.airframe
    own = af.airframe_constants()
    used = af.constants()
    followed = af.follows_airframe()
    source = ("all four follow the 6-DOF airframe" if len(followed) == 4 else
              "stated by the scenario" if not followed else
              f"{', '.join(followed)} follow the 6-DOF airframe, the rest stated by the scenario")
    diffs = []
    for name, label in (("mass_kg", "m"), ("wing_area_m2", "S"), ("cd0", "C_D0")):
        a, b = getattr(used, name), getattr(own, name)
        diffs.append(f"{label} {100 * (a / b - 1):+.2g} %")
    k_used, k_own = used.k_d * used.k_n**2, own.k_d
    diffs.append(f"k {100 * (k_used / k_own - 1):+.2g} %")
    return (f"Inverse-map constants m, S, C_D0, k_d: {source}; against the airframe's own (m = "
            f"{own.mass_kg:.4g} kg, S = {own.wing_area_m2:.4g} m², fitted C_D0 = {own.cd0:.5g}, "
            f"k = {own.k_d:.5g}): " + ", ".join(diffs) + ".")


def safety_margins(scenario, metrics: dict, hist: dict) -> dict:
    """Min separation against 2r and the obstacle clearances against r_k + r and r_safe.
    'entered_collision_region' is recomputed from the distances, the self-distances excluded."""
    n, r = scenario.n_uav, scenario.radii.uav_m
    out = {"min_separation_m": metrics.get("min_separation_m"), "collision_distance_m": 2 * r}
    sep = out["min_separation_m"]
    out["separation_margin_m"] = None if sep is None else sep - 2 * r
    out["separation_safety_gap_m"] = None if sep is None else sep - r - scenario.radii.safe_m
    inside = None  # per object column: did any UAV ever get within its collision distance
    if len(hist["t"]):
        threshold = np.concatenate([np.full(n, 2 * r), r + scenario.obstacle_radii()])
        inside = ((hist["distance"] <= threshold) & ~np.eye(n, hist["distance"].shape[2], dtype=bool)).any(axis=(0, 1))

    def entered(columns):
        return None if inside is None else bool(inside[columns].any())

    out["entered_collision_region"] = entered(slice(0, n))
    obstacles = []
    for o in metrics.get("obstacle_distances_m", []):
        k = o["obstacle"] - 1
        r_k = scenario.obstacles[k].radius_m
        obstacles.append({**o, "collision_distance_m": r + r_k,
                          "safety_gap_m": None if o["min_distance_m"] is None
                          else o["min_distance_m"] - r_k - scenario.radii.safe_m,
                          "entered_collision_region": entered(n + k)})
    out["obstacles"] = obstacles
    return out


# --- overlay figures --------------------------------------------------------------------

def _grid(n_rows: int, n_cols: int, width=11.0, row_height=2.0):
    fig = new_figure((width, max(4.0, row_height * n_rows + 1.4)))
    axes = np.asarray(fig.subplots(n_rows, n_cols, sharex=True, squeeze=False))
    return fig, axes


def _finish_grid(fig, axes, scenario, flown_metrics, what, extra_handles=()):
    for ax in axes.ravel():
        end_lines(ax, flown_metrics)
        ax.grid(alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles = level_handles(flown_metrics) + list(extra_handles) + end_handles(flown_metrics)
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    comparison_title(fig, what, scenario, flown_metrics)


def _row_label(ax, text: str) -> None:
    # a left title, not an in-axes label: it never covers data
    ax.set_title(text, loc="left", fontsize=8, fontweight="bold", pad=2)


def _compare_top_view(scenario, flown, metrics, path):
    hists = [h for h, _ in flown.values()]
    fig, panels, met = top_view_figure(scenario, hists)
    t_max = max(h["t"][-1] for h in hists)
    p_ref, _ = reference_track(scenario, np.array([0.0, t_max]))
    labels = uav_labels(scenario)
    for ax in panels:
        ax.plot(p_ref[:, 0], p_ref[:, 1], color="black", ls="--", lw=1.0)
        for level, (h, m) in flown.items():
            for i in range(scenario.n_uav):
                ax.plot(h["p"][:, i, 0], h["p"][:, i, 1], color=level_color(level), lw=level_width(level))
                if m["status"] != "ok":
                    ax.plot(*h["p"][-1, i, :2], "x", color=level_color(level), ms=7)
    obs_handles = finish_top_view(scenario, panels, met)
    first = hists[0]["p"][0]
    for i, lab in enumerate(labels):
        panels[0].annotate(lab, first[i, :2], xytext=(-6, 0), textcoords="offset points", ha="right", va="center",
                           fontsize=8, color=uav_color(i))
    handles = (level_handles(flown) + [Line2D([], [], color="black", ls="--", label=reference_label(scenario))]
               + obs_handles)
    if any(m["status"] != "ok" for _, m in flown.values()):
        handles.append(Line2D([], [], color="gray", marker="x", ls="", label="run end (fault)"))
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    comparison_title(fig, "Top view (x-y), all levels", scenario, metrics)
    return save(fig, path)


def _compare_3d(scenario, flown, metrics, path):
    fig = new_figure((10.0, 6.5))
    ax = fig.add_subplot(projection="3d")
    t_max = max(h["t"][-1] for h, _ in flown.values())
    p_ref, _ = reference_track(scenario, np.array([0.0, t_max]))
    ax.plot(p_ref[:, 0], p_ref[:, 1], p_ref[:, 2], color="black", ls="--", lw=1.0)
    for level, (h, _) in flown.items():
        for i in range(scenario.n_uav):
            ax.plot(h["p"][:, i, 0], h["p"][:, i, 1], h["p"][:, i, 2], color=level_color(level), lw=level_width(level))
    first = next(iter(flown.values()))[0]["p"][0]
    for i, lab in enumerate(uav_labels(scenario)):
        ax.text(*first[i], lab, fontsize=8, color=uav_color(i))
    handles = (level_handles(flown) + [Line2D([], [], color="black", ls="--", label=reference_label(scenario))]
               + draw_obstacles_3d(ax, scenario))
    style_3d(ax, [h["p"] for h, _ in flown.values()], scenario)
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8)
    comparison_title(fig, "3-D trajectories, all levels", scenario, metrics)
    return save(fig, path)


def _compare_axis(scenario, flown, metrics, axis, path):
    fig, axes = _grid(scenario.n_uav, 2)
    for level, (h, _) in flown.items():
        for i in range(scenario.n_uav):
            axes[i, 0].plot(h["t"], h["p"][:, i, axis], color=level_color(level), lw=level_width(level))
            axes[i, 1].plot(h["t"], h["v"][:, i, axis], color=level_color(level), lw=level_width(level))
    name = AXIS_NAMES[axis]
    for i, lab in enumerate(uav_labels(scenario)):
        axes[i, 0].set_ylabel(f"{name} [m]")
        axes[i, 1].set_ylabel(f"{name}-dot [m/s]")
        _row_label(axes[i, 0], lab)
        _row_label(axes[i, 1], lab)
    _finish_grid(fig, axes, scenario, metrics, f"{AXIS_LABELS[axis]}: position and velocity per UAV")
    return save(fig, path)


def _compare_flight_angles(scenario, flown, metrics, path):
    fig, axes = _grid(scenario.n_uav, 3)
    for level, (h, _) in flown.items():
        series = (h["V"], np.degrees(h["gamma"]), unwrapped_deg(h["chi"]))
        for c, data in enumerate(series):
            for i in range(scenario.n_uav):
                axes[i, c].plot(h["t"], data[:, i], color=level_color(level), lw=level_width(level))
    for i, lab in enumerate(uav_labels(scenario)):
        for c, ylabel in enumerate(("V [m/s]", "γ [deg]", "χ [deg]")):
            axes[i, c].set_ylabel(ylabel)
            _row_label(axes[i, c], lab)
    _finish_grid(fig, axes, scenario, metrics, "Speed, flight-path angle and heading per UAV")
    return save(fig, path)


def _compare_controls(scenario, flown, metrics, path):
    fig, axes = _grid(scenario.n_uav, 3)
    for c, (key, _, ylabel, scale, lo, hi) in enumerate(control_channels(scenario)):
        for i, lab in enumerate(uav_labels(scenario)):
            ax = axes[i, c]
            shown = [h[key][:, i] * scale for h, _ in flown.values()]
            for level, data in zip(flown, shown):
                ax.plot(flown[level][0]["t"], data, color=level_color(level), lw=level_width(level))
            limit_lines(ax, lo, hi)
            control_ylim(ax, lo, hi, np.concatenate(shown))
            ax.set_ylabel(ylabel)
            _row_label(ax, lab)
    _finish_grid(fig, axes, scenario, metrics, "Controls after saturation per UAV", [limit_handle()])
    return save(fig, path)


def _compare_distances_uav(scenario, flown, metrics, path):
    """One panel per pair; for larger formations one per UAV, its nearest other UAV."""
    n = scenario.n_uav
    by_pair = n <= MAX_UAVS_FOR_PAIRS
    panels = uav_pairs(n) if by_pair else [(i, None) for i in range(n)]
    n_cols = min(3, len(panels))
    n_rows = math.ceil(len(panels) / n_cols)
    fig, axes = _grid(n_rows, n_cols, row_height=2.6)
    ids = [u.id for u in scenario.uavs]
    nearest = {level: nearest_uav_distance(h, n) for level, (h, _) in flown.items()}
    lines = []
    for ax, (i, j) in zip(axes.ravel(), panels):
        for level, (h, _) in flown.items():
            d = h["distance"][:, i, j] if by_pair else nearest[level][:, i]
            ax.plot(h["t"], d, color=level_color(level), lw=level_width(level))
        lines = threshold_lines(ax, pair_thresholds(scenario, scenario.radii.uav_m))
        log_distance_axis(ax)
        ax.set_ylabel("distance [m] (log)")
        _row_label(ax, f"UAV {ids[i]}-{ids[j]}" if by_pair else f"UAV {ids[i]} to its nearest UAV")
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    _finish_grid(fig, axes, scenario, metrics, "UAV-UAV centre distances", lines)
    return save(fig, path)


def _compare_distances_obstacles(scenario, flown, metrics, path):
    """A panel per UAV and obstacle; for larger formations one per obstacle, its nearest UAV."""
    n, n_obs = scenario.n_uav, len(scenario.obstacles)
    by_uav = n <= MAX_UAVS_FOR_PAIRS
    columns = list(enumerate(uav_labels(scenario))) if by_uav else [(None, "the nearest UAV")]
    fig, axes = _grid(n_obs, len(columns), width=12.0 if by_uav else 10.0, row_height=2.8)
    lines = []
    for k in range(n_obs):
        for c, (i, lab) in enumerate(columns):
            ax = axes[k, c]
            for level, (h, _) in flown.items():
                to_obstacle = h["distance"][:, :n, n + k]
                d = to_obstacle[:, i] if by_uav else to_obstacle.min(axis=1)
                ax.plot(h["t"], d, color=level_color(level), lw=level_width(level))
            lines = threshold_lines(ax, pair_thresholds(scenario, float(scenario.obstacle_radii()[k])))
            log_distance_axis(ax)
            _row_label(ax, f"{lab} to obstacle {k + 1}" if by_uav else f"obstacle {k + 1}: {lab}")
        axes[k, 0].set_ylabel("distance [m] (log)")
    _finish_grid(fig, axes, scenario, metrics, "UAV-obstacle centre distances", lines)
    return save(fig, path)


def _deviation_figure(scenario, deviations: dict, metrics, path):
    fig, axes = _grid(len(deviations), 1, width=10.0, row_height=2.8)
    for ax, ((level, base), (t, dev)) in zip(axes[:, 0], deviations.items()):
        for i in range(scenario.n_uav):
            ax.plot(t, dev[:, i], color=uav_color(i), lw=1.3)
        ax.set_ylabel("deviation [m]")
        _row_label(ax, f"|p({level}) - p({base})|")
        end_lines(ax, {lv: metrics[lv] for lv in (level, base)})
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    shown = {lv: metrics[lv] for pair in deviations for lv in pair}
    fig.legend(handles=uav_handles(scenario) + end_handles(shown), loc="outside right center", fontsize=8)
    comparison_title(fig, "Trajectory deviation between levels (same seed, interpolated on common t)",
                     scenario, shown)
    return save(fig, path)


def _audit_controls(scenario, hist, metrics, path):
    channels = [c for c in AUDIT_CHANNELS if c[1] in hist]
    fig, axes = _grid(scenario.n_uav, len(channels))
    limits = {key: (lo, hi) for key, _, _, _, lo, hi in control_channels(scenario)}
    for c, (cmd, ach, ylabel, scale) in enumerate(channels):
        for i, lab in enumerate(uav_labels(scenario)):
            ax = axes[i, c]
            ax.plot(hist["t"], hist[cmd][:, i] * scale, color="black", lw=1.0)
            ax.plot(hist["t"], hist[ach][:, i] * scale, color=level_color("jsbsim"), lw=1.2)
            limit_lines(ax, *limits[cmd])
            control_ylim(ax, *limits[cmd], np.concatenate([hist[cmd][:, i], hist[ach][:, i]]) * scale)
            ax.set_ylabel(ylabel)
            _row_label(ax, lab)
    for ax in axes.ravel():
        end_lines(ax, {"jsbsim": metrics})
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles = [Line2D([], [], color="black", lw=1.0, label="commanded (after saturation)"),
               Line2D([], [], color=level_color("jsbsim"), lw=1.2, label="achieved (jsbsim)"), limit_handle()]
    fig.legend(handles=handles + end_handles({"jsbsim": metrics}), loc="outside right center", fontsize=8)
    comparison_title(fig, "Idealization audit: commanded vs achieved controls", scenario, {"jsbsim": metrics})
    return save(fig, path)


def _audit_angles(scenario, hist, metrics, path):
    names = [n for n in ("alpha", "beta") if n in hist]
    fig, axes = _grid(len(names), 1, width=10.0, row_height=2.8)
    labels = {"alpha": "α (thrust off the velocity) [deg]", "beta": "β (sideslip) [deg]"}
    for ax, name in zip(axes[:, 0], names):
        for i in range(scenario.n_uav):
            ax.plot(hist["t"], np.degrees(hist[name][:, i]), color=uav_color(i), lw=1.2)
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_ylabel(labels[name])
        end_lines(ax, {"jsbsim": metrics})
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.legend(handles=uav_handles(scenario) + end_handles({"jsbsim": metrics}), loc="outside right center",
               fontsize=8)
    comparison_title(fig, "Idealization audit: angle of attack and sideslip (the paper assumes both away)",
                     scenario, {"jsbsim": metrics})
    return save(fig, path)


# --- Markdown ---------------------------------------------------------------------------

def fmt(value, digits: int = 2) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}f}" if abs(value) < 1e6 else f"{value:.3e}"
    return str(value)


def md_table(header: list[str], rows: list[list]) -> str:
    def cell(c) -> str:
        return (c if isinstance(c, str) else fmt(c)).replace("|", "\\|")  # '|' in |x| would split the cell

    lines = ["| " + " | ".join(map(cell, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(cell, row)) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def _scenario_section(sc) -> str:
    index = sc.uav_index()
    lap = sc.laplacian()
    access = set(sc.reference.access)
    ids = [u.id for u in sc.uavs]
    uav_rows = [[str(u.id), _vec(u.position_m), f"{u.speed_mps:g}", f"{u.gamma_deg:g}", f"{u.chi_deg:g}",
                 _vec(sc.formation_offsets_m[k]),
                 ", ".join(str(ids[j]) for j in np.flatnonzero(lap[index[u.id]] < 0)),
                 "yes" if u.id in access else "no"] for k, u in enumerate(sc.uavs)]
    radii = obstacle_radii(sc)
    obs_rows = [[str(k + 1), _vec(o.center_m), f"{o.radius_m:g}", f"{radii['collision'][k]:g}",
                 f"{radii['safety'][k]:g}", f"{radii['detection'][k]:g}"] for k, o in enumerate(sc.obstacles)]
    w, r, lim, af, g, tm = sc.weights, sc.radii, sc.limits, sc.airframe, sc.gust, sc.timing
    pm = af.constants()
    text = [f"## Scenario\n\n{sc.description or sc.name}\n",
            md_table(["UAV", "initial position [m]", "V0 [m/s]", "γ0 [deg]", "χ0 [deg]", "offset σ [m]",
                      "neighbours", "reference access"], uav_rows)]
    if obs_rows:
        text.append("\n" + md_table(["obstacle", "centre [m]", "r_k [m]", "collision r + r_k [m]",
                                     "safety r_k + r_safe [m]", "detection R + r_k [m]"], obs_rows))
    else:
        text.append("\nNo obstacles.\n")
    text.append(f"""
- Reference: from {_vec(sc.reference.start_m)} m at {_vec(sc.reference.velocity_mps)} m/s, \
known to UAV {", ".join(map(str, sc.reference.access))}.
- Weights: w_p = {w.w_p:g}, w_v = {w.w_v:g}, w_c = {w.w_c:g}, w_tp = {w.w_tp:g}, w_tv = {w.w_tv:g}.
- Radii: r = {r.uav_m:g} m, R = {r.detection_m:g} m, r_safe = {r.safe_m:g} m.
- Limits: {lim.thrust_min_n:g} ≤ T ≤ {lim.thrust_max_n:g} N, {lim.n_g_min:g} ≤ n_g ≤ {lim.n_g_max:g}, \
|φ| ≤ {lim.bank_max_deg:g} deg.
- Airframe (point mass): m = {pm.mass_kg:g} kg, S = {pm.wing_area_m2:g} m², C_D0 = {pm.cd0:g}, \
k_d = {pm.k_d:g}, k_n = {pm.k_n:g}, ρ = {pm.rho_kgm3:g} kg/m³; 6-DOF airframe `{af.jsbsim}`\
{_params_text(af)}. {airframe_constants_text(sc)}
- Gust (67): {"on" if g.enabled else "off"}, V_m = {g.mean_wind_mps:g} m/s, σ = {g.turbulence_sigma_mps:g} m/s \
redrawn every {g.turbulence_hold_s:g} s, toward {g.direction_deg:g} deg; JSBSim Dryden W20 = \
{sc.turbulence.wind_at_20ft_mps:.4g} m/s.
- Timing: {tm.duration_s:g} s, guidance {tm.guidance_rate_hz:g} Hz, idealized plants RK4 \
{tm.integration_step_s:g} s, JSBSim {tm.jsbsim_rate_hz:g} Hz; seed {sc.seed}.
- Communication: {_communication_text(sc.communication)}
- Sensing: {_sensing_text(sc.sensing)}
""")
    return "\n".join(text)


def _communication_text(c) -> str:
    if not c.enabled:
        return "perfect (the paper's): every UAV has its neighbours' and the reference's exact states."
    loss = c.loss
    lost = ("no loss" if loss.model == "none" else
            f"Bernoulli loss {loss.probability:g}" if loss.model == "bernoulli" else
            f"Gilbert-Elliott loss (enter {loss.burst_enter_probability:g}, exit {loss.burst_exit_probability:g}, "
            f"{loss.loss_in_burst:g} in a burst, {loss.probability:g} outside)")
    held = "last value held" if c.hold == "last" else "last value extrapolated with its velocity"
    return (f"{c.update_rate_hz:g} Hz broadcasts, latency {c.latency_s:g} s + jitter {c.latency_jitter_s:g} s, "
            f"{lost}, {held}; reference {'over a link' if c.reference_link else 'exact'}.")


def _sensing_text(s) -> str:
    if not s.enabled:
        return "exact (the paper's): own states, objects and, at the 6-DOF level, the autopilots' inputs."
    return (f"GNSS {s.gnss_rate_hz:g} Hz, σ {s.position_sigma_m:g} m horizontal, {s.vertical_sigma_m:g} m "
            f"vertical, {s.velocity_sigma_mps:g} m/s; objects σ {s.object_sigma_m:g} m + "
            f"{s.object_sigma_per_m:g} × range; 6-DOF autopilot sensors (white per JSBSim sample) attitude "
            f"{s.attitude_sigma_deg:g} deg + bias σ {s.attitude_bias_sigma_deg:g} deg, rates {s.rate_sigma_dps:g} "
            f"deg/s, α/β {s.airdata_angle_sigma_deg:g} deg, airspeed {s.airspeed_sigma_mps:g} m/s, load factor "
            f"{s.load_factor_sigma_g:g} g.")


def _key_rows(sc, runs) -> list[list]:
    levels = list(runs)
    m = {lv: runs[lv][1] for lv in levels}
    ids = [str(u.id) for u in sc.uavs]

    def row(label, get):
        return [label, *(get(m[lv]) for lv in levels)]

    def sub(key, *path):
        def get(x):
            value = x.get(key)
            for p in path:
                value = None if value is None else value.get(p)
            return value
        return get

    def final(get):  # a final value of a run that ended early says when it was taken
        def at(x):
            value = get(x)
            return f"{fmt(value)} at t = {x['final_time_s']:.2f} s" if value is not None and x.get("ended_early") \
                else value
        return at

    rows = [row("status", lambda x: x["status"] + (f" ({x['status_reason']})" if x.get("status_reason") else "")),
            row("end time [s]", sub("end_time_s")),
            row("min separation [m]", sub("min_separation_m")),
            row("min separation pair", lambda x: "-".join(map(str, x["min_separation_pair"]))
                if x.get("min_separation_pair") else None),
            row("min separation time [s]", sub("min_separation_time_s")),
            row("min obstacle distance [m]", sub("min_obstacle_distance_m"))]
    for k in range(len(sc.obstacles)):
        rows.append(row(f"obstacle {k + 1} clearance d − r − r_k [m]", lambda x, k=k: clearance_text(x, k + 1)))
    rows += [row("collision (metrics flag)", sub("collision")),
             row("collisions: entry, deepest penetration r + r_k − d", collisions_text),
             row("formation error final [m]", final(sub("formation_error_final_m"))),
             row("formation velocity spread final [m/s]", final(sub("formation_velocity_spread_final_mps"))),
             row("formation settle time [s]", sub("formation_settle_time_s")),
             row("tracking error final [m]", final(sub("tracking_error_final_m"))),
             row("tracking velocity error final [m/s]", final(sub("tracking_velocity_error_final_mps")))]
    rows += [row(f"final altitude UAV {i} [m]", final(sub("final_altitude_m", i))) for i in ids]
    rows += [row(f"final velocity UAV {i} [m/s]",
                 final(lambda x, i=i: _vec([round(c, 2) for c in x["final_velocity_mps"][i]])
                       if "final_velocity_mps" in x else None)) for i in ids]
    rows += [row(f"min speed UAV {i} [m/s]", sub("min_speed_mps", i)) for i in ids]
    rows += [row(f"saturated n_g / φ / T UAV {i} [% of ticks]",
                 lambda x, i=i: " / ".join(f"{100 * x['saturation_fraction'][i][c]:.1f}"
                                           for c in ("n_g", "phi", "thrust"))
                 if "saturation_fraction" in x else None) for i in ids]
    rows.append(row("wall time [s]", sub("wall_time_s")))
    return rows


def clearance_text(metrics: dict, obstacle: int) -> str | None:
    """An obstacle's clearance as measured: the deepest point of a collision with it (or the
    point where the run stopped inside it), 'not reached' for a run that ended before any UAV
    came near it, else the closest approach."""
    o = next((d for d in metrics.get("obstacle_distances_m", []) if d["obstacle"] == obstacle), None)
    if o is None:
        return None
    if o["clearance_m"] is None:
        return o.get("not_measured", "not measured")
    hits = [c for c in metrics.get("collisions", []) if c["object"] == f"obstacle {obstacle}"]
    if hits:
        first = min(hits, key=lambda c: c["entry_time_s"])
        inside = any(not c["penetration_complete"] for c in hits)
        return (f"{o['clearance_m']:.2f} {'when the run ended inside, not the deepest' if inside else 'deepest'} "
                f"(UAV {o['uav']}, t = {o['time_s']:.2f} s; first entry t = {first['entry_time_s']:.2f} s)")
    text = f"{o['clearance_m']:.2f} (UAV {o['uav']}, t = {o['time_s']:.2f} s)"
    return text if o.get("reached", True) else text + ", never within its detection range"


def collisions_text(metrics: dict) -> str | None:
    """Every collision: who, what, entry time, deepest penetration, exit (or still inside)."""
    if "collisions" not in metrics:
        return None
    parts = [f"UAV {c['uav']} / {c['object']}: in at {c['entry_time_s']:.2f} s, "
             + (f"{c['penetration_m']:.2f} m deepest, out at {c['exit_time_s']:.2f} s" if c["exit_time_s"] is not None
                else f"{c['penetration_m']:.2f} m deep when the run ended inside (not the deepest)")
             for c in metrics["collisions"]]
    return "; ".join(parts) or f"none (on_collision: {metrics.get('on_collision', 'stop')})"


def _margins_section(sc, runs, margins) -> str:
    rows = []
    for lv, mg in margins.items():
        rows.append([lv, "UAV-UAV", mg["min_separation_m"], mg["collision_distance_m"], mg["separation_margin_m"],
                     mg["separation_safety_gap_m"], fmt(mg["entered_collision_region"])])
        for o in mg["obstacles"]:
            where = "not reached" if o["time_s"] is None else f"UAV {o['uav']}, t = {o['time_s']:.2f} s"
            rows.append([lv, f"obstacle {o['obstacle']} ({where})",
                         o["min_distance_m"], o["collision_distance_m"], o["clearance_m"], o["safety_gap_m"],
                         fmt(o["entered_collision_region"])])
    return ("## Safety margins\n\nCentre distances are 3-D. Margin = min distance − collision distance "
            "(2r between UAVs, r + r_k to an obstacle); safety gap = min distance − r̄ − r_safe (negative: "
            "the UAV was inside the safety circle the avoidance steers for). 'Entered' is recomputed from the "
            "logged distances at the guidance ticks.\n\n"
            + md_table(["level", "pair", "min distance [m]", "collision distance [m]", "margin [m]",
                        "safety gap [m]", "entered collision region"], rows))


def _faults_section(sc, metrics: dict) -> str:
    """The scripted faults as each level applied them, and their resilience metrics (none: "")."""
    if not sc.faults.events:
        return ""
    text = ["## Faults in flight\n",
            f"Scripted events (docs/faults.md); a lost UAV is treated as `{sc.faults.lost_uav}`. "
            "Errors and recovery over the survivors (neither lost nor with a failed motor); settled = "
            "formation error < 5 m and velocity spread < 1 m/s to the end.\n"]
    rows = []
    for level, m in metrics.items():
        applied = {e["event"]: e for e in m.get("faults", {}).get("events", [])}
        for entry in m.get("resilience", []):
            end = entry.get("failed_uav_end")
            healthy = entry.get("healthy_uav_end")
            rows.append([level, f"{entry['kind']}" + ("" if entry["uav"] is None else f" UAV {entry['uav']}"),
                         fmt(entry["at_s"]), applied[entry["event"]]["effect"],
                         "yes" if entry["recovered"] else "**no**", fmt(entry["time_to_recover_s"]),
                         fmt(entry["formation_error_final_m"]), fmt(entry["tracking_error_final_m"]),
                         fmt(entry["closest_survivors_after_m"]),
                         "-" if end is None else f"{end['status']} at {fmt(end['time_s'])} s",
                         "-" if healthy is None else f"UAV {healthy['uav']} {healthy['status']} at {fmt(healthy['time_s'])} s"])
        if not m.get("resilience"):
            rows.append([level, "(not reached: the run ended before)", "", "", "", "", "", "", "", "", ""])
    text.append(md_table(["level", "fault", "at [s]", "effect at the level", "recovered", "to recover [s]",
                          "form. err. final [m]", "track. err. final [m]", "closest survivors after [m]",
                          "failed UAV's end", "healthy UAV's end"], rows))
    return "\n".join(text)


def _deviation_section(sc, dev_stats) -> str:
    if not dev_stats:
        return ""
    text = ["## Cost of the idealizations: trajectory deviation between levels\n",
            "‖p(level) − p(baseline)‖ per UAV, same seed, the baseline interpolated onto the level's ticks "
            "where both runs exist. Point mass vs double integrator is the cost of the paper's own plant "
            "against its design model; jsbsim vs point mass is the cost of the paper's point-mass "
            "idealizations.\n"]
    rows = []
    for (level, base), st in dev_stats.items():
        for uav, s in st["per_uav"].items():
            rows.append([f"{level} vs {base}", uav, s["max_m"], s["time_of_max_s"], s["final_m"], st["t_end_s"]])
    text.append(md_table(["comparison", "UAV", "max [m]", "t of max [s]", "final [m]", "compared up to t [s]"], rows))
    text.append("\n![trajectory deviation](deviation.png)\n")
    return "\n".join(text)


def _audit_section(sc, audit, jsbsim_metrics: dict | None) -> str:
    if audit is None:
        why = ("No jsbsim run in this comparison" if jsbsim_metrics is None else
               f"The jsbsim run did not fly ({jsbsim_metrics['status']}: {jsbsim_metrics.get('status_reason', '')})")
        return (f"## Idealization audit (jsbsim)\n\n{why}: the audit of the paper's idealizations (instant "
                "controls, thrust along the velocity, coordinated flight) is skipped.\n")
    text = ["## Idealization audit (jsbsim)\n",
            "Commanded = the saturated command the guidance handed the plant; achieved = what the 6-DOF "
            "airframe flew. The paper's point mass achieves its command instantly and exactly.\n"]
    label = {cmd: lab for cmd, _, lab, _ in AUDIT_CHANNELS}
    rows = [[label[ch], uav, s["rms"], s["mean"], s["max_abs"]] for ch, per in audit["tracking"].items()
            for uav, s in per.items()]
    if rows:
        text.append(md_table(["channel", "UAV", "RMS cmd − ach", "mean cmd − ach",
                              "max |cmd − ach|"], rows))
        text.append("\n![commanded vs achieved](audit_controls.png)\n")
    ang = audit["angles"]
    if "alpha" in ang or "beta" in ang:
        share = ang.get("thrust_lift_share_max", {})
        def stat(name, uav, key):
            return ang.get(name, {}).get(uav, {}).get(key)

        rows = [[uav, stat("alpha", uav, "rms_deg"), stat("alpha", uav, "max_abs_deg"), stat("beta", uav, "rms_deg"),
                 stat("beta", uav, "max_abs_deg"), share.get(uav)] for uav in (str(u.id) for u in sc.uavs)]
        text.append("\n" + md_table(["UAV", "α RMS [deg]", "max |α| [deg]", "β RMS [deg]", "max |β| [deg]",
                                     "max |T sin α| / (m g)"], rows))
        text.append("\n![alpha and beta](audit_alpha_beta.png)\n")
    return "\n".join(text)


def _closing_numbers(sc, runs, margins, dev_stats, audit) -> str:
    lines = ["## Numbers for the closing note\n"]
    for lv, (_, m) in runs.items():
        mg = margins[lv]
        obs = "; ".join(f"obstacle {o['obstacle']}: " + (o.get("not_measured", "") if o["min_distance_m"] is None else
                        f"{o['min_distance_m']:.2f} m (clearance {clearance_text(m, o['obstacle'])}, "
                        f"safety gap {o['safety_gap_m']:.2f} m)") for o in mg["obstacles"])
        end = "" if m["status"] == "ok" else f" at t = {m['end_time_s']:.2f} s ({m['status_reason']})"
        at = f" at t = {m['final_time_s']:.2f} s" if m.get("ended_early") else ""
        hits = collisions_text(m)
        lines.append(f"- **{lv}**: {m['status']}{end}; min separation {fmt(m.get('min_separation_m'))} m "
                     f"(margin {fmt(mg['separation_margin_m'])} m over 2r); {obs or 'no obstacles'}; "
                     + (f"collisions {hits}; " if hits else "")
                     + f"formation error final{at} {fmt(m.get('formation_error_final_m'))} m, settle "
                     f"{fmt(m.get('formation_settle_time_s'))} s; tracking error final{at} "
                     f"{fmt(m.get('tracking_error_final_m'))} m / "
                     f"{fmt(m.get('tracking_velocity_error_final_mps'))} m/s; "
                     f"wall {fmt(m.get('wall_time_s'))} s.")
    for (level, base), st in dev_stats.items():
        worst = max(st["per_uav"].items(), key=lambda kv: -1 if kv[1]["max_m"] is None else kv[1]["max_m"])
        lines.append(f"- Deviation {level} vs {base}: largest {fmt(worst[1]['max_m'])} m (UAV {worst[0]}, "
                     f"t = {fmt(worst[1]['time_of_max_s'])} s), compared up to t = {fmt(st['t_end_s'])} s.")
    if audit is not None:
        for ch, per in audit["tracking"].items():
            worst = max(per.items(), key=lambda kv: kv[1]["rms"])
            lines.append(f"- jsbsim {ch} tracking: worst RMS {worst[1]['rms']:.3g} (UAV {worst[0]}), "
                         f"max |error| {max(s['max_abs'] for s in per.values()):.3g}.")
        for name in ("alpha", "beta"):
            if name in audit["angles"]:
                lines.append(f"- jsbsim max |{name}|: "
                             f"{max(s['max_abs_deg'] for s in audit['angles'][name].values()):.2f} deg.")
    lines.append("\nAll numbers are in `summary.json`; every metric per level is in `comparison.csv`.\n")
    return "\n".join(lines)


def write_comparison(scenario, runs: dict, folder) -> dict:
    """Write the comparison of ``runs`` (level -> (history, metrics), in order) into ``folder``.
    Returns the summary (the contents of summary.json)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    sc = scenario
    metrics = {lv: m for lv, (_, m) in runs.items()}
    flown = {lv: (h, m) for lv, (h, m) in runs.items() if len(h["t"]) > 1}
    flown_metrics = {lv: m for lv, (_, m) in flown.items()}

    plan = [("Top view", _compare_top_view, "compare_top_view.png", ()),
            ("3-D trajectories", _compare_3d, "compare_trajectory_3d.png", ())]
    plan += [(f"{AXIS_LABELS[a]} and its rate", _compare_axis, f"compare_position_velocity_{AXIS_NAMES[a]}.png", (a,))
             for a in range(3)]
    plan += [("V, γ, χ", _compare_flight_angles, "compare_flight_angles.png", ()),
             ("Controls", _compare_controls, "compare_controls.png", ())]
    if sc.n_uav > 1:
        plan.append(("UAV-UAV distances", _compare_distances_uav, "compare_distances_uav.png", ()))
    if sc.obstacles:
        plan.append(("UAV-obstacle distances", _compare_distances_obstacles, "compare_distances_obstacles.png", ()))
    figures = [(caption, draw(sc, flown, flown_metrics, *args, folder / name))
               for caption, draw, name, args in plan] if flown else []

    deviations = {(lv, base): trajectory_deviation(flown[lv][0], flown[base][0])
                  for lv, base in DEVIATION_PAIRS if lv in flown and base in flown}
    dev_stats = {pair: deviation_stats(sc, t, dev) for pair, (t, dev) in deviations.items()}
    if any(len(t) for t, _ in deviations.values()):
        _deviation_figure(sc, deviations, metrics, folder / "deviation.png")
    else:
        dev_stats = {}

    audit = None
    if "jsbsim" in flown:
        hist = flown["jsbsim"][0]
        audit = audit_stats(sc, hist)
        if any(ach in hist for _, ach, _, _ in AUDIT_CHANNELS):
            _audit_controls(sc, hist, metrics["jsbsim"], folder / "audit_controls.png")
        if "alpha" in hist or "beta" in hist:
            _audit_angles(sc, hist, metrics["jsbsim"], folder / "audit_alpha_beta.png")

    margins = {lv: safety_margins(sc, m, runs[lv][0]) for lv, m in metrics.items()}
    summary = {"scenario": sc.name, "levels": list(runs), "readings": sc.readings.model_dump(),
               "key_metrics": {lv: {k: m.get(k) for k in (
                   "status", "status_reason", "end_time_s", "min_separation_m", "min_separation_pair",
                   "min_separation_time_s", "min_obstacle_distance_m", "final_time_s", "ended_early",
                   "collisions", "formation_error_final_m",
                   "formation_settle_time_s", "tracking_error_final_m", "tracking_velocity_error_final_mps",
                   "collision", "wall_time_s")} for lv, m in metrics.items()},
               "safety_margins": margins,
               "deviation": {f"{lv} vs {base}": st for (lv, base), st in dev_stats.items()},
               "audit": audit}
    atomic.write_text(folder / "comparison.csv", comparison_csv(runs))
    atomic.write_json(folder / "summary.json", summary)

    levels = list(runs)
    per_run = [f"[{lv}]({lv}/plots/)" for lv in levels if (folder / lv / "plots").is_dir()]
    readings = sc.readings.model_dump()
    md = [f"# Comparison: {sc.name} at {', '.join(levels)}\n",
          _scenario_section(sc),
          "## Readings in force\n\nThe named interpretations of the paper's ambiguities "
          "(docs/model.md, 'Readings'), the same for every level:\n\n"
          + md_table(["reading", "value"], [[k, str(v)] for k, v in readings.items()]),
          "## Metrics side by side\n\n" + md_table(["metric", *levels], _key_rows(sc, runs))
          + "\nEvery metric: [comparison.csv](comparison.csv).\n",
          _margins_section(sc, runs, margins),
          _faults_section(sc, metrics),
          "## Figures\n\nOne colour per level"
          + (", per-run figures: " + ", ".join(per_run) if per_run else "") + ". The double integrator flies "
          "the law's acceleration directly: its controls are what the inverse map (6) would command, not "
          "flown.\n\n"
          + "\n".join(f"### {cap}\n\n![{cap}]({p.name})\n" for cap, p in figures),
          _deviation_section(sc, dev_stats),
          _audit_section(sc, audit, metrics.get("jsbsim")),
          _closing_numbers(sc, runs, margins, dev_stats, audit)]
    atomic.write_text(folder / "report.md", "\n".join(s for s in md if s))
    return summary
