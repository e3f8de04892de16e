"""The numbers of a level comparison: flattened metrics, trajectory deviations between levels,
the 6-DOF idealization audit, safety margins, each run's status, and why a value is missing.

Everything here is computed from ``runs`` (level -> (history, metrics)); nothing is drawn or
written. :mod:`.figures` draws it and :mod:`.text` writes it.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from uavform.analyses.escape_bound import encounter_roll_ins
from uavform.laws.escape import bound_for, bound_for_3d, first_sight
from uavform.textformat import Missing
from uavform.plants.spec import airframe_constants
from uavform.sim.metrics import FORMATION_SETTLE_POSITION_M, FORMATION_SETTLE_VELOCITY_MPS
from uavform.sim.record import csv_cell, flatten_metrics  # the one naming of every metrics table

# (commanded key, achieved key, label, scale to the plotted unit) of the 6-DOF audit
AUDIT_CHANNELS = (("n_g", "n_g_achieved", "n_g [g]", 1.0),
                  ("phi", "phi_achieved", "φ [deg]", math.degrees(1.0)),
                  ("thrust", "thrust_achieved", "T [N]", 1.0))
# neighbouring levels compared by trajectory: (level, baseline)
DEVIATION_PAIRS = (("point-mass", "double-integrator"), ("jsbsim", "point-mass"))


def flew(history: dict) -> bool:
    """A run with at least two ticks (a setup failure has fewer): it gets figures."""
    return len(history["t"]) > 1


# --- metrics as a table ------------------------------------------------------------------

def comparison_csv(runs: dict) -> str:
    """comparison.csv: one row per flattened metric, one column per level."""
    flat = {lv: flatten_metrics(m) for lv, (_, m) in runs.items()}
    keys = list(dict.fromkeys(k for f in flat.values() for k in f))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["metric", *runs])
    for key in keys:
        writer.writerow([key, *(csv_cell(flat[lv].get(key)) for lv in runs)])
    return buf.getvalue()


# --- why a value is missing --------------------------------------------------------------

def ended_early(metrics: dict) -> bool:
    """True for a run a fault ended before its duration."""
    return metrics.get("status", "ok") != "ok"


def did_not_fly(metrics: dict) -> Missing:
    """The reason of every value of a run that never started (a setup failure)."""
    return Missing(f"run did not fly: {metrics.get('status', '?')}")


def why_missing(key: str, metrics: dict, scenario=None) -> Missing:
    """Why ``metrics[key]`` is None (or absent), in words a table cell can carry."""
    if metrics.get("status") == "setup_failure" or "end_time_s" not in metrics:
        return did_not_fly(metrics)
    if key == "formation_settle_time_s":
        if ended_early(metrics):
            return Missing(f"not settled when the run ended at {metrics['end_time_s']:.2f} s")
        err, spread = metrics.get("formation_error_final_m"), metrics.get("formation_velocity_spread_final_mps")
        at_end = f"; {err:.1f} m, {spread:.2f} m/s at the end" if err is not None and spread is not None else ""
        return Missing(f"never settled to < {FORMATION_SETTLE_POSITION_M:g} m and "
                       f"< {FORMATION_SETTLE_VELOCITY_MPS:g} m/s{at_end}")
    if key.startswith("min_separation"):
        return Missing("a single UAV")
    if key.startswith("min_obstacle") or key.startswith("obstacle"):
        return Missing("no obstacles" if scenario is None or not scenario.obstacles else "not reached")
    return Missing("not computed for this run")


def value_or_reason(metrics: dict, key: str, scenario=None):
    """``metrics[key]``, or the :class:`Missing` reason when there is none."""
    value = metrics.get(key)
    return why_missing(key, metrics, scenario) if value is None else value


# --- status of each run ------------------------------------------------------------------

def where_to_look(metrics: dict, figures: set[str]) -> list[tuple[str, str]]:
    """(link text, file) of the figures that show what ended the run, those that exist."""
    status, reason = metrics.get("status", "ok"), metrics.get("status_reason", "") or ""
    if status == "ok":
        wanted = [("top view", "compare_top_view.png")]
    elif status == "collision":
        wanted = ([("obstacle distances", "compare_distances_obstacles.png")] if "obstacle" in reason
                  else [("UAV distances", "compare_distances_uav.png")]) + [("top view", "compare_top_view.png")]
    elif status == "ground_contact":
        wanted = [("altitude", "compare_position_velocity_h.png"), ("controls", "compare_controls.png")]
    elif status == "setup_failure":
        wanted = []
    else:  # stall, loss of control, overspeed, speed collapse, non-finite states
        wanted = [("V, γ, χ", "compare_flight_angles.png"), ("controls", "compare_controls.png"),
                  ("audit", "audit_controls.png"), ("α, β", "audit_alpha_beta.png")]
    return [(text, name) for text, name in wanted if name in figures]


def run_status(metrics_by_level: dict, duration_s: float) -> list[dict]:
    """Per level: what ended the run, when, and whether it flew its whole duration."""
    out = []
    for lv, m in metrics_by_level.items():
        end = m.get("end_time_s")
        out.append({"level": lv, "status": m.get("status", "ok"), "reason": m.get("status_reason") or "",
                    "end_time_s": end, "full_duration": m.get("status", "ok") == "ok",
                    "duration_s": duration_s, "fault_uav": m.get("fault_uav")})
    return out


# --- trajectory deviation ----------------------------------------------------------------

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
    """Per UAV the largest deviation, its time and the final one; None without common time."""
    ids = [str(u.id) for u in scenario.uavs]
    if len(t) == 0:
        return {"t_end_s": None, "per_uav": {i: {"max_m": None, "time_of_max_s": None, "final_m": None} for i in ids}}
    k = np.argmax(dev, axis=0)
    return {"t_end_s": float(t[-1]),
            "per_uav": {i: {"max_m": float(dev[k[j], j]), "time_of_max_s": float(t[k[j]]), "final_m": float(dev[-1, j])}
                        for j, i in enumerate(ids)}}


def deviations(flown: dict) -> dict:
    """(level, baseline) -> (t, |Δp| (K, n)) for the neighbouring levels that both flew."""
    return {(lv, base): trajectory_deviation(flown[lv][0], flown[base][0])
            for lv, base in DEVIATION_PAIRS if lv in flown and base in flown}


# --- the 6-DOF audit ---------------------------------------------------------------------

def wrap_angle(a: np.ndarray) -> np.ndarray:
    """An angle difference into [-π, π)."""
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
        constants = airframe_constants(scenario.airframe)
        weight = constants.mass_kg * constants.g_mps2
        share = np.nanmax(np.abs(hist["thrust_achieved"] * np.sin(hist["alpha"])), axis=0) / weight
        out["angles"]["thrust_lift_share_max"] = {i: float(share[j]) for j, i in enumerate(ids)}
    return out


# --- safety margins ----------------------------------------------------------------------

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
        distance = hist["distance"]
        if scenario.readings.avoidance_distance == "horizontal" and len(scenario.obstacles):
            # the obstacle's collision region is a vertical cylinder: its distance is horizontal
            distance = distance.copy()
            distance[:, :, n:] = np.linalg.norm(hist["p"][:, :, None, :2]
                                                - scenario.obstacle_centers()[None, None, :, :2], axis=-1)
        inside = ((distance <= threshold) & ~np.eye(n, distance.shape[2], dtype=bool)).any(axis=(0, 1))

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


def escape_rows(sc, runs: dict) -> list[dict]:
    """Per level and obstacle: the UAV that came closest, what it achieved, and the escape
    bounds from its first sight of the obstacle (``uavform.laws.escape``): the 3-D bound (every
    manoeuvre; what no law could beat) with its manoeuvre, and the planar one (level turns),
    with the level's roll-in (none for the idealized plants; the airframe's for the 6-DOF), each
    of the UAV that flies the encounter (its own airframe, limits and roll-in in a mixed
    formation, named in ``airframe``). The values metrics.json carries are used when it has them."""

    out = []
    for level, (hist, m) in runs.items():
        for o in m.get("obstacle_distances_m", []):
            k = o["obstacle"] - 1
            if o.get("uav") is None:  # the run ended before any UAV came near it
                out.append({"level": level, "obstacle": o["obstacle"], "uav": None, "clearance_m": None, "seen": False})
                continue
            i = sc.uav_index()[o["uav"]]
            # the UAV's own airframe, limits and roll-in (a mixed formation's differ)
            flown, rolls = sc.as_flown_by(i), encounter_roll_ins(sc, level, i)
            seen = first_sight(hist, sc, i, k) if len(hist["t"]) else None
            row = {"level": level, "obstacle": o["obstacle"], "uav": o["uav"], "clearance_m": o["clearance_m"],
                   "seen": seen is not None}
            if sc.mixed:
                row["airframe"] = flown.airframe.jsbsim
            if seen is not None:
                collision = sc.radii.uav_m + sc.obstacles[k].radius_m
                if o.get("escape_bound_clearance_m") is not None:
                    bound, manoeuvre = o["escape_bound_clearance_m"], o["escape_bound_manoeuvre"]
                    planar = o["escape_bound_planar_clearance_m"]
                else:
                    b3 = bound_for_3d(seen, flown, rolls[1][0], load_roll_in_s=rolls[1][1])
                    bound, manoeuvre = b3.clearance(collision), b3.manoeuvre
                    planar = bound_for(seen, flown, rolls[0]).clearance(collision)
                row.update(first_sight_s=seen.time_s, speed_mps=seen.speed_mps, offset_m=seen.offset_m,
                           height_m=seen.vertical_offset_m, altitude_m=seen.altitude_m, bound_clearance_m=bound,
                           manoeuvre=manoeuvre, planar_bound_clearance_m=planar, roll_in_s=rolls[0],
                           roll_in_3d_s=list(rolls[1]))
            out.append(row)
    return out
