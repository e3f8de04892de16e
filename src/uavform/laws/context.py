"""What a law is built with: :class:`LawContext`, the run's constants a law may read, frozen.

A law is built once per run as ``Class(context, params)``. The context holds what a law's
design needs and nothing of the run's machinery: the number of UAVs and the guidance period,
the graph's Laplacian, the formation offsets, the reference access, the radii, the control
limits, the airframe's point-mass constants and roll-in time, the level flown.

Laws written against the scenario (``Class(scenario, params)``, README "Fly your own law")
keep working: the context offers the scenario's own names with the same meaning
(``n_uav``, ``laplacian()``, ``offsets()``, ``reference_mask()``, ``obstacle_centers()``,
``obstacle_radii()``, ``sensor_range_m()``, ``uav_index()``, ``limits.to_control_limits()``,
``airframe.constants()`` and ``airframe.<field>``), and any other attribute of the scenario
(``weights``, ``readings``, ``reference``, ``obstacles``, ``timing``, ...) reads through to it
(``context.scenario``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from uavform.config.constants import AirframeConstants, ControlLimits


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


class AirframeView:
    """The scenario's ``airframe`` section as a law sees it: its fields, and ``constants()``
    the resolved point-mass constants (the scenario's where stated, else the airframe's)."""

    def __init__(self, section, constants: AirframeConstants):
        self._section, self._constants = section, constants

    def constants(self) -> AirframeConstants:
        """The point-mass constants the run flies."""
        return self._constants

    def __getattr__(self, name):
        if name.startswith("_"):  # never the section itself (a copy being built has none yet)
            raise AttributeError(name)
        return getattr(self._section, name)


@dataclass(frozen=True, eq=False)
class LawContext:
    """The constants of one run a law is built with (see the module docstring); frozen, its
    arrays read-only."""

    scenario: object  # the scenario as data (uavform.config.scenario.Scenario)
    level: str  # the fidelity level flown
    n: int  # number of UAVs
    dt: float  # guidance period, s: each command is held this long
    control_limits: ControlLimits  # T, n, phi limits the saturation applies (bank in rad)
    airframe_constants: AirframeConstants  # the point-mass constants of the inverse map
    graph_laplacian: np.ndarray = field(repr=False)  # (n,n) of the communication graph
    formation_offsets: np.ndarray = field(repr=False)  # (n,3) sigma_i, m
    reference_access: np.ndarray = field(repr=False)  # (n,) bool
    # the airframe's roll-in time at this level, s (0 for the idealized plants), computed on
    # first use: for another airframe than the uav20 it is a short JSBSim flight
    _roll_in: Callable[[], float] = field(default=lambda: 0.0, repr=False)
    # a mixed formation: each UAV's point-mass constants and control limits (empty: every UAV
    # flies the scenario's), and UAV i's roll-in time, computed on first use as the shared one
    uav_airframe_constants: tuple = ()
    uav_control_limits: tuple = field(default=(), repr=False)
    _uav_roll_in: Callable[[int], float] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, scenario, constants: AirframeConstants, level: str = "point-mass",
           roll_in: Callable[[], float] | None = None, uav_constants: tuple | None = None,
           uav_limits: tuple | None = None, uav_roll_in: Callable[[int], float] | None = None
           ) -> "LawContext":
        """The context of ``scenario`` at ``level`` with the resolved airframe ``constants``
        (a mixed formation's: ``uav_constants``, ``uav_limits`` and ``uav_roll_in(i)`` per UAV)."""
        sc = scenario
        access = sc.reference_mask()
        access.flags.writeable = False
        return cls(scenario=sc, level=level, n=sc.n_uav, dt=1.0 / sc.timing.guidance_rate_hz,
                   control_limits=sc.limits.to_control_limits(), airframe_constants=constants,
                   graph_laplacian=_frozen(sc.laplacian()), formation_offsets=_frozen(sc.offsets()),
                   reference_access=access, _roll_in=roll_in or (lambda: 0.0),
                   uav_airframe_constants=tuple(uav_constants or ()),
                   uav_control_limits=tuple(uav_limits or ()), _uav_roll_in=uav_roll_in)

    @property
    def mixed(self) -> bool:
        """Whether the UAVs fly airframes or limits of their own (a mixed formation)."""
        return bool(self.uav_airframe_constants or self.uav_control_limits)

    def constants_of(self, i: int) -> AirframeConstants:
        """UAV ``i``'s point-mass constants (:attr:`airframe_constants` unless mixed)."""
        return self.uav_airframe_constants[i] if self.uav_airframe_constants else self.airframe_constants

    def control_limits_of(self, i: int) -> ControlLimits:
        """UAV ``i``'s control limits (:attr:`control_limits` unless mixed)."""
        return self.uav_control_limits[i] if self.uav_control_limits else self.control_limits

    def roll_in_s_of(self, i: int) -> float:
        """UAV ``i``'s roll-in time at this level, s (:attr:`roll_in_s` unless mixed)."""
        if self._uav_roll_in is None:
            return self.roll_in_s
        cache = self.__dict__.setdefault("_uav_roll_in_s", {})
        if i not in cache:
            cache[i] = float(self._uav_roll_in(i))
        return cache[i]

    @property
    def roll_in_s(self) -> float:
        """The airframe's roll-in time at this level, s (0 where controls act at once)."""
        cache = self.__dict__
        if "_roll_in_s" not in cache:
            cache["_roll_in_s"] = float(self._roll_in())
        return cache["_roll_in_s"]

    @property
    def radii(self):
        """r, R, r_safe and the sensor range of the scenario (its ``radii`` section)."""
        return self.scenario.radii

    # --- the scenario's names, for laws written against it -------------------------------
    @property
    def n_uav(self) -> int:
        """The number of UAVs (the scenario's name for :attr:`n`)."""
        return self.n

    def laplacian(self) -> np.ndarray:
        """The graph's Laplacian (n, n) (read-only)."""
        return self.graph_laplacian

    def offsets(self) -> np.ndarray:
        """The formation offsets sigma (n, 3) m (read-only)."""
        return self.formation_offsets

    def reference_mask(self) -> np.ndarray:
        """(n,) bool: the UAVs with access to the reference (read-only)."""
        return self.reference_access

    @property
    def limits(self):
        """The scenario's ``limits`` section (``to_control_limits()``: :attr:`control_limits`)."""
        return self.scenario.limits

    @property
    def airframe(self) -> AirframeView:
        """The scenario's ``airframe`` section, ``constants()`` resolved."""
        return AirframeView(self.scenario.airframe, self.airframe_constants)

    def __getattr__(self, name):
        # only for names not defined here: the rest of the scenario, read through (never for
        # private names or before the fields exist, as while a copy is being built)
        if name.startswith("_") or "scenario" not in self.__dict__:
            raise AttributeError(name)
        return getattr(self.__dict__["scenario"], name)
