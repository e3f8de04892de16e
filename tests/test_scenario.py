"""The scenario loader: the paper files load as printed, and every invalid file raises an
InputError naming the file, the field and what was expected."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PAPER_FILES, paper_dict, write_yaml
from uavform.errors import InputError
from uavform.config.scenario import load_scenario


@pytest.mark.parametrize("name", sorted(PAPER_FILES))
def test_paper_files_load_with_the_section_v_values(name):
    sc = load_scenario(PAPER_FILES[name])
    assert sc.n_uav == 4
    np.testing.assert_array_equal(sc.initial_positions()[:, 2], [70, 80, 90, 95])
    np.testing.assert_array_equal(np.linalg.norm(sc.initial_velocities(), axis=1), [40, 50, 60, 70])
    np.testing.assert_array_equal(sc.offsets(), [[0, -100, 1], [100, 0, 1], [-100, 0, 1], [0, 100, 1]])
    assert sc.reference_mask().tolist() == [True, False, False, False]
    w = sc.weights
    assert (w.w_p, w.w_v, w.w_c, w.w_tp, w.w_tv) == (0.08, 2.0, 2.0, 0.04, 1.0)
    assert (sc.radii.uav_m, sc.radii.detection_m, sc.radii.safe_m) == (1.5, 100.0, 30.0)


def _set(path, value):
    """A mutation setting data[path...] = value (path items: keys and list indexes)."""
    def mutate(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return mutate


def _delete(path):
    def mutate(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return mutate


def _duplicate_id(data):
    data["uavs"][2]["id"] = data["uavs"][1]["id"]


def _uav_inside_uav(data):
    p = data["uavs"][0]["position_m"]
    data["uavs"][1]["position_m"] = [p[0] + 1.0, p[1] + 2.0, p[2]]  # 2.24 m < 2r = 3 m


def _uav_inside_obstacle(data):
    p = data["uavs"][2]["position_m"]
    data["obstacles"][0]["center_m"] = [p[0] + 16.0, p[1], p[2]]  # 16 m < r + r_1 = 16.5 m


def _obstacle_above_uav(data):
    """20 m above a UAV: clear in 3-D, but inside the collision cylinder the horizontal
    reading uses, where the law is undefined."""
    p = data["uavs"][0]["position_m"]
    data["obstacles"][0]["center_m"] = [p[0], p[1], p[2] + 20.0]
    data["readings"]["avoidance_distance"] = "horizontal"


def _directed_laplacian(data):
    lap = [[1, -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]]
    lap[0] = [1, 0, -1, 0]  # 1 listens to 3, 3 does not listen to 1
    data["graph"] = {"laplacian": [[float(x) for x in row] for row in lap]}


def _weakly_connected_laplacian(data):
    """Connected, but lambda_2 ~ 1e-12 fails (21): w_v^2 e^2 < 2 w_p w_c e for small e."""
    eps = 1e-12
    data["graph"] = {"laplacian": [[eps, -eps, 0, 0], [-eps, 1 + eps, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]]}


def _long_run(turbulence_hold_s=None, **timing):
    """A 10 h run (the longest plausible) with the given timing and gust hold."""
    def mutate(data):
        data["timing"].update(duration_s=36000.0, **timing)
        if turbulence_hold_s is not None:
            data["gust"]["turbulence_hold_s"] = turbulence_hold_s
    return mutate


CASES = {
    "unknown top-level key": (_set(["colour"], "red"), "colour"),
    "unknown nested key": (_set(["uavs", 0, "colour"], "red"), "uavs[0].colour"),
    "unknown readings value": (_set(["readings", "tangent_side"], "left"), "readings.tangent_side"),
    "missing section": (_delete(["weights"]), "weights"),
    "missing field": (_delete(["uavs", 3, "speed_mps"]), "uavs[3].speed_mps"),
    "string for a number": (_set(["uavs", 1, "speed_mps"], "fast"), "uavs[1].speed_mps"),
    "numeric string": (_set(["weights", "w_p"], "0.08"), "weights.w_p"),
    "bool for a number": (_set(["radii", "uav_m"], True), "radii.uav_m"),
    "float for an int": (_set(["seed"], 1.5), "seed"),
    "list for a section": (_set(["weights"], [1, 2]), "weights"),
    "null section": (_set(["limits"], None), "limits"),
    "2-vector position": (_set(["uavs", 1, "position_m"], [0.0, 1.0]), "uavs[1].position_m"),
    "NaN position": (_set(["uavs", 0, "position_m"], [0.0, float("nan"), 70.0]), "uavs[0].position_m[1]"),
    "inf weight": (_set(["weights", "w_v"], float("inf")), "weights.w_v"),
    "position beyond 1e7 m": (_set(["uavs", 0, "position_m"], [1e308, 0.0, 70.0]), "uavs[0].position_m[0]"),
    "huge obstacle radius": (_set(["obstacles", 0, "radius_m"], 1e308), "obstacles[0].radius_m"),
    "negative speed": (_set(["uavs", 0, "speed_mps"], -40.0), "uavs[0].speed_mps"),
    "zero UAV radius": (_set(["radii", "uav_m"], 0.0), "radii.uav_m"),
    "negative obstacle radius": (_set(["obstacles", 0, "radius_m"], -15.0), "obstacles[0].radius_m"),
    "bank beyond 90 deg": (_set(["limits", "bank_max_deg"], 95.0), "limits.bank_max_deg"),
    "turbulence in knots (renamed)": (_set(["turbulence"], {"w20_kt": 15.0}), "turbulence"),
    "vertical flight path": (_set(["uavs", 0, "gamma_deg"], 90.0), "uavs[0].gamma_deg"),
    "negative seed": (_set(["seed"], -1), "seed"),
    "no UAVs": (_set(["uavs"], []), "uavs"),
    "empty name": (_set(["name"], ""), "name"),
    "UAV underground": (_set(["uavs", 2, "position_m"], [0.0, 60.0, -5.0]), "uavs[2].position_m"),
    "disconnected graph": (_set(["graph", "edges"], [[1, 2], [3, 4]]), "graph"),
    "edge to an unknown UAV": (_set(["graph", "edges"], [[1, 2], [2, 3], [3, 9]]), "graph.edges[2]"),
    "self-loop": (_set(["graph", "edges"], [[1, 2], [2, 3], [3, 4], [4, 4]]), "graph.edges[3]"),
    "repeated edge": (_set(["graph", "edges"], [[1, 2], [2, 3], [3, 4], [2, 1]]), "graph.edges[3]"),
    "edges and laplacian": (_set(["graph", "laplacian"], [[0.0]]), "graph"),
    "neither edges nor laplacian": (_set(["graph"], {}), "graph"),
    "directed Laplacian": (_directed_laplacian, "graph.laplacian"),
    "Laplacian of the wrong size": (_set(["graph"], {"laplacian": [[1.0, -1.0], [-1.0, 1.0]]}), "graph.laplacian"),
    "Laplacian with a positive off-diagonal": (
        _set(["graph"], {"laplacian": [[1.0, 1.0, -2.0, 0.0], [1.0, 0.0, 0.0, -1.0],
                                       [-2.0, 0.0, 2.0, 0.0], [0.0, -1.0, 0.0, 1.0]]}), "graph.laplacian"),
    "three offsets for four UAVs": (_set(["formation_offsets_m"], [[0.0, 0.0, 0.0]] * 3), "formation_offsets_m"),
    "reference access to an unknown UAV": (_set(["reference", "access"], [7]), "reference.access[0]"),
    "no reference access": (_set(["reference", "access"], []), "reference.access"),
    "duplicate UAV ids": (_duplicate_id, "uavs"),
    "UAV inside a UAV's collision region": (_uav_inside_uav, "uavs[1].position_m"),
    "UAV inside an obstacle's collision region": (_uav_inside_obstacle, "obstacles[0]"),
    "UAV inside the horizontal collision cylinder": (_obstacle_above_uav, "obstacles[0]"),
    "overlapping obstacles": (_set(["obstacles"], [{"center_m": [5000.0, 0.0, 80.0], "radius_m": 15.0},
                                                    {"center_m": [5010.0, 0.0, 80.0], "radius_m": 10.0}]),
                              "obstacles[1]"),
    "weights violating (21)": (_set(["weights", "w_v"], 0.7), "weights"),
    "weakly connected graph violating (21)": (_weakly_connected_laplacian, "weights"),
    "infinite law gains": (_set(["weights", "w_c"], 1e-200), "weights.w_c"),
    "n_g_min above n_g_max": (_set(["limits", "n_g_min"], 3.0), "limits.n_g_min"),
    "thrust_min above thrust_max": (_set(["limits", "thrust_min_n"], 130.0), "limits.thrust_min_n"),
    "detection radius inside the UAV": (_set(["radii", "detection_m"], 1.0), "radii.detection_m"),
    "integration step above the guidance period": (_set(["timing", "integration_step_s"], 0.1),
                                                   "timing.integration_step_s"),
    # the run-size guards, with every value inside its plausible range
    "too many integration steps": (_long_run(integration_step_s=1e-4), "timing.integration_step_s"),
    "too many guidance ticks": (_long_run(guidance_rate_hz=200.0, integration_step_s=0.005), "timing"),
    "too many turbulence samples": (_long_run(turbulence_hold_s=0.001), "gust.turbulence_hold_s"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_invalid_scenario_raises_input_error_naming_file_and_field(case, tmp_path):
    mutate, field = CASES[case]
    data = paper_dict("paper_a")
    mutate(data)
    path = write_yaml(tmp_path / "bad.yaml", data)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    err = info.value
    assert err.file == str(path) and err.field == field
    assert str(path) in str(err) and f"'{field}'" in str(err) and err.expected in str(err)


def test_weights_just_satisfying_21_load(tmp_path):
    """Smallest nonzero eigenvalue of (68): 2 - sqrt(2); (21) needs w_v^2 > 2 w_p w_c / e = 0.546."""
    data = paper_dict()
    data["weights"]["w_v"] = 0.75
    assert load_scenario(write_yaml(tmp_path / "ok.yaml", data)).weights.w_v == 0.75


def test_huge_weights_load_or_fail_cleanly(tmp_path):
    """(21) holds for a huge w_v; 1e200**2 raises OverflowError in Python, so the loader
    must not square it unguarded, and rejects weights whose square the law cannot use."""
    data = paper_dict()
    data["weights"]["w_v"] = 1e150
    assert load_scenario(write_yaml(tmp_path / "ok.yaml", data)).weights.w_v == 1e150
    data["weights"]["w_v"] = 1e200
    with pytest.raises(InputError) as info:
        load_scenario(write_yaml(tmp_path / "bad.yaml", data))
    assert info.value.field == "weights.w_v"


@pytest.mark.parametrize("text,where", [
    ("name: [unclosed\n", "line"),
    ("name: a\n  bad: indent\n", "line"),
    ("\tname: tab\n", "line"),
    ("name: 2020-13-45\n", "YAML"),  # PyYAML raises ValueError on an impossible date
    ("seed: 1\nseed: 2\n", "seed"),  # a repeated key would silently drop one value
    pytest.param("a: " + "[" * 600 + "]" * 600 + "\n", "YAML", id="deep-nesting"),  # RecursionError
])
def test_malformed_yaml(text, where, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.field == "<file>" and str(path) in str(info.value) and where in info.value.expected


@pytest.mark.parametrize("text", ["", "- 1\n- 2\n", "just a string\n", "42\n"])
def test_top_level_must_be_a_mapping(text, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.field == "<top level>" and str(path) in str(info.value)


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.field == "<file>" and str(path) in str(info.value)


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(InputError) as info:
        load_scenario(tmp_path)
    assert info.value.field == "<file>"


def test_binary_file(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.field == "<file>"


def test_with_changes_revalidates_and_names_the_source(paper_a):
    with pytest.raises(InputError) as info:
        paper_a.with_changes("study grid point 3", weights={"w_v": 0.1})
    assert info.value.file == "study grid point 3" and info.value.field == "weights"
