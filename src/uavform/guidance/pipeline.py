"""The guidance layer of every UAV: what it knows, law (43), inverse map (6), saturation.

Each tick, from the true states: the UAV's own navigated state (``sensing``, or exact),
its neighbours' states over the graph's links (``communication``, or exact and instant),
the reference (likewise), the objects it sees (``sensing``, or exact); then the law's
accelerations, the inverse map to (n, phi, T) with chi and gamma from the velocity the
UAV knows, and the saturation to the limits. The paper's assumptions are the defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavform.guidance.communication import Network
from uavform.laws.wang_xin_2013 import FormationLaw, LawOutput
from uavform.guidance.inverse_map import ControlCommand, SaturatedCommand, flight_angles, inverse_map, saturate
from uavform.config.scenario import Scenario
from uavform.guidance.sensing import Navigation


@dataclass
class GuidanceOutput:
    law: LawOutput
    raw: ControlCommand  # the inverse map before the limits
    command: SaturatedCommand
    wind_along: np.ndarray  # (n,) the V_w the inverse map used
    nav_error_m: np.ndarray | None  # (n,) |navigated - true position| when sensing is on


class Guidance:
    def __init__(self, scenario: Scenario, seed: int):
        sc = scenario
        self.law = FormationLaw(sc)
        self.params = sc.airframe.constants()
        self.limits = sc.limits.to_control_limits()
        self.readings = sc.readings
        self.network = None
        if sc.communication.enabled:
            p_ref0, v_ref = self.law.reference(0.0)
            self.network = Network(sc.communication, self.law.laplacian, sc.reference_mask(),
                                   sc.initial_positions(), sc.initial_velocities(), p_ref0, v_ref, seed)
        self.navigation = Navigation(sc.sensing, sc.n_uav, seed) if sc.sensing.enabled else None

    def __call__(self, t: float, p: np.ndarray, v: np.ndarray, wind, angles=None) -> GuidanceOutput:
        """``angles``: flight_angles(v) of the true velocity, when the caller has them."""
        nav_error = None
        p_known, v_known, seen = p, v, None
        if self.navigation is not None:
            p_known, v_known = self.navigation.own_state(t, p, v)
            seen = self.navigation.seen_objects(p, self.law.object_centers(p))
            nav_error = np.linalg.norm(p_known - p, axis=1)
        neighbours = reference = None
        if self.network is not None:
            neighbours = self.network.neighbour_views(t, p_known, v_known)
            reference = self.network.reference_views(t, *self.law.reference(t))
        out = self.law(p_known, v_known, t, neighbours, reference, seen)
        if angles is None or self.navigation is not None:
            angles = flight_angles(v_known)
        unit_v = v_known / np.maximum(angles[0], 1e-9)[:, None]
        wind_along = wind.along_track(t, p[:, 2], unit_v)
        raw = inverse_map(out.accel, v_known, self.params, wind_along, self.readings.bank_branch,
                          self.readings.drag_airspeed, angles=angles,
                          thrust_drag_load=self.readings.thrust_drag_load,
                          n_g_limits=(self.limits.n_g_min, self.limits.n_g_max))
        cmd = saturate(raw, self.limits, self.readings.saturation)
        return GuidanceOutput(out, raw, cmd, wind_along, nav_error)

    def info(self) -> dict:
        """Run-level facts of the information model, for metrics.json."""
        info = {}
        if self.network is not None:
            info["link_delivery_ratio"] = self.network.delivery_ratio()
        return info
