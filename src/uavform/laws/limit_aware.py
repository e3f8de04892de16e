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
4. The detour. The consensus conserves the formation's total velocity, so the sideways
   velocity of a dodge would be shared by every UAV and removed only by the weak tracking
   term. The law integrates how its horizontal acceleration differs from the paper's law
   flown within the same envelope, from the first constraint on, and adds a damped spring on
   that detour (``return_rate_rad_s``, ``return_damping``) to the nominal, until it is undone.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from uavform.guidance.inverse_map import drag_coefficients
from uavform.laws.base import Law, LawInput, LawOutput, register
from uavform.laws.escape import UAV20_ROLL_IN_S, level_turn_accel
from uavform.laws.wang_xin_2013 import WangXin2013

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
DETOUR_DONE_M, DETOUR_DONE_MPS = 0.5, 0.2  # a detour this small is over
PROJECTION_SWEEPS = 4
ENVELOPE_SLACK = 1e-6  # fraction of a limit kept free so that the inverse map's rounding stays inside it  # cyclic projections onto the constraints; one suffices for one object


class LimitAwareParams(BaseModel):
    """Params of ``limit_aware`` (defaults: the uav20 airframe and the paper's limits)."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

    clearance_m: PositiveFloat = 12.0  # wanted distance beyond the collision region r + r_k
    roll_in_s: NonNegativeFloat = UAV20_ROLL_IN_S  # the airframe's build-up of a turn
    speed_floor_mps: PositiveFloat = 35.0  # airspeed kept above (uav20 stalls at 15 m/s level, 21 m/s at 2 g)
    speed_ceiling_mps: PositiveFloat = 80.0  # airspeed kept below (uav20 overspeed: 90 m/s)
    speed_rate_per_s: PositiveFloat = 1.0  # how fast the speed barrier may be approached
    vertical_load_min: Annotated[float, Field(ge=-1.5, le=1.0, allow_inf_nan=False)] = 0.2
    avoid_uavs: bool = True  # the other UAVs in sight are objects too
    horizon_s: PositiveFloat = 6.0  # objects further than this from their closest approach wait
    return_rate_rad_s: NonNegativeFloat = 0.4  # how fast the detour an avoidance caused is undone (0: never)
    return_damping: PositiveFloat = 1.0

    @model_validator(mode="after")
    def _floor_below_ceiling(self):
        if self.speed_floor_mps >= self.speed_ceiling_mps:
            raise ValueError(f"speed_floor_mps ({self.speed_floor_mps}) below speed_ceiling_mps "
                             f"({self.speed_ceiling_mps})")
        return self


@register("limit_aware")
class LimitAware(Law):
    """The paper's consensus and tracking with a limit-aware safety filter (module docstring)."""

    Params = LimitAwareParams

    def __init__(self, scenario, params: LimitAwareParams | None = None):
        super().__init__(scenario, params or LimitAwareParams())
        self.paper = WangXin2013(scenario)  # its consensus and tracking terms
        self.n = scenario.n_uav
        m = self.n + len(scenario.obstacles)
        self.side = np.zeros((self.n, m))  # the turn side chosen per pair: +1 left, -1 right, 0 none
        self.limits = scenario.limits.to_control_limits()
        self.airframe = scenario.airframe.constants()
        self.a_max = level_turn_accel(self.limits, self.airframe.g_mps2)
        self.drag_c0, self.drag_c1 = drag_coefficients(self.airframe)
        self.horizontal = scenario.readings.avoidance_distance == "horizontal"
        self.last_accel = np.zeros((self.n, 3))  # what was commanded a tick ago: the UAV is still doing it
        # the detour: horizontal displacement and velocity the avoidance added to the paper's law
        self.detour_p = np.zeros((self.n, 2))
        self.detour_v = np.zeros((self.n, 2))

    # --- the safety filter -------------------------------------------------------------
    @staticmethod
    def _geometry(rel, v_now, turn, lag):
        """The horizontal geometry when a command given now acts: the UAV keeps its last
        command ``turn`` for ``lag`` (unless the object is abeam by then: the geometry of now).
        Returns the relative position and velocity then."""
        v_rel = v_now + turn * lag
        r_xy = rel[:2] - (v_now * lag + 0.5 * turn * lag * lag)
        if float(r_xy @ v_rel) <= 0.0:
            return rel[:2], v_now
        return r_xy, v_rel

    def constraints(self, inp: LawInput, nominal: np.ndarray):
        """Per UAV a list of (w, b, k): the half-space w . a >= b (w a horizontal unit
        vector) that passing object k at the wanted distance requires."""
        prm = self.params
        rows = [[] for _ in range(self.n)]
        seen = inp.visible.copy()
        if not prm.avoid_uavs:
            seen[:, : self.n] = False
        self.side[~seen] = 0.0
        for i, k in zip(*np.nonzero(seen)):
            rel = inp.object_p[i, k] - inp.p[i]
            v_now = (inp.v[i] - inp.object_v[i, k])[:2]
            speed_now = math.hypot(v_now[0], v_now[1])
            if float(rel[:2] @ v_now) <= 0.0 or speed_now < 1e-6:  # abeam or behind now: no longer in the way
                self.side[i, k] = 0.0
                continue
            wanted = inp.radii.uav_m + inp.object_radius[k] + prm.clearance_m
            if not self.horizontal:  # the region is a ball: a vertical offset counts too
                wanted = math.sqrt(max(wanted * wanted - rel[2] * rel[2], 0.0))
                if wanted == 0.0:
                    continue
            if float(rel[:2] @ v_now) > speed_now * speed_now * prm.horizon_s:
                continue  # time enough to react later (a turn needs ~V / a_max, a few seconds)
            turn = self.last_accel[i, :2]
            normal_now = np.array([-v_now[1], v_now[0]]) / speed_now
            turning = float(turn @ normal_now)  # the lateral acceleration the UAV is building or holding
            need_for, frame = {}, {}
            for s_ in (1.0, -1.0):
                # the lag of a turn to side s_: half the build-up from the present lateral
                # acceleration to the full turn (a reversal takes twice a roll-in), plus half a tick
                lag = 0.5 * prm.roll_in_s * min(abs(s_ * self.a_max - turning) / self.a_max, 2.0) + 0.5 * inp.dt
                r_xy, v_rel = self._geometry(rel, v_now, turn, lag)
                speed = math.hypot(v_rel[0], v_rel[1])
                u = v_rel / speed
                normal = np.array([-u[1], u[0]])
                lateral = float(r_xy @ normal)  # > 0: the object on the +90 deg side of the relative velocity
                d2 = float(r_xy @ r_xy)
                need_for[s_] = (math.inf if d2 <= wanted * wanted  # inside the wanted circle: all the turn there is
                                else 2.0 * speed * speed * (wanted + s_ * lateral) / (d2 - wanted * wanted))
                frame[s_] = (normal, lateral)
            side = self.side[i, k]
            if side == 0.0:
                # the side the turn is easier to (away from the object, unless the UAV is already
                # turning the other way); but the side the UAV wants to go (its consensus and
                # tracking) when the object is within the wanted distance of the path and that
                # side is within the turn it can make
                side = min(need_for, key=need_for.get) if need_for[1.0] != need_for[-1.0] else \
                    (-math.copysign(1.0, frame[1.0][1]) if frame[1.0][1] != 0.0 else 1.0)
                wish = math.copysign(1.0, float(nominal[i, :2] @ normal_now))
                if abs(frame[wish][1]) < wanted and wish != side and need_for[wish] <= self.a_max:
                    side = wish
            need = need_for[side]
            if need <= -self.a_max:
                continue  # far from mattering: not even a full turn toward it would bring it in
            self.side[i, k] = side
            normal = frame[side][0]
            w = np.array([side * normal[0], side * normal[1], 0.0])
            rows[i].append((w, need, k))
        return rows

    def _filter(self, nominal, rows):
        """The nominal acceleration projected onto the constraints; which bind; escape mode."""
        accel = nominal.copy()
        active = np.zeros(self.side.shape, dtype=bool)
        cornered = np.zeros(self.n, dtype=bool)
        for i, cons in enumerate(rows):
            if not cons:
                continue
            for _ in range(PROJECTION_SWEEPS):
                moved = False
                for w, need, k in cons:
                    b = min(need, self.a_max)
                    gap = b - float(w @ accel[i])
                    if gap > 1e-9:
                        accel[i] += gap * w
                        moved = True
                if not moved:
                    break
            for w, need, k in cons:
                if need > float(w @ nominal[i]) + 1e-9:
                    active[i, k] = True
                    cornered[i] |= need >= self.a_max
        return accel, active, cornered

    # --- the envelope ----------------------------------------------------------------
    def _fit_envelope(self, accel, inp: LawInput, avoiding, cornered):
        """``accel`` fitted into the flight envelope. The vertical part of the demand is kept
        as the along-track part is limited: a horizontal demand the thrust cannot meet must not
        leak into the normal axis when gamma != 0 (at gamma > 0 an unmeetable deceleration would
        otherwise become a pull-up, and the pull-up a loop). Written out per component: it runs
        every tick for every UAV."""
        prm, lim, af = self.params, self.limits, self.airframe
        g, m = af.g_mps2, af.mass_kg
        vx, vy, vz = inp.v[:, 0], inp.v[:, 1], inp.v[:, 2]
        v_h = np.maximum(np.hypot(vx, vy), 1e-6)
        speed = np.hypot(v_h, vz)
        cc, sc, cg, sg = vx / v_h, vy / v_h, v_h / speed, vz / speed  # chi and gamma of (7)
        ax, ay, az = accel[:, 0], accel[:, 1], accel[:, 2]
        along_h = ax * cc + ay * sc
        wanted_v = along_h * cg + az * sg
        wanted_lat = ay * cc - ax * sc  # g n sin(phi)
        n_top = g * lim.n_g_max * (1.0 - ENVELOPE_SLACK)  # a hair inside: rounding must not touch the clip
        tan_bank = math.tan(lim.bank_max_rad * (1.0 - ENVELOPE_SLACK))
        lift_low = g * prm.vertical_load_min
        level = g * cg
        # avoiding: the lateral part first, up to the level turn, and no turn steeper than the
        # level bank (bank is an airframe's slow channel: lift added while it rolls climbs)
        lateral_first = np.minimum(np.abs(wanted_lat),
                                   np.minimum(np.sqrt(np.maximum(n_top * n_top - level * level, 0.0)), level * tan_bank))
        lift_cap = np.maximum(np.sqrt(np.maximum(n_top * n_top - lateral_first * lateral_first, 0.0)), lift_low)
        lift_floor = np.maximum(lift_low, lateral_first / tan_bank)
        airspeed2 = np.square(np.maximum(inp.airspeed, 1.0))
        rate = prm.speed_rate_per_s
        v_lo = rate * (prm.speed_floor_mps - np.sqrt(airspeed2))
        v_hi = rate * (prm.speed_ceiling_mps - np.sqrt(airspeed2))
        t_lo = lim.thrust_min_n + ENVELOPE_SLACK * lim.thrust_max_n
        t_hi = lim.thrust_max_n * (1.0 - ENVELOPE_SLACK)
        c0, c1 = self.drag_c0, self.drag_c1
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
        out[:, 0] = horizontal * cc - a_lat * sc
        out[:, 1] = horizontal * sc + a_lat * cc
        out[:, 2] = a_v * sg + a_n * cg
        return out

    def __call__(self, inp: LawInput) -> LawOutput:
        """The filtered, envelope-fitted acceleration of every UAV."""
        paper = self.paper
        neighbours = None if inp.exact_links else (inp.neighbour_p, inp.neighbour_v)
        nominal = (paper.consensus(inp.p, inp.v, neighbours)
                   - paper.k_g * paper.tracking_gradient(inp.p, inp.v, inp.t, (inp.reference_p, inp.reference_v)))
        prm = self.params
        back = np.zeros_like(nominal)  # undo the detour: a damped spring on it
        back[:, :2] = -(prm.return_rate_rad_s**2 * self.detour_p
                        + 2 * prm.return_damping * prm.return_rate_rad_s * self.detour_v)
        rows = self.constraints(inp, nominal + back)
        filtered, active, cornered = self._filter(nominal + back, rows)
        avoiding = active.any(axis=1)
        accel = self._fit_envelope(filtered, inp, avoiding, cornered)
        pending = avoiding | cornered | self._detour_pending()
        if pending.any():
            # the detour: how this differs from the paper's law flown within the same envelope
            plain = self._fit_envelope(nominal, inp, np.zeros(self.n, bool), np.zeros(self.n, bool))
            self._track_detour(accel - plain, pending, inp.dt)
        self.last_accel = accel
        return LawOutput(accel=accel, avoidance_accel=accel - nominal, active=active,
                         diagnostics={"cornered": cornered, "detour_m": np.hypot(*self.detour_p.T)})

    def _detour_pending(self):
        return (np.hypot(*self.detour_p.T) > DETOUR_DONE_M) | (np.hypot(*self.detour_v.T) > DETOUR_DONE_MPS)

    def _track_detour(self, extra, pending, dt):
        """Integrate the horizontal acceleration beyond the paper's law while an avoidance acts
        and until its detour is undone; forget it once it is."""
        self.detour_v = np.where(pending[:, None], self.detour_v + extra[:, :2] * dt, 0.0)
        self.detour_p = np.where(pending[:, None], self.detour_p + self.detour_v * dt, 0.0)
