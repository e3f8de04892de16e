"""The fidelity levels, each behind the :class:`~uavform.plants.base.Plant` interface."""

from __future__ import annotations

from uavform.levels import LEVELS

__all__ = ["LEVELS", "make_plant"]


def make_plant(level: str, scenario, wind, seed: int):
    """Build the plant of one fidelity level for a scenario (imported lazily: JSBSim is heavy)."""
    if level == "double-integrator":
        from uavform.plants.double_integrator import DoubleIntegrator
        return DoubleIntegrator(scenario)
    if level == "point-mass":
        from uavform.plants.point_mass import PointMass
        return PointMass(scenario, wind)
    if level == "jsbsim":
        from uavform.plants.jsbsim.plant import JSBSimPlant
        return JSBSimPlant(scenario, wind, seed)
    raise ValueError(f"unknown level {level!r}; expected one of {LEVELS}")
