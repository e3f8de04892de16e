"""``uavform batch STUDY``: many runs on all local cores, or on Dask distributed.

Output folder:

    DIR/study.json         the expanded study (run ids, levels, seeds, parameters)
    DIR/runs/<id>.json     one file per finished run: its results-table row (atomic)
    DIR/histories/<id>/    each run's run folder (scenario.yaml, history.npz, metrics.json, as
                           ``uavform.sim.record`` writes and ``load_run`` reads it), when the
                           study keeps histories
    DIR/results.csv        one row per run, in run order: parameters (``param.*``, with the
                           sizes of a sample's offsets as ``input.*``), seed, level, status,
                           reason and every metric, named by ``record.flatten_metrics`` as in
                           comparison.csv (rebuilt from runs/ at the end)
    DIR/timings.csv        wall time per run (kept apart so results.csv is reproducible)

Results are CSV rather than Parquet: pandas reads it directly (``pd.read_csv``), it needs
no extra dependency, and it diffs and greps; floats are written with ``repr`` so they
round-trip exactly.

Crash safety: a run is done when its ``runs/<id>.json`` exists; each is written atomically
by the driver when the worker returns. Running the same command again on the same folder
skips what is done and redoes what was in flight, and the rebuilt table equals the one an
uninterrupted batch writes. A run that faults (collision, stall, ...) is an ordinary
outcome; one that raises is recorded with status ``error`` and its reason, and the batch
goes on. Workers receive plain data (``RunSpec``) and return plain data, so the same code
runs on a process pool, a Dask LocalCluster, or a remote Dask scheduler.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import os
import shutil
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from uavform.sim import atomic
from uavform.errors import InputError, UavformError
from uavform.config.study import RunSpec, Study
from uavform.sim.record import Run, csv_cell, flatten_metrics, write_files

FIRST_COLUMNS = ["index", "run_id", "level", "seed"]
RESULT_COLUMNS = ["status", "status_reason", "end_time_s"]
# the run's identity has its own columns; the wall time goes to timings.csv, so that
# results.csv is the same on every machine
NOT_IN_TABLE = ("model", "seed", "wall_time_s")


def run_spec(spec: RunSpec) -> dict:
    """Worker: fly one run; never raises (a failure is a row with its reason)."""
    from uavform.config.scenario import scenario_from_dict
    from uavform.sim.loop import simulate

    t0 = time.perf_counter()
    history = None
    try:
        scenario = scenario_from_dict(spec.scenario, spec.source)
        run = Run.from_result(simulate(scenario, spec.level, spec.seed))
        metrics = run.metrics
        if spec.keep_history:
            history = run.files()  # plain bytes: the driver writes the run folder
    except InputError as exc:
        metrics = {"status": "invalid_input", "status_reason": str(exc), "end_time_s": 0.0}
    except Exception as exc:  # recorded, never lost: the batch goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        metrics = {"status": "error", "end_time_s": 0.0,
                   "status_reason": f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})"}
    row = {"index": spec.index, "run_id": spec.run_id, "level": spec.level, "seed": spec.seed}
    row.update({f"param.{k}": v for k, v in spec.params.items()})
    row.update({f"input.{k}": v for k, v in spec.inputs.items()})
    row.update({k: metrics.get(k) for k in RESULT_COLUMNS})
    row.update(flatten_metrics(metrics, omit=NOT_IN_TABLE))
    return {"row": row, "wall_time_s": time.perf_counter() - t0, "history": history}


def table_text(rows: list[dict]) -> str:
    keys = []
    seen = set(FIRST_COLUMNS)
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                keys.append(k)
    params = sorted(k for k in keys if k.startswith(("param.", "input.")))
    rest = [k for k in keys if not k.startswith(("param.", "input.")) and k not in RESULT_COLUMNS]
    columns = FIRST_COLUMNS + params + RESULT_COLUMNS + sorted(rest)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([csv_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def _study_manifest(study: Study) -> dict:
    return {"name": study.name, "study_file": str(study.path.resolve()),
            "runs": [{"index": r.index, "run_id": r.run_id, "level": r.level, "seed": r.seed,
                      "params": r.params, "digest": r.digest()} for r in study.runs]}


def _same_study(manifest_file: Path, manifest: dict) -> bool:
    try:
        return json.loads(manifest_file.read_text())["runs"] == manifest["runs"]
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _prepare_folder(study: Study, out: Path, force: bool) -> None:
    manifest = _study_manifest(study)
    existing = out / "study.json"
    if out.exists():
        same = _same_study(existing, manifest)
        if force:
            shutil.rmtree(out)
        elif not same:
            raise atomic.OutputError(f"{out}: folder exists and holds another study or no study "
                                     f"(use --force to replace it, or another --out)")
    atomic.prepare_output(out, force=True)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    if study.runs and study.runs[0].keep_history:
        (out / "histories").mkdir(exist_ok=True)
    for leftover in list((out / "runs").glob(".*.tmp*")) + list(out.glob("histories/.*.tmp*")):
        leftover.unlink(missing_ok=True)  # a killed batch's half-written files
    atomic.write_json(existing, manifest)


def _commit(out: Path, spec: RunSpec, result: dict) -> None:
    if result["history"] is not None:
        write_files(out / "histories" / spec.run_id, result["history"])
    record = {"row": result["row"], "wall_time_s": result["wall_time_s"]}
    atomic.write_json(out / "runs" / f"{spec.run_id}.json", record)  # the run is done from here


def assemble(study: Study, out: Path) -> tuple[list[dict], int]:
    """Rebuild results.csv and timings.csv from the finished runs; returns rows, missing."""
    rows, timings, missing = [], [], 0
    for spec in study.runs:
        f = out / "runs" / f"{spec.run_id}.json"
        if not f.is_file():
            missing += 1
            continue
        record = json.loads(f.read_text())
        rows.append(record["row"])
        timings.append({"index": spec.index, "run_id": spec.run_id, "wall_time_s": record["wall_time_s"]})
    atomic.write_text(out / "results.csv", table_text(rows))
    atomic.write_text(out / "timings.csv", table_text(timings))
    return rows, missing


def _progress(total: int, initial: int):
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, dynamic_ncols=True,
                disable=None, smoothing=0.1)


def _run_local(todo, workers, on_done):
    if workers == 1:
        for spec in todo:
            on_done(spec, run_spec(spec))
        return
    try:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_spec, spec): spec for spec in todo}
            for fut in as_completed(futures):
                on_done(futures[fut], fut.result())
    except BrokenProcessPool:  # a worker died outright (a crash in native code, out of memory)
        raise UavformError("a worker process died; the finished runs are kept: run the same command "
                           "again to resume (with --workers 1 to see which run kills it)") from None


def _run_dask(todo, workers, scheduler, on_done):
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:
        raise UavformError("--executor dask needs Dask distributed: pip install 'uavform[dask]'") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        futures = {client.submit(run_spec, spec, key=f"uavform-run-{spec.run_id}", pure=False): spec
                   for spec in todo}
        for fut in dask_completed(list(futures)):
            on_done(futures[fut], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_batch(study: Study, out, workers: int | None = None, executor: str = "local",
              scheduler: str | None = None, force: bool = False) -> dict:
    out = Path(out)
    workers = workers or os.cpu_count() or 1
    _prepare_folder(study, out, force)
    todo = [s for s in study.runs if not (out / "runs" / f"{s.run_id}.json").is_file()]
    skipped = len(study.runs) - len(todo)
    counts = {"ok": 0, "faulted": 0, "failed": 0}
    bar = _progress(len(study.runs), skipped)

    def on_done(spec, result):
        _commit(out, spec, result)
        status = result["row"]["status"]
        counts["ok" if status == "ok" else "failed" if status in ("error", "invalid_input") else "faulted"] += 1
        bar.update(1)

    t0 = time.perf_counter()
    try:
        if executor == "local":
            _run_local(todo, workers, on_done)
        elif executor == "dask":
            _run_dask(todo, workers, scheduler, on_done)
        else:
            raise UavformError(f"unknown executor {executor!r} (expected local or dask)")
    finally:
        bar.close()
        _, missing = assemble(study, out)
    summary = {"runs": len(study.runs), "done": counts["ok"] + counts["faulted"] + counts["failed"],
               **counts, "skipped": skipped, "missing": missing, "wall_time_s": time.perf_counter() - t0}
    atomic.write_json(out / "summary.json", summary)
    return summary
