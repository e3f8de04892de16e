"""The paper's feedback-linearisation map between inertial accelerations and the point-mass
controls (g-load n, bank phi, thrust T): inverse map (6)-(7), forward map (4), drag (66) and
the saturation to the control limits. Vectorised over UAVs; SI units, radians.

Frame: x north (down-range), y east (cross-range), h up. chi is the heading clockwise from
north, gamma the flight-path angle, both taken from the current inertial velocity (7).

Choices where the paper is silent (each recorded in every run's ``readings``):

* ``bank_branch``: ``"atan"`` (the paper's principal value: |phi| < 90 deg, n takes the sign
  of the vertical-plane demand, so a push-over gives n < 0) or ``"atan2"`` (n >= 0, the
  aircraft rolls past 90 deg to pull down). Both realise the same acceleration before
  saturation; the limits |phi| <= 80 deg make them differ after it.
* ``drag_airspeed``: the drag in T uses the airspeed V - V_w (``"true"``, the same drag the
  plant sees) or V (``"still_air"``): the law has no integral action, so a drag the map does
  not model becomes a steady speed offset.
* ``saturation``: ``"independent"`` clips n, phi and T each to its own limits (the paper's
  limits read literally); ``"lift_first"`` keeps the vertical lift n cos(phi) when n
  saturates and gives up bank instead, so a saturated turn does not also sink.
* ``thrust_drag_load``: the drag in T is that of the load factor the map computes, before the
  limits (``"raw"``, the paper's (6) as printed), or of that n clipped to [n_min, n_max]
  (``"saturated"``, the drag the plant will fly with). They differ only when n saturates,
  and then by a lot: n = -142 g clipped to -1.5 g puts about 26 kN of induced drag that never
  exists into T before T is clipped to its own limits.
* Thrust has the paper's upper bound T_max and a lower bound ``thrust_min_n`` (default 0 N:
  a propeller does not pull backwards; the paper states none).
* V -> 0: chi and gamma are undefined. Below ``MIN_SPEED_FOR_ANGLES`` the map uses chi = 0,
  gamma = 0 (level, north); the plants end a run long before that (stall / non-finite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from uavform.config.constants import AirframeConstants, ControlLimits  # noqa: F401 (their home before)
from uavform.guidance import elementwise

MIN_SPEED_FOR_ANGLES = 1e-3  # m/s
FLOAT_UAVS = 8  # up to this many UAVs the inverse map runs in Python floats (the same floats)

BANK_BRANCHES = ("atan", "atan2")
DRAG_AIRSPEEDS = ("true", "still_air")
SATURATIONS = ("independent", "lift_first")
THRUST_DRAG_LOADS = ("raw", "saturated")


@dataclass
class ControlCommand:
    """(n, phi, T) per UAV, arrays of shape (n_uav,)."""

    n_g: np.ndarray
    phi_rad: np.ndarray
    thrust_n: np.ndarray


@dataclass
class SaturatedCommand(ControlCommand):
    """A command after the limits, with a flag per UAV and control (n_uav, 3): n, phi, T."""

    saturated: np.ndarray


def flight_angles(velocity: np.ndarray):
    """Speed V, heading chi and flight-path angle gamma of inertial velocities (n,3), as (7)."""
    if velocity.ndim == 2 and len(velocity) <= FLOAT_UAVS:
        angles = _flight_angles_floats(velocity)
        if angles is not None:
            return angles
    # np.linalg.norm's own sum for real vectors along one axis, without its dispatch cost:
    # add.reduce over three elements sums (x^2 + y^2) + z^2, written as two passes over the
    # rows (a reduction along an axis of 3 runs its loop once per vector)
    square = velocity * velocity
    speed = square[..., 0] + square[..., 1]
    speed = np.sqrt(speed + square[..., 2])
    if speed.min(initial=math.inf) >= MIN_SPEED_FOR_ANGLES:  # the common case (NaN fails it): the unmasked
        # quotients, the same floats as the masked ones
        chi = np.arctan2(velocity[..., 1], velocity[..., 0])
        sin_gamma = velocity[..., 2] / speed
    else:
        moving = speed >= MIN_SPEED_FOR_ANGLES
        chi = np.where(moving, np.arctan2(velocity[..., 1], velocity[..., 0]), 0.0)
        sin_gamma = np.divide(velocity[..., 2], speed, out=np.zeros_like(speed), where=moving)
    gamma = np.arcsin(np.minimum(np.maximum(sin_gamma, -1.0), 1.0))
    return speed, chi, gamma


def _flight_angles_floats(velocity: np.ndarray):
    """:func:`flight_angles` of a few moving UAVs in Python floats (None if one is not
    moving): numpy's add.reduce over three elements sums (x^2 + y^2) + z^2, sqrt is correctly
    rounded either way; arctan2 and arcsin stay numpy's, on the whole arrays."""
    rows = velocity.tolist()
    speed = [math.sqrt((x * x + y * y) + z * z) for x, y, z in rows]
    if not all(s >= MIN_SPEED_FOR_ANGLES for s in speed):
        return None
    fl = elementwise.FLOAT
    sin_gamma = [fl.minimum(fl.maximum(z / s, -1.0), 1.0) for (_, _, z), s in zip(rows, speed)]
    return np.array(speed), np.arctan2(velocity[..., 1], velocity[..., 0]), np.arcsin(sin_gamma)


@lru_cache(maxsize=16)  # the constants are frozen; formed once rather than every tick
def drag_coefficients(params: AirframeConstants) -> tuple[float, float]:
    """(c0, c1) with D = c0 Va^2 + c1 n^2 / Va^2, the form of (66) below."""
    half_rho_s = 0.5 * params.rho_kgm3 * params.wing_area_m2
    weight = params.mass_kg * params.g_mps2
    return half_rho_s * params.cd0, params.k_d * params.k_n**2 * weight**2 / half_rho_s


def drag(airspeed, n_g, params: AirframeConstants):
    """Drag (66), read with g^2 so that the induced term is the polar k_d C_L^2 (a force).

    D = 1/2 rho Va^2 S C_D0 + 2 k_d k_n^2 n^2 m^2 g^2 / (rho Va^2 S); infinite at Va = 0.
    """
    return drag_from(*drag_coefficients(params), airspeed, n_g)


def drag_from(c0: float, c1: float, airspeed, n_g):
    """:func:`drag` from its coefficients (:func:`drag_coefficients`)."""
    va2 = np.square(airspeed)
    if np.min(va2, initial=math.inf) > 0:  # the common case (NaN fails it): the plain quotient, the same floats as the masked one
        return c0 * va2 + c1 * np.square(n_g) / va2
    induced = np.divide(c1 * np.square(n_g), va2, out=np.full_like(va2, np.inf), where=va2 > 0)
    return c0 * va2 + induced


def inverse_map(accel, velocity, params: AirframeConstants, wind_along=0.0,
                bank_branch: str = "atan", drag_airspeed: str = "true", angles=None,
                thrust_drag_load: str = "raw", n_g_limits: tuple[float, float] | None = None) -> ControlCommand:
    """Inverse map (6): accelerations (n,3) at velocities (n,3) -> unsaturated (n, phi, T).

    ``wind_along`` is the wind component along the track V_w (m/s, scalar or per UAV);
    ``angles`` may pass ``flight_angles(velocity)`` when the caller has them already;
    ``thrust_drag_load="saturated"`` takes the drag in T at n clipped to ``n_g_limits``
    (n_min, n_max) instead of at n itself.
    """
    return InverseMap(params, bank_branch, drag_airspeed, thrust_drag_load, n_g_limits)(accel, velocity, wind_along, angles)


class InverseMap:
    """:func:`inverse_map` with its constants and choices fixed, to be called every tick.

    Its steps are written once for (n,) arrays and for floats (the matching ``ops`` of
    :mod:`uavform.guidance.elementwise`); up to ``FLOAT_UAVS`` UAVs they run value by value,
    the trigonometry always numpy's on the whole arrays: the same floats either way."""

    def __init__(self, params: AirframeConstants, bank_branch: str = "atan", drag_airspeed: str = "true",
                 thrust_drag_load: str = "raw", n_g_limits: tuple[float, float] | None = None):
        if bank_branch not in BANK_BRANCHES:
            raise ValueError(f"bank_branch must be one of {BANK_BRANCHES}, got {bank_branch!r}")
        if drag_airspeed not in DRAG_AIRSPEEDS:
            raise ValueError(f"drag_airspeed must be one of {DRAG_AIRSPEEDS}, got {drag_airspeed!r}")
        if thrust_drag_load not in THRUST_DRAG_LOADS:
            raise ValueError(f"thrust_drag_load must be one of {THRUST_DRAG_LOADS}, got {thrust_drag_load!r}")
        if thrust_drag_load == "saturated" and n_g_limits is None:
            raise ValueError("thrust_drag_load 'saturated' needs the n_g_limits (n_min, n_max)")
        self.params = params
        self.g, self.mass = params.g_mps2, params.mass_kg
        self.c0, self.c1 = drag_coefficients(params)
        self.atan = bank_branch == "atan"
        self.still_air = drag_airspeed == "still_air"
        self.limits = n_g_limits if thrust_drag_load == "saturated" else None

    def __call__(self, accel, velocity, wind_along=0.0, angles=None) -> ControlCommand:
        """:func:`inverse_map` of accelerations (n,3) at velocities (n,3)."""
        accel = np.asarray(accel, dtype=float)
        speed, chi, gamma = flight_angles(np.asarray(velocity, dtype=float)) if angles is None else angles
        if self.still_air:
            wind_along = 0.0  # V - 0 is V: the same floats as the airspeed V itself
        if accel.ndim == 2 and len(accel) <= FLOAT_UAVS:
            # chi and gamma stacked: one cos and one sin call, the same floats element by element
            angles = np.array((chi, gamma))
            (cc, cg), (sc, sg) = np.cos(angles).tolist(), np.sin(angles).tolist()
            try:
                return self.floats(accel, speed, wind_along, cc, sc, cg, sg)
            except (ZeroDivisionError, ValueError):  # a step numpy turns into inf or NaN: its path
                pass
        cc, sc, cg, sg = np.cos(chi), np.sin(chi), np.cos(gamma), np.sin(gamma)
        ax, ay, ah = accel[..., 0], accel[..., 1], accel[..., 2]
        along_horizontal, lateral, lift, vertical_plane, sign, y, x = self.bank_arguments(
            elementwise.ARRAY, ax, ay, ah, cc, sc, cg, sg)
        phi = np.arctan2(y, x)
        n_g = self.load(np.hypot(lateral, vertical_plane), sign)
        thrust = self.thrust(elementwise.ARRAY, n_g, speed - wind_along, lift, along_horizontal, cg, sg)
        return ControlCommand(n_g=n_g, phi_rad=phi, thrust_n=thrust)

    def bank_arguments(self, ops, ax, ay, ah, cc, sc, cg, sg):
        """The demands along the horizontal track, sideways (g n sin(phi)), the lift ah + g, in
        the vertical plane (g n cos(phi)); the sign n takes (None: n >= 0) and phi's (y, x)."""
        along_horizontal = ax * cc + ay * sc
        lateral = ay * cc - ax * sc                     # = g n sin(phi)
        lift = ah + self.g
        vertical_plane = cg * lift - sg * along_horizontal  # = g n cos(phi)
        if self.atan:  # |phi| < 90 deg, n with the sign of the vertical-plane demand
            sign = ops.where(vertical_plane >= 0.0, 1.0, -1.0)
            return along_horizontal, lateral, lift, vertical_plane, sign, lateral * sign, ops.abs(vertical_plane)
        return along_horizontal, lateral, lift, vertical_plane, None, lateral, vertical_plane

    def load(self, hypot, sign):
        """n from hypot(lateral, vertical) and its sign."""
        return hypot / self.g if sign is None else sign * hypot / self.g

    def thrust(self, ops, n_g, airspeed, lift, along_horizontal, cg, sg):
        """T of (6) with the drag (66) at ``airspeed``, of n or of n clipped (``thrust_drag_load``)."""
        if self.limits is not None:  # as saturate() clips n
            n_g = ops.minimum(ops.maximum(n_g, self.limits[0]), self.limits[1])
        along = (sg * lift + cg * along_horizontal) * self.mass
        if ops is elementwise.ARRAY:
            return along + drag_from(self.c0, self.c1, airspeed, n_g)
        va2 = airspeed * airspeed  # drag() value by value
        return along + (self.c0 * va2 + self.c1 * (n_g * n_g) / va2 if va2 > 0 else self.c0 * va2 + math.inf)

    def floats(self, accel, speed, wind_along, cc, sc, cg, sg) -> ControlCommand:
        """The map UAV by UAV in Python floats (the trigonometry ``cc`` .. ``sg`` as lists),
        numpy's arctan2 and hypot on the whole arrays."""
        n = len(accel)
        fl = elementwise.FLOAT
        wind = np.asarray(wind_along, dtype=float).tolist()
        if not isinstance(wind, list):  # one V_w for every UAV
            wind = [wind] * n
        rows = [self.bank_arguments(fl, *a, *trig) for a, trig in zip(accel.tolist(), zip(cc, sc, cg, sg))]
        phi = np.arctan2([r[5] for r in rows], [r[6] for r in rows])
        hyp = np.hypot([r[1] for r in rows], [r[3] for r in rows]).tolist()
        n_g = [self.load(h, r[4]) for h, r in zip(hyp, rows)]
        thrust = [self.thrust(fl, ng, v - w, r[2], r[0], c, s)
                  for ng, v, w, r, c, s in zip(n_g, speed.tolist(), wind, rows, cg, sg)]
        return ControlCommand(n_g=np.array(n_g), phi_rad=phi, thrust_n=np.array(thrust))


class PerUavInverseMap:
    """The inverse map of a mixed formation: each UAV's own :class:`InverseMap` (its mass,
    polar and g) on its row; the command stacked in UAV order."""

    def __init__(self, maps):
        self.maps = list(maps)

    def __call__(self, accel, velocity, wind_along=0.0, angles=None) -> ControlCommand:
        accel, velocity = np.asarray(accel, dtype=float), np.asarray(velocity, dtype=float)
        speed, chi, gamma = flight_angles(velocity) if angles is None else angles
        wind = np.broadcast_to(np.asarray(wind_along, dtype=float), (len(accel),))
        rows = [m(accel[i:i + 1], velocity[i:i + 1], wind[i:i + 1], (speed[i:i + 1], chi[i:i + 1], gamma[i:i + 1]))
                for i, m in enumerate(self.maps)]
        return ControlCommand(n_g=np.concatenate([r.n_g for r in rows]),
                              phi_rad=np.concatenate([r.phi_rad for r in rows]),
                              thrust_n=np.concatenate([r.thrust_n for r in rows]))


class PerUavSaturation:
    """The saturation of a mixed formation: each UAV's command clipped to its own limits."""

    def __init__(self, saturations):
        self.saturations = list(saturations)

    def __call__(self, cmd: ControlCommand) -> SaturatedCommand:
        n_g, phi, thrust = (np.asarray(x, dtype=float) for x in (cmd.n_g, cmd.phi_rad, cmd.thrust_n))
        rows = [s(ControlCommand(n_g[i:i + 1], phi[i:i + 1], thrust[i:i + 1])) for i, s in enumerate(self.saturations)]
        return SaturatedCommand(n_g=np.concatenate([r.n_g for r in rows]),
                                phi_rad=np.concatenate([r.phi_rad for r in rows]),
                                thrust_n=np.concatenate([r.thrust_n for r in rows]),
                                saturated=np.concatenate([r.saturated for r in rows]))


def saturate(cmd: ControlCommand, limits: ControlLimits, rule: str = "independent") -> SaturatedCommand:
    """Clip a command to the limits; ``rule`` as in the module docstring."""
    return Saturation(limits, rule)(cmd)


class Saturation:
    """:func:`saturate` with its limits and rule fixed, to be called every tick."""

    def __init__(self, limits: ControlLimits, rule: str = "independent"):
        if rule not in SATURATIONS:
            raise ValueError(f"saturation must be one of {SATURATIONS}, got {rule!r}")
        self.limits, self.rule = limits, rule
        # the bounds of (n, phi, T) as columns, to clip the three stacked in one call each way
        self._low = np.array([[limits.n_g_min], [-limits.bank_max_rad], [limits.thrust_min_n]])
        self._high = np.array([[limits.n_g_max], [limits.bank_max_rad], [limits.thrust_max_n]])

    def __call__(self, cmd: ControlCommand) -> SaturatedCommand:
        limits = self.limits
        n_g, phi = cmd.n_g, cmd.phi_rad
        thrust = cmd.thrust_n
        if (self.rule == "independent" and isinstance(n_g, np.ndarray) and isinstance(phi, np.ndarray)
                and isinstance(thrust, np.ndarray) and n_g.ndim >= 1 and n_g.shape == phi.shape == thrust.shape):
            # the three clipped at once: the same element-wise minimum and maximum (an ensemble's
            # (R,n) arrays with the bounds as (3,1,1))
            raw = np.array((n_g, phi, thrust))
            low, high = (self._low, self._high) if n_g.ndim == 1 else (
                self._low.reshape(3, *[1] * n_g.ndim), self._high.reshape(3, *[1] * n_g.ndim))
            out = np.minimum(np.maximum(raw, low), high)
            flags = out != raw
            return SaturatedCommand(n_g=out[0], phi_rad=out[1], thrust_n=out[2],
                                    saturated=flags.transpose(*range(1, flags.ndim), 0))
        if self.rule == "lift_first":
            n_clipped = np.clip(n_g, limits.n_g_min, limits.n_g_max)
            vertical = n_g * np.cos(phi)
            # Keep n cos(phi) when n saturates and the vertical demand is reachable; bank gives way.
            reachable = (n_clipped != n_g) & (np.abs(vertical) <= np.abs(n_clipped)) & (n_clipped != 0)
            cos_keep = np.divide(vertical, n_clipped, out=np.ones_like(vertical), where=reachable)
            phi = np.where(reachable, np.sign(phi) * np.arccos(np.clip(cos_keep, -1.0, 1.0)), phi)
            n_g = n_clipped
        # minimum/maximum rather than np.clip: the same result at a fraction of the call cost
        n_out = np.minimum(np.maximum(n_g, limits.n_g_min), limits.n_g_max)
        phi_out = np.minimum(np.maximum(phi, -limits.bank_max_rad), limits.bank_max_rad)
        t_out = np.minimum(np.maximum(cmd.thrust_n, limits.thrust_min_n), limits.thrust_max_n)
        saturated = np.empty(np.shape(n_out) + (3,), dtype=bool)  # filled in place: no np.stack
        np.not_equal(n_out, cmd.n_g, out=saturated[..., 0])
        np.not_equal(phi_out, cmd.phi_rad, out=saturated[..., 1])
        np.not_equal(t_out, cmd.thrust_n, out=saturated[..., 2])
        return SaturatedCommand(n_g=n_out, phi_rad=phi_out, thrust_n=t_out, saturated=saturated)


def forward_map(cmd: ControlCommand, velocity, params: AirframeConstants, wind_along=0.0,
                drag_airspeed: str = "true") -> np.ndarray:
    """Accelerations (n,3) that (4) gives for a command (n, phi, T) at velocities (n,3).

    a = ((T - D)/m - g sin(gamma)) e_V + g (n cos(phi) - cos(gamma)) e_gamma + g n sin(phi) e_chi
    """
    speed, chi, gamma = flight_angles(np.asarray(velocity, dtype=float))
    g = params.g_mps2
    cc, sc, cg, sg = np.cos(chi), np.sin(chi), np.cos(gamma), np.sin(gamma)
    airspeed = speed - wind_along if drag_airspeed == "true" else speed
    along = (cmd.thrust_n - drag(airspeed, cmd.n_g, params)) / params.mass_kg - g * sg
    normal = g * (cmd.n_g * np.cos(cmd.phi_rad) - cg)
    lateral = g * cmd.n_g * np.sin(cmd.phi_rad)
    e_v = np.stack([cg * cc, cg * sc, sg], axis=-1)
    e_gamma = np.stack([-sg * cc, -sg * sc, cg], axis=-1)
    e_chi = np.stack([-sc, cc, np.zeros_like(sc)], axis=-1)
    return along[..., None] * e_v + normal[..., None] * e_gamma + lateral[..., None] * e_chi
