"""The cost per aircraft-second of 6-DOF runs flown in lockstep (uavform.sim.lockstep) against
bare JSBSim stepping the same number of aircraft, and the single-run figures of issue 29 §2.

    python benchmarks/lockstep.py [--runs 2 8] [--repeat 5] [--scenario scenarios/paper_a.yaml] [--before TREE]

Marginal, as benchmarks/run.py measures the single run: CPU time (user + system, ``wait4``)
of a fresh process flying K runs of SCENARIO for 100 s minus the same for 10 s, over
90 s x K x n aircraft-seconds, for

* ``single``: one run, ``simulate`` (the single-run figure, K = 1);
* ``lockstep``: K runs in lockstep with one vectorised guidance (``Lockstep``, the default);
* ``simulations``: K runs in lockstep, each its own Simulation (``Lockstep(vectorised=False)``);
* ``bare``: bare JSBSim (``benchmarks/bare_jsbsim.py``'s loading, trimming and stepping, K x n
  aircraft, nothing around ``run()``), each aircraft stepped through the whole flight in turn;
* ``bare-lockstep``: the same aircraft stepped in lockstep order, tick by tick, each aircraft's
  steps of the tick in turn: the order every lockstep driver must keep, whose K x n aircraft
  no longer stay in the CPU's caches between their steps as one aircraft at a time does;
* ``bare-alternating``: the same, the runs stepped forward at even ticks and backward at odd
  ones, so that the runs stepped last in one tick, still in the caches, go first in the next:
  an order Lockstep could keep, measured to see whether it saves anything.

``--before TREE``: the kinds that fly the package's runs (single, lockstep) are also
measured with TREE's ``src`` (a checkout of an earlier commit, ``git worktree add TREE
COMMIT``), interleaved with this checkout's, as ``<kind>@before``.

The kinds are interleaved repeat by repeat so that all see the same load of the shared
machine; medians of the per-repeat ratios with their spread, and the least-disturbed figure
(the fastest long minus the fastest short of each). Also the guidance pipeline per tick at
n = 4 (benchmarks/probe.py guidance, the least-disturbed of 3 processes). Prints a JSON line
and a markdown table.

The children:  python benchmarks/lockstep.py --child KIND K DURATION_S SCENARIO
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
LONG_S, SHORT_S = 100.0, 10.0


def child_lockstep(scenario: str, runs: int, duration_s: float, vectorised: bool = True) -> None:
    from uavform.config.scenario import load_scenario
    from uavform.sim.lockstep import Lockstep

    sc = load_scenario(scenario).with_changes(timing={"duration_s": duration_s})
    results = Lockstep.of_seeds(sc, range(1, runs + 1), "jsbsim", vectorised).run()
    bad = [r.status for r in results if r.status != "ok"]
    if bad:  # a run that ended early flew fewer aircraft-seconds: the figure would be wrong
        raise SystemExit(f"runs ended early: {bad}")


def child_single(scenario: str, runs: int, duration_s: float) -> None:
    from uavform.config.scenario import load_scenario
    from uavform.sim.loop import simulate

    for seed in range(1, runs + 1):
        result = simulate(load_scenario(scenario).with_changes(timing={"duration_s": duration_s}), "jsbsim", seed)
        if result.status != "ok":
            raise SystemExit(f"run ended early: {result.status}")


def child_bare(scenario: str, runs: int, duration_s: float, lockstep_order: bool = False,
               alternating: bool = False) -> None:
    from uavform.config.scenario import load_scenario
    from uavform.plants.jsbsim import properties as props
    from uavform.plants.jsbsim.airframe import Airframe
    from uavform.plants.jsbsim.autopilot import Autopilot
    from uavform.plants.jsbsim.plant import local_to_geodetic
    from uavform.plants.spec import ResolvedAirframe

    sc = load_scenario(scenario)
    folder = ResolvedAirframe(sc.airframe).folder
    steppers = []
    for _ in range(runs):  # benchmarks/bare_jsbsim.py's loading and trim, K times
        for uav in sc.uavs:
            airframe = Airframe(dt=1.0 / sc.timing.jsbsim_rate_hz, airframe=folder)
            lat, lon = local_to_geodetic(uav.position_m, airframe.get(props.SEA_LEVEL_RADIUS))
            autopilot = Autopilot(airframe)
            autopilot.set_limits(sc.limits.to_control_limits())
            airframe.trim(uav.speed_mps, uav.gamma_deg, 0.0, uav.position_m[2], uav.chi_deg, lat, lon)
            autopilot.engage()
            steppers.append(airframe.fdm.run)
    steps = round(duration_s * sc.timing.jsbsim_rate_hz)
    if lockstep_order:
        per_tick = round(sc.timing.jsbsim_rate_hz / sc.timing.guidance_rate_hz)
        n = len(sc.uavs)
        runs_of = [steppers[r * n:(r + 1) * n] for r in range(runs)]
        for k in range(steps // per_tick):
            # each run's aircraft in their order; the runs forward, or forward and backward in turn
            for r in (range(runs - 1, -1, -1) if alternating and k % 2 else range(runs)):
                for run in runs_of[r]:
                    for _ in range(per_tick):
                        run()
        return
    for run in steppers:
        for _ in range(steps):
            run()


def cpu_of(args: list[str], env: dict | None = None) -> float:
    """CPU s (user + system) of one child process, from ``wait4``."""
    proc = subprocess.Popen([sys.executable, *args], cwd=ROOT, env=env or ENV, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{args} failed: {proc.stderr.read().decode()[-1000:]}")
    return usage.ru_utime + usage.ru_stime


KINDS = {"single": child_single, "lockstep": child_lockstep,
         "simulations": lambda sc, k, d: child_lockstep(sc, k, d, vectorised=False),
         "bare": child_bare, "bare-lockstep": lambda sc, k, d: child_bare(sc, k, d, lockstep_order=True),
         "bare-alternating": lambda sc, k, d: child_bare(sc, k, d, lockstep_order=True, alternating=True)}
BEFORE = "@before"  # a kind flown with the --before tree's package


def measure(scenario: str, runs: int, repeat: int, n_uav: int, kinds, before: str | None = None) -> dict:
    """CPU us per aircraft-second of each kind (median, spread, least-disturbed); a kind ending
    in ``@before`` flies the package of the tree ``before``."""
    me = str(Path(__file__).resolve())
    flights = {kind: {"long": [], "short": []} for kind in kinds}
    envs = {kind: dict(os.environ, PYTHONPATH=str(Path(before) / "src")) if kind.endswith(BEFORE) else ENV
            for kind in kinds}
    for _ in range(repeat):
        for kind in kinds:
            for length, duration in (("long", LONG_S), ("short", SHORT_S)):
                flights[kind][length].append(cpu_of([me, "--child", kind.removesuffix(BEFORE), str(runs), str(duration),
                                                     scenario], envs[kind]))
    aircraft_s = (LONG_S - SHORT_S) * runs * n_uav
    out = {"runs": runs, "aircraft": runs * n_uav}
    for kind, f in flights.items():
        per = [(f["long"][i] - f["short"][i]) / aircraft_s * 1e6 for i in range(repeat)]
        out[kind] = {"us": _stats(per), "per_repeat": per,
                     "least_us": (min(f["long"]) - min(f["short"])) / aircraft_s * 1e6}
    return out


def ratio(row: dict, kind: str, base: str) -> str:
    """The pair-by-pair ratio (median, spread) and the least-disturbed one, as text."""
    pairs = _stats([a / b for a, b in zip(row[kind]["per_repeat"], row[base]["per_repeat"])])
    return f"{_fmt(pairs)}; least-disturbed {row[kind]['least_us'] / row[base]['least_us']:.2f}"


def guidance_us(scenario: str, tree: Path = ROOT) -> float:
    """The least-disturbed guidance pipeline per tick at n = 4 (paper_b scaled) of the package in
    ``tree``, 3 processes."""
    best = []
    for _ in range(3):
        out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "probe.py"), "guidance",
                              str(ROOT / "scenarios" / "paper_b.yaml"), "4", "3"], cwd=ROOT,
                             env=dict(os.environ, PYTHONPATH=str(Path(tree) / "src")),
                             capture_output=True, text=True, check=True).stdout
        best.append(min(json.loads(out)["us_per_tick"]))
    return min(best)


def _stats(values) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def _fmt(s: dict, digits: int = 2) -> str:
    return f"{s['median']:.{digits}f} ({s['min']:.{digits}f}-{s['max']:.{digits}f})"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[2, 8])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--scenario", default="scenarios/paper_a.yaml")
    parser.add_argument("--before", metavar="TREE", help="also fly a checkout of an earlier commit, interleaved")
    parser.add_argument("--child", nargs=4, metavar=("KIND", "K", "DURATION_S", "SCENARIO"))
    args = parser.parse_args(argv)
    if args.child:
        kind, runs, duration, scenario = args.child
        KINDS[kind](scenario, int(runs), float(duration))
        return
    from uavform.config.scenario import load_scenario

    n_uav = load_scenario(args.scenario).n_uav
    b = args.before
    flown = (lambda *kinds: kinds + tuple(k + BEFORE for k in kinds)) if b else (lambda *kinds: kinds)
    load0, t0 = os.getloadavg()[0], time.time()
    single = measure(args.scenario, 1, args.repeat, n_uav, flown("single") + ("bare",), b)
    print(json.dumps({"single": single}), flush=True)  # each measurement as it ends: a long run keeps its parts
    rows = []
    for k in args.runs:
        rows.append(measure(args.scenario, k, args.repeat, n_uav,
                            flown("lockstep") + ("simulations", "bare", "bare-lockstep", "bare-alternating"), b))
        print(json.dumps({"row": rows[-1]}), flush=True)
    g = guidance_us(args.scenario)
    g_before = guidance_us(args.scenario, Path(b)) if b else None
    load1 = os.getloadavg()[0]
    print(json.dumps({"single": single, "rows": rows, "guidance_us_n4": g, "guidance_us_n4_before": g_before,
                      "before": b, "load_1min": [load0, load1], "wall_s": time.time() - t0, "cpus": os.cpu_count()}))
    print(f"\nload average (1 min) {load0:.2f} at the start, {load1:.2f} at the end, {os.cpu_count()} CPUs\n")
    print("CPU us per aircraft-second, median (spread) of the repeats; ratios pair by pair\n")
    for tag in ("",) + ((BEFORE,) if b else ()):
        print(f"single run{tag} (1 x {n_uav}): {_fmt(single['single' + tag]['us'], 0)} vs bare "
              f"{_fmt(single['bare']['us'], 0)}: {ratio(single, 'single' + tag, 'bare')} (target 1.3)")
    print("\n| runs x UAVs | checkout | lockstep (vectorised) | each its own Simulation | bare JSBSim "
          "| bare JSBSim, lockstep order | bare, alternating order | lockstep / bare (target 1.15) "
          "| lockstep / bare in lockstep order | Simulations / bare |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        for tag in ("",) + ((BEFORE,) if b else ()):
            sims = _fmt(r['simulations']['us'], 0) if not tag else "-"
            print(f"| {r['runs']} x {n_uav} | {'before' if tag else 'this'} | {_fmt(r['lockstep' + tag]['us'], 0)} "
                  f"| {sims} | {_fmt(r['bare']['us'], 0)} "
                  f"| {_fmt(r['bare-lockstep']['us'], 0)} | {_fmt(r['bare-alternating']['us'], 0)} "
                  f"| {ratio(r, 'lockstep' + tag, 'bare')} | {ratio(r, 'lockstep' + tag, 'bare-lockstep')} "
                  f"| {ratio(r, 'simulations', 'bare') if not tag else '-'} |")
    print(f"\nguidance pipeline per tick at n = 4 (least-disturbed): {g:.1f} us (target 25 us)"
          + (f"; before {g_before:.1f} us" if b else ""))


if __name__ == "__main__":
    main()
