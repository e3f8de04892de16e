"""One measurement in a fresh interpreter, for ``benchmarks/run.py``; prints one JSON line.

Run with ``PYTHONPATH=<tree>/src`` so that the same probe measures any checkout of the
package (the one under test and the commit it is compared with):

    python benchmarks/probe.py fly LEVEL SCENARIO DURATION_S [N_UAV]   # a flight, nothing printed
    python benchmarks/probe.py rtf LEVEL SCENARIO REPEAT               # in-process real-time factor
    python benchmarks/probe.py guidance SCENARIO N_UAV REPEAT          # guidance pipeline per tick

``N_UAV`` builds the scaled scenario of ``benchmarks/run.py`` (grid at 150 m, k-nearest
graph) from SCENARIO instead of flying SCENARIO itself. CPU time (``time.process_time``),
not wall time: the machine is shared.
"""

from __future__ import annotations

import json
import sys
import time


def scenario(path: str, duration_s: float | None = None, n_uav: int | None = None):
    """SCENARIO, scaled to ``n_uav`` UAVs (no obstacles) and cut to ``duration_s`` when given."""
    from uavform.config.scenario import load_scenario, scenario_from_dict
    sc = load_scenario(path)
    if n_uav is not None:
        from uavform.config.generators import scaled_scenario
        # 150 m spacing: neighbours outside each other's 100 m detection radius
        sc = scenario_from_dict(scaled_scenario(sc.to_dict(), n_uav, "grid", "k_nearest", spacing=150.0),
                                f"grid{n_uav}").with_changes(obstacles=[])
    if duration_s is not None:
        sc = sc.with_changes(timing={"duration_s": duration_s})
    return sc


def fly(level: str, path: str, duration_s: str, n_uav: str | None = None) -> None:
    from uavform.sim.loop import simulate
    simulate(scenario(path, float(duration_s), int(n_uav) if n_uav else None), level)


def rtf(level: str, path: str, repeat: str) -> dict:
    """Simulated over CPU seconds of the in-process run (``simulate`` alone), every repeat."""
    from uavform.sim.loop import simulate
    sc = scenario(path)
    simulate(sc.with_changes(timing={"duration_s": 2.0}), level)  # imports, caches
    out = []
    for _ in range(int(repeat)):
        c0 = time.process_time()
        r = simulate(sc, level)
        out.append(r.end_time_s / (time.process_time() - c0))
    return {"rtf": out, "status": r.status, "simulated_s": r.end_time_s}


def guidance(path: str, n_uav: str, repeat: str) -> dict:
    """CPU microseconds per call of the whole guidance pipeline (law, flight angles, wind along
    the track, inverse map, saturation) at the initial states of SCENARIO scaled to ``n_uav``
    (its obstacles kept), each repeat ``number`` calls at the times of successive ticks."""
    import numpy as np
    from uavform.config.scenario import load_scenario, scenario_from_dict
    from uavform.config.generators import scaled_scenario
    from uavform.guidance.pipeline import Guidance
    from uavform.guidance.wind import GustField
    base = load_scenario(path).to_dict()
    n = int(n_uav)
    sc = scenario_from_dict(scaled_scenario(base, n, "grid", "k_nearest", spacing=150.0), f"grid{n}")
    g, wind = Guidance(sc, sc.seed), GustField(sc.gust, sc.n_uav, sc.seed)
    p, v = sc.initial_positions(), sc.initial_velocities()
    number = max(50, 20000 // n)
    dt = g.dt
    per = []
    for _ in range(int(repeat)):
        c0 = time.process_time()
        for k in range(number):  # a new time every call, as the ticks of a run (nothing repeats a tick's wind)
            g(k * dt, p, v, wind)
        per.append((time.process_time() - c0) / number * 1e6)
    return {"us_per_tick": per, "n": n, "finite": bool(np.isfinite(g(1.0, p, v, wind).command.thrust_n).all())}


if __name__ == "__main__":
    mode, args = sys.argv[1], sys.argv[2:]
    result = {"fly": fly, "rtf": rtf, "guidance": guidance}[mode](*args)
    if result is not None:
        print(json.dumps(result))
