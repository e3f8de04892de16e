"""The escape bound as an analysis (``uavform escape-bound``): the largest miss any law could
reach against an object first seen at a given range, planar (level turns) and in three
dimensions (every manoeuvre), for given numbers or for each obstacle encounter of a flown
scenario.

The bound itself is :mod:`uavform.laws.escape`: a law (``limit_aware``) and the run metrics
use it, so it stays below both; this module re-exports its interface and adds what the
command prints.

* :func:`bounds` both bounds of one encounter given by its numbers (speed, offset, range, ...);
* :func:`encounter_bounds` both bounds of each obstacle's closest encounter in a flown run,
  from its UAV's first sight of it, at the level's roll-in (what ``metrics.json`` records as
  ``escape_bound_clearance_m`` and ``escape_bound_planar_clearance_m``, with the encounter);
* :func:`encounter_roll_ins` the roll-in times an encounter's bounds take: those of the UAV
  that flies it (its own airframe and limits in a mixed formation), each airframe's fitted
  once per process.
"""

from __future__ import annotations

import json
import math

from uavform.laws.escape import (UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S, UAV20_ROLL_IN_S, Encounter,
                                 EscapeBound, EscapeBound3D, bound_for, bound_for_3d, bound_for_3d_many,
                                 constant_speed_miss, escape_bound, escape_bound_3d, escape_bounds_3d, first_sight,
                                 level_turn_accel, roll_in_3d_for, roll_in_for, turn_radius)

__all__ = ["UAV20_BANK_ROLL_IN_S", "UAV20_LOAD_ROLL_IN_S", "UAV20_ROLL_IN_S", "Encounter", "EscapeBound",
           "EscapeBound3D", "bound_for", "bound_for_3d", "bound_for_3d_many", "bounds", "constant_speed_miss",
           "encounter_bounds", "encounter_roll_ins",
           "escape_bound", "escape_bound_3d", "escape_bounds_3d", "first_sight", "level_turn_accel", "roll_in_3d_for", "roll_in_for",
           "text", "turn_radius"]


# The sections a fitted roll-in does not read: it flies the airframe alone, level, in still
# air (``uavform.laws.escape.fitted_roll_in`` replaces these), so they are left out of its key.
_REPLACED_BY_THE_FIT = ("name", "description", "uavs", "graph", "formation_offsets_m", "obstacles", "communication",
                        "sensing", "formation")
_FITTED: dict[str, tuple[float, tuple[float, float | None]]] = {}


def encounter_roll_ins(scenario, level: str, uav: int) -> tuple[float, tuple[float, float | None]]:
    """(planar roll-in, (bank roll-in, load-factor roll-in or None)) of an encounter flown by
    UAV index ``uav`` at ``level``: :func:`roll_in_for` and :func:`roll_in_3d_for` of the
    scenario as that UAV flies it (``Scenario.as_flown_by``: its own airframe and limits in a
    mixed formation; the scenario itself otherwise, so a single airframe's are unchanged). At
    the 6-DOF level an airframe other than the uav20 is a short JSBSim flight: kept per airframe,
    limits and timing, so it is flown once, not per encounter or run."""
    flown = scenario.as_flown_by(uav)
    if level != "jsbsim":
        return roll_in_for(flown, level), roll_in_3d_for(flown, level)
    data = flown.to_dict()
    key = json.dumps({k: v for k, v in data.items() if k not in _REPLACED_BY_THE_FIT}, sort_keys=True, default=str)
    if key not in _FITTED:
        _FITTED[key] = roll_in_for(flown, level), roll_in_3d_for(flown, level)
    return _FITTED[key]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _both(b3: EscapeBound3D, planar_turn: str, collision_m: float | None) -> dict:
    def clear(miss):
        return None if collision_m is None else miss - collision_m

    return {"planar": {"miss_m": b3.planar_miss_m, "clearance_m": clear(b3.planar_miss_m), "turn": planar_turn},
            "3d": {"miss_m": b3.miss_m, "clearance_m": clear(b3.miss_m), "manoeuvre": b3.manoeuvre,
                   "turn": b3.turn, "load_factor": b3.load_factor, "bank_deg": b3.bank_deg,
                   "elevation_deg": _finite(b3.elevation_deg), "lowest_altitude_m": _finite(b3.lowest_altitude_m)}}


def bounds(speed: float, offset_m: float, start_distance_m: float, vertical_offset_m: float = 0.0,
           limits=None, airframe=None, roll_in_s: float = 0.0, load_roll_in_s: float | None = None,
           wind_along: float = 0.0, speed_floor_mps: float = 0.0, altitude_m: float = math.inf,
           horizontal: bool = False, collision_distance_m: float | None = None) -> dict:
    """Both bounds of one encounter (the arguments of :func:`escape_bound_3d`; ``limits``,
    ``airframe`` None: the paper's). ``{"planar": {miss_m, clearance_m, turn}, "3d": {miss_m,
    clearance_m, manoeuvre, turn, load_factor, bank_deg, elevation_deg, lowest_altitude_m}}``;
    the planar miss is in the same distance as the 3-D one (the vertical offset added unless
    ``horizontal``), the clearances beyond ``collision_distance_m`` (None without it)."""
    b3 = escape_bound_3d(speed, offset_m, start_distance_m, vertical_offset_m, limits, airframe, roll_in_s,
                         wind_along, speed_floor_mps, altitude_m, 0.0, horizontal, 0.0, load_roll_in_s)
    planar = escape_bound(speed, offset_m, start_distance_m, limits, airframe, roll_in_s, wind_along,
                          speed_floor_mps)
    return _both(b3, planar.turn, collision_distance_m)


def encounter_bounds(run) -> list[dict]:
    """For each obstacle of a flown :class:`~uavform.api.Run` (kept history), the encounter of
    the UAV that came closest to it and both bounds from its first sight, with that UAV's
    airframe, limits and roll-in at the run's level (a mixed formation's UAVs each their own:
    :func:`encounter_roll_ins`): ``{obstacle, uav, airframe, kept_clearance_m, seen,
    encounter: {...}, planar, 3d}`` (``airframe``: that UAV's in a mixed formation, else None;
    ``seen`` False: that UAV never saw it, no bound). None on
    the double integrator's rows' bounds: it has no limits to bound."""
    sc, hist = run.scenario, run.history
    index = sc.uav_index()
    out = []
    for o in run.metrics.get("obstacle_distances_m", []):
        row = {"obstacle": o["obstacle"], "uav": o["uav"], "airframe": None, "kept_clearance_m": o["clearance_m"],
               "seen": False, "encounter": None, "planar": None, "3d": None}
        out.append(row)
        if o["uav"] is None:
            continue
        k, i = o["obstacle"] - 1, index[o["uav"]]
        flown = sc.as_flown_by(i)
        row["airframe"] = flown.airframe.jsbsim if sc.mixed else None
        seen = first_sight(hist, sc, i, k)
        if seen is None:
            continue
        row["seen"] = True
        row["encounter"] = {"time_s": seen.time_s, "speed_mps": seen.speed_mps, "offset_m": seen.offset_m,
                            "start_distance_m": seen.start_distance_m, "vertical_offset_m": seen.vertical_offset_m,
                            "altitude_m": seen.altitude_m, "wind_along_mps": seen.wind_along_mps}
        if run.level == "double-integrator":
            continue
        rolls = encounter_roll_ins(sc, run.level, i)
        collision = sc.radii.uav_m + sc.obstacles[k].radius_m
        b3 = bound_for_3d(seen, flown, rolls[1][0], load_roll_in_s=rolls[1][1])
        planar = bound_for(seen, flown, rolls[0])
        both = _both(b3, planar.turn, collision)
        # the planar bound at the level's own (single) roll-in, as the run metrics record it
        both["planar"].update(miss_m=planar.miss_m, clearance_m=planar.clearance(collision))
        row.update(both)
    return out


def _bound_line(b: dict) -> str:
    p, t = b["planar"], b["3d"]

    def dist(d):
        return f"miss {d['miss_m']:.2f} m" + ("" if d["clearance_m"] is None else f", clearance {d['clearance_m']:.2f} m")

    how = f"{t['manoeuvre']}, {t['turn']}, n {t['load_factor']:.2f}, bank {t['bank_deg']:.1f} deg"
    if t["elevation_deg"] is not None:
        how += f", elevation {t['elevation_deg']:.1f} deg"
    return f"planar bound (level turn, {p['turn']}): {dist(p)}; 3-D bound ({how}): {dist(t)}"


def text(result: dict | list[dict]) -> str:
    """What ``uavform escape-bound`` prints: one line for :func:`bounds`' result, one per
    obstacle for :func:`encounter_bounds`'."""
    if isinstance(result, dict):
        return _bound_line(result) + "\n"
    lines = []
    for row in result:
        head = f"obstacle {row['obstacle']}:"
        if row["uav"] is None:
            lines.append(f"{head} no UAV reached it")
            continue
        who = f"UAV {row['uav']}" + (f" ({row['airframe']})" if row.get("airframe") else "")
        kept = "" if row["kept_clearance_m"] is None else f", kept a clearance of {row['kept_clearance_m']:.2f} m"
        if not row["seen"]:
            lines.append(f"{head} {who} came closest{kept} without seeing it: no bound")
            continue
        e = row["encounter"]
        seen = (f"{who} came closest{kept}; it first saw it at t = {e['time_s']:.2f} s, at "
                f"{e['speed_mps']:.2f} m/s, {e['start_distance_m']:.2f} m away, {e['offset_m']:.2f} m off its path, "
                f"{e['vertical_offset_m']:.2f} m above it")
        lines.append(f"{head} {seen}: " + ("no limits to bound at the double integrator" if row["3d"] is None
                                           else _bound_line(row)))
    return "\n".join(lines) + "\n"
