"""The double integrator (8), the model the law is designed on: p' = v, v' = U.

Accelerations in, no limits, no wind (the paper's design model has neither). The command
is constant over a tick, so the integration is exact: p += v dt + U dt^2/2, v += U dt.
"""

from __future__ import annotations

from uavform.plants.base import Command, Fault, PlantState, kinematic_fault


class DoubleIntegrator:
    level = "double-integrator"
    extra_names: tuple[str, ...] = ()

    def __init__(self, scenario):
        self.p = scenario.initial_positions()
        self.v = scenario.initial_velocities()
        self.uav_ids = [u.id for u in scenario.uavs]

    def state(self) -> PlantState:
        return PlantState(p=self.p.copy(), v=self.v.copy())

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        a = command.accel
        self.p = self.p + self.v * dt + 0.5 * a * dt * dt
        self.v = self.v + a * dt
        return kinematic_fault(self.p, self.v, t + dt, self.uav_ids)
