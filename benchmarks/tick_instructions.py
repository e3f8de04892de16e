"""Instructions executed per 6-DOF tick, counted by valgrind's callgrind: a figure a busy
machine cannot disturb, beside the CPU-time ratios of benchmarks/lockstep.py and
benchmarks/compiled_throughput.py, whose spreads on a shared 2-core machine are wider than a
few per cent of change.

    python benchmarks/tick_instructions.py [--ticks 200] [--lockstep K] [--before TREE ...]
    python benchmarks/tick_instructions.py --part uavform.plants.jsbsim.plant:JSBSimPlant.state ...

Each kind is flown in a fresh process under ``valgrind --tool=callgrind --instr-atstart=no``;
after its warm-up (40 ticks; JSBSim's load and trim, the imports and numba's cached kernel
before them) the process turns callgrind's instrumentation on for TICKS ticks only, through a
three-line C helper built here with the system's C compiler and valgrind's
``callgrind.h``. Kinds, on scenarios/paper_a.yaml (4 UAVs, 20 s, seed 1):

* ``run``: ``Simulation(setup).step()`` at the 6-DOF level (with the compiled extra, its
  guidance tick: ``flown`` says so), per tick of 4 aircraft;
* ``bare``: the same airframes, built and trimmed by the plant, stepped in tick order (each
  aircraft's 6 steps of the tick in turn), nothing else;
* ``boundary``: ``bare`` plus the traffic every Python driver pays across JSBSim's boundary (per
  aircraft and tick three commands and three wind components written, the two monitor reads
  after every step, the 13 values read back; ``profile_tick.py``'s floor);
* with ``--lockstep K``: ``lockstep`` (K runs, ``Lockstep.of_seeds(..., range(1, K + 1))``, one
  vectorised guidance) and ``bare-lockstep`` (their K x 4 airframes in lockstep order), per
  aircraft-tick.

``--before TREE``: the kinds that fly the package (``run``, ``lockstep``) are counted with
TREE's ``src`` too (a checkout of an earlier commit, ``git worktree add TREE COMMIT``).
``--part MODULE:NAME ...``: instead, the instructions inside each named function or method
(``NAME`` an attribute path, looked up and replaced where the run's code looks it up: a
function the loop imported by name is ``uavform.sim.loop:flight_angles``) during the ``run``
kind's ticks, per tick, less the cost of the toggles around a no-op (``calibration``); with
``--lockstep K`` during the ``lockstep`` kind's, per aircraft-tick (a part called once per run
and tick also counts K - 1 toggles' cost per tick: about 2,000 instructions each).
Prints one JSON line: instructions per tick (per aircraft-tick for the lockstep kinds) and
each flown kind over its bare kind. Needs valgrind, its headers and a C compiler; about a
minute per kind.

The child:  python benchmarks/tick_instructions.py --child KIND TICKS K HELPER [PART]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper_a.yaml"
WARM_TICKS = 40
HELPER_C = """#include <valgrind/callgrind.h>
void measure_on(void) { CALLGRIND_ZERO_STATS; CALLGRIND_START_INSTRUMENTATION; CALLGRIND_TOGGLE_COLLECT; }
void measure_off(void) { CALLGRIND_TOGGLE_COLLECT; CALLGRIND_DUMP_STATS; }
void measure_start(void) { CALLGRIND_ZERO_STATS; CALLGRIND_START_INSTRUMENTATION; }
void measure_toggle(void) { CALLGRIND_TOGGLE_COLLECT; }
void measure_dump(void) { CALLGRIND_DUMP_STATS; }
"""
CALIBRATION = "calibration"  # the --part that counts the toggles around a no-op


def _scenario():
    from uavform.config.scenario import load_scenario
    return load_scenario(SCENARIO).with_changes(timing={"duration_s": 20.0})


def _plants(sc, seeds):
    from uavform.guidance.wind import GustField
    from uavform.plants.jsbsim.plant import JSBSimPlant
    return [JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, seed), seed) for seed in seeds]


def _toggled(lib, part: str):
    """Replace ``part`` (MODULE:NAME) by a wrapper that collects only inside it; the no-op of
    the calibration is returned to be called once per tick."""
    import importlib

    toggle = lib.measure_toggle

    def wrap(inner):
        def wrapper(*args, **kwargs):
            toggle()
            try:
                return inner(*args, **kwargs)
            finally:
                toggle()
        return wrapper

    if part == CALIBRATION:
        return wrap(lambda: None)
    module, _, path = part.partition(":")
    *owners, name = path.split(".")
    owner = importlib.import_module(module)
    for attr in owners:
        owner = getattr(owner, attr)
    setattr(owner, name, wrap(getattr(owner, name)))
    return None


def child(kind: str, ticks: int, runs: int, helper: str, part: str | None = None) -> None:
    lib = ctypes.CDLL(helper)
    sc = _scenario()
    per_tick = round(sc.timing.jsbsim_rate_hz / sc.timing.guidance_rate_hz)
    flown = ""
    if kind in ("run", "lockstep"):
        if kind == "run":
            from uavform.setup import resolve
            from uavform.sim.loop import Simulation
            sim = Simulation(resolve(sc, "jsbsim", 1)).reset()
            flown = getattr(sim.guidance, "flown", "")
        else:
            from uavform.sim.lockstep import Lockstep
            sim = Lockstep.of_seeds(sc, range(1, runs + 1), "jsbsim").reset()
        step = sim.step
    else:
        plants = _plants(sc, [1] if kind != "bare-lockstep" else range(1, runs + 1))
        aircraft = [a for plant in plants for a in plant.aircraft]
        steps = range(per_tick)
        if kind == "boundary":
            plant = plants[0]
            held = [a.autopilot.achieved() for a in aircraft]  # the commands the autopilots were engaged with
            ground, alpha_min, alpha_max = plant.ground_raw, plant.alpha_min, plant.alpha_max

            sys.path.insert(0, str(Path(__file__).resolve().parent))
            from profile_tick import boundary_tick  # the floor's tick, as profile_tick times it

            def step():
                boundary_tick(aircraft, held, steps, ground, alpha_min, alpha_max)
        else:
            stepping = [a.run for a in aircraft]

            def step():
                for run in stepping:
                    for _ in steps:
                        run()
    for _ in range(WARM_TICKS):
        step()
    if part is not None:
        noop = _toggled(lib, part)
        lib.measure_start()
        for _ in range(ticks):
            step()
            if noop is not None:
                noop()
        lib.measure_dump()
    else:
        lib.measure_on()
        for _ in range(ticks):
            step()
        lib.measure_off()
    print(json.dumps({"flown": flown}))


def _helper(folder: str) -> str:
    source, library = Path(folder) / "measure.c", Path(folder) / "measure.so"
    source.write_text(HELPER_C)
    subprocess.run([os.environ.get("CC", "cc"), "-O2", "-shared", "-fPIC", "-o", str(library), str(source)],
                   check=True)
    return str(library)


def count(kind: str, ticks: int, runs: int, helper: str, src: Path, folder: str,
          part: str | None = None) -> tuple[int, str]:
    """Instructions of ``ticks`` ticks of ``kind`` flown with ``src`` (inside ``part`` only,
    if given), and what flew them."""
    out = Path(folder) / f"callgrind.{kind}.{abs(hash((str(src), part)))}"
    env = dict(os.environ, PYTHONPATH=str(src))
    done = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no",
                           f"--callgrind-out-file={out}", sys.executable, __file__, "--child", kind, str(ticks),
                           str(runs), helper, *([part] if part else [])], env=env, cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{kind} under valgrind failed: {done.stderr.strip().splitlines()[-1:]}")
    dump = Path(f"{out}.1")  # the dump measure_off() asked for: the measured ticks alone
    totals = next(line for line in dump.read_text().splitlines() if line.startswith("summary:"))
    return int(totals.split()[1]), json.loads(done.stdout.strip().splitlines()[-1])["flown"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--lockstep", type=int, default=0, metavar="K", help="also K runs in lockstep")
    ap.add_argument("--before", type=Path, help="a checkout of an earlier commit: its src counted too")
    ap.add_argument("--part", nargs="+", metavar="MODULE:NAME", help="the instructions inside these, per run tick")
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        kind, ticks, runs, helper, *part = args.child
        child(kind, int(ticks), int(runs), helper, *part)
        return
    if args.part:
        # with --lockstep K: inside each part during the lockstep kind's ticks, per aircraft-tick
        kind, runs = ("lockstep", args.lockstep) if args.lockstep else ("run", 1)
        per = args.ticks * (4 * runs if args.lockstep else 1)
        with tempfile.TemporaryDirectory() as folder:
            helper = _helper(folder)
            toggles = count(kind, args.ticks, runs, helper, ROOT / "src", folder, CALIBRATION)[0] / args.ticks
            out = {"figure": f"instructions per {'aircraft-tick of K runs in lockstep' if args.lockstep else '6-DOF tick'}"
                             " inside each part (callgrind)",
                   "scenario": "scenarios/paper_a.yaml", "ticks": args.ticks, "calibration per tick": round(toggles),
                   **({"lockstep": runs} if args.lockstep else {})}
            for part in args.part:
                inside = count(kind, args.ticks, runs, helper, ROOT / "src", folder, part)[0]
                # (the toggles are counted once per tick per call of the part; here taken once per tick)
                out[part] = round((inside - toggles * args.ticks) / per)
        print(json.dumps(out))
        return
    trees = {"": ROOT / "src", **({"@before": args.before.resolve() / "src"} if args.before else {})}
    out = {"figure": "instructions per 6-DOF tick (callgrind)", "scenario": "scenarios/paper_a.yaml",
           "ticks": args.ticks}
    kinds = [("bare", 1), ("boundary", 1), ("run", 1)]
    if args.lockstep:
        kinds += [("bare-lockstep", args.lockstep), ("lockstep", args.lockstep)]
    with tempfile.TemporaryDirectory() as folder:
        helper = _helper(folder)
        for kind, runs in kinds:
            for tag, src in trees.items() if kind in ("run", "lockstep") else [("", ROOT / "src")]:
                total, flown = count(kind, args.ticks, runs, helper, src, folder)
                aircraft = 4 * runs if kind in ("lockstep", "bare-lockstep") else 1
                out[f"{kind}{tag}"] = round(total / args.ticks / aircraft)
                if flown:
                    out[f"{kind}{tag} flown"] = flown
    for kind, bare in (("boundary", "bare"), ("run", "bare"), ("lockstep", "bare-lockstep")):
        for tag in trees:
            key = kind if kind == "boundary" else f"{kind}{tag}"
            if key in out and bare in out:
                out[f"{key} / {bare}"] = round(out[key] / out[bare], 4)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
