"""The swarm literature's metrics (sim/swarm_metrics.py, docs/metrics.md): each on a case
computed by hand, SwarmLab's four on random cases against an independent loop-by-loop reading
of its compute_swarm_performance.m, and the arrays in every run's record."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavform
from uavform.sim import swarm_metrics as sm
from uavform.sim.record import HISTORY_SCHEMA


def line_scenario(paper_a, n: int, spacing: float = 100.0, obstacles=None, faults=None):
    """paper_a's constants with ``n`` UAVs on a line of slots ``spacing`` apart along y."""
    uavs = [{"id": i + 1, "position_m": [0.0, spacing * i, 80.0], "speed_mps": 50.0, "gamma_deg": 0.0,
             "chi_deg": 0.0} for i in range(n)]
    changes = dict(uavs=uavs, graph={"edges": [[i + 1, i + 2] for i in range(n - 1)], "laplacian": None},
                   formation_offsets_m=[[0.0, spacing * i, 0.0] for i in range(n)],
                   obstacles=obstacles if obstacles is not None else [])
    if faults is not None:
        changes["faults"] = faults
    return paper_a.with_changes(**changes)


def history(sc, p, v, t=None, accel=None, extra=None):
    """A history of K ticks for positions ``p`` (K,n,3), velocities ``v`` (K,n,3)."""
    p, v = np.asarray(p, float), np.asarray(v, float)
    k, n = p.shape[:2]
    centers = np.concatenate([p, np.broadcast_to(sc.obstacle_centers(), (k, len(sc.obstacles), 3))], axis=1)
    dist = np.linalg.norm(p[:, :, None] - centers[:, None], axis=-1)
    h = {"t": np.arange(k) * 0.5 if t is None else np.asarray(t, float), "p": p, "v": v,
         "V": np.linalg.norm(v, axis=-1), "distance": dist,
         "accel_cmd": np.zeros((k, n, 3)) if accel is None else np.asarray(accel, float),
         "thrust": np.zeros((k, n))}
    h.update(extra or {})
    return h


def test_two_uavs_order_and_correlation_are_the_cosine_of_the_angle_between_them(paper_a):
    sc = line_scenario(paper_a, 2)  # slots 100 m apart: cluster range 150 m
    angle = math.radians(40.0)
    v = [[[50.0, 0.0, 0.0], [60.0 * math.cos(angle), 60.0 * math.sin(angle), 0.0]]]
    a = sm.history_arrays(sc, history(sc, [[[0, 0, 80], [0, 100, 80]]], v), "double-integrator")
    assert sm.cluster_range_m(sc.offsets()) == pytest.approx(150.0)
    assert a["swarm_order"][0] == pytest.approx(math.cos(angle), rel=1e-12)
    assert a["swarm_velocity_correlation"][0] == pytest.approx(math.cos(angle), rel=1e-12)
    assert a["swarm_speed_mean_mps"][0] == pytest.approx(55.0)
    assert a["swarm_speed_std_mps"][0] == pytest.approx(5.0)
    assert a["swarm_min_distance_m"][0] == pytest.approx(100.0)
    assert a["swarm_union"][0] == 1.0 and a["swarm_disconnected_fraction"][0] == 0.0
    # two nodes and one edge: Laplacian eigenvalues 0 and 2, divided by N = 2
    assert a["swarm_connectivity"][0] == pytest.approx(1.0)
    # out of range: SwarmLab counts a UAV without neighbours as ordered; the pair correlation does not
    far = sm.history_arrays(sc, history(sc, [[[0, 0, 80], [0, 400, 80]]], v), "double-integrator")
    assert far["swarm_order"][0] == 1.0
    assert far["swarm_velocity_correlation"][0] == pytest.approx(math.cos(angle))
    assert far["swarm_union"][0] == 0.0 and far["swarm_connectivity"][0] == pytest.approx(0.0, abs=1e-12)
    assert far["swarm_disconnected_fraction"][0] == 1.0


def test_safety_collision_ratio_union_connectivity_and_obstacles_by_hand(paper_a):
    obstacle = [{"center_m": [0.0, 1000.0, 80.0], "radius_m": 15.0}]
    sc = line_scenario(paper_a, 3, obstacles=obstacle)  # r = 1.5 m: pairs collide below 3 m
    v = np.tile([50.0, 0.0, 0.0], (3, 3, 1))
    p = [
        [[0, 0, 80], [0, 2.0, 80], [0, 100, 80]],      # UAVs 1-2 2 m apart: 1 colliding pair of 3
        [[0, 0, 80], [0, 100, 80], [0, 200, 80]],      # a path 1-2-3 (1-3 is 200 m > 150 m)
        [[0, 0, 80], [0, 100, 80], [0, 1010, 80]],     # UAV 3 alone, inside the obstacle's 16.5 m
    ]
    a = sm.history_arrays(sc, history(sc, p, v), "double-integrator")
    np.testing.assert_allclose(a["swarm_safety"], [2 / 3, 1.0, 1.0])
    np.testing.assert_allclose(a["swarm_collision_ratio"], [1 / 3, 0.0, 0.0])
    # tick 0: 1-2 and 1-3? 1-3 is 100 m, 2-3 98 m: a triangle (eigenvalues 0, 3, 3) / 3
    # tick 1: the path P3 (eigenvalues 0, 1, 3) / 3; tick 2: two components
    np.testing.assert_allclose(a["swarm_connectivity"], [1.0, 1 / 3, 0.0], atol=1e-12)
    np.testing.assert_allclose(a["swarm_union"], [1.0, 1.0, 0.5])
    np.testing.assert_allclose(a["swarm_disconnected_fraction"], [0.0, 0.0, 1 / 3])
    np.testing.assert_allclose(a["swarm_obstacle_safety"], [1.0, 1.0, 2 / 3])
    # clearance: distance to the obstacle's centre less r + r_k = 16.5 m
    np.testing.assert_allclose(a["swarm_obstacle_clearance_m"], [900.0 - 16.5, 800.0 - 16.5, 10.0 - 16.5])
    np.testing.assert_allclose(a["swarm_min_distance_m"], [2.0, 100.0, 100.0])


def test_a_retired_uav_leaves_the_swarm(paper_a):
    sc = line_scenario(paper_a, 3)
    v = [[[50, 0, 0], [50, 0, 0], [0, 0, -50]]]
    h = history(sc, [[[0, 0, 80], [0, 100, 80], [0, 200, 10]]], v)
    h["distance"][0, 2, :] = np.inf  # how the loop marks a retired UAV
    h["distance"][0, :, 2] = np.inf
    a = sm.history_arrays(sc, h, "double-integrator")
    assert a["swarm_velocity_correlation"][0] == 1.0 and a["swarm_speed_mean_mps"][0] == 50.0
    assert a["swarm_union"][0] == 1.0 and a["swarm_connectivity"][0] == pytest.approx(1.0)


def test_effort_and_energy_are_the_integrals_by_hand(paper_a):
    # the command held over each tick: 2 UAVs x |a|^2 = 4 m^2/s^4 x 1.0 s (ticks 0, 0.5, 1.0)
    sc = line_scenario(paper_a, 2)
    k = 3
    p = np.tile([[0, 0, 80], [0, 100, 80]], (k, 1, 1)).astype(float)
    v = np.tile([50.0, 0.0, 0.0], (k, 2, 1))
    accel = np.tile([0.0, 2.0, 0.0], (k, 2, 1))
    extra = {"thrust": np.full((k, 2), 50.0), "airspeed_mps": np.full((k, 2), 40.0)}
    h = history(sc, p, v, accel=accel, extra=extra)
    s = sm.summarize(sc, h, "point-mass")
    assert s["control_effort_m2ps3"] == pytest.approx(8.0)
    assert s["control_effort_per_uav_m2ps3"] == {"1": pytest.approx(4.0), "2": pytest.approx(4.0)}
    # 50 N x 40 m/s x 1 s per UAV
    assert s["propulsive_energy_j"] == pytest.approx(4000.0)
    assert s["not_applicable"] == {"obstacle_safety_min": "the scenario has no obstacles",
                                   "obstacle_clearance_min_m": "the scenario has no obstacles"}
    di = sm.summarize(sc, h, "double-integrator")
    assert di["propulsive_energy_j"] is None and "no thrust" in di["not_applicable"]["propulsive_energy_j"]
    assert di["control_effort_m2ps3"] == pytest.approx(8.0)
    # the 6-DOF: the achieved thrust, not the command
    six = sm.summarize(sc, {**h, "thrust_achieved": np.full((k, 2), 30.0)}, "jsbsim")
    assert six["propulsive_energy_j"] == pytest.approx(2 * 30.0 * 40.0)


def test_a_point_mass_motor_failure_scales_the_thrust_from_its_tick(paper_a):
    faults = {"events": [{"at_s": 0.5, "uav": 2, "kind": "motor_failure", "thrust_fraction": 0.4}]}
    sc = line_scenario(paper_a, 2, faults=faults)
    k = 3
    extra = {"thrust": np.full((k, 2), 50.0), "airspeed_mps": np.full((k, 2), 40.0)}
    h = history(sc, np.tile([[0, 0, 80], [0, 100, 80]], (k, 1, 1)), np.tile([50.0, 0, 0], (k, 2, 1)), extra=extra)
    events = [{"event": 0, "kind": "motor_failure", "uav": 2, "applied_at_s": 0.5, "representable": True}]
    s = sm.summarize(sc, h, "point-mass", events)
    # UAV 2: 2000 W at 0 s, 800 W from 0.5 s: trapezoids 0.5 x (2000 + 800) / 2 + 0.5 x 800
    assert s["propulsive_energy_per_uav_j"]["2"] == pytest.approx(700.0 + 400.0)
    assert s["propulsive_energy_per_uav_j"]["1"] == pytest.approx(2000.0)


def swarmlab_reading(pos, vel, r_coll, r, max_neig):
    """SwarmLab's compute_swarm_performance.m as read (safety, order, union, algebraic
    connectivity), one tick and one agent at a time: an independent re-implementation."""
    n = len(pos)
    d = [[math.dist(pos[i], pos[j]) for j in range(n)] for i in range(n)]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    safety = 1.0 - sum(d[i][j] < 2 * r_coll for i, j in pairs) / len(pairs)
    # neighbours of agent j: within r, then only the max_neig nearest
    neigh = []
    for j in range(n):
        cand = sorted((d[i][j], i) for i in range(n) if i != j and d[i][j] <= r)
        neigh.append({i for _, i in cand[:max_neig]})
    order = 0.0
    for j in range(n):
        if not neigh[j]:
            order += 1.0
            continue
        total = 0.0
        for i in neigh[j]:
            dot = sum(a * b for a, b in zip(vel[j], vel[i]))
            total += dot / (math.hypot(*vel[j]) * math.hypot(*vel[i]))
        order += total / len(neigh[j])
    order /= n
    adj = [[(i in neigh[j]) or (j in neigh[i]) for j in range(n)] for i in range(n)]
    seen, comps = set(), 0
    for s in range(n):
        if s in seen:
            continue
        comps += 1
        stack = [s]
        seen.add(s)
        while stack:
            a = stack.pop()
            for b in range(n):
                if adj[a][b] and b not in seen:
                    seen.add(b)
                    stack.append(b)
    union = (n - comps) / (n - 1)
    lap = np.array([[(sum(adj[i]) if i == j else -float(adj[i][j])) for j in range(n)] for i in range(n)])
    alg_conn = sorted(np.linalg.eigvals(lap).real)[1] / n
    return safety, order, union, alg_conn


def test_swarmlab_metrics_match_an_independent_reading_of_its_source():
    rng = np.random.default_rng(11)
    n, k = 9, 25
    pos = rng.uniform(0.0, 60.0, (k, n, 3))
    pos[3, 1] = pos[3, 0] + [0.5, 0.0, 0.0]  # a colliding pair
    vel = rng.normal(0.0, 1.0, (k, n, 3)) + [1.0, 0.0, 0.0]
    r_coll, r, max_neig = 1.0, 25.0, 3
    dist = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
    got = sm.swarmlab_series(dist, vel, np.ones((k, n), dtype=bool), r, np.full(n, 2 * r_coll), max_neig)
    for tick in range(k):
        want = swarmlab_reading(pos[tick].tolist(), vel[tick].tolist(), r_coll, r, max_neig)
        have = [got[name][tick] for name in ("swarm_safety", "swarm_order", "swarm_union", "swarm_connectivity")]
        np.testing.assert_allclose(have, want, rtol=1e-9, atol=1e-12, err_msg=f"tick {tick}")
    assert got["swarm_safety"][3] < 1.0 and len(set(np.round(got["swarm_union"], 6))) > 1  # cases exercised


def test_the_arrays_are_in_every_run_record_with_units(paper_a, tmp_path):
    sc = paper_a.with_changes(timing={"duration_s": 5.0})
    run = uavform.simulate(sc, "point-mass")
    fresh = sm.history_arrays(sc, {k: v for k, v in run.history.items() if k not in sm.ARRAYS}, "point-mass")
    assert set(fresh) == set(sm.ARRAYS)
    for name, values in fresh.items():
        np.testing.assert_array_equal(run.history[name], values, err_msg=name)
        assert values.shape == run.history["t"].shape and HISTORY_SCHEMA[name].units == sm.ARRAYS[name][0]
    swarm = run.metrics["swarm"]
    assert swarm["order_mean"] == pytest.approx(float(np.mean(fresh["swarm_order"])))
    assert swarm["propulsive_energy_j"] > 0 and swarm["not_applicable"] == {}
    back = uavform.load_run(run.save(tmp_path / "run", plots=False))
    np.testing.assert_array_equal(back.history["swarm_union"], run.history["swarm_union"])
    flat = uavform.sim.record.flatten_metrics(run.metrics)
    assert flat["swarm.order_mean"] == swarm["order_mean"] and "swarm.control_effort_per_uav_m2ps3[2]" in flat
    pytest.importorskip("xarray")
    ds = run.to_xarray()
    assert ds["swarm_order"].dims == ("time",) and ds["swarm_propulsive_power_w"].attrs["units"] == "W"
    df = run.to_dataframe()
    assert (df["swarm_order"].xs(2, level="uav").values == run.history["swarm_order"]).all()
    di = uavform.simulate(sc, "double-integrator")
    assert "swarm_propulsive_power_w" not in di.history
    assert di.metrics["swarm"]["propulsive_energy_j"] is None


def test_the_graph_quantities_computed_once_per_distinct_graph_are_those_of_every_tick():
    """swarmlab_series computes the components and the algebraic connectivity once per
    distinct (neighbour graph, flying UAVs): the same floats as computing them tick by tick."""
    rng = np.random.default_rng(4)
    k, n = 400, 5
    pos = rng.uniform(0.0, 80.0, (k, n, 3))
    vel = rng.normal(0.0, 1.0, (k, n, 3)) + [1.0, 0.0, 0.0]
    active = rng.random((k, n)) > 0.15
    dist = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
    r = 40.0
    got = sm.swarmlab_series(dist, vel, active, r, np.full(n, 3.0))
    m = sm.neighbourhood(dist, active, r)
    sym = m | np.swapaxes(m, 1, 2)
    n_act = active.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        want = sm.algebraic_connectivity(sym, active) / np.where(n_act > 0, n_act, np.nan)
        union = np.where(n_act >= 2, (n_act - sm.component_count(sym, active)) / np.maximum(n_act - 1, 1), np.nan)
    assert np.array_equal(got["swarm_connectivity"], want, equal_nan=True)
    assert np.array_equal(got["swarm_union"], union, equal_nan=True)
    assert len(np.unique(np.round(want[np.isfinite(want)], 9))) > 3  # graphs of several shapes
