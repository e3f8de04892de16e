"""One wind definition for every fidelity level: the paper's gust (67) as a wind field.

The wind at UAV i is a horizontal vector along ``gust.direction_deg`` (the heading the air
moves toward, clockwise from north) of speed

    V_w,i = 0.215 V_m log10(h_i) + 0.285 V_m + V_w,tan,i

with h_i in metres (the formula as printed; below 1 m the log is held at h = 1 m) and a
Gaussian turbulence V_w,tan,i ~ N(0, sigma^2) drawn independently per UAV and held for
``turbulence_hold_s``. Sample k of the turbulence covers [k*hold, (k+1)*hold) and depends
only on the seed and k, so every level (and any integrator) sees the same wind.

The paper's point mass sees only the component along its velocity (through the airspeed
V - V_w in the drag); the 6-DOF airframe sees the full vector.
"""

from __future__ import annotations

import math

import numpy as np

from uavform import streams
from uavform.config.scenario import Gust

_BLOCK = 1024
_FLOAT = np.dtype(float)


class GustField:
    """The gust (67) with its seeded turbulence, one wind field that every level samples."""

    def __init__(self, gust: Gust, n_uav: int, seed: int):
        self.enabled = gust.enabled
        self.v_m = gust.mean_wind_mps
        self.sigma = gust.turbulence_sigma_mps
        self.hold = gust.turbulence_hold_s
        heading = np.radians(gust.direction_deg)
        self.direction = np.array([np.cos(heading), np.sin(heading), 0.0])
        self.n = n_uav
        self._rng = streams.generator("gust", seed)
        self._blocks: list[np.ndarray] = []  # drawn in order, so sample k depends only on (seed, k)
        # the shear's two products, formed as speed() formed them each call (left to right)
        self._shear_gain, self._shear_base = 0.215 * self.v_m, 0.285 * self.v_m
        self._held = (None, None)  # (k, turbulence) of the latest hold interval speed() used
        # the last (t, altitudes' bytes, speeds) of along_track and vector: within a tick the
        # guidance and the plant ask at the same time and the same altitudes (the state's)
        self._last = (None, None, None)

    def turbulence(self, t: float) -> np.ndarray:
        """The turbulence (n,) m/s held over the hold interval that contains ``t``."""
        return self.sigma * self._sample(self._interval(t))

    def _interval(self, t: float) -> int:
        return math.floor(t / self.hold + 1e-9)

    def _sample(self, k: int) -> np.ndarray:
        """Sample k of the unit turbulence (n,), drawing the blocks up to it."""
        block, row = divmod(k, _BLOCK)
        while block >= len(self._blocks):
            self._blocks.append(self._rng.normal(0.0, 1.0, (_BLOCK, self.n)))
        return self._blocks[block][row]

    def speed(self, t: float, altitude: np.ndarray) -> np.ndarray:
        """Wind speed (n,) along the gust direction."""
        if not self.enabled:
            return np.zeros(self.n)
        shear = self._shear_gain * np.log10(np.maximum(altitude, 1.0)) + self._shear_base
        k = self._interval(t)
        if self._held[0] != k:  # a new hold interval: the guidance and a plant's stages mostly ask within one
            self._held = (k, self.sigma * self._sample(k))
        return shear + self._held[1]

    def shared_speed(self, t: float, altitude) -> np.ndarray:
        """speed(t, altitude), the last one's array when asked again at the same t and altitudes
        (float64 arrays; anything else is computed afresh): the array is shared, so its callers
        read it and make new arrays of it, never write to it."""
        if altitude.__class__ is not np.ndarray or altitude.dtype != _FLOAT:
            return self.speed(t, altitude)
        key = altitude.tobytes()
        last_t, last_key, last = self._last
        if t == last_t and key == last_key:
            return last
        speed = self.speed(t, altitude)
        self._last = (t, key, speed)
        return speed

    def vector(self, t: float, altitude: np.ndarray) -> np.ndarray:
        """Wind vectors (n,3) [north, east, up] at the UAVs."""
        return self.shared_speed(t, altitude)[:, None] * self.direction

    def along_track(self, t: float, altitude: np.ndarray, unit_velocity: np.ndarray) -> np.ndarray:
        """V_w of (66): the wind component along each UAV's velocity."""
        return self.shared_speed(t, altitude) * (unit_velocity @ self.direction)
