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

Ensembles: the runs that share a level and a scenario shape (they differ only in initial
state and seed: a Monte Carlo's samples and gust seeds) are flown as ensembles
(:mod:`uavform.sim.ensemble`), one chunk of them per task (:func:`ensemble_chunks`); each
run's row is the one it gets flown alone. Runs the ensemble cannot fly (the 6-DOF level, a
law without an ensemble form, modelled links or sensing, scripted faults) and the runs of a
small study are one task each, as before; each run's record (``runs/<id>.json``,
``flown``) and the summary (``ensemble``) say how the runs were flown and why.

Refine: a study with ``refine: {metric, worst, level}`` then flies its worst runs by that
metric again at ``level`` into ``DIR/refine/`` (a batch folder of its own) and writes
``DIR/refine.json``: each beside its idealized twin (:func:`refine_batch`).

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

Interruption (a ``KeyboardInterrupt``: Ctrl-C, or SIGTERM through the command line): the
pending runs are cancelled and the workers this batch started are stopped at once (pool
workers and LocalCluster processes are terminated; they ignore SIGINT themselves, so a
Ctrl-C at the terminal, which reaches the whole process group, is the driver's to handle).
Every run that finished before the signal is kept, results.csv is assembled from them, and
``BatchInterrupted`` says how many. On a remote scheduler the cluster is not ours to stop:
the runs are cancelled there, and a run a worker is in the middle of flies to its end (Dask
cannot stop a running task) and is dropped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import json
import logging
import multiprocessing
import os
import re
import shutil
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from tqdm import tqdm

from uavform.sim import atomic
from uavform.errors import InputError, UavformError
from uavform.config.scenario import scenario_from_dict, scenario_like
from uavform.config.study import RunSpec, Study, _run_id
from uavform.laws.base import DEFAULT_LAW, get_law, local_sources
from uavform.setup import resolve
from uavform.sim import loop  # loop.simulate looked up at each run (a test may stand in for it)
from uavform.sim import compiled
from uavform.sim.compiled import FLOWN as COMPILED_FLOWN
from uavform.sim.ensemble import (ENSEMBLE_LEVELS, VARYING_UAV_FIELDS, EnsembleSimulation, HistoryBuffers, chunk_size, shape_key,
                                  simulate_ensemble, unsupported)
from uavform.sim.metrics import apply_escape_bounds, compute_metrics_many
from uavform.sim.provenance import changed_parts, fingerprint, provenance, scenario_digest, spec_provenance
from uavform.sim.record import FAILED_STATUSES, Run, csv_table, decimated_history, flatten_metrics, write_files

FIRST_COLUMNS = ["index", "run_id", "level", "seed"]
RESULT_COLUMNS = ["status", "status_reason", "end_time_s"]
# the run's identity has its own columns; the wall time goes to timings.csv, so that
# results.csv is the same on every machine
NOT_IN_TABLE = ("model", "seed", "wall_time_s")
FAILED = FAILED_STATUSES  # a run that ends so did not fly to an outcome: the batch exits nonzero
# the failures a resumed batch flies again unless told not to (an invalid input is the
# scenario's own, decided at load: it would fail the same way)
RETRIED = ("error", "law_error")


def _caused_by_interrupt(exc: BaseException) -> bool:
    """The exception was raised while a KeyboardInterrupt was being handled (e.g. numpy's
    savez closing its zip file after a Ctrl-C mid-write raises ValueError in its place)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__context__
    return False


def run_spec(spec: RunSpec) -> dict:
    """Worker: fly one run; never raises (a failure is a row with its reason)."""

    t0 = time.perf_counter()
    try:
        scenario = scenario_from_dict(spec.scenario, spec.source)
        return _outcome(spec, loop.simulate(scenario, spec.level, spec.seed), t0)
    except Exception as exc:  # noqa: BLE001 (recorded, never lost: the batch goes on)
        return _failed(spec, exc, t0)


def _outcome(spec: RunSpec, result, t0: float, wall_time_s: float | None = None, flown: str | None = None,
             shared: dict | None = None, run: Run | None = None) -> dict:
    """A flown run's outcome for the driver: its table row, wall time and (kept) history.
    ``shared``: the provenance parts the runs of a chunk share (:func:`chunk_record`);
    ``run``: the run's record when formed already (:func:`chunk_records`)."""
    if run is None:
        run = Run.from_result(result) if shared is None else chunk_record(result, shared)
    history = _kept_files(run, result, spec) if spec.keep_history else None  # bytes: the driver writes them
    out = _row_of(spec, run.metrics, history, time.perf_counter() - t0 if wall_time_s is None else wall_time_s)
    if flown is not None:
        out["flown"] = flown
    return out


def _kept_files(run: Run, result, spec: RunSpec) -> dict[str, bytes]:
    """The run folder's files of a run whose study keeps its history: every tick, or every
    K-th (``keep_history: {every: K}``; an ensemble logged the arrays the metrics do not read
    at those ticks only)."""
    every = getattr(spec, "history_every", 1)
    if every == 1 and getattr(result, "sparse", None) is None:
        return run.files()
    return replace(run, history=decimated_history(run.history, every, getattr(result, "sparse", None))).files()


def _failed(spec: RunSpec, exc: Exception, t0: float) -> dict:
    """The outcome of a run that raised: ``invalid_input`` for bad input, ``error`` otherwise."""
    if isinstance(exc, InputError):
        metrics = {"status": "invalid_input", "status_reason": str(exc), "end_time_s": 0.0, "law": _law_of(spec)}
    else:  # recorded, never lost: the batch goes on
        if _caused_by_interrupt(exc):  # in-process (--workers 1): the run was stopped, not failed
            raise KeyboardInterrupt from exc
        last = traceback.extract_tb(exc.__traceback__)[-1]
        metrics = {"status": "error", "end_time_s": 0.0, "law": _law_of(spec),
                   "status_reason": f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})"}
    return _row_of(spec, metrics, None, time.perf_counter() - t0)


def _row_of(spec: RunSpec, metrics: dict, history, wall_time_s: float) -> dict:
    row = {"index": spec.index, "run_id": spec.run_id, "level": spec.level, "seed": spec.seed}
    row.update({f"param.{k}": v for k, v in spec.params.items()})
    row.update({f"input.{k}": v for k, v in spec.inputs.items()})
    row.update({k: metrics.get(k) for k in RESULT_COLUMNS})
    row.update(flatten_metrics(metrics, omit=NOT_IN_TABLE))
    return {"row": row, "wall_time_s": wall_time_s, "history": history}


def chunk_record(result, shared: dict) -> Run:
    """``Run.from_result(result)`` for a run of an ensemble chunk: the same record, with the
    provenance parts every run of the chunk shares (the law's, whose source digest parses the
    law's files, ~14 ms; the airframe's; the versions) formed once, in ``shared``."""
    return chunk_records([result], shared)[0]


def chunk_records(results: list, shared: dict, provenance_of=None, deferred_bounds: list | None = None) -> list[Run]:
    """:func:`chunk_record` of each of ``results`` (runs of one scenario shape, as an ensemble
    chunk's), their metrics reduced together (``uavform.sim.metrics.compute_metrics_many``).
    ``provenance_of``: which runs' records carry their provenance (a bool per run; default
    all): a batch that keeps no history writes no metrics.json, and its table has none.
    ``deferred_bounds``: gathers the runs' escape-bound encounters, their bounds filled in
    later (``uavform.sim.metrics.apply_escape_bounds``)."""
    runs = []
    for q, (result, (metrics, arrays)) in enumerate(zip(results, compute_metrics_many(results, deferred_bounds))):
        sc = result.scenario
        if provenance_of is None or provenance_of[q]:
            if not shared:
                shared.update(provenance(sc, result.level, result.seed))
            metrics["provenance"] = {**shared,
                                     "scenario_sha256": scenario_digest(sc.to_dict(), result.level, result.seed)}
        runs.append(Run(sc, result.level, result.seed, {**result.history, **arrays}, metrics,
                        getattr(result, "error", None)))
    return runs


def run_chunk(specs: list[RunSpec]) -> list[dict]:
    """Worker: fly the runs of one ensemble chunk (one level, one scenario shape) together
    (:mod:`uavform.sim.ensemble`), the records of the runs that end together formed together
    (:func:`chunk_records`) as they end; never raises. A run
    the ensemble cannot fly is flown alone (its outcome says why, ``flown``); a run with bad
    input is its own failed row. Returns one outcome per spec, in order."""
    if len(specs) == 1:
        return [run_spec(specs[0])]

    t0 = time.perf_counter()
    outcomes: list[dict | None] = [None] * len(specs)
    setups, where = [], []
    first = None  # the chunk's runs share a law and an airframe: resolved once
    for i, spec in enumerate(specs):
        try:
            if first is None:
                scenario = scenario_from_dict(spec.scenario, spec.source)
                first = setup = resolve(scenario, spec.level, spec.seed)
                like = (scenario, spec.scenario)
            else:  # a sample of the first's study: its UAVs and seed validated, the rest shared
                scenario = scenario_like(spec.scenario, spec.source, *like)
                setup = dataclasses.replace(first, scenario=scenario, seed=spec.seed)
            setups.append(setup)
            where.append(i)
        except Exception as exc:  # noqa: BLE001 (a failed row, as run_spec records it)
            outcomes[i] = _failed(spec, exc, t0)
    shared: dict = {}
    pending: list = []  # (spec index, result, flown) of the runs delivered together, not yet recorded
    # what each run's history must hold as it ends: the metrics' arrays only, unless the study keeps it
    keep = [spec.history_every for spec in specs if spec.keep_history]
    history = None if not keep else min(keep)
    # A chunk whose rows are all its runs leave (no history kept) bounds the escapes of all its
    # runs' encounters in one batch at its end: a batch of a whole task's encounters costs a
    # fraction of one bound's integration per encounter (docs/laws.md, 4b), and only the
    # metrics dicts wait for it, not the histories.
    deferred: list | None = [] if not keep else None
    waiting: list = []  # (spec index, metrics, wall time, flown) of rows that wait for their bounds

    def record():  # the pending runs' records formed at once, their histories then let go
        if not pending:
            return
        runs = chunk_records([result for _, result, _ in pending], shared,
                             [specs[i].keep_history for i, _, _ in pending], deferred)
        for (i, result, flown), run in zip(pending, runs):
            if deferred is not None:
                waiting.append((i, run.metrics, result.wall_time_s, flown))
            else:
                outcomes[i] = _outcome(specs[i], result, t0, wall_time_s=result.wall_time_s, flown=flown, run=run)
        pending.clear()

    def bound_and_row():  # the waiting rows' escape bounds in one batch, then their rows
        if deferred:
            apply_escape_bounds(deferred)
        for i, metrics, wall_time_s, flown in waiting:
            outcomes[i] = _row_of(specs[i], metrics, None, wall_time_s)
            if flown is not None:
                outcomes[i]["flown"] = flown
        deferred.clear()
        waiting.clear()

    def finished(j, result, flown):  # streamed: a group of runs that ended together becomes records at once
        if pending and not _delivered_together(pending[-1][1], result):
            record()
        pending.append((where[j], result, flown))
        if _last_of_block(result):  # the group is whole: its records formed, its arrays let go
            record()

    try:
        _fly_chunk([specs[i] for i in where], setups, finished, history)
        record()
        if deferred is not None:
            bound_and_row()
    except Exception as exc:  # noqa: BLE001 (the ensemble's own failure: its runs are flown alone)
        if _caused_by_interrupt(exc):
            raise KeyboardInterrupt from exc
        pending.clear()
        waiting.clear()
        for i, spec in enumerate(specs):
            if outcomes[i] is None:
                outcomes[i] = run_spec(spec)
                outcomes[i]["flown"] = f"run by run: the ensemble failed ({type(exc).__name__}: {exc})"
    return outcomes


def _fly_chunk(specs: list[RunSpec], setups: list, on_result, history) -> None:
    """``simulate_ensemble`` of one task's runs: a task of :func:`ensemble_chunks` is one level
    and one scenario shape, so what decides whether and how its runs share an ensemble is
    asked once, not run by run (the law built, the shape's key formed); runs of several shapes
    go to ``simulate_ensemble`` as they are."""
    first = specs[0]
    if not all(spec.level == first.level and _same_shape(spec.scenario, first.scenario) for spec in specs[1:]):
        simulate_ensemble(setups, chunk=len(setups), on_result=on_result, history=history)
        return
    why = unsupported(setups[0])
    if why is not None:
        for j, setup in enumerate(setups):
            on_result(j, loop.simulate(setup.scenario, setup.level, setup.seed, setup=setup), f"run by run: {why}")
    elif compiled.simulate_chunk(setups, on_result) is None:  # None: numpy flies it
        EnsembleSimulation(setups, history=history, on_result=on_result, buffers=_WORKER_BUFFERS).run()


def _same_shape(a: dict, b: dict) -> bool:
    """Whether two scenarios (plain dicts) share an ensemble's shape (``shape_key``'s test,
    without forming the keys): equal but for the seed and the UAVs' initial states."""
    if a.keys() != b.keys() or len(a.get("uavs") or ()) != len(b.get("uavs") or ()):
        return False
    if any(a[k] != b[k] for k in a if k not in ("seed", "uavs")):
        return False
    return all({k: v for k, v in ua.items() if k not in VARYING_UAV_FIELDS}
               == {k: v for k, v in ub.items() if k not in VARYING_UAV_FIELDS}
               for ua, ub in zip(a.get("uavs") or (), b.get("uavs") or ()))


def _delivered_together(a, b) -> bool:
    """Whether two runs' histories are rows of one block of memory (an ensemble delivers the
    runs that end at one tick so, in groups): their records are then formed together."""
    ta, tb = a.history.get("t"), b.history.get("t")
    return ta is not None and tb is not None and ta.base is not None and ta.base is tb.base


def _last_of_block(result) -> bool:
    """Whether a run's history is the last row of the block of memory its group's histories are
    rows of (:func:`_delivered_together`): no later run of its group follows."""
    t = result.history.get("t")
    base = None if t is None else t.base
    if base is None or base.ndim != 2 or not base.flags.c_contiguous:
        return False
    row = (t.__array_interface__["data"][0] - base.__array_interface__["data"][0]) // base.strides[0]
    return row == base.shape[0] - 1


def ensemble_chunks(todo: list[RunSpec], workers: int, ensemble: bool = True,
                    why: dict | None = None) -> list[list[RunSpec]]:
    """The todo runs as tasks: the runs of one level and one scenario shape (they differ only
    in initial state and seed, ``uavform.sim.ensemble.shape_key``) in chunks of at most
    ``chunk_size`` (the memory of the chunk's histories: the metrics' arrays only unless the study
    keeps histories) and about ``len / (ENSEMBLE_SPLIT x workers)``, so that every worker has
    tasks; a chunk smaller than ``MIN_ENSEMBLE`` (a small study), a level the ensemble does not
    fly, or ``ensemble`` False: one run per task, as without ensembles. A shape the ensemble
    cannot fly (a law without an ensemble form, modelled links, ...: judged on its first run)
    is one run per task too, and ``why``, if a dict, gets each such run id -> the reason."""

    if not ensemble:
        return [[spec] for spec in todo]
    groups: dict[str, list[RunSpec]] = {}
    for spec in todo:
        key = shape_key(spec.scenario, spec.level) if spec.level in ENSEMBLE_LEVELS else spec.run_id
        groups.setdefault(key, []).append(spec)
    tasks = []
    for group in groups.values():
        size = min(_chunk_size(group[0]), -(-len(group) // (ENSEMBLE_SPLIT * max(1, workers))))
        reason = _not_an_ensemble(group[0]) if size >= MIN_ENSEMBLE else None
        if size < MIN_ENSEMBLE or reason is not None:
            tasks.extend([spec] for spec in group)
            if reason is not None and why is not None:
                why.update((spec.run_id, f"run by run: {reason}") for spec in group)
            continue
        tasks.extend(group[k:k + size] for k in range(0, len(group), size))
    return sorted(tasks, key=lambda task: task[0].index)


def _chunk_size(spec: RunSpec) -> int:
    """Runs per ensemble chunk of ``spec``'s shape (``uavform.sim.ensemble.chunk_size``), from
    its scenario's timing, UAVs and obstacles and the history its study keeps."""
    if spec.level not in ENSEMBLE_LEVELS:
        return 1
    try:  # a study's scenarios have every default filled in
        timing, n = spec.scenario["timing"], len(spec.scenario["uavs"])
        n_ticks = int(round(timing["duration_s"] * timing["guidance_rate_hz"])) + 1
        m = n + len(spec.scenario.get("obstacles") or [])
    except (KeyError, TypeError, ValueError):  # a bad input: its worker says so, run by run
        return 1
    return chunk_size(n_ticks, max(1, n), max(1, m), spec.level, spec.history_every if spec.keep_history else None)


def _not_an_ensemble(spec: RunSpec) -> str | None:
    """Why the runs of ``spec``'s shape cannot fly as an ensemble (None: they can, or the
    run's input is bad, which its worker reports)."""

    try:
        return unsupported(resolve(scenario_from_dict(spec.scenario, spec.source), spec.level, spec.seed))
    except Exception:  # noqa: BLE001 (a bad input or a law that cannot be built: the worker says so)
        return None


MIN_ENSEMBLE = 8  # below this many runs per chunk an ensemble gains little over a pool of single runs
ENSEMBLE_SPLIT = 2  # chunks per worker at least (the load balanced, an interruption loses less)


def _law_of(spec: RunSpec) -> dict:
    """The law a run was to fly, as its scenario names it (a run that failed before its
    metrics were computed still says which law it was)."""
    law = spec.scenario.get("law") or {}
    return {"name": law.get("name", DEFAULT_LAW), "params": dict(law.get("params") or {})}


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
    return csv_table(FIRST_COLUMNS + params + RESULT_COLUMNS + sorted(rest), rows)



def _portable_path(path: Path) -> str:
    """``path`` relative to the working folder when it lies inside it (a batch folder kept in a
    repository then names its study file in any clone), else absolute."""
    path = path.resolve()
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _study_manifest(study: Study, digests: list[str] | None = None) -> dict:
    """study.json's record; ``digests``: the runs' ``RunSpec.digest()``, when formed already."""
    digests = [r.digest() for r in study.runs] if digests is None else digests
    return {"name": study.name, "study_file": _portable_path(study.path),
            "runs": [{"index": r.index, "run_id": r.run_id, "level": r.level, "seed": r.seed,
                      "params": r.params, "digest": digest} for r, digest in zip(study.runs, digests)]}


def _same_study(manifest_file: Path, manifest: dict) -> bool:
    try:
        return json.loads(manifest_file.read_text())["runs"] == manifest["runs"]
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _prepare_folder(study: Study, out: Path, force: bool, digests: list[str] | None = None) -> None:
    manifest = _study_manifest(study, digests)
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


# the threads that commit a chunk's runs at once: its kept histories (each run folder's npz
# compressed and flushed in a thread: zlib and fsync let the others run), and its run files'
# flushes (atomic.write_many: concurrent flushes share the file system's journal commits; one
# run file after the other costs the driver a disk flush each, milliseconds per run, a ceiling
# on a batch's runs per second): a slice of the flushes per thread
COMMIT_THREADS = atomic.FLUSH_SLICES


def _commit_all(out: Path, pairs: list, provenance: dict, pool: ThreadPoolExecutor | None = None) -> None:
    """Commit the (spec, result) ``pairs`` of a task: each kept history's run folder (in the
    threads of ``pool``, one pool for a batch: starting a task's threads anew cost the driver
    more than its writes), then every run file, each atomic and flushed before it is renamed
    into place (the run is done from there: ``atomic.write_many``). Returns when every file is
    written; on an interruption, the run files not renamed yet are not there (their runs are
    committed again from the pool's results, or flown again)."""
    kept = [(spec, result) for spec, result in pairs if result["history"] is not None]
    if len(kept) == 1 or (kept and pool is None):
        for spec, result in kept:
            write_files(out / "histories" / spec.run_id, result["history"])
    elif kept:
        futures = []
        try:
            for spec, result in kept:
                futures.append(pool.submit(write_files, out / "histories" / spec.run_id, result["history"]))
        finally:
            wait(futures)  # every submitted write ends before the driver goes on, or stops
        for future in futures:
            future.result()  # a write's failure raised here
    runs = out / "runs"
    atomic.write_many([(runs / f"{spec.run_id}.json", _record_text(result, provenance[spec.run_id]))
                       for spec, result in pairs], pool)


def _commit(out: Path, spec: RunSpec, result: dict, provenance: dict | None = None) -> None:
    """Commit one run: its kept history, then its run file (the run is done from there)."""
    if result["history"] is not None:
        write_files(out / "histories" / spec.run_id, result["history"])
    atomic.write_bytes(out / "runs" / f"{spec.run_id}.json", _record_text(result, provenance))


def _record_text(result: dict, provenance: dict | None) -> bytes:
    """A run file's bytes: the run's row, wall time, how it was flown and its provenance."""
    record = {"row": result["row"], "wall_time_s": result["wall_time_s"]}
    if "flown" in result:  # in an ensemble, or run by run and why (not a column: the table is the same)
        record["flown"] = result["flown"]
    if provenance is not None:  # what decided the run, as the driver saw it: the resume key
        record["fingerprint"] = fingerprint(provenance)
        record["provenance"] = provenance
    return atomic.json_text(record).encode()


def assemble(study: Study, out: Path) -> tuple[list[dict], int]:
    """Rebuild results.csv and timings.csv from the finished runs; returns rows, missing."""
    rows, timings, missing = [], [], 0
    runs = str(out / "runs")
    for spec in study.runs:
        try:
            with open(f"{runs}/{spec.run_id}.json", "rb") as fh:
                text = fh.read()
        except (FileNotFoundError, IsADirectoryError, NotADirectoryError):
            missing += 1
            continue
        record = json.loads(text)
        rows.append(record["row"])
        timings.append({"index": spec.index, "run_id": spec.run_id, "wall_time_s": record["wall_time_s"]})
    atomic.write_text(out / "results.csv", table_text(rows))
    atomic.write_text(out / "timings.csv", table_text(timings))
    return rows, missing


class BatchInterrupted(KeyboardInterrupt):
    """A batch stopped by a signal after keeping its finished runs; the message says how
    many and how to resume (the command line prints it as its one line)."""


def _progress(total: int, initial: int):
    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, dynamic_ncols=True,
                disable=None, smoothing=0.1)


# the history arrays a pool worker's ensembles hand on from chunk to chunk (HistoryBuffers:
# not mapped and zeroed afresh each time); made in the pool's workers only (_worker_signals),
# so that a batch flown in the caller's own process (one worker) leaves nothing held after it
_WORKER_BUFFERS: HistoryBuffers | None = None


def _keep_history_buffers() -> None:
    """Make this worker process's :data:`_WORKER_BUFFERS` (once): in a pool's workers, and in
    those of a Dask LocalCluster the batch started itself (its own processes; a cluster given by
    address is the user's, and keeps nothing of ours between tasks)."""
    global _WORKER_BUFFERS
    if _WORKER_BUFFERS is None:
        _WORKER_BUFFERS = HistoryBuffers()


def _worker_signals() -> None:
    """Pool worker set-up: SIGINT is the driver's to handle (a Ctrl-C at the terminal
    reaches every process of the group), and SIGTERM, how the driver stops a worker,
    ends it at once (a forked worker would otherwise inherit the driver's handlers); the
    worker's :data:`_WORKER_BUFFERS`; what it inherits frozen out of the collector's sight."""
    _keep_history_buffers()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    # what a forked worker inherits (the study, the loaded modules) lives as long as it does:
    # out of the garbage collector's sight, its collections traverse only its own objects (and
    # do not write to the inherited pages, each a copy made for the worker when written)
    gc.freeze()


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the pending runs and terminate the workers now, mid-run (what
    ``terminate_workers`` does from Python 3.14 on); returns when they are gone."""
    processes = list((pool._processes or {}).values())  # no public handle before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
        if process.is_alive():  # SIGTERM is not ignored by our workers; this is a safety net
            process.kill()
            process.join()


def _keep_finished(finished, is_done, on_done) -> None:
    """Commit the runs whose results reached the driver before the interruption but were
    not committed yet; ``finished`` yields (spec, result)."""
    pairs = [(spec, result) for spec, result in finished if not is_done(spec)]
    if pairs:
        on_done(pairs)


def _pool_results(futures: dict):
    """The finished runs of a process pool: their results are in this process already."""
    for fut, task in futures.items():
        if fut.done() and not fut.cancelled() and fut.exception() is None:
            yield from zip(task, fut.result())


def _load_kernel_before_fork(todo) -> None:
    """Load the compiled kernel (:mod:`uavform.sim.compiled`: numba's import and its cached
    machine code, ~0.4 s of CPU) in the driver, by flying the first run of the first ensemble
    chunk it can fly, when the pool forks its workers: each worker then starts with it loaded
    instead of loading it on its first task (on a machine without the kernel's cache the
    driver compiles it once, rather than every worker at once). Nothing is kept of the run;
    a run that fails here is its worker's to report."""
    # (the start method asked without fixing it: get_start_method() would fix the caller's default)
    method = multiprocessing.get_start_method(allow_none=True) or multiprocessing.get_all_start_methods()[0]
    if compiled.available() is not None or method != "fork":
        return
    spec = next((task[0] for task in todo if len(task) > 1 and task[0].level in compiled.LEVELS), None)
    if spec is None:
        return
    with contextlib.suppress(Exception):  # (flown again by its worker, which records the failure)
        compiled.simulate_chunk([resolve(scenario_from_dict(spec.scenario, spec.source), spec.level, spec.seed)])


def _run_local(todo, workers, on_done, is_done):
    """Fly the tasks ``todo`` (lists of runs, :func:`ensemble_chunks`); ``on_done(pairs)``
    commits a task's (spec, result) pairs."""
    if workers == 1:
        for task in todo:
            on_done(list(zip(task, run_chunk(task))))
        return
    _load_kernel_before_fork(todo)
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_signals)
    futures = {}
    try:
        for task in todo:
            futures[pool.submit(run_chunk, task)] = task
        for fut in as_completed(futures):
            on_done(list(zip(futures[fut], fut.result())))
            del futures[fut]  # its results (a kept history's files among them) are on disk: let them go
    except BrokenProcessPool:  # a worker died outright (a crash in native code, out of memory)
        _stop_pool(pool)
        raise UavformError("a worker process died; the finished runs are kept: run the same command "
                           "again to resume (with --workers 1 to see which run kills it)") from None
    except KeyboardInterrupt:
        _stop_pool(pool)
        _keep_finished(_pool_results(futures), is_done, on_done)
        raise
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown()


@contextmanager
def _held_signals():
    """Hold SIGINT and SIGTERM while Dask connects or starts a cluster, and deliver the one
    that came when done: raised inside Dask's blocking calls, a KeyboardInterrupt meets a
    bug (a NameError traceback from tornado) instead of stopping the batch cleanly. Only
    the main thread may change signal handlers."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []

    def hold(signum, frame):
        held.append(signum)

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if held:
            signal.raise_signal(held[0])  # to the handler restored above


def _start_workers(cluster, workers: int) -> None:
    """Start the LocalCluster's worker processes with SIGINT ignored until they exist: they
    inherit the ignored SIGINT (it stays ignored across exec), so a Ctrl-C at the terminal,
    which reaches the whole process group, is left to the driver, which stops them itself
    (a Ctrl-C within those few milliseconds is not seen). Then wait until they have started,
    in a helper thread: this one waits on an event, where a KeyboardInterrupt is harmless,
    and a worker that cannot start is an error rather than a batch waiting for ever."""

    before = len(multiprocessing.active_children())
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            cluster.scale(workers)  # Dask's own thread starts the processes
            give_up = time.monotonic() + 60  # a safety net if a process cannot start (Dask says why)
            while len(multiprocessing.active_children()) - before < workers and time.monotonic() < give_up:
                time.sleep(0.001)
        finally:
            signal.signal(signal.SIGINT, previous)
    else:
        cluster.scale(workers)
    started, failure = threading.Event(), []

    def wait():
        try:
            cluster.sync(cluster._correct_state)  # what LocalCluster(n_workers=N) waits on
        except Exception as exc:  # noqa: BLE001 (handed to the caller, which raises it)
            failure.append(exc)
        finally:
            started.set()

    threading.Thread(target=wait, daemon=True).start()
    started.wait()
    if failure:
        raise UavformError(f"the Dask LocalCluster could not start its workers: {failure[0]}")


def _silence_dask_logs() -> None:
    """Silence the loggers a torn-down cluster writes to (a worker killed mid-task, a comm
    closed): they say nothing the interruption's one line does not, and Dask's own thread
    goes on logging for a moment after the cluster is closed, so they stay silent in this
    process from then on."""
    for name in ("distributed", "tornado", "tornado.application", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _stop_local_cluster(cluster, processes: list) -> None:
    """Kill the LocalCluster's worker processes (``processes``: the ones started since it
    was made) now, mid-task or still starting, then close it; returns when they are gone."""
    for nanny in list(cluster.workers.values()):
        nanny.close_gracefully()  # Dask's way to say: a worker that exits is not to be replaced
    for process in processes:
        process.kill()
    for process in processes:
        process.join()
    cluster.close(timeout=10)


def law_files(specs) -> list[Path]:
    """The source files of the users' laws the runs fly that a Dask worker cannot be assumed
    to have: the file of each law given as a top-level module (``"my_law:Class"``) and the
    modules of its folder it imports, helpers first. A law in a package, or installed, is
    the workers' to have (as this package is)."""


    files: list[Path] = []
    for name in dict.fromkeys(_law_of(s)["name"] for s in specs):
        module_name = get_law(name).__module__
        if "." in module_name or module_name == "__main__" or module_name not in sys.modules:
            continue
        for f in reversed(local_sources(sys.modules[module_name])):
            if Path(f) not in files:
                files.append(Path(f))
    return files


def _ship_laws(client, specs) -> None:
    """Send the users' law modules to every worker (``Client.upload_file``: saved beside the
    worker and imported there, again when a later batch sends an edited one)."""
    for path in law_files(specs):
        client.upload_file(str(path))


def _run_dask(todo, workers, scheduler, on_done, is_done):
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed  # noqa: PLC0415 (an optional extra)
    except ImportError:
        raise UavformError("--executor dask needs Dask distributed: pip install 'uavform[dask]'") from None

    cluster = client = completed = None
    before = set(multiprocessing.active_children())  # the LocalCluster's processes are the ones after
    futures = {}
    interrupted = False
    try:
        if scheduler:
            with _held_signals():
                client = Client(scheduler)
        else:
            with _held_signals():
                # the scheduler first, and the client (it would wait for the workers' start);
                # no dashboard, and the scheduler's HTTP routes, which it serves anyway, on a
                # free loopback port rather than the dashboard's 8787 (in use: a warning)
                cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                       silence_logs=logging.ERROR)
                client = Client(cluster)
            _start_workers(cluster, workers)
            client.run(_keep_history_buffers)  # (a worker Dask restarts later flies without them)
        _ship_laws(client, [spec for task in todo for spec in task])
        for task in todo:
            # a single run's key names it; an ensemble chunk's names its first run and its size
            key = (f"uavform-run-{task[0].run_id}" if len(task) == 1
                   else f"uavform-ensemble-{task[0].run_id}-{len(task)}")
            futures[client.submit(run_chunk, task, key=key, pure=False)] = task
        # the results are fetched by Dask's own thread: this one only waits on a condition,
        # where a KeyboardInterrupt is harmless (see _held_signals)
        completed = dask_completed(list(futures), with_results=True)
        for fut, results in completed:
            on_done(list(zip(futures[fut], results)))
            del futures[fut]  # the cluster may release its results
    except KeyboardInterrupt:
        interrupted = True
        if completed is not None:
            # the results fetched already; one still on a worker is not waited for (the
            # worker may be gone, and its run recomputed elsewhere first)
            _keep_finished(((spec, r) for f, rs in completed.next_batch(block=False) if f.status == "finished"
                            for spec, r in zip(futures[f], rs)), is_done, on_done)
        raise
    finally:
        if interrupted:
            _silence_dask_logs()
            if client is not None:
                client.cancel(list(futures), force=True)
            if cluster is not None:
                _stop_local_cluster(cluster, list(set(multiprocessing.active_children()) - before))
            if client is not None:
                client.close(timeout=10)
        else:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()


def _plan(study: Study, out: Path, retry: bool, digests: list[str] | None = None) -> tuple[list, dict, dict]:
    """What to fly: (the runs to fly, each run's provenance, why each finished run is flown
    again: reason -> count). A finished run is flown again when its fingerprint changed (or
    none was recorded) and, with ``retry``, when it failed with an error. ``digests``: the
    runs' ``RunSpec.digest()`` when formed already (the scenario's digest of its provenance)."""
    law_cache: dict = {}
    digests = [None] * len(study.runs) if digests is None else digests
    provenance = {spec.run_id: spec_provenance(spec.scenario, spec.level, spec.seed, law_cache, digest)
                  for spec, digest in zip(study.runs, digests)}
    todo, again = [], {}
    finished = _run_files(out / "runs")
    for spec in study.runs:
        if f"{spec.run_id}.json" not in finished:
            todo.append(spec)
            continue
        f = out / "runs" / f"{spec.run_id}.json"
        try:
            record = json.loads(f.read_text())
        except (OSError, ValueError):
            record = {}
        reasons = []
        if record.get("fingerprint") != fingerprint(provenance[spec.run_id]):
            reasons = [f"its {w} changed" if w != "no fingerprint recorded" else w
                       for w in changed_parts(record.get("provenance"), provenance[spec.run_id])]
        status = (record.get("row") or {}).get("status")
        if not reasons and retry and status in RETRIED:
            reasons = [f"it failed before ({status})"]
        if reasons:
            todo.append(spec)
            key = "; ".join(reasons)
            again[key] = again.get(key, 0) + 1
    return todo, provenance, again


def _run_files(folder: Path) -> set[str]:
    """The names of the files in ``folder`` (none if it is not there): one read of the folder
    rather than a look-up per run."""
    try:
        with os.scandir(folder) as entries:
            return {entry.name for entry in entries if entry.is_file()}
    except (FileNotFoundError, NotADirectoryError):
        return set()


REFINE_COLUMNS = ("status", "min_obstacle_distance_m", "min_separation_m", "formation_error_final_m",
                  "tracking_error_final_m")  # set beside each other for a refined pair, with the metric


def _number(value) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if x == x and abs(x) != float("inf") else None


def _metric_values(metric: str, rows: list[dict]):
    """``row -> the metric's value`` (None where it has none) and whether any row has it. A
    metric with ``[*]`` (``obstacle_distances_m[*].clearance_m``) stands for every index: its
    value is the lowest of them (the highest when the highest is the worst: ``worst_high``)."""
    if "[*]" not in metric:
        return (lambda row, worst_high=False: _number(row.get(metric))), any(metric in row for row in rows)
    pattern = re.compile(re.escape(metric).replace(re.escape("[*]"), r"\[\d+\]") + "$")

    def value(row, worst_high=False):
        values = [x for k, v in row.items() if pattern.match(k) and (x := _number(v)) is not None]
        return (max(values) if worst_high else min(values)) if values else None

    return value, any(pattern.match(k) for row in rows for k in row)


def refine_specs(study: Study, rows: list[dict]) -> list[RunSpec]:
    """The runs ``study.refine`` asks for: the ``worst`` finished runs by its metric (at the
    levels other than its own; ties in run order), each as a run at the refine level with
    the same scenario and seed. A metric no row has is an InputError naming the field."""

    refine = study.refine
    metric = refine.metric
    lowest = refine.direction() == "lowest"
    value, present = _metric_values(metric, rows)
    if rows and not present:
        known = sorted(k for k in rows[0] if not k.startswith(("param.", "input.")) and _number(rows[0][k]) is not None)
        raise InputError(study.path, "refine.metric", f"a column of results.csv with numbers, or one with [*] for "
                                                      f"every index (got {metric!r}; e.g. {', '.join(known[:4])})")
    scored = [(value(row, not lowest), row["index"]) for row in rows if row.get("level") != refine.level]
    scored = [(x, i) for x, i in scored if x is not None]
    scored.sort(key=lambda pair: (pair[0] if lowest else -pair[0], pair[1]))
    picked = []
    for k, (_, index) in enumerate(scored[: refine.worst]):
        twin = study.runs[index]
        params = {**twin.params, "refine_of": twin.run_id}
        picked.append(RunSpec(index=k, run_id=_run_id(refine.level, twin.seed, params), level=refine.level,
                              seed=twin.seed, params=params, scenario=twin.scenario, source=twin.source,
                              keep_history=False, inputs=twin.inputs))
    return picked


def refine_batch(study: Study, out, rows: list[dict], workers: int | None = None, executor: str = "local",
                 scheduler: str | None = None, retry: bool = True) -> dict:
    """Fly the runs ``study.refine`` asks for (:func:`refine_specs`) into ``out/refine/`` as a
    batch of their own (resumable as any batch; it is replaced when the worst runs changed),
    and write ``out/refine.json``: each refined run beside its idealized twin (the metric and
    ``REFINE_COLUMNS`` of both). Returns that record."""

    out = Path(out)
    refine = study.refine
    specs = refine_specs(study, rows)
    sub = Study(name=f"{study.name}-refine", path=study.path, runs=specs)
    folder = out / "refine"
    same = _same_study(folder / "study.json", _study_manifest(sub))
    summary = run_batch(sub, folder, workers=workers, executor=executor, scheduler=scheduler,
                        force=not same, retry=retry, ensemble=False)
    by_id = {row["run_id"]: row for row in rows}
    refined = {json.loads(f.read_text())["row"]["run_id"]: json.loads(f.read_text())["row"]
               for f in (folder / "runs").glob("*.json")}
    columns = list(dict.fromkeys(REFINE_COLUMNS))
    value, _ = _metric_values(refine.metric, rows)
    worst_high = refine.direction() == "highest"
    pairs = []
    for spec in specs:
        twin = by_id[spec.params["refine_of"]]
        again = refined.get(spec.run_id, {})
        twin = {**twin, refine.metric: value(twin, worst_high)}
        again = {**again, refine.metric: value(again, worst_high) if again else None}
        pairs.append({"run_id": twin["run_id"], "refined_run_id": spec.run_id, "seed": spec.seed,
                      "params": {k: v for k, v in spec.params.items() if k != "refine_of"},
                      "level": twin["level"], "refined_level": refine.level,
                      refine.metric: twin[refine.metric], f"refined.{refine.metric}": again[refine.metric],
                      **{c: twin.get(c) for c in columns if c != refine.metric},
                      **{f"refined.{c}": again.get(c) for c in columns if c != refine.metric}})
    record = {"metric": refine.metric, "worst_is": refine.direction(), "worst": refine.worst,
              "level": refine.level, "flown": summary["done"], "skipped": summary["skipped"],
              "wall_time_s": summary["wall_time_s"], "pairs": pairs}
    atomic.write_json(out / "refine.json", record)
    return record


def _failures(rows: list[dict]) -> list[dict]:
    return [{"run_id": r["run_id"], "level": r["level"], "seed": r["seed"], "status": r["status"],
             "reason": r.get("status_reason") or ""} for r in rows if r.get("status") in FAILED]


def run_batch(study: Study, out, workers: int | None = None, executor: str = "local",
              scheduler: str | None = None, force: bool = False, retry: bool = True, notify=None,
              ensemble: bool = True) -> dict:
    """Run (or resume) ``study`` into ``out``; returns the summary (also in summary.json).
    A finished run is flown again when its fingerprint (:mod:`uavform.sim.provenance`: the
    scenario, the law's source, the airframe's files, the versions) changed since, and, with
    ``retry``, when it failed (``error``, ``law_error``). ``notify(line)`` is told in one line
    how many finished runs are flown again and why (nothing when none is).
    With ``ensemble`` (the default) the runs that share a level and a scenario shape fly as
    ensembles (:func:`ensemble_chunks`, :mod:`uavform.sim.ensemble`); the summary's
    ``ensemble`` says how many did and why the others were flown run by run.
    A study with ``refine`` then flies its worst runs again (:func:`refine_batch`).
    Raises ``BatchInterrupted`` on a ``KeyboardInterrupt``, after keeping the finished runs."""
    out = Path(out)
    workers = workers or os.cpu_count() or 1
    # each run's digest formed once: the manifest's, and its provenance's scenario_sha256 (the same)
    digests = [spec.digest() for spec in study.runs]
    _prepare_folder(study, out, force, digests)
    todo, provenance, again = _plan(study, out, retry, digests)
    reflown = sum(again.values())
    skipped = len(study.runs) - len(todo)
    if reflown and notify is not None:
        notify(f"flying {reflown} finished run{'s' if reflown != 1 else ''} of {len(study.runs)} again: "
               + "; ".join(f"{n} because {why}" for why, n in again.items())
               + (" (--no-retry keeps failed runs)" if any("failed before" in w for w in again) else ""))
    counts = {"ok": 0, "faulted": 0, "failed": 0}
    flown = {"in_ensembles": 0, "run_by_run": {}}
    alone_because: dict[str, str] = {}
    tasks = ensemble_chunks(todo, workers, ensemble, alone_because)
    bar = _progress(len(study.runs), skipped)

    def is_done(spec):
        return (out / "runs" / f"{spec.run_id}.json").is_file() and spec.run_id in committed

    committed: set[str] = {s.run_id for s in study.runs} - {s.run_id for s in todo}

    def on_done(pairs):  # a task's (spec, result) pairs
        _commit_all(out, pairs, provenance, committer)
        for spec, result in pairs:
            committed.add(spec.run_id)
            status = result["row"]["status"]
            counts["ok" if status == "ok" else "failed" if status in FAILED else "faulted"] += 1
            how = result.setdefault("flown", alone_because.get(spec.run_id)) if spec.run_id in alone_because \
                else result.get("flown")
            if how in ("ensemble", COMPILED_FLOWN):
                flown["in_ensembles"] += 1
                if how == COMPILED_FLOWN:  # of those, by the compiled kernel (uavform.sim.compiled)
                    flown["compiled"] = flown.get("compiled", 0) + 1
            elif how is not None:
                flown["run_by_run"][how] = flown["run_by_run"].get(how, 0) + 1
        bar.update(len(pairs))

    t0 = time.perf_counter()
    interrupted = False
    committer = ThreadPoolExecutor(COMMIT_THREADS, thread_name_prefix="uavform-commit")
    try:
        if executor == "local":
            _run_local(tasks, workers, on_done, is_done)
        elif executor == "dask":
            _run_dask(tasks, workers, scheduler, on_done, is_done)
        else:
            raise UavformError(f"unknown executor {executor!r} (expected local or dask)")
    except KeyboardInterrupt:
        interrupted = True
        bar.leave = False  # the progress line goes: the interruption's one line says what is kept
        raise
    finally:
        committer.shutdown()  # (every task's writes have ended: _commit_all waits for them)
        bar.close()
        rows, missing = assemble(study, out)
        summary = {"runs": len(study.runs), "done": counts["ok"] + counts["faulted"] + counts["failed"],
                   **counts, "skipped": skipped, "reflown": reflown, "reflown_because": again,
                   "missing": missing, "interrupted": interrupted, "failures": _failures(rows),
                   "wall_time_s": time.perf_counter() - t0}
        if flown["in_ensembles"] or flown["run_by_run"]:
            summary["ensemble"] = flown
        atomic.write_json(out / "summary.json", summary)
        if interrupted:
            raise BatchInterrupted(f"{len(rows)} of {len(study.runs)} runs finished and kept in {out} "
                                   f"(results.csv holds them); the same command resumes the others") from None
    if study.refine is not None and not missing:  # the worst runs, flown again at the refine level
        record = refine_batch(study, out, rows, workers, executor, scheduler, retry)
        summary["refine"] = {k: v for k, v in record.items() if k != "pairs"}
        summary["wall_time_s"] = time.perf_counter() - t0
        atomic.write_json(out / "summary.json", summary)
    return summary
