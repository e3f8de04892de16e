"""The hot paths' shortcuts give the reference path's floats, bit for bit.

Each shortcut of the per-tick code (benchmarks/run.py measures them) is checked against
the longer computation it replaces, at states a run reaches, with exact equality: the
paper's law must keep its histories to the bit (test_reference_histories.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavform.config.scenario import load_scenario
from uavform.guidance.inverse_map import AirframeConstants, ControlCommand, drag, drag_coefficients, flight_angles, saturate
from uavform.guidance.wind import GustField
from uavform.plants.base import Command
from uavform.plants.point_mass import PointMass

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
finite = st.floats(-80.0, 80.0, allow_nan=False)
LIMITS = load_scenario(SCENARIOS / "paper_a.yaml").limits.to_control_limits()


@pytest.fixture(scope="module")
def paper_b():
    return load_scenario(SCENARIOS / "paper_b.yaml")  # gusts on: the wind terms are not zero


@settings(max_examples=50, deadline=None)
@given(arrays(float, (5, 3), elements=finite))
def test_flight_angle_speed_is_numpys_norm(v):
    assert np.array_equal(flight_angles(v)[0], np.linalg.norm(v, axis=-1))


@settings(max_examples=50, deadline=None)
@given(arrays(float, 6, elements=st.floats(0.0, 90.0)), arrays(float, 6, elements=st.floats(-2.0, 3.0)))
def test_drag_plain_quotient_is_the_masked_one(airspeed, n_g):
    params = AirframeConstants()
    c0, c1 = drag_coefficients(params)
    with np.errstate(over="ignore"):  # subnormal airspeeds overflow the quotient to inf, as intended
        va2 = np.square(airspeed)
        masked = c0 * va2 + np.divide(c1 * np.square(n_g), va2, out=np.full_like(va2, np.inf), where=va2 > 0)
        got = drag(airspeed, n_g, params)
    assert np.array_equal(got, masked)
    assert np.isinf(got[airspeed == 0]).all()


@settings(max_examples=50, deadline=None)
@given(arrays(float, (3, 7), elements=st.floats(-400.0, 400.0)))
def test_saturation_flags_are_the_stacked_comparisons(values):
    limits = LIMITS
    cmd = saturate(ControlCommand(values[0] / 100, values[1] / 100, values[2]), limits)
    assert np.array_equal(cmd.saturated, np.stack([cmd.n_g != values[0] / 100, cmd.phi_rad != values[1] / 100,
                                                   cmd.thrust_n != values[2]], axis=-1))


def test_point_mass_shortcuts_are_its_equations(paper_b):
    """state()'s velocity from the cached unit vectors is velocity() itself, and a stage of
    the derivatives with the trigonometry passed in is the one that computes it."""
    plant = PointMass(paper_b, GustField(paper_b.gust, paper_b.n_uav, 1))
    n = paper_b.n_uav
    cmd = Command(np.zeros((n, 3)), np.full(n, 1.3), np.full(n, 0.4), np.full(n, 60.0))
    for k in range(5):
        assert plant.advance(cmd, 0.05 * k, 0.05) is None
    assert np.array_equal(plant.state().v, plant.velocity())
    y = np.vstack([plant.p.T, plant.speed, plant.gamma, plant.chi])
    wind_along = plant.state().extras["wind_along_mps"]
    trig = plant._trigonometry(y)
    assert np.array_equal(trig, [np.cos(y[4]), np.cos(y[5]), np.sin(y[5]), np.sin(y[4])])
    assert np.array_equal(plant._unit_of(trig), plant._unit_velocity(np.cos(y[4:6]), np.sin(y[4:6])))
    passed = plant._derivatives(y, wind_along, np.empty_like(y), trig)
    assert np.array_equal(passed, plant._derivatives(y, wind_along, np.empty_like(y)))
    # the buffered evaluation is (4) and (66) as printed, operation for operation
    (cg, cc), (sg, sc), speed = np.cos(y[4:6]), np.sin(y[4:6]), y[3]
    va2 = np.square(speed - wind_along)
    drag_n = plant._drag_c0 * va2 + plant._c1_n_g2 / va2
    v_h = speed * cg
    printed = np.stack([v_h * cc, v_h * sc, speed * sg, (plant._thrust - drag_n) / plant._mass - plant._g * sg,
                        plant._g / speed * (plant._n_cos_phi - cg), plant._lateral / v_h])
    assert np.array_equal(passed, printed)
    assert np.isfinite(passed).all() and np.any(passed[3] != 0.0)


def test_jsbsim_wind_at_the_read_altitudes_is_the_wind_at_fresh_reads(paper_b):
    from uavform.plants.jsbsim import properties as props
    from uavform.plants.jsbsim.plant import JSBSimPlant
    sc = paper_b
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, 1), 1)
    n = sc.n_uav
    cmd = Command(np.zeros((n, 3)), np.ones(n), np.zeros(n), np.full(n, 30.0))
    assert plant.advance(cmd, 0.0, 0.05) is None
    plant.state()  # caches the altitudes

    def wind_set(t):
        plant._set_wind(t)
        return [tuple(a.airframe.get(p) for p in (props.WIND_NORTH, props.WIND_EAST, props.WIND_DOWN))
                for a in plant.aircraft]

    cached = wind_set(3.0)
    plant._altitude_m = None  # the reference path: read every altitude afresh
    assert wind_set(3.0) == cached
    assert any(w != 0.0 for row in cached for w in row)


def test_jsbsim_winds_on_floats_are_the_vector_times_the_unit_factors(paper_b):
    """The wind the 6-DOF plant writes, formed on floats, is the array formula's to the bit:
    GustField.vector (n, 3) times the [north, east, -down] factors, at tick times across many
    hold intervals, at the altitudes read, and with the gust off (its signed zeros too)."""
    from uavform.plants.jsbsim.plant import JSBSimPlant
    sc = paper_b
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, 1), 1)
    n = sc.n_uav
    cmd = Command(np.zeros((n, 3)), np.ones(n), np.zeros(n), np.full(n, 30.0))
    assert plant.advance(cmd, 0.0, 0.05) is None
    plant.state()
    altitude = plant._altitude_m
    calm = GustField(sc.gust.model_copy(update={"enabled": False}), n, 1)
    for k in range(400):
        t = 0.05 * k
        for wind in (plant.wind, calm):
            plant.wind = wind
            expected = (wind.vector(t, altitude) * plant._wind_to_jsbsim).tolist()
            got = plant._winds(t)
            assert np.array(got).tobytes() == np.array(expected).tobytes()
    plant.wind = calm
    assert np.signbit(np.array(plant._winds(0.0))[:, 2]).all()  # 0 up x the negative down factor: -0.0


def test_jsbsim_states_of_many_plants_are_each_plants_own_state(paper_b):
    """Lockstep's states of all its plants at once (one conversion, the wind-axis bank of every
    row by the array formula) are each plant's own state() to the bit, the stacked positions
    and velocities too; a plant with an aircraft not read since its step is asked itself."""
    from uavform.plants.jsbsim.plant import JSBSimPlant, states_of
    sc = paper_b
    n = sc.n_uav
    plants = [JSBSimPlant(sc, GustField(sc.gust, n, seed), seed) for seed in (1, 2, 3)]
    for k in range(12):
        for j, plant in enumerate(plants):
            cmd = Command(np.zeros((n, 3)), np.full(n, 1.0 + 0.02 * j), np.full(n, 0.1 * k - 0.4), np.full(n, 30.0))
            assert plant.advance(cmd, 0.05 * k, 0.05) is None
    own = [plant.state() for plant in plants]
    altitudes = [plant._altitude_m.copy() for plant in plants]

    def bits(state):
        return [state.p.tobytes(), state.v.tobytes(), *((name, value.tobytes()) for name, value in state.extras.items())]

    for factors in (None, np.concatenate([plant._raw_to_si_flat for plant in plants])):
        states, p, v = states_of(plants, factors)
        assert [bits(st) for st in states] == [bits(st) for st in own]
        assert p.tobytes() == np.array([st.p for st in own]).tobytes() and p.shape == (3, n, 3)
        assert v.tobytes() == np.array([st.v for st in own]).tobytes()
        assert [plant._altitude_m.tobytes() for plant in plants] == [a.tobytes() for a in altitudes]
    assert np.ptp(p[:, :, 2]) > 0 and np.any(states[0].extras["phi_achieved"] != states[1].extras["phi_achieved"])
    plants[1]._rows[2] = None  # read afresh by its own state()
    states, p, _ = states_of(plants)
    assert [bits(st) for st in states] == [bits(st) for st in own]


def test_jsbsim_state_is_the_value_by_value_conversion_of_fresh_reads(paper_b):
    """state() converts the rows read after each aircraft's steps with one subtraction and one
    product: the positions, velocities and logged extras of reading and converting each value."""
    from uavform.plants.jsbsim import properties as props
    from uavform.plants.jsbsim.autopilot import wind_axis_bank
    from uavform.plants.jsbsim.plant import ORIGIN_LAT_RAD, JSBSimPlant
    sc = paper_b
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, 1), 1)
    n = sc.n_uav
    cmd = Command(np.zeros((n, 3)), np.full(n, 1.1), np.full(n, 0.3), np.full(n, 30.0))
    for k in range(3):
        assert plant.advance(cmd, 0.05 * k, 0.05) is None
    state = plant.state()
    r = plant.radius_m
    for i, a in enumerate(a.airframe for a in plant.aircraft):
        raw = lambda prop: a.node(prop).get_double_value()  # noqa: E731
        assert state.p[i].tolist() == [(raw(props.LATITUDE_GC) - ORIGIN_LAT_RAD) * r,
                                       raw(props.LONGITUDE_RAD) * (r * np.cos(ORIGIN_LAT_RAD)), a.get(props.ALTITUDE)]
        assert state.v[i].tolist() == [a.get(props.V_NORTH), a.get(props.V_EAST), -a.get(props.V_DOWN)]
        alpha, beta, theta, phi = (a.get(p) for p in (props.ALPHA, props.BETA, props.THETA, props.PHI))
        expected = {"n_g_achieved": a.get(props.AP_NG_ACHIEVED), "thrust_achieved": a.get(props.AP_THRUST_ACHIEVED),
                    "alpha": alpha, "beta": beta, "theta": theta, "euler_phi": phi,
                    "airspeed_mps": a.get(props.AIRSPEED),
                    "phi_achieved": float(wind_axis_bank(np.array([alpha]), np.array([beta]), np.array([theta]),
                                                         np.array([phi]))[0])}
        assert {name: float(values[i]) for name, values in state.extras.items()} == expected
    assert np.any(state.extras["phi_achieved"] != 0.0)


@settings(max_examples=50, deadline=None)
@given(arrays(float, (7, 4), elements=st.floats(-3.2, 3.2)))
def test_wind_axis_bank_of_rows_is_the_array_formula(angles):
    from uavform.plants.jsbsim.autopilot import wind_axis_bank, wind_axis_bank_of_rows
    assert np.array_equal(wind_axis_bank_of_rows(angles), wind_axis_bank(*angles.T))


SPECIAL = st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1.0, np.nextafter(1.0, 0.0), np.radians(89.0),
                           -np.radians(89.0), np.nextafter(np.radians(89.0), 0.0), np.nextafter(-np.radians(89.0), 0.0),
                           np.inf, -np.inf, np.nan, 1e308, -1e308, 50.0, -3.0])


@settings(max_examples=300, deadline=None)
@given(arrays(float, (6, 3), elements=st.one_of(SPECIAL, st.floats(-100.0, 100.0))))
def test_point_mass_envelope_bounds_are_the_strict_test(y):
    from uavform.plants.point_mass import _HIGH, _LOW, MAX_ABS_GAMMA_RAD, MIN_SPEED_MPS
    with np.errstate(invalid="ignore"):
        strict = (np.isfinite(y).all() and (y[2] > 0).all() and (y[3] >= MIN_SPEED_MPS).all()
                  and (np.abs(y[4]) < MAX_ABS_GAMMA_RAD).all())
        assert bool((y >= _LOW).all() and (y <= _HIGH).all()) == bool(strict)


@settings(max_examples=300, deadline=None)
@given(arrays(float, (3, 3), elements=st.one_of(SPECIAL, st.floats(-1e308, 1e308))),
       arrays(float, (3, 3), elements=st.one_of(SPECIAL, st.floats(-1e308, 1e308))))
def test_kinematic_fault_common_case_is_the_full_test(p, v):
    from uavform.plants.base import kinematic_fault
    full = np.isfinite(p).all() and np.isfinite(v).all() and (p[:, 2] > 0.0).all()
    with np.errstate(over="ignore", invalid="ignore"):
        fault = kinematic_fault(p, v, 1.0, [1, 2, 3])
    assert (fault is None) == bool(full)


@settings(max_examples=300, deadline=None)
@given(st.one_of(SPECIAL, st.floats(-4.0, 4.0)), st.one_of(SPECIAL, st.floats(-4.0, 4.0)),
       st.one_of(SPECIAL, st.floats(-400.0, 400.0)))
def test_jsbsim_tick_monitor_chain_is_the_attitude_test(phi, theta, vt_raw):
    """advance's one chained comparison passes exactly when _attitude_fault finds nothing."""
    from uavform.plants.jsbsim import plant as jp
    vt_si = jp.props.AIRSPEED.to_si
    stub = type("Stub", (), {})()
    stub.phi, stub.theta, stub.vt = (lambda: phi), (lambda: theta), (lambda: vt_raw)
    plant = type("P", (), {"aircraft": [stub], "uav_ids": [1], "_vt_si": vt_si})()
    assert jp.within_tick_envelope(phi, theta, vt_raw * vt_si) == (jp.JSBSimPlant._attitude_fault(plant, 0, 1.0) is None)


def test_jsbsim_state_and_angles_are_the_state_and_its_flight_angles(paper_b):
    """The 6-DOF plant's state with its flight angles formed in the bank's pass over the read
    rows is state() and flight_angles(state.v) to the bit, tick after tick; a row that is too
    slow or not finite for the float pass leaves the angles to flight_angles itself."""
    from uavform.guidance.inverse_map import flight_angles
    from uavform.plants.jsbsim.plant import JSBSimPlant, _bank_and_flight_path
    sc = paper_b
    n = sc.n_uav
    plant = JSBSimPlant(sc, GustField(sc.gust, n, 2), 2)

    def bits(state, angles):
        return [state.p.tobytes(), state.v.tobytes(), *((k, x.tobytes()) for k, x in state.extras.items()),
                *(a.tobytes() for a in angles)]

    for k in range(20):
        cmd = Command(np.zeros((n, 3)), np.full(n, 1.1), np.full(n, 0.05 * k - 0.5), np.full(n, 30.0))
        assert plant.advance(cmd, 0.05 * k, 0.05) is None
        state = plant.state()
        assert bits(*plant.state_and_angles()) == bits(state, flight_angles(state.v))
    row = plant._rows[0]
    for v in ((0.0, 0.0, 0.0), (float("nan"), 1.0, 1.0)):
        bank, speeds, sines = _bank_and_flight_path([row, row[:3] + v + row[6:]], plant._v_factors)
        assert speeds is None and bank.shape == (2,)


def test_jsbsim_advance_plants_is_each_plants_own_advance(paper_b):
    """Lockstep's advance of many plants at once (the commands to floats once, one log10 of
    every plant's altitudes) steps each plant as its own advance() does, to the bit: with the
    gust on and off, and for a plant whose motor has failed (its own path)."""
    from types import SimpleNamespace

    from uavform.plants.jsbsim.plant import JSBSimPlant, advance_plants, states_of
    sc = paper_b
    n = sc.n_uav
    calm = sc.gust.model_copy(update={"enabled": False})
    for gust in (sc.gust, calm):
        twins = [[JSBSimPlant(sc, GustField(gust, n, seed), seed) for seed in (1, 2, 3)] for _ in range(2)]
        motor = SimpleNamespace(kind="motor_failure", thrust_fraction=0.5, at_s=0.0)
        for plants in twins:
            assert plants[2].apply_fault(motor, 1)[0]
        together, alone = twins
        states_of(together)
        for plant in alone:
            plant.state()
        for k in range(10):
            n_g = np.array([np.full(n, 1.0 + 0.02 * j) for j in range(3)])
            phi = np.array([np.full(n, 0.1 * k - 0.4 + 0.01 * j) for j in range(3)])
            thrust = np.full((3, n), 30.0)
            assert advance_plants(together, n_g, phi, thrust, 0.05 * k, 0.05) == {}
            for j, plant in enumerate(alone):
                assert plant.advance(Command(np.zeros((n, 3)), n_g[j], phi[j], thrust[j]), 0.05 * k, 0.05) is None
            states_of(together)
            for plant in alone:
                plant.state()
            assert [p._rows for p in together] == [p._rows for p in alone]
        assert together[0]._rows != together[1]._rows
