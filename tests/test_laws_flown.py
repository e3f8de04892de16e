"""The shipped laws: limit_aware's filter geometry and its flights (scenario B at every level
within the limits; A no slower than the paper's law; the grid and the vee), the consensus +
potential-field baseline against its own formula and the paper's gains, and a law written
outside the package flown by import path."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from conftest import SCENARIOS, paper_dict
from uavform import load_scenario, simulate
from uavform.config.scenario import scenario_from_dict
from uavform.laws import ConsensusAPF, LawInput, LimitAware, WangXin2013, escape_bound
from uavform.levels import LEVELS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _lone_uav(obstacle_y: float, speed: float = 58.0, law: dict | None = None, duration: float = 6.0):
    """One UAV along +x at 80 m toward an obstacle 200 m ahead, ``obstacle_y`` off its path."""
    data = paper_dict()
    data["uavs"] = [{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": speed}]
    data["graph"] = {"edges": []}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0]]
    data["reference"] = {"start_m": [0.0, 0.0, 80.0], "velocity_mps": [speed, 0.0, 0.0], "access": [1]}
    data["obstacles"] = [{"center_m": [200.0, obstacle_y, 80.0], "radius_m": 15.0}]
    data["gust"]["enabled"] = False
    data["timing"]["duration_s"] = duration
    data["law"] = law or {"name": "limit_aware"}
    return scenario_from_dict(data)


@pytest.mark.parametrize("lateral,side", [(0.0, 1.0), (6.0, -1.0), (-6.0, 1.0), (40.0, -1.0)])
def test_the_filter_asks_for_the_circle_that_passes_at_the_wanted_distance(lateral, side):
    """With no lag, the constraint's b is the curvature V^2 / rho of the circle through the UAV,
    tangent to its velocity, turning to ``side`` (away from the object; +y when it is dead
    ahead and the UAV has no wish of its own), whose distance from the object's centre is the
    wanted one: rho + D on the far side (b > 0), or rho - D (b < 0: the UAV may even turn
    toward it so much)."""
    sc = _lone_uav(0.0, law={"name": "limit_aware", "params": {"roll_in_s": 0.0}})
    law = LimitAware(sc, LimitAware.Params(roll_in_s=0.0))
    p = np.array([[110.0, -lateral, 80.0]])  # the obstacle 90 m ahead, ``lateral`` to the +y side
    v = np.array([[58.0, 0.0, 0.0]])
    inp = replace(LawInput.exact(sc, p, v), dt=0.0)
    rows = law.constraints(inp, np.zeros((1, 3)))[0]
    assert len(rows) == 1
    w, need, k = rows[0]
    np.testing.assert_allclose(w, [0.0, side, 0.0])
    wanted = 1.5 + 15.0 + law.params.clearance_m
    rho = 58.0**2 / need
    centre = p[0, :2] + np.array([0.0, side * rho])
    distance = np.linalg.norm(np.array([200.0, 0.0]) - centre)
    assert distance == pytest.approx(abs(rho) + wanted if need > 0 else -rho - wanted, rel=1e-9)


def _clearance(sc, hist):
    """Min over the run of every object's clearance (distance - collision distance)."""
    n = sc.n_uav
    d = hist["distance"].copy()
    d[:, np.arange(n), np.arange(n)] = np.inf
    collision = np.concatenate([np.full(n, 2 * sc.radii.uav_m), sc.radii.uav_m + sc.obstacle_radii()])
    return (d - collision).min(axis=(0, 1))


def test_limit_aware_passes_at_its_clearance_where_the_bound_allows_it():
    sc = _lone_uav(10.0, law={"name": "limit_aware", "params": {"clearance_m": 12.0}})
    result = simulate(sc, "point-mass")
    achieved = _clearance(sc, result.history)[1]
    bound = escape_bound(58.0, 10.0, 115.0, roll_in_s=0.0).clearance(16.5)
    assert result.status == "ok" and bound > 12.0
    assert 11.0 <= achieved <= 13.0  # the aim, a lag compensation's worth either side


@pytest.mark.parametrize("level", LEVELS)
def test_limit_aware_flies_scenario_b_at_every_level_within_the_limits(level):
    sc = load_scenario(SCENARIOS / "paper_b.yaml").with_changes(law={"name": "limit_aware"})
    result = simulate(sc, level)
    hist, metrics = result.history, result.metrics
    assert result.status == "ok" and not metrics["collisions"]
    assert _clearance(sc, hist).min() >= 5.0  # obstacles and UAVs alike
    airspeed = hist.get("airspeed_mps", hist["V"])  # the double integrator has no wind
    assert np.nanmin(airspeed) >= 30.0
    assert metrics["formation_settle_time_s"] is not None  # settled again before the end
    assert not hist["saturated"].any()  # its commands stay inside n, bank and thrust limits
    assert hist["law_active"][:, 2, 4].any()  # UAV 3 reacted to obstacle 1


@pytest.mark.slow
@pytest.mark.parametrize("level", LEVELS)
def test_limit_aware_settles_scenario_a_no_later_than_the_papers_law(level):
    sc = load_scenario(SCENARIOS / "paper_a.yaml")
    paper = simulate(sc, level).metrics["formation_settle_time_s"]
    mine = simulate(sc.with_changes(law={"name": "limit_aware"}), level).metrics["formation_settle_time_s"]
    assert mine <= 1.1 * paper


@pytest.mark.slow
@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("name", ["grid16_obstacles", "vee6_obstacle"])
def test_limit_aware_clears_the_grid_and_the_vee(name, level):
    sc = load_scenario(SCENARIOS / f"{name}.yaml").with_changes(law={"name": "limit_aware"})
    result = simulate(sc, level)
    assert result.status == "ok" and _clearance(sc, result.history).min() >= 5.0


def test_the_apf_repulsion_is_the_gradient_of_khatibs_potential():
    sc = _lone_uav(0.0, law={"name": "consensus_apf"})
    law = ConsensusAPF(sc, ConsensusAPF.Params(k_p=0.0, k_v=0.0, k_rp=0.0, k_rv=0.0))
    eta, rho0 = law.params.eta, sc.radii.detection_m
    centre = np.array([200.0, 0.0, 80.0])

    def potential(p):
        rho = np.linalg.norm(p - centre) - 1.5 - 15.0
        return 0.5 * eta * (1 / rho - 1 / rho0) ** 2 if rho < rho0 else 0.0

    for p in (np.array([150.0, 10.0, 85.0]), np.array([120.0, -30.0, 70.0])):
        accel = law(LawInput.exact(sc, p[None], np.array([[58.0, 0.0, 0.0]]))).accel[0]
        h = 1e-5
        grad = np.array([(potential(p + h * e) - potential(p - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(accel, -grad, rtol=1e-6)
    far = law(LawInput.exact(sc, np.array([[60.0, 0.0, 80.0]]), np.array([[58.0, 0.0, 0.0]])))
    np.testing.assert_array_equal(far.accel, 0.0)  # beyond rho_0 (and out of sight): no push


def test_the_baselines_default_gains_are_the_papers(paper_a):
    """Away from every object, consensus + tracking of the baseline (its own code) is (43)."""
    rng = np.random.default_rng(3)
    paper, apf = WangXin2013(paper_a), ConsensusAPF(paper_a)
    for _ in range(5):
        p = rng.uniform(-3000, 3000, (4, 3))
        v = rng.uniform(-80, 80, (4, 3))
        inp = LawInput.exact(paper_a, p, v, rng.uniform(0, 50))
        np.testing.assert_allclose(apf(inp).accel, paper(inp).accel, rtol=1e-12, atol=1e-12)


def test_a_law_from_outside_the_package_flies_at_every_level(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 30.0  # UAV 3 meets obstacle 1 at 26-28 s
    data["law"] = {"name": "my_law:SteerAway", "params": {"turn_mps2": 15.0}}
    sc = scenario_from_dict(data)
    for level in LEVELS:
        result = simulate(sc, level)
        metrics = result.metrics
        assert metrics["law"] == {"name": "my_law:SteerAway", "params": {"turn_mps2": 15.0}}
        assert result.status == "ok" and result.end_time_s == 30.0
        hist = result.history
        assert hist["in_detection"][:, 2, 4].any()  # UAV 3 saw obstacle 1 ...
        assert _clearance(sc, hist)[4] > 0.0  # ... and kept out of its collision region
        assert math.isnan(hist["accel_avoid"][-1, 0, 0])  # the law does not split its output
