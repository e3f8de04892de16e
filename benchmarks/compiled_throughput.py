"""Throughput of the compiled ensemble (uavform.sim.compiled, the ``compiled`` extra) on
paper_a's Monte Carlo, against the numpy ensemble; and what compiling the kernel costs.

    pip install -c constraints.txt -e '.[compiled]'
    python benchmarks/compiled_throughput.py --level point-mass --runs 2000
    python benchmarks/compiled_throughput.py --level point-mass --runs 2000 --numpy   # the same batch, numpy
    python benchmarks/compiled_throughput.py --compile                                # the JIT's cost
    python benchmarks/compiled_throughput.py --level point-mass --split               # in-process, CPU
    python benchmarks/compiled_throughput.py --level point-mass --tasks [--numpy]     # batch tasks in-process
    python benchmarks/compiled_throughput.py --level point-mass --kernel              # the kernel's flight alone
    python benchmarks/compiled_throughput.py --level point-mass --kernel --instructions [--before TREE]
    python benchmarks/compiled_throughput.py --level point-mass --runs 200 --agreement
    python benchmarks/compiled_throughput.py --single [--repeat 5]                    # single runs, both paths

The study is scenarios/studies/dispersion_mc_a.yaml (paper_a, 20 m / 2 m/s dispersion, two
gust seeds, 100 s) at one level with RUNS runs. Figures, each a JSON line:

- the whole batch (default): ``run_batch`` with WORKERS processes as ``uavform batch`` flies it,
  from the study's expansion to results.csv; run-seconds per wall second (runs x 100 s / wall
  time) and per CPU second of the driver and its workers, the peak RSS (sampled every 0.1 s),
  the load average before and after (the machine is shared). The kernel is compiled before
  the batch (numba's cache), so the batch pays only loading it, once per worker.
- ``--split``: one ensemble chunk (``DEFAULT_CHUNK`` runs, 256) in this process, CPU ms per
  run of the kernel's flight (compiled earlier: the marginal cost) and of each run's record
  (its metrics, as a batch forms them), against the numpy ensemble's flight of the same chunk.
- ``--tasks``: four tasks of the RUNS-run batch (``run_chunk`` of its tasks for 2 workers) in
  this process after a warm one, user and system CPU ms per run and minor page faults per run
  (``getrusage``): a task as a batch worker flies it, without the worker's start and the driver.
- ``--kernel``: the kernel's flight alone (``compiled_kernels.fly`` on one call's chunk of
  KERNEL_RUNS runs, compiled earlier), CPU ns per UAV-tick (runs x UAVs x ticks) and ms per
  run, the least of five calls: what the per-tick work costs without the chunk's setup and
  each run's collisions, record and metrics. ``--kernel --instructions``: instead, the
  instructions per UAV-tick of one call on two runs (after a first call), counted by valgrind's
  callgrind in a child process (a figure a busy machine cannot disturb; needs valgrind, its
  headers and a C compiler, benchmarks/tick_instructions.py's helper; about a minute), with
  ``--before TREE`` TREE's ``src`` counted first (a checkout of an earlier commit).
- ``--agreement``: the largest position difference (m) of RUNS compiled runs from the same
  runs in the numpy ensemble (tests/test_compiled.py asserts 1e-6 m).
- ``--compile``: in a fresh process with an empty numba cache, the first chunk's wall time
  less the second's (the compile), and in a second fresh process the same from the cache
  (the load every later process pays); likewise a single point-mass run's (``simulate``, the
  same kernel) and a 6-DOF run's first guidance tick (the kernel's guidance alone).
- ``--single``: the single-run figures of issue 29 section 2 with the extra (``compiled``)
  and without (``numpy``: ``UAVFORM_COMPILED=0``), the two interleaved repeat by repeat in
  fresh processes, CPU time: the idealized runs' real-time factor on paper_a (100 s;
  ``benchmarks/probe.py rtf LEVEL scenarios/paper_a.yaml 3``, simulated s per CPU s of
  ``simulate``, the best of its 3 runs); the 6-DOF run's marginal CPU per aircraft-second
  against bare JSBSim (``benchmarks/lockstep.py``'s method and children: a 100 s flight less
  a 10 s one in fresh processes, ``single`` and ``bare``), ratios pair by pair and
  least-disturbed; the guidance tick at n = 4 (``benchmarks/guidance_stages.py 4``'s whole
  tick, and its compiled tick). ``--single --in-process``: the 6-DOF figure in one process
  instead (the kernel loaded first), interleaved run by run: CPU of a 100 s run less a 10 s
  one, ``Simulation(setup).run()`` and ``Simulation(setup, compiled=False).run()``, against
  bare JSBSim's 90 s of steps (``benchmarks/profile_tick.py``'s, the same airframes built
  and trimmed by the plant); no process start-up in either of a pair's flights. Beside it the
  idealized runs' real-time factor with the run's record (``uavform.simulate``: the flight,
  its metrics and provenance), both paths, the best of 3 each.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "scenarios" / "studies" / "dispersion_mc_a.yaml"


def _study_file(folder: Path, level: str, runs: int) -> Path:
    data = yaml.safe_load(STUDY.read_text())
    data.update(name=f"mc_a_{level}_{runs}", base=str(STUDY.parent / data["base"]), levels=[level])
    data["samples"] = {**data["samples"], "count": max(1, runs // 2)}
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _setups(level: str, runs: int):
    from uavform.config.scenario import scenario_from_dict
    from uavform.config.study import load_study
    from uavform.setup import resolve

    with tempfile.TemporaryDirectory() as tmp:
        specs = load_study(_study_file(Path(tmp), level, runs)).runs
    return [resolve(scenario_from_dict(r.scenario, r.source), level, r.seed) for r in specs]


def _load() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.split("load average:")[-1].strip()


def _cpu() -> float:
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


# the same sampler as the numpy benchmark's (this folder is on the path when a script runs)
from ensemble_throughput import _PeakRSS  # noqa: E402


def batch(level: str, runs: int, workers: int, numpy_only: bool) -> dict:
    """The whole batch, compiled (the kernel compiled beforehand) or numpy only."""
    from uavform.config.study import load_study
    from uavform.sim import compiled
    from uavform.sim.batch import run_batch

    if numpy_only:
        os.environ[compiled.ENV] = "0"
    else:
        if compiled.available() is not None:
            sys.exit(f"the compiled kernel cannot be used here: {compiled.available()}")
        compiled.simulate_chunk(_setups(level, 2))  # compiled (or loaded) into numba's cache before timing
    with tempfile.TemporaryDirectory() as tmp:
        study = load_study(_study_file(Path(tmp), level, runs))
        load_before = _load()
        cpu0, t0 = _cpu(), time.perf_counter()
        with _PeakRSS() as rss:
            summary = run_batch(study, Path(tmp) / "out", workers=workers, force=True)
        wall, cpu = time.perf_counter() - t0, _cpu() - cpu0
    run_seconds = len(study.runs) * study.runs[0].scenario["timing"]["duration_s"]
    return {"figure": "whole batch", "level": level, "runs": len(study.runs), "workers": workers,
            "path": "numpy ensemble" if numpy_only else "compiled", "ensemble": summary.get("ensemble"),
            "ok": summary["ok"], "faulted": summary["faulted"], "failed": summary["failed"],
            "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "run_seconds_per_wall_second": round(run_seconds / wall),
            "run_seconds_per_cpu_second": round(run_seconds / cpu), "peak_rss_mb": round(rss.peak / 2**20),
            "load_before": load_before, "load_after": _load()}


def tasks(level: str, runs: int, numpy_only: bool) -> dict:
    """User and system CPU ms and minor page faults per run of four batch tasks in this
    process (``run_chunk`` of the RUNS-run batch's tasks 2-5 for 2 workers), after a warm one."""
    from uavform.config.study import load_study
    from uavform.sim import compiled
    from uavform.sim.batch import ensemble_chunks, run_chunk

    if numpy_only:
        os.environ[compiled.ENV] = "0"
    with tempfile.TemporaryDirectory() as tmp:
        study = load_study(_study_file(Path(tmp), level, runs))
    chunks = ensemble_chunks(study.runs, 2)
    run_chunk(chunks[1])  # the kernel loaded, the process warm
    load_before = _load()
    t0, f0 = os.times(), resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for chunk in chunks[2:6]:
        run_chunk(chunk)
    t1, f1 = os.times(), resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    count = sum(len(chunk) for chunk in chunks[2:6])
    return {"figure": "tasks", "level": level, "path": "numpy ensemble" if numpy_only else "compiled",
            "runs": count, "user_ms_per_run": round((t1.user - t0.user) * 1000 / count, 3),
            "system_ms_per_run": round((t1.system - t0.system) * 1000 / count, 3),
            "minor_faults_per_run": round((f1 - f0) / count), "load_before": load_before, "load_after": _load()}


def split(level: str) -> dict:
    """CPU ms per run of one ensemble chunk: the compiled flight, the records, the numpy flight."""
    from uavform.sim import compiled
    from uavform.sim.batch import chunk_record
    from uavform.sim.ensemble import DEFAULT_CHUNK, EnsembleSimulation

    setups = _setups(level, DEFAULT_CHUNK)
    compiled.simulate_chunk(setups[:2])  # compiled (or loaded) before timing
    best = float("inf")
    for _ in range(3):  # the least-disturbed of three
        c0 = time.process_time()
        results = compiled.simulate_chunk(setups)
        best = min(best, time.process_time() - c0)
    c1 = time.process_time()
    shared: dict = {}
    for result in results:
        chunk_record(result, shared)
    c2 = time.process_time()
    EnsembleSimulation(setups).run()
    c3 = time.process_time()
    per = 1000.0 / len(setups)
    duration = setups[0].scenario.timing.duration_s
    return {"figure": "split", "level": level, "chunk": len(setups),
            "compiled_flight_ms_per_run": round(best * per, 2), "record_ms_per_run": round((c2 - c1) * per, 2),
            "numpy_flight_ms_per_run": round((c3 - c2) * per, 2),
            "compiled_flight_run_seconds_per_cpu_second": round(duration / (best * per / 1000.0)),
            "uav_ticks_per_cpu_second": round(len(setups) * setups[0].scenario.n_uav * setups[0].n_ticks / best),
            "load": _load()}


def kernel(level: str, repeat: int = 5) -> dict:
    """CPU per UAV-tick of the kernel's flight of one call's chunk (module docstring)."""
    from uavform.sim import compiled_kernels
    from uavform.sim.compiled_core import KERNEL_RUNS, Chunk
    from uavform.sim.loop import _allocate, object_labels

    setups = _setups(level, KERNEL_RUNS)
    first = setups[0]
    chunk = Chunk(setups, first.law.build(first.law_context), object_labels(first.scenario), _allocate)
    chunk.fly(compiled_kernels)  # compiled (or loaded) before timing
    best = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        chunk.fly(compiled_kernels)
        best = min(best, time.process_time() - c0)
    uav_ticks = chunk.R * chunk.n * chunk.n_ticks
    return {"figure": "kernel", "level": level, "runs": chunk.R, "n_uav": chunk.n, "ticks": chunk.n_ticks,
            "ns_per_uav_tick": round(best / uav_ticks * 1e9, 1), "ms_per_run": round(best / chunk.R * 1e3, 3),
            "load": _load()}


def kernel_child(level: str, runs: int, helper: str) -> None:
    """``--kernel --instructions``'s child, under callgrind: one kernel call of ``runs`` runs
    counted, after a first (numba's cache loaded, the histories allocated)."""
    import ctypes

    from uavform.sim import compiled_kernels
    from uavform.sim.compiled_core import Chunk
    from uavform.sim.loop import _allocate, object_labels

    lib = ctypes.CDLL(helper)
    setups = _setups(level, runs)
    first = setups[0]
    chunk = Chunk(setups, first.law.build(first.law_context), object_labels(first.scenario), _allocate)
    out = chunk.fly(compiled_kernels)
    lib.measure_on()
    chunk.fly(compiled_kernels, [out["hist"]])
    lib.measure_off()
    print(json.dumps({"uav_ticks": chunk.R * chunk.n * chunk.n_ticks}))


def kernel_instructions(level: str, before: str | None, runs: int = 2) -> dict:
    """Instructions per UAV-tick of one kernel call, this tree's and TREE's (module docstring)."""
    from tick_instructions import _helper  # this folder's: the callgrind toggles

    trees = ([("before", Path(before).resolve() / "src")] if before else []) + [("this tree", ROOT / "src")]
    result = {"figure": "kernel instructions", "level": level, "runs": runs}
    with tempfile.TemporaryDirectory() as folder:
        helper = _helper(folder)
        for k, (name, src) in enumerate(trees):
            out = Path(folder) / f"callgrind.{k}"
            done = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no",
                                   f"--callgrind-out-file={out}", sys.executable, __file__, "--kernel-child", level,
                                   str(runs), helper], env=dict(os.environ, PYTHONPATH=str(src)), cwd=ROOT,
                                  capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"the kernel under valgrind failed: {done.stderr.strip().splitlines()[-1:]}")
            uav_ticks = json.loads(done.stdout.strip().splitlines()[-1])["uav_ticks"]
            dump = Path(f"{out}.1").read_text().splitlines()  # the dump measure_off() asked for: the call alone
            total = int(next(line for line in dump if line.startswith("summary:")).split()[1])
            result[f"instructions_per_uav_tick {name}"] = round(total / uav_ticks, 1)
    return result


def agreement(level: str, runs: int) -> dict:
    """The largest position difference (m) between the compiled and the numpy ensemble's runs."""
    import numpy as np

    from uavform.sim import compiled
    from uavform.sim.ensemble import EnsembleSimulation

    setups = _setups(level, runs)
    fast, numpy_runs = compiled.simulate_chunk(setups), EnsembleSimulation(setups).run()
    same = all(a.status == b.status and len(a.history["t"]) == len(b.history["t"]) for a, b in zip(fast, numpy_runs))
    return {"figure": "agreement", "level": level, "runs": len(setups), "same_status_and_length": same,
            "largest_position_difference_m": max(float(np.abs(a.history["p"] - b.history["p"]).max())
                                                 for a, b in zip(fast, numpy_runs))}


_FIRST_TWO = """
import json, sys, time
sys.path.insert(0, {here!r})
from compiled_throughput import _setups
from uavform.sim import compiled
setups = _setups("point-mass", 8)
t0 = time.perf_counter(); compiled.simulate_chunk(setups); t1 = time.perf_counter()
compiled.simulate_chunk(setups); t2 = time.perf_counter()
print(json.dumps({{"first_s": t1 - t0, "second_s": t2 - t1}}))
"""


def compile_cost() -> dict:
    """The kernel's compile (an empty cache) and its load from the cache, each in a fresh process."""
    out = {"figure": "compile", "load_before": _load()}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        env.pop("UAVFORM_COMPILED", None)
        for name in ("cold", "cached"):
            proc = subprocess.run([sys.executable, "-c", _FIRST_TWO.format(here=str(Path(__file__).parent))],
                                  env=env, capture_output=True, text=True, check=True)
            t = json.loads(proc.stdout.strip().splitlines()[-1])
            out[f"{name}_first_chunk_s"] = round(t["first_s"], 2)
            out[f"{name}_extra_s"] = round(t["first_s"] - t["second_s"], 2)  # the first call's cost beyond a flight
    out["load_after"] = _load()
    return out


_FIRST_SINGLE = """
import json, time
from uavform.config.scenario import load_scenario
from uavform.guidance.pipeline import Guidance
from uavform.guidance.wind import GustField
from uavform.setup import resolve
from uavform.sim import compiled_guidance
from uavform.sim.loop import Simulation
sc = load_scenario({scenario!r}).with_changes(timing={{"duration_s": 10.0}})
setup = resolve(sc, "point-mass", 1)
t0 = time.perf_counter(); a = Simulation(setup).run(); t1 = time.perf_counter(); Simulation(setup).run()
t2 = time.perf_counter()
six = resolve(sc, "jsbsim", 1)
tick = compiled_guidance.for_run(six, Guidance(sc, 1, setup=six), GustField(sc.gust, sc.n_uav, 1))
p, v = sc.initial_positions(), sc.initial_velocities()
t3 = time.perf_counter(); tick(0.0, p, v); t4 = time.perf_counter(); tick(0.05, p, v); t5 = time.perf_counter()
print(json.dumps({{"flown": a.flown, "first_s": t1 - t0, "second_s": t2 - t1, "tick_first_s": t4 - t3,
                  "tick_second_s": t5 - t4}}))
"""


def compile_single() -> dict:
    """A new process's first compiled single run and first compiled guidance tick, beyond the
    second: with an empty numba cache (the compile) and with it filled (the load)."""
    out = {"figure": "compile, single runs", "load_before": _load()}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT / "src")}
        env.pop("UAVFORM_COMPILED", None)
        for name in ("cold", "cached"):
            proc = subprocess.run([sys.executable, "-c", _FIRST_SINGLE.format(scenario=str(ROOT / "scenarios"
                                                                                           / "paper_a.yaml"))],
                                  env=env, capture_output=True, text=True, check=True)
            t = json.loads(proc.stdout.strip().splitlines()[-1])
            out[f"{name}_flown"] = t["flown"]
            out[f"{name}_single_run_extra_s"] = round(t["first_s"] - t["second_s"], 2)
            out[f"{name}_guidance_tick_extra_s"] = round(t["tick_first_s"] - t["tick_second_s"], 2)
    out["load_after"] = _load()
    return out


def single(repeat: int, scenario: str = "scenarios/paper_a.yaml") -> dict:
    """The single-run figures with and without the extra, interleaved (module docstring)."""
    import statistics

    import lockstep  # this folder's: its children and CPU measure

    paths = {"compiled": {**lockstep.ENV, "UAVFORM_COMPILED": "1"}, "numpy": {**lockstep.ENV, "UAVFORM_COMPILED": "0"}}
    levels = ("double-integrator", "point-mass")
    rtf = {(path, level): [] for path in paths for level in levels}
    cpu = {kind: {"long": [], "short": []} for kind in ("compiled", "numpy", "bare")}
    me = str(ROOT / "benchmarks" / "lockstep.py")
    load0 = _load()
    for _ in range(repeat):
        for path, env in paths.items():
            for level in levels:
                proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "probe.py"), "rtf", level, scenario,
                                       "3"], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
                rtf[(path, level)].append(max(json.loads(proc.stdout)["rtf"]))
        for kind in ("compiled", "numpy", "bare"):
            env = paths["numpy" if kind == "bare" else kind]
            child = "bare" if kind == "bare" else "single"
            for length, duration in (("long", lockstep.LONG_S), ("short", lockstep.SHORT_S)):
                cpu[kind][length].append(lockstep.cpu_of([me, "--child", child, "1", str(duration), scenario], env))
    from uavform.config.scenario import load_scenario

    n_uav = load_scenario(ROOT / scenario).n_uav
    aircraft_s = (lockstep.LONG_S - lockstep.SHORT_S) * n_uav
    per = {kind: [(f["long"][i] - f["short"][i]) / aircraft_s * 1e6 for i in range(repeat)] for kind, f in cpu.items()}
    least = {kind: (min(f["long"]) - min(f["short"])) / aircraft_s * 1e6 for kind, f in cpu.items()}
    out = {"figure": "single runs", "scenario": scenario, "repeat": repeat, "load_before": load0,
           "rtf": {f"{path} {level}": [round(x) for x in xs] for (path, level), xs in rtf.items()},
           "us_per_aircraft_second": {kind: [round(x) for x in xs] for kind, xs in per.items()},
           "least_us_per_aircraft_second": {kind: round(x) for kind, x in least.items()}}
    for path in paths:
        ratios = [a / b for a, b in zip(per[path], per["bare"])]
        out[f"6dof_over_bare {path}"] = {"median": round(statistics.median(ratios), 3),
                                         "min": round(min(ratios), 3), "max": round(max(ratios), 3),
                                         "least_disturbed": round(least[path] / least["bare"], 3)}
    for path, env in paths.items():
        text = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "guidance_stages.py"), "4", "--repeat", "5"],
                              cwd=ROOT, env=env, capture_output=True, text=True, check=True).stdout
        for line in text.splitlines():
            if line.strip().startswith(("whole tick", "compiled guidance tick")):
                out[f"guidance_us_n4 {path}: {line.strip().split(' (')[0]}"] = float(line.split()[-1])
    out["load_after"] = _load()
    return out


def single_in_process(repeat: int, scenario: str = "scenarios/paper_a.yaml") -> dict:
    """The 6-DOF single run's marginal CPU per aircraft-second, both paths and bare JSBSim,
    interleaved in this process (module docstring)."""
    import statistics

    from profile_tick import _bare_steps  # this folder's

    from uavform.config.scenario import load_scenario
    from uavform.setup import resolve
    from uavform.sim.loop import Simulation

    base = load_scenario(ROOT / scenario)
    runs = {d: resolve(base.with_changes(timing={"duration_s": d}), "jsbsim", 1) for d in (100.0, 10.0)}
    flown = Simulation(runs[10.0]).run().flown  # the kernel loaded, JSBSim's caches warm
    Simulation(runs[10.0], compiled=False).run()
    per = {"compiled": [], "numpy": [], "bare": []}
    load0 = _load()
    for _ in range(repeat):
        for path in ("compiled", "numpy"):
            cpu = {}
            for d, setup in runs.items():
                c0 = time.process_time()
                result = Simulation(setup, compiled=path == "compiled").run()
                cpu[d] = time.process_time() - c0
                if result.status != "ok":
                    sys.exit(f"the {d} s run ended early: {result.status}")
            per[path].append(cpu[100.0] - cpu[10.0])
        per["bare"].append(_bare_steps(runs[100.0].scenario) - _bare_steps(runs[10.0].scenario))
    aircraft_s = 90.0 * base.n_uav
    us = {k: [x / aircraft_s * 1e6 for x in v] for k, v in per.items()}
    out = {"figure": "single 6-DOF run, in-process", "scenario": scenario, "repeat": repeat, "flown": flown,
           "load_before": load0, "us_per_aircraft_second": {k: [round(x) for x in v] for k, v in us.items()}}
    for path in ("compiled", "numpy"):
        ratios = [a / b for a, b in zip(us[path], us["bare"])]
        out[f"6dof_over_bare {path}"] = {"median": round(statistics.median(ratios), 3), "min": round(min(ratios), 3),
                                         "max": round(max(ratios), 3),
                                         "least_disturbed": round(min(us[path]) / min(us["bare"]), 3)}
    import uavform

    for level in ("double-integrator", "point-mass"):
        for path, env in (("compiled", "1"), ("numpy", "0")):
            os.environ["UAVFORM_COMPILED"] = env
            uavform.simulate(base, level)  # imports, caches, the kernel loaded
            best = 0.0
            for _ in range(3):
                c0 = time.process_time()
                run = uavform.simulate(base, level)
                best = max(best, run.end_time_s / (time.process_time() - c0))
            out[f"rtf with the record, {path} {level}"] = round(best)
    os.environ.pop("UAVFORM_COMPILED")
    out["load_after"] = _load()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="point-mass", choices=["point-mass", "double-integrator"])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--numpy", action="store_true", help="the same batch with the numpy ensemble only")
    ap.add_argument("--split", action="store_true", help="CPU per run of one chunk, in this process")
    ap.add_argument("--tasks", action="store_true", help="CPU and page faults per run of four batch tasks, in-process")
    ap.add_argument("--compile", action="store_true", help="the kernel's compile and cache-load time")
    ap.add_argument("--kernel", action="store_true", help="CPU per UAV-tick of the kernel's flight alone")
    ap.add_argument("--instructions", action="store_true", help="--kernel's instructions per UAV-tick (valgrind)")
    ap.add_argument("--before", help="--kernel --instructions: a checkout of an earlier commit, counted too")
    ap.add_argument("--kernel-child", nargs=3, metavar=("LEVEL", "RUNS", "HELPER"), help=argparse.SUPPRESS)
    ap.add_argument("--agreement", action="store_true", help="the largest position difference from numpy's runs")
    ap.add_argument("--single", action="store_true", help="single runs with and without the extra, interleaved")
    ap.add_argument("--in-process", action="store_true", help="--single's 6-DOF figure in one process")
    ap.add_argument("--repeat", type=int, default=5, help="--single's repeats")
    args = ap.parse_args()
    if args.kernel_child:
        kernel_child(args.kernel_child[0], int(args.kernel_child[1]), args.kernel_child[2])
    elif args.single and args.in_process:
        print(json.dumps(single_in_process(args.repeat)))
    elif args.single:
        print(json.dumps(single(args.repeat)))
    elif args.agreement:
        print(json.dumps(agreement(args.level, args.runs)))
    elif args.compile:
        print(json.dumps(compile_cost()))
        print(json.dumps(compile_single()))
    elif args.split:
        print(json.dumps(split(args.level)))
    elif args.tasks:
        print(json.dumps(tasks(args.level, args.runs, args.numpy)))
    elif args.kernel and args.instructions:
        print(json.dumps(kernel_instructions(args.level, args.before)))
    elif args.kernel:
        print(json.dumps(kernel(args.level)))
    else:
        print(json.dumps(batch(args.level, args.runs, args.workers, args.numpy)))


if __name__ == "__main__":
    main()
