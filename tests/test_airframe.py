"""The uav20 JSBSim airframe: loadable from the repository, its constants the scenario's, its
mass properties the documented build-up, servo/motor dynamics and the autopilot hook as
specified, steady trims, and flyable dynamic modes."""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import jsbsim
import numpy as np
import pytest
import yaml

from uavform.errors import AircraftLoadError
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe, aircraft_root
from uavform.reporting.airframe_sheet import dynamic_modes, load, mass_buildup

REPO = Path(__file__).resolve().parents[1]
MODEL = aircraft_root() / "aircraft" / "uav20"
XML = ET.parse(MODEL / "uav20.xml").getroot()


def _si(path: str) -> float:
    """A dimensional XML value; the file writes every one in SI units."""
    element = XML.find(path)
    assert element.get("unit") in ("KG", "M", "M2", "KG*M2"), path
    return float(element.text)


def _location(name: str) -> tuple[float, float, float]:
    loc = XML.find(f".//location[@name='{name}']")
    return tuple(float(loc.find(axis).text) for axis in "xyz")


def _function(name: str):
    return XML.find(f"aerodynamics/function[@name='{name}']")


def _table(function) -> np.ndarray:
    rows = function.find(".//table/tableData").text.split()
    return np.array(rows, dtype=float).reshape(-1, 2)


@pytest.fixture
def trimmed():
    airframe = Airframe()
    airframe.trim(55.0)
    return airframe


def test_stock_jsbsim_loads_model_from_repo_root():
    fdm = jsbsim.FGFDMExec(str(REPO))
    assert fdm.load_model("uav20")
    assert aircraft_root() == REPO or (aircraft_root() / "aircraft" / "uav20" / "uav20.xml").is_file()


def test_load_failure_names_the_path(tmp_path):
    with pytest.raises(AircraftLoadError, match=str(tmp_path)):
        Airframe(aircraft_dir=tmp_path)


def test_constants_match_scenario():
    scenario = yaml.safe_load((REPO / "scenarios" / "paper_b.yaml").read_text())
    airframe, limits = scenario["airframe"], scenario["limits"]
    assert _si("mass_balance/emptywt") == airframe["mass_kg"]
    assert _si("metrics/wingarea") == airframe["wing_area_m2"]
    cd = _function("aero/function/CD").find("sum")
    assert float(cd.find("value").text) == airframe["cd0"]
    induced = cd.find("product")
    assert [p.text for p in induced.findall("property")] == ["aero/function/CL"] * 2
    assert float(induced.find("value").text) == pytest.approx(airframe["k_d"] * airframe["k_n"] ** 2)
    # thrust [lbf] = power [W] * throttle / 745.7 * 550 with the direct thruster
    power = float(ET.parse(MODEL / "Engines" / "motor.xml").getroot().find("power").text)
    assert props.THRUST.si(power / 745.7 * 550) == pytest.approx(limits["thrust_max_n"], rel=1e-4)


def test_full_throttle_gives_max_thrust(trimmed):
    trimmed.set(props.THROTTLE_CMD, 1.0)
    for _ in range(int(3.0 / trimmed.dt)):
        trimmed.step()
    assert trimmed.thrust_n() == pytest.approx(125.0, rel=1e-3)


def test_mass_properties_are_the_buildup(trimmed):
    _, total = mass_buildup()
    assert total["mass_kg"] == pytest.approx(_si("mass_balance/emptywt"))
    cg = _location("CG")
    assert cg[0] == pytest.approx(total["x_cg_m"], abs=1e-3)
    assert cg[2] == pytest.approx(total["z_cg_m"], abs=1e-3)
    read = trimmed.inertia_kgm2()
    # JSBSim's <ixz> and inertia/ixz-slugs_ft2 are its inertia matrix's element J13, minus the
    # product of inertia (FGMassBalance: the equations of motion take Ixz = -J13)
    for key, sign in (("ixx", 1), ("iyy", 1), ("izz", 1), ("ixz", -1)):
        assert _si(f"mass_balance/{key}") == pytest.approx(sign * total[key], rel=2e-3), key
        assert read[key] == pytest.approx(sign * total[key], rel=2e-3), key
    assert trimmed.get(props.MASS) == pytest.approx(20.0)


def test_reference_points_and_static_margin():
    cg = _location("CG")
    assert _location("AERORP") == cg
    thruster = XML.find("propulsion/engine/thruster/location")
    assert float(thruster.find("z").text) == cg[2]          # thrust line through the CG
    cl = _table(_function("aero/function/CL"))
    cl_alpha = np.polyfit(cl[7:9, 0], cl[7:9, 1], 1)[0]     # attached-flow segment
    cm = _table(XML.find("aerodynamics/axis[@name='PITCH']/function"))
    cm_alpha = (cm[1, 1] - cm[0, 1]) / (cm[1, 0] - cm[0, 0])
    margin = -cm_alpha / cl_alpha
    assert 0.05 <= margin <= 0.15
    derived = load("uav20")
    assert margin == pytest.approx((derived["x_np"] - cg[0]) / derived["c"], abs=0.005)


def test_trim_is_steady_and_bumpless(trimmed):
    start = trimmed.state()
    elevator = trimmed.get(props.ELEVATOR)
    for _ in range(int(2.0 / trimmed.dt)):
        trimmed.step()
    end = trimmed.state()
    assert abs(end.altitude_m - start.altitude_m) < 0.2
    assert abs(end.airspeed_mps - start.airspeed_mps) < 0.05
    assert abs(math.degrees(end.phi_rad)) < 0.1
    assert trimmed.get(props.ELEVATOR) == pytest.approx(elevator, abs=1e-4)


@pytest.mark.parametrize("dt", [1 / 120, 1 / 480])
def test_servo_lag_and_rate_limit(dt):
    airframe = Airframe(dt=dt)
    airframe.trim(55.0)
    start = airframe.get(props.ELEVATOR)
    small = 0.02                                              # 0.5 deg: linear, no rate limit
    airframe.set(props.ELEVATOR_CMD, small)
    steps = round(0.05 / dt)                                  # one time constant
    for _ in range(steps):
        airframe.step()
    moved = (airframe.get(props.ELEVATOR) - start) / (small * math.radians(25))
    assert moved == pytest.approx(1 - math.exp(-1), abs=0.05)
    # a full-travel step is rate limited at 450 deg/s
    airframe.set(props.ELEVATOR_CMD, -1.0)
    rates = []
    for _ in range(round(0.1 / dt)):
        before = airframe.get(props.ELEVATOR)
        airframe.step()
        rates.append(abs(airframe.get(props.ELEVATOR) - before) / dt)
    # the discrete lag's first steps stay just under the limit at coarse dt
    assert math.radians(450) * 0.9 <= max(rates) <= math.radians(450) * (1 + 1e-4)


def test_motor_spool_lag(trimmed):
    start = trimmed.thrust_n()
    trimmed.set(props.THROTTLE_CMD, trimmed.get(props.THROTTLE_CMD) + 0.2)
    for _ in range(round(0.3 / trimmed.dt)):
        trimmed.step()
    assert (trimmed.thrust_n() - start) / 25.0 == pytest.approx(1 - math.exp(-1), abs=0.03)


AP_INTERFACE = (props.AP_ENGAGE, props.AP_ELEVATOR_CMD, props.AP_AILERON_CMD, props.AP_RUDDER_CMD,
                props.AP_THROTTLE_CMD)


@pytest.fixture
def bare_fcs(tmp_path):
    """The airframe with an autopilot that only declares the interface, so Python's writes to
    ap/* reach the FCS unchanged (the real autopilot computes them)."""
    shutil.copytree(MODEL, tmp_path / "aircraft" / "uav20")
    declared = "".join(f'<property value="0">{prop.name}</property>' for prop in AP_INTERFACE)
    (tmp_path / "aircraft" / "uav20" / "Systems" / "autopilot.xml").write_text(
        f'<?xml version="1.0"?><system name="interface-only">{declared}</system>')
    airframe = Airframe(aircraft_dir=tmp_path)
    airframe.trim(55.0)
    return airframe


def test_autopilot_declares_the_interface(trimmed):
    for prop in AP_INTERFACE:
        trimmed.get(prop)


def test_fcs_sums_autopilot_commands(bare_fcs):
    trimmed = bare_fcs
    pitch_trim = trimmed.get(props.PITCH_TRIM_CMD)
    trimmed.set(props.AP_ELEVATOR_CMD, 0.04)
    trimmed.set(props.AP_THROTTLE_CMD, 0.8)                 # ignored while disengaged
    throttle = trimmed.get(props.THROTTLE)
    for _ in range(round(0.5 / trimmed.dt)):
        trimmed.step()
    assert trimmed.get(props.ELEVATOR) == pytest.approx((pitch_trim + 0.04) * math.radians(25), rel=1e-3)
    assert trimmed.get(props.THROTTLE) == pytest.approx(throttle, abs=1e-9)
    trimmed.set(props.AP_ENGAGE, 1.0)                            # throttle handed to the autopilot
    for _ in range(round(3.0 / trimmed.dt)):
        trimmed.step()
    assert trimmed.get(props.THROTTLE) == pytest.approx(0.8, abs=1e-3)


def test_unknown_property_is_refused(trimmed):
    with pytest.raises(KeyError):
        trimmed.get(props.Property("ap/elevator-cmd-nrom", "1", "a typo"))


@pytest.mark.parametrize("speed", [40.0, 55.0, 70.0])
def test_modes_are_flyable(speed):
    """MIL-F-8785C Level 1 Class I where the report says the airframe meets it."""
    modes = {m.name: m for m in dynamic_modes(speed)}
    assert 0.35 <= modes["short period"].damping <= 1.30
    assert modes["phugoid"].damping >= 0.04
    assert 0 < modes["roll"].time_constant_s <= 1.0
    assert modes["spiral"].time_constant_s > 0 or -modes["spiral"].time_constant_s >= 12.0
    dutch = modes["Dutch roll"]
    assert dutch.damping >= 0.08 and dutch.damping * dutch.frequency_rps >= 0.15   # Category B
    assert dutch.frequency_rps >= 0.4
