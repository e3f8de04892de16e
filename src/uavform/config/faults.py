"""The ``faults`` section of a scenario: timed physical and information faults in flight.

    faults:
      lost_uav: ignored_below        # or obstacle: do the others still avoid a lost UAV?
      events:
        - {at_s: 30.0, uav: 2, kind: motor_failure}                  # thrust to zero
        - {at_s: 30.0, uav: 2, kind: motor_failure, thrust_fraction: 0.4}
        - {at_s: 30.0, uav: 3, kind: surface_stuck, surface: aileron}  # at its current deflection
        - {at_s: 30.0, uav: 3, kind: surface_stuck, surface: elevator, deflection_deg: -2.0}
        - {at_s: 30.0, uav: 1, kind: uav_lost}
        - {at_s: 30.0, uav: 4, kind: navigation_outage, duration_s: 10.0}
        - {at_s: 30.0, kind: link_blackout, duration_s: 10.0}       # every UAV; or uav: 2

The shape is checked here (pydantic, one model per kind, unknown keys rejected); the checks
that need the rest of the scenario (the UAV exists, the event falls within the run, one
motor failure and one loss per UAV) are :func:`check_fault_events`, called by the scenario's
validation. What each event does at each level: sim/faults.py and docs/faults.md.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field

from uavform.errors import InputError

Time = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Duration = Annotated[float, Field(gt=0, allow_inf_nan=False)]
UavId = Annotated[int, Field(ge=0)]


class _Event(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

    at_s: Time  # when the fault happens, s from the start of the run


class MotorFailure(_Event):
    """The UAV's motor delivers ``thrust_fraction`` of what is commanded (0: none)."""

    kind: Literal["motor_failure"]
    uav: UavId
    thrust_fraction: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.0


class SurfaceStuck(_Event):
    """One control surface of the UAV stops moving, at its deflection at ``at_s`` or at
    ``deflection_deg`` (6-DOF only: the other levels have no surfaces)."""

    kind: Literal["surface_stuck"]
    uav: UavId
    surface: Literal["aileron", "elevator", "rudder"]
    deflection_deg: Annotated[float, Field(ge=-25, le=25, allow_inf_nan=False)] | None = None


class UavLost(_Event):
    """The UAV leaves the flight: its links fall silent, its guidance stops (motor off,
    wings level) and it comes down."""

    kind: Literal["uav_lost"]
    uav: UavId


class NavigationOutage(_Event):
    """The UAV's navigation gets no fix for ``duration_s``: it dead-reckons on its last one."""

    kind: Literal["navigation_outage"]
    uav: UavId
    duration_s: Duration


class LinkBlackout(_Event):
    """No message is delivered for ``duration_s``: to and from ``uav``, or on every link
    (the reference's too) when ``uav`` is absent."""

    kind: Literal["link_blackout"]
    uav: UavId | None = None
    duration_s: Duration


FaultEvent = Annotated[Union[MotorFailure, SurfaceStuck, UavLost, NavigationOutage, LinkBlackout],
                       Field(discriminator="kind")]
FAULT_KINDS = ("motor_failure", "surface_stuck", "uav_lost", "navigation_outage", "link_blackout")


class Faults(BaseModel):
    """What a run does on faults. ``on_collision: stop`` ends the run when a UAV enters a
    collision region (the paper's law is undefined inside); ``continue`` flies on, records
    every collision (sim/collisions.py) and holds the avoidance coefficient inside a region
    (laws/wang_xin_2013.py). ``events``: scripted faults in flight; ``lost_uav``: whether the
    others avoid a lost UAV (``ignored_below``: not once it is below every survivor by more
    than the collision distance 2r; ``obstacle``: always, like any object their sensors see)."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

    on_collision: Literal["stop", "continue"] = "stop"
    lost_uav: Literal["ignored_below", "obstacle"] = "ignored_below"
    events: list[FaultEvent] = []


def check_fault_events(faults: Faults, uav_ids: list[int], duration_s: float, source) -> None:
    """The checks that need the scenario: every event's UAV exists, it happens within the run,
    no UAV loses its motor or is lost twice."""
    once: set[tuple[str, int]] = set()
    for k, event in enumerate(faults.events):
        where = f"faults.events[{k}]"
        if event.uav is not None and event.uav not in uav_ids:
            raise InputError(source, f"{where}.uav", f"a UAV id from {sorted(uav_ids)} (got {event.uav})")
        if event.at_s >= duration_s:
            raise InputError(source, f"{where}.at_s",
                             f"a time within the run, below timing.duration_s = {duration_s} (got {event.at_s})")
        if event.kind in ("motor_failure", "uav_lost"):
            key = (event.kind, event.uav)
            if key in once:
                raise InputError(source, where, f"one {event.kind} per UAV (UAV {event.uav} has two)")
            once.add(key)
