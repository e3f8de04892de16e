"""Where a guidance tick's CPU time goes, stage by stage, on probe.py's guidance scenario.

    PYTHONPATH=<tree>/src python benchmarks/guidance_stages.py [N_UAV ...] [--repeat R]

The scenario is ``probe.py guidance``'s (paper_b scaled to N_UAV on a 150 m grid, k-nearest
graph, its two obstacles kept) at its initial states; every stage is called on its own with
the inputs the tick gives it, ``number`` calls a repeat, and the least-disturbed of R repeats
of CPU time (``time.process_time``) is printed in microseconds per call, with one numpy call
on an (n,) array as the yardstick of numpy's fixed cost. It measures this checkout and, for
comparison, a checkout from before the guidance stages were split (ObjectGeometry without
``sight``): the stages the two share. Where the compiled extra is installed (numba, and
``$UAVFORM_COMPILED`` not 0), the compiled guidance tick (``uavform.sim.compiled_guidance``,
what a 6-DOF run flies with it) is measured too, the same inputs as the whole tick's.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def best(call, number: int, repeat: int) -> float:
    """Least-disturbed CPU microseconds per call."""
    out = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        for _ in range(number):
            call()
        out = min(out, (time.process_time() - c0) / number * 1e6)
    return out


def stages(n: int):
    """(name, zero-argument call) of every stage of one tick at n UAVs."""
    from uavform.config.generators import scaled_scenario
    from uavform.config.scenario import load_scenario, scenario_from_dict
    from uavform.guidance.inverse_map import flight_angles, inverse_map, saturate
    from uavform.guidance.pipeline import Guidance
    from uavform.guidance.wind import GustField
    from pathlib import Path
    base = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "paper_b.yaml").to_dict()
    sc = scenario_from_dict(scaled_scenario(base, n, "grid", "k_nearest", spacing=150.0), f"grid{n}")
    g, wind = Guidance(sc, sc.seed), GustField(sc.gust, sc.n_uav, sc.seed)
    p, v, t = sc.initial_positions(), sc.initial_velocities(), 1.0
    angles = flight_angles(v)
    unit_v = v / np.maximum(angles[0], 1e-9)[:, None]
    wind_along = wind.along_track(t, p[:, 2], unit_v)
    airspeed = angles[0] - wind_along
    law = g.law
    if hasattr(g.objects, "sight"):  # this checkout: the law reads the simulation's distances
        d_xy, d3, visible = g.objects.sight(p)
        sight = (d_xy, d3)

        def law_input():
            return g.law_input(t, p, v, p, v, airspeed, visible, None, sight)
        measure = ("objects.sight (distances, visibility)", lambda: g.objects.sight(p))
        avoidance = ("  law: avoidance", lambda: law._avoidance(p, v, None, visible, sight))
        accel = law(law_input()).accel
        mapping = ("inverse_map", lambda: g.inverse_map(accel, v, wind_along, angles))
        raw = g.inverse_map(accel, v, wind_along, angles)
        saturation = ("saturate", lambda: g.saturate(raw))
    else:  # the checkout before: the law measured the objects again from object_p
        _, visible = g.objects.measure(p)

        def law_input():
            return g.law_input(t, p, v, p, v, airspeed, visible, None)
        measure = ("objects.measure (distances, visibility)", lambda: g.objects.measure(p))
        inp = law_input()
        avoidance = ("  law: avoidance", lambda: law._avoidance(p, v, inp.object_p, inp.visible))
        args = (g.params, wind_along, g.readings.bank_branch, g.readings.drag_airspeed)
        kwargs = dict(angles=angles, thrust_drag_load=g.readings.thrust_drag_load,
                      n_g_limits=(g.limits.n_g_min, g.limits.n_g_max))
        accel = law(inp).accel
        mapping = ("inverse_map", lambda: inverse_map(accel, v, *args, **kwargs))
        raw = inverse_map(accel, v, *args, **kwargs)
        saturation = ("saturate", lambda: saturate(raw, g.limits, g.readings.saturation))
    inp = law_input()
    ticks = iter(range(10**9))  # the whole tick and the wind at successive ticks' times, as in a run

    def at_next_tick(call):
        return lambda: call(next(ticks) * g.dt)
    fast = []
    try:
        from uavform.setup import resolve
        from uavform.sim import compiled_guidance
    except ImportError:  # a checkout without the compiled guidance
        compiled_guidance = None
    if compiled_guidance is not None:
        setup = resolve(sc, "jsbsim", sc.seed)
        tick = compiled_guidance.for_run(setup, Guidance(sc, sc.seed, setup=setup),
                                         GustField(sc.gust, sc.n_uav, sc.seed))
        if tick is not None:
            tick(0.0, p, v, wind, angles)  # numba's cached machine code loaded before the timing
            steps = iter(range(10**9))
            fast = [("compiled guidance tick (CompiledGuidance.__call__)",
                     lambda: tick(next(steps) * g.dt % sc.timing.duration_s, p, v, wind, angles))]
    return [
        ("whole tick (Guidance.__call__, probe.py's figure)", at_next_tick(lambda tk: g(tk, p, v, wind))),
        *fast,
        measure,
        ("flight_angles (the loop passes them in)", lambda: flight_angles(v)),
        ("wind along the track", at_next_tick(lambda tk: wind.along_track(tk, p[:, 2], unit_v))),
        ("law_input (LawInput)", law_input),
        ("law_input + law (a fresh input: its views unread)", lambda: law(law_input())),
        avoidance,
        ("  law: consensus", lambda: law.consensus(p, v, None)),
        ("  law: tracking (views read)", lambda: law.tracking_gradient(p, v, t, (inp.reference_p, inp.reference_v))),
        mapping,
        saturation,
        ("one numpy call on an (n,) array", lambda: np.add(airspeed, airspeed)),
    ]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n_uav", nargs="*", type=int, default=[4, 64])
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args(argv)
    for n in args.n_uav:
        print(f"n = {n} (CPU us per call, least-disturbed of {args.repeat})")
        for name, call in stages(n):
            print(f"  {name:52s} {best(call, max(100, 8000 // n), args.repeat):8.2f}")


if __name__ == "__main__":
    main()
