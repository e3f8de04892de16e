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

    def _derivatives(self, y, cmd: Command, wind_along, out):
        speed, gamma, chi = y[3], y[4], y[5]
        p = self.params
        cg, sg = np.cos(gamma), np.sin(gamma)
        va2 = np.square(speed - wind_along)
        d = self._drag_c0 * va2 + self._drag_c1 * self._n_g2 / va2  # (66)
        v_horizontal = speed * cg
        out[0] = v_horizontal * np.cos(chi)
        out[1] = v_horizontal * np.sin(chi)
        out[2] = speed * sg
        out[3] = (cmd.thrust_n - d) / p.mass_kg - p.g_mps2 * sg
        out[4] = p.g_mps2 / speed * (cmd.n_g * self._cos_phi - cg)
        out[5] = self._lateral / v_horizontal
        return out

    def state(self) -> PlantState:
        return PlantState(p=self.p.copy(), v=self.velocity(),
                          extras={"airspeed_mps": self.speed - self._wind_along,
                                  "wind_along_mps": self._wind_along.copy()})

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        y = np.vstack([self.p.T, self.speed, self.gamma, self.chi])
        n_steps = max(1, math.ceil(dt / self.step - 1e-9))
        h_step = dt / n_steps
        self._cos_phi = np.cos(command.phi_rad)
        self._lateral = self.params.g_mps2 * command.n_g * np.sin(command.phi_rad)
        self._n_g2 = np.square(command.n_g)
        k1, k2, k3, k4 = (np.empty_like(y) for _ in range(4))
        tk = t
        fault = None
        for _ in range(n_steps):
            # The wind is sampled once per integration step and held over its RK stages: the
            # turbulence is piecewise constant anyway and the shear varies over metres.
            wind_along = self._wind_along_track(tk, y[2], y[4], y[5])
            self._derivatives(y, command, wind_along, k1)
            self._derivatives(y + h_step / 2 * k1, command, wind_along, k2)
            self._derivatives(y + h_step / 2 * k2, command, wind_along, k3)
            self._derivatives(y + h_step * k3, command, wind_along, k4)
            y = y + h_step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            tk += h_step
            fault = self._fault(y, tk)
            if fault:
                break
        self.p, self.speed, self.gamma, self.chi = y[:3].T.copy(), y[3], y[4], y[5]
        self._wind_along = self._wind_along_track(tk, self.p[:, 2], self.gamma, self.chi)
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
