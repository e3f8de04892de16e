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
