"""Throughput of a paper_a Monte Carlo batch, in ensembles or run by run.

The study is scenarios/studies/dispersion_mc_a.yaml (paper_a, 20 m / 2 m/s dispersion, two
gust seeds, 100 s) at one level with RUNS runs (RUNS/2 samples x 2 seeds). The whole batch
is timed as ``uavform batch`` flies it (``run_batch`` with a process pool of WORKERS, from the
study's expansion to results.csv), and reported as

    run-seconds per wall second   runs x 100 s / the batch's wall time
    run-seconds per CPU second    the same over the CPU time of the driver and its workers
                                  (the figure to read on a shared machine)
    driver CPU s                  the driver's own CPU time (driver_cpu_s: the plan, the commits, the tables)
    peak RSS                      the largest sum of the resident memory of the driver and
                                  its workers, sampled every 0.1 s (the sampling thread's own
                                  CPU, rss_sampler_cpu_s, is not in the CPU figures above)

with the load average (``uptime``) before and after, since the machine is shared.

    python benchmarks/ensemble_throughput.py --level point-mass --runs 2000
    python benchmarks/ensemble_throughput.py --level point-mass --runs 200 --run-by-run
    python benchmarks/ensemble_throughput.py --level point-mass --runs 10000 --keep-every 10
    python benchmarks/ensemble_throughput.py --level point-mass --breakdown   # in-process, CPU
    python benchmarks/ensemble_throughput.py --escape-bounds wang_xin_2013    # paper_b: the bounds' share

``--breakdown`` flies one task of the RUNS-run batch (its first ensemble chunk) in this
process, warm, and splits its CPU time per run between the ensemble's stepping and the rest of
the task (each run's record: the metrics, the swarm metrics' arrays, the provenance and the
row; the setups), against one run flown alone. It uses only what every version with
ensembles has: ``PYTHONPATH=<an older checkout>/src python benchmarks/ensemble_throughput.py
--breakdown`` measures that version with the same script, and alternating the two gives
interleaved pairs under the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import psutil
import yaml

from uavform.config.study import load_study
from uavform.sim.batch import run_batch

STUDY = Path(__file__).resolve().parents[1] / "scenarios" / "studies" / "dispersion_mc_a.yaml"


def _study_file(folder: Path, level: str, runs: int, keep_every: int | None = None) -> Path:
    data = yaml.safe_load(STUDY.read_text())
    data.update(name=f"mc_a_{level}_{runs}", base=str(STUDY.parent / data["base"]), levels=[level])
    if keep_every is not None:
        data["keep_history"] = {"every": keep_every}
    data["samples"] = {**data["samples"], "count": max(1, runs // 2)}
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class _PeakRSS:
    """The largest sum of RSS over this process and its children, sampled in a thread."""

    def __init__(self, every_s: float = 0.1):
        self.peak, self._stop, self._every = 0, threading.Event(), every_s
        self._me = psutil.Process()
        self.cpu_s = 0.0  # the sampling thread's own CPU time (in the driver process's)

    def _sample(self):
        cpu0 = time.thread_time()
        while not self._stop.is_set():
            total = 0
            for p in [self._me, *self._me.children(recursive=True)]:
                try:
                    total += p.memory_info().rss
                except psutil.Error:
                    pass
            self.peak = max(self.peak, total)
            self.cpu_s = time.thread_time() - cpu0
            self._stop.wait(self._every)

    def __enter__(self):
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def _cpu() -> float:
    return _driver_cpu() + _workers_cpu()


def _driver_cpu() -> float:
    """CPU s (user + system) of this process: the batch's driver."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    return me.ru_utime + me.ru_stime


def _workers_cpu() -> float:
    """CPU s (user + system) of this process's finished children: the pool's workers."""
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def breakdown(level: str, runs: int = 2000, workers: int = 2) -> dict:
    """CPU ms per run of one task of a ``runs``-run batch on ``workers`` workers, in this
    process, warm (the task before it flown first): the worker's whole task (``run_chunk``:
    setup, stepping, each run's record and row), its ensemble stepping alone, and one run
    flown alone with its record. As a pool worker flies them: with the worker's history
    buffers where the version has them (``uavform.sim.batch._WORKER_BUFFERS``, which a pool's
    worker set-up makes; the stepping alone flies into them too). Uses only what every version
    with ensembles has, so that the same command measures an older checkout
    (``PYTHONPATH=<checkout>/src``)."""
    import dataclasses

    import uavform
    from uavform.config.scenario import scenario_from_dict
    from uavform.setup import resolve
    from uavform.sim import batch as batch_module
    from uavform.sim.batch import ensemble_chunks, run_chunk
    from uavform.sim.ensemble import EnsembleSimulation

    buffers = {}
    if hasattr(batch_module, "_WORKER_BUFFERS"):  # the worker's own, as its set-up makes them
        from uavform.sim.ensemble import HistoryBuffers
        batch_module._WORKER_BUFFERS = buffers["buffers"] = HistoryBuffers()
    from uavform.sim.loop import simulate
    from uavform.sim.record import Run

    with tempfile.TemporaryDirectory() as tmp:
        study = load_study(_study_file(Path(tmp), level, runs))
    tasks = ensemble_chunks(study.runs, workers)
    task = tasks[0]
    run_chunk(tasks[1])  # warm: the worker's memory and caches as after its first task
    c0 = time.process_time()
    run_chunk(task)
    c1 = time.process_time()
    first = resolve(scenario_from_dict(task[0].scenario, task[0].source), level, task[0].seed)
    setups = [dataclasses.replace(first, scenario=scenario_from_dict(r.scenario, r.source), seed=r.seed) for r in task]
    try:  # the history a batch that keeps none logs (versions that have the choice)
        sim = EnsembleSimulation(setups, on_result=lambda *_: None, history=None, **buffers)
    except TypeError:
        sim = EnsembleSimulation(setups, on_result=lambda *_: None)
    c2 = time.process_time()
    sim.run()
    c3 = time.process_time()
    alone = simulate(setups[0].scenario, level, setups[0].seed, setup=setups[0])
    c4 = time.process_time()
    Run.from_result(alone)
    c5 = time.process_time()
    per = 1000.0 / len(task)
    return {"level": level, "package": str(Path(uavform.__file__).parents[2]), "chunk": len(task),
            "task_ms_per_run": round((c1 - c0) * per, 2), "ensemble_step_ms_per_run": round((c3 - c2) * per, 2),
            "rest_of_task_ms_per_run": round(((c1 - c0) - (c3 - c2)) * per, 2),
            "alone_flight_ms": round((c4 - c3) * 1000, 2), "alone_record_ms": round((c5 - c4) * 1000, 2),
            "load": subprocess.run(["uptime"], capture_output=True, text=True).stdout.split("load average:")[-1].strip()}


def escape_bound_share(law: str, runs: int = 32) -> dict:
    """CPU ms per run of one ensemble task of paper_b at the point mass (``runs`` runs: 2 gust
    seeds x runs/2 samples of 20 m / 2 m/s, 140 s) and the part of it spent in the escape
    bounds of the runs' encounters (``sim.metrics._escape_bounds`` and ``apply_escape_bounds``,
    timed around each call: the task's encounters are bounded in one batch at its end)."""
    from uavform.sim import batch, metrics

    study_file = STUDY.parent.parent / "paper_b.yaml"
    spent = {"cpu": 0.0, "bounds": 0, "depth": 0}
    gather, apply_to = metrics._escape_bounds, metrics.apply_escape_bounds

    def timed(fn, count):  # fn timed where no timed call encloses it (a run's bounds apply inside its gather)
        def wrapper(*args):
            spent["depth"] += 1
            c0 = time.process_time()
            try:
                return fn(*args)
            finally:
                spent["depth"] -= 1
                if spent["depth"] == 0:
                    spent["cpu"] += time.process_time() - c0
                if count:
                    spent["bounds"] += sum(o["escape_bound_clearance_m"] is not None for o, *_ in args[0])
        return wrapper

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.yaml"
        path.write_text(yaml.safe_dump({"name": "escape_share", "base": str(study_file), "levels": ["point-mass"],
                                        "seeds": [1, 2], "overrides": {"law": {"name": law}},
                                        "samples": {"count": max(1, runs // 2), "seed": 3, "position_sigma_m": 20.0,
                                                    "speed_sigma_mps": 2.0}}))
        specs = load_study(path).runs
    # this process only, restored below: the encounters gathered as each run's metrics form, and
    # bounded (one run's at a time, or the whole task's at its end: sim.batch.run_chunk)
    metrics._escape_bounds = timed(gather, False)
    metrics.apply_escape_bounds = batch.apply_escape_bounds = timed(apply_to, True)
    try:
        c0 = time.process_time()
        outcomes = batch.run_chunk(specs)
        task = time.process_time() - c0
    finally:
        metrics._escape_bounds, metrics.apply_escape_bounds, batch.apply_escape_bounds = gather, apply_to, apply_to
    statuses: dict = {}
    for o in outcomes:
        statuses[o["row"]["status"]] = statuses.get(o["row"]["status"], 0) + 1
    per = 1000.0 / len(specs)
    return {"scenario": "paper_b", "level": "point-mass", "law": law, "runs": len(specs),
            "flown": sorted({o.get("flown") or "run by run" for o in outcomes}), "statuses": statuses,
            "task_ms_per_run": round(task * per, 1), "escape_bounds_ms_per_run": round(spent["cpu"] * per, 1),
            "bounds": spent["bounds"], "ms_per_bound": round(spent["cpu"] * 1000 / max(1, spent["bounds"]), 1),
            "load": subprocess.run(["uptime"], capture_output=True, text=True).stdout.split("load average:")[-1].strip()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="point-mass", choices=["point-mass", "double-integrator"])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--run-by-run", action="store_true", help="fly each run alone (the path before ensembles)")
    ap.add_argument("--keep-every", type=int, default=None, metavar="K",
                    help="the study keeps every run's history, every K-th tick (keep_history: {every: K})")
    ap.add_argument("--breakdown", action="store_true", help="CPU per run of one task of the batch, in this process")
    ap.add_argument("--escape-bounds", metavar="LAW", default=None,
                    help="paper_b at the point mass, one ensemble task: the escape bounds' share of its CPU")
    args = ap.parse_args()
    if args.escape_bounds:
        print(json.dumps(escape_bound_share(args.escape_bounds)))
        return
    if args.breakdown:
        print(json.dumps(breakdown(args.level, args.runs, args.workers)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        study = load_study(_study_file(Path(tmp), args.level, args.runs, args.keep_every))
        load_before = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
        cpu0, driver0, t0 = _cpu(), _driver_cpu(), time.perf_counter()
        with _PeakRSS() as rss:
            summary = run_batch(study, Path(tmp) / "out", workers=args.workers, force=True,
                                ensemble=not args.run_by_run)
        wall, cpu, driver = time.perf_counter() - t0, _cpu() - cpu0 - rss.cpu_s, _driver_cpu() - driver0 - rss.cpu_s
        kept = sum(f.stat().st_size for f in (Path(tmp) / "out" / "histories").rglob("*") if f.is_file())
        load_after = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    run_seconds = len(study.runs) * study.runs[0].scenario["timing"]["duration_s"]
    print(json.dumps({
        "level": args.level, "runs": len(study.runs), "workers": args.workers,
        "path": "run by run" if args.run_by_run else "ensembles", "keep_every": args.keep_every,
        "ok": summary["ok"], "faulted": summary["faulted"], "failed": summary["failed"],
        "ensemble": summary.get("ensemble"), "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
        "driver_cpu_s": round(driver, 2), "rss_sampler_cpu_s": round(rss.cpu_s, 2),
        "run_seconds_per_wall_second": round(run_seconds / wall), "run_seconds_per_cpu_second": round(run_seconds / cpu),
        "peak_rss_mb": round(rss.peak / 2**20), "kept_histories_mb": round(kept / 2**20), "cpus": os.cpu_count(),
        "load_before": load_before.split("load average:")[-1].strip(),
        "load_after": load_after.split("load average:")[-1].strip()}))


if __name__ == "__main__":
    main()
