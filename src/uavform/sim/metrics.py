"""Metrics of one run, computed from its history (``metrics.json``)."""

from __future__ import annotations

import numpy as np

from uavform.sim.loop import RunResult, object_labels

FORMATION_SETTLE_POSITION_M = 5.0
FORMATION_SETTLE_VELOCITY_MPS = 1.0


def formation_errors(hist, offsets):
    """Per tick: max over UAVs of |(p_i - s_i) - mean_j(p_j - s_j)|, and of |v_i - mean v|."""
    rel = hist["p"] - offsets[None]
    pos_err = np.linalg.norm(rel - rel.mean(axis=1, keepdims=True), axis=-1).max(axis=1)
    vel_spread = np.linalg.norm(hist["v"] - hist["v"].mean(axis=1, keepdims=True), axis=-1).max(axis=1)
    return pos_err, vel_spread


def settle_time(t, ok):
    """First time after which ``ok`` holds to the end; None if it does not hold at the end."""
    if len(ok) == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if len(bad) == 0 else t[bad[-1] + 1])


def _per_uav(ids, values):
    return {str(i): (None if v is None else float(v)) for i, v in zip(ids, values)}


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
        "readings": sc.readings.model_dump(),
        "timing": sc.timing.model_dump(),
        "wall_time_s": result.wall_time_s,
        "communication": "perfect" if not sc.communication.enabled else "modelled",
        "sensing": "exact" if not sc.sensing.enabled else "modelled",
        **result.info,
    }
    if len(t) == 0:
        return out
    dist = hist["distance"]
    uav_d = dist[:, :, :n].copy()
    uav_d[:, np.arange(n), np.arange(n)] = np.inf
    flat = uav_d.reshape(len(t), -1)
    k, idx = np.unravel_index(np.argmin(flat), flat.shape)
    i, j = divmod(int(idx), n)
    out["min_separation_m"] = float(flat[k, idx]) if n > 1 else None
    out["min_separation_pair"] = sorted([ids[i], ids[j]]) if n > 1 else None
    out["min_separation_time_s"] = float(t[k]) if n > 1 else None
    obs_d = dist[:, :, n:]
    if obs_d.shape[2]:
        per_obs = []
        for m in range(obs_d.shape[2]):
            kk, ii = np.unravel_index(np.argmin(obs_d[:, :, m]), obs_d[:, :, m].shape)
            r_obs = sc.obstacles[m].radius_m
            per_obs.append({"obstacle": m + 1, "min_distance_m": float(obs_d[kk, ii, m]), "uav": ids[ii],
                            "time_s": float(t[kk]),
                            "clearance_m": float(obs_d[kk, ii, m] - r_obs - sc.radii.uav_m)})
        out["obstacle_distances_m"] = per_obs
        out["min_obstacle_distance_m"] = min(o["min_distance_m"] for o in per_obs)
    else:
        out["obstacle_distances_m"] = []
        out["min_obstacle_distance_m"] = None
    collision_radius = np.concatenate([np.full(n, 2 * sc.radii.uav_m), sc.radii.uav_m + sc.obstacle_radii()])
    others = dist.copy()
    others[:, np.arange(n), np.arange(n)] = np.inf  # a UAV is not its own collision object
    out["collision"] = bool(result.status == "collision" or np.any(others <= collision_radius[None, None, :]))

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
    return out
