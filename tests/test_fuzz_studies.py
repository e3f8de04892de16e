"""Fuzzing the study loader and the batch command's checks with mutated copies of a small
valid study.

Each example starts from a study of two levels, two seeds, a 2 x 2 grid and one dispersion
sample on a short paper_a, applies one to three random mutations (wrong types, NaN/inf,
missing and unknown keys, empty lists and mappings, bad or duplicate levels and seeds,
grid paths to fields that do not exist, grid values and overrides that make the scenario
invalid, a missing, broken or wrong base file), dumps it as YAML, sometimes corrupts that
text, and hands the file to ``uavform batch`` (``commands.batch.run_command``) with the batch itself
replaced by a spy. Every case must either raise ``InputError`` naming the file and a field,
with no run started and no output folder made, or start the batch with a study that keeps
the loader's promises. Any other exception fails the test.

Counts: 1000 generated cases in the default suite (about 15 s on one core) or
``UAVFORM_FUZZ_EXAMPLES``; 10,000 in the ``slow`` test (``pytest -m slow``).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import functools
import io
import math
import os
import re
import warnings
from pathlib import Path
from unittest import mock

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from conftest import paper_dict, write_yaml
import uavform.config.study
from uavform.sim import batch
from uavform.cli import batch as batch_command
from uavform.errors import InputError
from uavform.config.scenario import Scenario, scenario_from_dict
from uavform.config.study import StudyFile, load_study
from nested import YAML_NOISE, node_at, tree_paths

EXAMPLES = int(os.environ.get("UAVFORM_FUZZ_EXAMPLES", "1000"))
SLOW_EXAMPLES = 10_000
Dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)

VALID = {
    "name": "fuzz_study",
    "description": "a small study for the fuzz test",
    "base": "base.yaml",
    "levels": ["double-integrator", "point-mass"],
    "seeds": [1, 2],
    "overrides": {"timing": {"duration_s": 4.0}, "gust": {"mean_wind_mps": 2.0}},
    "grid": {"gust.mean_wind_mps": [0.0, 4.0], "uavs.speed_mps": [45.0, 50.0]},
    "samples": {"count": 1, "seed": 7, "position_sigma_m": 1.0, "speed_sigma_mps": 0.5},
    "keep_history": False,
}
WEIRD = [None, True, False, 0, 1, -1, 3, 0.0, -0.5, 2.5, math.nan, math.inf, -math.inf, 1e308, 2**64,
         "", "x", "1", "nan", "point-mass", [], [1], [None], ["a", "b"], {}, {"count": 2}, {"a": 1}]
LEVEL_NAMES = ["double-integrator", "point-mass", "jsbsim", "six-dof", "Point-Mass", "point_mass", "",
               " jsbsim", "JSBSIM", None, 3]
# grid paths: fields that exist, fields that do not, sections that are not sections, odd syntax
GRID_PATHS = ["gust.mean_wind_mps", "uavs.speed_mps", "timing.duration_s", "radii.uav_m", "readings.bank_branch",
              "turbulence.wind_at_20ft_mps", "obstacles.radius_m", "uavs.gamma_deg", "gust.enabled",
              "gust.nonexistent", "nosuch.field", "uavs.nosuch", "uavs", "timing", "", ".", "gust..mean_wind_mps",
              "gust.mean_wind_mps.", "name.x", "uavs.0", "UAVS.speed_mps", "limits.n_g_min", "weights.w_p",
              "reference.access", "uavs.id", "graph.edges", "uavs.position_m.x", "obstacles.center_m.0", "seed"]
# values that keep some fields valid and make others invalid (negative, zero, huge, wrong type)
GRID_VALUES = [[0.0], [1.0, 2.0], [-1.0], [0.0, -3.0], [1e9], [1e12], [math.nan], [math.inf], [-math.inf],
               ["atan2"], ["sideways"], [True], [False, True], [1, 2], [7], [200.0], [89.99], [95.0], ["x", 1]]
OVERRIDES = [{}, {"timing": {"duration_s": -1.0}}, {"timing": {"duration_s": 0.0}}, {"nosuch": 1},
             {"timing": None}, {"uavs": []}, {"uavs": [{"id": 1}]}, {"radii": {"uav_m": 500.0}},
             {"gust": {"mean_wind_mps": math.nan}}, {"readings": {"saturation": "none"}}, {"seed": -1},
             {"timing": {"guidance_rate_hz": 1e9}}, {"graph": {"edges": [[1, 9]]}},
             {"obstacles": [{"center_m": [0.0, -200.0, 70.0], "radius_m": 5.0}]}, [1], "x"]
BASES = ["base.yaml", "missing.yaml", "", "adir", "broken_base.yaml", "study.yaml", "../nowhere/base.yaml",
         "/", "invalid_base.yaml", "BASE.yaml", "base.yaml\x00"]
# later mutations change what earlier ones inserted: draw copies, never the shared constants
WEIRD_VALUES = st.sampled_from(WEIRD).map(copy.deepcopy)


# --- mutations: each takes (draw, data) and changes data in place ------------------------
def m_set(draw, data):
    path = draw(st.sampled_from(list(tree_paths(data))))
    node_at(data, path[:-1])[path[-1]] = draw(WEIRD_VALUES)


def m_delete(draw, data):
    paths = [p for p in tree_paths(data) if isinstance(node_at(data, p[:-1]), dict)]
    if paths:
        path = draw(st.sampled_from(paths))
        del node_at(data, path[:-1])[path[-1]]


def m_unknown_key(draw, data):
    dicts = [p for p in [()] + list(tree_paths(data)) if isinstance(node_at(data, p), dict)]
    target = node_at(data, draw(st.sampled_from(dicts)))
    target[draw(st.sampled_from(["gird", "level", "Seeds", "colour", "count"]))] = draw(WEIRD_VALUES)


def m_empty(draw, data):
    containers = [p for p in tree_paths(data) if isinstance(node_at(data, p), (list, dict))]
    if containers:
        node_at(data, draw(st.sampled_from(containers))).clear()


def m_levels(draw, data):
    data["levels"] = draw(st.lists(st.sampled_from(LEVEL_NAMES), min_size=0, max_size=3))


def m_seeds(draw, data):
    data["seeds"] = draw(st.one_of(
        st.lists(st.one_of(st.integers(-2, 5), WEIRD_VALUES), max_size=4),
        st.fixed_dictionaries({"count": st.sampled_from([0, 1, 3, -1, 1.5, 100001, None, "2"]),
                               "start": st.sampled_from([0, 5, -1, 2**64, math.nan, "0"])}),
        WEIRD_VALUES))


def m_grid_axis(draw, data):
    grid = data.get("grid")
    if not isinstance(grid, dict):
        data["grid"] = grid = {}
    grid[draw(st.sampled_from(GRID_PATHS))] = copy.deepcopy(draw(st.sampled_from(GRID_VALUES + [[], "x", 1.0, None])))


def m_grid_values(draw, data):
    grid = data.get("grid")
    if isinstance(grid, dict) and grid:
        axis = draw(st.sampled_from(sorted(grid, key=str)))
        grid[axis] = copy.deepcopy(draw(st.sampled_from(GRID_VALUES)))


def m_samples(draw, data):
    number = st.sampled_from([0.0, 1.0, 20.0, -1.0, math.nan, math.inf, 1e6, "1", None])
    data["samples"] = draw(st.fixed_dictionaries(
        {"count": st.sampled_from([1, 2, 0, -1, 1.0, True, None])},
        optional={"seed": st.sampled_from([0, 3, -1, 1.5]), "position_sigma_m": number,
                  "speed_sigma_mps": number}))


def m_overrides(draw, data):
    data["overrides"] = copy.deepcopy(draw(st.sampled_from(OVERRIDES)))


def m_base(draw, data):
    data["base"] = draw(st.sampled_from(BASES))


def m_name(draw, data):
    data["name"] = draw(st.sampled_from(["", "a b", "x/y", "ok_name", "..", "é", 7, None]))


MUTATIONS = [m_set, m_delete, m_unknown_key, m_empty, m_levels, m_seeds, m_grid_axis, m_grid_values,
             m_samples, m_overrides, m_base, m_name]


def _corrupt_text(draw, text):
    kind = draw(st.sampled_from(["insert", "delete", "replace", "truncate", "dup_line", "indent"]))
    if kind == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    lines = text.split("\n")
    if kind in ("dup_line", "indent"):
        i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
        if kind == "dup_line":
            lines.insert(j, lines[i])
        else:
            lines[i] = draw(st.sampled_from(["  ", "\t", " "])) + lines[i]
        return "\n".join(lines)
    k = draw(st.integers(0, len(text) - 1))
    noise = draw(st.sampled_from(YAML_NOISE))
    return {"insert": text[:k] + noise + text[k:], "delete": text[:k] + text[k + 1:],
            "replace": text[:k] + noise + text[k + 1:]}[kind]


@st.composite
def study_texts(draw):
    data = copy.deepcopy(VALID)
    for mutate in draw(st.lists(st.sampled_from(MUTATIONS), min_size=1, max_size=3)):
        mutate(draw, data)
    text = yaml.dump(data, Dumper=Dumper, sort_keys=False, allow_unicode=True)
    if draw(st.integers(0, 7)) == 0:
        text = _corrupt_text(draw, text)
    return text


# --- the files around the study ------------------------------------------------------------
@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz_studies")
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 5.0
    write_yaml(d / "base.yaml", base)
    (d / "broken_base.yaml").write_text("name: broken\nuavs: [\n")
    invalid = paper_dict("paper_a")
    invalid["radii"]["detection_m"] = 1.0  # below uav_m
    write_yaml(d / "invalid_base.yaml", invalid)
    (d / "adir").mkdir()
    return d


@pytest.fixture(scope="module")
def parse_base_once(folder):
    """The good base file does not change between examples: parse it once (the pure-Python
    YAML parser takes most of a study's loading time); every other base goes the real way."""
    real = uavform.config.study.load_scenario_data
    good = (folder / "base.yaml").resolve()
    cached = functools.lru_cache(maxsize=1)(lambda: real(good))
    with mock.patch.object(uavform.config.study, "load_scenario_data",
                           side_effect=lambda p: copy.deepcopy(cached()) if Path(p) == good else real(p)):
        yield


STUDY_ROOTS = set(StudyFile.model_fields) | {"<file>", "<top level>"}
SCENARIO_ROOTS = set(Scenario.model_fields) | {"<file>", "<top level>"}


def _root(field: str) -> str:
    return re.split(r"[.\[]", field)[0]


def _under(field: str, names) -> bool:
    """Whether ``field`` is one of ``names`` or inside one (a name may hold '.' or '[')."""
    return any(field == n or field.startswith((f"{n}.", f"{n}[")) for n in names)


# how pydantic names union members and validators in an error's location: never in a message
VALIDATOR_INTERNALS = re.compile(r"(list|dict|tuple|set|literal|constrained|function)[\[-]|\.(bool|int|float|str)\b")


def _check_error(err: InputError, study: Path, text: str):
    assert str(err) == f"{err.file}: field '{err.field}': {err.expected}"
    assert err.field and err.expected
    assert not VALIDATOR_INTERNALS.search(err.field), err
    try:
        parsed = yaml.safe_load(text)
    except Exception:  # noqa: BLE001 - a text the reference parser rejects: only <file> fits
        parsed = None
    keys = {str(k) for k in parsed} if isinstance(parsed, dict) else set()
    non_str_keys = isinstance(parsed, dict) and any(not isinstance(k, str) for k in parsed)
    if err.file == str(study):
        # a study naming itself as its base is read as a scenario too
        own_base = isinstance(parsed, dict) and parsed.get("base") == study.name
        assert _under(err.field, STUDY_ROOTS | keys | (SCENARIO_ROOTS if own_base else set())) or non_str_keys, err
    elif err.file == f"{study}: overrides":
        overrides = parsed.get("overrides") if isinstance(parsed, dict) else None
        assert _under(err.field, SCENARIO_ROOTS | {str(k) for k in overrides or {}}), err
    else:  # the base scenario itself is broken: the error names that file
        assert Path(err.file).name in ("broken_base.yaml", "invalid_base.yaml"), err
        assert _under(err.field, SCENARIO_ROOTS), err


def _check_study(study, text: str):
    raw = yaml.safe_load(text)
    grid = raw.get("grid") or {}
    seeds = raw.get("seeds")
    n_seeds = 1 if seeds is None else seeds["count"] if isinstance(seeds, dict) else len(seeds)
    n_points = math.prod(len(v) for v in grid.values())
    n_samples = raw["samples"]["count"] if raw.get("samples") else 1
    assert len(study.runs) == len(raw["levels"]) * n_seeds * n_points * n_samples
    assert len({r.run_id for r in study.runs}) == len(study.runs)
    assert [r.index for r in study.runs] == list(range(len(study.runs)))
    assert {r.level for r in study.runs} == set(raw["levels"])
    for run in study.runs:
        assert run.scenario["seed"] == run.seed
        assert set(run.params) == set(grid) | ({"sample"} if raw.get("samples") else set())
    # every grid point was validated before the batch starts; a dispersed start may still
    # be invalid, which is that run's outcome
    for run in study.runs[: n_points * n_samples]:
        try:
            scenario_from_dict(run.scenario, run.source)
        except InputError:
            assert raw.get("samples"), run.params


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(text=study_texts())
def test_mutated_studies_start_a_batch_or_raise_input_error(folder, parse_base_once, text):
    study_file = folder / "study.yaml"
    out = folder / "out"
    study_file.write_text(text)
    started = []

    def spy(study, out_dir, *args, **kwargs):
        started.append(study)
        return {"runs": len(study.runs), "done": 0, "ok": 0, "faulted": 0, "failed": 0, "skipped": 0,
                "wall_time_s": 0.0}

    args = argparse.Namespace(study=study_file, out=out, workers=1, executor="local", scheduler=None, force=False)
    with mock.patch.object(batch, "run_batch", side_effect=spy), warnings.catch_warnings(), \
            contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore", RuntimeWarning)  # absurd sigmas overflow a sample's RMS
        try:
            batch_command.run_command(args)
        except InputError as err:
            _check_error(err, study_file, text)
            assert not started and not out.exists()
            event(f"InputError on {_root(err.field)}")  # see --hypothesis-show-statistics
            return
    event("batch started")
    assert len(started) == 1
    _check_study(started[0], text)


@pytest.mark.slow
@settings(max_examples=SLOW_EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(text=study_texts())
def test_many_mutated_studies_start_a_batch_or_raise_input_error(folder, parse_base_once, text):
    """The same check on 10,000 cases."""
    test_mutated_studies_start_a_batch_or_raise_input_error.hypothesis.inner_test(folder, parse_base_once, text)


# --- regressions the fuzz test found ----------------------------------------------------------
def _study(folder, **fields):
    return write_yaml(folder / "known.yaml", {**copy.deepcopy(VALID), **fields})


@pytest.mark.parametrize("fields, field", [
    ({"levels": ["point-mass", "point-mass"]}, "levels"),  # two runs with one id
    ({"grid": {"uavs.position_m.x": [1.0]}}, "grid.uavs.position_m.x"),  # was a TypeError
    ({"base": "base.yaml\x00"}, "base"),  # was a ValueError
    ({"grid": {"seed": [3, 4]}}, "grid.seed"),  # was silently overwritten by the study's seeds
])
def test_found_by_fuzzing(folder, fields, field):
    with pytest.raises(InputError) as err:
        load_study(_study(folder, **fields))
    assert err.value.file == str(folder / "known.yaml") and err.value.field == field
