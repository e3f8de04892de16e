"""Many runs of one scenario shape flown in lockstep in one process: every run's tick k is
flown before any run's tick k + 1.

:class:`Lockstep` steps K runs together, one guidance tick at a time (at the 6-DOF level: K x n
JSBSim instances in one process). Where the runs allow it (the 6-DOF level, exact
information, no scripted faults, a law with an ensemble form: :func:`why_not_vectorised`),
the guidance of every run is computed at once: one call of the law's ensemble form for all
runs' UAVs per tick, the sight, wind along the track, inverse map, saturation and logging on
arrays with a leading run axis (:mod:`uavform.sim.ensemble`'s loop), and only the JSBSim
aircraft stepped run by run. Otherwise it holds K :class:`~uavform.sim.loop.Simulation`
steppers and steps each in turn.
The runs share a shape (the UAV count and the timing: guidance period and tick count), so
their ticks fall at the same times and a driver reads every run's state at one instant
(``states``, ``t``): what a vectorised consumer of the runs needs (a reinforcement-learning
vector environment, a Monte Carlo study that watches all its runs at once). A run that ends
early (a fault, a collision, a law error) stops; the others fly on.

The JSBSim instances share no state, and each run's guidance, wind and turbulence are
seeded from its own seed, so a run in lockstep is the same run flown alone: bit for bit when
stepped by its own Simulation, and with vectorised guidance as far as the ensemble's array
operations equal the single run's (tests/test_lockstep.py: 1e-9 m; to the bit on the paper's
scenarios). Costs: reports/benchmarks.md, "Lockstep 6-DOF".
"""

from __future__ import annotations

import operator
from collections.abc import Sequence

import numpy as np

from uavform.config.scenario import Scenario
from uavform.errors import UavformError
from uavform.guidance.inverse_map import flight_angles
from uavform.guidance.wind import GustField
from uavform.plants.base import PlantState
from uavform.plants.jsbsim.plant import JSBSimPlant, advance_plants, states_of
from uavform.setup import RunSetup, resolve
from uavform.sim.ensemble import EnsembleSimulation, unsupported
from uavform.sim.loop import RunResult, Simulation, simulate

VECTORISED_LEVEL = "jsbsim"


def _shape(setup: RunSetup) -> tuple:
    """What runs flown in lockstep must share: UAV count, guidance period, tick count."""
    return setup.scenario.n_uav, setup.dt, setup.n_ticks


def why_not_vectorised(setup: RunSetup) -> str | None:
    """Why runs of ``setup`` cannot share one vectorised guidance in lockstep (one line), or None."""
    if setup.level != VECTORISED_LEVEL:
        return f"level {setup.level} (lockstep vectorises the {VECTORISED_LEVEL} level; the idealized levels fly as ensembles)"
    return unsupported(setup.at_level("double-integrator"))


class _SixDofEnsemble(EnsembleSimulation):
    """The ensemble's loop (guidance, logging, collisions, ends: uavform.sim.ensemble) over K
    runs of JSBSim plants. The ensemble is built at the double integrator's level (its plant
    slot, which is handed the tick's accelerations) and its plant replaced: each run's
    JSBSimPlant, built and trimmed as the single run builds it, flies the tick's saturated
    (n, phi, T), and its state is the next tick's."""

    def __init__(self, setups: list[RunSetup]):
        self.six_dof = setups
        super().__init__([s.at_level("double-integrator") for s in setups])

    def reset(self) -> "_SixDofEnsemble":
        super().reset()
        first = self.six_dof[0]
        self.law = first.law.build(first.law_context)  # built for the level it flies
        self.plants = [JSBSimPlant(s.plant_spec, GustField(s.scenario.gust, s.scenario.n_uav, s.seed), s.seed)
                       for s in self.six_dof]
        self._states = [plant.state() for plant in self.plants]
        # each run's conversion factors of its read rows, (R, 13 n) flat: the live runs' are taken per tick
        self._si_factors = np.array([plant._raw_to_si_flat for plant in self.plants])
        self._p = np.stack([st.p for st in self._states])
        self._v = np.stack([st.v for st in self._states])
        self._angles = flight_angles(self._v)
        self._top_speed = self._angles[0].max(axis=1)
        self._extra_names = names = JSBSimPlant.extra_names
        ticks, R, n = self._n_ticks, self.R, self.n
        # every extra of every run side by side, (ticks, R, extra, n), each extra's history a view
        # of it: a tick logs the live runs' extras with one assignment
        extras_block = np.full((ticks, R, len(names), n), np.nan)
        for j, name in enumerate(names):
            self._hist[name] = extras_block[:, :, j]
        extras_of = operator.itemgetter(*names)
        saturate = self._saturate

        def saturate_and_log(raw):  # the tick's command, kept for the plants; the state's extras logged
            cmd = self._command = saturate(raw)
            self._command_runs = self._live.copy()
            k, live, states = self.k, self._live, self._states
            rows = slice(None) if len(live) == self.R else live  # every run flying: the whole row at once
            extras_block[k, rows] = [extras_of(states[r].extras) for r in live.tolist()]
            return cmd

        self._saturate = saturate_and_log
        return self

    def _advance_double_integrator(self, accel, t, dt):
        """The JSBSim plants of the live runs over the tick (the double integrator's slot)."""
        cmd, rows = self._command, self._command_runs
        live = self._live.tolist()
        plants = [self.plants[r] for r in live]
        if rows.tolist() == live:  # the command's rows are the live runs' (no run ended at this tick)
            n_g, phi, thrust = cmd.n_g, cmd.phi_rad, cmd.thrust_n
        else:
            at = {int(r): j for j, r in enumerate(rows)}
            i = [at[r] for r in live]
            n_g, phi, thrust = cmd.n_g[i], cmd.phi_rad[i], cmd.thrust_n[i]
        faults = advance_plants(plants, n_g, phi, thrust, t, dt)
        # every live run's state at once (each plant's own state() to the bit); the ensemble gets
        # (K, n, 3) copies, the states keep theirs
        factors = (self._si_factors if len(live) == self.R else self._si_factors[self._live]).reshape(-1)
        states, p, v = states_of(plants, factors)
        for r, state in zip(live, states):
            self._states[r] = state
        return p.copy(), v.copy(), faults

    def _deliver(self, r: int, result: RunResult, flown: str = "ensemble") -> None:
        setup = self.six_dof[r]
        if flown != "ensemble":  # the single-run path decides this run's outcome: at its own level
            result = simulate(setup.scenario, setup.level, setup.seed, setup=setup)
        result.level, result.setup = setup.level, setup
        super()._deliver(r, result, flown)


class Lockstep:
    """K runs of one shape, stepped tick by tick together (module docstring). ``vectorised``:
    one guidance for all runs (default: where :func:`why_not_vectorised` allows it)."""

    def __init__(self, setups: Sequence[RunSetup], vectorised: bool | None = None):
        setups = list(setups)
        if not setups:
            raise UavformError("Lockstep: no runs given (expected at least one RunSetup)")
        shape = _shape(setups[0])
        for k, setup in enumerate(setups):
            if _shape(setup) != shape:
                raise UavformError(
                    f"Lockstep: run {k} ({setup.source}) has (n_uav, dt, ticks) = {_shape(setup)}, "
                    f"expected {shape} as run 0: runs in lockstep share a shape")
        self.setups = setups
        self.why_not_vectorised = next((why for why in map(why_not_vectorised, setups) if why), None)
        if vectorised and self.why_not_vectorised:
            raise UavformError(f"Lockstep: the runs cannot share one vectorised guidance: {self.why_not_vectorised}")
        self.vectorised = self.why_not_vectorised is None if vectorised is None else bool(vectorised)
        self.ensemble = _SixDofEnsemble(setups) if self.vectorised else None
        self.sims = [] if self.vectorised else [Simulation(setup) for setup in setups]

    @classmethod
    def of_seeds(cls, scenario: Scenario, seeds: Sequence[int], level: str = "jsbsim",
                 vectorised: bool | None = None) -> "Lockstep":
        """The runs of ``scenario`` at ``level``, one per seed (resolved once, re-seeded)."""
        base = resolve(scenario, level)
        return cls([base.with_seed(int(seed)) for seed in seeds], vectorised)

    def __len__(self) -> int:
        return len(self.setups)

    @property
    def done(self) -> np.ndarray:
        """(K,) bool: the runs that have ended."""
        if self.ensemble is not None:
            return np.array([result is not None for result in self.ensemble.results])
        return np.array([sim.done for sim in self.sims])

    @property
    def t(self) -> float:
        """The time of the last tick any run logged, s (NaN before the first)."""
        if self.ensemble is not None:
            return self.ensemble.t
        times = [sim.t for sim in self.sims if sim.k >= 0]
        return max(times) if times else float("nan")

    @property
    def states(self) -> list[PlantState | None]:
        """Each run's current plant state (None for a run that ended before it was built)."""
        if self.ensemble is not None:
            return list(getattr(self.ensemble, "_states", [None] * len(self)))
        return [getattr(sim, "_state", None) for sim in self.sims]

    def reset(self) -> "Lockstep":
        """Build every run afresh (a run whose plant cannot be built is done at once)."""
        if self.ensemble is not None:
            self.ensemble.reset()
        for sim in self.sims:
            sim.reset()
        return self

    def step(self) -> bool:
        """Fly one guidance tick of every run not yet done; True when all are done."""
        if self.ensemble is not None:
            return self.ensemble.step()
        all_done = True
        for sim in self.sims:
            if not sim.done:
                all_done = sim.step() and all_done
        return all_done

    @property
    def results(self) -> list[RunResult | None]:
        """Each run's result (None while it is still flying)."""
        if self.ensemble is not None:
            return list(self.ensemble.results)
        return [sim.result for sim in self.sims]

    def run(self) -> list[RunResult]:
        """Fly every run to its end from a fresh :meth:`reset`; their results in order."""
        self.reset()
        while not self.step():
            pass
        return self.results
