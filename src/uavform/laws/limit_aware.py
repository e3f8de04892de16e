"""``limit_aware``: the paper's consensus and tracking, with an avoidance that steers within
what the aircraft can do (derivation, assumptions and failure modes: docs/laws.md).

Each tick, for every UAV:

1. Nominal acceleration: the consensus and tracking terms of law (43), unchanged.
2. Safety filter. For every object the UAV sees, in the horizontal plane and the frame of
   the object (relative position r, relative velocity v_r, speed V_r = |v_r|, unit u along
   v_r, n = u turned by +90 deg): the object is X = r.u ahead and Y = r.n to the side.
   To pass it at the centre distance D = r + r_k + ``clearance_m`` (reduced for a vertical
   offset dz to sqrt(D^2 - dz^2)), a constant acceleration turning away from the object's
   side s must be at least

       b = 2 V_r^2 (D - Y_s) / (d^2 - D^2),   Y_s = -s Y,  d = |r|  (d > D),

   the curvature of the circle through the UAV, tangent to v_r, that passes the object at D.
   b < 0 means the UAV may even turn toward the object by |b| and still pass at D. The
   constraint is linear in the acceleration, s n . a >= b (a control-barrier condition whose
   barrier is a_max - b >= 0: the turn the aircraft can still make); the filter makes the
   smallest change to the nominal acceleration that satisfies every constraint (a sequence of
   projections onto the half-spaces). The geometry is taken one effective lag ahead,
   ``roll_in_s`` / 2 + one guidance period / 2, with the last command held, since a command
   takes that long to act. The side is chosen once, when an object first needs a turn (away
   from it, or toward the UAV's own wish when the object is within D of its path and that side
   is within the turn limit), and kept until the object is abeam. Objects more than
   ``horizon_s`` from their closest approach wait.
3. Limits. The filtered acceleration is split into along-track, normal (e_gamma) and lateral
   (e_chi) parts and fitted into the flight envelope: lift-axis load n cos(phi) at least
   ``vertical_load_min`` (no push-overs), n <= n_max, |phi| <= phi_max, T within its limits
   for the drag (66) at the UAV's airspeed, and the airspeed kept within
   [``speed_floor_mps``, ``speed_ceiling_mps``] by a barrier on the along-track part. When the
   avoidance is active it has the first claim on the load factor; when even the full turn
   cannot reach D (b > a_max), the UAV also cuts thrust to turn tighter, down to the floor.
   The inverse map then returns a command the saturation leaves alone.
4. The escape through the third dimension. When no level turn passes an object at D (b >=
   a_max), the UAV flies, until the object has passed its closest approach, the escape of a
   fixed set (level turns, the wings-level pull-up and push-over, banked push-overs, turns
   banked past the level turn, which sink) that its look-ahead finds keeps the most
   clearance, the gentlest of those that keep the wanted one, with the airframe's load and
   bank each built up over its own roll-in and a pull-out that keeps ``ground_margin_m``.
5. The detour. The consensus conserves the formation's total velocity, so the velocity of a
   dodge would be shared by every UAV and removed only by the weak tracking term. The law
   integrates how its acceleration differs from the paper's law flown within the same
   envelope, from the first constraint on, and adds a damped spring on that detour
   (``return_rate_rad_s``, ``return_damping``) to the nominal, the vertical part with the
   horizontal, until it is undone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from uavform.guidance.inverse_map import drag_coefficients
from uavform.laws.base import Law, LawInput, LawOutput, register
from uavform.laws.escape import (UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S, UAV20_ROLL_IN_S, level_turn_accel,
                                 pull_out_height)
from uavform.laws.wang_xin_2013 import WangXin2013

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
DETOUR_DONE_M, DETOUR_DONE_MPS = 0.05, 0.02  # a detour this small is over
PROJECTION_SWEEPS = 4  # cyclic projections onto the constraints; one suffices for one object
ENVELOPE_SLACK = 1e-6  # fraction of a limit kept free so that the inverse map's rounding stays inside it
ROLLOUT_PULL_OUT_S = 6.0  # the look-ahead follows a pull-out this much past the horizon
ESCAPE_HYSTERESIS_M = 0.3  # another escape must promise this much more clearance to replace the one flown
GENTLER_MARGIN_M = 1.0  # ... and a gentler one this much beyond the wanted clearance
PULL_OUT_FACTORS = (1.0, 0.75, 0.5)  # of pull_out_height: where a descent's pull-out starts (the path is checked)


class LimitAwareParams(BaseModel):
    """Params of ``limit_aware`` (defaults: the uav20 airframe and the paper's limits)."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

    clearance_m: PositiveFloat = 12.0  # wanted distance beyond the collision region r + r_k
    roll_in_s: NonNegativeFloat = UAV20_ROLL_IN_S  # the airframe's build-up of a level turn
    # the airframe channel by channel, for the escapes through the third dimension
    bank_roll_in_s: NonNegativeFloat = UAV20_BANK_ROLL_IN_S  # the build-up of a bank
    load_roll_in_s: NonNegativeFloat = UAV20_LOAD_ROLL_IN_S  # the build-up of a load factor
    speed_floor_mps: PositiveFloat = 35.0  # airspeed kept above (uav20 stalls at 15 m/s level, 21 m/s at 2 g)
    speed_ceiling_mps: PositiveFloat = 80.0  # airspeed kept below (uav20 overspeed: 90 m/s)
    speed_rate_per_s: PositiveFloat = 1.0  # how fast the speed barrier may be approached
    vertical_load_min: Annotated[float, Field(ge=-1.5, le=1.0, allow_inf_nan=False)] = 0.2
    avoid_uavs: bool = True  # the other UAVs in sight are objects too
    horizon_s: PositiveFloat = 6.0  # objects further than this from their closest approach wait
    return_rate_rad_s: NonNegativeFloat = 0.4  # how fast the detour an avoidance caused is undone (0: never)
    return_damping: PositiveFloat = 1.0
    ground_margin_m: NonNegativeFloat = 30.0  # lowest altitude an escape through altitude may reach, pull-out included

    @model_validator(mode="after")
    def _floor_below_ceiling(self):
        if self.speed_floor_mps >= self.speed_ceiling_mps:
            raise ValueError(f"speed_floor_mps ({self.speed_floor_mps}) below speed_ceiling_mps "
                             f"({self.speed_ceiling_mps})")
        return self


def _hypot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``math.hypot`` elementwise (the single-run form's own rounding, which ``np.hypot`` does
    not always share: the same run must take the same decisions alone and in an ensemble)."""
    return np.array([math.hypot(a, b) for a, b in zip(x.tolist(), y.tolist())], dtype=float)


@dataclass(frozen=True, eq=False)
class _Airframe:
    """What the law derives from one airframe's constants, limits and roll-in times."""

    g: float
    mass: float
    c0: float  # drag (66): D = c0 Va^2 + c1 n^2 / Va^2
    c1: float
    a_max: float  # the level-turn acceleration
    n_g_max: float
    n_slack: float  # n_g_max a hair inside
    n_top: float  # g n_g_max a hair inside
    tan_bank: float
    t_lo: float  # thrust limits a hair inside
    t_hi: float
    level_bank: float  # bank and load factor of the level turn at a_max
    level_n: float
    roll_in_s: float
    bank_roll_in_s: float
    load_roll_in_s: float
    escapes: np.ndarray  # (c, 3): n, phi, pull-out factor
    pull_up: int  # the wings-level pull-up among escapes


def _airframe(limits, constants, roll_in_s: float, bank_roll_in_s: float, load_roll_in_s: float) -> _Airframe:
    g = constants.g_mps2
    a_max = level_turn_accel(limits, g)
    c0, c1 = drag_coefficients(constants)
    escapes = _escape_commands(limits, g, a_max)
    pull_up = int(np.flatnonzero((escapes[:, 1] == 0.0) & (escapes[:, 0] > 1.0))[0])
    return _Airframe(g=g, mass=constants.mass_kg, c0=c0, c1=c1, a_max=a_max, n_g_max=limits.n_g_max,
                     n_slack=limits.n_g_max * (1.0 - ENVELOPE_SLACK), n_top=g * limits.n_g_max * (1.0 - ENVELOPE_SLACK),
                     tan_bank=math.tan(limits.bank_max_rad * (1.0 - ENVELOPE_SLACK)),
                     t_lo=limits.thrust_min_n + ENVELOPE_SLACK * limits.thrust_max_n,
                     t_hi=limits.thrust_max_n * (1.0 - ENVELOPE_SLACK), level_bank=math.atan2(a_max, g),
                     level_n=math.hypot(a_max, g) / g, roll_in_s=roll_in_s, bank_roll_in_s=bank_roll_in_s,
                     load_roll_in_s=load_roll_in_s, escapes=escapes, pull_up=pull_up)


def _escape_commands(lim, g: float, a_max: float) -> np.ndarray:
    """The escapes weighed when no level turn passes at the wanted distance, as (n, phi),
    a hair inside the limits, gentlest first (the order is the preference among escapes
    that all keep the wanted clearance): straight on, level turns at half and at the full
    level-turn acceleration, the wings-level pull-up and push-over, push-overs banked
    45 deg, and turns at n_max banked to 70 deg and to the bank limit (they sink: more of
    the load is sideways). The steep turns come last among equals: they need the most
    bank, the airframe's slow channel, and their look-ahead is the least sure (the 6-DOF
    airframe climbs while it rolls, which the look-ahead does not model)."""
    top, low = lim.n_g_max * (1.0 - ENVELOPE_SLACK), lim.n_g_min * (1.0 - ENVELOPE_SLACK)
    bank_max = lim.bank_max_rad * (1.0 - ENVELOPE_SLACK)
    rows = [(1.0, 0.0, 1.0)]
    for lat in (0.5 * a_max, a_max * (1.0 - ENVELOPE_SLACK)):
        n_g, bank = math.hypot(lat, g) / g, math.atan2(lat, g)
        rows += [(n_g, bank, 1.0), (n_g, -bank, 1.0)]
    rows += [(top, 0.0, 1.0)]
    if low < 0.0:
        bank = min(math.radians(45.0), bank_max)
        for factor in PULL_OUT_FACTORS:  # pull_out_height is conservative: later pull-outs are tried too
            rows += [(low, 0.0, factor), (low, bank, factor), (low, -bank, factor)]
    for bank in (min(math.radians(70.0), bank_max), bank_max):
        for factor in PULL_OUT_FACTORS:
            rows += [(top, bank, factor), (top, -bank, factor)]
    return np.array(rows)


STATE = ("side", "last_accel", "detour_p", "detour_v", "n_hist", "phi_hist", "escape", "escape_from")


@register("limit_aware")
class LimitAware(Law):
    """The paper's consensus and tracking with a limit-aware safety filter (module docstring).

    In a mixed formation every UAV's filter, escapes and envelope are those of its own
    airframe, limits and roll-in (the context's ``constants_of(i)``, ``control_limits_of(i)``;
    at the 6-DOF level the roll-in params are scaled by ``roll_in_s_of(i) / roll_in_s``, the
    UAV's measured roll-in against the scenario airframe's). The ensemble form
    (:meth:`ensemble`) flies R runs at once, every run's commands those of its single-run
    form: the same operations on arrays with a leading run axis, the discrete decisions
    (side, escape, look-ahead) taken per run with the same ties."""

    Params = LimitAwareParams

    def __init__(self, scenario, params: LimitAwareParams | None = None):
        super().__init__(scenario, params or LimitAwareParams())
        prm = self.params
        self.paper = WangXin2013(scenario)  # its consensus and tracking terms
        self.n = n = scenario.n_uav
        m = self.n + len(scenario.obstacles)
        self.side = np.zeros((self.n, m))  # the turn side chosen per pair: +1 left, -1 right, 0 none
        self.limits = scenario.limits.to_control_limits()
        self.airframe = scenario.airframe.constants()
        self.a_max = level_turn_accel(self.limits, self.airframe.g_mps2)
        self.drag_c0, self.drag_c1 = drag_coefficients(self.airframe)
        self.horizontal = scenario.readings.avoidance_distance == "horizontal"
        self.last_accel = np.zeros((self.n, 3))  # what was commanded a tick ago: the UAV is still doing it
        # the detour: displacement and velocity the avoidance added to the paper's law
        self.detour_p = np.zeros((self.n, 3))
        self.detour_v = np.zeros((self.n, 3))
        # the (n, phi) commanded over the last load and bank roll-in times: what the airframe is
        # estimated to fly is their average (level flight before the start; sized at the first tick)
        self.n_hist = self.phi_hist = None
        self.escape = np.full(self.n, -1)  # the escape flown per UAV (index into escapes), -1: none
        self.escape_from = np.zeros((self.n, m), dtype=bool)  # the objects it escapes from
        # each UAV's airframe (one for all unless the formation is mixed), computed once
        rolls = (prm.roll_in_s, prm.bank_roll_in_s, prm.load_roll_in_s)
        self.mixed = bool(getattr(scenario, "mixed", False)) and hasattr(scenario, "constants_of")
        if self.mixed:
            shared = scenario.roll_in_s  # 0 at the idealized levels: the params as they are
            scale = [scenario.roll_in_s_of(i) / shared if shared > 0.0 else 1.0 for i in range(n)]
            own = [(scenario.control_limits_of(i), scenario.constants_of(i), tuple(r * scale[i] for r in rolls))
                   for i in range(n)]
        else:
            own = [(self.limits, self.airframe, rolls)] * n
        kinds: dict = {}
        self.kind = np.array([kinds.setdefault((repr(lim), repr(af), r), len(kinds)) for lim, af, r in own])
        self.airframes = [None] * len(kinds)
        for (lim, af, r), j in zip(own, self.kind):
            if self.airframes[j] is None:
                self.airframes[j] = _airframe(lim, af, *r)
        per_uav = [self.airframes[j] for j in self.kind]
        for name in ("g", "mass", "c0", "c1", "a_max", "n_slack", "n_top", "tan_bank", "t_lo", "t_hi", "roll_in_s"):
            setattr(self, f"_{name}", np.array([getattr(a, name) for a in per_uav]))  # (n,) per UAV
        self.escapes = per_uav[0].escapes  # UAV 0's (every UAV's unless mixed)
        self.pull_up = per_uav[0].pull_up
        self._ensemble_state = None

    # --- the state of one run, with a run axis (the single-run form is R = 1) ----------------
    def _single_state(self, dt: float | None) -> dict:
        if self.n_hist is None and dt is not None:  # the roll-in times in ticks of this run's guidance period
            self.n_hist, self.phi_hist = self._histories(1, dt)
            self.n_hist, self.phi_hist = self.n_hist[0], self.phi_hist[0]
        return {key: getattr(self, key)[None] for key in STATE if getattr(self, key) is not None}

    def _keep_single(self, st: dict) -> None:
        for key, value in st.items():
            setattr(self, key, value[0])

    def _histories(self, runs: int, dt: float):
        """Level flight before the start, over the longest roll-in of any UAV (each UAV's
        average is over its own last ticks)."""
        n_len = max(max(int(round(a.load_roll_in_s / dt)), 1) for a in self.airframes)
        phi_len = max(max(int(round(a.bank_roll_in_s / dt)), 1) for a in self.airframes)
        return np.ones((runs, self.n, n_len)), np.zeros((runs, self.n, phi_len))

    # --- the safety filter -------------------------------------------------------------
    def constraints(self, inp: LawInput, nominal: np.ndarray):
        """Per UAV a list of (w, b, k): the half-space w . a >= b (w a horizontal unit
        vector) that passing object k at the wanted distance requires."""
        st = self._single_state(None)
        has, w, need = self._constraints(st, inp.dt, inp.p[None], inp.v[None], inp.object_p[None],
                                         inp.object_v[None], inp.visible[None], inp.object_radius,
                                         inp.radii.uav_m, nominal[None])
        self._keep_single(st)
        return [[(w[0, i, k], float(need[0, i, k]), int(k)) for k in np.flatnonzero(has[0, i])] for i in range(self.n)]

    def _constraints(self, st, dt, p, v, obj_p, obj_v, visible, object_radius, uav_m, nominal):
        """The constraints of every run's UAVs (R,n,m): which pairs have one, its w (R,n,m,3)
        and b (R,n,m); the sides chosen are kept in ``st``. The geometry is taken when a
        command given now acts: the UAV keeps its last command for the lag (unless the object
        is abeam by then: the geometry of now)."""
        prm = self.params
        R, n, m = visible.shape
        seen = visible.copy()
        if not prm.avoid_uavs:
            seen[:, :, :n] = False
        side_all = st["side"]
        side_all[~seen] = 0.0
        has = np.zeros((R, n, m), dtype=bool)
        w_out = np.zeros((R, n, m, 3))
        need_out = np.zeros((R, n, m))
        r, i, k = np.nonzero(seen)
        if not len(r):
            return has, w_out, need_out
        rel = obj_p[r, i, k] - p[r, i]
        v_now = (v[r, i] - obj_v[r, i, k])[:, :2]
        speed_now = _hypot(v_now[:, 0], v_now[:, 1])
        ahead = rel[:, 0] * v_now[:, 0] + rel[:, 1] * v_now[:, 1]
        gone = (ahead <= 0.0) | (speed_now < 1e-6)  # abeam or behind now: no longer in the way
        side_all[r[gone], i[gone], k[gone]] = 0.0
        wanted = uav_m + object_radius[k] + prm.clearance_m
        keep = ~gone
        if not self.horizontal:  # the region is a ball: a vertical offset counts too
            wanted = np.sqrt(np.maximum(wanted * wanted - rel[:, 2] * rel[:, 2], 0.0))
            keep &= wanted != 0.0
        # time enough to react later (a turn needs ~V / a_max, a few seconds)
        keep &= ~(ahead > speed_now * speed_now * prm.horizon_s)
        if not keep.any():
            return has, w_out, need_out
        r, i, k, rel, v_now, speed_now, wanted = r[keep], i[keep], k[keep], rel[keep], v_now[keep], speed_now[keep], wanted[keep]
        a_max, roll = self._a_max[i], self._roll_in_s[i]
        turn = st["last_accel"][r, i, :2]
        normal_now = np.stack([-v_now[:, 1], v_now[:, 0]], axis=-1) / speed_now[:, None]
        turning = turn[:, 0] * normal_now[:, 0] + turn[:, 1] * normal_now[:, 1]  # the lateral acceleration held
        need_for, frame = {}, {}
        for s_ in (1.0, -1.0):
            # the lag of a turn to side s_: half the build-up from the present lateral
            # acceleration to the full turn (a reversal takes twice a roll-in), plus half a tick
            lag = (0.5 * roll * np.minimum(np.abs(s_ * a_max - turning) / a_max, 2.0) + 0.5 * dt)[:, None]
            v_rel = v_now + turn * lag
            r_xy = rel[:, :2] - (v_now * lag + 0.5 * turn * lag * lag)
            abeam = (r_xy[:, 0] * v_rel[:, 0] + r_xy[:, 1] * v_rel[:, 1] <= 0.0)[:, None]
            r_xy, v_rel = np.where(abeam, rel[:, :2], r_xy), np.where(abeam, v_now, v_rel)
            speed = _hypot(v_rel[:, 0], v_rel[:, 1])
            u = v_rel / speed[:, None]
            normal = np.stack([-u[:, 1], u[:, 0]], axis=-1)
            lateral = r_xy[:, 0] * normal[:, 0] + r_xy[:, 1] * normal[:, 1]  # > 0: the object on the +90 deg side
            d2 = r_xy[:, 0] * r_xy[:, 0] + r_xy[:, 1] * r_xy[:, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                need_for[s_] = np.where(d2 <= wanted * wanted, math.inf,  # inside the wanted circle: all the turn there is
                                        2.0 * speed * speed * (wanted + s_ * lateral) / (d2 - wanted * wanted))
            frame[s_] = (normal, lateral)
        # a new pair's side: the one the turn is easier to (away from the object, unless the UAV
        # is already turning the other way); but the side the UAV wants to go (its consensus and
        # tracking) when the object is within the wanted distance of the path and that side is
        # within the turn it can make
        lat_plus = frame[1.0][1]
        easier = np.where(need_for[1.0] != need_for[-1.0], np.where(need_for[-1.0] < need_for[1.0], -1.0, 1.0),
                          np.where(lat_plus != 0.0, -np.copysign(1.0, lat_plus), 1.0))
        wish = np.copysign(1.0, nominal[r, i, 0] * normal_now[:, 0] + nominal[r, i, 1] * normal_now[:, 1])
        plus = wish > 0.0
        switch = ((np.abs(np.where(plus, lat_plus, frame[-1.0][1])) < wanted) & (wish != easier)
                  & (np.where(plus, need_for[1.0], need_for[-1.0]) <= a_max))
        side = side_all[r, i, k]
        side = np.where(side == 0.0, np.where(switch, wish, easier), side)
        left = side > 0.0
        need = np.where(left, need_for[1.0], need_for[-1.0])
        act = ~(need <= -a_max)  # else far from mattering: not even a full turn toward it would bring it in
        r, i, k, side, need, left = r[act], i[act], k[act], side[act], need[act], left[act]
        side_all[r, i, k] = side
        normal = np.where(left[:, None], frame[1.0][0][act], frame[-1.0][0][act])
        has[r, i, k] = True
        need_out[r, i, k] = need
        w_out[r, i, k, 0] = side * normal[:, 0]
        w_out[r, i, k, 1] = side * normal[:, 1]
        return has, w_out, need_out

    def _filter(self, nominal, has, w, need):
        """The nominal acceleration projected onto the constraints (each UAV's in the order of
        its objects, cyclically); which bind; escape mode."""
        accel = nominal.copy()
        a_max = self._a_max[:, None]
        b_all = np.minimum(need, a_max)
        for _ in range(PROJECTION_SWEEPS):  # a sweep that moves nothing leaves the next ones nothing to move
            for k in np.flatnonzero(has.any(axis=(0, 1))):
                wk = w[:, :, k]
                gap = b_all[:, :, k] - (wk[..., 0] * accel[..., 0] + wk[..., 1] * accel[..., 1] + wk[..., 2] * accel[..., 2])
                move = has[:, :, k] & (gap > 1e-9)
                accel = np.where(move[..., None], accel + gap[..., None] * wk, accel)
        dot = (w[..., 0] * nominal[:, :, None, 0] + w[..., 1] * nominal[:, :, None, 1]
               + w[..., 2] * nominal[:, :, None, 2])
        active = has & (need > dot + 1e-9)
        cornered = (active & (need >= a_max)).any(axis=2)
        return accel, active, cornered

    # --- the escape through the third dimension ----------------------------------------
    def _command_accel(self, lift_frame, v, airspeed, escaping, u=None):
        """The inertial acceleration that flies (g n sin(phi), g n cos(phi)) = ``lift_frame``
        (rows) at velocity ``v`` and airspeed ``airspeed``: thrust at its minimum while
        escaping (slower turns tighter) and holding the speed floor and ceiling. ``u``: the
        UAV's airframe (:class:`_Airframe`, or per-UAV arrays broadcast to the rows; default
        UAV 0's). Returns the acceleration and the along-track part."""
        prm = self.params
        u = u or self.airframes[self.kind[0]]
        g, m = u.g, u.mass
        speed = np.maximum(np.linalg.norm(v, axis=-1), 1e-6)
        v_h = np.maximum(np.hypot(v[..., 0], v[..., 1]), 1e-6)
        cc, sc, cg, sg = v[..., 0] / v_h, v[..., 1] / v_h, v_h / speed, v[..., 2] / speed
        lat, lift = lift_frame[..., 0], lift_frame[..., 1]
        va2 = np.square(np.maximum(airspeed, 1.0))
        d = u.c0 * va2 + u.c1 * (lat * lat + lift * lift) / (g * g) / va2
        lo = (u.t_lo - d) / m - g * sg
        hi = (u.t_hi - d) / m - g * sg
        va = np.sqrt(va2)
        a_v = np.where(escaping, lo, 0.0)
        a_v = np.minimum(np.maximum(a_v, prm.speed_rate_per_s * (prm.speed_floor_mps - va)),
                         prm.speed_rate_per_s * (prm.speed_ceiling_mps - va))
        a_v = np.minimum(np.maximum(a_v, lo), hi)
        a_n = lift - g * cg
        horizontal = a_v * cg - a_n * sg
        accel = np.stack([horizontal * cc - lat * sc, horizontal * sc + lat * cc, a_v * sg + a_n * cg], axis=-1)
        return accel, a_v

    @staticmethod
    def _lift_frame(n_g, phi, g):
        return np.stack([g * n_g * np.sin(phi), g * n_g * np.cos(phi)], axis=-1)

    def _rollout(self, inp: LawInput, i: int, objects):
        """Every escape flown from UAV i's present state until each of ``objects`` has passed
        its closest approach (:meth:`_rollouts` for one UAV of a single run)."""
        ks = np.array(objects)
        a = self.airframes[self.kind[i]]
        return [x[0] for x in self._rollouts(a, inp.dt, inp.p[i][None], inp.v[i][None], inp.airspeed[i][None],
                                             self.n_hist[i][None], self.phi_hist[i][None], inp.object_p[i, ks][None],
                                             inp.object_v[i, ks][None], (inp.radii.uav_m + inp.object_radius[ks])[None],
                                             np.zeros((1, len(ks)), dtype=bool))]

    def _rollouts(self, a: _Airframe, dt, p0, v0, airspeed, n_hist0, phi_hist0, obj_p, obj_v, reach, pad):
        """Every escape flown from each of P UAVs' present states (rows, one airframe ``a``)
        until each of its objects (P,K: ``pad`` marks the rows' unused columns) has passed its
        closest approach (at most ``horizon_s``), the objects on their courses. The load
        factor and the bank are each the average of their commands over their roll-in time
        (the commands already given included); a descent pulls out, wings level at n_max,
        where ``pull_out_height`` says the ground margin requires it, then flies level. A row
        stops once every escape is past its objects and out of any descent. Returns per row
        and escape (P,c) the least clearance beyond the collision regions, whether it keeps
        the ground margin (pull-out at the end included) and its command now (P,c,2)."""
        prm, g = self.params, a.g
        escapes = a.escapes
        c, P = len(escapes), len(p0)
        n_len = max(int(round(a.load_roll_in_s / dt)), 1)
        phi_len = max(int(round(a.bank_roll_in_s / dt)), 1)
        p = np.repeat(p0[:, None], c, axis=1)
        v = np.repeat(v0[:, None], c, axis=1)
        wind = (np.linalg.norm(v0, axis=-1) - airspeed)[:, None]  # the along-track wind, held
        n_hist = np.repeat(n_hist0[:, None, n_hist0.shape[-1] - n_len:], c, axis=1)
        phi_hist = np.repeat(phi_hist0[:, None, phi_hist0.shape[-1] - phi_len:], c, axis=1)
        obj_p, obj_v, reach = obj_p[:, None], obj_v[:, None], reach[:, None]
        clear = np.full((P, c, obj_p.shape[2]), math.inf)
        done = np.repeat(pad[:, None], c, axis=1)  # the padding is past from the start
        mode = np.zeros((P, c), dtype=int)  # 0 the escape, 1 pulling out, 2 level again
        safe = np.ones((P, c), dtype=bool)
        n_cmd, phi_cmd, factor = escapes[:, 0], escapes[:, 1], escapes[:, 2]
        n_pull = a.n_slack
        n_level = np.where(phi_cmd != 0.0, a.level_n, 1.0)
        phi_level = np.sign(phi_cmd) * a.level_bank
        rows = np.arange(P)  # the rows still flying
        out_clear, out_safe = np.empty((P, c)), np.empty((P, c), dtype=bool)
        first = None
        steps = max(int((prm.horizon_s + ROLLOUT_PULL_OUT_S) / dt), 1) + 1
        for step in range(steps):
            rel = obj_p + obj_v * (step * dt) - p[:, :, None]  # (P,c,k,3)
            if self.horizontal:
                rel[..., 2] = 0.0
            clear = np.where(done, clear, np.minimum(clear, np.linalg.norm(rel, axis=-1) - reach))
            done |= np.einsum("pckj,pckj->pck", rel, v[:, :, None] - obj_v) <= 0.0
            speed = np.linalg.norm(v, axis=-1)
            gamma = np.arcsin(np.clip(v[..., 2] / np.maximum(speed, 1e-6), -1.0, 1.0))
            safe &= p[..., 2] >= prm.ground_margin_m
            passed = done.all(axis=-1)  # past every closest approach a descent pulls out at once
            pull = (gamma < 0.0) & (passed | (p[..., 2] - prm.ground_margin_m
                                              <= pull_out_height(speed, gamma, a.bank_roll_in_s, a, g, factor, margin_m=0.0)))
            mode = np.where((mode == 0) & pull, 1, np.where((mode == 1) & (gamma >= 0.0), 2, mode))
            n_now = np.where(mode == 1, n_pull, np.where(mode == 2, n_level, n_cmd))
            phi_now = np.where(mode == 1, 0.0, np.where(mode == 2, phi_level, phi_cmd))
            if first is None:
                first = np.stack([n_now, phi_now], axis=-1)
            stop = (passed.all(axis=1) & (gamma >= 0.0).all(axis=1)) | (step == steps - 1)
            if stop.any():  # these rows are past their objects (or out of time): their results
                out_clear[rows[stop]] = clear[stop].min(axis=-1)
                out_safe[rows[stop]] = safe[stop] & (gamma[stop] >= 0.0)  # a descent still unfinished counts as below the margin
                go = ~stop
                if not go.any():
                    break
                rows, p, v, n_hist, phi_hist, clear, done, mode, safe, n_now, phi_now, speed, obj_p, obj_v, reach, wind = (
                    x[go] for x in (rows, p, v, n_hist, phi_hist, clear, done, mode, safe, n_now, phi_now, speed,
                                    obj_p, obj_v, reach, wind))
            n_hist = np.concatenate([n_hist[..., 1:], n_now[..., None]], axis=-1)
            phi_hist = np.concatenate([phi_hist[..., 1:], phi_now[..., None]], axis=-1)
            lift = self._lift_frame(n_hist.mean(axis=-1), phi_hist.mean(axis=-1), g)
            acc, _ = self._command_accel(lift, v, speed - wind, True, a)
            p = p + v * dt + 0.5 * acc * dt * dt
            v = v + acc * dt
        return out_clear, out_safe, first

    def _choose_escapes(self, st, dt, p, v, airspeed, obj_p, obj_v, object_radius, uav_m):
        """For every UAV that escapes (``st['escape']`` != -1) the escape that keeps the most
        clearance from what it escapes (up to the wanted clearance: beyond it the earlier in
        ``escapes``, the gentler, is preferred) and the ground margin; the one flown is kept
        unless another promises clearly more. Sets the escapes and returns (rows r, i, their
        (n, phi) now: the pull-out, once the ground margin calls for it)."""
        prm = self.params
        r_all, i_all = np.nonzero(st["escape"] != -1)
        commands = np.empty((len(r_all), 2))
        for j, a in enumerate(self.airframes):  # the UAVs of one airframe at once
            sel = np.flatnonzero(self.kind[i_all] == j)
            if not len(sel):
                continue
            r, i = r_all[sel], i_all[sel]
            escape_from = st["escape_from"][r, i]
            count = escape_from.sum(axis=1)
            width = int(count.max())
            # each row's objects in order, padded with its first one (marked as past)
            order = np.argsort(~escape_from, axis=1, kind="stable")[:, :width]
            pad = np.arange(width)[None] >= count[:, None]
            ks = np.where(pad, order[:, :1], order)
            rr, ii = r[:, None], i[:, None]
            clear, safe, first = self._rollouts(a, dt, p[r, i], v[r, i], airspeed[r, i], st["n_hist"][r, i],
                                                st["phi_hist"][r, i], obj_p[rr, ii, ks], obj_v[rr, ii, ks],
                                                uav_m + object_radius[ks], pad)
            for q in range(len(r)):
                score = np.where(safe[q], np.minimum(clear[q], prm.clearance_m), -math.inf)
                if not safe[q].any():  # none keeps the margin: the pull-up, wings level
                    score = np.where(np.arange(len(score)) == a.pull_up, 0.0, -math.inf)
                best = int(np.argmax(score))  # the first, the gentlest, of equals
                held = st["escape"][r[q], i[q]]
                if held >= 0:
                    # a gentler escape replaces the one flown only with a margin beyond the wanted
                    # clearance: the look-ahead's lags are the airframe's, an idealized plant answers at once
                    roomy = np.flatnonzero(safe[q, :held] & (clear[q, :held] >= prm.clearance_m + GENTLER_MARGIN_M))
                    if len(roomy):
                        best = int(roomy[0])
                    elif score[held] >= score[best] - ESCAPE_HYSTERESIS_M:
                        best = held
                st["escape"][r[q], i[q]] = best
                commands[sel[q]] = first[q, best]
        return r_all, i_all, commands

    # --- the envelope ----------------------------------------------------------------
    def _fit_envelope(self, accel, v, airspeed, avoiding, cornered):
        """``accel`` fitted into each UAV's flight envelope (arrays (R,n,...)). The vertical
        part of the demand is kept as the along-track part is limited: a horizontal demand the
        thrust cannot meet must not leak into the normal axis when gamma != 0 (at gamma > 0 an
        unmeetable deceleration would otherwise become a pull-up, and the pull-up a loop).
        Written out per component: it runs every tick for every UAV."""
        prm = self.params
        g, m = self._g, self._mass
        vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
        v_h = np.maximum(np.hypot(vx, vy), 1e-6)
        speed = np.hypot(v_h, vz)
        cc, sc, cg, sg = vx / v_h, vy / v_h, v_h / speed, vz / speed  # chi and gamma of (7)
        ax, ay, az = accel[..., 0], accel[..., 1], accel[..., 2]
        along_h = ax * cc + ay * sc
        wanted_v = along_h * cg + az * sg
        wanted_lat = ay * cc - ax * sc  # g n sin(phi)
        n_top = self._n_top  # a hair inside: rounding must not touch the clip
        tan_bank = self._tan_bank
        lift_low = g * prm.vertical_load_min
        level = g * cg
        # avoiding: the lateral part first, up to the level turn, and no turn steeper than the
        # level bank (bank is an airframe's slow channel: lift added while it rolls climbs)
        lateral_first = np.minimum(np.abs(wanted_lat),
                                   np.minimum(np.sqrt(np.maximum(n_top * n_top - level * level, 0.0)), level * tan_bank))
        lift_cap = np.maximum(np.sqrt(np.maximum(n_top * n_top - lateral_first * lateral_first, 0.0)), lift_low)
        lift_floor = np.maximum(lift_low, lateral_first / tan_bank)
        airspeed2 = np.square(np.maximum(airspeed, 1.0))
        rate = prm.speed_rate_per_s
        v_lo = rate * (prm.speed_floor_mps - np.sqrt(airspeed2))
        v_hi = rate * (prm.speed_ceiling_mps - np.sqrt(airspeed2))
        t_lo, t_hi = self._t_lo, self._t_hi
        c0, c1 = self._c0, self._c1
        cos_g = np.maximum(cg, 0.1)

        def lift_and_lateral(a_v):
            lift_v = (az - a_v * sg) / cos_g + level  # g n cos(phi) that keeps the vertical demand
            lift = np.where(avoiding, np.minimum(np.maximum(np.maximum(lift_v, level), lift_floor), lift_cap),
                            np.minimum(np.maximum(lift_v, lift_low), n_top))
            cap = np.minimum(np.sqrt(np.maximum(n_top * n_top - lift * lift, 0.0)), np.maximum(lift, 0.0) * tan_bank)
            return lift, np.minimum(np.maximum(wanted_lat, -cap), cap)

        def along(lift, a_lat):
            d = c0 * airspeed2 + c1 * (a_lat * a_lat + lift * lift) / (g * g) / airspeed2  # drag (66)
            lo = (t_lo - d) / m - g * sg
            hi = (t_hi - d) / m - g * sg
            a_v = np.where(cornered, lo, wanted_v)  # out of turn: slow down to turn tighter
            a_v = np.minimum(np.maximum(a_v, v_lo), v_hi)
            return np.minimum(np.maximum(a_v, lo), hi)

        lift, a_lat = lift_and_lateral(wanted_v)
        lift, a_lat = lift_and_lateral(along(lift, a_lat))
        a_v = along(lift, a_lat)  # with the drag of the final load factor
        a_n = lift - level  # along e_gamma = (-sg cc, -sg sc, cg)
        out = np.empty_like(accel)
        horizontal = a_v * cg - a_n * sg
        out[..., 0] = horizontal * cc - a_lat * sc
        out[..., 1] = horizontal * sc + a_lat * cc
        out[..., 2] = a_v * sg + a_n * cg
        return out

    # --- one tick of R runs ---------------------------------------------------------------
    def _tick(self, st, dt, p, v, airspeed, obj_p, obj_v, visible, object_radius, uav_m, nominal):
        """The filtered, envelope-fitted acceleration of every UAV of R runs (R,n,3) from
        their state ``st`` (advanced in place), and what the output reports."""
        prm = self.params
        # undo the detour, the vertical part with the horizontal: a damped spring on it
        back = -(prm.return_rate_rad_s**2 * st["detour_p"]
                 + 2 * prm.return_damping * prm.return_rate_rad_s * st["detour_v"])
        wish = nominal + back
        has, w, need = self._constraints(st, dt, p, v, obj_p, obj_v, visible, object_radius, uav_m, wish)
        filtered, active, cornered = self._filter(wish, has, w, need)
        avoiding = active.any(axis=2)
        accel = self._fit_envelope(filtered, v, airspeed, avoiding, cornered)
        self._update_escapes(st, p, v, obj_p, obj_v, visible, active, cornered)
        if (st["escape"] != -1).any():
            r, i, command = self._choose_escapes(st, dt, p, v, airspeed, obj_p, obj_v, object_radius, uav_m)
            u = _Rows(self, i)
            accel[r, i] = self._command_accel(self._lift_frame(command[:, 0], command[:, 1], u.g), v[r, i],
                                              airspeed[r, i], True, u)[0]
        escaping = st["escape"] >= 0
        pending = avoiding | cornered | escaping | self._detour_pending(st)
        if pending.any():
            # the detour: how this differs from the paper's law flown within the same envelope
            # (a UAV with none pending forgets its remainders: their spring would pull forever)
            plain = self._fit_envelope(nominal, v, airspeed, np.zeros(avoiding.shape, bool), np.zeros(avoiding.shape, bool))
            self._track_detour(st, accel - plain, pending, dt)
        else:
            st["detour_p"] = np.zeros_like(st["detour_p"])
            st["detour_v"] = np.zeros_like(st["detour_v"])
        st["last_accel"] = accel
        self._track_commands(st, accel, v)
        return accel, active | st["escape_from"], cornered

    def __call__(self, inp: LawInput) -> LawOutput:
        """The filtered, envelope-fitted acceleration of every UAV."""
        paper = self.paper
        neighbours = None if inp.exact_links else (inp.neighbour_p, inp.neighbour_v)
        nominal = (paper.consensus(inp.p, inp.v, neighbours)
                   - paper.k_g * paper.tracking_gradient(inp.p, inp.v, inp.t, (inp.reference_p, inp.reference_v)))
        st = self._single_state(inp.dt)
        accel, active, cornered = self._tick(st, inp.dt, inp.p[None], inp.v[None], inp.airspeed[None],
                                             inp.object_p[None], inp.object_v[None], inp.visible[None],
                                             inp.object_radius, inp.radii.uav_m, nominal[None])
        self._keep_single(st)
        accel, active, cornered = accel[0], active[0], cornered[0]
        return LawOutput(accel=accel, avoidance_accel=accel - nominal, active=active,
                         diagnostics={"cornered": cornered, "escape": self.escape.copy(),
                                      "detour_m": np.linalg.norm(self.detour_p, axis=1)})

    # --- the ensemble form: R runs at once (uavform.sim.ensemble) --------------------------
    def ensemble(self, inp) -> LawOutput:
        """The commands of R runs at once from an :class:`~uavform.sim.ensemble.EnsembleLawInput`
        (exact information), each run's those of its single-run form: the state of every run
        is kept by its index (``inp.runs``; a run that left the ensemble is not asked again),
        and a tick asked again for some runs (after others were dropped) starts again from
        their state before it. Arrays (R,n,...)."""
        R = len(inp.p)
        runs = np.arange(R) if getattr(inp, "runs", None) is None else np.asarray(inp.runs)
        t = np.broadcast_to(np.asarray(inp.t, dtype=float), (R,))
        ens = self._ensemble_state
        if ens is None:
            size = int(runs.max()) + 1
            m = inp.visible.shape[-1]
            n_hist, phi_hist = self._histories(size, inp.dt)
            ens = self._ensemble_state = {
                "side": np.zeros((size, self.n, m)), "last_accel": np.zeros((size, self.n, 3)),
                "detour_p": np.zeros((size, self.n, 3)), "detour_v": np.zeros((size, self.n, 3)),
                "n_hist": n_hist, "phi_hist": phi_hist, "escape": np.full((size, self.n), -1),
                "escape_from": np.zeros((size, self.n, m), dtype=bool), "t": np.full(size, np.nan)}
            self._ensemble_before = {key: value.copy() for key, value in ens.items()}
        before = self._ensemble_before
        again = runs[ens["t"][runs] == t]
        for key in STATE:
            if len(again):
                ens[key][again] = before[key][again]
            before[key][runs] = ens[key][runs]
        st = {key: ens[key][runs] for key in STATE}
        p, v = inp.p, inp.v
        paper = self.paper
        nominal = (-paper.k_p * (paper.laplacian @ (p - paper.offsets)) - paper.k_v * (paper.laplacian @ v)
                   - paper.k_g * np.where(paper._reference_rows, paper._position_gain * (p - inp.reference_p)
                                          + paper._velocity_gain * (v - inp.reference_v), 0.0))
        n, m = self.n, inp.visible.shape[-1]
        obj_p = np.broadcast_to(inp.object_p[:, None], (R, n, m, 3))
        obj_v = np.broadcast_to(inp.object_v[:, None], (R, n, m, 3))
        accel, active, cornered = self._tick(st, inp.dt, p, v, inp.airspeed, obj_p, obj_v, inp.visible,
                                             inp.object_radius, inp.radii.uav_m, nominal)
        for key in STATE:
            ens[key][runs] = st[key]
        ens["t"][runs] = t
        return LawOutput(accel=accel, avoidance_accel=accel - nominal, active=active,
                         diagnostics={"cornered": cornered, "escape": st["escape"].copy(),
                                      "detour_m": np.linalg.norm(st["detour_p"], axis=-1)})

    def _update_escapes(self, st, p, v, obj_p, obj_v, visible, active, cornered):
        """A UAV escapes (flies one of ``escapes``) from the objects no level turn passes at the
        wanted distance, from the tick it finds so until each has passed its closest approach."""
        escape_from = st["escape_from"]
        if not (cornered.any() or escape_from.any()):
            return  # the common tick: nothing to escape
        rel = obj_p - p[:, :, None]
        closing = np.einsum("rikj,rikj->rik", np.nan_to_num(rel), v[:, :, None] - np.nan_to_num(obj_v)) > 0.0
        escape_from &= visible & closing
        escape_from |= active & cornered[..., None]
        escape = st["escape"]
        escape[~escape_from.any(axis=-1)] = -1
        escape[(escape < 0) & escape_from.any(axis=-1)] = -2  # to be chosen

    def _track_commands(self, st, accel, v):
        """The (n, phi) this tick's acceleration commands (the inverse map's atan branch: n
        takes the sign of the lift in the vertical plane) joins the roll-in histories."""
        g = self._g
        v_h = np.maximum(np.hypot(v[..., 0], v[..., 1]), 1e-6)
        speed = np.maximum(np.linalg.norm(v, axis=-1), 1e-6)
        cc, sc, cg, sg = v[..., 0] / v_h, v[..., 1] / v_h, v_h / speed, v[..., 2] / speed
        lat = accel[..., 1] * cc - accel[..., 0] * sc
        vertical = cg * (accel[..., 2] + g) - sg * (accel[..., 0] * cc + accel[..., 1] * sc)
        sign = np.where(vertical >= 0.0, 1.0, -1.0)
        st["n_hist"] = np.concatenate([st["n_hist"][..., 1:], (sign * np.hypot(lat, vertical) / g)[..., None]], axis=-1)
        st["phi_hist"] = np.concatenate([st["phi_hist"][..., 1:],
                                         np.arctan2(lat * sign, np.abs(vertical))[..., None]], axis=-1)

    @staticmethod
    def _detour_pending(st):
        return ((np.linalg.norm(st["detour_p"], axis=-1) > DETOUR_DONE_M)
                | (np.linalg.norm(st["detour_v"], axis=-1) > DETOUR_DONE_MPS))

    @staticmethod
    def _track_detour(st, extra, pending, dt):
        """Integrate the acceleration beyond the paper's law while an avoidance acts and until
        its detour is undone, the vertical part with the horizontal; forget it once it is."""
        st["detour_v"] = np.where(pending[..., None], st["detour_v"] + extra * dt, 0.0)
        st["detour_p"] = np.where(pending[..., None], st["detour_p"] + st["detour_v"] * dt, 0.0)


class _Rows:
    """The airframe constants of the UAVs ``i`` (one row each), as :meth:`LimitAware._command_accel` reads them."""

    def __init__(self, law: LimitAware, i: np.ndarray):
        self.g, self.mass = law._g[i], law._mass[i]
        self.c0, self.c1, self.t_lo, self.t_hi = law._c0[i], law._c1[i], law._t_lo[i], law._t_hi[i]
