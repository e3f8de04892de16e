"""Ensembles: many runs of one scenario shape flown as one, every run's state in one array.

The runs of an ensemble share a level (``double-integrator`` or ``point-mass``), a scenario
up to its initial state and seed (the same UAVs, graph, offsets, obstacles, law, timing,
readings and limits: what a dispersion Monte Carlo varies is the initial state and the gust
seed), and they are stepped together: the sight of the objects, the wind, the law, the
inverse map, the saturation and the plant are computed for every run at once, with a
leading run axis. Each run keeps its own history, collisions and faults: a run that ends
(a plant fault, a collision under ``on_collision: stop``) leaves the ensemble and the
others fly on. The result of each run is a :class:`~uavform.sim.loop.RunResult`, as
:func:`uavform.sim.loop.simulate` returns it; ``wall_time_s`` is the run's share of the
ensemble's wall time.

    from uavform.sim.ensemble import simulate_ensemble
    results = simulate_ensemble(setups)           # [RunResult], in the order given

:class:`EnsembleSimulation` is the same as a stepper, mirroring
:class:`uavform.sim.loop.Simulation`: ``reset()``, then ``step()`` until ``done``, reading
``t``, ``k`` and ``live`` in between; ``results`` once done.

What an ensemble flies (:func:`unsupported`, which says why a run is flown alone
otherwise): the idealized levels, exact information (no modelled communication or sensing),
no scripted fault events, and a law with an ensemble form: a method ``ensemble(inp)`` taking
an :class:`EnsembleLawInput` (the law input with a leading run axis) and returning a
:class:`~uavform.laws.base.LawOutput` whose arrays have that axis (the built-in
``wang_xin_2013``, ``consensus_apf`` and ``limit_aware`` have one). A run whose law raises or returns a
non-finite acceleration is flown again alone, so that its outcome (``law_error`` and its
line) is the single-run path's.

Agreement: the ensemble performs the single-run path's operations on arrays with one more
axis (the sums of the law over objects and the plant's stages are the same formulas), so a
run's history equals the run flown alone to rounding (tests/test_ensemble.py checks 1e-6 m
over 100 s; on paper_a's Monte Carlo they agree to the bit); a discrete decision taken at a
knife edge (a pair entering the detection range at exactly the range) may flip, and
:func:`compare_alone` lists such runs with their departure.

History: the arrays the metrics read (:data:`METRIC_KEYS`) are kept at every tick, V, gamma
and chi recomputed from the velocities as a run ends, the distances too (at the double
integrator spread from the 3-D lengths of the pairs' lines of sight logged at every tick,
:data:`PAIR_LENGTHS`: each line measured once); the rest of the history at every tick
(``history=1``, the default: the run's whole history, as flown alone), every K-th tick
(``history=K``, :class:`EnsembleRunResult`'s ``sparse``; a study's ``keep_history: {every:
K}``) or not at all (``history=None``: a batch that keeps no histories). An ensemble holds at
most :data:`CHUNK_BYTES` of history (:func:`chunk_size`), which sets how many runs it flies.

Per tick, :meth:`EnsembleSimulation.step` is: the sight (:meth:`~EnsembleSimulation._sight`),
the wind, the law's ensemble form, the inverse map and saturation (at the point mass; the
double integrator flies the acceleration, and the commands it logs are formed over a run's
ticks as the run ends, the same floats), the log, then the plant
(``_advance_point_mass`` / ``_advance_double_integrator``: state arrays in, (p, v, faults)
out) and the collision screen. A compiled kernel (an optional extra) plugs in at the plant
methods (the point mass's state ``_y`` (6,R,n) and its RK4 stages) or, for a whole tick, in
place of ``step`` between the law input and the log, keeping the log's arrays and the runs'
ends as they are.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass

import numpy as np

from uavform.guidance.inverse_map import InverseMap, Saturation, drag_coefficients, flight_angles
from uavform.plants.base import Fault, kinematic_fault
from uavform.plants.point_mass import MAX_ABS_GAMMA_RAD, MIN_SPEED_MPS
from uavform.setup import RunSetup
from uavform.sim import compiled
from uavform.sim.collisions import CollisionTracker
from uavform.sim.faults import FaultSchedule
from uavform.sim.heap import heap_for_temporaries
from uavform.sim.loop import RunResult, _allocate, object_labels, simulate
from uavform.guidance.wind import GustField

ENSEMBLE_LEVELS = ("double-integrator", "point-mass")
# the history an ensemble logs at every tick: what the metrics read (sim/metrics.py, the swarm
# metrics, the escape bound's first sight) beside DERIVED; the rest of a run's history is
# logged only as asked (``history``: every tick, every K-th, or not at all)
EVERY_TICK = ("t", "p", "v", "accel_cmd", "saturated", "thrust", "wind_along", "airspeed_mps")
# recomputed from a run's p and v as it ends (the same floats as at the tick): never stored
DERIVED = ("V", "gamma", "chi", "distance", "in_detection")
METRIC_KEYS = EVERY_TICK + DERIVED
# logged at every tick beside EVERY_TICK and never handed over: the 3-D length of each pair's
# line of sight (i, k > i) as the tick measured it, spread into the DERIVED distances as the run
# ends (the lines of sight are not measured twice), at the levels of LOGS_PAIR_LENGTHS. Not at
# the point mass: its 80 bytes per run and tick shrink paper_a's chunk from 166 runs to 138, and
# the point mass's fixed cost per tick (its RK4 stages) then outweighs the lengths measured again
PAIR_LENGTHS = "_pair_d3"
LOGS_PAIR_LENGTHS = {"double-integrator": True, "point-mass": False}
# the inverse map's and saturation's logs (the every-tick ones first): at the double integrator,
# formed as a run ends (EnsembleSimulation._commands), since its plant flies the acceleration
COMMAND_KEYS = ("thrust", "saturated", "n_g_raw", "phi_raw", "thrust_raw", "n_g", "phi")
EXTRA_NAMES = {"double-integrator": (), "point-mass": ("airspeed_mps", "wind_along_mps")}
# the scenario fields the runs of one ensemble may differ in (everything else is shared)
VARYING_UAV_FIELDS = ("position_m", "speed_mps", "gamma_deg", "chi_deg")


@dataclass
class EnsembleLawInput:
    """The law input of R runs at once (exact information): arrays with a leading run axis.
    ``t`` (R,) per run; ``p``, ``v`` (R,n,3); ``airspeed`` (R,n); ``visible``, ``d_xy``,
    ``d3`` (R,n,m): which objects each UAV sees and the horizontal and 3-D lengths of the lines
    of sight; ``object_p`` (R,m,3) the object centres (the UAVs, then the obstacles);
    ``reference_p``, ``reference_v`` (R,n,3): the reference as each UAV knows it (NaN rows
    without access). The rest are the scenario's, shared by every run."""

    t: np.ndarray
    dt: float
    p: np.ndarray
    v: np.ndarray
    airspeed: np.ndarray
    visible: np.ndarray
    d_xy: np.ndarray
    d3: np.ndarray
    object_p: np.ndarray
    object_v: np.ndarray
    reference_p: np.ndarray
    reference_v: np.ndarray
    offsets: np.ndarray
    laplacian: np.ndarray
    reference_access: np.ndarray
    object_radius: np.ndarray
    radii: object
    limits: object
    airframe: object
    # (R,) the runs' indices into the ensemble's setups: a law that keeps state per run keeps it by these
    runs: np.ndarray | None = None

    @property
    def neighbour_p(self) -> np.ndarray:
        """(R,n,n,3): row i what UAV i knows of each UAV (exact links: every UAV's own state)."""
        return np.broadcast_to(self.p[:, None], (len(self.p), self.p.shape[1], *self.p.shape[1:]))

    @property
    def neighbour_v(self) -> np.ndarray:
        return np.broadcast_to(self.v[:, None], (len(self.v), self.v.shape[1], *self.v.shape[1:]))


def has_ensemble_form(law) -> bool:
    """Whether a law instance can fly an ensemble (it has an ``ensemble`` method)."""
    return callable(getattr(law, "ensemble", None))


def unsupported(setup: RunSetup, law=None) -> str | None:
    """Why the run of ``setup`` cannot fly in an ensemble (one line), or None if it can.
    ``law``: the law instance, when built already."""
    sc = setup.scenario
    if setup.level not in ENSEMBLE_LEVELS:
        return f"level {setup.level} (ensembles fly {', '.join(ENSEMBLE_LEVELS)})"
    if sc.communication.enabled:
        return "modelled communication"
    if sc.sensing.enabled:
        return "modelled sensing"
    if FaultSchedule(sc, setup.level, setup.airframe).any:
        return "scripted fault events"
    if sc.mixed:  # the ensemble's inverse map, saturation and plant take one airframe's constants
        return "a mixed formation (each UAV its own airframe or limits)"
    if law is None:
        law = setup.law.build(setup.law_context)
    if not has_ensemble_form(law):
        return f"law {sc.law.name} has no ensemble form"
    return None


def shape_key(scenario: dict, level: str) -> str:
    """The key of the runs that can share an ensemble: the level and the scenario (a plain
    dict) without its seed and its UAVs' initial states (position, speed, gamma, chi)."""
    data = {k: v for k, v in scenario.items() if k != "seed"}
    data["uavs"] = [{k: v for k, v in u.items() if k not in VARYING_UAV_FIELDS} for u in scenario.get("uavs", [])]
    return json.dumps({"level": level, "scenario": data}, sort_keys=True, default=str)


@dataclass
class EnsembleRunResult(RunResult):
    """A run of an ensemble flown with ``history`` other than 1: ``history`` holds the arrays
    the metrics read (:data:`METRIC_KEYS`) at every tick, ``sparse`` the rest of the history
    at the ticks 0, K, 2K, ... (``history`` K), or None (``history`` None)."""

    sparse: dict | None = None
    every: int | None = None


class HistoryBuffers:
    """The history arrays of the last ensemble that ended, kept for the next one of the same
    shape: a batch worker flies chunk after chunk of one shape, and a fresh history (~130 MB,
    above glibc's largest mmap threshold) is mapped anew each time, every page zeroed by the
    kernel as the ticks first touch it (0.2-0.5 ms of system time per run at paper_a). An
    ensemble given one (:class:`EnsembleSimulation`'s ``buffers``) takes its arrays at
    :meth:`~EnsembleSimulation.reset` and gives them back as it ends; its runs' results are
    copies, so nothing else holds them. Arrays of another shape are let go before new ones are
    made, so that a worker never holds two histories."""

    def __init__(self):
        self._layout: tuple | None = None
        self._arrays: tuple | None = None
        # a process whose histories are kept frees no large block: glibc's thresholds are raised
        # once, or each run's record temporaries would be mapped afresh instead (uavform.sim.heap)
        heap_for_temporaries()

    def take(self, layout: tuple, allocate):
        """The arrays of ``layout`` (a hashable description of them): the kept ones when they
        match it, else ``allocate()``'s, once the kept ones are let go. Taken arrays are no
        longer kept until :meth:`give` returns them."""
        arrays, kept = self._arrays, self._layout
        self._layout = self._arrays = None
        if arrays is not None and kept == layout:
            return arrays
        del arrays  # (the old shape's memory goes before the new one is made)
        return allocate()

    def give(self, layout: tuple, arrays) -> None:
        """Keep ``arrays`` (which no one else may use from now on) for the next :meth:`take`."""
        self._layout, self._arrays = layout, arrays


class EnsembleSimulation:
    """R runs of one shape as a stepper (module docstring). ``setups``: the runs' resolved
    setups (one level, one shape); the first one's scenario gives the shared parts."""

    def __init__(self, setups: list[RunSetup], on_result=None, history: int | None = 1,
                 buffers: HistoryBuffers | None = None):
        """``on_result(i, result, flown)``, if given, is called as run ``i`` ends (``flown``:
        ``"ensemble"``, or why the run was flown alone) (its history can be
        reduced to metrics at once: the ensemble then holds the copies of at most one group of
        :data:`FINISH_GROUP` runs that end at the same tick) and its
        return value is kept in ``results`` in place of the RunResult. ``history``: 1 (the
        default) each run's whole history at every tick, as the run flown alone logs it; K > 1
        the arrays the metrics read at every tick and the others every K-th tick; None only
        the arrays the metrics read (:class:`EnsembleRunResult`): a batch that keeps no
        histories holds about 60% of the memory per run of whole histories. ``buffers``: where
        the history arrays come from and go back to as the flight ends (:class:`HistoryBuffers`);
        None: made afresh."""
        if history is not None and (not isinstance(history, int) or history < 1):
            raise ValueError(f"history must be None or a whole number >= 1, got {history!r}")
        self._every = history
        self._on_result = on_result
        self._history_buffers = buffers
        self._layout = None  # the arrays' description, while they are the buffers'
        if not setups:
            raise ValueError("an ensemble needs at least one run")
        self.setups = list(setups)
        levels = {s.level for s in setups}
        if len(levels) != 1:
            raise ValueError(f"an ensemble flies one level, got {sorted(levels)}")
        self.level = setups[0].level
        self.results: list[RunResult | None] = [None] * len(setups)
        self.k = -1
        self.done = False

    # --- what a driver reads between steps ------------------------------------------------
    @property
    def t(self) -> float:
        """Time of the last tick logged, s (NaN before the first)."""
        return self.k * self._dt if self.k >= 0 else float("nan")

    @property
    def live(self) -> np.ndarray:
        """Indices (into ``setups``) of the runs still flying."""
        return self._live.copy()

    # --- the ensemble -----------------------------------------------------------------------
    def reset(self) -> "EnsembleSimulation":
        """Build every run afresh; a run the ensemble cannot fly raises ValueError (check
        :func:`unsupported` first: :func:`simulate_ensemble` does, and flies such runs alone)."""
        setups = self.setups
        first = setups[0]
        sc = first.scenario
        self._wall0 = time.perf_counter()
        self.k, self.done = -1, False
        self.results = [None] * len(setups)
        self.law = first.law.build(first.law_context)
        why = unsupported(first, self.law)
        if why is not None:
            raise ValueError(f"not an ensemble run: {why}")
        R, n = len(setups), sc.n_uav
        self.R, self.n = R, n
        self._dt, self._n_ticks = first.dt, first.n_ticks
        self._objects = objects = first.geometry
        self.labels = labels = object_labels(sc)
        m = len(labels)
        self._m = m
        self._uav_ids = [u.id for u in sc.uavs]
        self._not_self = objects.not_self
        self._horizontal = objects.horizontal
        self._collision_radius = objects.collision_radius
        self._sensor_radius = objects.sensor_radius
        self._obstacles = objects.obstacle_centers
        self._trackers = [CollisionTracker(objects, self._uav_ids, labels, sc.faults.on_collision) for _ in setups]
        # the shared parts of the law input
        self._offsets = sc.offsets()
        self._laplacian = sc.laplacian()
        self._access = sc.reference_mask()
        self._ref_start = np.array(sc.reference.start_m, dtype=float)
        self._ref_velocity = np.array(sc.reference.velocity_mps, dtype=float)
        self._ref_v = None  # the reference velocity as the UAVs know it, broadcast over the live runs
        self._limits = first.limits
        self._params = first.airframe.constants
        rd = sc.readings
        self._inverse_map = InverseMap(self._params, rd.bank_branch, rd.drag_airspeed, rd.thrust_drag_load,
                                       (self._limits.n_g_min, self._limits.n_g_max))
        self._saturate = Saturation(self._limits, rd.saturation)
        # the wind: each run's gust turbulence drawn up front over the whole duration (the
        # same draws, in the same order, as the run's GustField makes them on demand)
        gust = sc.gust
        self._gust_on = gust.enabled
        winds = [GustField(gust, n, s.seed) for s in setups]
        w0 = winds[0]
        self._shear_gain, self._shear_base, self._hold, self._direction = (
            w0._shear_gain, w0._shear_base, w0.hold, w0.direction)
        if self._gust_on:
            last = w0._interval(sc.timing.duration_s + 2 * self._dt) + 1  # every interval a run can reach
            for w in winds:
                w._sample(last - 1)  # its blocks drawn up to the last interval: sample k is row k of them
            self._turbulence = np.stack([w.sigma * np.concatenate(w._blocks)[:last] for w in winds])
        # the initial states
        specs = [s.plant_spec for s in setups]
        p = np.stack([sp.initial_positions() for sp in specs])
        if self.level == "point-mass":
            self._c0, self._c1 = drag_coefficients(self._params)
            self._step = specs[0].integration_step_s
            speed = np.array([[u.speed_mps for u in sp.uavs] for sp in specs], dtype=float)
            gamma = np.radians([[u.gamma_deg for u in sp.uavs] for sp in specs])
            chi = np.radians([[u.chi_deg for u in sp.uavs] for sp in specs])
            self._y = np.stack([p[..., 0], p[..., 1], p[..., 2], speed, gamma, chi])  # (6,R,n)
            self._trig = None  # (4,R,n) _trig of the state, once computed; _unit its unit velocities
            self._unit = unit = _unit(gamma, chi)
            # the shear at the state's altitudes: the guidance's wind, the plant's and the next end's share it
            self._shear = self._shear_of(p[..., 2])
            self._wind_state = self._wind_along(0.0, p[..., 2], unit, np.arange(R), self._shear)
            self._wind_k = self._interval(0.0)  # the hold interval _wind_state was sampled in
            self._rk4 = None  # the RK4 stages' buffers, for the live runs' shape
            v = speed[..., None] * unit
        else:
            v = np.stack([sp.initial_velocities() for sp in specs])
        self._p, self._v = p, v
        self._angles = flight_angles(v)
        self._top_speed = self._angles[0].max(axis=1)
        self._live = np.arange(R)
        self._fault: list[Fault | None] = [None] * R
        self._any_fault = False  # until a run faults, no tick looks at the runs one by one
        self._extra_names = EXTRA_NAMES[self.level]
        # the double integrator flies the acceleration: the inverse map and saturation only make
        # the logged commands, formed over a run's ticks as it ends (:meth:`_commands`), unless a
        # subclass's plant in its slot flies the commands (the lockstep JSBSim plants)
        self._deferred = (self.level == "double-integrator"
                          and type(self)._advance_double_integrator is EnsembleSimulation._advance_double_integrator)
        # (under the horizontal reading in_detection reads d_xy: the DERIVED distances measured again)
        shape = (self._n_ticks, R, n, m, self._extra_names, self._every, self._deferred,
                 LOGS_PAIR_LENGTHS[self.level] and not self._horizontal)
        if self._history_buffers is None:
            self._hist, self._sparse, self._order = _allocate_ensemble(*shape)
        else:  # (the dicts are this flight's own: a key a tick adds, law_active, stays out of the buffers)
            self._layout = shape
            self._pooled = hist, sparse, self._order = self._history_buffers.take(shape, lambda: _allocate_ensemble(*shape))
            self._hist, self._sparse = dict(hist), None if sparse is None else dict(sparse)
        if self._sparse is not None:  # NaN until the law gives an avoidance part (the rest is unfilled)
            self._sparse["accel_avoid"].fill(np.nan)
        self._centers = None  # _sight's (3,m,R) object centres, the obstacles' columns filled
        return self

    def _wind_along(self, t, h, unit, runs, shear=None):
        """V_w (R',n) of the runs ``runs`` at times ``t`` (R',) or one time for all (a float),
        altitudes h and unit velocities; ``shear``: :meth:`_shear_of` h, when formed already."""
        if not self._gust_on:
            return np.zeros(h.shape)
        if shear is None:
            shear = self._shear_of(h)
        if not isinstance(t, np.ndarray):  # one hold interval for every run: its column of the draws
            turbulence = self._turbulence[:, self._interval(t)]
            speed = shear + (turbulence if len(runs) == self.R else turbulence[runs])
        else:
            k = np.floor(t / self._hold + 1e-9).astype(int)
            speed = shear + self._turbulence[runs, k]
        # the product with the direction over the (R'n,3) rows at once: the same dot products
        return speed * (unit.reshape(-1, 3) @ self._direction).reshape(h.shape)

    def _shear_of(self, h):
        """The shear term of the gust's speed at altitudes h (None without gust)."""
        if not self._gust_on:
            return None
        return self._shear_gain * np.log10(np.maximum(h, 1.0)) + self._shear_base

    def _interval(self, t: float) -> int:
        """The hold interval of time ``t`` (a float), as GustField._interval counts them."""
        return math.floor(t / self._hold + 1e-9) if self._gust_on else 0

    def step(self) -> bool:
        """Fly one guidance tick of every live run: log, then advance (module docstring).
        Returns ``done``."""
        if self.done:
            return True
        if self.k < 0 and not hasattr(self, "_hist"):
            self.reset()
        k = self.k = self.k + 1
        live, dt = self._live, self._dt
        all_live = len(live) == self.R
        t = np.full(len(live), k * dt)
        if self._any_fault:
            faults = [self._fault[r] for r in live]
            for j, f in enumerate(faults):  # a plant stops where it faulted
                if f is not None and f.status != "collision":
                    t[j] = f.time_s
            fault_free = np.array([f is None for f in faults], dtype=bool)
        else:
            fault_free = None  # every run
        p, v, angles = self._p, self._v, self._angles
        speed, chi, gamma = angles
        # --- guidance: sight, wind, law, inverse map, saturation
        lengths, d_xy, d3, visible, centers = self._sight(p)
        unit_v = v / np.maximum(speed, 1e-9)[..., None] if self._gust_on else None  # (still air: no wind to project)
        # one time for every run unless one is logged at its fault's time; the point mass's shear at
        # its state's altitudes formed as the last tick ended
        wind_along = self._wind_along(k * dt if not self._any_fault else t, p[..., 2], unit_v, live,
                                      self._shear if self.level == "point-mass" else None)
        airspeed = speed - wind_along
        inp = self._law_input(t, p, v, airspeed, visible, d_xy, d3, centers)
        try:
            with np.errstate(all="ignore"):
                out = self.law.ensemble(inp)
            accel = np.asarray(out.accel, dtype=float)
            if accel.shape != p.shape:
                bad = None
            elif math.isfinite(accel.sum()):  # one sum: finite only if every term is (an overflow looks run by run)
                bad = False
            else:
                bad = ~np.isfinite(accel).reshape(len(live), -1).all(axis=1)
        except Exception:  # noqa: BLE001 (the single-run path names the law's fault: each run is flown alone)
            bad = np.ones(len(live), dtype=bool)
        if bad is None:
            bad = np.ones(len(live), dtype=bool)
        # at a state a plant fault reached the output is logged, not judged
        alone = None if bad is False else bad if fault_free is None else bad & fault_free
        if alone is not None and alone.any():  # the single-run path decides these runs' outcome (law_error)
            for j in np.flatnonzero(alone):
                r = int(live[j])
                self._deliver(r, simulate(self.setups[r].scenario, self.level, self.setups[r].seed,
                                          setup=self.setups[r]), "run by run: its law's output was not finite")
            keep = ~alone
            self._keep(keep)
            if not keep.any():
                self._end()
                return True
            return self._continue_after_drop(k)
        if self._deferred:  # formed as the runs end (:meth:`_commands`)
            raw = cmd = None
        else:
            with np.errstate(all="ignore"):
                raw = self._inverse_map(accel, v, wind_along, angles)
                cmd = self._saturate(raw)
        # --- log (the DERIVED arrays are recomputed as a run ends)
        h = self._hist
        rows = slice(None) if all_live else live
        h["t"][k, rows] = t
        h["p"][k, rows] = p
        h["v"][k, rows] = v
        h["accel_cmd"][k, rows] = accel
        if cmd is not None:
            h["thrust"][k, rows] = cmd.thrust_n
            h["saturated"][k, rows] = cmd.saturated
        h["wind_along"][k, rows] = wind_along
        if PAIR_LENGTHS in h:  # the d3 of each pair, for the DERIVED distances as the run ends
            h[PAIR_LENGTHS][k, rows] = lengths[1, :-self.n].T
        if self.level == "point-mass":
            h["airspeed_mps"][k, rows] = self._y[3] - self._wind_state
        s = self._sparse
        if s is not None and k % self._every == 0:
            ks = k // self._every
            if out.avoidance_accel is not None:
                s["accel_avoid"][ks, rows] = out.avoidance_accel
            if getattr(out, "active", None) is not None:
                if "law_active" not in s:
                    s["law_active"] = np.zeros(s["accel_avoid"].shape[:3] + (self._m,), dtype=bool)
                s["law_active"][ks, rows] = out.active
            if cmd is not None:
                s["n_g_raw"][ks, rows] = raw.n_g
                s["phi_raw"][ks, rows] = raw.phi_rad
                s["thrust_raw"][ks, rows] = raw.thrust_n
                s["n_g"][ks, rows] = cmd.n_g
                s["phi"][ks, rows] = cmd.phi_rad
            if self.level == "point-mass":
                s["wind_along_mps"][ks, rows] = self._wind_state
        # --- the runs that end at this tick (none, most ticks: no faulted run, not the last tick)
        last = k == self._n_ticks - 1
        ending = (~fault_free | last if fault_free is not None else np.full(len(live), last)) if self._any_fault or last else None
        if ending is not None and ending.any():
            for j in np.flatnonzero(ending):
                self._finish(int(live[j]), k + 1)
            keep = ~ending
            if not keep.any():
                self._keep(keep)
                self._end()
                return True
            # the ending runs' rows dropped from this tick's arrays
            p, v, accel, d3 = p[keep], v[keep], accel[keep], d3[keep]
            if cmd is not None:
                cmd_n, cmd_phi, cmd_t = cmd.n_g[keep], cmd.phi_rad[keep], cmd.thrust_n[keep]
            self._keep(keep)
            live = self._live
        elif cmd is not None:
            cmd_n, cmd_phi, cmd_t = cmd.n_g, cmd.phi_rad, cmd.thrust_n
        # --- advance the plant over the tick
        tk = k * dt
        with np.errstate(all="ignore"):  # a run that leaves the envelope is named, not warned about
            if self.level == "point-mass":
                new_p, new_v, plant_faults = self._advance_point_mass(cmd_n, cmd_phi, cmd_t, tk, dt)
            else:
                new_p, new_v, plant_faults = self._advance_double_integrator(accel, tk, dt)
        if self._deferred:  # the double integrator's tick reads only the speeds (chi and gamma: DERIVED)
            self._angles = angles = (_speeds(new_v), None, None)
        else:
            self._angles = angles = flight_angles(new_v)
        new_top = angles[0].max(axis=1)
        if self._horizontal:
            near = np.broadcast_to(self._not_self, d3.shape)
        else:
            near = (d3 <= self._collision_radius + ((self._top_speed + new_top) * dt)[:, None, None]) & self._not_self
        self._top_speed = new_top
        for j in np.flatnonzero(near.reshape(len(live), -1).any(axis=1)):
            r = int(live[j])
            collision = self._trackers[r].update(p[j], new_p[j], near[j], tk, dt)
            fault = plant_faults.get(j)
            if collision and (fault is None or collision.time_s < fault.time_s):
                plant_faults[j] = collision
        for j, fault in plant_faults.items():
            self._fault[int(live[j])] = fault
            self._any_fault = True
        self._p, self._v = new_p, new_v
        return False

    def _continue_after_drop(self, k) -> bool:
        """Runs were taken out before this tick was logged: fly the tick again for the others."""
        self.k = k - 1
        return self.step()

    def _sight(self, p):
        """(lengths, d_xy, d3, visible, object_p) of every live run: the lengths as computed,
        run-major (2, pairs + n, R): d_xy then d3 of each pair (i, k > i) once, then of each
        UAV's line to itself (:meth:`_pair_index`); the horizontal and 3-D lengths of the lines
        of sight (R,n,m), which objects each UAV sees, and the object centres (R,m,3)."""
        R, n = len(p), self.n
        ends_of, spread, k = self._pair_index()
        # run-major: the components (3, objects, R), so that each pass runs along the runs; the
        # obstacles' columns written once per set of live runs
        centers = self._centers
        if centers is None or centers.shape[2] != R:
            centers = self._centers = np.empty((3, self._m, R))
            centers[:, n:] = self._obstacles.T[:, :, None]
        centers[:, :n] = p.transpose(2, 1, 0)
        # each pair's line of sight once, far end less near end (the (R,n,m,3) differences' floats):
        # UAV i seen from UAV j is the line of j seen from i negated (a - b is -(b - a) exactly,
        # inf and NaN alike) and hypot takes magnitudes, so both lengths are the same floats; a
        # UAV's line to itself is x - x, 0 or NaN, whose hypot is its sum
        ends = centers.take(ends_of, axis=1)
        lines = np.subtract(ends[:, :k + n], ends[:, k + n:], out=ends[:, :k + n])
        lengths = np.empty((2, k + n, R))
        np.hypot(lines[0, :k], lines[1, :k], out=lengths[0, :k])
        np.hypot(lengths[0, :k], lines[2, :k], out=lengths[1, :k])
        np.add(lines[0, k:], lines[1, k:], out=lengths[0, k:])
        np.add(lengths[0, k:], lines[2, k:], out=lengths[1, k:])
        d_xy, d3 = np.ascontiguousarray(lengths.take(spread, axis=1).transpose(0, 2, 1)).reshape(2, R, n, self._m)
        visible = ((d_xy if self._horizontal else d3) <= self._sensor_radius) & self._not_self
        # the centres (R,m,3) in the layout the laws had them in (a law's sums may follow the layout)
        object_p = np.empty((R, self._m, 3))
        object_p[:, :n] = p
        object_p[:, n:] = self._obstacles
        return lengths, d_xy, d3, visible, object_p

    def _distances(self, pairs, p, distance, in_detection) -> None:
        """The DERIVED ``distance`` and ``in_detection`` (T,n,m) of ticks, written in place, from
        the d3 of their pairs (T, pairs) as :meth:`step` logged them (:meth:`_sight`'s, for the
        ticks' positions p (T,n,3)) and the lines to themselves formed again: the floats
        :meth:`_sight` gives, without its hypot calls (3-D readings)."""
        _, spread, k = self._pair_index()
        T, n = len(p), self.n
        lengths = np.empty((T, k + n))
        lengths[:, :k] = pairs
        ends = p - p  # each UAV's line to itself, x - x per component, summed as _sight sums it
        np.add(ends[..., 0], ends[..., 1], out=lengths[:, k:])
        lengths[:, k:] += ends[..., 2]
        np.take(lengths, spread, axis=1, out=distance.reshape(T, -1), mode="clip")
        np.less_equal(distance, self._sensor_radius, out=in_detection)
        in_detection &= self._not_self

    def _pair_index(self):
        """For :meth:`_sight`: the columns of the (3,m,R) centres of the far then the near end of
        each pair (i, k > i) and of each UAV's line to itself (i, i), for every (i, k) the column
        of its length among those, and the number of pairs."""
        if getattr(self, "_pairs", None) is None or self._pairs[0] != (self.n, self._m):
            n, m = self.n, self._m
            pairs = [(i, k) for i in range(n) for k in range(i + 1, m)] + [(i, i) for i in range(n)]
            column = {pair: c for c, pair in enumerate(pairs)}
            spread = [column[(min(i, k), max(i, k))] for i in range(n) for k in range(m)]
            ends = [k for _, k in pairs] + [i for i, _ in pairs]
            self._pairs = ((n, m), np.array(ends, dtype=np.intp), np.array(spread, dtype=np.intp), len(pairs) - n)
        return self._pairs[1:]

    def _law_input(self, t, p, v, airspeed, visible, d_xy, d3, centers) -> EnsembleLawInput:
        access = self._access[:, None]
        # the reference is the same for every run at one time: one (n,3) row each, broadcast
        # over the runs (read-only views; the laws only read them)
        if not self._any_fault and len(t):  # every run at the tick's time
            ref_p = np.broadcast_to(np.where(access, self._ref_start + self._ref_velocity * float(t[0]), np.nan),
                                    p.shape)
        else:  # a faulted run is logged at its fault's time
            ref_p = np.where(access[None], self._ref_start + self._ref_velocity * t[:, None, None], np.nan)
        if self._ref_v is None or self._ref_v.shape != p.shape:  # (made afresh as runs leave)
            self._ref_v = np.broadcast_to(np.where(access, self._ref_velocity, np.nan), p.shape)
        ref_v = self._ref_v
        object_v = np.zeros((len(v), self._m, 3))
        object_v[:, : self.n] = v
        sc = self.setups[0].scenario
        return EnsembleLawInput(
            t=t, dt=self._dt, p=p, v=v, airspeed=airspeed, visible=visible, d_xy=d_xy, d3=d3, object_p=centers,
            object_v=object_v, reference_p=ref_p, reference_v=ref_v, offsets=self._offsets,
            laplacian=self._laplacian, reference_access=self._access, object_radius=self._objects.radius,
            radii=sc.radii, limits=self._limits, airframe=self._params, runs=self._live)

    # --- the plants, for every live run at once ------------------------------------------
    def _advance_double_integrator(self, a, t, dt):
        p = self._p + self._v * dt + 0.5 * a * dt * dt
        v = self._v + a * dt
        faults = {}
        # one sum and one minimum for the whole ensemble: a sum is finite only if every term is
        # (an overflow of finite terms would only send it to the run-by-run look below)
        if math.isfinite(p.sum() + v.sum()) and p[..., 2].min() > 0.0:  # every run in the air
            return p, v, faults
        bad = ~(np.isfinite(p).all(axis=(1, 2)) & np.isfinite(v).all(axis=(1, 2)) & (p[..., 2] > 0.0).all(axis=1))
        for j in np.flatnonzero(bad):
            faults[int(j)] = kinematic_fault(p[j], v[j], t + dt, self._uav_ids)
        return p, v, faults

    def _derivatives(self, y, wind_along, ctl, trig=None, out=None):
        """dy/dt of the point mass (4) for every live run (the plant's formulas, in its order),
        (6,R,n), into ``out`` if given. ``trig``: :func:`_trig` of ``y``, when computed already."""
        n_cos_phi, lateral, c1_n_g2, thrust = ctl
        g, mass = self._params.g_mps2, self._params.mass_kg
        bufs = self._buffers(y.shape)
        if trig is None:
            trig = _trig(y, bufs["trig"])
        if out is None:
            out = np.empty_like(y)
        sg, cg = trig[0], trig[1]
        speed = y[3]
        va2, induced = bufs["scratch"]
        np.square(np.subtract(speed, wind_along, out=va2), out=va2)
        np.divide(c1_n_g2, va2, out=induced)
        d = np.add(np.multiply(self._c0, va2, out=va2), induced, out=va2)  # c0 Va^2 + c1 n^2 / Va^2
        # (V sin g, V cos g) at once: h' and, until V' is written over it, the horizontal speed
        vh = np.multiply(speed, trig[0:2], out=out[2:4])[1]
        np.multiply(vh, trig[2:4], out=out[0:2])  # V cos g (cos c, sin c)
        np.divide(lateral, vh, out=out[5])
        np.divide(np.subtract(thrust, d, out=out[3]), mass, out=out[3])
        np.subtract(out[3], np.multiply(g, sg, out=induced), out=out[3])  # (T - D) / m - g sin g
        np.multiply(np.divide(g, speed, out=out[4]), np.subtract(n_cos_phi, cg, out=induced), out=out[4])
        return out

    def _buffers(self, shape) -> dict:
        """The RK4 stages' arrays for states of ``shape`` (6,R,n), rewritten at every step
        (made afresh when runs leave)."""
        if self._rk4 is None or self._rk4["shape"] != shape:
            self._rk4 = {"shape": shape, "stages": np.empty((4, *shape)), "stage": np.empty(shape),
                         "increment": np.empty(shape), "trig": np.empty((4, *shape[1:])),
                         "scratch": np.empty((2, *shape[1:]))}
        return self._rk4

    def _advance_point_mass(self, n_g, phi, thrust, t, dt):
        y = self._y
        live = self._live
        g = self._params.g_mps2
        ctl = (n_g * np.cos(phi), g * n_g * np.sin(phi), self._c1 * np.square(n_g), thrust)
        n_steps = max(1, math.ceil(dt / self._step - 1e-9))
        h_step = dt / n_steps
        half, sixth = h_step / 2, h_step / 6
        faults: dict[int, Fault] = {}
        stopped = np.zeros(len(live), dtype=bool)
        end_y = None
        tk = t
        bufs = self._buffers(y.shape)
        k1, k2, k3, k4 = bufs["stages"]
        stage, acc = bufs["stage"], bufs["increment"]
        if self._trig is None:
            self._trig = _trig(y)
            self._unit = _unit_of(self._trig)
        # the last step's end is this one's start: its trigonometry, unit velocities, shear and
        # (within the hold interval it was sampled in) its wind
        trig, unit = self._trig, self._unit
        for step in range(n_steps):
            if step:
                trig = _trig(y)
                unit = _unit_of(trig)
                wind = self._wind_along(tk, y[2], unit, live)
            elif self._wind_k is not None and self._wind_k == self._interval(tk):
                wind = self._wind_state
            else:
                wind = self._wind_along(tk, y[2], unit, live, self._shear)
            self._derivatives(y, wind, ctl, trig, out=k1)
            # each stage input y + c k as (c k) + y and the sum of y + h/6 (k1 + 2 k2 + 2 k3 + k4)
            # in its order: IEEE sums and products commute, the floats are the same
            np.add(np.multiply(k1, half, out=stage), y, out=stage)
            self._derivatives(stage, wind, ctl, out=k2)
            np.add(np.multiply(k2, half, out=stage), y, out=stage)
            self._derivatives(stage, wind, ctl, out=k3)
            np.add(np.multiply(k3, h_step, out=stage), y, out=stage)
            self._derivatives(stage, wind, ctl, out=k4)
            np.add(k1, np.multiply(k2, 2, out=acc), out=acc)
            acc += np.multiply(k3, 2, out=stage)
            acc += k4
            acc *= sixth
            y = y + acc
            if end_y is not None:  # a run that faulted at an earlier step stays where it stopped
                y = np.where(stopped[None, :, None], end_y, y)
            tk += h_step
            if _inside_envelope(y):  # every run
                continue
            outside = ~(np.isfinite(y).all(axis=0).all(axis=1) & (y[2] > 0).all(axis=1)
                        & (y[3] >= MIN_SPEED_MPS).all(axis=1) & (np.abs(y[4]) < MAX_ABS_GAMMA_RAD).all(axis=1))
            new = outside & ~stopped
            if new.any():
                for j in np.flatnonzero(new):
                    faults[int(j)] = self._point_mass_fault(y[:, j], tk)
                stopped |= new
                end_y = y.copy() if end_y is None else np.where(new[None, :, None], y, end_y)
        self._y = y
        self._trig = trig = _trig(y)
        self._unit = unit = _unit_of(trig)
        self._shear = self._shear_of(y[2])
        if faults:  # a faulted run's wind at its fault's time (it leaves at the next tick)
            t_end = np.full(len(live), tk)
            for j, f in faults.items():
                t_end[j] = f.time_s
            self._wind_state, self._wind_k = self._wind_along(t_end, y[2], unit, live, self._shear), None
        else:
            self._wind_state, self._wind_k = self._wind_along(tk, y[2], unit, live, self._shear), self._interval(tk)
        p = np.empty(unit.shape)  # (R,n,3) from the rows, component by component (np.stack's floats)
        p[..., 0], p[..., 1], p[..., 2] = y[0], y[1], y[2]
        v = y[3][..., None] * unit
        return p, v, faults

    def _point_mass_fault(self, y, t) -> Fault:
        """The fault of one run's state rows (6,n) outside the envelope, as the plant names it."""
        p = y[:3].T
        v = y[3][:, None] * _unit(y[4], y[5])
        fault = kinematic_fault(p, v, t, self._uav_ids)
        if fault:
            return fault
        i = int(np.flatnonzero((y[3] < MIN_SPEED_MPS) | (np.abs(y[4]) >= MAX_ABS_GAMMA_RAD))[0])
        return Fault("speed_collapse", f"UAV {self._uav_ids[i]} at V = {y[3, i]:.2f} m/s, "
                     f"gamma = {math.degrees(y[4, i]):.1f} deg: the point-mass equations are singular", t, i)

    # --- the runs' ends ---------------------------------------------------------------------
    def _keep(self, keep: np.ndarray) -> None:
        """Drop the live runs where ``keep`` is False from the state arrays."""
        self._live = self._live[keep]
        self._any_fault = any(self._fault[r] is not None for r in self._live)
        self._p, self._v = self._p[keep], self._v[keep]
        self._angles = tuple(None if a is None else a[keep] for a in self._angles)
        self._top_speed = self._top_speed[keep]
        if self.level == "point-mass":
            self._y = self._y[:, keep]
            self._wind_state = self._wind_state[keep]
            if self._shear is not None:
                self._shear = self._shear[keep]
            if self._trig is not None:
                self._trig, self._unit = self._trig[:, keep], self._unit[keep]

    def _derived(self, p: np.ndarray, v: np.ndarray, accel: np.ndarray | None = None,
                 wind_along: np.ndarray | None = None, commands: tuple = (),
                 pairs: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The DERIVED arrays of positions and velocities (...,K,n,3) (one run's, or a group's
        with a leading run axis): every tick taken as a run of :meth:`_sight` and
        ``flight_angles``, the same floats as at each tick, :data:`DERIVED_TICKS` at a time (the
        lines of sight of a group's every tick at once would hold tens of MB). ``commands``:
        the :data:`COMMAND_KEYS` to form too, from the ticks' ``accel`` and ``wind_along``
        (:meth:`_commands`). ``pairs``: the d3 of the ticks' pairs as :meth:`step` logged them
        (:data:`PAIR_LENGTHS`), whose distances are then spread rather than measured again."""
        lead, n = p.shape[:-2], p.shape[-2]
        p, v = p.reshape(-1, n, 3), v.reshape(-1, n, 3)
        ticks = len(p)
        out = {"V": np.empty((ticks, n)), "gamma": np.empty((ticks, n)), "chi": np.empty((ticks, n)),
               "distance": np.empty((ticks, n, self._m)), "in_detection": np.empty((ticks, n, self._m), dtype=bool)}
        if commands:
            accel, wind_along = accel.reshape(-1, n, 3), wind_along.reshape(-1, n)
            out.update((key, np.empty((ticks, n, 3) if key == "saturated" else (ticks, n),
                                      dtype=bool if key == "saturated" else float)) for key in commands)
        for a in range(0, ticks, DERIVED_TICKS):
            part = slice(a, a + DERIVED_TICKS)
            angles = out["V"][part], out["chi"][part], out["gamma"][part] = flight_angles(v[part])
            if pairs is not None:
                self._distances(pairs[part], p[part], out["distance"][part], out["in_detection"][part])
            else:
                _, _, out["distance"][part], out["in_detection"][part], _ = self._sight(p[part])
            if commands:
                formed = self._commands(accel[part], v[part], wind_along[part], angles)
                for key in commands:
                    out[key][part] = formed[key]
        return {key: a.reshape(*lead, *a.shape[1:]) for key, a in out.items()}

    def _commands(self, accel, v, wind_along, angles) -> dict[str, np.ndarray]:
        """The :data:`COMMAND_KEYS` of ticks (K,n): the inverse map and saturation of the ticks'
        accelerations, as :meth:`step` forms them at the point mass. Every step of both is
        element by element (their array paths: ufuncs, and the branches on a minimum decided
        by each element's own value), so (K,n) arrays of a run's ticks give the floats that
        (R,n) arrays of the tick's runs give."""
        with np.errstate(all="ignore"):
            raw = self._inverse_map(accel, v, wind_along, angles)
            cmd = self._saturate(raw)
        return {"thrust": cmd.thrust_n, "saturated": cmd.saturated, "n_g_raw": raw.n_g, "phi_raw": raw.phi_rad,
                "thrust_raw": raw.thrust_n, "n_g": cmd.n_g, "phi": cmd.phi_rad}

    def _finish(self, r: int, logged: int) -> None:
        """Run ``r`` ended with ``logged`` ticks. The runs that end at one tick are formed
        together once the last of them is named (:meth:`_finish_group`), so that the copies
        and the DERIVED arrays are computed over arrays with a run axis, not run by run."""
        ending = getattr(self, "_ending", None)
        if ending is not None and ending[3] is not self._hist:  # left by a flight that a reset() abandoned
            ending = self._ending = None
        if ending is not None and ending[0] != logged:  # (never: a tick's runs end together)
            self._flush_ending()
            ending = None
        if ending is None:
            live = self._live  # the runs that end at this tick: every live run at the last tick, else the faulted
            expected = len(live) if logged == self._n_ticks else sum(self._fault[q] is not None for q in live)
            ending = self._ending = (logged, max(1, expected), [], self._hist)
        ending[2].append(r)
        if len(ending[2]) >= ending[1]:
            self._flush_ending()

    def _flush_ending(self) -> None:
        """Form and deliver the runs named by :meth:`_finish` and not delivered yet."""
        ending = getattr(self, "_ending", None)
        self._ending = None
        if ending and ending[3] is self._hist:
            self._finish_group(ending[2], ending[0])

    def _finish_group(self, runs: list[int], logged: int) -> None:
        """Form the results of ``runs``, ended with ``logged`` ticks each, and deliver them in
        order: in groups of at most :data:`FINISH_GROUP` runs, each array of a group copied
        once, run-major ((G, logged, ...): each run's rows contiguous), each run's history its
        row of them (views: a consumer may reduce a group's runs at once, see
        ``uavform.sim.metrics.compute_metrics_many``)."""
        every = self._every
        rows = -(-logged // every) if self._sparse is not None else 0  # the ticks 0, K, 2K, ... before the end
        wall = (time.perf_counter() - self._wall0) / self.R  # each run's share of the ensemble's wall time so far
        order = np.asarray(runs)
        for a in range(0, len(order), FINISH_GROUP):
            part = order[a:a + FINISH_GROUP]
            full = {key: np.swapaxes(value[:logged], 0, 1)[part] for key, value in self._hist.items()}
            commands = () if not self._deferred else COMMAND_KEYS if self._sparse is not None else COMMAND_KEYS[:2]
            pairs = full.pop(PAIR_LENGTHS, None)
            if pairs is not None:
                pairs = pairs.reshape(-1, pairs.shape[-1])
            full.update(self._derived(full["p"], full["v"], full["accel_cmd"], full["wind_along"], commands, pairs))
            sparse = None
            if self._sparse is not None:
                sparse = {key: np.swapaxes(value[:rows], 0, 1)[part] for key, value in self._sparse.items()}
                for key in commands[2:]:  # the ticks 0, K, 2K, ... of the commands formed at every tick
                    formed = full.pop(key)
                    sparse[key] = formed if every == 1 else np.ascontiguousarray(formed[:, ::every])
            for g, r in enumerate(part.tolist()):
                setup = self.setups[r]
                one = {key: value[g] for key, value in full.items()}
                kept = None if sparse is None else {key: value[g] for key, value in sparse.items()}
                if every == 1:
                    one.update(kept)
                    hist = {key: one[key] for key in self._order if key in one}
                    hist.update((key, value) for key, value in one.items() if key not in hist)  # a subclass's own
                    result = RunResult(setup.scenario, setup.level, setup.seed, hist, extra_names=self._extra_names,
                                       info={}, collisions=self._trackers[r].episodes,
                                       end_time_s=float(hist["t"][-1]), setup=setup)
                else:
                    result = EnsembleRunResult(setup.scenario, setup.level, setup.seed, one,
                                               extra_names=self._extra_names, info={},
                                               collisions=self._trackers[r].episodes,
                                               end_time_s=float(one["t"][-1]), setup=setup, sparse=kept, every=every)
                fault = self._fault[r]
                if fault is not None:
                    result.status, result.status_reason, result.fault_uav = fault.status, fault.reason, fault.uav
                    result.end_time_s = float(fault.time_s)
                result.wall_time_s = wall
                self._deliver(r, result)
            full = sparse = one = kept = hist = result = None  # this group's arrays go before the next one's come

    def _deliver(self, r: int, result: RunResult, flown: str = "ensemble") -> None:
        self.results[r] = result if self._on_result is None else self._on_result(r, result, flown)

    def _end(self) -> None:
        self._flush_ending()  # (the last tick's runs are delivered as its last one is named)
        self.done = True
        self._hist, self._sparse = {}, None  # the runs hold their own copies
        if self._layout is not None:
            self._history_buffers.give(self._layout, self._pooled)
            self._layout = self._pooled = None

    def run(self) -> list[RunResult]:
        """Step to the end (from a fresh :meth:`reset`); the results in the order of ``setups``."""
        self.reset()
        while not self.done:
            self.step()
        return self.results


def _speeds(v):
    """The speeds V of velocities (...,3), :func:`flight_angles`'s floats: (x^2 + y^2) + z^2."""
    square = v * v
    return np.sqrt(square[..., 0] + square[..., 1] + square[..., 2])


def _unit(gamma, chi):
    """Unit velocities (...,3) from flight-path angles and headings."""
    cg = np.cos(gamma)
    return np.stack([cg * np.cos(chi), cg * np.sin(chi), np.sin(gamma)], axis=-1)


def _trig(y, out=None):
    """(sin gamma, cos gamma, cos chi, sin chi) of point-mass states (6,R,n), (4,R,n), into
    ``out`` if given: one cos and one sin call on the adjacent (gamma, chi) rows (the same
    floats as a call each), laid out so that the products of the derivatives and the unit
    velocities take adjacent rows: V (sin g, cos g), V cos g (cos c, sin c)."""
    trig = np.empty((4, *y.shape[1:])) if out is None else out
    np.cos(y[4:6], out=trig[1:3])
    np.sin(y[4:6], out=trig[0::3])
    return trig


def _unit_of(trig):
    """:func:`_unit` from :func:`_trig`'s rows (the same floats): (cos g cos c, cos g sin c, sin g)."""
    out = np.empty((*trig.shape[1:], 3))
    np.multiply(trig[1], trig[2], out=out[..., 0])  # a pass per component: along the runs, not along 3
    np.multiply(trig[1], trig[3], out=out[..., 1])
    out[..., 2] = trig[0]
    return out


# the point-mass envelope as bounds on each row of the state (x, y, h, V, gamma, chi), each
# finite: h > 0, V >= MIN_SPEED_MPS, |gamma| < MAX_ABS_GAMMA_RAD (the plant's bounds)
_FLOAT_MAX = float(np.finfo(float).max)
_ENVELOPE_LOW = (-_FLOAT_MAX, -_FLOAT_MAX, math.nextafter(0.0, 1.0), MIN_SPEED_MPS,
                 math.nextafter(-MAX_ABS_GAMMA_RAD, 0.0), -_FLOAT_MAX)
_ENVELOPE_HIGH = (_FLOAT_MAX, _FLOAT_MAX, _FLOAT_MAX, _FLOAT_MAX, math.nextafter(MAX_ABS_GAMMA_RAD, 0.0), _FLOAT_MAX)


def _inside_envelope(y) -> bool:
    """Whether every run's state rows (6,R,n) are inside the envelope: one minimum and one
    maximum per row (NaN propagates through both and fails the comparison)."""
    rows = y.reshape(len(y), -1)
    low, high = np.minimum.reduce(rows, axis=1).tolist(), np.maximum.reduce(rows, axis=1).tolist()
    return (all(x >= b for x, b in zip(low, _ENVELOPE_LOW))
            and all(x <= b for x, b in zip(high, _ENVELOPE_HIGH)))


def _allocate_ensemble(n_ticks, R, n, m, extra_names, every: int | None = 1, deferred: bool = False,
                       pairs: bool = False):
    """The history arrays of R runs, tick-major, with the loop's _allocate's keys and dtypes:
    (the :data:`EVERY_TICK` arrays (n_ticks, R, ...) and, ``pairs``, :data:`PAIR_LENGTHS`, the
    others (ceil(n_ticks / every), R, ...) or None when ``every`` is None, the keys in the loop's
    order); ``deferred``: without the :data:`COMMAND_KEYS` (the double integrator's, formed as
    its runs end). Left unfilled: every tick a run logs writes its row of each (a run's history
    is cut at its last tick); the optional ``accel_avoid`` is NaN until written, which
    :meth:`EnsembleSimulation.reset` fills in."""
    one = _allocate(0, n, m, extra_names)
    dropped = COMMAND_KEYS if deferred else ()
    hist = {key: np.empty((n_ticks, R, *value.shape[1:]), dtype=value.dtype) for key, value in one.items()
            if key in EVERY_TICK and key not in dropped}
    if pairs:
        hist[PAIR_LENGTHS] = np.empty((n_ticks, R, n * m - n * (n + 1) // 2))  # the pairs (i, k > i)
    sparse = None
    if every is not None:
        rows = -(-n_ticks // every)
        sparse = {key: np.empty((rows, R, *value.shape[1:]), dtype=value.dtype) for key, value in one.items()
                  if key not in EVERY_TICK and key not in DERIVED and key not in dropped}
    return hist, sparse, list(one)


def simulate_ensemble(setups: list[RunSetup], chunk: int | None = None, notes: list | None = None,
                      on_result=None, history: int | None = 1) -> list:
    """Fly ``setups`` (resolved runs; any mix): those that can share an ensemble together, in
    ensembles of at most ``chunk`` runs (default :func:`chunk_size`'s), the others alone.
    Returns their results in the order given. ``notes``, if a list, receives one line per
    group of runs flown alone, saying why. ``on_result(i, result, flown)``, if given, is
    called as run ``i`` ends (``flown``: ``"ensemble"``, or why it was flown alone) and its
    return value is kept in place of the result; ``history`` as :class:`EnsembleSimulation`
    takes it (a run flown alone has its whole history)."""
    results: list = [None] * len(setups)
    groups: dict[str, list[int]] = {}
    alone: dict[str, list[int]] = {}
    for i, s in enumerate(setups):
        why = unsupported(s)
        if why is not None:
            alone.setdefault(why, []).append(i)
            continue
        groups.setdefault(shape_key(s.scenario.to_dict(), s.level), []).append(i)

    def deliver(i, result, flown):
        results[i] = result if on_result is None else on_result(i, result, flown)

    for why, idx in alone.items():
        if notes is not None:
            notes.append(f"{len(idx)} run{'s' if len(idx) != 1 else ''} flown run by run: {why}")
        for i in idx:
            deliver(i, simulate(setups[i].scenario, setups[i].level, setups[i].seed, setup=setups[i]),
                    f"run by run: {why}")
    buffers = HistoryBuffers()  # one chunk's arrays serve the next of its shape, and go as this returns
    for idx in groups.values():
        first = setups[idx[0]]
        size = chunk or chunk_size(first.n_ticks, first.scenario.n_uav, len(object_labels(first.scenario)), first.level,
                                   history)
        for start in range(0, len(idx), size):
            part = idx[start:start + size]
            on_part = lambda j, result, flown, part=part: deliver(part[j], result, flown)  # noqa: E731
            if compiled.simulate_chunk([setups[i] for i in part], on_part) is None:  # None: numpy flies it
                EnsembleSimulation([setups[i] for i in part], history=history, on_result=on_part,
                                   buffers=buffers).run()
    return results


# runs per ensemble at most, and the history arrays of one ensemble at most: a chunk's memory, so
# that two workers and a 10,000-run study's driver stay under 1 GB (chunks of 128 runs holding
# ~250 MB of history each reached 1.09 GB; 64 runs, ~125 MB, 833 MB)
DEFAULT_CHUNK = 256
CHUNK_BYTES = 128 * 2**20
# runs formed together at most as they end (EnsembleSimulation._finish_group): their run-major
# copies, the DERIVED arrays and a batch's reductions over them add ~25 MB to a worker's peak
# (16 runs: ~40 MB), and a group's Python costs ~0.1 ms per run
FINISH_GROUP = 8
# ticks of a group whose DERIVED arrays are computed at once (EnsembleSimulation._derived)
DERIVED_TICKS = 4096


def chunk_size(n_ticks: int, n: int, m: int, level: str, history: int | None = 1) -> int:
    """Runs per ensemble of runs of ``n_ticks`` ticks, n UAVs and m objects at ``level``
    (``history`` as :class:`EnsembleSimulation` takes it): as many as keep the ensemble's
    history arrays within :data:`CHUNK_BYTES`, at most :data:`DEFAULT_CHUNK`, at least 1."""
    # (the pair lengths counted under either distance reading: the horizontal one logs none)
    every_tick, sparse, _ = _allocate_ensemble(1, 1, n, m, EXTRA_NAMES[level], history, level == "double-integrator",
                                               LOGS_PAIR_LENGTHS[level])
    per_tick = sum(a.nbytes for a in every_tick.values())
    if sparse is not None:
        per_tick += sum(a.nbytes for a in sparse.values()) / history
    return int(max(1, min(DEFAULT_CHUNK, CHUNK_BYTES // max(1.0, per_tick * n_ticks))))


def compare_alone(ensemble: RunResult, alone: RunResult | None = None) -> dict:
    """How far one ensemble run's history departs from the same run flown alone: the largest
    position difference (m) over the common ticks, the time it first exceeds 1e-6 m, and the
    first discrete decision that differs there (the detection mask, a saturation flag, the
    status)."""
    if alone is None:
        alone = simulate(ensemble.scenario, ensemble.level, ensemble.seed, setup=ensemble.setup)
    a, b = ensemble.history, alone.history
    k = min(len(a["t"]), len(b["t"]))
    diff = np.abs(a["p"][:k] - b["p"][:k]).max(axis=(1, 2)) if k else np.zeros(0)
    out = {"departure_m": float(diff.max()) if k else 0.0, "same_status": ensemble.status == alone.status,
           "same_length": len(a["t"]) == len(b["t"]), "first_departure_s": None, "decision": None}
    over = np.flatnonzero(diff > 1e-6)
    if len(over):
        k0 = int(over[0])
        out["first_departure_s"] = float(a["t"][k0])
        for key in ("in_detection", "saturated"):
            flips = np.flatnonzero((a[key][: k0 + 1] != b[key][: k0 + 1]).reshape(k0 + 1, -1).any(axis=1))
            if len(flips):
                out["decision"] = f"{key} differs first at t = {float(a['t'][int(flips[0])]):.2f} s"
                break
    if not out["same_status"]:
        out["decision"] = (out["decision"] or "") + f" status {ensemble.status} vs {alone.status} alone"
    return out
