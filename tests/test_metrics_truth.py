"""Metrics say only what the run measured: final values carry their time, an obstacle a
truncated run never approached has no clearance, and collisions are recorded with their
entry, deepest penetration and exit (``faults.on_collision``), checked against the geometry
of the logged trajectory."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import SCENARIOS
from uavform import load_scenario, simulate
from uavform.reporting.comparison.data import comparison_csv
from uavform.reporting.comparison.text import clearance_text, collisions_text, key_rows as _key_rows
from uavform.sim.collisions import CollisionTracker

PAPER_B = load_scenario(SCENARIOS / "paper_b.yaml")


def _paper_b(rate_hz: float, on_collision: str):
    """paper_b's first 29 s (its point mass meets obstacle 1 at 27.6 s) at one guidance rate."""
    return PAPER_B.with_changes(timing={"duration_s": 29.0, "guidance_rate_hz": rate_hz,
                                        "integration_step_s": min(0.05, 1.0 / rate_hz)},
                                faults={"on_collision": on_collision})


@pytest.fixture(scope="module")
def flown():
    """Point-mass runs of paper_b, (rate, mode) -> (result, metrics)."""
    runs = {}
    for rate in (10.0, 20.0, 40.0):
        for mode in ("stop", "continue"):
            run = simulate(_paper_b(rate, mode), "point-mass")  # the public API: a Run with its metrics
            runs[rate, mode] = (run, run.metrics)
    return runs


def _segment_distances(hist, uav: int, center, k: int, samples: int = 20001):
    """|p_uav - center| on the straight segment between logged ticks k and k + 1."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    p = hist["p"][k, uav] + s * (hist["p"][k + 1, uav] - hist["p"][k, uav])
    return hist["t"][k] + s[:, 0] * (hist["t"][k + 1] - hist["t"][k]), np.linalg.norm(p - center, axis=1)


def test_a_truncated_run_reports_no_clearance_for_an_obstacle_it_never_approached(flown):
    result, m = flown[20.0, "stop"]
    hist = result.history
    assert m["status"] == "collision" and m["ended_early"] and m["final_time_s"] == hist["t"][-1] < 28.0
    first, second = m["obstacle_distances_m"]
    assert first["reached"] and first["clearance_m"] is not None
    # obstacle 2 (R + r_k = 110 m) was thousands of metres ahead of every UAV when the run ended
    assert np.all(hist["distance"][:, :, 4 + 1] > 100.0 + 10.0)
    assert second["reached"] is False and second["clearance_m"] is None and second["min_distance_m"] is None
    assert f"run ended at {hist['t'][-1]:.2f} s" in second["not_measured"] and "110 m" in second["not_measured"]
    assert m["min_obstacle_distance_m"] == first["min_distance_m"]
    assert clearance_text(m, 2) == second["not_measured"]


def test_a_full_run_keeps_the_distance_to_an_obstacle_never_approached_and_flags_it():
    sc = load_scenario(SCENARIOS / "paper_a.yaml").with_changes(timing={"duration_s": 5.0})
    m = simulate(sc, "double-integrator").metrics
    (behind,) = m["obstacle_distances_m"]  # 1 km behind the start, flown away from
    assert not m["ended_early"] and m["final_time_s"] == 5.0
    assert behind["reached"] is False and behind["time_s"] == 0.0
    start = np.linalg.norm(sc.initial_positions() - sc.obstacle_centers()[0], axis=1).min()
    assert behind["min_distance_m"] == pytest.approx(start, rel=1e-12)
    assert clearance_text(m, 1).endswith("never within its detection range")


def test_final_values_of_a_truncated_run_say_when_they_were_taken(flown):
    result, m = flown[20.0, "stop"]
    rows = {r[0]: r[1] for r in _key_rows(result.scenario, {"point-mass": (result.history, m)})}
    at = f" at t = {m['final_time_s']:.2f} s"
    assert rows["formation error final [m]"] == f"{m['formation_error_final_m']:.2f}{at}"
    assert rows["final altitude UAV 3 [m]"].endswith(at) and rows["tracking error final [m]"].endswith(at)
    csv = comparison_csv({"point-mass": (result.history, m)})
    assert f"final_time_s,{m['final_time_s']!r}" in csv and "ended_early,true" in csv


def test_stop_records_the_entry_and_only_the_penetration_reached_by_the_stop(flown):
    result, m = flown[20.0, "stop"]
    hist = result.history
    (c,) = m["collisions"]
    assert (c["uav"], c["object"], c["exit_time_s"], c["penetration_complete"]) == (3, "obstacle 1", None, False)
    # independently: the first point of the last logged segment inside r + r_k
    center, radius = np.array(PAPER_B.obstacles[0].center_m), 1.5 + 15.0
    times, d = _segment_distances(hist, 2, center, len(hist["t"]) - 2)
    assert c["entry_time_s"] == pytest.approx(times[np.argmax(d <= radius)], abs=1e-4)
    assert c["penetration_m"] == pytest.approx(radius - d.min(), abs=1e-6)
    assert m["obstacle_distances_m"][0]["inside_at_end"] is True
    assert "not the deepest" in collisions_text(m)


def test_continue_flies_on_and_records_the_whole_collision(flown):
    stop, _ = flown[20.0, "stop"]
    result, m = flown[20.0, "continue"]
    hist = result.history
    # identical to the stopped run up to the collision (the law differs only inside a region)
    k = len(stop.history["t"]) - 1
    for key in stop.history:
        np.testing.assert_array_equal(hist[key][:k], stop.history[key][:k], err_msg=key)
    assert m["end_time_s"] > 28.0 and m["on_collision"] == "continue"
    (c,) = m["collisions"]
    assert c["penetration_complete"] and c["entry_time_s"] < c["deepest_time_s"] < c["exit_time_s"]
    # the deepest point, independently, on the logged segments around it
    center, radius = np.array(PAPER_B.obstacles[0].center_m), 1.5 + 15.0
    inside = np.flatnonzero((hist["t"] >= c["entry_time_s"] - 0.05) & (hist["t"] <= c["exit_time_s"]))
    d_min = min(_segment_distances(hist, 2, center, tick)[1].min() for tick in inside)
    assert c["penetration_m"] == pytest.approx(radius - d_min, abs=1e-6)
    first = m["obstacle_distances_m"][0]  # the closest approach is the deepest point, not a tick
    assert first["min_distance_m"] == pytest.approx(d_min, abs=1e-6) and first["time_s"] == c["deepest_time_s"]
    assert first["min_distance_m"] <= hist["distance"][:, 2, 4].min()
    assert "deepest, out at" in collisions_text(m)


def test_the_entry_time_and_the_deepest_penetration_converge_with_the_guidance_rate(flown):
    """At the stop the penetration is wherever the tick ended: 1.86 / 0.96 / 0.39 m at
    10 / 20 / 40 Hz. The entry time agrees to 0.01 s, and the deepest penetration flown
    through under `continue` changes less and less as the rate doubles."""
    stop = [flown[r, "stop"][1]["collisions"][0] for r in (10.0, 20.0, 40.0)]
    cont = [flown[r, "continue"][1]["collisions"][0] for r in (10.0, 20.0, 40.0)]
    at_stop = [c["penetration_m"] for c in stop]
    deepest = [c["penetration_m"] for c in cont]
    assert at_stop[0] > 1.5 and at_stop[2] < 0.5  # halves with the rate: a property of the stop
    assert abs(deepest[1] - deepest[0]) > abs(deepest[2] - deepest[1])
    assert max(deepest) - min(deepest) < (max(at_stop) - min(at_stop)) / 2
    assert all(d > s for d, s in zip(deepest, at_stop))
    entries = [c["entry_time_s"] for c in stop + cont]
    assert max(entries) - min(entries) < 0.01


def _straight_pass(dt: float, t_end: float = 4.0):
    """A UAV at 10 m/s along x passing an obstacle (r + r_k = 5 m) 3 m off its path: it is
    inside from x = -4 to x = 4 m (t = 1.6 to 2.4 s), deepest (2 m) at t = 2 s."""
    law = SimpleNamespace(collision_radius=np.array([2.0, 5.0]), readings=SimpleNamespace(avoidance_distance="3d"),
                          object_centers=lambda p: np.concatenate([p, [[0.0, 3.0, 80.0]]]))
    tracker = CollisionTracker(law, [7], ["UAV 7", "obstacle 1"], "continue")
    position = lambda t: np.array([[-20.0 + 10.0 * t, 0.0, 80.0]])  # noqa: E731
    near = np.array([[False, True]])
    for t in np.arange(0.0, t_end, dt):
        assert tracker.update(position(t), position(t + dt), near, t, dt) is None
    return tracker.episodes


@pytest.mark.parametrize("dt", [0.3, 0.05, 5.0], ids=["entry and exit mid-tick", "fine ticks", "through in one tick"])
def test_a_straight_pass_through_a_collision_region_is_timed_exactly(dt):
    (c,) = _straight_pass(dt, t_end=5.0)
    assert (c.uav, c.obj) == (0, 1)
    assert c.entry_time_s == pytest.approx(1.6, abs=1e-9) and c.exit_time_s == pytest.approx(2.4, abs=1e-9)
    assert c.penetration_m == pytest.approx(2.0, abs=1e-9) and c.deepest_time_s == pytest.approx(2.0, abs=1e-9)


def test_stop_ends_the_run_at_the_first_entry_with_the_fault():
    law = SimpleNamespace(collision_radius=np.array([2.0, 5.0]), readings=SimpleNamespace(avoidance_distance="3d"),
                          object_centers=lambda p: np.concatenate([p, [[0.0, 3.0, 80.0]]]))
    tracker = CollisionTracker(law, [7], ["UAV 7", "obstacle 1"], "stop")
    fault = tracker.update(np.array([[-6.0, 0.0, 80.0]]), np.array([[-1.0, 0.0, 80.0]]), np.array([[False, True]]),
                           1.4, 0.5)
    assert fault.status == "collision" and fault.uav == 0 and "UAV 7 entered the collision region of obstacle 1" in fault.reason
    (c,) = tracker.episodes
    # the segment ends at x = -1 m, 3.16 m from the centre: as deep as it got before the stop
    assert c.entry_time_s == pytest.approx(1.6) and c.exit_time_s is None
    assert c.penetration_m == pytest.approx(5.0 - np.sqrt(10.0))


def test_a_batch_row_summarises_the_collisions_and_keeps_the_final_time(flown):
    from uavform.sim.record import flatten_metrics
    _, m = flown[20.0, "continue"]
    (c,) = m["collisions"]
    row = flatten_metrics(m)
    assert not any(k.startswith("collisions[") for k in row)  # a list of episodes is no table cell
    assert (row["collisions.count"], row["collisions.first_entry_time_s"], row["collisions.max_penetration_m"]) == (
        1, c["entry_time_s"], c["penetration_m"])
    _, stopped = flown[20.0, "stop"]
    row = flatten_metrics(stopped)
    assert row["final_time_s"] == stopped["final_time_s"] and row["ended_early"] is True
    assert row["obstacle_distances_m[2].clearance_m"] is None  # obstacle 2, never approached
