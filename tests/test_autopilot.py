"""Inner-loop autopilots of the uav20 (issue 4): step responses from trim at 40, 55, 70 m/s."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from uavform.plants.jsbsim import step_response as apt
from uavform.cli import autopilot_test as apt_command
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe
from uavform.plants.jsbsim.autopilot import Autopilot

SPEEDS = (40.0, 55.0, 70.0)


@functools.lru_cache(maxsize=None)
def flown(case: apt.Case):
    return apt.fly(case)


def step(case: apt.Case) -> dict:
    return apt.step_metrics(case, flown(case))


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("target", [1.5, 0.5])
def test_load_factor_step(speed, target):
    m = step(apt.Case("ng", speed, 1.0, target))
    assert m["rise_time_s"] <= 0.6
    assert m["overshoot_pct"] <= 15.0
    assert m["steady_error"] <= 0.02


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("start, end", [(0.0, 60.0), (60.0, -60.0)])
def test_bank_step(speed, start, end):
    m = step(apt.Case("bank", speed, start, end, 3.0, trim_bank_deg=start))
    assert m["rise_time_s"] <= 1.5
    assert m["overshoot_pct"] <= 10.0
    assert m["steady_error"] <= 0.5
    assert m["max_abs_beta_deg"] <= 3.0


@pytest.mark.parametrize("speed", SPEEDS)
def test_thrust_step_follows_the_motor_lag(speed):
    m = step(apt.Case("thrust", speed, 40.0, 100.0, 3.0))
    assert m["steady_error"] <= 1.0
    # first-order spool lag tau = 0.3 s: t90 = 0.3 ln 10 = 0.69 s, nothing faster or slower
    assert 0.3 * math.log(10) - 0.05 <= m["rise_time_s"] <= 0.3 * math.log(10) + 0.05
    assert m["overshoot_pct"] == 0.0


@pytest.mark.parametrize("speed", SPEEDS)
def test_combined_bank_and_pull_holds_the_commands(speed):
    case = apt.Case("combined", speed, 0.0, 60.0, 6.0)
    h = flown(case)
    m = apt.manoeuvre_metrics(case, h)
    after = h.t >= 1.5
    assert np.max(np.abs(h.achieved["ng"][after] - 2.0)) <= 0.05
    assert np.max(np.abs(h.achieved["bank_deg"][after] - 60.0)) <= 1.0
    assert m["max_abs_beta_deg"] <= 3.0
    assert m["min_airspeed_mps"] > 0.8 * speed


@pytest.mark.parametrize("speed", SPEEDS)
def test_combined_in_moderate_turbulence_keeps_control(speed):
    case = apt.Case("combined", speed, 0.0, 60.0, 6.0, turbulence=True)
    h = flown(case)
    m = apt.manoeuvre_metrics(case, h)
    after = h.t >= 1.0
    assert m["rms_ng_error"] > 0.05            # the turbulence is really on
    assert m["rms_ng_error"] < 1.0
    assert m["rms_bank_error_deg"] < 3.0
    assert np.max(np.abs(h.achieved["bank_deg"][after] - 60.0)) < 10.0
    assert m["max_abs_beta_deg"] < 6.0
    assert m["min_airspeed_mps"] > 0.75 * speed


def test_turbulence_depends_on_the_seed():
    a = flown(apt.Case("combined", 55.0, 0.0, 60.0, 6.0, turbulence=True, seed=1))
    b = flown(apt.Case("combined", 55.0, 0.0, 60.0, 6.0, turbulence=True, seed=2))
    assert not np.allclose(a.achieved["ng"], b.achieved["ng"])


@pytest.mark.parametrize("speed", SPEEDS)
def test_no_limit_cycle_in_trimmed_flight(speed):
    case = apt.Case("steady", speed, 0.0, 0.0, 10.0)
    m = apt.manoeuvre_metrics(case, flown(case))
    for surface in ("elevator", "aileron", "rudder"):
        assert m[f"rms_{surface}_deg"] < 0.01
    assert m["rms_ng_error"] < 0.001


def test_engagement_in_a_trimmed_turn_is_bumpless():
    airframe = Airframe()
    airframe.trim(55.0, bank_deg=60.0)
    ap = Autopilot(airframe)
    surfaces = (props.ELEVATOR, props.AILERON, props.RUDDER)
    before = [airframe.get(s) for s in surfaces]
    n0, phi0, thrust0 = ap.engage()
    assert ap.engaged
    assert n0 == pytest.approx(2.0, abs=0.01)
    assert math.degrees(phi0) == pytest.approx(60.0, abs=0.5)
    for _ in range(120):
        airframe.step()
    after = [airframe.get(s) for s in surfaces]
    assert np.degrees(np.abs(np.subtract(after, before))).max() < 0.05
    n, phi, thrust = ap.achieved()
    assert n == pytest.approx(n0, abs=0.005)
    assert phi == pytest.approx(phi0, abs=math.radians(0.1))
    assert thrust == pytest.approx(thrust0, abs=0.1)


def test_disengaged_autopilot_leaves_the_surfaces_alone():
    airframe = Airframe()
    airframe.trim(55.0)
    airframe.set(props.AP_NG_CMD, 2.0)
    airframe.set(props.AP_BANK_CMD, 1.0)
    for _ in range(60):
        airframe.step()
    for increment in (props.AP_ELEVATOR_CMD, props.AP_AILERON_CMD, props.AP_RUDDER_CMD):
        assert airframe.get(increment) == 0.0


def test_commands_are_clipped_to_the_paper_limits():
    airframe = Airframe()
    airframe.trim(55.0)
    ap = Autopilot(airframe)
    ap.engage()
    ap.command(5.0, math.radians(120.0), 300.0)
    airframe.step()
    assert airframe.get(props.AP_NG_CMD_LIM) == 2.0
    assert airframe.get(props.AP_BANK_CMD_LIM) == math.radians(80.0)
    assert airframe.get(props.AP_THRUST_CMD_LIM) == 125.0
    ap.command(-5.0, math.radians(-120.0), -10.0)
    airframe.step()
    assert airframe.get(props.AP_NG_CMD_LIM) == -1.5
    assert airframe.get(props.AP_BANK_CMD_LIM) == -math.radians(80.0)
    assert airframe.get(props.AP_THROTTLE_CMD) == 0.0


def test_achieved_load_factor_includes_thrust_normal_to_velocity():
    airframe = Airframe()
    trim = airframe.trim(40.0)
    ap = Autopilot(airframe)
    n, _, thrust = ap.achieved()
    expected = (trim.lift_n + thrust * math.sin(math.radians(trim.alpha_deg))) / trim.weight_n
    assert n == pytest.approx(expected, rel=1e-6)
    assert n == pytest.approx(1.0, abs=1e-3)   # level flight: all of it balances the weight
    assert thrust == pytest.approx(trim.thrust_n, rel=1e-9)


def test_command_line_json_and_output_folder(tmp_path, capsys):
    import argparse
    parser = argparse.ArgumentParser()
    apt_command.configure_parser(parser)
    out = tmp_path / "ap"
    args = parser.parse_args(["--speed", "55", "--json", "--out", str(out)])
    assert apt_command.run_command(args) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["channel"] for r in rows} == {"ng", "bank", "thrust"}
    for r in rows:
        assert r["speed_mps"] == 55.0
        for key in ("from", "to", "rise_time_s", "overshoot_pct", "settling_time_s",
                    "steady_error", "max_abs_beta_deg"):
            assert isinstance(r[key], float)
    assert {p.name for p in out.iterdir()} >= {"steps.json", "manoeuvres.json", "report.md",
                                               "autopilot_ng.png", "autopilot_bank.png"}
    from uavform.sim.atomic import OutputError
    with pytest.raises(OutputError):
        apt_command.run_command(parser.parse_args(["--speed", "55", "--out", str(out)]))


def test_no_plots_writes_the_report_without_figures(tmp_path, capsys):
    """``--no-plots`` skips every figure: the output folder and the ``--report`` file keep
    their tables and name no image."""
    import argparse
    parser = argparse.ArgumentParser()
    apt_command.configure_parser(parser)
    out, report = tmp_path / "ap", tmp_path / "notes" / "autopilot.md"
    args = parser.parse_args(["--speed", "55", "--out", str(out), "--report", str(report), "--no-plots"])
    assert apt_command.run_command(args) == 0
    assert sorted(p.name for p in out.iterdir()) == ["manoeuvres.json", "report.md", "steps.json"]
    assert sorted(p.name for p in report.parent.iterdir()) == ["autopilot.md"]
    for text in ((out / "report.md").read_text(), report.read_text()):
        assert "| ng | 55 |" in text and "![" not in text and "## Figures" not in text
