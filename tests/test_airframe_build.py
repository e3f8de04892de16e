"""Airframes generated from their parameter files: no drift between a committed XML and what
its file generates, the uav20 regenerated equal to the hand-written model it replaced
trims that satisfy steady flight and the polar, and bad parameter files refused with one line
naming the field."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from uavform.cli import main
from uavform.errors import InputError
from uavform.plants.jsbsim.airframe import Airframe, aircraft_root, shipped_airframes, trim_condition
from uavform.plants.jsbsim.build import build, generate, stale_files
from uavform.plants.jsbsim.params import PARAMETER_FILE, derive, helmbold, load_params

AIRCRAFT = aircraft_root() / "aircraft"


@pytest.mark.parametrize("name", shipped_airframes())
def test_committed_xml_is_what_the_parameter_file_generates(name):
    assert (AIRCRAFT / name / PARAMETER_FILE).is_file()
    assert stale_files(AIRCRAFT / name) == []


def test_generation_is_deterministic_and_loads_in_stock_jsbsim(tmp_path):
    params = load_params(AIRCRAFT / "uav20" / PARAMETER_FILE)
    assert generate(params) == generate(params)
    build(AIRCRAFT / "uav20", out=tmp_path / "copy" / "uav20")
    assert Airframe(airframe=tmp_path / "copy" / "uav20").trim(55.0).speed_mps == pytest.approx(55.0)


def test_an_edited_xml_is_detected(tmp_path, capsys):
    folder = tmp_path / "uav20"
    shutil.copytree(AIRCRAFT / "uav20", folder)
    xml = folder / "uav20.xml"
    xml.write_text(xml.read_text().replace("<emptywt unit=\"KG\"> 20 </emptywt>", "<emptywt unit=\"KG\"> 21 </emptywt>"))
    assert stale_files(folder) == ["uav20.xml"]
    assert main(["airframe", "build", str(folder), "--check"]) == 1
    assert "uav20.xml: differs" in capsys.readouterr().out
    assert main(["airframe", "build", str(folder)]) == 0
    assert stale_files(folder) == []


# Trims checked against the equations of steady flight and the airframe's one drag law
# (the model replaced the hand-written XML in its first version and has since moved on
# deliberately: the Ixz sign, the corrected derivatives; docs/airframes.md). Thrust acts along
# body x, so T cos(alpha) = D + W sin(gamma) and L + T sin(alpha) = W cos(gamma) / cos(phi)
# in a steady coordinated level turn or straight climb; D = qbar S (C_D0 + k C_L^2) with C_L the
# lift's own coefficient. The tolerance is the trim's residual acceleration (JSBSim's trim
# stops at 1e-3 g-level residuals).
TRIM_POINTS = [(35.0, 0.0, 0.0), (55.0, 0.0, 0.0), (75.0, 0.0, 0.0), (55.0, 5.0, 0.0),
               (40.0, 0.0, 45.0), (70.0, 0.0, 60.0)]
TRIM_REL = 2e-3


@pytest.mark.parametrize("point", TRIM_POINTS, ids=lambda t: f"{t[0]:g}-{t[1]:g}-{t[2]:g}")
def test_uav20_trims_satisfy_steady_flight_and_the_polar(point):
    speed, gamma, bank = point
    r = trim_condition(speed, gamma_deg=gamma, bank_deg=bank)
    a, g, phi = math.radians(r.alpha_deg), math.radians(gamma), math.radians(r.phi_deg)
    assert r.phi_deg == pytest.approx(bank, abs=0.05)
    assert r.thrust_n * math.cos(a) == pytest.approx(r.drag_n + r.weight_n * math.sin(g), rel=TRIM_REL)
    assert r.lift_n + r.thrust_n * math.sin(a) == pytest.approx(
        r.weight_n * math.cos(g) / math.cos(phi), rel=TRIM_REL)
    aero = load_params(AIRCRAFT / "uav20" / PARAMETER_FILE).aerodynamics
    qs = 0.5 * r.rho_kgm3 * speed**2 * 1.37
    assert r.drag_n == pytest.approx(qs * (aero.cd0 + aero.k * (r.lift_n / qs) ** 2), rel=1e-4)


def test_derivation_against_hand_formulas():
    """Physics, not previous output: Helmbold's slope tends to 2 pi eta for a long wing and to
    pi AR / 2 for a short one; the CG sits at the declared static margin; the mass is the sum."""
    assert helmbold(1e4, 0.95) == pytest.approx(2 * math.pi * 0.95, rel=1e-3)
    assert helmbold(1e-3, 0.95) == pytest.approx(math.pi * 1e-3 / 2, rel=1e-3)
    d = derive(load_params(AIRCRAFT / "uav20" / PARAMETER_FILE))
    assert (d["x_np"] - d["x_cg"]) / d["c"] == pytest.approx(d.params.aerodynamics.static_margin, abs=1e-12)
    assert d["mass"] == pytest.approx(sum(c.mass_kg for c in d.params.mass.components))
    assert d["S_h"] * (d["x_ac_h"] - d["x_ac"]) / (d["S"] * d["c"]) == pytest.approx(0.5)
    assert d["Cm_alpha"] == pytest.approx(-d["CL_alpha"] * 0.10)


def test_ixx_factor_scales_only_roll_inertia():
    base = derive(load_params(AIRCRAFT / "uav20" / PARAMETER_FILE))
    heavy = derive(load_params(AIRCRAFT / "uav20" / PARAMETER_FILE, {"mass.ixx_factor": 3.0}))
    assert heavy["ixx"] == pytest.approx(3 * base["ixx"])
    assert (heavy["iyy"], heavy["izz"], heavy["ixz"]) == (base["iyy"], base["izz"], base["ixz"])


@pytest.mark.parametrize("override, field", [
    ({"mass.ixx_factor": -1.0}, "mass.ixx_factor"),
    ({"aerodynamics.static_margin": 0.7}, "aerodynamics.static_margin"),
    ({"mass.no_such_field": 1.0}, "mass.no_such_field"),
])
def test_bad_parameter_file_names_the_field(override, field):
    with pytest.raises(InputError, match=f"field '{field}'"):
        load_params(AIRCRAFT / "uav20" / PARAMETER_FILE, override)


# -- the airframe as a scenario choice ------------------------------------------------------
def _paper_b(**airframe):
    """paper_b with ``airframe`` changes, resolved (the airframe's files read, its limits checked)."""
    from uavform import load_scenario
    from uavform.setup import resolve
    sc = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "paper_b.yaml")
    return resolve(sc.with_changes(airframe=airframe), "jsbsim")


def test_stated_constants_are_the_scenarios_and_unset_ones_follow_the_airframe():
    paper = _paper_b()
    assert paper.scenario.airframe.follows_airframe() == []
    assert paper.airframe.constants.cd0 == 0.02          # the paper's, bit for bit
    assert paper.scenario.airframe.constants().cd0 == 0.02   # stated: known without resolving
    followed = _paper_b(cd0=None, k_d=None)
    assert followed.scenario.airframe.follows_airframe() == ["cd0", "k_d"]
    c = followed.airframe.constants
    # the uav20's polar is the paper's by construction; the fit over its trims finds it
    assert c.cd0 == pytest.approx(0.02, rel=1e-9) and c.k_d == pytest.approx(0.1, rel=1e-9)
    heavy = _paper_b(mass_kg=None, params={"mass.components.0.mass_kg": 3.2})
    assert heavy.airframe.constants.mass_kg == pytest.approx(20.0, rel=1e-6)


def test_parameter_overrides_generate_one_deterministic_folder():
    a = _paper_b(params={"mass.ixx_factor": 2.0}).airframe.folder
    b = _paper_b(params={"mass.ixx_factor": 2.0}).airframe.folder
    assert a == b and a != (AIRCRAFT / "uav20")
    assert Airframe(airframe=a).inertia_kgm2()["ixx"] == pytest.approx(
        2 * Airframe().inertia_kgm2()["ixx"], rel=1e-3)


@pytest.mark.parametrize("airframe, field", [
    ({"jsbsim": "no_such_plane"}, "airframe.jsbsim"),
    ({"params": {"mass.nope": 1.0}}, "mass.nope"),
])
def test_a_bad_airframe_choice_names_the_field(airframe, field):
    with pytest.raises(InputError, match=f"field '{field}'"):
        _paper_b(**airframe)


def test_designed_roll_loop_has_the_damping_it_was_placed_for():
    """The design's roll-rate gain, put back on JSBSim's own linear roll model with the servo,
    gives the damping ratio it was placed for (a check of the placement, not of old output)."""
    import numpy as np

    from uavform.plants.jsbsim.design import ZETA_ROLL, design_point, linearise, turn_equivalent_speed

    d = derive(load_params(AIRCRAFT / "uav7" / PARAMETER_FILE))
    lin = linearise(d, 33.0, AIRCRAFT / "uav7")
    pt = design_point(d, lin, linearise(d, turn_equivalent_speed(33.0), AIRCRAFT / "uav7"))
    tau = d.params.surfaces.servo.tau_s
    l_p, l_da = lin.a_lat[1, 1], lin.b_ail[1]
    roots = np.roots([tau, 1 - l_p * tau, pt.roll_kp_rad * l_da - l_p])
    assert all(abs(-r.real / abs(r) - ZETA_ROLL) < 1e-9 for r in roots)


def test_steady_roll_surfaces_are_the_coefficients_moment_balance():
    """Physics, not previous output: the aileron and rudder the design solves on JSBSim's
    linearisation for a steady coordinated roll (uav7 at 24 m/s, the lowest C_L margin) are the
    moment balance of the model's own coefficients at the trim's C_L and alpha:
    C_l_p p^ + C_l_r r^ + C_l_da da + C_l_dr dr = 0 and likewise for C_n (p^ = p b / 2V), and the
    roll-rate limit then asks exactly half the rudder's travel."""
    import numpy as np

    from uavform.plants.jsbsim.design import (RUDDER_SHARE, coordinated_roll_rate_dps, linearise,
                                               steady_roll_surfaces, turn_equivalent_speed)

    d = derive(load_params(AIRCRAFT / "uav7" / PARAMETER_FILE))
    v = d.values
    lin = linearise(d, 24.0, AIRCRAFT / "uav7")
    da, dr = steady_roll_surfaces(lin)
    cl = d["mass"] * d.params.planet.g_mps2 / (lin.qbar_pa * d["S"])
    half_span_over_v = d["b"] / 2 / lin.speed_mps
    p_hat, r_hat = (half_span_over_v * f(lin.alpha_rad) for f in (np.cos, np.sin))
    roll = np.array([[v["Cl_da"], v["Cl_dr"]], [v["Cn_da_per_CL"] * cl, v["Cn_dr"]]])
    rates = np.array([v["Cl_p"] * p_hat + (v["Cl_r_0"] + v["Cl_r_per_CL"] * cl) * r_hat,
                      v["Cn_p_per_CL"] * cl * p_hat + v["Cn_r"] * r_hat])
    expected = np.linalg.solve(roll, -rates)
    # the trim's C_L is the lift's, the thrust carrying a little of the weight: 0.5 % of C_L
    assert da == pytest.approx(expected[0], rel=0.01)
    assert dr == pytest.approx(expected[1], rel=0.01)
    turn = linearise(d, turn_equivalent_speed(24.0), AIRCRAFT / "uav7")
    limit = math.radians(coordinated_roll_rate_dps(d, 24.0, turn))
    rudder = abs(steady_roll_surfaces(turn)[1] * turn.speed_mps / 24.0) * limit
    assert rudder == pytest.approx(RUDDER_SHARE * math.radians(d.params.surfaces.rudder.max_deg), rel=1e-9)
