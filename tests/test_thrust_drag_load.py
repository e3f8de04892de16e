"""The ``thrust_drag_load`` reading: the drag in the inverse map's T at the n it computes
(``raw``, the paper as printed, the default) or at n clipped to its limits (``saturated``)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SCENARIOS
from uavform import load_scenario, simulate
from uavform.guidance.inverse_map import (AirframeConstants, ControlLimits, drag, flight_angles, forward_map,
                                          inverse_map, saturate)

AF = AirframeConstants()
LIM = ControlLimits()
N_LIMITS = (LIM.n_g_min, LIM.n_g_max)
G = AF.g_mps2


def _push_over(speed=60.0, gamma_deg=-5.7, a_x=-14230.0, a_y=0.0, a_h=9.9):
    """A braking command of the avoidance term at gamma < 0: the huge horizontal deceleration
    has a component along e_gamma, cos(gamma) (a_h + g) - sin(gamma) a_x = -142 g."""
    g = np.radians(gamma_deg)
    v = np.array([[speed * np.cos(g), 0.0, speed * np.sin(g)]])
    return np.array([[a_x, a_y, a_h]]), v


def test_raw_is_the_default_to_the_bit():
    a, v = _push_over()
    default, raw = inverse_map(a, v, AF, 2.0), inverse_map(a, v, AF, 2.0, thrust_drag_load="raw")
    for name in ("n_g", "phi_rad", "thrust_n"):
        np.testing.assert_array_equal(getattr(default, name), getattr(raw, name))


def test_saturated_takes_the_drag_at_the_clipped_load_factor():
    a, v = _push_over()
    raw = inverse_map(a, v, AF)
    sat = inverse_map(a, v, AF, thrust_drag_load="saturated", n_g_limits=N_LIMITS)
    speed = flight_angles(v)[0]
    assert raw.n_g[0] == pytest.approx(-142.0, abs=1.0)
    np.testing.assert_array_equal(sat.n_g, raw.n_g)  # n and phi are not the reading's
    np.testing.assert_array_equal(sat.phi_rad, raw.phi_rad)
    phantom = drag(speed, raw.n_g, AF) - drag(speed, np.array([LIM.n_g_min]), AF)
    assert phantom[0] == pytest.approx(26e3, rel=0.05)  # the ~26 kN of induced drag that never exists
    assert raw.thrust_n - sat.thrust_n == pytest.approx(phantom, rel=1e-12)


def test_saturated_thrust_gives_the_demanded_along_track_acceleration_after_the_n_clip():
    """Under 'saturated', T balances the drag the plant flies with (at the clipped n): when T
    itself stays inside its limits, the forward map (4) of the saturated command has the
    demanded acceleration along the velocity; under 'raw' the phantom drag is in T."""
    g = np.radians(3.0)
    v = np.array([[50.0 * np.cos(g), 0.0, 50.0 * np.sin(g)]])
    a = np.array([[0.0, 0.0, 30.0]])  # a pull-up asking n ~ 4 g, clipped to 2 g
    e_v = v[0] / np.linalg.norm(v[0])
    big = ControlLimits(thrust_max_n=1e4)  # so that T is not clipped either way
    for reading, equal in (("saturated", True), ("raw", False)):
        cmd = saturate(inverse_map(a, v, AF, thrust_drag_load=reading, n_g_limits=N_LIMITS), big)
        assert cmd.saturated[0, 0] and not cmd.saturated[0, 2]
        along = forward_map(cmd, v, AF) @ e_v
        assert bool(along[0] == pytest.approx(a[0] @ e_v, abs=1e-9)) is equal


def test_saturated_needs_the_limits_and_an_unknown_reading_is_refused():
    a, v = _push_over()
    with pytest.raises(ValueError, match="n_g_limits"):
        inverse_map(a, v, AF, thrust_drag_load="saturated")
    with pytest.raises(ValueError, match="thrust_drag_load"):
        inverse_map(a, v, AF, thrust_drag_load="clipped", n_g_limits=N_LIMITS)


def test_the_scenario_reading_reaches_the_inverse_map_of_a_run():
    """paper_b's point mass under 'saturated': every logged raw T is the map's with the drag at
    the clipped n, and the reading changes T where n saturated."""
    sc = load_scenario(SCENARIOS / "paper_b.yaml").with_changes(
        timing={"duration_s": 28.0}, readings={"thrust_drag_load": "saturated"})
    hist = simulate(sc, "point-mass").history
    clipped = np.flatnonzero(hist["saturated"][:, :, 0].any(axis=1))
    assert len(clipped) > 0
    for k in clipped:
        kwargs = dict(wind_along=hist["wind_along"][k], n_g_limits=N_LIMITS)
        sat = inverse_map(hist["accel_cmd"][k], hist["v"][k], AF, thrust_drag_load="saturated", **kwargs)
        raw = inverse_map(hist["accel_cmd"][k], hist["v"][k], AF, **kwargs)
        np.testing.assert_allclose(hist["thrust_raw"][k], sat.thrust_n, rtol=1e-12)
        n_sat = hist["saturated"][k, :, 0]
        assert np.all(raw.thrust_n[n_sat] > sat.thrust_n[n_sat])  # the phantom induced drag is gone
