"""The one small interface between the simulation loop and a fidelity level.

Each guidance tick the loop reads ``state()``, computes the law and the inverse map, and
calls ``advance(command, t, dt)``; the plant integrates over the tick at its own rate with
the command held (zero-order hold) and returns a :class:`Fault` if the run must end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass
class Command:
    """What guidance hands a plant for one tick (arrays over UAVs)."""

    accel: np.ndarray  # (n,3) law output U: the double integrator flies this directly
    n_g: np.ndarray  # (n,) saturated g-load
    phi_rad: np.ndarray  # (n,) saturated bank
    thrust_n: np.ndarray  # (n,) saturated thrust


@dataclass
class PlantState:
    """What a plant reports each tick: positions and velocities in the common frame, plus per-UAV values to log."""

    p: np.ndarray  # (n,3) position [north, east, up] in the common local frame, m
    v: np.ndarray  # (n,3) inertial velocity, m/s
    extras: dict[str, np.ndarray] = field(default_factory=dict)  # per-UAV values to log


@dataclass
class Fault:
    """Why a plant ends a run (or retires a UAV): the status, a reason, the time and the UAV's index."""

    status: str  # e.g. "ground_contact", "non_finite", "stall", "outside_model_data", "loss_of_control"
    reason: str
    time_s: float
    uav: int | None = None  # index of the UAV that tripped it


@runtime_checkable
class Plant(Protocol):
    """The interface every fidelity level implements, built as ``Plant(spec, wind, seed)``
    from a :class:`~uavform.plants.spec.PlantSpec`. The loop reads ``state()`` and calls
    ``advance(command, t, dt)`` each tick; the fault schedule (sim/faults.py) calls
    ``apply_fault`` and marks failed UAVs ``expendable``; a plant that lets an expendable UAV
    come down without ending the run keeps that UAV's :class:`Fault` in ``retired``.
    :func:`uavform.plant_checks.check_plant` checks a plant class against all of it."""

    level: str
    extra_names: tuple[str, ...]  # keys of PlantState.extras, fixed for the run
    expendable: np.ndarray  # (n,) bool, set by the fault schedule: a failed UAV whose ground contact retires it
    retired: list[Fault]  # the expendable UAVs that came down, in order (the run goes on)

    def state(self) -> PlantState:
        """The current state of every UAV."""
        ...

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        """Fly one guidance tick from ``t`` to ``t + dt`` with ``command`` held; a Fault if the run must end."""
        ...

    def apply_fault(self, event, i: int) -> tuple[bool, str]:
        """Apply a physical fault (``motor_failure``, ``surface_stuck``; uavform.config.faults)
        to UAV index ``i``: (whether this level represents it, its effect in words)."""
        ...


def kinematic_fault(p: np.ndarray, v: np.ndarray, t: float, uav_ids) -> Fault | None:
    """Faults every level shares: a non-finite state, or a UAV at or below the ground h = 0."""
    # A finite sum has only finite terms (a NaN or an infinity makes it non-finite; an overflow
    # of finite terms only takes the full test below), and the lowest h above 0 (NaN is not):
    # the common case in three reductions rather than six checks
    if math.isfinite(np.add.reduce(p, None) + np.add.reduce(v, None)) and np.minimum.reduce(p[:, 2], initial=math.inf) > 0.0:
        return None
    if np.isfinite(p).all() and np.isfinite(v).all() and (p[:, 2] > 0.0).all():
        return None
    finite = np.isfinite(p).all(axis=1) & np.isfinite(v).all(axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        return Fault("non_finite", f"UAV {uav_ids[i]} has a non-finite position or velocity", t, i)
    below = p[:, 2] <= 0.0
    if below.any():
        i = int(np.flatnonzero(below)[0])
        return Fault("ground_contact", f"UAV {uav_ids[i]} reached the ground (h = {p[i, 2]:.2f} m)", t, i)
    return None
