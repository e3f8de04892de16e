"""The batch driver's files, formed faster and the same: ``atomic.json_text`` is
``json.dumps(indent=2)``'s text, ``atomic.write_many`` leaves each file whole and flushed
before it is renamed into place (and nothing half-written when it stops), the table's fast
lines are the csv writer's (a batch's results.csv among them), and a pool's worker starts
with the compiled kernel loaded and what it inherits frozen."""

from __future__ import annotations

import csv
import enum
import io
import json
import math
import os
import random
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from conftest import PAPER_FILES, write_yaml
from uavform.config.study import load_study
from uavform.sim import atomic, batch
from uavform.sim.provenance import scenario_digest
from uavform.sim.record import csv_cell, csv_table


class _Level(enum.IntEnum):
    HIGH = 3


SCALARS = [0, -7, 10**30, 1.5, -0.0, 1e-300, 1e16, 0.1 + 0.2, math.nan, math.inf, -math.inf, True, False, None,
           "", "a,b", "\u00fcn\u00ef\u2028", 'q"\\\n\t', np.float64(2.5), _Level.HIGH]


def _value(rng: random.Random, depth: int = 0):
    r = rng.random()
    if depth > 4 or r < 0.5:
        return rng.choice(SCALARS)
    if r < 0.75:
        return {rng.choice(["k", "\u00e9", "a b", "", "x" * rng.randint(1, 5)]) + str(i): _value(rng, depth + 1)
                for i in range(rng.randint(0, 5))}
    items = [_value(rng, depth + 1) for _ in range(rng.randint(0, 5))]
    return items if rng.random() < 0.8 else tuple(items)


def test_json_text_is_the_indented_json_dumps_text():
    rng = random.Random(29)
    values = [_value(rng) for _ in range(3000)]
    values += [{1: 2, 2.5: [1, {3: 4}]}, {True: 1, None: 2, 1.5: 3}, {"a": {1: {"b": [1]}}}, [[]], [{}], {"a": {}},
               {"row": {f"m[{i}]": i * 0.37 for i in range(130)}, "provenance": {"law": {"files": ["a.py"]}}}]
    for value in values:
        assert atomic.json_text(value) == json.dumps(value, indent=2, allow_nan=True) + "\n"


def test_json_text_refuses_what_json_dumps_refuses_and_says_the_same():
    cycle: list = []
    cycle.append(cycle)
    loop: dict = {"x": [1]}
    loop["y"] = loop
    for value in (cycle, loop, {"z": np.zeros(2)}, [object()], {(1, 2): 3}):
        with pytest.raises((TypeError, ValueError)) as expected:
            json.dumps(value, indent=2)
        with pytest.raises(type(expected.value)) as got:
            atomic.json_text(value)
        assert str(got.value) == str(expected.value)


@pytest.mark.parametrize("threads", [None, 4])
def test_write_many_writes_each_file_whole_with_the_usual_mode(tmp_path, threads):
    files = [(tmp_path / f"{k}.json", f"file {k}\n".encode() * (k + 1)) for k in range(40)]
    executor = ThreadPoolExecutor(threads) if threads else None
    try:
        atomic.write_many(files, executor)
    finally:
        if executor:
            executor.shutdown()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p, _ in files)  # no temporary left
    for path, data in files:
        assert path.read_bytes() == data
        assert path.stat().st_mode & 0o777 == atomic.FILE_MODE


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="names a file descriptor's file through /proc")
def test_write_many_flushes_each_file_before_it_is_renamed_into_place(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append(("flushed", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    def replace(src, dst):
        events.append(("renamed", str(src)))
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    monkeypatch.setattr(atomic.os, "replace", replace)
    with ThreadPoolExecutor(3) as executor:
        atomic.write_many([(tmp_path / f"{k}.json", b"{}\n") for k in range(10)], executor)
    renamed = [name for what, name in events if what == "renamed"]
    assert len(renamed) == 10
    for name in renamed:
        assert events.index(("flushed", name)) < events.index(("renamed", name))


@pytest.mark.parametrize("stop", [KeyboardInterrupt, OSError])
def test_write_many_stopped_midway_leaves_whole_files_or_none(tmp_path, monkeypatch, stop):
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 4:
            raise stop("stopped")
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    files = [(tmp_path / f"{k}.json", f"{k}\n".encode()) for k in range(8)]
    with pytest.raises(stop):
        atomic.write_many(files)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0.json", "1.json", "2.json"]
    assert all((tmp_path / f"{k}.json").read_bytes() == f"{k}\n".encode() for k in range(3))


def test_write_many_that_fails_to_flush_leaves_nothing(tmp_path, monkeypatch):
    def full(fds):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic, "_fsync_each", full)
    with ThreadPoolExecutor(2) as executor, pytest.raises(OSError, match="No space"):
        atomic.write_many([(tmp_path / f"{k}.json", b"{}\n") for k in range(5)], executor)
    assert list(tmp_path.iterdir()) == []


def _written_by_the_csv_writer(columns, rows) -> str:
    """The table as the csv writer writes it, every line (the cells by csv_cell)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([csv_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def test_the_tables_fast_lines_are_the_csv_writers():
    rows = [{"index": 0, "run_id": "a", "x": 1.5, "y": None, "z": "plain"},
            {"index": 1, "run_id": "b", "x": "2.25", "y": "has,comma", "z": 'a "quote"'},
            {"index": 2, "run_id": "c", "x": math.nan, "y": True, "z": "line\nbreak"},
            {"index": 3, "run_id": "d", "x": -math.inf, "y": [1.0, 2.0], "z": "carriage\rreturn"},
            {"index": 4, "run_id": "e", "x": np.float64(0.1), "y": _Level.HIGH, "w": "", "z": 10**20}]
    columns = ["index", "run_id", "w", "x", "y", "z", "missing"]
    assert csv_table(columns, rows) == _written_by_the_csv_writer(columns, rows)
    assert csv_table(["only"], [{"only": ""}, {"only": None}, {"only": "x"}]) == \
        _written_by_the_csv_writer(["only"], [{"only": ""}, {"only": None}, {"only": "x"}])
    assert csv_table(["a,b", "c"], rows) == _written_by_the_csv_writer(["a,b", "c"], rows)


def test_a_study_runs_digest_is_its_provenances_scenario_digest(tmp_path):
    f = write_yaml(tmp_path / "st.yaml", {"name": "st", "base": str(PAPER_FILES["paper_a"]),
                                          "levels": ["double-integrator", "point-mass"], "seeds": [1, 2],
                                          "samples": {"count": 2, "seed": 3, "position_sigma_m": 1.0}})
    for spec in load_study(f).runs:
        assert spec.digest() == scenario_digest(spec.scenario, spec.level, spec.seed)


def test_a_batchs_table_with_a_vector_axis_is_the_csv_writers(tmp_path):
    f = write_yaml(tmp_path / "st.yaml", {"name": "st", "base": str(PAPER_FILES["paper_a"]),
                                          "levels": ["double-integrator"], "seeds": [1],
                                          "overrides": {"timing": {"duration_s": 2.0}},
                                          "grid": {"uavs.0.position_m": [[0.0, -200.0, 70.0], [0.0, -210.0, 70.5]]}})
    study = load_study(f)
    out = tmp_path / "out"
    batch.run_batch(study, out, workers=1)
    rows = [json.loads((out / "runs" / f"{spec.run_id}.json").read_text())["row"] for spec in study.runs]
    table = (out / "results.csv").read_text()
    assert table == csv_table(table.splitlines()[0].split(","), rows)
    assert '"[0.0, -210.0, 70.5]"' in table


def test_a_pool_worker_starts_with_what_it_inherits_out_of_the_collectors_sight():
    import gc
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1, initializer=batch._worker_signals) as pool:
        assert pool.submit(gc.get_freeze_count).result() > 0
    assert gc.get_freeze_count() == 0  # the driver's own collector as it was


def test_the_driver_loads_the_compiled_kernel_before_its_pool_forks(tmp_path):
    """In a fresh process (the kernel not loaded yet): after ``_load_kernel_before_fork`` the
    kernel's machine code is in the driver (its numba functions hold compiled signatures), for
    the forked workers to start with; with the compiled kernel off, nothing is loaded; the
    caller's multiprocessing start method is left unfixed either way."""
    import subprocess
    import sys

    pytest.importorskip("numba")
    f = write_yaml(tmp_path / "st.yaml", {"name": "st", "base": str(PAPER_FILES["paper_a"]),
                                          "levels": ["point-mass"], "seeds": [1],
                                          "overrides": {"timing": {"duration_s": 2.0}},
                                          "samples": {"count": 32, "seed": 3, "position_sigma_m": 1.0}})
    code = ("import sys; from uavform.config.study import load_study; from uavform.sim import batch; "
            f"tasks = batch.ensemble_chunks(load_study({str(f)!r}).runs, 2); "
            "assert max(map(len, tasks)) > 1; batch._load_kernel_before_fork(tasks); "
            "import multiprocessing; assert multiprocessing.get_start_method(allow_none=True) is None; "
            "k = sys.modules.get('uavform.sim.compiled_kernels'); "
            "print(0 if k is None else sum(len(getattr(f, 'signatures', ())) for f in vars(k).values()))")
    for env, loaded in ({"UAVFORM_COMPILED": "1"}, True), ({"UAVFORM_COMPILED": "0"}, False):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, **env}, check=True).stdout
        assert (int(out) > 0) is loaded, (env, out)
