"""Imperfect sensing: each UAV's own state as a navigation system gives it, and the objects
it sees with a range-dependent error.

* Navigation (GNSS-like, in Python at every level): position and velocity fixes every
  1/``gnss_rate_hz`` with independent Gaussian errors per axis (``position_sigma_m``
  horizontal, ``vertical_sigma_m`` vertical, ``velocity_sigma_mps``), held between fixes
  and propagated with the held velocity (a navigation filter's dead reckoning, so a fix's
  age does not become a position lag). Guidance, and hence the inverse map's chi and gamma,
  use this estimate; the metrics use the true state.
* Objects (obstacles and other UAVs, for the avoidance term): each UAV sees each object's
  centre with a Gaussian error of sigma = ``object_sigma_m`` + ``object_sigma_per_m`` x range
  per axis, drawn afresh every guidance tick (independent detections).

* Autopilot sensors (6-DOF level only; the idealized plants have no inner loops): the roll
  and pitch, body rates, alpha, beta, airspeed and load factor the autopilots feed back carry
  white Gaussian noise drawn at every JSBSim step inside JSBSim (``ap/sensed/*`` in
  autopilot.xml, seeded per UAV from the run's seed), plus a constant roll and pitch bias per
  UAV (an AHRS level error) drawn here. :func:`autopilot_sensor_noise` turns the scenario's
  settings into one :class:`SensorNoise` per UAV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavform import streams
from uavform.config.scenario import Sensing


@dataclass(frozen=True)
class SensorNoise:
    """One UAV's autopilot sensor errors (SI, radians). The sigmas are per JSBSim sample;
    the biases are constant for the run; ``seed`` seeds JSBSim's generator (0 .. 2**31-1)."""

    seed: int = 0
    attitude_sigma_rad: float = 0.0
    phi_bias_rad: float = 0.0
    theta_bias_rad: float = 0.0
    rate_sigma_rps: float = 0.0
    airdata_sigma_rad: float = 0.0
    airspeed_sigma_mps: float = 0.0
    load_factor_sigma_g: float = 0.0


def autopilot_sensor_noise(cfg: Sensing, n: int, seed: int) -> list[SensorNoise]:
    """The sensor errors of each of ``n`` UAVs; the biases and seeds are drawn from ``seed``."""
    rng = streams.generator("autopilot_sensors", seed)
    bias = np.radians(cfg.attitude_bias_sigma_deg) * rng.normal(0.0, 1.0, (n, 2))
    seeds = rng.integers(1, 2**31 - 1, n)
    return [SensorNoise(seed=int(seeds[i]), attitude_sigma_rad=math.radians(cfg.attitude_sigma_deg),
                        phi_bias_rad=float(bias[i, 0]), theta_bias_rad=float(bias[i, 1]),
                        rate_sigma_rps=math.radians(cfg.rate_sigma_dps),
                        airdata_sigma_rad=math.radians(cfg.airdata_angle_sigma_deg),
                        airspeed_sigma_mps=cfg.airspeed_sigma_mps,
                        load_factor_sigma_g=cfg.load_factor_sigma_g) for i in range(n)]


class Navigation:
    """Each UAV's navigated own state: GNSS fixes with errors, dead reckoning between them.

    During a navigation outage (a fault, sim/faults.py) a UAV takes no new fix and keeps
    dead-reckoning on its last one with the velocity of that fix: its position error then
    grows as the true velocity departs from the held one."""

    def __init__(self, cfg: Sensing, n: int, seed: int):
        self.cfg = cfg
        self.rng = streams.generator("navigation", seed)
        self.period = 1.0 / cfg.gnss_rate_hz
        self.next_fix = 0.0
        self.fix_time = np.zeros(n)  # per UAV: an outage holds one UAV's fix while the others update
        self.p = np.zeros((n, 3))
        self.v = np.zeros((n, 3))
        self.sigma_p = np.array([cfg.position_sigma_m, cfg.position_sigma_m, cfg.vertical_sigma_m])

    def own_state(self, t: float, p: np.ndarray, v: np.ndarray, outage: np.ndarray | None = None):
        """The navigated (p, v) of every UAV at ``t``, from the true (p, v); UAVs where
        ``outage`` (n,) is set keep their last fix."""
        if t + 1e-9 >= self.next_fix:
            self.next_fix = (np.floor((t + 1e-9) / self.period) + 1) * self.period
            # the draws are made for every UAV, outage or not, so an outage leaves the
            # others' errors as they would have been
            fix_p = p + self.rng.normal(0.0, 1.0, p.shape) * self.sigma_p
            fix_v = v + self.rng.normal(0.0, self.cfg.velocity_sigma_mps, v.shape)
            if outage is None or not outage.any():
                self.p, self.v = fix_p, fix_v
                self.fix_time = np.full(len(p), t)
            else:
                fresh = ~outage
                self.p[fresh], self.v[fresh] = fix_p[fresh], fix_v[fresh]
                self.fix_time[fresh] = t
        return self.p + self.v * (t - self.fix_time)[:, None], self.v

    def seen_objects(self, p_true: np.ndarray, centers: np.ndarray) -> np.ndarray:
        """(n, m, 3): the object centres as each UAV sees them from its true position."""
        rel = centers[None, :, :] - p_true[:, None, :]
        sigma = self.cfg.object_sigma_m + self.cfg.object_sigma_per_m * np.linalg.norm(rel, axis=-1)
        return centers[None, :, :] + self.rng.normal(0.0, 1.0, rel.shape) * sigma[..., None]
