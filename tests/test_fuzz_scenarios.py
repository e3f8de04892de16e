"""Fuzzing the scenario loader with mutated copies of the paper files.

Each example starts from ``paper_a.yaml`` or ``paper_b.yaml`` (with the default communication
and sensing sections written out), applies one to four random mutations (wrong types,
NaN/inf, out-of-range numbers, negative radii, missing and unknown keys, empty lists,
mismatched lengths, disconnected or directed graphs, duplicate UAV ids, UAVs or obstacles
overlapping at the start, limits with min > max, any reading), writes the result as YAML,
sometimes corrupts that text (deleted, inserted or replaced characters, duplicated, swapped
or indented lines, truncation), and loads the file with ``load_scenario``. Every case must
either load, and then satisfy the invariants the loader promises, or raise ``InputError``
naming the file and a field. Any other exception, or a numpy RuntimeWarning, fails.

Counts: 1000 generated cases in the default suite (about 17 s of CPU on one core; some 15 %
load, the rest raise InputError spread over every section, see ``--hypothesis-show-statistics``)
or ``UAVFORM_FUZZ_EXAMPLES``; 10,000 in the ``slow`` test (``pytest -m slow``).
"""

from __future__ import annotations

import datetime
import json
import math
import os
import pickle
import re
import warnings

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from conftest import paper_dict
from uavform.errors import InputError
from uavform.laws import LawInput, WangXin2013
from uavform.config.scenario import Communication, Readings, Scenario, Sensing, load_scenario
from nested import YAML_NOISE, node_at, tree_paths

EXAMPLES = int(os.environ.get("UAVFORM_FUZZ_EXAMPLES", "1000"))
SLOW_EXAMPLES = 10_000

WEIRD = [None, True, False, 0, 1, -1, 7, 0.0, -0.0, 1.5, -1e-9, 1e-300, 5e-324, math.nan, math.inf,
         -math.inf, 1e308, -1e308, 2**64, -(2**63), "", "x", "1.0", "nan", [], [0.0], [0.0, 0.0, 0.0],
         [1, 2, 3, 4], [[1, 2]], {}, {"a": 1}, datetime.date(2020, 1, 1)]
UNKNOWN_KEYS = ("colour", "speed", "Id", "w_x", "edge", "uav")
FACTORS = [-1.0, 0.0, 1e-300, 1e-6, 0.5, 0.999, 1.001, 2.0, 1e6, 1e300]
# the paper files plus the optional sections they omit, written out, so that those get mutated too
BASES = {name: {**paper_dict(name), "communication": Communication().model_dump(), "sensing": Sensing().model_dump()}
         for name in ("paper_a", "paper_b")}
READING_CHOICES = {name: list(field.annotation.__args__) for name, field in Readings.model_fields.items()}


def _containers(data, kind):
    return [p for p in [()] + list(tree_paths(data)) if isinstance(node_at(data, p), kind)]


def _uav_list(data):
    uavs = data.get("uavs")
    return uavs if isinstance(uavs, list) and all(isinstance(u, dict) for u in uavs) else None


# --- YAML text: block mappings, flow lists, like the paper files --------------------------
# (PyYAML's own dumper is pure Python and took most of the generation time)
YAML_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null"}


def _scalar(x):
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if math.isnan(x):
            return ".nan"
        if math.isinf(x):
            return ".inf" if x > 0 else "-.inf"
        text = repr(x)
        return text.replace("e", ".0e") if "e" in text and "." not in text else text  # YAML 1.1 floats need a dot
    if isinstance(x, datetime.date):
        return x.isoformat()
    if re.fullmatch(r"[a-z_][a-z0-9_]*", x) and x.lower() not in YAML_WORDS:
        return x
    return json.dumps(x, ensure_ascii=False)  # a double-quoted YAML string


def _flow(x):
    if isinstance(x, dict):
        return "{" + ", ".join(f"{_flow(k)}: {_flow(v)}" for k, v in x.items()) + "}"
    if isinstance(x, list):
        return "[" + ", ".join(_flow(v) for v in x) + "]"
    return _scalar(x)


def to_yaml(data, indent=""):
    if not isinstance(data, dict) or not data:
        return indent + _flow(data) + "\n"
    lines = []
    for key, value in data.items():
        if isinstance(value, dict) and value:
            lines.append(f"{indent}{_flow(key)}:\n" + to_yaml(value, indent + "  "))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            lines.append(f"{indent}{_flow(key)}:\n" + "".join(f"{indent}  - {_flow(v)}\n" for v in value))
        else:
            lines.append(f"{indent}{_flow(key)}: {_flow(value)}\n")
    return "".join(lines)


def _copy(x):
    return pickle.loads(pickle.dumps(x))


# --- mutations: each takes (rnd, data) and changes data in place ------------------------
def m_set(rnd, data):
    paths = list(tree_paths(data))
    if paths:
        path = rnd.choice(paths)
        node_at(data, path[:-1])[path[-1]] = _copy(rnd.choice(WEIRD))  # a copy: WEIRD must not be mutated later


def m_scale_number(rnd, data):
    paths = [p for p in tree_paths(data) if type(node_at(data, p)) in (int, float)]
    if paths:
        path = rnd.choice(paths)
        value = node_at(data, path) * rnd.choice(FACTORS)
        node_at(data, path[:-1])[path[-1]] = int(value) if type(node_at(data, path)) is int and abs(value) < 2**63 else value


def m_delete(rnd, data):
    paths = [p for p in tree_paths(data) if isinstance(node_at(data, p[:-1]), dict)]
    if paths:
        path = rnd.choice(paths)
        del node_at(data, path[:-1])[path[-1]]


def m_unknown_key(rnd, data):
    target = node_at(data, rnd.choice(_containers(data, dict)))
    target[rnd.choice(UNKNOWN_KEYS)] = _copy(rnd.choice(WEIRD))  # a copy: WEIRD must not be mutated later


def m_list_length(rnd, data):
    lists = _containers(data, list)
    if lists:
        target = node_at(data, rnd.choice(lists))
        action = rnd.choice(("empty", "drop", "duplicate"))
        if action == "empty":
            target.clear()
        elif target and action == "drop":
            del target[rnd.randrange(len(target))]
        elif target:
            target.append(_copy(rnd.choice(target)))


def m_graph(rnd, data):
    n = len(_uav_list(data) or [0, 0, 0, 0])
    ids = [u.get("id") for u in _uav_list(data) or []] or [1, 2, 3, 4]
    kind = rnd.choice(("drop_edge", "random_edges", "laplacian", "directed", "disconnected_laplacian"))
    if kind == "drop_edge" and isinstance(data.get("graph"), dict) and isinstance(data["graph"].get("edges"), list) \
            and data["graph"]["edges"]:
        data["graph"]["edges"].pop(rnd.randrange(len(data["graph"]["edges"])))
    elif kind == "random_edges":
        n_edges = rnd.randint(0, 6)
        data["graph"] = {"edges": [[rnd.choice(ids), rnd.choice(ids)] for _ in range(n_edges)]}
    else:
        lap = np.zeros((n, n))
        for i in range(n - 1):  # a path, then variants
            w = rnd.choice((1.0, 0.5, 1e-12, 3.0))
            lap[i, i + 1] = lap[i + 1, i] = -w
        if kind == "disconnected_laplacian" and n > 1:
            k = rnd.randint(0, n - 2)
            lap[k, k + 1] = lap[k + 1, k] = 0.0
        np.fill_diagonal(lap, 0.0)
        np.fill_diagonal(lap, -lap.sum(axis=1))
        if kind == "directed" and n > 1:
            i, j = rnd.randint(0, n - 1), rnd.randint(0, n - 1)
            lap[i, j] -= rnd.choice((1.0, 1e-3, 1e-12))
        data["graph"] = {"laplacian": lap.tolist()}


def m_duplicate_id(rnd, data):
    uavs = _uav_list(data)
    if uavs and len(uavs) > 1:
        i, j = rnd.randrange(len(uavs)), rnd.randrange(len(uavs))
        uavs[j]["id"] = uavs[i].get("id")


def _position(node, key):
    p = node.get(key)
    return p if isinstance(p, list) and len(p) == 3 and all(type(x) in (int, float) for x in p) else None


def m_overlap(rnd, data):
    """Move a UAV or an obstacle to within a few metres of a UAV (inside or just outside)."""
    uavs = _uav_list(data)
    if not uavs:
        return
    anchor = _position(rnd.choice(uavs), "position_m")
    if anchor is None:
        return
    offset = [rnd.uniform(-20.0, 20.0) for _ in range(3)]
    moved = [a + o for a, o in zip(anchor, offset)]
    obstacles = data.get("obstacles")
    obstacles = [o for o in obstacles if isinstance(o, dict)] if isinstance(obstacles, list) else []
    if obstacles and rnd.random() < 0.5:
        rnd.choice(obstacles)["center_m"] = moved
    else:
        rnd.choice(uavs)["position_m"] = moved


def m_limits(rnd, data):
    limits = data.get("limits")
    if isinstance(limits, dict):
        pair = rnd.choice((("n_g_min", "n_g_max"), ("thrust_min_n", "thrust_max_n")))
        lo, hi = limits.get(pair[0]), limits.get(pair[1])
        limits[pair[0]], limits[pair[1]] = hi, lo


def m_reading(rnd, data):
    readings = data.get("readings")
    if isinstance(readings, dict):
        name = rnd.choice(sorted(READING_CHOICES))
        readings[name] = rnd.choice(READING_CHOICES[name] + ["sideways"])


def m_weights(rnd, data):
    weights = data.get("weights")
    if isinstance(weights, dict):
        name = rnd.choice(("w_p", "w_v", "w_c", "w_tp", "w_tv"))
        weights[name] = rnd.uniform(1e-3, 10.0)  # (21) may hold or not


MUTATIONS = [m_set, m_scale_number, m_delete, m_unknown_key, m_list_length, m_graph, m_duplicate_id,
             m_overlap, m_limits, m_reading, m_weights]


def _corrupt_text(rnd, text):
    kind = rnd.choice(("insert", "delete", "replace", "truncate", "dup_line", "swap_lines", "indent"))
    if kind == "truncate":
        return text[: rnd.randint(0, len(text))]
    lines = text.split("\n")
    if kind in ("dup_line", "swap_lines", "indent"):
        i, j = rnd.randrange(len(lines)), rnd.randrange(len(lines))
        if kind == "dup_line":
            lines.insert(j, lines[i])
        elif kind == "swap_lines":
            lines[i], lines[j] = lines[j], lines[i]
        else:
            lines[i] = rnd.choice(("  ", "\t", " ")) + lines[i]
        return "\n".join(lines)
    k = rnd.randrange(len(text))
    noise = rnd.choice(YAML_NOISE)
    return {"insert": text[:k] + noise + text[k:], "delete": text[:k] + text[k + 1:],
            "replace": text[:k] + noise + text[k + 1:]}[kind]


@st.composite
def scenario_texts(draw):
    rnd = draw(st.randoms(use_true_random=True))  # uniform picks (hypothesis favours index 0)
    data = _copy(BASES[rnd.choice(sorted(BASES))])
    for mutate in [rnd.choice(MUTATIONS) for _ in range(rnd.randint(1, 4))]:
        mutate(rnd, data)
    text = to_yaml(data)
    if rnd.randint(0, 9) == 0:
        text = _corrupt_text(rnd, text)
    return text


# --- what a loaded scenario must satisfy ---------------------------------------------------
def _check_invariants(sc: Scenario):
    n = sc.n_uav
    ids = [u.id for u in sc.uavs]
    assert n >= 1 and len(set(ids)) == n
    lap = sc.laplacian()
    assert lap.shape == (n, n) and np.isfinite(lap).all()
    np.testing.assert_allclose(lap, lap.T, rtol=1e-9, atol=0)
    assert np.all(lap - np.diag(np.diag(lap)) <= 0)
    np.testing.assert_allclose(lap.sum(axis=1), 0.0, atol=1e-8)
    eig = np.linalg.eigvalsh(lap)
    w = sc.weights
    assert abs(eig[0]) < 1e-8 * max(1.0, abs(eig).max())  # one zero eigenvalue ...
    assert all(w.w_v**2 * e > 2 * w.w_p * w.w_c for e in eig[1:])  # ... and (21) for the rest
    assert sc.offsets().shape == (n, 3) and np.isfinite(sc.offsets()).all()
    assert sc.reference_mask().any()
    p, v = sc.initial_positions(), sc.initial_velocities()
    assert np.isfinite(p).all() and np.isfinite(v).all() and np.all(p[:, 2] > 0)
    r = sc.radii.uav_m
    assert sc.radii.detection_m > r
    for i in range(n):
        for j in range(i + 1, n):
            assert np.linalg.norm(p[i] - p[j]) > 2 * r
        for c, rk in zip(sc.obstacle_centers(), sc.obstacle_radii()):
            assert np.linalg.norm(p[i] - c) > r + rk
    lim = sc.limits
    assert lim.n_g_min < lim.n_g_max and 0 <= lim.thrust_min_n < lim.thrust_max_n and 0 < lim.bank_max_deg <= 90
    assert all(-90 < u.gamma_deg < 90 for u in sc.uavs)
    with np.errstate(all="ignore"):  # absurd but valid magnitudes may overflow: not a crash
        WangXin2013(sc)(LawInput.exact(sc, p, v))


SCHEMA_ROOTS = set(Scenario.model_fields) | {"<file>", "<top level>"}


def _check_error(err: InputError, path, text):
    assert err.file == str(path)
    assert str(err) == f"{path}: field '{err.field}': {err.expected}"
    assert err.field and err.expected
    root = re.split(r"[.\[]", err.field)[0]
    if root in SCHEMA_ROOTS:
        return
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError:  # unparseable text can only give '<file>', accepted above
        parsed = None
    keys = {str(k) for k in parsed} if isinstance(parsed, dict) else set()
    non_str_keys = isinstance(parsed, dict) and any(not isinstance(k, str) for k in parsed)
    # an unknown key, named as written (the whole field when the key itself holds a '.' or '[')
    assert root in keys or err.field in keys or non_str_keys, err.field


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz") / "scenario.yaml"


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scenario_texts())
def test_mutated_scenarios_load_or_raise_input_error(fuzz_file, text):
    fuzz_file.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            sc = load_scenario(fuzz_file)
        except InputError as err:
            event(f"InputError in {re.split(r'[.[]', err.field)[0]}")  # --hypothesis-show-statistics
            _check_error(err, fuzz_file, text)
            return
    event("loaded")
    _check_invariants(sc)


@pytest.mark.slow
@settings(max_examples=SLOW_EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scenario_texts())
def test_many_mutated_scenarios_load_or_raise_input_error(fuzz_file, text):
    """The same check on 10,000 cases."""
    test_mutated_scenarios_load_or_raise_input_error.hypothesis.inner_test(fuzz_file, text)
