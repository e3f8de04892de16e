"""The swarm literature's performance metrics of one run, from its history (docs/metrics.md).

Two sources, paraphrased from their definitions (no code of either is used here):

* SwarmLab (Soria, Schiano, Floreano, "SwarmLab: a Matlab drone swarm simulator", IROS 2020;
  its ``math_tools/compute_swarm_performance.m`` and ``compute_neighborhood.m``): safety,
  order, union, algebraic connectivity, safety against obstacles, distance to the obstacles.
* Vásárhelyi et al., "Optimized flocking of autonomous drones in confined environments",
  Science Robotics 3, eaat3536 (2018): velocity correlation, collision ratio, ratio of
  disconnected agents, minimum distance, speed statistics.

and the effort a law costs: control effort ∫|a|² dt (every level) and propulsive energy
∫ T·V dt (the aircraft levels; the double integrator has neither thrust nor airspeed).

Every per-tick series is a ``(K,)`` array over the UAVs still flying at that tick (a UAV
retired by a fault, whose distances the loop sets to inf, is out of the swarm from then on).
:func:`history_arrays` gives them (they go into the run's history, ``swarm_*``);
:func:`summarize` aggregates them into the ``swarm`` section of metrics.json, with ``None``
and a reason in ``not_applicable`` where a metric has no meaning for the run;
:func:`history_arrays_many` and :func:`summarize_many` do both for the runs of an ensemble
chunk at once (the same floats). The per-tick reductions over a few UAVs are taken over
contiguous rows of ticks in numpy's own summation order (:func:`_pairwise`): numpy reduces
many short rows slowly, and a sum in another order would differ in its last bits.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from uavform import geometry

# A pair of UAVs is "neighbours" (SwarmLab's interaction range r, Vásárhelyi's cluster range)
# within this multiple of the longest edge of the minimum spanning tree of the formation's
# slots: the smallest range at which the designed formation is one connected cluster, with
# half of it again as margin, so a formation flown as designed is connected and a UAV that has
# drifted half a slot spacing out of it is not.
CLUSTER_RANGE_FACTOR = 1.5
# SwarmLab also caps a neighbourhood at the max_neig nearest agents; a formation has no cap
MAX_NEIGHBOURS = None

# name -> (unit, long name): the per-tick arrays this module adds to a run's history
ARRAYS: dict[str, tuple[str, str]] = {
    "swarm_safety": ("1", "SwarmLab safety: 1 - fraction of UAV pairs closer than the collision radius"),
    "swarm_order": ("1", "SwarmLab order: mean over UAVs of the mean cosine to the neighbours' velocities"),
    "swarm_union": ("1", "SwarmLab union: (N - connected components) / (N - 1) of the neighbour graph"),
    "swarm_connectivity": ("1", "SwarmLab connectivity: algebraic connectivity of the neighbour graph / N"),
    "swarm_obstacle_safety": ("1", "SwarmLab obstacle safety: 1 - fraction of UAV-obstacle pairs in collision"),
    "swarm_obstacle_clearance_m": ("m", "closest UAV-obstacle distance less the collision radius"),
    "swarm_velocity_correlation": ("1", "Vasarhelyi velocity correlation: mean cosine over all UAV pairs"),
    "swarm_collision_ratio": ("1", "Vasarhelyi collision ratio: fraction of UAV pairs closer than the collision radius"),
    "swarm_disconnected_fraction": ("1", "Vasarhelyi disconnection: fraction of UAVs with no UAV within the cluster range"),
    "swarm_min_distance_m": ("m", "smallest centre distance between two UAVs"),
    "swarm_speed_mean_mps": ("m/s", "mean inertial speed of the UAVs"),
    "swarm_speed_std_mps": ("m/s", "standard deviation of the UAVs' inertial speeds"),
    "swarm_effort_rate": ("m^2/s^4", "sum over UAVs of |commanded acceleration|^2"),
    "swarm_propulsive_power_w": ("W", "sum over UAVs of thrust x airspeed (aircraft levels)"),
}
NO_PROPULSION = ("the double integrator is driven by acceleration directly: it has no thrust and no "
                 "airspeed, so no propulsive power")


# numpy reduces many short rows slowly (~50 ns a row): a row of at most this many elements is
# reduced column by column instead, in numpy's own order (the same floats: _pairwise)
_COLUMNS = 32


def _pairwise(rows, lo: int, count: int) -> np.ndarray:
    """numpy's pairwise summation (its ``pairwise_sum``: in order below 8 elements, 8
    accumulators up to 128, halves above) of the arrays rows[lo], ..., rows[lo + count - 1]."""
    if count < 8:
        res = rows[lo]
        for i in range(lo + 1, lo + count):
            res = res + rows[i]
        return res
    if count <= 128:
        r = [rows[lo + j] for j in range(8)]
        i = 8
        while i < count - count % 8:
            r = [r[j] + rows[lo + i + j] for j in range(8)]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        for k in range(i, count):
            res = res + rows[lo + k]
        return res
    half = count // 2
    half -= half % 8
    return _pairwise(rows, lo, half) + _pairwise(rows, lo + half, count - half)


def _columns(x: np.ndarray) -> np.ndarray:
    """x's last axis first, contiguous: each column one contiguous row (the short rows reduced
    across these rows, element by element, in one pass each)."""
    return np.ascontiguousarray(np.moveaxis(x, -1, 0))


def _sum_last(x: np.ndarray) -> np.ndarray:
    """``np.sum(x, axis=-1)`` of floats, the same floats (numpy adds a row's pairwise sum to
    its identity 0.0)."""
    count = x.shape[-1]
    if count == 0 or count > _COLUMNS:
        return np.sum(x, axis=-1)
    return 0.0 + _pairwise(_columns(x), 0, count)


def _sum_axis1(x: np.ndarray) -> np.ndarray:
    """``np.sum(x, axis=1)`` of floats (x at least 3-D), the same floats: numpy adds the slices
    of an axis that is not the last one in order, to its identity 0.0."""
    count = x.shape[1]
    if count == 0 or count > _COLUMNS or x.ndim < 3:
        return np.sum(x, axis=1)
    res = 0.0 + x[:, 0]
    for i in range(1, count):
        res = res + x[:, i]
    return res


def _pairwise_in_order(rows) -> np.ndarray:
    """rows[0] + rows[1] + ... in order: numpy's sum over an axis that is not the last (add
    0.0 first for its identity)."""
    res = rows[0]
    for i in range(1, len(rows)):
        res = res + rows[i]
    return res


def _count_last(mask: np.ndarray) -> np.ndarray:
    """``mask.sum(axis=-1)``: the True values of each row (whole numbers: any order)."""
    if mask.shape[-1] == 0 or mask.shape[-1] > _COLUMNS:
        return mask.sum(axis=-1)
    return np.add.reduce(_columns(mask), axis=0, dtype=np.int64)


def _fold_last(op, x: np.ndarray) -> np.ndarray:
    """``op.reduce(x, axis=-1)`` for an exact ``op`` (minimum, maximum, logical and/or: any order)."""
    if x.shape[-1] == 0 or x.shape[-1] > _COLUMNS:
        return op.reduce(x, axis=-1)
    return op.reduce(_columns(x), axis=0)


def _norm_last(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=-1)`` of real x, the same floats (sqrt of the sum of squares)."""
    return np.sqrt(_sum_last(x * x))


def _nanmean_last(a: np.ndarray) -> np.ndarray:
    """``np.nanmean(a, axis=-1)``, the same floats (NaN where a row is all NaN, without a warning)."""
    mask = np.isnan(a)
    with np.errstate(invalid="ignore", divide="ignore"):
        return _sum_last(np.where(mask, 0.0, a)) / _count_last(~mask)


def _nanstd_last(a: np.ndarray) -> np.ndarray:
    """``np.nanstd(a, axis=-1)``, the same floats (numpy's _nanvar: the mean, the squared
    deviations with NaN as 0, their sum over the count; NaN where a row is all NaN)."""
    mask = np.isnan(a)
    cnt = _count_last(~mask)
    arr = np.where(mask, 0.0, a)
    with np.errstate(invalid="ignore", divide="ignore"):
        dev = np.where(mask, 0.0, arr - (_sum_last(arr) / cnt)[..., None])
        var = _sum_last(dev * dev) / cnt
    return np.sqrt(np.where(cnt <= 0, np.nan, var))


def cluster_range_m(offsets: np.ndarray) -> float:
    """``CLUSTER_RANGE_FACTOR`` x the longest edge of the minimum spanning tree of the slots
    ``offsets`` (n,3) (Prim's algorithm); 0 for one UAV."""
    n = len(offsets)
    if n < 2:
        return 0.0
    d = np.linalg.norm(offsets[:, None] - offsets[None], axis=-1)
    inside = np.zeros(n, dtype=bool)
    inside[0] = True
    best = d[0].copy()
    longest = 0.0
    for _ in range(n - 1):
        j = int(np.argmin(np.where(inside, np.inf, best)))
        longest = max(longest, float(best[j]))
        inside[j] = True
        best = np.minimum(best, d[j])
    return CLUSTER_RANGE_FACTOR * longest


def neighbourhood(dist: np.ndarray, active: np.ndarray, r: float, max_neighbours: int | None = None) -> np.ndarray:
    """SwarmLab's neighbourhood, per tick: ``M[k, i, j]`` is True when UAV i is a neighbour of
    UAV j — both flying, i != j, within ``r`` and, with ``max_neighbours``, among the
    ``max_neighbours`` nearest of j. ``dist`` (K,n,n), ``active`` (K,n)."""
    n = dist.shape[1]
    pair = active[:, :, None] & active[:, None, :] & ~np.eye(n, dtype=bool)[None]
    within = pair & (dist <= r)
    if max_neighbours is not None and max_neighbours < n - 1:
        ranked = np.where(within, dist, np.inf)
        # rank of i among j's candidates (column j), nearest first
        rank = np.argsort(np.argsort(ranked, axis=1, kind="stable"), axis=1, kind="stable")
        within &= rank < max_neighbours
    return within


def component_count(adjacency: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Connected components (K,) of the symmetric graphs ``adjacency`` (K,n,n) on their
    ``active`` (K,n) nodes: reachability by repeated squaring, then one component per
    node that is the lowest-numbered node it reaches."""
    k_ticks, n = active.shape
    reach = adjacency | np.eye(n, dtype=bool)[None]
    for _ in range(max(1, int(np.ceil(np.log2(max(n, 2)))))):
        reach = np.matmul(reach.astype(np.float64), reach.astype(np.float64)) > 0
    lowest = np.argmax(reach, axis=2)  # the first True of each row
    roots = (lowest == np.arange(n)[None]) & active
    return roots.sum(axis=1)


def algebraic_connectivity(adjacency: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Second-smallest eigenvalue (K,) of the Laplacian D - A of the graph on the ``active``
    nodes; a node not flying gets a diagonal entry above any Laplacian eigenvalue (at most
    2 x the largest degree < 2n), so that it neither adds a zero eigenvalue nor moves the others."""
    n = active.shape[1]
    a = adjacency.astype(np.float64)
    lap = -a
    idx = np.arange(n)
    lap[:, idx, idx] = a.sum(axis=2) + np.where(active, 0.0, 4.0 * n)
    eig = np.linalg.eigvalsh(lap)
    out = eig[:, 1] if n >= 2 else np.full(len(active), np.nan)
    # a split graph's second eigenvalue is 0, which eigvalsh returns as +-1e-16 noise; a connected
    # one's is at least 4 / (n x diameter) > 1e-4 for n <= 64 (Mohar's bound)
    out = np.where(np.abs(out) < 1e-9, 0.0, out)
    return np.where(active.sum(axis=1) >= 2, out, np.nan)


def _cosines(v: np.ndarray) -> np.ndarray:
    """cos of the angle between every pair of velocities (K,n,n); NaN where a speed is 0. The
    dot products summed as numpy's einsum("kia,kja->kij") sums them (z, then x, then y), each
    pair once (the matrix is symmetric to the bit: the products commute)."""
    k_ticks, n = v.shape[:2]
    comp = np.ascontiguousarray(np.moveaxis(v, 0, -1))  # (n,3,K)
    speed = np.sqrt(0.0 + _pairwise((comp * comp).transpose(1, 0, 2), 0, 3))  # (n,K): np.linalg.norm's floats
    i, j = np.triu_indices(n)  # the pairs i <= j (the diagonal too)
    with np.errstate(invalid="ignore", divide="ignore"):
        a, b = comp[i], comp[j]
        dot = (a[:, 2] * b[:, 2] + a[:, 0] * b[:, 0]) + a[:, 1] * b[:, 1]
        cos = (dot / (speed[i] * speed[j])).T  # (K,P)
    out = np.empty((k_ticks, n, n))
    out[:, i, j] = cos
    out[:, j, i] = cos
    return out


def _graph_patterns(adjacency: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distinct (adjacency, active) pairs of K ticks: (their adjacencies (U,n,n), their
    active masks (U,n), each tick's index into them (K,)). A formation's neighbour graph
    takes few shapes over a run, so the graph's own quantities are computed once per shape."""
    k_ticks, n = active.shape
    bits = np.packbits(np.concatenate([adjacency.reshape(k_ticks, n * n), active], axis=1), axis=1)
    if bits.shape[1] <= 8:  # a key of at most 64 bits: one integer per tick, sorted fast
        padded = np.zeros((k_ticks, 8), dtype=np.uint8)
        padded[:, : bits.shape[1]] = bits
        keys = padded.view(np.uint64).ravel()
    else:
        keys = np.ascontiguousarray(bits).view(np.dtype((np.void, bits.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    return adjacency[first], active[first], inverse.ravel()


def swarmlab_series(dist: np.ndarray, v: np.ndarray, active: np.ndarray, r: float, collision_radius,
                    max_neighbours: int | None = None, cos: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """SwarmLab's safety, order, union and connectivity per tick (K,), over the ``active``
    (K,n) UAVs, from the UAV-UAV centre distances ``dist`` (K,n,n) and velocities ``v``
    (K,n,3); neighbours within ``r`` (and among the ``max_neighbours`` nearest), a pair in
    collision closer than ``collision_radius`` (n,) of its second UAV (r + r_k: 2 r).
    ``cos``: the velocities' pairwise cosines (:func:`_cosines`), when computed already."""
    k_ticks, n = active.shape
    n_act = _count_last(active)
    pair = active[:, :, None] & active[:, None, :] & ~np.eye(n, dtype=bool)[None]
    n_pairs = _count_last(pair.reshape(k_ticks, n * n))  # ordered pairs: N (N - 1), each unordered one twice
    with np.errstate(invalid="ignore", divide="ignore"):
        colliding = pair & (dist < np.asarray(collision_radius, dtype=float)[None, None, :])
        safety = np.where(n_pairs > 0, 1.0 - _count_last(colliding.reshape(k_ticks, n * n)) / np.maximum(n_pairs, 1),
                          np.nan)
        m = neighbourhood(dist, active, r, max_neighbours)
        cos = _cosines(v) if cos is None else cos
        nn = _count_last(np.swapaxes(m, 1, 2))  # neighbours of each UAV j (column j)
        # a UAV without neighbours counts as ordered (1), as SwarmLab counts it (nansum: NaN as 0)
        per_uav = np.where(nn > 0, _sum_axis1(np.where(m & ~np.isnan(cos), cos, 0.0)) / np.maximum(nn, 1), 1.0)
        order = np.where(n_act > 0, _sum_last(np.where(active, per_uav, 0.0)) / np.maximum(n_act, 1), np.nan)
        sym = m | np.swapaxes(m, 1, 2)
        # the components and the eigenvalue depend on the graph alone: once per distinct graph
        shapes, shape_active, which = _graph_patterns(sym, active)
        comps = component_count(shapes, shape_active)[which]
        union = np.where(n_act >= 2, (n_act - comps) / np.maximum(n_act - 1, 1), np.nan)
        connectivity = algebraic_connectivity(shapes, shape_active)[which] / np.where(n_act > 0, n_act, np.nan)
    return {"swarm_safety": safety, "swarm_order": order, "swarm_union": union, "swarm_connectivity": connectivity}


def _delivered_thrust(scenario, history, level: str, fault_events) -> np.ndarray | None:
    """Thrust (K,n) the aircraft flew, N: the 6-DOF's achieved thrust; the point mass's
    commanded thrust scaled by a motor failure's thrust fraction from its tick on (the
    plant applies the fraction; the history logs the command)."""
    if level == "jsbsim" and "thrust_achieved" in history:
        return np.asarray(history["thrust_achieved"], dtype=float)
    if level != "point-mass":
        return None
    thrust = np.array(history["thrust"], dtype=float)
    t = history["t"]
    index = scenario.uav_index()
    for rec in fault_events or ():
        if rec.get("kind") == "motor_failure" and rec.get("representable"):
            fraction = scenario.faults.events[rec["event"]].thrust_fraction
            thrust[t >= rec["applied_at_s"] - 1e-9, index[rec["uav"]]] *= fraction
    return thrust


# ticks x n x n elements per block of ticks: the pair arrays of a 64-UAV run stay a few MB
_BLOCK_ELEMENTS = 1 << 18


def history_arrays(scenario, history: dict, level: str, fault_events=None) -> dict[str, np.ndarray]:
    """The per-tick swarm metrics (``ARRAYS``) of a run's ``history``; ``fault_events`` is the
    run record's list of applied fault events (a point-mass motor failure scales the thrust).
    Every tick is computed on its own, in blocks of ticks that bound the memory."""
    t = np.asarray(history["t"])
    k_ticks, n = len(t), scenario.n_uav
    step = max(1, _BLOCK_ELEMENTS // max(1, n * n))
    if k_ticks <= step:
        return _block_arrays(scenario, history, level, fault_events)
    blocks = []
    for a in range(0, k_ticks, step):
        part = {k: v[a:a + step] for k, v in history.items()
                if isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == k_ticks}
        blocks.append(_block_arrays(scenario, part, level, fault_events))
    return {name: np.concatenate([b[name] for b in blocks]) for name in blocks[0]}


def _block_arrays(scenario, history: dict, level: str, fault_events) -> dict[str, np.ndarray]:
    sc = scenario
    n = sc.n_uav
    t = np.asarray(history["t"], dtype=float)
    k_ticks = len(t)
    if k_ticks == 0:
        return {}
    p = np.asarray(history["p"], dtype=float)
    v = np.asarray(history["v"], dtype=float)
    dist_all = np.asarray(history["distance"], dtype=float)
    if sc.readings.avoidance_distance == "horizontal":  # the collision regions are cylinders
        centers = np.concatenate([p, np.broadcast_to(sc.obstacle_centers(), (k_ticks, len(sc.obstacles), 3))], axis=1)
        dist_all = np.where(np.isinf(dist_all), np.inf,
                            np.linalg.norm(p[:, :, None, :2] - centers[:, None, :, :2], axis=-1))
    uav_d = dist_all[:, :, :n]
    if (2 <= n and n * n <= _COLUMNS and MAX_NEIGHBOURS is None and np.isfinite(p).all() and np.isfinite(v).all()
            and not np.isinf(uav_d).any()):  # every UAV flies at every tick (an ensemble's runs)
        out = _flying_arrays(sc, history, level, fault_events, v, dist_all)
        if out is not None:
            return out
    eye = np.eye(n, dtype=bool)[None]
    off = ~eye
    active = _fold_last(np.logical_and, np.isfinite(p))
    if n > 1:  # a retired UAV's distances to every other UAV are inf
        active &= ~_fold_last(np.logical_and, np.isinf(uav_d) | eye)
    n_act = _count_last(active)
    pair = active[:, :, None] & active[:, None, :] & off
    n_pairs = _count_last(pair.reshape(k_ticks, n * n))  # ordered pairs: N (N - 1)
    radius = geometry.collision_radii(sc)
    out = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        # --- SwarmLab ----------------------------------------------------------------------
        r = cluster_range_m(sc.offsets())
        cos = _cosines(v)
        out.update(swarmlab_series(uav_d, v, active, r, radius[:n], MAX_NEIGHBOURS, cos))
        collision_ratio = 1.0 - out["swarm_safety"]
        n_obs = len(sc.obstacles)
        if n_obs:
            obs_d = dist_all[:, :, n:]
            obs_r = radius[None, None, n:]
            hit = active[:, :, None] & (obs_d < obs_r)
            out["swarm_obstacle_safety"] = np.where(
                n_act > 0, 1.0 - _count_last(hit.reshape(k_ticks, -1)) / (n_act * n_obs), np.nan)
            clearance = _fold_last(np.minimum, np.where(active[:, :, None], obs_d - obs_r, np.inf).reshape(k_ticks, -1))
            out["swarm_obstacle_clearance_m"] = np.where(np.isfinite(clearance), clearance, np.nan)
        else:
            out["swarm_obstacle_safety"] = np.full(k_ticks, np.nan)
            out["swarm_obstacle_clearance_m"] = np.full(k_ticks, np.nan)
        # --- Vásárhelyi et al. (the sums with NaN as 0, as nansum takes them) -----------------
        out["swarm_velocity_correlation"] = np.where(
            n_pairs > 0, _sum_last(np.where(pair & ~np.isnan(cos), cos, 0.0).reshape(k_ticks, n * n))
            / np.maximum(n_pairs, 1), np.nan)
        out["swarm_collision_ratio"] = collision_ratio
        lonely = active & ~_fold_last(np.logical_or, pair & (uav_d <= r))
        out["swarm_disconnected_fraction"] = np.where(n_act >= 2, _count_last(lonely) / np.maximum(n_act, 1), np.nan)
        closest = (_fold_last(np.minimum, np.where(pair, uav_d, np.inf).reshape(k_ticks, n * n)) if n > 1
                   else np.full(k_ticks, np.inf))
        out["swarm_min_distance_m"] = np.where(np.isfinite(closest), closest, np.nan)
        speed = np.where(active, _norm_last(v), np.nan)
        out["swarm_speed_mean_mps"] = _nanmean_last(speed) if n else np.full(k_ticks, np.nan)
        out["swarm_speed_std_mps"] = _nanstd_last(speed) if n else np.full(k_ticks, np.nan)
        # --- effort and energy ---------------------------------------------------------------
        accel = np.asarray(history["accel_cmd"], dtype=float)
        squared = accel * accel
        out["swarm_effort_rate"] = _sum_last(
            np.where(active[:, :, None] & ~np.isnan(squared), squared, 0.0).reshape(k_ticks, -1))
        thrust = _delivered_thrust(sc, history, level, fault_events)
        if thrust is not None and "airspeed_mps" in history:
            power = thrust * np.asarray(history["airspeed_mps"], dtype=float)
            out["swarm_propulsive_power_w"] = _sum_last(np.where(active & ~np.isnan(power), power, 0.0))
    return {name: np.asarray(out[name], dtype=np.float64) for name in ARRAYS if name in out}


def _flying_arrays(sc, history: dict, level: str, fault_events, v: np.ndarray, dist_all: np.ndarray):
    """:func:`_block_arrays` of ticks where every UAV flies with a speed above 0, on contiguous
    rows of K (one per UAV, pair of UAVs or component: numpy reduces short rows slowly), each
    value the same float (each sum taken in the order :func:`_block_arrays`' takes it); None
    where a speed is 0 (its cosines are NaN: :func:`_block_arrays` decides)."""
    n, k_ticks = sc.n_uav, len(v)
    comp = np.ascontiguousarray(np.moveaxis(v, 0, -1))  # (n,3,K)
    d = _columns(dist_all[:, :, :n].reshape(k_ticks, n * n))  # d[i n + j]: UAV i to UAV j
    obs = _columns(dist_all[:, :, n:].reshape(k_ticks, n * len(sc.obstacles)))  # obs[i m + k]: UAV i to obstacle k
    accel = np.ascontiguousarray(np.moveaxis(np.asarray(history["accel_cmd"], dtype=float), 0, -1))  # (n,3,K)
    thrust = _delivered_thrust(sc, history, level, fault_events)
    power = (_columns(thrust * np.asarray(history["airspeed_mps"], dtype=float))
             if thrust is not None and "airspeed_mps" in history else None)
    return _flying_columns(sc, comp, d, obs, accel, power)


def _sum_nan_as_zero(rows: np.ndarray) -> np.ndarray:
    """``0.0 + _pairwise`` of ``rows`` (R,K) with NaN as 0: summed as they are first (a NaN in
    a tick's rows makes its sum NaN; none: the same floats), again with NaN as 0 where one was."""
    total = 0.0 + _pairwise(rows, 0, len(rows))
    if np.isnan(total).any():
        total = 0.0 + _pairwise(list(np.where(np.isnan(rows), 0.0, rows)), 0, len(rows))
    return total


def _flying_columns(sc, comp, d, obs, accel, power):
    """:func:`_flying_arrays` of the ticks' columns: ``comp`` (n,3,K) the velocities, ``d[i n + j]``
    (K,) UAV i to UAV j, ``obs[i m + k]`` (K,) UAV i to obstacle k, ``accel`` (n,3,K) the
    commands, ``power`` (n,K) thrust x airspeed or None; None where a speed is 0."""
    n, k_ticks = sc.n_uav, comp.shape[-1]
    speed = np.sqrt(0.0 + _pairwise((comp * comp).transpose(1, 0, 2), 0, 3))  # (n,K): np.linalg.norm's floats
    if not (speed > 0).all():
        return None
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    cos = {}
    for i, j in pairs:  # _cosines' floats, pair by pair
        a, b = comp[i], comp[j]
        cos[i, j] = cos[j, i] = ((a[2] * b[2] + a[0] * b[0]) + a[1] * b[1]) / (speed[i] * speed[j])
    radius = geometry.collision_radii(sc)
    r = cluster_range_m(sc.offsets())
    others = [(i, j) for i in range(n) for j in range(n) if i != j]
    n_pairs = len(others)  # ordered pairs: N (N - 1)
    zero = np.zeros(k_ticks)
    out = {}
    colliding = np.zeros(k_ticks, dtype=np.uint8)  # counts below 32 (n * n <= _COLUMNS)
    near = {}  # (i, j) -> UAV i is a neighbour of UAV j (within the cluster range)
    closest = None
    for i, j in others:
        colliding += (d[i * n + j] < radius[j]).view(np.uint8)
        near[i, j] = d[i * n + j] <= r
        closest = d[i * n + j] if closest is None else np.minimum(closest, d[i * n + j])
    out["swarm_safety"] = 1.0 - colliding / n_pairs
    per_uav = []
    # cos x near is where(near, cos, 0) but for the sign of a zero, which no sum from +0 keeps
    # (x + -0 == x + 0 unless x is -0, and a running sum from +0 is never -0), so long as every
    # cosine is finite
    finite = all(np.isfinite(np.sum(cos[i, j])) for i, j in pairs)
    for j in range(n):
        # the column's sum in order from numpy's identity, as _sum_axis1 takes it; its own
        # term, 0, left out (likewise: + 0 changes no bit of a running sum from +0)
        total, count = 0.0, np.zeros(k_ticks, dtype=np.uint8)
        for i in range(n):
            if i != j:
                total = total + (cos[i, j] * near[i, j] if finite else np.where(near[i, j], cos[i, j], 0.0))
                count += near[i, j].view(np.uint8)
        per_uav.append(np.where(count > 0, total / np.maximum(count, 1), 1.0))
    out["swarm_order"] = (0.0 + _pairwise(per_uav, 0, n)) / n
    # the neighbour graph of each tick as the bits of its pairs i < j (every UAV flies): the
    # components and the eigenvalue once per distinct graph, as _graph_patterns gives them
    key = np.zeros(k_ticks, dtype=np.uint16)  # n * n <= _COLUMNS: at most 10 pairs
    for q, (i, j) in enumerate(pairs):
        key |= np.left_shift((near[i, j] | near[j, i]).view(np.uint8), q, dtype=np.uint16)
    present = np.flatnonzero(np.bincount(key, minlength=1))
    shapes = np.zeros((len(present), n, n), dtype=bool)
    for q, (i, j) in enumerate(pairs):
        shapes[:, i, j] = shapes[:, j, i] = (present >> q) & 1
    shape_active = np.ones((len(present), n), dtype=bool)
    union, connectivity = np.zeros(1 << len(pairs)), np.zeros(1 << len(pairs))  # by key
    union[present] = (n - component_count(shapes, shape_active)) / (n - 1)
    connectivity[present] = algebraic_connectivity(shapes, shape_active) / n
    out["swarm_union"], out["swarm_connectivity"] = union[key], connectivity[key]
    collision_ratio = 1.0 - out["swarm_safety"]
    n_obs = len(sc.obstacles)
    if n_obs:
        hit = np.zeros(k_ticks, dtype=np.int64)
        clearance = None
        for q in range(n * n_obs):
            r_k = radius[n + q % n_obs]
            hit += obs[q] < r_k
            gap = obs[q] - r_k
            clearance = gap if clearance is None else np.minimum(clearance, gap)
        out["swarm_obstacle_safety"] = 1.0 - hit / (n * n_obs)
        out["swarm_obstacle_clearance_m"] = np.where(np.isfinite(clearance), clearance, np.nan)
    else:
        out["swarm_obstacle_safety"] = np.full(k_ticks, np.nan)
        out["swarm_obstacle_clearance_m"] = np.full(k_ticks, np.nan)
    out["swarm_velocity_correlation"] = (0.0 + _pairwise(
        [cos[i, j] if i != j else zero for i in range(n) for j in range(n)], 0, n * n)) / n_pairs
    out["swarm_collision_ratio"] = collision_ratio
    lonely = np.zeros(k_ticks, dtype=np.uint8)
    for i in range(n):
        any_near = None
        for j in range(n):
            if j != i:  # UAV j within the cluster range of UAV i
                any_near = near[i, j] if any_near is None else any_near | near[i, j]
        lonely += (~any_near).view(np.uint8)
    out["swarm_disconnected_fraction"] = lonely / n
    out["swarm_min_distance_m"] = np.where(np.isfinite(closest), closest, np.nan)
    speeds = list(speed)
    mean = (0.0 + _pairwise(speeds, 0, n)) / n
    out["swarm_speed_mean_mps"] = mean
    deviation = [x - mean for x in speeds]  # np.nanstd's: the squared deviations' mean
    out["swarm_speed_std_mps"] = np.sqrt((0.0 + _pairwise([x * x for x in deviation], 0, n)) / n)
    squared = (accel * accel).reshape(n * 3, k_ticks)
    out["swarm_effort_rate"] = _sum_nan_as_zero(squared)
    if power is not None:
        out["swarm_propulsive_power_w"] = _sum_nan_as_zero(power)
    return {name: np.asarray(out[name], dtype=np.float64) for name in ARRAYS if name in out}


def _integral_held(values: np.ndarray, t: np.ndarray) -> float:
    """∫ of a command held from each tick to the next (zero-order hold): sum of value_k (t_k+1 - t_k)."""
    if len(t) < 2:
        return 0.0
    return float(np.sum(values[:-1] * np.diff(t)))


def _integral_sampled(values: np.ndarray, t: np.ndarray) -> float:
    """∫ of a quantity sampled at the ticks (trapezoid rule)."""
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(t)))


_FEW = "fewer than two UAVs flying"
_NO_OBS = "the scenario has no obstacles"
# the swarm section's statistics of the per-tick series, in the section's (and the table's)
# order: (metric, series, reduction over the run's ticks, why it is null when no tick has a value)
SERIES_STATS = (
    ("safety_min", "swarm_safety", "min", _FEW),
    ("safety_mean", "swarm_safety", "mean", _FEW),
    ("order_mean", "swarm_order", "mean", "no UAV flying"),
    ("order_final", "swarm_order", "last", "no UAV flying at the last tick"),
    ("union_min", "swarm_union", "min", _FEW),
    ("union_mean", "swarm_union", "mean", _FEW),
    ("connectivity_min", "swarm_connectivity", "min", _FEW),
    ("connectivity_mean", "swarm_connectivity", "mean", _FEW),
    ("obstacle_safety_min", "swarm_obstacle_safety", "min", _NO_OBS),
    ("obstacle_clearance_min_m", "swarm_obstacle_clearance_m", "min", _NO_OBS),
    ("velocity_correlation_mean", "swarm_velocity_correlation", "mean", _FEW),
    ("velocity_correlation_final", "swarm_velocity_correlation", "last", _FEW + " at the last tick"),
    ("collision_ratio_mean", "swarm_collision_ratio", "mean", _FEW),
    ("disconnected_fraction_mean", "swarm_disconnected_fraction", "mean", _FEW),
    ("disconnected_fraction_max", "swarm_disconnected_fraction", "max", _FEW),
    ("min_distance_m", "swarm_min_distance_m", "min", _FEW),
    ("speed_mean_mps", "swarm_speed_mean_mps", "mean", "no UAV flying"),
    ("speed_std_mps", "swarm_speed_std_mps", "mean", "no UAV flying"),
)
# the reductions of SERIES_STATS on one run's series (summarize_many takes the same along its rows)
_REDUCE = {"min": np.nanmin, "mean": np.nanmean, "max": np.nanmax, "last": lambda a: a[-1]}


def _value(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(scenario, history: dict, level: str, fault_events=None, arrays: dict | None = None) -> dict:
    """The ``swarm`` section of metrics.json: time means (over the logged ticks) and extremes
    of the per-tick series, the totals of effort and energy (summed over UAVs, and per UAV),
    the cluster range used, and ``not_applicable``: metric -> why it is null for this run."""
    sc = scenario
    if arrays is None:  # a run's history holds them once Run.from_result has added them
        arrays = ({k: history[k] for k in ARRAYS if k in history} if "swarm_safety" in history
                  else history_arrays(sc, history, level, fault_events))
    t = np.asarray(history["t"], dtype=float)
    ids = [str(u.id) for u in sc.uavs]
    why: dict[str, str] = {}
    out: dict = {"cluster_range_m": cluster_range_m(sc.offsets())}

    def stat(key, name, fn, reason):
        a = arrays.get(name)
        value = None if a is None or len(a) == 0 or np.all(np.isnan(a)) else _value(fn(a))
        out[key] = value
        if value is None:
            why[key] = reason

    for key, name, reduce, reason in SERIES_STATS:
        stat(key, name, _REDUCE[reduce], reason)
    speed = np.asarray(history["V"], dtype=float) if len(t) else np.zeros((0, len(ids)))
    out["speed_min_mps"] = _value(np.nanmin(speed)) if speed.size and not np.all(np.isnan(speed)) else None
    out["speed_max_mps"] = _value(np.nanmax(speed)) if speed.size and not np.all(np.isnan(speed)) else None

    accel = np.asarray(history["accel_cmd"], dtype=float) if len(t) else np.zeros((0, len(ids), 3))
    per_uav = [_integral_held(np.nan_to_num(np.sum(accel[:, i] ** 2, axis=-1)), t) for i in range(len(ids))]
    out["control_effort_m2ps3"] = float(sum(per_uav))
    out["control_effort_per_uav_m2ps3"] = dict(zip(ids, per_uav))
    thrust = _delivered_thrust(sc, history, level, fault_events) if len(t) else None
    if thrust is None or "airspeed_mps" not in history:
        out["propulsive_energy_j"] = None
        out["propulsive_energy_per_uav_j"] = None
        why["propulsive_energy_j"] = NO_PROPULSION if level == "double-integrator" else "no thrust or airspeed logged"
    else:
        power = np.nan_to_num(thrust * np.asarray(history["airspeed_mps"], dtype=float))
        energy = [_integral_sampled(power[:, i], t) for i in range(len(ids))]
        out["propulsive_energy_j"] = float(sum(energy))
        out["propulsive_energy_per_uav_j"] = dict(zip(ids, energy))
    out["not_applicable"] = why
    return out


def history_arrays_many(scenario, history: dict, level: str, columns: dict | None = None) -> dict[str, np.ndarray]:
    """:func:`history_arrays` of G runs of one scenario shape and one length at once:
    ``history``'s arrays have a leading run axis (G,K,...) and so have the series returned
    (G,K). Every tick is computed on its own, so the runs' ticks are taken as one run's
    (G*K ticks): each value the same float as the run's own (no fault events: an ensemble's).
    ``columns``: arrays of ``history`` with the run and tick axes last (..., G, K), contiguous
    (:func:`ticks_last`: ``p``, ``v``, ``distance`` at least), which the ticks' columns are
    then taken from; others formed are added to it (:func:`summarize_many` takes them)."""
    g_runs, k_ticks = np.shape(history["t"])[:2]
    if columns is not None and g_runs * k_ticks:
        out = _flying_many(scenario, history, level, columns)
        if out is not None:
            return {name: a.reshape(g_runs, k_ticks) for name, a in out.items()}
    flat = {k: v.reshape(g_runs * k_ticks, *v.shape[2:]) for k, v in history.items()
            if isinstance(v, np.ndarray) and v.shape[:2] == (g_runs, k_ticks)}
    return {name: a.reshape(g_runs, k_ticks) for name, a in history_arrays(scenario, flat, level).items()}


def ticks_last(x: np.ndarray) -> np.ndarray:
    """A (G,K,...) array of G runs' ticks as (..., G, K), contiguous: a reduction over the
    ticks then runs along contiguous rows (numpy reduces an axis that is not the last slowly)."""
    return np.ascontiguousarray(np.moveaxis(np.asarray(x), (0, 1), (-2, -1)))


def horizontal_columns(p: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Horizontal distances (n, c, G, K) from the UAVs' positions ``p`` (n,3,G,K) to the points
    ``centers`` (c,3) or (c,3,G,K): ``np.linalg.norm`` of the horizontal difference, the same floats."""
    if centers.ndim == 2:
        centers = centers[:, :, None, None]
    dx = p[:, None, 0] - centers[None, :, 0]
    dy = p[:, None, 1] - centers[None, :, 1]
    return np.sqrt(dx * dx + dy * dy)


def _power_columns(sc, history: dict, level: str, columns: dict) -> np.ndarray | None:
    """thrust x airspeed (n, G, K) of G runs without fault events, or None (no propulsion)."""
    if "power" not in columns:
        thrust = _delivered_thrust(sc, history, level, None)
        if thrust is None or "airspeed_mps" not in history:
            columns["power"] = None
        else:
            if "airspeed_mps" not in columns:
                columns["airspeed_mps"] = ticks_last(np.asarray(history["airspeed_mps"], dtype=float))
            columns["power"] = ticks_last(thrust) * columns["airspeed_mps"]
    return columns["power"]


def _flying_many(sc, history: dict, level: str, columns: dict) -> dict[str, np.ndarray] | None:
    """:func:`_flying_columns` of G runs' ticks taken as one run's (G*K), from ``columns``; None
    where :func:`_block_arrays` would not take that path (a UAV not flying, a speed of 0)."""
    n, n_obs = sc.n_uav, len(sc.obstacles)
    if not (2 <= n and n * n <= _COLUMNS and MAX_NEIGHBOURS is None):
        return None
    p, v, dist = columns["p"], columns["v"], columns["distance"]
    ticks = p.shape[-2] * p.shape[-1]
    # every value finite: their sums are (a sum that overflows only sends the runs the general way)
    if not (np.isfinite(np.sum(p)) and np.isfinite(np.sum(v)) and np.isfinite(np.sum(dist[:, :n]))):
        return None
    if sc.readings.avoidance_distance == "horizontal":  # the collision regions are cylinders
        uav_d = horizontal_columns(p, p)
        obs_d = columns.get("horizontal")
        if obs_d is None and n_obs:
            obs_d = columns["horizontal"] = horizontal_columns(p, sc.obstacle_centers())
    else:
        uav_d, obs_d = dist, dist[:, n:]
    d = [uav_d[i, j].reshape(ticks) if i != j else None for i in range(n) for j in range(n)]
    obs = [obs_d[i, k].reshape(ticks) for i in range(n) for k in range(n_obs)]
    if "accel_cmd" not in columns:
        columns["accel_cmd"] = ticks_last(np.asarray(history["accel_cmd"], dtype=float))
    power = _power_columns(sc, history, level, columns)
    return _flying_columns(sc, v.reshape(n, 3, ticks), d, obs, columns["accel_cmd"].reshape(n, 3, ticks),
                           None if power is None else power.reshape(n, ticks))


def summarize_many(scenario, history: dict, level: str, arrays: dict, columns: dict | None = None) -> list[dict]:
    """:func:`summarize` of G runs of one scenario shape and one length K >= 1 at once
    (``history`` and ``arrays`` (G,K,...), :func:`history_arrays_many`), one dict per run,
    equal to the bit to each run's own: the minima and maxima are exact in any order, and
    the means and integrals over time reduce each run's contiguous row (numpy's pairwise
    summation of a row is that of the run's own array). ``columns``: as
    :func:`history_arrays_many` takes it (the commands' and the power's columns reused)."""
    sc = scenario
    t = np.asarray(history["t"], dtype=float)
    g_runs, k_ticks = t.shape
    ids = [str(u.id) for u in sc.uavs]
    cluster = cluster_range_m(sc.offsets())
    outs: list[dict] = [{"cluster_range_m": cluster} for _ in range(g_runs)]
    whys: list[dict] = [{} for _ in range(g_runs)]
    nans: dict = {}  # series -> (whether any value is NaN, per run whether all are)

    def stat(key, name, reduce, reason):
        a = arrays.get(name)
        if a is None or k_ticks == 0:
            values, empty = [None] * g_runs, [True] * g_runs
        else:
            if name not in nans:  # a row's sum is NaN where the row holds a NaN (or inf - inf)
                sums = np.sum(a, axis=1)
                if np.isnan(sums).any():
                    nan = np.isnan(a)
                    nans[name] = (bool(nan.any()), nan.all(axis=1).tolist(), sums)
                else:
                    nans[name] = (False, [False] * g_runs, sums)
            has_nan, empty, sums = nans[name]
            if reduce == "last":
                values = a[:, -1].tolist()
            elif reduce in ("min", "max"):  # np.nanmin's and np.nanmax's own reductions (without their warning)
                values = (np.fmin if reduce == "min" else np.fmax).reduce(a, axis=1).tolist()
            elif not has_nan:  # np.nanmean of rows without NaN: the row's sum over its count
                values = (sums / k_ticks).tolist()
            else:
                with warnings.catch_warnings():  # a row all NaN is None (the run's own never reduces it)
                    warnings.simplefilter("ignore", RuntimeWarning)
                    values = np.nanmean(a, axis=1).tolist()
        for out, why, x, none in zip(outs, whys, values, empty):
            value = None if none else _value(x)
            out[key] = value
            if value is None:
                why[key] = reason

    for key, name, reduce, reason in SERIES_STATS:
        stat(key, name, reduce, reason)
    speed = np.asarray(history["V"], dtype=float).reshape(g_runs, -1)
    none = (np.isnan(speed).all(axis=1) if speed.shape[1] else np.ones(g_runs, dtype=bool)).tolist()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanmin(speed, axis=1).tolist(), np.nanmax(speed, axis=1).tolist()
    for out, x, y, skip in zip(outs, lo, hi, none):
        out["speed_min_mps"] = None if skip else _value(x)
        out["speed_max_mps"] = None if skip else _value(y)

    dt = np.diff(t, axis=1)  # (G,K-1)
    if k_ticks < 2:
        effort = np.zeros((g_runs, len(ids)))
    elif columns is not None:  # each UAV's |command|^2 summed in order (np.sum's over 3), (n,G,K)
        accel = columns.get("accel_cmd")
        if accel is None:
            accel = columns["accel_cmd"] = ticks_last(np.asarray(history["accel_cmd"], dtype=float))
        squared = accel * accel
        rate = np.nan_to_num((squared[:, 0] + squared[:, 1]) + squared[:, 2])
        effort = np.sum(rate[..., :-1] * dt, axis=-1).T
    else:  # the integrals of each UAV's row over time: (G,n,K-1), contiguous along time
        accel = np.asarray(history["accel_cmd"], dtype=float)
        rate = np.ascontiguousarray(np.moveaxis(np.nan_to_num(np.sum(accel ** 2, axis=-1)), 2, 1))
        effort = np.sum(rate[..., :-1] * dt[:, None], axis=-1)
    for out, per_uav in zip(outs, effort.tolist()):
        out["control_effort_m2ps3"] = float(sum(per_uav))
        out["control_effort_per_uav_m2ps3"] = dict(zip(ids, per_uav))
    if columns is not None and k_ticks:
        power = _power_columns(sc, history, level, columns)  # (n,G,K)
    else:
        thrust = _delivered_thrust(sc, history, level, None) if k_ticks else None
        power = (None if thrust is None or "airspeed_mps" not in history
                 else ticks_last(thrust * np.asarray(history["airspeed_mps"], dtype=float)))
    if power is None:
        reason = NO_PROPULSION if level == "double-integrator" else "no thrust or airspeed logged"
        for out, why in zip(outs, whys):
            out["propulsive_energy_j"] = None
            out["propulsive_energy_per_uav_j"] = None
            why["propulsive_energy_j"] = reason
    else:  # each UAV's row over time, contiguous: (n,G,K)
        power = np.nan_to_num(power)
        energy = (np.sum(0.5 * (power[..., 1:] + power[..., :-1]) * dt, axis=-1).T if k_ticks >= 2
                  else np.zeros((g_runs, len(ids))))
        for out, per_uav in zip(outs, energy.tolist()):
            out["propulsive_energy_j"] = float(sum(per_uav))
            out["propulsive_energy_per_uav_j"] = dict(zip(ids, per_uav))
    for out, why in zip(outs, whys):
        out["not_applicable"] = why
    return outs
