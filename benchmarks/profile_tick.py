"""Where a tick's CPU time goes: guidance, the plant's advance and state reads, the plant's
setup (spread over the run's ticks: JSBSim's load and trim at the 6-DOF level) and the rest
(the loop, logging, the collision prefilter), per level on one scenario; prints one JSON line.

    PYTHONPATH=<tree>/src python benchmarks/profile_tick.py SCENARIO [REPEAT]
    PYTHONPATH=<tree>/src python benchmarks/profile_tick.py SCENARIO REPEAT --lockstep K [DURATION_S]
    python benchmarks/profile_tick.py SCENARIO REPEAT --plant-ab TREE

The three parts are timed in-process with ``time.process_time`` around the methods (the
rest is the run's CPU time minus them), the least-disturbed of REPEAT runs per level. The
timing wrapper's own cost outside the timed interval (a call, a timer read: about 0.5 us per
wrapped call on a shared 2-core machine, where a timer read is a system call) is measured on
a no-op and taken out of the rest, so that "loop, logging, collisions" is the loop's own work.
With the compiled extra installed (and ``$UAVFORM_COMPILED`` not 0) the guidance timed is the
compiled guidance tick where the run flies it (each level's ``flown`` says so: ``uavform.sim.
compiled``'s names, "" for numpy), and an idealized run flown whole by the kernel has only
its total (the kernel's flight and the run's result; nothing of it is wrapped).

``--lockstep K``: the same split of K runs of SCENARIO (seeds 1..K, DURATION_S, default 30 s)
flown in lockstep with one vectorised guidance (uavform.sim.lockstep.Lockstep), per
aircraft-tick: the plants' advance (JSBSim's steps with the monitors, commands, wind and
readback) and state, the rest (the ensemble's guidance, logging and collision test); beside
them bare JSBSim's same steps, stepped aircraft by aircraft and in lockstep order.

``--plant-ab TREE``: the 6-DOF plant's advance and state with nothing between the ticks, this
checkout's against TREE's (a checkout of an earlier commit, ``git worktree add TREE COMMIT``),
alternated REPEAT times in one process (:func:`plant_ab`).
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
        wrapper.__wrapped__ = inner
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
    try:
        from uavform.sim.compiled_guidance import CompiledGuidance
    except ImportError:  # a checkout without the compiled guidance tick
        CompiledGuidance = None
    if CompiledGuidance is not None:
        timed(CompiledGuidance, "__call__", "guidance")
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
            parts["flown"] = getattr(r, "flown", "")
            if best is None or parts["total"] < best["total"]:
                best = parts
        out[level] = best
    # the yardstick in the same process: the same airframes stepped as often with nothing around
    # run() (benchmarks/bare_jsbsim.py in-process), per tick of the run; not part of its total
    out["jsbsim"]["bare JSBSim, the same steps (not in the total)"] = min(
        _bare_steps(sc) for _ in range(repeat)) / ticks * 1e6
    # the same steps in the order a run must keep: each aircraft's steps of a tick, then the next
    out["jsbsim"]["bare JSBSim in tick order (not in the total)"] = min(
        _bare_steps(sc, tick_order=True) for _ in range(repeat)) / ticks * 1e6
    # the floor of any Python driver of these airframes: the same steps with only the values that
    # must cross JSBSim's boundary each tick (not in the total); it drives the plant's bound node
    # readers and writers, which a checkout from before them lacks
    if hasattr(JSBSimPlant, "_read"):
        out["jsbsim"]["the boundary alone: writes, steps with monitors, reads (not in the total)"] = min(
            _boundary_steps(sc) for _ in range(repeat)) / ticks * 1e6
    # the plant's own advance and state, tick after tick with nothing between them: what they
    # cost in the run beyond this is JSBSim's state pushed out of the caches by the tick's other work
    advance, state = min(_plant_alone(sc, JSBSimPlant) for _ in range(repeat))
    out["jsbsim"]["plant advance alone, nothing between the ticks (not in the total)"] = advance / ticks * 1e6
    out["jsbsim"]["plant state alone (not in the total)"] = state / ticks * 1e6
    return out


def _plant_alone(sc, plant_class) -> tuple[float, float]:
    """CPU s of the plant's ``advance`` and ``state`` over the run's ticks, the trimmed commands
    held and nothing else done between the ticks (the classes' methods unwrapped)."""
    import numpy as np
    from uavform.guidance.wind import GustField
    from uavform.plants.base import Command
    plant = plant_class(sc, GustField(sc.gust, sc.n_uav, sc.seed), sc.seed)
    n_g, phi, thrust = (np.array(x) for x in zip(*(a.autopilot.achieved() for a in plant.aircraft)))
    command = Command(np.zeros((sc.n_uav, 3)), n_g, phi, thrust)
    advance, state = plant_class.advance.__wrapped__, plant_class.state.__wrapped__
    dt = 1.0 / sc.timing.guidance_rate_hz
    spent_advance = spent_state = 0.0
    for k in range(round(sc.timing.duration_s * sc.timing.guidance_rate_hz)):
        c0 = time.process_time()
        if advance(plant, command, k * dt, dt) is not None:
            raise RuntimeError("the held trim left the envelope")
        c1 = time.process_time()
        state(plant)
        spent_advance, spent_state = spent_advance + c1 - c0, spent_state + time.process_time() - c1
    return spent_advance, spent_state


def _bare_steps(sc, tick_order: bool = False) -> float:
    """CPU s of stepping the scenario's airframes, built, trimmed and engaged by the plant as a run
    builds them, for the run's steps with nothing around ``run()``: each aircraft through the whole
    flight in turn, or (``tick_order``) tick by tick, each aircraft's steps of the tick in turn."""
    from uavform.guidance.wind import GustField
    from uavform.plants.jsbsim.plant import JSBSimPlant
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, sc.seed), sc.seed)
    runs = [a.airframe.fdm.run for a in plant.aircraft]
    steps = round(sc.timing.duration_s * sc.timing.jsbsim_rate_hz)
    per_tick = round(sc.timing.jsbsim_rate_hz / sc.timing.guidance_rate_hz)
    c0 = time.process_time()
    if tick_order:
        tick = range(per_tick)
        for _ in range(steps // per_tick):
            for run in runs:
                for _ in tick:
                    run()
    else:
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
        boundary_tick(aircraft, held, steps, ground, alpha_min, alpha_max)
    return time.process_time() - c0


def boundary_tick(aircraft, held, steps, ground, alpha_min, alpha_max) -> None:
    """One guidance tick of :func:`_boundary_steps`' traffic: each aircraft's ``held`` commands
    and a still wind written, its ``steps`` each followed by the monitors' reads, then read back."""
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


def profile_lockstep(path: str, runs: int, repeat: int = 3, duration_s: float = 30.0) -> dict:
    """CPU us per aircraft-tick of K runs in vectorised lockstep, by part (module docstring)."""
    from uavform.config.scenario import load_scenario
    from uavform.plants.jsbsim.plant import JSBSimPlant
    from uavform.sim.lockstep import Lockstep

    from uavform.sim import lockstep

    spent: dict[str, float] = {}
    # the plants' states: each plant's state(), or, in a checkout since, every run's at once
    # (lockstep.states_of), which calls state() itself only where a run needs its own; likewise
    # their advance (lockstep.advance_plants, which calls advance() only for a failed motor)
    wrapped = [(JSBSimPlant, "advance", "plant advance"), (JSBSimPlant, "state", "plant state")]
    if hasattr(lockstep, "states_of"):
        wrapped.append((lockstep, "states_of", "plant state"))
    if hasattr(lockstep, "advance_plants"):  # every run's plant advanced by one call, in a checkout since
        wrapped.append((lockstep, "advance_plants", "plant advance"))
    for owner, name, part in wrapped:
        inner = getattr(owner, name)

        def wrapper(*args, _inner=inner, _part=part, **kwargs):
            c0 = time.process_time()
            try:
                return _inner(*args, **kwargs)
            finally:
                spent[_part] = spent.get(_part, 0.0) + time.process_time() - c0
        setattr(owner, name, wrapper)
    sc = load_scenario(path).with_changes(timing={"duration_s": duration_s})
    best = None
    for _ in range(repeat):
        lock = Lockstep.of_seeds(sc, range(1, runs + 1), "jsbsim", vectorised=True).reset()
        spent.clear()
        c0, ticks = time.process_time(), 0
        while not lock.step():
            ticks += 1
        total = time.process_time() - c0
        if any(r.status != "ok" for r in lock.results):
            raise SystemExit("a run ended early: the split would be of fewer aircraft")
        per = 1e6 / (ticks * runs * sc.n_uav)
        parts = {k: v * per for k, v in spent.items()}
        parts["rest (guidance, logging, collisions)"] = total * per - sum(parts.values())
        parts["total"] = total * per
        if best is None or parts["total"] < best["total"]:
            best = parts
    plants = [JSBSimPlant(sc, _wind(sc), seed) for seed in range(1, runs + 1)]
    per_tick = round(sc.timing.jsbsim_rate_hz / sc.timing.guidance_rate_hz)
    runs_of = [[a.airframe.fdm.run for a in plant.aircraft] for plant in plants]
    ticks = round(duration_s * sc.timing.guidance_rate_hz)
    c0 = time.process_time()
    for steppers in runs_of:
        for run in steppers:
            for _ in range(ticks * per_tick):
                run()
    best["bare JSBSim, aircraft by aircraft (not in the total)"] = (time.process_time() - c0) * 1e6 / (
        ticks * runs * sc.n_uav)
    plants = [JSBSimPlant(sc, _wind(sc), seed) for seed in range(1, runs + 1)]
    runs_of = [[a.airframe.fdm.run for a in plant.aircraft] for plant in plants]
    c0 = time.process_time()
    for _ in range(ticks):
        for steppers in runs_of:
            for run in steppers:
                for _ in range(per_tick):
                    run()
    best["bare JSBSim, lockstep order (not in the total)"] = (time.process_time() - c0) * 1e6 / (
        ticks * runs * sc.n_uav)
    return best


def plant_ab(path: str, tree: str, repeat: int = 8, duration_s: float = 30.0) -> dict:
    """The 6-DOF plant's ``advance`` and ``state`` alone (``_plant_alone``'s flight: SCENARIO's
    aircraft, the trimmed commands held, DURATION_S), this checkout's class against the one in
    TREE's ``src/uavform/plants/jsbsim/plant.py`` (loaded beside it, its imports this checkout's),
    alternated REPEAT times in this process; us per tick (process time), least-disturbed and median."""
    import importlib.util
    import statistics

    from uavform.config.scenario import load_scenario
    from uavform.plants.jsbsim.plant import JSBSimPlant

    spec = importlib.util.spec_from_file_location("plant_before", f"{tree}/src/uavform/plants/jsbsim/plant.py")
    before = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(before)
    sc = load_scenario(path).with_changes(timing={"duration_s": duration_s})
    ticks = round(duration_s * sc.timing.guidance_rate_hz)
    kinds = {"this checkout": JSBSimPlant, f"before ({tree})": before.JSBSimPlant}
    for cls in kinds.values():  # _plant_alone calls the methods as unwrapped
        for method in ("advance", "state"):
            getattr(cls, method).__wrapped__ = getattr(cls, method)
    got = {name: ([], []) for name in kinds}
    for _ in range(repeat):
        for name, cls in kinds.items():
            advance, state = _plant_alone(sc, cls)
            got[name][0].append(advance / ticks * 1e6)
            got[name][1].append(state / ticks * 1e6)
    return {f"{name}: {part}": {"least": round(min(v), 1), "median": round(statistics.median(v), 1)}
            for name, (adv, st) in got.items() for part, v in (("advance", adv), ("state", st))}


def _wind(sc):
    from uavform.guidance.wind import GustField
    return GustField(sc.gust, sc.n_uav, sc.seed)


if __name__ == "__main__":
    if "--plant-ab" in sys.argv:
        at = sys.argv.index("--plant-ab")
        print(json.dumps(plant_ab(sys.argv[1], sys.argv[at + 1], int(sys.argv[2]))))
    elif "--lockstep" in sys.argv:
        at = sys.argv.index("--lockstep")
        extra = sys.argv[at + 2:at + 3]
        print(json.dumps(profile_lockstep(sys.argv[1], int(sys.argv[at + 1]), int(sys.argv[2]),
                                          *(float(x) for x in extra))))
    else:
        print(json.dumps(profile(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)))
