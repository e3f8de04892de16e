"""The paper's figures (Wang & Xin 2013, Figs. 5-17) for one run, headless.

    trajectory_3d.png          3-D trajectories, obstacles as spheres (Figs. 5, 11)
    top_view.png               x-y with detection / safety circles, zooms on the obstacles met (Figs. 6, 12)
    position_velocity_x.png    x and x-dot (Figs. 7, 14); likewise _y (Figs. 8, 15) and _h (Figs. 9, 16)
    flight_angles.png          V, gamma, chi (Fig. 10, top)
    controls.png               n_g, phi, T after saturation, raw values lighter, limits dashed (Fig. 10, bottom)
    distances_uav.png          UAV-UAV centre distances with the collision/safety/detection thresholds
    distances_obstacles.png    UAV-obstacle centre distances with the same thresholds (Fig. 13)
    extras.png                 the plant's extra logged channels, when it has any

Figures are built on ``matplotlib.figure.Figure`` (no pyplot state, Agg canvas) and written
atomically. The helpers here are shared with :mod:`uavform.reporting.comparison` for the overlays.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import NullFormatter
from matplotlib.patches import Circle

from uavform.sim import atomic

FIGSIZE = (10.0, 6.0)
DPI = 110
UAV_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
              "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan")
PAIR_COLORS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666")
THRESHOLD_STYLE = {  # colour, line style of the distance thresholds
    "collision": ("tab:red", "--"),
    "safety": ("darkorange", ":"),
    "detection": ("dimgray", "-."),
}
AXIS_NAMES = ("x", "y", "h")
AXIS_LABELS = ("x (north)", "y (east)", "h (altitude)")


def uav_color(i: int) -> str:
    return UAV_COLORS[i % len(UAV_COLORS)]


def uav_labels(scenario) -> list[str]:
    return [f"UAV {u.id}" for u in scenario.uavs]


def new_figure(figsize=FIGSIZE) -> Figure:
    return Figure(figsize=figsize, dpi=DPI, layout="constrained")


def save(fig: Figure, path: Path) -> Path:
    """Render to memory, then write atomically: a reader never sees half a PNG."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    atomic.write_bytes(path, buf.getvalue())
    return Path(path)


def status_text(metrics: dict) -> str:
    status = metrics.get("status", "ok")
    if status == "ok":
        return "status ok"
    return f"status {status} at t = {metrics.get('end_time_s', float('nan')):.2f} s"


def suptitle(fig: Figure, what: str, scenario, metrics: dict, level: str | None = None) -> None:
    level = level or metrics.get("model", "")
    fig.suptitle(f"{what}\n{scenario.name} | {level} | {status_text(metrics)}", fontsize=11)


def mark_end(ax, metrics: dict, color="tab:red") -> None:
    """A faulted run's end time as a vertical line, so truncated curves are not misread."""
    if metrics.get("status", "ok") != "ok":
        ax.axvline(metrics["end_time_s"], color=color, ls=":", lw=1.2)


def end_handle(metrics: dict, color="tab:red") -> list:
    if metrics.get("status", "ok") == "ok":
        return []
    return [Line2D([], [], color=color, ls=":", lw=1.2, label=f"run end ({metrics['status']})")]


def reference_track(scenario, t: np.ndarray):
    """Reference position (K,3) and velocity (3,) of the straight-line reference."""
    v_ref = np.asarray(scenario.reference.velocity_mps, dtype=float)
    return np.asarray(scenario.reference.start_m, dtype=float) + t[:, None] * v_ref, v_ref


def reference_label(scenario) -> str:
    return "reference (UAV " + ", ".join(str(a) for a in scenario.reference.access) + ")"


def obstacle_radii(scenario) -> dict[str, np.ndarray]:
    """Per obstacle: body r_k, safety circle r_k + r_safe, detection R + r_k, collision r + r_k."""
    r_k = scenario.obstacle_radii()
    rad = scenario.radii
    return {"body": r_k, "safety": r_k + rad.safe_m, "detection": r_k + rad.detection_m,
            "collision": r_k + rad.uav_m}


def pair_thresholds(scenario, r_bar: float) -> dict[str, float]:
    """Centre-distance thresholds of a UAV against an object of radius r_bar."""
    rad = scenario.radii
    return {"collision": rad.uav_m + r_bar, "safety": r_bar + rad.safe_m, "detection": rad.detection_m + r_bar}


def log_distance_axis(ax) -> None:
    """Log scale for distances: thresholds of 3 m and 100 m and a separation of kilometres
    stay readable on one axis. Minor ticks unlabelled (they crowd short ranges)."""
    ax.set_yscale("log")
    ax.yaxis.set_minor_formatter(NullFormatter())


THRESHOLD_NAMES = {"collision": "collision r + r̄", "safety": "safety r̄ + r_safe", "detection": "detection R + r̄"}


def threshold_lines(ax, thresholds: dict[str, float]) -> list:
    """Threshold lines, each value written in the right margin (not in a legend box that
    would cover data); returns generic legend handles, valid for any r̄."""
    handles = []
    for key, value in thresholds.items():
        color, ls = THRESHOLD_STYLE[key]
        ax.axhline(value, color=color, ls=ls, lw=1.2)
        ax.annotate(f"{value:g} m", (1.0, value), xycoords=("axes fraction", "data"), xytext=(3, 0),
                    textcoords="offset points", va="center", fontsize=7, color=color)
        handles.append(Line2D([], [], color=color, ls=ls, lw=1.2, label=THRESHOLD_NAMES[key]))
    return handles


def uav_handles(scenario, **style) -> list:
    return [Line2D([], [], color=uav_color(i), label=lab, **style) for i, lab in enumerate(uav_labels(scenario))]


def draw_obstacles_xy(ax, scenario, label: bool = True) -> list:
    """Obstacle bodies (filled), safety circles (r_k + r_safe) and detection circles (R + r_k)."""
    centers, radii = scenario.obstacle_centers(), obstacle_radii(scenario)
    for k, c in enumerate(centers):
        ax.add_patch(Circle(c[:2], radii["body"][k], color="black", alpha=0.8, zorder=3))
        color, ls = THRESHOLD_STYLE["safety"]
        ax.add_patch(Circle(c[:2], radii["safety"][k], fill=False, color=color, ls=ls, lw=1.3, zorder=3))
        color, ls = THRESHOLD_STYLE["detection"]
        ax.add_patch(Circle(c[:2], radii["detection"][k], fill=False, color=color, ls=ls, lw=1.1, zorder=3))
        if label:
            ax.annotate(f"obstacle {k + 1}", c[:2], xytext=(4, 4), textcoords="offset points", fontsize=8, zorder=4)
    if not len(centers):
        return []
    return [Line2D([], [], marker="o", color="black", ls="", label="obstacle r_k"),
            Line2D([], [], color=THRESHOLD_STYLE["safety"][0], ls=":", label="safety circle r_k + r_safe"),
            Line2D([], [], color=THRESHOLD_STYLE["detection"][0], ls="-.", label="detection circle R + r_k")]


def obstacles_met(scenario, histories) -> list[int]:
    """Obstacles some UAV came within three detection radii of: the ones worth a zoom."""
    n = scenario.n_uav
    reach = 3.0 * obstacle_radii(scenario)["detection"]
    met = []
    for k in range(len(reach)):
        d = [np.nanmin(h["distance"][:, :, n + k]) for h in histories if len(h["t"])]
        if d and min(d) < reach[k]:
            met.append(k)
    return met


def top_view_figure(scenario, histories):
    """The x-y figure of one or several runs: the whole trajectories on top and, below, a zoom
    on each obstacle some UAV came near. Returns (fig, panels, obstacles met)."""
    met = obstacles_met(scenario, histories)
    fig = new_figure((10.0, 8.0 if met else 6.0))
    grid = fig.add_gridspec(2 if met else 1, max(1, len(met)), height_ratios=[1.2, 1] if met else [1])
    panels = [fig.add_subplot(grid[0, :])] + [fig.add_subplot(grid[1, j]) for j in range(len(met))]
    return fig, panels, met


def finish_top_view(scenario, panels, met) -> list:
    """Obstacles, axis labels and grid on every panel, the zooms; the obstacles' legend handles."""
    handles = []
    for ax in panels:
        drawn = draw_obstacles_xy(ax, scenario, label=ax is panels[0])
        handles = handles or drawn
        ax.set_xlabel("x (north) [m]")
        ax.set_ylabel("y (east) [m]")
        ax.grid(alpha=0.3)
    for ax, k in zip(panels[1:], met):
        zoom_to_obstacle(ax, scenario, k)
    return handles


def zoom_to_obstacle(ax, scenario, k: int) -> None:
    c = scenario.obstacle_centers()[k]
    half = obstacle_radii(scenario)["detection"][k]
    ax.set_xlim(c[0] - 2.2 * half, c[0] + 2.2 * half)
    ax.set_ylim(c[1] - 1.6 * half, c[1] + 1.6 * half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_title(f"obstacle {k + 1} (equal scale)", fontsize=9)


def sphere(ax, center, radius, color, alpha) -> None:
    u, w = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    ax.plot_surface(center[0] + radius * np.cos(u) * np.sin(w), center[1] + radius * np.sin(u) * np.sin(w),
                    center[2] + radius * np.cos(w), color=color, alpha=alpha, linewidth=0, shade=False)


def draw_obstacles_3d(ax, scenario) -> list:
    """Bodies as spheres; the detection region as its horizontal ring at the obstacle's
    altitude (a 230 m sphere would set the altitude axis and flatten every trajectory)."""
    centers, radii = scenario.obstacle_centers(), obstacle_radii(scenario)
    ring = np.linspace(0, 2 * np.pi, 90)
    for k, c in enumerate(centers):
        sphere(ax, c, radii["body"][k], "black", 0.7)
        for key in ("safety", "detection"):
            color, ls = THRESHOLD_STYLE[key]
            ax.plot(c[0] + radii[key][k] * np.cos(ring), c[1] + radii[key][k] * np.sin(ring), np.full_like(ring, c[2]),
                    color=color, ls=ls, lw=1.0)
        ax.text(c[0], c[1] + radii["detection"][k], c[2], f"obstacle {k + 1}", fontsize=8)
    if not len(centers):
        return []
    return [Line2D([], [], marker="o", color="black", ls="", label="obstacle (sphere r_k)"),
            Line2D([], [], color=THRESHOLD_STYLE["safety"][0], ls=":", label="safety circle r_k + r_safe"),
            Line2D([], [], color=THRESHOLD_STYLE["detection"][0], ls="-.", label="detection circle R + r_k")]


def style_3d(ax, positions: list[np.ndarray], scenario) -> None:
    """Altitude axis fitted to the flown altitudes and obstacle bodies, at least 20 m tall."""
    h = np.concatenate([p[..., 2].ravel() for p in positions]
                       + [scenario.obstacle_centers()[:, 2] + s * scenario.obstacle_radii() for s in (-1, 1)])
    h = h[np.isfinite(h)]
    mid, half = 0.5 * (h.min() + h.max()), max(10.0, 0.55 * (h.max() - h.min()))
    ax.set_zlim(mid - half, mid + half)
    ax.set_xlabel("x (north) [m]", labelpad=12)
    ax.set_ylabel("y (east) [m]", labelpad=8)
    ax.set_zlabel("h [m]", labelpad=6)
    ax.set_box_aspect((3.0, 1.4, 0.8), zoom=1.2)
    ax.view_init(elev=22, azim=-60)


def control_channels(scenario):
    """(key, raw key, label, scale to plotted unit, lower limit, upper limit) per control."""
    lim = scenario.limits
    return (("n_g", "n_g_raw", "n_g [g]", 1.0, lim.n_g_min, lim.n_g_max),
            ("phi", "phi_raw", "φ (bank) [deg]", np.degrees(1.0), -lim.bank_max_deg, lim.bank_max_deg),
            ("thrust", "thrust_raw", "T [N]", 1.0, lim.thrust_min_n, lim.thrust_max_n))


def control_ylim(ax, lo: float, hi: float, shown: np.ndarray, raw: np.ndarray | None = None) -> bool:
    """Fit the axis to the limits and the shown values, not to the raw values: the raw
    command can reach 1e7 N near the map's singularities and would flatten everything else.
    Returns True when raw data lie outside the axis."""
    shown = shown[np.isfinite(shown)]
    data_lo, data_hi = min(lo, shown.min(initial=lo)), max(hi, shown.max(initial=hi))
    pad = 0.15 * (data_hi - data_lo)
    ax.set_ylim(data_lo - pad, data_hi + pad)
    raw = np.array([]) if raw is None else raw[np.isfinite(raw)]
    return bool(raw.size and (raw.min() < data_lo - pad or raw.max() > data_hi + pad))


def limit_lines(ax, lo: float, hi: float) -> None:
    for value in (lo, hi):
        ax.axhline(value, color="black", ls="--", lw=1.0)


def limit_handle() -> Line2D:
    return Line2D([], [], color="black", ls="--", lw=1.0, label="limit (scenario.limits)")


def axis_series(history, kind: str, axis: int) -> np.ndarray:
    return history["p" if kind == "position" else "v"][:, :, axis]


def unwrapped_deg(angle: np.ndarray) -> np.ndarray:
    """Heading unwrapped along time so a turn through ±180 deg is not drawn as a jump."""
    return np.degrees(np.unwrap(angle, axis=0))


ANGLE_EXTRAS = frozenset({"alpha", "beta", "theta", "euler_phi", "phi_achieved"})  # logged in rad


def extra_unit(name: str):
    """(label, scale) of an extra channel from its name: angles in rad are shown in deg."""
    if name.endswith("_mps"):
        return f"{name[:-4]} [m/s]", 1.0
    if name.endswith("_rad") or name in ANGLE_EXTRAS:
        return f"{name.removesuffix('_rad')} [deg]", np.degrees(1.0)
    if name.endswith("_n") or name == "thrust_achieved":
        return f"{name.removesuffix('_n')} [N]", 1.0
    if name.startswith("n_g"):
        return f"{name} [g]", 1.0
    if name.endswith("_m"):
        return f"{name[:-2]} [m]", 1.0
    return name, 1.0


# --- the per-run figures ----------------------------------------------------------------

def _top_view(scenario, history, metrics, path):
    t, p = history["t"], history["p"]
    n = scenario.n_uav
    fig, panels, met = top_view_figure(scenario, [history])
    active = history["in_detection"].any(axis=2)
    ended = metrics.get("status") != "ok"
    p_ref, _ = reference_track(scenario, t)
    for ax in panels:
        ax.plot(p_ref[:, 0], p_ref[:, 1], color="black", ls="--", lw=1.0)
        for i in range(n):
            ax.plot(p[:, i, 0], p[:, i, 1], color=uav_color(i), lw=1.4)
            # the segments where the avoidance term acts, drawn as a halo
            ax.plot(np.where(active[:, i], p[:, i, 0], np.nan), np.where(active[:, i], p[:, i, 1], np.nan),
                    color=uav_color(i), lw=6, alpha=0.25, solid_capstyle="butt")
            ax.plot(*p[0, i, :2], "o", color=uav_color(i), ms=5)
            ax.plot(*p[-1, i, :2], "x" if ended else ">", color=uav_color(i), ms=7)
    obs_handles = finish_top_view(scenario, panels, met)
    handles = (uav_handles(scenario)
               + [Line2D([], [], color="gray", lw=6, alpha=0.3, label="avoidance active (in R + r̄)"),
                  Line2D([], [], color="black", ls="--", lw=1.0, label=reference_label(scenario)),
                  Line2D([], [], color="gray", marker="o", ls="", label="start"),
                  Line2D([], [], color="gray", marker="x" if ended else ">", ls="",
                         label=f"run end ({metrics['status']})" if ended else "end")]
               + obs_handles)
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    suptitle(fig, "Top view (x-y)", scenario, metrics)
    return save(fig, path)


def _trajectory_3d(scenario, history, metrics, path):
    fig = new_figure((10.0, 6.5))
    ax = fig.add_subplot(projection="3d")
    p = history["p"]
    p_ref, _ = reference_track(scenario, history["t"])
    ax.plot(p_ref[:, 0], p_ref[:, 1], p_ref[:, 2], color="black", ls="--", lw=1.0)
    for i in range(scenario.n_uav):
        ax.plot(p[:, i, 0], p[:, i, 1], p[:, i, 2], color=uav_color(i), lw=1.4)
        ax.scatter(*p[0, i], color=uav_color(i), s=15)
    ended = metrics.get("status") != "ok"
    if ended:
        ax.scatter(p[-1, :, 0], p[-1, :, 1], p[-1, :, 2], c=[uav_color(i) for i in range(scenario.n_uav)],
                   marker="x", s=40)
    handles = uav_handles(scenario) + [Line2D([], [], color="black", ls="--", label=reference_label(scenario))]
    if ended:
        handles.append(Line2D([], [], color="gray", marker="x", ls="", label=f"run end ({metrics['status']})"))
    handles += draw_obstacles_3d(ax, scenario)
    style_3d(ax, [p], scenario)
    # below the box: at the right the legend would hide the altitude axis
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8)
    suptitle(fig, "3-D trajectories", scenario, metrics)
    return save(fig, path)


def _axis_history(scenario, history, metrics, axis, path):
    t = history["t"]
    fig = new_figure()
    axes = fig.subplots(2, 1, sharex=True)
    p_ref, v_ref = reference_track(scenario, t)
    name, label = AXIS_NAMES[axis], AXIS_LABELS[axis]
    for ax, kind in zip(axes, ("position", "velocity")):
        data = axis_series(history, kind, axis)
        for i in range(scenario.n_uav):
            ax.plot(t, data[:, i], color=uav_color(i), lw=1.3)
        ref = p_ref[:, axis] if kind == "position" else np.full_like(t, v_ref[axis])
        ax.plot(t, ref, color="black", ls="--", lw=1.0)
        mark_end(ax, metrics)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"{label} [m]")
    axes[1].set_ylabel(f"{name}-dot [m/s]")
    axes[1].set_xlabel("t [s]")
    handles = uav_handles(scenario) + [Line2D([], [], color="black", ls="--", label=reference_label(scenario))]
    fig.legend(handles=handles + end_handle(metrics), loc="outside right center", fontsize=8)
    suptitle(fig, f"Position {name} and velocity {name}-dot", scenario, metrics)
    return save(fig, path)


def _stacked_per_uav(scenario, history, metrics, series, title, path, fig_size=FIGSIZE):
    """One panel per (data (K, n), ylabel) of ``series``, one line per UAV, shared time axis."""
    t = history["t"]
    fig = new_figure(fig_size)
    axes = np.atleast_1d(fig.subplots(len(series), 1, sharex=True))
    for ax, (data, ylabel) in zip(axes, series):
        for i in range(scenario.n_uav):
            ax.plot(t, data[:, i], color=uav_color(i), lw=1.3)
        mark_end(ax, metrics)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.legend(handles=uav_handles(scenario) + end_handle(metrics), loc="outside right center", fontsize=8)
    suptitle(fig, title, scenario, metrics)
    return save(fig, path)


def _flight_angles(scenario, history, metrics, path):
    series = ((history["V"], "V [m/s]"), (np.degrees(history["gamma"]), "γ (flight path) [deg]"),
              (unwrapped_deg(history["chi"]), "χ (heading) [deg]"))
    return _stacked_per_uav(scenario, history, metrics, series, "Speed, flight-path angle and heading", path)


def _controls(scenario, history, metrics, path):
    t = history["t"]
    fig = new_figure((10.0, 7.0))
    axes = fig.subplots(3, 1, sharex=True)
    clipped = False
    for ax, (key, raw_key, ylabel, scale, lo, hi) in zip(axes, control_channels(scenario)):
        sat, raw = history[key] * scale, history[raw_key] * scale
        for i in range(scenario.n_uav):
            ax.plot(t, raw[:, i], color=uav_color(i), lw=1.0, alpha=0.4)
            ax.plot(t, sat[:, i], color=uav_color(i), lw=1.3)
        limit_lines(ax, lo, hi)
        clipped |= control_ylim(ax, lo, hi, sat, raw)
        mark_end(ax, metrics)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    raw_label = "raw (pre-saturation)" + (", clipped to the axis" if clipped else "")
    handles = (uav_handles(scenario) + [Line2D([], [], color="gray", alpha=0.4, label=raw_label), limit_handle()]
               + end_handle(metrics))
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    suptitle(fig, "Controls: commanded after saturation (solid), before saturation (light)", scenario, metrics)
    return save(fig, path)


MAX_UAVS_FOR_PAIRS = 5  # 10 pairs; beyond that each UAV's nearest neighbour is drawn instead


def uav_pairs(n: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def nearest_uav_distance(history, n: int) -> np.ndarray:
    """(K, n): each UAV's distance to its nearest other UAV."""
    d = history["distance"][:, :, :n].copy()
    d[:, np.arange(n), np.arange(n)] = np.inf
    return d.min(axis=2)


def _distances_uav(scenario, history, metrics, path):
    t, dist = history["t"], history["distance"]
    fig = new_figure()
    ax = fig.add_subplot()
    labels = [u.id for u in scenario.uavs]
    handles = []
    if scenario.n_uav > MAX_UAVS_FOR_PAIRS:
        nearest = nearest_uav_distance(history, scenario.n_uav)
        for i in range(scenario.n_uav):
            ax.plot(t, nearest[:, i], color=uav_color(i), lw=1.1)
        handles = uav_handles(scenario)
    for m, (i, j) in enumerate(uav_pairs(scenario.n_uav) if scenario.n_uav <= MAX_UAVS_FOR_PAIRS else []):
        # the line style cycles too: symmetric pairs (1-3 and 2-4 in the paper) coincide
        color, ls = PAIR_COLORS[m % len(PAIR_COLORS)], ("-", "--", "-.")[m % 3]
        ax.plot(t, dist[:, i, j], color=color, ls=ls, lw=1.3)
        handles.append(Line2D([], [], color=color, ls=ls, label=f"UAV {labels[i]}-{labels[j]}"))
    handles += threshold_lines(ax, pair_thresholds(scenario, scenario.radii.uav_m))
    mark_end(ax, metrics)
    log_distance_axis(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("UAV-UAV centre distance [m] (log)" if scenario.n_uav <= MAX_UAVS_FOR_PAIRS
                  else "distance to the nearest other UAV [m] (log)")
    ax.grid(alpha=0.3, which="both")
    fig.legend(handles=handles + end_handle(metrics), loc="outside right center", fontsize=8)
    suptitle(fig, "Relative distances between UAVs", scenario, metrics)
    return save(fig, path)


def _distances_obstacles(scenario, history, metrics, path):
    t, dist, n = history["t"], history["distance"], scenario.n_uav
    n_obs = len(scenario.obstacles)
    fig = new_figure((10.0, max(4.0, 3.2 * n_obs)))
    axes = np.atleast_1d(fig.subplots(n_obs, 1, sharex=True))
    lines = []
    for k, ax in enumerate(axes):
        for i in range(n):
            ax.plot(t, dist[:, i, n + k], color=uav_color(i), lw=1.3)
        lines = threshold_lines(ax, pair_thresholds(scenario, float(scenario.obstacle_radii()[k])))
        mark_end(ax, metrics)
        log_distance_axis(ax)
        ax.set_ylabel(f"to obstacle {k + 1} [m] (log)")
        ax.grid(alpha=0.3, which="both")
    axes[-1].set_xlabel("t [s]")
    fig.legend(handles=uav_handles(scenario) + lines + end_handle(metrics), loc="outside right center", fontsize=8)
    suptitle(fig, "Relative distances UAV-obstacle (3-D, centre to centre)", scenario, metrics)
    return save(fig, path)


def _extras(scenario, history, metrics, names, path):
    series = []
    for name in names:
        ylabel, scale = extra_unit(name)
        series.append((history[name] * scale, ylabel))
    return _stacked_per_uav(scenario, history, metrics, series, "Plant channels", path,
                            (10.0, max(4.0, 1.7 * len(names))))


CORE_KEYS = frozenset({"t", "p", "v", "V", "gamma", "chi", "accel_cmd", "accel_avoid", "n_g_raw", "phi_raw",
                       "thrust_raw", "n_g", "phi", "thrust", "saturated", "wind_along", "distance",
                       "in_detection", "uav_ids", "object_labels", "level"})


def extra_names(history) -> list[str]:
    """The plant's per-UAV extras: (K, n) float arrays beyond the loop's own channels."""
    t = history["t"]
    return [k for k, a in history.items()
            if k not in CORE_KEYS and getattr(a, "ndim", 0) == 2 and a.shape[0] == len(t) and a.dtype.kind == "f"]


def plot_run(scenario, history, metrics, folder) -> list[Path]:
    """Write the paper's figures for one run into ``folder``; returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if len(history["t"]) < 2:
        return []
    paths = [_trajectory_3d(scenario, history, metrics, folder / "trajectory_3d.png"),
             _top_view(scenario, history, metrics, folder / "top_view.png")]
    paths += [_axis_history(scenario, history, metrics, a, folder / f"position_velocity_{AXIS_NAMES[a]}.png")
              for a in range(3)]
    paths.append(_flight_angles(scenario, history, metrics, folder / "flight_angles.png"))
    paths.append(_controls(scenario, history, metrics, folder / "controls.png"))
    if scenario.n_uav > 1:
        paths.append(_distances_uav(scenario, history, metrics, folder / "distances_uav.png"))
    if scenario.obstacles:
        paths.append(_distances_obstacles(scenario, history, metrics, folder / "distances_obstacles.png"))
    names = extra_names(history)
    if names:
        paths.append(_extras(scenario, history, metrics, names, folder / "extras.png"))
    return paths
