"""What the compiled kernel (:mod:`uavform.sim.compiled_kernels`, the optional ``compiled``
extra: numba) can fly, and its flight of a chunk of runs: the part of :mod:`uavform.sim.compiled`
that the simulation loop uses too, without the loop's own names (so that the loop can fly a
single run through it, :class:`uavform.sim.loop.Simulation`).

:func:`available` says whether the kernel can be used in this process (numba installed,
``$UAVFORM_COMPILED`` not 0); :func:`unsupported` whether it can fly the runs of a setup's
shape (:mod:`uavform.sim.compiled`'s docstring lists what it flies); :func:`guidance_unsupported`
whether its guidance tick can stand in for the numpy guidance of a setup's run at any level
(:mod:`uavform.sim.compiled_guidance`). A :class:`Chunk` flies up to :data:`KERNEL_RUNS` runs of
one shape in one kernel call and hands back each run's :class:`Flown` (its history, collisions
and fault), or says why the run must be flown by the numpy loop instead.
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from dataclasses import dataclass, field

import numpy as np

from uavform.guidance.inverse_map import drag_coefficients
from uavform.guidance.wind import GustField
from uavform.laws.wang_xin_2013 import WangXin2013
from uavform.plants.base import Fault, kinematic_fault
from uavform.plants.double_integrator import DoubleIntegrator
from uavform.plants.point_mass import MAX_ABS_GAMMA_RAD, MIN_SPEED_MPS, PointMass
from uavform.setup import RunSetup
from uavform.sim.collisions import Collision, CollisionTracker
from uavform.sim.faults import FaultSchedule

ENV = "UAVFORM_COMPILED"  # "0": the numpy ensemble and loop fly every run, the numpy guidance every tick
FLOWN = "ensemble, compiled"  # the run record's ``flown`` of an ensemble run the kernel flew
FLOWN_ALONE = "alone, compiled"  # RunResult.flown of a single run the loop flew with the kernel
FLOWN_GUIDANCE = "alone, compiled guidance"  # RunResult.flown of a run flown with the kernel's guidance tick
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
    None if they can (:mod:`uavform.sim.compiled`'s docstring). ``law``: the law instance, when
    built already."""
    why = available()
    if why is not None:
        return why
    if setup.level not in LEVELS:
        return f"level {setup.level} (the compiled kernel flies {', '.join(LEVELS)})"
    if setup.scenario.faults.on_collision != "stop":
        return f"faults.on_collision {setup.scenario.faults.on_collision}"
    return guidance_unsupported(setup, law)


def guidance_unsupported(setup: RunSetup, law=None) -> str | None:
    """Why the compiled guidance tick (the kernel's sight, wind, law, inverse map and
    saturation) cannot stand in for the numpy guidance of ``setup``'s runs at its level (one
    line), or None if it can: the paper's law with scenario A's readings, exact information,
    one airframe, no scripted faults. ``law``: the law instance, when built already."""
    why = available()
    if why is not None:
        return why
    sc = setup.scenario
    if sc.communication.enabled or sc.sensing.enabled:
        return "modelled communication or sensing"
    if sc.mixed:
        return "a mixed formation"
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


def law_constants(law: WangXin2013) -> dict:
    """The law's arrays and gains as the kernel takes them (:func:`compiled_kernels.guidance`)."""
    return dict(offsets=law.offsets, laplacian=law.laplacian, access=law.reference_mask, ref_start=law.ref_start,
                ref_velocity=law.ref_velocity, k_p=law.k_p, k_v=law.k_v, k_g=law.k_g,
                position_gain=law._position_gain, velocity_gain=law._velocity_gain, acts=law.acts,
                detection=law.detection_radius, collision=law.collision_radius, safe=law.safe_radius)


def plant_constants(setup: RunSetup) -> dict:
    """The inverse map's constants and the limits (n_min, n_max, bank_max, T_min, T_max)."""
    params = setup.airframe.constants
    c0, c1 = drag_coefficients(params)
    limits = setup.limits
    return dict(g=params.g_mps2, mass=params.mass_kg, c0=c0, c1=c1,
                limits=np.array([limits.n_g_min, limits.n_g_max, limits.bank_max_rad, limits.thrust_min_n,
                                 limits.thrust_max_n]))


def gust_constants(wind: GustField) -> dict:
    """The gust's constants as the kernel takes them."""
    return dict(gust_on=bool(wind.enabled), shear_gain=wind._shear_gain, shear_base=wind._shear_base,
                hold=float(wind.hold), direction=np.asarray(wind.direction, dtype=float))


def turbulence(wind: GustField, duration_s: float, dt: float) -> np.ndarray:
    """The run's turbulence (K,n), sigma times the GustField's unit draws (its own, in its
    order) over every hold interval the run can reach; (1,n) zeros in still air."""
    if not wind.enabled:
        return np.zeros((1, wind.n))
    last = wind._interval(duration_s + 2 * dt) + 1
    wind._sample(last - 1)  # draws every block up to the last interval
    return wind.sigma * np.concatenate(wind._blocks)[:last]


@dataclass
class Flown:
    """One run as the kernel flew it: its history (the loop's arrays), collisions and fault."""

    history: dict
    collisions: list[Collision] = field(default_factory=list)
    end_time_s: float = 0.0
    fault: Fault | Collision | None = None


def _unreferenced(hist: dict) -> bool:
    """Whether nothing but ``hist`` refers to its arrays: no run's history (a view of them) is
    alive. Reusing them saves a new allocation's page faults (~30 MB per kernel call: about
    1 ms of system time per run, as much as a sixth of a batch's CPU per run)."""
    return all(sys.getrefcount(hist[key]) == 2 for key in hist)  # the dict's reference and the argument


# runs per kernel call: a call's histories are held until its runs are delivered (~2 MB per
# 100 s run), so a batch worker holds 32 MB of them per call, and up to two calls' (one
# delivered, one kept to be written over: simulate_chunk), beside numba's ~120 MB rather than a
# whole chunk's 130 MB; the kernel's cost per call is a few microseconds
KERNEL_RUNS = 16


class Chunk:
    """The shared and per-run arrays of up to :data:`KERNEL_RUNS` runs of one shape, the
    kernel's call, and each run's :class:`Flown`. ``labels``: the object columns' names
    (:func:`uavform.sim.loop.object_labels`); ``allocate(n_ticks, n, m, extra_names)``: the
    loop's history arrays (:func:`uavform.sim.loop._allocate`), whose keys, shapes and dtypes
    the kernel's histories take."""

    def __init__(self, setups: list[RunSetup], law: WangXin2013, labels: list[str], allocate):
        self.setups = setups
        first = setups[0]
        sc = first.scenario
        self.level = first.level
        self.point_mass = self.level == "point-mass"
        self.extra_names = LEVELS[self.level].extra_names
        self.R, self.n = len(setups), sc.n_uav
        self.dt, self.n_ticks = first.dt, first.n_ticks
        self.objects = objects = first.geometry
        self._radius_max = float(np.max(objects.collision_radius))
        self.labels = labels
        self.m = len(self.labels)
        self._template = allocate(0, self.n, self.m, self.extra_names)
        self.uav_ids = [u.id for u in sc.uavs]
        self.on_collision = sc.faults.on_collision
        self.law = law
        self.shared = dict(**law_constants(law), obstacles=objects.obstacle_centers.reshape(-1, 3),
                           sensor=objects.sensor_radius, not_self=objects.not_self, **plant_constants(first))
        # the wind: each run's turbulence drawn up front over every hold interval a run can reach
        winds = [GustField(sc.gust, self.n, s.seed) for s in setups]
        self.gust = gust_constants(winds[0])
        self.turbulence = np.ascontiguousarray(np.stack([turbulence(w, sc.timing.duration_s, self.dt)
                                                         for w in winds]))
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

    def fly(self, kernels, spares: list[dict] = ()) -> dict:
        """Call the kernel; returns its outputs: the histories (R,T,...) and each run's fate.
        ``spares``: earlier calls' histories (their outputs' ``hist``); the first with this
        call's shapes that no run's history refers to any more (:func:`_unreferenced`) is
        written over instead of allocating new ones."""
        R, T, n = self.R, self.n_ticks, self.n
        one = self._template
        shapes = {key: ((R, T, *value.shape[1:]), value.dtype) for key, value in one.items()}
        hist = next((spare for spare in spares if spare.keys() == shapes.keys() and all(
            (spare[key].shape, spare[key].dtype) == shape for key, shape in shapes.items()) and _unreferenced(spare)),
            None)
        if hist is None:
            hist = {key: np.empty(shape, dtype=dtype) for key, (shape, dtype) in shapes.items()}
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

    def result(self, r: int, out: dict, kernels) -> tuple[Flown | None, str]:
        """Run ``r`` as flown, its collisions tracked and its fault named; or None and why the
        numpy loop must fly it instead."""
        fate, logged = int(out["fate"][r]), int(out["logged"][r])
        fault = None
        if fate == kernels.PLANT_FAULT:
            fault = self._plant_fault(out, r, logged)
        tracker = CollisionTracker(self.objects, self.uav_ids, self.labels, self.on_collision)
        hist = out["hist"]
        ticks = logged  # the tick k was advanced to k + 1 for every k < ticks - 1
        if ticks >= 2 and not self._clear(hist["distance"][r, : ticks - 1], hist["V"][r, :ticks]):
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
                        return None, "run by run: a collision and a plant fault in one tick"
                    break
                fault, logged, fate = collision, k + 2, kernels.FLEW
                break
        if fate == kernels.NOT_FINITE:
            return None, "run by run: its law's output was not finite"
        history = {key: np.ascontiguousarray(value[r, :logged]) for key, value in hist.items()}
        end = float(fault.time_s) if fault is not None else float(history["t"][-1])
        return Flown(history, tracker.episodes, end, fault), ""

    def _clear(self, distance: np.ndarray, speed: np.ndarray) -> bool:
        """Whether no tick of a run passes :meth:`result`'s prefilter, from its distances
        (K-1,n,m) and speeds (K,n): no pair closer than the largest collision radius plus a
        tick at twice the run's top speed, which bounds every tick's reach in floats too (each
        rounding is monotonic); a NaN speed decides nothing. Two passes over the distances
        instead of the prefilter's five (~0.2 ms per run)."""
        top = speed.max()
        if not top <= np.inf:  # NaN
            return False
        reach = self._radius_max + (top + top) * self.dt
        flat = distance.reshape(len(distance), -1)
        within = np.count_nonzero(flat <= reach) - np.count_nonzero(flat[:, ::distance.shape[2] + 1] <= reach)
        return within == 0  # (the columns i (m + 1), i < n: each UAV's distance to itself)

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
