"""A formation law written outside uavform: consensus on the formation offsets, the leader
follows the reference, and each UAV turns hard away from any object it sees ahead.
Fly it with ``law: {name: "my_law:SteerAway"}`` and this folder on PYTHONPATH."""
import numpy as np
from pydantic import BaseModel, ConfigDict

from uavform.laws import LawInput, LawOutput


class SteerAway:
    class Params(BaseModel):
        model_config = ConfigDict(extra="forbid")
        turn_mps2: float = 15.0  # lateral acceleration away from an object ahead

    def __init__(self, scenario, params):
        self.adjacency = -scenario.laplacian() * (1 - np.eye(scenario.n_uav))
        self.turn = params.turn_mps2

    def __call__(self, inp: LawInput) -> LawOutput:
        linked = self.adjacency[:, :, None] != 0  # what a UAV does not know is NaN: mask it
        rel_p = np.where(linked, (inp.p - inp.offsets)[:, None] - (inp.neighbour_p - inp.offsets), 0.0)
        rel_v = np.where(linked, inp.v[:, None] - inp.neighbour_v, 0.0)
        accel = -np.einsum("ij,ijk->ik", self.adjacency, 0.04 * rel_p + 1.0 * rel_v)
        leader = inp.reference_access[:, None]
        accel -= np.where(leader, 0.01 * (inp.p - inp.reference_p) + 0.25 * (inp.v - inp.reference_v), 0.0)
        for i, k in zip(*np.nonzero(inp.visible)):
            ahead = inp.object_p[i, k] - inp.p[i]
            if ahead[:2] @ inp.v[i, :2] > 0:  # in front: turn away from its side
                side = np.array([-inp.v[i, 1], inp.v[i, 0], 0.0]) / np.hypot(*inp.v[i, :2])
                accel[i] -= (1.0 if ahead @ side >= 0 else -1.0) * self.turn * side
        return LawOutput(accel=accel)
