"""Laws for the tests, loaded by import path like a user's own (``law_probes:Recorder``)."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict

from uavform.laws import LawOutput

RECORDED: list = []  # the inputs the last Recorder saw, one per tick


class Recorder:
    """Flies straight on (zero acceleration) and keeps every input it is given."""

    def __init__(self, scenario, params):
        RECORDED.clear()

    def __call__(self, inp):
        RECORDED.append(inp)
        return LawOutput(accel=np.zeros_like(inp.p))


class Tuned:
    """A law with its own params model: validated by the scenario loader."""

    class Params(BaseModel):
        model_config = ConfigDict(extra="forbid", strict=True)
        gain: float = 1.0

    def __init__(self, scenario, params):
        self.params = params

    def __call__(self, inp):
        return LawOutput(accel=-self.params.gain * (inp.v - inp.v.mean(axis=0)))


class NotALaw:
    """A class whose instances cannot be called: not a law."""

    def __init__(self, scenario, params):
        pass


def not_a_class(inp):
    return None


class ExtremalEscape:
    """``limit_aware``, except that from the first sight of obstacle ``obstacle`` UAV ``uav``
    (indices) flies the escape bound's manoeuvre open loop until the obstacle is abeam: the
    level-turn limit away from it, thrust zero. What the bound says no law can beat."""

    class Params(BaseModel):
        model_config = ConfigDict(extra="forbid", strict=True)
        uav: int = 2
        obstacle: int = 0

    def __init__(self, scenario, params):
        from uavform.laws import LimitAware, level_turn_accel

        self.inner = LimitAware(scenario, None)
        self.uav, self.column = params.uav, scenario.n_uav + params.obstacle
        self.a_max = level_turn_accel(scenario.limits.to_control_limits(), scenario.airframe.g_mps2)
        self.mode, self.side = "waiting", 0.0

    def __call__(self, inp):
        from uavform.guidance.inverse_map import drag

        out = self.inner(inp)
        i, k = self.uav, self.column
        if self.mode == "waiting" and inp.visible[i, k]:
            self.mode = "escaping"
        if self.mode != "escaping":
            return out
        rel, v = inp.object_p[i, k] - inp.p[i], inp.v[i]
        if np.isnan(rel).any() or rel[:2] @ v[:2] <= 0:
            self.mode = "done"
            return out
        lateral = np.array([-v[1], v[0], 0.0]) / np.hypot(v[0], v[1])
        if self.side == 0.0:
            self.side = -1.0 if rel @ lateral >= 0 else 1.0
        n_g = np.hypot(1.0, self.a_max / inp.airframe.g_mps2)
        brake = -float(drag(np.array([inp.airspeed[i]]), np.array([n_g]), inp.airframe)[0]) / inp.airframe.mass_kg
        accel = out.accel.copy()
        accel[i] = self.side * self.a_max * lateral + brake * v / np.linalg.norm(v)
        return LawOutput(accel=accel, avoidance_accel=out.avoidance_accel, active=out.active)
