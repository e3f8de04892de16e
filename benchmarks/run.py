"""Speed and memory benchmarks; writes ``reports/benchmarks.md``.

    python benchmarks/run.py [--repeat 5] [--out reports/benchmarks.md]

Measured on this machine, medians of ``--repeat`` repetitions:

* 6-DOF overhead ratio: whole-process wall time of ``uavform run scenarios/paper_b.yaml
  --model jsbsim --no-plots`` over that of ``benchmarks/bare_jsbsim.py`` (the same airframes,
  autopilot system, count, JSBSim step and duration — the time the run flew, as paper_b ends
  at a collision — stepped with nothing around ``run()``). Both processes include
  interpreter start-up, imports, loading and trimming.
* real-time factor of each level on paper_b (in-process, the run alone);
* the guidance law + inverse map per tick for n = 4, 16, 64 UAVs (grid formation at 150 m,
  k-nearest graph, paper_b's two obstacles), and the whole 6-DOF run's cost per UAV per
  simulated second (10 s, no obstacles);
* peak memory (max RSS) of a 6-DOF paper_b run and of a batch worker;
* batch throughput with 1 and 2 workers and the parallel efficiency (16 runs of paper_a,
  60 s each, at the 6-DOF level; whole-process wall time of ``uavform batch``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER_B = ROOT / "scenarios" / "paper_b.yaml"
UAVFORM = [sys.executable, "-m", "uavform.cli"]  # this checkout's package (PYTHONPATH=src)


def wall(cmd: list[str]) -> float:
    return timed(cmd)[0]


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of a child process; CPU (user + sys) is steadier on a shared machine."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    elapsed = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def peak_rss_mb(code: str) -> float:
    """Max RSS of a fresh interpreter running ``code``."""
    out = subprocess.run([sys.executable, "-c", code + "\nimport resource;"
                          "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"],
                         check=True, cwd=ROOT, capture_output=True, text=True)
    return int(out.stdout.strip().splitlines()[-1]) / 1024.0


def overhead_ratio(repeat: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        run_cmd = UAVFORM + ["run", str(PAPER_B), "--model", "jsbsim", "--no-plots", "--force", "--out", str(out)]
        wall(run_cmd)  # warm-up (file caches, bytecode); also tells how long the run flies
        flown = json.loads((out / "metrics.json").read_text())["end_time_s"]
        bare_cmd = [sys.executable, str(ROOT / "benchmarks" / "bare_jsbsim.py"), str(PAPER_B), repr(flown)]
        wall(bare_cmd)
        pairs = [(timed(run_cmd), timed(bare_cmd)) for _ in range(repeat)]
    ratios = [a[0] / b[0] for a, b in pairs]
    cpu_ratios = [a[1] / b[1] for a, b in pairs]
    return {"uavform_run_s": statistics.median(a[0] for a, _ in pairs),
            "bare_jsbsim_s": statistics.median(b[0] for _, b in pairs), "flown_s": flown,
            "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
            "cpu_ratio": statistics.median(cpu_ratios), "cpu_ratio_min": min(cpu_ratios),
            "cpu_ratio_max": max(cpu_ratios)}


def real_time_factors(repeat: int) -> dict:
    from uavform.config.scenario import load_scenario
    from uavform.sim.loop import simulate
    sc = load_scenario(PAPER_B)
    out = {}
    for level in ("double-integrator", "point-mass", "jsbsim"):
        rtf, ends = [], []
        for _ in range(repeat):
            r = simulate(sc, level)
            rtf.append(r.end_time_s / r.wall_time_s)
            ends.append(r.end_time_s)
        out[level] = {"rtf": statistics.median(rtf), "simulated_s": ends[0], "status": r.status}
    return out


def scaled(n: int):
    from uavform.config.generators import scaled_scenario
    from uavform.config.scenario import load_scenario, scenario_from_dict
    base = load_scenario(PAPER_B).to_dict()
    # 150 m spacing: neighbours outside each other's 100 m detection radius, as in grid16_obstacles
    return scenario_from_dict(scaled_scenario(base, n, "grid", "k_nearest", spacing=150.0), f"grid{n}")


def guidance_cost(sizes, repeat: int) -> dict:
    from uavform.laws.wang_xin_2013 import FormationLaw
    from uavform.guidance.inverse_map import flight_angles, inverse_map, saturate
    out = {}
    for n in sizes:
        sc = scaled(n)
        law, params = FormationLaw(sc), sc.airframe.constants()
        limits = sc.limits.to_control_limits()
        p, v = sc.initial_positions(), sc.initial_velocities()

        def tick():
            u = law(p, v, 1.0)
            angles = flight_angles(v)
            saturate(inverse_map(u.accel, v, params, 2.8, angles=angles), limits)

        number = max(50, 20000 // n)
        per = [t / number for t in timeit.repeat(tick, number=number, repeat=repeat)]
        out[n] = {"us_per_tick": min(per) * 1e6}  # timeit convention: the least-disturbed repeat
    return out


def sixdof_scaling(sizes, duration_s: float) -> dict:
    from uavform.sim.loop import simulate
    out = {}
    for n in sizes:
        sc = scaled(n).with_changes(timing={"duration_s": duration_s}, obstacles=[])
        r = simulate(sc, "jsbsim")
        out[n] = {"status": r.status, "simulated_s": r.end_time_s, "wall_s": r.wall_time_s,
                  "ms_per_uav_per_sim_s": r.wall_time_s / (n * max(r.end_time_s, 1e-9)) * 1e3}
    return out


def memory() -> dict:
    run = ("from uavform.config.scenario import load_scenario; from uavform.sim.loop import simulate;"
           f"simulate(load_scenario({str(PAPER_B)!r}), 'jsbsim')")
    worker = ("from uavform.sim.batch import run_spec; from uavform.config.study import RunSpec;"
              "from uavform.config.scenario import load_scenario;"
              f"sc = load_scenario({str(PAPER_B)!r}).to_dict();"
              "run_spec(RunSpec(0, 'x', 'jsbsim', 1, {}, sc, 'bench', True))")
    return {"sixdof_run_mb": peak_rss_mb(run), "batch_worker_mb": peak_rss_mb(worker)}


def batch_throughput(runs: int, repeat: int) -> dict:
    """1 and 2 workers in turn, ``repeat`` pairs; the median speed-up of the pairs."""
    walls = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        study = Path(tmp) / "bench.yaml"
        study.write_text(json.dumps({  # paper_a flies its whole duration at every seed
            "name": "bench", "base": str(ROOT / "scenarios" / "paper_a.yaml"), "levels": ["jsbsim"],
            "seeds": {"count": runs, "start": 1}, "overrides": {"timing": {"duration_s": 60.0}}}))
        for _ in range(repeat):
            for workers in (1, 2):
                walls[workers].append(wall(UAVFORM + ["batch", str(study), "--out", str(Path(tmp) / f"w{workers}"),
                                                      "--workers", str(workers), "--force"]))
    speedups = [a / b for a, b in zip(walls[1], walls[2])]
    out = {w: {"wall_s": statistics.median(t), "runs_per_min": runs / statistics.median(t) * 60.0}
           for w, t in walls.items()}
    out["speedup"] = statistics.median(speedups)
    out["speedup_min"], out["speedup_max"] = min(speedups), max(speedups)
    out["efficiency"] = out["speedup"] / 2.0
    return out


def markdown(res: dict) -> str:
    import jsbsim
    import numpy
    o, rtf, g, s, m, b = (res[k] for k in ("overhead", "rtf", "guidance", "scaling", "memory", "batch"))
    lines = [
        "# Benchmarks", "",
        f"Generated by `python benchmarks/run.py` on {res['date']}: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {numpy.__version__}, "
        f"JSBSim {jsbsim.__version__}. Medians of {res['repeat']} repetitions; the machine is shared, "
        "so read ratios rather than absolute times.", "",
        "| figure | value | target |", "|---|---|---|",
        f"| 6-DOF overhead ratio, wall time (paper_b as flown, {o['flown_s']:.1f} s; whole process incl. "
        f"start-up, load, trim) | {o['ratio']:.2f} (min {o['ratio_min']:.2f}, max {o['ratio_max']:.2f}; "
        f"run {o['uavform_run_s']:.2f} s, bare JSBSim {o['bare_jsbsim_s']:.2f} s) | <= 1.5 |",
        f"| 6-DOF overhead ratio, CPU time (the same pairs) | {o['cpu_ratio']:.2f} "
        f"(min {o['cpu_ratio_min']:.2f}, max {o['cpu_ratio_max']:.2f}) | <= 1.5 |",
    ]
    for level, v in rtf.items():
        lines.append(f"| real-time factor, {level} (paper_b, {v['simulated_s']:.1f} s simulated, {v['status']}) | "
                     f"{v['rtf']:.0f}x | point mass and DI >= 6-DOF |")
    for n, v in g.items():
        lines.append(f"| guidance law + inverse map per tick, n = {n} | {v['us_per_tick']:.0f} us | |")
    base = s[min(s)]["ms_per_uav_per_sim_s"]
    for n, v in s.items():
        lines.append(f"| 6-DOF cost per UAV per simulated second, n = {n} ({v['status']}) | "
                     f"{v['ms_per_uav_per_sim_s']:.2f} ms ({v['ms_per_uav_per_sim_s'] / base:.2f}x n = {min(s)}) | "
                     f"within 1.5x of n = 4 |")
    lines += [
        f"| peak memory, 6-DOF paper_b run | {m['sixdof_run_mb']:.0f} MB | |",
        f"| peak memory, batch worker (6-DOF paper_b, history kept) | {m['batch_worker_mb']:.0f} MB | |",
        f"| batch throughput, 1 worker | {b[1]['runs_per_min']:.1f} runs/min | |",
        f"| batch throughput, 2 workers | {b[2]['runs_per_min']:.1f} runs/min | |",
        f"| batch parallel efficiency, 2 workers | {b['efficiency']:.2f} (speed-up {b['speedup']:.2f}, "
        f"min {b['speedup_min']:.2f}, max {b['speedup_max']:.2f}) | >= 0.85 |",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "benchmarks.md")
    ap.add_argument("--json", type=Path, default=None, help="also write the raw numbers here")
    args = ap.parse_args()
    sizes = (4, 16, 64)
    res = {"date": time.strftime("%Y-%m-%d"), "repeat": args.repeat,
           "overhead": overhead_ratio(2 * args.repeat), "rtf": real_time_factors(max(1, args.repeat // 2)),
           "guidance": guidance_cost(sizes, args.repeat), "scaling": sixdof_scaling(sizes, 10.0),
           "memory": memory(), "batch": batch_throughput(16, max(1, args.repeat // 2))}
    text = markdown(res)
    from uavform.sim.atomic import write_json, write_text
    write_text(args.out, text)
    if args.json:
        write_json(args.json, res)
    print(text)


if __name__ == "__main__":
    main()
