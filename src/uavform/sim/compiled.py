"""The compiled ensemble: the paper's law on the idealized plants, one numba loop per chunk.

An optional extra (``pip install 'uavform[compiled]'``, numba): where it is installed, an
ensemble chunk (:func:`uavform.sim.ensemble.simulate_ensemble`) whose runs it can fly is
flown by :func:`simulate_chunk` instead of the numpy ensemble, else by the numpy ensemble
as before; nothing else changes. The run record's ``flown`` says which (``FLOWN``, or
``"ensemble"``), and so does the batch summary (``ensemble.compiled``).
``$UAVFORM_COMPILED=0`` turns it off (the numpy ensemble flies every chunk). A single run
(:class:`uavform.sim.loop.Simulation`'s ``run``, so :func:`uavform.simulate` and the CLI's
``run``) it can fly is flown the same way, as a chunk of one run (its ``RunResult.flown`` is
``FLOWN_ALONE``), and a 6-DOF run whose guidance it can compute gets the kernel's guidance
tick (:mod:`uavform.sim.compiled_guidance`, ``FLOWN_GUIDANCE``); the same switch turns both off.

What it flies (:func:`unsupported` says why not, in one line): what a dispersion Monte Carlo
of the paper's scenario A needs (scenarios/studies/dispersion_mc_a.yaml) and no more. The
double integrator or the point mass of one airframe and one set of limits; the law
``wang_xin_2013`` itself, with the readings of scenario A (``tangent_side: literal``,
``objects_behind: act``, ``avoidance_distance: 3d``; ``bank_branch: atan``,
``drag_airspeed: "true"``, ``thrust_drag_load: raw``, ``saturation: independent``);
exact information (no modelled communication or sensing), no scripted faults, the gust
(67) on or off, any UAVs, graph, offsets, weights, radii and static obstacles, and
``faults.on_collision: stop``.

The kernel (:mod:`uavform.sim.compiled_kernels`) flies each run through its whole duration
with the numpy ensemble's formulas in their order, stopping it where its plant leaves the
envelope or its law's output is not finite; what it does not decide is decided here, as the
numpy ensemble decides it: collisions by the collision tracker on the ticks where a pair can
reach its collision radius (from the logged distances and speeds: the same prefilter), the
fault messages from the state where the plant stopped, and a run whose law's output is not
finite (or whose collision and plant fault fall within one tick, collision first) is flown
again alone by the numpy loop. The metrics are computed from the
histories as for any run. Agreement with the numpy ensemble: to the last bits of the floats
(libm's arctan2, arcsin and log10 against numpy's SIMD ones, a few calls replaced by cheaper
equivalents: the kernel's docstring); tests/test_compiled.py checks 1e-6 m over 100 s, and
2e-11 m is the largest difference on 200 runs of paper_a's Monte Carlo
(``python benchmarks/compiled_throughput.py --runs 200 --agreement``).

Compiling the kernel takes 15-30 s once per machine (``benchmarks/compiled_throughput.py
--compile``): numba's cache (``cache=True``, in ``__pycache__`` beside the module, or numba's
own cache folder) keeps it for later processes, which load it in about a second (numba's
import and the cached machine code: what every new process pays on its first compiled run).

The names of what it can fly and of the chunk live in :mod:`uavform.sim.compiled_core` (the
loop uses them too); they are this module's as well.
"""

from __future__ import annotations

import time

from uavform.setup import RunSetup
from uavform.sim.compiled_core import (  # noqa: F401 (this module's names too)
    ENV, FLOWN, FLOWN_ALONE, FLOWN_GUIDANCE, KERNEL_RUNS, LEVELS, READINGS, Chunk, Flown, available,
    guidance_unsupported, unsupported)
from uavform.sim.heap import heap_for_temporaries
from uavform.sim.loop import Simulation, _allocate, compiled_result, object_labels


def simulate_chunk(setups: list[RunSetup], on_result=None) -> list | None:
    """Fly an ensemble chunk (runs of one level and one shape, as the numpy ensemble takes
    them) with the compiled kernel; None, with nothing flown, if it cannot
    (:func:`unsupported` of the first run). ``on_result(i, result, flown)``, if given, is called
    as each run's result is ready and its return value kept in place of the result, as
    :class:`uavform.sim.ensemble.EnsembleSimulation` calls it. Returns the results in order."""
    if not setups or len({s.level for s in setups}) != 1:
        return None
    if available() is not None:
        return None
    first = setups[0]
    law = first.law.build(first.law_context)
    if unsupported(first, law) is not None:
        return None
    from uavform.sim import compiled_kernels  # noqa: PLC0415 (numba is optional and takes ~0.5 s to import)

    heap_for_temporaries()  # the kernel writes over its spare histories: nothing large is freed
    labels = object_labels(first.scenario)
    results: list = [None] * len(setups)
    # the last two calls' histories, written over where no result holds them any more
    # (Chunk.fly): the caller may hold the last call's runs until the next call's first
    # arrives (a batch forms the records of runs delivered together at once)
    spares: list[dict] = []
    for start in range(0, len(setups), KERNEL_RUNS):
        wall0 = time.perf_counter()
        part = setups[start:start + KERNEL_RUNS]
        chunk = Chunk(part, law, labels, _allocate)
        out = chunk.fly(compiled_kernels, spares)
        for r, setup in enumerate(part):
            flown, why = chunk.result(r, out, compiled_kernels)
            if flown is None:  # the numpy loop decides this run's outcome
                result = Simulation(setup, compiled=False).run()
            else:
                result = compiled_result(setup, flown, chunk.extra_names, FLOWN)
                result.wall_time_s = (time.perf_counter() - wall0) / len(part)  # the run's share, as the ensemble's
                why = FLOWN
            results[start + r] = result if on_result is None else on_result(start + r, result, why)
        spares = [h for h in spares if h is not out["hist"]][-1:] + [out["hist"]]
        del chunk, out  # (the histories live on only in the results the caller keeps)
    return results
