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

from ..inverse_map import drag
from .base import Command, Fault, PlantState, kinematic_fault

MIN_SPEED_MPS = 1.0
MAX_ABS_GAMMA_RAD = math.radians(89.0)


class PointMass:
    level = "point-mass"
    extra_names = ("airspeed_mps", "wind_along_mps")

    def __init__(self, scenario, wind):
        self.params = scenario.airframe.constants()
        self.wind = wind
        self.step = scenario.timing.integration_step_s
        self.uav_ids = [u.id for u in scenario.uavs]
        self.p = scenario.initial_positions()
        self.speed = np.array([u.speed_mps for u in scenario.uavs], dtype=float)
        self.gamma = np.radians([u.gamma_deg for u in scenario.uavs])
        self.chi = np.radians([u.chi_deg for u in scenario.uavs])
        self._wind_along = np.zeros(len(self.uav_ids))

    def velocity(self, speed=None, gamma=None, chi=None) -> np.ndarray:
        speed = self.speed if speed is None else speed
        gamma = self.gamma if gamma is None else gamma
        chi = self.chi if chi is None else chi
        cg = np.cos(gamma)
        return speed[:, None] * np.stack([cg * np.cos(chi), cg * np.sin(chi), np.sin(gamma)], axis=1)

    def _wind_along_track(self, t, h, gamma, chi):
        unit = np.stack([np.cos(gamma) * np.cos(chi), np.cos(gamma) * np.sin(chi), np.sin(gamma)], axis=1)
        return self.wind.along_track(t, h, unit)

    def _derivatives(self, t, y, cmd: Command):
        h, speed, gamma, chi = y[2], y[3], y[4], y[5]
        g, m = self.params.g_mps2, self.params.mass_kg
        cg, sg = np.cos(gamma), np.sin(gamma)
        wind_along = self._wind_along_track(t, h, gamma, chi)
        d = drag(speed - wind_along, cmd.n_g, self.params)
        return np.stack([
            speed * cg * np.cos(chi),
            speed * cg * np.sin(chi),
            speed * sg,
            (cmd.thrust_n - d) / m - g * sg,
            g / speed * (cmd.n_g * np.cos(cmd.phi_rad) - cg),
            g * cmd.n_g * np.sin(cmd.phi_rad) / (speed * cg),
        ])

    def state(self) -> PlantState:
        return PlantState(p=self.p.copy(), v=self.velocity(),
                          extras={"airspeed_mps": self.speed - self._wind_along,
                                  "wind_along_mps": self._wind_along.copy()})

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        y = np.vstack([self.p.T, self.speed, self.gamma, self.chi])
        n_steps = max(1, math.ceil(dt / self.step - 1e-9))
        h_step = dt / n_steps
        tk = t
        for _ in range(n_steps):
            k1 = self._derivatives(tk, y, command)
            k2 = self._derivatives(tk + h_step / 2, y + h_step / 2 * k1, command)
            k3 = self._derivatives(tk + h_step / 2, y + h_step / 2 * k2, command)
            k4 = self._derivatives(tk + h_step, y + h_step * k3, command)
            y = y + h_step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            tk += h_step
            fault = self._fault(y, tk)
            if fault:
                break
        self.p, self.speed, self.gamma, self.chi = y[:3].T.copy(), y[3], y[4], y[5]
        self._wind_along = self._wind_along_track(tk, self.p[:, 2], self.gamma, self.chi)
        return fault

    def _fault(self, y, t) -> Fault | None:
        p = y[:3].T
        fault = kinematic_fault(p, self.velocity(y[3], y[4], y[5]), t, self.uav_ids)
        if fault:
            return fault
        bad = (y[3] < MIN_SPEED_MPS) | (np.abs(y[4]) >= MAX_ABS_GAMMA_RAD)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            return Fault("speed_collapse", f"UAV {self.uav_ids[i]} at V = {y[3, i]:.2f} m/s, "
                         f"gamma = {math.degrees(y[4, i]):.1f} deg: the point-mass equations are singular", t, i)
        return None
