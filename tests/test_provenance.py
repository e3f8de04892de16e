"""A run is keyed by everything that decides it: editing a law's file (or a helper module
of its folder that it imports) between two batches flies that law's runs again, with the new
numbers; an unchanged study flies nothing again; failed runs are retried unless
``--no-retry``; ``metrics.json`` records the fingerprint's parts; an edited law is the one
that flies in the same process too."""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from conftest import PAPER_FILES, write_yaml
from uavform.config.study import load_study
from uavform.sim.batch import run_batch

LAW = '''from uavform.laws import LawOutput, WangXin2013
from gains import GAIN


class Scaled(WangXin2013):
    """The paper's law, its command scaled by a gain of the helper module."""

    def __call__(self, inp):
        out = super().__call__(inp)
        return LawOutput(accel={factor} * GAIN * out.accel)
'''


def write_law(folder: Path, factor: str = "1", gain: str = "1") -> None:
    """The law and its helper (each edit below changes a file's size: a .pyc is matched to its
    source by size and mtime in whole seconds)."""
    (folder / "scaled_law.py").write_text(LAW.format(factor=factor))
    (folder / "gains.py").write_text(f"GAIN = {gain}\n")


@pytest.fixture
def law_folder(tmp_path, monkeypatch):
    folder = tmp_path / "laws"
    folder.mkdir()
    write_law(folder)
    monkeypatch.syspath_prepend(str(folder))
    return folder


def study(tmp_path: Path, cases=None) -> Path:
    return write_yaml(tmp_path / "st.yaml", {
        "name": "st", "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator"], "seeds": [1, 2],
        "overrides": {"timing": {"duration_s": 4.0}}, "keep_history": True,
        "cases": cases or {"paper": {}, "scaled": {"law": {"name": "scaled_law:Scaled"}}}})


def table(out: Path) -> dict[tuple, dict]:
    with open(out / "results.csv", newline="") as fh:
        return {(r["param.case"], r["seed"]): r for r in csv.DictReader(fh)}


def test_editing_a_law_flies_its_runs_again_and_nothing_else(tmp_path, law_folder):
    st, out = study(tmp_path), tmp_path / "b"
    lines = []
    first = run_batch(load_study(st), out, workers=1, notify=lines.append)
    assert first["done"] == 4 and first["reflown"] == 0 and not lines
    before = table(out)

    again = run_batch(load_study(st), out, workers=1, notify=lines.append)
    assert (again["done"], again["skipped"], again["reflown"]) == (0, 4, 0) and not lines

    write_law(law_folder, factor="0.5")  # the law's own file
    edited = run_batch(load_study(st), out, workers=1, notify=lines.append)
    assert (edited["done"], edited["skipped"], edited["reflown"]) == (2, 2, 2)
    assert lines == ["flying 2 finished runs of 4 again: 2 because its law source changed"]
    after = table(out)
    for key, row in after.items():
        same = row["formation_error_final_m"] == before[key]["formation_error_final_m"]
        assert same == (key[0] == "paper"), key  # the scaled law's numbers changed, the paper's did not

    lines.clear()
    write_law(law_folder, factor="0.5", gain="0.25")  # a helper module of the law's folder
    helper = run_batch(load_study(st), out, workers=2, notify=lines.append)
    assert helper["reflown"] == 2 and "law source changed" in lines[0]
    assert table(out)[("scaled", "1")]["formation_error_final_m"] != after[("scaled", "1")]["formation_error_final_m"]


def test_metrics_and_run_records_hold_the_fingerprint_parts(tmp_path, law_folder):
    out = tmp_path / "b"
    run_batch(load_study(study(tmp_path)), out, workers=1)
    st = load_study(study(tmp_path))
    spec = next(s for s in st.runs if s.params["case"] == "scaled")
    metrics = json.loads((out / "histories" / spec.run_id / "metrics.json").read_text())
    parts = metrics["provenance"]
    assert set(parts) == {"scenario_sha256", "law", "airframe", "versions"}
    assert parts["law"]["class"] == "scaled_law:Scaled" and parts["law"]["files"] == ["scaled_law.py", "gains.py"]
    assert parts["airframe"]["jsbsim"] == "uav20" and len(parts["airframe"]["files_sha256"]) == 16
    import numpy
    import uavform
    assert parts["versions"]["numpy"] == numpy.__version__ and parts["versions"]["uavform"] == uavform.__version__
    record = json.loads((out / "runs" / f"{spec.run_id}.json").read_text())
    assert record["provenance"]["law"] == parts["law"] and len(record["fingerprint"]) == 16
    assert "provenance.law.class" not in (out / "results.csv").read_text()  # a record, not a metric


def test_a_record_without_a_fingerprint_or_with_other_versions_is_flown_again(tmp_path, law_folder):
    st, out = study(tmp_path, cases={"paper": {}}), tmp_path / "b"
    run_batch(load_study(st), out, workers=1)
    runs = sorted((out / "runs").glob("*.json"))
    old = json.loads(runs[0].read_text())
    old["provenance"]["versions"] = {**old["provenance"]["versions"], "numpy": "1.0.0"}
    old["fingerprint"] = "0" * 16
    runs[0].write_text(json.dumps(old))
    legacy = json.loads(runs[1].read_text())
    del legacy["fingerprint"], legacy["provenance"]
    runs[1].write_text(json.dumps(legacy))
    lines = []
    s = run_batch(load_study(st), out, workers=1, notify=lines.append)
    assert s["reflown"] == 2
    assert "1 because its versions (numpy 1.0.0 -> " in lines[0] and "1 because no fingerprint recorded" in lines[0]


def test_failed_runs_are_retried_unless_told_not_to(tmp_path, law_folder):
    (law_folder / "flaky_law.py").write_text(
        "from uavform.laws import WangXin2013\n"
        "class Flaky(WangXin2013):\n"
        "    def __call__(self, inp):\n"
        "        raise RuntimeError('not yet')\n")
    st, out = study(tmp_path, cases={"flaky": {"law": {"name": "flaky_law:Flaky"}}}), tmp_path / "b"
    first = run_batch(load_study(st), out, workers=1)
    assert first["failed"] == 2 and {f["status"] for f in first["failures"]} == {"law_error"}
    lines = []
    kept = run_batch(load_study(st), out, workers=1, retry=False, notify=lines.append)
    assert kept["reflown"] == 0 and kept["skipped"] == 2 and len(kept["failures"]) == 2 and not lines
    retried = run_batch(load_study(st), out, workers=1, notify=lines.append)
    assert retried["reflown"] == 2 and retried["failed"] == 2
    assert lines == ["flying 2 finished runs of 2 again: 2 because it failed before (law_error) "
                     "(--no-retry keeps failed runs)"]
    import uavform  # the Python interface keeps them too when told, and retries them by default
    assert uavform.run_study(st, out=out, workers=1, retry=False).summary["reflown"] == 0
    assert uavform.run_study(st, out=out, workers=1).summary["reflown"] == 2


def test_the_command_says_in_one_line_what_it_flies_again(tmp_path, law_folder):
    st, out = study(tmp_path), tmp_path / "b"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(law_folder), os.environ.get("PYTHONPATH", "")])}

    def batch(*extra):
        return subprocess.run([sys.executable, "-m", "uavform.cli", "batch", str(st), "--out", str(out),
                               "--workers", "1", *extra], capture_output=True, text=True, env=env, timeout=300)

    assert batch().returncode == 0
    unchanged = batch()
    assert unchanged.returncode == 0 and unchanged.stderr == "" and "skipped 4 (already done)" in unchanged.stdout
    write_law(law_folder, factor="2.0")
    edited = batch()
    assert edited.returncode == 0, edited.stderr
    assert edited.stderr.strip().splitlines() == [
        "uavform batch: flying 2 finished runs of 4 again: 2 because its law source changed"]
    assert "done 2" in edited.stdout and "flown again 2" in edited.stdout


def test_an_edited_law_flies_in_the_same_process(tmp_path, law_folder):
    import uavform

    sc = uavform.load_scenario(PAPER_FILES["paper_a"]).with_changes(timing={"duration_s": 1.0},
                                                                     law={"name": "scaled_law:Scaled"})
    one = uavform.simulate(sc, "double-integrator")
    write_law(law_folder, factor="0.5")
    half = uavform.simulate(sc, "double-integrator")
    assert half.history["accel_cmd"][0] == pytest.approx(0.5 * one.history["accel_cmd"][0])
    assert half.metrics["provenance"]["law"]["source_sha256"] != one.metrics["provenance"]["law"]["source_sha256"]


def test_versions_say_whether_the_compiled_kernel_flies(monkeypatch):
    """Its last bits differ from numpy's: the fingerprint tells the two installs apart."""
    from uavform.sim import provenance  # noqa: PLC0415 (one test's import)

    monkeypatch.setenv("UAVFORM_COMPILED", "0")
    assert provenance.versions()["compiled"] == "off"
    monkeypatch.setenv("UAVFORM_COMPILED", "1")   # asked each time, not kept from the first call
    assert provenance.versions()["compiled"] == ("off" if importlib.util.find_spec("numba") is None
                                                 else "numba " + metadata.version("numba"))


def test_a_plans_shared_cache_keeps_each_airframe_and_its_params_apart():
    """One plan reads each airframe's files once (``spec_provenance``'s cache) and still gives
    every run its own airframe's identity, params included."""
    from uavform.sim.provenance import airframe_identity, spec_provenance

    cache: dict = {}
    runs = [{"airframe": {"jsbsim": "uav20"}}, {"airframe": {"jsbsim": "uav7"}},
            {"airframe": {"jsbsim": "uav20", "params": {"mass_kg": 21.0}}}, {}]
    parts = [spec_provenance(d, "jsbsim", 1, cache)["airframe"] for d in runs]
    assert parts == [airframe_identity("uav20"), airframe_identity("uav7"),
                     airframe_identity("uav20", {"mass_kg": 21.0}), airframe_identity("uav20")]
    assert parts[0]["files_sha256"] != parts[1]["files_sha256"] and parts[2]["params"] == {"mass_kg": 21.0}
    assert spec_provenance(runs[1], "jsbsim", 1, cache)["airframe"] is parts[1]  # read once
