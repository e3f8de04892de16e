"""Scenarios built on a base file, generated formations, and studies that vary structure:
list indices and list values on grid paths, ``formation.n`` and ``formation.shape`` as axes,
and validation errors that name the file's fields, never the validator's internals."""

from __future__ import annotations

import re
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import PAPER_FILES, SCENARIOS, paper_dict, write_yaml
from uavform.cli import main
from uavform.config.generators import formation_offsets
from uavform.config.scenario import load_scenario, scenario_from_dict
from uavform.config.study import load_study
from uavform.errors import InputError
from uavform.sim.record import load_run

ROOT = Path(__file__).resolve().parents[1]


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


# --- base: ---------------------------------------------------------------------------------

def test_the_variants_are_their_base_with_the_stated_changes():
    for variant, base, changed in (("paper_a_rho80", "paper_a", {"airframe": {"rho_kgm3": 1.2156}}),
                                   ("paper_b_ignore_behind", "paper_b", {"readings": {"objects_behind": "ignore"}})):
        got = load_scenario(SCENARIOS / f"{variant}.yaml").to_dict()
        expected = load_scenario(SCENARIOS / f"{base}.yaml").to_dict()
        for section, fields in changed.items():
            expected[section].update(fields)
        assert {k: v for k, v in got.items() if k not in ("name", "description")} == \
            {k: v for k, v in expected.items() if k not in ("name", "description")}
        assert got["name"] == variant
        # the file says only what differs: a few lines, not a copy
        own = yaml.safe_load((SCENARIOS / f"{variant}.yaml").read_text())
        assert set(own) == {"base", "name", "description", *changed}


def test_a_base_is_resolved_relative_to_its_file_and_chains(tmp_path):
    shutil.copy(PAPER_FILES["paper_a"], tmp_path / "a.yaml")
    write(tmp_path / "sub" / "b.yaml", "base: ../a.yaml\nname: b\ntiming: {duration_s: 7.0}\n")
    write(tmp_path / "c.yaml", "base: sub/b.yaml\nname: c\ngust: {enabled: false}\n")
    sc = load_scenario(tmp_path / "c.yaml")
    assert (sc.name, sc.timing.duration_s, sc.gust.enabled) == ("c", 7.0, False)
    assert sc.timing.guidance_rate_hz == 20.0 and sc.n_uav == 4  # the rest is a.yaml's


@pytest.mark.parametrize("files, failing, words", [
    ({"a.yaml": "base: b.yaml\nname: a\n", "b.yaml": "base: a.yaml\nname: b\n"}, "b.yaml",
     "without a cycle (got a.yaml -> b.yaml -> a.yaml)"),
    ({"a.yaml": "base: a.yaml\nname: a\n"}, "a.yaml", "without a cycle (got a.yaml -> a.yaml)"),
    ({"a.yaml": "base: missing.yaml\n"}, "a.yaml", "an existing scenario file"),
    ({"a.yaml": "base: [x]\n"}, "a.yaml", "the path of a scenario file"),
])
def test_bad_bases_are_refused_naming_the_file(tmp_path, files, failing, words):
    for name, text in files.items():
        write(tmp_path / name, text)
    with pytest.raises(InputError) as err:
        load_scenario(tmp_path / "a.yaml")
    assert err.value.file == str(tmp_path / failing) and err.value.field == "base"
    assert words in str(err.value)


def test_an_invalid_base_is_reported_against_the_base(tmp_path):
    data = paper_dict("paper_a")
    data["radii"]["detection_m"] = 1.0
    write_yaml(tmp_path / "bad_base.yaml", data)
    write(tmp_path / "child.yaml", "base: bad_base.yaml\nname: child\n")
    with pytest.raises(InputError) as err:
        load_scenario(tmp_path / "child.yaml")
    assert err.value.file == str(tmp_path / "bad_base.yaml") and err.value.field == "radii.detection_m"


# --- formation: ----------------------------------------------------------------------------

def test_a_formation_section_expands_into_uavs_offsets_and_graph(tmp_path):
    f = write(tmp_path / "vee.yaml", f"""\
        base: {PAPER_FILES['paper_b']}
        name: vee7
        formation: {{n: 7, shape: vee, graph: ring, spacing_m: 120.0}}
        """)
    sc = load_scenario(f)
    assert sc.n_uav == 7 and [u.id for u in sc.uavs] == list(range(1, 8))
    np.testing.assert_array_equal(sc.offsets(), formation_offsets("vee", 7, 120.0, altitude_offset=1.0))
    assert sorted(map(sorted, sc.graph.edges)) == sorted([[i, i + 1] for i in range(1, 7)] + [[1, 7]])
    assert sc.reference.access == [1]
    # UAV 1's slot is the reference start; every UAV starts near its slot at the reference speed
    slots = np.array(sc.reference.start_m) - sc.offsets()[0] + sc.offsets()
    assert np.all(np.linalg.norm(sc.initial_positions() - slots, axis=1) < 100.0)
    assert all(u.speed_mps == 60.0 and u.chi_deg == 0.0 for u in sc.uavs)
    assert sc.obstacles == load_scenario(PAPER_FILES["paper_b"]).obstacles


def test_the_run_folder_records_the_expanded_scenario(tmp_path):
    import uavform
    f = write(tmp_path / "line.yaml", f"""\
        base: {PAPER_FILES['paper_a']}
        name: line3
        timing: {{duration_s: 1.0}}
        formation: {{n: 3, shape: line_abreast, graph: path}}
        """)
    folder = uavform.simulate(f, "double-integrator").save(tmp_path / "run", plots=False)
    recorded = yaml.safe_load((folder / "scenario.yaml").read_text())
    assert "formation" not in recorded and len(recorded["uavs"]) == 3
    assert load_run(folder).scenario == load_scenario(f)


def test_a_formation_and_explicit_uavs_replace_each_other_layer_by_layer(tmp_path):
    write(tmp_path / "gen.yaml", f"base: {PAPER_FILES['paper_a']}\nformation: {{n: 5, shape: ring}}\n")
    data = paper_dict("paper_a")
    explicit = {k: data[k] for k in ("uavs", "graph", "formation_offsets_m")}
    write_yaml(tmp_path / "explicit.yaml", {"base": "gen.yaml", **explicit})
    assert load_scenario(tmp_path / "gen.yaml").n_uav == 5
    assert load_scenario(tmp_path / "explicit.yaml").uavs == load_scenario(PAPER_FILES["paper_a"]).uavs
    write_yaml(tmp_path / "both.yaml", {**paper_dict("paper_a"), "formation": {"n": 5, "shape": "ring"}})
    with pytest.raises(InputError) as err:
        load_scenario(tmp_path / "both.yaml")
    assert err.value.field == "formation" and "got formation and uavs" in str(err.value)


@pytest.mark.parametrize("formation, field, words", [
    ({"n": 0, "shape": "ring"}, "formation.n", "greater than or equal to 1"),
    ({"n": 4, "shape": "hexagon"}, "formation.shape", "'rhombus', 'line_abreast'"),
    ({"n": 4, "shape": "ring", "graph": "star"}, "formation.graph", "'path', 'ring'"),
    ({"n": 4, "shape": "ring", "spacing_m": -5.0}, "formation.spacing_m", "plausible range (0, 10000] m"),
    ({"n": 4, "shape": "ring", "colour": "red"}, "formation.colour", "Extra inputs"),
    ({"shape": "ring"}, "formation.n", "Field required"),
])
def test_formation_errors_name_the_field(formation, field, words):
    data = {k: v for k, v in paper_dict("paper_a").items() if k not in ("uavs", "graph", "formation_offsets_m")}
    with pytest.raises(InputError) as err:
        scenario_from_dict({**data, "formation": formation}, "f.yaml")
    assert err.value.field == field and words in str(err.value)


# --- grid paths ----------------------------------------------------------------------------

def study(tmp_path: Path, **fields) -> Path:
    data = {"name": "st", "base": str(PAPER_FILES["paper_b"]), "levels": ["double-integrator"],
            "overrides": {"timing": {"duration_s": 3.0}}, **fields}
    return write_yaml(tmp_path / "st.yaml", data)


def test_grid_paths_index_lists_and_take_list_values(tmp_path):
    centres = [[1546.0, 0.0, 84.0], [1546.0, 40.0, 84.0]]
    runs = load_study(study(tmp_path, grid={"obstacles.0.center_m": centres, "uavs.2.speed_mps": [55.0, 65.0],
                                            "uavs[3].gamma_deg": [1.0]})).runs
    assert len(runs) == 4
    for run in runs:
        assert run.scenario["obstacles"][0]["center_m"] == run.params["obstacles.0.center_m"]
        assert run.scenario["obstacles"][1]["center_m"] == [5519.0, -105.0, 80.0]  # the other one untouched
        assert [u["speed_mps"] for u in run.scenario["uavs"]] == [40.0, 50.0, run.params["uavs.2.speed_mps"], 70.0]
        assert run.scenario["uavs"][3]["gamma_deg"] == 1.0
    assert {json_key(r.params["obstacles.0.center_m"]) for r in runs} == {json_key(c) for c in centres}


def json_key(value) -> str:
    return yaml.safe_dump(value)


# every error names the study file and a field of it; none shows a validator's type names
INTERNALS = re.compile(r"(list|dict|literal|constrained|function)[\[-]|\.(bool|int|float|str)\b|SeedRange")


@pytest.mark.parametrize("fields, field, words", [
    ({"grid": {"obstacles.0.center_m": [[1546.0, 0.0]]}}, "grid.obstacles.0.center_m",
     "at least 3 items"),
    ({"grid": {"obstacles.0.center_m": [[1546.0, None, 84.0]]}}, "grid.obstacles.0.center_m",
     "finite numbers, strings, booleans or lists of them"),
    ({"grid": {"obstacles.2.radius_m": [5.0]}}, "grid.obstacles.2.radius_m", "'obstacles' has 2 elements, no element 2"),
    ({"grid": {"uavs.7.speed_mps": [5.0]}}, "grid.uavs.7.speed_mps", "'uavs' has 4 elements"),
    ({"grid": {"uavs.1.speed_mps": [50.0, -1.0]}}, "grid.uavs.1.speed_mps", "plausible range [5, 100] m/s"),
    ({"grid": {"formation.n": [3]}}, "grid.formation.n", "no section 'formation'"),
    ({"seeds": {"count": 0}}, "seeds.count", "greater than or equal to 1"),
    ({"seeds": "x"}, "seeds", "a valid list or a valid dictionary"),
    ({"seeds": [1, "a"]}, "seeds[1]", "a valid integer"),
])
def test_study_errors_name_fields_not_validator_internals(tmp_path, fields, field, words):
    f = study(tmp_path, **fields)
    with pytest.raises(InputError) as err:
        load_study(f)
    assert err.value.file == str(f) and err.value.field == field, err.value
    assert words in str(err.value) and not INTERNALS.search(str(err.value)), err.value


# --- a structural study, from YAML alone -----------------------------------------------------

STRUCTURE_STUDY = """\
    # formation size x shape x where the first obstacle stands, at the double integrator
    name: structure
    base: {base}
    levels: [double-integrator]
    overrides:
      timing: {{duration_s: 4.0}}
      formation: {{n: 4, shape: vee, graph: path, spacing_m: 150.0}}
      obstacles: [{{center_m: [300.0, 0.0, 84.0], radius_m: 15.0}}]
    grid:
      formation.n: [3, 6]
      formation.shape: [vee, line_abreast]
      obstacles.0.center_m: [[300.0, 0.0, 84.0], [300.0, 60.0, 84.0]]
    keep_history: true
    """


def test_a_study_of_formation_size_shape_and_obstacle_position_runs_from_yaml(tmp_path, capsys):
    f = write(tmp_path / "structure.yaml", STRUCTURE_STUDY.format(base=PAPER_FILES["paper_b"]))
    assert main(["batch", str(f), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    import uavform
    results = uavform.StudyResults(tmp_path / "out")
    table = results.to_dataframe()
    assert len(table) == 8 and set(table["status"]) == {"ok"}
    assert sorted(table["param.formation.n"].unique()) == [3, 6]
    for _, row in table.iterrows():
        run = results.load_run(row["run_id"])
        n, shape = row["param.formation.n"], row["param.formation.shape"]
        assert run.scenario.n_uav == n
        np.testing.assert_array_equal(run.scenario.offsets(), formation_offsets(shape, n, 150.0, altitude_offset=1.0))
        # the obstacle axis moved the obstacle the run flew around: its recorded minimum
        # distance is the closest any UAV came to the grid point's centre
        centre = np.array(run.scenario.obstacles[0].center_m)
        assert list(centre) == yaml.safe_load(row["param.obstacles.0.center_m"])
        closest = np.linalg.norm(run.history["p"] - centre, axis=-1).min()
        assert run.metrics["min_obstacle_distance_m"] == pytest.approx(closest, rel=1e-12)
        assert row["min_obstacle_distance_m"] == run.metrics["min_obstacle_distance_m"]


def test_every_example_in_the_study_documentation_loads(tmp_path):
    """docs/studies.md's blocks, as files beside the kept ones: studies in scenarios/studies/,
    scenarios in scenarios/."""
    shutil.copytree(SCENARIOS, tmp_path / "scenarios")
    blocks = re.findall(r"```yaml\n(.*?)```", (ROOT / "docs" / "studies.md").read_text(), re.S)
    kinds = set()
    for k, text in enumerate(blocks):
        data = yaml.safe_load(text)
        if "levels" in data:
            study_obj = load_study(write(tmp_path / "scenarios" / "studies" / f"doc{k}.yaml", text))
            assert study_obj.runs and study_obj.name == data["name"]
            kinds.update(data.get("grid", {}))
        else:
            assert load_scenario(write(tmp_path / "scenarios" / f"doc{k}.yaml", text)).name == data["name"]
    # one example of each kind of axis
    for axis in ("gust.mean_wind_mps", "uavs.speed_mps", "uavs.2.speed_mps", "obstacles.0.center_m",
                 "formation.n", "formation.shape"):
        assert axis in kinds


def test_a_formation_section_says_what_the_grid16_file_spells_out(tmp_path):
    """scenarios/grid16_obstacles.yaml was generated once and rounded to 0.1 m; its header's
    formation section gives the same UAVs, graph and offsets."""
    spelled = load_scenario(SCENARIOS / "grid16_obstacles.yaml")
    f = write(tmp_path / "grid16.yaml", f"""\
        base: {SCENARIOS / 'paper_b.yaml'}
        formation: {{n: 16, shape: grid, graph: k_nearest, spacing_m: 150.0}}
        """)
    generated = load_scenario(f)
    np.testing.assert_allclose(generated.initial_positions(), spelled.initial_positions(), rtol=0, atol=0.05)
    assert sorted(map(sorted, generated.graph.edges)) == sorted(map(sorted, spelled.graph.edges))
    np.testing.assert_array_equal(generated.offsets(), spelled.offsets())
    assert generated.reference == spelled.reference
