"""Inverse map (6), forward map (4), drag (66) and the saturation, against the paper's
formulas evaluated by hand and round trips over random flight states."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavform.guidance.inverse_map import (MIN_SPEED_FOR_ANGLES, AirframeConstants, ControlCommand, ControlLimits,
                                 drag, flight_angles, forward_map, inverse_map, saturate)

AF = AirframeConstants()  # Section V: m = 20 kg, S = 1.37 m^2, C_D0 = 0.02, k_d = 0.1, k_n = 1
LIM = ControlLimits()
G = 9.81


def _velocity(speed, chi, gamma):
    return np.stack([speed * np.cos(gamma) * np.cos(chi), speed * np.cos(gamma) * np.sin(chi),
                     speed * np.sin(gamma)], axis=-1)


@st.composite
def flight_states(draw):
    n = draw(st.integers(1, 5))
    speed = draw(arrays(float, n, elements=st.floats(15.0, 100.0)))
    chi = draw(arrays(float, n, elements=st.floats(-np.pi, np.pi)))
    gamma = draw(arrays(float, n, elements=st.floats(-1.05, 1.05)))  # |gamma| <= 60 deg
    accel = draw(arrays(float, (n, 3), elements=st.floats(-30.0, 30.0)))
    wind = draw(arrays(float, n, elements=st.floats(-10.0, 10.0)))  # airspeed stays >= 5 m/s
    return _velocity(speed, chi, gamma), accel, wind


# --- drag (66) ---------------------------------------------------------------------------
def test_drag_66_hand_computed():
    # V = 60, n = 1: q S = 0.5 * 1.225 * 3600 * 1.37 = 3020.85 N; C_D0 q S = 60.417 N;
    # 2 k_d k_n^2 n^2 m^2 g^2 / (rho V^2 S) = 0.2 * 400 * 96.2361 / 6041.7 = 1.27429 N
    assert drag(np.array(60.0), np.array(1.0), AF) == pytest.approx(61.69129, rel=1e-6)
    # Va = 50, n = 2: q S = 2097.8125 N; 41.95625 N + 0.1 * 392.4^2 / 2097.8125 = 7.33992 N
    assert drag(np.array(50.0), np.array(2.0), AF) == pytest.approx(49.29617, rel=1e-6)


def test_drag_depends_on_the_airspeed_sign_free_and_on_n_squared():
    va, n = np.array([30.0, -30.0, 30.0]), np.array([1.5, 1.5, -1.5])
    d = drag(va, n, AF)
    assert d[0] == d[1] == d[2]


# --- round trip --------------------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(flight_states(), st.sampled_from(["atan", "atan2"]), st.sampled_from(["true", "still_air"]))
def test_inverse_then_forward_map_returns_the_acceleration(state, branch, drag_airspeed):
    v, a, wind = state
    cmd = inverse_map(a, v, AF, wind, branch, drag_airspeed)
    back = forward_map(cmd, v, AF, wind, drag_airspeed)
    np.testing.assert_allclose(back, a, atol=1e-9 * (1 + np.abs(a).max()))
    if branch == "atan":
        assert np.all(np.abs(cmd.phi_rad) <= np.pi / 2)
    else:
        assert np.all(cmd.n_g >= 0)


@settings(max_examples=200, deadline=None)
@given(flight_states())
def test_both_bank_branches_realise_the_same_lift_vector(state):
    v, a, wind = state
    c1, c2 = inverse_map(a, v, AF, wind, "atan"), inverse_map(a, v, AF, wind, "atan2")
    np.testing.assert_allclose(c1.n_g * np.sin(c1.phi_rad), c2.n_g * np.sin(c2.phi_rad), atol=1e-9)
    np.testing.assert_allclose(c1.n_g * np.cos(c1.phi_rad), c2.n_g * np.cos(c2.phi_rad), atol=1e-9)
    np.testing.assert_allclose(c1.thrust_n, c2.thrust_n, rtol=1e-12)  # drag depends on n^2 only


def test_push_over_quadrant():
    """Level flight along +x, demand a_h = -2g (vertical-plane demand g n cos(phi) = -g) and
    a_y = 5 m/s^2 (lateral g n sin(phi) = 5)."""
    v, a = np.array([[50.0, 0.0, 0.0]]), np.array([[0.0, 5.0, -2 * G]])
    lift = np.hypot(5.0, G) / G
    c = inverse_map(a, v, AF, bank_branch="atan")
    assert c.n_g[0] == pytest.approx(-lift) and c.n_g[0] < 0
    assert c.phi_rad[0] == pytest.approx(np.arctan(5.0 / -G))  # principal value, |phi| < 90 deg
    c = inverse_map(a, v, AF, bank_branch="atan2")
    assert c.n_g[0] == pytest.approx(lift)
    assert c.phi_rad[0] == pytest.approx(np.pi - np.arctan(5.0 / G)) and c.phi_rad[0] > np.pi / 2


def test_level_flight_at_60():
    c = inverse_map(np.zeros((1, 3)), np.array([[60.0, 0.0, 0.0]]), AF)
    assert c.n_g[0] == pytest.approx(1.0) and c.phi_rad[0] == 0.0
    assert c.thrust_n[0] == pytest.approx(61.69129, rel=1e-6)  # D(60, n = 1), hand value above


def test_climb_needs_the_weight_component_in_thrust():
    """Steady climb at gamma = 10 deg: T = D + m g sin(gamma), n = cos(gamma)."""
    gamma = np.radians(10.0)
    c = inverse_map(np.zeros((1, 3)), _velocity(np.array([60.0]), np.array([0.3]), np.array([gamma])), AF)
    assert c.n_g[0] == pytest.approx(np.cos(gamma))
    assert c.thrust_n[0] == pytest.approx(drag(np.array(60.0), np.cos(gamma), AF) + 20 * G * np.sin(gamma))


def test_wind_along_track_enters_only_through_the_drag_airspeed():
    v, a = np.array([[60.0, 0.0, 0.0]]), np.zeros((1, 3))
    c = inverse_map(a, v, AF, wind_along=4.0)
    assert c.thrust_n[0] == pytest.approx(drag(np.array(56.0), np.array(1.0), AF)[()])
    assert inverse_map(a, v, AF, 4.0, drag_airspeed="still_air").thrust_n[0] == pytest.approx(61.69129, rel=1e-6)


@pytest.mark.parametrize("speed", [0.0, 0.5 * MIN_SPEED_FOR_ANGLES])
def test_near_zero_speed_falls_back_to_level_north(speed):
    """Below MIN_SPEED_FOR_ANGLES chi = gamma = 0 (documented): n and phi are those of level
    flight heading north; drag (66) diverges at zero airspeed, so the raw thrust is not
    finite and the saturation turns it into T_max."""
    v = np.array([[speed, 0.0, 0.0]])
    _, chi, gamma = flight_angles(np.array([[0.0, 0.0, speed]]))
    assert chi[0] == 0.0 and gamma[0] == 0.0
    a = np.array([[1.0, 2.0, 0.5]])
    c = inverse_map(a, v, AF)
    assert c.phi_rad[0] == pytest.approx(np.arctan(2.0 / (G + 0.5)))
    assert c.n_g[0] == pytest.approx(np.hypot(2.0, G + 0.5) / G)
    s = saturate(c, LIM)
    assert np.isfinite([s.n_g, s.phi_rad, s.thrust_n]).all()
    assert s.thrust_n[0] == LIM.thrust_max_n and s.saturated[0, 2]


def test_small_speed_above_threshold_is_finite():
    v = _velocity(np.array([1e-2]), np.array([0.5]), np.array([0.2]))
    c = inverse_map(np.array([[0.0, 0.0, 0.0]]), v, AF)
    assert np.isfinite([c.n_g, c.phi_rad, c.thrust_n]).all()


# --- saturation --------------------------------------------------------------------------
def _cmd(n, phi_deg, thrust):
    return ControlCommand(n_g=np.array([float(n)]), phi_rad=np.radians([float(phi_deg)]),
                          thrust_n=np.array([float(thrust)]))


@pytest.mark.parametrize("rule", ["independent", "lift_first"])
@pytest.mark.parametrize("cmd,expected,flags", [
    ((1.0, 10.0, 60.0), (1.0, 10.0, 60.0), (False, False, False)),
    ((1.0, 10.0, 200.0), (1.0, 10.0, 125.0), (False, False, True)),
    ((1.0, 10.0, -5.0), (1.0, 10.0, 0.0), (False, False, True)),
    ((1.0, 85.0, 60.0), (1.0, 80.0, 60.0), (False, True, False)),
    ((1.0, -85.0, 60.0), (1.0, -80.0, 60.0), (False, True, False)),
    ((-3.0, 0.0, 60.0), (-1.5, 0.0, 60.0), (True, False, False)),
    ((2.5, 0.0, 60.0), (2.0, 0.0, 60.0), (True, False, False)),
])
def test_each_limit_clips_and_flags(rule, cmd, expected, flags):
    s = saturate(_cmd(*cmd), LIM, rule)
    np.testing.assert_allclose([s.n_g[0], np.degrees(s.phi_rad[0]), s.thrust_n[0]], expected, atol=1e-12)
    assert tuple(s.saturated[0]) == flags


@settings(max_examples=300, deadline=None)
@given(st.floats(-6, 6), st.floats(-179, 179), st.floats(-100, 300), st.sampled_from(["independent", "lift_first"]))
def test_saturated_command_is_within_the_limits(n, phi, thrust, rule):
    s = saturate(_cmd(n, phi, thrust), LIM, rule)
    assert LIM.n_g_min <= s.n_g[0] <= LIM.n_g_max
    assert abs(s.phi_rad[0]) <= LIM.bank_max_rad
    assert LIM.thrust_min_n <= s.thrust_n[0] <= LIM.thrust_max_n
    raw = _cmd(n, phi, thrust)
    changed = [s.n_g[0] != raw.n_g[0], s.phi_rad[0] != raw.phi_rad[0], s.thrust_n[0] != raw.thrust_n[0]]
    assert list(s.saturated[0]) == changed


@settings(max_examples=300, deadline=None)
@given(st.floats(-6, 6), st.floats(-89, 89))
def test_lift_first_keeps_the_vertical_lift_when_reachable(n, phi):
    """When n saturates and n cos(phi) is reachable at the clipped n within the bank limit,
    lift_first keeps n cos(phi) (so the achieved vertical acceleration) and the bank's sign."""
    raw = _cmd(n, phi, 60.0)
    n_clip = np.clip(n, LIM.n_g_min, LIM.n_g_max)
    vertical = raw.n_g[0] * np.cos(raw.phi_rad[0])
    reachable = n_clip != n and np.cos(LIM.bank_max_rad) <= vertical / n_clip <= 1.0
    s = saturate(raw, LIM, "lift_first")
    if reachable:
        assert s.n_g[0] * np.cos(s.phi_rad[0]) == pytest.approx(vertical, abs=1e-12)
        assert np.sign(s.phi_rad[0]) == np.sign(raw.phi_rad[0]) or s.phi_rad[0] == 0.0
        v = np.array([[60.0, 0.0, 0.0]])
        assert forward_map(s, v, AF)[0, 2] == pytest.approx(forward_map(raw, v, AF)[0, 2], abs=1e-9)
    elif n_clip == n:
        ind = saturate(raw, LIM, "independent")
        assert (s.n_g[0], s.phi_rad[0]) == (ind.n_g[0], ind.phi_rad[0])


def test_independent_saturation_of_a_hard_turn_loses_altitude_and_lift_first_does_not():
    """n = 3, phi = 60 deg in level flight: n cos(phi) = 1.5 (a climb). Independent clipping
    to n = 2 keeps phi, so n cos(phi) = 1; lift_first keeps 1.5 with phi = acos(0.75)."""
    raw = _cmd(3.0, 60.0, 60.0)
    ind, lf = saturate(raw, LIM, "independent"), saturate(raw, LIM, "lift_first")
    assert ind.n_g[0] * np.cos(ind.phi_rad[0]) == pytest.approx(1.0)
    assert lf.n_g[0] == 2.0 and lf.phi_rad[0] == pytest.approx(np.arccos(0.75))
