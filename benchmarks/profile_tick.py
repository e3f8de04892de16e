"""Where a tick's CPU time goes: guidance, the plant's advance and state reads, the plant's
setup (spread over the run's ticks: JSBSim's load and trim at the 6-DOF level) and the rest
(the loop, logging, the collision prefilter), per level on one scenario; prints one JSON line.

    PYTHONPATH=<tree>/src python benchmarks/profile_tick.py SCENARIO [REPEAT]

The three parts are timed in-process with ``time.process_time`` around the methods (the
rest is the run's CPU time minus them), the least-disturbed of REPEAT runs per level. The
timing wrapper's own cost outside the timed interval (a call, a timer read: about 0.5 us per
wrapped call on a shared 2-core machine, where a timer read is a system call) is measured on
a no-op and taken out of the rest, so that "loop, logging, collisions" is the loop's own work.
"""

from __future__ import annotations

import json
import sys
import time


def profile(path: str, repeat: int = 3) -> dict:
    from uavform.config.scenario import load_scenario
    from uavform.guidance.pipeline import Guidance
    from uavform.plants import double_integrator, point_mass
    from uavform.plants.jsbsim.plant import JSBSimPlant
    from uavform.sim.loop import simulate

    spent: dict[str, float] = {}

    def timed(cls, method: str, part: str) -> None:
        inner = getattr(cls, method)

        def wrapper(*args, **kwargs):
            c0 = time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                spent[part] = spent.get(part, 0.0) + time.process_time() - c0
        setattr(cls, method, wrapper)

    class _NoOp:
        def call(self):
            return None

        def plain(self):
            return None

    timed(_NoOp, "call", "no-op")
    probe, calls = _NoOp(), 20000
    outside = None
    for _ in range(5):  # the least-disturbed estimate of the wrapper's cost outside its interval
        spent.clear()
        c0 = time.process_time()
        for _ in range(calls):
            probe.call()
        c1 = time.process_time()
        for _ in range(calls):  # what the unwrapped call costs anyway
            probe.plain()
        per_call = (c1 - c0 - (time.process_time() - c1) - spent["no-op"]) / calls
        outside = per_call if outside is None else min(outside, per_call)

    timed(Guidance, "__call__", "guidance")
    for cls in (double_integrator.DoubleIntegrator, point_mass.PointMass, JSBSimPlant):
        timed(cls, "advance", "plant advance")
        timed(cls, "state", "plant state")
        timed(cls, "__init__", "plant setup")  # JSBSim's load and trim: once per run, not the loop's
    sc = load_scenario(path)
    out = {}
    for level in ("double-integrator", "point-mass", "jsbsim"):
        simulate(sc.with_changes(timing={"duration_s": 2.0}), level)  # imports and caches
        best = None
        for _ in range(repeat):
            spent.clear()
            c0 = time.process_time()
            r = simulate(sc, level)
            total = time.process_time() - c0
            ticks = len(r.history["t"])
            wrapped_calls = ticks * 3  # guidance, advance and state, about once each per tick
            parts = {k: v / ticks * 1e6 for k, v in spent.items()}
            parts["loop, logging, collisions"] = (total - wrapped_calls * outside) / ticks * 1e6 - sum(parts.values())
            parts["total"] = total / ticks * 1e6
            if best is None or parts["total"] < best["total"]:
                best = parts
        out[level] = best
    # the yardstick in the same process: the same airframes stepped as often with nothing around
    # run() (benchmarks/bare_jsbsim.py in-process), per tick of the run; not part of its total
    out["jsbsim"]["bare JSBSim, the same steps (not in the total)"] = min(
        _bare_steps(sc) for _ in range(repeat)) / ticks * 1e6
    # the floor of any Python driver of these airframes: the same steps with only the values that
    # must cross JSBSim's boundary each tick (not in the total); it drives the plant's bound node
    # readers and writers, which a checkout from before them lacks
    if hasattr(JSBSimPlant, "_read"):
        out["jsbsim"]["the boundary alone: writes, steps with monitors, reads (not in the total)"] = min(
            _boundary_steps(sc) for _ in range(repeat)) / ticks * 1e6
    return out


def _bare_steps(sc) -> float:
    """CPU s of stepping the scenario's airframes, built, trimmed and engaged by the plant as a run
    builds them, for the run's steps with nothing around ``run()``."""
    from uavform.guidance.wind import GustField
    from uavform.plants.jsbsim.plant import JSBSimPlant
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, sc.seed), sc.seed)
    runs = [a.airframe.fdm.run for a in plant.aircraft]
    steps = round(sc.timing.duration_s * sc.timing.jsbsim_rate_hz)
    c0 = time.process_time()
    for run in runs:
        for _ in range(steps):
            run()
    return time.process_time() - c0


def _boundary_steps(sc) -> float:
    """CPU s of the run's JSBSim traffic with nothing else: per guidance tick and aircraft, the
    three autopilot commands and the three wind components written, its steps each followed by
    the ground and stall reads of the per-step monitors, and the 13 values of the tick read
    back; the trimmed commands held, no guidance, conversion or logging."""
    from uavform.guidance.wind import GustField
    from uavform.plants.jsbsim.plant import JSBSimPlant
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, sc.seed), sc.seed)
    aircraft = plant.aircraft
    held = [a.autopilot.achieved() for a in aircraft]  # the commands the autopilots were engaged with
    ticks = round(sc.timing.duration_s * sc.timing.guidance_rate_hz)
    per_tick = round(sc.timing.jsbsim_rate_hz / sc.timing.guidance_rate_hz)
    ground, alpha_min, alpha_max = plant.ground_raw, plant.alpha_min, plant.alpha_max
    steps = range(per_tick)
    c0 = time.process_time()
    for _ in range(ticks):
        for a, (n_g, phi, thrust) in zip(aircraft, held):
            a.set_ng(n_g)
            a.set_bank(phi)
            a.set_thrust(thrust)
            a.wind_n(0.0)
            a.wind_e(0.0)
            a.wind_d(0.0)
            run, h, alpha = a.run, a.h, a.alpha
            for _ in steps:
                run()
                if h() <= ground or not alpha_min <= alpha() <= alpha_max:
                    raise RuntimeError("the held trim left the envelope")
            a.read()
    return time.process_time() - c0


if __name__ == "__main__":
    print(json.dumps(profile(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)))
