"""JSBSim trim of the uav20 over the paper's flight envelope, checked against physics: the
drag polar (66), and the inverse map (6) fed the trimmed steady-state acceleration.

Which load factor: the map's n is the whole force normal to the velocity over the weight
(its thrust lies along the velocity). In the 6-DOF airframe thrust lies along the body x
axis, so the normal force is lift + T sin(alpha), and the thrust along the velocity is
T cos(alpha) cos(beta). The map is compared with those; its difference from JSBSim's
aerodynamic load factor L/W (the n of (66)) and from the engine thrust T is checked to be
exactly what that geometry predicts.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest

from uavform.plants.jsbsim.airframe import trim_condition
from uavform.errors import TrimError
from uavform.guidance.inverse_map import AirframeConstants, drag
from uavform.cli.trim import configure_parser, run_command
from uavform.plants.jsbsim.trim import map_prediction

LEVEL = [(v, 0.0, 0.0) for v in (35, 45, 55, 65, 75)]
CLIMB_DESCENT = [(v, g, 0.0) for v in (35, 55, 75) for g in (-5.0, 5.0)]
TURNS = [(v, 0.0, b) for v in (40, 55, 70) for b in (15.0, 30.0, 45.0, 60.0, -60.0)]
CLIMBING_TURNS = [(v, g, 60.0) for v in (40, 70) for g in (-5.0, 5.0)]
ENVELOPE = LEVEL + CLIMB_DESCENT + TURNS + CLIMBING_TURNS


def _id(case):
    v, g, b = case
    return f"V{v:g}-gamma{g:g}-bank{b:g}"


@pytest.fixture(scope="module", params=ENVELOPE, ids=_id)
def trimmed(request):
    v, g, b = request.param
    return request.param, trim_condition(v, gamma_deg=g, bank_deg=b, altitude_m=80.0)


def _local(result):
    """The paper's constants in the trimmed state's air (rho, g at 80 m from JSBSim)."""
    return dataclasses.replace(AirframeConstants(), rho_kgm3=result.rho_kgm3, g_mps2=result.g_mps2)


def _normal_force(result):
    """Magnitude and bank (about the velocity, from the vertical plane) of the non-gravity
    force normal to the velocity: what the map calls n m g and phi."""
    v = np.array(result.velocity_ned_mps)
    f = np.array(result.force_ned_n)
    ev = v / np.linalg.norm(v)
    chi, gamma = math.atan2(v[1], v[0]), math.asin(-ev[2])
    right = np.array([-math.sin(chi), math.cos(chi), 0.0])
    up = -np.array([math.sin(gamma) * math.cos(chi), math.sin(gamma) * math.sin(chi), math.cos(gamma)])
    normal = f - f.dot(ev) * ev
    return np.linalg.norm(normal), math.degrees(math.atan2(normal.dot(right), normal.dot(up)))


def test_trim_reaches_requested_state(trimmed):
    (v, g, b), r = trimmed
    assert r.speed_mps == pytest.approx(v, abs=0.01)
    assert r.gamma_deg == pytest.approx(g, abs=0.01)
    assert r.phi_deg == pytest.approx(b, abs=0.01)
    assert r.altitude_m == pytest.approx(80.0, abs=0.01)
    assert abs(r.beta_deg) < 0.5                       # coordinated
    assert 0.0 < r.throttle < 1.0
    assert r.thrust_n == pytest.approx(125.0 * r.throttle, rel=1e-4)
    if b:  # steady turn: rate from the horizontal force balance, g tan(phi) / (V cos(gamma))
        expected = math.degrees(r.g_mps2 * math.tan(math.radians(b)) / (v * math.cos(math.radians(g))))
        assert r.turn_rate_dps == pytest.approx(expected, rel=5e-3)


def test_trimmed_drag_is_equation_66(trimmed):
    _, r = trimmed
    d66 = drag(np.array([r.speed_mps]), np.array([r.load_factor]), _local(r))[0]
    assert r.drag_n == pytest.approx(d66, rel=0.01)


def test_map_bank_matches_trim(trimmed):
    _, r = trimmed
    cmd = map_prediction(r)
    _, force_bank = _normal_force(r)
    assert math.degrees(cmd.phi_rad[0]) == pytest.approx(force_bank, abs=0.5)
    assert math.degrees(cmd.phi_rad[0]) == pytest.approx(r.phi_deg, abs=0.5)


def test_map_load_factor_is_normal_force_including_thrust(trimmed):
    _, r = trimmed
    cmd = map_prediction(r)
    normal, _ = _normal_force(r)
    assert cmd.n_g[0] == pytest.approx(normal / r.weight_n, rel=0.01)
    # The map's n exceeds JSBSim's aerodynamic L/W by the thrust's normal share T sin(alpha)/W.
    thrust_share = r.thrust_n * math.sin(math.radians(r.alpha_deg)) / r.weight_n
    assert cmd.n_g[0] - r.load_factor == pytest.approx(thrust_share, abs=2e-4)


def test_map_thrust_is_thrust_along_velocity(trimmed):
    _, r = trimmed
    cmd = map_prediction(r)
    assert cmd.thrust_n[0] == pytest.approx(r.thrust_n, rel=0.02)
    # The difference is geometry: the map's thrust is T cos(alpha) cos(beta), plus the drag
    # (66) evaluated at its own n (which includes T sin(alpha)) instead of at L/W.
    alpha, beta = math.radians(r.alpha_deg), math.radians(r.beta_deg)
    drag_at_map_n = drag(np.array([r.speed_mps]), cmd.n_g, _local(r))[0]
    predicted = r.thrust_n * math.cos(alpha) * math.cos(beta) + drag_at_map_n - r.drag_n
    assert cmd.thrust_n[0] == pytest.approx(predicted, abs=0.05)


@pytest.mark.parametrize("speed, gamma, bank, axis", [
    (12.0, 0.0, 0.0, "wdot"),     # below stall: C_L needed 1.6 > C_Lmax 1.05
    (20.0, 0.0, 60.0, "wdot"),    # turn below its stall speed (n = 2)
    (90.0, 0.0, 0.0, "udot"),     # level top speed is 86.6 m/s on 125 N
    (70.0, 20.0, 0.0, "udot"),    # climb needing 152 N
    (55.0, -20.0, 0.0, "udot"),   # descent needing thrust below the idle floor (0 N)
])
def test_impossible_trims_fail_with_reason(speed, gamma, bank, axis):
    with pytest.raises(TrimError) as err:
        trim_condition(speed, gamma_deg=gamma, bank_deg=bank)
    message = str(err.value)
    assert f"V = {speed:g} m/s" in message and axis in message


def test_command_json_and_failure(capsys):
    parser = argparse.ArgumentParser()
    configure_parser(parser)
    assert run_command(parser.parse_args(["--speed", "55", "--bank", "30", "--json"])) == 0
    record = json.loads(capsys.readouterr().out)
    for key in ("alpha_deg", "theta_deg", "phi_deg", "beta_deg", "gamma_deg", "speed_mps", "throttle",
                "thrust_n", "drag_n", "lift_n", "load_factor", "map_phi_deg", "map_load_factor",
                "map_thrust_n"):
        assert isinstance(record[key], float), key
    assert record["map_phi_deg"] == pytest.approx(30.0, abs=0.5)
    # a TrimError is a UavformError: the CLI prints it on one line and exits 2
    with pytest.raises(TrimError, match="wdot"):
        run_command(parser.parse_args(["--speed", "12"]))
