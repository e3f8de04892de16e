"""The escape bound: the largest miss distance any law could achieve against an object first
seen at a given range, from the aircraft's limits alone.

Geometry (the object's frame, planar): the UAV at the origin flies along +x at speed V; the
object's centre is at lateral offset d0 from its path and at centre distance D_s when the
UAV first sees it (D_s = sensor range + r_k, the paper's R + r_k), so X0 = sqrt(D_s^2 - d0^2)
ahead. Whatever a law commands, the aircraft can do no more than the extremal escape:

* turn at the largest lateral acceleration a level turn allows, a_max = g sqrt(n_e^2 - 1)
  with n_e = min(n_max, 1 / cos(phi_max)) (n cos(phi) = 1 holds the altitude);
* build that acceleration up over the roll-in time t_r at a constant rate (the airframe
  rolls and loads up in finite time; t_r = 0 is the paper's point mass, whose controls act
  at once);
* slow down as fast as it may, thrust at its minimum against the drag (66) of the turn
  (airspeed V - V_w), down to a speed floor: a slower aircraft turns on a tighter circle,
  radius V^2 / a.

The miss distance is the distance at the first instant the object is abeam (the line of
sight perpendicular to the velocity): the distance falls while the object is ahead, and
from abeam on the aircraft may fly straight and only open it. Both turn directions are
tried; the bound is the better one (away from the object's side, except for d0 = 0 where
they tie).

At constant speed the path is a clothoid (Fresnel integrals) joined to a circle of radius
V^2 / a_max: :func:`constant_speed_miss` is that closed form. :func:`escape_bound` integrates
the same manoeuvre with the speed loss (the point mass (3)-(4) in the horizontal plane, by
classical Runge-Kutta at a fixed step).

What it does not cover: escapes through altitude (a push-over at n = -1.5 g accelerates the
aircraft at 2.5 g toward the ground, more than the 1.73 g of a level turn at n = 2; a turn at
n = 2 and 80 deg of bank gives 1.97 g sideways): :func:`escape_bound_3d` is the bound over
every manoeuvre in three dimensions, with the ground as the only vertical limit (below); a
moving object (it holds for another UAV only in the frame where that UAV keeps its course);
an object seen late by a sensor slower than the guidance tick. It bounds what the plant allows, it is not a law: a law that is to reach
it must start the escape the instant the object is seen, in the right direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavform.errors import TrimError
from uavform.guidance.inverse_map import AirframeConstants, ControlLimits, drag, drag_coefficients
from uavform.plants.spec import airframe_constants

# The uav20 airframe at the 6-DOF level, fitted: the linear build-up of the lateral
# acceleration that moves the aircraft sideways as far as its bank and load-factor loops do
# after a step command at 57 m/s (docs/laws.md, "Roll-in time"; tests/test_escape.py).
UAV20_ROLL_IN_S = 0.65
# The same airframe channel by channel, for the 3-D bound: its load factor builds up over
# 0.3 s, its bank over 0.7 s (steps to a level turn, a descending turn, a push-over and a
# banked push-over at 58 m/s, each matched across the track within 1.5 m over 1.8 s;
# docs/laws.md, section 4b; tests/test_escape_bound_3d.py). A pull is faster than a roll.
UAV20_LOAD_ROLL_IN_S = 0.3
UAV20_BANK_ROLL_IN_S = 0.7


def level_turn_accel(limits: ControlLimits, g: float = 9.81) -> float:
    """The largest horizontal lateral acceleration [m/s^2] of a level turn within the limits."""
    n_eff = min(limits.n_g_max, 1.0 / math.cos(limits.bank_max_rad))
    return g * math.sqrt(max(n_eff * n_eff - 1.0, 0.0))


def turn_radius(speed: float, limits: ControlLimits, g: float = 9.81) -> float:
    """The tightest level-turn radius V^2 / a_max [m] at ``speed``."""
    return speed * speed / level_turn_accel(limits, g)


def _clothoid(speed, accel, roll_in_s, t):
    """(x, y, heading) at times t <= t_r of the constant-speed ramp turning toward -y."""
    from scipy.special import fresnel  # noqa: PLC0415 (scipy costs ~0.3 s of every command's start-up)

    k = accel / (2.0 * speed * roll_in_s)  # heading lost: k t^2
    scale = math.sqrt(math.pi / (2.0 * k))
    s_f, c_f = fresnel(np.asarray(t, dtype=float) / scale)
    return speed * scale * c_f, -speed * scale * s_f, -k * np.square(t)


def turn_path(speed: float, lateral_accel: float, roll_in_s: float, t) -> np.ndarray:
    """Positions (len(t), 2) of the constant-speed escape from the origin along +x, turning
    toward -y: the lateral acceleration ramps from 0 to ``lateral_accel`` over ``roll_in_s``
    (a clothoid), then holds (a circle of radius V^2 / a)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    v, a, tr = float(speed), float(lateral_accel), float(roll_in_s)
    out = np.empty((len(t), 2))
    ramp = t < tr
    if tr > 0:
        x, y, _ = _clothoid(v, a, tr, t[ramp])
        out[ramp, 0], out[ramp, 1] = x, y
        x1, y1, psi1 = (float(c) for c in _clothoid(v, a, tr, tr))
    else:
        x1, y1, psi1 = 0.0, 0.0, 0.0
    rho = v * v / a
    # centre on the right of the velocity (cos psi, sin psi); the angle turned is rate V / rho
    cx, cy = x1 + rho * math.sin(psi1), y1 - rho * math.cos(psi1)
    psi = psi1 - (t[~ramp] - tr) * v / rho
    out[~ramp, 0] = cx - rho * np.sin(psi)
    out[~ramp, 1] = cy + rho * np.cos(psi)
    return out


def _object_ahead(offset_m: float, start_distance_m: float) -> tuple[float, float]:
    return math.sqrt(max(start_distance_m**2 - offset_m**2, 0.0)), offset_m


def constant_speed_miss(speed: float, offset_m: float, start_distance_m: float, lateral_accel: float,
                        roll_in_s: float = 0.0) -> float:
    """Closed form: the miss distance [m] of the constant-speed escape (turn toward -y) from
    an object at lateral offset ``offset_m`` (+y positive) first seen at centre distance
    ``start_distance_m``. With ``roll_in_s = 0`` and the object dead ahead this is
    sqrt(X0^2 + rho^2) - rho, rho = V^2 / a."""
    if abs(offset_m) >= start_distance_m:
        return abs(offset_m)  # never seen: the straight path's closest approach
    ox, oy = _object_ahead(offset_m, start_distance_m)
    v, a, tr = float(speed), float(lateral_accel), float(roll_in_s)
    if tr > 0:
        def along(t):  # line of sight . velocity: > 0 while the object is ahead
            x, y, psi = _clothoid(v, a, tr, np.array([t]))
            return float((ox - x[0]) * math.cos(psi[0]) + (oy - y[0]) * math.sin(psi[0]))
        if along(tr) <= 0.0:  # abeam during the roll-in
            from scipy.optimize import brentq  # noqa: PLC0415 (scipy costs ~0.3 s of start-up; only a miss during the roll-in)

            t_abeam = brentq(along, 0.0, tr, xtol=1e-12)
            x, y, _ = _clothoid(v, a, tr, np.array([t_abeam]))
            return float(math.hypot(ox - x[0], oy - y[0]))
        x1, y1, psi1 = (float(c) for c in _clothoid(v, a, tr, tr))
    else:
        x1, y1, psi1 = 0.0, 0.0, 0.0
    rho = v * v / a
    cx, cy = x1 + rho * math.sin(psi1), y1 - rho * math.cos(psi1)
    # on the circle the object is abeam where the radius points at it: the closest point
    return abs(math.hypot(ox - cx, oy - cy) - rho)


@dataclass(frozen=True)
class EscapeBound:
    """The extremal escape from one encounter."""

    miss_m: float  # the largest centre distance at closest approach any law could reach
    turn: str  # "away" (from the object's side) or "toward"; "none" when never seen
    speed_at_abeam_mps: float
    time_to_abeam_s: float

    def clearance(self, collision_distance_m: float) -> float:
        """Miss distance beyond the collision region r + r_k [m] (negative: no escape)."""
        return self.miss_m - collision_distance_m

    def survivable(self, collision_distance_m: float) -> bool:
        """Whether some law could keep out of the collision region."""
        return self.miss_m > collision_distance_m


# The integration step of the escape with its speed loss [s]: classical Runge-Kutta on a path
# that turns at most 0.3 rad/s is exact to far below a millimetre at this step (against the
# closed form, tests/test_escape_bound.py). Fixed steps rather than scipy.integrate: the
# integration is a few milliseconds, and importing scipy.integrate cost half a second of
# every comparison report.
ESCAPE_STEP_S = 0.005


def _integrate(speed, ox, oy, accel, roll_in_s, limits, airframe, wind_along, speed_floor):
    """Miss distance of the escape turning toward -y, with the speed loss, integrated: (miss,
    speed and time when the object comes abeam)."""
    m, g = airframe.mass_kg, airframe.g_mps2
    c0, c1 = drag_coefficients(airframe)
    thrust_min, thrust_max = limits.thrust_min_n, limits.thrust_max_n

    # The rates of one Runge-Kutta stage, written out: the same operations in the same order as
    # (v cos psi, v sin psi, (T - D) / m, -a / v) with D of (66), without a call per stage (the
    # bound is a few hundred steps of pure Python). The lift term c1 (1 + (a/g)^2) is formed once
    # per lateral acceleration: once per step at most (k2 and k3 share their time).
    def lift_term(t):
        a = accel if roll_in_s <= 0 else accel * min(1.0, t / roll_in_s)
        return a, c1 * (1.0 + (a / g) ** 2)

    held = lift_term(0.0) if roll_in_s <= 0 else None

    def dv(v, q):
        va2 = (v - wind_along) ** 2
        d = c0 * va2 + q / va2 if va2 > 0 else math.inf  # (66) in a level turn
        thrust = thrust_min if v > speed_floor else min(max(d, thrust_min), thrust_max)
        return (thrust - d) / m

    def step(t, state, h):  # one classical Runge-Kutta step; x and y do not feed back
        x, y, v, psi = state
        a1, q1 = held or lift_term(t)
        a2, q2 = held or lift_term(t + h / 2)
        a4, q4 = held or lift_term(t + h)
        half = h / 2
        v1, p1 = dv(v, q1), -a1 / v
        w2 = v + half * v1
        s2 = psi + half * p1
        v2, p2 = dv(w2, q2), -a2 / w2
        w3 = v + half * v2
        s3 = psi + half * p2
        v3, p3 = dv(w3, q2), -a2 / w3
        w4 = v + h * v3
        s4 = psi + h * p3
        v4, p4 = dv(w4, q4), -a4 / w4
        sixth = h / 6
        cos_, sin_ = math.cos, math.sin
        return (x + sixth * (v * cos_(psi) + 2 * (w2 * cos_(s2)) + 2 * (w3 * cos_(s3)) + w4 * cos_(s4)),
                y + sixth * (v * sin_(psi) + 2 * (w2 * sin_(s2)) + 2 * (w3 * sin_(s3)) + w4 * sin_(s4)),
                v + sixth * (v1 + 2 * v2 + 2 * v3 + v4), psi + sixth * (p1 + 2 * p2 + 2 * p3 + p4))

    def ahead(state):  # line of sight . velocity: > 0 while the object is ahead
        return (ox - state[0]) * math.cos(state[3]) + (oy - state[1]) * math.sin(state[3])

    def until(reached, t, state, h):  # the shortest step within h after which reached(state) holds
        lo, hi = 0.0, h
        while hi - lo > 1e-12:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if reached(step(t, state, mid)) else (mid, hi)
        return hi

    t, state = 0.0, (0.0, 0.0, float(speed), 0.0)
    t_end = 4.0 * math.hypot(ox, oy) / speed + 10.0
    while t < t_end:
        # a step ends where the lateral acceleration stops growing and where the thrust
        # switches to holding the speed floor: the rates jump there
        h = min(ESCAPE_STEP_S, roll_in_s - t) if t < roll_in_s else ESCAPE_STEP_S
        after = step(t, state, h)
        if state[2] > speed_floor >= after[2]:
            h = until(lambda s: s[2] <= speed_floor, t, state, h)
            after = step(t, state, h)
        if ahead(after) <= 0.0:  # abeam within this step
            h = until(lambda s: ahead(s) <= 0.0, t, state, h)
            x, y, v, _ = step(t, state, h)
            return math.hypot(ox - x, oy - y), float(v), t + h
        t, state = (roll_in_s if t + h >= roll_in_s > t else t + h), after
    raise RuntimeError("the escape never brought the object abeam")


def escape_bound(speed: float, offset_m: float, start_distance_m: float, limits: ControlLimits | None = None,
                 airframe: AirframeConstants | None = None, roll_in_s: float = 0.0, wind_along: float = 0.0,
                 speed_floor_mps: float = 0.0) -> EscapeBound:
    """The largest miss distance [m] any law could achieve: the UAV at ground speed ``speed``
    sees, at centre distance ``start_distance_m``, a fixed object whose centre is
    ``offset_m`` off its straight path; the extremal escape (module docstring) within
    ``limits`` and ``airframe``, building its turn up over ``roll_in_s``, braking with the
    minimum thrust to ``speed_floor_mps``, against the along-track wind ``wind_along``."""
    limits = limits or ControlLimits()
    airframe = airframe or AirframeConstants()
    if abs(offset_m) >= start_distance_m:
        return EscapeBound(abs(offset_m), "none", speed, math.nan)
    ox, oy = _object_ahead(abs(offset_m), start_distance_m)  # the object on the +y side
    accel = level_turn_accel(limits, airframe.g_mps2)
    best = None
    for turn, side in (("away", oy), ("toward", -oy)):  # turning toward -y: away from +y
        miss, v, t = _integrate(speed, ox, side, accel, roll_in_s, limits, airframe, wind_along, speed_floor_mps)
        if best is None or miss > best.miss_m + 1e-9:
            best = EscapeBound(miss, turn, v, t)
    return best


@dataclass(frozen=True)
class Encounter:
    """A UAV's first sight of an obstacle in a flown history, in the terms of the bound."""

    time_s: float
    speed_mps: float  # horizontal ground speed
    offset_m: float  # lateral offset of the obstacle's centre from the UAV's straight path (+: left)
    start_distance_m: float  # horizontal centre distance at first sight
    vertical_offset_m: float  # obstacle centre height minus the UAV's
    wind_along_mps: float
    altitude_m: float = math.inf  # the UAV's altitude above the ground
    gamma_rad: float = 0.0  # its flight-path angle


def first_sight(history: dict, scenario, uav: int, obstacle: int) -> Encounter | None:
    """The encounter of UAV index ``uav`` with obstacle index ``obstacle`` at the first tick
    it saw it (``in_detection``); None if it never did."""
    column = scenario.n_uav + obstacle
    seen = np.flatnonzero(history["in_detection"][:, uav, column])
    if not len(seen):
        return None
    k = int(seen[0])
    p, v = history["p"][k, uav], history["v"][k, uav]
    rel = np.asarray(scenario.obstacles[obstacle].center_m, dtype=float) - p
    speed = float(math.hypot(v[0], v[1]))
    u = v[:2] / speed
    return Encounter(float(history["t"][k]), speed, float(rel[0] * -u[1] + rel[1] * u[0]),
                     float(math.hypot(rel[0], rel[1])), float(rel[2]), float(history["wind_along"][k, uav]),
                     float(p[2]), float(math.atan2(v[2], speed)))


def _horizontal(scenario) -> bool:
    return scenario.readings.avoidance_distance == "horizontal"


def bound_for(encounter: Encounter, scenario, roll_in_s: float = 0.0, speed_floor_mps: float = 0.0) -> EscapeBound:
    """The planar :func:`escape_bound` of a flown encounter with the scenario's limits and
    airframe, in the reading's distance: the altitude held, the obstacle's vertical offset adds
    to the miss under the ``3d`` reading (a ball); under ``horizontal`` (a cylinder) it does not."""
    e = encounter
    b = escape_bound(e.speed_mps, e.offset_m, e.start_distance_m, scenario.limits.to_control_limits(),
                     airframe_constants(scenario.airframe), roll_in_s, e.wind_along_mps, speed_floor_mps)
    miss = b.miss_m if _horizontal(scenario) else math.hypot(b.miss_m, e.vertical_offset_m)
    return EscapeBound(float(miss), b.turn, b.speed_at_abeam_mps, b.time_to_abeam_s)


# The lowest altitude the 3-D bound lets an escape reach [m]: the ground itself, the only
# vertical limit the scenarios state (docs/laws.md, "The escape bound in three dimensions").
ESCAPE_MIN_ALTITUDE_M = 0.0


def bound_for_3d(encounter: Encounter, scenario, roll_in_s: float = 0.0, speed_floor_mps: float = 0.0,
                 min_altitude_m: float = ESCAPE_MIN_ALTITUDE_M, load_roll_in_s: float | None = None) -> EscapeBound3D:
    """:func:`escape_bound_3d` of a flown encounter with the scenario's limits, airframe and
    reading (ball under ``3d``, cylinder under ``horizontal``), from the UAV's altitude down
    to ``min_altitude_m``; ``roll_in_s``, ``load_roll_in_s`` as :func:`roll_in_3d_for` gives."""
    e = encounter
    return escape_bound_3d(e.speed_mps / math.cos(e.gamma_rad), e.offset_m, e.start_distance_m, e.vertical_offset_m,
                           scenario.limits.to_control_limits(), airframe_constants(scenario.airframe), roll_in_s,
                           e.wind_along_mps, speed_floor_mps, e.altitude_m, min_altitude_m, _horizontal(scenario),
                           e.gamma_rad, load_roll_in_s)


def bound_for_3d_many(items, speed_floor_mps: float = 0.0,
                      min_altitude_m: float = ESCAPE_MIN_ALTITUDE_M) -> list[EscapeBound3D]:
    """:func:`bound_for_3d` of many flown encounters at once: ``items`` is a sequence of
    (encounter, scenario, roll_in_s, load_roll_in_s), the scenario as the encounter's UAV flies
    it (``Scenario.as_flown_by``) and its roll-ins (:func:`roll_in_3d_for`). Encounters that
    share limits, airframe, roll-ins and reading, from one run or from many, are integrated in
    one batch (:func:`escape_bounds_3d`): the more of them, the less each costs. The bounds in
    the items' order, each the one-encounter form's to the bit."""
    groups: dict[tuple, list[int]] = {}
    shared = []
    for j, (_, scenario, roll_in_s, load_roll_in_s) in enumerate(items):
        key = (scenario.limits.to_control_limits(), airframe_constants(scenario.airframe), float(roll_in_s),
               None if load_roll_in_s is None else float(load_roll_in_s), _horizontal(scenario))
        if key not in groups:
            groups[key] = []
            shared.append(key)
        groups[key].append(j)
    out: list[EscapeBound3D | None] = [None] * len(items)
    for key in shared:
        limits, airframe, roll_in_s, load_roll_in_s, horizontal = key
        members = [items[j][0] for j in groups[key]]
        bounds = escape_bounds_3d([e.speed_mps / math.cos(e.gamma_rad) for e in members],
                                  [e.offset_m for e in members], [e.start_distance_m for e in members],
                                  [e.vertical_offset_m for e in members], limits, airframe, roll_in_s,
                                  [e.wind_along_mps for e in members], speed_floor_mps,
                                  [e.altitude_m for e in members], min_altitude_m, horizontal,
                                  [e.gamma_rad for e in members], load_roll_in_s)
        for j, b in zip(groups[key], bounds):
            out[j] = b
    return out


def roll_in_3d_for(scenario, level: str) -> tuple[float, float | None]:
    """(bank roll-in, load-factor roll-in or None) of ``level`` for the 3-D bound: none for the
    idealized plants; the uav20's two channels at the 6-DOF level; for another airframe its
    fitted level-turn roll-in (:func:`fitted_roll_in`) for the lift as a whole."""
    if level != "jsbsim":
        return 0.0, None
    airframe = scenario.airframe
    if airframe.jsbsim == "uav20" and not airframe.params:
        return UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S
    return fitted_roll_in(scenario), None


def fitted_roll_in(scenario, speed: float = 57.0, seconds: float = 3.0) -> float:
    """The roll-in time [s] of the scenario's 6-DOF airframe: it flies alone, level at ``speed``,
    a step to the limits' level turn (thrust holding the speed), and the linear build-up whose
    constant-speed path (:func:`turn_path`) matches its sideways path best is returned (to
    0.01 s). For the uav20 at 57 m/s this is ``UAV20_ROLL_IN_S``. An airframe that cannot fly
    ``speed`` level (the aerosonde: its propeller holds about 32 m/s) is flown at the scenario's
    reference speed instead."""
    try:
        return _fitted_roll_in(scenario, speed, seconds)
    except TrimError:
        reference = float(np.linalg.norm(scenario.reference.velocity_mps))
        if reference == speed:
            raise
        return _fitted_roll_in(scenario, reference, seconds)


def _fitted_roll_in(scenario, speed: float, seconds: float) -> float:
    from uavform.config.scenario import scenario_from_dict  # noqa: PLC0415 (a JSBSim flight: only on demand)
    from uavform.guidance.wind import GustField  # noqa: PLC0415 (a JSBSim flight: only on demand)
    from uavform.plants import make_plant  # noqa: PLC0415 (a JSBSim flight: only on demand)
    from uavform.plants.base import Command  # noqa: PLC0415 (a JSBSim flight: only on demand)

    data = scenario.to_dict()
    h = data["reference"]["start_m"][2]
    data.update(uavs=[{"id": 1, "position_m": [0.0, 0.0, h], "speed_mps": speed}], graph={"edges": []},
                formation_offsets_m=[[0.0, 0.0, 0.0]], obstacles=[], communication={"enabled": False},
                sensing={"enabled": False}, reference={"start_m": [0.0, 0.0, h], "velocity_mps": [speed, 0.0, 0.0],
                                                       "access": [1]})
    data["gust"] = {**data["gust"], "enabled": False}
    data.pop("turbulence", None)  # the default: none
    data.pop("formation", None)
    alone = scenario_from_dict(data, "<roll-in>")
    limits, af = alone.limits.to_control_limits(), airframe_constants(alone.airframe)
    accel = level_turn_accel(limits, af.g_mps2)
    n_g, bank = math.hypot(1.0, accel / af.g_mps2), -math.atan(accel / af.g_mps2)
    plant = make_plant("jsbsim", alone, GustField(alone.gust, 1, 0), 0)
    dt = 1.0 / alone.timing.guidance_rate_hz
    ticks = int(round(seconds / dt)) + 1
    ys = []
    for k in range(ticks):
        state = plant.state()
        ys.append(state.p[0, 1])
        thrust = float(drag(np.array([np.linalg.norm(state.v[0])]), np.array([n_g]), af)[0])
        plant.advance(Command(np.zeros((1, 3)), np.array([n_g]), np.array([bank]), np.array([thrust])), k * dt, dt)
    t = np.arange(ticks) * dt
    candidates = np.round(np.arange(0.0, 2.0, 0.01), 2)
    errors = [np.abs(turn_path(speed, accel, tr, t)[:, 1] - np.array(ys)).max() for tr in candidates]
    return float(candidates[int(np.argmin(errors))])


def roll_in_for(scenario, level: str) -> float:
    """The roll-in time of ``level`` for ``scenario``: none for the idealized plants, whose
    controls act at once; for the 6-DOF level the uav20's, or the fitted one of another
    airframe (:func:`fitted_roll_in`, a short JSBSim flight)."""
    if level != "jsbsim":
        return 0.0
    airframe = scenario.airframe
    if airframe.jsbsim == "uav20" and not airframe.params:
        return UAV20_ROLL_IN_S
    return fitted_roll_in(scenario)


# --- The bound in three dimensions -----------------------------------------------------------
#
# The aircraft's acceleration is ((T - D)/m) e_V + L - g z, with the lift L = g n (cos(phi) e_gamma
# + sin(phi) e_chi) normal to the velocity (the point mass (4)); the controls (n, phi, T) may
# follow any time history within the limits. Pontryagin's principle for "largest distance at the
# closest approach" (docs/laws.md, section 4b) gives, while the
# state constraint (the ground) is inactive and the speed's influence on the costate is
# neglected, a costate on the velocity along a fixed inertial direction w (the direction of the
# miss at the closest approach), so the optimal lift maximises w.L over the admissible lift set,
# with the thrust at its minimum: a two-parameter family (the elevation beta of w in the plane
# normal to the first-sight velocity, and the side), searched exhaustively on a grid and
# refined. The level turn of the planar bound is added as its own candidate. The roll-in is the
# planar bound's linear build-up generalised as a linear system: the lift is the moving average
# of the commanded lift over the last t_r (a step becomes a ramp over t_r whatever its size, as
# the planar bound's level turn does), or the load factor and the bank each the moving average
# of its command over its own time (an airframe that pulls faster than it rolls: the uav20).

# Integration step of the 3-D bound [s]: RK4 with the lift piecewise linear over a step; the
# closest approach is taken on the straight segment of each step. Against a quarter of it the
# bound moves by under 0.1 m (the pull-out starts at a step: tests/test_escape_bound_3d.py).
ESCAPE_3D_STEP_S = 0.02
# ... and once every candidate is past its closest approach, holding its pull-out: only the
# altitude is left to check, on a smooth arc.
ESCAPE_3D_COAST_STEP_S = 0.05
# The search over the elevation beta of the escape direction [deg]: a grid (coarser on the
# side toward the object, which never wins but near a tie), then one finer batch around the
# best (the bound is smooth in beta; tests/test_escape_bound_3d.py checks it against a direct
# optimiser of piecewise-constant controls).
ESCAPE_3D_BETA_AWAY_DEG = tuple(float(b) for b in np.arange(-60.0, 90.01, 5.0))
ESCAPE_3D_BETA_TOWARD_DEG = tuple(float(b) for b in np.arange(-60.0, 90.01, 15.0))
ESCAPE_3D_REFINE_DEG = (-2.5, -1.25, 1.25, 2.5)


@dataclass(frozen=True)
class EscapeBound3D:
    """The extremal escape from one encounter in three dimensions."""

    miss_m: float  # the largest distance at closest approach any law could reach (3-D, or horizontal)
    manoeuvre: str  # "level", "descending" (n > 0, sinking), "push-over" (n < 0), "climbing"; "none": never seen
    turn: str  # "away" (from the object's side) or "toward"; "none" when never seen
    elevation_deg: float  # beta: the escape direction below the horizontal (nan: the level turn)
    load_factor: float  # the first commanded load factor n
    bank_deg: float  # the magnitude of the first commanded bank
    lowest_altitude_m: float  # the lowest altitude the extremal reaches (nan: altitude not given)
    time_to_closest_s: float
    planar_miss_m: float  # the planar (level-turn) bound of the same encounter, same reading
    pull_out_factor: float = 1.0  # the extremal's pull-out trigger (pull_out_height's factor)

    def clearance(self, collision_distance_m: float) -> float:
        """Miss distance beyond the collision region r + r_k [m] (negative: no escape)."""
        return self.miss_m - collision_distance_m

    def survivable(self, collision_distance_m: float) -> bool:
        """Whether some law could keep out of the collision region."""
        return self.miss_m > collision_distance_m


def lift_toward(w_chi, w_gamma, limits: ControlLimits, g: float):
    """The admissible lift (L_chi, L_gamma) [m/s^2] maximising w.L for the direction w (its
    components on e_chi, e_gamma), and the (n, phi) that give it."""
    # lift up the e_gamma side (n > 0 best) or down (n < 0 best): both at once, on two rows
    w_chi, w_gamma = np.asarray(w_chi, dtype=float), np.asarray(w_gamma, dtype=float)
    phi = np.arctan2(np.stack([w_chi, -w_chi]), np.stack([w_gamma, -w_gamma]))
    phi = np.minimum(np.maximum(phi, -limits.bank_max_rad), limits.bank_max_rad)
    sin_phi, cos_phi = np.sin(phi), np.cos(phi)
    c = w_gamma * cos_phi + w_chi * sin_phi
    n = np.where(c >= 0, limits.n_g_max, limits.n_g_min)
    reach = n * c
    first = reach[0] >= reach[1]
    n, phi = np.where(first, n[0], n[1]), np.where(first, phi[0], phi[1])
    gn = g * n
    return gn * np.where(first, sin_phi[0], sin_phi[1]), gn * np.where(first, cos_phi[0], cos_phi[1]), n, phi


# Height kept in hand by the pull-out [m]: the bound's, and a law's flying the extremal at a
# 20 Hz guidance tick, which starts its pull-out up to a tick later than the bound's
# integration (at 60 m/s in a 45 deg dive, 2 m of height).
PULL_OUT_MARGIN_M = 0.5
LAW_PULL_OUT_MARGIN_M = 3.0
# The pull-out starts where the altitude left is this fraction of pull_out_height's estimate:
# the bound tries each (the estimate is conservative; a trigger too late is caught by the
# altitude check of the flown path and the candidate dropped).
PULL_OUT_FACTORS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3)


def pull_out_height(speed, gamma, roll_in_s, limits: ControlLimits, g: float, factor: float = 1.0,
                    margin_m: float = PULL_OUT_MARGIN_M):
    """A conservative altitude [m] a wings-level pull-up at n_max needs from a descent at
    flight-path angle ``gamma`` < 0: the sink while the lift builds up to (0, g n_max) over
    the roll-in, then the arc at the least vertical acceleration g (n_max - 1), at a speed
    raised by what the descent can add (10 %), scaled by ``factor``, plus ``margin_m``."""
    return _pull_out(speed, np.sin(gamma), np.cos(np.minimum(gamma, 0.0)), roll_in_s, limits, g, factor, margin_m)


def _pull_out(speed, sin_gamma, cos_low, roll_in_s, limits: ControlLimits, g: float, factor, margin_m):
    """:func:`pull_out_height` from sin(gamma) and cos(min(gamma, 0)), which the 3-D
    integration has at hand."""
    sink = np.maximum(-sin_gamma, 0.0) * speed
    tau = roll_in_s
    v_arc = 1.1 * speed
    arc = v_arc * v_arc * (1.0 - cos_low) / (g * max(limits.n_g_max - 1.0, 1e-3))
    return factor * (1.2 * (sink * tau + 0.5 * g * tau * tau) + 1.1 * arc) + margin_m


def _fly_3d(speed, gamma0, obj, side, beta, level, limits, airframe, roll_in_s, wind_along, speed_floor,
            altitude, min_altitude, horizontal, factor=None, load_roll_in_s=None):
    """Fly the candidate escapes (arrays ``side`` (+1: toward +y), ``beta`` [rad], ``level``
    (bool), ``factor`` of the pull-out trigger) from first sight, vectorised: (miss, lowest
    altitude, time of the closest approach, first n, first phi, ground violated). The lift is
    the moving average of the commanded lift over ``roll_in_s``, or with ``load_roll_in_s``
    the load factor and the bank each the moving average of its command over its own time.
    One encounter's candidates: :func:`_fly_3d_many` with one encounter."""
    k = len(side)
    return _fly_3d_many(np.zeros(k, dtype=int), np.array([float(speed)]), np.array([float(gamma0)]),
                        np.asarray(obj, dtype=float).reshape(1, 3), np.array([float(altitude)]),
                        np.array([float(wind_along)]), np.asarray(side, dtype=float), np.asarray(beta, dtype=float),
                        np.asarray(level, dtype=bool), np.ones(k) if factor is None else np.asarray(factor, dtype=float),
                        limits, airframe, roll_in_s, speed_floor, min_altitude, horizontal, load_roll_in_s)


def _fly_3d_many(enc, speed, gamma0, obj, altitude, wind_along, side, beta, level, factor, limits, airframe,
                 roll_in_s, speed_floor, min_altitude, horizontal, load_roll_in_s=None):
    """:func:`_fly_3d` for the candidates of many encounters at once: candidate j flies from
    encounter ``enc[j]``'s first sight (``speed``, ``gamma0``, ``obj`` (E, 3), ``altitude``,
    ``wind_along``: one entry per encounter), with the limits, airframe, roll-in, speed floor,
    floor altitude and reading that all of them share. Each candidate's arithmetic is the
    same, operation for operation, whatever else is flown beside it, so a batch returns what
    each encounter flown alone returns, to the bit (tests/test_escape_bound_3d.py); what
    couples candidates (the step lengthened once all are past their closest approach, a
    candidate closer than a finished one dropped, the end of the time span) is per encounter.

    Why it is laid out so: the cost is numpy's per-call overhead on short arrays, times the
    steps, so the state is one (6, K) array (one call per RK4 stage, not six), the sines and
    cosines of (gamma, chi) are taken once per state on both rows and reused by the rates,
    the lift and the pull-out test, a lift held over the step has its drag term formed once,
    candidates that differ only in their pull-out trigger share a row until it fires, and a
    finished row leaves the arrays."""
    g, m = airframe.g_mps2, airframe.mass_kg
    c0, c1 = drag_coefficients(airframe)
    k = len(side)
    n_enc = len(speed)
    a_lvl = level_turn_accel(limits, g)
    n_max, thrust_min, thrust_max = limits.n_g_max, limits.thrust_min_n, limits.thrust_max_n
    channels = load_roll_in_s is not None
    if channels:
        step = ESCAPE_3D_STEP_S
        lag, lag_n, lag_phi = 0, max(int(round(load_roll_in_s / step)), 1), max(int(round(roll_in_s / step)), 1)
    else:
        step = roll_in_s / math.ceil(roll_in_s / ESCAPE_3D_STEP_S) if roll_in_s > 0 else ESCAPE_3D_STEP_S
        lag = int(round(roll_in_s / step))  # the moving average's length in steps
    lag_max = max(lag_n, lag_phi) if channels else lag
    dims = 2 if horizontal else 3  # the distance's components: a cylinder's axis has no height
    gg = g * g
    # per encounter
    ground_e = np.isfinite(altitude)
    h0_e = np.where(ground_e, altitude, 0.0)
    t_end = np.array([4.0 * float(np.linalg.norm(obj[e, :2])) / float(speed[e]) + 10.0 for e in range(n_enc)])
    trim_e = np.array([math.cos(float(g0)) for g0 in gamma0])  # n of the trimmed glide before sight
    t_e, floor_e = np.zeros(n_enc), np.full(n_enc, -np.inf)
    # The working rows: candidates that differ only in their pull-out trigger fly the same path
    # until one of them pulls out (the trigger is their only difference), so they share a row
    # until then; ``member`` is each candidate's row. A row that reaches the end leaves.
    bits = np.asarray(beta, dtype=float).view(np.int64)  # (bit for bit: -0.0 is not 0.0 here)
    _, first_of, member = np.unique(np.stack([np.asarray(enc, dtype=np.int64),
                                              np.asarray(side, dtype=float).view(np.int64), bits,
                                              np.asarray(level, dtype=np.int64)]), axis=1, return_index=True,
                                    return_inverse=True)
    member, pending = member.ravel(), np.ones(k, dtype=bool)
    side, beta, level = side[first_of], beta[first_of], level[first_of]
    rows = np.asarray(enc, dtype=int)[first_of]
    k = len(first_of)
    s = np.zeros((6, k))  # x, y, h, v, gamma, chi
    s[3], s[4] = speed[rows], gamma0[rows]
    l_chi, l_gam = np.zeros(k), (g * trim_e)[rows]  # trimmed, wings level
    w_y, w_z = side * np.cos(beta), -np.sin(beta)  # the escape direction (0, w_y, w_z)
    side_a = side * a_lvl
    mode = np.where(level, 1, 0)  # 0 directed, 1 level turn, 2 pull-out, 3 fly on (after abeam)
    ground, h0, wind, target = ground_e[rows], h0_e[rows], wind_along[rows], obj[rows].T[:dims].copy()
    any_ground = bool(ground.any())
    miss, lowest = np.full(k, np.inf), h0.copy()
    t_close, violated, since3 = np.zeros(k), np.zeros(k, dtype=bool), np.zeros(k, dtype=int)
    n_cand = len(member)
    out = [np.full(n_cand, np.inf), np.zeros(n_cand), np.zeros(n_cand), np.full(n_cand, np.nan),
           np.full(n_cand, np.nan), np.zeros(n_cand, dtype=bool)]
    ring = 0  # the moving averages' windows, oldest at ``ring`` (modulo their length)
    if channels:  # (n, phi) commanded over the last t_n, t_phi (trim before sight)
        n_avg, phi_avg = trim_e[rows].copy(), np.zeros(k)
        n_hist, phi_hist = np.tile(n_avg, (lag_n, 1)), np.zeros((lag_phi, k))
    elif lag:  # the lift commanded over the last t_r (trim before sight)
        c_hist, g_hist = np.zeros((lag, k)), np.tile(l_gam, (lag, 1))
    sn, cs = np.sin(s[4:6]), np.cos(s[4:6])  # (sin gamma, sin chi), (cos gamma, cos chi)
    rel = target - s[:dims]
    first = True

    def per_row():  # every array with one entry (column) per row, in the order the loop unpacks them
        hist = (n_avg, phi_avg, n_hist, phi_hist) if channels else (c_hist, g_hist) if lag else ()
        return (s, sn, cs, rel, target, l_chi, l_gam, w_y, w_z, side, side_a, mode, miss, lowest, t_close, violated,
                since3, ground, h0, wind, rows, *hist)

    def rates(st, sn, cs, lc, lg, q):
        v = st[3]
        va2 = np.square(v - wind)
        d = c0 * va2 + q / va2  # (66), q = c1 (L / g)^2
        sg, cg = sn[0], cs[0]
        thrust = thrust_min if speed_floor <= 0 else np.where(
            v > speed_floor, thrust_min, np.clip(d + m * g * sg, thrust_min, thrust_max))
        vcg = v * cg
        r = np.empty_like(st)
        np.multiply(vcg, cs[1], out=r[0])
        np.multiply(vcg, sn[1], out=r[1])
        np.multiply(v, sg, out=r[2])
        r[3] = (thrust - d) / m - g * sg
        r[4] = (lg - g * cg) / v
        np.divide(lc, vcg, out=r[5])
        return r

    while len(mode):
        gam, v, h = s[4], s[3], s[2]
        directed = mode == 0
        pulls = None  # the rows whose candidates start their pull-out now
        if any_ground:  # the ground: pull out, wings level, in time (each candidate at its own trigger)
            diving = directed & (gam < 0)
            if diving.any():
                low = np.where(gam < 0, cs[0], 1.0)  # cos(min(gamma, 0))
                c = np.flatnonzero(pending & diving[member])
                r = member[c]
                need = ground[r] & ((h0[r] + h[r] - min_altitude)
                                    <= _pull_out(v[r], sn[0][r], low[r], roll_in_s, limits, g, factor[c],
                                                 PULL_OUT_MARGIN_M))
                if need.any():
                    count, needing = np.bincount(r, minlength=len(mode)), np.bincount(r[need], minlength=len(mode))
                    split = np.flatnonzero((needing > 0) & (needing < count))
                    if len(split):  # those that pull out leave their row for a copy of it
                        moved = c[need & (needing < count)[r]]
                        renamed = np.full(len(mode), -1)
                        renamed[split] = len(mode) + np.arange(len(split))
                        member[moved] = renamed[member[moved]]
                        take = np.concatenate([np.arange(len(mode)), split])
                        (s, sn, cs, rel, target, l_chi, l_gam, w_y, w_z, side, side_a, mode, miss, lowest, t_close,
                         violated, since3, ground, h0, wind, rows, *hist) = (a[..., take] for a in per_row())
                        if channels:
                            n_avg, phi_avg, n_hist, phi_hist = hist
                        elif lag:
                            c_hist, g_hist = hist
                        gam, v, h = s[4], s[3], s[2]
                        directed = mode == 0
                    pulls = np.zeros(len(mode), dtype=bool)
                    pulls[member[c[need]]] = True
        sg, cg, sc, cc = sn[0], cs[0], sn[1], cs[1]
        n_rows = len(mode)
        # w . e_chi and w . e_gamma, e_chi = (-sin chi, cos chi, 0), e_gamma = (-sin g cos chi, -sin g sin chi, cos g)
        # (only for the directed candidates: every other one's lift is set below)
        if first or directed.all():
            tc, tg, n_cmd, phi_cmd = lift_toward(w_y * cc, w_z * cg - w_y * sg * sc, limits, g)
        elif directed.any():
            j = np.flatnonzero(directed)
            tc, tg = np.zeros(n_rows), np.zeros(n_rows)
            tc[j], tg[j], _, _ = lift_toward(w_y[j] * cc[j], w_z[j] * cg[j] - w_y[j] * sg[j] * sc[j], limits, g)
        else:
            tc = tg = np.zeros(n_rows)
        # the level turn: the largest lateral acceleration with n cos(phi) = cos(gamma)
        gcg = g * cg
        is_level = mode == 1
        tc = np.where(is_level, side_a, tc)
        tg = np.where(is_level, gcg, tg)
        if any_ground:
            if pulls is not None:
                mode = np.where(pulls, 2, mode)
            levelled = (mode == 2) & (gam >= 0)
            mode = np.where(levelled, 1, mode)  # at the floor: the level turn, same side
            tc = np.where(levelled, side_a, tc)
            tg = np.where(levelled, gcg, tg)
        flying_on = mode == 3
        pull = (mode == 2) | (flying_on & (gam < 0))
        tc = np.where(pull | flying_on, 0.0, tc)
        tg = np.where(pull, g * n_max, np.where(flying_on, gcg, tg))
        if first:  # every candidate still flies
            out[3] = np.where(mode == 1, math.hypot(1.0, a_lvl / g), n_cmd)[member]
            out[4] = np.where(mode == 1, side * math.atan(a_lvl / g), phi_cmd)[member]
            first = False
        # past the closest approach every live candidate of an encounter holds its pull-out
        # command (or has ended): once the lift has converged onto it, a longer step checks the
        # rest of the pull-out
        settled = since3 > lag_max
        if n_enc == 1:
            coast_e = np.array([bool(settled.all())])
        else:
            coast_e = np.ones(n_enc, dtype=bool)
            coast_e[rows[~settled]] = False
        since3 = np.where(flying_on, since3 + 1, 0)
        coast_all, coast_none = bool(coast_e[rows].all()), not coast_e[rows].any()
        if coast_all or coast_none:
            dt = ESCAPE_3D_COAST_STEP_S if coast_all else step
        else:
            coast = coast_e[rows]
            dt = np.where(coast, ESCAPE_3D_COAST_STEP_S, step)
        held = coast_all or not (channels or lag)  # the lift holds over the step
        if held:
            l_chi, l_gam = lc1, lg1 = tc, tg
        else:
            if channels:
                n_c = np.where(tg >= 0, 1.0, -1.0) * np.hypot(tc, tg) / g
                phi_c = np.arctan2(tc / n_c, tg / n_c)
                i_n, i_p = ring % lag_n, ring % lag_phi
                n_avg = n_avg + (n_c - n_hist[i_n]) / lag_n
                phi_avg = phi_avg + (phi_c - phi_hist[i_p]) / lag_phi
                n_hist[i_n], phi_hist[i_p] = n_c, phi_c
                lc1, lg1 = g * n_avg * np.sin(phi_avg), g * n_avg * np.cos(phi_avg)
            else:  # the moving average moves by (new command - the one leaving the window) / lag
                i_c = ring % lag
                lc1, lg1 = l_chi + (tc - c_hist[i_c]) / lag, l_gam + (tg - g_hist[i_c]) / lag
                c_hist[i_c], g_hist[i_c] = tc, tg
            ring += 1
            if not coast_none:  # an encounter past its closest approach: its lift jumps to the command
                lc1, lg1 = np.where(coast, tc, lc1), np.where(coast, tg, lg1)
                l_chi, l_gam = np.where(coast, tc, l_chi), np.where(coast, tg, l_gam)
        half, sixth = (dt / 2, dt / 6) if isinstance(dt, float) else ((dt / 2)[None], (dt / 6)[None])
        q1 = c1 * (l_chi * l_chi + l_gam * l_gam) / gg
        r1 = rates(s, sn, cs, l_chi, l_gam, q1)
        if held:  # 0.5 (a + a) = a: the mid-step lift is the held one
            mc, mg, q2, q4 = l_chi, l_gam, q1, q1
        else:
            mc, mg = 0.5 * (l_chi + lc1), 0.5 * (l_gam + lg1)
            q2, q4 = c1 * (mc * mc + mg * mg) / gg, c1 * (lc1 * lc1 + lg1 * lg1) / gg
        s2 = s + half * r1
        r2 = rates(s2, np.sin(s2[4:6]), np.cos(s2[4:6]), mc, mg, q2)
        s3 = s + half * r2
        r3 = rates(s3, np.sin(s3[4:6]), np.cos(s3[4:6]), mc, mg, q2)
        s4 = s + (dt if isinstance(dt, float) else dt[None]) * r3
        r4 = rates(s4, np.sin(s4[4:6]), np.cos(s4[4:6]), lc1, lg1, q4)
        new = s + sixth * (r1 + 2 * r2 + 2 * r3 + r4)
        # the closest approach on the step's segment
        seg = s[:dims] - new[:dims]
        sq = seg * seg
        dr2 = sq[0] + sq[1] + sq[2] if dims == 3 else sq[0] + sq[1]
        dot = rel * seg
        dot = dot[0] + dot[1] + dot[2] if dims == 3 else dot[0] + dot[1]
        frac = np.divide(-dot, dr2, out=np.zeros(n_rows), where=dr2 > 0)
        frac = np.minimum(np.maximum(frac, 0.0), 1.0)
        near = rel + frac * seg
        near = near * near
        d_seg = np.sqrt(near[0] + near[1] + near[2] if dims == 3 else near[0] + near[1])
        closer = d_seg < miss
        miss = np.where(closer, d_seg, miss)
        t_row = t_e[0] if n_enc == 1 else t_e[rows]
        t_close = np.where(closer, t_row + frac * dt, t_close)
        s, l_chi, l_gam = new, lc1, lg1
        gam, v, h = s[4], s[3], s[2]
        height = h0 + h
        lowest = np.minimum(lowest, height)
        if any_ground:
            violated |= ground & (height < min_altitude - 1e-6)
        sn, cs = np.sin(s[4:6]), np.cos(s[4:6])
        sg, cg = sn[0], cs[0]
        rel = target - s[:dims]
        ahead = rel[0] * cg * cs[1] + rel[1] * cg * sn[1]  # per unit speed
        if dims == 3:
            ahead = ahead + rel[2] * sg
        abeam = ahead <= 0.0
        mode = np.where(abeam, 3, mode)  # abeam: fly on, pulling out of a descent
        # ended: abeam and level (straight on only opens the distance), or abeam, 20 m beyond
        # the closest approach (a pull-out arc, radius > 100 m, does not bring it back) and
        # high enough for the rest of the pull-out (its lowest point estimated)
        dist = rel * rel
        dist = np.sqrt(dist[0] + dist[1] + dist[2] if dims == 3 else dist[0] + dist[1])
        if any_ground and (abeam & (gam < 0)).any():  # (else each abeam one ends, none lower than it is)
            rest = np.where(ground, _pull_out(v, sg, np.where(gam < 0, cg, 1.0), 0.0, limits, g, 1.0, 0.0), 0.0)
            away = (dist > miss + 20.0) & (~ground | (height - min_altitude > rest + PULL_OUT_MARGIN_M))
        else:
            rest, away = 0.0, dist > miss + 20.0
        ended = abeam & ((gam >= -1e-9) | away)  # mode 3 now holds wherever abeam does
        lowest = np.where(ended & (gam < 0), np.minimum(lowest, height - rest), lowest)
        fine = ended & ~violated
        if fine.any():  # a candidate already closer than a finished one cannot be the bound
            if n_enc == 1:
                floor_e[0] = max(floor_e[0], float(miss[fine].max()))
            else:
                np.maximum.at(floor_e, rows[fine], miss[fine])
        if np.isfinite(floor_e).any():
            ended |= miss < (floor_e[0] if n_enc == 1 else floor_e[rows])
        t_e += dt if isinstance(dt, float) else np.where(coast_e, ESCAPE_3D_COAST_STEP_S, step)
        over = t_e >= t_end
        leaving = ended | over[rows] if over.any() else ended
        if leaving.any():
            gone = np.flatnonzero(pending & leaving[member])
            r = member[gone]
            for col, val in zip(out[:3], (miss, lowest, t_close)):
                col[gone] = val[r]
            out[5][gone] = violated[r]
            pending[gone] = False
            keep = ~leaving
            member = np.where(pending, np.cumsum(keep)[member] - 1, 0)
            (s, sn, cs, rel, target, l_chi, l_gam, w_y, w_z, side, side_a, mode, miss, lowest, t_close, violated,
             since3, ground, h0, wind, rows, *hist) = (a[..., keep] for a in per_row())
            if channels:
                n_avg, phi_avg, n_hist, phi_hist = hist
            elif lag:
                c_hist, g_hist = hist
    return tuple(out)


def _name(level, n, phi):
    """The extremal's manoeuvre from its first command (n, phi)."""
    if level:
        return "level"
    if n < 0:
        return "push-over"
    vertical = n * math.cos(phi) - 1.0  # the net vertical load at first sight, in g
    if abs(vertical) < 1e-3:
        return "level"
    return "descending" if vertical < 0 else "climbing"


def escape_bound_3d(speed: float, offset_m: float, start_distance_m: float, vertical_offset_m: float = 0.0,
                    limits: ControlLimits | None = None, airframe: AirframeConstants | None = None,
                    roll_in_s: float = 0.0, wind_along: float = 0.0, speed_floor_mps: float = 0.0,
                    altitude_m: float = math.inf, min_altitude_m: float = 0.0, horizontal: bool = False,
                    gamma_rad: float = 0.0, load_roll_in_s: float | None = None) -> EscapeBound3D:
    """The largest miss distance [m] any law could achieve in three dimensions: the UAV at
    speed ``speed`` (flight-path angle ``gamma_rad``), at altitude ``altitude_m``, sees a fixed
    object whose centre is ``offset_m`` off its track, ``vertical_offset_m`` above it, at
    horizontal centre distance ``start_distance_m``. Every admissible (n, phi, T) history is
    searched through the extremal family (module comment above; docs/laws.md): escapes toward
    a fixed direction at elevation beta (descending turns, push-overs, climbing turns) and the
    level turn, lift built up at the roll-in rate, thrust at its minimum down to
    ``speed_floor_mps``, pulling out above ``min_altitude_m``. ``horizontal``: the object is
    the infinite vertical cylinder (the ``horizontal`` reading) and the miss is horizontal;
    otherwise it is a ball and the miss is the centre distance. The lift builds up as the
    moving average of its command over ``roll_in_s`` (the planar bound's ramp), or, with
    ``load_roll_in_s``, the load factor over that time and the bank over ``roll_in_s`` (an
    airframe whose pitch is faster than its roll: :data:`UAV20_LOAD_ROLL_IN_S`)."""
    return escape_bounds_3d([speed], [offset_m], [start_distance_m], [vertical_offset_m], limits, airframe, roll_in_s,
                            [wind_along], speed_floor_mps, [altitude_m], min_altitude_m, horizontal, [gamma_rad],
                            load_roll_in_s)[0]


# The refinements flown beside the grid, in a batch of at most ESCAPE_3D_GUESS_ENCOUNTERS
# encounters: around the grid bests of the last ESCAPE_3D_GUESSES encounters bounded in this
# process (most recent first). A guess changes what a bound costs, never what it is.
ESCAPE_3D_GUESSES = 6
ESCAPE_3D_GUESS_ENCOUNTERS = 2
_RECENT_BESTS: list[tuple[float, float, float]] = []


def _grid_3d(ground: bool):
    """The first batch of candidates (side, beta, level, factor): every direction at the first
    pull-out trigger, the descending ones (beta >= 0, where the ground may bind) at every
    trigger (with a ground to bind), the side toward, the level turns."""
    away, toward = np.radians(ESCAPE_3D_BETA_AWAY_DEG), np.radians(ESCAPE_3D_BETA_TOWARD_DEG)
    f_grid = np.array(PULL_OUT_FACTORS[1:] if ground else ())
    b_low, f_low = (a.ravel() for a in np.meshgrid(away[away >= 0], f_grid))
    sides = np.concatenate([np.full(len(away) + len(b_low), -1.0), np.full(len(toward), 1.0), [-1.0, 1.0]])
    betas = np.concatenate([away, b_low, toward, [np.nan, np.nan]])
    levels = np.concatenate([np.zeros(len(betas) - 2, dtype=bool), [True, True]])
    factors = np.concatenate([np.full(len(away), PULL_OUT_FACTORS[0]), f_low, np.ones(len(toward) + 2)])
    return sides, betas, levels, factors


def _refine_3d(side, beta, factor):
    """The second batch around the grid's best directed escape (side, beta, factor): beta
    moved by ESCAPE_3D_REFINE_DEG, the trigger by +-0.05, the best itself left out."""
    fb, ff = (a.ravel() for a in np.meshgrid(np.radians(np.array((0.0,) + ESCAPE_3D_REFINE_DEG)) + beta,
                                              factor + np.array([0.0, -0.05, 0.05])))
    keep = ((fb != beta) | (ff != factor)) & (ff > 0)
    fb, ff = fb[keep], ff[keep]
    return np.full(len(fb), side), np.clip(fb, -math.pi / 2, math.pi / 2), np.zeros(len(fb), dtype=bool), ff


def escape_bounds_3d(speed, offset_m, start_distance_m, vertical_offset_m=0.0, limits: ControlLimits | None = None,
                     airframe: AirframeConstants | None = None, roll_in_s: float = 0.0, wind_along=0.0,
                     speed_floor_mps: float = 0.0, altitude_m=math.inf, min_altitude_m: float = 0.0,
                     horizontal: bool = False, gamma_rad=0.0, load_roll_in_s: float | None = None) -> list[EscapeBound3D]:
    """:func:`escape_bound_3d` of many encounters at once, one bound per encounter: ``speed``,
    ``offset_m``, ``start_distance_m``, ``vertical_offset_m``, ``wind_along``, ``altitude_m`` and
    ``gamma_rad`` give one value per encounter (sequences of one length; a scalar is every
    encounter's), the limits, airframe, roll-ins, speed floor, floor altitude and reading are
    shared. The candidates of every encounter fly in one integration per pass (the grid, then
    the refinement around each encounter's best), so the Python-level steps are paid once for
    the batch, not once per encounter; each bound is, to the bit, the one of its encounter
    alone (tests/test_escape_bound_3d.py)."""
    limits = limits or ControlLimits()
    airframe = airframe or AirframeConstants()
    columns = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in
                                    (speed, offset_m, start_distance_m, vertical_offset_m, wind_along, altitude_m,
                                     gamma_rad)))
    encounters = [tuple(float(c[i]) for c in columns) for i in range(len(columns[0]))]
    out: list[EscapeBound3D | None] = [None] * len(encounters)
    flown = []  # (index, altitude, obj) of the encounters whose candidates fly
    planars = []
    for i, (v, offset, start, dh, wind, altitude, gamma) in enumerate(encounters):
        if not v > 0:
            raise ValueError(f"escape_bound_3d: speed must be positive, got {v}")
        planar = escape_bound(v, offset, start, limits, airframe, roll_in_s, wind, speed_floor_mps)
        planar_miss = planar.miss_m if horizontal else math.hypot(planar.miss_m, dh)
        planars.append(planar_miss)
        if abs(offset) >= start:  # never ahead: the straight path's closest approach
            out[i] = EscapeBound3D(planar_miss, "none", "none", math.nan, 1.0, 0.0, altitude, math.nan, planar_miss)
            continue
        ox, oy = _object_ahead(abs(offset), start)
        flown.append((i, altitude if math.isfinite(altitude) else math.inf, np.array([ox, oy, dh])))
    if not flown:
        return out

    def fly(batches):
        """Fly [(encounter index in ``flown``, (side, beta, level, factor))]: the columns per batch."""
        side, beta, level, factor = (np.concatenate([c[k] for _, c in batches]) for k in range(4))
        sel = [flown[e] for e, _ in batches]  # each batch its own coupling group (as flown alone)
        res = _fly_3d_many(np.repeat(np.arange(len(batches)), [len(c[0]) for _, c in batches]),
                           np.array([encounters[i][0] for i, _, _ in sel]), np.array([encounters[i][6] for i, _, _ in sel]),
                           np.array([o for _, _, o in sel]), np.array([a for _, a, _ in sel]),
                           np.array([encounters[i][4] for i, _, _ in sel]), side, np.nan_to_num(beta), level, factor,
                           limits, airframe, roll_in_s, speed_floor_mps, min_altitude_m, horizontal, load_roll_in_s)
        cols, at = [], 0
        for _, c in batches:
            n = len(c[0])
            cols.append([*c, *(r[at:at + n] for r in res)])
            at += n
        return cols

    # A refinement is flown from first sight too, so it waits for the grid's best: a second pass
    # of as many steps, which few encounters pay for nearly in full (numpy's per-call cost does
    # not shrink with the arrays). So a batch of few encounters flies, beside the grid, the
    # refinements around the grid bests of the last encounters bounded (ESCAPE_3D_GUESSES): each
    # its own group, as it would be flown after the grid, so one whose centre turns out to be
    # the grid's best is that refinement, to the bit; the others are dropped.
    grid = [(e, _grid_3d(math.isfinite(a))) for e, (_, a, _) in enumerate(flown)]
    guesses = list(_RECENT_BESTS) if len(flown) <= ESCAPE_3D_GUESS_ENCOUNTERS else []
    flights = fly(grid + [(e, _refine_3d(*centre)) for e in range(len(flown)) for centre in guesses])
    grids, guessed = flights[:len(flown)], flights[len(flown):]
    refine, found = [], {}
    for e, cols in enumerate(grids):
        best = int(np.argmax(np.where(cols[9], -np.inf, cols[4])))
        if not math.isnan(cols[1][best]):  # refine the directed escape around the best of the grid
            centre = (float(cols[0][best]), float(cols[1][best]), float(cols[3][best]))
            if centre in guesses:
                found[e] = guessed[e * len(guesses) + guesses.index(centre)]
            else:
                refine.append((e, _refine_3d(*centre)))
            # one assignment, so that threads bounding at once cannot break the list
            _RECENT_BESTS[:] = ([centre] + [c for c in _RECENT_BESTS if c != centre])[:ESCAPE_3D_GUESSES]
    found.update((e, fine) for (e, _), fine in zip(refine, fly(refine) if refine else []))
    for e, fine in found.items():
        grids[e] = [np.concatenate([a, b]) for a, b in zip(grids[e], fine)]
    for e, (i, altitude, _) in enumerate(flown):
        side_a, beta_a, level_a, factor_a, miss_a, lowest_a, close_a, n_a, phi_a, bad_a = grids[e]
        score = np.where(bad_a, -np.inf, miss_a)
        if not np.isfinite(score).any():  # seen already too low or diving: no escape keeps above it;
            score = miss_a  # the bound then ignores the ground (its lowest altitude shows it)
        j = int(np.argmax(score))
        n_j, phi_j = float(n_a[j]), float(phi_a[j])
        turn = "away" if side_a[j] < 0 else "toward"
        if encounters[i][1] == 0.0:
            turn = "away"  # the two sides tie
        out[i] = EscapeBound3D(float(miss_a[j]), _name(bool(level_a[j]), n_j, phi_j), turn,
                               float(math.degrees(beta_a[j])), n_j, float(math.degrees(abs(phi_j))),
                               float(lowest_a[j]) if math.isfinite(altitude) else math.nan, float(close_a[j]),
                               planars[i], float(factor_a[j]))
    return out
