"""The 6-DOF level: frames against known motions, wind sign, faults, a short formation run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavform.sim.metrics import compute_metrics, formation_errors
from uavform.config.scenario import load_scenario
from uavform.sim.loop import simulate


@pytest.fixture(scope="module")
def paper_a():
    return load_scenario("scenarios/paper_a.yaml")


def single_uav(base, speed=50.0, gamma_deg=0.0, chi_deg=0.0, altitude=80.0, duration=10.0, wind=False):
    """One UAV whose reference is its own initial straight line: the law then asks for
    nothing but straight, steady flight, so the airframe's motion is known in advance."""
    g, c = math.radians(gamma_deg), math.radians(chi_deg)
    v0 = [speed * math.cos(g) * math.cos(c), speed * math.cos(g) * math.sin(c), speed * math.sin(g)]
    return base.with_changes(
        uavs=[{"id": 1, "position_m": [0.0, 0.0, altitude], "speed_mps": speed,
               "gamma_deg": gamma_deg, "chi_deg": chi_deg}],
        graph={"edges": []}, formation_offsets_m=[[0.0, 0.0, 0.0]],
        reference={"start_m": [0.0, 0.0, altitude], "velocity_mps": v0, "access": [1]},
        obstacles=[], timing={"duration_s": duration}, gust={"enabled": wind})


@pytest.mark.parametrize("chi_deg, gamma_deg", [(0.0, 0.0), (90.0, 0.0), (0.0, 5.0), (225.0, -3.0)])
def test_frame_follows_known_straight_motion(paper_a, chi_deg, gamma_deg):
    speed, duration = 50.0, 10.0
    result = simulate(single_uav(paper_a, speed, gamma_deg, chi_deg, duration=duration), "jsbsim")
    assert result.status == "ok", result.status_reason
    h = result.history
    g, c = math.radians(gamma_deg), math.radians(chi_deg)
    expected_v = speed * np.array([math.cos(g) * math.cos(c), math.cos(g) * math.sin(c), math.sin(g)])
    np.testing.assert_allclose(h["v"][-1, 0], expected_v, atol=0.5)
    # positions from lat/lon/altitude agree with the integral of JSBSim's NED velocity ...
    flown = h["p"][-1, 0] - h["p"][0, 0]
    integral = np.trapezoid(h["v"][:, 0], h["t"], axis=0)
    np.testing.assert_allclose(flown, integral, atol=0.3)  # over 500 m
    # ... and point along the commanded straight line
    direction = expected_v / speed
    assert np.degrees(np.arccos(np.clip(flown @ direction / np.linalg.norm(flown), -1, 1))) < 0.2
    assert math.degrees(h["gamma"][-1, 0]) == pytest.approx(gamma_deg, abs=0.3)
    chi = math.degrees(h["chi"][-1, 0]) % 360.0
    assert min(abs(chi - chi_deg % 360), 360 - abs(chi - chi_deg % 360)) < 0.5


def test_tailwind_lowers_airspeed_by_the_gust(paper_a):
    """The gust blows toward +x: a UAV flying +x keeps its ground speed at first and loses
    airspeed by the wind speed (67), about 2.78 m/s at 80 m."""
    result = simulate(single_uav(paper_a, 50.0, duration=1.0, wind=True), "jsbsim")
    h = result.history
    drop = h["V"][1, 0] - h["airspeed_mps"][1, 0]
    expected = 0.215 * 4.0 * math.log10(80.0) + 0.285 * 4.0
    assert drop == pytest.approx(expected, abs=3 * 0.36 + 0.2)  # within the turbulence's 3 sigma
    assert h["V"][1, 0] == pytest.approx(50.0, abs=0.3)


def test_short_formation_run_converges_within_limits(paper_a):
    sc = paper_a.with_changes(timing={"duration_s": 30.0})
    result = simulate(sc, "jsbsim")
    assert result.status == "ok", result.status_reason
    h = result.history
    pos_err, _ = formation_errors(h, sc.offsets())
    assert pos_err[-1] < 0.7 * pos_err[0]
    lim = sc.limits
    assert np.all((h["n_g"] >= lim.n_g_min) & (h["n_g"] <= lim.n_g_max))
    assert np.all(np.abs(h["phi"]) <= math.radians(lim.bank_max_deg) + 1e-12)
    assert np.all((h["thrust"] >= lim.thrust_min_n) & (h["thrust"] <= lim.thrust_max_n))
    # the autopilots track what they are given: achieved n_g within 0.05 g on average
    assert np.mean(np.abs(h["n_g"] - h["n_g_achieved"])) < 0.05


def test_deterministic(paper_a):
    sc = paper_a.with_changes(timing={"duration_s": 5.0})
    a, b = simulate(sc, "jsbsim"), simulate(sc, "jsbsim")
    for key in a.history:
        np.testing.assert_array_equal(a.history[key], b.history[key], err_msg=key)


def test_forced_into_the_ground_ends_with_ground_contact(paper_a):
    sc = single_uav(paper_a, 50.0, gamma_deg=-5.0, altitude=20.0, duration=20.0)
    result = simulate(sc, "jsbsim")
    assert result.status == "ground_contact"
    expected = 20.0 / (50.0 * math.sin(math.radians(5.0)))  # 4.6 s down the straight path
    assert result.end_time_s == pytest.approx(expected, rel=0.1)
    t = result.history["t"]  # the history runs up to the fault, its last row at the fault
    assert t[-1] == pytest.approx(result.end_time_s)
    assert len(t) == pytest.approx(result.end_time_s * sc.timing.guidance_rate_hz + 1, abs=1.01)
    assert result.history["p"][-1, 0, 2] <= 0.0 < result.history["p"][-2, 0, 2]
    m = compute_metrics(result)
    assert m["status"] == "ground_contact" and "ground" in m["status_reason"]


def test_trim_failure_at_the_initial_state_is_a_run_status(paper_a):
    result = simulate(single_uav(paper_a, speed=12.0, duration=5.0), "jsbsim")  # below stall
    assert result.status == "trim_failure"
    assert "12" in result.status_reason
    assert compute_metrics(result)["status"] == "trim_failure"


def test_missing_aircraft_is_a_load_failure(paper_a, tmp_path, monkeypatch):
    import uavform.plants.jsbsim.airframe as airframe
    monkeypatch.setattr(airframe, "aircraft_root", lambda: tmp_path)
    result = simulate(single_uav(paper_a, duration=1.0), "jsbsim")
    assert result.status == "load_failure"
    assert str(tmp_path) in result.status_reason
