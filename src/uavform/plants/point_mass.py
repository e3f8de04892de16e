"""The paper's point-mass aircraft (3)-(4), flown by (n, phi, T) after saturation.

State per UAV: position [x, y, h] and (V, gamma, chi). Drag (66) with the airspeed
V - V_w (V_w the gust component along the velocity). The controls are held over the
guidance tick; the state is integrated with classical RK4 at ``timing.integration_step_s``
(the last step of a tick shortened to land on the tick). Thrust along the velocity,
coordinated flight and instant controls: the paper's idealisations, kept as printed.

The equations divide by V and cos(gamma): a run ends (``speed_collapse``) if V falls below
``MIN_SPEED_MPS`` or |gamma| reaches ``MAX_ABS_GAMMA_RAD``, before they become singular.
"""

from __future__ import annotations

import math

import numpy as np

from uavform.guidance.inverse_map import drag_coefficients
from uavform.plants.base import Command, Fault, PlantState, kinematic_fault

MIN_SPEED_MPS = 1.0
MAX_ABS_GAMMA_RAD = math.radians(89.0)


class PointMass:
    level = "point-mass"
    extra_names = ("airspeed_mps", "wind_along_mps")

    def __init__(self, scenario, wind):
        self.params = scenario.airframe.constants()
        self._drag_c0, self._drag_c1 = drag_coefficients(self.params)
        self.wind = wind
        self.step = scenario.timing.integration_step_s
        self.uav_ids = [u.id for u in scenario.uavs]
        self.p = scenario.initial_positions()
        self.speed = np.array([u.speed_mps for u in scenario.uavs], dtype=float)
        self.gamma = np.radians([u.gamma_deg for u in scenario.uavs])
        self.chi = np.radians([u.chi_deg for u in scenario.uavs])
        self._unit = None  # the unit velocities of the current state, once advanced
        self._wind_along = self._wind_along_track(0.0, self.p[:, 2], self.gamma, self.chi)

    def velocity(self, speed=None, gamma=None, chi=None) -> np.ndarray:
        speed = self.speed if speed is None else speed
        gamma = self.gamma if gamma is None else gamma
        chi = self.chi if chi is None else chi
        cg = np.cos(gamma)
        return speed[:, None] * np.stack([cg * np.cos(chi), cg * np.sin(chi), np.sin(gamma)], axis=1)

    def _wind_along_track(self, t, h, gamma, chi):
        unit = np.stack([np.cos(gamma) * np.cos(chi), np.cos(gamma) * np.sin(chi), np.sin(gamma)], axis=1)
        return self.wind.along_track(t, h, unit)

    @staticmethod
    def _unit_velocity(cos_angles, sin_angles):
        """Unit velocities (n,3) from cos and sin of the (gamma, chi) rows (2,n)."""
        cg, cc = cos_angles
        sg, sc = sin_angles
        return np.stack([cg * cc, cg * sc, sg], axis=1)

    def _derivatives(self, y, wind_along, out, cos_angles=None, sin_angles=None):
        """dy/dt of (4) into ``out`` with the tick's held controls (set by advance); cos and
        sin of y's (gamma, chi) rows may be passed when the caller has them."""
        # gamma and chi are adjacent rows of y: one cos and one sin call for both (the same
        # floats as one call each)
        cg, cc = np.cos(y[4:6]) if cos_angles is None else cos_angles
        sg, sc = np.sin(y[4:6]) if sin_angles is None else sin_angles
        speed = y[3]
        va2 = np.square(speed - wind_along)
        d = self._drag_c0 * va2 + self._c1_n_g2 / va2  # (66)
        v_horizontal = speed * cg
        np.multiply(v_horizontal, cc, out=out[0])
        np.multiply(v_horizontal, sc, out=out[1])
        np.multiply(speed, sg, out=out[2])
        out[3] = (self._thrust - d) / self._mass - self._g * sg
        out[4] = self._g / speed * (self._n_cos_phi - cg)
        np.divide(self._lateral, v_horizontal, out=out[5])
        return out

    def state(self) -> PlantState:
        velocity = self.speed[:, None] * self._unit if self._unit is not None else self.velocity()
        return PlantState(p=self.p.copy(), v=velocity,
                          extras={"airspeed_mps": self.speed - self._wind_along,
                                  "wind_along_mps": self._wind_along.copy()})

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        y = np.vstack([self.p.T, self.speed, self.gamma, self.chi])
        n_steps = max(1, math.ceil(dt / self.step - 1e-9))
        h_step = dt / n_steps
        # the controls are held over the tick: their products are formed once, in the same
        # order as inside (4) and (66), so the floats are those of forming them per stage
        params = self.params
        self._mass, self._g, self._thrust = params.mass_kg, params.g_mps2, command.thrust_n
        self._n_cos_phi = command.n_g * np.cos(command.phi_rad)
        self._lateral = params.g_mps2 * command.n_g * np.sin(command.phi_rad)
        self._c1_n_g2 = self._drag_c1 * np.square(command.n_g)
        k1, k2, k3, k4 = (np.empty_like(y) for _ in range(4))
        half, sixth = h_step / 2, h_step / 6
        along_track = self.wind.along_track
        tk = t
        fault = None
        for _ in range(n_steps):
            # The wind is sampled once per integration step and held over its RK stages: the
            # turbulence is piecewise constant anyway and the shear varies over metres.
            cos_angles, sin_angles = np.cos(y[4:6]), np.sin(y[4:6])
            wind_along = along_track(tk, y[2], self._unit_velocity(cos_angles, sin_angles))
            self._derivatives(y, wind_along, k1, cos_angles, sin_angles)
            self._derivatives(y + half * k1, wind_along, k2)
            self._derivatives(y + half * k2, wind_along, k3)
            self._derivatives(y + h_step * k3, wind_along, k4)
            y = y + sixth * (k1 + 2 * k2 + 2 * k3 + k4)
            tk += h_step
            fault = self._fault(y, tk)
            if fault:
                break
        self.p, self.speed, self.gamma, self.chi = y[:3].T.copy(), y[3], y[4], y[5]
        # the unit velocity at the new state serves the wind here and the velocity in state()
        self._unit = self._unit_velocity(np.cos(y[4:6]), np.sin(y[4:6]))
        self._wind_along = along_track(tk, self.p[:, 2], self._unit)
        return fault

    def _fault(self, y, t) -> Fault | None:
        if not (np.isfinite(y).all() and (y[2] > 0).all() and (y[3] >= MIN_SPEED_MPS).all()
                and (np.abs(y[4]) < MAX_ABS_GAMMA_RAD).all()):
            fault = kinematic_fault(y[:3].T, self.velocity(y[3], y[4], y[5]), t, self.uav_ids)
            if fault:
                return fault
            i = int(np.flatnonzero((y[3] < MIN_SPEED_MPS) | (np.abs(y[4]) >= MAX_ABS_GAMMA_RAD))[0])
            return Fault("speed_collapse", f"UAV {self.uav_ids[i]} at V = {y[3, i]:.2f} m/s, "
                         f"gamma = {math.degrees(y[4, i]):.1f} deg: the point-mass equations are singular", t, i)
        return None
