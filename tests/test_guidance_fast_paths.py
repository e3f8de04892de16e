"""The guidance tick's shortcuts give the floats of the computations they replace, bit for bit.

The paper's law sums a few avoidance pairs in Python floats and many on arrays; it takes the
lines of sight the simulation measured instead of measuring them again; the pipeline hands
it a LawInput whose views are built on first access. Each is compared here with the other
path at crowded states (many pairs in reaction regions, an object straight overhead, a pair
inside a collision region) at n = 4 and n = 64, with sensing and links on and off, under
every reading of the avoidance. Bytes are compared, so a -0.0 for a 0.0 is a difference."""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest

from uavform.config.generators import scaled_scenario
from uavform.config.scenario import load_scenario, scenario_from_dict
from uavform.geometry import ObjectGeometry
from uavform.guidance import elementwise
from uavform.guidance import inverse_map as inverse_map_module
from uavform.guidance.inverse_map import (BANK_BRANCHES, DRAG_AIRSPEEDS, THRUST_DRAG_LOADS, AirframeConstants,
                                          ControlCommand, InverseMap, Saturation, flight_angles)
from uavform.guidance.pipeline import Guidance
from uavform.guidance.wind import GustField
from uavform.laws import LawInput, WangXin2013

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
READINGS = [
    {},
    {"tangent_side": "mirrored"},
    {"tangent_side": "mirrored", "tangent_reference": "heading", "avoidance_distance": "horizontal"},
    {"avoid_uavs": "neighbours", "objects_behind": "ignore"},
]


def crowded(n: int, **changes):
    """paper_b (gusts, two obstacles) with n UAVs on a 30 m grid: every UAV within the 100 m
    detection radius of several others."""
    base = load_scenario(SCENARIOS / "paper_b.yaml").to_dict()
    sc = scenario_from_dict(scaled_scenario(base, n, "grid", "k_nearest", spacing=30.0, start_jitter_m=5.0), f"crowded{n}")
    return sc.with_changes(**changes) if changes else sc


def states(sc, count: int = 3):
    """Jittered initial states; in the first, UAV 1 straight above UAV 0 and UAV 3 inside
    UAV 2's collision region."""
    rng = np.random.default_rng(7)
    p0, v0 = sc.initial_positions(), sc.initial_velocities()
    out = []
    for k in range(count):
        p = p0 + rng.normal(0.0, 8.0, p0.shape)
        v = v0 + rng.normal(0.0, 6.0, v0.shape)
        if k == 0:
            p[1] = p[0] + [0.0, 0.0, 20.0]
            p[3] = p[2] + [1.0, 0.5, 0.0]
        out.append((p, v))
    return out


def same_bytes(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("n", [4, 64])
@pytest.mark.parametrize("readings", READINGS)
@pytest.mark.parametrize("on_collision", ["stop", "continue"])
def test_avoidance_in_floats_is_the_avoidance_on_arrays(n, readings, on_collision):
    sc = crowded(n, readings=readings, faults={"on_collision": on_collision})
    law = WangXin2013(sc)
    acting = 0
    for p, v in states(sc):
        inp = LawInput.exact(sc, p, v)
        law.float_pairs = 0
        on_arrays = law(inp)
        penalty_a, grad_a, in_a, d_a = law.avoidance_terms(p, v)
        law.float_pairs = 10**9
        in_floats = law(inp)
        penalty_f, grad_f, in_f, d_f = law.avoidance_terms(p, v)
        assert same_bytes(on_arrays.accel, in_floats.accel)
        assert same_bytes(on_arrays.avoidance_accel, in_floats.avoidance_accel)
        for a, b in ((penalty_a, penalty_f), (grad_a, grad_f), (in_a, in_f), (d_a, d_f)):
            assert same_bytes(a, b)
        acting += int(np.count_nonzero(grad_a[:, :2]))
    assert acting > n  # the states put many pairs in reaction regions: the sums were exercised


@pytest.mark.parametrize("n", [4, 64])
@pytest.mark.parametrize("information", [{}, {"sensing": {"enabled": True}},
                                         {"communication": {"enabled": True}},
                                         {"sensing": {"enabled": True}, "communication": {"enabled": True}}])
def test_law_on_the_pipelines_input_is_the_law_on_a_plain_input(n, information):
    """The deferred input (with the simulation's sight when objects are exact) against an
    ordinary LawInput of the same fields, on which the law measures everything itself."""
    sc = crowded(n, **information)
    guidance = Guidance(sc, sc.seed)
    wind = GustField(sc.gust, sc.n_uav, sc.seed)
    law = guidance.law
    inputs = []
    guidance.law = lambda inp: inputs.append(inp) or law(inp)
    for k, (p, v) in enumerate(states(sc)):
        t = 0.05 * k
        got = guidance(t, p, v, wind).law
        inp = inputs[-1]
        assert (inp.sight is not None) == (not sc.sensing.enabled)
        plain = LawInput(**{f.name: getattr(inp, f.name) for f in fields(LawInput)})  # no sight
        assert plain.sight is None and replace(inp).sight is None
        reference = law(plain)
        assert same_bytes(law(replace(inp, dt=inp.dt)).accel, reference.accel)
        assert same_bytes(got.accel, reference.accel)
        assert same_bytes(got.avoidance_accel, reference.avoidance_accel)
        assert np.count_nonzero(got.avoidance_accel) > 0
        # the views are the masked arrays the LawInput documents
        linked = (sc.laplacian() < 0) | np.eye(n, dtype=bool)
        assert np.isnan(plain.neighbour_p[~linked]).all() and not np.isnan(plain.neighbour_p[linked]).any()
        assert np.isnan(plain.object_p[~plain.visible]).all() and not np.isnan(plain.object_p[plain.visible]).any()
        access = sc.reference_mask()
        assert np.isnan(plain.reference_v[~access]).all() and not np.isnan(plain.reference_v[access]).any()
        if not sc.communication.enabled:  # the exact reference, p0 + v_ref t as the law's own reference(t)
            ref_p, ref_v = law.reference(t)
            assert all(same_bytes(row, ref_p) for row in plain.reference_p[access])
            assert all(same_bytes(row, ref_v) for row in plain.reference_v[access])


@pytest.mark.parametrize("bank_branch", BANK_BRANCHES)
@pytest.mark.parametrize("drag_airspeed", DRAG_AIRSPEEDS)
@pytest.mark.parametrize("thrust_drag_load", THRUST_DRAG_LOADS)
def test_inverse_map_in_floats_is_the_map_on_arrays(monkeypatch, bank_branch, drag_airspeed, thrust_drag_load):
    """Random demands at n = 4 and 64, with the edge cases: a vertical-plane demand of
    exactly 0 and below, an airspeed of 0 (infinite drag), a per-UAV and a scalar V_w."""
    rng = np.random.default_rng(3)
    mapping = InverseMap(AirframeConstants(), bank_branch, drag_airspeed, thrust_drag_load, (-1.5, 2.0))
    for n in (4, 64):
        for trial in range(20):
            accel = rng.normal(0.0, 15.0, (n, 3))
            v = rng.normal(0.0, 5.0, (n, 3)) + [60.0, 0.0, 0.0]
            accel[0] = [0.0, 0.0, -9.81]  # level flight, no vertical-plane demand at all
            accel[1, 2] = -40.0  # a push-over
            angles = flight_angles(v)
            wind = rng.normal(0.0, 3.0, n) if trial % 2 else 2.5
            if trial % 2:
                wind[2] = angles[0][2]  # airspeed 0
            monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 0)
            on_arrays = mapping(accel, v, wind, angles)
            monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 10**9)
            in_floats = mapping(accel, v, wind, angles)
            for a, b in ((on_arrays.n_g, in_floats.n_g), (on_arrays.phi_rad, in_floats.phi_rad),
                         (on_arrays.thrust_n, in_floats.thrust_n)):
                assert same_bytes(a, b)
            assert np.isfinite(on_arrays.thrust_n).sum() >= n - 1


def test_saturation_of_the_three_stacked_is_the_saturation_of_each():
    """Values beyond, on and within every limit, signed zeros at the thrust's 0 N bound; the
    (1, n) arrays take the path that clips n, phi and T one by one."""
    limits = load_scenario(SCENARIOS / "paper_a.yaml").limits.to_control_limits()
    rng = np.random.default_rng(5)
    edges = [limits.n_g_min, limits.n_g_max, -limits.bank_max_rad, limits.bank_max_rad,
             limits.thrust_min_n, limits.thrust_max_n, 0.0, -0.0]
    saturation = Saturation(limits)
    for n in (8, 64):
        values = rng.normal(0.0, 80.0, (3, n))
        values[:, :len(edges)] = edges
        values[0] /= 20.0
        values[1] /= 40.0
        stacked = saturation(ControlCommand(*values))
        each = saturation(ControlCommand(*values[:, None, :]))
        for a, b in ((stacked.n_g, each.n_g[0]), (stacked.phi_rad, each.phi_rad[0]),
                     (stacked.thrust_n, each.thrust_n[0]), (stacked.saturated, each.saturated[0])):
            assert same_bytes(np.ascontiguousarray(a), b)
        assert stacked.saturated.shape == (n, 3) and stacked.saturated.any() and not stacked.saturated.all()


@pytest.mark.parametrize("n", [4, 64])
@pytest.mark.parametrize("avoidance_distance", ["3d", "horizontal"])
def test_distances_measured_by_axis_are_those_of_the_centres_less_the_positions(n, avoidance_distance):
    """ObjectGeometry.sight subtracts coordinate by coordinate; the plain (n,m,3) difference
    of the centres and positions gives the same hypot arrays, bit for bit, UAVs at the same
    place included."""
    sc = crowded(n, readings={"avoidance_distance": avoidance_distance})
    objects = ObjectGeometry(sc)
    for k, (p, _) in enumerate(states(sc)):
        if k == 1:
            p[2] = p[3]  # the same place: 0 both ways
        rel = objects.centers(p)[None, :, :] - p[:, None, :]
        d_xy = np.hypot(rel[..., 0], rel[..., 1])
        d3 = np.hypot(d_xy, rel[..., 2])
        got = objects.sight(p)
        assert same_bytes(got[0], d_xy) and same_bytes(got[1], d3)
        assert same_bytes(got[2], ((d_xy if avoidance_distance == "horizontal" else d3) <= objects.sensor_radius)
                          & ~np.eye(n, objects.m, dtype=bool))
        assert got[2].any() and not got[2].all()


def test_flight_angles_in_floats_are_the_angles_on_arrays(monkeypatch):
    """Random velocities over six decades of speed, straight up and down, and one UAV below
    the speed for angles (which sends the few-UAV call to the array path)."""
    rng = np.random.default_rng(11)
    for trial in range(200):
        v = rng.normal(0.0, 1.0, (4, 3)) * 10.0 ** rng.uniform(-2, 4, (4, 1))
        if trial == 0:
            v[0], v[1] = [0.0, 0.0, 30.0], [0.0, 0.0, -30.0]
        if trial == 1:
            v[2] = [1e-4, 0.0, 0.0]
        monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 0)
        on_arrays = flight_angles(v)
        monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 10**9)
        in_floats = flight_angles(v)
        for a, b in zip(on_arrays, in_floats):
            assert same_bytes(a, b)
        if trial == 0:
            assert in_floats[2][0] == np.arcsin(1.0) and in_floats[2][1] == -np.arcsin(1.0)


def test_a_float_step_that_would_raise_falls_back_to_numpys_path(monkeypatch):
    """Where Python raises (x / 0, sqrt of a negative) numpy gives inf or NaN: the float paths
    then hand the tick to the array path, whose floats they are compared with."""
    sc = crowded(4)
    law = WangXin2013(sc)
    p, v = states(sc)[1]
    inp = LawInput.exact(sc, p, v)
    law.float_pairs = 0
    expected = law(inp).accel
    law.float_pairs = 10**9

    def raising(*_):
        raise ValueError("math domain error")
    monkeypatch.setattr(elementwise.FLOAT, "sqrt", raising)
    fallen_back = law(inp)
    assert same_bytes(fallen_back.accel, expected) and np.count_nonzero(fallen_back.avoidance_accel) > 0
    mapping = InverseMap(AirframeConstants())
    accel = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, -9.81], [4.0, -3.0, 0.0], [0.5, 0.5, 0.5]])
    monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 0)
    on_arrays = mapping(accel, v, 2.0)
    monkeypatch.setattr(inverse_map_module, "FLOAT_UAVS", 10**9)
    monkeypatch.setattr(InverseMap, "floats", lambda *_: 1.0 / 0.0)
    assert same_bytes(mapping(accel, v, 2.0).thrust_n, on_arrays.thrust_n)


def test_the_wind_asked_again_at_the_same_time_and_altitudes_is_the_wind_computed_afresh():
    """GustField keeps its last speeds for along_track and vector (the guidance and the plant ask
    at the same t and altitudes each tick): the same floats as a fresh field's, and an array
    changed in place, another time or another dtype is computed afresh."""
    sc = load_scenario(SCENARIOS / "paper_a.yaml")
    kept, fresh = GustField(sc.gust, sc.n_uav, 4), GustField(sc.gust, sc.n_uav, 4)
    h = sc.initial_positions()[:, 2].copy()
    unit = np.tile([0.6, 0.8, 0.0], (sc.n_uav, 1))
    for t in (0.0, 0.0, 0.05, 0.05, 0.37):
        assert same_bytes(kept.along_track(t, h, unit), fresh.speed(t, h) * (unit @ fresh.direction))
        assert same_bytes(kept.vector(t, h.copy()), fresh.speed(t, h)[:, None] * fresh.direction)
        h += 0.5 if t else 0.0  # the same array, changed in place
    assert same_bytes(kept.vector(0.37, h.astype(np.float32)), fresh.speed(0.37, h.astype(np.float32))[:, None]
                      * fresh.direction)
