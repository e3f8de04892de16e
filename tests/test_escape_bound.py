"""The escape bound against physics: the circular-arc turn at zero roll-in, the closed form
against the point-mass plant flying the manoeuvre, braking, no admissible manoeuvre doing
better, and the uav20 roll-in time measured on the 6-DOF airframe."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import paper_dict
from uavform.config.scenario import scenario_from_dict
from uavform.guidance.inverse_map import AirframeConstants, ControlLimits, drag
from uavform.guidance.wind import GustField
from uavform.laws import (UAV20_ROLL_IN_S, constant_speed_miss, escape_bound, level_turn_accel, turn_path,
                          turn_radius)
from uavform.laws.escape import fitted_roll_in
from uavform.plants import make_plant
from uavform.plants.base import Command

LIMITS = ControlLimits()  # the paper's: n <= 2, |phi| <= 80 deg, 0 <= T <= 125 N
G = 9.81


def test_level_turn_accel_is_the_load_factor_or_the_bank_limit():
    assert level_turn_accel(LIMITS) == pytest.approx(G * math.sqrt(3.0))  # n = 2 binds: 60 deg of bank
    steep = ControlLimits(n_g_max=5.0, bank_max_rad=math.radians(45.0))
    assert level_turn_accel(steep) == pytest.approx(G * 1.0)  # the bank binds: tan 45 deg
    assert turn_radius(60.0, LIMITS) == pytest.approx(60.0**2 / (G * math.sqrt(3.0)))


@pytest.mark.parametrize("speed,start", [(40.0, 60.0), (58.0, 115.0), (80.0, 200.0)])
def test_zero_roll_in_head_on_is_the_circular_arc(speed, start):
    """Dead ahead at X0: the circle of radius rho = V^2 / (g sqrt(n^2 - 1)) passes the object at
    sqrt(X0^2 + rho^2) - rho."""
    rho = speed**2 / (G * math.sqrt(2.0**2 - 1.0))
    expected = math.hypot(start, rho) - rho
    assert constant_speed_miss(speed, 0.0, start, level_turn_accel(LIMITS)) == pytest.approx(expected, rel=1e-12)
    held = escape_bound(speed, 0.0, start, LIMITS, roll_in_s=0.0, speed_floor_mps=speed)  # no braking
    assert held.miss_m == pytest.approx(expected, rel=1e-7)


def test_turn_path_is_a_clothoid_then_a_circle():
    v, a, tr = 57.0, level_turn_accel(LIMITS), 0.6
    t = np.linspace(0.0, 4.0, 4001)
    p = turn_path(v, a, tr, t)
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    np.testing.assert_allclose(step, v * 1e-3, rtol=1e-5)  # constant speed
    # curvature: |dheading/ds| grows linearly to a / V^2, then holds
    heading = np.unwrap(np.arctan2(np.diff(p[:, 1]), np.diff(p[:, 0])))
    curvature = -np.diff(heading) / (v * 1e-3)
    mid = t[1:-1]
    ramp, hold = mid < tr - 0.01, mid > tr + 0.01
    np.testing.assert_allclose(curvature[ramp], a / v**2 * mid[ramp] / tr, atol=2e-6)
    np.testing.assert_allclose(curvature[hold], a / v**2, rtol=1e-4)


def _fly_point_mass(speed, offset, start, roll_in, hold_speed=True, dt=0.002):
    """The paper's point mass (3)-(4) flying the escape turning toward -y from first sight:
    the bank and load factor of a level turn whose lateral acceleration ramps over
    ``roll_in``, thrust holding the speed (the drag of the turn) or at zero. Returns the miss
    distance (the distance when the object comes abeam)."""
    data = paper_dict()
    data["uavs"] = [{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": speed}]
    data["graph"] = {"edges": []}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0]]
    data["obstacles"] = []
    data["gust"]["enabled"] = False
    data["timing"].update(duration_s=10.0, guidance_rate_hz=1.0 / dt, integration_step_s=dt)
    sc = scenario_from_dict(data)
    plant = make_plant("point-mass", sc, GustField(sc.gust, 1, 0), 0)
    obj = np.array([math.sqrt(start**2 - offset**2), offset])
    a_max = level_turn_accel(LIMITS)
    af = AirframeConstants()
    t, last = 0.0, None
    for _ in range(20000):
        st = plant.state()
        rel = obj - st.p[0, :2]
        if rel @ st.v[0, :2] <= 0:  # abeam: interpolate the closest approach from the last tick
            return float(np.linalg.norm(rel)) if last is None else min(float(np.linalg.norm(rel)), last)
        last = float(np.linalg.norm(rel))
        mid = t + dt / 2  # the ramp's value over the tick
        a = a_max * (min(1.0, mid / roll_in) if roll_in > 0 else 1.0)
        n_g = math.sqrt(1.0 + (a / G) ** 2)
        v_now = float(np.linalg.norm(st.v[0]))
        thrust = float(drag(np.array([v_now]), np.array([n_g]), af)[0]) if hold_speed else 0.0
        plant.advance(Command(np.zeros((1, 3)), np.array([n_g]), np.array([-math.atan(a / G)]), np.array([thrust])),
                      t, dt)
        t += dt
    raise AssertionError("never abeam")


@pytest.mark.parametrize("offset,roll_in", [(0.0, 0.0), (10.0, 0.0), (3.0, 0.6), (25.0, 1.2)])
def test_closed_form_against_the_point_mass_plant(offset, roll_in):
    closed = constant_speed_miss(57.0, offset, 115.0, level_turn_accel(LIMITS), roll_in)
    flown = _fly_point_mass(57.0, offset, 115.0, roll_in)
    assert flown == pytest.approx(closed, abs=0.15)  # a 2 ms tick moves 0.11 m


def test_braking_helps_and_the_bound_is_what_the_plant_reaches():
    braked = escape_bound(57.0, 3.0, 115.0, LIMITS, roll_in_s=0.6)
    held = escape_bound(57.0, 3.0, 115.0, LIMITS, roll_in_s=0.6, speed_floor_mps=57.0)
    assert braked.miss_m > held.miss_m + 0.5 and braked.speed_at_abeam_mps < 57.0 - 3.0
    assert held.miss_m == pytest.approx(constant_speed_miss(57.0, 3.0, 115.0, level_turn_accel(LIMITS), 0.6), abs=1e-4)
    assert _fly_point_mass(57.0, 3.0, 115.0, 0.6, hold_speed=False) == pytest.approx(braked.miss_m, abs=0.2)


@pytest.mark.parametrize("roll_in,floor", [(0.0, 0.0), (0.65, 0.0), (0.65, 54.0)])
def test_the_integration_is_converged_at_its_step(monkeypatch, roll_in, floor):
    """Braking (to a speed floor) has no closed form: a quarter of the step moves nothing that
    a report shows (the miss to well under a millimetre, the abeam time to a microsecond)."""
    from uavform.laws import escape

    coarse = escape_bound(57.0, 3.0, 115.0, LIMITS, roll_in_s=roll_in, wind_along=2.0, speed_floor_mps=floor)
    monkeypatch.setattr(escape, "ESCAPE_STEP_S", escape.ESCAPE_STEP_S / 4)
    fine = escape_bound(57.0, 3.0, 115.0, LIMITS, roll_in_s=roll_in, wind_along=2.0, speed_floor_mps=floor)
    assert coarse.turn == fine.turn
    assert abs(coarse.miss_m - fine.miss_m) < 1e-5 and abs(coarse.time_to_abeam_s - fine.time_to_abeam_s) < 1e-6
    assert abs(coarse.speed_at_abeam_mps - fine.speed_at_abeam_mps) < 1e-5
    if floor:
        assert coarse.speed_at_abeam_mps == pytest.approx(floor, abs=1e-6)  # braked down to the floor, then held


def _random_manoeuvre_miss(rng, speed, offset, start, roll_in):
    """Miss distance of a random admissible manoeuvre: piecewise-constant lateral acceleration
    (either direction, at most the level-turn limit, changing no faster than the roll-in
    allows) and thrust within its limits, integrated with small Euler steps."""
    a_max, af, dt = level_turn_accel(LIMITS), AirframeConstants(), 1e-3
    pos, heading, v = np.zeros(2), 0.0, speed
    obj = np.array([math.sqrt(start**2 - offset**2), offset])
    a, target, thrust, last = 0.0, 0.0, 0.0, math.inf
    rate = a_max / roll_in if roll_in > 0 else math.inf
    for k in range(20000):
        if k % 200 == 0:
            target = rng.uniform(-1.0, 1.0) * a_max
            thrust = rng.uniform(0.0, 125.0)
        a += float(np.clip(target - a, -rate * dt, rate * dt))
        n_g = math.sqrt(1.0 + (a / G) ** 2)
        v += dt * (thrust - float(drag(np.array([v]), np.array([n_g]), af)[0])) / af.mass_kg
        heading += dt * a / v
        pos += dt * v * np.array([math.cos(heading), math.sin(heading)])
        rel = obj - pos
        if rel @ np.array([math.cos(heading), math.sin(heading)]) <= 0:
            return min(last, float(np.linalg.norm(rel)))
        last = float(np.linalg.norm(rel))
    return last


@pytest.mark.parametrize("roll_in", [0.0, 0.6])
def test_no_admissible_manoeuvre_beats_the_bound(roll_in):
    rng = np.random.default_rng(15)
    bound = escape_bound(57.0, 4.0, 115.0, LIMITS, roll_in_s=roll_in).miss_m
    misses = [_random_manoeuvre_miss(rng, 57.0, 4.0, 115.0, roll_in) for _ in range(12)]
    assert max(misses) <= bound + 0.05  # Euler at 1 ms: a few cm


def test_the_bound_grows_with_range_and_shrinks_with_speed_and_roll_in():
    miss = lambda **kw: escape_bound(**{"speed": 58.0, "offset_m": 2.0, "start_distance_m": 115.0,  # noqa: E731
                                        "limits": LIMITS, **kw}).miss_m
    assert miss(start_distance_m=80.0) < miss() < miss(start_distance_m=160.0)
    assert miss(speed=75.0) < miss() < miss(speed=40.0)
    assert miss(roll_in_s=1.0) < miss(roll_in_s=0.6) < miss(roll_in_s=0.0)
    assert escape_bound(58.0, 120.0, 115.0, LIMITS).turn == "none"  # never seen: the straight path's 120 m


def test_the_uav20_roll_in_time_matches_the_airframe():
    """A step to the 2 g, 60 deg level turn at 57 m/s on the 6-DOF airframe: the linear
    build-up of the lateral acceleration that reproduces its sideways path best is
    UAV20_ROLL_IN_S (the value the bound and limit_aware use for the 6-DOF level)."""
    sc = scenario_from_dict(paper_dict("paper_b"))
    assert abs(fitted_roll_in(sc, 57.0) - UAV20_ROLL_IN_S) < 0.03


def test_the_extremal_escape_flown_at_the_point_mass_reaches_the_bound():
    """Scenario B: UAV 3 flies the bound's manoeuvre from its first sight of obstacle 1 (an
    open-loop law, law_probes:ExtremalEscape). At the point mass, whose controls act at once,
    the clearance it keeps is the bound computed from that first sight."""
    from uavform.laws.escape import bound_for, first_sight
    from uavform.sim.loop import simulate

    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 32.0
    data["law"] = {"name": "law_probes:ExtremalEscape"}
    sc = scenario_from_dict(data)
    hist = simulate(sc, "point-mass").history
    kept = (hist["distance"][:, 2, 4] - 16.5).min()
    bound = bound_for(first_sight(hist, sc, 2, 0), sc, roll_in_s=0.0).clearance(16.5)
    assert kept == pytest.approx(bound, abs=0.1)  # a guidance tick is 2.9 m of flight
