"""Metrics of one run, computed from its history (``metrics.json``); :func:`compute_metrics_many`
gives the same metrics, to the bit, for the runs of an ensemble chunk at once (over arrays
with a run axis: what a batch's worker does).

They say only what the run measured:

* "Final" values (``*_final_*``, ``final_*``) are those of the last logged tick, at
  ``final_time_s``; ``ended_early`` says when that is before ``duration_s`` (a fault ended
  the run), so a table can say "at t" rather than compare them with a full run's.
* An obstacle is ``reached`` when, at some logged tick, a UAV was within its detection
  range (R + r_k, in the law's distance reading): the avoidance term could act on it. A run
  that ended early before any UAV reached an obstacle has measured no approach to it: its
  ``min_distance_m`` and ``clearance_m`` are null, with ``not_measured`` saying why (the
  closest distance then was only the distance still to fly). A full run keeps its values
  for every obstacle, flagged ``reached: false`` for one never approached.
* Obstacle distances and clearances are in the law's reading: 3-D centre distances, or under
  ``avoidance_distance: horizontal`` horizontal ones (the collision region is a vertical
  cylinder, so a height difference is no margin). Each obstacle's entry also carries the escape
  bounds of its closest UAV's encounter from that UAV's first sight (``uavform.laws.escape``):
  ``escape_bound_clearance_m`` and ``escape_bound_manoeuvre`` (the 3-D bound, over every
  manoeuvre), ``escape_bound_planar_clearance_m`` (level turns only); null on the double
  integrator and where that UAV never saw it.
* ``collisions`` lists every stay inside a collision region (sim/collisions.py): UAV,
  object, entry time, deepest penetration (r + r_k - d, on the segments between ticks) and
  its time, exit time (null: still inside when the run ended). Under ``on_collision: stop``
  the run ends at the entry, so the penetration is only the one reached by the stop (it
  moves with the guidance rate); ``penetration_complete`` is true for an episode flown to
  its exit.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from uavform import geometry
from uavform.laws import law_record
from uavform.analyses.escape_bound import encounter_roll_ins
from uavform.laws.escape import bound_for, bound_for_3d_many, first_sight
from uavform.sim.loop import RunResult, object_labels
from uavform.sim import swarm_metrics

FORMATION_SETTLE_POSITION_M = 5.0
FORMATION_SETTLE_VELOCITY_MPS = 1.0


def formation_errors(hist, offsets):
    """Per tick: max over UAVs of |(p_i - s_i) - mean_j(p_j - s_j)|, and of |v_i - mean v|."""
    # numpy's mean, norm and max, the same floats, on contiguous rows of the ticks (one per UAV
    # and axis: numpy reduces short rows slowly), each sum in the order numpy's reductions take it
    n = np.shape(hist["p"])[1]
    if n == 0 or n > swarm_metrics._COLUMNS:
        rel = hist["p"] - offsets[None]
        pos_err = np.linalg.norm(rel - rel.mean(axis=1, keepdims=True), axis=-1).max(axis=1)
        vel_spread = np.linalg.norm(hist["v"] - hist["v"].mean(axis=1, keepdims=True), axis=-1).max(axis=1)
        return pos_err, vel_spread
    rel = np.ascontiguousarray(np.moveaxis(hist["p"] - offsets[None], 0, -1))  # (n,3,K)
    pos_err = _spread(rel)
    vel_spread = _spread(np.ascontiguousarray(np.moveaxis(np.asarray(hist["v"]), 0, -1)))
    return pos_err, vel_spread


def _spread(x):
    """Max over UAVs of |x_i - mean_j x_j| of x (n,3,...) (0 < n <= _COLUMNS), in the order of
    :func:`formation_errors`' reductions: the ticks' axes are elementwise."""
    n = len(x)
    centre = [(0.0 + swarm_metrics._pairwise_in_order(x[:, a])) / n for a in range(3)]
    far = None
    for i in range(n):
        d = [x[i, a] - centre[a] for a in range(3)]
        norm = np.sqrt(0.0 + ((d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]))
        far = norm if far is None else np.maximum(far, norm)
    return far


def settle_time(t, ok):
    """First time after which ``ok`` holds to the end; None if it does not hold at the end."""
    if len(ok) == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if len(bad) == 0 else t[bad[-1] + 1])


def _per_uav(ids, values):
    return {str(i): (None if v is None else float(v)) for i, v in zip(ids, values)}


def _deepest_points(result: RunResult, collision_radius) -> dict[int, tuple[float, int, float]]:
    """Object column -> (centre distance, UAV index, time) of the deepest collision point.

    Between ticks a collision's closest approach lies on the segment, deeper than the ticks
    show; it is a distance in the reading's sense: a centre distance in the 3-D reading, a
    horizontal one in the horizontal reading, where only the obstacles' minima (horizontal
    too, :func:`_obstacle_approaches`) take it (UAV pairs are measured in 3-D)."""
    horizontal = result.scenario.readings.avoidance_distance != "3d"
    n = result.scenario.n_uav
    deepest = {}
    for c in result.collisions:
        if horizontal and c.obj < n:
            continue
        d = float(collision_radius[c.obj] - c.penetration_m)
        if c.obj not in deepest or d < deepest[c.obj][0]:
            deepest[c.obj] = (d, c.uav, c.deepest_time_s)
    return deepest


def _obstacle_approaches(sc, hist, ids, ended_early: bool, deepest: dict, inside_at_end: set) -> list[dict]:
    """Per obstacle: closest approach, clearance and whether any UAV reached its detection range,
    in the reading's distance: under ``horizontal`` the collision region is a vertical cylinder,
    and the distance and clearance are horizontal (the height difference is no margin)."""
    n, t = sc.n_uav, hist["t"]
    obs_d = hist["distance"][:, :, n:]  # 3-D centre distances
    if sc.readings.avoidance_distance == "horizontal":  # the law's reading decides "in range"
        obs_d = np.linalg.norm(hist["p"][:, :, None, :2] - sc.obstacle_centers()[None, None, :, :2], axis=-1)
    reach_d = obs_d
    per_obs = []
    for m in range(obs_d.shape[2]):
        r_obs = sc.obstacles[m].radius_m
        detection = sc.radii.detection_m + r_obs
        reached = bool(np.any(reach_d[:, :, m] <= detection))
        kk, ii = np.unravel_index(np.argmin(obs_d[:, :, m]), obs_d[:, :, m].shape)
        d_min, uav, when = float(obs_d[kk, ii, m]), int(ii), float(t[kk])
        if n + m in deepest and deepest[n + m][0] < d_min:
            d_min, uav, when = deepest[n + m]
        entry = {"obstacle": m + 1, "reached": reached, "min_distance_m": d_min, "uav": ids[uav],
                 "time_s": when, "clearance_m": d_min - r_obs - sc.radii.uav_m,
                 "inside_at_end": n + m in inside_at_end}
        if ended_early and not reached:
            entry.update(min_distance_m=None, uav=None, time_s=None, clearance_m=None,
                         not_measured=f"not reached: the run ended at {t[-1]:.2f} s before any UAV came within "
                                      f"its detection range R + r_k = {detection:g} m "
                                      f"(nearest then {float(reach_d[-1, :, m].min()):.0f} m)")
        per_obs.append(entry)
    return per_obs


def _escape_bounds(result: RunResult, per_obs: list[dict], deferred: list | None = None) -> None:
    """Add to each obstacle's entry the escape bounds of its closest UAV's encounter, from that
    UAV's first sight of it (``uavform.laws.escape``): the 3-D bound's clearance and manoeuvre
    (``escape_bound_clearance_m``, ``escape_bound_manoeuvre``: what no law could beat) and the
    planar, level-turn one (``escape_bound_planar_clearance_m``), with that UAV's airframe,
    limits and roll-in at the level (``encounter_roll_ins``). Null
    on the double integrator (no limits to bound) and for an obstacle its UAV never saw. The
    3-D bounds of the run's encounters are integrated in one batch (``bound_for_3d_many``).
    ``deferred``: a list to which the run's encounters are added instead (their entries' bounds
    left None until :func:`apply_escape_bounds` of the list fills them in), so that the
    encounters of many runs are bounded in one batch."""
    sc, hist = result.scenario, result.history
    index = sc.uav_index()
    seen_by = []  # (entry, encounter, the scenario as its UAV flies it, roll-ins, collision distance)
    for o in per_obs:
        o.update(escape_bound_clearance_m=None, escape_bound_manoeuvre=None, escape_bound_planar_clearance_m=None,
                 escape_bound_first_sight_s=None)
        if result.level == "double-integrator" or o["uav"] is None:
            continue
        k, i = o["obstacle"] - 1, index[o["uav"]]
        seen = first_sight(hist, sc, i, k)
        if seen is None:
            continue
        # the closest UAV's own airframe, limits and roll-in (a mixed formation's differ)
        seen_by.append((o, seen, sc.as_flown_by(i), encounter_roll_ins(sc, result.level, i),
                        sc.radii.uav_m + sc.obstacles[k].radius_m))
    if deferred is not None:
        deferred.extend(seen_by)
    else:
        apply_escape_bounds(seen_by)


def apply_escape_bounds(encounters: list) -> None:
    """Fill in the escape bounds of the obstacle entries ``encounters`` (gathered by
    :func:`_escape_bounds` with ``deferred``, of any number of runs): the 3-D bounds in one
    batch (each equal to the bit to its encounter's bound alone: tests/test_escape_bound_3d.py),
    the planar ones one by one."""
    bounds = bound_for_3d_many([(seen, flown, rolls[1][0], rolls[1][1]) for _, seen, flown, rolls, _ in encounters])
    for (o, seen, flown, rolls, collision), bound in zip(encounters, bounds):
        o.update(escape_bound_clearance_m=bound.clearance(collision), escape_bound_manoeuvre=bound.manoeuvre,
                 escape_bound_planar_clearance_m=bound_for(seen, flown, rolls[0]).clearance(collision),
                 escape_bound_first_sight_s=seen.time_s)


def compute_metrics(result: RunResult) -> dict:
    sc, hist = result.scenario, result.history
    ids = [u.id for u in sc.uavs]
    labels = object_labels(sc)
    n = sc.n_uav
    t = hist["t"]
    out = {
        "scenario": sc.name,
        "model": result.level,
        "seed": result.seed,
        "status": result.status,
        "status_reason": result.status_reason,
        "end_time_s": result.end_time_s,
        "fault_uav": None if result.fault_uav is None else ids[result.fault_uav],
        "duration_s": sc.timing.duration_s,
        "law": result.setup.law.record() if result.setup is not None else law_record(sc),  # resolved once per run
        "readings": sc.readings.model_dump(),
        "sensor_range_m": sc.sensor_range_m(),
        "timing": sc.timing.model_dump(),
        "wall_time_s": result.wall_time_s,
        "communication": "perfect" if not sc.communication.enabled else "modelled",
        "sensing": "exact" if not sc.sensing.enabled else "modelled",
        **result.info,
    }
    if len(t) == 0:
        return out
    out["final_time_s"] = float(t[-1])  # the time of every "final" value below
    out["ended_early"] = bool(t[-1] < sc.timing.duration_s - 0.5 / sc.timing.guidance_rate_hz)
    dist = hist["distance"]
    collision_radius = geometry.collision_radii(sc)
    deepest = _deepest_points(result, collision_radius)
    inside_at_end = {c.obj for c in result.collisions if c.exit_time_s is None}
    uav_d = dist[:, :, :n].copy()
    uav_d[:, np.arange(n), np.arange(n)] = np.inf
    flat = uav_d.reshape(len(t), -1)
    k, idx = np.unravel_index(np.argmin(flat), flat.shape)
    i, j = divmod(int(idx), n)
    sep, sep_time = float(flat[k, idx]), float(t[k])
    for obj, (d, uav, when) in deepest.items():
        if obj < n and d < sep:  # a UAV pair's collision, deeper between the ticks
            sep, sep_time, i, j = d, when, uav, obj
    out["min_separation_m"] = sep if n > 1 else None
    out["min_separation_pair"] = sorted([ids[i], ids[j]]) if n > 1 else None
    out["min_separation_time_s"] = sep_time if n > 1 else None
    per_obs = _obstacle_approaches(sc, hist, ids, out["ended_early"], deepest, inside_at_end)
    _escape_bounds(result, per_obs)
    out["obstacle_distances_m"] = per_obs
    measured = [o["min_distance_m"] for o in per_obs if o["min_distance_m"] is not None]
    out["min_obstacle_distance_m"] = min(measured) if measured else None
    others = dist.copy()
    others[:, np.arange(n), np.arange(n)] = np.inf  # a UAV is not its own collision object
    out["collision"] = bool(result.status == "collision" or result.collisions
                            or np.any(others <= collision_radius[None, None, :]))
    out["on_collision"] = sc.faults.on_collision
    out["collisions"] = [{**c.as_dict(ids, labels), "penetration_complete": c.exit_time_s is not None}
                         for c in result.collisions]

    pos_err, vel_spread = formation_errors(hist, sc.offsets())
    out["formation_error_final_m"] = float(pos_err[-1])
    out["formation_velocity_spread_final_mps"] = float(vel_spread[-1])
    out["formation_settle_time_s"] = settle_time(
        t, (pos_err < FORMATION_SETTLE_POSITION_M) & (vel_spread < FORMATION_SETTLE_VELOCITY_MPS))
    mask = sc.reference_mask()
    p_ref = np.array(sc.reference.start_m) + np.array(sc.reference.velocity_mps) * t[-1]
    out["tracking_error_final_m"] = float(np.linalg.norm(hist["p"][-1, mask] - p_ref, axis=-1).max())
    out["tracking_velocity_error_final_mps"] = float(
        np.linalg.norm(hist["v"][-1, mask] - np.array(sc.reference.velocity_mps), axis=-1).max())
    out["final_altitude_m"] = _per_uav(ids, hist["p"][-1, :, 2])
    out["final_velocity_mps"] = {str(u): [float(x) for x in hist["v"][-1, i]] for i, u in enumerate(ids)}
    out["min_speed_mps"] = _per_uav(ids, np.nanmin(hist["V"], axis=0))
    airspeed = hist["airspeed_mps"] if "airspeed_mps" in hist else hist["V"]  # the double integrator: still air
    out["min_airspeed_mps"] = _per_uav(ids, np.nanmin(airspeed, axis=0))
    out["min_altitude_m"] = _per_uav(ids, np.nanmin(hist["p"][:, :, 2], axis=0))
    sat = hist["saturated"].mean(axis=0)
    out["saturation_fraction"] = {str(u): {"n_g": float(sat[i, 0]), "phi": float(sat[i, 1]), "thrust": float(sat[i, 2])}
                                  for i, u in enumerate(ids)}
    events = []
    det = hist["in_detection"]
    for i in range(n):
        for m in range(det.shape[2]):
            hits = np.flatnonzero(det[:, i, m])
            if len(hits):
                events.append({"uav": ids[i], "object": labels[m], "time_s": float(t[hits[0]])})
    if "nav_error_m" in hist:
        out["nav_error_rms_m"] = float(np.sqrt(np.nanmean(np.square(hist["nav_error_m"]))))
    out["detection_events"] = sorted(events, key=lambda e: (e["time_s"], e["uav"]))
    if "faults" in result.info:
        out["resilience"] = resilience(result)
    # --- the swarm literature's metrics, effort and energy (sim/swarm_metrics.py, docs/metrics.md)
    out["swarm"] = swarm_metrics.summarize(sc, hist, result.level, result.info.get("faults", {}).get("events"))
    return out


def _connected(laplacian: np.ndarray, members: np.ndarray) -> bool:
    """Whether the graph restricted to ``members`` (bool, n) is connected (True for 0 or 1)."""
    idx = np.flatnonzero(members)
    if len(idx) <= 1:
        return True
    sub = laplacian[np.ix_(idx, idx)]
    seen, frontier = {0}, [0]
    while frontier:
        i = frontier.pop()
        for j in np.flatnonzero(sub[i] != 0):
            if int(j) not in seen:
                seen.add(int(j))
                frontier.append(int(j))
    return len(seen) == len(idx)


def survivor_errors(hist, offsets, survivors, reference_point):
    """Per tick, over the ``survivors`` only: the formation position error and velocity
    spread (as :func:`formation_errors`), and the tracking error of their formation: the
    distance of their mean slot-corrected position mean_j(p_j - s_j) from where the reference
    puts it, ``reference_point`` (T,3) = p_ref(t) - s_a for a UAV a with access. It is
    |p_a - p_ref| once the formation has converged, and defined when a has left."""
    sub = {"p": hist["p"][:, survivors], "v": hist["v"][:, survivors]}
    pos_err, vel_spread = formation_errors(sub, offsets[survivors])
    centre = (sub["p"] - offsets[survivors][None]).mean(axis=1)
    return pos_err, vel_spread, np.linalg.norm(centre - reference_point, axis=-1)


def resilience(result: RunResult) -> list[dict]:
    """Per fault event: the survivors' formation and tracking errors before (at the fault)
    and after (peak, final), the time to recover within the settle thresholds (None: not
    recovered by the end), the closest approaches after it (survivors to each other and to
    the obstacles, clearance = distance - collision radius), how the failed UAV ended
    (ground contact expected) against a healthy UAV's end (a failure of the formation), and
    whether the graph stayed connected among the survivors."""
    record = result.info.get("faults")
    if not record:
        return []
    sc, hist = result.scenario, result.history
    t = hist["t"]
    if len(t) == 0:
        return []
    ids = [u.id for u in sc.uavs]
    index = sc.uav_index()
    n = sc.n_uav
    offsets = sc.offsets()
    access = int(np.flatnonzero(sc.reference_mask())[0])
    p_ref = np.array(sc.reference.start_m)[None] + np.array(sc.reference.velocity_mps)[None] * t[:, None]
    reference_point = p_ref - offsets[access][None]
    failed = np.zeros(n, dtype=bool)
    for rec in record["events"]:
        if rec["kind"] == "uav_lost" or (rec["kind"] == "motor_failure" and rec["representable"]):
            failed[index[rec["uav"]]] = True
    ended = {e["uav"]: e for e in record["failed_uav_ends"]}
    healthy_end = None
    if result.status not in ("ok", "collision") and result.fault_uav is not None and not failed[result.fault_uav]:
        healthy_end = {"uav": ids[result.fault_uav], "status": result.status, "reason": result.status_reason,
                       "time_s": result.end_time_s}
    laplacian = sc.laplacian()
    out = []
    for rec in record["events"]:
        after = t >= rec["applied_at_s"] - 1e-9
        k0 = int(np.argmax(after))
        survivors = ~failed
        if not survivors.any():
            survivors = np.ones(n, dtype=bool)
        pos_err, vel_spread, track = survivor_errors(hist, offsets, survivors, reference_point)
        settled = (pos_err < FORMATION_SETTLE_POSITION_M) & (vel_spread < FORMATION_SETTLE_VELOCITY_MPS)
        recovered_at = settle_time(t[after], settled[after]) if result.status == "ok" else None
        entry = {"event": rec["event"], "kind": rec["kind"], "uav": rec["uav"], "at_s": rec["applied_at_s"],
                 "representable": rec["representable"], "effect": rec["effect"],
                 "survivors": [ids[i] for i in np.flatnonzero(survivors)],
                 "formation_error_before_m": float(pos_err[k0]),
                 "formation_error_peak_after_m": float(np.nanmax(pos_err[after])),
                 "formation_error_final_m": float(pos_err[-1]),
                 "tracking_error_before_m": float(track[k0]),
                 "tracking_error_peak_after_m": float(np.nanmax(track[after])),
                 "tracking_error_final_m": float(track[-1]),
                 "recovered": recovered_at is not None,
                 "time_to_recover_s": None if recovered_at is None else float(recovered_at - rec["applied_at_s"])}
        dist = hist["distance"][after]
        surv = np.flatnonzero(survivors)
        if len(surv) > 1:
            pair = dist[:, surv][:, :, surv].copy()
            pair[:, np.arange(len(surv)), np.arange(len(surv))] = np.inf
            entry["closest_survivors_after_m"] = float(pair.min())
            entry["closest_survivors_clearance_m"] = float(pair.min() - 2 * sc.radii.uav_m)
        else:
            entry["closest_survivors_after_m"] = entry["closest_survivors_clearance_m"] = None
        if sc.obstacles:
            obs = dist[:, surv][:, :, n:]
            clearance = obs - geometry.collision_radii(sc)[None, None, n:]
            entry["closest_obstacle_clearance_after_m"] = float(clearance.min())
        else:
            entry["closest_obstacle_clearance_after_m"] = None
        if rec["uav"] is not None and failed[index[rec["uav"]]]:
            entry["failed_uav_end"] = ended.get(rec["uav"])  # None: still in the air at the end
        entry["healthy_uav_end"] = healthy_end
        members = survivors.copy()
        entry["graph_connected_among_survivors"] = _connected(laplacian, members)
        if rec["kind"] == "link_blackout":
            # the blacked-out UAV is cut off for the duration; are the others still one graph?
            others = members if rec["uav"] is None else members & (np.arange(n) != index[rec["uav"]])
            entry["others_connected_during_blackout"] = rec["uav"] is not None and _connected(laplacian, others)
        out.append(entry)
    return out


# runs reduced together at most (compute_metrics_many): their temporaries stay within ~10 MB (100 s runs)
MANY_RUNS = 8


def compute_metrics_many(results: list[RunResult], deferred_bounds: list | None = None) -> list[tuple[dict, dict]]:
    """:func:`compute_metrics` of each of ``results`` and its swarm metrics' per-tick arrays
    (``swarm_metrics.history_arrays``), for the runs of one scenario shape (one level; the same
    UAVs, graph, obstacles, readings, law and timing: they differ in initial state and seed,
    as an ensemble chunk's runs do). The runs of one length are reduced together, over arrays
    with a run axis (the run and tick axes last, so that each reduction over a run's ticks
    runs along a contiguous row); each run's metrics equal, to the bit, those :func:`compute_metrics`
    gives it alone (minima, maxima, first crossings and settle times are exact in any order;
    the means and integrals over time reduce each run's contiguous row, which numpy sums as
    it sums the run's own array). A run with what the run-axis form does not cover (fault
    events, modelled sensing, no tick logged, the 6-DOF level) is computed alone, and so are
    the runs of a group with a NaN distance (np.argmin would pick its first NaN).
    ``deferred_bounds``: a list that gathers the run-axis runs' escape-bound encounters, their
    bounds left None until :func:`apply_escape_bounds` of it (``_escape_bounds``)."""
    out: list = [None] * len(results)
    groups: dict[int, list[int]] = {}
    for q, result in enumerate(results):
        hist = result.history
        if (result.level not in ("double-integrator", "point-mass") or "faults" in result.info
                or "nav_error_m" in hist or "swarm_safety" in hist or len(hist["t"]) == 0):
            out[q] = _alone(result)
        else:
            groups.setdefault(len(hist["t"]), []).append(q)
    for members in groups.values():
        for a in range(0, len(members), MANY_RUNS):
            part = members[a:a + MANY_RUNS]
            for q, pair in zip(part, _metrics_of_runs([results[q] for q in part], deferred_bounds)):
                out[q] = pair
    return out


def _alone(result: RunResult) -> tuple[dict, dict]:
    """compute_metrics_many of one run, computed alone."""
    events = result.info.get("faults", {}).get("events")
    arrays = swarm_metrics.history_arrays(result.scenario, result.history, result.level, events)
    return compute_metrics(replace(result, history={**result.history, **arrays})), arrays


# the history arrays the metrics of a run read (beside the level's airspeed)
_READ = ("t", "p", "v", "V", "accel_cmd", "thrust", "saturated", "distance", "in_detection", "airspeed_mps")


def _stacked(arrays: list[np.ndarray]) -> np.ndarray:
    """The arrays (each (K,...)) as one (G,K,...) array: the block they are rows of, when they
    are consecutive rows of one (an ensemble delivers a group's runs so), else a copy."""
    a0 = arrays[0]
    base, size = a0.base, a0.nbytes
    if base is not None and a0.flags.c_contiguous and all(a.base is base and a.shape == a0.shape for a in arrays):
        start = a0.__array_interface__["data"][0]
        if all(a.__array_interface__["data"][0] == start + g * size for g, a in enumerate(arrays)):
            return np.lib.stride_tricks.as_strided(a0, (len(arrays), *a0.shape), (size, *a0.strides),
                                                   writeable=False)
    return np.stack(arrays)


def _cols(cols: dict, h: dict, key: str) -> np.ndarray:
    """``h[key]`` (G,K,...) with the run and tick axes last (``swarm_metrics.ticks_last``), formed once in ``cols``."""
    if key not in cols:
        cols[key] = swarm_metrics.ticks_last(h[key])
    return cols[key]


def _least_of_ticks(a: np.ndarray, columns: np.ndarray) -> list:
    """``np.nanmin(a, axis=1)`` of a (G,K,n) as lists, from its columns (n,G,K): the least of
    each row; ``np.nanmin`` itself where a least value is NaN or a zero (whose sign the order of
    a reduction decides)."""
    least = columns.min(axis=-1).T
    if np.isnan(least).any() or (least == 0).any():
        with warnings.catch_warnings():  # an all-NaN column is NaN, as the run's own nanmin gives it
            warnings.simplefilter("ignore", RuntimeWarning)
            least = np.nanmin(a, axis=1)
    return least.tolist()


def _metrics_of_runs(results: list[RunResult], deferred_bounds: list | None = None) -> list[tuple[dict, dict]]:
    """compute_metrics_many of G runs of one shape and one length K >= 1."""
    first = results[0]
    sc, level = first.scenario, first.level
    h = {key: _stacked([r.history[key] for r in results]) for key in _READ if key in first.history}
    t = h["t"]
    g_runs, k_ticks = t.shape
    ids = [u.id for u in sc.uavs]
    labels = object_labels(sc)
    n = sc.n_uav
    eye = np.arange(n)
    rows = np.arange(g_runs)
    # --- what every run of the shape shares, formed once
    laws: dict = {}
    readings, timing = sc.readings.model_dump(), sc.timing.model_dump()
    sensor_range = sc.sensor_range_m()
    duration, rate = sc.timing.duration_s, sc.timing.guidance_rate_hz
    communication = "perfect" if not sc.communication.enabled else "modelled"
    sensing = "exact" if not sc.sensing.enabled else "modelled"
    collision_radius = geometry.collision_radii(sc)
    horizontal = sc.readings.avoidance_distance == "horizontal"
    # --- the per-tick and per-run reductions, every run at once, over the arrays with the
    # run and tick axes last (..., G, K): each reduction over a run's ticks along contiguous rows
    cols = {"distance": swarm_metrics.ticks_last(h["distance"])}  # (n, objects, G, K)
    dist = cols["distance"]
    least = dist.min(axis=-1)  # (n, objects, G): each run's closest approach of each UAV to each object
    if np.isnan(least).any():  # a NaN distance (np.argmin's first NaN would decide): the runs alone
        return [_alone(r) for r in results]
    # the closest UAV pair: the first (tick, i n + j) at the least distance, as np.argmin finds it
    # over the run's own (K, n, n) (the diagonal inf)
    uav_least = least[:, :n].reshape(n * n, g_runs).copy()
    uav_least[eye * (n + 1)] = np.inf
    sep, sep_time, sep_ij = [], [], []
    for g, d_min in enumerate(uav_least.min(axis=0).tolist()):
        best = None
        for q in np.flatnonzero(uav_least[:, g] == d_min).tolist():
            i, j = divmod(q, n)
            k = int(np.argmax(dist[i, j, g] == d_min))
            if best is None or k < best[0]:
                best = (k, q)
        k, q = best
        i, j = divmod(q, n)
        sep.append(float(dist[i, j, g, k]) if i != j else np.inf)
        sep_time.append(float(t[g, k]))
        sep_ij.append(q)
    if horizontal and sc.obstacles:  # the law's reading decides "in range"
        obs_d = cols["horizontal"] = swarm_metrics.horizontal_columns(_cols(cols, h, "p"), sc.obstacle_centers())
        obs_least = obs_d.min(axis=-1)
        if np.isnan(obs_least).any():
            return [_alone(r) for r in results]
    else:
        obs_d, obs_least = dist[:, n:], least[:, n:]
    approaches = []
    for m in range(obs_d.shape[1]):
        detection = sc.radii.detection_m + sc.obstacles[m].radius_m
        d_min = obs_least[:, m].min(axis=0)  # (G,)
        d_at, uav_at, time_at = [], [], []
        for g, least_g in enumerate(d_min.tolist()):
            best = None  # the first (tick, UAV) at the least distance, as np.argmin over the run's (K, n)
            for i in np.flatnonzero(obs_least[:, m, g] == least_g).tolist():
                k = int(np.argmax(obs_d[i, m, g] == least_g))
                if best is None or k < best[0]:
                    best = (k, i)
            k, i = best
            d_at.append(float(obs_d[i, m, g, k]))
            uav_at.append(i)
            time_at.append(float(t[g, k]))
        approaches.append(((d_min <= detection).tolist(), d_at, uav_at, time_at,
                           obs_d[:, m, :, -1].min(axis=0).tolist(), detection))
    inside = least <= collision_radius[None, :, None]  # a tick inside: the least distance is inside
    inside[eye, eye] = False  # a UAV is not its own collision object
    touched = inside.any(axis=(0, 1)).tolist()
    offsets = sc.offsets()
    p, v = h["p"], h["v"]
    if 0 < n <= swarm_metrics._COLUMNS:
        pc, vc = _cols(cols, h, "p"), _cols(cols, h, "v")  # (n, 3, G, K)
        pos_err, vel_spread = _spread(pc - offsets[:, :, None, None]), _spread(vc)
    else:
        pos_err, vel_spread = formation_errors({"p": p.reshape(-1, n, 3), "v": v.reshape(-1, n, 3)}, offsets)
        pos_err, vel_spread = pos_err.reshape(g_runs, k_ticks), vel_spread.reshape(g_runs, k_ticks)
    ok = (pos_err < FORMATION_SETTLE_POSITION_M) & (vel_spread < FORMATION_SETTLE_VELOCITY_MPS)
    bad = ~ok
    last_bad = k_ticks - 1 - np.argmax(bad[:, ::-1], axis=1)
    settle = np.where(bad.any(axis=1), t[rows, np.minimum(last_bad + 1, k_ticks - 1)], t[:, 0])
    settle = [float(x) if y else None for x, y in zip(settle.tolist(), ok[:, -1].tolist())]
    mask = sc.reference_mask()
    ref_v = np.array(sc.reference.velocity_mps)
    p_ref = np.array(sc.reference.start_m)[None] + ref_v[None] * t[:, -1, None]
    tracking = np.linalg.norm(p[:, -1][:, mask] - p_ref[:, None], axis=-1).max(axis=1).tolist()
    tracking_v = np.linalg.norm(v[:, -1][:, mask] - ref_v, axis=-1).max(axis=1).tolist()
    final_h, final_v = p[:, -1, :, 2].tolist(), v[:, -1].tolist()
    min_speed = _least_of_ticks(h["V"], swarm_metrics.ticks_last(h["V"]))
    # the double integrator: still air (its airspeed is its speed)
    min_air = _least_of_ticks(h["airspeed_mps"], _cols(cols, h, "airspeed_mps")) if "airspeed_mps" in h else min_speed
    min_h = _least_of_ticks(p[..., 2], _cols(cols, h, "p")[:, 2])
    # the fraction of ticks each control was clipped: np.mean's count over the ticks (whole
    # numbers, exact in float32 below 2^24 in any order), / K
    clipped = h["saturated"].astype(np.float32).reshape(g_runs, k_ticks, -1)
    sat = (np.matmul(np.ones(k_ticks, dtype=np.float32), clipped).astype(np.float64).reshape(g_runs, n, -1)
           / k_ticks).tolist()
    det = h["in_detection"]
    first_hit = np.argmax(det, axis=1)  # (G,n,m): the first tick in range (0 if none)
    hit_g, hit_i, hit_m = np.nonzero(np.take_along_axis(det, first_hit[:, None], axis=1)[:, 0])
    hit_t = t[hit_g, first_hit[hit_g, hit_i, hit_m]].tolist()
    events: list[list] = [[] for _ in range(g_runs)]
    for g, i, m, when in zip(hit_g.tolist(), hit_i.tolist(), hit_m.tolist(), hit_t):
        events[g].append({"uav": ids[i], "object": labels[m], "time_s": when})
    _cols(cols, h, "v")  # the swarm metrics take the velocities' columns too (and add the commands')
    arrays = swarm_metrics.history_arrays_many(sc, h, level, cols)
    swarms = swarm_metrics.summarize_many(sc, h, level, arrays, cols)
    # --- each run's record
    sids = [str(u) for u in ids]
    out = []
    for g, result in enumerate(results):
        rsc = result.scenario
        law = laws.get(id(result.setup.law)) if result.setup is not None else None
        if law is None:
            law = result.setup.law.record() if result.setup is not None else law_record(rsc)
            if result.setup is not None:
                laws[id(result.setup.law)] = law
        m_out = {
            "scenario": rsc.name, "model": result.level, "seed": result.seed, "status": result.status,
            "status_reason": result.status_reason, "end_time_s": result.end_time_s,
            "fault_uav": None if result.fault_uav is None else ids[result.fault_uav], "duration_s": duration,
            "law": law, "readings": dict(readings), "sensor_range_m": sensor_range, "timing": dict(timing),
            "wall_time_s": result.wall_time_s, "communication": communication, "sensing": sensing, **result.info,
        }
        end = float(t[g, -1])
        m_out["final_time_s"] = end
        m_out["ended_early"] = bool(end < duration - 0.5 / rate)
        deepest = _deepest_points(result, collision_radius) if result.collisions else {}
        inside_at_end = {c.obj for c in result.collisions if c.exit_time_s is None}
        d_sep, when_sep = sep[g], sep_time[g]
        i, j = divmod(sep_ij[g], n)
        for obj, (d, uav, when) in deepest.items():
            if obj < n and d < d_sep:  # a UAV pair's collision, deeper between the ticks
                d_sep, when_sep, i, j = d, when, uav, obj
        m_out["min_separation_m"] = d_sep if n > 1 else None
        m_out["min_separation_pair"] = sorted([ids[i], ids[j]]) if n > 1 else None
        m_out["min_separation_time_s"] = when_sep if n > 1 else None
        per_obs = []
        for m, (reached, d_min, uav, when, nearest, detection) in enumerate(approaches):
            r_obs = sc.obstacles[m].radius_m
            d_min, uav, when = d_min[g], uav[g], when[g]
            if n + m in deepest and deepest[n + m][0] < d_min:
                d_min, uav, when = deepest[n + m]
            entry = {"obstacle": m + 1, "reached": reached[g], "min_distance_m": d_min, "uav": ids[uav],
                     "time_s": when, "clearance_m": d_min - r_obs - sc.radii.uav_m,
                     "inside_at_end": n + m in inside_at_end}
            if m_out["ended_early"] and not reached[g]:
                entry.update(min_distance_m=None, uav=None, time_s=None, clearance_m=None,
                             not_measured=f"not reached: the run ended at {end:.2f} s before any UAV came within "
                                          f"its detection range R + r_k = {detection:g} m "
                                          f"(nearest then {nearest[g]:.0f} m)")
            per_obs.append(entry)
        _escape_bounds(result, per_obs, deferred_bounds)
        m_out["obstacle_distances_m"] = per_obs
        measured = [o["min_distance_m"] for o in per_obs if o["min_distance_m"] is not None]
        m_out["min_obstacle_distance_m"] = min(measured) if measured else None
        m_out["collision"] = bool(result.status == "collision" or result.collisions or touched[g])
        m_out["on_collision"] = sc.faults.on_collision
        m_out["collisions"] = [{**c.as_dict(ids, labels), "penetration_complete": c.exit_time_s is not None}
                               for c in result.collisions]
        m_out["formation_error_final_m"] = float(pos_err[g, -1])
        m_out["formation_velocity_spread_final_mps"] = float(vel_spread[g, -1])
        m_out["formation_settle_time_s"] = settle[g]
        m_out["tracking_error_final_m"] = tracking[g]
        m_out["tracking_velocity_error_final_mps"] = tracking_v[g]
        m_out["final_altitude_m"] = dict(zip(sids, final_h[g]))
        m_out["final_velocity_mps"] = dict(zip(sids, final_v[g]))
        m_out["min_speed_mps"] = dict(zip(sids, min_speed[g]))
        m_out["min_airspeed_mps"] = dict(zip(sids, min_air[g]))
        m_out["min_altitude_m"] = dict(zip(sids, min_h[g]))
        m_out["saturation_fraction"] = {u: {"n_g": s[0], "phi": s[1], "thrust": s[2]} for u, s in zip(sids, sat[g])}
        m_out["detection_events"] = sorted(events[g], key=lambda e: (e["time_s"], e["uav"]))
        m_out["swarm"] = swarms[g]
        out.append((m_out, {name: a[g] for name, a in arrays.items()}))
    return out
