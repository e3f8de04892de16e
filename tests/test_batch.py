"""Studies, the batch command and the study report: expansion, validation, crash-resume,
failed runs, Dask against the local pool, the table's round trip, and ``uavform report``.
Tiny studies at the idealized levels with a few seconds of flight keep this file fast."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
from pathlib import Path

import pytest
import yaml

from conftest import PAPER_FILES, write_yaml
from observe import freeze, run_files, start, wait_until
from uavform import cli
from uavform.sim.batch import run_batch
from uavform.errors import InputError
from uavform.config.study import load_study

SHORT = {"timing": {"duration_s": 3.0}}


def study_file(tmp_path: Path, name="st", **fields) -> Path:
    data = {"name": name, "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator"],
            "overrides": SHORT, **fields}
    return write_yaml(tmp_path / f"{name}.yaml", data)


def load_yaml(path):
    return yaml.safe_load(Path(path).read_text())


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --- expansion -----------------------------------------------------------------------------

def test_expansion_counts_order_and_stable_ids(tmp_path):
    f = study_file(tmp_path, levels=["double-integrator", "point-mass"], seeds={"count": 3, "start": 5},
                   grid={"gust.mean_wind_mps": [0.0, 4.0], "uavs.speed_mps": [45.0, 50.0, 55.0]},
                   samples={"count": 2, "seed": 3, "position_sigma_m": 1.0})
    study = load_study(f)
    assert len(study.runs) == 2 * 3 * 6 * 2
    assert [r.index for r in study.runs] == list(range(72))
    assert len({r.run_id for r in study.runs}) == 72
    assert {r.seed for r in study.runs} == {5, 6, 7}
    assert all(r.scenario["seed"] == r.seed for r in study.runs)
    run = next(r for r in study.runs if r.params["uavs.speed_mps"] == 55.0)
    # a path through the UAV list sets every UAV (before the sample's speed offset, sigma 0 here)
    assert [u["speed_mps"] for u in run.scenario["uavs"]] == [55.0] * 4
    again = load_study(f)
    assert [r.run_id for r in again.runs] == [r.run_id for r in study.runs]

    # the id is the run's parameters; the digest sees an edit to what the run computes
    write_yaml(f, {**load_yaml(f), "overrides": {"timing": {"duration_s": 4.0}}})
    edited = load_study(f)
    assert [r.run_id for r in edited.runs] == [r.run_id for r in study.runs]
    assert all(a.digest() != b.digest() for a, b in zip(edited.runs, study.runs))


def positions(study, sample):
    return [u["position_m"] for u in next(r for r in study.runs if r.params["sample"] == sample).scenario["uavs"]]


def test_samples_are_seeded_and_shared_across_levels_and_seeds(tmp_path):
    samples = {"count": 3, "seed": 7, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}
    a = load_study(study_file(tmp_path, "a", levels=["double-integrator", "point-mass"], seeds=[1, 2],
                              samples=samples))
    b = load_study(study_file(tmp_path, "b", samples=samples))
    c = load_study(study_file(tmp_path, "c", samples={**samples, "seed": 8}))
    assert positions(a, 1) == positions(b, 1)
    assert positions(a, 1) != positions(c, 1)
    assert positions(a, 0) != positions(a, 1)
    base = [u["position_m"] for u in load_yaml(PAPER_FILES["paper_a"])["uavs"]]
    assert positions(a, 0) != base
    # sample k starts the same at every level and seed: the runs pair up
    for k in range(3):
        starts = {json.dumps(r.scenario["uavs"]) for r in a.runs if r.params["sample"] == k}
        assert len(starts) == 1
    run = a.runs[0]
    assert set(run.inputs) == {"position_offset_rms_m", "speed_offset_rms_mps"}
    assert run.inputs["position_offset_rms_m"] > 0


# --- validation ----------------------------------------------------------------------------

@pytest.mark.parametrize("fields, field, words", [
    ({"gird": {"gust.mean_wind_mps": [1.0]}}, "gird", "Extra inputs"),
    ({"levels": ["six-dof"]}, "levels[0]", "double-integrator"),
    ({"grid": {"bogus.mean_wind_mps": [1.0]}}, "grid.bogus.mean_wind_mps", "no section 'bogus'"),
    ({"grid": {"gust.bogus_mps": [1.0]}}, "grid.gust.bogus_mps", "Extra inputs"),
    ({"keep_history": {"evry": 3}}, "keep_history.evry", "Extra inputs"),  # the misspelt key, not 'every' missing
    ({"keep_history": {"every": 0}}, "keep_history.every", "greater than or equal to 1"),
    ({"grid": {"uavs.speed_mps": [50.0, -3.0]}}, "grid.uavs.speed_mps", "plausible range [5, 100] m/s (got -3.0)"),
    ({"grid": {"gust.mean_wind_mps": [1.0, 1.0]}}, "grid.gust.mean_wind_mps", "distinct values"),
    ({"seeds": [1, 1]}, "seeds", "distinct seeds"),
    ({"levels": ["point-mass", "point-mass"]}, "levels", "distinct levels"),
    ({"grid": {"seed": [3, 4]}}, "grid.seed", "vary it with 'seeds'"),
    ({"grid": {"uavs.position_m.x": [1.0]}}, "grid.uavs.position_m.x", "no section 'position_m'"),
    ({"base": "base.yaml\x00"}, "base", "existing scenario file"),
    ({"base": "missing.yaml"}, "base", "existing scenario file"),
])
def test_validation_errors_name_file_and_field(tmp_path, fields, field, words):
    f = study_file(tmp_path, **fields)
    with pytest.raises(InputError) as err:
        load_study(f)
    assert err.value.file == str(f)
    assert err.value.field == field
    assert words in str(err.value)


def test_bad_grid_value_names_the_scenario_field_and_point(tmp_path):
    f = study_file(tmp_path, grid={"gust.mean_wind_mps": [0.0], "uavs.speed_mps": [50.0, -3.0]})
    with pytest.raises(InputError) as err:
        load_study(f)
    assert "uavs[0].speed_mps" in str(err.value) and "-3.0" in str(err.value)


# --- running -------------------------------------------------------------------------------

def uavform(capsys, *args) -> tuple[int, str, str]:
    """The ``uavform`` command in-process (what the process runs): exit code, stdout, stderr."""
    code = cli.main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_killed_batch_resumes_to_the_uninterrupted_table(tmp_path, capsys):
    """SIGKILL to the batch and its pool workers once two runs are written (the group is
    frozen first, so what was written at the kill is known): nothing is assembled, and the
    same command resumes to the table an uninterrupted batch writes."""
    f = study_file(tmp_path, seeds={"count": 12}, overrides={"timing": {"duration_s": 8.0}})
    out = tmp_path / "killed"
    proc = start(["batch", f, "--out", out, "--workers", "2"])
    try:
        wait_until(lambda: len(run_files(out)) >= 2, proc, "2 runs finished")
        freeze(proc)
        done = run_files(out)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the batch and its pool workers, mid-batch
        proc.wait()
    assert 2 <= len(done) < 12 and run_files(out) == done
    assert not (out / "results.csv").exists()

    code, stdout, stderr = uavform(capsys, "batch", f, "--out", out, "--workers", "2")
    assert code == 0, stderr
    assert re.search(rf"skipped {len(done)} ", stdout)
    reference = tmp_path / "whole"
    run_batch(load_study(f), reference, workers=1)
    assert (out / "results.csv").read_bytes() == (reference / "results.csv").read_bytes()
    assert len(read_table(out / "results.csv")) == 12


def test_edited_study_does_not_resume_into_an_old_folder(tmp_path, capsys):
    f = study_file(tmp_path)
    run_batch(load_study(f), tmp_path / "out", workers=1)
    write_yaml(f, {**load_yaml(f), "overrides": {"timing": {"duration_s": 2.0}}})
    code, _, stderr = uavform(capsys, "batch", f, "--out", tmp_path / "out")
    assert code == 2 and "holds another study" in stderr


def test_failed_runs_are_recorded_and_the_batch_goes_on(tmp_path, monkeypatch):
    # an obstacle 17 m from UAV 1's start [0, -200, 70] (collision region 16.5 m): some
    # dispersed starts land inside it
    obstacle = {"center_m": [0.0, -183.0, 70.0], "radius_m": 15.0}
    f = study_file(tmp_path, seeds=[1, 2], overrides={**SHORT, "obstacles": [obstacle]},
                   samples={"count": 6, "seed": 1, "position_sigma_m": 3.0})

    import uavform.sim.loop
    real = uavform.sim.loop.simulate

    def flaky(scenario, level, seed=None, plant=None):
        if seed == 2:
            raise RuntimeError("induced failure")
        return real(scenario, level, seed, plant)

    monkeypatch.setattr(uavform.sim.loop, "simulate", flaky)
    summary = run_batch(load_study(f), tmp_path / "out", workers=1)  # in-process: the patch applies
    rows = read_table(tmp_path / "out" / "results.csv")
    assert len(rows) == summary["runs"] == 12 and summary["missing"] == 0
    seed1 = [r for r in rows if r["seed"] == "1"]
    invalid = [r for r in seed1 if r["status"] == "invalid_input"]
    assert invalid and len(invalid) < len(seed1)
    assert all("collision region" in r["status_reason"] and "obstacles[0]" in r["status_reason"] for r in invalid)
    assert all(r["min_separation_m"] for r in seed1 if r["status"] != "invalid_input")
    errors = [r for r in rows if r["seed"] == "2"]
    # an invalid start is found before the plant runs; every other seed-2 run raised
    assert all(r["status"] in ("error", "invalid_input") for r in errors)
    assert all("RuntimeError: induced failure" in r["status_reason"] for r in errors if r["status"] == "error")
    assert summary["failed"] == len(invalid) + len(errors)


def test_dask_local_cluster_matches_local_pool_and_floats_round_trip(tmp_path):
    f = study_file(tmp_path, levels=["double-integrator", "point-mass"], seeds=[1, 2],
                   grid={"gust.mean_wind_mps": [0.0, 6.0]})
    study = load_study(f)
    run_batch(study, tmp_path / "local", workers=2)
    run_batch(study, tmp_path / "dask", workers=2, executor="dask")
    local = (tmp_path / "local" / "results.csv").read_bytes()
    assert local == (tmp_path / "dask" / "results.csv").read_bytes()

    rows = read_table(tmp_path / "local" / "results.csv")
    assert [int(r["index"]) for r in rows] == list(range(8))
    for row in rows:
        record = json.loads((tmp_path / "local" / "runs" / f"{row['run_id']}.json").read_text())["row"]
        for key, value in record.items():
            if isinstance(value, float):  # repr in the table: the same double back (NaN as nan)
                assert float(row[key]) == value or (math.isnan(value) and row[key] == "nan"), key
        assert float(row["min_separation_m"]) > 0


def test_report_of_a_small_batch(tmp_path, capsys):
    f = study_file(tmp_path, levels=["double-integrator", "point-mass"], seeds=[1],
                   grid={"gust.mean_wind_mps": [0.0, 6.0]}, keep_history=True)
    run_batch(load_study(f), tmp_path / "b", workers=2)
    code, _, stderr = uavform(capsys, "report", tmp_path / "b", "--worst", "2", "--plotted", "1")
    assert code == 0, stderr
    text = (tmp_path / "b" / "report.md").read_text()
    for heading in ("Run status per level", "Key metrics per level", "point-mass − double-integrator",
                    "gust.mean_wind_mps", "Worst runs"):
        assert heading in text
    links = re.findall(r"\]\(([^)]+)\)", text)
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) >= 3 and any("/runs/" in link for link in links)
    for link in links:
        target = tmp_path / "b" / link
        assert target.is_file() and target.suffix == ".png", link
    scenarios = re.findall(r"uavform run (\S+\.yaml)", text)
    assert scenarios and all((tmp_path / "b" / s).is_file() for s in scenarios)


def test_the_report_names_its_folders_relative_to_the_working_directory(tmp_path, monkeypatch):
    from uavform.reporting.study import write_report
    f = study_file(tmp_path, levels=["double-integrator"], seeds=[1], grid={"gust.mean_wind_mps": [0.0]})
    run_batch(load_study(f), tmp_path / "b", workers=1)
    monkeypatch.chdir(tmp_path)
    text = write_report(tmp_path / "b").read_text()
    assert f"Batch folder `b`; study file `{f.name}`." in text


def test_flat_metrics_are_drawn_around_their_value_without_an_offset():
    from uavform.reporting.canvas import free_figure
    from uavform.reporting.study.figures import plain_y
    fig = free_figure(3, 2)
    flat, spread = fig.subplots(1, 2)
    flat.plot([0, 1, 2], [40.0, 40.0 + 1e-11, 40.0 - 1e-11])
    spread.plot([0, 1], [90.0, 93.0])
    plain_y(flat)
    plain_y(spread)
    fig.canvas.draw()
    assert flat.get_ylim() == pytest.approx((39.6, 40.4))
    assert flat.yaxis.get_offset_text().get_text() == ""
    assert spread.get_ylim()[0] < 90.0 and spread.get_ylim()[1] > 93.0


def test_report_without_plots_draws_no_figure_and_keeps_every_table(tmp_path):
    from uavform.cli import main
    from uavform.reporting.study import write_report
    f = study_file(tmp_path, levels=["double-integrator"], seeds=[1], keep_history=True,
                   grid={"gust.mean_wind_mps": [0.0, 2.0]})
    run_batch(load_study(f), tmp_path / "b", workers=1)
    assert main(["report", str(tmp_path / "b"), "--plotted", "1", "--no-plots"]) == 0
    bare = (tmp_path / "b" / "report.md").read_text()
    assert not list((tmp_path / "b" / "report").rglob("*.png"))
    assert "not drawn (`--no-plots`)" in bare and "![" not in bare
    drawn = write_report(tmp_path / "b", plotted=1).read_text()
    assert list((tmp_path / "b" / "report").rglob("*.png"))

    def tables(text):  # every table row, the figure links (last column of the worst-run rows) cut off
        return [line.rsplit("|", 2)[0] if "`" in line else line for line in text.splitlines() if line.startswith("|")]
    assert tables(bare) == tables(drawn) and len(tables(bare)) > 10


def test_the_manifest_names_a_study_file_inside_the_working_folder_relative_to_it(tmp_path, monkeypatch):
    """A batch folder kept in a repository must name its study file in any clone of it."""
    from uavform.sim.batch import _study_manifest
    f = study_file(tmp_path, levels=["double-integrator"], seeds=[1])
    monkeypatch.chdir(tmp_path)
    assert _study_manifest(load_study(f))["study_file"] == f.name
    monkeypatch.chdir(tmp_path.parent.parent)
    inside = _study_manifest(load_study(f))["study_file"]
    assert not Path(inside).is_absolute() and (tmp_path.parent.parent / inside).resolve() == f.resolve()
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    monkeypatch.chdir(outside)
    assert _study_manifest(load_study(f))["study_file"] == str(f.resolve())
