"""The compiled guidance tick of one run: the kernel's sight, wind, law, inverse map and
saturation (:func:`uavform.sim.compiled_kernels.guidance_tick`) in place of the numpy
guidance (:class:`uavform.guidance.pipeline.Guidance`), for the levels whose plant the kernel
does not fly (the 6-DOF).

:func:`for_run` gives it to :class:`uavform.sim.loop.Simulation` where the compiled extra is
installed and on (``$UAVFORM_COMPILED``) and :func:`uavform.sim.compiled_core.guidance_unsupported`
finds nothing against the run (the paper's law with scenario A's readings, exact information,
no scripted faults); the run's ``RunResult.flown`` is then ``FLOWN_GUIDANCE``. Its output is
the numpy guidance's to the last bits of the floats (the kernel's docstring: libm's arctan2
and log10 against numpy's, sqrt(x^2 + y^2) for hypot, the inverse map's trigonometry from the
velocity); tests/test_compiled_single.py checks 1e-9 against the numpy guidance tick by tick.
The loop's own numpy (the flight angles, the logging, the collision prefilter) and the
plant are unchanged.
"""

from __future__ import annotations

import numpy as np

from uavform.guidance.inverse_map import ControlCommand, SaturatedCommand, flight_angles
from uavform.guidance.pipeline import Guidance, GuidanceOutput
from uavform.guidance.wind import GustField
from uavform.laws.base import LawOutput
from uavform.setup import RunSetup
from uavform.sim import compiled_core


def for_run(setup: RunSetup, guidance: Guidance, wind: GustField) -> "CompiledGuidance | None":
    """The compiled guidance of the run ``setup`` (its numpy ``guidance`` and ``wind`` as the
    loop built them), or None where it cannot stand in for the numpy guidance."""
    if compiled_core.guidance_unsupported(setup, guidance.law) is not None:
        return None
    from uavform.sim import compiled_kernels  # noqa: PLC0415 (numba is optional and takes ~0.5 s to import)

    return CompiledGuidance(setup, guidance, wind, compiled_kernels)


class CompiledGuidance:
    """One run's guidance, a tick per call, as :class:`~uavform.guidance.pipeline.Guidance`
    is called (the same arguments and :class:`GuidanceOutput`); everything else (``objects``,
    ``law``, ``info()``, ...) is the numpy guidance's it was built from."""

    flown = compiled_core.FLOWN_GUIDANCE

    def __init__(self, setup: RunSetup, guidance: Guidance, wind: GustField, kernels):
        self._numpy = guidance
        self._tick = kernels.guidance_tick
        self._wind = wind
        objects = guidance.objects
        n, m = setup.scenario.n_uav, len(objects.radius)
        law, plant, gust = (compiled_core.law_constants(guidance.law), compiled_core.plant_constants(setup),
                            compiled_core.gust_constants(wind))
        # the kernel's arguments after t, p, v and the speeds, in its order: constants, then the
        # work arrays it overwrites every tick
        self._constants = (
            law["offsets"], law["laplacian"], law["access"], law["ref_start"], law["ref_velocity"],
            np.ascontiguousarray(objects.obstacle_centers.reshape(-1, 3), dtype=float),
            law["k_p"], law["k_v"], law["k_g"], law["position_gain"], law["velocity_gain"], law["acts"],
            law["detection"], law["collision"], law["safe"], objects.sensor_radius, objects.not_self,
            plant["g"], plant["mass"], plant["c0"], plant["c1"], plant["limits"],
            gust["gust_on"], gust["shear_gain"], gust["shear_base"], gust["hold"], gust["direction"],
            np.ascontiguousarray(compiled_core.turbulence(wind, setup.scenario.timing.duration_s, setup.dt)),
            np.empty(n), np.empty(n), np.empty((n, m)))
        self._shapes = (n, m)

    def __getattr__(self, name):
        return getattr(self._numpy, name)

    def __call__(self, t: float, p: np.ndarray, v: np.ndarray, wind=None, angles=None,
                 check: bool = True) -> GuidanceOutput:
        """One tick at the true states (p, v) (n,3); ``angles``: flight_angles(v), when the
        caller has them; ``check`` False: a non-finite law output is taken as it is (at a state
        a plant fault reached); else it is the numpy guidance's LawError."""
        n, m = self._shapes
        speed = (angles if angles is not None else flight_angles(v))[0]
        # fresh output arrays every tick: the loop and the plant keep what a tick hands them
        d3, visible, unit = np.empty((n, m)), np.empty((n, m), dtype=bool), np.empty((n, 3))
        wind_along, accel, avoid = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
        raw, cmd, saturated = np.empty((3, n)), np.empty((3, n)), np.empty((n, 3), dtype=bool)
        # (no np.errstate: the kernel's float errors are IEEE values, never numpy's warnings)
        finite = self._tick(float(t), np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(v, dtype=float),
                            np.ascontiguousarray(speed, dtype=float), *self._constants, d3, visible, unit,
                            wind_along, accel, avoid, raw, cmd, saturated)
        if check and not finite:
            self._numpy._check_finite(accel, t)  # raises the numpy guidance's LawError
        law_output = LawOutput(accel=accel, avoidance_accel=avoid)
        return GuidanceOutput(law_output, ControlCommand(raw[0], raw[1], raw[2]),
                              SaturatedCommand(cmd[0], cmd[1], cmd[2], saturated), wind_along, None, d3, visible)

