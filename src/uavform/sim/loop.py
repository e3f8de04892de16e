"""The simulation loop: scenario -> guidance (the scenario's law) -> inverse map (6) -> plant -> history.

:class:`Simulation` is the loop as a stepper, built from a resolved :class:`~uavform.setup.RunSetup`:
``reset()`` builds the run (wind, faults, guidance, plant), each ``step()`` flies one guidance
tick and logs it, ``run()`` steps to the end and returns the :class:`RunResult`; so a caller
(an MPC, an RL environment, a co-simulation) can drive the run tick by tick and read
``state``, ``t`` and ``history`` in between. :func:`simulate` is ``Simulation(setup).run()``.

Guidance runs at ``timing.guidance_rate_hz`` with zero-order hold; the plant integrates in
between at its own rate. Every tick is logged into preallocated arrays. The run ends early,
keeping the history so far, on a plant fault (ground contact, non-finite state, stall, ...)
or, under ``faults.on_collision: stop`` (the default), when a UAV enters a collision region;
collisions are detected on the straight segment between two ticks (sim/collisions.py), so a
fast crossing between ticks is not missed, and every one is recorded in ``collisions``.

Scripted faults (``faults.events``, sim/faults.py) are applied at the first tick at or after
their time; a failed UAV's ground contact retires it instead of ending the run, and a
retired UAV is out of the collision test. The run record (``info["faults"]``) lists every
event as applied and how each failed UAV ended.

A law that raises, or returns anything but a finite (n, 3) ``accel`` in a LawOutput, or
writes into its input, ends the run with status ``law_error`` and the one line of its
:class:`~uavform.laws.base.LawError` (``RunResult.error``); the history is kept up to the
tick before.
"""

from __future__ import annotations

import operator
import time
from dataclasses import dataclass, field

import numpy as np

from uavform.errors import UavformError
from uavform.guidance.pipeline import Guidance
from uavform.laws.base import LawError
from uavform.guidance.inverse_map import flight_angles
from uavform.plants import make_plant
from uavform.plants.base import Command, Fault, PlantState
from uavform.config.scenario import Scenario
from uavform.setup import RunSetup, resolve
from uavform.sim.faults import FaultSchedule
from uavform.guidance.wind import GustField
from uavform.sim.collisions import Collision, CollisionTracker


@dataclass
class RunResult:
    scenario: Scenario
    level: str
    seed: int
    history: dict[str, np.ndarray]
    status: str = "ok"
    status_reason: str = ""
    end_time_s: float = 0.0
    fault_uav: int | None = None
    wall_time_s: float = 0.0
    extra_names: tuple[str, ...] = field(default_factory=tuple)
    info: dict = field(default_factory=dict)  # run-level facts of the guidance (e.g. link delivery)
    collisions: list[Collision] = field(default_factory=list)  # every stay inside a collision region
    error: BaseException | None = None  # the LawError of a law_error run (its cause: the law's exception)
    setup: RunSetup | None = None  # the resolved run setup it was flown from
    flown: str = ""  # "": by numpy; else which compiled path flew it (uavform.sim.compiled's FLOWN names)


def object_labels(scenario: Scenario) -> list[str]:
    """Names of the object columns (distances, detection, the law's objects): the UAVs, then the obstacles."""
    return [f"UAV {u.id}" for u in scenario.uavs] + [f"obstacle {k + 1}" for k in range(len(scenario.obstacles))]


def _allocate(n_ticks: int, n: int, n_obj: int, extra_names) -> dict[str, np.ndarray]:
    f = lambda *shape: np.full((n_ticks, *shape), np.nan)  # noqa: E731
    hist = {
        "t": np.full(n_ticks, np.nan),
        "p": f(n, 3), "v": f(n, 3), "V": f(n), "gamma": f(n), "chi": f(n),
        "accel_cmd": f(n, 3), "accel_avoid": f(n, 3),
        "n_g_raw": f(n), "phi_raw": f(n), "thrust_raw": f(n),
        "n_g": f(n), "phi": f(n), "thrust": f(n),
        "saturated": np.zeros((n_ticks, n, 3), dtype=bool),
        "wind_along": f(n),
        "distance": f(n, n_obj),  # 3-D centre distance UAV i -> object k (UAVs, then obstacles)
        "in_detection": np.zeros((n_ticks, n, n_obj), dtype=bool),
    }
    for name in extra_names:
        hist[name] = f(n)
    return hist


class Simulation:
    """One run as a stepper (module docstring). ``plant``: a plant to fly instead of the
    level's own (built from ``setup.plant_spec``); ``progress(t)``, if given, is called every
    ``progress_every_s`` of simulated time.

    With the optional compiled extra installed (:mod:`uavform.sim.compiled`; ``compiled``
    False or ``$UAVFORM_COMPILED=0``: never), a run the compiled kernel can fly is flown by it
    in ``run()`` (the idealized levels: the whole run in one call, ``progress`` told once at
    its end) and a run whose guidance it can compute gets its guidance tick at the other
    levels (the 6-DOF); ``result.flown`` says which. Stepping tick by tick flies numpy's loop."""

    def __init__(self, setup: RunSetup, plant=None, progress=None, progress_every_s: float = 1.0,
                 compiled: bool = True):
        self.setup = setup
        self._compiled = compiled
        self._given_plant = plant
        self._progress = progress
        self._progress_ticks = max(1, int(round(progress_every_s / setup.dt)))
        self.result: RunResult | None = None
        self.k = -1  # the last tick logged (-1: none yet)
        self.done = False

    # --- what a driver reads between steps -----------------------------------------------
    @property
    def t(self) -> float:
        """Time of the last tick logged, s (NaN before the first)."""
        return float(self._h_t[self.k]) if self.k >= 0 else float("nan")

    @property
    def state(self) -> PlantState:
        """The plant's current state (the state the next step starts from)."""
        return self._state

    @property
    def history(self) -> dict[str, np.ndarray]:
        """The ticks logged so far (views of the preallocated arrays; the whole run once done)."""
        if self.result is not None:
            return self.result.history
        return {key: value[: self.k + 1] for key, value in self._hist.items()}

    # --- the run ---------------------------------------------------------------------------
    def reset(self) -> "Simulation":
        """Build the run afresh (wind, faults, guidance with a new law instance, plant) and
        return the simulation, ready for its first step. A plant that cannot be built (load or
        trim failure) ends the run here: ``done`` with the failure as its result."""
        setup = self.setup
        sc, seed, level = setup.scenario, setup.seed, setup.level
        self.k, self.done, self.result = -1, False, None
        self._wall0 = time.perf_counter()
        self.wind = wind = GustField(sc.gust, sc.n_uav, seed)
        self.faults = faults = FaultSchedule(sc, level, setup.airframe)
        labels = object_labels(sc)
        try:
            self.guidance = guidance = Guidance(sc, seed, faults, setup=setup)
        except LawError as exc:  # the law's constructor raised: the law's fault, nothing flown
            exc.at_level(level)
            self.done = True
            self.result = RunResult(sc, level, seed, _allocate(0, sc.n_uav, len(labels), ()), exc.status, str(exc),
                                    0.0, None, time.perf_counter() - self._wall0, error=exc, setup=setup)
            return self
        if self._compiled and level not in _IDEALIZED:  # the compiled guidance tick, where it flies
            from uavform.sim import compiled_guidance  # noqa: PLC0415 (start-up time: only with the extra)

            guidance = compiled_guidance.for_run(setup, guidance, wind) or guidance
            self.guidance = guidance
        objects = guidance.objects
        self._dt = setup.dt
        self._n_ticks = setup.n_ticks
        self._uav_ids = [u.id for u in sc.uavs]
        self._not_self = ~np.eye(sc.n_uav, len(labels), dtype=bool)  # every UAV-object pair but (i, i)
        self._horizontal = sc.readings.avoidance_distance == "horizontal"  # the 3-D prefilter does not apply
        self._collisions = CollisionTracker(objects, self._uav_ids, labels, sc.faults.on_collision)
        self._collision_radius = objects.collision_radius
        # the prefilter's first, scalar test: the closest UAV-object pair but (i, i) (inf added on
        # the diagonal) against the largest radius; R_k + reach <= max R + reach, rounding being monotonic
        self._radius_max = float(np.max(objects.collision_radius))
        self._off_self = np.where(self._not_self, 0.0, np.inf)
        try:
            plant = self._given_plant or make_plant(level, setup.plant_spec, wind, seed)
        except Exception as exc:  # load/trim failures are run outcomes, not crashes
            if not isinstance(exc, UavformError):
                raise
            status = getattr(exc, "status", "setup_failure")
            hist = _allocate(0, sc.n_uav, len(labels), ())
            self.done = True
            self.result = RunResult(sc, level, seed, hist, status, str(exc), 0.0, None,
                                    time.perf_counter() - self._wall0, setup=setup)
            return self
        self.plant = plant
        self._logged = plant.extra_names + (("nav_error_m",) if guidance.navigation is not None else ())
        self._hist = hist = _allocate(self._n_ticks, sc.n_uav, len(labels), self._logged)
        # every float the tick logs but t (its (n,) rows: flight angles, commands, wind, the plant's
        # extras; then its (n, 3) and (n, m) arrays) side by side in one block, each key's history
        # a view of it: a tick logs them with one copy (_log_rows), _finish hands each key out contiguous
        self._row_keys = _ROW_KEYS + plant.extra_names + _ARRAY_KEYS
        self._h_rows = _blocked(hist, self._n_ticks, self._row_keys)
        self._no_avoid = np.full((sc.n_uav, 3), np.nan)  # logged where the law does not split it out
        names = plant.extra_names
        self._extras_of = operator.itemgetter(*names) if len(names) > 1 else lambda e: tuple(e[x] for x in names)
        # every other logged array bound once: a tick writes rows, it looks up no key
        self._h_t, self._h_saturated, self._h_detection = hist["t"], hist["saturated"], hist["in_detection"]
        self._h_nav = hist.get("nav_error_m")
        self._h_active = None
        self._fault: Fault | None = None
        # the flight angles of each state, formed once: the tick's guidance and logging use them,
        # and the prefilter of the tick that reached the state uses its speeds (a plant that can
        # form them with its state does: the same floats)
        self._state_and_angles = getattr(plant, "state_and_angles", None) or self._plant_state_and_angles
        self._state, self._angles = self._state_and_angles()
        self._top_speed = np.maximum.reduce(self._angles[0])  # the state's fastest UAV, for the prefilter
        self._failed_ends: list[dict] = []
        return self

    def step(self) -> bool:
        """Fly one guidance tick: log the current state and the tick's guidance, then (unless
        the run ends at this tick) advance the plant over the tick. Returns ``done``."""
        if self.done:
            return True
        if self.k < 0 and not hasattr(self, "_hist"):
            self.reset()
            if self.done:
                return True
        k = self.k = self.k + 1
        sc, faults, guidance, plant, wind = self.setup.scenario, self.faults, self.guidance, self.plant, self.wind
        dt, fault, state, angles = self._dt, self._fault, self._state, self._angles
        any_faults = faults.any
        # a plant stops where it faulted; a collision is flagged within a tick that ran to its end
        t = fault.time_s if fault is not None and fault.status != "collision" else k * dt
        p, v = state.p, state.v
        speed, chi, gamma = angles
        try:
            if any_faults:
                faults.apply_due(t, plant)
                with np.errstate(divide="ignore", invalid="ignore"):  # a retired UAV may be at V = 0
                    g = guidance(t, p, v, wind, angles, fault is None)
                out, raw, cmd = g.law, g.raw, g.command
                accel, n_g, phi, thrust = faults.override(out.accel, cmd.n_g, cmd.phi_rad, cmd.thrust_n, speed - g.wind_along, gamma)
            else:  # at a state a plant fault reached the law's output is logged, not judged
                g = guidance(t, p, v, wind, angles, fault is None)
                out, raw, cmd = g.law, g.raw, g.command
                accel, n_g, phi, thrust = out.accel, cmd.n_g, cmd.phi_rad, cmd.thrust_n
        except LawError as exc:  # the run ends here, its history kept up to the tick before
            # at a state a plant fault reached, the plant's fault is the outcome
            self._finish(logged_ticks=k, law_error=exc.at_level(self.setup.level) if fault is None else None)
            return True

        self._h_t[k] = t
        avoid = out.avoidance_accel  # optional: NaN when the law does not split it out
        if avoid is None:
            avoid = self._no_avoid
        elif getattr(avoid, "shape", None) != p.shape:  # its assignment's broadcast (or its error)
            avoid = np.broadcast_to(avoid, p.shape)
        if any_faults and faults.retired.any():  # out of the flight: no longer anyone's neighbour
            distance = np.where(faults.retired[:, None], np.inf, g.centre_distance)
            distance[:, : sc.n_uav][:, faults.retired] = np.inf
        else:
            distance = g.centre_distance
        self._log_rows(k, (speed, gamma, chi, raw.n_g, raw.phi_rad, raw.thrust_n, n_g, phi, thrust, g.wind_along,
                           *self._extras_of(state.extras)), (p, v, accel, avoid, distance))
        self._h_saturated[k] = cmd.saturated
        self._h_detection[k] = g.visible
        if out.active is not None:
            if self._h_active is None:  # allocated on the first tick: only laws that report it
                self._h_active = self._hist["law_active"] = np.zeros(self._h_detection.shape, dtype=bool)
            self._h_active[k] = out.active
        if g.nav_error_m is not None:
            self._h_nav[k] = g.nav_error_m
        if fault is not None or k == self._n_ticks - 1:
            self._finish(logged_ticks=k + 1)
            return True
        if self._progress is not None and k % self._progress_ticks == 0:
            self._progress(t)

        fault = plant.advance(Command(accel, n_g, phi, thrust), t, dt)
        new_state, angles = self._state_and_angles()
        self._angles = angles
        # Only pairs that can close to the collision radius within the tick need the segment test.
        # (angles[0] is np.linalg.norm(new_state.v, axis=1), the same sum and square root)
        new_top_speed = np.maximum.reduce(angles[0])
        reach = (self._top_speed + new_top_speed) * dt
        self._top_speed = new_top_speed
        if self._horizontal:  # the 3-D prefilter does not apply
            near = self._not_self
        elif np.minimum.reduce(g.centre_distance + self._off_self, None) > self._radius_max + reach:
            near = None  # no pair can close to its radius: the pairwise test below would find none (a NaN takes it)
        else:
            near = (g.centre_distance <= self._collision_radius + reach) & self._not_self
        if any_faults:
            for end in faults.collect_retired(plant):  # expected: a failed UAV came down
                self._failed_ends.append({"uav": self._uav_ids[end.uav], "status": end.status, "reason": end.reason,
                                          "time_s": float(end.time_s), "expected": True})
            if near is not None and faults.retired.any():  # out of the flight: nothing left to collide with
                near = near & ~faults.retired[:, None]
                near[:, : sc.n_uav] &= ~faults.retired[None, :]
        if near is not None and near.any():
            collision = self._collisions.update(p, new_state.p, near, t, dt)
            if collision and (fault is None or collision.time_s < fault.time_s):
                fault = collision
        self._fault = fault
        self._state = new_state
        return False

    def _plant_state_and_angles(self) -> tuple[PlantState, tuple]:
        state = self.plant.state()
        return state, flight_angles(state.v)

    def _log_rows(self, k: int, rows: tuple, arrays: tuple) -> None:
        """Log tick ``k``'s (n,) rows and then its arrays, in ``_row_keys`` order, into their
        block: one copy of them all (each array flattened to its row of the block), the values
        their own assignments would write (the same float64 conversion); anything of another
        size than its key's (a scalar, a shape to broadcast) takes those assignments."""
        try:
            p, v, accel, avoid, distance = arrays
            np.concatenate((*rows, p.reshape(-1), v.reshape(-1), accel.reshape(-1), avoid.reshape(-1),
                            distance.reshape(-1)), out=self._h_rows[k])
            return
        except (ValueError, TypeError, AttributeError):
            pass
        hist = self._hist
        for key, value in zip(self._row_keys, (*rows, *arrays), strict=True):
            hist[key][k] = value

    def _finish(self, logged_ticks: int, law_error: LawError | None = None) -> None:
        setup, sc, hist = self.setup, self.setup.scenario, self._hist
        self.k = logged_ticks - 1
        for key in hist:  # (a key's rows in the tick block are a strided view: each handed out contiguous)
            hist[key] = np.ascontiguousarray(hist[key][:logged_ticks])
        info = self.guidance.info()
        if self.faults.any:
            info["faults"] = {"lost_uav": sc.faults.lost_uav, "events": self.faults.records,
                              "failed_uav_ends": self._failed_ends}
        result = RunResult(sc, setup.level, setup.seed, hist, extra_names=self._logged, info=info,
                           collisions=self._collisions.episodes,
                           end_time_s=float(hist["t"][-1]) if logged_ticks else 0.0,
                           wall_time_s=time.perf_counter() - self._wall0, setup=setup,
                           flown=getattr(self.guidance, "flown", ""))
        fault = self._fault
        if law_error is not None:
            result.status, result.status_reason, result.error = law_error.status, str(law_error), law_error
            result.end_time_s = float(law_error.t)
        elif fault is not None:
            result.status, result.status_reason, result.fault_uav = fault.status, fault.reason, fault.uav
            result.end_time_s = float(fault.time_s)
        self.result = result
        self.done = True

    def run(self) -> RunResult:
        """Step to the end (from a fresh :meth:`reset`) and return the run's result; or, where
        the compiled kernel can fly the whole run, fly it there (class docstring)."""
        if self._compiled and self._given_plant is None and self.setup.level in _IDEALIZED:
            result = _compiled_run(self.setup)
            if result is not None:
                self.result, self.done, self.k = result, True, len(result.history["t"]) - 1
                self._h_t = result.history["t"]  # (``t`` reads the last tick's time from it)
                if self._progress is not None:
                    self._progress(result.end_time_s)
                return result
        self.reset()
        while not self.done:
            self.step()
        return self.result


# the (n,) values every tick logs besides the plant's extras, in the order of the tick's block
_ROW_KEYS = ("V", "gamma", "chi", "n_g_raw", "phi_raw", "thrust_raw", "n_g", "phi", "thrust", "wind_along")

# the arrays logged after the rows in the float block (each key's per-tick shape: _blocked)
_ARRAY_KEYS = ("p", "v", "accel_cmd", "accel_avoid", "distance")


def _blocked(hist: dict, n_ticks: int, keys: tuple) -> np.ndarray:
    """One (n_ticks, width) block of NaN for ``keys``' float histories side by side (each tick's
    values of a key contiguous: (n,), (n, 3) or (n, m), as :func:`_allocate` shapes it); each
    key's history in ``hist`` replaced by its view of the block."""
    shapes = [hist[key].shape[1:] for key in keys]
    sizes = [int(np.prod(shape)) for shape in shapes]
    block = np.full((n_ticks, sum(sizes)), np.nan)
    at = 0
    for key, shape, size in zip(keys, shapes, sizes):
        view = block[:, at:at + size]
        view.shape = (n_ticks, *shape)  # (raises rather than copy: the view must write into the block)
        hist[key] = view
        at += size
    return block


_IDEALIZED = ("double-integrator", "point-mass")  # the levels the compiled kernel can fly whole


def _compiled_run(setup: RunSetup) -> RunResult | None:
    """The run flown by the compiled kernel as a chunk of one run, or None where it cannot be
    (not installed or switched off, a shape it does not fly, an outcome the numpy loop decides)."""
    from uavform.sim import compiled_core  # noqa: PLC0415 (start-up time: numba is optional)

    if compiled_core.available() is not None:
        return None
    wall0 = time.perf_counter()
    try:
        law = setup.law.build(setup.law_context)
    except Exception:  # noqa: BLE001 (the law's own fault: the numpy loop's reset names it, at its level)
        return None
    if compiled_core.unsupported(setup, law) is not None:
        return None
    from uavform.sim import compiled_kernels  # noqa: PLC0415 (numba: ~0.5 s to import, once)

    chunk = compiled_core.Chunk([setup], law, object_labels(setup.scenario), _allocate)
    flown, _ = chunk.result(0, chunk.fly(compiled_kernels), compiled_kernels)
    if flown is None:
        return None
    result = compiled_result(setup, flown, chunk.extra_names, compiled_core.FLOWN_ALONE)
    result.wall_time_s = time.perf_counter() - wall0
    return result


def compiled_result(setup: RunSetup, flown, extra_names, how: str) -> RunResult:
    """The RunResult of a run the compiled kernel flew (a :class:`uavform.sim.compiled_core.Flown`)."""
    result = RunResult(setup.scenario, setup.level, setup.seed, flown.history, extra_names=extra_names, info={},
                       collisions=flown.collisions, end_time_s=flown.end_time_s, setup=setup, flown=how)
    fault = flown.fault
    if fault is not None:
        result.status, result.status_reason, result.fault_uav = fault.status, fault.reason, fault.uav
    return result


def simulate(scenario: Scenario, level: str, seed: int | None = None, plant=None, progress=None,
             progress_every_s: float = 1.0, setup: RunSetup | None = None) -> RunResult:
    """Fly ``scenario`` at fidelity ``level``; ``seed`` overrides the scenario's.
    ``progress(t)``, if given, is called every ``progress_every_s`` of simulated time. ``setup``:
    the scenario resolved already (:func:`uavform.setup.resolve`; its level and seed are
    those given here), else it is resolved here."""
    if setup is None:
        setup = resolve(scenario, level, seed)
    else:
        setup = setup.at_level(level).with_seed(setup.scenario.seed if seed is None else seed)
    return Simulation(setup, plant, progress, progress_every_s).run()
