"""The law interface: a scenario names its law, params are validated by the law, the run
records both, and a law sees only what its UAVs can: objects within the sensor range,
neighbours over the graph's links, the reference where it has access."""

from __future__ import annotations

import json

import numpy as np
import pytest

import law_probes
from conftest import paper_dict, write_yaml
from uavform import load_scenario, simulate
from uavform.config.scenario import scenario_from_dict
from uavform.errors import InputError
from uavform.laws import ConsensusAPF, LawInput, LimitAware, WangXin2013, get_law, law_names, law_record


def with_law(data: dict, name: str, params: dict | None = None) -> dict:
    data["law"] = {"name": name, "params": params or {}}
    return data


def test_an_absent_law_section_is_the_papers_law(paper_a):
    assert paper_a.law.name == "wang_xin_2013" and paper_a.law.params == {}
    assert get_law(paper_a.law.name) is WangXin2013
    assert law_record(paper_a) == {"name": "wang_xin_2013", "params": {"drop_silent_after_s": None}}


def test_built_in_laws_by_short_name():
    assert {"wang_xin_2013", "limit_aware", "consensus_apf"} <= set(law_names())
    assert get_law("limit_aware") is LimitAware and get_law("consensus_apf") is ConsensusAPF


@pytest.mark.parametrize("name,says", [
    ("no_such_law", "a built-in law"),
    ("no_such_module_xyz:Law", "cannot import module 'no_such_module_xyz'"),
    ("law_probes:Missing", "has no 'Missing'"),
    ("law_probes:NotALaw", "is not a law class"),
    ("law_probes:not_a_class", "is not a law class"),
])
def test_a_law_that_cannot_be_found_is_one_line_naming_it(tmp_path, name, says):
    path = write_yaml(tmp_path / "s.yaml", with_law(paper_dict(), name))
    with pytest.raises(InputError) as info:
        load_scenario(path)
    message = str(info.value)
    assert info.value.field == "law.name" and says in message and "\n" not in message
    assert message.startswith(str(path))


@pytest.mark.parametrize("name,params,field", [
    ("limit_aware", {"clearance_m": -1.0}, "law.params.clearance_m"),
    ("limit_aware", {"clearence_m": 10.0}, "law.params.clearence_m"),
    ("limit_aware", {"speed_floor_mps": 90.0}, "law.params"),  # above the ceiling
    ("wang_xin_2013", {"gain": 1.0}, "law.params.gain"),  # its interpretations are the readings
    ("consensus_apf", {"eta": "strong"}, "law.params.eta"),
    ("law_probes:Tuned", {"gain": "high"}, "law.params.gain"),
])
def test_params_are_validated_by_the_law_with_the_field_path(tmp_path, name, params, field):
    with pytest.raises(InputError) as info:
        load_scenario(write_yaml(tmp_path / "s.yaml", with_law(paper_dict(), name, params)))
    assert info.value.field == field and "\n" not in str(info.value)


def test_a_sensor_range_shorter_than_the_detection_radius_is_refused(tmp_path):
    data = paper_dict()
    data["radii"]["sensor_range_m"] = 50.0
    with pytest.raises(InputError) as info:
        load_scenario(write_yaml(tmp_path / "s.yaml", data))
    assert info.value.field == "radii.sensor_range_m"


def test_the_run_records_law_params_and_sensor_range(tmp_path):
    data = with_law(paper_dict(), "law_probes:Tuned", {"gain": 0.5})
    data["timing"]["duration_s"] = 0.5
    data["radii"]["sensor_range_m"] = 150.0
    sc = scenario_from_dict(data)
    simulate(sc, "double-integrator").save(tmp_path / "run", plots=False)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["law"] == {"name": "law_probes:Tuned", "params": {"gain": 0.5}}
    assert metrics["sensor_range_m"] == 150.0
    resolved = load_scenario(tmp_path / "run" / "scenario.yaml")  # the run folder re-flies the same law
    assert resolved.law == sc.law and resolved.sensor_range_m() == 150.0


def _recorded_flight(data: dict, level: str = "double-integrator"):
    sc = scenario_from_dict(with_law(data, "law_probes:Recorder"))
    result = simulate(sc, level)
    return sc, result.history, list(law_probes.RECORDED)


def _uavs_converging():
    """Two UAVs flying at each other from 400 m apart across one obstacle's side."""
    data = paper_dict()
    data["uavs"] = [{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": 50.0},
                    {"id": 2, "position_m": [400.0, 30.0, 80.0], "speed_mps": 50.0, "chi_deg": 180.0}]
    data["graph"] = {"edges": [[1, 2]]}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0], [0.0, 100.0, 0.0]]
    data["reference"] = {"start_m": [0.0, 0.0, 80.0], "velocity_mps": [50.0, 0.0, 0.0], "access": [1]}
    data["obstacles"] = [{"center_m": [200.0, -60.0, 80.0], "radius_m": 10.0}]
    data["timing"]["duration_s"] = 5.0
    return data


@pytest.mark.parametrize("sensor_range", [None, 160.0])
def test_a_law_sees_an_object_only_within_the_sensor_range(sensor_range):
    data = _uavs_converging()
    data["radii"]["sensor_range_m"] = sensor_range
    sc, hist, inputs = _recorded_flight(data)
    reach = sc.sensor_range_m() + np.array([1.5, 1.5, 10.0])  # from each object's surface
    assert len(inputs) == len(hist["t"])
    seen_anything = False
    for k, inp in enumerate(inputs):
        true = hist["distance"][k]  # the simulation's own centre distances
        expected = (true <= reach[None, :]) & ~np.eye(2, 3, dtype=bool)
        np.testing.assert_array_equal(inp.visible, expected)
        np.testing.assert_array_equal(hist["in_detection"][k], expected)
        assert np.isnan(inp.object_p[~inp.visible]).all() and np.isnan(inp.object_v[~inp.visible]).all()
        assert np.isfinite(inp.object_p[inp.visible]).all()
        seen_anything |= inp.visible.any()
    assert seen_anything
    # a longer sensor shows the obstacle earlier than the paper's R does
    first = np.flatnonzero(hist["in_detection"][:, 0, 2])[0]
    assert hist["distance"][first, 0, 2] <= reach[2] < hist["distance"][first - 1, 0, 2]


def test_a_law_knows_its_neighbours_and_the_reference_only_where_it_may():
    """paper_a's path graph 1-2-3-4, reference with UAV 1; perfect links: exact views."""
    sc, hist, inputs = _recorded_flight(paper_dict() | {"timing": {**paper_dict()["timing"], "duration_s": 0.2}})
    inp = inputs[-1]
    lap = sc.laplacian()
    knows = (lap < 0) | np.eye(4, dtype=bool)
    assert inp.exact_links
    assert np.isnan(inp.neighbour_p[~knows]).all() and np.isnan(inp.neighbour_v[~knows]).all()
    np.testing.assert_array_equal(inp.neighbour_p[knows], np.broadcast_to(inp.p, (4, 4, 3))[knows])
    assert np.isfinite(inp.reference_p[0]).all() and np.isnan(inp.reference_p[1:]).all()
    np.testing.assert_allclose(inp.reference_p[0], np.array(sc.reference.start_m) + np.array(sc.reference.velocity_mps) * inp.t)
    np.testing.assert_array_equal(inp.p, hist["p"][-1])  # exact navigation: the true state


def test_a_law_sees_its_neighbours_over_the_modelled_links():
    data = paper_dict()
    data["timing"]["duration_s"] = 1.0
    data["communication"] = {"enabled": True, "update_rate_hz": 5.0, "latency_s": 0.3}
    sc, hist, inputs = _recorded_flight(data)
    inp = inputs[-1]  # t = 1.0: the newest message from a neighbour was sent at 0.6 s
    assert not inp.exact_links
    k = int(np.flatnonzero(np.isclose(hist["t"], 0.6))[0])
    np.testing.assert_allclose(inp.neighbour_p[0, 1], hist["p"][k, 1])
    assert np.isnan(inp.neighbour_p[0, 2]).all()


def test_law_input_exact_is_the_pipelines_perfect_information(paper_a):
    p, v = paper_a.initial_positions(), paper_a.initial_velocities()
    inp = LawInput.exact(paper_a, p, v, 3.0)
    assert inp.t == 3.0 and inp.exact_links and inp.n == 4
    np.testing.assert_array_equal(inp.airspeed, np.linalg.norm(v, axis=1))  # still air
    assert inp.visible.sum() == 0  # the paper's start: nobody within 100 m of another's surface
