"""The compiled ensemble: the paper's law on the idealized plants, one numba loop per chunk.

An optional extra (``pip install 'uavform[compiled]'``, numba): where it is installed, an
ensemble chunk (:func:`uavform.sim.ensemble.simulate_ensemble`) whose runs it can fly is
flown by :func:`simulate_chunk` instead of the numpy ensemble, else by the numpy ensemble
as before; nothing else changes. The run record's ``flown`` says which (``FLOWN``, or
``"ensemble"``), and so does the batch summary (``ensemble.compiled``).
``$UAVFORM_COMPILED=0`` turns it off (the numpy ensemble flies every chunk).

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
again alone (:func:`uavform.sim.loop.simulate`). The metrics are computed from the
histories as for any run. Agreement with the numpy ensemble: to the last bits of the floats
(libm's arctan2, arcsin and log10 against numpy's SIMD ones, a few calls replaced by cheaper
equivalents: the kernel's docstring); tests/test_compiled.py checks 1e-6 m over 100 s, and
2e-11 m is the largest difference on 200 runs of paper_a's Monte Carlo
(``python benchmarks/compiled_throughput.py --runs 200 --agreement``).

Compiling the kernel takes 15-30 s once per machine (``benchmarks/compiled_throughput.py
--compile``): numba's cache (``cache=True``, in ``__pycache__`` beside the module, or numba's
own cache folder) keeps it for later processes, which load it in about a second.
"""

from __future__ import annotations

import importlib.util
import math
import os
import time

import numpy as np

from uavform.guidance.inverse_map import drag_coefficients
from uavform.guidance.wind import GustField
from uavform.laws.wang_xin_2013 import WangXin2013
from uavform.plants.base import Fault, kinematic_fault
from uavform.plants.double_integrator import DoubleIntegrator
from uavform.plants.point_mass import MAX_ABS_GAMMA_RAD, MIN_SPEED_MPS, PointMass
from uavform.setup import RunSetup
from uavform.sim.collisions import CollisionTracker
from uavform.sim.faults import FaultSchedule
from uavform.sim.loop import RunResult, _allocate, object_labels, simulate

ENV = "UAVFORM_COMPILED"  # "0": every ensemble chunk is flown by the numpy ensemble
FLOWN = "ensemble, compiled"  # the run record's ``flown`` of a run this module flew
LEVELS = {"double-integrator": DoubleIntegrator, "point-mass": PointMass}
# the readings the kernel is written for (scenario A's): any other falls back to numpy
READINGS = {"tangent_side": "literal", "objects_behind": "act", "avoidance_distance": "3d", "bank_branch": "atan",
            "drag_airspeed": "true", "thrust_drag_load": "raw", "saturation": "independent"}


def available() -> str | None:
    """Why the compiled kernel cannot be used in this process (one line), or None if it can."""
    if os.environ.get(ENV, "1") == "0":
        return f"${ENV} is 0"
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed (pip install 'uavform[compiled]')"
    return None


def unsupported(setup: RunSetup, law=None) -> str | None:
    """Why the runs of ``setup``'s shape cannot be flown by the compiled kernel (one line), or
    None if they can (module docstring). ``law``: the law instance, when built already."""
    why = available()
    if why is not None:
        return why
    sc = setup.scenario
    if setup.level not in LEVELS:
        return f"level {setup.level} (the compiled kernel flies {', '.join(LEVELS)})"
    if sc.communication.enabled or sc.sensing.enabled:
        return "modelled communication or sensing"
    if sc.mixed:
        return "a mixed formation"
    if sc.faults.on_collision != "stop":
        return f"faults.on_collision {sc.faults.on_collision}"
    for name, value in READINGS.items():
        if getattr(sc.readings, name) != value:
            return f"readings.{name} {getattr(sc.readings, name)} (the compiled kernel flies {value})"
    if FaultSchedule(sc, setup.level, setup.airframe).any:
        return "scripted fault events"
    if law is None:
        law = setup.law.build(setup.law_context)
    if type(law) is not WangXin2013:  # a subclass may change any term: only the law itself
        return f"law {sc.law.name} (the compiled kernel flies wang_xin_2013)"
    return None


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

    results: list = [None] * len(setups)
    for start in range(0, len(setups), KERNEL_RUNS):
        wall0 = time.perf_counter()
        part = setups[start:start + KERNEL_RUNS]
        chunk = _Chunk(part, law)
        out = chunk.fly(compiled_kernels)
        for r in range(len(part)):
            result, flown = chunk.result(r, out, compiled_kernels)
            if flown == FLOWN:
                result.wall_time_s = (time.perf_counter() - wall0) / len(part)  # the run's share, as the ensemble's
            results[start + r] = result if on_result is None else on_result(start + r, result, flown)
        del chunk, out  # (the histories live on only in the results the caller keeps)
    return results


# runs per kernel call: a call's histories are held until its runs are delivered (~2 MB per
# 100 s run), so a batch worker holds 32 MB of them beside numba's ~120 MB rather than a whole
# chunk's 130 MB; the kernel's cost per call is a few microseconds
KERNEL_RUNS = 16


class _Chunk:
    """The shared and per-run arrays of a chunk, the kernel's call, and each run's result."""

    def __init__(self, setups: list[RunSetup], law: WangXin2013):
        self.setups = setups
        first = setups[0]
        sc = first.scenario
        self.level = first.level
        self.point_mass = self.level == "point-mass"
        self.extra_names = LEVELS[self.level].extra_names
        self.R, self.n = len(setups), sc.n_uav
        self.dt, self.n_ticks = first.dt, first.n_ticks
        self.objects = objects = first.geometry
        self.labels = object_labels(sc)
        self.m = len(self.labels)
        self.uav_ids = [u.id for u in sc.uavs]
        self.on_collision = sc.faults.on_collision
        self.law = law
        params = first.airframe.constants
        c0, c1 = drag_coefficients(params)
        limits = first.limits
        self.shared = dict(
            offsets=law.offsets, laplacian=law.laplacian, access=law.reference_mask, ref_start=law.ref_start,
            ref_velocity=law.ref_velocity, obstacles=objects.obstacle_centers.reshape(-1, 3),
            k_p=law.k_p, k_v=law.k_v, k_g=law.k_g, position_gain=law._position_gain, velocity_gain=law._velocity_gain,
            acts=law.acts, detection=law.detection_radius, collision=law.collision_radius, safe=law.safe_radius,
            sensor=objects.sensor_radius, not_self=objects.not_self,
            g=params.g_mps2, mass=params.mass_kg, c0=c0, c1=c1,
            limits=np.array([limits.n_g_min, limits.n_g_max, limits.bank_max_rad, limits.thrust_min_n,
                             limits.thrust_max_n]))
        # the wind: each run's turbulence drawn up front over every hold interval a run can
        # reach (the GustField's own draws, in its order), sigma times the unit draws
        gust = sc.gust
        winds = [GustField(gust, self.n, s.seed) for s in setups]
        w0 = winds[0]
        self.gust = dict(gust_on=bool(gust.enabled), shear_gain=w0._shear_gain, shear_base=w0._shear_base,
                         hold=float(w0.hold), direction=np.asarray(w0.direction, dtype=float))
        if gust.enabled:
            last = w0._interval(sc.timing.duration_s + 2 * self.dt) + 1
            draws = []
            for w in winds:
                w._sample(last - 1)  # draws every block up to the last interval
                draws.append(w.sigma * np.concatenate(w._blocks)[:last])
            self.turbulence = np.ascontiguousarray(np.stack(draws))
        else:
            self.turbulence = np.zeros((self.R, 1, self.n))
        specs = [s.plant_spec for s in setups]
        self.p0 = np.stack([sp.initial_positions() for sp in specs]).astype(float)
        if self.point_mass:
            spec = specs[0]
            self.n_steps = max(1, math.ceil(self.dt / spec.integration_step_s - 1e-9))
            speed = np.array([[u.speed_mps for u in sp.uavs] for sp in specs], dtype=float)
            gamma = np.radians([[u.gamma_deg for u in sp.uavs] for sp in specs])
            chi = np.radians([[u.chi_deg for u in sp.uavs] for sp in specs])
            self.y0 = np.ascontiguousarray(np.stack([self.p0[..., 0], self.p0[..., 1], self.p0[..., 2],
                                                     speed, gamma, chi], axis=1))  # (R,6,n)
            self.v0 = np.zeros((self.R, self.n, 3))
        else:
            self.n_steps = 1
            self.y0 = np.zeros((self.R, 6, self.n))
            self.v0 = np.stack([sp.initial_velocities() for sp in specs]).astype(float)
        self.h_step = self.dt / self.n_steps

    def fly(self, kernels) -> dict:
        """Call the kernel; returns its outputs: the histories (R,T,...) and each run's fate."""
        R, T, n, m = self.R, self.n_ticks, self.n, self.m
        one = _allocate(0, n, m, self.extra_names)
        hist = {key: np.empty((R, T, *value.shape[1:]), dtype=value.dtype) for key, value in one.items()}
        extras = [hist[name] if name in hist else np.empty((0, 0, 0)) for name in ("airspeed_mps", "wind_along_mps")]
        logged = np.zeros(R, dtype=np.int64)
        fate = np.zeros(R, dtype=np.int64)
        fault_time = np.full(R, np.nan)
        fault_y = np.full((R, 6, n), np.nan)
        s, w = self.shared, self.gust
        with np.errstate(all="ignore"):
            kernels.fly(self.point_mass, self.dt, T, self.n_steps, self.h_step, MIN_SPEED_MPS, MAX_ABS_GAMMA_RAD,
                        s["offsets"], s["laplacian"], s["access"], s["ref_start"], s["ref_velocity"], s["obstacles"],
                        s["k_p"], s["k_v"], s["k_g"], s["position_gain"], s["velocity_gain"], s["acts"],
                        s["detection"], s["collision"], s["safe"], s["sensor"], s["not_self"],
                        s["g"], s["mass"], s["c0"], s["c1"], s["limits"],
                        w["gust_on"], w["shear_gain"], w["shear_base"], w["hold"], w["direction"], self.turbulence,
                        self.p0, self.v0, self.y0,
                        hist["t"], hist["p"], hist["v"], hist["V"], hist["gamma"], hist["chi"], hist["accel_cmd"],
                        hist["accel_avoid"], hist["n_g_raw"], hist["phi_raw"], hist["thrust_raw"], hist["n_g"],
                        hist["phi"], hist["thrust"], hist["saturated"], hist["wind_along"], hist["distance"],
                        hist["in_detection"], *extras, logged, fate, fault_time, fault_y)
        return {"hist": hist, "logged": logged, "fate": fate, "fault_time": fault_time, "fault_y": fault_y}

    def result(self, r: int, out: dict, kernels) -> tuple[RunResult, str]:
        """Run ``r``'s RunResult and how it was flown: its collisions tracked, its fault named."""
        setup = self.setups[r]
        fate, logged = int(out["fate"][r]), int(out["logged"][r])
        fault = None
        if fate == kernels.PLANT_FAULT:
            fault = self._plant_fault(out, r, logged)
        tracker = CollisionTracker(self.objects, self.uav_ids, self.labels, self.on_collision)
        hist = out["hist"]
        ticks = logged  # the tick k was advanced to k + 1 for every k < ticks - 1
        if ticks >= 2:
            # the numpy ensemble's prefilter: the pairs that can close to the collision radius
            # within a tick, from the tick's distances and the fastest UAV at both ends
            top = hist["V"][r, :ticks].max(axis=1)
            near = ((hist["distance"][r, : ticks - 1] <= self.objects.collision_radius
                     + ((top[:-1] + top[1:]) * self.dt)[:, None, None]) & self.objects.not_self)
            p = hist["p"][r]
            for k in np.flatnonzero(near.reshape(ticks - 1, -1).any(axis=1)):
                k = int(k)
                collision = tracker.update(p[k], p[k + 1], near[k], k * self.dt, self.dt)
                if collision is None:
                    continue
                if fault is not None and k == logged - 2:  # the plant stopped within this tick
                    if collision.time_s < fault.time_s:  # the tick after is flown at the tick's time
                        return self._alone(r, "run by run: a collision and a plant fault in one tick")
                    break
                fault, logged, fate = collision, k + 2, kernels.FLEW
                break
        if fate == kernels.NOT_FINITE:
            return self._alone(r, "run by run: its law's output was not finite")
        history = {key: np.ascontiguousarray(value[r, :logged]) for key, value in hist.items()}
        result = RunResult(setup.scenario, setup.level, setup.seed, history, extra_names=self.extra_names, info={},
                           collisions=tracker.episodes, end_time_s=float(history["t"][-1]), setup=setup)
        if fault is not None:
            result.status, result.status_reason, result.fault_uav = fault.status, fault.reason, fault.uav
            result.end_time_s = float(fault.time_s)
        return result, FLOWN

    def _alone(self, r: int, why: str) -> tuple[RunResult, str]:
        setup = self.setups[r]
        return simulate(setup.scenario, setup.level, setup.seed, setup=setup), why

    def _plant_fault(self, out: dict, r: int, logged: int) -> Fault:
        """The fault where run ``r``'s plant left its envelope, named as the plant names it."""
        t = float(out["fault_time"][r])
        hist = out["hist"]
        p, v = hist["p"][r, logged - 1], hist["v"][r, logged - 1]
        fault = kinematic_fault(p, v, t, self.uav_ids)
        if fault is not None or not self.point_mass:
            return fault
        y = out["fault_y"][r]
        i = int(np.flatnonzero((y[3] < MIN_SPEED_MPS) | (np.abs(y[4]) >= MAX_ABS_GAMMA_RAD))[0])
        return Fault("speed_collapse", f"UAV {self.uav_ids[i]} at V = {y[3, i]:.2f} m/s, "
                     f"gamma = {math.degrees(y[4, i]):.1f} deg: the point-mass equations are singular", t, i)
